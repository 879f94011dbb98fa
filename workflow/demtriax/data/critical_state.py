"""Critical state and the secant shear modulus of triaxial DEM series.

Conventions (as in the LAMMPS series): stresses in Pa, compression positive; strains
are fractions (log strains, compression positive).

Critical state (``critical_state``)
-----------------------------------
The critical-state values are the means of p', q and e over the *final window* of
axial strain (every output with eps_a >= max(eps_a) - window).

**[choice]** The state counts as *reached* when the window shows no trend: for p' and
q, the least-squares slope over the window, relative to the window mean and per 1 %
of axial strain, must have its whole 95 % confidence interval inside
``[-rate_tol, rate_tol]``; for the void ratio (on paths where the volume moves) the
same with the absolute slope of e per 1 % and ``e_tol``.  The interval allows for
noise that is correlated over several outputs: the residuals' lag-1
autocorrelation rho (with the usual small-sample correction of its bias, (1 + 4 rho)/n)
gives an effective number of independent outputs n_eff = n (1 - rho)/(1 + rho), and the
slope's standard error and the Student-t quantile use n_eff - 2 degrees of freedom
(Santer et al. 2000); a unit test checks that the interval holds the true trend in
about 95 % of AR(1) draws.  So a window passes
only when its trend is small *and* resolved: a rising p' fails, and so does a
window too noisy to tell.

Stopping at critical state
--------------------------
``python -m demtriax.data.critical_state check SERIES OUT ...`` (numpy and scipy.special
alone: LAMMPS calls it through its ``shell`` command at the checkpoints of a run)
applies the same test to the series written so far (read by demtriax.data.series) and
writes ``variable cs_stop equal 1`` (reached) or ``0`` to OUT, a LAMMPS include
file: the run stops at the first check that passes (from ``shear.cs_min_strain``
on; shear_stage.lmp).
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

__all__ = ["InsufficientDataError", "critical_state", "first_stop", "trend", "stress_ratio",
           "secant_shear_modulus"]

PER_STRAIN = 0.01        # trends are given per 1 % of axial strain
MIN_POINTS = 5           # outputs in the window
CONFIDENCE = 0.95


class InsufficientDataError(ValueError):
    """The series is too short (in strain or in outputs) for the final window."""


def _as_1d(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D series, got shape {arr.shape}")
    return arr


def _t975(dof: float) -> float:
    from scipy.special import stdtrit  # noqa: PLC0415  (lighter than scipy.stats)

    return float(stdtrit(dof, 0.5 + 0.5 * CONFIDENCE))


def trend(x, y, scale: float = 1.0) -> dict:
    """The least-squares slope of y(x) per 1 % of x, divided by `scale`, with its 95 %
    interval corrected for lag-1 autocorrelated residuals.

    Returns slope, ci_low, ci_high, bound (the largest |end| of the interval), n_eff (at
    least 3: one degree of freedom); the interval is infinite for fewer than 3 points.
    """
    x = np.asarray(x, dtype=float) / PER_STRAIN
    y = np.asarray(y, dtype=float) / scale
    n = x.size
    xm = x.mean()
    sxx = float(np.sum((x - xm) ** 2))
    if n < 3 or not sxx > 0:
        return {"slope": math.nan, "ci_low": -math.inf, "ci_high": math.inf,
                "bound": math.inf, "n_eff": float(n)}
    slope = float(np.sum((x - xm) * (y - y.mean())) / sxx)
    resid = y - y.mean() - slope * (x - xm)
    ss = float(np.sum(resid ** 2))
    rho = float(np.sum(resid[1:] * resid[:-1]) / ss) if ss > 0 else 0.0
    # the lag-1 estimate from n residuals is biased low by about (1 + 4 rho)/n
    rho = min(max(rho + (1.0 + 4.0 * rho) / n, 0.0), 0.99)
    # at least one degree of freedom: a window of smooth curvature, with tiny residuals
    # that all lean one way, still gets a (wide-quantile) interval of its tiny spread
    n_eff = max(n * (1.0 - rho) / (1.0 + rho), 3.0)
    se = math.sqrt(ss / (n_eff - 2.0) / sxx)
    half = _t975(n_eff - 2.0) * se
    lo, hi = slope - half, slope + half
    return {"slope": slope, "ci_low": lo, "ci_high": hi, "bound": max(abs(lo), abs(hi)),
            "n_eff": n_eff}


def critical_state(axial_strain, p_eff, q, void_ratio, window: float, rate_tol: float,
                   e_tol: float, check_e: bool = True, min_points: int = MIN_POINTS) -> dict:
    """Critical-state values over the final window of axial strain, and the trend test.

    Returns p_cs, q_cs, M_cs (q_cs/p_cs, NaN where p_cs <= 0), e_cs (window means),
    cs_reached, window, n_samples, strain_start, strain_end, and per quantity
    (p, q, e) its trend per 1 % (relative for p' and q, absolute for e), the bound of
    its interval and n_eff; e is tested only with check_e.  Raises
    InsufficientDataError when the series spans less than the window or the window
    holds fewer than min_points outputs; ValueError on bad arguments or non-finite
    values in the window.
    """
    for name, v in (("window", window), ("rate_tol", rate_tol), ("e_tol", e_tol)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be > 0, got {v!r}")
    series = {"axial_strain": _as_1d("axial_strain", axial_strain),
              "p_eff": _as_1d("p_eff", p_eff), "q": _as_1d("q", q),
              "void_ratio": _as_1d("void_ratio", void_ratio)}
    ea = series["axial_strain"]
    for name, arr in series.items():
        if arr.size != ea.size:
            raise ValueError(f"{name} has {arr.size} samples but axial_strain has {ea.size}")
    finite = ea[np.isfinite(ea)]
    if finite.size == 0:
        raise InsufficientDataError("empty series: no outputs for critical state")
    ea_max = float(finite.max())
    if ea_max - float(finite.min()) < window - 1e-12:
        raise InsufficientDataError(
            f"series spans {ea_max - float(finite.min()):.6g} of axial strain, shorter than "
            f"the critical-state window {window:.6g}")
    start = ea_max - window
    mask = np.isfinite(ea) & (ea >= start - 1e-12)
    n_win = int(mask.sum())
    if n_win < int(min_points):
        raise InsufficientDataError(f"only {n_win} outputs in the final window [{start:.6g}, "
                                    f"{ea_max:.6g}] of axial strain; need >= {int(min_points)}")
    win = {}
    for name in ("p_eff", "q", "void_ratio"):
        y = series[name][mask]
        if not np.isfinite(y).all():
            raise ValueError(f"{name} has non-finite values in the final window "
                             f"[{start:.6g}, {ea_max:.6g}] of axial strain")
        win[name] = y
    x = ea[mask]
    p_cs, q_cs, e_cs = (float(np.mean(win[k])) for k in ("p_eff", "q", "void_ratio"))
    tp = trend(x, win["p_eff"], abs(p_cs) if p_cs else 1.0)
    tq = trend(x, win["q"], abs(q_cs) if q_cs else 1.0)
    te = trend(x, win["void_ratio"])
    reached = tp["bound"] <= rate_tol and tq["bound"] <= rate_tol
    if check_e:
        reached = reached and te["bound"] <= e_tol
    out = {"p_cs": p_cs, "q_cs": q_cs, "M_cs": stress_ratio(q_cs, p_cs), "e_cs": e_cs,
           "cs_reached": bool(reached), "window": float(window), "n_samples": n_win,
           "strain_start": float(start), "strain_end": ea_max, "rate_tol": float(rate_tol),
           "e_tol": float(e_tol), "check_e": bool(check_e)}
    for key, t in (("p", tp), ("q", tq), ("e", te)):
        out[f"{key}_trend"] = t["slope"]
        out[f"{key}_trend_bound"] = t["bound"]
        out[f"{key}_n_eff"] = t["n_eff"]
    return out


def stress_ratio(q, p_eff):
    """Stress ratio eta = q / p'. NaN where p' <= 0 (undefined, not clamped)."""
    q_arr = np.asarray(q, dtype=float)
    p_arr = np.asarray(p_eff, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(p_arr > 0, q_arr / np.where(p_arr > 0, p_arr, 1.0), np.nan)
    return float(eta) if eta.ndim == 0 else eta


def secant_shear_modulus(q, shear_strain) -> np.ndarray:
    """Secant shear modulus G_sec = (1/3) (q - q0) / (eps_q - eps_q0) [Pa], from the
    first output; NaN where eps_q == eps_q0 (the first output among them)."""
    q_arr = _as_1d("q", q)
    eq = _as_1d("shear_strain", shear_strain)
    if q_arr.size != eq.size:
        raise ValueError(f"q has {q_arr.size} samples but shear_strain has {eq.size}")
    if q_arr.size == 0:
        raise ValueError("empty series: no samples for the secant shear modulus")
    dq = q_arr - q_arr[0]
    de = eq - eq[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(de != 0, dq / np.where(de != 0, de, 1.0) / 3.0, np.nan)


def first_stop(step, axial_strain, p_eff, q, void_ratio, check_outputs: int, min_strain: float,
               window: float, rate_tol: float, e_tol: float, check_e: bool = True):
    """Where a run that stops at critical state would have stopped: a replay of the stop
    check (shear_stage.lmp: at every checkpoint, each `check_outputs` outputs, from
    `min_strain` of axial strain on, the test on the outputs so far) on a series run to
    its end (its first row is the start, every later row one output).

    A run that stops is the same run up to its stop (the same steps on the same state), so
    the replay gives the stopped run's values exactly.  Returns the critical_state()
    result at the first check that passes, with its step, or None if no check passes.
    """
    step = np.asarray(step)
    ea = _as_1d("axial_strain", axial_strain)
    cols = [_as_1d(n, v) for n, v in (("p_eff", p_eff), ("q", q), ("void_ratio", void_ratio))]
    if int(check_outputs) < 1:
        raise ValueError(f"check_outputs must be >= 1, got {check_outputs!r}")
    last = ea.size - 1
    checks = [*range(int(check_outputs), last, int(check_outputs)), last]
    for k in checks:
        if ea[k] < min_strain * (1.0 - 1e-9):
            continue
        try:
            cs = critical_state(ea[:k + 1], *(c[:k + 1] for c in cols), window=window,
                                rate_tol=rate_tol, e_tol=e_tol, check_e=check_e)
        except InsufficientDataError:
            continue
        if cs["cs_reached"]:
            return {**cs, "step": int(step[k])}
    return None


# ----------------------------------------------------------- stop check (CLI)
def stop_check(series_path, window: float, rate_tol: float, e_tol: float,
               check_e: bool) -> tuple[bool, dict | None]:
    """Has the run written to `series_path` reached critical state?"""
    from demtriax.data import series  # noqa: PLC0415

    try:
        c = series.read(series_path, required=("axial_strain", "p_eff", "q", "void_ratio"))
    except ValueError:      # no row yet
        return False, None
    try:
        cs = critical_state(c["axial_strain"], c["p_eff"], c["q"], c["void_ratio"],
                            window=window, rate_tol=rate_tol, e_tol=e_tol, check_e=check_e)
    except InsufficientDataError:
        return False, None
    return bool(cs["cs_reached"]), cs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Stop check of a running shear (see the module doc).")
    sub = ap.add_subparsers(dest="cmd", required=True)
    chk = sub.add_parser("check", help="write 'variable cs_stop equal 0|1' for LAMMPS")
    chk.add_argument("series")
    chk.add_argument("out")
    chk.add_argument("--window", type=float, required=True)
    chk.add_argument("--rate-tol", type=float, required=True)
    chk.add_argument("--e-tol", type=float, required=True)
    chk.add_argument("--check-e", type=int, choices=(0, 1), required=True)
    a = ap.parse_args(argv)
    reached, cs = stop_check(a.series, a.window, a.rate_tol, a.e_tol, bool(a.check_e))
    lines = [f"variable cs_stop equal {int(reached)}"]
    if cs is not None:
        lines.insert(0, f'print "CS CHECK eps_a={cs["strain_end"]:.5f} p_trend={cs["p_trend"]:+.4f} '
                        f'(bound {cs["p_trend_bound"]:.4f}) q_trend={cs["q_trend"]:+.4f} (bound '
                        f'{cs["q_trend_bound"]:.4f}) e_trend={cs["e_trend"]:+.5f} (bound '
                        f'{cs["e_trend_bound"]:.5f}) reached={int(reached)}"')
    tmp = f"{a.out}.tmp"
    with open(tmp, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    os.replace(tmp, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
