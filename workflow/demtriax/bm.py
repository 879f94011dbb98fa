"""The bulk-modulus (BM) method: air in the pore fluid (physics.md section 4).

The update rule is implemented once, in C++ (lammps_styles/bm_law.h), where
fix triax inlines it; these wrappers call that code through the plugin's C
entry points.  `fix_values` turns a study's `bm` config into the values of
the fix's keywords, scaling the per-step constants to the run's step if asked.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from . import plugin_lib

_D = ctypes.POINTER(ctypes.c_double)


def _lib():
    lib = plugin_lib.load()
    lib.triax_bm_fluid_bulk_modulus.restype = ctypes.c_double
    lib.triax_bm_fluid_bulk_modulus.argtypes = [ctypes.c_double] * 3
    lib.triax_bm_steps.restype = None
    lib.triax_bm_steps.argtypes = [_D, _D, ctypes.c_int, _D, _D, _D, _D]
    return lib


def fluid_bulk_modulus(p_abs, s_r, k_w):
    """K_f [Pa] from 1/K_f = 1/K_w + (1 - S_r)/P_a (Eq. 7); vectorised over p_abs."""
    f = _lib().triax_bm_fluid_bulk_modulus
    p = np.asarray(p_abs, dtype=float)
    out = np.array([f(float(x), float(s_r), float(k_w)) for x in p.ravel()]).reshape(p.shape)
    return float(out) if out.ndim == 0 else out


@dataclass
class Params:
    """The constants of the update rule, per step (the fix's keywords)."""

    kw: float
    sr: float
    patm: float
    pmin_factor: float
    p_max: float
    cap: float
    dissipation: float
    ctf: float

    @classmethod
    def from_config(cls, bm_cfg: dict, p_max: float, **overrides) -> "Params":
        """From a (complete) config's `bm` section, per step as given (no rescaling)."""
        c = bm_cfg
        return cls(**{"kw": c["K_w"], "sr": c["S_r"], "patm": c["P_atm"],
                      "pmin_factor": c["min_pressure_factor"], "p_max": p_max,
                      "cap": c["max_vol_strain_per_step"],
                      "dissipation": c["stored_strain_dissipation"],
                      "ctf": c["continuous_time_factor"], **overrides})

    def array(self) -> np.ndarray:
        return np.array([self.kw, self.sr, self.patm, self.pmin_factor, self.p_max, self.cap,
                         self.dissipation, self.ctf], dtype=float)


def steps(params: Params, dsig3, porosity, state=None):
    """Run the update rule over increments of sigma'_3 (one per step).

    Returns (applied strain per step, state per step as a (n, 5) array of
    u, P_a, K_f, stored strain, cap active).  `porosity` is (V - V_s)/V per step
    (a scalar is broadcast).
    """
    d = np.ascontiguousarray(dsig3, dtype=float)
    n = d.size
    por = np.ascontiguousarray(np.broadcast_to(np.asarray(porosity, dtype=float), d.shape))
    st = np.array(state if state is not None else
                  [0.0, params.patm, fluid_bulk_modulus(params.patm, params.sr, params.kw), 0.0, 0.0],
                  dtype=float)
    out = np.zeros(n)
    out_state = np.zeros((n, 5))
    prm = params.array()
    _lib().triax_bm_steps(prm.ctypes.data_as(_D), st.ctypes.data_as(_D), n, d.ctypes.data_as(_D),
                          por.ctypes.data_as(_D), out.ctypes.data_as(_D),
                          out_state.ctypes.data_as(_D))
    return out, out_state


def step_scale(bm_cfg: dict, strain_rate: float, r_min: float) -> float:
    """How many steps of the reference scene one step of this run stands for.

    The paper's per-step cap and dissipation were set for its own scene
    (rate 1 /s, R_min 0.05 mm).  With `reference_scene: {strain_rate, r_min}`,
    a run whose steps cover more axial strain (a faster rate, a larger R_min,
    so a larger step at the same f and G) applies them per equivalent step:
    scale = (rate/rate_ref) * (r_min/r_min_ref).  Without it, scale = 1.
    """
    ref = bm_cfg["reference_scene"]
    if not ref:
        return 1.0
    return (strain_rate / ref["strain_rate"]) * (r_min / ref["r_min"])


def fix_values(bm_cfg: dict, strain_rate: float, r_min: float) -> dict:
    """fix triax's bm keywords (kw, sr, patm, pmin, cap, dissipation, ctf) for this run,
    from a complete config's `bm` section, the per-step constants rescaled by step_scale."""
    c = bm_cfg
    s = step_scale(c, strain_rate, r_min)
    return {"kw": c["K_w"], "sr": c["S_r"], "patm": c["P_atm"], "pmin": c["min_pressure_factor"],
            "cap": c["max_vol_strain_per_step"] * s,
            "dissipation": c["stored_strain_dissipation"] ** s,
            "ctf": c["continuous_time_factor"]}
