"""Paired comparisons between runs: which runs differ in one thing only, and the ratios.

The paper's effects are ratios between two runs that differ in one setting: BM over CV
(same contact and G), rough over smooth (same path and G), reduced G over G (same path
and contact), crushed over uncrushed (same path, contact and G); beyond the paper, with
rolling resistance over without (same path, contact and G).  Every other pair has the
same mu_roll in both runs.  The two runs of a
replicate share its sample, so a ratio is taken per replicate and its interval across
replicates (demtriax.data.stats): pairing cancels much of the sample-to-sample noise.
"""

from __future__ import annotations

import math

# kind: the sense of the ratio (numerator / denominator)
KINDS = ("BM/CV", "rough/smooth", "reduced G/G", "crushed/uncrushed", "rolling/no rolling")
# the quantities whose ratio each pair gets: name -> what it is
QUANTITIES = {
    "p_cs": "p' at critical state",
    "q_cs": "q at critical state",
    "G_sec_initial": "secant shear modulus at the first output",
    "p_eff_at_15pct": "p' at 15 % axial strain",
}
COMPARE_STRAIN = 0.15   # the paper compares crushing with its twin at 15 % axial strain
UNDRAINED = ("CV", "BM")


def find(runs: dict[str, dict]) -> list[tuple[str, str, str]]:
    """(kind, numerator id, denominator id) of every pair of runs that differ in one thing.

    `runs`: run id -> method, contact, shear_modulus, crushing [, rolling_friction: 0 if
    absent, confining_stress].  The paper's pairs are of undrained runs; a rolling pair may
    be of any path (a drained or constant-p' pair at the same stress).
    """
    def same_g(a, b):
        return math.isclose(a["shear_modulus"], b["shear_modulus"], rel_tol=1e-9)

    def roll(a):
        return float(a.get("rolling_friction", 0.0))

    out = []
    ids = sorted(runs)
    for i in ids:
        a = runs[i]
        for j in ids:
            b = runs[j]
            if j == i:
                continue
            if roll(a) != roll(b):
                if (roll(a) > 0 and roll(b) == 0 and not a["crushing"] and not b["crushing"]
                        and a["method"] == b["method"] and a["contact"] == b["contact"]
                        and same_g(a, b) and math.isclose(a.get("confining_stress", 0.0),
                                                          b.get("confining_stress", 0.0),
                                                          rel_tol=1e-9)):
                    out.append(("rolling/no rolling", i, j))
                continue
            if a["method"] not in UNDRAINED or b["method"] not in UNDRAINED:
                continue
            if a["crushing"] or b["crushing"]:
                if (a["crushing"] and not b["crushing"] and a["method"] == b["method"]
                        and a["contact"] == b["contact"] and same_g(a, b)):
                    out.append(("crushed/uncrushed", i, j))
                continue
            if (a["method"] == "BM" and b["method"] == "CV" and a["contact"] == b["contact"]
                    and same_g(a, b)):
                out.append(("BM/CV", i, j))
            if (a["method"] == b["method"] and a["contact"] == "rough" and b["contact"] == "smooth"
                    and same_g(a, b)):
                out.append(("rough/smooth", i, j))
            if (a["method"] == b["method"] and a["contact"] == b["contact"]
                    and a["shear_modulus"] < b["shear_modulus"] and not same_g(a, b)):
                out.append(("reduced G/G", i, j))
    return sorted(out, key=lambda t: (KINDS.index(t[0]), t[1], t[2]))


def pair_id(kind: str, num: str, den: str) -> str:
    return f"{num}/{den}"
