"""Critical-state detection and secant shear modulus for triaxial DEM series.

Conventions (as in the LAMMPS series): stresses in Pa, compression positive;
strains are fractions (log strains, compression positive).

Critical state (``critical_state``)
-----------------------------------
The critical-state values are the means of q, p' and e over the *final window*
of axial strain, i.e. over all samples with ``eps_a >= max(eps_a) - window``.
**[choice]** The state counts as *reached* when shearing no longer changes
them: the means over the final window and over the window before it (the same
width, ``max - 2 window <= eps_a < max - window``) must agree,

* q and p':  ``|mean_last - mean_before| <= rate_tol * max(|mean_last|, stress_floor)``
  (default ``rate_tol = 0.05``);
* e:         ``|mean_last - mean_before| <= e_tol`` (default ``e_tol = 0.005``, absolute).

Window means, not end points or fitted slopes, because a small periodic cell
fluctuates over several outputs: a slope fitted inside one window follows those
fluctuations.  A series shorter than two windows is never *reached*.

``stress_floor`` (Pa, default 0) makes the stress criteria absolute near
p', q -> 0 (e.g. a liquefied sample), where a purely relative test can never
pass; it is 0 by default so nothing is accepted that a relative test rejects.

Stopping at critical state
--------------------------
``python -m demtriax.critical_state check SERIES OUT ...`` (numpy alone: LAMMPS calls
it through its ``shell`` command between segments of a run) applies the same test to
the series written so far (read by demtriax.series) and writes ``variable cs_stop
equal 1`` (reached) or ``0`` to OUT, a LAMMPS include file: the run stops at the
first check that passes (from ``shear.cs_min_strain`` on; shear_stage.lmp).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

__all__ = [
    "DEFAULT_WINDOW",
    "DEFAULT_RATE_TOL",
    "DEFAULT_E_TOL",
    "DEFAULT_MIN_POINTS",
    "InsufficientDataError",
    "critical_state",
    "stress_ratio",
    "secant_shear_modulus",
]

DEFAULT_WINDOW = 0.05  # final window of axial strain [1] (5 % axial strain)
DEFAULT_RATE_TOL = 0.05  # max relative change of q and p' across the window
DEFAULT_E_TOL = 0.005  # max absolute change of the void ratio across the window
DEFAULT_MIN_POINTS = 5  # min number of samples inside the window


class InsufficientDataError(ValueError):
    """The series is too short (in strain or in samples) for the final window."""


def _as_1d(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D series, got shape {arr.shape}")
    return arr


def critical_state(
    axial_strain,
    p_eff,
    q,
    void_ratio,
    window: float = DEFAULT_WINDOW,
    rate_tol: float = DEFAULT_RATE_TOL,
    e_tol: float = DEFAULT_E_TOL,
    min_points: int = DEFAULT_MIN_POINTS,
    stress_floor: float = 0.0,
) -> dict:
    """Critical-state values over the final axial-strain window.

    Parameters
    ----------
    axial_strain, p_eff, q, void_ratio : 1-D array-likes of equal length
        Axial strain [1], mean effective stress p' [Pa], deviatoric stress q [Pa]
        and void ratio e [1].
    window : float
        Width of the final window in axial strain [1] (0.05 = 5 %).
    rate_tol : float
        Allowed relative change of q and p' across the window (fraction).
    e_tol : float
        Allowed absolute change of e across the window.
    min_points : int
        Minimum number of samples in the window.
    stress_floor : float
        Lower bound [Pa] of the magnitude the stress tolerances are relative to.

    Returns
    -------
    dict with keys ``p_cs, q_cs, M_cs, e_cs`` (window means; ``M_cs = q_cs/p_cs``,
    NaN when ``p_cs <= 0``), ``cs_reached`` (bool), ``window``, ``n_samples``,
    ``strain_start``/``strain_end`` (the window limits), the changes across
    the window ``dq_rel, dp_rel`` (relative) and ``de_abs`` (absolute), and
    the tolerances ``rate_tol, e_tol, stress_floor`` used.

    Raises
    ------
    InsufficientDataError
        if the series spans less axial strain than ``window`` or the window
        holds fewer than ``min_points`` samples (or spans no strain at all).
    ValueError
        on mismatched lengths, bad parameters or non-finite values in the window.
    """
    if not (np.isfinite(window) and window > 0):
        raise ValueError(f"window must be a positive axial strain, got {window!r}")
    if not (np.isfinite(rate_tol) and rate_tol >= 0):
        raise ValueError(f"rate_tol must be >= 0, got {rate_tol!r}")
    if not (np.isfinite(e_tol) and e_tol >= 0):
        raise ValueError(f"e_tol must be >= 0, got {e_tol!r}")
    if not (np.isfinite(stress_floor) and stress_floor >= 0):
        raise ValueError(f"stress_floor must be >= 0 Pa, got {stress_floor!r}")
    if int(min_points) < 2:
        raise ValueError(f"min_points must be >= 2, got {min_points!r}")

    series = {
        "axial_strain": _as_1d("axial_strain", axial_strain),
        "p_eff": _as_1d("p_eff", p_eff),
        "q": _as_1d("q", q),
        "void_ratio": _as_1d("void_ratio", void_ratio),
    }
    n = series["axial_strain"].size
    for name, arr in series.items():
        if arr.size != n:
            raise ValueError(
                f"{name} has {arr.size} samples but axial_strain has {n}"
            )
    ea = series["axial_strain"]
    if n == 0:
        raise InsufficientDataError("empty series: no samples for critical state")
    finite_ea = ea[np.isfinite(ea)]
    if finite_ea.size == 0:
        raise ValueError("axial_strain has no finite values")
    ea_max = float(finite_ea.max())
    span = ea_max - float(finite_ea.min())
    if span < window:
        raise InsufficientDataError(
            f"series spans {span:.6g} of axial strain, shorter than the "
            f"critical-state window {window:.6g}"
        )
    start = ea_max - window
    mask = np.isfinite(ea) & (ea >= start - 1e-12)
    n_win = int(mask.sum())
    if n_win < int(min_points):
        raise InsufficientDataError(
            f"only {n_win} samples in the final window "
            f"[{start:.6g}, {ea_max:.6g}] of axial strain; need >= {int(min_points)}"
        )
    x = ea[mask]
    if np.ptp(x) <= 0:
        raise InsufficientDataError(
            f"the {n_win} samples in the final window all have axial strain {ea_max:.6g}"
        )
    win = {}
    for name in ("p_eff", "q", "void_ratio"):
        y = series[name][mask]
        bad = ~np.isfinite(y)
        if bad.any():
            raise ValueError(
                f"{name} has {int(bad.sum())} non-finite values in the final "
                f"window [{start:.6g}, {ea_max:.6g}] of axial strain"
            )
        win[name] = y

    p_cs = float(np.mean(win["p_eff"]))
    q_cs = float(np.mean(win["q"]))
    e_cs = float(np.mean(win["void_ratio"]))
    # the window before the final one: its means against the final window's
    before = np.isfinite(ea) & (ea >= start - window - 1e-12) & (ea < start - 1e-12)
    full = (ea_max - float(finite_ea.min())) >= 2.0 * window - 1e-12 and before.sum() >= int(min_points)
    if full:
        prev = {name: series[name][before] for name in ("p_eff", "q", "void_ratio")}
        if not all(np.isfinite(v).all() for v in prev.values()):
            full = False
    if full:
        dp = abs(p_cs - float(np.mean(prev["p_eff"])))
        dq = abs(q_cs - float(np.mean(prev["q"])))
        de = abs(e_cs - float(np.mean(prev["void_ratio"])))
    else:
        dp = dq = de = np.inf
    p_scale = max(abs(p_cs), stress_floor)
    q_scale = max(abs(q_cs), stress_floor)
    dp_rel = dp / p_scale if p_scale > 0 else (0.0 if dp == 0 else np.inf)
    dq_rel = dq / q_scale if q_scale > 0 else (0.0 if dq == 0 else np.inf)
    reached = bool(dp_rel <= rate_tol and dq_rel <= rate_tol and de <= e_tol)
    return {
        "p_cs": p_cs,
        "q_cs": q_cs,
        "M_cs": stress_ratio(q_cs, p_cs),
        "e_cs": e_cs,
        "cs_reached": reached,
        "window": float(window),
        "n_samples": n_win,
        "strain_start": float(start),
        "strain_end": ea_max,
        "dq_rel": float(dq_rel),
        "dp_rel": float(dp_rel),
        "de_abs": float(de),
        "rate_tol": float(rate_tol),
        "e_tol": float(e_tol),
        "stress_floor": float(stress_floor),
    }


def stress_ratio(q, p_eff):
    """Stress ratio eta = q / p'. NaN where p' <= 0 (undefined, not clamped).

    Scalars give a float, arrays an array.
    """
    q_arr = np.asarray(q, dtype=float)
    p_arr = np.asarray(p_eff, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(p_arr > 0, q_arr / np.where(p_arr > 0, p_arr, 1.0), np.nan)
    return float(eta) if eta.ndim == 0 else eta


def secant_shear_modulus(q, shear_strain) -> np.ndarray:
    """Secant shear modulus G_sec = (1/3) * (q - q0) / (eps_q - eps_q0) [Pa].

    Measured from the start of shearing (the first sample, q0 and eps_q0).
    Returns an array of the same length; NaN where eps_q == eps_q0 (including
    the first sample) since the modulus is undefined there.
    """
    q_arr = _as_1d("q", q)
    eq = _as_1d("shear_strain", shear_strain)
    if q_arr.size != eq.size:
        raise ValueError(
            f"q has {q_arr.size} samples but shear_strain has {eq.size}"
        )
    if q_arr.size == 0:
        raise ValueError("empty series: no samples for the secant shear modulus")
    dq = q_arr - q_arr[0]
    de = eq - eq[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(de != 0, dq / np.where(de != 0, de, 1.0) / 3.0, np.nan)
    return g


# ----------------------------------------------------------- stop check (CLI)
def stop_check(series_path, window: float, rate_tol: float,
               e_tol: float) -> tuple[bool, dict | None]:
    """Has the run written to `series_path` reached critical state?"""
    from . import series  # noqa: PLC0415

    try:
        c = series.read(series_path, required=("axial_strain", "p_eff", "q", "void_ratio"))
    except ValueError:      # no row yet
        return False, None
    try:
        cs = critical_state(c["axial_strain"], c["p_eff"], c["q"], c["void_ratio"],
                            window=window, rate_tol=rate_tol, e_tol=e_tol)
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
    a = ap.parse_args(argv)
    reached, cs = stop_check(a.series, a.window, a.rate_tol, a.e_tol)
    lines = [f"variable cs_stop equal {int(reached)}"]
    if cs is not None:
        lines.insert(0, f'print "CS CHECK eps_a={cs["strain_end"]:.5f} dp_rel={cs["dp_rel"]:.4f} '
                        f'dq_rel={cs["dq_rel"]:.4f} de_abs={cs["de_abs"]:.5f} reached={int(reached)}"')
    tmp = f"{a.out}.tmp"
    with open(tmp, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    os.replace(tmp, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
