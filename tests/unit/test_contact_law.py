"""The contact laws of pair style triax/contact as pure functions (physics.md section 2).

demtriax.physics.contact_law calls the plugin's C entry points (lammps_styles/contact_api.cpp),
which call the inline functions of lammps_styles/contact_law.h that the pair style
inlines: these tests check the code the simulations run.  They need the built plugin
(`make plugin`, or $TRIAX_PLUGIN).  The reference values here are written from
physics.md independently, with Python's math.
"""
import math

import numpy as np
import pytest

from demtriax.styles import plugin_lib

G, NU = 2.9e10, 0.2
ESTAR = G / (1.0 - NU)


@pytest.fixture(scope="module")
def law():
    try:
        plugin_lib.load()
    except (FileNotFoundError, OSError) as exc:
        pytest.fail(f"the contact-law tests need the built plugin: {exc}", pytrace=False)
    from demtriax.physics import contact_law

    return contact_law


# ------------------------------------------------- physics.md, in plain Python

def rough_reference(rstar, estar, sigma):
    """Thresholds and exponents of the Otsubo law straight from physics.md."""
    d1, d2 = 0.82 * sigma, 1.24 * sigma
    nt1 = sigma * estar * math.sqrt(2.0 * rstar * sigma)
    nt2 = 100.0 * nt1
    dt2 = (3.0 * nt2 / (4.0 * estar * math.sqrt(rstar))) ** (2.0 / 3.0) + d1 + d2
    b = 2.0 * estar * math.sqrt(rstar * (dt2 - d1 - d2)) * (dt2 - d1) / nt2
    dt1 = (dt2 - d1) * (nt1 / nt2) ** (1.0 / b) + d1
    c = b * (nt2 / nt1) * dt1 * (dt2 - d1) ** (-b) * (dt1 - d1) ** (b - 1.0)
    return dict(d1=d1, d2=d2, nt1=nt1, nt2=nt2, dt1=dt1, dt2=dt2, b=b, c=c)


def rough_force_reference(delta, rstar, estar, sigma):
    r = rough_reference(rstar, estar, sigma)
    if delta <= r["dt1"]:
        n = r["nt1"] * (delta / r["dt1"]) ** r["c"]
        return n, r["c"] * n / delta
    if delta <= r["dt2"]:
        s = (delta - r["d1"]) / (r["dt2"] - r["d1"])
        n = r["nt2"] * s ** r["b"]
        return n, r["b"] * n / (delta - r["d1"])
    s = delta - r["d1"] - r["d2"]
    return 4.0 / 3.0 * estar * math.sqrt(rstar) * s ** 1.5, 2.0 * estar * math.sqrt(rstar * s)


# ------------------------------------------------------------------ smooth law

@pytest.mark.parametrize("rstar", [5.0e-5, 2.5e-4, 1.0e-3])
def test_smooth_law_is_hertz_mindlin(law, rstar):
    delta = np.geomspace(1e-10, 1e-5, 23)
    fn = law.normal_force(delta, rstar, G, NU)
    np.testing.assert_allclose(fn, 4.0 / 3.0 * ESTAR * math.sqrt(rstar) * delta ** 1.5,
                               rtol=1e-12, atol=0)
    a = np.sqrt(rstar * delta)
    np.testing.assert_allclose(law.normal_stiffness(delta, rstar, G, NU), 2.0 * ESTAR * a,
                               rtol=1e-12, atol=0)
    np.testing.assert_allclose(law.tangential_stiffness(delta, rstar, G, NU),
                               4.0 * G * a / (2.0 - NU), rtol=1e-12, atol=0)


def test_estar(law):
    for g, nu in [(2.9e10, 0.2), (1.46e9, 0.2), (1e8, 0.3), (5e9, 0.0)]:
        assert law.estar(g, nu) == pytest.approx(g / (1.0 - nu), rel=1e-14)


# ------------------------------------------------------------------- rough law

def test_rough_constants_match_physics_md(law):
    k = law.rough_constants()
    # physics.md: b ~ 1.5830, c ~ 2.5898, delta_T1 ~ 2.109 sigma*, delta_T2 ~ 24.467 sigma*
    assert k["b"] == pytest.approx(1.5830, abs=5e-5)
    assert k["c"] == pytest.approx(2.5898, abs=5e-5)
    assert k["deltaT1_over_sigma"] == pytest.approx(2.109, abs=5e-4)
    assert k["deltaT2_over_sigma"] == pytest.approx(24.467, abs=5e-4)
    assert k["delta1_over_sigma"] == 0.82 and k["delta2_over_sigma"] == 1.24


@pytest.mark.parametrize("rstar, estar, sigma", [
    (1.0, 1.0, 1.0), (2.5e-4, 3.625e10, 7.07e-7), (5e-5, 1.8e9, 2e-6), (1e-3, 1e8, 1e-8)])
def test_rough_constants_do_not_depend_on_rstar_estar_sigma(law, rstar, estar, sigma):
    ref = rough_reference(rstar, estar, sigma)
    k = law.rough_constants()
    assert ref["b"] == pytest.approx(k["b"], rel=1e-12)
    assert ref["c"] == pytest.approx(k["c"], rel=1e-12)
    assert ref["dt1"] / sigma == pytest.approx(k["deltaT1_over_sigma"], rel=1e-12)
    assert ref["dt2"] / sigma == pytest.approx(k["deltaT2_over_sigma"], rel=1e-12)


@pytest.mark.parametrize("mode, factor", [("sqrt2", math.sqrt(2.0)), ("sq", 1.0)])
def test_sigma_star_choice(law, mode, factor):
    sq = 0.5e-6
    th = law.rough_thresholds(sq, mode)
    k = law.rough_constants()
    sigma = factor * sq
    assert th["sigma_star"] == pytest.approx(sigma, rel=1e-15)
    assert th["delta1"] == pytest.approx(0.82 * sigma, rel=1e-14)
    assert th["delta2"] == pytest.approx(1.24 * sigma, rel=1e-14)
    assert th["deltaT1"] == pytest.approx(k["deltaT1_over_sigma"] * sigma, rel=1e-14)
    assert th["deltaT2"] == pytest.approx(k["deltaT2_over_sigma"] * sigma, rel=1e-14)
    # the mode changes the law: the same overlap carries different forces
    other = "sq" if mode == "sqrt2" else "sqrt2"
    d = 2.0 * sq
    assert law.normal_force(d, 1e-4, G, NU, sq, mode) != law.normal_force(d, 1e-4, G, NU, sq, other)


@pytest.mark.parametrize("sq, rstar, sigma", [(0.5e-6, 2.5e-4, "sqrt2"), (0.5e-6, 6e-5, "sq"),
                                              (2e-7, 1e-3, "sqrt2")])
def test_rough_law_follows_physics_md_in_every_regime(law, sq, rstar, sigma):
    th = law.rough_thresholds(sq, sigma)
    s = th["sigma_star"]
    deltas = np.concatenate([np.geomspace(1e-3 * s, th["deltaT1"], 15),
                             np.geomspace(th["deltaT1"] * 1.0001, th["deltaT2"], 15),
                             np.geomspace(th["deltaT2"] * 1.0001, 200 * s, 15)])
    seen = set()
    for d in deltas:
        n_ref, dn_ref = rough_force_reference(d, rstar, ESTAR, s)
        assert law.normal_force(d, rstar, G, NU, sq, sigma) == pytest.approx(n_ref, rel=1e-12)
        dn = law.normal_stiffness(d, rstar, G, NU, sq, sigma)
        assert dn == pytest.approx(dn_ref, rel=1e-12)
        # k_t = 2(1-nu)/(2-nu) dN/ddelta
        assert law.tangential_stiffness(d, rstar, G, NU, sq, sigma) == pytest.approx(
            2.0 * (1.0 - NU) / (2.0 - NU) * dn_ref, rel=1e-12)
        seen.add(law.regime(d, rstar, G, NU, sq, sigma=sigma)[3])
    assert seen == {1, 2, 3}


@pytest.mark.parametrize("rstar", [6e-5, 2.5e-4, 1e-3])
def test_rough_law_continuous_at_thresholds(law, rstar):
    sq = 0.5e-6
    th = law.rough_thresholds(sq)
    for name, lower, upper in (("deltaT1", 1, 2), ("deltaT2", 2, 3)):
        d = th[name]
        lo = law.regime(d, rstar, G, NU, sq, which=lower)
        hi = law.regime(d, rstar, G, NU, sq, which=upper)
        # both regimes' formulas at the threshold itself: N, dN/ddelta and k_t agree
        for k in range(3):
            assert hi[k] == pytest.approx(lo[k], rel=1e-12), (name, k)
        # and the law just below and above it
        below = law.normal_force(d * (1 - 1e-10), rstar, G, NU, sq)
        above = law.normal_force(d * (1 + 1e-10), rstar, G, NU, sq)
        assert above == pytest.approx(below, rel=1e-9)
        kb = law.normal_stiffness(d * (1 - 1e-10), rstar, G, NU, sq)
        ka = law.normal_stiffness(d * (1 + 1e-10), rstar, G, NU, sq)
        assert ka == pytest.approx(kb, rel=1e-9)
    assert law.regime(th["deltaT1"], rstar, G, NU, sq)[3] == 1
    assert law.regime(th["deltaT2"], rstar, G, NU, sq)[3] == 2


def test_rough_stiffness_is_the_derivative_of_the_force(law):
    sq, rstar = 0.5e-6, 2.5e-4
    th = law.rough_thresholds(sq)
    for d in (0.3 * th["deltaT1"], 0.5 * (th["deltaT1"] + th["deltaT2"]), 3 * th["deltaT2"]):
        h = 1e-6 * d
        fd = (law.normal_force(d + h, rstar, G, NU, sq) - law.normal_force(d - h, rstar, G, NU, sq)) / (2 * h)
        assert law.normal_stiffness(d, rstar, G, NU, sq) == pytest.approx(fd, rel=1e-8)


def test_rough_tends_to_shifted_hertz_and_smooth_is_sq_zero(law):
    sq, rstar = 0.5e-6, 2.5e-4
    th = law.rough_thresholds(sq)
    d = 1e3 * th["sigma_star"]
    s = d - th["delta1"] - th["delta2"]
    assert law.normal_force(d, rstar, G, NU, sq) == pytest.approx(
        law.normal_force(s, rstar, G, NU, 0.0), rel=1e-13)
    # the rough law is softer than the smooth one at the same overlap (its offsets)
    assert law.normal_force(d, rstar, G, NU, sq) < law.normal_force(d, rstar, G, NU, 0.0)


def test_fast_power_is_accurate(law):
    rng = np.random.default_rng(3)
    xs = np.concatenate([np.geomspace(1e-300, 1e300, 2001), 10.0 ** rng.uniform(-12, 2, 3000)])
    for which in (1, 2):
        q = law.pow_small_exponent(which)
        err = max(abs(law.pow_small(x, which) / x ** q - 1.0) for x in xs)
        assert err < 2e-15, (which, err)
    assert law.pow_small(0.0, 1) == 0.0


def test_bad_arguments(law):
    with pytest.raises(ValueError, match="G must be > 0"):
        law.normal_force(1e-7, 1e-4, -1.0, NU)
    with pytest.raises(ValueError, match="nu must be in"):
        law.normal_force(1e-7, 1e-4, G, 0.6)
    with pytest.raises(ValueError, match="Sq must be >= 0"):
        law.normal_force(1e-7, 1e-4, G, NU, -1e-6)
    with pytest.raises(ValueError, match="sigma must be one of"):
        law.normal_force(1e-7, 1e-4, G, NU, 1e-6, sigma="sqrt3")
    with pytest.raises(ValueError, match="needs Sq > 0"):
        law.regime(1e-7, 1e-4, G, NU, 0.0)
