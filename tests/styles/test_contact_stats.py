"""Tests of `compute ID group contact/stats` (lammps_styles/compute_contact_stats.cpp).

Every value of the compute's 14-vector is checked against an independent
numpy evaluation from positions and radii (minimum image), the coordination
statistics against the per-atom counts of stock `compute contact/atom`, the
fabric against stock `compute fabric ... radius contact`, a hand-made scene
against values worked out by hand, and a 2-rank run against a 1-rank run, also with
newton off and with `comm_modify reduce/multi` (the half list's two ways of storing a
contact with a ghost).
"""
import re

import numpy as np
import pytest
from lammps import LMP_STYLE_ATOM, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, LMP_TYPE_VECTOR, lammps

from lammps_run import run_lmp

NVALUES = 14
# 0-based positions in the compute's vector
Z, ZM, PHI_D, OVL_MEAN, OVL_MAX, RATTLERS, NCONTACT, NPART = range(8)
PHI = slice(8, 14)    # xx yy zz xy xz yz

BOX = 0.006       # edge of the periodic cubic box [m]
SKIN = 1.0e-4     # neighbour skin [m] (the si default, 1 mm, is a particle diameter)


# ---------------------------------------------------------------- scenes

def box_commands(plugin, length=BOX, young=7.0e10):
    """Periodic cube of granular spheres with an undamped Hertz-Mindlin pair style.

    `damping none` is rejected by pair granular ("Must specify damping granular
    model"); `damping velocity` with the normal damping coefficient 0 (the second
    hertz/material parameter) has no damping.
    """
    return [
        f"plugin load {plugin}",
        "units si",
        "atom_style sphere",
        "boundary p p p",
        "comm_modify vel yes",
        f"neighbor {SKIN} bin",
        f"region box block 0 {length} 0 {length} 0 {length}",
        "create_box 1 box",
        "pair_style granular",
        f"pair_coeff * * hertz/material {young} 0.0 0.2 "
        "tangential mindlin/force NULL 0.0 0.25 damping velocity",
    ]


def random_sphere_commands(n=150, seed=4321, length=BOX):
    """n spheres at random centres (numpy, fixed seed), diameters 0.8-1.2 mm by atom id.

    The centres are placed one by one with `create_atoms single`, because the
    atoms of `create_atoms random` depend on the processor grid in this LAMMPS.
    With ~37% solid fraction (n = 150) there are many overlaps, some deep, and
    a few particles with zero or one contact.
    """
    centres = np.random.default_rng(seed).uniform(0.0, length, size=(n, 3))
    return [f"create_atoms 1 single {cx:.17g} {cy:.17g} {cz:.17g} units box" for cx, cy, cz in centres] + [
        "variable d atom 0.0008+0.0004*((id*7919)%101)/100",
        "set group all diameter v_d",
        "set group all density 2500",
    ]


def new_lammps():
    return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


@pytest.fixture
def lmp():
    inst = new_lammps()
    yield inst
    inst.close()


def global_vector(lmp, cid):
    return np.array(lmp.numpy.extract_compute(cid, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR), copy=True)


def global_scalar(lmp, cid):
    return float(lmp.numpy.extract_compute(cid, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))


def peratom_vector(lmp, cid):
    nlocal = lmp.extract_global("nlocal")
    vec = lmp.numpy.extract_compute(cid, LMP_STYLE_ATOM, LMP_TYPE_VECTOR)
    return np.array(vec[:nlocal], copy=True)


def local_atoms(lmp):
    """ids, positions and radii of the owned atoms (all atoms on one rank)."""
    nlocal = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:nlocal], copy=True)
    x = np.array(lmp.numpy.extract_atom("x")[:nlocal], copy=True)
    radius = np.array(lmp.numpy.extract_atom("radius")[:nlocal], copy=True)
    return ids, x, radius


# ------------------------------------------------------- numpy reference

def reference_stats(x, radius, length, in_group=None):
    """The compute's 14 values from positions and radii, minimum image in a cube."""
    if in_group is not None:
        x, radius = x[in_group], radius[in_group]
    n = len(radius)
    d = x[:, None, :] - x[None, :, :]
    d -= length * np.round(d / length)
    dist = np.linalg.norm(d, axis=2)
    overlap = radius[:, None] + radius[None, :] - dist
    np.fill_diagonal(overlap, -np.inf)
    contact = overlap > 0.0

    counts = contact.sum(axis=1)
    iu = np.triu(contact, k=1)
    ncontact = int(iu.sum())
    n0, n1 = int((counts == 0).sum()), int((counts == 1).sum())
    normals = d[iu] / dist[iu][:, None]
    phi = normals.T @ normals / ncontact
    eig = np.linalg.eigvalsh(phi)
    rmean = radius.mean()

    out = np.zeros(NVALUES)
    out[Z] = 2 * ncontact / n
    out[ZM] = (2 * ncontact - n1) / (n - n0 - n1)
    out[PHI_D] = eig[-1] - eig[0]
    out[OVL_MEAN] = overlap[iu].mean() / rmean
    out[OVL_MAX] = overlap[iu].max() / rmean
    out[RATTLERS] = (n0 + n1) / n
    out[NCONTACT] = ncontact
    out[NPART] = n
    out[PHI] = phi[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]
    return out


def assert_stats_close(got, want, rtol=1e-10, atol=1e-12):
    names = ["Z", "Z_m", "phi_d", "mean overlap/R", "max overlap/R", "rattler fraction",
             "C", "N", "phi_xx", "phi_yy", "phi_zz", "phi_xy", "phi_xz", "phi_yz"]
    bad = [f"{names[k]}: got {got[k]!r}, want {want[k]!r}"
           for k in range(NVALUES) if not np.isclose(got[k], want[k], rtol=rtol, atol=atol)]
    assert not bad, "; ".join(bad)


# ------------------------------------------------------------------ tests

def test_matches_numpy_reference(lmp, triax_plugin):
    lmp.commands_list(box_commands(triax_plugin) + random_sphere_commands() +
                      ["compute s all contact/stats", "run 0"])
    got = global_vector(lmp, "s")
    _, x, radius = local_atoms(lmp)
    want = reference_stats(x, radius, BOX)

    # the scene exercises every branch: contacts, deep overlaps, rattlers
    assert want[NCONTACT] > 100 and 0.0 < want[RATTLERS] < 0.5
    assert got.shape == (NVALUES,)
    assert_stats_close(got, want)
    assert got[NCONTACT] == want[NCONTACT] and got[NPART] == 150
    assert np.isclose(got[PHI][:3].sum(), 1.0, rtol=1e-12)


LAYOUTS = {
    # newton off: a contact with a ghost is stored from both sides (weight 1/2)
    "newton off": [("boundary p p p", "boundary p p p\nnewton off")],
    # two size collections with their own ghost cutoffs (reduce/multi: half lists only)
    "reduce/multi": [("comm_modify vel yes\n", ""),
                     (f"neighbor {SKIN} bin", f"neighbor {SKIN} multi\n"
                      "neigh_modify collection/interval 2 0.001 0.0013\n"
                      "comm_modify mode multi reduce/multi vel yes")],
}


def layout_commands(commands, layout):
    text = "\n".join(commands)
    for old, new in LAYOUTS[layout]:
        assert old in text
        text = text.replace(old, new)
    return text.split("\n")


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_matches_numpy_reference_in_every_communication_layout(lmp, triax_plugin, layout):
    lmp.commands_list(layout_commands(box_commands(triax_plugin), layout) +
                      random_sphere_commands(seed=1357) + ["compute s all contact/stats", "run 0"])
    got = global_vector(lmp, "s")
    _, x, radius = local_atoms(lmp)
    want = reference_stats(x, radius, BOX)
    assert want[NCONTACT] > 100 and 0.0 < want[RATTLERS] < 0.5
    assert_stats_close(got, want)


def test_coordination_matches_stock_contact_atom(lmp, triax_plugin):
    lmp.commands_list(box_commands(triax_plugin) + random_sphere_commands(seed=777) +
                      ["compute s all contact/stats", "compute c all contact/atom", "run 0"])
    got = global_vector(lmp, "s")
    counts = peratom_vector(lmp, "c")
    n, twoc = len(counts), counts.sum()
    n0, n1 = np.count_nonzero(counts == 0), np.count_nonzero(counts == 1)

    assert n0 > 0 and n1 > 0
    assert got[NPART] == n
    assert got[NCONTACT] == twoc / 2
    assert np.isclose(got[Z], twoc / n, rtol=1e-14)
    assert np.isclose(got[ZM], (twoc - n1) / (n - n0 - n1), rtol=1e-14)
    assert np.isclose(got[RATTLERS], (n0 + n1) / n, rtol=1e-14)


def test_fabric_matches_stock_compute_fabric(lmp, triax_plugin):
    # `radius` cutoff = geometric contact; the `type` cutoff of pair granular is
    # the largest radius sum and would count gaps between small spheres
    lmp.commands_list(box_commands(triax_plugin) + random_sphere_commands(seed=99) +
                      ["compute s all contact/stats", "compute f all fabric radius contact",
                       "run 0"])
    got = global_vector(lmp, "s")
    deviator = global_vector(lmp, "f")        # (15/2)(phi - I/3): xx yy zz xy xz yz
    nc_stock = global_scalar(lmp, "f")

    phi = 2.0 / 15.0 * deviator + np.array([1, 1, 1, 0, 0, 0]) / 3.0
    c = np.linalg.eigvalsh(np.array([[deviator[0], deviator[3], deviator[4]],
                                     [deviator[3], deviator[1], deviator[5]],
                                     [deviator[4], deviator[5], deviator[2]]]))
    assert got[NCONTACT] == nc_stock
    np.testing.assert_allclose(got[PHI], phi, rtol=1e-10, atol=1e-13)
    assert np.isclose(got[PHI_D], 2.0 / 15.0 * (c[-1] - c[0]), rtol=1e-10)
    assert got[PHI_D] > 0.01    # a random packing of 150 is measurably anisotropic


def test_group_restricts_both_particles(lmp, triax_plugin):
    lmp.commands_list(box_commands(triax_plugin) + random_sphere_commands(seed=2468) + [
        "group sub id <= 75",
        "compute s sub contact/stats",
        "compute c sub contact/atom sub",           # counts only partners in sub
        "compute f sub fabric radius contact",
        "run 0",
    ])
    got = global_vector(lmp, "s")
    ids, x, radius = local_atoms(lmp)
    in_sub = ids <= 75
    assert_stats_close(got, reference_stats(x, radius, BOX, in_group=in_sub))
    assert got[NPART] == 75

    counts = peratom_vector(lmp, "c")[in_sub]
    assert got[NCONTACT] == counts.sum() / 2 == global_scalar(lmp, "f")
    assert np.isclose(got[RATTLERS], np.count_nonzero(counts <= 1) / 75, rtol=1e-14)

    lmp.commands_list(["compute sall all contact/stats", "run 0"])
    assert global_vector(lmp, "sall")[NCONTACT] > got[NCONTACT]


def test_hand_made_scene(lmp, triax_plugin):
    """Six spheres in a 10 mm box, values worked out by hand.

    A-B-C: chain along x with overlaps 0.1 and 0.05 mm; D: isolated, radius 1 mm;
    E-F: contact along y through the periodic boundary, overlap 0.3 mm.
    """
    mm = 1.0e-3
    centres = [(2.0, 5.0, 5.0), (2.9, 5.0, 5.0), (3.85, 5.0, 5.0),
               (7.0, 7.0, 7.0), (5.0, 0.4, 2.0), (5.0, 9.7, 2.0)]
    cmds = box_commands(triax_plugin, length=10 * mm)
    cmds += [f"create_atoms 1 single {cx * mm} {cy * mm} {cz * mm} units box"
             for cx, cy, cz in centres]
    cmds += ["set group all diameter 0.001", "set atom 4 diameter 0.002",
             "set group all density 2500", "compute s all contact/stats", "run 0"]
    lmp.commands_list(cmds)
    got = global_vector(lmp, "s")

    rmean = (5 * 0.5 + 1.0) / 6    # mm
    want = np.zeros(NVALUES)
    want[NCONTACT], want[NPART] = 3, 6
    want[Z] = 2 * 3 / 6
    want[ZM] = (6 - 4) / (6 - 1 - 4)            # N0 = 1 (D), N1 = 4 (A, C, E, F)
    want[PHI] = [2 / 3, 1 / 3, 0, 0, 0, 0]
    want[PHI_D] = 2 / 3
    want[OVL_MEAN] = (0.1 + 0.05 + 0.3) / 3 / rmean
    want[OVL_MAX] = 0.3 / rmean
    want[RATTLERS] = 5 / 6
    assert_stats_close(got, want)


def test_single_oblique_chain_degenerate_fabric(lmp, triax_plugin):
    """All normals along (1,2,2)/3: phi = n n, eigenvalues 1, 0, 0 (double root)."""
    mm = 1.0e-3
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    cmds = box_commands(triax_plugin, length=10 * mm)
    cmds += [f"create_atoms 1 single {p[0]:.17g} {p[1]:.17g} {p[2]:.17g} units box"
             for p in (np.array([3.0, 3.0, 3.0]) * mm + k * 0.9 * mm * n for k in range(3))]
    cmds += ["set group all diameter 0.001", "set group all density 2500",
             "compute s all contact/stats", "run 0"]
    lmp.commands_list(cmds)
    got = global_vector(lmp, "s")
    assert got[NCONTACT] == 2
    np.testing.assert_allclose(got[PHI], np.outer(n, n)[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]],
                               atol=1e-12)
    assert np.isclose(got[PHI_D], 1.0, atol=1e-9)
    assert np.isclose(got[OVL_MEAN], 0.2, rtol=1e-9) and np.isclose(got[OVL_MAX], 0.2, rtol=1e-9)
    # the two end spheres have one contact each: N0 = 0, N1 = 2
    assert np.isclose(got[Z], 4 / 3) and np.isclose(got[ZM], (4 - 2) / (3 - 2))
    assert np.isclose(got[RATTLERS], 2 / 3)


def test_touching_is_not_a_contact(lmp, triax_plugin):
    """Overlap must be > 0: an exactly touching pair (binary-exact numbers) does
    not count, while stock contact/atom counts distance <= r_i + r_j."""
    r = 2.0 ** -11                   # 0.488 mm; centres 2r apart touch exactly
    centres = [(4 * r, 8 * r, 8 * r), (6 * r, 8 * r, 8 * r),          # touching
               (12 * r, 8 * r, 8 * r), (13.5 * r, 8 * r, 8 * r)]      # overlap r/2
    cmds = box_commands(triax_plugin, length=32 * r)
    cmds += [f"create_atoms 1 single {cx:.17g} {cy:.17g} {cz:.17g} units box"
             for cx, cy, cz in centres]
    cmds += [f"set group all diameter {2 * r:.17g}", "set group all density 2500",
             "compute s all contact/stats", "compute c all contact/atom", "run 0"]
    lmp.commands_list(cmds)
    got = global_vector(lmp, "s")
    assert got[NCONTACT] == 1 and got[NPART] == 4
    assert np.isclose(got[OVL_MAX], 0.5) and np.isclose(got[RATTLERS], 1.0)
    assert peratom_vector(lmp, "c").sum() == 4    # stock: both pairs


def test_no_contacts(lmp, triax_plugin):
    cmds = box_commands(triax_plugin) + random_sphere_commands(n=20, seed=5)
    cmds += ["set group all diameter 1.0e-5", "compute s all contact/stats", "run 0"]
    lmp.commands_list(cmds)
    got = global_vector(lmp, "s")
    want = np.zeros(NVALUES)
    want[NPART], want[RATTLERS] = 20, 1.0
    np.testing.assert_array_equal(got, want)


def test_follows_particles_during_a_run(lmp, triax_plugin):
    """Evaluated by thermo on its output steps while the list is rebuilt, it
    still matches the final positions."""
    cmds = box_commands(triax_plugin, young=1.0e4) + random_sphere_commands(seed=13579)
    cmds += [
        "compute s all contact/stats",
        "compute disp all displace/atom",
        "compute dmax all reduce max c_disp[4]",
        "fix nve all nve/sphere",
        "timestep 1.0e-5",
        "thermo 100",
        "thermo_style custom step c_s[1] c_s[3]",
        "run 0",
    ]
    lmp.commands_list(cmds)
    before = global_vector(lmp, "s")
    lmp.command("run 300")
    after = global_vector(lmp, "s")
    _, x, radius = local_atoms(lmp)

    assert global_scalar(lmp, "dmax") > 2 * SKIN    # neighbour lists were rebuilt
    assert not np.allclose(after, before)
    assert_stats_close(after, reference_stats(x, radius, BOX))


@pytest.mark.parametrize("layout", [None, *sorted(LAYOUTS)])
def test_two_ranks_match_one(lmp, triax_plugin, tmp_path, layout):
    """On 2 ranks a contact straddles the ranks' boundary: sent back to its owner (newton
    on, also with reduce/multi) or met from both sides (newton off)."""
    cmds = box_commands(triax_plugin) + random_sphere_commands(n=250, seed=8642)
    cmds += ["compute s all contact/stats", "run 0"]
    lmp.commands_list(cmds)
    one_rank = global_vector(lmp, "s")

    values = " ".join(f"$(c_s[{k}])" for k in range(1, NVALUES + 1))
    script = tmp_path / "in.contact_stats"
    two_cmds = layout_commands(cmds, layout) if layout else cmds
    script.write_text("\n".join(["processors 2 1 1"] + two_cmds + [f'print "STATS {values}"'])
                      + "\n")
    out = run_lmp(script, nprocs=2, cwd=tmp_path)

    assert "2 by 1 by 1 MPI processor grid" in out
    lines = [ln for ln in out.splitlines() if ln.startswith("STATS ")]
    assert len(lines) == 1, out[-2000:]
    two_ranks = np.array([float(v) for v in lines[0].split()[1:]])
    assert two_ranks[NCONTACT] == one_rank[NCONTACT] and two_ranks[NPART] == 250
    assert_stats_close(two_ranks, one_rank, rtol=1e-12)


@pytest.mark.parametrize("setup, command, message", [
    ("sphere", "compute s all contact/stats extra", "unexpected argument 'extra'"),
    ("atomic", "compute s all contact/stats", "requires atom style sphere"),
    ("nopair", "compute s all contact/stats", "requires a pair style"),
])
def test_errors(lmp, triax_plugin, setup, command, message):
    cmds = box_commands(triax_plugin)
    if setup == "atomic":
        cmds = [c.replace("atom_style sphere", "atom_style atomic") for c in cmds]
        cmds = cmds[: cmds.index("pair_style granular")]
    elif setup == "nopair":
        cmds = cmds[: cmds.index("pair_style granular")]
    lmp.commands_list(cmds + random_sphere_commands(n=10)[:1])
    with pytest.raises(Exception, match=re.escape(message)):
        lmp.command(command)
        lmp.command("run 0")


# ---------------------------------------------------------------- helpers

