import numpy as np
import pytest

from demtriax.critical_state import (
    InsufficientDataError,
    critical_state,
    secant_shear_modulus,
    stress_ratio,
)


def plateau_series(n=601, final=0.3, p_inf=200e3, q_inf=240e3, e_inf=0.62, scale=0.02):
    """Exponential approach to a plateau: x = x_inf + (x0 - x_inf) exp(-ea/scale)."""
    ea = np.linspace(0.0, final, n)
    decay = np.exp(-ea / scale)
    p = p_inf + (300e3 - p_inf) * decay
    q = q_inf * (1.0 - decay)
    e = e_inf + (0.60 - e_inf) * decay
    return ea, p, q, e


def test_plateau_reached_with_window_means():
    ea, p, q, e = plateau_series()
    cs = critical_state(ea, p, q, e, window=0.05)
    assert cs["cs_reached"] is True
    mask = ea >= ea.max() - 0.05
    assert cs["n_samples"] == mask.sum()
    assert cs["window"] == 0.05
    assert cs["p_cs"] == pytest.approx(p[mask].mean(), rel=1e-12)
    assert cs["q_cs"] == pytest.approx(q[mask].mean(), rel=1e-12)
    assert cs["e_cs"] == pytest.approx(e[mask].mean(), rel=1e-12)
    # the plateau values themselves (decay is ~1e-5 there)
    assert cs["p_cs"] == pytest.approx(200e3, rel=1e-4)
    assert cs["q_cs"] == pytest.approx(240e3, rel=1e-4)
    assert cs["M_cs"] == pytest.approx(cs["q_cs"] / cs["p_cs"], rel=1e-12)
    assert cs["e_cs"] == pytest.approx(0.62, abs=1e-5)


def test_still_rising_q_not_reached():
    ea, p, q, e = plateau_series()
    q_rising = 100e3 + 2e6 * ea  # +100 kPa across the 5 % window, ~20 % of q
    cs = critical_state(ea, p, q_rising, e)
    assert cs["cs_reached"] is False
    assert cs["dq_rel"] > 0.05
    # the means are still reported
    mask = ea >= ea.max() - 0.05
    assert cs["q_cs"] == pytest.approx(q_rising[mask].mean())


def test_drifting_void_ratio_not_reached():
    ea, p, q, _ = plateau_series()
    e = 0.6 + 0.2 * ea  # the means of adjacent 5 % windows differ by 0.01 > 0.005
    cs = critical_state(ea, p, q, e)
    assert cs["cs_reached"] is False
    assert cs["de_abs"] == pytest.approx(0.01, rel=0.01)
    # a looser e tolerance accepts it
    assert critical_state(ea, p, q, e, e_tol=0.02)["cs_reached"] is True


def test_rate_tol_is_a_parameter():
    ea, p, _, e = plateau_series()
    q = 200e3 * (1 + 0.1 * ea)  # 0.5 % change across the window
    assert critical_state(ea, p, q, e, rate_tol=0.05)["cs_reached"] is True
    assert critical_state(ea, p, q, e, rate_tol=0.001)["cs_reached"] is False


def test_reached_compares_the_final_window_with_the_one_before():
    ea, p, q, e = plateau_series()
    # a step of +12 % in q at eps_a = 0.27 (inside the final window, not the one before):
    # the final window's mean is 7.2 % above the one before
    q_step = np.where(ea >= 0.27, 1.12 * q, q)
    cs = critical_state(ea, p, q_step, e, window=0.05)
    before = (ea >= 0.20) & (ea < 0.25)
    assert cs["dq_rel"] == pytest.approx(abs(cs["q_cs"] - q_step[before].mean()) / cs["q_cs"])
    assert cs["cs_reached"] is False
    assert critical_state(ea, p, q_step, e, window=0.05, rate_tol=0.08)["cs_reached"] is True


def test_fluctuations_average_out_over_windows():
    # +-10 % noise on a flat state: each window's mean is flat to well under 5 %
    rng = np.random.default_rng(3)
    ea, p, q, e = plateau_series(n=1201)
    q_noisy = q * (1 + 0.1 * rng.standard_normal(ea.size))
    assert critical_state(ea, p, q_noisy, e)["cs_reached"] is True


def test_shorter_than_two_windows_is_never_reached():
    ea = np.linspace(0.0, 0.08, 81)
    ones = np.ones_like(ea)
    cs = critical_state(ea, ones, ones, ones, window=0.05)
    assert cs["cs_reached"] is False
    assert cs["p_cs"] == 1.0


def test_stop_check_writes_a_lammps_include(tmp_path):
    from demtriax import critical_state as mod

    ea, p, q, e = plateau_series()
    series = tmp_path / "series.txt"
    rows = "\n".join(f"{i} {x} {pp} {qq} {ee}" for i, (x, pp, qq, ee) in enumerate(zip(ea, p, q, e)))
    series.write_text("# step axial_strain p_eff q void_ratio\n" + rows + "\n")
    out = tmp_path / "cs_stop.lmp"
    args = ["check", str(series), str(out), "--window", "0.05", "--rate-tol", "0.05",
            "--e-tol", "0.005"]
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


def test_too_short_series_raises():
    ea = np.linspace(0.0, 0.03, 50)
    ones = np.ones_like(ea)
    with pytest.raises(InsufficientDataError, match="shorter than the critical-state window"):
        critical_state(ea, ones, ones, ones, window=0.05)


def test_too_few_points_in_window_raises():
    ea = np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.28, 0.3])
    ones = np.ones_like(ea)
    with pytest.raises(InsufficientDataError, match="only 3 samples"):
        critical_state(ea, ones, ones, ones, window=0.05)


def test_length_mismatch_and_nan_raise_naming_the_field():
    ea, p, q, e = plateau_series()
    with pytest.raises(ValueError, match="void_ratio"):
        critical_state(ea, p, q, e[:-1])
    q = q.copy()
    q[-1] = np.nan
    with pytest.raises(ValueError, match="q has 1 non-finite"):
        critical_state(ea, p, q, e)


def test_m_cs_nan_when_p_zero():
    ea = np.linspace(0, 0.2, 100)
    zeros = np.zeros_like(ea)
    cs = critical_state(ea, zeros, zeros, zeros + 0.7)
    assert np.isnan(cs["M_cs"])
    assert cs["cs_reached"] is True  # exactly flat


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
