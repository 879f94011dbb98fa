"""The rate and time-step laws of fix triax (lammps_styles/step_law.h), through their C
entry points: the code the fix runs."""
import ctypes
import math

import numpy as np
import pytest

from demtriax.physics.timestep import inertial_number, rate_for_inertial_number
from demtriax.styles import plugin_lib

_D = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def lib():
    lib = plugin_lib.load()
    lib.triax_inertial_rate.restype = ctypes.c_double
    lib.triax_inertial_rate.argtypes = [ctypes.c_double] * 4
    lib.triax_next_rate.restype = ctypes.c_double
    lib.triax_next_rate.argtypes = [ctypes.c_double] * 8
    lib.triax_particle_step.restype = ctypes.c_double
    lib.triax_particle_step.argtypes = [ctypes.c_int, _D, _D, _D, _D, ctypes.c_double,
                                        ctypes.c_double]
    lib.triax_next_step.restype = ctypes.c_double
    lib.triax_next_step.argtypes = [ctypes.c_double] * 5
    return lib


def particle_step(lib, normals, kn, kt, lever, mass, radius):
    arr = [np.ascontiguousarray(a, dtype=float) for a in (normals, kn, kt, lever)]
    return lib.triax_particle_step(len(kn), *(a.ctypes.data_as(_D) for a in arr), mass, radius)


def test_inertial_rate_is_the_inverse_of_the_inertial_number(lib):
    d50, rho = 5.16e-4, 2675.0
    for p in (1.5e5, 4e7):
        rate = lib.triax_inertial_rate(1e-4, p, rho, d50)
        assert inertial_number(rate, d50, rho, p) == pytest.approx(1e-4, rel=1e-14)
        # the workflow's own inverse (config start rate, cost model) is the same law
        assert rate_for_inertial_number(1e-4, d50, rho, p) == pytest.approx(rate, rel=1e-14)
    # the paper's scene: 1 /s at 150 kPa is I = 6.9e-5
    assert inertial_number(1.0, d50, rho, 1.5e5) == pytest.approx(6.89e-5, rel=1e-3)
    assert lib.triax_inertial_rate(1e-4, 0.0, rho, d50) == 0.0


def test_rate_follows_p_within_its_limits_and_bounded_steps(lib):
    d50, rho, lo, hi, c = 5e-4, 2675.0, 1.0, 100.0, 0.02
    target = lib.triax_inertial_rate(1e-3, 1e6, rho, d50)
    # the first update (no previous rate) takes the target
    assert lib.triax_next_rate(-1.0, 1e-3, 1e6, rho, d50, lo, hi, c) == pytest.approx(target)
    # later ones move towards it by at most 2 %
    r = lib.triax_next_rate(10.0, 1e-3, 1e6, rho, d50, lo, hi, c)
    assert r == pytest.approx(10.2) and target > 10.2
    assert lib.triax_next_rate(10.0, 1e-3, 1e2, rho, d50, lo, hi, c) == pytest.approx(9.8)
    # the limits hold, p' <= 0 included
    assert lib.triax_next_rate(-1.0, 1e-3, 1e12, rho, d50, lo, hi, c) == hi
    assert lib.triax_next_rate(-1.0, 1e-3, -5.0, rho, d50, lo, hi, c) == lo
    # a rate that follows a rising p' converges on the target
    r = lo
    for _ in range(400):
        r = lib.triax_next_rate(r, 1e-3, 1e6, rho, d50, lo, hi, c)
    assert r == pytest.approx(target, rel=1e-12)


def test_particle_step_of_one_spring(lib):
    # one contact along z: translational stiffness kn along z, kt across; rotation
    # about x and y loads kt at the lever
    m, r, kn, kt, lever = 2e-7, 2e-4, 4e5, 3e5, 1.9e-4
    dt = particle_step(lib, [0.0, 0.0, 1.0], [kn], [kt], [lever], m, r)
    inertia = 0.4 * m * r * r
    expected = min(math.sqrt(m / kn), math.sqrt(m / kt), math.sqrt(inertia / (kt * lever**2)))
    assert dt == pytest.approx(expected, rel=1e-14)
    # the rotational term is the smaller here (2/5 m r^2 / (kt l^2) < m / kt)
    assert dt == pytest.approx(math.sqrt(inertia / (kt * lever**2)), rel=1e-14)


def test_particle_step_adds_contacts_and_ignores_no_contact(lib):
    m, r = 2e-7, 2e-4
    one = particle_step(lib, [1.0, 0.0, 0.0], [4e5], [3e5], [r], m, r)
    # six contacts of a cubic arrangement: every axis gets 2 kn + 4 kt
    normals = [1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1]
    six = particle_step(lib, normals, [4e5] * 6, [3e5] * 6, [r] * 6, m, r)
    inertia = 0.4 * m * r * r
    assert six == pytest.approx(min(math.sqrt(m / (2 * 4e5 + 4 * 3e5)),
                                    math.sqrt(inertia / (4 * 3e5 * r * r))), rel=1e-14)
    assert six < one
    assert math.isinf(particle_step(lib, [], [], [], [], m, r))


def test_next_step_is_safe_bounded_and_smooth(lib):
    # safety x the smallest particle step, at most dt_max
    assert lib.triax_next_step(-1.0, 1e-7, 0.5, 1e-6, 0.01) == pytest.approx(5e-8)
    assert lib.triax_next_step(-1.0, 1e-5, 0.5, 1e-6, 0.01) == 1e-6
    # no contacts anywhere: dt_max
    assert lib.triax_next_step(-1.0, math.inf, 0.5, 1e-6, 0.01) == 1e-6
    # it rises by at most 1 % per update, and falls at once
    assert lib.triax_next_step(4e-8, 1e-7, 0.5, 1e-6, 0.01) == pytest.approx(4.04e-8)
    assert lib.triax_next_step(8e-8, 1e-7, 0.5, 1e-6, 0.01) == pytest.approx(5e-8)
