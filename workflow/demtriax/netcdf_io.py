"""Per-run and per-study netCDF files for the DEM triaxial workflow.

* ``read_series(path)``: the LAMMPS ``fix print`` series (with ``title``) as a
  DataFrame; extra columns are kept, missing required columns are an error.
* ``write_run(series_path, meta_path, out_path)``: one run as netCDF, full
  resolution along dimension ``step``, with units, the run metadata and the
  critical-state summary as global attributes.
* ``gather(run_nc_paths, out_nc, out_csv, ...)``: all runs of a study on a
  common axial-strain grid (``study.nc``) plus ``cs_summary.csv``.  Besides the
  data contract (``STUDY_VARIABLES`` and the per-run summaries) study.nc holds:

  - the optional series ``OPTIONAL_STUDY_VARIABLES`` (the BM method's P_a, K_f,
    stored strain, cap flag and the pore volume) on (run, axial_strain), NaN for
    runs whose series lacks them;
  - per run, the sample (``sample_n_particles``, ``sample_d_min``/``_d_max``/
    ``_d50``, ``strain_rate``, from the run metadata) and statistics of the
    full-resolution series (``_RUN_STATS``: Z, Z_m, phi_d, overlaps and e_v
    averaged over the critical-state window, peaks, the initial secant shear
    modulus, the largest inertial number, the series' strain step);
  - optional particle-size distributions (``PSD_VARIABLES``) when runs have them;
  - the critical-state-line fit as global attributes ``csl_*`` (``csl.study_csl``).

Every output is written atomically: to a temporary name in the destination
directory, then ``os.replace``-d into place, so an interrupted run never leaves
a file that looks finished.

CLI::

    python -m demtriax.netcdf_io run SERIES META OUT [--window W] [--rate-tol R] [--e-tol E]
    python -m demtriax.netcdf_io gather --out NC --csv CSV [--expected ID ...] [--] RUN_NC...
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import numbers
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from . import __version__
from .files import atomic_output
from .critical_state import (
    DEFAULT_E_TOL,
    DEFAULT_RATE_TOL,
    DEFAULT_WINDOW,
    InsufficientDataError,
    critical_state,
)

__all__ = [
    "REQUIRED_COLUMNS",
    "VARIABLE_ATTRS",
    "STUDY_VARIABLES",
    "OPTIONAL_STUDY_VARIABLES",
    "PSD_VARIABLES",
    "METADATA_FIELDS",
    "METHODS",
    "CONTACTS",
    "atomic_output",
    "read_series",
    "read_metadata",
    "write_run",
    "gather",
    "main",
]

# Columns of the LAMMPS series, in the order of the `fix print` title line.
REQUIRED_COLUMNS = (
    "step time_s axial_strain vol_strain shear_strain sxx syy szz p_eff q "
    "excess_pore_pressure void_ratio volume servo_error coordination "
    "mech_coordination fabric_dev overlap_mean overlap_max rattler_fraction "
    "n_contacts n_particles ke"
).split()

_OVERLAP_UNITS = "1 (divided by mean radius)"

# name -> (units, long_name). Every variable written gets both attributes.
VARIABLE_ATTRS = {
    "step": ("1", "LAMMPS timestep number"),
    "time_s": ("s", "simulated time"),
    "axial_strain": ("1", "axial strain (logarithmic, compression positive)"),
    "vol_strain": ("1", "volumetric strain -ln(V/V0) (compression positive)"),
    "shear_strain": ("1", "deviatoric strain (2/3)(eps_a - eps_r)"),
    "sxx": ("Pa", "normal stress sigma_xx (compression positive)"),
    "syy": ("Pa", "normal stress sigma_yy (compression positive)"),
    "szz": ("Pa", "normal stress sigma_zz (compression positive)"),
    "p_eff": ("Pa", "mean effective stress p'"),
    "q": ("Pa", "deviatoric stress q"),
    "excess_pore_pressure": ("Pa", "excess pore pressure"),
    "void_ratio": ("1", "void ratio e"),
    "volume": ("m3", "sample volume"),
    "servo_error": ("1", "servo-control error (relative)"),
    "coordination": ("1", "coordination number Z"),
    "mech_coordination": ("1", "mechanical coordination number Z_m (rattlers excluded)"),
    "fabric_dev": ("1", "deviatoric fabric (contact-normal anisotropy)"),
    "overlap_mean": (_OVERLAP_UNITS, "mean contact overlap / mean particle radius"),
    "overlap_max": (_OVERLAP_UNITS, "maximum contact overlap / mean particle radius"),
    "rattler_fraction": ("1", "fraction of particles that are rattlers"),
    "n_contacts": ("1", "number of contacts"),
    "n_particles": ("1", "number of particles"),
    "ke": ("J", "kinetic energy"),
    "inertial_number": ("1", "inertial number I = strain_rate * d50 * sqrt(density / p')"),
    # BM stress path (fix triax path bm); NaN in runs of other paths
    "fluid_pressure_abs": ("Pa", "absolute pore-fluid pressure P_a (BM method)"),
    "fluid_bulk_modulus": ("Pa", "pore-fluid bulk modulus K_f (BM method, Eq. 7)"),
    "bm_stored_strain": ("1", "stored excess volumetric strain carried to the next step (BM method)"),
    "bm_cap_active": ("1", "per-step volumetric-strain cap active (1) or not (0) (BM method; "
                           "interpolated values in between are fractions)"),
    "pore_volume": ("m3", "pore volume V - V_s"),
    # particle-size distributions (optional, e.g. with crushing)
    "psd_diameter": ("m", "particle diameter of the PSD points"),
    "psd_passing": ("%", "percentage passing by number at psd_diameter"),
    "psd_stage_strain": ("1", "axial strain at which the PSD was taken"),
}

# Optional series on (run, axial_strain): NaN for runs whose series lacks them.
OPTIONAL_STUDY_VARIABLES = (
    "fluid_pressure_abs fluid_bulk_modulus bm_stored_strain bm_cap_active pore_volume"
).split()

# Optional per-run particle-size distributions (see ``_psd_of``): a run file may
# hold ``psd_diameter`` [m] on dimension ``psd_point`` and ``psd_passing`` [%] on
# (``psd_stage``, ``psd_point``) with ``psd_stage_strain`` on ``psd_stage`` (the
# axial strain of each PSD; 0 = before shearing).
PSD_VARIABLES = ("psd_diameter", "psd_passing", "psd_stage_strain")

# Data variables of study.nc on (run, axial_strain) -- the data contract.
STUDY_VARIABLES = (
    "p_eff q excess_pore_pressure void_ratio vol_strain shear_strain "
    "coordination mech_coordination fabric_dev overlap_mean overlap_max "
    "n_particles inertial_number"
).split()

METHODS = ("CV", "BM", "drained", "constant_p", "isotropic")
CONTACTS = ("smooth", "rough")

_STR = "str"
_NUM = "number"
_INT = "int"
# Required fields of the run-metadata JSON and their kinds.
METADATA_FIELDS = {
    "run_id": _STR,
    "method": _STR,
    "contact": _STR,
    "shear_modulus": _NUM,
    "confining_stress": _NUM,
    "crushing": _INT,
    "strain_rate": _NUM,
    "d50": _NUM,
    "density": _NUM,
    "timestep_s": _NUM,
    "n_steps": _INT,
    "wall_time_s": _NUM,
    "seed": _INT,
    "settings_digest": _STR,
    "lammps_version": _STR,
    "package_version": _STR,
    "git_commit": _STR,
    "study": _STR,
    "final_strain": _NUM,
}

# Per-run critical-state attributes written by write_run (name in file -> key).
_CS_ATTRS = {
    "p_cs": "p_cs",
    "q_cs": "q_cs",
    "M_cs": "M_cs",
    "e_cs": "e_cs",
    "cs_window": "window",
    "cs_n_samples": "n_samples",
    "cs_strain_start": "strain_start",
    "cs_strain_end": "strain_end",
    "cs_dq_rel": "dq_rel",
    "cs_dp_rel": "dp_rel",
    "cs_de_abs": "de_abs",
    "cs_rate_tol": "rate_tol",
    "cs_e_tol": "e_tol",
}

# Per-run summary variables of study.nc: name -> (units, long_name, source attr).
_SUMMARY_VARS = {
    "p_cs": ("Pa", "mean effective stress at critical state", "p_cs"),
    "q_cs": ("Pa", "deviatoric stress at critical state", "q_cs"),
    "M_cs": ("1", "critical-state stress ratio q_cs/p_cs", "M_cs"),
    "e_cs": ("1", "void ratio at critical state", "e_cs"),
    "cs_reached": ("1", "critical state reached (1) or not (0)", "cs_reached"),
    "cs_window": ("1", "final axial-strain window of the critical-state means", "cs_window"),
    "wall_time_s": ("s", "wall-clock time of the LAMMPS run", "wall_time_s"),
    "n_steps": ("1", "number of LAMMPS timesteps", "n_steps"),
    "timestep_s": ("s", "DEM timestep", "timestep_s"),
}
_RUN_COORDS = {
    "method": ("1", "loading method (CV|BM|drained|constant_p|isotropic)"),
    "contact": ("1", "contact model (smooth|rough)"),
    "shear_modulus": ("Pa", "particle shear modulus G"),
    "confining_stress": ("Pa", "confining stress sigma'_0 (or the path's target)"),
    "crushing": ("1", "particle crushing enabled (1) or not (0)"),
}
_RUN_PROVENANCE = ("seed", "settings_digest", "lammps_version", "package_version", "git_commit",
                   "ranks", "cpu_model")
# what a run's numbers can be compared with (README "Reproducibility")
REPRODUCIBILITY = ("bit-identical for the same config, seed, rank count, CPU and build; "
                   "on another CPU or rank count a run diverges by chaos (README \"Reproducibility\") "
                   "and agrees only statistically, as ensembles")

# Per-run variables of study.nc from the run's metadata (attribute -> name, units, long_name);
# NaN when a run's metadata lacks them.
_RUN_SAMPLE = {
    "n_particles": ("sample_n_particles", "1", "number of particles of the prepared sample"),
    "d_min": ("sample_d_min", "m", "smallest particle diameter of the sample"),
    "d_max": ("sample_d_max", "m", "largest particle diameter of the sample"),
    "d50": ("sample_d50", "m", "median particle diameter D50 of the sample"),
    "strain_rate": ("strain_rate", "1/s", "axial strain rate of shearing"),
    "cpu_time_s": ("cpu_time_s", "s", "CPU time (user + system, all ranks) of the LAMMPS run"),
    "predicted_cpu_time_s": ("predicted_cpu_time_s", "s", "the cost model's CPU time (core-"
                             "seconds) for the steps the run took (demtriax.cost)"),
    "strain_end": ("strain_end", "1", "axial strain at which the run ended"),
    "stopped_at_cs": ("stopped_at_cs", "1", "the run ended at critical state (1) before "
                                             "its final strain, or not (0)"),
}

# Per-run end-state and peak statistics from the full-resolution series (see
# ``_run_statistics``): name -> (units, long_name).
_RUN_STATS = {
    "coordination_cs": ("1", "coordination number Z, mean over the critical-state window"),
    "mech_coordination_cs": ("1", "mechanical coordination number Z_m, mean over the "
                                  "critical-state window"),
    "fabric_dev_cs": ("1", "deviatoric fabric, mean over the critical-state window"),
    "overlap_mean_cs": (_OVERLAP_UNITS, "mean overlap / mean radius, mean over the "
                                        "critical-state window"),
    "overlap_max_cs": (_OVERLAP_UNITS, "maximum overlap / mean radius, mean over the "
                                       "critical-state window"),
    "vol_strain_cs": ("1", "volumetric strain, mean over the critical-state window"),
    "fabric_dev_peak": ("1", "largest deviatoric fabric of the run"),
    "fabric_dev_peak_strain": ("1", "axial strain of the largest deviatoric fabric"),
    "overlap_max_peak": (_OVERLAP_UNITS, "largest maximum overlap / mean radius of the run"),
    "stress_ratio_peak": ("1", "largest stress ratio q/p' of the run"),
    "stress_ratio_peak_strain": ("1", "axial strain of the largest stress ratio"),
    "q_peak": ("Pa", "largest deviatoric stress of the run"),
    "G_sec_initial": ("Pa", "secant shear modulus (1/3) dq/deps_q at the first sample "
                            "after the start of shearing"),
    "G_sec_initial_strain": ("1", "triaxial shear strain of G_sec_initial"),
    "inertial_number_max": ("1", "largest inertial number during shearing"),
    "series_strain_step": ("1", "median axial-strain step between samples of the run's series"),
}

CS_SUMMARY_COLUMNS = (
    "run method contact shear_modulus confining_stress "
    "p_cs q_cs M_cs e_cs cs_reached window"
).split()

DEFAULT_GRID_POINTS = 1001


# --------------------------------------------------------------------------- #
# atomic output
# --------------------------------------------------------------------------- #
# --------------------------------------------------------------------------- #
# reading
# --------------------------------------------------------------------------- #
def read_series(path) -> pd.DataFrame:
    """Read a LAMMPS ``fix print ... title`` series into a DataFrame.

    The first non-blank line must be the ``# name name ...`` title. Extra
    columns are kept; a missing required column, a duplicated name, a row with
    the wrong number of fields, a non-numeric value or an empty series raise
    ``ValueError`` naming the file (and the column).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"series file not found: {path}") from None
    lines = text.splitlines()
    header = None
    body_start = 0
    for i, line in enumerate(lines):
        if line.strip():
            header = line
            body_start = i + 1
            break
    if header is None:
        raise ValueError(f"{path}: empty series file (no title line)")
    if not header.lstrip().startswith("#"):
        raise ValueError(
            f"{path}: first line must be the '# step time_s ...' title written by "
            f"fix print, got {header[:80]!r}"
        )
    names = header.lstrip()[1:].split()
    dups = sorted({n for n in names if names.count(n) > 1})
    if dups:
        raise ValueError(f"{path}: duplicated column name(s) in title: {', '.join(dups)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in names]
    if missing:
        raise ValueError(
            f"{path}: missing required column(s): {', '.join(missing)}"
        )
    rows = []
    for lineno, line in enumerate(lines[body_start:], start=body_start + 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        fields = s.split()
        if len(fields) != len(names):
            raise ValueError(
                f"{path}:{lineno}: {len(fields)} fields but the title names "
                f"{len(names)} columns"
            )
        rows.append(fields)
    if not rows:
        raise ValueError(f"{path}: series has a title but no data rows")
    try:
        # numpy parses LAMMPS' nan/-nan/inf as well; they are kept as NaN/inf.
        values = np.array(rows, dtype=float)
    except ValueError:
        values = None
    if values is None:  # find the offending value for a clear message
        for j, name in enumerate(names):
            for i, row in enumerate(rows):
                try:
                    float(row[j])
                except ValueError:
                    raise ValueError(
                        f"{path}: column {name!r} has non-numeric value {row[j]!r} "
                        f"(data row {i + 1})"
                    ) from None
    out = {}
    for j, name in enumerate(names):
        col = values[:, j]
        if name in ("step", "n_contacts", "n_particles") and np.isfinite(col).all() \
                and (col == np.round(col)).all():
            col = col.astype(np.int64)
        elif name == "step":
            raise ValueError(f"{path}: column 'step' has non-finite or non-integer values")
        out[name] = col
    return pd.DataFrame(out)


def _check_kind(path, name, value, kind):
    if kind == _STR:
        if not isinstance(value, str):
            raise ValueError(f"{path}: metadata field {name!r} must be a string, got {value!r}")
    elif kind == _NUM:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{path}: metadata field {name!r} must be a number, got {value!r}")
    elif kind == _INT:
        if isinstance(value, bool):
            return
        if not isinstance(value, numbers.Integral):
            if isinstance(value, float) and value.is_integer():
                return
            raise ValueError(f"{path}: metadata field {name!r} must be an integer, got {value!r}")


def read_metadata(path) -> dict:
    """Read and validate a run-metadata JSON file (see ``METADATA_FIELDS``).

    Extra fields are kept. ``crushing`` may be 0/1 or a boolean and is
    returned as int 0/1.
    """
    path = Path(path)
    try:
        meta = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"metadata file not found: {path}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: invalid JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: metadata must be a JSON object")
    missing = [k for k in METADATA_FIELDS if k not in meta]
    if missing:
        raise ValueError(f"{path}: missing metadata field(s): {', '.join(missing)}")
    for name, kind in METADATA_FIELDS.items():
        _check_kind(path, name, meta[name], kind)
    if meta["method"] not in METHODS:
        raise ValueError(
            f"{path}: metadata field 'method' must be one of {', '.join(METHODS)}, "
            f"got {meta['method']!r}"
        )
    if meta["contact"] not in CONTACTS:
        raise ValueError(
            f"{path}: metadata field 'contact' must be one of {', '.join(CONTACTS)}, "
            f"got {meta['contact']!r}"
        )
    if int(meta["crushing"]) not in (0, 1):
        raise ValueError(f"{path}: metadata field 'crushing' must be 0 or 1, got {meta['crushing']!r}")
    meta["crushing"] = int(meta["crushing"])
    for name in ("n_steps", "seed"):
        meta[name] = int(meta[name])
    for name in ("d50", "density"):
        if not (math.isfinite(meta[name]) and meta[name] > 0):
            raise ValueError(f"{path}: metadata field {name!r} must be > 0, got {meta[name]!r}")
    if not math.isfinite(meta["strain_rate"]):
        raise ValueError(
            f"{path}: metadata field 'strain_rate' must be finite, got {meta['strain_rate']!r}"
        )
    if not meta["run_id"]:
        raise ValueError(f"{path}: metadata field 'run_id' is empty")
    return meta


def _attr_value(value):
    """Convert a metadata value to something netCDF can store as an attribute."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (str, numbers.Integral, numbers.Real)):
        return value
    if value is None:
        return "null"
    if isinstance(value, (list, tuple)) and value and all(
        isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value
    ):
        return np.asarray(value)
    return json.dumps(value, sort_keys=True)


# --------------------------------------------------------------------------- #
# per-run file
# --------------------------------------------------------------------------- #
def write_run(
    series_path,
    meta_path,
    out_path,
    window: float = DEFAULT_WINDOW,
    rate_tol: float = DEFAULT_RATE_TOL,
    e_tol: float = DEFAULT_E_TOL,
) -> dict:
    """Write the per-run netCDF file; return the critical-state summary dict.

    If the series is too short for the critical-state window (e.g. an
    isotropic run) the file is still written, with NaN critical-state values,
    ``cs_reached = 0`` and the reason in the global attribute ``cs_status``
    (otherwise ``cs_status = "ok"``); a warning is issued.
    """
    from .timestep import inertial_number

    df = read_series(series_path)
    meta = read_metadata(meta_path)
    if "inertial_number" in df.columns:
        raise ValueError(
            f"{series_path}: column 'inertial_number' is computed by write_run and "
            f"must not be in the series"
        )

    p = df["p_eff"].to_numpy(dtype=float)
    inertial = np.asarray(
        inertial_number(meta["strain_rate"], meta["d50"], meta["density"], p), dtype=float
    )
    if inertial.shape != p.shape:
        raise ValueError(
            f"inertial_number returned shape {inertial.shape} for p_eff of shape {p.shape}"
        )

    try:
        cs = critical_state(
            df["axial_strain"], df["p_eff"], df["q"], df["void_ratio"],
            window=window, rate_tol=rate_tol, e_tol=e_tol,
        )
        status = "ok"
    except InsufficientDataError as exc:
        status = f"not determined: {exc}"
        warnings.warn(f"{series_path}: critical state {status}", stacklevel=2)
        cs = {key: math.nan for key in _CS_ATTRS.values()}
        cs.update(cs_reached=False, window=float(window), n_samples=0,
                  rate_tol=float(rate_tol), e_tol=float(e_tol))
    except ValueError as exc:
        raise ValueError(f"{series_path}: critical state: {exc}") from None

    step = df["step"].to_numpy()
    data_vars = {}
    for name in df.columns:
        if name in ("step", "axial_strain"):
            continue
        data_vars[name] = ("step", df[name].to_numpy())
    data_vars["inertial_number"] = ("step", inertial)
    ds = xr.Dataset(
        data_vars,
        coords={"step": step, "axial_strain": ("step", df["axial_strain"].to_numpy(dtype=float))},
    )
    for name in ds.variables:
        units, long_name = VARIABLE_ATTRS.get(
            name, ("unknown", f"{name} (extra column of the LAMMPS series)")
        )
        ds[name].attrs.update(units=units, long_name=long_name)

    attrs = {
        "title": f"DEM triaxial run {meta['run_id']}",
        "source_series": Path(series_path).name,
        "source_metadata": Path(meta_path).name,
        "created_by": f"demtriax.netcdf_io.write_run {__version__}",
        "creation_time": _now(),
    }
    for key, value in meta.items():
        attrs[key] = _attr_value(value)
    for attr, key in _CS_ATTRS.items():
        attrs[attr] = cs[key]
    attrs["cs_reached"] = int(bool(cs["cs_reached"]))
    attrs["cs_status"] = status
    ds.attrs = attrs

    with atomic_output(out_path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
    return cs


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


# --------------------------------------------------------------------------- #
# study file
# --------------------------------------------------------------------------- #
def _load_run(path):
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"run file not found: {path}")
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    for name in ["axial_strain", *STUDY_VARIABLES]:
        if name not in ds.variables:
            raise ValueError(f"{path}: missing variable {name!r}")
    needed = ["run_id", *(_RUN_COORDS), *(v[2] for v in _SUMMARY_VARS.values()), "final_strain"]
    missing = [a for a in needed if a not in ds.attrs]
    if missing:
        raise ValueError(f"{path}: missing global attribute(s): {', '.join(missing)}")
    x = ds["axial_strain"].to_numpy().astype(float)
    if x.size == 0:
        raise ValueError(f"{path}: empty series")
    if not np.isfinite(x).all():
        raise ValueError(f"{path}: variable 'axial_strain' has non-finite values")
    if (np.diff(x) < 0).any():
        i = int(np.flatnonzero(np.diff(x) < 0)[0])
        raise ValueError(
            f"{path}: variable 'axial_strain' decreases at sample {i + 1} "
            f"({x[i]:.6g} -> {x[i + 1]:.6g}); it must be non-decreasing"
        )
    return ds


def _interp_run(ds, grid):
    """Linear interpolation of each study variable onto ``grid``.

    NaN outside [first, last] axial strain of the run: no extrapolation.
    For repeated axial-strain values the last sample is used.
    """
    x = ds["axial_strain"].to_numpy().astype(float)
    keep = np.ones(x.size, dtype=bool)
    keep[:-1] = np.diff(x) > 0  # keep the last of each run of equal strains
    xk = x[keep]
    out = {}
    for name in (*STUDY_VARIABLES, *OPTIONAL_STUDY_VARIABLES):
        if name not in ds.variables:  # an optional series this run lacks
            out[name] = np.full(grid.size, np.nan)
            continue
        y = ds[name].to_numpy().astype(float)[keep]
        if xk.size == 1:
            vals = np.where(grid == xk[0], y[0], np.nan)
        else:
            vals = np.interp(grid, xk, y, left=np.nan, right=np.nan)
        out[name] = vals
    return out


def _nan_stat(fn, values):
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).any():
        return math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(fn(values))


def _run_statistics(ds) -> dict:
    """End-state means, peaks and the initial secant modulus of one run file.

    The end-state means are over the run's critical-state window, the samples
    with axial strain >= ``cs_strain_start`` (the window ``critical_state``
    used for p_cs, q_cs, e_cs); NaN when the run has no critical-state window.
    """
    from .critical_state import secant_shear_modulus, stress_ratio

    ea = ds["axial_strain"].to_numpy().astype(float)
    start = float(ds.attrs.get("cs_strain_start", math.nan))
    in_window = ea >= start if math.isfinite(start) else np.zeros(ea.size, dtype=bool)

    def series(name):
        return ds[name].to_numpy().astype(float)

    out = {}
    for name in ("coordination", "mech_coordination", "fabric_dev", "overlap_mean",
                 "overlap_max", "vol_strain"):
        out[f"{name}_cs"] = _nan_stat(np.nanmean, series(name)[in_window]) if in_window.any() \
            else math.nan

    def peak(values):
        if not np.isfinite(values).any():
            return math.nan, math.nan
        i = int(np.nanargmax(values))
        return float(values[i]), float(ea[i])

    out["fabric_dev_peak"], out["fabric_dev_peak_strain"] = peak(series("fabric_dev"))
    out["overlap_max_peak"] = _nan_stat(np.nanmax, series("overlap_max"))
    q, p = series("q"), series("p_eff")
    out["stress_ratio_peak"], out["stress_ratio_peak_strain"] = peak(
        np.asarray(stress_ratio(q, p), dtype=float))
    out["q_peak"] = _nan_stat(np.nanmax, q)
    eq = series("shear_strain")
    g = secant_shear_modulus(q, eq) if q.size else np.array([])
    ok = np.flatnonzero(np.isfinite(g))
    out["G_sec_initial"] = float(g[ok[0]]) if ok.size else math.nan
    out["G_sec_initial_strain"] = float(eq[ok[0]] - eq[0]) if ok.size else math.nan
    out["inertial_number_max"] = _nan_stat(np.nanmax, series("inertial_number"))
    steps = np.diff(ea)
    steps = steps[steps > 0]
    out["series_strain_step"] = float(np.median(steps)) if steps.size else math.nan
    return out


def _psd_of(ds, path):
    """(diameter [m], passing [%] (stage, point), stage strain) of a run file, or None."""
    present = [name for name in PSD_VARIABLES if name in ds.variables]
    if not present:
        return None
    if len(present) < len(PSD_VARIABLES):
        missing = sorted(set(PSD_VARIABLES) - set(present))
        raise ValueError(f"{path}: PSD variables incomplete: missing {', '.join(missing)}")
    d = ds["psd_diameter"]
    passing = ds["psd_passing"]
    stage = ds["psd_stage_strain"]
    if d.dims != ("psd_point",) or passing.dims != ("psd_stage", "psd_point") \
            or stage.dims != ("psd_stage",):
        raise ValueError(f"{path}: psd_diameter must be on (psd_point,), psd_passing on "
                         f"(psd_stage, psd_point) and psd_stage_strain on (psd_stage,)")
    return (d.to_numpy().astype(float), passing.to_numpy().astype(float),
            stage.to_numpy().astype(float))


def _csl_attrs(ds) -> dict:
    """The critical-state-line fit (``csl.study_csl``) of the gathered runs."""
    from .csl import study_csl

    return study_csl(ds["run"].values, ds["method"].values, ds["contact"].values,
                     ds["shear_modulus"].values, ds["crushing"].values, ds["p_cs"].values,
                     ds["q_cs"].values, ds["e_cs"].values, ds["cs_reached"].values)


def _unique_attr(values):
    vals = sorted({str(v) for v in values})
    if not vals:
        return "none"
    if len(vals) == 1:
        return vals[0]
    return "mixed: " + ", ".join(vals)


def gather(
    run_nc_paths,
    out_nc,
    out_csv,
    axial_grid_points: int = DEFAULT_GRID_POINTS,
    expected_runs=None,
    study_attrs=None,
    final_strain=None,
) -> xr.Dataset:
    """Build ``study.nc`` and ``cs_summary.csv`` from per-run netCDF files.

    Parameters
    ----------
    run_nc_paths : iterable of paths
        Per-run files written by ``write_run``. Every path given must exist.
    axial_grid_points : int
        Number of points of the common grid ``linspace(0, final_strain, N)``.
    expected_runs : list of str, optional
        Run ids the study asked for; those without a file are listed in the
        global attribute ``missing_runs`` (comma-separated, "" if none) and
        counted in ``n_missing_runs``. Ids present but not expected are listed
        in ``unexpected_runs``. Runs are ordered as in ``expected_runs``, then
        in input order.
    study_attrs : dict, optional
        Extra global attributes (override the computed ones).
    final_strain : float, optional
        End of the grid; default ``study_attrs['final_strain']`` if given, else
        the largest ``final_strain`` attribute of the runs.

    Returns the dataset written.
    """
    run_nc_paths = [Path(p) for p in run_nc_paths]
    study_attrs = dict(study_attrs or {})
    if int(axial_grid_points) < 2:
        raise ValueError(f"axial_grid_points must be >= 2, got {axial_grid_points!r}")

    runs = {}
    for path in run_nc_paths:
        ds = _load_run(path)
        rid = str(ds.attrs["run_id"])
        if rid in runs:
            raise ValueError(f"run id {rid!r} appears in both {runs[rid][0]} and {path}")
        runs[rid] = (path, ds)

    expected = [str(r) for r in expected_runs] if expected_runs is not None else None
    if expected is not None:
        dup = sorted({r for r in expected if expected.count(r) > 1})
        if dup:
            raise ValueError(f"expected_runs lists run id(s) more than once: {', '.join(dup)}")
        order = [r for r in expected if r in runs] + [r for r in runs if r not in expected]
        missing = [r for r in expected if r not in runs]
        unexpected = [r for r in runs if r not in expected]
    else:
        order, missing, unexpected = list(runs), [], []

    if final_strain is None:
        final_strain = study_attrs.get("final_strain")
    if final_strain is None:
        if not runs:
            raise ValueError(
                "gather: no run files and no final_strain given: cannot build the axial-strain grid"
            )
        final_strain = max(float(ds.attrs["final_strain"]) for _, ds in runs.values())
    final_strain = float(final_strain)
    if not (math.isfinite(final_strain) and final_strain > 0):
        raise ValueError(f"gather: final_strain must be > 0, got {final_strain!r}")
    grid = np.linspace(0.0, final_strain, int(axial_grid_points))

    n = len(order)
    series_names = (*STUDY_VARIABLES, *OPTIONAL_STUDY_VARIABLES)
    data = {name: np.full((n, grid.size), np.nan) for name in series_names}
    for i, rid in enumerate(order):
        for name, vals in _interp_run(runs[rid][1], grid).items():
            data[name][i] = vals
    stats = [_run_statistics(runs[r][1]) for r in order]

    def per_run(attr, dtype):
        return np.array([runs[r][1].attrs[attr] for r in order], dtype=dtype)

    coords = {
        "run": ("run", np.array(order, dtype=str)),
        "axial_strain": ("axial_strain", grid),
        "method": ("run", per_run("method", str)),
        "contact": ("run", per_run("contact", str)),
        "shear_modulus": ("run", per_run("shear_modulus", float)),
        "confining_stress": ("run", per_run("confining_stress", float)),
        "crushing": ("run", per_run("crushing", np.int8)),
    }
    data_vars = {name: (("run", "axial_strain"), data[name]) for name in series_names}
    for name, (_, _, attr) in _SUMMARY_VARS.items():
        dtype = {"cs_reached": np.int8, "n_steps": np.int64}.get(name, float)
        data_vars[name] = ("run", per_run(attr, dtype))
    for attr, (name, _, _) in _RUN_SAMPLE.items():
        data_vars[name] = ("run", np.array([float(runs[r][1].attrs.get(attr, math.nan))
                                            for r in order], dtype=float))
    for name in _RUN_STATS:
        data_vars[name] = ("run", np.array([st[name] for st in stats], dtype=float))
    psds = {r: _psd_of(runs[r][1], runs[r][0]) for r in order}
    if any(v is not None for v in psds.values()):
        n_pt = max(v[0].size for v in psds.values() if v is not None)
        n_st = max(v[2].size for v in psds.values() if v is not None)
        diam = np.full((n, n_pt), np.nan)
        passing = np.full((n, n_st, n_pt), np.nan)
        stage = np.full((n, n_st), np.nan)
        for i, r in enumerate(order):
            if psds[r] is None:
                continue
            d, pp, st = psds[r]
            diam[i, :d.size] = d
            passing[i, :st.size, :d.size] = pp
            stage[i, :st.size] = st
        data_vars["psd_diameter"] = (("run", "psd_point"), diam)
        data_vars["psd_passing"] = (("run", "psd_stage", "psd_point"), passing)
        data_vars["psd_stage_strain"] = (("run", "psd_stage"), stage)
    for name in _RUN_PROVENANCE:
        present = [r for r in order if name in runs[r][1].attrs]
        if len(present) == n:
            data_vars[name] = ("run", per_run(name, np.int64 if name in ("seed", "ranks") else str))
    out = xr.Dataset(data_vars, coords=coords)

    out["axial_strain"].attrs.update(
        units="1", long_name="axial strain (logarithmic, compression positive), common grid"
    )
    out["run"].attrs.update(units="1", long_name="run id")
    for name, (units, long_name) in _RUN_COORDS.items():
        out[name].attrs.update(units=units, long_name=long_name)
    for name in (*series_names, *(v for v in PSD_VARIABLES if v in out)):
        units, long_name = VARIABLE_ATTRS[name]
        out[name].attrs.update(units=units, long_name=long_name)
    for name, (units, long_name, _) in _SUMMARY_VARS.items():
        out[name].attrs.update(units=units, long_name=long_name)
    for name, units, long_name in _RUN_SAMPLE.values():
        out[name].attrs.update(units=units, long_name=long_name)
    for name, (units, long_name) in _RUN_STATS.items():
        out[name].attrs.update(units=units, long_name=long_name)
    for name in _RUN_PROVENANCE:
        if name in out:
            out[name].attrs.update(units="1", long_name=f"{name} of the run")

    prov = lambda key: _unique_attr(runs[r][1].attrs.get(key, "unknown") for r in order)  # noqa: E731
    attrs = {
        "title": "DEM undrained triaxial parameter study",
        "study": prov("study"),
        "package_version": __version__,
        "runs_package_version": prov("package_version"),
        "lammps_version": prov("lammps_version"),
        "git_commit": prov("git_commit"),
        "creation_time": _now(),
        "created_by": f"demtriax.netcdf_io.gather {__version__}",
        "final_strain": final_strain,
        "axial_grid_points": int(axial_grid_points),
        "n_runs": n,
        "missing_runs": ",".join(missing),
        "n_missing_runs": len(missing),
        "unexpected_runs": ",".join(unexpected),
        "reproducibility": REPRODUCIBILITY,
        "interpolation": "linear in axial strain; NaN outside each run's strain range (no extrapolation)",
    }
    attrs.update(_csl_attrs(out))
    for key, value in study_attrs.items():
        attrs[key] = _attr_value(value)
    out.attrs = attrs

    summary = pd.DataFrame(
        {
            "run": order,
            "method": coords["method"][1],
            "contact": coords["contact"][1],
            "shear_modulus": coords["shear_modulus"][1],
            "confining_stress": coords["confining_stress"][1],
            "p_cs": out["p_cs"].to_numpy(),
            "q_cs": out["q_cs"].to_numpy(),
            "M_cs": out["M_cs"].to_numpy(),
            "e_cs": out["e_cs"].to_numpy(),
            "cs_reached": out["cs_reached"].to_numpy().astype(int),
            "window": out["cs_window"].to_numpy(),
        },
        columns=CS_SUMMARY_COLUMNS,
    )

    with atomic_output(out_nc) as tmp_nc:
        out.to_netcdf(tmp_nc, engine="netcdf4", format="NETCDF4")
        with atomic_output(out_csv) as tmp_csv:
            summary.to_csv(tmp_csv, index=False)
    return out


# --------------------------------------------------------------------------- #
# CLI
# --------------------------------------------------------------------------- #
def _parse_attr(text):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--attr expects KEY=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    return key, value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m demtriax.netcdf_io",
        description="Per-run and per-study netCDF files of DEM triaxial tests.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p_run = sub.add_parser("run", help="convert one LAMMPS series + metadata to netCDF")
    p_run.add_argument("series", help="LAMMPS fix-print series file")
    p_run.add_argument("meta", help="run metadata JSON file")
    p_run.add_argument("out", help="output netCDF file")
    p_run.add_argument("--window", type=float, default=DEFAULT_WINDOW,
                       help="critical-state window in axial strain (default %(default)s)")
    p_run.add_argument("--rate-tol", type=float, default=DEFAULT_RATE_TOL,
                       help="relative change of q, p' allowed across the window (default %(default)s)")
    p_run.add_argument("--e-tol", type=float, default=DEFAULT_E_TOL,
                       help="absolute change of e allowed across the window (default %(default)s)")

    p_g = sub.add_parser(
        "gather",
        help="combine per-run netCDF files into study.nc and cs_summary.csv",
        description="Put RUN_NC files after '--' (or before the options) when using --expected.",
    )
    p_g.add_argument("runs", nargs="*", metavar="RUN_NC", help="per-run netCDF files")
    p_g.add_argument("--out", required=True, help="output study netCDF file")
    p_g.add_argument("--csv", required=True, help="output critical-state summary CSV")
    p_g.add_argument("--expected", nargs="+", action="extend", default=None, metavar="ID",
                     help="run ids the study asked for (missing ones are recorded)")
    p_g.add_argument("--grid-points", type=int, default=DEFAULT_GRID_POINTS,
                     help="points of the common axial-strain grid (default %(default)s)")
    p_g.add_argument("--final-strain", type=float, default=None,
                     help="end of the grid (default: largest final_strain of the runs)")
    p_g.add_argument("--attr", type=_parse_attr, action="append", default=[],
                     metavar="KEY=VALUE", help="extra global attribute (repeatable)")

    args = parser.parse_args(argv)
    if args.command == "run":
        cs = write_run(args.series, args.meta, args.out,
                       window=args.window, rate_tol=args.rate_tol, e_tol=args.e_tol)
        print(f"{args.out}: cs_reached={bool(cs['cs_reached'])} "
              f"p_cs={cs['p_cs']:.6g} q_cs={cs['q_cs']:.6g} M_cs={cs['M_cs']:.6g} e_cs={cs['e_cs']:.6g}")
    else:
        swallowed = [e for e in (args.expected or []) if e.endswith(".nc") or os.path.isfile(e)]
        if swallowed:
            p_g.error(
                f"--expected took file name(s) {', '.join(swallowed)}: put RUN_NC files "
                f"before --expected or after '--'"
            )
        ds = gather(args.runs, args.out, args.csv, axial_grid_points=args.grid_points,
                    expected_runs=args.expected, study_attrs=dict(args.attr),
                    final_strain=args.final_strain)
        print(f"{args.out}: {ds.sizes['run']} run(s); missing: {ds.attrs['missing_runs'] or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
