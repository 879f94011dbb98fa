"""Statistics, in one place: Student-t intervals of means and of fitted coefficients.

Every interval the package reports is a Student-t interval (scipy.stats.t): of the
mean of K replicates (`mean_ci`), and of the coefficients of the critical-state-line
fits (demtriax.csl, `t_half_width`).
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
