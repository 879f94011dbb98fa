"""Tests of `fix triax` (lammps_styles/fix_triax.cpp) on scenes of a few hundred spheres.

A loose random packing (demtriax.physics.sample) is compressed by the iso servo; the
dense state is then sheared along the cv, drained and constp paths.  A soft
shear modulus keeps the time step large so that each scene runs in seconds.
"""
import numpy as np
import pytest
from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, lammps

from demtriax.physics import bm
from demtriax.physics.psd import PSD
from demtriax.physics.sample import make_loose_sample, write_lammps_data
from demtriax.physics.timestep import timestep
from demtriax.plan.config import fill_defaults, schema

G, NU, RHO = 1.0e8, 0.2, 2675.0
SIGMA0 = 1.0e5
E_HM = 2 * G * (1 + NU)                   # hertz/material E giving E* = G/(1-nu)
PSD_POINTS = [(0.4e-3, 0.0), (0.8e-3, 100.0)]
DT = timestep(0.2e-3, RHO, G, NU, 0.2)
SERVO = f"alpha 0.2 maxrate 200 stiffness {G} {NU}"

# 0-based positions in the fix's global vector
SXX, SYY, SZZ, P, Q, EPS_A, EPS_V, VOL, VOID, DU, ERR = 0, 1, 2, 6, 7, 8, 10, 12, 13, 14, 15


def new_lammps():
    return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


def setup_commands(plugin, data, mu):
    return [
        f"plugin load {plugin}",
        "units si",
        "atom_style sphere",
        "boundary p p p",
        "comm_modify vel yes",
        f"read_data {data}",
        "neighbor 6e-5 bin",
        "pair_style granular",
        f"pair_coeff * * hertz/material {E_HM} 0.0 {NU} tangential mindlin/force NULL 0.0 {mu} "
        "damping viscoelastic",
        "fix integrate all nve/sphere",
        "fix damping all damping/cundall 0.2 0.2",
        f"timestep {DT}",
    ]


def vector(lmp, fix_id, n=26):
    return np.array([lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i)
                     for i in range(n)])


def make_loose(folder):
    """The scene's loose packing of 250 spheres, as a data file in `folder`."""
    path = folder / "loose.data"
    sample = make_loose_sample(PSD(PSD_POINTS), np.random.default_rng(7), n_particles=250,
                               loose_solid_fraction=0.3)
    write_lammps_data(path, sample, RHO)
    return path


def make_dense(plugin, loose, folder):
    """Iso servo to SIGMA0 from the loose packing; returns (data file, final vector)."""
    out = folder / "dense.data"
    lmp = new_lammps()
    lmp.commands_list(setup_commands(plugin, loose, 0.0))
    lmp.command(f"fix iso all triax path iso target {SIGMA0} {SERVO}")
    lmp.command("run 20000")
    vec = vector(lmp, "iso")
    lmp.command(f"write_data {out} nocoeff nofix")
    lmp.close()
    return out, vec


@pytest.fixture(scope="module")
def loose_data(tmp_path_factory):
    return make_loose(tmp_path_factory.mktemp("triax"))


@pytest.fixture(scope="module")
def dense(triax_plugin, loose_data, tmp_path_factory):
    return make_dense(triax_plugin, loose_data, tmp_path_factory.mktemp("triax"))


def test_iso_servo_reaches_its_target(dense):
    _, vec = dense
    for k in (SXX, SYY, SZZ):
        assert vec[k] == pytest.approx(SIGMA0, rel=0.02)
    assert vec[ERR] < 0.02
    assert 0.3 < vec[VOID] < 1.0          # a packing, not a gas


def test_stress_equals_stock_virial_pressure(triax_plugin, dense):
    data, _ = dense
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, data, 0.25))
    lmp.command(f"fix tx all triax path cv erate 1.0 {SERVO}")
    lmp.command("compute pv all pressure NULL virial")
    lmp.command("thermo_style custom step c_pv[1]")
    lmp.command("run 0")
    ours = vector(lmp, "tx")[:6]
    stock = np.array([lmp.extract_compute("pv", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)[i]
                      for i in range(6)])
    lmp.close()
    assert np.all(ours[:3] > 0.5 * SIGMA0)          # compression positive
    np.testing.assert_allclose(ours, stock, rtol=1e-12, atol=1e-9 * SIGMA0)


def shear(plugin, data, path_args, steps=4000, every=200):
    """Shear the dense sample; returns the fix vector sampled every `every` steps."""
    lmp = new_lammps()
    lmp.commands_list(setup_commands(plugin, data, 0.25))
    lmp.command(f"fix tx all triax {path_args} {SERVO}")
    rows = []
    lmp.command("run 0")
    rows.append(vector(lmp, "tx"))
    for _ in range(steps // every):
        lmp.command(f"run {every} pre no post no")
        rows.append(vector(lmp, "tx"))
    lmp.close()
    return np.array(rows)


ERATE = 5.0        # axial strain 4000 * DT * ERATE ~ 1.7 %


def test_cv_holds_volume_and_equal_lateral_stresses(triax_plugin, dense):
    rows = shear(triax_plugin, dense[0], f"path cv erate {ERATE}")
    vol = rows[:, VOL]
    assert np.max(np.abs(vol / vol[0] - 1.0)) < 1e-12
    assert rows[-1, EPS_A] > 0.01
    assert np.all(np.abs(rows[:, EPS_V]) < 1e-12)
    # deviator builds up, sigma_xx = sigma_yy through the servo, du = sigma'_3,0 - sigma'_3
    assert rows[-1, Q] > 0.2 * SIGMA0
    late = rows[len(rows) // 2:]
    assert np.all(np.abs(late[:, SXX] - late[:, SYY]) < 0.02 * late[:, P])
    s3 = 0.5 * (rows[:, SXX] + rows[:, SYY])
    np.testing.assert_allclose(rows[:, DU], s3[0] - s3, rtol=1e-9, atol=1e-9 * SIGMA0)


def test_drained_holds_sigma3(triax_plugin, dense):
    rows = shear(triax_plugin, dense[0], f"path drained target {SIGMA0} erate {ERATE}")
    late = rows[rows[:, EPS_A] > 0.002]
    assert len(late) > 5
    for k in (SXX, SYY):
        assert np.max(np.abs(late[:, k] / SIGMA0 - 1.0)) < 0.01
    assert rows[-1, Q] > 0.2 * SIGMA0                  # it is being sheared
    assert np.all(rows[:, DU] == 0.0)                   # drained: no excess pore pressure
    assert abs(rows[-1, EPS_V]) > 1e-5                  # and the volume changes


def test_constp_holds_mean_stress(triax_plugin, dense):
    target = 1.2 * SIGMA0
    rows = shear(triax_plugin, dense[0], f"path constp target {target} erate {ERATE}")
    late = rows[rows[:, EPS_A] > 0.004]
    assert np.max(np.abs(late[:, P] / target - 1.0)) < 0.01
    assert np.all(np.abs(late[:, SXX] - late[:, SYY]) < 0.02 * target)
    assert rows[-1, Q] > 0.2 * SIGMA0


@pytest.mark.parametrize("args, message", [
    ("path shear erate 1 maxrate 1 stiffness 1e9 0.2", "path 'shear' is unknown"),
    ("path cv erate 1 alpha 1.5 maxrate 1 stiffness 1e9 0.2", "alpha (servo gain) must be in (0, 1]"),
    ("path cv erate -1 maxrate 1 stiffness 1e9 0.2", "erate (axial compressive strain rate) must be > 0"),
    ("path cv erate 1 stiffness 1e9 0.2", "needs 'maxrate"),
    ("path cv erate 1 maxrate 1", "needs 'stiffness"),
    ("path cv erate 1 maxrate 1 stiffness 1e9 0.7", "stiffness nu must be in (-1, 0.5)"),
    ("path drained erate 1 maxrate 1 stiffness 1e9 0.2", "path drained needs 'target"),
    ("path iso target 1e5 erate 1 maxrate 1 stiffness 1e9 0.2", "erate and inertial are not allowed"),
    ("path cv maxrate 1 stiffness 1e9 0.2", "needs 'erate <1/s>' or 'inertial"),
    ("path cv erate 1 inertial 1e-3 5e-4 2675 1 100 0.02 maxrate 1 stiffness 1e9 0.2",
     "give erate (a fixed rate) or inertial"),
    ("path cv inertial 2 5e-4 2675 1 100 0.02 maxrate 1 stiffness 1e9 0.2",
     "inertial I (the inertial number to hold) must be in (0, 1)"),
    ("path cv inertial 1e-3 5e-4 2675 10 1 0.02 maxrate 1 stiffness 1e9 0.2",
     "rate_min and rate_max must satisfy"),
    ("path cv inertial 1e-3 5e-4 2675 1 100 1.5 maxrate 1 stiffness 1e9 0.2",
     "inertial change (largest relative change"),
    ("path cv erate 1 dt_stiffness 5 1e-6 0.01 maxrate 1 stiffness 1e9 0.2",
     "dt_stiffness safety must be in (0, 4]"),
    ("path cv erate 1 dt_stiffness 0.5 1e-6 2 maxrate 1 stiffness 1e9 0.2",
     "dt_stiffness growth"),
    ("path cv erate 1 maxrate 1 stiffness 1e9 0.2 bogus 3", "keyword 'bogus' is unknown"),
])
def test_bad_arguments_name_the_argument(triax_plugin, loose_data, args, message):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, loose_data, 0.0))
    with pytest.raises(Exception) as err:
        lmp.command(f"fix tx all triax {args}")
    lmp.close()
    assert message in str(err.value)


def test_dt_stiffness_needs_our_pair_style(triax_plugin, loose_data):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, loose_data, 0.0))
    lmp.command(f"fix tx all triax path cv erate 1 dt_stiffness 0.7 1e-5 0.01 {SERVO}")
    with pytest.raises(Exception) as err:
        lmp.command("run 0")
    lmp.close()
    assert "dt_stiffness needs pair style triax/contact" in str(err.value)


RATE, DT_STEP, STEP_MIN = 31, 32, 33       # rate, time step, smallest particle step


def test_rate_holds_the_inertial_number_and_the_step_follows_the_stiffness(triax_plugin,
                                                                           dense):
    """CV shear with our pair style: the axial rate holds I as p' rises, within its limits,
    and the time step is the safety factor times the smallest particle step sqrt(m/K),
    recomputed as the contacts stiffen, never above its bound."""
    data, _ = dense
    d50, inertial, safety, growth = 0.6e-3, 2e-3, 0.7, 0.05
    dt_max = 3.0 * DT
    lmp = new_lammps()
    cmds = setup_commands(triax_plugin, data, 0.25)
    i = next(k for k, c in enumerate(cmds) if c.startswith("pair_style"))
    cmds[i:i + 2] = [f"pair_style triax/contact {G} {NU} 0.25 0", "pair_coeff * *"]
    lmp.commands_list(cmds)
    lmp.command(f"fix tx all triax path cv inertial {inertial} {d50} {RHO} 1 1000 0.02 "
                f"dt_stiffness {safety} {dt_max} {growth} {SERVO}")
    rows = []
    lmp.command("run 0")
    rows.append(vector(lmp, "tx", 34))
    for _ in range(30):
        lmp.command("run 200 post no")
        rows.append(vector(lmp, "tx", 34))
    lmp.close()
    rows = np.array(rows)
    i_num = rows[:, RATE] * d50 * np.sqrt(RHO / rows[:, P])
    # the rate rose with p' and held I (within the bounded change of the last update)
    assert rows[-1, P] > 2 * rows[0, P]
    assert rows[-1, RATE] > 1.3 * rows[0, RATE]
    np.testing.assert_allclose(i_num[1:], inertial, rtol=0.03)
    # the step: safety x smallest particle step (of the last estimate, up to 20 steps old),
    # after its rise from the script's step; never above dt_max
    assert np.all(rows[:, DT_STEP] <= dt_max * (1 + 1e-12))
    late = rows[5:]
    np.testing.assert_allclose(late[:, DT_STEP], safety * late[:, STEP_MIN], rtol=0.05)
    # the smallest particle step falls as the contacts stiffen under the rising p'
    assert rows[-1, STEP_MIN] < rows[1, STEP_MIN]


STIFF = 20     # mean affine stiffness estimate


def stiffness_pass(plugin, data, ours_pair):
    """The fix's stiffness estimate at the start of a CV run: (vector, by-id state)."""
    lmp = new_lammps()
    cmds = setup_commands(plugin, data, 0.25)
    if ours_pair:
        i = next(k for k, c in enumerate(cmds) if c.startswith("pair_style"))
        cmds[i:i + 2] = [f"pair_style triax/contact {G} {NU} 0.25 0", "pair_coeff * *"]
    lmp.commands_list(cmds + [f"fix tx all triax path cv erate 1 {SERVO}", "run 0"])
    vec = vector(lmp, "tx", 34)
    nlocal = lmp.extract_global("nlocal")
    order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:nlocal]))
    state = {k: np.array(lmp.numpy.extract_atom(k)[:nlocal])[order]
             for k in ("x", "radius", "rmass")}
    state["box"] = np.array(lmp.extract_box()[1]) - np.array(lmp.extract_box()[0])
    lmp.close()
    return vec, state


def test_stiffness_pass_on_the_pair_list_equals_the_full_list_and_numpy(triax_plugin, dense):
    """With pair triax/contact the stiffness pass walks the pair style's half list (each
    contact once, ghost sums sent to their owners); with another pair style a full list of
    its own.  Both give the same affine stiffness and smallest particle step, which equals
    a numpy sum over the packing's contacts (minimum image) with the contact law's tangents."""
    from demtriax.physics import contact_law

    ours, state = stiffness_pass(triax_plugin, dense[0], True)
    stock, _ = stiffness_pass(triax_plugin, dense[0], False)
    for k in (STIFF, STEP_MIN):
        assert ours[k] > 0 and ours[k] == pytest.approx(stock[k], rel=1e-12), k
    x, rad, mass, box = state["x"], state["radius"], state["rmass"], state["box"]
    d = x[:, None, :] - x[None, :, :]
    d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=2)
    rsum = rad[:, None] + rad[None, :]
    i, j = np.nonzero(np.triu((r < rsum) & (r > 0), 1))
    assert i.size > 400                                   # a dense packing's contacts
    delta = rsum[i, j] - r[i, j]
    rstar = rad[i] * rad[j] / rsum[i, j]
    kn = contact_law.normal_stiffness(delta, rstar, G, NU)
    kt = contact_law.tangential_stiffness(delta, rstar, G, NU)
    n2 = (d[i, j] / r[i, j][:, None]) ** 2
    k_tr = np.zeros((rad.size, 3))
    k_rot = np.zeros((rad.size, 3))
    for a, lever in ((i, rad[i] - 0.5 * delta), (j, rad[j] - 0.5 * delta)):
        np.add.at(k_tr, a, kn[:, None] * n2 + kt[:, None] * (1 - n2))
        np.add.at(k_rot, a, (kt * lever ** 2)[:, None] * (1 - n2))
    inertia = 0.4 * mass * rad ** 2
    with np.errstate(divide="ignore"):
        steps = np.minimum(np.sqrt(mass[:, None] / k_tr), np.sqrt(inertia[:, None] / k_rot))
    assert ours[STEP_MIN] == pytest.approx(steps.min(), rel=1e-10)


def test_stiffness_pass_on_two_ranks_equals_one(triax_plugin, dense, tmp_path):
    """The ghost atoms' stiffness sums reach their owners on another rank."""
    from lammps_run import run_lmp

    out = {}
    for n in (1, 2):
        cmds = setup_commands(triax_plugin, dense[0], 0.25)
        i = next(k for k, c in enumerate(cmds) if c.startswith("pair_style"))
        cmds[i:i + 2] = [f"pair_style triax/contact {G} {NU} 0.25 0", "pair_coeff * *"]
        script = tmp_path / f"in.{n}"
        script.write_text("\n".join([f"processors {n} 1 1", *cmds,
                                     f"fix tx all triax path cv erate 1 {SERVO}", "run 0",
                                     'print "STIFF $(f_tx[21]:%.17g) $(f_tx[34]:%.17g)"']) + "\n")
        line = [ln for ln in run_lmp(script, n, tmp_path).splitlines()
                if ln.startswith("STIFF ")][-1]
        out[n] = np.array([float(v) for v in line.split()[1:]])
    np.testing.assert_allclose(out[2], out[1], rtol=1e-12)


def test_reference_state_survives_restart(triax_plugin, dense, tmp_path):
    restart = tmp_path / "cv.restart"
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, dense[0], 0.25))
    lmp.command(f"fix tx all triax path cv erate {ERATE} {SERVO}")
    lmp.command("run 1000")
    before = vector(lmp, "tx")
    lmp.command(f"write_restart {restart}")
    lmp.close()

    lmp = new_lammps()
    lmp.command(f"plugin load {triax_plugin}")
    lmp.command(f"read_restart {restart}")
    # as workflow/lammps/shear.lmp: the restart holds the pair style but not all of its
    # settings (its cutoff), so it is issued again
    pair = [c for c in setup_commands(triax_plugin, dense[0], 0.25) if c.startswith("pair_")]
    lmp.commands_list(pair + ["comm_modify vel yes", "neighbor 6e-5 bin",
                       "fix integrate all nve/sphere", "fix damping all damping/cundall 0.2 0.2",
                       f"timestep {DT}",
                       f"fix tx all triax path cv erate {ERATE} {SERVO}", "run 0"])
    after = vector(lmp, "tx")
    lmp.close()
    assert after[EPS_A] == pytest.approx(before[EPS_A], rel=1e-12)
    # sigma'_3,0 = du + sigma'_3 is part of the reference state
    s30 = [v[DU] + 0.5 * (v[SXX] + v[SYY]) for v in (before, after)]
    assert s30[1] == pytest.approx(s30[0], rel=1e-12)


# ------------------------------------------------------------------ BM path
PA, KF, STORED, CAPPED, VFLUID, VS = 21, 22, 23, 24, 25, 16
SHARE, AIR, BOUND, AIR_SHARE = 27, 28, 29, 30
# the paper's constants: the config schema's defaults of the bm section
BM_PAPER = fill_defaults({}, schema()["properties"]["bm"])
MATERIAL = {"density": RHO, "poisson_ratio": NU}


def bm_values(**over) -> dict:
    """Every bm keyword of fix triax (each is required): the paper's, but `over`."""
    return {**bm.fix_values(BM_PAPER, MATERIAL, G, 0.02), **over}


def bm_words(**over) -> str:
    return " ".join(f"{k} {v}" for k, v in bm_values(**over).items())


def bm_run(plugin, data, steps, **over):
    """The fix's vector after every step of a BM shear."""
    lmp = new_lammps()
    lmp.commands_list(setup_commands(plugin, data, 0.25))
    lmp.command(f"fix tx all triax path bm erate {ERATE} {SERVO} {bm_words(**over)}")
    lmp.command("run 0")
    rows = [vector(lmp, "tx", 31)]
    for _ in range(steps):
        lmp.command("run 1 pre no post no")
        rows.append(vector(lmp, "tx", 31))
    lmp.close()
    return np.array(rows)


def test_bm_fix_applies_the_update_rule_step_by_step(triax_plugin, dense):
    """The fix's volume follows bm.steps() fed with the fix's own sigma'_3 sequence and
    axial strain per step, the bound per unit axial strain and the air criterion on."""
    values = bm_values(sr=0.95, dilatancy=0.05, decay=1.0e-4, final=0.002)
    rows = bm_run(triax_plugin, dense[0], 300, **{k: values[k] for k in
                                                  ("sr", "dilatancy", "decay", "final")})
    s3 = 0.5 * (rows[:, SXX] + rows[:, SYY])
    vol, vs = rows[:, VOL], rows[0, VS]
    n0 = (vol[0] - vs) / vol[0]
    params = bm.params(values, s3[0] + 1.0e5, n0)
    applied, state = bm.steps(params, np.diff(s3), (vol[:-1] - vs) / vol[:-1], ERATE * DT)
    np.testing.assert_allclose(vol[1:], vol[:-1] * np.exp(-applied), rtol=1e-13)
    np.testing.assert_allclose(rows[1:, DU], state[:, 0], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(rows[1:, PA], state[:, 1], rtol=1e-12)
    np.testing.assert_allclose(rows[1:, STORED], state[:, 3], rtol=1e-9, atol=1e-18)
    np.testing.assert_array_equal(rows[1:, CAPPED], state[:, 4])
    np.testing.assert_allclose(rows[1:, BOUND], state[:, 6], rtol=1e-9)
    assert state[:, 4].sum() > 0                           # the bound acted
    # per unit axial strain: no step beyond D |d eps_a|
    assert np.all(np.abs(applied) <= 0.05 * ERATE * DT * (1 + 1e-12))
    assert np.all(np.abs(np.diff(rows[:, EPS_V])) <= 0.05 * ERATE * DT * (1 + 1e-6))
    np.testing.assert_allclose(rows[:, VFLUID], vol - vs, rtol=1e-12)
    np.testing.assert_allclose(rows[1:, AIR], 0.05 * n0, rtol=1e-12)
    np.testing.assert_allclose(rows[1:, SHARE], np.cumsum(state[:, 4]) / np.arange(1, 301),
                               rtol=1e-12)
    # sigma_xx = sigma_yy is kept while the volume changes
    assert np.all(np.abs(rows[50:, SXX] - rows[50:, SYY]) < 0.02 * rows[50:, P])


def test_bm_air_criterion_holds_the_volume_within_the_air(triax_plugin, dense):
    """With a bound far above what the air allows, |eps_v| stays within the air volume and
    the criterion sets the bound; without the criterion it does not.  (A very compressible
    water, K_w 1 MPa, with little air, S_r 0.9999: the fluid asks for far more volume
    change than its air over these 400 steps.)"""
    steps = 400
    final = steps * ERATE * DT
    fluid = {"kw": 1.0e6, "sr": 0.9999, "dilatancy": 10.0, "final": final}
    on = bm_run(triax_plugin, dense[0], steps, air="on", **fluid)
    air = on[-1, AIR]
    assert np.all(np.abs(on[:, EPS_V]) <= air * (1 + 1e-9))
    assert on[-1, AIR_SHARE] > 0
    off = bm_run(triax_plugin, dense[0], steps, air="off", **fluid)
    assert np.max(np.abs(off[:, EPS_V])) > 2 * air
    assert np.all(off[1:, AIR_SHARE] == 0)


@pytest.mark.parametrize("air", ["on", "off"])
def test_bm_full_saturation_is_near_cv(triax_plugin, dense, air):
    # no air: with the criterion the volume is held (air volume 0); without it only the
    # water's compressibility moves it
    rows = shear(triax_plugin, dense[0], f"path bm erate {ERATE} "
                 f"{bm_words(sr=1.0, dilatancy=1.0, air=air)}")
    assert rows[-1, EPS_A] > 0.01
    assert np.max(np.abs(rows[:, EPS_V])) < 1e-4
    assert np.all(rows[:, KF] == pytest.approx(2.2e9))


@pytest.mark.parametrize("arg, message", [
    ("sr 0", "sr (degree of saturation) must be in (0, 1]"),
    ("sr 1.2", "sr (degree of saturation) must be in (0, 1]"),
    ("kw 0", "kw (bulk modulus of water) must be > 0"),
    ("dilatancy -0.1", "dilatancy (largest |d eps_v/d eps_a| per step) must be >= 0 (inf: no bound)"),
    ("decay 0", "decay (axial strain of the stored excess's decay) must be > 0"),
    ("final 0", "final (the run's final axial strain) must be > 0"),
    ("air maybe", "air (the air-volume criterion) must be on or off"),
])
def test_bm_bad_arguments(triax_plugin, loose_data, arg, message):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, loose_data, 0.0))
    with pytest.raises(Exception) as err:
        lmp.command(f"fix tx all triax path bm erate 1 maxrate 1 stiffness 1e9 0.2 {arg}")
    lmp.close()
    assert message in str(err.value)


def test_bm_needs_every_constant(triax_plugin, loose_data):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, loose_data, 0.0))
    words = bm_words().replace("ctf 0.5", "")
    with pytest.raises(Exception) as err:
        lmp.command(f"fix tx all triax path bm erate 1 maxrate 1 stiffness 1e9 0.2 {words}")
    lmp.close()
    assert "path bm needs 'ctf <value>'" in str(err.value)


def test_bm_keywords_only_on_the_bm_path(triax_plugin, loose_data):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(triax_plugin, loose_data, 0.0))
    with pytest.raises(Exception) as err:
        lmp.command("fix tx all triax path cv erate 1 maxrate 1 stiffness 1e9 0.2 sr 0.9")
    lmp.close()
    assert "for path bm only" in str(err.value)


@pytest.mark.parametrize("gmod", [1.46e9, 2.9e10])
def test_bm_servo_is_stable(triax_plugin, dense, gmod):
    """No oscillation grows: S_r 0.9, 0.95, 1.0 at both shear moduli of the paper."""
    dt = timestep(0.2e-3, RHO, gmod, NU, 0.2)
    e_hm = 2 * gmod * (1 + NU)
    servo = f"alpha 0.2 maxrate 500 stiffness {gmod} {NU}"
    cap = 1e-7                  # per step: the bound over the axial strain of a step
    for sr in (0.9, 0.95, 1.0):
        lmp = new_lammps()
        cmds = setup_commands(triax_plugin, dense[0], 0.0)
        cmds = [c.replace(f"hertz/material {E_HM}", f"hertz/material {e_hm}") for c in cmds]
        cmds = [f"timestep {dt}" if c.startswith("timestep") else c for c in cmds]
        lmp.commands_list(cmds)
        lmp.command(f"fix iso all triax path iso target {SIGMA0} {servo}")
        lmp.command("run 3000")
        lmp.command("unfix iso")
        lmp.command(f"pair_coeff * * hertz/material {e_hm} 0.0 {NU} tangential mindlin/force "
                    "NULL 0.0 0.25 damping viscoelastic")
        lmp.command(f"fix tx all triax path bm erate 100 {servo} {bm_words(sr=sr, dilatancy=cap / (100 * dt), air='off')}")
        lmp.command("run 0")
        rows = []
        for _ in range(30):
            lmp.command("run 150 pre no post no")
            rows.append(vector(lmp, "tx", 26))
        lmp.close()
        rows = np.array(rows)
        assert np.all(np.isfinite(rows)), (gmod, sr)
        assert np.all(np.abs(np.diff(rows[:, EPS_V])) <= 150 * cap * (1 + 1e-9)), (gmod, sr)
        imbalance = np.abs(rows[:, SXX] - rows[:, SYY]) / rows[:, P]
        assert imbalance[10:].max() < 0.05, (gmod, sr, imbalance.max())
        assert imbalance[20:].max() <= max(2 * imbalance[10:20].max(), 0.01), (gmod, sr)
        assert rows[-1, Q] > 0, (gmod, sr)


# -------------------------------------------------------- failure detection
def failing_run(plugin, data, commands):
    lmp = new_lammps()
    lmp.commands_list(setup_commands(plugin, data, 0.25))
    with pytest.raises(Exception) as err:
        lmp.commands_list(commands)
    step = lmp.get_thermo("step")
    lmp.close()
    return str(err.value), step


def test_too_large_a_time_step_fails_fast_naming_the_cause(triax_plugin, dense):
    msg, step = failing_run(triax_plugin, dense[0], [
        f"timestep {50 * DT}", f"fix tx all triax path cv erate {ERATE} {SERVO}", "run 20000"])
    assert "the run is unstable" in msg
    assert ("overlap" in msg) or ("kinetic energy" in msg) or ("not finite" in msg)
    assert step < 2000                                   # fails fast, not at the end


def test_overlap_limit_names_the_overlap(triax_plugin, dense):
    msg, _ = failing_run(triax_plugin, dense[0], [
        f"fix tx all triax path cv erate {ERATE} {SERVO} overlap_limit 0.001", "run 100"])
    assert "an overlap of" in msg and "exceeds the limit of 0%" in msg
    assert "with the kinetic energy at" in msg       # which tells a pinched fine from a bad step


def test_a_servo_that_cannot_follow_is_reported(triax_plugin, dense):
    msg, _ = failing_run(triax_plugin, dense[0], [
        f"fix tx all triax path constp target {3 * SIGMA0} erate {ERATE} alpha 0.2 "
        f"maxrate 1e-3 stiffness {G} {NU} servo_limit 0.1 200", "run 5000"])
    assert "the servo cannot hold its target" in msg and "for 200 steps" in msg


def test_lost_atoms_end_the_run(triax_plugin, dense):
    msg, _ = failing_run(triax_plugin, dense[0], [
        f"fix tx all triax path cv erate {ERATE} {SERVO} ke_limit 0 overlap_limit 0",
        "velocity all set 1e4 -1e4 1e4", "thermo 1", "run 10"])
    assert "Lost atoms" in msg
