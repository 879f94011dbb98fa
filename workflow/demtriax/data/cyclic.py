"""Cyclic undrained runs (runs.cyclic; docs/physics.md section 11): their measures, run
files, their place in study.nc and the cyclic resistance ratio.

A cyclic run's series (demtriax.data.series COLUMNS and CYCLIC_COLUMNS) is not monotonic in
axial strain, so it has its own run file (`write_run`: the series on `step`, the metadata
and the measures of CYCLIC_MEASURES as attributes, `cyclic` = 1) and its own part of
study.nc (gathered by demtriax.data.gather from `on_study_axes`): dimension `cyclic_run` (coordinates stress_path, contact,
shear_modulus, csr, saturation), series on (cyclic_run, replicate, cycle), a regular grid of
cycle numbers, named `cyclic_<column>`, and the measures on (cyclic_run, replicate) with
their ensemble statistics on (cyclic_run).

N_L (the cycle number at which a liquefaction threshold was first crossed) is NaN where a
run was not liquefied by its end; `liquefied_<criterion>` says which.  The cyclic
resistance ratio CRR at N_L = 15 (`crr`) is interpolated per replicate, linearly in
log N_L between the two CSRs that bracket 15 cycles.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from demtriax.core.version import __version__
from demtriax.data import runfile, series
from demtriax.data.runfile import now, read_metadata
from demtriax.data.stats import DEFAULT_CONFIDENCE, mean_ci
from demtriax.physics.timestep import inertial_number

# the liquefaction criteria: name -> (series column of N_L, description)
CRITERIA = {
    "strain": ("n_liq_strain", "double-amplitude axial strain threshold"),
    "ru": ("n_liq_ru", "pore-pressure ratio threshold (initial liquefaction)"),
}
# N_L of the cyclic resistance ratio
CRR_CYCLES = 15.0

CYCLIC_MEASURES: dict[str, tuple[str, str]] = {
    "n_liq_strain": ("1", "cycle number N_L at which the double-amplitude axial strain first "
                          "reached its threshold (NaN: not by the run's end)"),
    "n_liq_ru": ("1", "cycle number N_L at which r_u = 1 - p'/p'_0 first reached its "
                      "threshold (NaN: not by the run's end)"),
    "liquefied_strain": ("1", "the double-amplitude threshold was reached (1) or not (0)"),
    "liquefied_ru": ("1", "the r_u threshold was reached (1) or not (0)"),
    "cycles_end": ("1", "cycle number at the run's end"),
    "strain_end": ("1", "axial strain at the run's end"),
    "double_amplitude_max": ("1", "largest double-amplitude axial strain of the run"),
    "pore_pressure_ratio_max": ("1", "largest r_u of the run"),
    "p_start": ("Pa", "mean effective stress at the start of cyclic loading"),
    "e_start": ("1", "void ratio at the start of cyclic loading"),
    "mech_coordination_start": ("1", "mechanical coordination number Z_m at the start"),
    "mech_coordination_at_liq": ("1", "Z_m at the first output at or past N_L of the r_u "
                                      "threshold (NaN: not reached)"),
    "coordination_start": ("1", "coordination number Z at the start"),
    "vol_strain_max_abs": ("1", "largest |volumetric strain| of the run"),
    "servo_error_max": ("1", "largest relative servo error of the series"),
    "inertial_number_max": ("1", "largest inertial number of the outputs"),
}

# series of study.nc's cyclic part (as cyclic_<name>)
STUDY_SERIES = ("axial_strain p_eff q excess_pore_pressure vol_strain pore_pressure_ratio "
                "double_amplitude coordination mech_coordination fabric_dev").split()
# coordinates of a cyclic run in study.nc: name -> (run file attribute, dtype)
RUN_COORDS = {"stress_path": ("method", str), "contact": ("contact", str),
              "shear_modulus": ("shear_modulus", float), "csr": ("csr", float),
              "saturation": ("saturation", float), "friction_prep": ("friction_prep", float)}


def is_cyclic(ds: xr.Dataset) -> bool:
    """Whether a run file (opened) is a cyclic run's (its attribute `cyclic` = 1)."""
    return int(ds.attrs.get("cyclic", 0)) == 1


def _first_at_or_past(cycle: np.ndarray, n: float) -> int | None:
    hit = np.flatnonzero(cycle >= n - 1e-12)
    return int(hit[0]) if hit.size else None


def cyclic_measures(cols: dict, meta: dict) -> dict:
    """The measures of CYCLIC_MEASURES from a cyclic run's series columns."""
    cycle = cols["cycle"].astype(float)
    out = {}
    for crit, (col, _) in CRITERIA.items():
        n = float(cols[col][-1])
        reached = n >= 0.0
        out[col] = n if reached else math.nan
        out[f"liquefied_{crit}"] = int(reached)
    p = cols["p_eff"].astype(float)
    zm = cols["mech_coordination"].astype(float)
    at = _first_at_or_past(cycle, out["n_liq_ru"]) if out["liquefied_ru"] else None
    rate = np.abs(cols["axial_strain_rate"].astype(float))
    inert = inertial_number(rate, meta["d50"], meta["density"], np.maximum(p, 1e-300))
    out.update({
        "cycles_end": float(cycle[-1]),
        "strain_end": float(cols["axial_strain"][-1]),
        "double_amplitude_max": float(np.nanmax(cols["double_amplitude"])),
        "pore_pressure_ratio_max": float(np.nanmax(cols["pore_pressure_ratio"])),
        "p_start": float(p[0]),
        "e_start": float(cols["void_ratio"][0]),
        "mech_coordination_start": float(zm[0]),
        "mech_coordination_at_liq": float(zm[at]) if at is not None else math.nan,
        "coordination_start": float(cols["coordination"][0]),
        "vol_strain_max_abs": float(np.nanmax(np.abs(cols["vol_strain"]))),
        "servo_error_max": float(np.nanmax(cols["servo_error"])),
        "inertial_number_max": float(np.nanmax(inert)),
    })
    return out


def write_run(series_path, meta_path, out_path) -> dict:
    """A cyclic run's netCDF file from its series and metadata; returns its measures."""
    cols = series.read(series_path, required=(*series.COLUMNS, *series.CYCLIC_COLUMNS))
    known = {**series.COLUMNS, **series.CYCLIC_COLUMNS}
    extra = [c for c in cols if c not in known]
    if extra:
        raise ValueError(f"{series_path}: column(s) {', '.join(extra)} not in the series "
                         "contract (demtriax.data.series COLUMNS, CYCLIC_COLUMNS)")
    meta = read_metadata(meta_path)
    measures = cyclic_measures(cols, meta)
    data_vars = {name: ("step", values) for name, values in cols.items() if name != "step"}
    ds = xr.Dataset(data_vars, coords={"step": cols["step"]})
    for name in ds.variables:
        ds[name].attrs.update(units=series.units(name), long_name=series.long_name(name))
    runfile.save(ds, {"title": f"DEM cyclic undrained run {meta['run_id']}",
                      "created_by": f"demtriax.data.cyclic.write_run {__version__}",
                      "creation_time": now(), "cyclic": 1}, meta, measures, out_path=out_path)
    return measures


def check_run(ds: xr.Dataset, path) -> xr.Dataset:
    """A cyclic run file (runfile.open_run) checked for what gather needs; returns it."""
    missing = [a for a in ("run_id", "method", "contact", "shear_modulus", "csr",
                           *CYCLIC_MEASURES) if a not in ds.attrs]
    if missing:
        raise ValueError(f"{path}: missing global attribute(s) of a cyclic run: "
                         f"{', '.join(missing)}")
    if "cycle" not in ds.variables or ds["cycle"].size == 0:
        raise ValueError(f"{path}: a cyclic run file needs its series' `cycle`")
    return ds


def cycle_grid(files: dict, per_cycle: int = 40) -> np.ndarray:
    """0 to the largest cycle number any run reached, every 1/per_cycle."""
    top = max((float(ds["cycle"].values[-1]) for _, ds in files.values()), default=0.0)
    n = int(math.ceil(top * per_cycle - 1e-9))
    return np.arange(n + 1) / per_cycle


def on_study_axes(ds: xr.Dataset, grid: np.ndarray) -> xr.Dataset:
    """One cyclic run file on study.nc's cyclic axes, for gather to stack: its series
    against its cycle number on the grid (linear; NaN past its end; of the outputs of one
    cycle number, as where q no longer reaches its amplitude, the last), and its measures."""
    n = ds["cycle"].values.astype(float)
    keep = np.r_[np.diff(n) > 0, True]          # the last output of each cycle number
    out = xr.Dataset(coords={"cycle": grid})
    for name in STUDY_SERIES:
        v = np.interp(grid, n[keep], ds[name].values.astype(float)[keep], left=np.nan,
                      right=np.nan)
        out[f"cyclic_{name}"] = ("cycle", np.where(grid > n[-1] + 1e-12, np.nan, v))
    for name in CYCLIC_MEASURES:
        out[f"cyclic_{name}"] = np.float64(ds.attrs[name])
    return out


def run_coords(files: dict, order: list[str]) -> dict:
    """The coordinates of the cyclic runs (RUN_COORDS), from each run's first file."""
    first = {r: next(ds for (rid, _), (_, ds) in files.items() if rid == r) for r in order}
    coords = {}
    for name, (attr, dtype) in RUN_COORDS.items():
        vals = [first[r].attrs.get(attr, math.nan) for r in order]
        if dtype is float:
            vals = [math.nan if isinstance(v, str) else v for v in vals]   # "null"
        coords[f"cyclic_{name}"] = ("cyclic_run", np.array(vals, dtype=dtype))
    return coords


def describe(out: xr.Dataset) -> None:
    """Units and long names of study.nc's cyclic variables."""
    for name in STUDY_SERIES:
        out[f"cyclic_{name}"].attrs.update(units=series.units(name),
                                           long_name=f"cyclic runs: {series.long_name(name)}")
    for name, (units, long) in CYCLIC_MEASURES.items():
        out[f"cyclic_{name}"].attrs.update(units=units, long_name=long)
    out["cycle"].attrs.update(units="1", long_name="cycle number N (grid of the cyclic series)")
    out["cyclic_csr"].attrs.update(units="1", long_name="cyclic stress ratio q_cyc/(2 sigma'_0)")
    out["cyclic_saturation"].attrs.update(
        units="1", long_name="degree of saturation S_r of a BM run (NaN for CV)")


def crr(csr, n_l, n_end, target: float = CRR_CYCLES) -> tuple[float, str]:
    """The CSR at which N_L = target, by linear interpolation in log N_L between the two
    CSRs that bracket it, for one replicate's runs of one kind; (CRR, status).

    `n_l` is NaN where a run did not liquefy; it then counts as N_L > its n_end (its cycles
    at the end).  Status: "ok"; "lower bound" where the lower CSR of the bracket did not
    liquefy (its N_L is only known to exceed n_end, so the CRR is at least the value);
    "above": no run liquefied within `target` cycles (each ran at least that long), so the
    CRR exceeds the largest CSR (returned as the value, a bound); "below": every run
    liquefied within it, the CRR is below the smallest CSR (returned); "not bracketed"
    (NaN) otherwise (a run that ended before `target` cycles without liquefying).
    """
    csr = np.asarray(csr, dtype=float)
    n_l = np.asarray(n_l, dtype=float)
    n_end = np.asarray(n_end, dtype=float)
    order = np.argsort(csr)
    csr, n_l, n_end = csr[order], n_l[order], n_end[order]
    known = np.where(np.isfinite(n_l), n_l, n_end)
    censored = ~np.isfinite(n_l)
    for i in range(len(csr) - 1):
        lo, hi = i, i + 1            # the lower CSR needs more cycles
        if censored[hi]:
            continue
        if known[hi] <= target and (known[lo] >= target):
            if censored[lo] and known[lo] < target:
                continue
            a, b = math.log(known[lo]), math.log(max(known[hi], 1e-12))
            if a == b:
                value = float(csr[lo])
            else:
                value = float(csr[lo] + (csr[hi] - csr[lo]) * (a - math.log(target)) / (a - b))
            return value, "lower bound" if censored[lo] else "ok"
    if np.all(known > target) and np.all(np.where(censored, n_end >= target, True)):
        return float(csr[-1]), "above"
    if np.all(~censored & (known <= target)):
        return float(csr[0]), "below"
    return math.nan, "not bracketed"


def kind_of(ds: xr.Dataset, run: str) -> tuple:
    """A cyclic run's kind, its runs differing by CSR alone: (path, contact, G, S_r, mu_prep)."""
    sel = ds.sel(cyclic_run=run)
    values = (sel[f"cyclic_{n}"].item() for n in ("stress_path", "contact", "shear_modulus",
                                                  "saturation", "friction_prep"))
    # (no S_r, a CV run's, is None: NaN would make each CV run a kind of its own)
    return tuple(None if isinstance(v, float) and math.isnan(v) else v for v in values)


def crr_table(ds: xr.Dataset, confidence: float = DEFAULT_CONFIDENCE) -> list[dict]:
    """Per kind of cyclic run and criterion: the CRR of each replicate and their mean with
    its interval (a row each), and its difference from the CV runs' CRR of the same law, G
    and preparation, paired by replicate (minus_cv_*; NaN without CV runs)."""
    runs = [str(r) for r in ds["cyclic_run"].values]
    kinds: dict[tuple, list[str]] = {}
    for r in runs:
        kinds.setdefault(kind_of(ds, r), []).append(r)
    rows = []
    for kind, members in kinds.items():
        sub = ds.sel(cyclic_run=members)
        csr = sub["cyclic_csr"].values
        for crit, (col, _) in CRITERIA.items():
            values, states = [], []
            for j in range(sub.sizes["replicate"]):
                v, st = crr(csr, sub[f"cyclic_{col}"].values[:, j],
                            sub["cyclic_cycles_end"].values[:, j])
                values.append(v)
                states.append(st)
            st = mean_ci(np.array(values), confidence)
            rows.append({"stress_path": kind[0], "contact": kind[1], "shear_modulus": kind[2],
                         "saturation": kind[3], "friction_prep": kind[4], "criterion": crit,
                         "csr": sorted(float(c) for c in csr), "crr": values, "status": states,
                         **{k: st[k] for k in ("n", "mean", "se", "ci_low", "ci_high")}})
    # paired with the CV runs of the same law, G and preparation: the replicates share samples
    for row in rows:
        cv = next((r for r in rows if r["stress_path"] == "CV" and r["criterion"] ==
                   row["criterion"] and all(r[k] == row[k] for k in
                                            ("contact", "shear_modulus", "friction_prep"))), None)
        diff = (np.array(row["crr"]) - np.array(cv["crr"])) if cv is not None else np.array([])
        st = mean_ci(diff, confidence) if diff.size else None
        row.update({f"minus_cv_{k}": (st[k] if st else math.nan)
                    for k in ("n", "mean", "ci_low", "ci_high")})
    return rows


