"""A study's configuration: defaults, validation, and the run table.

One study = one config file.  `load_config` fills in the defaults, checks the
result against workflow/schemas/config.schema.yaml and then makes the semantic
checks a schema cannot express.  `run_table` spells out every run of the study
as run_id -> parameters; the run id names every parameter that sets the run,
so a change to a run's parameters reruns that run alone.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
import re
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"

# Defaults for every optional field, one place.  Values from the paper where it
# gives them (../shared/reference/paper-values.yaml, copied in configs/reference/).
DEFAULTS: dict = {
    "lammps": {"executable": None, "prefix": None, "ranks": 1, "neighbor": "bin",
               "skin_fraction": 0.3},
    "sample": {"size_range_mm": None, "n_particles": None, "cell_size": None},
    "preparation": {"max_rate": 500.0, "gain": 0.2, "tolerance": 0.005, "ke_tolerance": 1.0e-4,
                    "check_every": 2000, "max_steps": 2_000_000},
    "shear": {"timestep_fraction": 0.2, "gain": 0.2, "max_rate": None, "output_strain": 0.0025,
              "thermo_strain": 0.01, "cs_window": 0.05, "cs_rate_tol": 0.05, "cs_e_tol": 0.005,
              "checkpoint_strain": 0.01, "stop_at_cs": False, "cs_min_strain": 0.10},
    "runs": {},
    "bm": {},
    # Otsubo et al. (2017) rough surfaces: rms roughness Sq of each particle [m] and the
    # combined roughness used for the offsets delta_1, delta_2: sqrt2 (sigma* = sqrt(2) Sq) or sq
    "rough": {"Sq": 0.5e-6, "sigma": "sqrt2"},
}

METHOD_PATH = {"CV": "cv", "BM": "bm", "drained": "drained", "constant_p": "constp"}
IMPLEMENTED_PATHS = {"cv", "bm", "drained", "constp"}
IMPLEMENTED_CONTACTS = {"smooth", "rough"}
# the LAMMPS include file of each contact name: workflow/lammps/contact_<law>.lmp
# (contact_hm_stock.lmp, stock pair granular, is kept as the reference in tests)
CONTACT_LAW = {"smooth": "hm", "rough": "rough"}


class ConfigError(ValueError):
    """A configuration value is missing or not valid; the message names the field."""


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


@functools.lru_cache(maxsize=1)
def _schema() -> dict:
    """The config schema, read once per process (a benchmark plan validates every case)."""
    return coerce_numbers(yaml.safe_load(SCHEMA.read_text()))


def _path_of(error) -> str:
    return ".".join(str(p) for p in error.absolute_path) or "(top level)"


def validate_schema(cfg: dict) -> None:
    """Check cfg against the JSON schema; raise ConfigError naming the field."""
    import jsonschema  # noqa: PLC0415

    validator = jsonschema.Draft202012Validator(_schema())
    errors = sorted(validator.iter_errors(cfg), key=lambda e: list(e.absolute_path))
    if errors:
        lines = [f"{_path_of(e)}: {e.message}" for e in errors]
        raise ConfigError("config is not valid:\n  " + "\n  ".join(lines))


def sample_psd(cfg: dict):
    """The study's PSD in metres, truncated to sample.size_range_mm if given."""
    from .psd import PSD  # noqa: PLC0415

    smp = cfg["sample"]
    psd = PSD.from_mm(smp["psd_mm"])
    if smp.get("size_range_mm"):
        lo, hi = smp["size_range_mm"]
        psd = psd.truncated(lo * 1e-3, hi * 1e-3)
    return psd


def validate_semantics(cfg: dict) -> None:
    """Checks the schema cannot express."""
    smp = cfg["sample"]
    rng = smp.get("size_range_mm")
    if rng is not None and not rng[0] < rng[1]:
        raise ConfigError(f"sample.size_range_mm: d_lo must be < d_hi (got {rng})")
    try:
        sample_psd({"sample": {**smp, "size_range_mm": None}})
    except ValueError as exc:
        raise ConfigError(f"sample.psd_mm: {exc}") from exc
    try:
        psd = sample_psd(cfg)
    except ValueError as exc:
        raise ConfigError(f"sample.size_range_mm: {exc}") from exc
    if (smp.get("n_particles") is None) == (smp.get("cell_size") is None):
        raise ConfigError("sample: give exactly one of n_particles or cell_size")
    if smp.get("cell_size") is not None and smp["cell_size"] < 4 * psd.d_max:
        raise ConfigError(f"sample.cell_size: {smp['cell_size']} m is smaller than 4 d_max = "
                          f"{4 * psd.d_max:.4g} m; give a larger cell")
    if smp.get("n_particles") is not None:
        # the dense cell these particles fill (porosity ~0.37 after compression)
        from .sample import DENSE_POROSITY_GUESS  # noqa: PLC0415

        solid = smp["n_particles"] / psd.number_per_solid_volume()
        side = (solid / (1.0 - DENSE_POROSITY_GUESS)) ** (1.0 / 3.0)
        if side < 4 * psd.d_max:
            raise ConfigError(
                f"sample.n_particles: {smp['n_particles']} particles fill a cell of about "
                f"{side:.3g} m, less than 4 d_max = {4 * psd.d_max:.3g} m across; give more "
                f"particles (about {math.ceil(smp['n_particles'] * (4 * psd.d_max / side) ** 3)}) "
                "or a narrower size range")
    sh = cfg["shear"]
    if sh["stop_at_cs"] and sh["cs_min_strain"] > sh["final_strain"]:
        raise ConfigError(f"shear.cs_min_strain: {sh['cs_min_strain']} is beyond shear.final_strain "
                          f"{sh['final_strain']}, so stop_at_cs could never stop a run; give a "
                          "smaller cs_min_strain or set stop_at_cs: false")
    runs = run_table(cfg)
    if sh["stop_at_cs"] and any(r["crushing"] for r in runs.values()):
        from .crushing import settings as crushing_settings  # noqa: PLC0415

        last = max(crushing_settings(cfg.get("crushing"))["psd_strains"])
        if sh["cs_min_strain"] < last:
            raise ConfigError(
                f"shear.cs_min_strain: {sh['cs_min_strain']} is below {last}, the last grading "
                "stage of the crushing run (crushing.psd_strains), which the crushing figures "
                "compare with its uncrushed twin at that strain; with stop_at_cs give a "
                f"cs_min_strain of at least {last}")
    if not runs:
        raise ConfigError("runs: the study has no runs; give at least one of runs.undrained, "
                          "runs.drained, runs.constant_p, runs.crushing")


_SCI = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def coerce_numbers(obj):
    """Numbers in scientific notation as floats.

    YAML 1.1 (PyYAML, and so Snakemake's config loader) reads `1.5e5` as a string;
    every user means a number by it.
    """
    if isinstance(obj, dict):
        return {k: coerce_numbers(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [coerce_numbers(v) for v in obj]
    if isinstance(obj, str) and _SCI.match(obj.strip()):
        return float(obj)
    return obj


def read_yaml(path: str | Path) -> dict:
    """A YAML config file as a dict; a clear error if it is missing or not YAML."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"config file {path} does not exist") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from exc


def load_config(source: dict | str | Path) -> dict:
    """Read (if a path), fill defaults, validate; returns the full config."""
    if isinstance(source, (str, Path)):
        raw = read_yaml(source)
    else:
        raw = source
    if not isinstance(raw, dict):
        raise ConfigError("config: the top level must be a mapping of fields")
    raw = coerce_numbers(raw)
    validate_schema(raw)
    cfg = _merge(DEFAULTS, raw)
    validate_semantics(cfg)
    return cfg


def config_hash(cfg: dict) -> str:
    """A short hash of the full (defaults-filled) config, for provenance.

    The `slurm` section only says where jobs run, not what they compute: it is left out.
    """
    blob = json.dumps({k: v for k, v in cfg.items() if k != "slurm"}, sort_keys=True,
                      default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def fmt_value(x: float) -> str:
    """A compact, deterministic spelling of a number for run ids: 2.9e10, 1.5e5, 4.7e7."""
    if x == 0:
        return "0"
    mant, exp = f"{x:.4e}".split("e")
    mant = mant.rstrip("0").rstrip(".")
    return f"{mant}e{int(exp)}"


def run_table(cfg: dict) -> dict[str, dict]:
    """Every run of the study: run_id -> parameters (method, path, contact, G, stresses)."""
    runs: dict[str, dict] = {}
    sigma0 = cfg["preparation"]["confining_stress"]
    g_prep = cfg["preparation"]["shear_modulus"]
    spec = cfg.get("runs", {})

    def add(run_id, **kw):
        kw.setdefault("crushing", 0)
        runs[run_id] = {"run_id": run_id, **kw}

    und = spec.get("undrained")
    if und:
        for method in und["methods"]:
            for contact in und["contacts"]:
                for g in und["shear_moduli"]:
                    add(f"{method.lower()}-{contact}-G{fmt_value(g)}", method=method,
                        path=METHOD_PATH[method], contact=contact, shear_modulus=g,
                        confining_stress=sigma0, consolidation_stress=sigma0, target=None)
    dr = spec.get("drained")
    if dr:
        for s3 in dr["sigma3"]:
            add(f"drained-s3_{fmt_value(s3)}", method="drained", path="drained",
                contact=dr.get("contact", "smooth"), shear_modulus=dr.get("shear_modulus", g_prep),
                confining_stress=s3, consolidation_stress=s3, target=s3)
    cp = spec.get("constant_p")
    if cp:
        for p in cp["p"]:
            add(f"constp-p{fmt_value(p)}", method="constant_p", path="constp",
                contact=cp.get("contact", "smooth"), shear_modulus=cp.get("shear_modulus", g_prep),
                confining_stress=p, consolidation_stress=p, target=p)
    cr = spec.get("crushing")
    if cr:
        m = cr["method"]
        add(f"crush-{m.lower()}-{cr['contact']}-G{fmt_value(cr['shear_modulus'])}", method=m,
            path=METHOD_PATH[m], contact=cr["contact"], shear_modulus=cr["shear_modulus"],
            confining_stress=sigma0, consolidation_stress=sigma0, target=None, crushing=1)
    return runs


def unsupported_reason(run: dict) -> str | None:
    """Why this version cannot run `run` yet, or None if it can."""
    if run["path"] not in IMPLEMENTED_PATHS:
        return (f"run {run['run_id']}: the {run['method']} stress path is not implemented in this "
                f"version of fix triax (implemented: {sorted(IMPLEMENTED_PATHS)})")
    if run["contact"] not in IMPLEMENTED_CONTACTS:
        return (f"run {run['run_id']}: the {run['contact']} contact law is not implemented in this "
                f"version (implemented: {sorted(IMPLEMENTED_CONTACTS)})")
    return None


def run_timestep(cfg: dict, d_min: float, shear_modulus: float, crushing: bool = False) -> float:
    """The time step of a stage [s]: f dt_Rayleigh for the smallest particle and this G.

    d_min is the sample's smallest diameter; a crushing run's smallest particles are
    its fines (radius crushing.comminution_radius_m), so its step is theirs.
    """
    from . import crushing as crush_mod  # noqa: PLC0415
    from .timestep import timestep  # noqa: PLC0415

    r_min = d_min / 2.0
    if crushing:
        r_min = min(r_min, crush_mod.settings(cfg.get("crushing"))["comminution_radius_m"])
    mat = cfg["material"]
    return timestep(r_min, mat["density"], shear_modulus, mat["poisson_ratio"],
                    cfg["shear"]["timestep_fraction"])
