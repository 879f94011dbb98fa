"""Unit tests for demtriax.physics.psd (diameters in metres, percent passing in %)."""

import math

import numpy as np
import pytest

from demtriax.physics.psd import PAPER_PSD_POINTS_MM, PSD, grading_stats, paper_psd, sphere_volume


# ------------------------------------------------------------ paper curve
def test_paper_points_constant():
    assert PAPER_PSD_POINTS_MM[0] == (0.1, 0.0)
    assert PAPER_PSD_POINTS_MM[-1] == (1.0, 100.0)
    p = paper_psd()
    assert p.d_min == pytest.approx(1.0e-4, rel=1e-15)
    assert p.d_max == pytest.approx(1.0e-3, rel=1e-15)


def test_paper_statistics_match_paper():
    p = paper_psd()
    assert round(p.d50 * 1e3, 3) == 0.516
    assert round(p.cu, 3) == 3.004
    assert round(p.cc, 3) == 0.573
    # By hand from the points: Cu = 0.680/0.2264, Cc = 0.297^2/(0.2264*0.680).
    assert p.cu == pytest.approx(0.680 / 0.2264, rel=1e-12)
    assert p.cc == pytest.approx(0.297**2 / (0.2264 * 0.680), rel=1e-12)
    assert p.d10 == pytest.approx(0.2264e-3, rel=1e-12)
    assert p.d30 == pytest.approx(0.297e-3, rel=1e-12)
    assert p.d60 == pytest.approx(0.680e-3, rel=1e-12)


# ---------------------------------------------------------- interpolation
def test_passing_is_log_linear_between_points():
    p = PSD([(1e-4, 0.0), (4e-4, 40.0), (1e-3, 100.0)])
    # geometric mean of a segment is half-way in percent
    assert p.passing(2e-4) == pytest.approx(20.0, rel=1e-12)
    assert p.passing(math.sqrt(4e-4 * 1e-3)) == pytest.approx(70.0, rel=1e-12)
    assert p.passing(1e-4) == 0.0
    assert p.passing(1e-3) == 100.0
    # a cumulative curve is 0 below d_min and 100 above d_max
    assert p.passing(5e-5) == 0.0
    assert p.passing(2e-3) == 100.0


def test_round_trip_passing_of_diameter_at():
    p = paper_psd()
    x = np.linspace(0.0, 100.0, 201)
    np.testing.assert_allclose(p.passing(p.diameter_at(x)), x, rtol=0, atol=1e-9)
    d = np.geomspace(p.d_min, p.d_max, 57)
    np.testing.assert_allclose(p.diameter_at(p.passing(d)), d, rtol=1e-12)


def test_scalar_in_scalar_out():
    p = paper_psd()
    assert isinstance(p.passing(3e-4), float)
    assert isinstance(p.diameter_at(50), float)


def test_flat_segment_inverse_takes_smallest_diameter():
    p = PSD([(1e-4, 0.0), (2e-4, 50.0), (5e-4, 50.0), (1e-3, 100.0)])
    assert p.diameter_at(50.0) == pytest.approx(2e-4, rel=1e-12)
    assert p.passing(3e-4) == 50.0


@pytest.mark.parametrize("bad", [-1.0, 100.5, float("nan")])
def test_diameter_at_out_of_range_raises(bad):
    with pytest.raises(ValueError, match=r"psd: diameter_at\(percent\) needs 0 <= percent <= 100"):
        paper_psd().diameter_at(bad)


def test_passing_non_positive_diameter_raises():
    with pytest.raises(ValueError, match=r"psd: passing\(d\) needs finite diameters > 0"):
        paper_psd().passing(0.0)


# --------------------------------------------------------------- validation
def test_diameters_not_strictly_increasing():
    with pytest.raises(ValueError, match="psd: diameters must be strictly increasing"):
        PSD([(1e-4, 0), (3e-4, 20), (2e-4, 50), (1e-3, 100)])
    with pytest.raises(ValueError, match="psd: diameters must be strictly increasing"):
        PSD([(1e-4, 0), (3e-4, 20), (3e-4, 50), (1e-3, 100)])


def test_percent_not_monotonic():
    with pytest.raises(ValueError, match="psd: percent passing must be non-decreasing"):
        PSD([(1e-4, 0), (3e-4, 60), (5e-4, 50), (1e-3, 100)])


def test_percent_must_start_at_0():
    with pytest.raises(
        ValueError,
        match=r"psd: percent passing must start at 0 and end at 100 \(got 5 \.\.\. 100\)",
    ):
        PSD([(1e-4, 5), (1e-3, 100)])


def test_percent_must_end_at_100():
    with pytest.raises(
        ValueError,
        match=r"psd: percent passing must start at 0 and end at 100 \(got 0 \.\.\. 99\)",
    ):
        PSD([(1e-4, 0), (1e-3, 99)])


def test_d_min_must_be_below_d_max():
    with pytest.raises(ValueError, match="psd: d_min must be < d_max"):
        PSD([(1e-3, 0), (1e-4, 100)])
    with pytest.raises(ValueError, match="psd: d_min must be < d_max"):
        PSD([(1e-3, 0), (1e-3, 100)])


def test_too_few_points_and_bad_values():
    with pytest.raises(ValueError, match="psd: need at least 2"):
        PSD([(1e-4, 0)])
    with pytest.raises(ValueError, match="psd: diameters must be > 0"):
        PSD([(0.0, 0), (1e-3, 100)])
    with pytest.raises(ValueError, match="psd: point 1 must be a"):
        PSD([(1e-4, 0), (1e-3,)])


# ---------------------------------------------------------------- truncation
def test_truncated_renormalises_mass():
    p = paper_psd()
    lo, hi = 0.25e-3, 0.6e-3
    t = p.truncated(lo, hi)
    assert t.d_min == lo and t.d_max == hi
    assert t.passing(lo) == 0.0 and t.passing(hi) == 100.0
    # interior points kept, percent renormalised
    assert [d for d, _ in t.points] == [lo, 0.297e-3, 0.516e-3, hi]
    d = np.geomspace(lo, hi, 31)
    expected = 100.0 * (p.passing(d) - p.passing(lo)) / (p.passing(hi) - p.passing(lo))
    np.testing.assert_allclose(t.passing(d), expected, rtol=1e-12, atol=1e-12)


def test_truncated_full_range_is_identity():
    p = paper_psd()
    t = p.truncated(p.d_min, p.d_max)
    np.testing.assert_allclose(np.array(t.points), np.array(p.points), rtol=1e-14)


def test_truncated_forgives_only_round_off_at_the_bounds():
    p = paper_psd()
    t = p.truncated(0.1 * 1e-3 * (1 - 1e-15), 1.0 * 1e-3 * (1 + 1e-15))
    assert t.d_min == p.d_min and t.d_max == p.d_max
    # 0.516 * 1e-3 != 0.516 / 1000 in floats; both name the table point
    t2 = p.truncated(0.2e-3, 0.516 * 1e-3)
    assert t2.d_max == p.d50
    assert len(t2.points) == 4
    with pytest.raises(ValueError, match="must lie within the curve's range"):
        p.truncated(0.1e-3 * (1 - 1e-9), 0.5e-3)


def test_truncated_errors():
    p = paper_psd()
    with pytest.raises(ValueError, match="psd: d_min must be < d_max"):
        p.truncated(5e-4, 5e-4)
    with pytest.raises(ValueError, match="must lie within the curve's range"):
        p.truncated(5e-5, 5e-4)
    flat = PSD([(1e-4, 0.0), (2e-4, 50.0), (5e-4, 50.0), (1e-3, 100.0)])
    with pytest.raises(ValueError, match="psd: no mass between"):
        flat.truncated(2.5e-4, 4e-4)


def test_truncated_sample_stays_in_range():
    t = paper_psd().truncated(0.3e-3, 0.7e-3)
    d = t.sample_diameters(np.random.default_rng(3), n=20000)
    assert d.min() >= 0.3e-3 and d.max() <= 0.7e-3


# ------------------------------------------------------------------ sampling
def test_sampled_mass_distribution_matches_psd():
    """A large draw's mass-weighted statistics follow the curve (fixed seed)."""
    p = paper_psd()
    d = p.sample_diameters(np.random.default_rng(20200101), n=1_000_000)
    assert d.min() >= p.d_min and d.max() <= p.d_max
    g = grading_stats(d)
    # Mass is carried by the few large spheres, so D50/D60 scatter by ~0.6 %
    # (one sigma, measured over seeds) at this N; 2.5 % is about 4 sigma.
    for name, ref in [("d10", p.d10), ("d30", p.d30), ("d50", p.d50), ("d60", p.d60),
                      ("cu", p.cu), ("cc", p.cc)]:
        assert getattr(g, name) == pytest.approx(ref, rel=0.025), name
    # Mass fraction per PSD segment.
    v = sphere_volume(d)
    edges = np.array([pt[0] for pt in p.points])
    seg = np.searchsorted(edges, d, side="right") - 1
    seg = np.minimum(seg, len(edges) - 2)
    mass_frac = np.bincount(seg, weights=v, minlength=len(edges) - 1) / v.sum()
    expected = np.diff([pt[1] for pt in p.points]) / 100.0
    np.testing.assert_allclose(mass_frac, expected, atol=0.015)


def test_number_distribution_within_segment_is_d_minus_3_in_log_d():
    """Single segment: the number pdf in ln d is ~ d^-3, so P(d < x) is known."""
    a, b = 1e-4, 1e-3
    p = PSD([(a, 0.0), (b, 100.0)])
    d = p.sample_diameters(np.random.default_rng(7), n=200_000)
    x = 2e-4
    expected = (a**-3 - x**-3) / (a**-3 - b**-3)
    assert np.mean(d < x) == pytest.approx(expected, abs=0.005)


def test_fill_solid_volume():
    p = paper_psd()
    target = (5e-3) ** 3 * 0.63
    d = p.sample_diameters(np.random.default_rng(11), solid_volume=target)
    vol = np.cumsum(sphere_volume(d))
    assert vol[-1] >= target
    assert vol[-2] < target  # stops at the first sphere that reaches the target
    # expected count from the analytic number density
    assert d.size == pytest.approx(p.expected_count(target), rel=0.03)


def test_sampling_is_deterministic():
    p = paper_psd()
    a = p.sample_diameters(np.random.default_rng(123), n=1000)
    b = p.sample_diameters(np.random.default_rng(123), n=1000)
    c = p.sample_diameters(np.random.default_rng(124), n=1000)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    va = p.sample_diameters(np.random.default_rng(5), solid_volume=1e-8)
    vb = p.sample_diameters(np.random.default_rng(5), solid_volume=1e-8)
    np.testing.assert_array_equal(va, vb)


def test_sample_diameters_argument_errors():
    p = paper_psd()
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="exactly one of solid_volume or n"):
        p.sample_diameters(rng)
    with pytest.raises(ValueError, match="exactly one of solid_volume or n"):
        p.sample_diameters(rng, solid_volume=1e-9, n=10)
    with pytest.raises(ValueError, match="n must be an integer >= 1"):
        p.sample_diameters(rng, n=0)
    with pytest.raises(ValueError, match="solid_volume must be > 0"):
        p.sample_diameters(rng, solid_volume=-1.0)
    with pytest.raises(ValueError, match="numpy.random.Generator"):
        p.sample_diameters(42, n=10)


# ------------------------------------------------------------ grading stats
def test_grading_stats_monodisperse():
    g = grading_stats([2e-4] * 10)
    assert g.n == 10
    assert g.d10 == g.d50 == g.d60 == 2e-4
    assert g.cu == 1.0 and g.cc == 1.0
    assert g.mean_radius == pytest.approx(1e-4)


def test_grading_stats_two_sizes():
    # one sphere of d=2 carries 8/9 of the mass, one of d=1 carries 1/9
    g = grading_stats([2e-3, 1e-3])
    assert g.d_min == 1e-3 and g.d_max == 2e-3
    # 11.1 % passes at d = 1 mm, so D10 is the smallest sphere
    assert g.d10 == 1e-3
    # D50 is log-linear between (1 mm, 100/9 %) and (2 mm, 100 %)
    t = (50 - 100 / 9) / (100 - 100 / 9)
    assert g.d50 == pytest.approx(1e-3 * 2**t, rel=1e-12)
    assert g.mean_radius == pytest.approx(0.75e-3)
    assert g.n == 2


def test_grading_stats_errors():
    with pytest.raises(ValueError, match="at least one diameter"):
        grading_stats([])
    with pytest.raises(ValueError, match="finite diameters > 0"):
        grading_stats([1e-4, -1e-4])
