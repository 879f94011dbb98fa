"""The bulk-modulus (BM) method: air in the pore fluid (physics.md section 4).

The update rule is implemented once, in C++ (lammps_styles/bm_law.h), where
fix triax inlines it; these wrappers call that code through the plugin's C
entry points.  `fix_values` turns a study's `bm` config into the values of
the fix's keywords.

The bound on the volume change is per unit of axial strain (the largest
dilatancy rate D = |d eps_v/d eps_a| a step may apply), and the stored excess
decays with axial strain, so neither depends on the time step or the strain
rate.  The paper gives its bound per time step (2.3e-9, and 0.9999 on the
store); `paper_scene_bounds` turns them into D and a decay strain through the
axial strain per step of the paper's scene: its rate (1 /s) times f * dt_R
of its smallest radius (0.05 mm) at the run's G and material, with f = 0.2
assumed (the paper gives neither f nor its time step).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from demtriax.physics.timestep import timestep
from demtriax.styles import plugin_lib

_D = ctypes.POINTER(ctypes.c_double)
PAPER_SCENE = "paper_scene"
# the state the C entry point carries: u, P_a, K_f, stored, capped, air_bound, bound
STATE_FIELDS = ("u", "p_abs", "kf", "stored", "capped", "air_bound", "bound")


def _lib(plugin=None):
    lib = plugin_lib.load(str(plugin) if plugin else None)
    lib.triax_bm_fluid_bulk_modulus.restype = ctypes.c_double
    lib.triax_bm_fluid_bulk_modulus.argtypes = [ctypes.c_double] * 3
    lib.triax_bm_air_volume.restype = ctypes.c_double
    lib.triax_bm_air_volume.argtypes = [ctypes.c_double] * 2
    lib.triax_bm_fluid_strain.restype = ctypes.c_double
    lib.triax_bm_fluid_strain.argtypes = [ctypes.c_double] * 4
    lib.triax_bm_cyclic_step.restype = ctypes.c_double
    lib.triax_bm_cyclic_step.argtypes = [_D, _D] + [ctypes.c_double] * 5
    lib.triax_bm_steps.restype = None
    lib.triax_bm_steps.argtypes = [_D, _D, ctypes.c_int, _D, _D, _D, _D, _D]
    return lib


def fluid_bulk_modulus(p_abs, s_r, k_w, plugin=None):
    """K_f [Pa] from 1/K_f = 1/K_w + (1 - S_r)/P_a (Eq. 7); vectorised over p_abs.
    `plugin`: the library to take the law from (default: plugin_lib.plugin_path())."""
    f = _lib(plugin).triax_bm_fluid_bulk_modulus
    p = np.asarray(p_abs, dtype=float)
    out = np.array([f(float(x), float(s_r), float(k_w)) for x in p.ravel()]).reshape(p.shape)
    return float(out) if out.ndim == 0 else out


def fluid_strain(ctf: float, du: float, kf: float, porosity: float, plugin=None) -> float:
    """The compressive volumetric strain of Eq. 6 for one step's du [Pa]: ctf (du/K_f) n."""
    return _lib(plugin).triax_bm_fluid_strain(float(ctf), float(du), float(kf), float(porosity))


def cyclic_step(params: Params, state: np.ndarray, dsig3: float, porosity: float, eps_v: float,
                skeleton: float, gain: float) -> float:
    """One step of the cyclic rule (bm_law.h cyclic_step): the volumetric strain applied;
    `state` (7 values of STATE_FIELDS, `stored` the residual) is updated in place."""
    prm = params.array()
    return _lib().triax_bm_cyclic_step(prm.ctypes.data_as(_D), state.ctypes.data_as(_D),
                                       float(dsig3), float(porosity), float(eps_v),
                                       float(skeleton), float(gain))


def initial_state(params: Params) -> np.ndarray:
    """The state of the rule at the start of shearing (u = 0, P_a = P_atm)."""
    return np.array([0.0, params.patm, fluid_bulk_modulus(params.patm, params.sr, params.kw),
                     0.0, 0.0, 0.0, params.dilatancy], dtype=float)


def air_volume(s_r: float, porosity: float) -> float:
    """The air in the pore fluid as a fraction of the total volume: (1 - S_r) n."""
    return _lib().triax_bm_air_volume(float(s_r), float(porosity))


def paper_scene_step(bm_cfg: dict, density: float, poisson_ratio: float,
                     shear_modulus: float) -> float:
    """Axial strain per time step of the paper's scene (bm.paper_scene) at this G."""
    sc = bm_cfg["paper_scene"]
    dt = timestep(sc["r_min"], density, shear_modulus, poisson_ratio, sc["timestep_fraction"])
    return sc["strain_rate"] * dt


def paper_scene_bounds(bm_cfg: dict, density: float, poisson_ratio: float,
                       shear_modulus: float) -> tuple[float, float]:
    """(D, decay strain): bm.max_dilatancy_rate and bm.stored_decay_strain, each the
    value given or, as `paper_scene`, the paper's per-step constant taken per axial
    strain of a step of its scene: D = cap/d_eps_a, decay = d_eps_a/(-ln dissipation)."""
    sc = bm_cfg["paper_scene"]
    d_eps = paper_scene_step(bm_cfg, density, poisson_ratio, shear_modulus)
    rate = bm_cfg["max_dilatancy_rate"]
    decay = bm_cfg["stored_decay_strain"]
    if rate == PAPER_SCENE:
        rate = sc["max_vol_strain_per_step"] / d_eps
    if decay == PAPER_SCENE:
        decay = d_eps / -math.log(sc["stored_strain_dissipation"])
    return float(rate), float(decay)


@dataclass
class Params:
    """The constants of the update rule (the fix's keywords); air < 0: no air criterion."""

    kw: float
    sr: float
    patm: float
    pmin_factor: float
    p_max: float
    dilatancy: float
    decay_strain: float
    ctf: float
    air: float = -1.0
    final_strain: float = 1.0

    def array(self) -> np.ndarray:
        return np.array([self.kw, self.sr, self.patm, self.pmin_factor, self.p_max,
                         self.dilatancy, self.decay_strain, self.ctf, self.air,
                         self.final_strain], dtype=float)


def steps(params: Params, dsig3, porosity, d_eps_a, state=None):
    """Run the update rule over increments of sigma'_3 and of axial strain (one per step),
    from zero strain.

    Returns (applied strain per step, state per step as an (n, 7) array of
    STATE_FIELDS).  `porosity` is (V - V_s)/V per step, `d_eps_a` the axial strain of
    each step (scalars are broadcast).
    """
    d = np.ascontiguousarray(dsig3, dtype=float)
    n = d.size
    por = np.ascontiguousarray(np.broadcast_to(np.asarray(porosity, dtype=float), d.shape))
    dea = np.ascontiguousarray(np.broadcast_to(np.asarray(d_eps_a, dtype=float), d.shape))
    st = np.array(state if state is not None else
                  [0.0, params.patm, fluid_bulk_modulus(params.patm, params.sr, params.kw), 0.0,
                   0.0, 0.0, params.dilatancy], dtype=float)
    out = np.zeros(n)
    out_state = np.zeros((n, len(STATE_FIELDS)))
    prm = params.array()
    _lib().triax_bm_steps(prm.ctypes.data_as(_D), st.ctypes.data_as(_D), n, d.ctypes.data_as(_D),
                          por.ctypes.data_as(_D), dea.ctypes.data_as(_D),
                          out.ctypes.data_as(_D), out_state.ctypes.data_as(_D))
    return out, out_state


def fix_values(bm_cfg: dict, material: dict, shear_modulus: float, final_strain: float) -> dict:
    """fix triax's bm keywords (kw, sr, patm, pmin, dilatancy, decay, ctf, air, final) for a
    run of this G and final strain, from a complete config's `bm` and `material`."""
    c = bm_cfg
    rate, decay = paper_scene_bounds(c, material["density"], material["poisson_ratio"],
                                     shear_modulus)
    return {"kw": c["K_w"], "sr": c["S_r"], "patm": c["P_atm"], "pmin": c["min_pressure_factor"],
            "dilatancy": rate, "decay": decay, "ctf": c["continuous_time_factor"],
            "air": "on" if c["air_volume_criterion"] else "off", "final": float(final_strain)}


def cyclic_fix_values(bm_cfg: dict, material: dict, shear_modulus: float, saturation: float,
                      dilatancy) -> dict:
    """fix triax's bm keywords for a cyclic run (no final: in cyclic loading the axial
    strain is not monotonic, and the air criterion bounds |eps_v| itself, bm_law.h): the
    study's bm constants with the run's S_r, and runs.cyclic.dilatancy as D ("none": no
    bound per unit axial strain travelled, `inf`)."""
    values = fix_values({**bm_cfg, "S_r": saturation}, material, shear_modulus, 1.0)
    del values["final"]
    values["dilatancy"] = "inf" if dilatancy == "none" else float(dilatancy)
    return values


def params(values: dict, p_max: float, porosity0: float) -> Params:
    """The Params of the update rule from fix_values() (the air volume from the
    porosity at the start of shearing), as the fix sets them."""
    v = values
    return Params(kw=v["kw"], sr=v["sr"], patm=v["patm"], pmin_factor=v["pmin"], p_max=p_max,
                  dilatancy=float(v["dilatancy"]), decay_strain=v["decay"], ctf=v["ctf"],
                  air=air_volume(v["sr"], porosity0) if v["air"] == "on" else -1.0,
                  final_strain=v.get("final", Params.final_strain))
