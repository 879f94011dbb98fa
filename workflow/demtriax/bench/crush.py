#!/usr/bin/env python
"""Particle crushing at the validation scale: the failure criterion, the survival line and
sigma_0, on replicate ensembles, beside the paper's crushing run.

    .venv/bin/python -m demtriax.bench.crush [--config configs/bench-crush.yaml]
        [--cores 2] [--out reports/bench-crush] [--reuse]

The config is a study (a CV run and its crushing twin on K replicate samples) with
`benchmark.crush.variants`: variant name -> overrides of crushing.* (and of
sample.replicates: the same samples and more of them, the first K shared).  The study itself is
the variant `default` (the schema's crushing defaults); every variant runs it again under
the study's name, so that only its crushing run reruns (demtriax.bench.variants; with
--reuse a kept variant is reported even if the code has changed since it ran).

Per variant, as ensemble means with 95 % Student-t intervals over the replicates: N at
15 % and at the end over N_0, the crushing events, the largest relative error of the solid
volume, the paired crushed/uncrushed ratio of p' at 15 % and at the end (the runs of a
replicate share its sample), and the cost: CPU time per unit of axial strain of the
crushing run over its uncrushed twin's (paired).  Beside them the paper's N_15/N_0 =
52,898/28,309 = 1.87 and its ratio at 15 %, 0.37 (configs/reference/keishing2020.yaml).
Report: <out>/index.md, <out>/variants.csv.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from demtriax.bench import variants as variants_mod
from demtriax.core.paths import REPO, shown
from demtriax.data import stats
from demtriax.data.results import read_study
from demtriax.plan import study
from demtriax.report import reference

DEFAULT = "default"
WHERE = "benchmark.crush.variants"
# per crushing run: name in study.nc -> label
RUN_MEASURES = {
    "crush_n_ratio_15pct": "N₁₅/N₀",
    "crush_n_ratio_end": "N_end/N₀",
    "crush_events_total": "events",
    "crush_solid_volume_error": "largest |ΔV_s|/V_s",
}
RATIOS = {"ratio_p_eff_at_15pct": "p' crushed/uncrushed at 15 %",
          "ratio_p_cs": "p' crushed/uncrushed at the end"}


def measures(nc: Path) -> dict:
    """The crushing run's measures, its paired ratios and its cost, per replicate."""
    ds = read_study(nc)
    runs = [str(r) for r in ds["run"].values]
    crushed = [r for r, c in zip(runs, ds["crushing"].values) if int(c)]
    if len(crushed) != 1:
        raise SystemExit(f"{nc}: needs exactly one crushing run, has {crushed}")
    cr = crushed[0]
    out = {"run": cr}
    for name in RUN_MEASURES:
        out[name] = np.asarray(ds[name].sel(run=cr).values, dtype=float)
    pair = [str(p) for p, k in zip(ds["pair"].values, ds["pair_kind"].values)
            if str(k) == "crushed/uncrushed" and str(p).startswith(cr + "/")]
    if len(pair) != 1:
        raise SystemExit(f"{nc}: no uncrushed twin of {cr}")
    twin = pair[0].split("/", 1)[1]
    for name in RATIOS:
        out[name] = np.asarray(ds[name].sel(pair=pair[0]).values, dtype=float)
    per_strain = {r: np.asarray(ds["cpu_time_s"].sel(run=r).values, float)
                  / np.asarray(ds["strain_end"].sel(run=r).values, float) for r in (cr, twin)}
    out["cost_ratio"] = per_strain[cr] / per_strain[twin]
    out["cpu_per_strain"] = per_strain[cr]
    out["twin"] = twin
    return out


def interval(values) -> dict:
    return stats.mean_ci(np.asarray(values, dtype=float))


def _ci(d: dict, fmt: str = "{:.3g}") -> str:
    if not math.isfinite(d["mean"]):
        return "n/a"
    if not math.isfinite(d["ci_low"]):
        return fmt.format(d["mean"]) + " (1 replicate)"
    return f"{fmt.format(d['mean'])} [{fmt.format(d['ci_low'])}, {fmt.format(d['ci_high'])}]"


def verdict(d: dict, paper: float) -> str:
    """Whether the ensemble's interval holds the paper's value (one realisation of the
    paper's scene; no allowance for the paper's own scatter)."""
    if not math.isfinite(d["ci_low"]):
        return "unresolved (one replicate)"
    return "holds the paper's" if d["ci_low"] <= paper <= d["ci_high"] else (
        "below the paper's" if d["ci_high"] < paper else "above the paper's")


def reproduces(rows: list[dict], paper: dict) -> str:
    """Which variants hold both of the paper's values in their intervals, or, if none, which
    comes nearest to each."""
    both = [r["variant"] for r in rows
            if verdict(r["crush_n_ratio_15pct"], paper["n_ratio"]) == "holds the paper's"
            and verdict(r["ratio_p_eff_at_15pct"], paper["ratio"]) == "holds the paper's"]
    if both:
        return ("Reproduces the paper (both intervals hold its N₁₅/N₀ and its p' ratio at "
                f"15 %): {', '.join(both)}.")
    if not rows:
        return "No variant ran."

    def nearest(key, target):
        r = min(rows, key=lambda r: abs(math.log(max(r[key]["mean"], 1e-12) / target))
                if math.isfinite(r[key]["mean"]) else math.inf)
        return f"{r['variant']} ({r[key]['mean']:.3g} against {target:.2f})"

    return ("No variant reproduces the paper (no interval holds both its N₁₅/N₀ and its p' "
            "ratio at 15 %). Nearest on N₁₅/N₀: "
            f"{nearest('crush_n_ratio_15pct', paper['n_ratio'])}; on the p' ratio at 15 %: "
            f"{nearest('ratio_p_eff_at_15pct', paper['ratio'])}.")


def write_report(rows: list[dict], raw: dict, out: Path, source: str, code: str,
                 paper: dict, failed: list[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    flat = []
    for r in rows:
        rec = {"variant": r["variant"], "overrides": json.dumps(r["overrides"], sort_keys=True)}
        for name in (*RUN_MEASURES, *RATIOS, "cost_ratio"):
            for k in ("mean", "ci_low", "ci_high", "n"):
                rec[f"{name}_{k}"] = r[name][k]
        flat.append(rec)
    variants_mod.write_rows(out / "variants.csv", flat)
    n = raw["sample"]["n_particles"]
    k = raw["sample"]["replicates"]
    lines = [
        "# Particle crushing at the validation scale, on replicate ensembles", "",
        f"Generated by `python -m demtriax.bench.crush --config {source}`: N = {n:,}, {k} "
        f"replicate samples, CV smooth G = {float(raw['runs']['crushing']['shear_modulus']):g} Pa, "
        f"to {float(raw['shear']['final_strain']):g} of axial strain. {code}.", "",
        "Each variant runs the study's crushing run with its overrides of `crushing.*` "
        "(the default: the schema's values: the paper's σ₀ = 760 MPa, m = 4.2, d₀ = 1.29 mm, "
        "r_lim = 50 µm, the Aio sand line and the max-force criterion); its uncrushed twin "
        "(the same sample and preparation) is shared. Means with 95 % Student-t intervals "
        "over the replicates; ratios are paired per replicate. The paper: N₁₅/N₀ = "
        f"{paper['n_ratio']:.2f} (28,309 → 52,898 grains at 15 %), p' crushed/uncrushed at "
        f"15 % = {paper['ratio']:.2f}: one realisation of its scene, so an interval of ours "
        "that misses it says only that our mean differs from that one run. Cost: CPU time "
        "per unit of axial strain of the crushing run over its twin's.", "",
        "| variant | overrides | " + " | ".join(RUN_MEASURES.values()) + " | "
        + " | ".join(RATIOS.values()) + " | cost / uncrushed |",
        "|---|---|" + "---|" * (len(RUN_MEASURES) + len(RATIOS) + 1)]
    for r in rows:
        cells = [_ci(r["crush_n_ratio_15pct"]) + f" ({verdict(r['crush_n_ratio_15pct'], paper['n_ratio'])})",
                 _ci(r["crush_n_ratio_end"]), _ci(r["crush_events_total"], "{:.0f}"),
                 _ci(r["crush_solid_volume_error"], "{:.1e}"),
                 _ci(r["ratio_p_eff_at_15pct"]) + f" ({verdict(r['ratio_p_eff_at_15pct'], paper['ratio'])})",
                 _ci(r["ratio_p_cs"]), _ci(r["cost_ratio"], "{:.2f}")]
        ov = ", ".join(f"{a.split('.', 1)[1]}: {b}" for a, b in r["overrides"].items()) or "—"
        lines.append(f"| {r['variant']} | {ov} | " + " | ".join(cells) + " |")
    lines += ["", reproduces(rows, paper), ""]
    if failed:
        lines += [f"Failed variants (left out): {', '.join(failed)}", ""]
    (out / "index.md").write_text("\n".join(lines))


def main(argv=None) -> int:
    a, raw = variants_mod.command_line(__doc__, "crush", argv)
    study.load_config(raw)
    given = raw["benchmark"]["crush"]["variants"]
    bad = [f"{v}: {k}" for v, ov in given.items() for k in ov
           if not (k.startswith("crushing.") or k == "sample.replicates")]
    if bad:
        raise SystemExit(f"{a.config}: benchmark.crush.variants may override crushing.* and "
                         "sample.replicates only "
                         f"(the uncrushed twin is shared): {', '.join(bad)}")
    work = REPO / "build" / "bench" / "crush"
    rows, failed, ran = [], [], []
    for name, overrides in {DEFAULT: {}, **given}.items():
        nc = variants_mod.run_variant(raw, name, overrides, a.cores, work, WHERE, reuse=a.reuse)
        if nc is None:
            failed.append(name)
            continue
        ran.append(name)
        m = measures(nc)
        rows.append({"variant": name, "overrides": overrides,
                     **{q: interval(m[q]) for q in (*RUN_MEASURES, *RATIOS, "cost_ratio")}})
    ref = reference.load_reference()
    paper = {"n_ratio": ref["crushing"]["n_particles_at_15pct"] / ref["sample"]["n_particles"],
             "ratio": 1.0 - ref["crushing"]["p_reduction_at_15pct"]}
    write_report(rows, raw, a.out, shown(a.config), variants_mod.kept_code(raw, ran), paper,
                 failed)
    print(f"report: {a.out / 'index.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
