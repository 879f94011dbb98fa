#!/usr/bin/env python
"""A faster preparation at the same start state: preparation variants against the
reference preparation, on replicate ensembles.

    .venv/bin/python -m demtriax.bench.prep [--config configs/bench-prep.yaml
        [--config configs/bench-prep-n8400.yaml]] [--cores 2] [--out reports/bench-prep]
        [--reuse]

Each config is a study (its CV runs on K replicate samples) with `benchmark.prep.variants`:
variant name -> overrides.  The study itself is the reference (`reference`); every
variant runs it again under the study's name with its overrides, so that it prepares the
same loose samples (demtriax.bench.variants; a kept variant run by the same code with the
same overrides is not run again; with --reuse a kept variant is reported even if the code
has changed since, and the report names the code that ran it).

Per config, preparation (contact law and G) and variant, paired sample by sample against
the reference:
- the start state: e0, Z0, Z_m0, the deviatoric fabric and the mean overlap at the start of
  shearing (difference, mean and 95 % Student-t interval over the samples);
- the shear from it: p'_cs, q_cs, M_cs (relative difference);
- the cost: the steps and CPU time of the preparation (medians, and the paired ratio).
A difference is harmless when its interval contains zero and lies within the tolerance
(benchmark.prep: e0_tolerance absolute, fabric_tolerance absolute, tolerance relative for
the rest), differs when the interval excludes zero, and is unresolved otherwise.
Report: <out>/index.md, <out>/variants.csv.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from demtriax.bench import variants as variants_mod
from demtriax.core.paths import REPO, shown
from demtriax.data import stats
from demtriax.data.results import read_study
from demtriax.plan import config, study

REFERENCE = "reference"
WHERE = "benchmark.prep.variants"
# the start state (series at axial strain 0, or per-run records): name -> (label, kind)
# kind: "abs_e0" (absolute, e0_tolerance), "abs_fabric" (absolute, fabric_tolerance),
# "rel" (relative, tolerance)
START = {
    "e0": ("e₀", "abs_e0"),
    "Z0": ("Z₀", "rel"),
    "mech_coordination0": ("Z_m₀", "rel"),
    "fabric_dev0": ("φ_d₀", "abs_fabric"),
    "overlap_mean0": ("mean overlap₀ / r̄", "rel"),
}
SHEAR = {"p_cs": ("p'_cs", "rel"), "q_cs": ("q_cs", "rel"), "M_cs": ("M_cs", "rel")}
COST = ("preparation_steps", "preparation_cpu_time_s")


def per_run(nc: Path) -> dict:
    """run -> quantity -> values per replicate (NaN where a replicate lacks it)."""
    ds = read_study(nc)
    out = {}
    for i, rid in enumerate(str(r) for r in ds["run"].values):
        row = {q: np.asarray(ds[q].values[i], dtype=float)
               for q in ("e0", "Z0", *SHEAR, *COST)}
        for series in ("mech_coordination", "fabric_dev", "overlap_mean"):
            row[f"{series}0"] = np.asarray(ds[series].values[i, :, 0], dtype=float)
        row["preparation"] = str(ds["shear_modulus"].values[i])
        row["n_particles"] = float(np.nanmax(ds["sample_n_particles"].values[i]))
        row["code"] = str(ds.attrs.get("package_version", ""))
        out[rid] = row
    return out


def difference(ref, var, kind: str, tols: dict) -> dict:
    """The paired difference var - ref (relative to |ref| for kind 'rel'), its 95 %
    interval over the samples, and its verdict."""
    ref, var = np.asarray(ref, float), np.asarray(var, float)
    ok = np.isfinite(ref) & np.isfinite(var)
    if kind == "rel":
        ok &= ref != 0
        d = (var[ok] - ref[ok]) / np.abs(ref[ok])
        tol = tols["tolerance"]
    else:
        d = var[ok] - ref[ok]
        tol = tols["e0_tolerance" if kind == "abs_e0" else "fabric_tolerance"]
    ci = stats.mean_ci(d)
    if ci["n"] < 2:
        return {**ci, "tol": tol, "verdict": "unresolved (fewer than 2 pairs)"}
    contains = ci["ci_low"] <= 0.0 <= ci["ci_high"]
    inside = -tol <= ci["ci_low"] and ci["ci_high"] <= tol
    verdict = ("harmless" if contains and inside else
               "differs" if not contains else "unresolved (interval wider than the tolerance)")
    return {**ci, "tol": tol, "verdict": verdict}


def cost_rows(ref: dict, var: dict) -> dict:
    """Steps and CPU time of the preparation: medians, ranges, and the paired ratio
    reference / variant (higher is cheaper) with its interval."""
    out = {}
    for c in COST:
        r, v = np.asarray(ref[c], float), np.asarray(var[c], float)
        ok = np.isfinite(r) & np.isfinite(v) & (v > 0)
        ratio = stats.mean_ci(r[ok] / v[ok])
        out[c] = {"ref_median": float(np.nanmedian(r)), "var_median": float(np.nanmedian(v)),
                  "var_min": float(np.nanmin(v)), "var_max": float(np.nanmax(v)),
                  "ref_min": float(np.nanmin(r)), "ref_max": float(np.nanmax(r)),
                  "median_ratio": float(np.nanmedian(r) / np.nanmedian(v)),
                  "ratio_mean": ratio["mean"], "ratio_lo": ratio["ci_low"],
                  "ratio_hi": ratio["ci_high"]}
    return out


def compare(ref: dict, var: dict, tols: dict) -> list[dict]:
    rows = []
    for rid in sorted(ref):
        if rid not in var:
            continue
        row = {"run": rid, "n_particles": ref[rid]["n_particles"],
               "replicates": int(np.isfinite(ref[rid]["e0"]).sum())}
        for q, (_, kind) in {**START, **SHEAR}.items():
            row[q] = difference(ref[rid][q], var[rid][q], kind, tols)
            row[q]["ref_mean"] = float(np.nanmean(ref[rid][q]))
        row["cost"] = cost_rows(ref[rid], var[rid])
        rows.append(row)
    return rows


def _diff_text(d: dict, kind: str) -> str:
    if not math.isfinite(d["mean"]):
        return "n/a"
    if kind == "rel":
        return (f"{100 * d['mean']:+.1f} % [{100 * d['ci_low']:+.1f}, {100 * d['ci_high']:+.1f}] "
                f"{d['verdict']}")
    return f"{d['mean']:+.4f} [{d['ci_low']:+.4f}, {d['ci_high']:+.4f}] {d['verdict']}"


def write_report(sections: list, out: Path, sources: list[str], reuse: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    flat = []
    for sec in sections:
        for name, (ov, rows) in sec["results"].items():
            for r in rows:
                rec = {"study": sec["study"], "variant": name,
                       "overrides": json.dumps(ov, sort_keys=True), "run": r["run"],
                       "n_particles": int(r["n_particles"]), "replicates": r["replicates"]}
                for q in (*START, *SHEAR):
                    rec.update({f"{q}_ref_mean": r[q]["ref_mean"], f"{q}_diff": r[q]["mean"],
                                f"{q}_lo": r[q]["ci_low"], f"{q}_hi": r[q]["ci_high"],
                                f"{q}_verdict": r[q]["verdict"]})
                for c, v in r["cost"].items():
                    rec.update({f"{c}_{k}": x for k, x in v.items()})
                flat.append(rec)
    variants_mod.write_rows(out / "variants.csv", flat)
    lines = ["# Preparation: fewer steps at the same start state, on replicate ensembles", "",
             "Generated by `python -m demtriax.bench.prep "
             + " ".join(f"--config {s}" for s in sources) + "`."
             + (" Kept variants were reported with `--reuse`: see the code each ran." if reuse
                else ""), "",
             "The reference is the study itself: each loose sample compressed to σ'₀ alone. "
             "Each variant prepares the same loose samples with its overrides. Differences are "
             "paired, sample by sample: variant − reference (relative for Z, overlaps, "
             "stresses and M; absolute for e₀ and the fabric), mean and 95 % Student-t "
             "interval over the samples. **harmless**: the interval contains zero and lies "
             "within the tolerance; **differs**: it excludes zero; **unresolved**: it contains "
             "zero but reaches beyond the tolerance. The start state is that of the CV run "
             "(its series at ε_a = 0, after the switch to μ_shear). Steps and CPU time are "
             "the preparations', measured in the same benchmark on the same machine; ratio = "
             "reference / variant (higher is cheaper).", ""]
    for sec in sections:
        tol = sec["tols"]
        lines += [f"## {sec['study']}: N = {sec['n']:,}, {sec['k']} samples", "",
                  f"Tolerances: e₀ ±{tol['e0_tolerance']:g}, φ_d₀ ±{tol['fabric_tolerance']:g}, "
                  f"the rest ±{100 * tol['tolerance']:g} %. Code: {sec['code']}.", ""]
        lines += ["### Cost of the preparations", "",
                  "| variant | preparation (run) | steps: reference median (range) | steps: "
                  "variant median (range) | steps ratio of medians | paired steps ratio | "
                  "CPU-s: reference / variant median | paired CPU ratio |",
                  "|---|---|---|---|---|---|---|---|"]
        for name, (_, rows) in sec["results"].items():
            for r in rows:
                s, c = r["cost"]["preparation_steps"], r["cost"]["preparation_cpu_time_s"]
                lines.append(
                    f"| {name} | {r['run']} | {s['ref_median']:,.0f} ({s['ref_min']:,.0f}–"
                    f"{s['ref_max']:,.0f}) | {s['var_median']:,.0f} ({s['var_min']:,.0f}–"
                    f"{s['var_max']:,.0f}) | {s['median_ratio']:.2f} | {s['ratio_mean']:.2f} "
                    f"[{s['ratio_lo']:.2f}, {s['ratio_hi']:.2f}] | {c['ref_median']:.0f} / "
                    f"{c['var_median']:.0f} | {c['ratio_mean']:.2f} [{c['ratio_lo']:.2f}, "
                    f"{c['ratio_hi']:.2f}] |")
        lines += ["", "### Start state", "",
                  "| variant | run | " + " | ".join(lab for lab, _ in START.values()) + " |",
                  "|---|---|" + "---|" * len(START)]
        for name, (_, rows) in sec["results"].items():
            for r in rows:
                lines.append(f"| {name} | {r['run']} | " + " | ".join(
                    _diff_text(r[q], kind) for q, (_, kind) in START.items()) + " |")
        lines += ["", "Reference means: " + "; ".join(
            f"{r['run']}: e₀ {r['e0']['ref_mean']:.4f}, Z₀ {r['Z0']['ref_mean']:.3f}, Z_m₀ "
            f"{r['mech_coordination0']['ref_mean']:.3f}"
            for r in next(iter(sec["results"].values()))[1]) + ".", "",
                  "### The shear from each start (at 25 % axial strain)", "",
                  "| variant | run | " + " | ".join(lab for lab, _ in SHEAR.values()) + " |",
                  "|---|---|" + "---|" * len(SHEAR)]
        for name, (_, rows) in sec["results"].items():
            for r in rows:
                lines.append(f"| {name} | {r['run']} | " + " | ".join(
                    _diff_text(r[q], kind) for q, (_, kind) in SHEAR.items()) + " |")
        lines.append("")
        if sec["failed"]:
            lines += [f"Failed variants: {', '.join(sec['failed'])}", ""]
    (out / "index.md").write_text("\n".join(lines))


def run_config(path: Path, cores: int, reuse: bool) -> dict:
    raw = config.read_yaml(path)
    if not (raw.get("benchmark") or {}).get("prep"):
        raise SystemExit(f"{path}: no benchmark.prep section (variant name -> overrides)")
    cfg = study.load_config(raw)
    bench = cfg["benchmark"]["prep"]
    work = REPO / "build" / "bench" / "prep"
    ref_nc = variants_mod.run_variant(raw, REFERENCE, {}, cores, work, WHERE, reuse=reuse)
    if ref_nc is None:
        raise SystemExit(f"{path}: the reference failed: nothing to compare with")
    ref = per_run(ref_nc)
    results, failed = {}, []
    for name, overrides in raw["benchmark"]["prep"]["variants"].items():
        nc = variants_mod.run_variant(raw, name, overrides, cores, work, WHERE, reuse=reuse)
        if nc is None:
            failed.append(name)
            continue
        results[name] = (overrides, compare(ref, per_run(nc), bench))
    return {"study": cfg["study"], "n": int(cfg["sample"]["n_particles"]),
            "k": int(cfg["sample"]["replicates"]), "tols": bench, "results": results,
            "failed": failed, "code": variants_mod.kept_code(raw, [REFERENCE, *results])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--config", type=Path, action="append")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--out", type=Path, default=REPO / "reports" / "bench-prep")
    ap.add_argument("--reuse", action="store_true",
                    help="report kept variants even if the code has changed since they ran")
    a = ap.parse_args(argv)
    configs = a.config or [REPO / "configs" / "bench-prep.yaml"]
    sections = [run_config(c, a.cores, a.reuse) for c in configs]
    write_report(sections, a.out, [shown(c) for c in configs], a.reuse)
    print(f"report: {a.out / 'index.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
