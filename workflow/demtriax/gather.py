"""study.nc and cs_summary.csv from a study's run files (the data contract).

`gather(run files, out_nc, out_csv, expected_runs, study_attrs)` puts every run on a
common axial-strain grid (linear interpolation, NaN outside a run's strain range),
copies each run's measures (demtriax.measures, stored in its run file) and sample
record, lists missing runs, and fits the critical-state line (demtriax.csl).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from . import __version__, registry, series
from .files import atomic_output
from .measures import MEASURES
from .runfile import INERTIAL_NUMBER, PSD_VARIABLES, attr_value, load_run, now

# series of study.nc on (run, axial_strain): the data contract, then those of the BM path
STUDY_SERIES = ("p_eff q excess_pore_pressure void_ratio vol_strain shear_strain coordination "
                "mech_coordination fabric_dev overlap_mean overlap_max n_particles "
                "inertial_number").split()
OPTIONAL_SERIES = ("fluid_pressure_abs fluid_bulk_modulus bm_stored_strain bm_cap_active "
                   "pore_volume").split()
RUN_COORDS = {
    "method": ("1", "stress path (" + "|".join(registry.PATHS) + ")"),
    "contact": ("1", "contact law (" + "|".join(registry.CONTACTS) + ")"),
    "shear_modulus": ("Pa", "particle shear modulus G"),
    "confining_stress": ("Pa", "confining stress sigma'_0 (or the path's target)"),
    "crushing": ("1", "particle crushing enabled (1) or not (0)"),
}
# per-run values from the run's metadata: attribute -> (name in study.nc, units, long name)
RUN_RECORD = {
    "wall_time_s": ("wall_time_s", "s", "wall-clock time of the LAMMPS run"),
    "n_steps": ("n_steps", "1", "number of LAMMPS time steps of shearing"),
    "timestep_s": ("timestep_s", "s", "DEM time step"),
    "cs_window": ("cs_window", "1", "final axial-strain window of the critical-state means"),
    "n_particles": ("sample_n_particles", "1", "number of particles of the prepared sample"),
    "d_min": ("sample_d_min", "m", "smallest particle diameter of the sample"),
    "d_max": ("sample_d_max", "m", "largest particle diameter of the sample"),
    "d50": ("sample_d50", "m", "median particle diameter D50 of the sample"),
    "strain_rate": ("strain_rate", "1/s", "axial strain rate of shearing"),
    "cpu_time_s": ("cpu_time_s", "s", "CPU time (user + system, all ranks) of the LAMMPS run"),
    "predicted_cpu_time_s": ("predicted_cpu_time_s", "s", "the cost model's CPU time "
                             "(core-seconds) for the steps the run took (demtriax.cost)"),
    "stopped_at_cs": ("stopped_at_cs", "1", "the run ended at critical state (1) before its "
                                            "final strain, or not (0)"),
}
RUN_PROVENANCE = ("seed", "settings_digest", "lammps_version", "package_version", "git_commit",
                  "ranks", "cpu_model")
# what a run's numbers can be compared with (README "Reproducibility")
REPRODUCIBILITY = ("bit-identical for the same config, seed, rank count, CPU and build; on "
                   "another CPU or rank count a run diverges by chaos and agrees only "
                   "statistically, as ensembles (README \"Reproducibility\")")
CS_SUMMARY_COLUMNS = ("run method contact shear_modulus confining_stress p_cs q_cs M_cs e_cs "
                      "cs_reached window").split()
DEFAULT_GRID_POINTS = 1001


def _units(name: str) -> tuple[str, str]:
    if name == "inertial_number":
        return INERTIAL_NUMBER
    return series.units(name), series.long_name(name)


def interpolate(ds: xr.Dataset, grid: np.ndarray) -> dict:
    """Each study series of a run on `grid`, linear in axial strain; NaN outside the run's
    strain range (no extrapolation); of repeated strains the last output counts."""
    x = ds["axial_strain"].to_numpy().astype(float)
    keep = np.ones(x.size, dtype=bool)
    keep[:-1] = np.diff(x) > 0
    xk = x[keep]
    out = {}
    for name in (*STUDY_SERIES, *OPTIONAL_SERIES):
        if name not in ds.variables:           # an optional series this run lacks
            out[name] = np.full(grid.size, np.nan)
            continue
        y = ds[name].to_numpy().astype(float)[keep]
        out[name] = (np.where(grid == xk[0], y[0], np.nan) if xk.size == 1
                     else np.interp(grid, xk, y, left=np.nan, right=np.nan))
    return out


def _psd_of(ds, path):
    present = [name for name in PSD_VARIABLES if name in ds.variables]
    if not present:
        return None
    if len(present) < len(PSD_VARIABLES):
        missing = sorted(set(PSD_VARIABLES) - set(present))
        raise ValueError(f"{path}: PSD variables incomplete: missing {', '.join(missing)}")
    return tuple(ds[name].to_numpy().astype(float) for name in PSD_VARIABLES)


def _unique(values) -> str:
    vals = sorted({str(v) for v in values})
    if not vals:
        return "none"
    return vals[0] if len(vals) == 1 else "mixed: " + ", ".join(vals)


def _csl_attrs(ds) -> dict:
    from .csl import study_csl  # noqa: PLC0415

    return study_csl(ds["run"].values, ds["method"].values, ds["contact"].values,
                     ds["shear_modulus"].values, ds["crushing"].values, ds["p_cs"].values,
                     ds["q_cs"].values, ds["e_cs"].values, ds["cs_reached"].values)


def gather(run_nc_paths, out_nc, out_csv, axial_grid_points: int = DEFAULT_GRID_POINTS,
           expected_runs=None, study_attrs=None, final_strain=None) -> xr.Dataset:
    """Build study.nc and cs_summary.csv from run files; returns the dataset written.

    expected_runs: the run ids the study asked for; those without a file are listed in
    the attribute `missing_runs`, runs present but not asked for in `unexpected_runs`.
    Runs are ordered as in expected_runs.  The grid ends at final_strain (default
    study_attrs["final_strain"], else the runs' largest).
    """
    study_attrs = dict(study_attrs or {})
    if int(axial_grid_points) < 2:
        raise ValueError(f"axial_grid_points must be >= 2, got {axial_grid_points!r}")
    runs = {}
    for path in map(Path, run_nc_paths):
        ds = load_run(path)
        rid = str(ds.attrs["run_id"])
        if rid in runs:
            raise ValueError(f"run id {rid!r} appears in both {runs[rid][0]} and {path}")
        runs[rid] = (path, ds)
    if expected_runs is not None:
        expected = [str(r) for r in expected_runs]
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
            raise ValueError("gather: no run files and no final_strain given: cannot build the "
                             "axial-strain grid")
        final_strain = max(float(ds.attrs["final_strain"]) for _, ds in runs.values())
    final_strain = float(final_strain)
    if not (math.isfinite(final_strain) and final_strain > 0):
        raise ValueError(f"gather: final_strain must be > 0, got {final_strain!r}")
    grid = np.linspace(0.0, final_strain, int(axial_grid_points))

    n = len(order)
    names = (*STUDY_SERIES, *OPTIONAL_SERIES)
    data = {name: np.full((n, grid.size), np.nan) for name in names}
    for i, rid in enumerate(order):
        for name, vals in interpolate(runs[rid][1], grid).items():
            data[name][i] = vals

    def attr(key, dtype=float, default=math.nan):
        return np.array([runs[r][1].attrs.get(key, default) for r in order], dtype=dtype)

    coords = {
        "run": ("run", np.array(order, dtype=str)),
        "axial_strain": ("axial_strain", grid),
        "method": ("run", attr("method", str)),
        "contact": ("run", attr("contact", str)),
        "shear_modulus": ("run", attr("shear_modulus")),
        "confining_stress": ("run", attr("confining_stress")),
        "crushing": ("run", attr("crushing", np.int8)),
    }
    data_vars = {name: (("run", "axial_strain"), data[name]) for name in names}
    for name in MEASURES:
        dtype = np.int8 if name == "cs_reached" else (np.int64 if name == "cs_n_samples"
                                                      else float)
        data_vars[name] = ("run", attr(name, dtype))
    for key, (name, _, _) in RUN_RECORD.items():
        data_vars[name] = ("run", attr(key, np.int64 if key == "n_steps" else float))
    psds = {r: _psd_of(runs[r][1], runs[r][0]) for r in order}
    if any(v is not None for v in psds.values()):
        n_pt = max(v[0].size for v in psds.values() if v is not None)
        n_st = max(v[2].size for v in psds.values() if v is not None)
        diam, stage = np.full((n, n_pt), np.nan), np.full((n, n_st), np.nan)
        passing = np.full((n, n_st, n_pt), np.nan)
        for i, r in enumerate(order):
            if psds[r] is not None:
                d, pp, st = psds[r]
                diam[i, :d.size], passing[i, :st.size, :d.size], stage[i, :st.size] = d, pp, st
        data_vars["psd_diameter"] = (("run", "psd_point"), diam)
        data_vars["psd_passing"] = (("run", "psd_stage", "psd_point"), passing)
        data_vars["psd_stage_strain"] = (("run", "psd_stage"), stage)
    for name in RUN_PROVENANCE:
        if all(name in runs[r][1].attrs for r in order):
            data_vars[name] = ("run", attr(name, np.int64 if name in ("seed", "ranks") else str))
    out = xr.Dataset(data_vars, coords=coords)

    out["axial_strain"].attrs.update(
        units="1", long_name="axial strain (logarithmic, compression positive), common grid")
    out["run"].attrs.update(units="1", long_name="run id")
    for name, (units, long) in RUN_COORDS.items():
        out[name].attrs.update(units=units, long_name=long)
    for name in names:
        units, long = _units(name)
        out[name].attrs.update(units=units, long_name=long)
    for name, (units, long) in PSD_VARIABLES.items():
        if name in out:
            out[name].attrs.update(units=units, long_name=long)
    for name, (units, long) in MEASURES.items():
        out[name].attrs.update(units=units, long_name=long)
    for name, units, long in RUN_RECORD.values():
        out[name].attrs.update(units=units, long_name=long)
    for name in RUN_PROVENANCE:
        if name in out:
            out[name].attrs.update(units="1", long_name=f"{name} of the run")

    def prov(key):
        return _unique(runs[r][1].attrs.get(key, "unknown") for r in order)

    attrs = {
        "title": "DEM undrained triaxial parameter study",
        "study": prov("study"),
        "package_version": __version__,
        "runs_package_version": prov("package_version"),
        "lammps_version": prov("lammps_version"),
        "git_commit": prov("git_commit"),
        "creation_time": now(),
        "created_by": f"demtriax.gather {__version__}",
        "final_strain": final_strain,
        "axial_grid_points": int(axial_grid_points),
        "n_runs": n,
        "missing_runs": ",".join(missing),
        "n_missing_runs": len(missing),
        "unexpected_runs": ",".join(unexpected),
        "reproducibility": REPRODUCIBILITY,
        "interpolation": "linear in axial strain; NaN outside each run's strain range "
                         "(no extrapolation)",
    }
    attrs.update(_csl_attrs(out))
    for key, value in study_attrs.items():
        attrs[key] = attr_value(value)
    out.attrs = attrs

    summary = pd.DataFrame({
        "run": order, "method": coords["method"][1], "contact": coords["contact"][1],
        "shear_modulus": coords["shear_modulus"][1],
        "confining_stress": coords["confining_stress"][1],
        "p_cs": out["p_cs"].to_numpy(), "q_cs": out["q_cs"].to_numpy(),
        "M_cs": out["M_cs"].to_numpy(), "e_cs": out["e_cs"].to_numpy(),
        "cs_reached": out["cs_reached"].to_numpy().astype(int),
        "window": out["cs_window"].to_numpy()}, columns=CS_SUMMARY_COLUMNS)
    with atomic_output(out_nc) as tmp_nc:
        out.to_netcdf(tmp_nc, engine="netcdf4", format="NETCDF4")
        with atomic_output(out_csv) as tmp_csv:
            summary.to_csv(tmp_csv, index=False)
    return out
