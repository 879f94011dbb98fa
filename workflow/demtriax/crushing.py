"""Particle crushing (physics.md section 5; Hanley et al. 2015, max-force criterion).

The law lives once, in C++ (lammps_styles/crush_law.h), where fix crush
inlines it; these wrappers call it through the plugin's C entry points
(crush_api.cpp).  `lammps_values` turns a study's `crushing` config into the
variables of workflow/lammps/crush_stage.lmp, and `attach_outputs` adds a run's
crush series and its PSDs (Fig. 6) to the run's netCDF file.

Intervals (see lammps_styles/fix_crush.h): `check_every` [steps] is how often
the failure criterion is checked (late checks overshoot F_f and miss short
force peaks); `insert_strain` is the axial strain between insertions of fines
(until then the crushed-off volume waits in a pool: V_s dips by up to one
interval's crushing).  V_s + pool is conserved exactly either way.
"""

from __future__ import annotations

import ctypes

from . import plugin_lib

_D = ctypes.POINTER(ctypes.c_double)


def _lib():
    lib = plugin_lib.load()
    lib.triax_crush_line.restype = None
    lib.triax_crush_line.argtypes = [_D, _D]
    lib.triax_crush_sigma0_d.restype = ctypes.c_double
    lib.triax_crush_sigma0_d.argtypes = [_D, ctypes.c_double]
    lib.triax_crush_strength.restype = ctypes.c_double
    lib.triax_crush_strength.argtypes = [_D, ctypes.c_double, ctypes.c_ulonglong,
                                         ctypes.c_longlong, ctypes.c_longlong, ctypes.c_double]
    return lib


def _law(m, sigma0, d0, s0):
    return (ctypes.c_double * 4)(m, sigma0, d0, s0)


def survival_line(m, s0):
    """(a, b, x_min, x_max) of P_s = a x + b, x = sigma/sigma_0,d (crush_law.h fit_line)."""
    out = (ctypes.c_double * 4)()
    _lib().triax_crush_line(_law(m, 1.0, 1.0, s0), out)
    return tuple(out)


def sigma0_d(d, m, sigma0, d0):
    """Size-dependent characteristic strength sigma_0 (d/d_0)^(-3/m) [Pa]."""
    return _lib().triax_crush_sigma0_d(_law(m, sigma0, d0, 0.37), float(d))


def strength(d, seed, tag, m, sigma0, d0, s0, k=0, sigma_old=0.0):
    """The sigma_f [Pa] fix crush draws for atom `tag` of diameter d at its k-th draw."""
    return _lib().triax_crush_strength(_law(m, sigma0, d0, s0), float(d), int(seed), int(tag),
                                       int(k), float(sigma_old))


def lammps_values(c: dict, rate: float, dt: float) -> dict:
    """The variables of workflow/lammps/crush_stage.lmp for a complete `crushing` section."""
    from .timestep import steps_for_strain  # noqa: PLC0415

    return {
        "crush_m": float(c["weibull_modulus"]), "crush_sigma0": float(c["sigma0_Pa"]),
        "crush_d0": float(c["d0_m"]), "crush_s0": float(c["survival_at_sigma0"]),
        "crush_rlim": float(c["comminution_radius_m"]), "crush_every": int(c["check_every"]),
        "crush_eps": float(c["overlap_factor"]), "crush_seed": int(c["seed"]),
        "crush_insert_every": steps_for_strain(c["insert_strain"], rate, dt),
    }


# ----------------------------------------------------------------- run outputs

CRUSH_SERIES = ("step axial_strain n_particles crush_events fines_inserted pool_volume "
                "solid_volume void_ratio n_at_limit").split()


def read_crush_series(path):
    """The crush series of a run (crush_stage.lmp); of repeated steps (a resumed run)
    the last row is kept."""
    import numpy as np  # noqa: PLC0415

    a = np.loadtxt(path, comments="#", ndmin=2)
    if a.size == 0:
        return {k: np.zeros(0) for k in CRUSH_SERIES}
    steps = a[:, 0]
    keep = np.array([i for i in range(len(steps)) if not np.any(steps[i + 1:] == steps[i])],
                    dtype=int)
    a = a[keep]
    a = a[np.argsort(a[:, 0], kind="stable")]
    return {k: a[:, j] for j, k in enumerate(CRUSH_SERIES)}


def psd_by_number(diameters_by_stage, n_points=40):
    """(points [m], passing [%] per stage): percentage by number with d <= each point,
    on a log grid from the smallest to the largest diameter of every stage."""
    import numpy as np  # noqa: PLC0415

    dmin = min(float(np.min(d)) for d in diameters_by_stage)
    dmax = max(float(np.max(d)) for d in diameters_by_stage)
    points = np.geomspace(dmin, dmax, n_points)
    points[0], points[-1] = dmin, dmax
    passing = np.array([100.0 * np.searchsorted(np.sort(d), points, side="right") / len(d)
                        for d in diameters_by_stage])
    return points, passing


def read_radius_dump(path):
    """Radii of a `write_dump ... custom id radius` file (crush_stage.lmp)."""
    import numpy as np  # noqa: PLC0415

    return np.loadtxt(path, skiprows=9, ndmin=2)[:, 1]


def attach_outputs(nc_path, workdir, series_path, psd_strains=(0.0, 0.15)):
    """Add the crushing outputs of a run to its netCDF file: the crush series
    (crush_* on dimension crush_row) and the PSDs (psd_diameter, psd_passing,
    psd_stage_strain as demtriax.netcdf_io expects) at the checkpoints nearest to
    `psd_strains` (0 = before shearing)."""
    import os  # noqa: PLC0415
    import re  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415
    import xarray as xr  # noqa: PLC0415

    workdir = Path(workdir)
    cs = read_crush_series(series_path)
    dumps = {}
    for f in workdir.glob("psd.*.dump"):
        m = re.fullmatch(r"psd\.(\d+)\.dump", f.name)
        if m:
            dumps[int(m.group(1))] = f
    if not dumps:
        raise FileNotFoundError(f"no psd.<step>.dump in {workdir}")
    steps = np.array(sorted(dumps))
    # axial strain of each dump: from the crush series (step -> strain)
    strain_of = np.interp(steps, cs["step"], cs["axial_strain"]) if cs["step"].size else steps * 0.0
    strain_of[steps == 0] = 0.0
    chosen = []
    for target in psd_strains:
        k = int(np.argmin(np.abs(strain_of - target)))
        if k not in chosen:
            chosen.append(k)
    chosen.sort()
    diam = [2.0 * read_radius_dump(dumps[steps[k]]) for k in chosen]
    points, passing = psd_by_number(diam)
    with xr.open_dataset(nc_path) as ds:
        ds = ds.load()
    ds["psd_diameter"] = (("psd_point",), points, {"units": "m"})
    ds["psd_passing"] = (("psd_stage", "psd_point"), passing, {"units": "%"})
    ds["psd_stage_strain"] = (("psd_stage",), strain_of[chosen], {"units": "1"})
    units = {"axial_strain": "1", "n_particles": "1", "crush_events": "1", "fines_inserted": "1",
             "pool_volume": "m3", "solid_volume": "m3", "void_ratio": "1", "n_at_limit": "1",
             "step": "1"}
    for k in CRUSH_SERIES:
        ds[f"crush_{k}"] = (("crush_row",), cs[k], {"units": units[k]})
    tmp = Path(str(nc_path) + ".tmp")
    ds.to_netcdf(tmp)
    os.replace(tmp, nc_path)
    return {"psd_stage_strain": [float(x) for x in strain_of[chosen]],
            "n_particles_start": int(cs["n_particles"][0]) if cs["n_particles"].size else None,
            "n_particles_end": int(cs["n_particles"][-1]) if cs["n_particles"].size else None,
            "crush_events": int(cs["crush_events"][-1]) if cs["crush_events"].size else 0}
