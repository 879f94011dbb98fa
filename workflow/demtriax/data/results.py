"""Reading a study's results: `open_study(path)`, the dataset of `study.nc` ready to query.

    from demtriax import open_study
    ds = open_study("results/smoke/study.nc")
    cv = ds.sel(stress_path="CV", contact="smooth")            # both G, every replicate
    ds.p_cs.sel(shear_modulus=2.9e10).mean("replicate")        # p'_cs per run at 29 GPa
    ds.p_cs_mean.sel(stress_path="BM")                         # ensemble means of the BM runs
    ds.q.sel(run_id="cv-smooth-G2.9e10").plot.line(x="axial_strain")

In the file the runs are a dimension `run` with the run id as its coordinate and the run's
stress path, contact law, G, confining stress, crushing flag and mu_roll as further
coordinates on it, so that a plain `xr.open_dataset(path).sel(stress_path="CV")` selects the
CV runs.  `open_study` makes them one multi-index on `run` with the levels RUN_LEVELS, so
that `sel` takes any of them, alone or together, and a list of run ids (`run_id=[...]`).
Files gathered before the coordinate was named `stress_path` call it `method` (a keyword
of xarray's `sel`, for inexact matches: `ds.sel(method="CV")` selects nothing and returns
every run); `read_study` renames it, and gives files gathered before rolling resistance
existed their mu_roll, 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from demtriax.plan import registry

# the coordinates on `run` besides the run id, the one table of them: name -> (units, long
# name); gather writes them, read_study checks them, open_study indexes the runs by them
RUN_COORDS = {
    "stress_path": ("1", "stress path (" + "|".join(registry.PATHS) + ")"),
    "contact": ("1", "contact law (" + "|".join(registry.CONTACTS) + ")"),
    "shear_modulus": ("Pa", "particle shear modulus G"),
    "confining_stress": ("Pa", "confining stress sigma'_0 (or the path's target)"),
    "crushing": ("1", "particle crushing enabled (1) or not (0)"),
    "rolling_friction": ("1", "rolling friction mu_roll while shearing (0: no rolling "
                              "resistance)"),
}
# a run coordinate absent from files written before it existed (run files and study files):
# its value there
RUN_COORD_DEFAULTS = {"rolling_friction": 0.0}
# the levels of open_study's run index: the run id (`run` in the file), then RUN_COORDS
RUN_LEVELS = ("run_id", *RUN_COORDS)


def read_study(path) -> xr.Dataset:
    """The study file at `path`, loaded into memory as written (the run ids on `run`), the
    coordinate `method` of a file gathered before it was named `stress_path` renamed.
    Raises FileNotFoundError or ValueError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no study file at {path} (a study writes "
                                "results/<study>/study.nc; `make smoke` writes results/smoke)")
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    if "method" in ds.coords and "stress_path" not in ds.coords:
        ds = ds.rename_vars({"method": "stress_path"})
    for name, value in RUN_COORD_DEFAULTS.items():    # gathered before the coordinate existed
        if name not in ds.coords and "run" in ds.dims:
            ds = ds.assign_coords({name: ("run", np.full(ds.sizes["run"], value))})
            units, long_name = RUN_COORDS[name]
            ds[name].attrs.update(units=units, long_name=long_name)
    missing = [name for name in RUN_COORDS if name not in ds.coords]
    if "run" not in ds.dims or missing:
        raise ValueError(f"{path} is not a study file: it lacks the run dimension or its "
                         f"coordinates {', '.join(missing) or 'run'}")
    return ds


def open_study(path) -> xr.Dataset:
    """The study file at `path` (results/<study>/study.nc), loaded into memory, with the run
    index of RUN_LEVELS.  Raises FileNotFoundError or ValueError naming the file."""
    ds = read_study(path).rename_vars({"run": "run_id"})
    attrs = {name: dict(ds[name].attrs) for name in RUN_LEVELS}
    ds = ds.set_index(run=list(RUN_LEVELS))
    for name, a in attrs.items():
        ds[name].attrs.update(a)
    return ds
