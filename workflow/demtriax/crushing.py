"""Particle crushing (physics.md section 5; Hanley et al. 2015, max-force criterion).

The law lives once, in C++ (lammps_styles/crush_law.h), where fix crush
inlines it; these wrappers call it through the plugin's C entry points
(crush_api.cpp).  `lammps_values` turns a study's `crushing` config into the
variables of workflow/lammps/crush_stage.lmp; `psd_by_number` and
`read_radius_dump` give the particle-size distributions a crushing run's file
keeps (demtriax.runfile).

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
    lib.triax_crush_force_capped.restype = ctypes.c_int
    lib.triax_crush_force_capped.argtypes = [_D, ctypes.c_double, ctypes.c_double]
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


def strength(d, seed, tag, m, sigma0, d0, s0, k=0, f_old=0.0):
    """The sigma_f [Pa] fix crush draws for atom `tag` of diameter d at its k-th draw;
    after a failure (f_old > 0, the old crushing force [N]) its force sigma_f d^2 exceeds
    f_old, unless even the strongest particle of this size cannot (`force_capped`)."""
    return _lib().triax_crush_strength(_law(m, sigma0, d0, s0), float(d), int(seed), int(tag),
                                       int(k), float(f_old))


def force_capped(d, f_old, m, sigma0, d0, s0) -> bool:
    """Whether no strength of diameter d [m] gives a crushing force above f_old [N]."""
    return bool(_lib().triax_crush_force_capped(_law(m, sigma0, d0, s0), float(d),
                                                float(f_old)))


def lammps_values(c: dict) -> dict:
    """The variables of workflow/lammps/crush_stage.lmp and crush_segment.lmp for a
    complete `crushing` section."""
    return {
        "crush_m": float(c["weibull_modulus"]), "crush_sigma0": float(c["sigma0_Pa"]),
        "crush_d0": float(c["d0_m"]), "crush_s0": float(c["survival_at_sigma0"]),
        "crush_rlim": float(c["comminution_radius_m"]), "crush_every": int(c["check_every"]),
        "crush_eps": float(c["overlap_factor"]), "crush_seed": int(c["seed"]),
        "crush_insert_strain": float(c["insert_strain"]),
    }


# ----------------------------------------------------------------- run outputs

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
