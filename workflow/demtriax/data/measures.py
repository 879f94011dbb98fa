"""The measures of one run, from its series: the one place they are computed.

`run_measures(series, ...)` gives the critical state (demtriax.data.critical_state), the
micro-scale means over the critical-state window, peaks, the initial secant shear
modulus, the inertial number and the extremes the stability benchmark looks at.  The
run file stores them (demtriax.data.runfile), gather copies them into study.nc, and the
benchmarks read them from the same function.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from demtriax.data.critical_state import (
    InsufficientDataError,
    critical_state,
    secant_shear_modulus,
    stress_ratio,
)
from demtriax.physics.timestep import inertial_number

# the quasi-static limit of the inertial number the paper cites
I_QUASI_STATIC = 1.0e-4

# name: (units, long name) of every measure
MEASURES: dict[str, tuple[str, str]] = {
    "p_cs": ("Pa", "mean effective stress at critical state"),
    "q_cs": ("Pa", "deviator stress at critical state"),
    "M_cs": ("1", "critical-state stress ratio q_cs/p_cs"),
    "e_cs": ("1", "void ratio at critical state"),
    "cs_reached": ("1", "critical state reached (1) or not (0)"),
    "cs_strain_start": ("1", "axial strain where the critical-state window starts"),
    "cs_n_samples": ("1", "outputs in the critical-state window"),
    "cs_p_trend": ("1", "trend of p' over the critical-state window, relative, per 1 % of "
                        "axial strain"),
    "cs_p_trend_bound": ("1", "largest |end| of the 95 % interval of cs_p_trend"),
    "cs_q_trend": ("1", "trend of q over the critical-state window, relative, per 1 % of "
                        "axial strain"),
    "cs_q_trend_bound": ("1", "largest |end| of the 95 % interval of cs_q_trend"),
    "cs_e_trend": ("1", "trend of the void ratio over the critical-state window, per 1 % of "
                        "axial strain"),
    "cs_e_trend_bound": ("1", "largest |end| of the 95 % interval of cs_e_trend"),
    "coordination_cs": ("1", "coordination number Z, mean over the critical-state window"),
    "mech_coordination_cs": ("1", "mechanical coordination number Z_m, mean over the "
                                  "critical-state window"),
    "fabric_dev_cs": ("1", "deviatoric fabric, mean over the critical-state window"),
    "overlap_mean_cs": ("1", "mean overlap / mean radius, mean over the critical-state window"),
    "overlap_max_cs": ("1", "largest overlap / mean radius, mean over the critical-state window"),
    "vol_strain_cs": ("1", "volumetric strain, mean over the critical-state window"),
    "fabric_dev_peak": ("1", "largest deviatoric fabric of the run"),
    "fabric_dev_peak_strain": ("1", "axial strain of the largest deviatoric fabric"),
    "overlap_max_peak": ("1", "largest maximum overlap / mean radius of the run"),
    "stress_ratio_peak": ("1", "largest stress ratio q/p' of the run"),
    "stress_ratio_peak_strain": ("1", "axial strain of the largest stress ratio"),
    "q_peak": ("Pa", "largest deviator stress of the run"),
    "G_sec_initial": ("Pa", "secant shear modulus (1/3) dq/deps_q at the first output after "
                            "the start of shearing"),
    "G_sec_initial_strain": ("1", "triaxial shear strain of G_sec_initial"),
    "inertial_number_max": ("1", "largest inertial number during shearing"),
    "strain_rate_min": ("s-1", "smallest axial strain rate of the outputs"),
    "strain_rate_max": ("s-1", "largest axial strain rate of the outputs"),
    "timestep_s_min": ("s", "smallest time step of the outputs"),
    "timestep_s_max": ("s", "largest time step of the outputs"),
    "timestep_stiffness_ratio_max": ("1", "largest ratio of the time step to the smallest "
                                     "particle step sqrt(m/K) (the stability margin; a "
                                     "mass on a spring is stable below 2)"),
    "inertial_number_min": ("1", "smallest inertial number during shearing"),
    "inertial_number_cs": ("1", "inertial number, mean over the critical-state window"),
    "inertial_fraction_above_limit": ("1", "fraction of outputs with I above 1e-4"),
    "inertial_below_limit_from_strain": ("1", "axial strain after which I stays at or below "
                                              "1e-4"),
    "series_strain_step": ("1", "median axial-strain step between outputs of the series"),
    "series_first_strain": ("1", "the first positive axial strain of the series' outputs"),
    "strain_end": ("1", "axial strain of the last output"),
    "e_start": ("1", "void ratio at the start of shearing"),
    "p_start": ("Pa", "mean effective stress at the start of shearing"),
    "p_min": ("Pa", "smallest mean effective stress of the series"),
    "overlap_mean_max": ("1", "largest mean overlap / mean radius of the series"),
    "servo_error_max": ("1", "largest relative servo error of the series"),
    "vol_strain_end": ("1", "volumetric strain at the last output (compression positive)"),
    "vol_strain_max_abs": ("1", "largest |volumetric strain| of the run"),
    # the BM path (NaN on the others)
    "bm_air_fraction": ("1", "air in the pore fluid, (1 - S_r) n0, as a fraction of the volume"),
    "bm_air_used": ("1", "largest |volumetric strain| over the air volume"),
    "bm_beyond_air": ("1", "the run dilated or contracted beyond its air, outside the BM "
                           "method's criterion (1) or not (0)"),
    "bm_bound_active_fraction": ("1", "share of the steps with the bound on the volume change "
                                   "active"),
    "bm_air_bound_fraction": ("1", "share of the steps where the air-volume criterion set the "
                                "bound"),
}


def _stat(fn, values) -> float:
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).any():
        return math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(fn(values))


def run_measures(series: dict, window: float, rate_tol: float, e_tol: float,
                 strain_rate: float, d50: float, density: float, check_e: bool = True) -> dict:
    """Every measure of MEASURES for one run's series (column name -> values).

    check_e: the critical-state test looks at the void ratio too (the run's path moves
    the volume: demtriax.plan.registry).  A series too short for the critical-state window
    has NaN critical-state values, cs_reached 0 and the reason in `cs_status` (else "ok").
    """
    col = {k: np.asarray(v, dtype=float) for k, v in series.items()}
    ea, p, q = col["axial_strain"], col["p_eff"], col["q"]
    out = {}
    try:
        cs = critical_state(ea, p, q, col["void_ratio"], window=window, rate_tol=rate_tol,
                            e_tol=e_tol, check_e=check_e)
        out["cs_status"] = "ok"
        in_window = ea >= cs["strain_start"] - 1e-12
    except InsufficientDataError as exc:
        cs = {k: math.nan for k in ("p_cs", "q_cs", "M_cs", "e_cs", "strain_start",
                                    "p_trend", "p_trend_bound", "q_trend", "q_trend_bound",
                                    "e_trend", "e_trend_bound")}
        cs.update(cs_reached=False, n_samples=0)
        out["cs_status"] = f"not determined: {exc}"
        in_window = np.zeros(ea.size, dtype=bool)
    out.update(p_cs=cs["p_cs"], q_cs=cs["q_cs"], M_cs=cs["M_cs"], e_cs=cs["e_cs"],
               cs_reached=int(bool(cs["cs_reached"])), cs_strain_start=cs["strain_start"],
               cs_n_samples=int(cs["n_samples"]),
               **{f"cs_{k}": cs[k] for k in ("p_trend", "p_trend_bound", "q_trend",
                                             "q_trend_bound", "e_trend", "e_trend_bound")})
    for name in ("coordination", "mech_coordination", "fabric_dev", "overlap_mean",
                 "overlap_max", "vol_strain"):
        out[f"{name}_cs"] = (_stat(np.nanmean, col[name][in_window]) if in_window.any()
                             else math.nan)

    def peak(values):
        if not np.isfinite(values).any():
            return math.nan, math.nan
        i = int(np.nanargmax(values))
        return float(values[i]), float(ea[i])

    out["fabric_dev_peak"], out["fabric_dev_peak_strain"] = peak(col["fabric_dev"])
    out["overlap_max_peak"] = _stat(np.nanmax, col["overlap_max"])
    out["stress_ratio_peak"], out["stress_ratio_peak_strain"] = peak(
        np.asarray(stress_ratio(q, p), dtype=float))
    out["q_peak"] = _stat(np.nanmax, q)
    eq = col["shear_strain"]
    g = secant_shear_modulus(q, eq) if q.size else np.array([])
    ok = np.flatnonzero(np.isfinite(g))
    out["G_sec_initial"] = float(g[ok[0]]) if ok.size else math.nan
    out["G_sec_initial_strain"] = float(eq[ok[0]] - eq[0]) if ok.size else math.nan

    # the applied rate of every output (it follows p' with shear.inertial_number)
    rate = col["axial_strain_rate"] if "axial_strain_rate" in col else strain_rate
    i_num = np.asarray(inertial_number(rate, d50, density, p), dtype=float)
    sheared = np.isfinite(i_num) & (ea > 0)
    over = sheared & (i_num > I_QUASI_STATIC)
    above = np.flatnonzero(over)
    out["inertial_number_max"] = _stat(np.nanmax, i_num)
    out["inertial_number_min"] = _stat(np.nanmin, i_num[sheared]) if sheared.any() else math.nan
    out["inertial_number_cs"] = (_stat(np.nanmean, i_num[in_window & sheared])
                                 if (in_window & sheared).any() else math.nan)
    out["inertial_fraction_above_limit"] = (float(over.sum() / sheared.sum()) if sheared.any()
                                            else math.nan)
    out["inertial_below_limit_from_strain"] = (
        (float(ea[above[-1] + 1]) if above[-1] + 1 < ea.size else math.nan) if above.size
        else 0.0)
    steps = np.diff(ea)
    steps = steps[steps > 0]
    out["series_strain_step"] = float(np.median(steps)) if steps.size else math.nan
    out["series_first_strain"] = float(ea[ea > 0].min()) if (ea > 0).any() else math.nan
    out["strain_end"] = float(ea[-1])
    out["e_start"] = float(col["void_ratio"][0])
    out["p_start"] = float(p[0])
    out["p_min"] = _stat(np.nanmin, p)
    out["overlap_mean_max"] = _stat(np.nanmax, col["overlap_mean"])
    out["servo_error_max"] = _stat(np.nanmax, np.abs(col["servo_error"]))
    for name, column in (("strain_rate", "axial_strain_rate"), ("timestep_s", "dt_s")):
        v = np.asarray(col.get(column, [math.nan]), dtype=float)
        out[f"{name}_min"], out[f"{name}_max"] = _stat(np.nanmin, v), _stat(np.nanmax, v)
    # the time step against the smallest particle step sqrt(m/K) (stable below about 2)
    with np.errstate(invalid="ignore", divide="ignore"):    # NaN where no contact was seen
        ratio = (np.asarray(col["dt_s"], dtype=float)
                 / np.asarray(col["particle_step_min_s"], dtype=float)
                 if "particle_step_min_s" in col else np.array([math.nan]))
    out["timestep_stiffness_ratio_max"] = _stat(np.nanmax, ratio)
    out.update(bm_measures(col))
    return out


def bm_measures(col: dict) -> dict:
    """The volume change against the air in the pore fluid, and how much the BM bound
    acted (the BM columns' values at the last output; NaN where a run has none)."""
    ev = col["vol_strain"]
    out = {"vol_strain_end": float(ev[-1]), "vol_strain_max_abs": _stat(np.nanmax, np.abs(ev))}

    def last(name):
        v = np.asarray(col.get(name, [math.nan]), dtype=float)
        return float(v[-1]) if v.size else math.nan

    air = last("bm_air_volume")
    out["bm_air_fraction"] = air
    # no air (S_r = 1): undefined, the run is near-CV
    out["bm_air_used"] = (out["vol_strain_max_abs"] / air if math.isfinite(air) and air > 0
                          else math.nan)
    # beyond the air by more than the volume's rounding drift over a run (about 1e-9: the
    # fix never lets |eps_v| pass the air with the criterion on); with S_r = 1 there is no
    # air, so the water's own compression counts as beyond it
    out["bm_beyond_air"] = (int(out["vol_strain_max_abs"] > air * (1 + 1e-6) + 1e-8)
                            if math.isfinite(air) else math.nan)
    out["bm_bound_active_fraction"] = last("bm_bound_active_share")
    out["bm_air_bound_fraction"] = last("bm_air_bound_share")
    return out
