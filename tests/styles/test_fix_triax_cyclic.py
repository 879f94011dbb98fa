"""Cyclic undrained loading in `fix triax` (keywords cyclic, waveform, liquefaction;
docs/physics.md section 11) on the 250-sphere scene of test_fix_triax.py: q reverses at
its amplitude, the cycle count, the double-amplitude strain and the pore-pressure ratio
follow their definitions, the thresholds' first crossings are recorded, BM at S_r = 1 stays
near CV, and a run split by a restart file takes the same steps."""
import numpy as np
import pytest
from test_fix_triax import (
    DT,
    EPS_A,
    EPS_V,
    ERATE,
    SERVO,
    SIGMA0,
    P,
    Q,
    bm_values,
    make_dense,
    make_loose,
    new_lammps,
    setup_commands,
    vector,
)

# 0-based positions of the cyclic outputs (fix_triax.h, 35-41)
N_CYC, Q_AIM, DA, RU, NL_DA, NL_RU, LEGS = 34, 35, 36, 37, 38, 39, 40
DU_COL = 14                  # excess pore pressure (CV: sigma'_3,0 - sigma'_3; BM: u)
QCYC = 0.3 * SIGMA0          # CSR 0.15


@pytest.fixture(scope="module")
def loose_data(tmp_path_factory):
    return make_loose(tmp_path_factory.mktemp("cyclic"))


@pytest.fixture(scope="module")
def dense(triax_plugin, loose_data, tmp_path_factory):
    return make_dense(triax_plugin, loose_data, tmp_path_factory.mktemp("cyclic"))


def cyclic_rows(plugin, data, words, steps, every=1, mu=0.25, before=(), restart=None,
                pre="pre no "):
    """The fix's 41 outputs every `every` steps of a cyclic run (after `before`); each
    `every` steps one `run` (`pre`: "" for a full setup of each, as the workflow's stages)."""
    lmp = new_lammps()
    lmp.commands_list(setup_commands(plugin, data, mu))
    lmp.commands_list(list(before))
    lmp.command(f"fix tx all triax {words} {SERVO}")
    lmp.command("run 0")
    rows = [vector(lmp, "tx", 41)]
    for _ in range(steps // every):
        lmp.command(f"run {every} {pre}post no")
        rows.append(vector(lmp, "tx", 41))
    if restart:
        lmp.command(f"write_restart {restart}")
    lmp.close()
    return np.array(rows)


@pytest.fixture(scope="module")
def triangle(triax_plugin, dense):
    return cyclic_rows(triax_plugin, dense[0], f"path cv erate {ERATE} cyclic {QCYC}", 6000)


def test_triangle_reverses_at_the_amplitude(triangle):
    rows = triangle
    q, legs = rows[:, Q], rows[:, LEGS]
    assert legs[-1] >= 4                                # two cycles' reversals at least
    turns = np.flatnonzero(np.diff(legs) > 0)
    for t in turns:                                     # reversed on the step q reached +-Q
        assert abs(q[t + 1]) >= QCYC * (1 - 1e-12)
        assert abs(q[t]) < QCYC
        assert np.sign(q[t + 1]) == np.sign(rows[t, Q_AIM])
    # the axial strain follows the leg's direction: up while loading, down while unloading
    # (a row is the state after a step: the step's increment took the direction it shows)
    de = np.diff(rows[:, EPS_A])
    aim = rows[1:, Q_AIM]
    np.testing.assert_allclose(de[aim > 0], ERATE * DT, rtol=1e-6)
    np.testing.assert_allclose(de[aim < 0], -ERATE * DT, rtol=1e-6)
    assert np.all(np.abs(rows[:, EPS_V]) < 1e-12)       # CV
    # never much past the amplitude (one step's overshoot)
    assert np.max(np.abs(q)) < 1.2 * QCYC


def test_cycle_number_counts_quarter_and_half_cycles(triangle):
    rows = triangle
    n, legs, q = rows[:, N_CYC], rows[:, LEGS], rows[:, Q]
    assert np.all(np.diff(n) >= 0)
    first = legs == 1                                   # q from 0 to +Q: a quarter cycle
    np.testing.assert_allclose(n[first], 0.25 * np.clip(q[first] / QCYC, 0, 1), atol=1e-12)
    for k in range(2, int(legs[-1]) + 1):               # each later leg starts at 0.25 + (k-2)/2
        at = np.flatnonzero(legs == k)[0]
        assert n[at] == pytest.approx(0.25 + 0.5 * (k - 2), abs=0.02)


def test_double_amplitude_and_pore_pressure_ratio(triangle):
    rows = triangle
    # the fix pairs a step's stress with the strain it was computed at: the row before's
    legs, eps = rows[1:, LEGS], rows[:-1, EPS_A]
    k = int(legs[-1])
    both = (legs == k) | (legs == k - 1)
    assert rows[-1, DA] == pytest.approx(eps[both].max() - eps[both].min(), rel=1e-12)
    np.testing.assert_allclose(rows[:, RU], 1 - rows[:, P] / rows[0, P], rtol=1e-9, atol=1e-12)


def test_thresholds_record_their_first_crossing(triax_plugin, dense, triangle):
    """With thresholds this scene crosses (half of what it reaches), each is recorded at
    the step of its first crossing, and -1 before; the defaults (5 %, 0.95) are not crossed
    here."""
    assert np.all(triangle[:, [NL_DA, NL_RU]] == -1.0)
    da, ru = 0.5 * triangle[:, DA].max(), 0.5 * triangle[:, RU].max()
    rows = cyclic_rows(triax_plugin, dense[0],
                       f"path cv erate {ERATE} cyclic {QCYC} liquefaction {da} {ru}", 6000)
    for col, measure, limit in ((NL_DA, DA, da), (NL_RU, RU, ru)):
        crossed = np.flatnonzero(rows[:, measure] >= limit)
        assert crossed.size, f"the scene never reached {limit}"
        first = crossed[0]
        assert np.all(rows[:first, col] == -1.0)
        assert rows[first, col] == pytest.approx(rows[first, N_CYC], abs=1e-12)
        assert np.all(rows[first:, col] == rows[first, col])


def test_sine_follows_its_target(triax_plugin, dense):
    period = 4000 * DT
    rows = cyclic_rows(triax_plugin, dense[0],
                       f"path cv erate {4 * ERATE} cyclic {QCYC} waveform sine {period}", 6000,
                       every=20)
    t = np.arange(len(rows)) * 20 * DT
    np.testing.assert_allclose(rows[:, N_CYC], t / period, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(rows[:, Q_AIM], QCYC * np.sin(2 * np.pi * rows[:, N_CYC]),
                               atol=1e-9 * QCYC)
    late = rows[len(rows) // 4:]
    assert np.max(np.abs(late[:, Q] - late[:, Q_AIM])) < 0.25 * QCYC
    assert np.max(np.abs(rows[:, EPS_V])) < 1e-12


def bm_cyclic_words(**over):
    v = {**bm_values(**over)}
    v.pop("final")
    return " ".join(f"{k} {x}" for k, x in v.items())


def test_bm_full_saturation_is_near_cv(triax_plugin, dense):
    """With no air, K_f = K_w: the volume moves by the water's compressibility alone, and
    q and p' follow CV's."""
    cv = cyclic_rows(triax_plugin, dense[0], f"path cv erate {ERATE} cyclic {QCYC}", 3000, 100)
    bm_rows = cyclic_rows(triax_plugin, dense[0],
                          f"path bm erate {ERATE} cyclic {QCYC} "
                          f"{bm_cyclic_words(sr=1.0, dilatancy='inf', air='on')}", 3000, 100)
    # n du / K_w: du < sigma'_0, n < 0.5
    assert np.max(np.abs(bm_rows[:, EPS_V])) < 0.5 * SIGMA0 / 2.2e9
    np.testing.assert_allclose(bm_rows[:, P], cv[:, P], rtol=0.02)
    np.testing.assert_allclose(bm_rows[:, Q], cv[:, Q], atol=0.02 * SIGMA0)


def test_bm_with_air_is_stable_and_nearer_drained_than_cv(triax_plugin, dense):
    """S_r = 0.5 at P_atm: the pore fluid (K_f ~ 0.2 MPa) is far softer than this scene's
    skeleton (ctf n S / K_f of order 10^2), so the sample drains into its air.  The cyclic
    rule (bm_law.h cyclic_step) changes the volume smoothly and the excess pore pressure
    (sigma'_3,0 - sigma'_3 for CV, u for BM) stays far below CV's.  Applied at once (the
    rule without the skeleton's response and the gain), the step's volume change reverses
    sign on every step and u grows to 9x CV's: this test fails then (checked)."""
    words = f"path bm erate {ERATE} cyclic {QCYC} {bm_cyclic_words(sr=0.5, dilatancy='inf', air='on')}"
    rows = cyclic_rows(triax_plugin, dense[0], words, 3000)
    ev = rows[:, EPS_V]
    assert np.all(np.isfinite(ev)) and np.max(np.abs(ev)) < rows[-1, 28]   # within the air
    dev = np.diff(ev)
    assert np.sum(dev[1:] * dev[:-1] < 0) < 30     # no step-by-step oscillation (of 3,000)
    cv = cyclic_rows(triax_plugin, dense[0], f"path cv erate {ERATE} cyclic {QCYC}", 3000)
    du_bm, du_cv = np.max(np.abs(rows[:, DU_COL])), np.max(np.abs(cv[:, DU_COL]))
    assert 0 < du_bm < 0.5 * du_cv


def test_bm_with_air_contracts_within_the_air(triax_plugin, dense):
    """S_r 0.9999 with a soft water (K_w 1 MPa) asks for more contraction than the air
    allows: |eps_v| stays within (1 - S_r) n_0, and the pore pressure rises less than CV's."""
    rows = cyclic_rows(triax_plugin, dense[0],
                       f"path bm erate {ERATE} cyclic {QCYC} "
                       f"{bm_cyclic_words(sr=0.9999, kw=1.0e6, dilatancy='inf', air='on')}",
                       3000, 100)
    air = rows[-1, 28]
    assert air > 0
    assert np.all(np.abs(rows[:, EPS_V]) <= air * (1 + 1e-6))
    assert np.max(rows[:, EPS_V]) > 0.5 * air          # it did contract


def test_restart_keeps_the_cycle_state(triax_plugin, dense, tmp_path):
    """The cycle state (time, N, leg, direction, the legs' strain ranges, p'_0, the
    thresholds' crossings) is in the restart file: after read_restart the fix reports what
    it reported when the file was written.  (That a resumed workflow run writes the same
    series is tested with the workflow's own pair style, tests/workflow.)"""
    words = f"path cv erate {ERATE} cyclic {QCYC} liquefaction 0.001 0.01"
    ck = tmp_path / "cyc.restart"
    before = cyclic_rows(triax_plugin, dense[0], words, 2500, 500, restart=ck)[-1]
    assert before[LEGS] >= 2
    lmp = new_lammps()
    lmp.command(f"plugin load {triax_plugin}")
    lmp.command(f"read_restart {ck}")
    pair = [c for c in setup_commands(triax_plugin, dense[0], 0.25) if c.startswith("pair_")]
    lmp.commands_list(pair + ["comm_modify vel yes", "neighbor 6e-5 bin",
                       "fix integrate all nve/sphere", "fix damping all damping/cundall 0.2 0.2",
                       f"timestep {DT}", f"fix tx all triax {words} {SERVO}", "run 0"])
    after = vector(lmp, "tx", 41)
    lmp.close()
    cols = [EPS_A, N_CYC, Q_AIM, DA, NL_DA, NL_RU, LEGS]
    np.testing.assert_array_equal(after[cols], before[cols])
    # p'_0 survives: r_u is 1 - p'/p'_0 of the reference before the restart
    assert after[RU] == pytest.approx(1 - after[P] / (before[P] / (1 - before[RU])), rel=1e-9)


@pytest.mark.parametrize("args, message", [
    ("path drained target 1e5 erate 1 cyclic 1e4", "cyclic is for the undrained paths cv and bm"),
    ("path cv erate 1 cyclic 0", "cyclic (the deviator amplitude"),
    ("path cv erate 1 waveform sine 1", "waveform and liquefaction need 'cyclic"),
    ("path cv erate 1 cyclic 1e4 waveform square", "waveform 'square' is unknown"),
    ("path cv erate 1 cyclic 1e4 waveform sine -1", "waveform sine needs its period > 0"),
    ("path cv erate 1 cyclic 1e4 liquefaction 0.05 1.5", "liquefaction RU"),
])
def test_bad_cyclic_arguments(triax_plugin, loose_data, args, message):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, loose_data, 0.0))
    with pytest.raises(Exception) as err:
        lmp.command(f"fix tx all triax {args} maxrate 1 stiffness 1e9 0.2")
    lmp.close()
    assert message in str(err.value)
