"""Time step, inertial number and step counts (SI units throughout).

- Rayleigh critical step: dt_R = pi R_min sqrt(rho/G) / (0.1631 nu + 0.8766)
  [s], with R_min [m], rho [kg/m^3], G [Pa], nu [-].
- Time step used: dt = f * dt_R with 0 < f <= 1 (physics.md suggests 0.1-0.3,
  to be set by a stability benchmark).
- Inertial number: I = eps_dot * d50 * sqrt(rho / p') [-], with eps_dot
  [1/s], d50 [m], rho [kg/m^3], p' [Pa].
- Steps to reach a strain: ceil(eps / (eps_dot * dt)).
"""

from __future__ import annotations

import math

import numpy as np


def _positive(name: str, value) -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise ValueError."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"timestep: {name} must be a number > 0 (got {value!r})") from None
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"timestep: {name} must be finite and > 0 (got {value!r})")
    return x


def rayleigh_timestep(
    r_min: float, density: float, shear_modulus: float, poisson_ratio: float
) -> float:
    """Rayleigh critical time step [s].

    dt_R = pi * R_min * sqrt(rho / G) / (0.1631 * nu + 0.8766), for the
    smallest radius R_min [m], density rho [kg/m^3], shear modulus G [Pa] and
    Poisson's ratio nu (-1 < nu < 0.5).
    """
    r = _positive("r_min", r_min)
    rho = _positive("density", density)
    g = _positive("shear_modulus", shear_modulus)
    nu = float(poisson_ratio)
    if not (-1.0 < nu < 0.5):
        raise ValueError(
            f"timestep: poisson_ratio must be in (-1, 0.5) (got {poisson_ratio!r})"
        )
    return math.pi * r * math.sqrt(rho / g) / (0.1631 * nu + 0.8766)


MAX_FRACTION = 20.0


def timestep(
    r_min: float,
    density: float,
    shear_modulus: float,
    poisson_ratio: float,
    fraction: float,
) -> float:
    """Time step [s] = fraction * Rayleigh step.

    Studies use 0 < fraction <= 1 (the config schema's range; 0.1-0.3 typical);
    the stability benchmark goes up to MAX_FRACTION to find where runs blow up.
    """
    f = float(fraction)
    if not (0.0 < f <= MAX_FRACTION):
        raise ValueError(
            f"timestep: fraction of the Rayleigh step must be in (0, {MAX_FRACTION:g}], typically "
            f"0.1-0.3 (got {fraction!r})"
        )
    return f * rayleigh_timestep(r_min, density, shear_modulus, poisson_ratio)


def inertial_number(strain_rate, d50, density, p_eff):
    """Inertial number I = |eps_dot| * d50 * sqrt(rho / p') [-].

    ``strain_rate`` [1/s] (its magnitude is used, so either sign convention
    works), ``d50`` [m], ``density`` [kg/m^3] and ``p_eff`` [Pa] may be
    scalars or numpy arrays (broadcast together). Where p' <= 0 (or is nan)
    the inertial number is undefined and nan is returned there, not an error,
    because this is applied to whole time series that may start unloaded.
    Returns a float for scalar inputs, else an array.
    """
    rate = np.abs(np.asarray(strain_rate, dtype=float))
    d = np.asarray(d50, dtype=float)
    rho = np.asarray(density, dtype=float)
    p = np.asarray(p_eff, dtype=float)
    if np.any(d <= 0) or np.any(rho <= 0):
        raise ValueError(
            f"timestep: inertial_number needs d50 > 0 m and density > 0 kg/m^3 "
            f"(got d50={d50!r}, density={density!r})"
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        safe_p = np.where(p > 0, p, np.nan)
        out = rate * d * np.sqrt(rho / safe_p)
    return float(out) if out.ndim == 0 else out


def rate_for_inertial_number(inertial, d50, density, p_eff):
    """The axial rate [1/s] at which a shear at p' [Pa] has inertial number I: the inverse
    of `inertial_number`, I sqrt(p'/rho) / d50.  The shear stage's own update of the rate
    is fix triax's (lammps_styles/step_law.h, inertial_rate); a test checks that both
    agree.  This one serves the config's start rate and the cost model, which must work
    before the plugin is built."""
    i = _positive("inertial_number", inertial)
    d = _positive("d50", d50)
    rho = _positive("density", density)
    p = _positive("p_eff", p_eff)
    return i * math.sqrt(p / rho) / d


def rate_limits(shear: dict) -> tuple[float, float]:
    """The lowest and highest axial rate of a shear run [1/s] from its `shear` settings:
    strain_rate alone for a fixed rate; strain_rate and max_strain_rate (null: 100 x) with
    inertial_number (their order is checked once, when the config loads: demtriax.plan.study)."""
    lo = float(shear["strain_rate"])
    if shear["inertial_number"] is None:
        return lo, lo
    return lo, float(shear["max_strain_rate"] or 100.0 * lo)


def shear_rate(shear: dict, density, d50, p_eff):
    """The rate law of a shear run, in one place: the axial rate [1/s] at p' [Pa] (a number
    or an array) for its `shear` settings: strain_rate when the rate is fixed; with
    inertial_number I, the rate that holds I there, I sqrt(p'/rho)/d50, within
    `rate_limits`.  The run itself follows it in fix triax (step_law.h, inertial_rate,
    rate_change per update); the start rate, the stationarity scales and the cost model
    take it from here."""
    lo, hi = rate_limits(shear)
    p = np.asarray(p_eff, dtype=float)
    if shear["inertial_number"] is None:
        out = np.full_like(p, lo)
    else:
        out = np.clip(float(shear["inertial_number"]) * np.sqrt(p / float(density))
                      / float(d50), lo, hi)
    return float(out) if out.ndim == 0 else out


def steps_for_strain(strain: float, strain_rate: float, dt: float) -> int:
    """Number of time steps to reach ``strain`` [-] at ``strain_rate`` [1/s] with step ``dt`` [s].

    ceil(strain / (strain_rate * dt)). A quotient within 1e-9 (relative) of an
    integer is taken as that integer, so float round-off (e.g. 0.1/(1*0.001)
    = 100.00000000000001) does not add a step.
    """
    eps = _positive("strain", strain)
    rate = _positive("strain_rate", strain_rate)
    h = _positive("dt", dt)
    q = eps / (rate * h)
    nearest = round(q)
    if nearest >= 1 and abs(q - nearest) <= 1e-9 * q:
        return int(nearest)
    return int(math.ceil(q))
