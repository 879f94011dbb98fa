"""Tests of pair style triax/contact (lammps_styles/pair_triax_contact.cpp and its
history store fix_triax_contact_history.cpp).

- two spheres: the normal force is Hertz's law (smooth) or the Otsubo law (rough),
  one curve on loading and unloading; tangential loading follows the incremental
  law step by step up to sliding at mu F_n, as stock pair granular does; the
  history survives neighbour-list rebuilds and the periodic boundary;
- the streaming term: a deforming box with particles at rest in box coordinates
  loads the tangential springs exactly as particles moving with the affine
  velocity in a fixed box do; frozen packing: every contact's F_t against an
  independent numpy replica; G_sec at 0.01 % with the term on and off;
- a compressed packing of 1000 spheres: per-atom forces and torques against stock
  pair granular (streaming term off), stress-strain curves over a 2000-step shear,
  1 against 2 MPI ranks, also with neighbor multi and reduce/multi (no contact found
  without its history), restart;
- single() / compute pair/local, compute contact/stats, re-issuing the pair style
  keeps the history, and the error messages.
"""
import math
import re
from pathlib import Path

import numpy as np
import pytest
from lammps import (
    LMP_STYLE_ATOM,
    LMP_STYLE_GLOBAL,
    LMP_STYLE_LOCAL,
    LMP_TYPE_ARRAY,
    LMP_TYPE_VECTOR,
    lammps,
)

from demtriax.physics.psd import PSD
from demtriax.physics.sample import make_loose_sample, write_lammps_data
from demtriax.physics.timestep import timestep
from demtriax.plan import registry

from lammps_run import run_lmp

REPO = Path(__file__).resolve().parents[2]
LMPDIR = REPO / "workflow" / "lammps"

G, NU, RHO, MU = 1.0e8, 0.2, 2675.0, 0.25
ESTAR = G / (1.0 - NU)
E_HM = 2.0 * G * (1.0 + NU)              # stock hertz/material E giving E* = G/(1-nu)
SIGMA0 = 1.0e5
PSD_POINTS = [(0.4e-3, 0.0), (0.8e-3, 100.0)]
DT = timestep(0.2e-3, RHO, G, NU, 0.2)
SKIN = 4.0e-5
SERVO = f"alpha 0.2 maxrate 200 stiffness {G!r} {NU}"
N_PACKING = 1000

# 0-based positions in fix triax's global vector
SXX, SYY, SZZ, P, Q, EPS_A, EPS_Q = 0, 1, 2, 6, 7, 8, 11
# pvector of the pair style (compute pair): contacts, sliding, lost, migrated, rebuilds
NC, NSLIDE, NLOST, NMIGR, NREBUILD = range(5)


def ours(mu=MU, sq=0.0, extra="", g=G):
    return [f"pair_style triax/contact {g!r} {NU} {mu} {sq!r} {extra}", "pair_coeff * *"]


def stock(mu=MU):
    return ["pair_style granular",
            f"pair_coeff * * hertz/material {E_HM!r} 0.0 {NU} tangential mindlin/force NULL 0.0 "
            f"{mu} damping viscoelastic"]


def new_lammps():
    return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


def figure(capsys, text):
    """Print one of the acceptance figures (shown without -s too)."""
    with capsys.disabled():
        print(f"\n  [pair triax/contact] {text}", end="")


def by_id(lmp, name):
    nlocal = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:nlocal], copy=True)
    vals = np.array(lmp.numpy.extract_atom(name)[:nlocal], copy=True)
    return vals[np.argsort(ids)]


def fix_vector(lmp, fid, n=21):
    return np.array([lmp.extract_fix(fid, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i) for i in range(n)])


def pair_stats(lmp, cid="cp"):
    """The pair style's pvector through compute pair (current at the last thermo step)."""
    vec = lmp.extract_compute(cid, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
    return np.array([vec[k] for k in range(5)])


def pair_local(values):
    """compute pair/local of `values` and compute property/local of the two atom ids,
    over the same contacts in the same order (both with the radius cutoff)."""
    return ["compute ids all property/local patom1 patom2 cutoff radius",
            f"compute pl all pair/local {values} cutoff radius"]


def sorted_by_pair(rows):
    key = np.sort(rows[:, :2], axis=1)
    return rows[np.lexsort((key[:, 1], key[:, 0]))]


def local_contacts(lmp, ncol):
    """rows: id1 id2 and the pair/local values."""
    ids = lmp.numpy.extract_compute("ids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    vals = lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL,
                                     LMP_TYPE_ARRAY if ncol > 3 else LMP_TYPE_VECTOR)
    if ids is None or vals is None:
        return np.zeros((0, ncol))
    vals = np.array(vals, copy=True).reshape(len(ids), -1)
    return np.hstack([np.array(ids, copy=True).reshape(-1, 2), vals])


# ------------------------------------------------------------ two spheres

BOX2 = 0.01
C1 = np.array([0.005, 0.005, 0.005])
R1, R2 = 0.5e-3, 0.4e-3
N_OBL = np.array([1.0, 2.0, 2.0]) / 3.0          # from sphere 2 to sphere 1
T_OBL = np.array([2.0, -1.0, 0.0]) / math.sqrt(5.0)   # perpendicular to N_OBL


def two_spheres(plugin, pair, x2, x1=C1, skin=1e-4, extra=()):
    cmds = [f"plugin load {plugin}", "units si", "atom_style sphere", "boundary p p p",
            "newton on", "comm_modify vel yes", "atom_modify map array",
            f"region b block 0 {BOX2} 0 {BOX2} 0 {BOX2}", "create_box 1 b",
            f"create_atoms 1 single {x1[0]:.17g} {x1[1]:.17g} {x1[2]:.17g} units box remap yes",
            f"create_atoms 1 single {x2[0]:.17g} {x2[1]:.17g} {x2[2]:.17g} units box remap yes",
            f"set atom 1 diameter {2 * R1!r}", f"set atom 2 diameter {2 * R2!r}",
            "set group all density 2500", f"neighbor {skin!r} bin",
            "neigh_modify delay 0 every 1 check yes", *pair, *extra]
    lmp = new_lammps()
    lmp.commands_list(cmds)
    return lmp


def vec3(v):
    return " ".join(f"{float(c):.17g}" for c in v)


def overlap_of(x1, x2):
    """delta and unit normal from sphere 2 to 1, with LAMMPS's operation order."""
    dx, dy, dz = x1[0] - x2[0], x1[1] - x2[1], x1[2] - x2[2]
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    return (R1 + R2) - r, np.array([dx, dy, dz]) / r


@pytest.mark.parametrize("delta", [1e-8, 1e-7, 1e-6, 1e-5])
def test_smooth_normal_force_is_hertz(triax_plugin, delta):
    x2 = C1 - (R1 + R2 - delta) * N_OBL
    lmp = two_spheres(triax_plugin, ours(), x2, extra=["run 0"])
    f = by_id(lmp, "f")
    tq = by_id(lmp, "torque")
    lmp.close()
    d, n = overlap_of(C1, x2)
    rstar = R1 * R2 / (R1 + R2)
    fn = 4.0 / 3.0 * ESTAR * math.sqrt(rstar) * d ** 1.5
    np.testing.assert_allclose(f[0], fn * n, rtol=1e-12, atol=0)
    np.testing.assert_allclose(f[1], -fn * n, rtol=1e-12, atol=0)
    assert np.all(tq == 0.0)


@pytest.mark.parametrize("sigma", ["sqrt2", "sq"])
def test_rough_normal_force_and_one_curve(triax_plugin, sigma):
    """Sq > 0: F_n(delta) is the Otsubo law through all three regimes, the same
    curve on loading and unloading (no hysteresis)."""
    from demtriax.physics import contact_law

    sq = 2.0e-7
    th = contact_law.rough_thresholds(sq, sigma)
    rstar = R1 * R2 / (R1 + R2)
    dmax = 3.0 * th["deltaT2"]
    nsteps = 400
    speed = dmax / (nsteps * 1e-7)
    x2 = C1 - (R1 + R2 + 0.05 * dmax) * N_OBL        # starts just apart
    lmp = two_spheres(triax_plugin, ours(sq=sq, extra=f"sigma {sigma}"), x2,
                      extra=["group two id 2", "timestep 1e-7",
                             "fix mv two move linear " + vec3(speed * N_OBL), "run 0"])
    curve = []
    for leg in (1, -1):
        if leg < 0:
            lmp.commands_list(["unfix mv", "fix mv two move linear " + vec3(-speed * N_OBL)])
        for _ in range(nsteps // 5):
            lmp.command("run 5 post no")
            x = by_id(lmp, "x")
            f = by_id(lmp, "f")
            d, n = overlap_of(x[0], x[1])
            curve.append((leg, d, float(f[0] @ n)))
    lmp.close()
    curve = np.array(curve)
    # (an overlap of a few ulp of the distance is not resolved by recomputing it here)
    inside = curve[curve[:, 1] > 1e-6 * th["sigma_star"]]
    want = contact_law.normal_force(inside[:, 1], rstar, G, NU, sq, sigma)
    np.testing.assert_allclose(inside[:, 2], want, rtol=1e-12)
    regimes = {contact_law.regime(d, rstar, G, NU, sq, sigma=sigma)[3] for d in inside[:, 1]}
    assert regimes == {1, 2, 3}
    assert np.any(inside[:, 0] > 0) and np.any(inside[:, 0] < 0)
    assert np.all(curve[curve[:, 1] < 0][:, 2] == 0.0)


def replica_tangential(x1, x2s, v2, kt_of, fn_of, mu, dt):
    """The incremental tangential law of physics.md, step by step, for sphere 1 at
    rest and sphere 2 at positions x2s with velocity v2 (no spin)."""
    h = np.zeros(3)
    out = []
    for x2 in x2s:
        d, n = overlap_of(x1, x2)
        if d <= 0:
            h = np.zeros(3)
            out.append(h.copy())
            continue
        mag = np.linalg.norm(h)
        h = h - (h @ n) * n
        if mag > 0:
            h *= mag / np.linalg.norm(h)
        vr = -np.asarray(v2)
        vt = vr - (vr @ n) * n
        h = h - kt_of(d) * dt * vt
        cap = mu * fn_of(d)
        if np.linalg.norm(h) > cap:
            h *= cap / np.linalg.norm(h)
        out.append(h.copy())
    return np.array(out)


@pytest.mark.parametrize("sq", [0.0, 2.0e-7])
def test_tangential_loading_to_sliding(triax_plugin, sq):
    """Sphere 2 slides past sphere 1 at constant velocity: F_t grows by k_t v dt a
    step, opposes the relative motion, reaches mu F_n and stays there (Coulomb); the same
    sequence as the law written out in numpy, and, for Sq = 0, as stock pair granular."""
    from demtriax.physics import contact_law

    dt, nsteps, speed = 1e-7, 1500, 2e-2
    delta0 = 5e-6
    x2_0 = C1 - (R1 + R2 - delta0) * N_OBL
    rstar = R1 * R2 / (R1 + R2)
    v2 = speed * T_OBL

    def sequence(pair):
        lmp = two_spheres(triax_plugin, pair, x2_0,
                          extra=["group two id 2", f"timestep {dt!r}",
                                 "fix mv two move linear " + vec3(v2),
                                 "thermo_style custom step", "run 0"])
        fts, xs = [], []
        for _ in range(nsteps // 10):
            lmp.command("run 10 post no")
            x = by_id(lmp, "x")
            f = by_id(lmp, "f")
            d, n = overlap_of(x[0], x[1])
            fts.append(f[0] - (f[0] @ n) * n)
            xs.append(x[1])
        lmp.close()
        return np.array(fts), np.array(xs)

    ft, xs = sequence(ours(sq=sq, extra="affine no"))
    # the replica runs every step; positions as fix move linear computes them
    x2_all = np.array([x2_0 + v2 * (k * dt) for k in range(1, nsteps + 1)])
    rep = replica_tangential(C1, x2_all, v2,
                             lambda d: contact_law.tangential_stiffness(d, rstar, G, NU, sq),
                             lambda d: contact_law.normal_force(d, rstar, G, NU, sq), MU, dt)[9::10]
    scale = np.abs(rep).max()
    np.testing.assert_allclose(ft, rep, rtol=0, atol=1e-10 * scale)

    mag = np.linalg.norm(ft, axis=1)
    fn_end = contact_law.normal_force(overlap_of(C1, xs[-1])[0], rstar, G, NU, sq)
    kt0 = contact_law.tangential_stiffness(delta0, rstar, G, NU, sq)
    assert mag[0] == pytest.approx(kt0 * speed * 10 * dt, rel=1e-3)     # elastic start
    assert mag[-1] == pytest.approx(MU * fn_end, rel=1e-12)             # sliding at mu F_n
    # sphere 1 moves at -v relative to sphere 2: the force on it opposes that, +T
    assert ft[-1] @ T_OBL > 0.999 * mag[-1]
    assert np.any(mag < 0.5 * MU * fn_end)
    if sq == 0.0:
        ft_stock, _ = sequence(stock())
        np.testing.assert_allclose(ft, ft_stock, rtol=0, atol=1e-12 * scale)


def test_history_across_periodic_boundary_and_rebuilds(triax_plugin):
    """The same sliding contact inside the box and straddling the periodic x
    boundary, with a skin small enough that the list is rebuilt many times: the
    same F_t sequence, no contact lost."""
    dt, nsteps = 1e-7, 3000
    v2 = 2e-2 * T_OBL
    delta0 = 5e-6

    def sequence(shift):
        x1 = C1 + shift
        x2 = x1 - (R1 + R2 - delta0) * N_OBL
        lmp = two_spheres(triax_plugin, ours(extra="affine no"), x2, x1=x1, skin=2e-7,
                          extra=["group two id 2", f"timestep {dt!r}",
                                 "fix mv two move linear " + vec3(v2),
                                 "compute cp all pair triax/contact",
                                 "thermo_style custom step c_cp[1] c_cp[3] c_cp[5]", "run 0"])
        out = []
        for _ in range(nsteps // 100):
            lmp.command("run 100 post no")
            f = by_id(lmp, "f")
            out.append(f[0])
        stats = pair_stats(lmp)
        lmp.close()
        return np.array(out), stats

    inside, s_in = sequence(np.zeros(3))
    across, s_across = sequence(np.array([-0.0049, 0.0, 0.0]))    # sphere 2 wraps to x ~ 9.8 mm
    np.testing.assert_allclose(across, inside, rtol=0, atol=1e-9 * np.abs(inside).max())
    for s in (s_in, s_across):
        assert s[NC] == 1 and s[NLOST] == 0
        assert s[NREBUILD] > 20


# ------------------------------------------------------------ streaming term

def test_streaming_term_equals_affine_particle_motion(triax_plugin):
    """A: box deformed by fix deform (vel, remap x: the box rate is dL/dt), spheres at
    rest in box coordinates, affine yes.  B: fixed box, spheres moved with the affine
    velocity eps_dot (x - c), affine no.  The relative motion is the same, so are the
    forces, tangential springs included (affine no in A leaves them unloaded: the
    frozen-packing test below checks F_t = 0 contact by contact)."""
    dt, nsteps = 1e-7, 600
    rates = np.array([2.0, -1.0, -3.0])       # dL/dt / L0 [1/s]
    x2 = C1 - (R1 + R2 - 5e-6) * N_OBL
    centre = np.full(3, BOX2 / 2)
    v1 = rates * (C1 - centre)
    v2 = rates * (x2 - centre)

    def forces(lmp):
        lmp.command("run 0")
        out = []
        for _ in range(nsteps // 50):
            lmp.command("run 50 post no")
            out.append(by_id(lmp, "f")[0])
        lmp.close()
        return np.array(out)

    def run_a(affine):
        return forces(two_spheres(
            triax_plugin, ours(extra=f"affine {affine}"), x2,
            extra=[f"timestep {dt!r}", "fix def all deform 1 x vel {} y vel {} z vel {} remap x"
                   .format(*(f"{r * BOX2:.17g}" for r in rates))]))

    # A's box changes at the end of a step, so its step-k forces see the box of
    # step k-1: B starts one step back along the same straight paths
    b = forces(two_spheres(
        triax_plugin, ours(extra="affine no"), x2 - v2 * dt, x1=C1 - v1 * dt,
        extra=[f"timestep {dt!r}", "group one id 1", "group two id 2",
               "fix m1 one move linear " + vec3(v1), "fix m2 two move linear " + vec3(v2)]))
    a, a_off = run_a("yes"), run_a("no")
    tangential = np.abs(a - a_off).max()       # F_t, the part the streaming term adds
    assert tangential > 1e-3 * np.abs(a).max()
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * tangential)


# ------------------------------------------------------------ the packing

def base_commands(plugin, data):
    return [f"plugin load {plugin}", "units si", "atom_style sphere", "boundary p p p",
            "newton on", "atom_modify map array", f"read_data {data}",
            f"neighbor {SKIN!r} bin", "neigh_modify delay 0 every 1 check yes",
            "comm_modify vel yes"]


def integrate(damping=True):
    cmds = ["fix integrate all nve/sphere", f"timestep {DT!r}"]
    if damping:
        cmds.insert(1, "fix damping all damping/cundall 0.2 0.2")
    return cmds


@pytest.fixture(scope="module")
def packing(triax_plugin, tmp_path_factory):
    """A dense packing of 1000 spheres: loose sample, iso servo to 100 kPa with mu = 0."""
    tmp = tmp_path_factory.mktemp("pair_contact")
    loose, dense = tmp / "loose.data", tmp / "dense.data"
    sample = make_loose_sample(PSD(PSD_POINTS), np.random.default_rng(7), n_particles=N_PACKING,
                               loose_solid_fraction=0.3)
    write_lammps_data(loose, sample, RHO)
    lmp = new_lammps()
    lmp.commands_list(base_commands(triax_plugin, loose) + ours(mu=0.0) + integrate() +
                      [f"fix iso all triax path iso target {SIGMA0} {SERVO}", "run 20000"])
    vec = fix_vector(lmp, "iso")
    lmp.command(f"write_data {dense} nocoeff nofix")
    lmp.close()
    assert abs(vec[P] / SIGMA0 - 1.0) < 0.02
    return dense


def shear_curve(plugin, data, pair, steps=2000, every=100, erate=5.0):
    """CV shear with Cundall damping; fix triax vectors every `every` steps."""
    lmp = new_lammps()
    lmp.commands_list(base_commands(plugin, data) + pair + integrate() + [
        f"fix tx all triax path cv erate {erate} {SERVO}"] + (
        ["compute cp all pair triax/contact",
         "thermo_style custom step c_cp[1] c_cp[3] c_cp[5]"] if "triax/contact" in pair[0] else
        []) + ["run 0"])
    rows = [fix_vector(lmp, "tx")]
    for _ in range(steps // every):
        lmp.command(f"run {every} pre no post no")
        rows.append(fix_vector(lmp, "tx"))
    stats = pair_stats(lmp) if "triax/contact" in pair[0] else None
    f, tq = by_id(lmp, "f"), by_id(lmp, "torque")
    lmp.close()
    return np.array(rows), stats, f, tq


def random_motion(lmp, seed=11, speed=0.05):
    """Random velocities and spins by atom id (the same in every instance)."""
    nlocal = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:nlocal], copy=True)
    rng = np.random.default_rng(seed)
    vel = rng.uniform(-speed, speed, (ids.max(), 3))
    spin = rng.uniform(-speed / 3e-4, speed / 3e-4, (ids.max(), 3))
    v = lmp.numpy.extract_atom("v")
    w = lmp.numpy.extract_atom("omega")
    v[:nlocal] = vel[ids - 1]
    w[:nlocal] = spin[ids - 1]


def test_forces_and_torques_match_stock(triax_plugin, packing, capsys):
    """The same configuration (same start, identical dynamics without damping): per-atom
    forces and torques of ours (affine no) and stock pair granular agree to 1e-10,
    after 1 and after 30 steps of random sliding and spinning contacts."""
    out = {}
    for name, pair in (("ours", ours(extra="affine no")), ("stock", stock())):
        lmp = new_lammps()
        lmp.commands_list(base_commands(triax_plugin, packing) + pair + integrate(damping=False))
        random_motion(lmp, speed=0.2)
        lmp.command("run 1")
        first = (by_id(lmp, "f"), by_id(lmp, "torque"))
        lmp.commands_list(["compute cp all pair triax/contact",
                           "thermo_style custom step c_cp[1] c_cp[2]"] if name == "ours" else [])
        lmp.command("run 29")
        out[name] = (first, (by_id(lmp, "f"), by_id(lmp, "torque")),
                     pair_stats(lmp) if name == "ours" else None)
        lmp.close()
    devs = []
    for k in range(2):
        for q in range(2):
            a, b = out["ours"][k][q], out["stock"][k][q]
            scale = np.abs(b).max()
            assert np.abs(a - b).max() <= 1e-10 * scale, (k, q, np.abs(a - b).max() / scale)
            # atom by atom where the net force is not a near cancellation
            big = np.linalg.norm(b, axis=1) > 1e-3 * scale
            rel = np.linalg.norm(a - b, axis=1)[big] / np.linalg.norm(b, axis=1)[big]
            assert rel.max() < 1e-10
            devs.append(rel.max())
    figure(capsys, "vs stock granular, per-atom relative difference: forces "
           f"{devs[0]:.1e} / torques {devs[1]:.1e} after 1 step, {devs[2]:.1e} / {devs[3]:.1e} "
           "after 30 steps")
    stats = out["ours"][2]
    assert stats[NC] > 1500 and stats[NSLIDE] > 10         # friction matters here
    assert np.abs(out["stock"][1][1]).max() > 0


def test_shear_curve_matches_stock(triax_plugin, packing, capsys):
    ours_rows, stats, _, _ = shear_curve(triax_plugin, packing, ours(extra="affine no"))
    stock_rows, _, _, _ = shear_curve(triax_plugin, packing, stock())
    p = stock_rows[:, P]
    assert ours_rows[-1, EPS_A] > 0.005 and stock_rows[-1, Q] > 0.2 * SIGMA0
    dev = np.abs(ours_rows[:, :6] - stock_rows[:, :6]).max(axis=1) / p
    assert dev.max() < 1e-6, dev.max()
    assert np.abs(ours_rows[:, Q] - stock_rows[:, Q]).max() / p.max() < 1e-6
    assert stats[NLOST] == 0 and stats[NREBUILD] > 1
    figure(capsys, f"vs stock granular, 2000-step CV shear: max |d sigma|/p' = {dev.max():.1e}, "
           f"q {ours_rows[-1, Q]:.6g} vs {stock_rows[-1, Q]:.6g} Pa; {int(stats[NREBUILD])} "
           "rebuilds, 0 contacts lost")


def threaded_run(plugin, data, threads):
    """Forces, torques and contact counts after 1 and after 30 steps of random motion on
    `threads` OpenMP threads of one rank (the pair style takes LAMMPS's comm->nthreads)."""
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite", "-pk", "omp",
                          str(threads)])
    assert lmp.extract_setting("nthreads") == threads
    lmp.commands_list(base_commands(plugin, data) + ours() + integrate(damping=False) +
                      ["compute cp all pair triax/contact",
                       "thermo_style custom step c_cp[1] c_cp[2]"])
    random_motion(lmp, speed=0.2)
    out = []
    for steps in (1, 29):
        lmp.command(f"run {steps}")
        out += [by_id(lmp, "f"), by_id(lmp, "torque"), pair_stats(lmp)[:2]]
    lmp.close()
    return out


def test_threads_match_one_thread(triax_plugin, packing, capsys):
    """The threaded force loop: 2 threads give one thread's forces and torques up to the
    order of the sums (1e-12), the same contacts, and the same digits when run again."""
    one = threaded_run(triax_plugin, packing, 1)
    two = threaded_run(triax_plugin, packing, 2)
    again = threaded_run(triax_plugin, packing, 2)
    devs = []
    for k in (0, 1, 3, 4):
        scale = np.abs(one[k]).max()
        dev = np.abs(two[k] - one[k]).max() / scale
        assert dev < 1e-12, (k, dev)
        devs.append(dev)
        np.testing.assert_array_equal(two[k], again[k])
    assert max(devs[:2]) > 0        # the sums were split: 2 threads did run
    for k in (2, 5):
        np.testing.assert_array_equal(two[k], one[k])
    assert one[2][NC] > 1500 and one[2][NSLIDE] > 10
    figure(capsys, f"2 threads vs 1: max relative difference of forces {devs[0]:.1e}, torques "
           f"{devs[1]:.1e} after 1 step, {devs[2]:.1e} / {devs[3]:.1e} after 30; "
           "bit-identical when repeated")


# ------------------------------------------------------------ MPI and restart

# neighbor multi with two size collections and their own ghost cutoffs (reduce/multi), as
# workflow/lammps/neighbor.lmp sets it: a large-small contact across the ranks' boundary
# is computed only on the rank that owns the small particle
REDUCE_MULTI = [f"neighbor {SKIN!r} multi", "neigh_modify collection/interval 2 0.0006 0.00085",
                "comm_modify mode multi reduce/multi vel yes"]


def mpi_script(plugin, data, curve, nprocs, perturb=False, reduce_multi=False):
    base = base_commands(plugin, data)
    if reduce_multi:
        base = [c for c in base if not c.startswith(("neighbor ", "comm_modify "))] + REDUCE_MULTI
    return "\n".join([
        f"processors {nprocs} 1 1",
        *base, *ours(), *integrate(),
        # a 1-2 ulp change of one coordinate: the chaos envelope of the 1-rank run
        *(['variable xp atom x*(1.0+2.0^-52)', "group one id 5", "set group one x v_xp"]
          if perturb else []),
        f"fix tx all triax path cv erate 20 {SERVO}",
        "compute cp all pair triax/contact",
        "thermo_style custom step c_cp[1] c_cp[3] c_cp[4] c_cp[5]", "thermo 100",
        "variable ea equal f_tx[9]", "variable p equal f_tx[7]", "variable q equal f_tx[8]",
        "variable sxx equal f_tx[1]", "variable syy equal f_tx[2]", "variable szz equal f_tx[3]",
        f'fix out all print 50 "$(v_ea:%.17g) $(v_p:%.17g) $(v_q:%.17g) $(v_sxx:%.17g) '
        f'$(v_syy:%.17g) $(v_szz:%.17g)" file {curve} screen no',
        # four runs; between them, on 2 ranks, the sub-domain boundary is moved to
        # 40 %, 60 % and back to 50 % of the box: hundreds of atoms migrate between
        # the ranks with their contact history (atoms rarely cross a fixed boundary:
        # the boundaries move with the box, and so do the atoms, on average)
        "run 500",
        *(["balance 1.0 x 0.4"] if nprocs == 2 else []), "run 500",
        *(["balance 1.0 x 0.6"] if nprocs == 2 else []), "run 500",
        *(["balance 1.0 x uniform"] if nprocs == 2 else []), "run 500",
        'print "STATS $(c_cp[1]) $(c_cp[3]) $(c_cp[4]) $(c_cp[5])"']) + "\n"


def test_two_ranks_match_one_and_keep_every_history(triax_plugin, packing, tmp_path, capsys):
    """Migration with history under moving sub-domain boundaries.  The 1-vs-2-rank
    difference of a 2000-step shear is chaos seeded by rounding, so it is bounded by ten
    times the divergence of the 1-rank run from itself after a 1-2 ulp change of one
    coordinate (tests/workflow/test_ranks.py has the one-step comparison at 1e-12)."""
    curves, stats, ghosts = {}, {}, {}
    for n, tag, perturb, reduce_multi in ((1, "np1", False, False), (2, "np2", False, False),
                                          (1, "ulp", True, False), (2, "np2-reduce", False, True)):
        script = tmp_path / f"in.{tag}"
        curve = tmp_path / f"curve.{tag}"
        script.write_text(mpi_script(triax_plugin, packing, curve, n, perturb, reduce_multi))
        out = run_lmp(script, n, tmp_path)
        assert f"{n} by 1 by 1 MPI processor grid" in out
        line = [ln for ln in out.splitlines() if ln.startswith("STATS ")][-1]
        stats[tag] = np.array([float(v) for v in line.split()[1:]])
        curves[tag] = np.loadtxt(curve)
        ghosts[tag] = float(re.findall(r"Nghost:\s+(\S+) ave", out)[-1])
    # the reduced ghost shell: the small particles' ghosts reach only as far as their contacts
    assert ghosts["np2-reduce"] < 0.9 * ghosts["np2"], ghosts
    one, ulp = curves["np1"], curves["ulp"]
    envelope = np.abs(one[:, 1:] - ulp[:, 1:]).max(axis=1) / one[:, 1]
    assert envelope.max() > 1e-14                     # the envelope grew above rounding
    text = []
    for tag in ("np2", "np2-reduce"):
        two = curves[tag]
        assert one.shape == two.shape == ulp.shape and one[-1, 0] > 0.02
        dev = np.abs(one[:, 1:] - two[:, 1:]).max(axis=1) / one[:, 1]
        assert dev.max() <= 10 * envelope.max(), (tag, dev.max(), envelope.max())
        # contacts, found-without-history, migrated-with-history, rebuilds
        s1, s2 = stats["np1"], stats[tag]
        assert s2[1] == 0 and s1[1] == 0, tag
        assert s2[2] > 100, tag        # atoms did migrate between the ranks with their history
        assert s2[3] > 1
        assert abs(s2[0] - s1[0]) <= 0.01 * s1[0]
        text.append(f"{tag}: max |d sigma|/p' = {dev.max():.1e}, {ghosts[tag]:.0f} ghosts per "
                    f"rank, {int(s2[1])} contacts lost, "
                    f"{int(s2[2])} atoms migrated with history, {int(s2[3])} rebuilds")
    figure(capsys, f"1 vs 2 ranks, 2000 steps (chaos envelope {envelope.max():.1e}); "
           + "; ".join(text))


def state(lmp):
    return np.concatenate([by_id(lmp, k).ravel() for k in ("x", "v", "omega", "f", "torque")])


def test_lost_counter_sees_missing_history(triax_plugin, packing):
    """The diagnostic is not blind: deleting an atom between runs leaves its partners
    holding history of contacts that are not found again, half a contact each."""
    lmp = new_lammps()
    lmp.commands_list(base_commands(triax_plugin, packing) + ours() + integrate() + [
        f"fix tx all triax path cv erate 5 {SERVO}", "compute cp all pair triax/contact",
        "compute nc all contact/atom", "thermo_style custom step c_cp[1] c_cp[3]", "run 100"])
    nlocal = lmp.extract_global("nlocal")
    counts = np.array(lmp.numpy.extract_compute("nc", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)[:nlocal])
    ids = np.array(lmp.numpy.extract_atom("id")[:nlocal])
    victim = int(ids[np.argmax(counts)])
    k = int(counts.max())
    lmp.commands_list([f"group victim id {victim}", "delete_atoms group victim compress no",
                       "run 0"])
    lost = pair_stats(lmp)[NLOST]
    lmp.close()
    assert k >= 4
    assert lost == pytest.approx(0.5 * k, abs=0.5)


def test_restart_matches_unbroken_run(triax_plugin, packing, tmp_path, capsys):
    """Static box, random motion, mu = 0.25, no damping: one unbroken run of 2000
    steps (writing a restart file at step 1000) against read_restart of that file in
    a new LAMMPS instance and 1000 steps."""
    # the lists are rebuilt every 100 steps in both (the displacements stay far below
    # the skin), so that both sum the forces in the same order: a different order
    # changes the last bits, which the dynamics amplifies.  No velocity-dependent
    # fix: the force a run starts with is evaluated with the velocities at the end of
    # the previous step, not the half-step ones, whatever the pair style.
    fixes = ["neigh_modify delay 0 every 100 check no",
             "fix integrate all nve/sphere", f"timestep {DT!r}",
             "compute cp all pair triax/contact", "thermo_style custom step c_cp[1] c_cp[2]"]
    unbroken = new_lammps()
    unbroken.commands_list(base_commands(triax_plugin, packing) + ours() + fixes +
                           [f"restart 1000 {tmp_path / 'half.*'}"])
    random_motion(unbroken, seed=5, speed=0.02)
    unbroken.command("run 2000")
    want = state(unbroken)
    want_stats = pair_stats(unbroken)
    unbroken.close()
    restart = tmp_path / "half.1000"
    assert restart.exists()

    again = new_lammps()
    again.commands_list([f"plugin load {triax_plugin}", f"read_restart {restart}",
                         f"neighbor {SKIN!r} bin", "neigh_modify delay 0 every 1 check yes",
                         "comm_modify vel yes"] + fixes + ["run 1000"])
    got = state(again)
    got_stats = pair_stats(again)
    again.close()

    assert want_stats[NSLIDE] > 10 and got_stats[NLOST] == 0
    n = len(want) // 5
    devs = []
    for k, name in enumerate(("x", "v", "omega", "f", "torque")):
        a, b = got[k * n:(k + 1) * n], want[k * n:(k + 1) * n]
        devs.append(np.abs(a - b).max() / np.abs(b).max())
        assert devs[-1] <= 1e-10, name
    figure(capsys, f"restart vs unbroken run (static box): max relative difference {max(devs):.1e}")


def test_restart_of_a_shear_run_matches_the_same_run_split_in_process(triax_plugin, packing,
                                                                       tmp_path, capsys):
    """CV shear with fix triax, Cundall damping and the streaming term: 1000 steps,
    restart file, 1000 steps in a new instance, against the same two runs in one
    instance.  (A single `run 2000` differs at the 1e-7 level: the second run's setup
    evaluates forces on positions fix triax has already remapped.)"""
    fixes = integrate() + [f"fix tx all triax path cv erate 20 {SERVO}",
                           "compute cp all pair triax/contact",
                           "thermo_style custom step c_cp[1] c_cp[3]"]
    restart = tmp_path / "shear.restart"
    lmp = new_lammps()
    lmp.commands_list(base_commands(triax_plugin, packing) + ours() + fixes + ["run 1000"])
    lmp.command(f"write_restart {restart}")
    lmp.command("run 1000")
    want = state(lmp)
    want_vec = fix_vector(lmp, "tx")
    lmp.close()

    # as workflow/lammps/shear.lmp: the pair style is issued again after read_restart
    again = new_lammps()
    again.commands_list([f"plugin load {triax_plugin}", f"read_restart {restart}", *ours(),
                         f"neighbor {SKIN!r} bin", "neigh_modify delay 0 every 1 check yes",
                         "comm_modify vel yes"] + fixes + ["run 1000"])
    got = state(again)
    got_vec = fix_vector(again, "tx")
    assert pair_stats(again)[NLOST] == 0
    again.close()
    np.testing.assert_allclose(got_vec[:9], want_vec[:9], rtol=1e-10, atol=1e-10 * SIGMA0)
    n = len(want) // 5
    devs = []
    for k, name in enumerate(("x", "v", "omega", "f", "torque")):
        a, b = got[k * n:(k + 1) * n], want[k * n:(k + 1) * n]
        devs.append(np.abs(a - b).max() / np.abs(b).max())
        assert devs[-1] <= 1e-10, name
    figure(capsys, f"restart vs in-process split (CV shear, fix triax): max relative "
           f"difference {max(devs):.1e}")


# ------------------------------------------------------------ streaming, packing

def test_frozen_packing_loads_tangential_springs_affinely(triax_plugin, packing):
    """No particle moves relative to the box (no integrator, zero velocities) while
    fix deform strains it (vel style, remap x): with affine yes every contact's F_t
    follows the incremental law for the affine relative velocity eps_dot r_ij (numpy
    replica, minimum image, Coulomb cap); with affine no, F_t stays zero."""
    from demtriax.physics import contact_law

    rates = np.array([0.5, 1.0, -2.0])
    nsteps = 20
    got = {}
    for affine in ("yes", "no"):
        lmp = new_lammps()
        lmp.commands_list(base_commands(triax_plugin, packing) + ours(extra=f"affine {affine}") + [
            f"timestep {DT!r}", "velocity all set 0.0 0.0 0.0", "set group all omega 0.0 0.0 0.0",
            "run 0"])
        lo0 = np.array(lmp.extract_box()[0])
        length0 = np.array(lmp.extract_box()[1]) - lo0
        lam = (by_id(lmp, "x") - lo0) / length0
        radius = by_id(lmp, "radius")
        lmp.commands_list([
            "fix def all deform 1 x vel {} y vel {} z vel {} remap x".format(
                *(f"{r:.17g}" for r in rates * length0)),
            *pair_local("p1 p2 p3 p4 p5 p6"), "thermo_style custom step", f"run {nsteps}"])
        got[affine] = local_contacts(lmp, 8)
        lmp.close()

    # replica; the forces of step k see the box of step k-1 (it changes at the end of a step)
    contacts = got["yes"]
    i = contacts[:, 0].astype(int) - 1
    j = contacts[:, 1].astype(int) - 1
    rstar = radius[i] * radius[j] / (radius[i] + radius[j])
    dlam = lam[i] - lam[j]
    dlam -= np.round(dlam)
    h = np.zeros((len(i), 3))
    always = np.ones(len(i), dtype=bool)
    for k in range(1, nsteps + 1):
        d = dlam * length0 * (1.0 + rates * (k - 1) * DT)
        r = np.linalg.norm(d, axis=1)
        n = d / r[:, None]
        delta = radius[i] + radius[j] - r
        always &= delta > 0
        mag = np.linalg.norm(h, axis=1)
        h -= (h * n).sum(axis=1)[:, None] * n
        norm = np.linalg.norm(h, axis=1)
        h *= np.where(norm > 0, mag / np.where(norm > 0, norm, 1.0), 0.0)[:, None]
        vr = rates * length0 * dlam
        vt = vr - (vr * n).sum(axis=1)[:, None] * n
        dd = np.where(delta > 0, delta, 1e-30)
        h -= contact_law.tangential_stiffness(dd, rstar, G, NU)[:, None] * DT * vt
        cap = MU * contact_law.normal_force(dd, rstar, G, NU)
        norm = np.linalg.norm(h, axis=1)
        h *= np.minimum(1.0, cap / np.where(norm > 0, norm, 1.0))[:, None]
    # contacts that formed during the 20 steps (overlaps ~1e-8 m) are left out
    assert always.sum() > 0.99 * len(i) and len(i) > 1500
    h, contacts = h[always], contacts[always]
    ft = contacts[:, 5:8]
    scale = np.abs(h).max()
    assert scale > 0
    np.testing.assert_allclose(ft, h, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(contacts[:, 4], np.linalg.norm(ft, axis=1), rtol=1e-14)
    assert np.all(got["no"][:, 4:8] == 0.0)


def secant_modulus(rows, strain=1e-4):
    """G_sec = (1/3) (q - q0)/eps_q at eps_q = strain (linear interpolation)."""
    eq, q = rows[:, EPS_Q], rows[:, Q]
    assert eq[-1] > strain
    return (np.interp(strain, eq, q) - q[0]) / (3.0 * strain)


def test_streaming_term_stiffens_small_strain_response(triax_plugin, packing, capsys):
    """CV shear to eps_q = 0.01 % at a slow rate: with the streaming term the
    tangential springs load under the affine part of the motion and G_sec is clearly
    higher than without it."""
    moduli = {}
    for affine in ("yes", "no"):
        rows, _, _, _ = shear_curve(triax_plugin, packing, ours(extra=f"affine {affine}"),
                                    steps=900, every=10, erate=0.2)
        moduli[affine] = secant_modulus(rows)
    figure(capsys, f"G_sec at eps_q = 0.01 %: streaming on {moduli['yes'] / 1e6:.2f} MPa, "
           f"off {moduli['no'] / 1e6:.2f} MPa (ratio {moduli['yes'] / moduli['no']:.2f})")
    assert moduli["no"] > 0
    assert moduli["yes"] > 1.2 * moduli["no"]


# ------------------------------------------------------------ interfaces

@pytest.mark.parametrize("sq, extra", [(0.0, ""), (2.0e-7, ""), (0.0, "rolling 2000.0 0.0 0.1")])
def test_single_and_pair_local_give_the_applied_forces(triax_plugin, packing, sq, extra):
    """compute pair/local through single(): delta, F_n (the law: smooth, or rough with
    contacts in all three regimes) and F_t (the stored history, also with rolling
    resistance, whose history entries are twice as long); summed per atom they give the
    forces the pair style applied.  compute contact/stats counts the same contacts."""
    from demtriax.physics import contact_law

    lmp = new_lammps()
    lmp.commands_list(base_commands(triax_plugin, packing) + ours(sq=sq, extra=extra) +
                      integrate(damping=False) + [
        *pair_local("dist p1 p2 p3 p4 p5 p6"),
        "compute cp all pair triax/contact", "compute st all contact/stats",
        "thermo_style custom step c_cp[1] c_st[7]"])
    random_motion(lmp, seed=3, speed=0.02)
    lmp.command("run 50")
    c = local_contacts(lmp, ncol=9)
    f = by_id(lmp, "f")
    radius = by_id(lmp, "radius")
    x = by_id(lmp, "x")
    stats = pair_stats(lmp)
    ncontact_stats = lmp.extract_compute("st", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)[6]
    box = np.array(lmp.extract_box()[1]) - np.array(lmp.extract_box()[0])
    lmp.close()

    i, j = c[:, 0].astype(int) - 1, c[:, 1].astype(int) - 1
    delta, fn, ftmag, ft = c[:, 3], c[:, 4], c[:, 5], c[:, 6:9]
    assert len(c) == stats[NC] == ncontact_stats
    rstar = radius[i] * radius[j] / (radius[i] + radius[j])
    np.testing.assert_allclose(delta, radius[i] + radius[j] - c[:, 2], rtol=1e-12)
    np.testing.assert_allclose(fn, contact_law.normal_force(delta, rstar, G, NU, sq), rtol=1e-12)
    if sq > 0:
        regimes = {contact_law.regime(d, r, G, NU, sq)[3] for d, r in zip(delta, rstar)}
        assert regimes == {1, 2, 3}
    np.testing.assert_allclose(ftmag, np.linalg.norm(ft, axis=1), rtol=1e-14)
    d = x[i] - x[j]
    d -= box * np.round(d / box)
    n = d / np.linalg.norm(d, axis=1)[:, None]
    # F_t lies in the tangent plane (as in stock, the frame rotation is skipped while
    # |F_t.n| <= 1e-10 mu F_n)
    assert np.all(np.abs((ft * n).sum(axis=1)) <= 1.01e-10 * MU * fn + 1e-13 * ftmag)
    total = np.zeros_like(f)
    np.add.at(total, i, fn[:, None] * n + ft)
    np.add.at(total, j, -(fn[:, None] * n + ft))
    np.testing.assert_allclose(total, f, rtol=0, atol=1e-10 * np.abs(f).max())
    assert stats[NSLIDE] > 0 and stats[NLOST] == 0


def test_reissuing_the_pair_style_keeps_history(triax_plugin, packing):
    """The workflow re-includes contact.lmp to switch mu: the tangential forces survive
    (mu 0.25 -> 0.5 caps none of them), and a lower mu caps them at once (here with the
    rough law's keywords and Sq = 0, the smooth law)."""
    lmp = new_lammps()
    lmp.commands_list(base_commands(triax_plugin, packing) + [
        f"variable G equal {G!r}", f"variable nu equal {NU}", "variable mu_now string 0.25",
        f"variable pair_words string \"{' '.join(registry.pair_words('smooth', {}))}\"",
        'variable roll_now string "rolling off"',
        f"include {LMPDIR / 'contact.lmp'}"] + integrate() + [
        f"fix tx all triax path cv erate 5 {SERVO}",
        *pair_local("p2 p3"),
        "compute cp all pair triax/contact", "thermo_style custom step c_cp[1] c_cp[2] c_cp[3]",
        "run 300", "run 0"])
    # (after `run 0`: at the end of a step the ghost atoms still stand where they
    # were before fix triax remapped the owned atoms)
    before = sorted_by_pair(local_contacts(lmp, ncol=4))
    lmp.commands_list(["variable mu_now string 0.5", f"include {LMPDIR / 'contact.lmp'}",
                       "run 0"])
    after = sorted_by_pair(local_contacts(lmp, ncol=4))
    assert pair_stats(lmp)[NLOST] == 0
    lmp.commands_list(["variable mu_now string 0.05",
                       'variable pair_words string "0.0 sigma sqrt2 affine yes"',
                       f"include {LMPDIR / 'contact.lmp'}", "run 0"])
    low = sorted_by_pair(local_contacts(lmp, ncol=4))
    mu_low = lmp.extract_pair("mu")
    assert lmp.extract_pair("G") == G and lmp.extract_pair("nu") == NU
    assert lmp.extract_pair("Sq") == 0.0
    assert lmp.extract_pair("estar") == pytest.approx(ESTAR, rel=1e-14)
    lmp.close()
    assert mu_low == 0.05
    assert before[:, 3].max() > 0
    np.testing.assert_array_equal(after, before)
    assert np.all(low[:, 3] <= mu_low * low[:, 2] * (1 + 1e-12))
    assert np.any(low[:, 3] < before[:, 3])


@pytest.mark.parametrize("style, message", [
    ("pair_style triax/contact 1e8 0.2 0.25", "needs G nu mu Sq"),
    ("pair_style triax/contact -1e8 0.2 0.25 0", "G (shear modulus) must be > 0 Pa"),
    ("pair_style triax/contact 1e8 0.6 0.25 0", "nu (Poisson ratio) must be in (-1, 0.5)"),
    ("pair_style triax/contact 1e8 0.2 -0.1 0", "mu (friction coefficient) must be >= 0"),
    ("pair_style triax/contact 1e8 0.2 0.25 -1e-6", "Sq (rms roughness) must be >= 0"),
    ("pair_style triax/contact 1e8 0.2 0.25 0 sigma sqrt3", "sigma 'sqrt3' is unknown"),
    ("pair_style triax/contact 1e8 0.2 0.25 0 affine maybe", "affine 'maybe' is unknown"),
    ("pair_style triax/contact 1e8 0.2 0.25 0 bogus 1", "keyword 'bogus' is unknown"),
    ("pair_style triax/contact 1e8 0.2 0.25 0 affine", "keyword 'affine' needs a value"),
])
def test_bad_pair_style_arguments(triax_plugin, style, message):
    lmp = two_spheres(triax_plugin, [], C1 - 0.8e-3 * N_OBL)
    with pytest.raises(Exception) as err:
        lmp.command(style)
    lmp.close()
    assert message in str(err.value)


@pytest.mark.parametrize("setup, message", [
    ("pair_coeff * * 1e8", "takes only the two atom type ranges"),
    ("comm_modify vel no", "use comm_modify vel yes"),
    ("newton off on", "needs newton on"),
    ("fix d all deform 1 x erate 0.1 remap v", "would count the affine velocity twice"),
])
def test_bad_setups(triax_plugin, setup, message):
    lmp = two_spheres(triax_plugin, [], C1 - 0.8e-3 * N_OBL)
    with pytest.raises(Exception) as err:
        lmp.command("pair_style triax/contact 1e8 0.2 0.25 0")
        if setup.startswith("pair_coeff"):
            lmp.command(setup)
        else:
            lmp.command("pair_coeff * *")
            lmp.command(setup)
        lmp.command("run 0")
    lmp.close()
    assert message in str(err.value)


def test_history_fix_is_internal(triax_plugin):
    lmp = two_spheres(triax_plugin, [], C1 - 0.8e-3 * N_OBL)
    with pytest.raises(Exception) as err:
        lmp.command("fix h all TRIAX/CONTACT/HISTORY")
    lmp.close()
    assert "internal to pair style triax/contact" in str(err.value)
