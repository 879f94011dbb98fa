"""Unit tests for demtriax.physics.sample (SI units: metres, kg/m^3)."""

import os

import numpy as np
import pytest

from demtriax.physics.psd import paper_psd, sphere_volume
from demtriax.physics.sample import (
    LooseSample,
    loose_cell_size,
    make_loose_sample,
    place_spheres,
    write_lammps_data,
)


def min_image_overlaps(pos, diam, L, tol=1e-12):
    """Brute force: pairs (i, j) whose minimum-image distance is below r_i + r_j."""
    delta = pos[:, None, :] - pos[None, :, :]
    delta -= L * np.rint(delta / L)
    dist = np.sqrt(np.sum(delta**2, axis=-1))
    reach = 0.5 * (diam[:, None] + diam[None, :])
    bad = dist < reach * (1 - tol)
    np.fill_diagonal(bad, False)
    return np.argwhere(np.triu(bad))


def cell_for(diam, solid_fraction):
    return loose_cell_size(float(np.sum(sphere_volume(diam))), solid_fraction)


# ----------------------------------------------------------------- placement
def test_no_overlaps_polydisperse_minimum_image():
    rng = np.random.default_rng(2024)
    diam = paper_psd().sample_diameters(rng, n=400)
    L = cell_for(diam, 0.30)
    pos = place_spheres(diam, L, rng)
    assert pos.shape == (400, 3)
    assert np.all(pos >= 0) and np.all(pos < L)
    assert len(min_image_overlaps(pos, diam, L)) == 0
    # The check is not vacuous: some pairs are in near contact only through
    # the periodic boundary (raw distance > L/2 on some axis).
    delta = pos[:, None, :] - pos[None, :, :]
    across = np.any(np.abs(delta) > L / 2, axis=-1)
    d_img = delta - L * np.rint(delta / L)
    gap = np.sqrt(np.sum(d_img**2, axis=-1)) - 0.5 * (diam[:, None] + diam[None, :])
    assert np.any(across & (gap < 0.2 * diam.max()))


def test_no_overlaps_monodisperse_moderately_dense():
    rng = np.random.default_rng(5)
    diam = np.full(300, 1e-4)
    L = cell_for(diam, 0.33)
    pos = place_spheres(diam, L, rng)
    assert len(min_image_overlaps(pos, diam, L)) == 0


def test_periodic_images_are_respected_in_a_tiny_cell():
    """Two spheres in a cube of 2.2 d: a placer that ignored periodic images
    would often put them in contact through the boundary."""
    d = 1e-4
    L = 2.2 * d
    for seed in range(200):
        pos = place_spheres([d, d], L, np.random.default_rng(seed))
        delta = pos[0] - pos[1]
        delta -= L * np.rint(delta / L)
        assert np.linalg.norm(delta) >= d * (1 - 1e-12), seed


def test_grid_of_three_or_more_cells_sees_neighbours_across_boundary():
    """Cell list with n_grid >= 3: contacts through the faces of the cube."""
    rng = np.random.default_rng(9)
    diam = np.full(100, 1e-4)
    L = 6e-4  # 6 grid cells per axis, solid fraction 0.24
    pos = place_spheres(diam, L, rng)
    assert len(min_image_overlaps(pos, diam, L)) == 0


def test_positions_follow_input_order():
    rng = np.random.default_rng(1)
    diam = np.array([1e-4, 5e-4, 2e-4, 4e-4] * 25)
    L = cell_for(diam, 0.25)
    pos = place_spheres(diam, L, rng)
    # overlaps would appear if rows were attached to the wrong diameters
    assert len(min_image_overlaps(pos, diam, L)) == 0


def test_placement_is_deterministic():
    diam = paper_psd().sample_diameters(np.random.default_rng(0), n=300)
    L = cell_for(diam, 0.3)
    a = place_spheres(diam, L, np.random.default_rng(77))
    b = place_spheres(diam, L, np.random.default_rng(77))
    c = place_spheres(diam, L, np.random.default_rng(78))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_too_dense_request_raises():
    diam = np.full(300, 1e-4)
    L = cell_for(diam, 0.55)  # beyond the RSA jamming limit (~0.38)
    with pytest.raises(ValueError) as err:
        place_spheres(diam, L, np.random.default_rng(3), max_attempts_per_sphere=200)
    msg = str(err.value)
    assert "could not place sphere" in msg
    assert "solid fraction reached" in msg
    assert "larger cell_size or a lower" in msg


def test_place_spheres_argument_errors():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="at least 2\\*d_max"):
        place_spheres([1e-3], 1.5e-3, rng)
    with pytest.raises(ValueError, match="cell_size must be > 0"):
        place_spheres([1e-4], 0.0, rng)
    with pytest.raises(ValueError, match="diameters must be finite and > 0"):
        place_spheres([1e-4, -1e-4], 1e-3, rng)
    with pytest.raises(ValueError, match="numpy.random.Generator"):
        place_spheres([1e-4], 1e-3, 7)


# ---------------------------------------------------------- loose samples
def test_make_loose_sample_by_count():
    s = make_loose_sample(paper_psd(), np.random.default_rng(4), n_particles=2500)
    assert isinstance(s, LooseSample)
    assert s.n == 2500 and s.positions.shape == (2500, 3)
    assert s.solid_volume == pytest.approx(float(np.sum(sphere_volume(s.diameters))), rel=1e-12)
    assert s.solid_fraction == pytest.approx(0.30, rel=1e-12)
    assert s.cell_size >= 4 * 1e-3


def test_make_loose_sample_by_dense_cell_size():
    psd = paper_psd().truncated(0.2e-3, 0.5e-3)
    L_dense = 2.5e-3
    s = make_loose_sample(psd, np.random.default_rng(8), cell_size=L_dense,
                          loose_solid_fraction=0.25, dense_porosity_guess=0.4)
    target = L_dense**3 * 0.6
    v = sphere_volume(s.diameters)
    assert s.solid_volume >= target and s.solid_volume - v[-1] < target
    assert s.solid_fraction == pytest.approx(0.25, rel=1e-12)
    assert len(min_image_overlaps(s.positions, s.diameters, s.cell_size)) == 0


def test_make_loose_sample_is_deterministic():
    psd = paper_psd().truncated(0.2e-3, 0.5e-3)
    a = make_loose_sample(psd, np.random.default_rng(10), n_particles=300)
    b = make_loose_sample(psd, np.random.default_rng(10), n_particles=300)
    np.testing.assert_array_equal(a.diameters, b.diameters)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_make_loose_sample_errors():
    psd = paper_psd()
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="exactly one of n_particles or cell_size"):
        make_loose_sample(psd, rng)
    with pytest.raises(ValueError, match="exactly one of n_particles or cell_size"):
        make_loose_sample(psd, rng, n_particles=10, cell_size=1e-2)
    with pytest.raises(ValueError, match="at least 4\\*d_max"):
        make_loose_sample(psd, rng, n_particles=10)
    with pytest.raises(ValueError, match="loose_solid_fraction must be in"):
        make_loose_sample(psd, rng, n_particles=100, loose_solid_fraction=1.2)
    with pytest.raises(ValueError, match="dense_porosity_guess must be in"):
        make_loose_sample(psd, rng, cell_size=1e-2, dense_porosity_guess=0.0)


# ------------------------------------------------------------ data file
def parse_lammps_data(path):
    """Minimal independent reader for the file written by write_lammps_data."""
    with open(path) as fh:
        lines = [ln.rstrip("\n") for ln in fh]
    header = {}
    atoms = []
    in_atoms = False
    for ln in lines[1:]:
        if not ln.strip():
            continue
        if ln.startswith("Atoms"):
            in_atoms = True
            header["atoms_style"] = ln.split("#")[1].strip()
            continue
        f = ln.split()
        if in_atoms:
            atoms.append(f)
        elif f[-1] == "atoms":
            header["n_atoms"] = int(f[0])
        elif f[-2:] == ["atom", "types"]:
            header["n_types"] = int(f[0])
        elif f[-1] in ("xhi", "yhi", "zhi"):
            header[f[-2]] = (float(f[0]), float(f[1]))
    return header, atoms


def test_data_file_round_trip(tmp_path):
    s = make_loose_sample(paper_psd().truncated(0.2e-3, 0.5e-3), np.random.default_rng(12),
                          n_particles=400)
    path = tmp_path / "sub" / "loose.data"
    write_lammps_data(path, s, density=2675.0)
    header, atoms = parse_lammps_data(path)
    assert header["n_atoms"] == 400 and header["n_types"] == 1
    assert header["atoms_style"] == "sphere"
    for lo in ("xlo", "ylo", "zlo"):
        assert header[lo] == (0.0, s.cell_size)
    assert len(atoms) == 400
    ids = np.array([int(a[0]) for a in atoms])
    np.testing.assert_array_equal(ids, np.arange(1, 401))
    assert {a[1] for a in atoms} == {"1"}
    vals = np.array([[float(v) for v in a[2:]] for a in atoms])
    np.testing.assert_array_equal(vals[:, 0], s.diameters)  # exact: full precision
    np.testing.assert_array_equal(vals[:, 1], 2675.0)
    np.testing.assert_array_equal(vals[:, 2:], s.positions)
    # no temporary file left behind
    assert sorted(os.listdir(path.parent)) == ["loose.data"]


def test_data_file_overwrite_and_bad_density(tmp_path):
    s = LooseSample(diameters=np.array([1e-4, 2e-4]),
                    positions=np.array([[1e-4, 1e-4, 1e-4], [5e-4, 5e-4, 5e-4]]),
                    cell_size=1e-3, solid_volume=float(np.sum(sphere_volume([1e-4, 2e-4]))))
    path = tmp_path / "a.data"
    path.write_text("old")
    write_lammps_data(path, s, density=2500)
    header, atoms = parse_lammps_data(path)
    assert header["n_atoms"] == 2 and float(atoms[1][3]) == 2500.0
    bad = tmp_path / "b.data"
    with pytest.raises(ValueError, match="density must be > 0"):
        write_lammps_data(bad, s, density=0.0)
    assert not bad.exists()
    assert sorted(os.listdir(tmp_path)) == ["a.data"]


def test_data_file_rejects_mismatched_positions(tmp_path):
    s = LooseSample(diameters=np.array([1e-4, 2e-4]), positions=np.zeros((3, 3)),
                    cell_size=1e-3, solid_volume=1e-12)
    with pytest.raises(ValueError, match=r"positions must have shape \(2, 3\)"):
        write_lammps_data(tmp_path / "c.data", s, density=2675)
