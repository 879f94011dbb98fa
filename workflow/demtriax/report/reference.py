"""The paper's values (configs/reference/keishing2020.yaml), for the report.

``load_reference(path)`` reads and checks the file; ``paper_run(ref, ...)``
finds the paper's critical state of a run like ours (same method, contact, G,
no crushing); ``bm_constants(attrs, ref)`` gives K_w, S_r and P_atm of the BM
method, from a study's attributes where it has them, else from the file.
"""

from __future__ import annotations

import math
from pathlib import Path

from demtriax.core.paths import REFERENCE_VALUES
from demtriax.plan.config import coerce_numbers, read_yaml

__all__ = ["DEFAULT_REFERENCE", "ReferenceError", "load_reference", "paper_run",
           "bm_constants", "BM_ATTRS"]

DEFAULT_REFERENCE = REFERENCE_VALUES

# required: section -> keys
_REQUIRED = {
    "sample": ("n_particles", "d_min_m", "d_max_m", "d50_m", "strain_rate_per_s",
               "max_inertial_number"),
    "bulk_modulus_method": ("K_w_Pa", "S_r", "P_atm_Pa"),
    "trends": ("stress_ratio_cs_M",),
}

# study.nc attribute -> key of the reference file's bulk_modulus_method section
# (gather writes them from the config's bm section)
BM_ATTRS = {"bm_K_w": "K_w_Pa", "bm_S_r": "S_r", "bm_P_atm": "P_atm_Pa",
            "bm_min_pressure_factor": "min_abs_pressure_factor"}


class ReferenceError(ValueError):
    """The reference file is missing a value the report needs."""


def load_reference(path=None) -> dict:
    """The reference values as a dict (numbers as numbers); ``_path`` holds the file."""
    path = Path(path) if path is not None else DEFAULT_REFERENCE
    try:
        ref = coerce_numbers(read_yaml(path))
    except ValueError as exc:  # ConfigError: missing file or bad YAML
        raise ReferenceError(f"reference file {path}: {exc}") from None
    if not isinstance(ref, dict):
        raise ReferenceError(f"reference file {path}: the top level must be a mapping")
    for section, keys in _REQUIRED.items():
        sec = ref.get(section)
        if not isinstance(sec, dict):
            raise ReferenceError(f"reference file {path}: section {section!r} is missing")
        for key in keys:
            if key not in sec:
                raise ReferenceError(f"reference file {path}: {section}.{key} is missing")
    runs = ref.get("runs", [])
    if not isinstance(runs, list):
        raise ReferenceError(f"reference file {path}: 'runs' must be a list")
    for i, run in enumerate(runs):
        for key in ("method", "contact", "G_Pa"):
            if not isinstance(run, dict) or key not in run:
                raise ReferenceError(f"reference file {path}: runs[{i}].{key} is missing")
    ref["_path"] = str(path)
    return ref


def paper_run(ref: dict, method: str, contact: str, shear_modulus: float,
              crushing: int = 0, rolling_friction: float = 0.0) -> dict | None:
    """The paper's run with this method, contact and G (rel. 1e-6), or None.

    The reference runs are the eight without crushing and without rolling resistance, so
    a crushing run, or one with mu_roll > 0, has none.
    """
    if int(crushing) or float(rolling_friction) > 0:
        return None
    g = float(shear_modulus)
    for run in ref.get("runs", []):
        if (str(run["method"]) == str(method) and str(run["contact"]) == str(contact)
                and math.isclose(float(run["G_Pa"]), g, rel_tol=1e-6)):
            return run
    return None


def rolling_of(ds, i: int) -> float:
    """mu_roll of run i of a study file (0 in one written before rolling resistance)."""
    return float(ds["rolling_friction"].values[i]) if "rolling_friction" in ds else 0.0


def paper_run_of(ref: dict, ds, i: int) -> dict | None:
    """The paper's run matching run i of a study file (its method, contact, G and mu_roll;
    crushing runs have their own comparison), or None."""
    return paper_run(ref, str(ds["stress_path"].values[i]), str(ds["contact"].values[i]),
                     float(ds["shear_modulus"].values[i]), rolling_friction=rolling_of(ds, i))


def bm_constants(attrs: dict, ref: dict) -> dict:
    """K_w [Pa], S_r, P_atm [Pa], min_abs_pressure_factor of the BM method, and where
    each came from: the study's attribute ``bm_*`` if present, else the reference file."""
    out, source = {}, {}
    sec = ref["bulk_modulus_method"]
    for attr, key in BM_ATTRS.items():
        if attr in attrs and _finite(attrs[attr]):
            out[key] = float(attrs[attr])
            source[key] = "study"
        elif key in sec:
            out[key] = float(sec[key])
            source[key] = "reference"
    out["_source"] = source
    return out


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False
