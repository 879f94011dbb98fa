"""The comparison with the paper's single realisation (demtriax.data.comparison, physics.md
section 9), against cases computed by hand."""
import math

import pytest

from demtriax.data import comparison as cmp

T2 = 4.30265272974946           # t(0.975, 2)


def test_one_study_centre_spread_and_the_three_verdicts():
    rungs = {4200: [100.0, 102.0, 98.0]}           # mean 100, sd 2, SE 2/sqrt(3)
    se, sd_p = 2.0 / math.sqrt(3.0), 2.0 * math.sqrt(4200 / 28309)
    half = T2 * math.sqrt(se ** 2 + sd_p ** 2)      # 5.9725
    p = cmp.prediction_interval(rungs)
    assert p["centre"] == pytest.approx(100.0) and not p["extrapolated"]
    assert p["sd_at_paper"] == pytest.approx(sd_p) and p["dof"] == 2
    assert p["half"] == pytest.approx(half, rel=1e-12)
    assert half == pytest.approx(5.9725, abs=1e-4)
    assert cmp.compare(rungs, 101.0, "stress")["verdict"] == "consistent"   # tol 10.1
    assert cmp.compare(rungs, 107.0, "stress")["verdict"] == "differs"
    wide = {4200: [80.0, 100.0, 120.0]}            # half 59.7 > tol 10
    assert cmp.compare(wide, 100.0, "stress")["verdict"] == "unresolved"


def test_the_tolerances_by_kind():
    assert cmp.tolerance("stress", 68.1e6) == pytest.approx(6.81e6)
    assert cmp.tolerance("modulus", -2.0) == pytest.approx(0.2)
    assert cmp.tolerance("stress_ratio", 0.72) == 0.03
    assert cmp.tolerance("strain", 0.015) == 0.001
    assert cmp.tolerance("void_ratio", 0.6) == 0.001
    assert cmp.tolerance("run_ratio", 0.44) == pytest.approx(0.28)
    with pytest.raises(ValueError, match="kind 'pressure' is not one of stress"):
        cmp.tolerance("pressure", 1.0)


def test_a_resolved_trend_is_extrapolated_to_the_papers_n():
    # y = 1 + 10 N^(-1/3) +- 0.01 at N = 1000 (x = 0.1) and 8000 (x = 0.05)
    rungs = {1000: [2.01, 1.99], 8000: [1.51, 1.49]}
    t = cmp.trend_in_n(rungs)
    assert t["slope"] == pytest.approx(10.0) and t["intercept"] == pytest.approx(1.0)
    sd = math.sqrt(4e-4 / 2)                        # residuals +-0.01, n - 2 = 2
    assert t["slope_ci_high"] - 10.0 == pytest.approx(T2 * sd / 0.05)
    assert t["resolved"]
    p = cmp.prediction_interval(rungs, n_paper=10 ** 6)      # x_p = 0.01
    assert p["extrapolated"] and p["centre"] == pytest.approx(1.1)
    se = sd * math.sqrt(1 / 4 + (0.01 - 0.075) ** 2 / 0.0025)
    assert p["se"] == pytest.approx(se)
    sd_p = math.sqrt(2e-4) * math.sqrt(8000 / 1e6)
    assert p["half"] == pytest.approx(T2 * math.sqrt(se ** 2 + sd_p ** 2))
    assert p["half"] == pytest.approx(0.08493, abs=1e-5)
    # the mean at the largest N (1.5) would say "differs" from 1.1; the line holds it
    assert cmp.compare(rungs, 1.12, "stress_ratio", n_paper=10 ** 6)["verdict"] == "unresolved"
    assert cmp.compare(rungs, 1.5, "stress_ratio", n_paper=10 ** 6)["verdict"] == "differs"


def test_no_trend_keeps_the_largest_ns_mean():
    rungs = {1000: [1.0, 2.0, 1.5], 8000: [1.4, 1.6, 1.5]}
    assert not cmp.trend_in_n(rungs)["resolved"]
    p = cmp.prediction_interval(rungs)
    assert p["centre"] == pytest.approx(1.5) and p["n_top"] == 8000 and p["k_top"] == 3


def test_no_verdict_off_critical_state_or_without_a_paper_value():
    rungs = {4200: [100.0, 102.0, 98.0]}
    assert cmp.compare(rungs, 101.0, "stress", reached=False)["verdict"] == cmp.NOT_AT_CS
    assert cmp.compare(rungs, None, "stress")["verdict"] == cmp.NOT_GIVEN
    one = cmp.compare({4200: [100.0]}, 100.0, "stress")
    assert one["verdict"] == "unresolved" and math.isnan(one["half"])
    none = cmp.compare({4200: [math.nan]}, 100.0, "stress")      # a fit not determined
    assert none["verdict"] == "unresolved" and math.isnan(none["centre"])


def test_spread_scaling_is_constant_for_a_spread_falling_as_root_n():
    rungs = {100: [9.0, 11.0], 400: [9.5, 10.5]}
    s = cmp.spread_scaling(rungs)
    assert s[100] == pytest.approx(s[400])


def test_a_verdict_needs_critical_state_in_every_replicate_with_a_value():
    import xarray as xr

    ds = xr.Dataset({"cs_reached": (("run", "replicate"),
                                    [[1.0, 1.0, math.nan], [1.0, 0.0, 1.0], [math.nan] * 3])})
    assert cmp.at_critical_state(ds, [0])            # a missing replicate is not a failure
    assert not cmp.at_critical_state(ds, [1])        # one replicate failed the test
    assert not cmp.at_critical_state(ds, [0, 1])
    assert not cmp.at_critical_state(ds, [2])        # no value at all
    assert not cmp.at_critical_state(xr.Dataset(), [0])
