"""Unit tests for demtriax.physics.timestep (SI units)."""

import math

import numpy as np
import pytest

from demtriax.physics.timestep import inertial_number, rayleigh_timestep, steps_for_strain, timestep


def test_rayleigh_hand_computed():
    # R = 5e-5 m, rho = 2675 kg/m^3, G = 29 GPa, nu = 0.2:
    # sqrt(2675/29e9) = 3.037124e-4 s/m; pi*5e-5*that = 4.770706e-8;
    # denominator 0.1631*0.2 + 0.8766 = 0.90922  ->  5.247033e-8 s
    assert rayleigh_timestep(5e-5, 2675.0, 29e9, 0.2) == pytest.approx(5.247033e-8, rel=1e-6)


def test_reduced_shear_modulus_gives_sqrt20_larger_step():
    full = rayleigh_timestep(5e-5, 2675.0, 29e9, 0.2)
    reduced = rayleigh_timestep(5e-5, 2675.0, 29e9 / 20, 0.2)
    assert reduced / full == pytest.approx(math.sqrt(20), rel=1e-12)
    assert round(reduced / full, 1) == 4.5


def test_rayleigh_proportional_to_radius():
    a = rayleigh_timestep(5e-5, 2675.0, 29e9, 0.2)
    b = rayleigh_timestep(1e-4, 2675.0, 29e9, 0.2)
    assert b / a == pytest.approx(2.0, rel=1e-14)


def test_timestep_fraction():
    dt_r = rayleigh_timestep(5e-5, 2675.0, 29e9, 0.2)
    assert timestep(5e-5, 2675.0, 29e9, 0.2, 0.2) == pytest.approx(0.2 * dt_r, rel=1e-15)
    assert timestep(5e-5, 2675.0, 29e9, 0.2, 1.0) == dt_r
    assert timestep(5e-5, 2675.0, 29e9, 0.2, 3.0) == pytest.approx(3.0 * dt_r, rel=1e-15)
    for bad in (0.0, -0.1, 20.5):
        with pytest.raises(ValueError, match=r"fraction of the Rayleigh step must be in \(0, 20\]"):
            timestep(5e-5, 2675.0, 29e9, 0.2, bad)


@pytest.mark.parametrize(
    "args, field",
    [
        ((0.0, 2675.0, 29e9, 0.2), "r_min"),
        ((5e-5, -1.0, 29e9, 0.2), "density"),
        ((5e-5, 2675.0, 0.0, 0.2), "shear_modulus"),
        ((5e-5, 2675.0, 29e9, 0.5), "poisson_ratio"),
    ],
)
def test_rayleigh_validation_names_field(args, field):
    with pytest.raises(ValueError, match=f"timestep: {field}"):
        rayleigh_timestep(*args)


def test_inertial_number_value():
    # 1/s, d50 = 0.516 mm, rho = 2675, p' = 150 kPa
    i = inertial_number(1.0, 0.516e-3, 2675.0, 150e3)
    assert isinstance(i, float)
    assert i == pytest.approx(0.516e-3 * math.sqrt(2675.0 / 150e3), rel=1e-14)
    assert i == pytest.approx(6.890742e-5, rel=1e-6)
    # sign convention of the strain rate does not matter
    assert inertial_number(-1.0, 0.516e-3, 2675.0, 150e3) == i


def test_inertial_number_vectorised_nan_where_unloaded():
    p = np.array([150e3, 0.0, -5.0, 600e3, np.nan])
    out = inertial_number(1.0, 0.516e-3, 2675.0, p)
    assert out.shape == (5,)
    assert np.isnan(out[1]) and np.isnan(out[2]) and np.isnan(out[4])
    assert out[0] == pytest.approx(6.890742e-5, rel=1e-6)
    assert out[3] == pytest.approx(out[0] / 2, rel=1e-14)  # I ~ p'^-1/2
    rates = np.array([0.5, 1.0])
    np.testing.assert_allclose(
        inertial_number(rates, 0.516e-3, 2675.0, 150e3), rates * out[0], rtol=1e-14
    )


def test_inertial_number_bad_parameters():
    with pytest.raises(ValueError, match="d50 > 0 m and density > 0"):
        inertial_number(1.0, 0.0, 2675.0, 150e3)


def test_steps_for_strain():
    assert steps_for_strain(0.1, 1.0, 1e-3) == 100  # 100.00000000000001 in floats
    assert steps_for_strain(0.1, 1.0, 3e-3) == 34  # 33.3 -> 34
    assert isinstance(steps_for_strain(0.25, 1.0, 1e-8), int)
    with pytest.raises(ValueError, match="timestep: strain_rate"):
        steps_for_strain(0.1, 0.0, 1e-3)


def test_full_scale_step_count_matches_physics_note():
    # physics.md section 7: R_min = 0.05 mm, G = 29 GPa, f = 0.2, 25 % at 1/s -> ~2.4e7 steps
    dt = timestep(5e-5, 2675.0, 29e9, 0.2, 0.2)
    n = steps_for_strain(0.25, 1.0, dt)
    assert n == math.ceil(0.25 / dt)
    assert round(n / 1e7, 1) == 2.4


def test_the_rate_law_fixed_or_holding_the_inertial_number_within_its_limits():
    from demtriax.physics.timestep import rate_limits, shear_rate

    fixed = {"strain_rate": 1.0, "inertial_number": None, "max_strain_rate": None}
    assert rate_limits(fixed) == (1.0, 1.0)
    assert shear_rate(fixed, 2650.0, 5e-4, 1.5e5) == 1.0
    held = {"strain_rate": 1.0, "inertial_number": 1e-4, "max_strain_rate": 50.0}
    p = np.array([1.0e3, 1.5e5, 1.0e10])
    want = np.clip(1e-4 * np.sqrt(p / 2650.0) / 5e-4, 1.0, 50.0)   # I sqrt(p'/rho)/d50
    np.testing.assert_allclose(shear_rate(held, 2650.0, 5e-4, p), want, rtol=1e-15)
    assert want[0] == 1.0 and want[-1] == 50.0 and 1.0 < want[1] < 50.0
    assert rate_limits({**held, "max_strain_rate": None}) == (1.0, 100.0)
