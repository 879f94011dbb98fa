"""Rolling resistance in pair style triax/contact (physics.md section 10).

- one grain pressed onto another and spun: the force and torque histories equal
  stock pair granular `... rolling sds k gamma mu_r` step for step (slider and stick);
- the stiffness as a multiple of k_t: the rolling torque of one step is R* n x F_r with
  F_r = -k_r k_t u - gamma v_roll;
- off (`rolling off`, or mu_r = 0) is the law without it, to the last bit;
- a 1000-grain CV shear against stock with rolling sds, within the chaos envelope;
- the rolling spring force is contact history: restart, 2 ranks, switched on between
  runs and read from a restart file written without it.
"""
import numpy as np
import pytest
from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
from test_pair_contact import (
    C1,
    DT,
    E_HM,
    MU,
    N_OBL,
    NU,
    R1,
    R2,
    SERVO,
    T_OBL,
    G,
    P,
    Q,
    base_commands,
    by_id,
    figure,
    fix_vector,
    integrate,
    new_lammps,
    ours,
    packing,
    pair_stats,
    random_motion,
    state,
    two_spheres,
    vec3,
)

from lammps_run import run_lmp

__all__ = ["packing"]    # the module-scoped packing fixture of test_pair_contact

KR, GR, MUR = 2000.0, 1.0e-3, 0.1      # N/m, N s/m, -
NROLL = 5                              # pvector: contacts at the rolling slider


def roll(k=KR, gamma=GR, mu=MUR):
    return f"rolling {k!r} {gamma!r} {mu!r}"


def stock_rolling(k=KR, gamma=GR, mu=MUR):
    return ["pair_style granular",
            f"pair_coeff * * hertz/material {E_HM!r} 0.0 {NU} tangential mindlin/force NULL 0.0 "
            f"{MU} damping viscoelastic rolling sds {k!r} {gamma!r} {mu!r}"]


def rolling_slider(lmp):
    return lmp.extract_compute("cp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)[NROLL]


# ------------------------------------------------------------ one grain on another

def pressed_and_spun(plugin, pair, blocks=400, every=10):
    """Sphere 1 held; sphere 2 starts just apart, moving onto it and spinning about the
    axis n x t, pushed by a constant force, its bouncing damped by fix viscous (the same
    fixes for both pair styles): rows of f, torque and omega of both, every `every` steps."""
    x2 = C1 - N_OBL * (R1 + R2 + 2e-7)
    lmp = two_spheres(plugin, pair, x2)
    ours_style = "triax/contact" in pair[0]
    lmp.commands_list([
        "group mover id 2", "fix nve mover nve/sphere", f"timestep {DT!r}",
        f"velocity mover set {vec3(N_OBL * 0.01 + T_OBL * 0.005)}",
        f"set atom 2 omega {vec3(np.cross(N_OBL, T_OBL) * 300.0)}",
        f"fix push mover addforce {vec3(N_OBL * 2e-3)}", "fix visc mover viscous 0.05",
        *(["compute cp all pair triax/contact", "thermo_style custom step c_cp[1] c_cp[6]"]
          if ours_style else []), "run 0"])
    rows, sliding = [], []
    for _ in range(blocks):
        lmp.command(f"run {every} pre no post no")
        rows.append(np.concatenate([by_id(lmp, k).ravel() for k in ("f", "torque", "omega")]))
        if ours_style:
            sliding.append(rolling_slider(lmp))
    lmp.close()
    return np.array(rows), np.array(sliding)


def test_rolling_grain_matches_stock(triax_plugin, capsys):
    """4000 steps: the rolling spring reaches its slider, slides, then sticks; forces,
    torques and spins equal stock's to 1e-10 relative, and rolling changes them."""
    got, sliding = pressed_and_spun(triax_plugin, ours(extra=f"affine no {roll()}"))
    want, _ = pressed_and_spun(triax_plugin, stock_rolling())
    plain, _ = pressed_and_spun(triax_plugin, ours(extra="affine no"))
    devs = {}
    for name, cols in (("force", slice(0, 6)), ("torque", slice(6, 12)), ("spin", slice(12, 18))):
        scale = np.abs(want[:, cols]).max()
        devs[name] = np.abs(got[:, cols] - want[:, cols]).max() / scale
        assert devs[name] <= 1e-10, (name, devs[name])
        assert np.abs(plain[:, cols] - want[:, cols]).max() > 0.1 * scale, name
    assert sliding.max() == 1 and sliding[-100:].max() == 0     # slid, then stuck
    figure(capsys, "rolling sds vs stock, one grain spun on another, 4000 steps: max relative "
           "difference " + ", ".join(f"{k} {v:.1e}" for k, v in devs.items()))


def test_rolling_stiffness_as_a_multiple_of_kt(triax_plugin):
    """rolling_stiffness kt: one step of a held contact with spin, below the slider,
    adds the torque R* n x F_r, F_r = -(k_r k_t) dt v_roll - gamma v_roll, to i, and its
    opposite to j (k_t from the law at this overlap)."""
    from demtriax.physics import contact_law

    delta = 1e-6
    x2 = C1 - (R1 + R2 - delta) * N_OBL
    spin1, spin2 = np.array([30.0, -50.0, 20.0]), np.array([-10.0, 40.0, 70.0])
    kr, gamma = 0.7, 2e-6
    torques = {}
    for extra in ("", f"{roll(kr, gamma, 10.0)} rolling_stiffness kt"):
        lmp = two_spheres(triax_plugin, ours(extra=f"affine no {extra}"), x2)
        lmp.commands_list([f"timestep {DT!r}", f"set atom 1 omega {vec3(spin1)}",
                           f"set atom 2 omega {vec3(spin2)}", "run 1"])
        torques[extra] = by_id(lmp, "torque")
        lmp.close()
    d = C1 - x2
    n = d / np.linalg.norm(d)
    rstar = R1 * R2 / (R1 + R2)
    kt = contact_law.tangential_stiffness(delta, rstar, G, NU)
    vroll = rstar * np.cross(spin1 - spin2, n)
    fr = -(kr * kt) * DT * vroll - gamma * vroll
    extra_torque = rstar * np.cross(n, fr)
    plain, rolled = torques[""], torques[f"{roll(kr, gamma, 10.0)} rolling_stiffness kt"]
    np.testing.assert_allclose(rolled[0] - plain[0], extra_torque, rtol=1e-6,
                               atol=1e-9 * np.abs(extra_torque).max())
    np.testing.assert_allclose(rolled[1] - plain[1], -extra_torque, rtol=1e-6,
                               atol=1e-9 * np.abs(extra_torque).max())


def test_rolling_off_is_the_law_without_it(triax_plugin, packing):
    """`rolling off` and mu_r = 0 give the forces and torques of the law without the
    keyword, bit for bit, after 30 steps of random motion."""
    out = []
    for extra in ("", "rolling off", roll(KR, GR, 0.0)):
        lmp = new_lammps()
        lmp.commands_list(base_commands(triax_plugin, packing) + ours(extra=extra) +
                          integrate(damping=False) + [
                              "compute cp all pair triax/contact",
                              "thermo_style custom step c_cp[1] c_cp[6]"])
        random_motion(lmp, speed=0.2)
        lmp.command("run 30")
        out.append((by_id(lmp, "f"), by_id(lmp, "torque"), rolling_slider(lmp),
                    lmp.extract_pair("mu_roll")))
        lmp.close()
    for got in out[1:]:
        np.testing.assert_array_equal(got[0], out[0][0])
        np.testing.assert_array_equal(got[1], out[0][1])
        assert got[2] == 0 and got[3] == 0.0


# ------------------------------------------------------------ a packing sheared

def cv_shear(plugin, data, pair, steps=600, every=50, perturb=False):
    lmp = new_lammps()
    cmds = base_commands(plugin, data) + pair + integrate()
    if perturb:     # a 1-2 ulp change of one coordinate: the chaos envelope
        cmds += ["variable xp atom x*(1.0+2.0^-52)", "group one id 5", "set group one x v_xp"]
    lmp.commands_list(cmds + [f"fix tx all triax path cv erate 5 {SERVO}", "run 0"])
    rows = [fix_vector(lmp, "tx")]
    for _ in range(steps // every):
        lmp.command(f"run {every} pre no post no")
        rows.append(fix_vector(lmp, "tx"))
    lmp.close()
    return np.array(rows)


def test_rolling_shear_matches_stock_within_chaos(triax_plugin, packing, capsys):
    """600 steps of CV shear of 1000 grains with rolling sds: ours (streaming term off)
    and stock differ in the stresses by no more than ten times what a 1-2 ulp change of
    one coordinate does to ours; and rolling resistance changes the response."""
    pair = ours(extra=f"affine no {roll(KR, GR, 0.2)}")
    got = cv_shear(triax_plugin, packing, pair)
    envelope_run = cv_shear(triax_plugin, packing, pair, perturb=True)
    want = cv_shear(triax_plugin, packing, stock_rolling(KR, GR, 0.2))
    free = cv_shear(triax_plugin, packing, ours(extra="affine no"))
    p = want[:, P]
    dev = np.abs(got[:, :6] - want[:, :6]).max(axis=1) / p
    envelope = np.abs(got[:, :6] - envelope_run[:, :6]).max(axis=1) / p
    assert envelope.max() > 1e-15
    assert dev.max() <= 10 * envelope.max(), (dev.max(), envelope.max())
    assert abs(free[-1, Q] - want[-1, Q]) > 100 * dev.max() * p[-1]
    figure(capsys, f"rolling sds vs stock, 600-step CV shear of 1000 grains: max |d sigma|/p' "
           f"{dev.max():.1e} (chaos envelope {envelope.max():.1e}); q {got[-1, Q]:.6g} Pa, "
           f"{free[-1, Q]:.6g} without rolling")


# ------------------------------------------------------------ history

def test_rolling_restart_matches_unbroken_run(triax_plugin, packing, tmp_path):
    """Static box, random motion, mu = 0.25 and rolling: 2000 steps unbroken (restart
    file at 1000) against read_restart of that file and 1000 steps, to 1e-10.  Without
    the rolling dashpot: a run's first force evaluation sees the full-step spins where
    an unbroken run's sees the half-step ones, so a velocity-dependent force, gamma v_roll
    here as in stock, starts a restarted run slightly differently (2.7e-7 after 1000
    steps with gamma = 1e-3 N s/m)."""
    fixes = ["neigh_modify delay 0 every 100 check no", "fix integrate all nve/sphere",
             f"timestep {DT!r}", "compute cp all pair triax/contact",
             "thermo_style custom step c_cp[1] c_cp[2] c_cp[6]"]
    pair = ours(extra=roll(gamma=0.0))
    unbroken = new_lammps()
    unbroken.commands_list(base_commands(triax_plugin, packing) + pair + fixes +
                           [f"restart 1000 {tmp_path / 'half.*'}"])
    random_motion(unbroken, seed=5, speed=0.02)
    unbroken.command("run 2000")
    want = state(unbroken)
    slid = rolling_slider(unbroken)
    unbroken.close()

    again = new_lammps()
    again.commands_list([f"plugin load {triax_plugin}", f"read_restart {tmp_path / 'half.1000'}",
                         "neighbor 4e-05 bin", "neigh_modify delay 0 every 1 check yes",
                         "comm_modify vel yes"] + fixes + ["run 1000"])
    got = state(again)
    assert again.extract_pair("mu_roll") == MUR and pair_stats(again)[2] == 0
    again.close()
    assert slid > 10
    n = len(want) // 5
    for k, name in enumerate(("x", "v", "omega", "f", "torque")):
        a, b = got[k * n:(k + 1) * n], want[k * n:(k + 1) * n]
        assert np.abs(a - b).max() <= 1e-10 * np.abs(b).max(), name


def test_rolling_switched_on_between_runs_and_from_a_restart(triax_plugin, packing, tmp_path):
    """The workflow prepares without rolling and shears with it: 500 steps off, then the
    pair style re-issued with rolling, 500 steps; the same with a restart file of the
    first part read by a new instance.  F_t is kept, the rolling spring force starts at
    zero in both, so the two agree to 1e-10; and off again keeps F_t too."""
    fixes = ["neigh_modify delay 0 every 100 check no", "fix integrate all nve/sphere",
             f"timestep {DT!r}", "compute cp all pair triax/contact",
             "thermo_style custom step c_cp[1] c_cp[3] c_cp[6]"]
    rolled = ours(extra=roll(gamma=0.0))
    one = new_lammps()
    one.commands_list(base_commands(triax_plugin, packing) + ours() + fixes)
    random_motion(one, seed=3, speed=0.02)
    one.command("run 500")
    one.command(f"write_restart {tmp_path / 'off.restart'}")
    one.commands_list(rolled + ["run 500"])
    want = state(one)
    assert pair_stats(one)[2] == 0 and rolling_slider(one) > 0
    one.commands_list(ours() + ["run 10"])       # and off again
    assert pair_stats(one)[2] == 0
    one.close()

    two = new_lammps()
    two.commands_list([f"plugin load {triax_plugin}", f"read_restart {tmp_path / 'off.restart'}",
                       *rolled, "neighbor 4e-05 bin", "neigh_modify delay 0 every 1 check yes",
                       "comm_modify vel yes"] + fixes + ["run 500"])
    got = state(two)
    assert pair_stats(two)[2] == 0
    two.close()
    n = len(want) // 5
    for k, name in enumerate(("x", "v", "omega", "f", "torque")):
        a, b = got[k * n:(k + 1) * n], want[k * n:(k + 1) * n]
        assert np.abs(a - b).max() <= 1e-10 * np.abs(b).max(), name


def rank_script(plugin, data, curve, nprocs, perturb=False):
    return "\n".join([
        f"processors {nprocs} 1 1", *base_commands(plugin, data), *ours(extra=roll(KR, GR, 0.2)),
        *integrate(),
        *(['variable xp atom x*(1.0+2.0^-52)', "group one id 5", "set group one x v_xp"]
          if perturb else []),
        f"fix tx all triax path cv erate 20 {SERVO}", "compute cp all pair triax/contact",
        "thermo_style custom step c_cp[1] c_cp[3] c_cp[4] c_cp[6]", "thermo 100",
        "variable ea equal f_tx[9]", "variable p equal f_tx[7]", "variable q equal f_tx[8]",
        f'fix out all print 50 "$(v_ea:%.17g) $(v_p:%.17g) $(v_q:%.17g)" file {curve} '
        "screen no",
        "run 500", *(["balance 1.0 x 0.4"] if nprocs == 2 else []), "run 500",
        'print "STATS $(c_cp[1]) $(c_cp[3]) $(c_cp[4]) $(c_cp[6])"']) + "\n"


def test_rolling_on_two_ranks(triax_plugin, packing, tmp_path, capsys):
    """1000 steps of CV shear with rolling on 1 and 2 ranks, the sub-domain boundary
    moved half-way: atoms migrate with their rolling history, none is lost, and the
    curves differ by no more than ten times the 1-rank run's 1-2 ulp envelope."""
    curves, stats = {}, {}
    for n, tag, perturb in ((1, "np1", False), (2, "np2", False), (1, "ulp", True)):
        script, curve = tmp_path / f"in.{tag}", tmp_path / f"curve.{tag}"
        script.write_text(rank_script(triax_plugin, packing, curve, n, perturb))
        out = run_lmp(script, n, tmp_path)
        line = [ln for ln in out.splitlines() if ln.startswith("STATS ")][-1]
        stats[tag] = np.array([float(v) for v in line.split()[1:]])
        curves[tag] = np.loadtxt(curve)
    one, two, ulp = curves["np1"], curves["np2"], curves["ulp"]
    envelope = np.abs(one[:, 1:] - ulp[:, 1:]).max(axis=1) / one[:, 1]
    dev = np.abs(one[:, 1:] - two[:, 1:]).max(axis=1) / one[:, 1]
    assert envelope.max() > 1e-15
    assert dev.max() <= 10 * envelope.max(), (dev.max(), envelope.max())
    assert stats["np2"][1] == 0 and stats["np2"][2] > 50 and stats["np2"][3] > 0
    figure(capsys, f"rolling, 1 vs 2 ranks, 1000 steps: max |d sigma|/p' {dev.max():.1e} "
           f"(envelope {envelope.max():.1e}), {int(stats['np2'][2])} atoms migrated with "
           "history, 0 lost")


@pytest.mark.parametrize("words, message", [
    ("rolling 1000 0.001", "rolling needs 'off' or three values"),
    ("rolling 0 0.001 0.1", "k_roll (rolling stiffness) must be > 0"),
    ("rolling 1000 -1 0.1", "gamma_roll (rolling damping) must be >= 0"),
    ("rolling 1000 0 -0.1", "mu_roll (rolling friction) must be >= 0"),
    ("rolling_stiffness kn", "rolling_stiffness 'kn' is unknown"),
])
def test_bad_rolling_arguments(triax_plugin, words, message):
    lmp = two_spheres(triax_plugin, [], C1 - 0.8e-3 * N_OBL)
    with pytest.raises(Exception) as err:
        lmp.command(f"pair_style triax/contact 1e8 0.2 0.25 0 {words}")
    lmp.close()
    assert message in str(err.value)
