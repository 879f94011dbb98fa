"""The critical-state-line fit (demtriax.data.csl)."""
import math

import numpy as np
import pytest

from demtriax.data import csl, stats

# Student's t 0.975 quantiles (tables)
T975 = {1: 12.706204736, 2: 4.302652730, 5: 2.570581836, 6: 2.446911851, 10: 2.228138852,
        30: 2.042272456, 120: 1.979930405}


@pytest.mark.parametrize("dof,t", sorted(T975.items()))
def test_student_t_quantiles(dof, t):
    assert stats.t_quantile(0.975, dof) == pytest.approx(t, rel=1e-8)
    assert stats.t_quantile(0.025, dof) == pytest.approx(-t, rel=1e-8)


def test_student_t_other_levels_and_errors():
    assert stats.t_quantile(0.5, 3) == 0.0
    assert stats.t_quantile(0.95, 4) == pytest.approx(2.131846786, rel=1e-8)
    assert stats.t_quantile(0.995, 8) == pytest.approx(3.355387331, rel=1e-8)
    with pytest.raises(ValueError, match="prob"):
        stats.t_quantile(1.0, 3)
    with pytest.raises(ValueError, match="dof"):
        stats.t_quantile(0.9, 0)


def test_friction_angle():
    # the paper: M = 0.72 "is equivalent to" 18.8 degrees (18.75 from sin = 3M/(6+M))
    assert csl.friction_angle_deg(0.72) == pytest.approx(18.8, abs=0.06)
    assert csl.friction_angle_deg(0.0) == 0.0


# --------------------------------------------------------------------------- #
# recovery from synthetic end states
# --------------------------------------------------------------------------- #
P = np.array([1.5e5, 3.0e5, 5.0e5, 4.0e7, 4.7e7, 9.5e7])


@pytest.mark.parametrize("m,lam,gam", [(0.72, 0.012, 0.64), (0.6, 0.03, 0.9), (0.85, 0.001, 0.5)])
@pytest.mark.parametrize("weighting", ["relative", "absolute"])
def test_fit_recovers_m_lambda_gamma(m, lam, gam, weighting):
    q = m * P
    e = gam - lam * np.log(P / 1e3)
    fm = csl.fit_stress_ratio(P, q, weighting=weighting)
    fe = csl.fit_void_ratio_line(P, e)
    assert abs(fm["M"] - m) < 1e-6 and abs(fe["lambda"] - lam) < 1e-6 and abs(fe["Gamma"] - gam) < 1e-6
    assert fm["M"] == pytest.approx(m, rel=1e-12)
    assert fe["lambda"] == pytest.approx(lam, rel=1e-9)
    assert fe["Gamma"] == pytest.approx(gam, rel=1e-12)
    assert fm["ci_low"] == pytest.approx(m, rel=1e-12) and fm["ci_high"] == pytest.approx(m, rel=1e-12)
    assert fe["r2"] == pytest.approx(1.0, abs=1e-12)


def test_gamma_at_another_reference_pressure():
    lam, gam = 0.02, 0.7
    e = gam - lam * np.log(P / 1e5)
    fe = csl.fit_void_ratio_line(P, e, p_ref=1e5)
    assert fe["Gamma"] == pytest.approx(gam, abs=1e-12) and fe["p_ref"] == 1e5
    assert csl.csl_void_ratio(1e5, fe["lambda"], fe["Gamma"], 1e5) == pytest.approx(gam)


def test_confidence_interval_of_m_by_hand():
    ratios = np.array([0.70, 0.74, 0.71, 0.69, 0.76])
    fm = csl.fit_stress_ratio(P[:5], ratios * P[:5])
    mean, sd = ratios.mean(), ratios.std(ddof=1)
    half = stats.t_quantile(0.975, 4) * sd / math.sqrt(5)
    assert fm["M"] == pytest.approx(mean, rel=1e-14)
    assert fm["se"] == pytest.approx(sd / math.sqrt(5), rel=1e-12)
    assert fm["ci_low"] == pytest.approx(mean - half, rel=1e-12)
    assert fm["ci_high"] == pytest.approx(mean + half, rel=1e-12)
    assert fm["dof"] == 4 and fm["n"] == 5


def test_interval_covers_truth_under_noise():
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(400):
        q = 0.72 * P * (1 + rng.normal(0, 0.03, P.size))
        fm = csl.fit_stress_ratio(P, q)
        hits += fm["ci_low"] <= 0.72 <= fm["ci_high"]
    assert 0.91 <= hits / 400 <= 0.99   # nominal 95 %


def test_lambda_gamma_standard_errors_by_hand():
    x = np.log(P / 1e3)
    e = 0.64 - 0.012 * x + np.array([1e-3, -2e-3, 1e-3, 0.0, 1e-3, -1e-3])
    fe = csl.fit_void_ratio_line(P, e)
    slope, icpt = np.polyfit(x, e, 1)
    resid = e - (icpt + slope * x)
    s2 = resid @ resid / (P.size - 2)
    sxx = ((x - x.mean()) ** 2).sum()
    assert fe["lambda"] == pytest.approx(-slope, rel=1e-10)
    assert fe["Gamma"] == pytest.approx(icpt, rel=1e-12)
    assert fe["lambda_se"] == pytest.approx(math.sqrt(s2 / sxx), rel=1e-10)
    assert fe["Gamma_se"] == pytest.approx(math.sqrt(s2 * (1 / P.size + x.mean() ** 2 / sxx)), rel=1e-10)


def test_too_few_or_bad_end_states():
    with pytest.raises(csl.CSLError, match="no end states"):
        csl.fit_stress_ratio([], [])
    one = csl.fit_stress_ratio([1e6], [0.7e6])
    assert one["M"] == pytest.approx(0.7) and math.isnan(one["ci_low"])
    with pytest.raises(csl.CSLError, match="need >= 2"):
        csl.fit_void_ratio_line([1e6], [0.5])
    with pytest.raises(csl.CSLError, match="same p'"):
        csl.fit_void_ratio_line([1e6, 1e6], [0.5, 0.6])
    with pytest.raises(csl.CSLError, match="> 0"):
        csl.fit_stress_ratio([-1.0, 1e6], [0.1, 0.7e6])
    with pytest.raises(ValueError, match="non-finite"):
        csl.fit_stress_ratio([np.nan, 1e6], [0.1, 0.7e6])
    with pytest.raises(ValueError, match="weighting"):
        csl.fit_stress_ratio([1e6], [0.7e6], weighting="loud")


# --------------------------------------------------------------------------- #
# run selection and study attributes
# --------------------------------------------------------------------------- #
RUNS = [  # id, method, contact, G, crushing, p_cs, reached
    ("cv-s-29", "CV", "smooth", 2.9e10, 0, 9.5e7, 1),
    ("cv-r-29", "CV", "rough", 2.9e10, 0, 8.0e7, 1),
    ("bm-s-29", "BM", "smooth", 2.9e10, 0, 4.2e7, 0),
    ("cv-s-1.46", "CV", "smooth", 1.46e9, 0, 5.3e6, 1),
    ("crush", "CV", "smooth", 2.9e10, 1, 2.0e7, 1),
    ("dr-1", "drained", "smooth", 2.9e10, 0, 2.0e5, 1),
    ("dr-2", "drained", "smooth", 2.9e10, 0, 4.0e5, 1),
    ("cp-1", "constant_p", "smooth", 2.9e10, 0, 4.0e7, 1),
    ("iso", "isotropic", "smooth", 2.9e10, 0, np.nan, 0),
]


def columns(runs=RUNS):
    ids, method, contact, g, crush, p, reached = (list(c) for c in zip(*runs))
    p = np.array(p, dtype=float)
    on_line = np.array([m in ("CV", "drained", "constant_p") and c == "smooth" and gg > 1e10 and not k
                        for m, c, gg, k in zip(method, contact, g, crush)])
    e = 0.64 - 0.012 * np.log(p / 1e3) - np.where(on_line, 0.0, 0.03)
    return dict(run_ids=ids, method=method, contact=contact, shear_modulus=g, crushing=crush,
                p_cs=p, q_cs=0.72 * p, e_cs=e, cs_reached=reached)


def test_selection_follows_the_paper():
    c = columns()
    sel = csl.select_runs(c["method"], c["contact"], c["shear_modulus"], c["crushing"], c["p_cs"],
                          c["q_cs"], c["e_cs"], c["cs_reached"])
    ids = np.array(c["run_ids"])
    assert list(ids[sel["m"]]) == ["cv-s-29", "cv-r-29", "bm-s-29", "cv-s-1.46", "dr-1", "dr-2", "cp-1"]
    assert list(ids[sel["e"]]) == ["cv-s-29", "dr-1", "dr-2", "cp-1"]
    assert sel["reference_G"] == 2.9e10
    strict = csl.select_runs(c["method"], c["contact"], c["shear_modulus"], c["crushing"], c["p_cs"],
                             c["q_cs"], c["e_cs"], c["cs_reached"], require_reached=True)
    assert "bm-s-29" not in ids[strict["m"]]


def test_study_csl_attributes():
    a = csl.study_csl(**columns())
    assert a["csl_status"] == "ok"
    assert a["csl_M"] == pytest.approx(0.72, abs=1e-12)
    assert a["csl_lambda"] == pytest.approx(0.012, abs=1e-12)
    assert a["csl_Gamma"] == pytest.approx(0.64, abs=1e-12)
    assert a["csl_M_n"] == 7 and a["csl_e_n"] == 4
    assert a["csl_e_runs"] == "cv-s-29,dr-1,dr-2,cp-1"
    assert a["csl_not_reached"] == "bm-s-29"
    assert a["csl_p_ref"] == 1e3 and a["csl_confidence"] == 0.95
    assert a["csl_M_ci_low"] <= a["csl_M"] <= a["csl_M_ci_high"]


def test_study_csl_partial_studies():
    only_drained = [r for r in RUNS if r[1] == "drained"][:1]
    a = csl.study_csl(**columns(only_drained))
    assert a["csl_M"] == pytest.approx(0.72) and math.isnan(a["csl_M_ci_low"])
    assert math.isnan(a["csl_lambda"])
    assert "lambda, Gamma not determined" in a["csl_status"]
    assert "single end state" in a["csl_status"]
    none = csl.study_csl(**columns([RUNS[-1]]))
    assert math.isnan(none["csl_M"]) and "M not determined" in none["csl_status"]
    # no drained / constant-p' runs: the reference line is the smooth CV runs at the largest G
    und = [r for r in RUNS if r[1] == "CV" and not r[4]]
    b = csl.study_csl(**columns(und))
    assert b["csl_reference_G"] == 2.9e10 and b["csl_e_runs"] == "cv-s-29"


def test_mean_ci_of_replicates():
    v = [1.0, 2.0, 3.0, np.nan]
    m = stats.mean_ci(v)
    assert m["n"] == 3 and m["mean"] == 2.0 and m["sd"] == pytest.approx(1.0)
    half = T975[2] * 1.0 / math.sqrt(3)
    assert m["ci_low"] == pytest.approx(2.0 - half) and m["ci_high"] == pytest.approx(2.0 + half)
    one = stats.mean_ci([5.0])
    assert one["mean"] == 5.0 and math.isnan(one["se"]) and math.isnan(one["ci_low"])
    assert stats.mean_ci([])["n"] == 0


def test_intervals_of_fitted_quantities_are_over_the_replicates():
    """Two replicate samples of two runs each: M per replicate 0.725 and 0.825 (mean of
    q/p'), so the interval is 0.775 +- t(0.975, 1) 0.05, not that of four end states."""
    from demtriax.data.csl import study_csl

    p = np.array([1.0, 2.0, 1.0, 2.0]) * 1e6
    q = np.array([0.7, 1.5, 0.8, 1.7]) * 1e6
    e = np.array([0.70, 0.68, 0.71, 0.69])
    attrs = study_csl(["a/r0", "b/r0", "a/r1", "b/r1"], ["CV", "drained"] * 2,
                      ["smooth"] * 4, [2.9e10] * 4, [0] * 4, p, q, e, [1] * 4,
                      replicate=[0, 0, 1, 1])
    assert attrs["csl_M"] == pytest.approx(0.775)
    np.testing.assert_allclose(attrs["csl_M_replicate_values"], [0.725, 0.825])
    assert attrs["csl_M_replicates"] == 2
    half = 12.706204736174707 * 0.05
    assert attrs["csl_M_ci_low"] == pytest.approx(0.775 - half, rel=1e-9)
    assert attrs["csl_M_ci_high"] == pytest.approx(0.775 + half, rel=1e-9)
    assert attrs["csl_interval"].startswith("over the replicates")


def test_rolling_csl_fits_m_per_rolling_friction():
    """Two mu_roll levels, three replicates, three drained end states each: M per level is
    the fit through that level's end states alone, its interval the t interval of the
    replicates' own fits (by hand); the study's CSL leaves the rolling runs out."""
    m_of = {0.0: 0.72, 0.2: 1.05}
    noise = {0: 0.01, 1: -0.02, 2: 0.005}
    rows = []
    for mu, m in m_of.items():
        for k, dn in noise.items():
            for p in (2e5, 4e5, 7e5):
                rows.append(("drained", "smooth", 2.9e10, 0, mu, p, (m + dn) * p, 0.6, 1, k))
    # a CV run at one level alone: not a path run at every level, so not in its M
    rows += [("CV", "smooth", 2.9e10, 0, 0.2, 5e7, 2.5e8, 0.5, 1, k) for k in noise]
    method, contact, g, crush, mu, p, q, e, reached, rep = (list(c) for c in zip(*rows))
    out = csl.rolling_csl(method, contact, g, crush, mu, p, q, e, reached, rep)
    assert list(out["rolling_levels"]) == [0.0, 0.2] and out["rolling_paths"] == "drained"
    for i, m in enumerate(m_of.values()):
        per = [m + dn for dn in noise.values()]
        ci = stats.mean_ci(per)
        assert out["rolling_M"][i] == pytest.approx(np.mean(per), rel=1e-12)
        assert out["rolling_M_ci_low"][i] == pytest.approx(ci["ci_low"], rel=1e-12)
        assert out["rolling_M_ci_high"][i] == pytest.approx(ci["ci_high"], rel=1e-12)
        assert out["rolling_phi_cs_deg"][i] == pytest.approx(csl.friction_angle_deg(np.mean(per)))
        assert out["rolling_n"][i] == 9 and out["rolling_replicates"][i] == 3
        assert out["rolling_not_reached"][i] == 0
    whole = csl.study_csl([f"r{i}" for i in range(len(rows))], method, contact, g, crush, p, q,
                          e, reached, replicate=rep, rolling_friction=mu)
    assert whole["csl_M"] == pytest.approx(0.72 + np.mean(list(noise.values())), rel=1e-12)
    assert "without rolling resistance" in whole["csl_selection"]
    # no rolling in the study: no rolling attributes
    assert csl.rolling_csl(method, contact, g, crush, [0.0] * len(rows), p, q, e, reached,
                           rep) == {}


def test_friction_for_angle_interpolates_and_does_not_extrapolate():
    assert csl.friction_for_angle([0.0, 0.1, 0.2], [19.0, 25.0, 31.0], 30.0) == pytest.approx(
        0.2 - 1.0 / 60.0)
    assert math.isnan(csl.friction_for_angle([0.0, 0.1], [19.0, 25.0], 30.0))
    assert csl.friction_for_angle([0.2, 0.0, 0.1], [31.0, 19.0, 25.0], 30.0) == pytest.approx(
        0.2 - 1.0 / 60.0)
