"""Tests of `fix crush` and `crush/insert` (lammps_styles/fix_crush.cpp, crush_law.h).

Scenes: a two-particle compression (static, no integrator), a block of
particles of two sizes for the strength statistics, and a small packing
compressed by the iso servo with a strength low enough that it crushes,
with fines inserted between run segments.
"""
import math

import numpy as np
import pytest
from lammps import LMP_STYLE_ATOM, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR, lammps

from demtriax.physics import contact_law, crushing
from demtriax.physics.psd import PSD
from demtriax.physics.sample import make_loose_sample, write_lammps_data
from demtriax.physics.timestep import timestep
from demtriax.plan.config import fill_defaults, schema

from lammps_run import run_lmp

G, NU, RHO = 1.0e8, 0.2, 2675.0
E_HM = 2 * G * (1 + NU)
E_STAR = E_HM / (2 * (1 - NU**2))
PAIR = [
    "pair_style granular",
    f"pair_coeff * * hertz/material {E_HM} 0.0 {NU} tangential mindlin/force NULL 0.0 0.3 "
    "damping viscoelastic",
]
# 0-based positions in the fix's global vector
N, EVENTS, INSERTED, POOL, VS, VS_POOL, VOID, AT_LIMIT = range(8)
FOUR_THIRDS_PI = 4.0 * math.pi / 3.0


def new_lammps():
    return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


def vector(lmp, fix_id="crush"):
    return np.array([lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i)
                     for i in range(10)])


def per_atom(lmp, fix_id="crush"):
    """tag-sorted dict of x, radius, rmass, sigma_f, draws, the criterion's value (single
    rank)."""
    n = lmp.extract_global("nlocal")
    tag = np.array(lmp.numpy.extract_atom("id"))[:n].copy()
    order = np.argsort(tag)
    st = np.array(lmp.numpy.extract_fix(fix_id, LMP_STYLE_ATOM, LMP_TYPE_ARRAY))[:n].copy()
    return {
        "tag": tag[order],
        "x": np.array(lmp.numpy.extract_atom("x"))[:n].copy()[order],
        "radius": np.array(lmp.numpy.extract_atom("radius"))[:n].copy()[order],
        "rmass": np.array(lmp.numpy.extract_atom("rmass"))[:n].copy()[order],
        "sigma": st[order, 0],
        "draws": st[order, 1],
        "value": st[order, 2],
        "box": box_lengths(lmp),
    }


def box_lengths(lmp):
    lo, hi = lmp.extract_box()[:2]
    return np.array(hi) - np.array(lo)


# ---------------------------------------------------------------- the law
# the paper's law (the config schema's defaults of the crushing section): m, sigma_0, d_0;
# the survival lines: the default (the Aio sand line) and the Weibull fit through P_s = 0.37
PAPER = fill_defaults({}, schema()["properties"]["crushing"])
SIZE = (PAPER["weibull_modulus"], PAPER["sigma0_Pa"], PAPER["d0_m"])
AIO = (PAPER["survival_slope"], PAPER["survival_intercept"])
FIT = crushing.fitted_line(PAPER["weibull_modulus"], PAPER["survival_at_sigma0"])[:2]
LAW = (*SIZE, FIT)


def test_the_default_line_is_the_aio_sand_line():
    assert AIO == crushing.AIO_LINE == (-0.5882, 1.0)
    assert crushing.line_of(PAPER) == AIO
    xmin, xmax = crushing.strength_range(AIO)
    # sigma_f uniform on [0, 1/0.5882] sigma_0,d: P_s = 0.41 at sigma_0,d
    assert xmin == pytest.approx(1e-6) and xmax == pytest.approx(1.0 / 0.5882)
    assert AIO[0] * 1.0 + AIO[1] == pytest.approx(0.4118)
    fit = {**PAPER, "survival_slope": "weibull_fit", "survival_intercept": "weibull_fit"}
    assert crushing.line_of(fit) == pytest.approx(FIT)


def test_survival_line_is_the_constrained_least_squares_fit():
    a, b, xmin, xmax = crushing.fitted_line(4.2, 0.37)
    assert a + b == pytest.approx(0.37, abs=1e-14)
    # independent check: constrained least squares on a fine grid over W in [0.05, 0.95]
    x = np.linspace((-np.log(0.95)) ** (1 / 4.2), (-np.log(0.05)) ** (1 / 4.2), 200001)
    w = np.exp(-x**4.2)
    tw = np.ones_like(x)
    tw[[0, -1]] = 0.5                                       # trapezoidal rule
    a_ref = np.sum(tw * (w - 0.37) * (x - 1)) / np.sum(tw * (x - 1) ** 2)
    assert a == pytest.approx(a_ref, rel=1e-6)
    assert a == pytest.approx(-1.29919, abs=1e-5) and b == pytest.approx(1.66919, abs=1e-5)
    assert xmin == pytest.approx((1 - b) / a) and xmax == pytest.approx(-b / a)
    assert crushing.strength_range((a, b)) == pytest.approx((xmin, xmax))
    # size effect
    assert crushing.sigma0_d(1.29e-3, *SIZE) == pytest.approx(7.6e8)
    assert crushing.sigma0_d(2 * 1.29e-3, *SIZE) == pytest.approx(7.6e8 * 2 ** (-3 / 4.2))


def test_redraw_raises_the_crushing_force():
    """After a failure the new strength's crushing force sigma_f d^2 exceeds the old one
    (physics.md section 5), although d shrank: a condition on the strength alone would
    let the force fall."""
    d_old, d_new = 1e-3, 0.9e-3
    s_old = 0.7 * 1.2848 * crushing.sigma0_d(d_old, *SIZE)     # a strong particle
    f_old = s_old * d_old**2
    fell = 0
    for k in range(1, 200):
        s_new = crushing.strength(d_new, 5, 3, *LAW, k=k, f_old=f_old)
        assert s_new * d_new**2 > f_old
        # conditioned on the strength alone (sigma_f > s_old, the earlier reading): the
        # force of the smaller particle falls
        s_cond = crushing.strength(d_new, 5, 3, *LAW, k=k, f_old=s_old * d_new**2)
        fell += s_cond * d_new**2 < f_old
    assert not crushing.force_capped(d_new, f_old, *LAW)
    assert fell > 40          # about 43 % of the draws here
    # a weak particle's redraw is the unconditioned draw
    assert crushing.strength(d_new, 5, 3, *LAW, k=7, f_old=1e-9) == \
        crushing.strength(d_new, 5, 3, *LAW, k=7)


def test_redraw_beyond_the_strongest_of_the_new_size_takes_the_strongest():
    # a particle that shrank to a third: no strength of its new size reaches its old force
    d_old, d_new = 1.2e-3, 0.4e-3
    f_old = 1.2 * crushing.sigma0_d(d_old, *SIZE) * d_old**2
    assert crushing.force_capped(d_new, f_old, *LAW)
    strongest = 1.28484 * crushing.sigma0_d(d_new, *SIZE)
    for k in (1, 2, 3):
        assert crushing.strength(d_new, 5, 3, *LAW, k=k, f_old=f_old) == \
            pytest.approx(strongest, rel=1e-4)


@pytest.fixture(scope="module")
def block(triax_plugin):
    """1000 particles of d = 1 mm and 1000 of d = 2 mm, strengths at definition."""
    lmp = new_lammps()
    lmp.commands_list([
        f"plugin load {triax_plugin}", "units si", "atom_style sphere", "boundary p p p",
        "region box block 0 0.1 0 0.1 0 0.1", "create_box 1 box",
        "create_atoms 1 random 2000 4242 NULL",
        "set atom 1*1000 diameter 1e-3", "set atom 1001*2000 diameter 2e-3",
        "set atom * density 2650", *PAIR,
        "fix crush all crush sigma0 7.6e8 d0 1.29e-3 seed 99",
        "fix fitted all crush sigma0 7.6e8 d0 1.29e-3 survival 0.37 seed 99",
    ])
    data = {"aio": per_atom(lmp), "fit": per_atom(lmp, "fitted")}
    lmp.close()
    return data


def ks_uniform(u):
    u = np.sort(u)
    n = len(u)
    i = np.arange(1, n + 1)
    return max(np.max(i / n - u), np.max(u - (i - 1) / n))


@pytest.mark.parametrize("line", ["aio", "fit"])
def test_strengths_follow_the_linear_survival_law(block, line):
    a, b = AIO if line == "aio" else FIT
    xmin, xmax = crushing.strength_range((a, b))
    data = block[line]
    for lo, hi in ((0, 1000), (1000, 2000)):
        d = 2 * data["radius"][lo]
        x = data["sigma"][lo:hi] / crushing.sigma0_d(d, *SIZE)
        assert x.min() >= xmin and x.max() <= xmax
        # P_s linear in sigma <=> sigma_f uniform on [xmin, xmax] sigma_0,d:
        # Kolmogorov-Smirnov statistic below its 1 % critical value 1.63/sqrt(n)
        dks = ks_uniform((x - xmin) / (xmax - xmin))
        assert dks < 1.63 / math.sqrt(len(x)), dks
        # survival at sigma_0,d is a + b (0.41 for Aio, 0.37 for the fit; 3 binomial sd)
        frac = np.mean(x > 1.0)
        assert abs(frac - (a + b)) < 3 * math.sqrt((a + b) * (1 - a - b) / len(x)), frac
    assert np.all(data["draws"] == 1)


@pytest.mark.parametrize("line", ["aio", "fit"])
def test_strengths_are_keyed_by_seed_and_tag(block, line):
    data = block[line]
    for k in (0, 17, 1500, 1999):
        d = 2 * data["radius"][k]
        ref = crushing.strength(d, 99, int(data["tag"][k]), *SIZE,
                                AIO if line == "aio" else FIT)
        assert data["sigma"][k] == ref


def test_bad_arguments_are_named(triax_plugin):
    lmp = new_lammps()
    lmp.commands_list([f"plugin load {triax_plugin}", "units si", "atom_style sphere",
                       "region box block 0 1 0 1 0 1", "create_box 1 box"])
    for args, word in (("sigma0 -1 seed 1", "sigma0"), ("seed 1 survival 1.5", "survival"),
                       ("sigma0 1e8", "seed"), ("seed 1 every 0", "every"),
                       ("seed 1 bogus 3", "unknown keyword 'bogus'"),
                       ("seed 1 line 0.5 1.0", "slope A < 0"),
                       ("seed 1 line -0.5 1.0 survival 0.37", "not both"),
                       ("seed 1 criterion most", "max_force or christensen"),
                       ("seed 1 chi -1", "chi")):
        with pytest.raises(Exception, match=word):
            lmp.command(f"fix c all crush {args}")
    with pytest.raises(Exception, match="not the ID of a fix crush"):
        lmp.command("crush/insert nosuchfix")
    lmp.close()


# ---------------------------------------------------------------- two particles

def two_particles(plugin, fix_args, pair=PAIR):
    lmp = new_lammps()
    lmp.commands_list([
        f"plugin load {plugin}", "units si", "atom_style sphere", "boundary p p p",
        "comm_modify vel yes", "region box block 0 4e-3 0 4e-3 0 4e-3", "create_box 1 box",
        "create_atoms 1 single 1.5e-3 2e-3 2e-3 units box",
        "create_atoms 1 single 2.5e-3 2e-3 2e-3 units box",
        "set type 1 diameter 1e-3", f"set type 1 density {RHO}", "neighbor 1e-4 bin", *pair,
        f"fix crush all crush {fix_args}",
        "timestep 1e-7", "group right id 2", "run 0 post no",
    ])
    return lmp


def hertz(delta, r=0.5e-3):
    return 4 / 3 * E_STAR * math.sqrt(r / 2) * delta**1.5


LAWS = {
    "granular": (PAIR, 0.0),
    "triax-smooth": ([f"pair_style triax/contact {G} {NU} 0.3 0.0", "pair_coeff * *"], 0.0),
    "triax-rough": ([f"pair_style triax/contact {G} {NU} 0.3 2e-6", "pair_coeff * *"], 2e-6),
}


@pytest.mark.parametrize("law", sorted(LAWS))
def test_single_contact_crushes_at_the_crushing_force(triax_plugin, law):
    """Two 1 mm spheres pressed together in steps of 0.2 um (no integrator): the
    weaker fails in the first step whose normal force (the contact law's: Hertz, or
    the rough-surface law) reaches F_f = sigma_f d^2, and not before."""
    r, step = 0.5e-3, 2e-7
    pair, sq = LAWS[law]
    lmp = two_particles(triax_plugin, "sigma0 1e5 d0 1e-3 seed 7 every 1 eps 0.01", pair)

    def force(delta):
        return float(contact_law.normal_force(delta, r / 2, G, NU, sq)) if delta > 0 else 0.0

    before = per_atom(lmp)
    weak = int(np.argmin(before["sigma"]))
    f_f = before["sigma"][weak] * (2 * r) ** 2
    k = 0
    while vector(lmp)[EVENTS] == 0 and k < 200:
        k += 1
        lmp.command(f"displace_atoms right move -{step} 0 0 units box")
        lmp.command("run 1 post no")
    after = per_atom(lmp)
    lmp.close()
    assert k < 200
    assert force((k - 1) * step) < f_f <= force(k * step)
    if law == "granular":
        assert force(k * step) == pytest.approx(hertz(k * step), rel=1e-12)
    delta = k * step
    r_new = r - 1.01 * delta
    assert after["radius"][weak] == pytest.approx(r_new, rel=1e-9)
    assert after["radius"][1 - weak] == r                      # the stronger one is intact
    sep = abs(after["x"][1, 0] - after["x"][0, 0])
    assert after["radius"].sum() < sep                         # the contact is open
    rho = after["rmass"] / (FOUR_THIRDS_PI * after["radius"] ** 3)
    assert rho == pytest.approx(RHO, rel=1e-12)                 # mass follows the volume
    assert after["sigma"][weak] > before["sigma"][weak]         # redrawn upwards
    assert after["draws"][weak] == 2


def test_particles_at_the_limit_never_fail(triax_plugin):
    """The same contact with r = r_lim: pressed to 10 F_f, nothing crushes."""
    lmp = two_particles(triax_plugin, "sigma0 1e5 d0 1e-3 seed 7 every 1 rlim 0.5e-3")
    f_f = per_atom(lmp)["sigma"].min() * 1e-6
    delta = (10 * f_f / hertz(1.0)) ** (2 / 3)
    lmp.command(f"displace_atoms right move -{delta} 0 0 units box")
    lmp.command("run 5 post no")
    v = vector(lmp)
    assert v[EVENTS] == 0 and v[AT_LIMIT] == 2 and v[POOL] == 0.0
    assert np.all(per_atom(lmp)["radius"] == 0.5e-3)
    lmp.close()


# ---------------------------------------------------------------- a crushing packing

DT = timestep(0.2e-3, RHO, G, NU, 0.2)
RLIM = 1.0e-4
SEGMENTS, SEG_STEPS = 8, 1000


@pytest.fixture(scope="module")
def loose_data(tmp_path_factory):
    path = tmp_path_factory.mktemp("crush") / "loose.data"
    sample = make_loose_sample(PSD([(0.4e-3, 0.0), (0.8e-3, 100.0)]), np.random.default_rng(7),
                               n_particles=150, loose_solid_fraction=0.3)
    write_lammps_data(path, sample, RHO)
    return path


def crushing_scene(plugin, data, restart=None):
    """Iso compression to 2e5 Pa with crushing, fines inserted after every segment.
    Returns the records (vector and atoms after each segment and after each insertion)."""
    lmp = new_lammps()
    lmp.commands_list([
        f"plugin load {plugin}", "units si", "atom_style sphere", "boundary p p p",
        "comm_modify vel yes", f"read_data {data}", "neighbor 6e-5 bin", *PAIR,
        "fix integrate all nve/sphere", "fix damping all damping/cundall 0.2 0.2",
        f"timestep {DT}",
        f"fix iso all triax path iso target 2e5 alpha 0.2 maxrate 200 stiffness {G} {NU}",
        f"fix crush all crush sigma0 4e5 d0 1e-3 rlim {RLIM} seed 11 every 10",
    ])
    records = [("start", vector(lmp), per_atom(lmp))]
    for _ in range(SEGMENTS):
        lmp.command(f"run {SEG_STEPS}")
        records.append(("run", vector(lmp), per_atom(lmp)))
        lmp.command("crush/insert crush")
        records.append(("insert", vector(lmp), per_atom(lmp)))
    records.append(("void_ratio_triax", lmp.extract_fix("iso", 0, 1, 13), None))
    if restart:
        lmp.command(f"write_restart {restart}")
    lmp.close()
    return records


@pytest.fixture(scope="module")
def scene(triax_plugin, loose_data):
    return crushing_scene(triax_plugin, loose_data)


def test_the_packing_crushes_and_gains_particles(scene):
    v0, v1 = scene[0][1], scene[-2][1]
    assert v1[EVENTS] >= 10
    assert v1[INSERTED] > 0
    assert v1[N] == v0[N] + v1[INSERTED]
    assert v1[POOL] < FOUR_THIRDS_PI * RLIM**3 or v1[INSERTED] > 0


def test_solid_volume_is_conserved(scene):
    vs0 = scene[0][1][VS]
    worst = 0.0
    for kind, vec, atoms in scene[:-1]:
        vs = FOUR_THIRDS_PI * np.sum(atoms["radius"] ** 3)
        assert vs == pytest.approx(vec[VS], rel=1e-12)
        worst = max(worst, abs(vs + vec[POOL] - vs0) / vs0)
        assert vec[POOL] >= 0.0
    assert worst < 1e-9, worst


def test_mass_follows_density(scene):
    for _, _, atoms in scene[:-1]:
        rho = atoms["rmass"] / (FOUR_THIRDS_PI * atoms["radius"] ** 3)
        assert np.max(np.abs(rho / RHO - 1)) < 1e-12


def test_fix_triax_sees_the_new_solid_volume(scene):
    """fix triax's void ratio after the last insertion uses the new V_s."""
    vec = scene[-2][1]
    assert scene[-1][1] == pytest.approx(vec[VOID], rel=1e-12)


def test_fines_do_not_overlap_anything(scene):
    checked = 0
    for (k0, _, before), (k1, _, after) in zip(scene[:-2], scene[1:-1]):
        if k1 != "insert":
            continue
        new = after["tag"] > before["tag"].max()
        assert np.all(after["radius"][new] == RLIM)
        length = after["box"]
        for i in np.flatnonzero(new):
            d = after["x"] - after["x"][i]
            d -= length * np.round(d / length)
            dist = np.sqrt(np.sum(d * d, axis=1))
            gap = dist - after["radius"] - RLIM
            gap[i] = np.inf
            assert gap.min() >= 0.0
            checked += 1
    assert checked > 0


def test_particles_at_the_limit_never_crush(scene):
    last = scene[-2][2]
    assert np.all(last["radius"] >= RLIM * (1 - 1e-12))
    seen = {}
    for _, _, atoms in scene[:-1]:
        at_limit = atoms["radius"] <= RLIM * (1 + 1e-12)
        for t, dr in zip(atoms["tag"][at_limit], atoms["draws"][at_limit]):
            if t in seen:
                assert dr == seen[t]          # no new draw: it did not fail again
            seen[t] = dr
    assert len(seen) > 0


def test_same_seed_same_result(triax_plugin, loose_data, scene):
    again = crushing_scene(triax_plugin, loose_data)
    for (_, va, a), (_, vb, b) in zip(scene[:-1], again[:-1]):
        assert np.array_equal(va, vb)
        for key in a:
            assert np.array_equal(a[key], b[key])


def test_restart_keeps_strengths_and_pool(triax_plugin, loose_data, tmp_path):
    restart = tmp_path / "crush.restart"
    records = crushing_scene(triax_plugin, loose_data, restart=restart)
    vec, atoms = records[-2][1], records[-2][2]
    lmp = new_lammps()
    lmp.commands_list([
        f"plugin load {triax_plugin}", f"read_restart {restart}", *PAIR,
        f"fix crush all crush sigma0 4e5 d0 1e-3 rlim {RLIM} seed 11 every 10",
    ])
    back = per_atom(lmp)
    v = vector(lmp)
    lmp.close()
    assert np.array_equal(back["sigma"], atoms["sigma"])
    assert np.array_equal(back["draws"], atoms["draws"])
    assert v[POOL] == vec[POOL] and v[EVENTS] == vec[EVENTS] and v[INSERTED] == vec[INSERTED]


def test_two_ranks(triax_plugin, loose_data, tmp_path, scene):
    """On 2 ranks (ghost contacts, fines created on the rank owning their point):
    the first strengths equal the serial ones by tag, V_s + pool is conserved, fines
    overlap nothing, and the packing crushes."""
    script = tmp_path / "in.crush"
    lines = [
        f"plugin load {triax_plugin}", "units si", "atom_style sphere", "boundary p p p",
        "comm_modify vel yes", f"read_data {loose_data}", "neighbor 6e-5 bin", *PAIR,
        "fix integrate all nve/sphere", "fix damping all damping/cundall 0.2 0.2",
        f"timestep {DT}",
        f"fix iso all triax path iso target 2e5 alpha 0.2 maxrate 200 stiffness {G} {NU}",
        f"fix crush all crush sigma0 4e5 d0 1e-3 rlim {RLIM} seed 11 every 10",
        "write_dump all custom start.dump id radius f_crush[1] modify sort id format float %.17g",
        'print "V0 $(f_crush[6]:%.17g)"',
    ]
    for _ in range(SEGMENTS):
        lines += [f"run {SEG_STEPS}", "crush/insert crush"]
    lines += ["write_dump all custom end.dump id x y z radius mass modify sort id format float %.17g",
              'print "END $(f_crush[1]) $(f_crush[2]) $(f_crush[3]) $(f_crush[6]:%.17g)"']
    script.write_text("\n".join(lines) + "\n")
    out = run_lmp(script, 2, tmp_path)
    v0 = float(next(ln for ln in out.splitlines() if ln.startswith("V0")).split()[1])
    n, ev, ins, vtot = map(float, next(ln for ln in out.splitlines() if ln.startswith("END")).split()[1:])
    assert abs(vtot - v0) / v0 < 1e-9
    assert ev >= 10 and ins > 0 and n == 150 + ins
    start = np.loadtxt(tmp_path / "start.dump", skiprows=9)
    assert np.array_equal(start[:, 2], scene[0][2]["sigma"])
    end = np.loadtxt(tmp_path / "end.dump", skiprows=9)
    with open(tmp_path / "end.dump") as fh:
        bounds = [next(fh) for _ in range(8)][5:8]
    length = np.array([float(b.split()[1]) - float(b.split()[0]) for b in bounds])
    x, rad, mass = end[:, 1:4], end[:, 4], end[:, 5]
    assert np.max(np.abs(mass / (FOUR_THIRDS_PI * rad**3) / RHO - 1)) < 1e-12
    for i in np.flatnonzero(end[:, 0] > 150):
        d = x - x[i]
        d -= length * np.round(d / length)
        gap = np.sqrt(np.sum(d * d, axis=1)) - rad - RLIM
        gap[i] = np.inf
        # fines inserted before the last segment may have been pushed into contact
        # since; the last insertion's are checked exactly in the serial test
        assert gap.min() > -0.2 * RLIM


# ---------------------------------------------------------------- the criteria by hand
# a grain of d = 1 mm with 2 to 6 neighbours of d = 0.6 mm pressed into it along given
# directions (static: no integrator, so no tangential force), pair triax/contact

def _grain_commands(plugin, directions, overlaps, fix_args):
    """A 1 mm grain at the box centre touched by 0.6 mm grains along `directions` with the
    given overlaps, the contact law and fix crush with `fix_args`, one step run."""
    r0, r1 = 0.5e-3, 0.3e-3
    c = np.array([2e-3, 2e-3, 2e-3])
    cmds = [f"plugin load {plugin}", "units si", "atom_style sphere", "boundary p p p",
            "comm_modify vel yes", "region box block 0 4e-3 0 4e-3 0 4e-3", "create_box 1 box",
            f"create_atoms 1 single {c[0]} {c[1]} {c[2]} units box"]
    for n, dlt in zip(directions, overlaps):
        p = c + (r0 + r1 - dlt) * np.asarray(n) / np.linalg.norm(n)
        cmds.append(f"create_atoms 1 single {p[0]:.17g} {p[1]:.17g} {p[2]:.17g} units box")
    return cmds + ["set atom 1 diameter 1e-3",
                   f"set atom 2*{len(directions) + 1} diameter 0.6e-3",
                   f"set type 1 density {RHO}", "neighbor 1e-4 bin",
                   f"pair_style triax/contact {G} {NU} 0.3 0.0", "pair_coeff * *",
                   f"fix crush all crush {fix_args}", "timestep 1e-9", "run 1 post no"]


def _grain(plugin, directions, overlaps, fix_args, events=None):
    lmp = new_lammps()
    lmp.commands_list(_grain_commands(plugin, directions, overlaps,
                                      fix_args + (f" events {events}" if events else "")))
    return lmp


def _hand(directions, overlaps):
    """The grain's average stress by hand: (1/V) sum (r - delta/2) F_n n n (compression
    positive) and its largest normal force."""
    r0, r1 = 0.5e-3, 0.3e-3
    sig = np.zeros((3, 3))
    fmax = 0.0
    for n, dlt in zip(directions, overlaps):
        n = np.asarray(n, float) / np.linalg.norm(n)
        fn = float(contact_law.normal_force(dlt, r0 * r1 / (r0 + r1), G, NU, 0.0))
        sig += (r0 - 0.5 * dlt) * fn * np.outer(n, n)
        fmax = max(fmax, fn)
    sig /= FOUR_THIRDS_PI * r0**3
    return np.array([sig[0, 0], sig[1, 1], sig[2, 2], sig[0, 1], sig[0, 2], sig[1, 2]]), fmax


GRAINS = {
    2: ([(0, 0, 1), (0, 0, -1)], [2e-6, 3e-6]),
    3: ([(1, 0, 0), (-0.5, 0.8, 0.1), (-0.4, -0.7, 0.5)], [2e-6, 1e-6, 3e-6]),
    4: ([(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0)], [4e-6, 4e-6, 1e-6, 1e-6]),
    5: ([(0, 0, 1), (0.1, 0.2, -1), (1, 0, 0), (-1, 0.2, 0), (0, 1, 0.1)],
        [3e-6, 2.5e-6, 1e-6, 1.5e-6, 0.5e-6]),
    6: ([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)],
        [1e-6, 1e-6, 2e-6, 2e-6, 5e-6, 5e-6]),
}


@pytest.mark.parametrize("n", sorted(GRAINS))
def test_max_force_criterion_by_hand(triax_plugin, n):
    directions, overlaps = GRAINS[n]
    lmp = _grain(triax_plugin, directions, overlaps, "sigma0 1e12 seed 3 every 1")
    atoms = per_atom(lmp)
    lmp.close()
    _, fmax = _hand(directions, overlaps)
    f_f = atoms["sigma"][0] * 1e-6                      # sigma_f d^2, d = 1 mm
    assert atoms["value"][0] == pytest.approx(fmax / f_f, rel=1e-9)
    assert atoms["value"][0] < 1.0 and np.all(atoms["draws"] == 1)


@pytest.mark.parametrize("n", sorted(GRAINS))
def test_christensen_criterion_by_hand(triax_plugin, n):
    directions, overlaps = GRAINS[n]
    chi, alpha = 5.0, 1e-3
    lmp = _grain(triax_plugin, directions, overlaps,
                 f"sigma0 1e12 seed 3 every 1 criterion christensen chi {chi} alpha {alpha}")
    atoms = per_atom(lmp)
    lmp.close()
    sig, _ = _hand(directions, overlaps)
    e = 2 * G * (1 + NU)
    f_f = atoms["sigma"][0] * 1e-6
    # C by hand: alpha K(nu) F_f / A, A = pi (3 F_f r / (4 E/(1 - nu^2)))^(2/3)
    k = 3 * (3 / 32 + 2**0.5 / 24 + NU * (2**0.5 / 12 - 0.25) + NU**2 * (0.5 - 2**0.5 / 3)) \
        / ((2 - 2**0.5) * (1 + NU))
    area = math.pi * (0.75 * f_f * 0.5e-3 * (1 - NU**2) / e) ** (2 / 3)
    c = alpha * k * f_f / area
    assert crushing.rmw_factor(NU) == pytest.approx(k, rel=1e-14)
    assert crushing.compressive_strength(f_f, 1e-3, e, NU, alpha) == pytest.approx(c, rel=1e-12)
    # Christensen by hand, tension positive: chi I1/C + 3 (chi + 1) J2 / C^2
    s = -np.array([[sig[0], sig[3], sig[4]], [sig[3], sig[1], sig[5]], [sig[4], sig[5], sig[2]]])
    i1 = np.trace(s)
    dev = s - i1 / 3 * np.eye(3)
    j2 = 0.5 * np.sum(dev * dev)
    value = chi * i1 / c + 3 * (chi + 1) * j2 / c**2
    assert crushing.christensen(sig, c, chi) == pytest.approx(value, rel=1e-12)
    assert atoms["value"][0] == pytest.approx(value, rel=1e-8)


def test_christensen_at_its_uniaxial_strengths():
    c, chi = 2.0e7, 9.0
    # uniaxial compression at C and tension at T = C / (chi + 1) are on the surface;
    # hydrostatic compression never fails
    assert crushing.christensen([c, 0, 0, 0, 0, 0], c, chi) == pytest.approx(1.0)
    assert crushing.christensen([0, 0, -c / (chi + 1), 0, 0, 0], c, chi) == pytest.approx(1.0)
    assert crushing.christensen([1e9, 1e9, 1e9, 0, 0, 0], c, chi) < 0
    # pure shear tau fails at C / sqrt(3 (chi + 1))
    tau = c / math.sqrt(3 * (chi + 1))
    assert crushing.christensen([0, 0, 0, tau, 0, 0], c, chi) == pytest.approx(1.0)


@pytest.mark.parametrize("criterion", ["max_force", "christensen"])
def test_a_failure_is_an_event_with_its_criterion_value(triax_plugin, tmp_path, criterion):
    directions, overlaps = GRAINS[4]
    events = tmp_path / "events.txt"
    extra = " criterion christensen chi 5 alpha 1e-3" if criterion == "christensen" else ""
    # sigma_0 low enough that the grain fails at its first check
    lmp = _grain(triax_plugin, directions, overlaps, f"sigma0 1e3 seed 3 every 1{extra}",
                 events=events)
    after = per_atom(lmp)
    lmp.close()
    rows = np.loadtxt(events, ndmin=2)
    assert len(rows) >= 1
    grain = rows[rows[:, 2] == 1][0]
    step, eps_a, tag, d_before, d_after, value, dv = grain
    assert step == 1 and math.isnan(eps_a) and d_before == 1e-3       # no fix triax here
    assert d_after == pytest.approx(2 * (0.5e-3 - 1.01 * max(overlaps)), rel=1e-9)
    assert d_after == pytest.approx(2 * after["radius"][0])
    assert value >= 1.0
    assert dv == pytest.approx(FOUR_THIRDS_PI * ((d_before / 2) ** 3 - (d_after / 2) ** 3))


@pytest.mark.parametrize("criterion", ["max_force", "christensen"])
def test_criterion_values_on_two_ranks(triax_plugin, tmp_path, criterion):
    """The grain with 6 neighbours on the boundary between two ranks (its contacts with
    ghosts): every particle's value equals the serial one."""
    directions, overlaps = GRAINS[6]
    extra = " criterion christensen chi 5 alpha 1e-3" if criterion == "christensen" else ""
    lines = _grain_commands(triax_plugin, directions, overlaps,
                            f"sigma0 1e12 seed 3 every 1{extra}")
    lines.append("write_dump all custom values.dump id f_crush[3] modify sort id format float %.17g")
    values = []
    for ranks in (1, 2):
        work = tmp_path / f"r{ranks}"
        work.mkdir()
        script = work / "in.grain"
        script.write_text("\n".join(lines) + "\n")
        run_lmp(script, ranks, work)
        values.append(np.loadtxt(work / "values.dump", skiprows=9))
    assert np.all(values[0][:, 1] != 0.0)           # every particle has a contact
    assert values[1][:, 1] == pytest.approx(values[0][:, 1], rel=1e-12)
