"""Comparing with the paper (docs/physics.md section 9): could one realisation of our model
at the paper's N give the paper's value?

The paper's value is one realisation, of another sample, at N_p = 28,309.  From our K
replicates at each N of a ladder (`rungs`: N -> the replicate values; one N for a single
study):

- the centre is our mean at the largest N, or, where the ladder resolves a trend in N (the
  95 % interval of the slope of a straight line in N^(-1/3), fitted by least squares to every
  replicate value of every rung, excludes zero), that line's value at N_p;
- one realisation at N_p scatters about it by s_p = s sqrt(N/N_p), s the replicates'
  standard deviation at the largest N (`spread_scaling` gives s sqrt(N) per rung, to check
  that scaling against the ladder);
- the prediction interval is centre +- t(0.975, dof) sqrt(SE^2 + s_p^2), SE the centre's
  standard error (the line's, where extrapolated), dof = K - 1 (n - 2 for the line, n
  values in all);
- the verdict: **consistent**, the paper's value inside and the half-width within the
  relevance tolerance of the quantity (`tolerance`); **unresolved**, inside but wider;
  **differs**, outside.  A run that has not reached critical state gets no verdict on its
  critical-state values (NOT_AT_CS).

Quantities fitted through several end states (M, lambda, Gamma) come in as one value per
replicate (a replicate-level fit), never as the end states themselves.
"""

from __future__ import annotations

import math

import numpy as np

from demtriax.data.stats import DEFAULT_CONFIDENCE, check_confidence, t_quantile

N_PAPER = 28309
VERDICTS = ("consistent", "unresolved", "differs")
NOT_AT_CS = "not at critical state"
NOT_GIVEN = "not given"

# the relevance tolerance of each kind of quantity (physics.md section 9): relative to the
# paper's value, absolute, or a fraction of the paper's effect |ratio - 1|
TOLERANCES = {
    "stress": ("relative", 0.10),
    "modulus": ("relative", 0.10),
    "stress_ratio": ("absolute", 0.03),
    "strain": ("absolute", 0.001),
    "void_ratio": ("absolute", 0.001),
    "run_ratio": ("effect", 0.5),
}


# the kind of each quantity the report and the ladder compare with a value of the paper
KIND_OF = {"p_cs": "stress", "q_cs": "stress", "M_cs": "stress_ratio", "M": "stress_ratio",
           "e_cs": "void_ratio", "e0": "void_ratio", "G_sec_initial": "modulus",
           "ratio_p_cs": "run_ratio", "ratio_q_cs": "run_ratio",
           "ratio_G_sec_initial": "run_ratio"}


def at_critical_state(ds, rows) -> bool:
    """Whether the runs at `rows` of a study file reached critical state in every replicate
    that has a value (and at least one has): the condition for a verdict on their
    critical-state values."""
    if "cs_reached" not in ds:
        return False
    v = np.asarray(ds["cs_reached"].values, dtype=float)[list(rows)]
    have = np.isfinite(v)
    return bool(have.any() and (v[have] == 1).all())


def tolerance(kind: str, paper: float) -> float:
    """The half-width below which an interval resolves the paper's value of a quantity of
    `kind`: 10 % of the value for a stress or modulus, 0.03 for M or a stress ratio, 0.1
    %-point (0.001) for a strain or void ratio, half the paper's effect |ratio - 1| for a
    ratio between runs."""
    if kind not in TOLERANCES:
        raise ValueError(f"comparison: kind {kind!r} is not one of {', '.join(TOLERANCES)}")
    how, x = TOLERANCES[kind]
    paper = float(paper)
    if how == "relative":
        return x * abs(paper)
    if how == "effect":
        return x * abs(paper - 1.0)
    return x


def _finite(values) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    return v[np.isfinite(v)]


def _rungs(rungs) -> dict[int, np.ndarray]:
    out = {int(n): _finite(v) for n, v in dict(rungs).items()}
    out = {n: v for n, v in out.items() if v.size}
    if not out:
        raise ValueError("comparison: no finite replicate value at any N")
    if any(n <= 0 for n in out):
        raise ValueError(f"comparison: N must be > 0, got {sorted(out)}")
    return dict(sorted(out.items()))


def trend_in_n(rungs, confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """The straight line y = a + b N^(-1/3) through every replicate value of every rung
    (least squares): its coefficients, the slope's t interval, whether that excludes zero
    (`resolved`), and what the extrapolation needs (residual sd, n, mean and spread of x).
    `resolved` is False with fewer than two rungs or three values."""
    r = _rungs(rungs)
    x = np.concatenate([np.full(v.size, n ** (-1.0 / 3.0)) for n, v in r.items()])
    y = np.concatenate(list(r.values()))
    n = int(y.size)
    out = {"rungs": len(r), "n": n, "slope": math.nan, "intercept": math.nan,
           "slope_ci_low": math.nan, "slope_ci_high": math.nan, "resolved": False,
           "residual_sd": math.nan, "x_mean": math.nan, "sxx": math.nan}
    if len(r) < 2 or n < 3:
        return out
    xm = float(x.mean())
    sxx = float(((x - xm) ** 2).sum())
    b = float(((x - xm) * (y - y.mean())).sum() / sxx)
    a = float(y.mean() - b * xm)
    resid = y - (a + b * x)
    sd = math.sqrt(float((resid ** 2).sum()) / (n - 2))
    half = t_quantile(0.5 + 0.5 * check_confidence(confidence), n - 2) * sd / math.sqrt(sxx)
    out.update(slope=b, intercept=a, slope_ci_low=b - half, slope_ci_high=b + half,
               resolved=bool(b - half > 0 or b + half < 0), residual_sd=sd, x_mean=xm, sxx=sxx)
    return out


def spread_scaling(rungs) -> dict[int, float]:
    """s sqrt(N) per rung (s the replicates' standard deviation): constant where one
    realisation's spread falls as N^(-1/2), as the prediction interval assumes."""
    return {n: float(v.std(ddof=1) * math.sqrt(n)) if v.size > 1 else math.nan
            for n, v in _rungs(rungs).items()}


def prediction_interval(rungs, n_paper: int = N_PAPER,
                        confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """Where one realisation of our model at N = n_paper would fall (module docstring):
    centre, se, sd (at the largest N), sd_at_paper, dof, half, low, high, n_top, k_top,
    extrapolated (whether the centre is the line's) and the trend."""
    if not any(_finite(v).size for v in dict(rungs).values()):
        # no value at all (a fit not determined): nothing to predict
        nan = math.nan
        return {"centre": nan, "se": nan, "sd": nan, "sd_at_paper": nan, "dof": 0,
                "half": nan, "low": nan, "high": nan, "n_top": 0, "k_top": 0,
                "n_paper": int(n_paper), "extrapolated": False,
                "trend": {"slope": nan, "slope_ci_low": nan, "slope_ci_high": nan,
                          "resolved": False}}
    r = _rungs(rungs)
    n_top = max(r)
    top = r[n_top]
    k = int(top.size)
    sd = float(top.std(ddof=1)) if k > 1 else math.nan
    sd_p = sd * math.sqrt(n_top / float(n_paper))
    trend = trend_in_n(r, confidence)
    if trend["resolved"]:
        xp = float(n_paper) ** (-1.0 / 3.0)
        centre = trend["intercept"] + trend["slope"] * xp
        se = trend["residual_sd"] * math.sqrt(1.0 / trend["n"]
                                              + (xp - trend["x_mean"]) ** 2 / trend["sxx"])
        dof = trend["n"] - 2
    else:
        centre = float(top.mean())
        se = sd / math.sqrt(k) if k > 1 else math.nan
        dof = k - 1
    if dof >= 1 and math.isfinite(se) and math.isfinite(sd_p):
        half = t_quantile(0.5 + 0.5 * check_confidence(confidence), dof) * math.sqrt(
            se ** 2 + sd_p ** 2)
    else:
        half = math.nan
    return {"centre": centre, "se": se, "sd": sd, "sd_at_paper": sd_p, "dof": dof,
            "half": half, "low": centre - half, "high": centre + half, "n_top": n_top,
            "k_top": k, "n_paper": int(n_paper), "extrapolated": bool(trend["resolved"]),
            "trend": trend}


def verdict(paper, low: float, high: float, tol: float) -> str:
    """consistent / unresolved / differs for a prediction interval [low, high] (module
    docstring); `unresolved` too without an interval (one replicate)."""
    if paper is None or not math.isfinite(float(paper)):
        return NOT_GIVEN
    if not (math.isfinite(low) and math.isfinite(high)):
        return "unresolved"
    x = float(paper)
    if not low <= x <= high:
        return "differs"
    return "consistent" if 0.5 * (high - low) <= tol else "unresolved"


def compare(rungs, paper, kind: str, n_paper: int = N_PAPER, reached: bool = True,
            confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """The prediction interval of `rungs` at n_paper beside the paper's value, with the
    tolerance of `kind` and the verdict; `reached` False (a run not at critical state in
    every replicate) gives NOT_AT_CS instead of a verdict."""
    pred = prediction_interval(rungs, n_paper, confidence)
    if paper is None or not math.isfinite(float(paper)):
        return {**pred, "paper": math.nan, "tolerance": math.nan, "verdict": NOT_GIVEN}
    tol = tolerance(kind, paper)
    v = verdict(paper, pred["low"], pred["high"], tol) if reached else NOT_AT_CS
    return {**pred, "paper": float(paper), "tolerance": tol, "verdict": v}
