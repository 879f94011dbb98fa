"""The BM update rule as plain functions (the C++ of bm_law.h, called through ctypes)."""
import math

import numpy as np
import pytest

from demtriax.physics import bm
from demtriax.physics.bm import Params
from demtriax.plan.config import fill_defaults, schema, schema_default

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


DEA = 1.0e-6      # axial strain per step


def no_cap(**kw):
    return Params(kw=KW, sr=SR, patm=PATM, pmin_factor=0.25, p_max=1e7, dilatancy=1e9,
                  decay_strain=1.0, ctf=0.5, **kw)


@pytest.mark.parametrize("du_total", [2.0e3, -2.0e3, 2.0e4])
def test_unbounded_sequence_matches_the_finite_form_to_first_order(du_total):
    n0, steps = 0.35, 2000
    dsig3 = np.full(steps, -du_total / steps)          # du = -dsig3
    applied, state = bm.steps(no_cap(), dsig3, n0, DEA)
    eps = applied.sum()
    # exact finite form of the pore-fluid compression (water + Boyle's air)
    exact = n0 * (SR * du_total / KW + (1 - SR) * du_total / (PATM + du_total))
    # continuous time: half of it; and half of the one-jump Eq. 6 value
    one_jump = n0 * du_total / bm.fluid_bulk_modulus(PATM, SR, KW)
    x = abs(du_total) / PATM                           # first-order accuracy in du/P_a0
    assert eps == pytest.approx(0.5 * exact, rel=2 * x)
    assert eps == pytest.approx(0.5 * one_jump, rel=2 * x)
    assert state[-1, 0] == pytest.approx(du_total, rel=1e-12)    # u accumulates du
    assert np.all(state[:, 4] == 0)                              # the bound never acted
    assert np.all(state[:, 3] == 0.0)                            # nothing stored


def test_pressure_bounds_and_the_bound_are_never_violated():
    rng = np.random.default_rng(3)
    p = Params(kw=KW, sr=0.9, patm=PATM, pmin_factor=0.25, p_max=2.5e5, dilatancy=0.2,
               decay_strain=1e-4, ctf=0.5)
    dea = rng.uniform(0.5e-8, 2e-8, 20000)              # a step that changes
    dsig3 = rng.normal(0.0, 2.0e4, 20000) + np.linspace(-3e3, 3e3, 20000)
    applied, state = bm.steps(p, dsig3, 0.4, dea)
    assert np.all(np.abs(applied) <= p.dilatancy * dea * (1 + 1e-12))
    assert state[:, 1].min() >= 0.25 * PATM
    assert state[:, 1].max() <= 2.5e5
    assert state[:, 1].min() == 0.25 * PATM and state[:, 1].max() == 2.5e5   # both bounds reached
    assert state[:, 4].sum() > 0


def test_stored_excess_decays_with_axial_strain():
    decay = 1e-4
    p = Params(kw=KW, sr=SR, patm=PATM, pmin_factor=0.25, p_max=1e7, dilatancy=1.0,
               decay_strain=decay, ctf=0.5)
    # one large pore-pressure jump, then nothing: the store drains by the bound and decays
    dsig3 = np.zeros(200)
    dsig3[0] = -5.0e4
    applied, state = bm.steps(p, dsig3, 0.4, DEA)
    stored = state[:, 3]
    assert stored[0] > 10 * DEA
    f = np.exp(-DEA / decay)
    for k in range(1, 200):
        request = stored[k - 1]
        assert applied[k] == pytest.approx(np.clip(request, -DEA, DEA), rel=1e-15)
        assert stored[k] == pytest.approx((request - applied[k]) * f, rel=1e-12, abs=1e-30)
    assert np.all(np.diff(stored) < 0)


def test_the_bound_is_per_unit_axial_strain_whatever_the_step():
    """Under a request far above the bound, the volume change over a given axial strain is
    D times it, whether that strain takes n steps or 2n or n/2 (the time step halved or
    doubled), and whether the steps are equal or not."""
    p = Params(kw=KW, sr=SR, patm=PATM, pmin_factor=0.25, p_max=2.5e5, dilatancy=0.2,
               decay_strain=1e-4, ctf=0.5)
    strain, dsig_per_strain = 0.01, 1e9         # sigma'_3 rises: dilation requested
    totals = []
    for n in (5000, 10000, 20000):
        dea = np.full(n, strain / n)
        applied, state = bm.steps(p, np.full(n, dsig_per_strain * strain / n), 0.35, dea)
        assert state[-1, 4] == 1
        totals.append(applied.sum())
    rng = np.random.default_rng(1)
    dea = rng.uniform(0.5, 1.5, 10000)
    dea *= strain / dea.sum()
    applied, _ = bm.steps(p, dsig_per_strain * dea, 0.35, dea)
    totals.append(applied.sum())
    assert np.allclose(totals, -0.2 * strain, rtol=1e-3)


def test_air_criterion_spreads_the_air_to_the_final_strain():
    """With a bound above what the air allows, the dilation reaches the air volume at the
    final strain at a constant rate air/final, and never goes beyond it, after the final
    strain neither; without the criterion it does."""
    n0, sr, final, n = 0.35, 0.95, 0.2, 20000
    air = bm.air_volume(sr, n0)
    assert air == pytest.approx((1 - sr) * n0, rel=1e-15)      # by hand
    dea = np.full(n, 1.25 * final / n)          # on to 125 % of the final strain
    dsig3 = np.full(n, 1e3)                     # sigma'_3 rises all along
    p = Params(kw=KW, sr=sr, patm=PATM, pmin_factor=0.25, p_max=2.5e5, dilatancy=0.5,
               decay_strain=1e-4, ctf=0.5, air=air, final_strain=final)
    applied, state = bm.steps(p, dsig3, n0, dea)
    eps_v = np.cumsum(applied)
    assert np.all(np.abs(eps_v) <= air * (1 + 1e-12))
    at_final = int(round(0.8 * n)) - 1
    assert eps_v[at_final] == pytest.approx(-air, rel=1e-6)
    assert np.all(state[: at_final, 5] == 1)               # the air set the bound
    np.testing.assert_allclose(state[10: at_final, 6], air / final, rtol=1e-6)
    assert abs(eps_v[-1]) <= air * (1 + 1e-12)
    off, _ = bm.steps(Params(**{**p.__dict__, "air": -1.0}), dsig3, n0, dea)
    assert np.cumsum(off)[-1] == pytest.approx(-0.5 * 1.25 * final, rel=1e-6)


def test_full_saturation_reduces_to_water():
    p = Params(kw=KW, sr=1.0, patm=PATM, pmin_factor=0.25, p_max=1e7, dilatancy=1.0,
               decay_strain=1.0, ctf=0.5)
    applied, _ = bm.steps(p, np.full(100, -1e3), 0.35, DEA)
    assert applied.sum() == pytest.approx(0.5 * 0.35 * 1e5 / KW, rel=1e-12)
    # with the air criterion there is no air to use: the volume is held
    held, _ = bm.steps(Params(**{**p.__dict__, "air": 0.0, "final_strain": 0.25}),
                       np.full(100, -1e3), 0.35, DEA)
    assert np.all(held == 0.0)


def test_paper_scene_bounds():
    """The paper's per-step cap and dissipation taken per axial strain of a step of its
    scene (1 /s, R_min 0.05 mm, f = 0.2 assumed): D = 0.22 at 29 GPa, 0.049 at 1.46 GPa,
    as measured on the runs (physics.md section 4)."""
    paper = fill_defaults(schema_default("bm"), schema()["properties"]["bm"])
    rho, nu = 2675.0, 0.2
    for g, d_expected in ((2.9e10, 0.2192), (1.46e9, 0.0492)):
        dt_r = np.pi * 5e-5 * np.sqrt(rho / g) / (0.1631 * nu + 0.8766)   # by hand
        d_eps = 1.0 * 0.2 * dt_r
        rate, decay = bm.paper_scene_bounds(paper, rho, nu, g)
        assert rate == pytest.approx(2.3e-9 / d_eps, rel=1e-12)
        assert rate == pytest.approx(d_expected, rel=2e-3)
        assert decay == pytest.approx(d_eps / -np.log(0.9999), rel=1e-12)
    v = bm.fix_values(paper, {"density": rho, "poisson_ratio": nu}, 2.9e10, 0.25)
    assert v["air"] == "on" and v["final"] == 0.25       # the paper's criterion by default
    assert v["ctf"] == 0.5 and v["sr"] == 0.95 and v["kw"] == 2.2e9
    given = bm.fix_values({**paper, "max_dilatancy_rate": 0.1, "stored_decay_strain": 1e-3,
                           "air_volume_criterion": False},
                          {"density": rho, "poisson_ratio": nu}, 2.9e10, 0.25)
    assert (given["dilatancy"], given["decay"], given["air"]) == (0.1, 1e-3, "off")


def test_the_measures_of_a_bm_run_against_its_air():
    from demtriax.data.measures import bm_measures

    ev = np.array([0.0, 0.002, -0.01, -0.0163])
    col = {"vol_strain": ev, "bm_air_volume": np.full(4, 0.0162),
           "bm_bound_active_share": np.array([0.0, 0.5, 0.9, 0.95]),
           "bm_air_bound_share": np.array([0.0, 0.0, 0.4, 0.6])}
    m = bm_measures(col)
    assert m["vol_strain_max_abs"] == 0.0163 and m["vol_strain_end"] == -0.0163
    assert m["bm_air_used"] == pytest.approx(0.0163 / 0.0162)
    assert m["bm_beyond_air"] == 1
    assert (m["bm_bound_active_fraction"], m["bm_air_bound_fraction"]) == (0.95, 0.6)
    within = bm_measures({**col, "vol_strain": ev * 0.0162 / 0.0163})
    assert within["bm_beyond_air"] == 0
    # no air (S_r = 1, criterion on): the volume's rounding drift is not beyond it
    held = bm_measures({**col, "vol_strain": np.array([0.0, 4e-10]),
                        "bm_air_volume": np.zeros(2)})
    assert held["bm_beyond_air"] == 0 and np.isnan(held["bm_air_used"])
    # a CV run: no BM columns' values
    cv = bm_measures({"vol_strain": np.zeros(3), "bm_air_volume": np.full(3, np.nan)})
    assert np.isnan(cv["bm_beyond_air"]) and np.isnan(cv["bm_air_fraction"])


def _linear_skeleton(skeleton_true, skeleton_est, gain, load=-1.0e4, ramp=200, steps=3000,
                     kw=1.0e7, porosity=0.4):
    """The cyclic rule (bm_law.h cyclic_step) on a linear skeleton: sigma'_3 = sigma'_3,0 +
    L(t) + S_true eps_v, L ramped to `load` over `ramp` steps, then held.  S_r = 1 with a soft
    water K_w, so K_f is constant and c = ctf n / K_f: the equilibrium is
    u = -L / (1 + c S_true)."""
    prm = bm.Params(kw=kw, sr=1.0, patm=1e5, pmin_factor=0.25, p_max=1e12, dilatancy=math.inf,
                    decay_strain=1.0, ctf=0.5, air=-1.0, final_strain=-1.0)
    st = bm.initial_state(prm)
    eps, prev = 0.0, 1.5e5
    us, epss = [], []
    for k in range(steps):
        sig3 = 1.5e5 + load * min(1.0, (k + 1) / ramp) + skeleton_true * eps
        eps += bm.cyclic_step(prm, st, sig3 - prev, porosity, eps, skeleton_est, gain)
        prev = sig3
        us.append(st[0])
        epss.append(eps)
        if not math.isfinite(eps) or abs(eps) > 1.0:
            break
    return np.array(us), np.array(epss), st, 0.5 * porosity / kw


@pytest.mark.parametrize("ratio", [0.1, 1.0, 2.0])
def test_cyclic_rule_reaches_the_partly_drained_equilibrium(ratio):
    """With the skeleton's affine stiffness S in the rule and the true response S_true up to
    2 S (its viscous part), the volume converges without overshoot growing, the residual
    vanishes and u is the partly drained equilibrium -L / (1 + c S_true)."""
    s_est = 1.0e8
    u, eps, st, c = _linear_skeleton(ratio * s_est, s_est, gain=0.2)
    assert len(u) == 3000
    assert u[-1] == pytest.approx(1.0e4 / (1 + c * ratio * s_est), rel=1e-6)
    assert eps[-1] == pytest.approx(c * u[-1], rel=1e-6)
    assert abs(st[3]) < 1e-9 * abs(eps[-1])               # the residual is spent
    assert np.max(np.abs(u)) < 1.0e4 * (1 + 1e-9)          # never beyond the undrained u


def test_the_explicit_rule_diverges_where_the_fluid_is_softer_than_the_skeleton():
    """Applied at once, without the skeleton's response (gain 1, S = 0), each step reverses
    and outgrows the last once c S_true > 1 (here 2): why cyclic runs use the rule above."""
    u, eps, _, c = _linear_skeleton(1.0e8, 0.0, gain=1.0, steps=400)
    assert c * 1.0e8 == pytest.approx(2.0)
    assert not (len(eps) == 400 and np.all(np.isfinite(eps)) and np.max(np.abs(eps)) < 1.0)
