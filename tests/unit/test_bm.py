"""The BM update rule as plain functions (the C++ of bm_law.h, called through ctypes)."""
import numpy as np
import pytest

from demtriax import bm
from demtriax.bm import Params
from demtriax.config import fill_defaults, schema, schema_default

KW, SR, PATM = 2.2e9, 0.95, 1.0e5


def test_fluid_bulk_modulus_eq7():
    # hand values: 1/K_f = 1/K_w + (1 - S_r)/P_a
    assert bm.fluid_bulk_modulus(1.0e5, 1.0, KW) == pytest.approx(KW, rel=1e-15)
    assert bm.fluid_bulk_modulus(1.0e5, 0.95, KW) == pytest.approx(1.0 / (1 / KW + 0.05 / 1e5),
                                                                   rel=1e-15)
    pa = np.array([2.5e4, 1e5, 1e6])
    kf = bm.fluid_bulk_modulus(pa, 0.9, KW)
    assert np.all(np.diff(kf) > 0)                     # stiffer at higher pressure
    assert kf[1] == pytest.approx(9.99546e5, rel=1e-6)  # ~ P_a/(1-S_r) = 1e6: air dominates


def no_cap(**kw):
    return Params(kw=KW, sr=SR, patm=PATM, pmin_factor=0.25, p_max=1e7, cap=1.0,
                  dissipation=0.9999, ctf=0.5, **kw)


@pytest.mark.parametrize("du_total", [2.0e3, -2.0e3, 2.0e4])
def test_uncapped_sequence_matches_the_finite_form_to_first_order(du_total):
    n0, steps = 0.35, 2000
    dsig3 = np.full(steps, -du_total / steps)          # du = -dsig3
    applied, state = bm.steps(no_cap(), dsig3, n0)
    eps = applied.sum()
    # exact finite form of the pore-fluid compression (water + Boyle's air)
    exact = n0 * (SR * du_total / KW + (1 - SR) * du_total / (PATM + du_total))
    # continuous time: half of it; and half of the one-jump Eq. 6 value
    one_jump = n0 * du_total / bm.fluid_bulk_modulus(PATM, SR, KW)
    x = abs(du_total) / PATM                           # first-order accuracy in du/P_a0
    assert eps == pytest.approx(0.5 * exact, rel=2 * x)
    assert eps == pytest.approx(0.5 * one_jump, rel=2 * x)
    assert state[-1, 0] == pytest.approx(du_total, rel=1e-12)    # u accumulates du
    assert np.all(state[:, 4] == 0)                              # the cap never acted
    assert np.all(state[:, 3] == 0.0)                            # nothing stored


def test_pressure_bounds_and_cap_are_never_violated():
    rng = np.random.default_rng(3)
    p = Params(kw=KW, sr=0.9, patm=PATM, pmin_factor=0.25, p_max=2.5e5, cap=2.3e-9,
               dissipation=0.9999, ctf=0.5)
    dsig3 = rng.normal(0.0, 2.0e4, 20000) + np.linspace(-3e3, 3e3, 20000)
    applied, state = bm.steps(p, dsig3, 0.4)
    assert np.all(np.abs(applied) <= p.cap)
    assert state[:, 1].min() >= 0.25 * PATM
    assert state[:, 1].max() <= 2.5e5
    assert state[:, 1].min() == 0.25 * PATM and state[:, 1].max() == 2.5e5   # both bounds reached
    assert state[:, 4].sum() > 0


def test_stored_excess_decays_by_the_dissipation_factor():
    d = 0.99
    p = Params(kw=KW, sr=SR, patm=PATM, pmin_factor=0.25, p_max=1e7, cap=1e-6,
               dissipation=d, ctf=0.5)
    # one large pore-pressure jump, then nothing: the store drains by the cap and decays
    dsig3 = np.zeros(200)
    dsig3[0] = -5.0e4
    applied, state = bm.steps(p, dsig3, 0.4)
    stored = state[:, 3]
    assert stored[0] > 10 * p.cap
    for k in range(1, 200):
        request = stored[k - 1]
        assert applied[k] == pytest.approx(np.clip(request, -p.cap, p.cap), rel=1e-15)
        assert stored[k] == pytest.approx((request - applied[k]) * d, rel=1e-12, abs=1e-30)
    assert np.all(np.diff(stored) < 0)
    assert stored[-1] < stored[0] * d ** 199


def test_full_saturation_reduces_to_water():
    p = Params(kw=KW, sr=1.0, patm=PATM, pmin_factor=0.25, p_max=1e7, cap=1.0,
               dissipation=0.9999, ctf=0.5)
    applied, _ = bm.steps(p, np.full(100, -1e3), 0.35)
    assert applied.sum() == pytest.approx(0.5 * 0.35 * 1e5 / KW, rel=1e-12)


def test_step_scale_takes_the_constants_per_reference_step():
    paper = schema_default("bm")
    paper = fill_defaults(paper, schema()["properties"]["bm"])
    cfg = {**paper, "reference_scene": {"strain_rate": 1.0, "r_min": 5e-5}}
    assert bm.step_scale(cfg, 50.0, 1.5e-4) == pytest.approx(150.0)
    v = bm.fix_values(cfg, 50.0, 1.5e-4)
    assert v["cap"] == pytest.approx(150 * 2.3e-9)
    assert v["dissipation"] == pytest.approx(0.9999 ** 150)
    plain = bm.fix_values(paper, 50.0, 1.5e-4)       # the schema's defaults: the paper's
    assert plain["cap"] == 2.3e-9 and plain["dissipation"] == 0.9999
    assert plain["ctf"] == 0.5 and plain["sr"] == 0.95 and plain["kw"] == 2.2e9
