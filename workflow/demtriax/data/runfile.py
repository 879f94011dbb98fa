"""A run's netCDF file: its series at full resolution, its metadata and its measures.

`write_run(series, meta, out, ...)` writes runs/<run>.nc: every column of the series
(demtriax.data.series) on dimension `step` with its units and long name, the inertial
number, the run's metadata (the JSON the runner writes, checked against
METADATA_FIELDS) and its measures (demtriax.data.measures) as global attributes, and for a
crushing run its crush series and particle-size distributions.  `load_run(path)`
reads one back for gather, checking what gather needs.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import numbers
import re
from pathlib import Path

import numpy as np
import xarray as xr

from demtriax.core.files import atomic_output
from demtriax.core.version import __version__
from demtriax.data import series
from demtriax.data.measures import MEASURES, run_measures
from demtriax.physics import distributions as dist
from demtriax.physics.timestep import inertial_number
from demtriax.plan import registry

# required fields of the run metadata and their kinds
METADATA_FIELDS = {
    "run_id": str, "method": str, "contact": str, "shear_modulus": numbers.Real,
    "confining_stress": numbers.Real, "crushing": numbers.Integral,
    "strain_rate": numbers.Real, "d50": numbers.Real, "density": numbers.Real,
    "timestep_s": numbers.Real, "n_steps": numbers.Integral, "wall_time_s": numbers.Real,
    "seed": numbers.Integral, "settings_digest": str, "lammps_version": str,
    "package_version": str, "git_commit": str, "study": str, "final_strain": numbers.Real,
}
INERTIAL_NUMBER = ("1", "inertial number I = strain_rate * d50 * sqrt(density / p'), at the "
                   "applied axial rate")
# the particle-size distributions of a crushing run (dimensions psd_stage, psd_point)
PSD_VARIABLES = {
    "psd_diameter": ("m", "particle diameter of the PSD points"),
    "psd_passing": ("%", "percentage passing by number at psd_diameter"),
    "psd_passing_mass": ("%", "percentage passing by mass (solid volume) at psd_diameter"),
    "psd_stage_strain": ("1", "axial strain at which the PSD was taken (0: before shearing)"),
}


def now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def read_metadata(path) -> dict:
    """A run's metadata JSON, checked: every field of METADATA_FIELDS of its kind, the
    method and contact known to the registry; a ValueError names the file and field."""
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
        value = meta[name]
        ok = isinstance(value, kind) and not isinstance(value, bool)
        if kind is numbers.Integral and isinstance(value, float) and value.is_integer():
            ok = True
        if not ok:
            raise ValueError(f"{path}: metadata field {name!r} must be "
                             f"{'a string' if kind is str else 'a number'}, got {value!r}")
    if meta["method"] not in registry.PATHS:
        raise ValueError(f"{path}: metadata field 'method' must be one of "
                         f"{', '.join(registry.PATHS)}, got {meta['method']!r}")
    if meta["contact"] not in registry.CONTACTS:
        raise ValueError(f"{path}: metadata field 'contact' must be one of "
                         f"{', '.join(registry.CONTACTS)}, got {meta['contact']!r}")
    if int(meta["crushing"]) not in (0, 1):
        raise ValueError(f"{path}: metadata field 'crushing' must be 0 or 1, got "
                         f"{meta['crushing']!r}")
    for name in ("crushing", "n_steps", "seed"):
        meta[name] = int(meta[name])
    for name in ("d50", "density", "strain_rate"):
        if not (math.isfinite(meta[name]) and meta[name] > 0):
            raise ValueError(f"{path}: metadata field {name!r} must be > 0, got {meta[name]!r}")
    if not meta["run_id"]:
        raise ValueError(f"{path}: metadata field 'run_id' is empty")
    return meta


def attr_value(value):
    """A value as something netCDF can store as an attribute."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (str, numbers.Integral, numbers.Real)):
        return value
    if value is None:
        return "null"
    if isinstance(value, (list, tuple)) and value and all(
            isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value):
        return np.asarray(value)
    return json.dumps(value, sort_keys=True)


# the crushing events of a crushing run (dimension crush_event; demtriax.physics.crushing)
EVENT_VARIABLES = {
    "step": ("1", "time step of the crushing event"),
    "axial_strain": ("1", "axial strain of the crushing event"),
    "id": ("1", "atom id of the particle that crushed"),
    "diameter_before": ("m", "diameter of the particle before it crushed"),
    "diameter_after": ("m", "diameter of the particle after it crushed"),
    "criterion_value": ("1", "the failure criterion's value when the particle crushed "
                             "(F_max / F_f, or Christensen's function; >= 1)"),
    "volume_to_pool": ("m3", "solid volume the event sent to the pool of fines"),
    "fines_equivalent": ("1", "the event's volume in fines of the comminution radius (the "
                              "fines are inserted from the pool, not per event)"),
}


def _crush_variables(workdir: Path, crush_series: Path, psd_strains, rlim: float) -> dict:
    """The crush series (crush_* on crush_row), the crushing events (crush_event_* on
    crush_event) and the PSDs at the checkpoints nearest to `psd_strains` (0: before
    shearing) and at the end, by number and by mass, of a crushing run's work folder."""
    from demtriax.physics.crushing import EVENTS_FILE, psd_stages, read_events, read_radius_dump  # noqa: PLC0415

    cs = series.read(crush_series, required=tuple(series.CRUSH_COLUMNS))
    dumps = {}
    for f in Path(workdir).glob("psd.*.dump"):
        m = re.fullmatch(r"psd\.(\d+)\.dump", f.name)
        if m:
            dumps[int(m.group(1))] = f
    if not dumps:
        raise FileNotFoundError(f"no psd.<step>.dump in {workdir}")
    steps = np.array(sorted(dumps))
    # the axial strain of each dump, from the crush series (step -> strain)
    strain_of = np.interp(steps, cs["step"], cs["axial_strain"])
    strain_of[steps == 0] = 0.0
    # the stages asked for, and the end (the last checkpoint, at the run's end)
    chosen = sorted({int(np.argmin(np.abs(strain_of - t))) for t in psd_strains}
                    | {len(steps) - 1})
    points, by_number, by_mass = psd_stages(
        [2.0 * read_radius_dump(dumps[steps[k]]) for k in chosen])
    out = {
        "psd_diameter": (("psd_point",), points),
        "psd_passing": (("psd_stage", "psd_point"), by_number),
        "psd_passing_mass": (("psd_stage", "psd_point"), by_mass),
        "psd_stage_strain": (("psd_stage",), strain_of[chosen]),
    }
    for name, values in cs.items():
        out[f"crush_{name}"] = (("crush_row",), values)
    events = read_events(Path(workdir) / EVENTS_FILE)
    events["fines_equivalent"] = events["volume_to_pool"] / (4.0 / 3.0 * np.pi * rlim ** 3)
    for name, values in events.items():
        out[f"crush_event_{name}"] = (("crush_event",), values)
    return out, crush_summary(cs, events)


def crush_summary(cs: dict, events: dict) -> dict:
    """Per-run measures of a crushing run from its crush series and events: the events and
    fines in all, N at 15 % and at the end over N at the start, and the largest relative
    error of the solid volume V_s + pool (conserved: the crushed-off volume waits in the
    pool until it is inserted as fines; one density, so the mass's error is the same)."""
    eps = np.asarray(cs["axial_strain"], dtype=float)
    n = np.asarray(cs["n_particles"], dtype=float)
    total = np.asarray(cs["solid_volume"], dtype=float) + np.asarray(cs["pool_volume"], dtype=float)
    at15 = float(np.interp(0.15, eps, n)) / n[0] if eps[-1] >= 0.15 else math.nan
    return {
        "crush_events_total": int(len(events["step"])),
        "crush_fines_total": int(round(float(cs["fines_inserted"][-1]))),
        "crush_n_ratio_15pct": at15,
        "crush_n_ratio_end": float(n[-1] / n[0]),
        "crush_solid_volume_error": float(np.max(np.abs(total / total[0] - 1.0))),
    }


def write_run(series_path, meta_path, out_path, window: float, rate_tol: float, e_tol: float,
              crushing: dict | None = None, distributions: tuple | None = None) -> dict:
    """Write the run's netCDF file; return its measures.

    `crushing`: for a crushing run, {"workdir", "series", "psd_strains", "rlim"} (its
    work folder with the PSD dumps and the events file, its crush series, the strains of
    the PSDs kept, the fines' radius).
    `distributions`: (data variables, coordinates) of the contact histograms at the
    distribution strains (demtriax.physics.distributions.run_variables).
    """
    cols = series.read(series_path)
    extra = [c for c in cols if c not in series.COLUMNS]
    if extra:
        raise ValueError(f"{series_path}: column(s) {', '.join(extra)} not in the series contract "
                         "(demtriax.data.series.COLUMNS)")
    meta = read_metadata(meta_path)
    measures = run_measures(cols, window, rate_tol, e_tol, meta["strain_rate"], meta["d50"],
                            meta["density"],
                            check_e=registry.path(meta["method"]).volume_changes)
    p = cols["p_eff"].astype(float)
    data_vars = {name: ("step", values) for name, values in cols.items()
                 if name not in ("step", "axial_strain")}
    data_vars["inertial_number"] = (
        "step", np.asarray(inertial_number(cols["axial_strain_rate"], meta["d50"], meta["density"], p),
                           dtype=float))
    crush_measures = {}
    if crushing:
        crush_vars, crush_measures = _crush_variables(
            Path(crushing["workdir"]), Path(crushing["series"]), crushing["psd_strains"],
            crushing["rlim"])
        data_vars.update(crush_vars)
    coords = {"step": cols["step"], "axial_strain": ("step", cols["axial_strain"])}
    if distributions:
        data_vars.update(distributions[0])
        coords.update(distributions[1])
    ds = xr.Dataset(data_vars, coords=coords)
    for name in ds.variables:
        if name in dist.VARIABLES or name in dist.COORDS:
            units, long = (dist.VARIABLES | dist.COORDS)[name]
        elif name == "inertial_number":
            units, long = INERTIAL_NUMBER
        elif name in PSD_VARIABLES:
            units, long = PSD_VARIABLES[name]
        elif name.startswith("crush_event_"):
            units, long = EVENT_VARIABLES[name[len("crush_event_"):]]
        elif name.startswith("crush_"):
            units, long = (series.units(name[6:]), series.long_name(name[6:]))
        else:
            units, long = series.units(name), series.long_name(name)
        ds[name].attrs.update(units=units, long_name=long)
    save(ds, {"title": f"DEM triaxial run {meta['run_id']}",
              "created_by": f"demtriax.data.runfile.write_run {__version__}",
              "creation_time": now(), "cs_window": float(window),
              "cs_rate_tol": float(rate_tol), "cs_e_tol": float(e_tol)},
         meta, {**measures, **crush_measures}, out_path=out_path)
    return measures


def save(ds: xr.Dataset, head: dict, *records: dict, out_path) -> None:
    """Write a run file atomically: `head` and every record's values (as attr_value makes
    them) as its global attributes."""
    ds.attrs = {**head, **{k: attr_value(v) for rec in records for k, v in rec.items()}}
    with atomic_output(out_path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")


def load_run(path) -> xr.Dataset:
    """A run file, loaded and checked for what gather needs."""
    return check_run(open_run(path), path)


def open_run(path) -> xr.Dataset:
    """A run file of either kind (monotonic or cyclic), loaded; a missing, truncated or
    corrupt one is an error that names the run and how to redo it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"run file not found: {path}")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
    except (OSError, ValueError, RuntimeError) as exc:
        # a truncated or corrupt file (an HDF error): name the run and replicate, and how
        # to redo it (Snakemake reruns a job whose output is missing, and what depends on it)
        run, rep = path.parent.name, path.stem
        raise ValueError(
            f"run file {path} (run {run}, replicate {rep.lstrip('r')}) cannot be read, "
            f"truncated or corrupt ({type(exc).__name__}: {exc}): delete it (rm {path}) and "
            "run the same study command again; it reruns that run and replicate alone"
        ) from None
    return ds


def check_run(ds: xr.Dataset, path) -> xr.Dataset:
    """A monotonic run file checked for what gather needs; returns it."""
    for name in ("axial_strain", "p_eff", "q", "void_ratio"):
        if name not in ds.variables:
            raise ValueError(f"{path}: missing variable {name!r}")
    needed = ["run_id", "method", "contact", "shear_modulus", "confining_stress", "crushing",
              "final_strain", *MEASURES]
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
        raise ValueError(f"{path}: variable 'axial_strain' decreases at output {i + 1} "
                         f"({x[i]:.6g} -> {x[i + 1]:.6g}); it must be non-decreasing")
    return ds
