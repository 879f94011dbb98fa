"""Particle and contact dumps at chosen strains (shear.dump_strains): LAMMPS dump files that
OVITO reads, with every particle and every touching pair, consistent with each other; and
the contact histograms at the distribution strains (shear.distribution_strains), counted
from dumps that are deleted unless asked for."""
import numpy as np
import pytest
import xarray as xr

from demtriax.physics import distributions

import tiny_study as tiny

RUN = "cv-smooth-G1e8"
CONFIG = tiny.config(
    "dumps", 4, {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]}},
    shear={"final_strain": 0.004, "output_strain": 0.001, "dump_strains": [0.0, 0.0025],
           "distribution_strains": [0.0025, 0.004]})


def read_dump(path):
    """(timestep, box lengths, column names, rows) of a one-snapshot LAMMPS text dump."""
    lines = path.read_text().splitlines()
    assert lines[0] == "ITEM: TIMESTEP"
    step = int(lines[1])
    i = lines.index(next(line for line in lines if line.startswith("ITEM: BOX BOUNDS")))
    box = np.array([[float(v) for v in lines[i + k].split()[:2]] for k in (1, 2, 3)])
    header = next(k for k, line in enumerate(lines) if line.startswith(("ITEM: ATOMS",
                                                                         "ITEM: ENTRIES")))
    cols = lines[header].split()[2:]
    rows = np.array([[float(v) for v in line.split()] for line in lines[header + 1:]])
    return step, box[:, 1] - box[:, 0], cols, rows


@pytest.mark.parametrize("neighbor", ["bin", "multi"])
def test_dumps_at_the_chosen_strains(tmp_path, neighbor):
    """With neighbor multi the ghosts of each size collection reach only as far as its
    contacts (reduce/multi): the dumps and the series still see every contact."""
    work = tiny.study_dir(tmp_path, {**CONFIG, "lammps": {**CONFIG.get("lammps", {}),
                                                          "neighbor": neighbor}})
    tiny.snakemake(work, "--cores", "1", f"results/dumps/runs/{RUN}/r0.nc")
    folder = work / "results" / "dumps" / "runs" / RUN / "r0.dumps"
    log = (work / "results" / "dumps" / "logs" / "r0" / f"{RUN}.log").read_text()
    assert ("comm_modify mode multi reduce/multi vel yes\n" in log) == (neighbor == "multi")
    check_distributions(work / "results" / "dumps" / "runs" / RUN / "r0.nc", folder)
    names = sorted(p.name for p in folder.iterdir())
    # the first output at or past each strain: the start, and the output at 0.003 (the
    # first step past it)
    strains = sorted({n.split("_")[1][:-5] for n in names})
    assert names == sorted(f"{kind}_{e}.dump" for kind in ("contacts", "particles")
                           for e in strains), names
    assert float(strains[0]) == 0.0 and 0.003 <= float(strains[1]) < 0.0031, strains
    assert not (work / "results" / "dumps" / "runs" / RUN / "r0.work").exists()
    for eps in strains:
        step, side, cols, atoms = read_dump(folder / f"particles_{eps}.dump")
        assert cols == "id type radius x y z vx vy vz fx fy fz omegax omegay omegaz".split()
        assert atoms.shape == (180, 15) and np.all(atoms[:, 2] > 0)
        cstep, _, ccols, pairs = read_dump(folder / f"contacts_{eps}.dump")
        assert cstep == step
        assert ccols == "index atom1 atom2 overlap fn ft ftx fty ftz".split()
        assert len(pairs) > 200 and np.all(pairs[:, 3] > 0) and np.all(pairs[:, 4] > 0)
        # every contact's overlap from the particle dump's positions (10 significant
        # digits); across the periodic boundary the step used its ghost images from before
        # the step's box change (fix triax), which moves them by rate x dt x L at most
        by_id = {int(a[0]): a for a in atoms}
        inside = across = 0
        for row in pairs:
            a, b = by_id[int(row[1])], by_id[int(row[2])]
            d = a[3:6] - b[3:6]
            wrapped = np.any(np.abs(d) > side / 2)
            d -= side * np.round(d / side)
            err = abs(row[3] - (a[2] + b[2] - np.linalg.norm(d)))
            assert err < (1e-3 if wrapped else 1e-8) * a[2], (row, err, wrapped)
            across += wrapped
            inside += not wrapped
        assert inside > 100 and across > 10
        if eps == strains[1]:    # sheared with friction: tangential forces, at most mu F_n
            # (F_t is the step's, capped with the step's F_n; F_n is recomputed at the
            # positions after the step, lower where a contact unloads)
            assert np.any(pairs[:, 5] > 0)
            ratio = pairs[:, 5] / (0.25 * pairs[:, 4])
            assert np.quantile(ratio, 0.5) < 0.95 and np.quantile(ratio, 0.95) < 1.02


def check_distributions(run_nc, folder):
    """The histograms at 0.0025 (whose dumps are kept) and at 0.004 (the end: counted, then
    its dumps deleted), against the kept dumps and against the run's own series."""
    with xr.open_dataset(run_nc) as ds:
        ds = ds.load()
    assert list(ds["dist_strain"].values) == [0.0025, 0.004]
    reached = ds["dist_strain_reached"].values
    assert 0.003 <= reached[0] < 0.0031 and 0.004 <= reached[1] < 0.0041, reached
    # the dumps of 0.004 are gone; those of 0.0025 are the ones counted
    kept = sorted(p.name for p in folder.glob("particles_*.dump"))
    assert len(kept) == 2 and abs(float(kept[1][10:-5]) - reached[0]) < 1e-6, kept
    particles, contacts = folder / kept[1], folder / ("contacts_" + kept[1][10:])
    h = distributions.from_dumps(particles, contacts)
    at = ds.sel(dist_strain=0.0025)
    np.testing.assert_array_equal(at["overlap_count"].values, h["overlap_counts"])
    np.testing.assert_array_equal(at["normal_count"].values, h["normal_counts"])
    for k in (0, 1):   # every contact is in a bin or counted apart
        row = ds.isel(dist_strain=k)
        assert (row["overlap_count"].sum() + row["overlap_count_below"]
                + row["overlap_count_above"]) == row["dist_n_contacts"] > 200
        assert row["normal_count"].sum() == row["dist_n_contacts"]
    # the same contacts as the series' contact statistics at that output: their number,
    # their mean overlap / mean radius, and the fabric of the normals (minimum image)
    i = int(np.flatnonzero(ds["axial_strain"].values == reached[0])[0])
    assert ds["step"].values[i] == h["step"]
    # (a pair across the periodic boundary that barely touches can touch in one direction
    # only: its ghost image is from before the step's box change, so the series' ordered-pair
    # count may be half an integer off)
    assert abs(ds["n_contacts"].values[i] - h["n_contacts"]) <= max(1, 0.005 * h["n_contacts"])
    p, box = distributions.read_dump(particles)
    c, _ = distributions.read_dump(contacts)
    assert abs(c["overlap"].mean() / p["radius"].mean() / ds["overlap_mean"].values[i] - 1) < 2e-3
    xyz = {int(a): v for a, v in zip(p["id"], np.column_stack([p["x"], p["y"], p["z"]]))}
    normals = distributions.contact_normals(np.array([xyz[int(a)] for a in c["atom1"]]),
                                            np.array([xyz[int(a)] for a in c["atom2"]]), box)
    assert abs(distributions.fabric_deviator(normals) - ds["fabric_dev"].values[i]) < 2e-3
