"""Statistics, in one place: Student-t intervals of means and of fitted coefficients.

Every interval the package reports is a Student-t interval (scipy.stats.t): of the
mean of K replicates (`mean_ci`), of the difference of two independent means (Welch's,
`difference_ci`: the N-convergence ladder's rungs), and of the coefficients of the
critical-state-line fits (demtriax.data.csl, `t_half_width`).
"""

from __future__ import annotations

import math

import numpy as np

DEFAULT_CONFIDENCE = 0.95


def check_confidence(confidence) -> float:
    c = float(confidence)
    if not 0.0 < c < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return c


def t_quantile(prob: float, dof: float) -> float:
    """The quantile of Student's t distribution: t such that P(T <= t) = prob."""
    from scipy.stats import t  # noqa: PLC0415  (scipy's import costs: only when used)

    prob, dof = float(prob), float(dof)
    if not 0.0 < prob < 1.0:
        raise ValueError(f"t_quantile: prob must be in (0, 1), got {prob!r}")
    if not (math.isfinite(dof) and dof > 0):
        raise ValueError(f"t_quantile: dof must be > 0, got {dof!r}")
    return float(t.ppf(prob, dof))


def t_half_width(se: float, dof: float, confidence: float = DEFAULT_CONFIDENCE) -> float:
    """Half-width of the two-sided t interval of an estimate with standard error `se`
    and `dof` degrees of freedom; NaN without a degree of freedom."""
    if not (dof >= 1 and math.isfinite(se)):
        return math.nan
    return t_quantile(0.5 + 0.5 * check_confidence(confidence), dof) * se


def mean_ci(values, confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """Mean, standard error and t interval of the finite values (NaN ones are left out).

    Returns n, mean, sd, se, ci_low, ci_high; with one value the spread is unknown (NaN).
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        nan = math.nan
        return {"n": 0, "mean": nan, "sd": nan, "se": nan, "ci_low": nan, "ci_high": nan}
    mean = float(v.mean())
    sd = float(v.std(ddof=1)) if n > 1 else math.nan
    se = sd / math.sqrt(n) if n > 1 else math.nan
    half = t_half_width(se, n - 1, confidence)
    return {"n": n, "mean": mean, "sd": sd, "se": se, "ci_low": mean - half,
            "ci_high": mean + half}


def verdict(ci_low: float, ci_high: float, paper, relation: str = "=",
            effect: float | None = None) -> str:
    """How an interval [ci_low, ci_high] of ours compares with the paper's value.

    relation "=": consistent when the paper's value lies in the interval and the
    interval is no wider than `effect` (the size of the effect being tested: |ratio - 1|
    for a ratio, the value itself for a quantity); unresolved when it lies in it but the
    interval is wider; differs when it lies outside.  "range" (paper = (low, high)):
    consistent when the interval meets the range, differs otherwise.  "<" / ">" (a bound):
    consistent when the whole interval is on the paper's side, differs when the whole
    interval is on the other side, else unresolved.  Without an interval (one
    replicate) nothing is resolved.
    """
    if paper is None:
        return "—"
    if not (math.isfinite(ci_low) and math.isfinite(ci_high)):
        return "unresolved"
    if relation == "range":
        lo, hi = paper
        return "consistent" if ci_high >= lo and ci_low <= hi else "differs"
    x = float(paper)
    if relation == "<":
        return "consistent" if ci_high < x else ("differs" if ci_low > x else "unresolved")
    if relation == ">":
        return "consistent" if ci_low > x else ("differs" if ci_high < x else "unresolved")
    if not ci_low <= x <= ci_high:
        return "differs"
    scale = abs(x) if effect is None else abs(effect)
    return "consistent" if ci_high - ci_low <= scale else "unresolved"


def difference_ci(a: dict, b: dict, confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """The difference b - a of two independent means (each a dict with mean, se and n, as
    `mean_ci` gives) with Welch's t interval (Welch-Satterthwaite degrees of freedom);
    NaN where either has no standard error."""
    va, vb = float(a["se"]) ** 2, float(b["se"]) ** 2
    diff = float(b["mean"]) - float(a["mean"])
    nan = math.nan
    if not (math.isfinite(va) and math.isfinite(vb)) or int(a["n"]) < 2 or int(b["n"]) < 2:
        return {"mean": diff, "se": nan, "dof": nan, "ci_low": nan, "ci_high": nan}
    se = math.sqrt(va + vb)
    if se == 0.0:
        return {"mean": diff, "se": 0.0, "dof": nan, "ci_low": diff, "ci_high": diff}
    dof = (va + vb) ** 2 / (va ** 2 / (int(a["n"]) - 1) + vb ** 2 / (int(b["n"]) - 1))
    half = t_half_width(se, dof, confidence)
    return {"mean": diff, "se": se, "dof": dof, "ci_low": diff - half, "ci_high": diff + half}
