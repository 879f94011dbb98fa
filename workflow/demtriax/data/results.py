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

# the levels of the run index: (name in the file, name in open_study's dataset)
RUN_LEVELS = (("run", "run_id"), ("stress_path", "stress_path"), ("contact", "contact"),
              ("shear_modulus", "shear_modulus"), ("confining_stress", "confining_stress"),
              ("crushing", "crushing"), ("rolling_friction", "rolling_friction"))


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
    if "rolling_friction" not in ds.coords and "run" in ds.dims:   # gathered before rolling
        ds = ds.assign_coords(rolling_friction=("run", np.zeros(ds.sizes["run"])))
        ds["rolling_friction"].attrs.update(units="1", long_name="rolling friction mu_roll "
                                            "while shearing (0: no rolling resistance)")
    missing = [name for name, _ in RUN_LEVELS if name not in ds.coords]
    if "run" not in ds.dims or missing:
        raise ValueError(f"{path} is not a study file: it lacks the run dimension or its "
                         f"coordinates {', '.join(missing) or 'run'}")
    return ds


def open_study(path) -> xr.Dataset:
    """The study file at `path` (results/<study>/study.nc), loaded into memory, with the run
    index of RUN_LEVELS.  Raises FileNotFoundError or ValueError naming the file."""
    ds = read_study(path)
    attrs = {new: dict(ds[old].attrs) for old, new in RUN_LEVELS}
    ds = ds.rename_vars({old: new for old, new in RUN_LEVELS if old != new})
    ds = ds.set_index(run=[new for _, new in RUN_LEVELS])
    for name, a in attrs.items():
        ds[name].attrs.update(a)
    return ds
