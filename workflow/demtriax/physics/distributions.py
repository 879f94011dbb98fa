"""Distributions over the contacts at chosen strains: overlaps and contact normals.

A run writes its particles and contacts as LAMMPS text dumps (workflow/lammps/dump.lmp) at
the first output at or past every strain of `shear.dump_strains` and
`shear.distribution_strains`; from the dumps at the distribution strains the runner counts

- the overlaps δ/R̄ (R̄ the mean radius of all particles, as the series' `overlap_mean`)
  into log-spaced bins, `OVERLAP_EDGES` (the counts outside them are kept apart);
- the contact normals' angle θ from the axial (z) direction into 5° bins of 0-90°,
  `NORMAL_EDGES_DEG` (a normal and its opposite are the same contact).

The density of normals in a bin, per unit solid angle and relative to an isotropic
packing's, is E(θ) = count / (C·(cos θ_lo − cos θ_hi)) for C contacts (`normal_density`):
1 everywhere when the normals are isotropic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

# δ/R̄ from 1e-7 to 1, five bins per decade
OVERLAP_EDGES = 10.0 ** np.linspace(-7.0, 0.0, 36)
NORMAL_EDGES_DEG = np.linspace(0.0, 90.0, 19)


def read_dump(path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """(columns by name, box bounds (3, 2)) of a one-snapshot LAMMPS text dump, particles
    (`ITEM: ATOMS`) or local (`ITEM: ENTRIES`), orthogonal box; its time step is the
    column "timestep"."""
    path = Path(path)
    lines = path.read_text().splitlines()
    if len(lines) < 2 or lines[0] != "ITEM: TIMESTEP":
        raise ValueError(f"{path}: not a LAMMPS text dump (no TIMESTEP item first)")
    try:
        b = next(i for i, ln in enumerate(lines) if ln.startswith("ITEM: BOX BOUNDS"))
        h = next(i for i, ln in enumerate(lines) if ln.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")))
    except StopIteration:
        raise ValueError(f"{path}: not a LAMMPS text dump (no BOX BOUNDS or ATOMS/ENTRIES item)")
    if "xy" in lines[b]:
        raise ValueError(f"{path}: a triclinic box; the distributions need an orthogonal one")
    box = np.array([[float(v) for v in lines[b + 1 + k].split()[:2]] for k in range(3)])
    names = lines[h].split()[2:]
    rows = [ln.split() for ln in lines[h + 1:] if ln.strip()]
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    cols = {name: data[:, k] for k, name in enumerate(names)}
    cols["timestep"] = np.array([int(lines[1])])
    return cols, box


def contact_normals(x1: np.ndarray, x2: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Unit vectors from the first atom's centre to the second's (minimum image in the
    periodic orthogonal `box`), one row per contact."""
    length = box[:, 1] - box[:, 0]
    d = x2 - x1
    d -= length * np.round(d / length)
    return d / np.linalg.norm(d, axis=1)[:, None]


def overlap_counts(overlap_over_r: np.ndarray) -> tuple[np.ndarray, int, int]:
    """(counts in OVERLAP_EDGES' bins, below the first edge, at or above the last)."""
    v = np.asarray(overlap_over_r, dtype=float)
    # (numpy's last bin is closed: a value at the last edge is counted apart, not in it)
    counts, _ = np.histogram(v[v < OVERLAP_EDGES[-1]], OVERLAP_EDGES)
    return counts, int(np.sum(v < OVERLAP_EDGES[0])), int(np.sum(v >= OVERLAP_EDGES[-1]))


def normal_counts(normals: np.ndarray) -> np.ndarray:
    """Counts of the normals' angle from the z axis in NORMAL_EDGES_DEG's bins."""
    theta = np.degrees(np.arccos(np.clip(np.abs(normals[:, 2]), 0.0, 1.0)))
    counts, _ = np.histogram(theta, NORMAL_EDGES_DEG)
    return counts


def normal_density(counts) -> np.ndarray:
    """E(θ) per bin (last axis): the density per unit solid angle relative to isotropic."""
    counts = np.asarray(counts, dtype=float)
    cos = np.cos(np.radians(NORMAL_EDGES_DEG))
    total = counts.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return counts / (total * (cos[:-1] - cos[1:]))


def fabric_deviator(normals: np.ndarray) -> float:
    """λ_max − λ_min of the fabric tensor mean(n ⊗ n) (the series' `fabric_dev`)."""
    phi = normals.T @ normals / len(normals)
    w = np.linalg.eigvalsh(phi)
    return float(w[-1] - w[0])


def from_dumps(particles, contacts) -> dict:
    """The counts of one snapshot: overlap and normal histograms, contacts, R̄."""
    p, box = read_dump(particles)
    c, _ = read_dump(contacts)
    for need, cols, path in ((("id", "radius", "x", "y", "z"), p, particles),
                             (("atom1", "atom2", "overlap"), c, contacts)):
        missing = [k for k in need if k not in cols]
        if missing:
            raise ValueError(f"{path}: no column(s) {', '.join(missing)}")
    r_mean = float(np.mean(p["radius"]))
    order = np.argsort(p["id"])
    ids = p["id"][order]
    xyz = np.column_stack([p["x"], p["y"], p["z"]])[order]
    i1, i2 = np.searchsorted(ids, c["atom1"]), np.searchsorted(ids, c["atom2"])
    if c["atom1"].size and (np.any(i1 >= ids.size) or np.any(i2 >= ids.size)
                            or np.any(ids[np.minimum(i1, ids.size - 1)] != c["atom1"])
                            or np.any(ids[np.minimum(i2, ids.size - 1)] != c["atom2"])):
        raise ValueError(f"{contacts}: a contact names an atom that {particles} does not have")
    normals = contact_normals(xyz[i1], xyz[i2], box) if c["atom1"].size else np.zeros((0, 3))
    ov, below, above = overlap_counts(c["overlap"] / r_mean)
    if int(p["timestep"][0]) != int(c["timestep"][0]):
        raise ValueError(f"{particles} and {contacts} are of different time steps")
    return {"step": int(p["timestep"][0]),
            "overlap_counts": ov, "overlap_below": below, "overlap_above": above,
            "normal_counts": normal_counts(normals), "n_contacts": int(c["atom1"].size),
            "radius_mean": r_mean}


# the run file's variables (and study.nc's, on run and replicate too): units, long name
VARIABLES = {
    "dist_strain_reached": ("1", "axial strain of the snapshot: the first output at or past "
                                 "dist_strain"),
    "dist_n_contacts": ("1", "contacts of the snapshot"),
    "overlap_count": ("1", "contacts per bin of overlap / mean particle radius"),
    "overlap_count_below": ("1", "contacts with overlap / mean radius below the first bin"),
    "overlap_count_above": ("1", "contacts with overlap / mean radius at or above the last bin"),
    "normal_count": ("1", "contacts per bin of the contact normal's angle from the axial (z) "
                          "direction"),
    "overlap_bin_bounds": ("1", "edges of the overlap bins"),
    "normal_bin_bounds": ("degree", "edges of the normal-angle bins"),
}
COORDS = {
    "dist_strain": ("1", "axial strain asked for (shear.distribution_strains)"),
    "overlap_bin": ("1", "overlap / mean particle radius, geometric centre of the bin"),
    "normal_bin": ("degree", "angle of the contact normal from the axial (z) direction, bin "
                             "centre"),
}


def bins() -> tuple[dict, dict]:
    """(the bins' edge variables, their centres as coordinates): geometric centres of the
    overlap bins, arithmetic of the angle bins."""
    o = np.column_stack([OVERLAP_EDGES[:-1], OVERLAP_EDGES[1:]])
    a = np.column_stack([NORMAL_EDGES_DEG[:-1], NORMAL_EDGES_DEG[1:]])
    return ({"overlap_bin_bounds": (("overlap_bin", "bounds"), o),
             "normal_bin_bounds": (("normal_bin", "bounds"), a)},
            {"overlap_bin": ("overlap_bin", np.sqrt(o[:, 0] * o[:, 1])),
             "normal_bin": ("normal_bin", a.mean(axis=1))})


def dump_targets(shear: dict) -> tuple[list[float], list[float]]:
    """(every strain a run dumps at, the distribution strains): the union of
    shear.dump_strains and shear.distribution_strains (null: the start and final_strain)."""
    dist = shear["distribution_strains"]
    if dist is None:
        dist = [0.0, shear["final_strain"]]
    dist = sorted({float(e) for e in dist})
    return sorted({*dist, *(float(e) for e in shear["dump_strains"])}), dist


def snapshots(dump_dir, targets) -> dict[float, tuple[float, Path, Path]]:
    """target -> (strain reached, particles dump, contacts dump) of the dumps in
    `dump_dir`: a run writes one pair per target, in order, at the first output at or
    past it (a run that stopped early has fewer)."""
    found = []
    for f in Path(dump_dir).glob("particles_*.dump") if Path(dump_dir).is_dir() else []:
        c = f.with_name("contacts_" + f.name[len("particles_"):])
        if not c.exists():
            raise FileNotFoundError(f"{c}: the contacts of {f.name} are missing")
        found.append((float(f.name[len("particles_"):-len(".dump")]), f, c))
    found.sort()
    if len(found) > len(targets):
        raise ValueError(f"{dump_dir}: {len(found)} dumps for {len(targets)} dump strains")
    return {float(t): snap for t, snap in zip(sorted(targets), found)}


def run_variables(snaps: dict, dist: list[float], strain_of_step: dict) -> tuple[dict, dict]:
    """(data variables, coordinates) of the distribution strains `dist` for a run file,
    the strain reached from the dump's step (`strain_of_step`, the series'); a strain the
    run did not reach has NaN strain and counts of -1."""
    n_o, n_n = OVERLAP_EDGES.size - 1, NORMAL_EDGES_DEG.size - 1
    reached = np.full(len(dist), np.nan)
    n_c, below, above = (np.full(len(dist), -1, dtype=np.int64) for _ in range(3))
    ov = np.full((len(dist), n_o), -1, dtype=np.int64)
    nn = np.full((len(dist), n_n), -1, dtype=np.int64)
    for k, t in enumerate(dist):
        if t not in snaps:
            continue
        _, particles, contacts = snaps[t]
        h = from_dumps(particles, contacts)
        if h["step"] not in strain_of_step:
            raise ValueError(f"{particles}: step {h['step']} is not an output of the series")
        reached[k], n_c[k] = strain_of_step[h["step"]], h["n_contacts"]
        below[k], above[k] = h["overlap_below"], h["overlap_above"]
        ov[k], nn[k] = h["overlap_counts"], h["normal_counts"]
    data = {"dist_strain_reached": (("dist_strain",), reached),
            "dist_n_contacts": (("dist_strain",), n_c),
            "overlap_count": (("dist_strain", "overlap_bin"), ov),
            "overlap_count_below": (("dist_strain",), below),
            "overlap_count_above": (("dist_strain",), above),
            "normal_count": (("dist_strain", "normal_bin"), nn)}
    bounds, coords = bins()
    data.update(bounds)
    coords["dist_strain"] = np.asarray(dist, dtype=float)
    return data, coords
