"""The report's tables: this study beside the paper (values from the reference file).

Every table is a ``Table``: a title, display header and rows (strings), the
same content as a machine-readable ``pandas.DataFrame`` (numbers in SI units,
the paper's values exactly as in the reference file) and notes.

* ``critical_state_table``: per run, p'_cs, q_cs, M_cs, e_cs, Z, Z_m, φ_d at
  critical state, overlaps -- each beside the paper's value (a number, a range
  or a bound; "—" where the paper gives none);
* ``ratio_table``: rough/smooth, BM/CV, reduced-G/G and crushing/no-crushing
  ratios between this study's runs, beside the paper's ratio;
* ``csl_table``: the critical-state-line fit (M with its interval, λ, Γ);
* ``scale_table``: the scale of the study (N, size range, d50, rate, I);
* ``provenance_table``: per run, wall time, steps, time step, versions, commit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .csl import SHEAR_METHODS, friction_angle_deg
from .figures import display_order
from .reference import paper_run
from .paths import REPO

__all__ = ["Table", "fmt", "critical_state_table", "ratio_table", "csl_table", "scale_table",
           "provenance_table", "all_tables", "NOT_GIVEN"]

NOT_GIVEN = "—"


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


def _col(ds, name, n, dtype=float):
    if name in ds:
        return ds[name].values.astype(dtype)
    return np.full(n, np.nan)


def _runs(ds):
    n = ds.sizes.get("run", 0)
    return (n, [str(r) for r in ds["run"].values], [str(m) for m in ds["method"].values],
            [str(c) for c in ds["contact"].values], ds["shear_modulus"].values.astype(float),
            ds["crushing"].values.astype(int))


# --------------------------------------------------------------------------- #
# critical state, per run
# --------------------------------------------------------------------------- #
# key, header, study variable, scale, unit
_CS_QUANTITIES = [
    ("p_cs", "p'_cs [MPa]", "p_cs", 1e6, "Pa"),
    ("q_cs", "q_cs [MPa]", "q_cs", 1e6, "Pa"),
    ("M_cs", "M_cs", "M_cs", 1.0, "1"),
    ("e_cs", "e_cs", "e_cs", 1.0, "1"),
    ("Z_cs", "Z at CS", "coordination_cs", 1.0, "1"),
    ("Zm_cs", "Z_m at CS", "mech_coordination_cs", 1.0, "1"),
    ("phid_cs", "φ_d at CS", "fabric_dev_cs", 1.0, "1"),
    ("overlap_mean_cs", "mean overlap at CS [%]", "overlap_mean_cs", 0.01, "1"),
    ("overlap_max_peak", "largest overlap [%]", "overlap_max_peak", 0.01, "1"),
]


def _paper_cs(ref, quantity, method, contact, g, crushing):
    """(value, low, high, relation, source) of the paper for one run's quantity, or None."""
    trends = ref.get("trends", {})
    undrained = method in ("CV", "BM") and not crushing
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
    ranges = {"Z_cs": "coordination_cs_range", "Zm_cs": "mech_coordination_cs_range",
              "phid_cs": "fabric_dev_cs_range"}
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


def _shown_path(path) -> str:
    """A path relative to the project if inside it (no machine-specific prefix)."""
    if not path:
        return "n/a"
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def critical_state_table(ds, labels, ref) -> Table:
    n, ids, method, contact, g, crush = _runs(ds)
    reached = _col(ds, "cs_reached", n)
    header = ["run"]
    groups = [("", 1)]
    for _, head, *_ in _CS_QUANTITIES:
        header += ["this study", "paper"]
        groups.append((head, 2))
    header.append("CS reached")
    groups.append(("", 1))
    rows, records = [], []
    for i in display_order(ds):
        row = [labels[i]]
        for key, _, var, scale, unit in _CS_QUANTITIES:
            ours = _col(ds, var, n)[i]
            p = _paper_cs(ref, key, method[i], contact[i], g[i], crush[i])
            row += [fmt(ours, scale), _paper_text(p, scale)]
            v, lo, hi, rel, src = p if p is not None else (math.nan,) * 3 + ("", "")
            records.append({"run": ids[i], "label": labels[i], "quantity": key, "unit": unit,
                            "study": float(ours), "paper": v, "paper_low": lo, "paper_high": hi,
                            "paper_relation": rel, "paper_source": src,
                            "study_over_paper": float(ours) / v if rel == "=" and v else math.nan})
        r = reached[i]
        row.append("n/a" if not math.isfinite(r) else ("yes" if int(r) else "no"))
        rows.append(row)
    notes = [
        "Critical state (CS): means over each run's final axial-strain window; 'CS reached' "
        "says whether the rates over that window passed the critical-state check.",
        "Paper values: full scale (28,309 spheres); p'_cs and q_cs per run where the text gives "
        "them; M = 0.72 for all runs; the ranges and bounds of Z, Z_m, φ_d and the overlaps are "
        "over the paper's eight undrained runs. — : the paper gives no value.",
        f"Reference file: {_shown_path(ref.get('_path'))}",
    ]
    return Table("cs_comparison", "Critical state per run, beside the paper", header, rows,
                 pd.DataFrame.from_records(records, columns=[
                     "run", "label", "quantity", "unit", "study", "paper", "paper_low",
                     "paper_high", "paper_relation", "paper_source", "study_over_paper"]),
                 notes, groups)


# --------------------------------------------------------------------------- #
# ratios between runs
# --------------------------------------------------------------------------- #
def _pairs(ds):
    """(kind, numerator index, denominator index) of the comparable pairs of runs."""
    n, _, method, contact, g, crush = _runs(ds)
    und = [i for i in display_order(ds) if method[i] in ("CV", "BM")]
    same_g = lambda i, j: math.isclose(g[i], g[j], rel_tol=1e-9)  # noqa: E731
    out = []
    for i in und:
        for j in und:
            if crush[i] or crush[j]:
                continue
            if contact[i] == "rough" and contact[j] == "smooth" and method[i] == method[j] \
                    and same_g(i, j):
                out.append(("rough/smooth", i, j))
            if method[i] == "BM" and method[j] == "CV" and contact[i] == contact[j] and same_g(i, j):
                out.append(("BM/CV", i, j))
            if method[i] == method[j] and contact[i] == contact[j] and g[i] < g[j] \
                    and not same_g(i, j):
                out.append(("reduced G/G", i, j))
    for i in und:
        if crush[i]:
            for j in und:
                if not crush[j] and method[i] == method[j] and contact[i] == contact[j] \
                        and same_g(i, j):
                    out.append(("crushing/no crushing", i, j))
    kinds = ("rough/smooth", "BM/CV", "reduced G/G", "crushing/no crushing")
    return sorted(out, key=lambda t: kinds.index(t[0]))


def _value_at_strain(ds, name, i, strain):
    x = ds["axial_strain"].values.astype(float)
    y = ds[name].values[i].astype(float)
    ok = np.isfinite(y)
    if not ok.any() or strain < x[ok][0] or strain > x[ok][-1]:
        return math.nan
    return float(np.interp(strain, x[ok], y[ok]))


def ratio_table(ds, labels, ref) -> Table:
    n, ids, method, contact, g, crush = _runs(ds)
    trends = ref.get("trends", {})
    crushing = ref.get("crushing", {})
    header = ["ratio", "numerator", "denominator", "quantity", "this study", "paper"]
    rows, records = [], []
    for kind, i, j in _pairs(ds):
        quantities = []
        if kind == "crushing/no crushing":
            a = _value_at_strain(ds, "p_eff", i, 0.15)
            b = _value_at_strain(ds, "p_eff", j, 0.15)
            red = crushing.get("p_reduction_at_15pct")
            quantities.append(("p' at 15 % axial strain", a / b if b else math.nan,
                               1.0 - float(red) if red is not None else math.nan,
                               "1 - crushing.p_reduction_at_15pct" if red is not None else ""))
        else:
            pi = paper_run(ref, method[i], contact[i], g[i], crush[i])
            pj = paper_run(ref, method[j], contact[j], g[j], crush[j])
            for q, label in (("p_cs", "p'_cs"), ("q_cs", "q_cs")):
                key = f"{q}_Pa"
                ours = _col(ds, q, n)
                paper = (float(pi[key]) / float(pj[key])
                         if pi is not None and pj is not None and key in pi and key in pj
                         else math.nan)
                quantities.append((label, ours[i] / ours[j] if ours[j] else math.nan, paper,
                                   f"runs[].{key}" if math.isfinite(paper) else ""))
            red_key = {"rough/smooth": "rough_initial_stiffness_reduction",
                       "reduced G/G": "reduced_G_initial_stiffness_reduction"}.get(kind)
            gs = _col(ds, "G_sec_initial", n)
            red = trends.get(red_key) if red_key else None
            quantities.append(("initial G_sec", gs[i] / gs[j] if gs[j] else math.nan,
                               1.0 - float(red) if red is not None else math.nan,
                               f"1 - trends.{red_key}" if red is not None else ""))
        for label, ours, paper, src in quantities:
            rows.append([kind, labels[i], labels[j], label, fmt(ours, digits=3),
                         fmt(paper, digits=3) if math.isfinite(paper) else NOT_GIVEN])
            records.append({"ratio": kind, "numerator": ids[i], "denominator": ids[j],
                            "quantity": label, "study": float(ours), "paper": float(paper),
                            "paper_source": src})
    notes = ["Pairs differ in one thing only (contact, method, G or crushing). The paper's ratio "
             "is formed from its values for the same two runs (reference file), or from the "
             "reductions it states; — : the paper gives no value for that pair.",
             "Initial G_sec: the secant modulus at each run's first sample after the start of "
             "shearing (the paper's at ε_q = 10⁻³ %)."]
    if not rows:
        notes.insert(0, "No comparable pairs of runs in this study (rough/smooth, BM/CV, "
                        "reduced G/G or crushing/no crushing).")
    return Table("ratios", "Ratios between runs, beside the paper", header, rows,
                 pd.DataFrame.from_records(records, columns=["ratio", "numerator", "denominator",
                                                             "quantity", "study", "paper",
                                                             "paper_source"]), notes)


# --------------------------------------------------------------------------- #
# CSL fit, scale, provenance
# --------------------------------------------------------------------------- #
def csl_table(csl: dict, ref) -> Table:
    m_paper = ref.get("trends", {}).get("stress_ratio_cs_M")
    m_paper = float(m_paper) if m_paper is not None else math.nan
    conf = float(csl.get("csl_confidence", 0.95))
    g = lambda k: float(csl.get(k, math.nan))  # noqa: E731

    def ci(lo, hi):
        return f"[{fmt(g(lo))}, {fmt(g(hi))}]" if math.isfinite(g(lo)) else "n/a"

    p_ref = g("csl_p_ref")
    rows = [
        ["M (q = M p')", fmt(g("csl_M")), ci("csl_M_ci_low", "csl_M_ci_high"),
         fmt(m_paper) if math.isfinite(m_paper) else NOT_GIVEN],
        ["φ_cs [°] (sin φ = 3M/(6+M))", fmt(g("csl_phi_cs_deg")), "",
         fmt(friction_angle_deg(m_paper)) if math.isfinite(m_paper) else NOT_GIVEN],
        ["λ (e = Γ − λ ln(p'/p_ref))", fmt(g("csl_lambda")),
         ci("csl_lambda_ci_low", "csl_lambda_ci_high"), NOT_GIVEN],
        [f"Γ (p_ref = {fmt(p_ref, 1e3)} kPa)", fmt(g("csl_Gamma")),
         ci("csl_Gamma_ci_low", "csl_Gamma_ci_high"), NOT_GIVEN],
        ["R² of the e–ln p' fit", fmt(g("csl_e_r2")), "", NOT_GIVEN],
        ["end states used for M", fmt(csl.get("csl_M_n")), "", ""],
        ["end states used for λ, Γ", fmt(csl.get("csl_e_n")), "", ""],
    ]
    header = ["quantity", "this study", f"{conf:.0%} interval", "paper"]
    data = pd.DataFrame([
        {"quantity": "M", "study": g("csl_M"), "ci_low": g("csl_M_ci_low"),
         "ci_high": g("csl_M_ci_high"), "paper": m_paper},
        {"quantity": "phi_cs_deg", "study": g("csl_phi_cs_deg"), "ci_low": math.nan,
         "ci_high": math.nan, "paper": friction_angle_deg(m_paper)},
        {"quantity": "lambda", "study": g("csl_lambda"), "ci_low": g("csl_lambda_ci_low"),
         "ci_high": g("csl_lambda_ci_high"), "paper": math.nan},
        {"quantity": "Gamma", "study": g("csl_Gamma"), "ci_low": g("csl_Gamma_ci_low"),
         "ci_high": g("csl_Gamma_ci_high"), "paper": math.nan},
    ])
    notes = [
        f"Status: {csl.get('csl_status', 'n/a')}.",
        f"Runs for M: {csl.get('csl_M_runs') or 'none'}.",
        f"Runs for λ, Γ (reference line, G = {fmt(g('csl_reference_G'), 1e9)} GPa): "
        f"{csl.get('csl_e_runs') or 'none'}.",
        f"M weighting: {csl.get('csl_M_weighting', 'n/a')} (relative: mean of q/p', every end "
        f"state counts equally); t interval with n − 1 degrees of freedom.",
        "The paper gives M = 0.72 (which it states as 18.8°) and no λ or Γ; its φ_cs here is "
        "computed from its M.",
    ]
    if csl.get("csl_not_reached"):
        notes.append(f"Critical-state check not passed (final-window means used): "
                     f"{csl['csl_not_reached']}.")
    return Table("csl", "Critical-state line", header, rows, data, notes)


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
    sheared = np.array([str(m) in SHEAR_METHODS for m in ds["method"].values], dtype=bool) \
        if n else np.zeros(0, bool)
    n_txt, *_ = _span(col("sample_n_particles"), digits=6)
    _, dmin, _ = _span(col("sample_d_min"), 1e-3, 3)
    _, _, dmax = _span(col("sample_d_max"), 1e-3, 3)
    size = (f"{fmt(dmin, 1e-3, 3)}–{fmt(dmax, 1e-3, 3)}"
            if math.isfinite(dmin) and math.isfinite(dmax) else "n/a (not in the study file)")
    d50_txt, *_ = _span(col("sample_d50"), 1e-3, 3)
    rate_txt, *_ = _span(col("strain_rate"), digits=3)
    i_max = col("inertial_number_max")[sheared] if n else np.zeros(0)
    i_txt, *_ = _span(i_max, digits=2)
    paper = lambda key, scale=1.0, digits=4: (fmt(smp[key], scale, digits)  # noqa: E731
                                              if key in smp else NOT_GIVEN)
    rows = [
        ["particles N", n_txt, paper("n_particles", digits=6)],
        ["size range [mm]", size, (f"{fmt(smp['d_min_m'], 1e-3, 3)}–{fmt(smp['d_max_m'], 1e-3, 3)}"
                                   if "d_min_m" in smp and "d_max_m" in smp else NOT_GIVEN)],
        ["D50 [mm]", d50_txt, paper("d50_m", 1e-3, 3)],
        ["axial strain rate [1/s]", rate_txt, paper("strain_rate_per_s", digits=3)],
        ["largest inertial number I (per run, range over runs)", i_txt,
         f"< {paper('max_inertial_number', digits=2)}"],
        ["final axial strain", fmt(ds.attrs.get("final_strain")), "0.25"],
        ["runs", str(n), "8 + 1 crushing + 5 for the CSL"],
    ]
    data = pd.DataFrame([
        {"quantity": "n_particles", "study": _span(col("sample_n_particles"))[1],
         "paper": smp.get("n_particles", math.nan)},
        {"quantity": "d_min_m", "study": dmin, "paper": smp.get("d_min_m", math.nan)},
        {"quantity": "d_max_m", "study": dmax, "paper": smp.get("d_max_m", math.nan)},
        {"quantity": "d50_m", "study": _span(col("sample_d50"))[1],
         "paper": smp.get("d50_m", math.nan)},
        {"quantity": "strain_rate_per_s", "study": _span(col("strain_rate"))[2],
         "paper": smp.get("strain_rate_per_s", math.nan)},
        {"quantity": "max_inertial_number", "study": _span(i_max)[2],
         "paper": smp.get("max_inertial_number", math.nan)},
    ])
    notes = ["The paper's values are for its full-scale study; a reduced scene trades them for "
             "run time (see the README).",
             f"The paper's quasi-static limit of I: "
             f"{paper('quasi_static_limit_inertial_number', digits=2)}."]
    return Table("scale", "Scale of the study, beside the paper", ["", "this study", "paper"],
                 rows, data, notes)


def provenance_table(ds, labels) -> Table:
    n, ids, *_ = _runs(ds)
    col = lambda name: _col(ds, name, n)  # noqa: E731
    sval = lambda name, i: str(ds[name].values[i]) if name in ds else "n/a"  # noqa: E731
    wall, steps, dt, imax = col("wall_time_s"), col("n_steps"), col("timestep_s"), \
        col("inertial_number_max")
    cpu, pred, end = col("cpu_time_s"), col("predicted_cpu_time_s"), col("strain_end")
    header = ["run", "label", "wall time [s]", "CPU time [s]", "cost model [s]",
              "model/measured", "steps", "end strain", "steps/s", "Δt [s]", "largest I", "seed",
              "LAMMPS", "package", "commit", "config hash"]
    rows, records = [], []
    for i in display_order(ds):
        rate = steps[i] / wall[i] if wall[i] > 0 else math.nan
        ratio = pred[i] / cpu[i] if cpu[i] > 0 else math.nan
        rows.append([ids[i], labels[i], fmt(wall[i], digits=4), fmt(cpu[i], digits=4),
                     fmt(pred[i], digits=4), fmt(ratio, digits=3), fmt(steps[i], digits=9),
                     fmt(end[i], digits=3),
                     fmt(rate, digits=3), fmt(dt[i], digits=3), fmt(imax[i], digits=2),
                     sval("seed", i), sval("lammps_version", i), sval("package_version", i),
                     sval("git_commit", i), sval("config_hash", i)])
        records.append({"run": ids[i], "wall_time_s": wall[i], "cpu_time_s": cpu[i],
                        "predicted_cpu_time_s": pred[i], "model_over_measured": ratio,
                        "n_steps": steps[i], "strain_end": end[i],
                        "steps_per_s": rate, "timestep_s": dt[i], "inertial_number_max": imax[i],
                        "seed": sval("seed", i), "lammps_version": sval("lammps_version", i),
                        "package_version": sval("package_version", i),
                        "git_commit": sval("git_commit", i), "config_hash": sval("config_hash", i)})
    total = float(np.nansum(wall)) if n else 0.0
    return Table("provenance", "Runs: wall time and provenance", header, rows,
                 pd.DataFrame.from_records(records, columns=[
                     "run", "wall_time_s", "cpu_time_s", "predicted_cpu_time_s",
                     "model_over_measured", "n_steps", "strain_end", "steps_per_s", "timestep_s",
                     "inertial_number_max", "seed", "lammps_version", "package_version",
                     "git_commit", "config_hash"]),
                 [f"Total wall time of the runs: {total:.4g} s (LAMMPS runs only; runs may "
                  f"have run in parallel).", _cost_model_note(pred, cpu)])


def _cost_model_note(pred, cpu) -> str:
    """How well the cost model (demtriax.cost) predicted the measured CPU times."""
    ok = np.isfinite(pred) & np.isfinite(cpu) & (cpu > 0)
    if not ok.any():
        return "Cost model: no run has both a prediction and a measured CPU time."
    r = pred[ok] / cpu[ok]
    within = int(np.sum(np.abs(r - 1.0) <= 0.30))
    return (f"Cost model (demtriax.cost) against the measured CPU time, for the steps each run "
            f"took: model/measured {np.min(r):.2f}-{np.max(r):.2f} (median {np.median(r):.2f}); "
            f"{within} of {int(ok.sum())} runs within 30 %.")


def all_tables(ds, labels, ref, csl) -> list[Table]:
    return [csl_table(csl, ref), critical_state_table(ds, labels, ref),
            ratio_table(ds, labels, ref), scale_table(ds, ref), provenance_table(ds, labels)]
