"""The contact laws of pair style triax/contact, called in the plugin itself.

`lammps_styles/contact_law.h` holds the laws as inline C++ functions; the pair
style inlines them in its force loop and `lammps_styles/contact_api.cpp` exports
them with C linkage.  This module calls those entry points through ctypes
(`demtriax.styles.plugin_lib.load()`), so tests and figures use the one implementation
the simulations run.  SI units: overlaps and radii in m, moduli in Pa, forces
in N, stiffnesses in N/m.

    normal_force(delta, rstar, G, nu, sq=0.0, sigma="sqrt2")
    normal_stiffness(...)            dF_n/ddelta
    tangential_stiffness(...)        k_t
    regime(delta, rstar, G, nu, sq, regime=None, sigma="sqrt2") -> (F_n, dF_n/ddelta, k_t, regime)
    rough_constants() -> dict        delta_1, delta_2, delta_T1, delta_T2 over sigma*, b, c
    rough_thresholds(sq, sigma)      sigma*, delta_1, delta_2, delta_T1, delta_T2 [m]
    estar(G, nu)                     E* = G/(1-nu)

`sq = 0` is the smooth simplified Hertz-Mindlin law; `sq > 0` the Otsubo et al.
(2017) rough-surface law with sigma* = sqrt(2) Sq (`sigma="sqrt2"`, default) or
sigma* = Sq (`sigma="sq"`).  The array functions accept numpy arrays for delta
and rstar (broadcast together).
"""

from __future__ import annotations

import ctypes
from functools import lru_cache

import numpy as np

from demtriax.styles import plugin_lib

_D = ctypes.c_double
_I = ctypes.c_int
_P = ctypes.POINTER(ctypes.c_double)

SIGMA_MODES = {"sqrt2": 1, "sq": 0}


@lru_cache(maxsize=None)
def _lib() -> ctypes.CDLL:
    lib = plugin_lib.load()
    try:
        for name in ("triax_normal_force", "triax_normal_stiffness", "triax_tangential_stiffness"):
            fn = getattr(lib, name)
            fn.restype = _D
            fn.argtypes = [_D, _D, _D, _D, _D, _I]
        lib.triax_estar.restype = _D
        lib.triax_estar.argtypes = [_D, _D]
        lib.triax_rough_regime.restype = _I
        lib.triax_rough_regime.argtypes = [_D, _D, _D, _D, _D, _I, _I, _P]
        lib.triax_rough_constants.restype = None
        lib.triax_rough_constants.argtypes = [_P]
        lib.triax_rough_thresholds.restype = None
        lib.triax_rough_thresholds.argtypes = [_D, _I, _P]
        lib.triax_pow_small.restype = _D
        lib.triax_pow_small.argtypes = [_D, _I]
        lib.triax_pow_small_exponent.restype = _D
        lib.triax_pow_small_exponent.argtypes = [_I]
    except AttributeError as exc:
        raise RuntimeError(f"the plugin {plugin_lib.plugin_path()} lacks the contact-law entry "
                           f"points ({exc}); rebuild it with `make plugin`") from None
    return lib


def _mode(sigma: str) -> int:
    try:
        return SIGMA_MODES[sigma]
    except KeyError:
        raise ValueError(f"contact_law: sigma must be one of {sorted(SIGMA_MODES)} "
                         f"(got {sigma!r})") from None


def _check(gmod: float, nu: float, sq: float) -> None:
    if not gmod > 0:
        raise ValueError(f"contact_law: G must be > 0 Pa (got {gmod!r})")
    if not -1.0 < nu < 0.5:
        raise ValueError(f"contact_law: nu must be in (-1, 0.5) (got {nu!r})")
    if not sq >= 0:
        raise ValueError(f"contact_law: Sq must be >= 0 m (got {sq!r})")


def _apply(name: str, delta, rstar, gmod, nu, sq, sigma):
    _check(gmod, nu, sq)
    fn = getattr(_lib(), name)
    mode = _mode(sigma)
    d, r = np.broadcast_arrays(np.asarray(delta, dtype=float), np.asarray(rstar, dtype=float))
    out = np.array([fn(float(a), float(b), float(gmod), float(nu), float(sq), mode)
                    for a, b in zip(d.ravel(), r.ravel())]).reshape(d.shape)
    return float(out) if out.ndim == 0 else out


def normal_force(delta, rstar, gmod, nu, sq=0.0, sigma="sqrt2"):
    """F_n(delta) [N]."""
    return _apply("triax_normal_force", delta, rstar, gmod, nu, sq, sigma)


def normal_stiffness(delta, rstar, gmod, nu, sq=0.0, sigma="sqrt2"):
    """Tangent normal stiffness dF_n/ddelta [N/m]."""
    return _apply("triax_normal_stiffness", delta, rstar, gmod, nu, sq, sigma)


def tangential_stiffness(delta, rstar, gmod, nu, sq=0.0, sigma="sqrt2"):
    """Tangential stiffness k_t [N/m]."""
    return _apply("triax_tangential_stiffness", delta, rstar, gmod, nu, sq, sigma)


def regime(delta, rstar, gmod, nu, sq, which=None, sigma="sqrt2"):
    """One regime of the rough law at delta: (F_n, dF_n/ddelta, k_t, regime of delta).

    `which` = 1 (asperities), 2 (transition) or 3 (shifted Hertz) evaluates that
    regime's formula whatever delta is (to compare regimes at a threshold);
    None evaluates the regime the law selects.
    """
    _check(gmod, nu, sq)
    if not sq > 0:
        raise ValueError("contact_law.regime: the rough law needs Sq > 0")
    out = (ctypes.c_double * 3)()
    lib = _lib()
    sel = lib.triax_rough_regime(float(delta), float(rstar), float(gmod), float(nu), float(sq),
                                 _mode(sigma), 0 if which is None else int(which), out)
    if which is None:
        sel2 = lib.triax_rough_regime(float(delta), float(rstar), float(gmod), float(nu),
                                      float(sq), _mode(sigma), sel, out)
        assert sel2 == sel
    elif which not in (1, 2, 3):
        raise ValueError(f"contact_law.regime: which must be 1, 2, 3 or None (got {which!r})")
    return out[0], out[1], out[2], sel


def rough_constants() -> dict:
    """The dimensionless constants of the rough law (independent of R*, E*, sigma*)."""
    out = (ctypes.c_double * 6)()
    _lib().triax_rough_constants(out)
    keys = ("delta1_over_sigma", "delta2_over_sigma", "deltaT1_over_sigma",
            "deltaT2_over_sigma", "b", "c")
    return dict(zip(keys, list(out)))


def rough_thresholds(sq: float, sigma: str = "sqrt2") -> dict:
    """sigma*, delta_1, delta_2, delta_T1, delta_T2 [m] for roughness Sq [m]."""
    out = (ctypes.c_double * 5)()
    _lib().triax_rough_thresholds(float(sq), _mode(sigma), out)
    return dict(zip(("sigma_star", "delta1", "delta2", "deltaT1", "deltaT2"), list(out)))


def estar(gmod: float, nu: float) -> float:
    """E* = G/(1-nu) [Pa], as the pair style computes it."""
    _check(gmod, nu, 0.0)
    return _lib().triax_estar(float(gmod), float(nu))


def pow_small(x: float, which: int) -> float:
    """x**q by the table-based power of the rough law (q = c - 5/2 for which=1, b - 3/2 for 2)."""
    return _lib().triax_pow_small(float(x), int(which))


def pow_small_exponent(which: int) -> float:
    """The exponent q of pow_small(x, which)."""
    return _lib().triax_pow_small_exponent(int(which))
