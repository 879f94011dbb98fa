"""Particle size distribution (PSD) of a sphere packing.

A PSD is a table of (diameter, percent passing by mass) points. Between two
points the percent passing is linear in ln(d) (log-linear interpolation), so
within each segment the MASS is uniform in ln(d). All diameters are in metres
(SI); percent passing is in percent (0..100) throughout this module.

For spheres of one material, mass is proportional to volume, so "by mass" and
"by solid volume" are the same thing here.

The paper (Keishing & Hanley 2020) reports only d = 0.1..1 mm, D50 = 0.516 mm,
Cu = 3.004 and Cc = 0.573. ``PAPER_PSD_POINTS_MM`` is one curve through these
statistics (a documented choice, see docs/physics.md section 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

#: One grading curve through the paper's statistics: (diameter [mm], % passing by mass).
PAPER_PSD_POINTS_MM: tuple[tuple[float, float], ...] = (
    (0.1, 0.0),
    (0.2264, 10.0),
    (0.297, 30.0),
    (0.516, 50.0),
    (0.680, 60.0),
    (1.0, 100.0),
)


def sphere_volume(diameter):
    """Volume [m^3] of a sphere of the given diameter [m]; works on arrays."""
    d = np.asarray(diameter, dtype=float)
    return math.pi / 6.0 * d**3


def _fmt(values: Sequence[float]) -> str:
    """Short printable list of numbers for error messages."""
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _inverse_log_linear(
    percent: np.ndarray, diam: np.ndarray, cum_percent: np.ndarray
) -> np.ndarray:
    """Left-continuous inverse of a log-linear cumulative curve.

    Returns inf{d : P(d) >= percent} for each requested percent, where P is the
    piecewise log-linear curve through (diam[i], cum_percent[i]); ``diam`` is
    non-decreasing and ``cum_percent`` non-decreasing. On a flat part of the
    curve the smallest diameter is returned.
    """
    k = np.searchsorted(cum_percent, percent, side="left")
    k = np.clip(k, 0, len(diam) - 1)  # k == 0 only when percent <= cum_percent[0]
    lo = np.maximum(k - 1, 0)
    p_lo, p_hi = cum_percent[lo], cum_percent[k]
    x_lo, x_hi = np.log(diam[lo]), np.log(diam[k])
    span = p_hi - p_lo
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span > 0, (percent - p_lo) / np.where(span > 0, span, 1.0), 1.0)
    out = np.exp(x_lo + t * (x_hi - x_lo))
    # Return the table's own diameters exactly at its nodes (no exp/log round-off).
    exact_hi = (t == 1.0) | (diam[lo] == diam[k])
    return np.where(exact_hi, diam[k], np.where(t == 0.0, diam[lo], out))


class PSD:
    """A grading curve: percent passing by mass, log-linear in diameter.

    Parameters
    ----------
    points:
        Iterable of (diameter [m], percent passing by mass [%]). At least two
        points; diameters > 0 and strictly increasing; percent passing
        non-decreasing, starting at exactly 0 and ending at exactly 100.

    Raises
    ------
    ValueError
        With a message that starts with ``psd:`` and says what would be valid.
    """

    def __init__(self, points: Iterable[Sequence[float]]):
        pts = [tuple(p) for p in points]
        if len(pts) < 2:
            raise ValueError(
                f"psd: need at least 2 (diameter, percent passing) points (got {len(pts)})"
            )
        for i, p in enumerate(pts):
            if len(p) != 2:
                raise ValueError(
                    f"psd: point {i} must be a (diameter_m, percent_passing) pair (got {p!r})"
                )
        d = np.array([float(p[0]) for p in pts])
        pct = np.array([float(p[1]) for p in pts])
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(pct))):
            raise ValueError(
                f"psd: diameters and percent passing must be finite numbers "
                f"(got diameters {_fmt(d)}, percent {_fmt(pct)})"
            )
        if np.any(d <= 0):
            raise ValueError(f"psd: diameters must be > 0 m (got {_fmt(d)})")
        if d[0] >= d[-1]:
            raise ValueError(
                f"psd: d_min must be < d_max (got d_min={d[0]:.6g} m, d_max={d[-1]:.6g} m)"
            )
        if np.any(np.diff(d) <= 0):
            raise ValueError(
                f"psd: diameters must be strictly increasing (got {_fmt(d)} m)"
            )
        if pct[0] != 0.0 or pct[-1] != 100.0:
            raise ValueError(
                f"psd: percent passing must start at 0 and end at 100 "
                f"(got {pct[0]:.6g} ... {pct[-1]:.6g})"
            )
        if np.any(np.diff(pct) < 0):
            raise ValueError(
                f"psd: percent passing must be non-decreasing (got {_fmt(pct)})"
            )
        self._d = d
        self._pct = pct
        self._d.setflags(write=False)
        self._pct.setflags(write=False)

    # ------------------------------------------------------------------ basics
    @classmethod
    def from_mm(cls, points_mm: Iterable[Sequence[float]]) -> "PSD":
        """Build a PSD from (diameter [mm], percent passing [%]) points."""
        return cls([(float(d) / 1000.0, float(p)) for d, p in points_mm])

    @property
    def points(self) -> tuple[tuple[float, float], ...]:
        """The defining points as (diameter [m], percent passing [%])."""
        return tuple((float(a), float(b)) for a, b in zip(self._d, self._pct))

    @property
    def d_min(self) -> float:
        """Smallest diameter [m] (0 % passing)."""
        return float(self._d[0])

    @property
    def d_max(self) -> float:
        """Largest diameter [m] (100 % passing)."""
        return float(self._d[-1])

    def __repr__(self) -> str:
        return f"PSD({list(self.points)!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PSD):
            return NotImplemented
        return np.array_equal(self._d, other._d) and np.array_equal(self._pct, other._pct)

    __hash__ = None  # mutable-looking container semantics; not hashable

    # ----------------------------------------------------------- interpolation
    def passing(self, d):
        """Percent passing by mass [%, 0..100] at diameter(s) ``d`` [m].

        Linear in ln(d) between the points; 0 below d_min and 100 above d_max
        (that is what a cumulative curve is, not a clamp). Returns a float for a
        scalar and an array for an array. Raises ValueError for d <= 0.
        """
        arr = np.asarray(d, dtype=float)
        if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
            raise ValueError(f"psd: passing(d) needs finite diameters > 0 m (got {d!r})")
        out = np.interp(np.log(arr), np.log(self._d), self._pct)
        return float(out) if out.ndim == 0 else out

    def diameter_at(self, percent):
        """Diameter [m] at which ``percent`` [%] of the mass passes (inverse of passing).

        ``diameter_at(10)`` is D10, ``diameter_at(60)`` is D60 and so on. On a
        flat part of the curve the smallest such diameter is returned.
        Raises ValueError unless 0 <= percent <= 100.
        """
        arr = np.asarray(percent, dtype=float)
        if np.any(~np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > 100):
            raise ValueError(
                f"psd: diameter_at(percent) needs 0 <= percent <= 100 (got {percent!r})"
            )
        out = _inverse_log_linear(arr, self._d, self._pct)
        return float(out) if out.ndim == 0 else out

    @property
    def d10(self) -> float:
        """D10 [m]."""
        return self.diameter_at(10.0)

    @property
    def d30(self) -> float:
        """D30 [m]."""
        return self.diameter_at(30.0)

    @property
    def d50(self) -> float:
        """D50 [m], the median diameter by mass."""
        return self.diameter_at(50.0)

    @property
    def d60(self) -> float:
        """D60 [m]."""
        return self.diameter_at(60.0)

    @property
    def cu(self) -> float:
        """Coefficient of uniformity Cu = D60/D10 [-]."""
        return uniformity_coefficient(self.d10, self.d60)

    @property
    def cc(self) -> float:
        """Coefficient of curvature Cc = D30^2/(D10*D60) [-]."""
        return curvature_coefficient(self.d10, self.d30, self.d60)

    # ------------------------------------------------------------- truncation
    def truncated(self, d_lo: float, d_hi: float) -> "PSD":
        """The PSD restricted to [d_lo, d_hi] [m], mass fractions renormalised.

        The shape (log-linear in each segment) is kept; the new curve runs from
        0 % at d_lo to 100 % at d_hi. Requires d_min <= d_lo < d_hi <= d_max and
        some mass between d_lo and d_hi; raises ValueError otherwise (no clamping).
        Only floating-point round-off is forgiven: a bound within a relative
        1e-12 of d_min, d_max or an interior point is taken as that point (so
        0.516 * 1e-3 and 0.516 / 1000 name the same diameter).
        """
        d_lo, d_hi = self._snap(float(d_lo)), self._snap(float(d_hi))
        if not (d_lo < d_hi):
            raise ValueError(
                f"psd: d_min must be < d_max for truncation (got d_lo={d_lo:.6g} m, "
                f"d_hi={d_hi:.6g} m)"
            )
        if d_lo < self.d_min or d_hi > self.d_max:
            raise ValueError(
                f"psd: truncation range [{d_lo:.6g}, {d_hi:.6g}] m must lie within the "
                f"curve's range [{self.d_min:.6g}, {self.d_max:.6g}] m"
            )
        p_lo, p_hi = self.passing(d_lo), self.passing(d_hi)
        if not p_hi > p_lo:
            raise ValueError(
                f"psd: no mass between d_lo={d_lo:.6g} m and d_hi={d_hi:.6g} m "
                f"(percent passing {p_lo:.6g} at both); choose a wider range"
            )
        pts = [(d_lo, 0.0)]
        for d, p in zip(self._d, self._pct):
            if d_lo < d < d_hi:
                pts.append((float(d), 100.0 * (float(p) - p_lo) / (p_hi - p_lo)))
        pts.append((d_hi, 100.0))
        return PSD(pts)

    def _snap(self, d: float) -> float:
        """``d`` [m], replaced by a table diameter if within relative 1e-12 of it."""
        near = np.abs(self._d - d) <= 1e-12 * self._d
        return float(self._d[np.argmax(near)]) if np.any(near) else d

    # --------------------------------------------------------------- sampling
    def _segment_number_weights(self) -> np.ndarray:
        """Number of particles per unit solid volume in each segment [1/m^3].

        Segment i between d_a and d_b carries mass fraction w_i, uniform in
        x = ln d, so its solid-volume density per unit x is w_i/ln(d_b/d_a).
        A particle of diameter d has volume (pi/6) d^3, so the number density
        per unit x is w_i/ln(d_b/d_a) * 6/(pi d^3); integrating over x gives
        w_i/ln(d_b/d_a) * (6/pi) * (d_a^-3 - d_b^-3)/3.
        This is the one place where the mass-to-number conversion lives.
        """
        d_a, d_b = self._d[:-1], self._d[1:]
        w = np.diff(self._pct) / 100.0
        return w / np.log(d_b / d_a) * (6.0 / math.pi) * (d_a**-3 - d_b**-3) / 3.0

    def number_per_solid_volume(self) -> float:
        """Expected number of particles per unit solid volume [1/m^3]."""
        return float(np.sum(self._segment_number_weights()))

    def expected_count(self, solid_volume: float) -> float:
        """Expected number of particles whose volumes add up to ``solid_volume`` [m^3]."""
        return float(solid_volume) * self.number_per_solid_volume()

    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Draw ``n`` diameters [m] i.i.d. from the number distribution.

        Segment chosen with probability proportional to its number weight;
        within a segment, the number pdf in ln d is proportional to d^-3, whose
        inverse CDF is d = (d_a^-3 - u (d_a^-3 - d_b^-3))^(-1/3).
        """
        weights = self._segment_number_weights()
        cum = np.cumsum(weights)
        u = rng.random((n, 2))
        seg = np.searchsorted(cum, u[:, 0] * cum[-1], side="right")
        seg = np.minimum(seg, len(weights) - 1)
        a3 = self._d[:-1][seg] ** -3
        b3 = self._d[1:][seg] ** -3
        return (a3 - u[:, 1] * (a3 - b3)) ** (-1.0 / 3.0)

    def sample_diameters(
        self,
        rng: np.random.Generator,
        solid_volume: float | None = None,
        n: int | None = None,
    ) -> np.ndarray:
        """Draw sphere diameters [m] whose MASS distribution follows this PSD.

        Give exactly one of
        - ``n``: draw exactly n diameters;
        - ``solid_volume`` [m^3]: draw until the summed sphere volume first
          reaches ``solid_volume`` (the last sphere may overshoot it by less
          than its own volume).

        Diameters are drawn independently by inverse transform on the number
        distribution derived from the mass distribution (see
        ``_segment_number_weights``). The result is in draw order (not sorted)
        and is deterministic for a given generator state.
        """
        if not isinstance(rng, np.random.Generator):
            raise ValueError(
                f"psd: rng must be a numpy.random.Generator (got {type(rng).__name__}); "
                "use numpy.random.default_rng(seed)"
            )
        if (solid_volume is None) == (n is None):
            raise ValueError("psd: give exactly one of solid_volume or n to sample_diameters")
        if n is not None:
            if isinstance(n, bool) or int(n) != n or n < 1:
                raise ValueError(f"psd: n must be an integer >= 1 (got {n!r})")
            return self._draw(rng, int(n))
        solid_volume = float(solid_volume)
        if not (math.isfinite(solid_volume) and solid_volume > 0):
            raise ValueError(f"psd: solid_volume must be > 0 m^3 (got {solid_volume!r})")
        expected = self.expected_count(solid_volume)
        chunks: list[np.ndarray] = []
        total = 0.0
        batch = max(64, int(1.05 * expected) + 64)
        while True:
            d = self._draw(rng, batch)
            cum = total + np.cumsum(sphere_volume(d))
            k = int(np.searchsorted(cum, solid_volume, side="left"))
            if k < len(d):
                chunks.append(d[: k + 1])
                return np.concatenate(chunks)
            chunks.append(d)
            total = float(cum[-1])
            batch = max(64, int(0.1 * expected) + 64)


# ---------------------------------------------------------------- statistics
def uniformity_coefficient(d10: float, d60: float) -> float:
    """Cu = D60/D10 [-]."""
    return float(d60) / float(d10)


def curvature_coefficient(d10: float, d30: float, d60: float) -> float:
    """Cc = D30^2/(D10*D60) [-]."""
    return float(d30) ** 2 / (float(d10) * float(d60))


@dataclass(frozen=True)
class GradingStats:
    """Grading of a generated sample (lengths in metres, SI).

    D-values are mass-weighted (by volume passing); ``mean_radius`` is the
    number mean of the radii.
    """

    d10: float
    d30: float
    d50: float
    d60: float
    cu: float
    cc: float
    n: int
    d_min: float
    d_max: float
    mean_radius: float


def grading_stats(diameters) -> GradingStats:
    """Report the grading actually generated in a list of diameters [m].

    The sample's cumulative mass curve is built by sorting the spheres by
    diameter and accumulating their volumes: at the k-th smallest diameter,
    the percent passing is 100 * (volume of spheres 1..k)/(total volume).
    D10..D60 are read off that curve with the same log-linear interpolation as
    ``PSD.diameter_at``.
    """
    d = np.sort(np.asarray(diameters, dtype=float).ravel())
    if d.size == 0:
        raise ValueError("psd: grading_stats needs at least one diameter (got none)")
    if np.any(~np.isfinite(d)) or d[0] <= 0:
        raise ValueError(
            f"psd: grading_stats needs finite diameters > 0 m (smallest is {d[0]!r})"
        )
    v = sphere_volume(d)
    cum = 100.0 * np.cumsum(v) / np.sum(v)
    cum[-1] = 100.0
    d10, d30, d50, d60 = _inverse_log_linear(np.array([10.0, 30.0, 50.0, 60.0]), d, cum)
    return GradingStats(
        d10=float(d10),
        d30=float(d30),
        d50=float(d50),
        d60=float(d60),
        cu=uniformity_coefficient(d10, d60),
        cc=curvature_coefficient(d10, d30, d60),
        n=int(d.size),
        d_min=float(d[0]),
        d_max=float(d[-1]),
        mean_radius=float(np.mean(d) / 2.0),
    )


def paper_psd() -> PSD:
    """The PSD through the paper's statistics (``PAPER_PSD_POINTS_MM``), in metres."""
    return PSD.from_mm(PAPER_PSD_POINTS_MM)
