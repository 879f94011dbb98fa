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

from lammps_run import run_lmp

from demtriax import contact_law, crushing
from demtriax.config import fill_defaults, schema
from demtriax.psd import PSD
from demtriax.sample import make_loose_sample, write_lammps_data
from demtriax.timestep import timestep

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


def per_atom(lmp):
    """tag-sorted dict of x, radius, rmass, sigma_f, draws (single rank)."""
    n = lmp.extract_global("nlocal")
    tag = np.array(lmp.numpy.extract_atom("id"))[:n].copy()
    order = np.argsort(tag)
    st = np.array(lmp.numpy.extract_fix("crush", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))[:n].copy()
    return {
        "tag": tag[order],
        "x": np.array(lmp.numpy.extract_atom("x"))[:n].copy()[order],
        "radius": np.array(lmp.numpy.extract_atom("radius"))[:n].copy()[order],
        "rmass": np.array(lmp.numpy.extract_atom("rmass"))[:n].copy()[order],
        "sigma": st[order, 0],
        "draws": st[order, 1],
        "box": box_lengths(lmp),
    }


def box_lengths(lmp):
    lo, hi = lmp.extract_box()[:2]
    return np.array(hi) - np.array(lo)


# ---------------------------------------------------------------- the law
# the paper's law (the config schema's defaults of the crushing section): m, sigma_0, d_0, P_s
PAPER = fill_defaults({}, schema()["properties"]["crushing"])
LAW = (PAPER["weibull_modulus"], PAPER["sigma0_Pa"], PAPER["d0_m"], PAPER["survival_at_sigma0"])
SIZE = LAW[:3]

def test_survival_line_is_the_constrained_least_squares_fit():
    a, b, xmin, xmax = crushing.survival_line(4.2, 0.37)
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
    ])
    data = per_atom(lmp)
    lmp.close()
    return data


def ks_uniform(u):
    u = np.sort(u)
    n = len(u)
    i = np.arange(1, n + 1)
    return max(np.max(i / n - u), np.max(u - (i - 1) / n))


def test_strengths_follow_the_linear_survival_law(block):
    a, b, xmin, xmax = crushing.survival_line(LAW[0], LAW[3])
    for lo, hi in ((0, 1000), (1000, 2000)):
        d = 2 * block["radius"][lo]
        x = block["sigma"][lo:hi] / crushing.sigma0_d(d, *SIZE)
        assert x.min() >= xmin and x.max() <= xmax
        # P_s linear in sigma <=> sigma_f uniform on [xmin, xmax] sigma_0,d:
        # Kolmogorov-Smirnov statistic below its 1 % critical value 1.63/sqrt(n)
        dks = ks_uniform((x - xmin) / (xmax - xmin))
        assert dks < 1.63 / math.sqrt(len(x)), dks
        # survival at sigma_0,d is a + b = 0.37 (3 binomial standard deviations)
        frac = np.mean(x > 1.0)
        assert abs(frac - 0.37) < 3 * math.sqrt(0.37 * 0.63 / len(x)), frac
    assert np.all(block["draws"] == 1)


def test_strengths_are_keyed_by_seed_and_tag(block):
    for k in (0, 17, 1500, 1999):
        d = 2 * block["radius"][k]
        ref = crushing.strength(d, 99, int(block["tag"][k]), *LAW)
        assert block["sigma"][k] == ref


def test_bad_arguments_are_named(triax_plugin):
    lmp = new_lammps()
    lmp.commands_list([f"plugin load {triax_plugin}", "units si", "atom_style sphere",
                       "region box block 0 1 0 1 0 1", "create_box 1 box"])
    for args, word in (("sigma0 -1 seed 1", "sigma0"), ("seed 1 survival 1.5", "survival"),
                       ("sigma0 1e8", "seed"), ("seed 1 every 0", "every"),
                       ("seed 1 bogus 3", "unknown keyword 'bogus'")):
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
    v0 = float(next(l for l in out.splitlines() if l.startswith("V0")).split()[1])
    n, ev, ins, vtot = map(float, next(l for l in out.splitlines() if l.startswith("END")).split()[1:])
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
