"""Loose random sphere packing in a periodic cube, and its LAMMPS data file.

Lengths are in metres, volumes in m^3 and densities in kg/m^3 (SI; LAMMPS
``units si``). The periodic cell is the cube [0, L)^3 and distances use the
minimum-image convention.

Placement is random sequential addition (RSA): spheres are inserted one at a
time, largest first, at uniformly random points, and a trial point is rejected
if the sphere would overlap any sphere already placed. A cell list (grid cells
at least d_max wide) keeps each overlap test local, so placement is O(N).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np

from demtriax.physics.psd import PSD, sphere_volume

#: Porosity of a dense sample after isotropic compression, to size its cell
#: before it exists (cell_size -> particles, particles -> cell size).
DENSE_POROSITY_GUESS = 0.37

#: Random trial points drawn from the generator at a time (affects only speed).
_TRIAL_BLOCK = 4096


def _check_diameters(diameters) -> np.ndarray:
    """Return the diameters [m] as a 1-D float array, or raise ValueError."""
    d = np.asarray(diameters, dtype=float)
    if d.ndim != 1 or d.size == 0:
        raise ValueError(
            f"sample: diameters must be a non-empty 1-D sequence (got shape {d.shape})"
        )
    if np.any(~np.isfinite(d)) or np.any(d <= 0):
        raise ValueError("sample: diameters must be finite and > 0 m")
    return d


def _neighbour_table(n_grid: int) -> np.ndarray:
    """Flat ids of the (up to 27) periodic neighbour cells of every grid cell.

    Returns an int array of shape (n_grid**3, m). For n_grid < 3 the periodic
    neighbours repeat, so each cell lists its distinct neighbours only (then
    every cell neighbours every other one and m = n_grid**3).
    """
    axis_nb = [sorted({(i - 1) % n_grid, i, (i + 1) % n_grid}) for i in range(n_grid)]
    table = []
    for ix in range(n_grid):
        for iy in range(n_grid):
            for iz in range(n_grid):
                table.append(
                    [
                        (jx * n_grid + jy) * n_grid + jz
                        for jx in axis_nb[ix]
                        for jy in axis_nb[iy]
                        for jz in axis_nb[iz]
                    ]
                )
    return np.array(table, dtype=np.int64)


def place_spheres(
    diameters,
    cell_size: float,
    rng: np.random.Generator,
    max_attempts_per_sphere: int = 5000,
) -> np.ndarray:
    """Place non-overlapping spheres at random in the periodic cube [0, L)^3.

    Parameters
    ----------
    diameters:
        Sphere diameters [m], any order.
    cell_size:
        Side L [m] of the periodic cube. Must be >= 2*d_max so that the
        minimum-image convention finds every contact.
    rng:
        ``numpy.random.Generator``; the result is deterministic for its state.
    max_attempts_per_sphere:
        Random trial points tried for one sphere before giving up.

    Returns
    -------
    positions:
        Array (N, 3) of centres [m] in [0, L), row i for ``diameters[i]``
        (the input order, although spheres are placed largest first).

    Raises
    ------
    ValueError
        If the arguments are invalid, or if a sphere cannot be placed; the
        message names the sphere, the solid fraction reached, and what to change.
    """
    d = _check_diameters(diameters)
    L = float(cell_size)
    if not (math.isfinite(L) and L > 0):
        raise ValueError(f"sample: cell_size must be > 0 m (got {cell_size!r})")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"sample: rng must be a numpy.random.Generator (got {type(rng).__name__})"
        )
    if isinstance(max_attempts_per_sphere, bool) or int(max_attempts_per_sphere) < 1:
        raise ValueError(
            f"sample: max_attempts_per_sphere must be an integer >= 1 "
            f"(got {max_attempts_per_sphere!r})"
        )
    max_attempts = int(max_attempts_per_sphere)
    d_max = float(d.max())
    if d_max > 0.5 * L:
        raise ValueError(
            f"sample: cell_size ({L:.6g} m) must be at least 2*d_max ({2 * d_max:.6g} m) "
            "for the minimum-image convention; use a larger cell"
        )

    n = d.size
    order = np.argsort(-d, kind="stable")  # largest first
    radius = 0.5 * d
    n_grid = max(1, int(math.floor(L / d_max)))
    width = L / n_grid  # >= d_max, so contacts lie in neighbouring cells
    neighbours = _neighbour_table(n_grid)

    # Cell members as a padded table: members[c, :count[c]] are sphere ids.
    cap = 8
    members = np.full((n_grid**3, cap), -1, dtype=np.int64)
    count = np.zeros(n_grid**3, dtype=np.int64)
    pos = np.zeros((n, 3))

    def new_trials():
        """A block of random trial points in [0, L) and their flat grid-cell ids."""
        pts = rng.random((_TRIAL_BLOCK, 3)) * L
        pts[pts >= L] -= L  # u*L can round up to L; L is the same point as 0
        ijk = np.minimum((pts / width).astype(np.int64), n_grid - 1)
        return pts, ((ijk[:, 0] * n_grid + ijk[:, 1]) * n_grid + ijk[:, 2]).tolist()

    trials, trial_cells = new_trials()
    t_next = 0
    placed_volume = 0.0

    for rank, i in enumerate(order):
        r_i = radius[i]
        for _attempt in range(max_attempts):
            if t_next == _TRIAL_BLOCK:
                trials, trial_cells = new_trials()
                t_next = 0
            c = trials[t_next]
            cell = trial_cells[t_next]
            t_next += 1
            cand = members[neighbours[cell]].ravel()
            cand = cand[cand >= 0]
            if cand.size:
                delta = pos[cand] - c
                delta -= L * np.rint(delta / L)
                reach = radius[cand] + r_i
                if (np.einsum("ij,ij->i", delta, delta) < reach * reach).any():
                    continue
            break
        else:
            phi = placed_volume / L**3
            raise ValueError(
                f"sample: could not place sphere {rank + 1} of {n} (input index {int(i)}, "
                f"diameter {d[i]:.6g} m) after {max_attempts} attempts; solid fraction "
                f"reached {phi:.4f} in a {L:.6g} m cell; use a larger cell_size or a lower "
                "target (loose) solid fraction"
            )
        pos[i] = c
        if count[cell] == cap:
            members = np.concatenate([members, np.full_like(members, -1)], axis=1)
            cap *= 2
        members[cell, count[cell]] = i
        count[cell] += 1
        placed_volume += math.pi / 6.0 * d[i] ** 3
    return pos


@dataclass(frozen=True)
class LooseSample:
    """A loose random packing in a periodic cube (SI units).

    Attributes
    ----------
    diameters: (N,) sphere diameters [m]
    positions: (N, 3) centres [m] in [0, cell_size)
    cell_size: side of the loose periodic cube [m]
    solid_volume: total sphere volume [m^3]
    """

    diameters: np.ndarray
    positions: np.ndarray
    cell_size: float
    solid_volume: float

    @property
    def n(self) -> int:
        """Number of spheres."""
        return int(self.diameters.size)

    @property
    def solid_fraction(self) -> float:
        """Solid volume over cell volume [-]."""
        return self.solid_volume / self.cell_size**3


def loose_cell_size(solid_volume: float, loose_solid_fraction: float) -> float:
    """Side [m] of the cube in which ``solid_volume`` [m^3] has the given solid fraction."""
    return (solid_volume / loose_solid_fraction) ** (1.0 / 3.0)


def make_loose_sample(
    psd: PSD,
    rng: np.random.Generator,
    n_particles: int | None = None,
    cell_size: float | None = None,
    loose_solid_fraction: float = 0.30,
    dense_porosity_guess: float = DENSE_POROSITY_GUESS,
) -> LooseSample:
    """Draw diameters from ``psd`` and place them loosely in a periodic cube.

    Give exactly one of
    - ``n_particles``: draw exactly that many diameters;
    - ``cell_size`` [m]: the target DENSE cell side after isotropic
      compression; diameters are drawn until their volume reaches
      cell_size^3 * (1 - dense_porosity_guess).

    The loose cell side is (V_s/loose_solid_fraction)^(1/3), with V_s the
    drawn solid volume, and must be at least 4*d_max of the PSD across.
    The same generator draws the diameters and then the positions, so the
    sample is deterministic for a given seed.
    """
    if not isinstance(psd, PSD):
        raise ValueError(f"sample: psd must be a demtriax.physics.psd.PSD (got {type(psd).__name__})")
    if (n_particles is None) == (cell_size is None):
        raise ValueError("sample: give exactly one of n_particles or cell_size")
    phi = float(loose_solid_fraction)
    if not (0.0 < phi < 1.0):
        raise ValueError(
            f"sample: loose_solid_fraction must be in (0, 1), typically 0.2-0.35 "
            f"(got {loose_solid_fraction!r})"
        )
    if n_particles is not None:
        if isinstance(n_particles, bool) or int(n_particles) != n_particles or n_particles < 1:
            raise ValueError(f"sample: n_particles must be an integer >= 1 (got {n_particles!r})")
        diameters = psd.sample_diameters(rng, n=int(n_particles))
    else:
        porosity = float(dense_porosity_guess)
        if not (0.0 < porosity < 1.0):
            raise ValueError(
                f"sample: dense_porosity_guess must be in (0, 1) (got {dense_porosity_guess!r})"
            )
        L_dense = float(cell_size)
        if not (math.isfinite(L_dense) and L_dense > 0):
            raise ValueError(f"sample: cell_size must be > 0 m (got {cell_size!r})")
        diameters = psd.sample_diameters(rng, solid_volume=L_dense**3 * (1.0 - porosity))
    solid_volume = float(np.sum(sphere_volume(diameters)))
    L = loose_cell_size(solid_volume, phi)
    if L < 4.0 * psd.d_max:
        raise ValueError(
            f"sample: the loose cell ({L:.6g} m) must be at least 4*d_max "
            f"({4.0 * psd.d_max:.6g} m) across; use more particles, a larger cell_size, "
            "or a PSD with a smaller d_max"
        )
    positions = place_spheres(diameters, L, rng)
    return LooseSample(
        diameters=diameters, positions=positions, cell_size=L, solid_volume=solid_volume
    )


def write_lammps_data(path, sample: LooseSample, density: float) -> None:
    """Write ``sample`` as a LAMMPS data file for ``atom_style sphere``, ``units si``.

    One atom type; each Atoms line is ``id type diameter density x y z`` with
    diameter [m], density [kg/m^3] and position [m], at full precision
    (%.17g). The box is 0..L on each axis. The file is written to a temporary
    file in the same directory and renamed over ``path``, so a failed write
    never leaves a file that looks finished.
    """
    rho = float(density)
    if not (math.isfinite(rho) and rho > 0):
        raise ValueError(f"sample: density must be > 0 kg/m^3 (got {density!r})")
    d = _check_diameters(sample.diameters)
    x = np.asarray(sample.positions, dtype=float)
    if x.shape != (d.size, 3):
        raise ValueError(
            f"sample: positions must have shape ({d.size}, 3) (got {x.shape})"
        )
    L = float(sample.cell_size)
    path = os.fspath(path)
    lines = [
        f"LAMMPS data file (demtriax loose sample: {d.size} spheres, solid fraction "
        f"{sample.solid_fraction:.6g}, units si, atom_style sphere)",
        "",
        f"{d.size} atoms",
        "1 atom types",
        "",
        f"0 {L:.17g} xlo xhi",
        f"0 {L:.17g} ylo yhi",
        f"0 {L:.17g} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    body = "\n".join(
        f"{k + 1} 1 {d[k]:.17g} {rho:.17g} {x[k, 0]:.17g} {x[k, 1]:.17g} {x[k, 2]:.17g}"
        for k in range(d.size)
    )
    text = "\n".join(lines) + "\n" + body + "\n"

    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        dir=directory, prefix="." + os.path.basename(path) + ".", suffix=".tmp"
    )
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
