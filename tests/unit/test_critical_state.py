"""Critical state (demtriax.data.critical_state): window means and the trend test."""
import numpy as np
import pytest

from demtriax.data.critical_state import (
    InsufficientDataError,
    critical_state,
    first_stop,
    secant_shear_modulus,
    stress_ratio,
    trend,
)

TOL = {"window": 0.05, "rate_tol": 0.02, "e_tol": 0.002}


def plateau_series(n=601, final=0.3, p_inf=200e3, q_inf=240e3, e_inf=0.62, scale=0.02):
    """Exponential approach to a plateau: x = x_inf + (x0 - x_inf) exp(-ea/scale)."""
    ea = np.linspace(0.0, final, n)
    decay = np.exp(-ea / scale)
    p = p_inf + (300e3 - p_inf) * decay
    q = q_inf * (1.0 - decay)
    e = e_inf + (0.60 - e_inf) * decay
    return ea, p, q, e


def ar1(rng, n, rho, sigma):
    """Noise correlated over several outputs: x_k = rho x_{k-1} + sqrt(1 - rho^2) sigma w."""
    x = np.zeros(n)
    w = rng.standard_normal(n)
    for k in range(1, n):
        x[k] = rho * x[k - 1] + np.sqrt(1 - rho * rho) * sigma * w[k]
    return x


def test_plateau_is_reached_and_the_values_are_window_means():
    ea, p, q, e = plateau_series()
    cs = critical_state(ea, p, q, e, **TOL)
    assert cs["cs_reached"] is True
    mask = ea >= ea.max() - 0.05
    assert cs["n_samples"] == mask.sum()
    for key, x in (("p_cs", p), ("q_cs", q), ("e_cs", e)):
        assert cs[key] == pytest.approx(x[mask].mean(), rel=1e-12)
    assert cs["p_cs"] == pytest.approx(200e3, rel=1e-4)
    assert cs["M_cs"] == pytest.approx(cs["q_cs"] / cs["p_cs"], rel=1e-12)
    assert abs(cs["p_trend"]) < 1e-4 and cs["p_trend_bound"] < 1e-3


def test_a_rising_p_is_rejected():
    """p' still rising by 4 % per 1 % of strain, as the old window test accepted."""
    ea, p, q, e = plateau_series()
    p_rising = 2e5 * np.exp(4.0 * (ea - 0.3))         # d ln p / d eps = 4 -> 4 % per 1 %
    cs = critical_state(ea, p_rising, q, e, **TOL)
    assert cs["cs_reached"] is False
    assert cs["p_trend"] == pytest.approx(0.04, rel=0.02)
    # a trend of 1 % per 1 % passes a 2 % tolerance, not a 0.5 % one
    p_slow = 2e5 * np.exp(1.0 * (ea - 0.3))
    assert critical_state(ea, p_slow, q, e, **TOL)["cs_reached"] is True
    assert critical_state(ea, p_slow, q, e, **{**TOL, "rate_tol": 0.005})["cs_reached"] is False


def test_falling_q_after_the_peak_is_rejected():
    """Post-peak softening: the window means of two windows may agree; the trend does not."""
    ea, p, _, e = plateau_series()
    q = 240e3 * np.exp(-3.0 * (ea - 0.25).clip(0))    # falls 3 % per 1 % from 25 %
    cs = critical_state(ea, p, q, e, **TOL)
    assert cs["cs_reached"] is False and cs["q_trend"] < -0.01


def test_the_void_ratio_is_tested_where_the_volume_moves():
    ea, p, q, _ = plateau_series()
    e = 0.6 + 0.5 * ea                                 # +0.005 per 1 % of strain
    assert critical_state(ea, p, q, e, **TOL)["cs_reached"] is False
    cs = critical_state(ea, p, q, e, **TOL, check_e=False)
    assert cs["cs_reached"] is True and cs["e_trend"] == pytest.approx(0.005, rel=1e-9)


def test_noise_correlated_over_outputs_widens_the_interval():
    """AR(1) noise (rho 0.9): fewer effectively independent outputs, so a wider interval
    than the white-noise formula would give; white noise on a flat state passes."""
    rng = np.random.default_rng(7)
    ea, p, q, e = plateau_series(n=1201)
    white = critical_state(ea, p * (1 + 0.01 * rng.standard_normal(ea.size)), q, e, **TOL)
    assert white["cs_reached"] is True
    x = ea[ea >= 0.25]
    y = 1.0 + ar1(rng, x.size, 0.9, 0.02)
    t = trend(x, y)
    assert t["n_eff"] < 0.2 * x.size
    # the naive interval: the same slope, n - 2 degrees of freedom, uncorrelated residuals
    xs = x / 0.01
    resid = y - np.polyval(np.polyfit(xs, y, 1), xs)
    se = np.sqrt(np.sum(resid ** 2) / (x.size - 2) / np.sum((xs - xs.mean()) ** 2))
    assert t["ci_high"] - t["slope"] > 3 * 1.97 * se


def test_the_interval_covers_the_true_trend():
    """Over many AR(1) noise draws on a known trend, the 95 % interval holds the true
    slope in at least ~90 % of draws (the AR(1) correction is approximate)."""
    rng = np.random.default_rng(11)
    x = np.linspace(0.25, 0.30, 21)
    covered = 0
    for _ in range(400):
        y = 1.0 + 0.5 * (x - 0.25) + ar1(rng, x.size, 0.6, 0.01)   # slope 0.005 per 1 %
        t = trend(x, y)
        covered += t["ci_low"] <= 0.005 <= t["ci_high"]
    assert covered >= 0.90 * 400, covered


def test_stop_check_writes_a_lammps_include(tmp_path):
    from demtriax.data import critical_state as mod

    ea, p, q, e = plateau_series()
    series = tmp_path / "series.txt"
    rows = "\n".join(f"{i} {x} {pp} {qq} {ee}" for i, (x, pp, qq, ee) in enumerate(zip(ea, p, q, e)))
    series.write_text("# step axial_strain p_eff q void_ratio\n" + rows + "\n")
    out = tmp_path / "cs_stop.lmp"
    args = ["check", str(series), str(out), "--window", "0.05", "--rate-tol", "0.02",
            "--e-tol", "0.002", "--check-e", "1"]
    assert mod.main(args) == 0
    text = out.read_text()
    assert text.splitlines()[-1] == "variable cs_stop equal 1"
    assert text.startswith('print "CS CHECK eps_a=0.30000')
    # a rising q is not critical state
    series.write_text("# step axial_strain p_eff q void_ratio\n" + "\n".join(
        f"{i} {x} {pp} {1e5 + 2e6 * x} {ee}" for i, (x, pp, ee) in enumerate(zip(ea, p, e))) + "\n")
    assert mod.main(args) == 0
    assert out.read_text().splitlines()[-1] == "variable cs_stop equal 0"
    # nor is a series shorter than one window
    series.write_text("# step axial_strain p_eff q void_ratio\n0 0.0 1 1 0.5\n1 0.01 1 1 0.5\n")
    assert mod.main(args) == 0
    assert out.read_text() == "variable cs_stop equal 0\n"


def test_the_replayed_stop_is_the_first_passing_check_from_the_minimum_strain():
    """p' rises until 18 % of strain, then stays: checks every 1 % from 10 % on."""
    ea = np.linspace(0.0, 0.3, 601)
    step = np.arange(ea.size) * 100                    # 0.0005 of strain per 100 steps
    p = 2e5 * np.exp(4.0 * np.minimum(ea, 0.18))
    q, e = 1.2 * p, np.full(ea.size, 0.6)
    every = 20                                          # outputs: 1 % of strain
    stop = first_stop(step, ea, p, q, e, every, 0.10, **TOL)
    # the 5 % window must lie beyond 18 %: the first check that passes is at 23 % or later
    assert stop is not None and stop["step"] % (every * 100) == 0
    assert 0.23 - 1e-9 <= stop["strain_end"] <= 0.25
    assert stop["strain_end"] == pytest.approx(ea[step == stop["step"]][0])
    # it is the same as the test on the series cut there, and the check before it fails
    cut = step <= stop["step"]
    assert critical_state(ea[cut], p[cut], q[cut], e[cut], **TOL)["cs_reached"] is True
    before = step <= stop["step"] - every * 100
    assert critical_state(ea[before], p[before], q[before], e[before], **TOL)["cs_reached"] is False
    # nothing before the minimum strain, and None if no check passes
    flat = np.full(ea.size, 2e5)
    assert first_stop(step, ea, flat, 1.2 * flat, e, every, 0.12, **TOL)["strain_end"] == \
        pytest.approx(0.12)
    assert first_stop(step, ea, 2e5 * np.exp(4.0 * ea), q, e, every, 0.10, **TOL) is None


def test_too_short_series_raises():
    ea = np.linspace(0.0, 0.03, 50)
    ones = np.ones_like(ea)
    with pytest.raises(InsufficientDataError, match="shorter than the critical-state window"):
        critical_state(ea, ones, ones, ones, **TOL)


def test_too_few_points_in_window_raises():
    ea = np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.28, 0.3])
    ones = np.ones_like(ea)
    with pytest.raises(InsufficientDataError, match="only 3 outputs"):
        critical_state(ea, ones, ones, ones, **TOL)


def test_length_mismatch_and_nan_raise_naming_the_field():
    ea, p, q, e = plateau_series()
    with pytest.raises(ValueError, match="void_ratio"):
        critical_state(ea, p, q, e[:-1], **TOL)
    q = q.copy()
    q[-1] = np.nan
    with pytest.raises(ValueError, match="q has non-finite values"):
        critical_state(ea, p, q, e, **TOL)
    with pytest.raises(ValueError, match="rate_tol must be > 0"):
        critical_state(ea, p, q, e, window=0.05, rate_tol=0.0, e_tol=0.002)


def test_m_cs_nan_when_p_zero():
    ea = np.linspace(0, 0.2, 100)
    zeros = np.zeros_like(ea)
    cs = critical_state(ea, zeros, zeros, zeros + 0.7, **TOL)
    assert np.isnan(cs["M_cs"])


def test_secant_shear_modulus_linear():
    eq = np.linspace(0.0, 0.01, 11)
    g_true = 50e6
    q = 10e3 + 3.0 * g_true * eq
    g = secant_shear_modulus(q, eq)
    assert np.isnan(g[0])
    np.testing.assert_allclose(g[1:], g_true, rtol=1e-12)


def test_secant_shear_modulus_mismatch():
    with pytest.raises(ValueError, match="shear_strain"):
        secant_shear_modulus([1, 2, 3], [0, 1])


def test_stress_ratio_nan_for_nonpositive_p():
    eta = stress_ratio([1.0, 2.0, 3.0], [2.0, 0.0, -1.0])
    assert eta[0] == 0.5 and np.isnan(eta[1]) and np.isnan(eta[2])
