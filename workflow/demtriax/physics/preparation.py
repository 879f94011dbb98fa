"""The preparation's preload (preparation.preload_ratio; physics.md, Preparation).

A frictionless packing compressed to sigma'_0 creeps toward a static state for a long
time when p'/E* is small (the stiff 29 GPa grains at 150 kPa: p'/E* = 4.1e-6). Made
stationary first at k sigma'_0 and then unloaded, it is static sooner
(reports/bench-prep/). `auto` preloads to the normalised stress PRELOAD_STRESS_OVER_ESTAR,
where that is above sigma'_0, and not at all where it is not:

    k = max(1, PRELOAD_STRESS_OVER_ESTAR * E* / sigma'_0),   E* = G / (1 - nu)

PRELOAD_STRESS_OVER_ESTAR = 4.14e-5 gives k = 10 at G = 29 GPa, nu = 0.2 and 150 kPa,
the preload the benchmark found harmless on e0 there (10 samples); at 1.46 GPa it gives
no preload, where k = 10 was measured to densify the start (e0 by -0.004) and raise
p'_cs by 11 %. Between the two G, k is interpolated by this rule, not measured.
"""

from __future__ import annotations

AUTO = "auto"
PRELOAD_STRESS_OVER_ESTAR = 4.14e-5


def preload_ratio(setting, shear_modulus: float, poisson_ratio: float, stress: float) -> float:
    """The preload ratio k >= 1 of a preparation: a number as given, or `auto` (above)."""
    if setting == AUTO:
        estar = float(shear_modulus) / (1.0 - float(poisson_ratio))
        return max(1.0, PRELOAD_STRESS_OVER_ESTAR * estar / float(stress))
    if isinstance(setting, bool) or not isinstance(setting, (int, float)) or setting < 1:
        raise ValueError(f"preparation.preload_ratio: {setting!r} is not valid; "
                         "give a number >= 1 or 'auto'")
    return float(setting)
