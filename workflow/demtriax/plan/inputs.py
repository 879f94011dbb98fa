"""A user's own inputs: a grading as a sieve curve (CSV) and a sample as a LAMMPS data file.

- `sample.psd_csv`: a CSV with a header row and the columns `diameter_mm` and
  `percent_passing` (by mass), one row per sieve, diameters increasing, percent passing
  non-decreasing from 0 to 100.  It is read when the config is loaded and becomes the
  study's `sample.psd_mm` (so the study reruns when the file's values change).
- `sample.data_file`: a LAMMPS data file for atom_style sphere (`Atoms # sphere` lines
  `id type diameter density x y z [ix iy iz]`, SI units) in a cubic, orthogonal box,
  which the study treats as periodic.  It replaces the generated loose packing of the
  (single) replicate; its grading becomes `sample.psd_mm` and its count
  `sample.n_particles`.  It is checked for a box that can be periodic (orthogonal, a cube,
  every centre inside it), radii (every atom has a diameter > 0), one density (the
  config's material.density) and overlaps (at most `sample.data_file_max_overlap` of the
  smaller radius, periodic images included).

Every error names the file, the line or atom and what is valid (ConfigError).
"""

from __future__ import annotations

import csv
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from demtriax.plan.config import ConfigError

CSV_COLUMNS = ("diameter_mm", "percent_passing")


def read_sieve_csv(path) -> list[list[float]]:
    """The (diameter [mm], percent passing) points of a sieve-curve CSV."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"sample.psd_csv: no file {path}")
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    if not rows:
        raise ConfigError(f"sample.psd_csv: {path} is empty; it needs a header row "
                          f"{','.join(CSV_COLUMNS)} and one row per sieve")
    header = [c.strip() for c in rows[0]]
    if header[:2] != list(CSV_COLUMNS) or len(header) != 2:
        raise ConfigError(f"sample.psd_csv: {path}: the header must be "
                          f"'{','.join(CSV_COLUMNS)}', got '{','.join(header)}'")
    points = []
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != 2:
            raise ConfigError(f"sample.psd_csv: {path} line {k}: 2 values expected "
                              f"(diameter_mm, percent_passing), got {len(row)}")
        try:
            d, pct = float(row[0]), float(row[1])
        except ValueError:
            raise ConfigError(f"sample.psd_csv: {path} line {k}: '{','.join(row)}' is not two "
                              "numbers") from None
        if not (math.isfinite(d) and d > 0):
            raise ConfigError(f"sample.psd_csv: {path} line {k}: diameter {row[0]} mm must be "
                              "> 0")
        if not (math.isfinite(pct) and 0.0 <= pct <= 100.0):
            raise ConfigError(f"sample.psd_csv: {path} line {k}: percent passing {row[1]} must "
                              "be within 0..100")
        if points and d <= points[-1][0]:
            raise ConfigError(f"sample.psd_csv: {path} line {k}: diameters must increase "
                              f"({d} mm after {points[-1][0]} mm)")
        if points and pct < points[-1][1]:
            raise ConfigError(f"sample.psd_csv: {path} line {k}: percent passing must not fall "
                              f"({pct} after {points[-1][1]})")
        points.append([d, pct])
    if len(points) < 2:
        raise ConfigError(f"sample.psd_csv: {path}: at least two sieves are needed, got "
                          f"{len(points)}")
    if points[0][1] != 0.0 or points[-1][1] != 100.0:
        raise ConfigError(f"sample.psd_csv: {path}: the curve must run from 0 % passing (the "
                          "smallest diameter) to 100 % (the largest), got "
                          f"{points[0][1]} % to {points[-1][1]} %")
    return points


@dataclass
class DataSample:
    """A sample read from a LAMMPS data file: diameters [m] and positions [m] in a cube of
    side `cell_size` [m] from the origin, the density [kg/m3]."""
    diameters: np.ndarray
    positions: np.ndarray
    cell_size: float
    density: float
    ids: np.ndarray

    @property
    def n(self) -> int:
        return int(self.diameters.size)

    @property
    def solid_volume(self) -> float:
        return float(np.sum(np.pi / 6.0 * self.diameters ** 3))

    @property
    def solid_fraction(self) -> float:
        return self.solid_volume / self.cell_size ** 3


def file_digest(path) -> str:
    """sha256 of a file's contents (a stage that reads the file reruns when it changes)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def read_data_file(path, density: float, max_overlap: float) -> DataSample:
    """A user's sample from a LAMMPS data file (atom_style sphere), checked as the module
    says.  Raises ConfigError naming the file and the fault."""
    path = Path(path)
    where = f"sample.data_file: {path}"
    if not path.is_file():
        raise ConfigError(f"sample.data_file: no file {path}")
    lines = path.read_text().splitlines()
    box, natoms, tilt, atoms_at = {}, None, False, None
    for k, line in enumerate(lines[1:], start=2):       # line 1 is the title
        words = line.split("#")[0].split()
        if not words:
            continue
        if len(words) == 2 and words[1] == "atoms":
            natoms = int(words[0])
        elif len(words) == 4 and words[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            box[words[2][0]] = (float(words[0]), float(words[1]))
        elif words[-3:] == ["xy", "xz", "yz"]:
            tilt = any(float(w) != 0.0 for w in words[:3])
        elif words[0] == "Atoms":
            style = line.split("#")[1].strip() if "#" in line else "sphere"
            if style != "sphere":
                raise ConfigError(f"{where} line {k}: the Atoms section is for atom_style "
                                  f"'{style}'; a sample needs atom_style sphere (id type "
                                  "diameter density x y z)")
            atoms_at = k
            break
    if natoms is None or atoms_at is None:
        raise ConfigError(f"{where}: not a LAMMPS data file with an 'N atoms' line and an "
                          "Atoms section")
    if sorted(box) != ["x", "y", "z"]:
        raise ConfigError(f"{where}: the box needs xlo xhi, ylo yhi and zlo zhi lines")
    if tilt:
        raise ConfigError(f"{where}: the box is triclinic (non-zero xy xz yz); fix triax needs "
                          "an orthogonal periodic box")
    sides = {a: hi - lo for a, (lo, hi) in box.items()}
    if any(not (s > 0) for s in sides.values()):
        raise ConfigError(f"{where}: the box has a side <= 0: {sides}")
    side = sides["x"]
    if any(abs(s - side) > 1e-9 * side for s in sides.values()):
        raise ConfigError(f"{where}: the box must be a cube for a periodic sample, got sides "
                          f"{sides['x']:.6g} x {sides['y']:.6g} x {sides['z']:.6g} m")
    rows, k = [], atoms_at
    while len(rows) < natoms:
        if k >= len(lines):
            raise ConfigError(f"{where}: the Atoms section has {len(rows)} lines, the header "
                              f"says {natoms} atoms")
        words = lines[k].split("#")[0].split()
        k += 1
        if not words:
            continue
        if len(words) not in (7, 10):
            raise ConfigError(f"{where} line {k}: an atom_style sphere line has 7 values (id "
                              "type diameter density x y z) or 10 (with image flags), got "
                              f"{len(words)}: a missing radius or another atom style")
        try:
            rows.append([float(w) for w in words[:7]])
        except ValueError:
            raise ConfigError(f"{where} line {k}: '{lines[k - 1].strip()}' is not numbers") \
                from None
    a = np.array(rows, dtype=float).reshape(-1, 7)
    ids, d, rho, x = a[:, 0].astype(np.int64), a[:, 2], a[:, 3], a[:, 4:7]
    bad = np.flatnonzero(~(np.isfinite(d) & (d > 0)))
    if bad.size:
        raise ConfigError(f"{where}: {bad.size} atom(s) have no radius (diameter <= 0), the "
                          f"first atom id {ids[bad[0]]}: every sphere needs its diameter")
    off = np.flatnonzero(np.abs(rho - density) > 1e-9 * density)
    if off.size:
        raise ConfigError(f"{where}: atom id {ids[off[0]]} has density {rho[off[0]]:.6g} kg/m3; "
                          f"the study's material.density is {density:.6g} (one material)")
    lo = np.array([box[c][0] for c in "xyz"])
    hi = np.array([box[c][1] for c in "xyz"])
    outside = np.flatnonzero(np.any((x < lo) | (x > hi), axis=1))
    if outside.size:
        raise ConfigError(f"{where}: {outside.size} atom centre(s) lie outside the box, the first "
                          f"atom id {ids[outside[0]]} at {x[outside[0]].tolist()}: wrap them "
                          "into the periodic box")
    pos = np.mod(x - lo, side)
    worst = _worst_overlap(pos, d, side)
    if worst is not None and worst[0] > max_overlap:
        frac, i, j = worst
        raise ConfigError(f"{where}: atoms {ids[i]} and {ids[j]} overlap by {100 * frac:.3g} % of "
                          f"the smaller radius (periodic images included); the limit is "
                          f"sample.data_file_max_overlap = {100 * max_overlap:.3g} %")
    return DataSample(d, pos, float(side), float(density), ids)


def _worst_overlap(pos: np.ndarray, d: np.ndarray, side: float):
    """(largest overlap / smaller radius, i, j) over the pairs in contact, or None."""
    from scipy.spatial import cKDTree  # noqa: PLC0415

    tree = cKDTree(pos, boxsize=side * (1.0 + 1e-12))
    pairs = tree.query_pairs(float(d.max()), output_type="ndarray")
    if pairs.size == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    delta = pos[i] - pos[j]
    delta -= side * np.round(delta / side)
    r = np.linalg.norm(delta, axis=1)
    overlap = 0.5 * (d[i] + d[j]) - r
    frac = overlap / (0.5 * np.minimum(d[i], d[j]))
    k = int(np.argmax(frac))
    return (float(frac[k]), int(i[k]), int(j[k])) if frac[k] > 0 else None


def psd_points(diameters, n_points: int = 41) -> list[list[float]]:
    """The grading of a set of spheres as (diameter [mm], percent passing by mass) points:
    0 % just below the smallest diameter, then the diameters at which the passing mass
    reaches n_points - 1 equal steps of percent (distinct diameters only), 100 % at the
    largest."""
    d = np.sort(np.asarray(diameters, dtype=float))
    cum = np.cumsum(d ** 3)
    cum = cum / cum[-1] * 100.0
    points = [[float(d[0]) * 1e3 * (1.0 - 1e-6), 0.0]]
    for pct in np.linspace(0.0, 100.0, n_points)[1:]:
        k = min(int(np.searchsorted(cum, pct - 1e-12)), d.size - 1)
        dm = float(d[k]) * 1e3
        if dm > points[-1][0]:
            points.append([dm, float(min(cum[k], 100.0))])
    points[-1][1] = 100.0
    return points
