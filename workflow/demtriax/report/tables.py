"""The report's tables: this study's ensembles beside the paper (values from the reference
file), each comparison with its verdict: a value of the paper by physics.md section 9's
rule (demtriax.data.comparison: could one realisation at the paper's N give it?), a range or
bound of the paper by whether our interval meets it (demtriax.data.stats.verdict).

Every table is a ``Table``: a title, display header and rows (strings), the same content
as a machine-readable ``pandas.DataFrame`` (numbers in SI units, the paper's values
exactly as in the reference file) and notes.  Our values are ensemble means over the
study's replicates with their 95 % Student-t intervals; the paper's are single
realisations at N = 28,309, so they carry noise of their own.

* ``critical_state_table``: per run, e0, p'_cs, q_cs, M_cs, e_cs (mean +- half-width);
* ``micro_table``: per run, Z, Z_m, phi_d at critical state and the overlaps;
* ``ratio_table``: the paired ratios (BM/CV, rough/smooth, reduced G/G, crushed/uncrushed)
  taken per replicate, beside the paper's ratio;
* ``csl_table``: the critical-state-line fit (M with its interval, lambda, Gamma);
* ``scale_table``: the scale of the study (N, replicates, size range, d50, rate, I);
* ``provenance_table``: per run and replicate, time, steps, time step, seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from demtriax.core.paths import REPO
from demtriax.data import comparison, pairs
from demtriax.data.csl import SHEAR_METHODS, friction_angle_deg
from demtriax.data.stats import verdict
from demtriax.report.figures import display_order
from demtriax.report.reference import paper_run, paper_run_of, rolling_of

__all__ = ["Table", "fmt", "critical_state_table", "micro_table", "ratio_table", "csl_table",
           "bm_table", "scale_table", "provenance_table", "all_tables", "paper_ratio", "NOT_GIVEN",
           "SINGLE_REALISATIONS"]

NOT_GIVEN = "—"
# the paper's G (its rough/smooth stiffness reduction is at it)
PAPER_G = 2.9e10
SINGLE_REALISATIONS = ("The paper's values are single realisations of its full-scale scene "
                       "(28,309 spheres): they carry sample noise of their own.")


@dataclass
class Table:
    key: str
    title: str
    header: list
    rows: list
    data: pd.DataFrame
    notes: list = field(default_factory=list)
    groups: list | None = None   # optional first header row: [(label, colspan), ...]


def fmt(value, scale=1.0, digits=4) -> str:
    """A number for a table: 4 significant digits, "n/a" for NaN/None."""
    if value is None:
        return "n/a"
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "n/a"
    return f"{v / scale:.{digits}g}"


def fmt_ci(mean, lo, hi, scale=1.0, digits=3) -> str:
    """'mean ± half-width' of an interval, or the mean alone without one."""
    if not math.isfinite(float(mean)):
        return "n/a"
    if not (math.isfinite(float(lo)) and math.isfinite(float(hi))):
        return f"{fmt(mean, scale, digits)} (1 replicate)"
    return f"{fmt(mean, scale, digits)} ± {fmt(0.5 * (hi - lo), scale, 2)}"


def _col(ds, name, n, dtype=float):
    if name in ds:
        return ds[name].values.astype(dtype)
    return np.full(n, np.nan)


def _runs(ds):
    n = ds.sizes.get("run", 0)
    return (n, [str(r) for r in ds["run"].values], [str(m) for m in ds["stress_path"].values],
            [str(c) for c in ds["contact"].values], ds["shear_modulus"].values.astype(float),
            ds["crushing"].values.astype(int))


def _ens(ds, name, i):
    """(mean, ci_low, ci_high, n) of an ensemble variable of run (or pair) i."""
    return tuple(float(ds[f"{name}_{s}"].values[i]) for s in ("mean", "ci_low", "ci_high", "n"))


# --------------------------------------------------------------------------- #
# the paper's value of a run's quantity
# --------------------------------------------------------------------------- #
def _paper_cs(ref, quantity, method, contact, g, crushing, rolling=0.0):
    """(value, low, high, relation, source) of the paper for one run's quantity, or None
    (always for a run with rolling resistance: the paper has none)."""
    if rolling > 0:
        return None
    trends = ref.get("trends", {})
    undrained = method in pairs.UNDRAINED and not crushing
    if quantity in ("p_cs", "q_cs"):
        run = paper_run(ref, method, contact, g, crushing)
        key = f"{quantity}_Pa"
        if run is not None and key in run:
            v = float(run[key])
            return v, v, v, "=", f"runs[{method} {contact} G={g:.3g}].{key}"
        return None
    if quantity == "M_cs":
        if method in SHEAR_METHODS and not crushing and "stress_ratio_cs_M" in trends:
            v = float(trends["stress_ratio_cs_M"])
            return v, v, v, "=", "trends.stress_ratio_cs_M"
        return None
    ranges = {"coordination_cs": "coordination_cs_range",
              "mech_coordination_cs": "mech_coordination_cs_range",
              "fabric_dev_cs": "fabric_dev_cs_range"}
    if quantity in ranges:
        rng = trends.get(ranges[quantity])
        if undrained and rng is not None:
            return math.nan, float(rng[0]), float(rng[1]), "range", f"trends.{ranges[quantity]}"
        return None
    if quantity == "overlap_mean_cs":
        v = trends.get("mean_overlap_over_mean_radius_max")
        if undrained and v is not None:
            return math.nan, math.nan, float(v), "<", "trends.mean_overlap_over_mean_radius_max"
        return None
    if quantity == "overlap_max_peak":
        v = trends.get("max_overlap_over_mean_radius_exceeds")
        if undrained and v is not None:
            return math.nan, float(v), math.nan, ">", "trends.max_overlap_over_mean_radius_exceeds"
        return None
    return None


def _paper_text(p, scale):
    if p is None:
        return NOT_GIVEN
    v, lo, hi, rel, _ = p
    if rel == "=":
        return fmt(v, scale)
    if rel == "range":
        return f"{fmt(lo, scale)}–{fmt(hi, scale)}"
    if rel == "<":
        return f"< {fmt(hi, scale)}"
    return f"> {fmt(lo, scale)}"


def study_particles(ds) -> int:
    """The study's N: the median particle count of its samples."""
    for name in ("sample_n_particles", "n_particles"):
        if name in ds:
            v = np.asarray(ds[name].values, dtype=float)
            if np.isfinite(v).any():
                return int(round(float(np.nanmedian(v))))
    raise ValueError("study.nc has neither sample_n_particles nor n_particles")


def predicted(ds, values, paper, kind, reached=True) -> dict:
    """demtriax.data.comparison.compare of one study's replicate values (one rung at its N)."""
    return comparison.compare({study_particles(ds): values}, paper, kind, reached=reached)


def _verdict_text(c: dict, scale=1.0) -> str:
    """The verdict with the prediction interval it was drawn from."""
    if c["verdict"] in (comparison.NOT_GIVEN,):
        return NOT_GIVEN
    if not math.isfinite(c["half"]):
        return c["verdict"]
    return (f"{c['verdict']} (one realisation at N = {c['n_paper']:,}: "
            f"{fmt(c['low'], scale)} to {fmt(c['high'], scale)})")


def _verdict_of(p, lo, hi, ds=None, q=None, i=None, scale=1.0):
    """(verdict text, the comparison's record) of run i's quantity q against the paper's p."""
    if p is None:
        return NOT_GIVEN, {}
    v, plo, phi, rel, _ = p
    reached = not q.endswith("_cs") or comparison.at_critical_state(ds, [i])
    if rel == "=" and q in comparison.KIND_OF:
        c = predicted(ds, ds[q].values[i], v, comparison.KIND_OF[q], reached=reached)
        return _verdict_text(c, scale), c
    if not reached:
        return comparison.NOT_AT_CS, {}
    paper = {"=": v, "range": (plo, phi), "<": phi, ">": plo}[rel]
    return verdict(lo, hi, paper, rel), {}


def _shown_path(path) -> str:
    """A path relative to the project if inside it (no machine-specific prefix)."""
    if not path:
        return "n/a"
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def _per_run_table(key, title, quantities, ds, labels, ref, notes) -> Table:
    n, ids, method, contact, g, crush = _runs(ds)
    header, groups = ["run"], [("", 1)]
    for _, head, *_ in quantities:
        header += ["this study", "paper", "verdict"]
        groups.append((head, 3))
    rows, records = [], []
    for i in display_order(ds):
        row = [labels[i]]
        for q, _, scale, unit in quantities:
            mean, lo, hi, k = _ens(ds, q, i)
            p = _paper_cs(ref, q, method[i], contact[i], g[i], crush[i], rolling_of(ds, i))
            v, c = _verdict_of(p, lo, hi, ds, q, i, scale)
            row += [fmt_ci(mean, lo, hi, scale), _paper_text(p, scale), v]
            pv, plo, phi, rel, src = p if p is not None else (math.nan,) * 3 + ("", "")
            records.append({"run": ids[i], "label": labels[i], "quantity": q, "unit": unit,
                            "mean": mean, "ci_low": lo, "ci_high": hi, "n": k, "paper": pv,
                            "paper_low": plo, "paper_high": phi, "paper_relation": rel,
                            "paper_source": src,
                            "prediction_low": c.get("low", math.nan),
                            "prediction_high": c.get("high", math.nan),
                            "tolerance": c.get("tolerance", math.nan),
                            "verdict": c.get("verdict", v)})
        rows.append(row)
    return Table(key, title, header, rows, pd.DataFrame.from_records(records, columns=[
        "run", "label", "quantity", "unit", "mean", "ci_low", "ci_high", "n", "paper",
        "paper_low", "paper_high", "paper_relation", "paper_source", "prediction_low",
        "prediction_high", "tolerance", "verdict"]), notes, groups)


# key, header, scale, unit
_CS_QUANTITIES = [
    ("e0", "e0 (start of shear)", 1.0, "1"),
    ("p_cs", "p'_cs [MPa]", 1e6, "Pa"),
    ("q_cs", "q_cs [MPa]", 1e6, "Pa"),
    ("M_cs", "M_cs", 1.0, "1"),
    ("e_cs", "e_cs", 1.0, "1"),
]
_MICRO_QUANTITIES = [
    ("coordination_cs", "Z at CS", 1.0, "1"),
    ("mech_coordination_cs", "Z_m at CS", 1.0, "1"),
    ("fabric_dev_cs", "φ_d at CS", 1.0, "1"),
    ("overlap_mean_cs", "mean overlap at CS [%]", 0.01, "1"),
    ("overlap_max_peak", "largest overlap [%]", 0.01, "1"),
]
_VERDICT_NOTE = ("Verdict against a value of the paper (docs/physics.md §9): the paper's value "
                 "is one realisation at N = 28,309, so it is compared with where one "
                 "realisation of ours at that N would fall: our mean ± t(0.975, K−1)·"
                 "√(SE² + s²·N/28,309), shown beside the verdict. consistent = the paper's value "
                 "lies inside and the half-width is within the relevance tolerance (10 % of a "
                 "stress, 0.03 on M, 0.001 on e); unresolved = inside but wider; differs = "
                 "outside. A run whose critical-state test did not pass in every replicate gets "
                 "no verdict on its critical-state values (\"not at critical state\"). Against "
                 "the paper's ranges and bounds: whether our 95 % interval meets the range, or "
                 "lies on the bound's side.")


def critical_state_table(ds, labels, ref) -> Table:
    k = ds.sizes.get("replicate", 1)
    notes = [f"Means over {k} replicate(s) ± the half-width of their 95 % Student-t interval. "
             "Critical state (CS): means over each run's final axial-strain window. e0: the "
             "void ratio the run starts shearing from (its stationary prepared state).",
             "Paper values: p'_cs and q_cs per run where the text gives them; M = 0.72 for "
             "all runs. " + SINGLE_REALISATIONS, _VERDICT_NOTE,
             f"Reference file: {_shown_path(ref.get('_path'))}"]
    if "cs_reached" in ds and ds.sizes.get("run", 0):
        passed = np.nansum(np.asarray(ds["cs_reached"].values, dtype=float).reshape(
            ds.sizes["run"], -1), axis=1)
        notes.insert(1, "Replicates whose final window passed the trend test (no trend of p' "
                        "and q, and of e where the volume moves, beyond the tolerance): "
                        + ", ".join(f"{labels[i]} {int(passed[i])}/{k}"
                                    for i in display_order(ds))
                        + ". Where it did not, the values are the means over the last window "
                          "of a test that had not been shown stationary.")
    return _per_run_table("cs_comparison", "Critical state per run, beside the paper",
                          _CS_QUANTITIES, ds, labels, ref, notes)


def micro_table(ds, labels, ref) -> Table:
    notes = ["Means over the replicates ± the half-width of their 95 % interval. The paper's "
             "ranges and bounds of Z, Z_m, φ_d and the overlaps are over its eight undrained "
             "runs. " + SINGLE_REALISATIONS, _VERDICT_NOTE]
    return _per_run_table("micro", "Micro-scale measures at critical state, beside the paper",
                          _MICRO_QUANTITIES, ds, labels, ref, notes)


# --------------------------------------------------------------------------- #
# paired ratios
# --------------------------------------------------------------------------- #
def paper_ratio(ref, ds, kind, num, den, quantity):
    """(the paper's ratio for this pair and quantity, source) or (nan, "")."""
    trends, crushing = ref.get("trends", {}), ref.get("crushing", {})
    if quantity == "p_eff_at_15pct":
        red = crushing.get("p_reduction_at_15pct")
        if kind == "crushed/uncrushed" and red is not None:
            return 1.0 - float(red), "1 - crushing.p_reduction_at_15pct"
        return math.nan, ""
    if quantity == "G_sec_initial":
        # the paper's reductions are of its CV runs: rough/smooth at G = 29 GPa, reduced G/G
        # of the smooth runs (the pairs it gives; docs/validation.md)
        key = {"rough/smooth": "rough_initial_stiffness_reduction",
               "reduced G/G": "reduced_G_initial_stiffness_reduction"}.get(kind)
        i = {str(r): j for j, r in enumerate(ds["run"].values)}[num]
        method, contact = str(ds["stress_path"].values[i]), str(ds["contact"].values[i])
        g = float(ds["shear_modulus"].values[i])
        given = method == "CV" and (
            (kind == "rough/smooth" and math.isclose(g, PAPER_G, rel_tol=1e-6))
            or (kind == "reduced G/G" and contact == "smooth"))
        if key and key in trends and given:
            return 1.0 - float(trends[key]), f"1 - trends.{key}"
        return math.nan, ""
    if kind == "crushed/uncrushed":
        return math.nan, ""
    runs = {str(r): i for i, r in enumerate(ds["run"].values)}
    a, b = runs[num], runs[den]
    pa, pb = paper_run_of(ref, ds, a), paper_run_of(ref, ds, b)
    key = f"{quantity}_Pa"
    if pa is not None and pb is not None and key in pa and key in pb:
        return float(pa[key]) / float(pb[key]), f"runs[].{key}"
    return math.nan, ""


def ratio_table(ds, labels, ref) -> Table:
    header = ["ratio", "numerator", "denominator", "quantity", "this study", "paper",
              "verdict"]
    label_of = {str(r): labels[i] for i, r in enumerate(ds["run"].values)}
    run_index = {str(r): i for i, r in enumerate(ds["run"].values)}
    rows, records = [], []
    n_pairs = ds.sizes.get("pair", 0)
    for m in range(n_pairs):
        kind = str(ds["pair_kind"].values[m])
        num, den = str(ds["numerator"].values[m]), str(ds["denominator"].values[m])
        quantities = (["p_eff_at_15pct"] if kind == "crushed/uncrushed"
                      else ["p_cs", "q_cs", "G_sec_initial"])
        for q in quantities:
            mean, lo, hi, k = _ens(ds, f"ratio_{q}", m)
            paper, src = paper_ratio(ref, ds, kind, num, den, q)
            reached = q not in ("p_cs", "q_cs") or comparison.at_critical_state(
                ds, [run_index[num], run_index[den]])
            c = (predicted(ds, ds[f"ratio_{q}"].values[m], paper, "run_ratio", reached)
                 if math.isfinite(paper) else {"verdict": NOT_GIVEN})
            v = _verdict_text(c) if c["verdict"] != NOT_GIVEN else NOT_GIVEN
            rows.append([kind, label_of[num], label_of[den], pairs.QUANTITIES[q],
                         fmt_ci(mean, lo, hi), fmt(paper, digits=3) if math.isfinite(paper)
                         else NOT_GIVEN, v])
            records.append({"ratio": kind, "numerator": num, "denominator": den, "quantity": q,
                            "mean": mean, "ci_low": lo, "ci_high": hi, "n": k, "paper": paper,
                            "paper_source": src, "prediction_low": c.get("low", math.nan),
                            "prediction_high": c.get("high", math.nan),
                            "tolerance": c.get("tolerance", math.nan),
                            "verdict": c["verdict"]})
    notes = ["Each ratio is taken per replicate (the two runs share the replicate's sample), "
             "then its mean ± the half-width of the 95 % Student-t interval across replicates. "
             "The paper's ratio is formed from its values for the same two runs, or from the "
             "reductions it states. " + SINGLE_REALISATIONS,
             "Verdict (docs/physics.md §9): whether one realisation of ours at N = 28,309 could "
             "give the paper's ratio: the prediction interval mean ± t(0.975, K−1)·"
             "√(SE² + s²·N/28,309), shown beside the verdict; consistent = the paper's ratio "
             "inside and the half-width within half the paper's effect |ratio − 1|; unresolved "
             "= inside but wider; differs = outside; no verdict on a ratio of critical-state "
             "values where either run's test did not pass in every replicate.",
             "Initial G_sec: the secant modulus at each run's first output after the start of "
             "shearing (the paper's at ε_q = 10⁻³ %)."]
    if not rows:
        notes.insert(0, "No comparable pairs of runs in this study (rough/smooth, BM/CV, "
                        "reduced G/G or crushed/uncrushed).")
    return Table("ratios", "Paired ratios between runs, beside the paper", header, rows,
                 pd.DataFrame.from_records(records, columns=[
                     "ratio", "numerator", "denominator", "quantity", "mean", "ci_low",
                     "ci_high", "n", "paper", "paper_source", "prediction_low",
                     "prediction_high", "tolerance", "verdict"]), notes)


def bm_table(ds, labels, ref) -> Table:
    """The BM runs' volume change against the air in the pore fluid, flagged per run."""
    n, ids, method, *_ = _runs(ds)
    header = ["run", "air (1 − S_r)·n₀ [%]", "largest |ε_v| [%]", "ε_v at CS [%]",
              "paper ε_v at CS [%]", "verdict", "bound active [% of steps]",
              "set by the air [% of steps]", "air criterion", "air"]
    lo_p, hi_p = (ref.get("trends", {}).get("bm_dilation_cs_range") or [math.nan, math.nan])
    paper_text = (f"{-100 * float(hi_p):.3g} to {-100 * float(lo_p):.3g}"
                  if math.isfinite(float(lo_p)) else NOT_GIVEN)
    rows, records = [], []
    k = ds.sizes.get("replicate", 1)
    for i in display_order(ds):
        if method[i] != "BM":
            continue
        cells = {q: _ens(ds, q, i) for q in ("bm_air_fraction", "vol_strain_max_abs",
                                              "vol_strain_cs", "bm_bound_active_fraction",
                                              "bm_air_bound_fraction")}
        beyond = _col(ds, "bm_beyond_air", n).reshape(n, -1)[i]
        over = [f"r{j}" for j in range(beyond.size) if beyond[j] == 1]
        flag = ("EXCEEDS the air in " + ", ".join(over)) if over else (
            "within" if np.isfinite(beyond).any() else "n/a")
        crit = _col(ds, "bm_air_criterion", n).reshape(n, -1)[i]
        crit_text = ("on" if np.nanmax(crit) == 1 else "off") if np.isfinite(crit).any() \
            else "n/a"
        ev_mean, ev_lo, ev_hi, _ = cells["vol_strain_cs"]
        # the paper's range is of dilation, |eps_v|; ours is compression positive
        v = (verdict(-ev_hi, -ev_lo, (float(lo_p), float(hi_p)), "range")
             if math.isfinite(float(lo_p)) else NOT_GIVEN)
        rows.append([labels[i], fmt_ci(*cells["bm_air_fraction"][:3], scale=0.01),
                     fmt_ci(*cells["vol_strain_max_abs"][:3], scale=0.01),
                     fmt_ci(ev_mean, ev_lo, ev_hi, scale=0.01), paper_text, v,
                     fmt_ci(*cells["bm_bound_active_fraction"][:3], scale=0.01),
                     fmt_ci(*cells["bm_air_bound_fraction"][:3], scale=0.01), crit_text, flag])
        rec = {"run": ids[i], "label": labels[i], "criterion": crit_text, "exceeds_air": ",".join(over),
               "verdict_vol_strain_cs": v}
        for q, (m, lo, hi, kk) in cells.items():
            rec.update({f"{q}_mean": m, f"{q}_ci_low": lo, f"{q}_ci_high": hi, f"{q}_n": kk})
        records.append(rec)
    notes = [f"Means over {k} replicate(s) ± the half-width of their 95 % interval. ε_v is "
             "compression positive: dilation is negative. The BM method's criterion (the "
             "paper's): |ε_v| never beyond the air in the pore fluid, (1 − S_r)·n₀ with n₀ the "
             "porosity at the start of shearing. A run flagged EXCEEDS has left the method.",
             "The bound: a step may change the volume by at most D times its axial strain; "
             "with the criterion, D is at most the air still free over the axial strain left "
             "to the final strain (docs/physics.md, \"BM method\").",
             "Paper: dilation of about 1–2 % at critical state (trends.bm_dilation_cs_range)."]
    if not rows:
        notes.insert(0, "No BM runs in this study.")
    return Table("bm", "BM runs: volume change against the air in the pore fluid", header,
                 rows, pd.DataFrame.from_records(records), notes)


# --------------------------------------------------------------------------- #
# CSL fit, scale, provenance
# --------------------------------------------------------------------------- #
def csl_table(csl: dict, ref, n_particles: int | None = None) -> Table:
    m_paper = ref.get("trends", {}).get("stress_ratio_cs_M")
    m_paper = float(m_paper) if m_paper is not None else math.nan
    conf = float(csl.get("csl_confidence", 0.95))
    g = lambda k: float(csl.get(k, math.nan))  # noqa: E731

    def ci(lo, hi):
        return f"[{fmt(g(lo))}, {fmt(g(hi))}]" if math.isfinite(g(lo)) else "n/a"

    # the paper's M by section 9's rule, from the replicates' own fits (one value each)
    m_values = np.atleast_1d(np.asarray(csl.get("csl_M_replicate_values", [g("csl_M")]),
                                        dtype=float))
    m_cmp = ({"verdict": NOT_GIVEN} if not math.isfinite(m_paper) or n_particles is None else
             comparison.compare({n_particles: m_values}, m_paper, "stress_ratio",
                                reached=not csl.get("csl_not_reached")))
    m_verdict = _verdict_text(m_cmp) if m_cmp["verdict"] != NOT_GIVEN else NOT_GIVEN
    p_ref = g("csl_p_ref")
    rows = [
        ["M (q = M p')", fmt(g("csl_M")), ci("csl_M_ci_low", "csl_M_ci_high"),
         fmt(m_paper) if math.isfinite(m_paper) else NOT_GIVEN, m_verdict],
        ["φ_cs [°] (sin φ = 3M/(6+M))", fmt(g("csl_phi_cs_deg")), "",
         fmt(friction_angle_deg(m_paper)) if math.isfinite(m_paper) else NOT_GIVEN, ""],
        ["λ (e = Γ − λ ln(p'/p_ref))", fmt(g("csl_lambda")),
         ci("csl_lambda_ci_low", "csl_lambda_ci_high"), NOT_GIVEN, NOT_GIVEN],
        [f"Γ (p_ref = {fmt(p_ref, 1e3)} kPa)", fmt(g("csl_Gamma")),
         ci("csl_Gamma_ci_low", "csl_Gamma_ci_high"), NOT_GIVEN, NOT_GIVEN],
        ["R² of the e–ln p' fit", fmt(g("csl_e_r2")), "", NOT_GIVEN, ""],
        ["end states used for M", fmt(csl.get("csl_M_n")), "", "", ""],
        ["end states used for λ, Γ", fmt(csl.get("csl_e_n")), "", "", ""],
    ]
    header = ["quantity", "this study", f"{conf:.0%} interval", "paper", "verdict"]
    data = pd.DataFrame([
        {"quantity": "M", "study": g("csl_M"), "ci_low": g("csl_M_ci_low"),
         "ci_high": g("csl_M_ci_high"), "paper": m_paper,
         "prediction_low": m_cmp.get("low", math.nan),
         "prediction_high": m_cmp.get("high", math.nan), "verdict": m_cmp["verdict"]},
        {"quantity": "phi_cs_deg", "study": g("csl_phi_cs_deg"), "ci_low": math.nan,
         "ci_high": math.nan, "paper": friction_angle_deg(m_paper), "verdict": ""},
        {"quantity": "lambda", "study": g("csl_lambda"), "ci_low": g("csl_lambda_ci_low"),
         "ci_high": g("csl_lambda_ci_high"), "paper": math.nan, "verdict": NOT_GIVEN},
        {"quantity": "Gamma", "study": g("csl_Gamma"), "ci_low": g("csl_Gamma_ci_low"),
         "ci_high": g("csl_Gamma_ci_high"), "paper": math.nan, "verdict": NOT_GIVEN},
    ])
    notes = [
        f"Status: {csl.get('csl_status', 'n/a')}.",
        "Fitted through every replicate's end state of every run it uses; the intervals "
        f"are {csl.get('csl_interval', 'over the end states')}.",
        f"Runs for M: {csl.get('csl_M_runs') or 'none'}.",
        f"Runs for λ, Γ (reference line, G = {fmt(g('csl_reference_G'), 1e9)} GPa): "
        f"{csl.get('csl_e_runs') or 'none'}.",
        f"M weighting: {csl.get('csl_M_weighting', 'n/a')} (relative: mean of q/p', every end "
        "state counts equally).",
        "The paper gives M = 0.72 (which it states as 18.8°) and no λ or Γ; its φ_cs here is "
        "computed from its M. " + SINGLE_REALISATIONS,
    ]
    if csl.get("csl_not_reached"):
        notes.append(f"Critical-state check not passed (final-window means used): "
                     f"{csl['csl_not_reached']}.")
    return Table("csl", "Critical-state line", header, rows, data, notes)


def rolling_table(csl: dict) -> Table:
    """M and phi_cs per rolling friction (csl.rolling_csl), the mu_roll at phi_cs = 30
    degrees; empty in a study without rolling resistance."""
    from demtriax.data.csl import LAB_PHI_CS_DEG, friction_for_angle  # noqa: PLC0415

    target_deg, lab_high = LAB_PHI_CS_DEG

    header = ["μ_roll", "M", "95 % interval", "φ_cs [°]", "95 % interval [°]",
              "end states", "replicates", "not at critical state"]
    levels = np.atleast_1d(np.asarray(csl.get("rolling_levels", []), dtype=float))
    if levels.size == 0:
        return Table("rolling", "Rolling resistance and M", header, [], pd.DataFrame(),
                     ["No rolling resistance in this study (material.rolling.friction and "
                      "runs.<set>.rolling_frictions are 0)."])
    col = {k: np.atleast_1d(np.asarray(csl[f"rolling_{k}"], dtype=float))
           for k in ("M", "M_ci_low", "M_ci_high", "phi_cs_deg", "phi_ci_low", "phi_ci_high",
                     "n", "replicates", "not_reached")}
    rows = [[fmt(levels[i], digits=3), fmt(col["M"][i]),
             f"[{fmt(col['M_ci_low'][i])}, {fmt(col['M_ci_high'][i])}]",
             fmt(col["phi_cs_deg"][i], digits=3),
             f"[{fmt(col['phi_ci_low'][i], digits=3)}, {fmt(col['phi_ci_high'][i], digits=3)}]",
             fmt(col["n"][i]), fmt(col["replicates"][i]), fmt(col["not_reached"][i])]
            for i in range(levels.size)]
    data = pd.DataFrame({"rolling_friction": levels, **col})
    at = {name: friction_for_angle(levels, col[key], target_deg)
          for name, key in (("mean", "phi_cs_deg"), ("from_high", "phi_ci_high"),
                            ("from_low", "phi_ci_low"))}
    if math.isfinite(at["mean"]):
        rng = [v for v in (at["from_high"], at["from_low"]) if math.isfinite(v)]
        span = (f" ({fmt(min(rng), digits=2)}–{fmt(max(rng), digits=2)} where the interval's "
                "bounds reach it)" if len(rng) == 2 else "")
        target = (f"φ_cs = {target_deg:g}° (laboratory sands: about {target_deg:g}–"
                  f"{lab_high:g}°) at μ_roll ≈ "
                  f"{fmt(at['mean'], digits=2)}{span}, linear between the levels.")
    else:
        target = (f"φ_cs does not reach {target_deg:g}° within the levels run "
                  f"(largest {fmt(np.nanmax(col['phi_cs_deg']), digits=3)}°).")
    notes = [target,
             "M per μ_roll: the fit q = M p' through the end states of the sheared runs without "
             f"crushing at that μ_roll, of the stress paths run at every μ_roll "
             f"({csl.get('rolling_paths', 'n/a') or 'none'}); its interval over the replicates' own fits (one per "
             "replicate sample, Student t with K − 1 degrees of freedom); φ_cs from "
             "sin φ = 3M/(6 + M), its interval the image of M's.",
             "The rolling spring is material.rolling (stiffness, stiffness_of, damping); the "
             "paper's spheres rotate freely (μ_roll = 0, its M = 0.72).",
             f"{int(np.nansum(col['not_reached']))} of {int(np.nansum(col['n']))} end states "
             "did not pass the critical-state test (their final-window means are used): an M "
             "from them is a lower bound where q is still rising, an upper one past a peak."]
    return Table("rolling", "Rolling resistance and M", header, rows, data, notes)



def _span(values, scale=1.0, digits=4):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "n/a (not in the study file)", math.nan, math.nan
    lo, hi = float(v.min()), float(v.max())
    text = fmt(lo, scale, digits) if math.isclose(lo, hi, rel_tol=1e-9) else \
        f"{fmt(lo, scale, digits)}–{fmt(hi, scale, digits)}"
    return text, lo, hi


def scale_table(ds, ref) -> Table:
    n = ds.sizes.get("run", 0)
    smp = ref.get("sample", {})
    col = lambda name: _col(ds, name, n)  # noqa: E731
    sheared = np.array([str(m) in SHEAR_METHODS for m in ds["stress_path"].values], dtype=bool) \
        if n else np.zeros(0, bool)
    n_txt, *_ = _span(col("sample_n_particles"), digits=6)
    _, dmin, _ = _span(col("sample_d_min"), 1e-3, 3)
    _, _, dmax = _span(col("sample_d_max"), 1e-3, 3)
    size = (f"{fmt(dmin, 1e-3, 3)}–{fmt(dmax, 1e-3, 3)}"
            if math.isfinite(dmin) and math.isfinite(dmax) else "n/a (not in the study file)")
    d50_txt, *_ = _span(col("sample_d50"), 1e-3, 3)
    # the rates applied (with an inertial number they follow p'; fixed: one value)
    _, rate_lo, _ = _span(col("strain_rate_min"), digits=3)
    _, _, rate_hi = _span(col("strain_rate_max"), digits=3)
    rate_txt = (_span(np.array([rate_lo, rate_hi]), digits=3)[0]
                if math.isfinite(rate_lo) and math.isfinite(rate_hi)
                else _span(col("strain_rate"), digits=3)[0])
    i_max = col("inertial_number_max")[sheared] if n else np.zeros(0)
    i_txt, *_ = _span(i_max, digits=2)
    paper = lambda key, scale=1.0, digits=4: (fmt(smp[key], scale, digits)  # noqa: E731
                                              if key in smp else NOT_GIVEN)
    rows = [
        ["particles N", n_txt, paper("n_particles", digits=6)],
        ["size range [mm]", size, (f"{fmt(smp['d_min_m'], 1e-3, 3)}–{fmt(smp['d_max_m'], 1e-3, 3)}"
                                   if "d_min_m" in smp and "d_max_m" in smp else NOT_GIVEN)],
        ["D50 [mm]", d50_txt, paper("d50_m", 1e-3, 3)],
        ["axial strain rate applied [1/s] (range over runs and outputs)", rate_txt,
         paper("strain_rate_per_s", digits=3)],
        ["largest inertial number I (per run, range over runs)", i_txt,
         f"< {paper('max_inertial_number', digits=2)}"],
        ["final axial strain", fmt(ds.attrs.get("final_strain")), "0.25"],
        ["runs", str(n), "8 + 1 crushing + 5 for the CSL"],
        ["replicate samples", str(ds.sizes.get("replicate", 1)), "1"],
    ]
    data = pd.DataFrame([
        {"quantity": "n_particles", "study": _span(col("sample_n_particles"))[1],
         "paper": smp.get("n_particles", math.nan)},
        {"quantity": "d_min_m", "study": dmin, "paper": smp.get("d_min_m", math.nan)},
        {"quantity": "d_max_m", "study": dmax, "paper": smp.get("d_max_m", math.nan)},
        {"quantity": "d50_m", "study": _span(col("sample_d50"))[1],
         "paper": smp.get("d50_m", math.nan)},
        {"quantity": "strain_rate_per_s", "study": (rate_hi if math.isfinite(rate_hi)
                                                    else _span(col("strain_rate"))[2]),
         "paper": smp.get("strain_rate_per_s", math.nan)},
        {"quantity": "max_inertial_number", "study": _span(i_max)[2],
         "paper": smp.get("max_inertial_number", math.nan)},
    ])
    notes = ["The paper's values are for its full-scale study; a reduced scene trades them for "
             "run time (see docs/performance.md).",
             f"The paper's quasi-static limit of I: "
             f"{paper('quasi_static_limit_inertial_number', digits=2)}."]
    return Table("scale", "Scale of the study, beside the paper", ["", "this study", "paper"],
                 rows, data, notes)


def provenance_table(ds, labels) -> Table:
    """Per run and replicate: seed, times, steps, where it ended, time step, largest I."""
    n, ids, *_ = _runs(ds)
    reps = [int(k) for k in ds["replicate"].values] if "replicate" in ds else [0]
    col = lambda name: _col(ds, name, n)  # noqa: E731
    wall, steps, dt, imax = col("wall_time_s"), col("n_steps"), col("timestep_s"), \
        col("inertial_number_max")
    cpu, pred, end = col("cpu_time_s"), col("predicted_cpu_time_s"), col("strain_end")
    stopped, cons = col("stopped_at_cs"), col("consolidation_steps")
    seeds = ds["seed"].values if "seed" in ds else np.full(len(reps), -1)
    header = ["run", "replicate", "seed", "wall time [s]", "CPU time [s]", "cost model [s]",
              "model/measured", "compression steps", "shear steps", "end strain",
              "stopped at CS", "Δt [s]", "largest I"]
    rows, records = [], []
    for i in display_order(ds):
        for j, k in enumerate(reps):
            if not math.isfinite(wall[i, j]):
                continue
            ratio = pred[i, j] / cpu[i, j] if cpu[i, j] > 0 else math.nan
            rows.append([labels[i], str(k), str(int(seeds[j])), fmt(wall[i, j], digits=4),
                         fmt(cpu[i, j], digits=4), fmt(pred[i, j], digits=4),
                         fmt(ratio, digits=3), fmt(cons[i, j], digits=9),
                         fmt(steps[i, j], digits=9), fmt(end[i, j], digits=3),
                         "yes" if stopped[i, j] == 1 else "no", fmt(dt[i, j], digits=3),
                         fmt(imax[i, j], digits=2)])
            records.append({"run": ids[i], "replicate": k, "seed": int(seeds[j]),
                            "wall_time_s": wall[i, j], "cpu_time_s": cpu[i, j],
                            "predicted_cpu_time_s": pred[i, j], "model_over_measured": ratio,
                            "consolidation_steps": cons[i, j], "n_steps": steps[i, j],
                            "strain_end": end[i, j], "stopped_at_cs": stopped[i, j],
                            "timestep_s": dt[i, j], "inertial_number_max": imax[i, j]})
    total = float(np.nansum(wall)) if n else 0.0
    return Table("provenance", "Runs: time, steps and seeds", header, rows,
                 pd.DataFrame.from_records(records, columns=[
                     "run", "replicate", "seed", "wall_time_s", "cpu_time_s",
                     "predicted_cpu_time_s", "model_over_measured", "consolidation_steps",
                     "n_steps", "strain_end", "stopped_at_cs", "timestep_s",
                     "inertial_number_max"]),
                 [f"Total wall time of the runs: {total:.4g} s (LAMMPS runs only; runs may "
                  f"have run in parallel). Versions and the commit are in the provenance "
                  f"section.", _cost_model_note(pred.ravel(), cpu.ravel())])


def _cost_model_note(pred, cpu) -> str:
    """How well the cost model (demtriax.plan.cost) predicted the measured CPU times."""
    ok = np.isfinite(pred) & np.isfinite(cpu) & (cpu > 0)
    if not ok.any():
        return "Cost model: no run has both a prediction and a measured CPU time."
    r = pred[ok] / cpu[ok]
    within = int(np.sum(np.abs(r - 1.0) <= 0.30))
    return (f"Cost model (demtriax.plan.cost) against the measured CPU time, for the steps each run "
            f"took: model/measured {np.min(r):.2f}-{np.max(r):.2f} (median {np.median(r):.2f}); "
            f"{within} of {int(ok.sum())} runs within 30 %.")


def all_tables(ds, labels, ref, csl) -> list[Table]:
    return [csl_table(csl, ref, study_particles(ds) if ds.sizes.get("run", 0) else None),
            critical_state_table(ds, labels, ref),
            micro_table(ds, labels, ref), ratio_table(ds, labels, ref), bm_table(ds, labels, ref),
            scale_table(ds, ref), rolling_table(csl),
            *_cyclic_tables(ds), provenance_table(ds, labels)]


def _cyclic_tables(ds) -> list[Table]:
    """The cyclic runs' tables (demtriax.report.cyclic): N_L per run, the CRR per kind."""
    from demtriax.report import cyclic  # noqa: PLC0415

    return [cyclic.cyclic_table(ds), cyclic.crr_table(ds)]
