"""Contact histograms (demtriax.physics.distributions): the bins, the normals' density and the
reading of LAMMPS dumps, against cases with known answers."""
import numpy as np
import pytest

from demtriax.physics import distributions as dist


def test_isotropic_normals_have_unit_density_and_no_fabric():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(400_000, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    e = dist.normal_density(dist.normal_counts(v))
    np.testing.assert_allclose(e, 1.0, atol=0.03)
    assert dist.fabric_deviator(v) < 0.005
    # all normals along the axis: the first bin only, and the largest fabric deviator
    axial = np.tile([0.0, 0.0, -1.0], (10, 1))
    counts = dist.normal_counts(axial)
    assert counts[0] == 10 and counts[1:].sum() == 0
    assert dist.fabric_deviator(axial) == pytest.approx(1.0)


def test_overlap_bins_keep_what_falls_outside():
    counts, below, above = dist.overlap_counts([1e-8, 1e-3, 1e-3, 0.5, 1.0, 2.0])
    assert (below, above) == (1, 2) and counts.sum() == 3
    assert counts[np.searchsorted(dist.OVERLAP_EDGES, 1e-3, side="right") - 1] == 2


def test_contact_normals_take_the_minimum_image():
    box = np.array([[0.0, 1.0], [0.0, 2.0], [-1.0, 1.0]])
    x1 = np.array([[0.95, 1.0, 0.0], [0.5, 0.1, 0.9]])
    x2 = np.array([[0.05, 1.0, 0.0], [0.5, 1.9, -0.9]])
    n = dist.contact_normals(x1, x2, box)
    np.testing.assert_allclose(n[0], [1.0, 0.0, 0.0])          # across x, not back through the cell
    np.testing.assert_allclose(n[1], np.array([0.0, -0.2, 0.2]) / np.hypot(0.2, 0.2))


def write_dump(path, step, names, rows, box="pp pp pp", kind="ATOMS"):
    lines = ["ITEM: TIMESTEP", str(step), f"ITEM: NUMBER OF {kind}", str(len(rows)),
             f"ITEM: BOX BOUNDS {box}", "0 1", "0 1", "0 1", f"ITEM: {kind} " + " ".join(names)]
    lines += [" ".join(str(v) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")


def test_from_dumps_and_its_errors(tmp_path):
    p, c = tmp_path / "particles.dump", tmp_path / "contacts.dump"
    write_dump(p, 40, ["id", "type", "radius", "x", "y", "z"],
               [[2, 1, 0.1, 0.5, 0.5, 0.95], [1, 1, 0.1, 0.5, 0.5, 0.14]])
    write_dump(c, 40, ["index", "atom1", "atom2", "overlap"], [[1, 1, 2, 0.01]], kind="ENTRIES")
    h = dist.from_dumps(p, c)
    assert h["step"] == 40 and h["n_contacts"] == 1 and h["radius_mean"] == pytest.approx(0.1)
    assert h["normal_counts"][0] == 1                          # along z, through the boundary
    assert h["overlap_counts"].sum() == 1
    write_dump(c, 41, ["index", "atom1", "atom2", "overlap"], [[1, 1, 2, 0.01]], kind="ENTRIES")
    with pytest.raises(ValueError, match="different time steps"):
        dist.from_dumps(p, c)
    write_dump(c, 40, ["index", "atom1", "atom2", "overlap"], [[1, 1, 7, 0.01]], kind="ENTRIES")
    with pytest.raises(ValueError, match="names an atom that"):
        dist.from_dumps(p, c)
    write_dump(c, 40, ["index", "atom1", "atom2"], [[1, 1, 2]], kind="ENTRIES")
    with pytest.raises(ValueError, match="no column.*overlap"):
        dist.from_dumps(p, c)
    write_dump(p, 40, ["id", "radius", "x", "y", "z"], [[1, 0.1, 0, 0, 0]], box="xy xz yz pp pp pp")
    with pytest.raises(ValueError, match="triclinic"):
        dist.read_dump(p)
    p.write_text("not a dump\n")
    with pytest.raises(ValueError, match="not a LAMMPS text dump"):
        dist.read_dump(p)


def test_dump_targets_and_snapshots(tmp_path):
    sh = {"distribution_strains": None, "final_strain": 0.25, "dump_strains": [0.1, 0.0]}
    assert dist.dump_targets(sh) == ([0.0, 0.1, 0.25], [0.0, 0.25])
    assert dist.dump_targets({**sh, "distribution_strains": []}) == ([0.0, 0.1], [])
    for eps in ("0.000000", "0.100214", "0.250000"):
        (tmp_path / f"particles_{eps}.dump").write_text("")
        (tmp_path / f"contacts_{eps}.dump").write_text("")
    snaps = dist.snapshots(tmp_path, [0.0, 0.1, 0.25])
    assert {t: s[0] for t, s in snaps.items()} == {0.0: 0.0, 0.1: 0.100214, 0.25: 0.25}
    # a run that stopped early (at critical state) has the first ones only
    assert list(dist.snapshots(tmp_path, [0.0, 0.1, 0.25, 0.3])) == [0.0, 0.1, 0.25]
    with pytest.raises(ValueError, match="3 dumps for 2 dump strains"):
        dist.snapshots(tmp_path, [0.0, 0.1])
    (tmp_path / "contacts_0.250000.dump").unlink()
    with pytest.raises(FileNotFoundError, match="contacts of particles_0.250000.dump"):
        dist.snapshots(tmp_path, [0.0, 0.1, 0.25])
