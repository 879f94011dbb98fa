"""The critical-state line (CSL) of a study, fitted to the runs' end states.

Two fits, as in Keishing & Hanley (2020), Fig. 11:

* q-p' space: ``q = M p'``, a line through the origin.  **[choice]** By
  default every end state counts equally (``weighting="relative"``): M is the
  mean of the ratios q_cs/p'_cs, which is least squares through the origin
  weighted by 1/p'^2.  End states at 0.2 MPa and at 50 MPa then have the same
  say; ordinary least squares (``weighting="absolute"``) would be decided by
  the highest-stress runs alone.  The confidence interval is Student's t with
  n - 1 degrees of freedom (demtriax.data.stats).
* e-log p' space: ``e = Gamma - lambda ln(p'/p_ref)``, ordinary least squares
  in (ln p', e).  **[choice]** p_ref = 1 kPa (the soil-mechanics convention:
  Gamma is the void ratio on the CSL at p' = 1 kPa).  Standard errors and
  t intervals with n - 2 degrees of freedom (needs n >= 3).

Which runs (``select_runs``): the end states of sheared runs without crushing
(CV, BM, drained, constant p') give M -- the paper finds the same stress ratio
for every run.  The e-log p' line is the paper's reference line: smooth
contacts, no crushing, CV, drained and constant-p' runs at the reference
shear modulus (that of the drained and constant-p' runs, the study's
preparation G); BM runs, rough contacts and other G lie beneath it (Fig. 11a).

Rolling resistance (physics.md section 10) changes M: the study's CSL is fitted to
the runs without it (mu_roll = 0); ``rolling_csl(...)`` fits M once per mu_roll of the
study (``rolling_*`` attributes), and ``friction_for_angle`` reads off the mu_roll that
gives a friction angle (about 30 degrees for laboratory sands).

``study_csl(...)`` returns the fit as flat ``csl_*`` attributes for study.nc.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from demtriax.data.stats import DEFAULT_CONFIDENCE, check_confidence, t_half_width
from demtriax.plan import registry

__all__ = [
    "DEFAULT_CONFIDENCE",
    "DEFAULT_P_REF",
    "SHEAR_METHODS",
    "REFERENCE_LINE_METHODS",
    "CSLError",
    "friction_angle_deg",
    "fit_stress_ratio",
    "fit_void_ratio_line",
    "csl_void_ratio",
    "select_runs",
    "study_csl",
    "rolling_csl",
    "friction_for_angle",
]

DEFAULT_P_REF = 1.0e3  # Pa: Gamma is e on the CSL at p' = 1 kPa
SHEAR_METHODS = tuple(registry.PATHS)
REFERENCE_LINE_METHODS = tuple(p.name for p in registry.PATHS.values() if p.reference_line)


class CSLError(ValueError):
    """Too few or unusable end states for a critical-state-line fit."""


def friction_angle_deg(m) -> float:
    """Critical-state friction angle of triaxial compression [deg]:
    sin(phi) = 3M / (6 + M)  (M = 0.72 gives 18.75 deg; the paper writes 18.8)."""
    m = float(m)
    if not math.isfinite(m):
        return math.nan
    s = 3.0 * m / (6.0 + m)
    if not -1.0 <= s <= 1.0:
        return math.nan
    return math.degrees(math.asin(s))


# --------------------------------------------------------------------------- #
# the two fits
# --------------------------------------------------------------------------- #
def _end_states(name, **arrays):
    out = {}
    n = None
    for key, values in arrays.items():
        arr = np.asarray(values, dtype=float).ravel()
        if n is None:
            n = arr.size
        elif arr.size != n:
            raise ValueError(f"{name}: {key} has {arr.size} values, expected {n}")
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}: {key} has non-finite values")
        out[key] = arr
    return out, n


def fit_stress_ratio(p_cs, q_cs, confidence: float = DEFAULT_CONFIDENCE,
                     weighting: str = "relative") -> dict:
    """Slope M of the CSL ``q = M p'`` through the origin, with a t interval.

    weighting ``"relative"`` (default): M = mean(q/p') (each end state counts
    equally); ``"absolute"``: ordinary least squares, M = sum(p q)/sum(p^2).
    Returns M, se, ci_low, ci_high, dof, n, confidence, weighting and
    phi_cs_deg; se and the interval are NaN for a single end state.
    """
    confidence = check_confidence(confidence)
    if weighting not in ("relative", "absolute"):
        raise ValueError(f"weighting must be 'relative' or 'absolute', got {weighting!r}")
    v, n = _end_states("fit_stress_ratio", p_cs=p_cs, q_cs=q_cs)
    p, q = v["p_cs"], v["q_cs"]
    if n == 0:
        raise CSLError("fit_stress_ratio: no end states")
    if (p <= 0).any():
        raise CSLError("fit_stress_ratio: p'_cs must be > 0 for every end state")
    if weighting == "relative":
        r = q / p
        m = float(r.mean())
        se = float(r.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    else:
        spp = float(np.sum(p * p))
        m = float(np.sum(p * q) / spp)
        se = float(math.sqrt(np.sum((q - m * p) ** 2) / (n - 1) / spp)) if n > 1 else math.nan
    dof = n - 1
    half = t_half_width(se, dof, confidence)
    return {"M": m, "se": se, "ci_low": m - half, "ci_high": m + half, "dof": dof, "n": n,
            "confidence": confidence, "weighting": weighting,
            "phi_cs_deg": friction_angle_deg(m)}


def fit_void_ratio_line(p_cs, e_cs, p_ref: float = DEFAULT_P_REF,
                        confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """``e = Gamma - lambda ln(p'/p_ref)`` by least squares in (ln p', e).

    Needs two end states at different p'; standard errors and t intervals
    (n - 2 degrees of freedom) need three.  Returns lambda, Gamma, their se,
    ci_low/ci_high, r2, n, dof, p_ref, confidence.
    """
    confidence = check_confidence(confidence)
    p_ref = float(p_ref)
    if not (math.isfinite(p_ref) and p_ref > 0):
        raise ValueError(f"p_ref must be > 0 Pa, got {p_ref!r}")
    v, n = _end_states("fit_void_ratio_line", p_cs=p_cs, e_cs=e_cs)
    p, e = v["p_cs"], v["e_cs"]
    if n < 2:
        raise CSLError(f"fit_void_ratio_line: {n} end state(s); need >= 2")
    if (p <= 0).any():
        raise CSLError("fit_void_ratio_line: p'_cs must be > 0 for every end state")
    x = np.log(p / p_ref)
    xm, em = float(x.mean()), float(e.mean())
    sxx = float(np.sum((x - xm) ** 2))
    if not sxx > 1e-24 * max(1.0, xm * xm) * n:
        raise CSLError("fit_void_ratio_line: every end state has the same p'")
    slope = float(np.sum((x - xm) * (e - em)) / sxx)
    intercept = em - slope * xm
    resid = e - (intercept + slope * x)
    ssr = float(np.sum(resid ** 2))
    sst = float(np.sum((e - em) ** 2))
    dof = n - 2
    if dof >= 1:
        s2 = ssr / dof
        se_slope = math.sqrt(s2 / sxx)
        se_icpt = math.sqrt(s2 * (1.0 / n + xm * xm / sxx))
    else:
        se_slope = se_icpt = math.nan
    h_l = t_half_width(se_slope, dof, confidence)
    h_g = t_half_width(se_icpt, dof, confidence)
    lam, gam = -slope, intercept
    return {"lambda": lam, "lambda_se": se_slope, "lambda_ci_low": lam - h_l,
            "lambda_ci_high": lam + h_l, "Gamma": gam, "Gamma_se": se_icpt,
            "Gamma_ci_low": gam - h_g, "Gamma_ci_high": gam + h_g,
            "r2": 1.0 - ssr / sst if sst > 0 else math.nan, "n": n, "dof": dof,
            "p_ref": p_ref, "confidence": confidence}


def csl_void_ratio(p, lam, gamma, p_ref: float = DEFAULT_P_REF):
    """e on the CSL at p' [Pa]: Gamma - lambda ln(p'/p_ref)."""
    p = np.asarray(p, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = gamma - lam * np.log(p / p_ref)
    return float(e) if e.ndim == 0 else e


# --------------------------------------------------------------------------- #
# run selection and the study attributes
# --------------------------------------------------------------------------- #
def _reference_modulus(method, contact, g, usable):
    """G of the reference line: the most common G of the usable smooth drained /
    constant-p' runs, else the largest G of the usable smooth CV runs."""
    targeted = {p.name for p in registry.targeted_paths()}
    csl = [g[i] for i in range(len(g)) if usable[i] and contact[i] == "smooth"
           and method[i] in targeted]
    if csl:
        counts = Counter(csl)
        top = max(counts.values())
        return max(v for v, c in counts.items() if c == top)
    cv = [g[i] for i in range(len(g)) if usable[i] and contact[i] == "smooth" and method[i] == "CV"]
    return max(cv) if cv else math.nan


def select_runs(method, contact, shear_modulus, crushing, p_cs, q_cs, e_cs, cs_reached=None,
                require_reached: bool = False, rolling_friction=None, rolling: float = 0.0) -> dict:
    """Masks of the end states used by the two fits (see the module docstring): those of
    the runs at `rolling` (mu_roll, 0 = without rolling resistance) if their
    rolling_friction is given.

    Returns ``{"m": bool array, "e": bool array, "reference_G": float}``.
    """
    method = [str(m) for m in method]
    contact = [str(c) for c in contact]
    g = np.asarray(shear_modulus, dtype=float)
    crush = np.asarray(crushing, dtype=float)
    p, q, e = (np.asarray(a, dtype=float) for a in (p_cs, q_cs, e_cs))
    n = len(method)
    reached = np.ones(n, bool) if cs_reached is None else np.asarray(cs_reached, float) == 1
    usable = np.array([method[i] in SHEAR_METHODS and crush[i] == 0
                       and np.isfinite([p[i], q[i], e[i]]).all() and p[i] > 0
                       for i in range(n)], dtype=bool)
    if rolling_friction is not None:
        usable &= np.isclose(np.asarray(rolling_friction, dtype=float), rolling, rtol=1e-12,
                             atol=0.0)
    if require_reached:
        usable &= reached
    g_ref = _reference_modulus(method, contact, g, usable)
    ref = np.array([usable[i] and contact[i] == "smooth" and method[i] in REFERENCE_LINE_METHODS
                    and math.isclose(g[i], g_ref, rel_tol=1e-9) for i in range(n)], dtype=bool)
    return {"m": usable, "e": ref, "reference_G": float(g_ref)}


def replicate_fits(replicate, sel: dict, p, q, e, weighting: str = "relative",
                   p_ref: float = DEFAULT_P_REF) -> dict:
    """One fit per replicate sample, through that replicate's end states: {"M": [...],
    "lambda": [...], "Gamma": [...]} (NaN where a replicate's fit is not determined).
    The end states of one sample are correlated; the replicates are independent, so the
    interval of a fitted quantity is that of the mean of these (docs/physics.md section 9)."""
    replicate = np.asarray(replicate)
    out = {"M": [], "lambda": [], "Gamma": []}
    for k in sorted(set(replicate.tolist())):
        mine = replicate == k
        try:
            out["M"].append(fit_stress_ratio(p[sel["m"] & mine], q[sel["m"] & mine],
                                             weighting=weighting)["M"])
        except CSLError:
            out["M"].append(math.nan)
        try:
            fe = fit_void_ratio_line(p[sel["e"] & mine], e[sel["e"] & mine], p_ref)
            out["lambda"].append(fe["lambda"])
            out["Gamma"].append(fe["Gamma"])
        except CSLError:
            out["lambda"].append(math.nan)
            out["Gamma"].append(math.nan)
    return out


def _replicate_intervals(attrs: dict, fits: dict, confidence: float) -> None:
    """Replace the pooled fits' intervals by those over the replicates' own fits."""
    from demtriax.data.stats import mean_ci  # noqa: PLC0415

    for name in ("M", "lambda", "Gamma"):
        ci = mean_ci(fits[name], confidence)
        attrs[f"csl_{name}_replicate_values"] = np.asarray(fits[name], dtype=float)
        attrs.update({f"csl_{name}_se": ci["se"], f"csl_{name}_ci_low": ci["ci_low"],
                      f"csl_{name}_ci_high": ci["ci_high"], f"csl_{name}_replicates": ci["n"]})
    attrs["csl_interval"] = ("over the replicates: one fit per replicate sample through its own "
                             "end states, then the t interval of their mean (K - 1 degrees of "
                             "freedom); the estimates are the fits through every end state")


def study_csl(run_ids, method, contact, shear_modulus, crushing, p_cs, q_cs, e_cs,
              cs_reached=None, confidence: float = DEFAULT_CONFIDENCE,
              weighting: str = "relative", p_ref: float = DEFAULT_P_REF,
              require_reached: bool = False, replicate=None, rolling_friction=None) -> dict:
    """The CSL fit of a study as flat ``csl_*`` attributes (NaN where not determined).

    ``csl_status`` is "ok" when both fits were made, else it says which was
    not and why; ``csl_M_runs``/``csl_e_runs`` list the runs used and
    ``csl_not_reached`` those of them whose critical-state check failed.
    With ``replicate`` (the replicate of each end state) the intervals of M, lambda and
    Gamma are over the replicates' own fits (`replicate_fits`), not over the end states.
    With ``rolling_friction`` (each run's mu_roll) only the runs without rolling
    resistance count.
    """
    run_ids = [str(r) for r in run_ids]
    sel = select_runs(method, contact, shear_modulus, crushing, p_cs, q_cs, e_cs,
                      cs_reached, require_reached, rolling_friction)
    p, q, e = (np.asarray(a, dtype=float) for a in (p_cs, q_cs, e_cs))
    reached = (np.ones(len(run_ids)) if cs_reached is None
               else np.asarray(cs_reached, dtype=float))
    nan = math.nan
    attrs = {
        "csl_equation": "q = M p'; e = Gamma - lambda ln(p'/p_ref)",
        "csl_confidence": float(confidence),
        "csl_M_weighting": weighting,
        "csl_p_ref": float(p_ref),
        "csl_reference_G": sel["reference_G"],
        "csl_M_runs": ",".join(r for r, k in zip(run_ids, sel["m"]) if k),
        "csl_e_runs": ",".join(r for r, k in zip(run_ids, sel["e"]) if k),
        "csl_not_reached": ",".join(r for r, k, ok in zip(run_ids, sel["m"], reached)
                                    if k and ok != 1),
        "csl_selection": ("M: end states of all sheared runs without crushing; "
                          "e-log p': smooth CV, drained and constant-p' runs at the reference G"
                          + ("; both without rolling resistance (mu_roll = 0)"
                             if rolling_friction is not None
                             and np.any(np.asarray(rolling_friction, dtype=float) > 0) else "")),
    }
    status = []
    try:
        fm = fit_stress_ratio(p[sel["m"]], q[sel["m"]], confidence, weighting)
        attrs.update(csl_M=fm["M"], csl_M_se=fm["se"], csl_M_ci_low=fm["ci_low"],
                     csl_M_ci_high=fm["ci_high"], csl_M_n=fm["n"], csl_M_dof=fm["dof"],
                     csl_phi_cs_deg=fm["phi_cs_deg"])
        if fm["n"] < 2:
            status.append("M from a single end state: no confidence interval")
    except CSLError as exc:
        attrs.update(csl_M=nan, csl_M_se=nan, csl_M_ci_low=nan, csl_M_ci_high=nan,
                     csl_M_n=int(sel["m"].sum()), csl_M_dof=0, csl_phi_cs_deg=nan)
        status.append(f"M not determined: {exc}")
    try:
        fe = fit_void_ratio_line(p[sel["e"]], e[sel["e"]], p_ref, confidence)
        attrs.update({"csl_lambda": fe["lambda"], "csl_lambda_se": fe["lambda_se"],
                      "csl_lambda_ci_low": fe["lambda_ci_low"],
                      "csl_lambda_ci_high": fe["lambda_ci_high"],
                      "csl_Gamma": fe["Gamma"], "csl_Gamma_se": fe["Gamma_se"],
                      "csl_Gamma_ci_low": fe["Gamma_ci_low"],
                      "csl_Gamma_ci_high": fe["Gamma_ci_high"],
                      "csl_e_r2": fe["r2"], "csl_e_n": fe["n"]})
        if fe["n"] < 3:
            status.append("lambda, Gamma from two end states: no confidence interval")
    except CSLError as exc:
        for key in ("lambda", "lambda_se", "lambda_ci_low", "lambda_ci_high", "Gamma",
                    "Gamma_se", "Gamma_ci_low", "Gamma_ci_high", "e_r2"):
            attrs[f"csl_{key}"] = nan
        attrs["csl_e_n"] = int(sel["e"].sum())
        status.append(f"lambda, Gamma not determined: {exc}")
    if replicate is not None and len(set(np.asarray(replicate).tolist())) > 1:
        _replicate_intervals(attrs, replicate_fits(replicate, sel, p, q, e, weighting, p_ref),
                             confidence)
    else:
        attrs["csl_interval"] = "over the end states (one replicate: none over replicates)"
    attrs["csl_status"] = "ok" if not status else "; ".join(status)
    return attrs


def rolling_csl(method, contact, shear_modulus, crushing, rolling_friction, p_cs, q_cs, e_cs,
                cs_reached, replicate, confidence: float = DEFAULT_CONFIDENCE,
                weighting: str = "relative") -> dict:
    """M of the critical state once per rolling friction of the study, as ``rolling_*``
    attributes (arrays over ``rolling_levels``, the distinct mu_roll): the fit through the
    end states of the runs without crushing at that mu_roll, of the stress paths run at
    every mu_roll (so that each level's M is of the same kind of run), its interval over the
    replicates' own fits (one per replicate sample), phi_cs with the interval's image, the
    end states and how many of them did not reach critical state.  Empty without rolling
    resistance in the study."""
    from demtriax.data.stats import mean_ci  # noqa: PLC0415

    mu = np.asarray(rolling_friction, dtype=float)
    if mu.size == 0 or not np.any(mu > 0):
        return {}
    p, q, e = (np.asarray(a, dtype=float) for a in (p_cs, q_cs, e_cs))
    reached = np.asarray(cs_reached, dtype=float)
    replicate = np.asarray(replicate)
    levels = sorted(set(mu.tolist()))
    method = np.asarray([str(m) for m in method])
    common = set.intersection(*(set(method[mu == level].tolist()) for level in levels))
    paths = sorted(common)
    cols = {k: [] for k in ("M", "M_ci_low", "M_ci_high", "phi_cs_deg", "phi_ci_low",
                            "phi_ci_high", "n", "replicates", "not_reached")}
    for level in levels:
        sel = select_runs(method, contact, shear_modulus, crushing, p, q, e, reached,
                          rolling_friction=mu, rolling=level)
        sel["m"] = sel["m"] & np.isin(method, paths)
        m = sel["m"]
        try:
            pooled = fit_stress_ratio(p[m], q[m], confidence, weighting)["M"]
        except CSLError:
            pooled = math.nan
        per = replicate_fits(replicate, sel, p, q, e, weighting)["M"]
        ci = mean_ci(per, confidence)
        cols["M"].append(pooled)
        cols["M_ci_low"].append(ci["ci_low"])
        cols["M_ci_high"].append(ci["ci_high"])
        cols["phi_cs_deg"].append(friction_angle_deg(pooled) if np.isfinite(pooled) else math.nan)
        for bound in ("low", "high"):
            v = ci[f"ci_{bound}"]
            cols[f"phi_ci_{bound}"].append(friction_angle_deg(v) if np.isfinite(v) and v > 0
                                           else math.nan)
        cols["n"].append(int(m.sum()))
        cols["replicates"].append(int(ci["n"]))
        cols["not_reached"].append(int((m & (reached != 1)).sum()))
    out = {"rolling_levels": np.asarray(levels, dtype=float)}
    for k, v in cols.items():
        out[f"rolling_{k}"] = np.asarray(v, dtype=float if k not in ("n", "replicates",
                                                                      "not_reached") else int)
    out["rolling_paths"] = ",".join(paths)
    out["rolling_selection"] = ("M per mu_roll: end states of the sheared runs without crushing "
                                "at that mu_roll, of the paths run at every mu_roll ("
                                + (", ".join(paths) or "none") + "); interval over the "
                                "replicates' own fits")
    return out


# laboratory sands' phi_cs [deg] (physics.md section 10): the range the rolling figure
# shades, and its lower end the angle the mu_roll for "phi_cs about 30 degrees" is read at
LAB_PHI_CS_DEG = (30.0, 35.0)


def friction_for_angle(levels, phi, target_deg: float = LAB_PHI_CS_DEG[0]) -> float:
    """The mu_roll at which phi_cs(mu_roll), linear between the levels, first reaches
    `target_deg`; NaN if it does not within them (no extrapolation)."""
    x = np.asarray(levels, dtype=float)
    y = np.asarray(phi, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    order = np.argsort(x)
    x, y = x[order], y[order]
    for k in range(len(x) - 1):
        lo, hi = y[k], y[k + 1]
        if (lo - target_deg) * (hi - target_deg) <= 0 and lo != hi:
            return float(x[k] + (target_deg - lo) * (x[k + 1] - x[k]) / (hi - lo))
    if len(x) and np.any(y == target_deg):
        return float(x[np.argmax(y == target_deg)])
    return math.nan
