"""study.nc, cs_summary.csv and ensemble_summary.csv from a study's run files.

`gather(...)` puts every run of every replicate on a common axial-strain grid (linear
interpolation, NaN outside a run's strain range), copies each run's measures
(demtriax.data.measures, stored in its run file) and start state, and adds per run the
ensemble statistics of its scalars across replicates (mean, standard error, 95 %
Student-t interval), the paired ratios between runs that differ in one thing
(demtriax.data.pairs), taken per replicate and then summarised, and the critical-state-line
fit through every replicate's end states (demtriax.data.csl).

The data contract: dimensions `run`, `replicate` (0 .. K-1) and `axial_strain`; series on
(run, replicate, axial_strain); per-run scalars on (run, replicate); their ensemble
statistics on (run) as `<name>_mean`, `_se`, `_ci_low`, `_ci_high`, `_n`; `seed` on
(replicate); the pairs on dimension `pair` (coordinates `pair_kind`, `numerator`,
`denominator`) with `ratio_<quantity>` on (pair, replicate) and its statistics on (pair).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from demtriax.core.files import atomic_output
from demtriax.core.version import __version__
from demtriax.data import cyclic, pairs, series
from demtriax.data.measures import MEASURES
from demtriax.data.results import RUN_COORD_DEFAULTS, RUN_COORDS
from demtriax.data.runfile import (
    INERTIAL_NUMBER,
    PSD_VARIABLES,
    attr_value,
    check_run,
    now,
    open_run,
)
from demtriax.data.stats import DEFAULT_CONFIDENCE, mean_ci
from demtriax.physics import distributions as dist
from demtriax.plan.study import CYCLIC_PREFIX

# series of study.nc: the data contract, then those of the BM path
STUDY_SERIES = ("p_eff q excess_pore_pressure void_ratio vol_strain shear_strain coordination "
                "mech_coordination fabric_dev overlap_mean overlap_max n_particles "
                "inertial_number").split()
# (NaN where a run's file lacks them: the BM series outside BM runs, the rate and time-step
# series in run files written before they were recorded)
OPTIONAL_SERIES = ("fluid_pressure_abs fluid_bulk_modulus bm_stored_strain bm_bound_active "
                   "pore_volume bm_bound_active_share bm_air_volume bm_dilatancy_bound "
                   "bm_air_bound_share axial_strain_rate dt_s particle_step_min_s").split()
# per-run values from the run's metadata: attribute -> (name in study.nc, units, long name)
RUN_RECORD = {
    "e0": ("e0", "1", "void ratio at the start of shearing (the stationary prepared state)"),
    "Z0": ("Z0", "1", "coordination number at the start of shearing"),
    "consolidation_steps": ("consolidation_steps", "1",
                            "time steps of compression to the start state (preparation and "
                            "the run's own consolidation)"),
    "preparation_steps": ("preparation_steps", "1",
                          "time steps of the preparation the run starts from (its preload "
                          "included)"),
    "preparation_cpu_time_s": ("preparation_cpu_time_s", "s",
                               "CPU time (user + system, all ranks) of the preparation the run "
                               "starts from (shared by the runs of its contact law and G)"),
    "preload_ratio": ("preload_ratio", "1", "the preload k of the preparation the run starts "
                                            "from (preparation.preload_ratio, or what auto "
                                            "gave; 1: no preload)"),
    "crush_events_total": ("crush_events_total", "1", "crushing runs: crushing events in all"),
    "crush_fines_total": ("crush_fines_total", "1", "crushing runs: fines inserted in all"),
    "crush_n_ratio_15pct": ("crush_n_ratio_15pct", "1", "crushing runs: particle count at 15 % "
                                                        "axial strain over the count at the start"),
    "crush_n_ratio_end": ("crush_n_ratio_end", "1", "crushing runs: particle count at the end "
                                                    "over the count at the start"),
    "crush_solid_volume_error": ("crush_solid_volume_error", "1",
                                 "crushing runs: largest relative error of the solid volume "
                                 "V_s + pool along the run (conserved; the mass's is the same)"),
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
                             "(core-seconds) for the steps the run took (demtriax.plan.cost)"),
    "stopped_at_cs": ("stopped_at_cs", "1", "the run ended at critical state (1) before its "
                                            "final strain, or not (0)"),
    "bm_air_criterion": ("bm_air_criterion", "1", "BM runs: the air-volume criterion on (1) or "
                                                  "off (0); NaN on other paths"),
    "bm_dilatancy_bound": ("bm_max_dilatancy_rate", "1", "BM runs: the bound D on |d eps_v / "
                                                      "d eps_a| per step, as configured"),
}
AT_COMPARE = ("p_eff_at_15pct", "Pa", "p' at 15 % axial strain (NaN if the run ends before)")
RUN_PROVENANCE = ("settings_digest", "lammps_version", "package_version", "git_commit",
                  "ranks", "threads", "cpu_model")
# the scalars whose ensemble statistics study.nc carries
ENSEMBLE = ("p_cs", "q_cs", "M_cs", "e_cs", "cs_reached", "e0", "Z0", "consolidation_steps",
            "G_sec_initial", "q_peak", "stress_ratio_peak", "coordination_cs",
            "mech_coordination_cs", "fabric_dev_cs", "fabric_dev_peak", "overlap_mean_cs",
            "overlap_max_peak", "vol_strain_cs", "p_eff_at_15pct", "strain_end",
            "inertial_number_max", "cpu_time_s", "n_steps", "vol_strain_end",
            "vol_strain_max_abs", "bm_air_fraction", "bm_air_used", "bm_beyond_air",
            "bm_bound_active_fraction", "bm_air_bound_fraction", "crush_n_ratio_15pct",
            "crush_n_ratio_end", "crush_events_total", "crush_solid_volume_error")
STAT_SUFFIXES = {"mean": "ensemble mean of", "se": "standard error of the mean of",
                 "ci_low": "lower end of the 95 % Student-t interval of the mean of",
                 "ci_high": "upper end of the 95 % Student-t interval of the mean of",
                 "n": "number of replicates with a value of"}
# what a run's numbers can be compared with (docs/workflow.md "Reproducibility")
REPRODUCIBILITY = ("bit-identical for the same config, seed, rank count, CPU and build; on "
                   "another CPU or rank count a run diverges by chaos and agrees only "
                   "statistically, as ensembles (docs/workflow.md \"Reproducibility\")")
CS_SUMMARY_COLUMNS = ("run replicate seed stress_path contact shear_modulus confining_stress e0 Z0 "
                      "consolidation_steps p_cs q_cs M_cs e_cs cs_reached window strain_end "
                      "stopped_at_cs").split()
DEFAULT_GRID_POINTS = 1001
# counts: on the grid the value of the last output at or before the strain (a count is
# not interpolated into fractions), stored as integers with FILL_COUNT where absent
COUNT_SERIES = ("n_particles",)
COUNT_SCALARS = ("sample_n_particles", "n_steps", "consolidation_steps", "preparation_steps")
FILL_COUNT = -1
# the contact histograms' counts (demtriax.physics.distributions), stored the same way
DIST_COUNTS = ("dist_n_contacts", "overlap_count", "overlap_count_below", "overlap_count_above",
               "normal_count")
# 0/1 variables (CF flags): name -> meanings of 0 and 1
FLAGS = {
    "crushing": "no_crushing crushing",
    "cs_reached": "critical_state_not_reached critical_state_reached",
    "stopped_at_cs": "ran_to_final_strain stopped_at_critical_state",
    "bm_air_criterion": "air_criterion_off air_criterion_on",
}
CONVENTIONS = "CF-1.10"
REFERENCES = ("Keishing, J. and Hanley, K. J. (2020). Improving constant-volume simulations "
              "of undrained behaviour in DEM. Acta Geotechnica 15, 2545-2558.")


def _units(name: str) -> tuple[str, str]:
    if name == "inertial_number":
        return INERTIAL_NUMBER
    return series.units(name), series.long_name(name)


def interpolate(ds: xr.Dataset, grid: np.ndarray) -> dict:
    """Each study series of a run on `grid`, linear in axial strain (a count of
    COUNT_SERIES: the last output's value); NaN outside the run's strain range (no
    extrapolation); of repeated strains the last output counts."""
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
        if name in COUNT_SERIES:         # the last output at or before each grid strain
            at = np.searchsorted(xk, grid, side="right") - 1
            inside = (at >= 0) & (grid <= xk[-1])
            out[name] = np.where(inside, y[np.clip(at, 0, None)], np.nan)
        else:
            out[name] = (np.where(grid == xk[0], y[0], np.nan) if xk.size == 1
                         else np.interp(grid, xk, y, left=np.nan, right=np.nan))
    return out


def _at_strain(ds: xr.Dataset, name: str, strain: float) -> float:
    x = ds["axial_strain"].to_numpy().astype(float)
    y = ds[name].to_numpy().astype(float)
    ok = np.isfinite(y)
    if not ok.any() or strain < x[ok][0] or strain > x[ok][-1] + 1e-12:
        return math.nan
    return float(np.interp(strain, x[ok], y[ok]))


# the PSD of a crushing run file (runfile.PSD_VARIABLES): the passing by mass is in run
# files from the events' format on; an older one has NaN there
PSD_REQUIRED = ("psd_diameter", "psd_passing", "psd_stage_strain")


def _psd_of(ds, path):
    """(diameters, passing by number, passing by mass, stage strains) of a run file, or
    None for a run without crushing."""
    present = [name for name in PSD_REQUIRED if name in ds.variables]
    if not present:
        return None
    if len(present) < len(PSD_REQUIRED):
        missing = sorted(set(PSD_REQUIRED) - set(present))
        raise ValueError(f"{path}: PSD variables incomplete: missing {', '.join(missing)}")
    d, pp, st = (ds[name].to_numpy().astype(float) for name in PSD_REQUIRED)
    pm = (ds["psd_passing_mass"].to_numpy().astype(float) if "psd_passing_mass" in ds.variables
          else np.full_like(pp, np.nan))
    return d, pp, pm, st


def _unique(values) -> str:
    vals = sorted({str(v) for v in values})
    if not vals:
        return "none"
    return vals[0] if len(vals) == 1 else "mixed: " + ", ".join(vals)


def _ensemble_vars(values: np.ndarray, name: str, dim: str, confidence: float) -> dict:
    """name_mean, _se, _ci_low, _ci_high, _n on `dim` from values on (dim, replicate)."""
    stats = [mean_ci(row, confidence) for row in values]
    out = {}
    for suffix in STAT_SUFFIXES:
        col = np.array([st["n" if suffix == "n" else suffix] for st in stats],
                       dtype=np.int64 if suffix == "n" else float)
        out[f"{name}_{suffix}"] = (dim, col)
    return out


def _csl_attrs(ds: xr.Dataset) -> dict:
    """The critical-state-line fit through every replicate's end state, its intervals over
    the replicates' own fits."""
    from demtriax.data.csl import rolling_csl, study_csl  # noqa: PLC0415

    if ds.sizes["run"] == 0:
        return study_csl([], [], [], [], [], [], [], [], [])
    stack = ds[["p_cs", "q_cs", "e_cs", "cs_reached"]].stack(end_state=("run", "replicate"))
    runs = [str(r) for r in stack["run"].values]
    reps = [int(k) for k in stack["replicate"].values]
    coord = {name: ds[name].sel(run=runs).values for name in RUN_COORDS}
    args = (coord["stress_path"], coord["contact"], coord["shear_modulus"], coord["crushing"])
    ends = (stack["p_cs"].values, stack["q_cs"].values, stack["e_cs"].values)
    return {**study_csl([f"{r}/r{k}" for r, k in zip(runs, reps)], *args, *ends,
                        stack["cs_reached"].values, replicate=reps,
                        rolling_friction=coord["rolling_friction"]),
            **rolling_csl(*args, coord["rolling_friction"], *ends, stack["cs_reached"].values,
                          reps)}


def small_strain_outputs(run: xr.Dataset) -> list[float]:
    """The small-strain output strains a run file records (none in older run files)."""
    value = run.attrs.get("small_strain_outputs", "[]")
    if isinstance(value, str):
        value = json.loads(value)
    return [float(e) for e in np.atleast_1d(value)]


# the contact histograms of a run file (demtriax.physics.distributions), on dist_strain
DIST_NAMES = ("dist_strain_reached", "dist_n_contacts", "overlap_count_below",
              "overlap_count_above", "overlap_count", "normal_count")


def _on_study_axes(ds: xr.Dataset, path: Path, grid: np.ndarray) -> xr.Dataset:
    """One run file on the study's axes, as _stacked stacks it with the others: its series on
    the axial-strain grid, its measures and record, p' at the compared strain, its PSD (a
    crushing run: on integer psd_stage and psd_point, dropped once stacked) and its contact
    histograms (a count of FILL_COUNT, none, as NaN); every value a float."""
    out = xr.Dataset({name: ("axial_strain", v) for name, v in interpolate(ds, grid).items()},
                     coords={"axial_strain": grid})
    for name in MEASURES:
        out[name] = np.float64(ds.attrs[name])
    for key, (name, _, _) in RUN_RECORD.items():
        out[name] = np.float64(ds.attrs.get(key, math.nan))
    out[AT_COMPARE[0]] = np.float64(_at_strain(ds, "p_eff", pairs.COMPARE_STRAIN))
    psd = _psd_of(ds, path)
    if psd is not None:
        d, pp, pm, st = psd
        out = out.assign(psd_diameter=("psd_point", d),
                         psd_passing=(("psd_stage", "psd_point"), pp),
                         psd_passing_mass=(("psd_stage", "psd_point"), pm),
                         psd_stage_strain=("psd_stage", st))
        out = out.assign_coords(psd_point=np.arange(d.size), psd_stage=np.arange(st.size))
    if "dist_strain" in ds.coords:
        for name in DIST_NAMES:
            v = ds[name].transpose("dist_strain", ...)
            out[name] = (v.dims, np.where(v.values < 0, np.nan, v.values.astype(float)))
        out = out.assign_coords(dist_strain=ds["dist_strain"].values.astype(float))
    return out


def _stacked(files, order, reps, grid) -> xr.Dataset:
    """Every run file on the study's axes (_on_study_axes), concatenated over replicate and
    then run: NaN where a replicate's file is missing, or where a file lacks what another
    has (a PSD, histograms, more histogram strains); the histograms' bins and bounds."""
    if not order:       # no run file: the series and per-run values, of no run
        scalars = (*MEASURES, *(name for name, _, _ in RUN_RECORD.values()), AT_COMPARE[0])
        return xr.Dataset(
            {**{name: (("run", "replicate", "axial_strain"), np.empty((0, len(reps), grid.size)))
                for name in (*STUDY_SERIES, *OPTIONAL_SERIES)},
             **{name: (("run", "replicate"), np.empty((0, len(reps)))) for name in scalars}},
            coords={"axial_strain": grid})
    runs = []
    for r in order:
        mine = [_on_study_axes(files[(r, k)][1], files[(r, k)][0], grid).expand_dims(
            replicate=[k]) for k in reps if (r, k) in files]
        runs.append(_concat(mine, "replicate").reindex(replicate=reps).expand_dims(run=[r]))
    out = _concat(runs, "run").drop_vars(["psd_point", "psd_stage"], errors="ignore")
    if "dist_strain" in out.coords:
        bounds, coords = dist.bins()
        out = out.assign(bounds).assign_coords(coords)
    return out


def _cyclic_dataset(files, order, reps, confidence) -> xr.Dataset:
    """study.nc's cyclic part: every cyclic run file on its axes (cyclic.on_study_axes),
    concatenated over replicate and then run, its coordinates and the ensemble statistics
    of its measures."""
    grid = cyclic.cycle_grid(files)
    runs = []
    for r in order:
        mine = [cyclic.on_study_axes(files[(r, k)][1], grid).expand_dims(replicate=[k])
                for k in reps if (r, k) in files]
        runs.append(_concat(mine, "replicate").reindex(replicate=reps)
                    .expand_dims(cyclic_run=[r]))
    out = _concat(runs, "cyclic_run").assign_coords(cyclic.run_coords(files, order))
    for name in cyclic.CYCLIC_MEASURES:
        out = out.assign(_ensemble_vars(out[f"cyclic_{name}"].values, f"cyclic_{name}",
                                        "cyclic_run", confidence))
    cyclic.describe(out)
    return out


def _concat(parts, dim):
    return xr.concat(parts, dim, data_vars="all", coords="minimal", join="outer",
                     compat="equals")


def gather(run_nc_paths, out_nc, out_csv, out_ensemble_csv=None, expected_runs=None,
           replicates=None, study_attrs=None, axial_grid_points: int = DEFAULT_GRID_POINTS,
           final_strain=None, confidence: float = DEFAULT_CONFIDENCE) -> xr.Dataset:
    """Build study.nc, cs_summary.csv (a row per run and replicate) and, if asked,
    ensemble_summary.csv (a row per run); returns the dataset written.

    expected_runs and replicates: what the study asked for; the (run, replicate) files
    missing are listed in the attribute `missing_runs` ("run/r<k>"), runs present but
    not asked for in `unexpected_runs`.  Runs are ordered as in expected_runs.  The grid
    ends at final_strain (default study_attrs["final_strain"], else the runs' largest).
    """
    study_attrs = dict(study_attrs or {})
    if int(axial_grid_points) < 2:
        raise ValueError(f"axial_grid_points must be >= 2, got {axial_grid_points!r}")
    # the cyclic runs (runs.cyclic) have their own part of study.nc (demtriax.data.cyclic)
    cyc_expected = None if expected_runs is None else [
        r for r in expected_runs if str(r).startswith(CYCLIC_PREFIX)]
    if expected_runs is not None:
        expected_runs = [r for r in expected_runs if not str(r).startswith(CYCLIC_PREFIX)]
    files, cyc_files = _read_run_files(run_nc_paths)
    order, reps, missing, unexpected = _run_order(files, expected_runs, replicates)
    if cyc_files or cyc_expected:
        c_order, c_reps, c_missing, c_unexpected = _run_order(
            cyc_files, cyc_expected, replicates if replicates is not None else reps)
        if not files and replicates is None:
            reps = c_reps
        missing += c_missing
        unexpected += c_unexpected
    final_strain, grid = _strain_grid(files, final_strain, study_attrs, axial_grid_points)
    out = _study_dataset(files, order, reps, grid, confidence)
    if cyc_files:
        out = xr.merge([out, _cyclic_dataset(cyc_files, c_order, reps, confidence)],
                       combine_attrs="drop_conflicts", compat="no_conflicts", join="outer")
    out.attrs = {**_global_attrs(files, out, final_strain, int(axial_grid_points), confidence,
                                 missing, unexpected),
                 **_csl_attrs(out),
                 **{key: attr_value(value) for key, value in study_attrs.items()}}
    present = np.array([[(r, k) in files for k in reps] for r in order], dtype=bool)
    _write_study(out, *_summaries(out, present), out_nc, out_csv, out_ensemble_csv)
    return out


def _read_run_files(run_nc_paths) -> tuple[dict, dict]:
    """(monotonic, cyclic) run files, each (run id, replicate) -> (path, the file loaded and
    checked for its kind); each file is read once; a run and replicate twice is an error
    naming both files."""
    files: dict[tuple[str, int], tuple[Path, xr.Dataset]] = {}
    cyc: dict[tuple[str, int], tuple[Path, xr.Dataset]] = {}
    for path in map(Path, run_nc_paths):
        ds = open_run(path)
        kind = cyc if cyclic.is_cyclic(ds) else files
        ds = (cyclic.check_run if kind is cyc else check_run)(ds, path)
        key = (str(ds.attrs["run_id"]), int(ds.attrs.get("replicate", 0)))
        seen = files.get(key) or cyc.get(key)
        if seen:
            raise ValueError(f"run {key[0]!r} replicate {key[1]} appears in both "
                             f"{seen[0]} and {path}")
        kind[key] = (path, ds)
    return files, cyc


def _run_order(files: dict, expected_runs, replicates):
    """(the runs in order, the replicates, the missing "run/r<k>", the runs not asked for)."""
    present = list(dict.fromkeys(r for r, _ in files))
    reps = (sorted(int(k) for k in replicates) if replicates is not None
            else sorted({k for _, k in files}) or [0])
    if expected_runs is None:
        return present, reps, [f"{r}/r{k}" for r in present for k in reps
                               if (r, k) not in files], []
    expected = [str(r) for r in expected_runs]
    dup = sorted({r for r in expected if expected.count(r) > 1})
    if dup:
        raise ValueError(f"expected_runs lists run id(s) more than once: {', '.join(dup)}")
    order = [r for r in expected if r in present] + [r for r in present if r not in expected]
    missing = [f"{r}/r{k}" for r in expected for k in reps if (r, k) not in files]
    return order, reps, missing, [r for r in present if r not in expected]


def _strain_grid(files: dict, final_strain, study_attrs: dict, points: int):
    """(final strain, the common axial-strain grid): regular to the final strain, with the
    runs' small-strain outputs (log-spaced, below the first regular output: the secant
    modulus at small strain, Fig. 9)."""
    if final_strain is None:
        final_strain = study_attrs.get("final_strain")
    if final_strain is None:
        if not files:
            raise ValueError("gather: no run files and no final_strain given: cannot build the "
                             "axial-strain grid")
        final_strain = max(float(ds.attrs["final_strain"]) for _, ds in files.values())
    final_strain = float(final_strain)
    if not (math.isfinite(final_strain) and final_strain > 0):
        raise ValueError(f"gather: final_strain must be > 0, got {final_strain!r}")
    grid = np.union1d(np.linspace(0.0, final_strain, int(points)),
                      [e for _, ds in files.values() for e in small_strain_outputs(ds)
                       if 0.0 < e < final_strain])
    return final_strain, grid


def _study_dataset(files, order, reps, grid, confidence) -> xr.Dataset:
    """study.nc's variables and coordinates (data contract), described (units, long names)."""
    nk = len(reps)
    first = {r: next(ds for (rid, _), (_, ds) in files.items() if rid == r) for r in order}

    def coord(key, dtype=float):
        if key in RUN_COORD_DEFAULTS:
            return np.array([first[r].attrs.get(key, RUN_COORD_DEFAULTS[key]) for r in order],
                            dtype=dtype)
        return np.array([first[r].attrs[key] for r in order], dtype=dtype)

    stacked = _stacked(files, order, reps, grid)
    coords = {
        "run": ("run", np.array(order, dtype=str)),
        "replicate": ("replicate", np.array(reps, dtype=np.int64)),
        "stress_path": ("run", coord("method", str)),   # the run file's `method`
        "contact": ("run", coord("contact", str)),
        "shear_modulus": ("run", coord("shear_modulus")),
        "confining_stress": ("run", coord("confining_stress")),
        "crushing": ("run", coord("crushing", np.int8)),
        "rolling_friction": ("run", coord("rolling_friction")),
        **{name: (c.dims, c.values) for name, c in stacked.coords.items()
           if name not in ("run", "replicate")},
    }
    data_vars = {name: (v.dims, v.values) for name, v in stacked.data_vars.items()}
    data_vars.update(_run_strings(files, order, reps))
    # ensemble statistics per run
    for name in ENSEMBLE:
        data_vars.update(_ensemble_vars(np.asarray(data_vars[name][1], dtype=float), name,
                                        "run", confidence))
    pair_vars, pair_coords = _pair_vars(data_vars, coords, order, nk, confidence)
    data_vars.update(pair_vars)
    coords.update(pair_coords)
    out = xr.Dataset(data_vars, coords=coords)
    _describe(out, (*STUDY_SERIES, *OPTIONAL_SERIES))
    return out


def _run_strings(files, order, reps) -> dict:
    """The seeds (on replicate) and the runs' provenance (text on (run, replicate), "" where
    a replicate's file is missing)."""
    seeds = np.full(len(reps), -1, dtype=np.int64)
    for (_, k), (_, ds) in files.items():
        if "seed" in ds.attrs:
            seeds[reps.index(k)] = int(ds.attrs["seed"])
    out = {"seed": ("replicate", seeds)}
    for name in RUN_PROVENANCE:
        if all(name in ds.attrs for _, ds in files.values()):
            text = np.full((len(order), len(reps)), "", dtype=object)
            for i, r in enumerate(order):
                for j, k in enumerate(reps):
                    if (r, k) in files:
                        text[i, j] = str(files[(r, k)][1].attrs[name])
            out[name] = (("run", "replicate"), text.astype(str))
    return out


def _pair_vars(data_vars, coords, order, nk, confidence):
    """The paired ratios, per replicate (the two runs share its sample), then summarised:
    (variables, coordinates on `pair`)."""
    found = pairs.find({r: {"method": coords["stress_path"][1][i], "contact": coords["contact"][1][i],
                            "shear_modulus": coords["shear_modulus"][1][i],
                            "crushing": int(coords["crushing"][1][i]),
                            "rolling_friction": float(coords["rolling_friction"][1][i]),
                            "confining_stress": float(coords["confining_stress"][1][i])}
                        for i, r in enumerate(order)})
    pc = {"pair": ("pair", np.array([pairs.pair_id(*p) for p in found], dtype=str)),
          "pair_kind": ("pair", np.array([p[0] for p in found], dtype=str)),
          "numerator": ("pair", np.array([p[1] for p in found], dtype=str)),
          "denominator": ("pair", np.array([p[2] for p in found], dtype=str))}
    out = {}
    for q in pairs.QUANTITIES:
        values = np.asarray(data_vars[q][1], dtype=float)
        ratio = np.full((len(found), nk), np.nan)
        for m, (_, num, den) in enumerate(found):
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio[m] = values[order.index(num)] / values[order.index(den)]
        out[f"ratio_{q}"] = (("pair", "replicate"), ratio)
        out.update(_ensemble_vars(ratio, f"ratio_{q}", "pair", confidence))
    return out, pc


def _describe(out: xr.Dataset, names) -> None:
    """Units and long names of every variable (UDUNITS-2 spelling), the CF flags."""
    out["axial_strain"].attrs.update(
        units="1", long_name="axial strain (logarithmic, compression positive), common grid")
    out["run"].attrs.update(units="1", long_name="run id")
    out["replicate"].attrs.update(units="1", long_name="replicate sample (placement seed "
                                                      "seed + replicate)")
    out["seed"].attrs.update(units="1", long_name="placement seed of the replicate's sample")
    out["pair"].attrs.update(units="1", long_name="pair of runs that differ in one thing "
                                                  "(numerator/denominator)")
    for name, long in (("pair_kind", "what the pair's runs differ in ("
                        + "|".join(pairs.KINDS) + ")"),
                       ("numerator", "run id of the ratio's numerator"),
                       ("denominator", "run id of the ratio's denominator")):
        out[name].attrs.update(units="1", long_name=long)
    for name, (units, long) in RUN_COORDS.items():
        out[name].attrs.update(units=units, long_name=long)
    for name in names:
        units, long = _units(name)
        out[name].attrs.update(units=units, long_name=long)
    for name, (units, long) in PSD_VARIABLES.items():
        if name in out:
            out[name].attrs.update(units=units, long_name=long)
    for name, (units, long) in (dist.VARIABLES | dist.COORDS).items():
        if name in out:
            out[name].attrs.update(units=units, long_name=long)
    for name in ("overlap_bin", "normal_bin"):
        if name in out:
            out[name].attrs["bounds"] = f"{name}_bounds"
    described = {**{k: v for k, v in MEASURES.items()},
                 **{name: (units, long) for name, units, long in RUN_RECORD.values()},
                 AT_COMPARE[0]: AT_COMPARE[1:]}
    for name, (units, long) in described.items():
        out[name].attrs.update(units=units, long_name=long)
    for name in ENSEMBLE:
        units, long = described[name]
        for suffix, what in STAT_SUFFIXES.items():
            out[f"{name}_{suffix}"].attrs.update(units="1" if suffix == "n" else units,
                                                 long_name=f"{what} {long}")
    for q, long in pairs.QUANTITIES.items():
        text = f"ratio numerator/denominator of {long}, per replicate"
        out[f"ratio_{q}"].attrs.update(units="1", long_name=text)
        for suffix, what in STAT_SUFFIXES.items():
            out[f"ratio_{q}_{suffix}"].attrs.update(units="1", long_name=f"{what} the {text}")
    for name in RUN_PROVENANCE:
        if name in out:
            out[name].attrs.update(units="1", long_name=f"{name} of the run")
    for name, meanings in FLAGS.items():
        if name in out:
            out[name].attrs.update(flag_values=np.array([0, 1], dtype=out[name].dtype),
                                   flag_meanings=meanings)


def _global_attrs(files, out, final_strain, points, confidence, missing, unexpected) -> dict:
    """study.nc's global attributes: CF, provenance, what is missing."""
    def prov(key):
        return _unique(ds.attrs.get(key, "unknown") for _, ds in files.values())

    n, nk, grid = out.sizes["run"], out.sizes["replicate"], out["axial_strain"].values
    return {
        "title": "DEM undrained triaxial parameter study",
        "Conventions": CONVENTIONS,
        "history": f"{now()} demtriax.data.gather {__version__}: {len(files)} run file(s) of "
                   f"{n} run(s) x {nk} replicate(s) on a {points}-point "
                   f"axial-strain grid and {grid.size - points} small-strain points",
        "source": f"LAMMPS {prov('lammps_version')} with the demtriax styles (DEM, periodic "
                  "cell of spheres)",
        "references": REFERENCES,
        "study": prov("study"),
        "package_version": __version__,
        "runs_package_version": prov("package_version"),
        "lammps_version": prov("lammps_version"),
        "git_commit": prov("git_commit"),
        "creation_time": now(),
        "created_by": f"demtriax.data.gather {__version__}",
        "final_strain": final_strain,
        "axial_grid_points": points,
        "n_runs": n,
        "n_replicates": nk,
        "confidence": float(confidence),
        "missing_runs": ",".join(missing),
        "n_missing_runs": len(missing),
        "unexpected_runs": ",".join(unexpected),
        "reproducibility": REPRODUCIBILITY,
        "pairing": "a ratio is taken per replicate (the two runs share the replicate's "
                   "sample), its interval across replicates",
        "interpolation": "linear in axial strain; NaN outside each run's strain range "
                         "(no extrapolation)",
    }


def _summaries(out: xr.Dataset, present: np.ndarray) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(cs_summary: a row per run and replicate whose file was there; ensemble_summary: a
    row per run)."""
    order = [str(r) for r in out["run"].values]
    reps = [int(k) for k in out["replicate"].values]
    rows = []
    for i, r in enumerate(order):
        for j, k in enumerate(reps):
            if not present[i, j]:
                continue
            row = {"run": r, "replicate": k, "seed": int(out["seed"].values[j]),
                   **{c: out[c].values[i] for c in ("stress_path", "contact", "shear_modulus",
                                                    "confining_stress")}}
            for c in ("e0", "Z0", "consolidation_steps", "p_cs", "q_cs", "M_cs", "e_cs",
                      "cs_reached", "strain_end", "stopped_at_cs"):
                row[c] = out[c].values[i, j]
            row["window"] = out["cs_window"].values[i, j]
            rows.append(row)
    summary = pd.DataFrame(rows, columns=CS_SUMMARY_COLUMNS)
    ensemble = pd.DataFrame({
        "run": order, **{c: out[c].values for c in ("stress_path", "contact", "shear_modulus",
                                                    "confining_stress", "crushing")},
        **{f"{q}_{s}": out[f"{q}_{s}"].values for q in ("p_cs", "q_cs", "M_cs", "e_cs", "e0",
                                                         "Z0", "G_sec_initial")
           for s in STAT_SUFFIXES}})
    return summary, ensemble


def _write_study(out, summary, ensemble, out_nc, out_csv, out_ensemble_csv) -> None:
    """study.nc (counts as integers, FILL_COUNT where absent; every numeric variable
    deflated, losslessly) and the summaries, atomically: all or none."""
    encoding = {name: {"dtype": "int32", "_FillValue": FILL_COUNT}
                for name in (*COUNT_SERIES, *COUNT_SCALARS, *DIST_COUNTS) if name in out}
    for name, var in out.data_vars.items():
        if var.dtype.kind in "biuf" and var.ndim > 0:
            encoding.setdefault(name, {}).update(zlib=True, complevel=4)
    with atomic_output(out_nc) as tmp_nc:
        out.to_netcdf(tmp_nc, engine="netcdf4", format="NETCDF4", encoding=encoding)
        with atomic_output(out_csv) as tmp_csv:
            summary.to_csv(tmp_csv, index=False)
            if out_ensemble_csv is not None:
                with atomic_output(out_ensemble_csv) as tmp_e:
                    ensemble.to_csv(tmp_e, index=False)
