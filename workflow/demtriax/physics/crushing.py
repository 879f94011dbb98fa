"""Particle crushing (physics.md section 5; Hanley et al. 2015): the max-force criterion
of the paper's text, or Christensen's criterion of the authors' code family.

The law lives once, in C++ (lammps_styles/crush_law.h), where fix crush
inlines it; these wrappers call it through the plugin's C entry points
(crush_api.cpp).  `lammps_values` turns a study's `crushing` config into the
variables of workflow/lammps/crush_stage.lmp; `psd_by_number` and
`read_radius_dump` give the particle-size distributions a crushing run's file
keeps (demtriax.data.runfile).

Intervals (see lammps_styles/fix_crush.h): `check_every` [steps] is how often
the failure criterion is checked (late checks overshoot F_f and miss short
force peaks); `insert_strain` is the axial strain between insertions of fines
(until then the crushed-off volume waits in a pool: V_s dips by up to one
interval's crushing).  V_s + pool is conserved exactly either way.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from demtriax.styles import plugin_lib

_D = ctypes.POINTER(ctypes.c_double)


def _lib():
    lib = plugin_lib.load()
    lib.triax_crush_fit_line.restype = None
    lib.triax_crush_fit_line.argtypes = [ctypes.c_double, ctypes.c_double, _D]
    lib.triax_crush_range.restype = None
    lib.triax_crush_range.argtypes = [_D, _D]
    lib.triax_crush_sigma0_d.restype = ctypes.c_double
    lib.triax_crush_sigma0_d.argtypes = [_D, ctypes.c_double]
    lib.triax_crush_strength.restype = ctypes.c_double
    lib.triax_crush_strength.argtypes = [_D, ctypes.c_double, ctypes.c_ulonglong,
                                         ctypes.c_longlong, ctypes.c_longlong, ctypes.c_double]
    lib.triax_crush_force_capped.restype = ctypes.c_int
    lib.triax_crush_force_capped.argtypes = [_D, ctypes.c_double, ctypes.c_double]
    lib.triax_crush_rmw_factor.restype = ctypes.c_double
    lib.triax_crush_rmw_factor.argtypes = [ctypes.c_double]
    lib.triax_crush_compressive_strength.restype = ctypes.c_double
    lib.triax_crush_compressive_strength.argtypes = [ctypes.c_double] * 5
    lib.triax_crush_christensen.restype = ctypes.c_double
    lib.triax_crush_christensen.argtypes = [_D, ctypes.c_double, ctypes.c_double]
    return lib


# the Aio sand line of the authors' code family (crush_law.h; physics.md section 5)
AIO_LINE = (-0.5882, 1.0)


def _law(m, sigma0, d0, line):
    a, b = line
    return (ctypes.c_double * 5)(m, sigma0, d0, a, b)


def fitted_line(m, s0):
    """(a, b, x_min, x_max) of the line P_s = a x + b, x = sigma/sigma_0,d, fitted to the
    Weibull curve through (1, s0) (crush_law.h fit_line: the earlier default)."""
    out = (ctypes.c_double * 4)()
    _lib().triax_crush_fit_line(float(m), float(s0), out)
    return tuple(out)


def line_of(c: dict) -> tuple[float, float]:
    """(a, b) of a complete `crushing` section's survival line."""
    if c["survival_slope"] == "weibull_fit":
        return fitted_line(c["weibull_modulus"], c["survival_at_sigma0"])[:2]
    return float(c["survival_slope"]), float(c["survival_intercept"])


def strength_range(line) -> tuple[float, float]:
    """(x_min, x_max): sigma_f / sigma_0,d is uniform between them for the line (a, b)."""
    out = (ctypes.c_double * 2)()
    _lib().triax_crush_range(_law(1.0, 1.0, 1.0, line), out)
    return tuple(out)


def sigma0_d(d, m, sigma0, d0):
    """Size-dependent characteristic strength sigma_0 (d/d_0)^(-3/m) [Pa]."""
    return _lib().triax_crush_sigma0_d(_law(m, sigma0, d0, AIO_LINE), float(d))


def strength(d, seed, tag, m, sigma0, d0, line=AIO_LINE, k=0, f_old=0.0):
    """The sigma_f [Pa] fix crush draws for atom `tag` of diameter d at its k-th draw with
    the survival line (a, b); after a failure (f_old > 0, the old crushing force [N]) its
    force sigma_f d^2 exceeds f_old, unless even the strongest particle of this size cannot
    (`force_capped`)."""
    return _lib().triax_crush_strength(_law(m, sigma0, d0, line), float(d), int(seed),
                                       int(tag), int(k), float(f_old))


def force_capped(d, f_old, m, sigma0, d0, line=AIO_LINE) -> bool:
    """Whether no strength of diameter d [m] gives a crushing force above f_old [N]."""
    return bool(_lib().triax_crush_force_capped(_law(m, sigma0, d0, line), float(d),
                                                float(f_old)))


def rmw_factor(nu):
    """K(nu) of Russell & Muir Wood's relation of a point load to the strength (crush_law.h)."""
    return _lib().triax_crush_rmw_factor(float(nu))


def compressive_strength(f_f, d, young, nu, alpha):
    """Christensen's uniaxial compressive strength C [Pa] of a particle of diameter d [m]
    whose crushing force is f_f [N]: alpha K(nu) f_f / A, A the contact area of f_f on a
    rigid flat (crush_law.h)."""
    return _lib().triax_crush_compressive_strength(float(f_f), float(d), float(young),
                                                   float(nu), float(alpha))


def christensen(stress, c, chi):
    """Christensen's failure function (>= 1: failure) of a stress (xx yy zz xy xz yz [Pa],
    compression positive) for the compressive strength c and chi = C/T - 1."""
    arr = (ctypes.c_double * 6)(*[float(v) for v in stress])
    return _lib().triax_crush_christensen(arr, float(c), float(chi))


def lammps_values(c: dict) -> dict:
    """The variables of workflow/lammps/crush_stage.lmp and crush_segment.lmp for a
    complete `crushing` section."""
    a, b = line_of(c)
    return {
        "crush_m": float(c["weibull_modulus"]), "crush_sigma0": float(c["sigma0_Pa"]),
        "crush_d0": float(c["d0_m"]), "crush_line_a": float(a), "crush_line_b": float(b),
        "crush_criterion": c["criterion"], "crush_chi": float(c["christensen_chi"]),
        "crush_alpha": float(c["christensen_alpha"]),
        "crush_rlim": float(c["comminution_radius_m"]), "crush_every": int(c["check_every"]),
        "crush_eps": float(c["overlap_factor"]), "crush_seed": int(c["seed"]),
        "crush_insert_strain": float(c["insert_strain"]),
    }


# ----------------------------------------------------------------- run outputs

# the events file of a crushing run (fix crush keyword events; crush_stage.lmp), in its
# work folder: a row per crushing event
EVENTS_FILE = "crush_events.txt"
EVENT_COLUMNS = ("step", "axial_strain", "id", "diameter_before", "diameter_after",
                 "criterion_value", "volume_to_pool")


def read_events(path) -> dict:
    """The events file's columns (EVENT_COLUMNS) as arrays (empty ones without events)."""
    import numpy as np  # noqa: PLC0415

    rows = [line.split() for line in Path(path).read_text().splitlines()
            if line.strip() and not line.startswith("#")]
    bad = [r for r in rows if len(r) != len(EVENT_COLUMNS)]
    if bad:
        raise ValueError(f"{path}: a row of {len(bad[0])} values, not {len(EVENT_COLUMNS)} "
                         f"({' '.join(EVENT_COLUMNS)})")
    table = np.array(rows, dtype=float).reshape(-1, len(EVENT_COLUMNS))
    return {name: table[:, k] for k, name in enumerate(EVENT_COLUMNS)}


def clean_events(path, up_to_step: int) -> None:
    """Drop the events after `up_to_step` (a run resumed from its checkpoint there: it
    crushes them again); several events of one step all stay."""
    from demtriax.core.files import write_text  # noqa: PLC0415

    path = Path(path)
    if not path.exists():
        return
    lines = path.read_text().splitlines()
    kept = [ln for ln in lines if ln.startswith("#") or not ln.strip()
            or int(float(ln.split()[0])) <= up_to_step]
    write_text(path, "\n".join(kept) + "\n")


def psd_by_number(diameters_by_stage, n_points=40):
    """(points [m], passing [%] per stage): percentage by number with d <= each point,
    on a log grid from the smallest to the largest diameter of every stage."""
    points, by_number, _ = psd_stages(diameters_by_stage, n_points)
    return points, by_number


def psd_stages(diameters_by_stage, n_points=40):
    """(points [m], passing by number [%], passing by mass [%]) per stage: the share of the
    particles, and of the solid (d^3, one density), with d <= each point, on a log grid
    from the smallest to the largest diameter of every stage."""
    import numpy as np  # noqa: PLC0415

    dmin = min(float(np.min(d)) for d in diameters_by_stage)
    dmax = max(float(np.max(d)) for d in diameters_by_stage)
    points = np.geomspace(dmin, dmax, n_points)
    points[0], points[-1] = dmin, dmax
    by_number, by_mass = [], []
    for d in diameters_by_stage:
        d = np.sort(np.asarray(d, dtype=float))
        upto = np.searchsorted(d, points, side="right")
        by_number.append(100.0 * upto / len(d))
        cum = np.concatenate([[0.0], np.cumsum(d ** 3)])
        by_mass.append(100.0 * cum[upto] / cum[-1])
    return points, np.array(by_number), np.array(by_mass)


def read_radius_dump(path):
    """Radii of a `write_dump ... custom id radius` file (crush_stage.lmp)."""
    import numpy as np  # noqa: PLC0415

    return np.loadtxt(path, skiprows=9, ndmin=2)[:, 1]
