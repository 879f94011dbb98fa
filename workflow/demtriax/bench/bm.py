#!/usr/bin/env python
"""BM sensitivity: the bound on the dilatancy rate, S_r, the air criterion, the 1/2 of
Appendix A and the time step, on replicate ensembles.

    .venv/bin/python -m demtriax.bench.bm [--config configs/bench-bm.yaml] [--cores 2]
        [--out reports/bench-bm] [--reuse]

The config is a study (its runs: CV and BM, on K replicates) with `benchmark.bm.variants`:
variant name -> overrides.  Every variant, the study itself first (`default`), is run
through the workflow under the study's name, so a variant that changes only bm.* reruns
only the BM runs (the samples, preparations and CV runs are reused).  After each variant
its study.nc is kept as results/<study>/variants/<variant>.nc with a record of its config
and code; a kept file whose config and code are unchanged is not run again, so an
interrupted benchmark goes on from the next variant (demtriax.bench.variants).

Per variant and BM run it reports, as ensemble means with 95 % Student-t intervals:
eps_v at critical state, the largest |eps_v| against the air (1 - S_r) n0, p'_cs, the
paired BM/CV ratio of p'_cs (per replicate, the runs share the sample), the share of steps
with the bound active and with the air criterion setting it.  For the time-step variants
it gives the paired difference of eps_v at critical state from the default against the
default's own interval.  Report: <out>/index.md, variants.csv, bm_sensitivity.png.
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

DEFAULT = "default"
QUANTITIES = {
    "vol_strain_cs": ("ε_v at CS [%]", 100.0),
    "vol_strain_max_abs": ("largest |ε_v| [%]", 100.0),
    "bm_air_fraction": ("air (1 − S_r)·n₀ [%]", 100.0),
    "bm_air_used": ("largest |ε_v| / air", 1.0),
    "bm_beyond_air": ("replicates beyond the air [%]", 100.0),
    "p_cs": ("p'_cs [MPa]", 1e-6),
    "bm_bound_active_fraction": ("bound active [% of steps]", 100.0),
    "bm_air_bound_fraction": ("air set the bound [% of steps]", 100.0),
}


def variants(raw: dict) -> dict[str, dict]:
    """name -> overrides, the default first, then the variants that touch only bm.* (they
    rerun only the BM runs), then the others."""
    given = raw["benchmark"]["bm"]["variants"]
    order = sorted(given, key=lambda v: not all(k.startswith("bm.") for k in given[v]))
    return {DEFAULT: {}, **{v: given[v] for v in order}}


def variant_config(raw: dict, overrides: dict) -> dict:
    return variants_mod.variant_config(raw, overrides, "benchmark.bm.variants")


def summarise(name: str, overrides: dict, nc: Path) -> list[dict]:
    ds = read_study(nc)
    rows = []
    runs = [str(r) for r in ds["run"].values]
    for i, rid in enumerate(runs):
        if str(ds["stress_path"].values[i]) != "BM":
            continue
        row = {"variant": name, "overrides": json.dumps(overrides, sort_keys=True),
               "run": rid, "shear_modulus": float(ds["shear_modulus"].values[i]),
               "contact": str(ds["contact"].values[i])}
        # the ensemble statistics study.nc carries (demtriax.data.gather), and the values per
        # replicate for the paired differences
        for q in QUANTITIES:
            for stat in ("mean", "ci_low", "ci_high"):
                row[f"{q}_{stat}"] = float(ds[f"{q}_{stat}"].values[i])
            row[f"{q}_values"] = [float(v) for v in np.asarray(ds[q].values[i], dtype=float)]
        d = np.asarray(ds["bm_max_dilatancy_rate"].values[i], dtype=float)   # one per run
        row["bm_max_dilatancy_rate"] = float(d[np.isfinite(d)][0]) if np.isfinite(d).any() \
            else math.nan
        row["exceeds_air"] = int(np.nanmax(ds["bm_beyond_air"].values[i]) == 1)
        # the paired BM/CV ratio of p'_cs
        kinds = [str(k) for k in ds["pair_kind"].values] if "pair" in ds.dims else []
        for m, kind in enumerate(kinds):
            if kind == "BM/CV" and str(ds["numerator"].values[m]) == rid:
                row.update({f"ratio_{stat}": float(ds[f"ratio_p_cs_{stat}"].values[m])
                            for stat in ("mean", "ci_low", "ci_high")})
        rows.append(row)
    return rows


def _fmt(row, q, scale, digits=3):
    m, lo, hi = row[f"{q}_mean"], row[f"{q}_ci_low"], row[f"{q}_ci_high"]
    if not math.isfinite(m):
        return "n/a"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{m * scale:.{digits}g}"
    return f"{m * scale:.{digits}g} ± {0.5 * (hi - lo) * scale:.2g}"


def _ratio(row):
    if "ratio_mean" not in row or not math.isfinite(row["ratio_mean"]):
        return "n/a"
    return (f"{row['ratio_mean']:.3g} [{row['ratio_ci_low']:.3g}, "
            f"{row['ratio_ci_high']:.3g}]")


def timestep_check(rows: list[dict]) -> list[str]:
    """Paired differences of eps_v at CS of the f variants from the default, per BM run."""
    out = []
    base = {r["run"]: r for r in rows if r["variant"] == DEFAULT}
    for r in rows:
        if not r["variant"].startswith("f") or r["run"] not in base:
            continue
        b = base[r["run"]]
        d = np.asarray(r["vol_strain_cs_values"]) - np.asarray(b["vol_strain_cs_values"])
        s = stats.mean_ci(d)
        half = 0.5 * (b["vol_strain_cs_ci_high"] - b["vol_strain_cs_ci_low"])
        within = abs(s["mean"]) < half
        out.append(f"| {r['variant']} | {r['run']} | {100 * s['mean']:+.3g} "
                   f"[{100 * s['ci_low']:+.3g}, {100 * s['ci_high']:+.3g}] | "
                   f"{100 * half:.2g} | {'yes' if within else 'no'} |")
    return out


def where_the_fluid_acts(rows: list[dict]) -> list[str]:
    """The share of steps on which the bound, not the fluid law, set the volume change."""
    def span(rr):
        v = [100 * r["bm_bound_active_fraction_mean"] for r in rr
             if math.isfinite(r["bm_bound_active_fraction_mean"])]
        return f"{min(v):.3g}–{max(v):.3g} %" if v else "n/a"

    air = [r for r in rows if "S_r\": 1.0" not in r["overrides"]]
    no_air = [r for r in rows if "S_r\": 1.0" in r["overrides"]]
    water = [r for r in no_air if "air_volume_criterion\": false" in r["overrides"]]
    held = [r for r in no_air if r not in water]
    return [f"- With air in the fluid (S_r < 1), the bound was active on {span(air)} of the "
            "steps of every variant and run (means over the replicates): K_f, S_r and the ½ "
            "of Appendix A set the volume change on the other steps alone.",
            f"- With S_r = 1 (no air) and no criterion, the bound was active on {span(water)} "
            "of the steps: the fluid is the water alone (K_f = K_w) and sets the volume change. "
            f"With the criterion there is no air to use: the bound is zero ({span(held)} of the "
            "steps) and the volume is held."]


def figure(rows: list[dict], out: Path) -> None:
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(1, 4, figsize=(17, 4), layout="constrained")
    sweep = [r for r in rows if r["variant"].startswith("D0.") and "-" not in r["variant"]]
    for g, colour in ((2.9e10, "C0"), (1.46e9, "C1")):
        rr = sorted((r for r in sweep if r["shear_modulus"] == g),
                    key=lambda r: r["bm_max_dilatancy_rate"])
        if not rr:
            continue
        d = [r["bm_max_dilatancy_rate"] for r in rr]
        for ax, q, scale in ((axes[0], "vol_strain_cs", 100.0), (axes[1], "p_cs", 1e-6)):
            m = np.array([r[f"{q}_mean"] for r in rr]) * scale
            lo = np.array([r[f"{q}_ci_low"] for r in rr]) * scale
            hi = np.array([r[f"{q}_ci_high"] for r in rr]) * scale
            ax.errorbar(d, m, yerr=[m - lo, hi - m], marker="o", color=colour, capsize=3,
                        label=f"G = {g / 1e9:.3g} GPa")
        m = np.array([r.get("ratio_mean", np.nan) for r in rr])
        lo = np.array([r.get("ratio_ci_low", np.nan) for r in rr])
        hi = np.array([r.get("ratio_ci_high", np.nan) for r in rr])
        axes[2].errorbar(d, m, yerr=[m - lo, hi - m], marker="o", color=colour, capsize=3,
                         label=f"G = {g / 1e9:.3g} GPa")
        # the default (paper's scene and the air criterion) at its own D
        for r in rows:
            if r["variant"] == DEFAULT and r["shear_modulus"] == g:
                axes[0].plot(r["bm_max_dilatancy_rate"], 100 * r["vol_strain_cs_mean"], "*",
                             color=colour, ms=12)
                axes[1].plot(r["bm_max_dilatancy_rate"], 1e-6 * r["p_cs_mean"], "*",
                             color=colour, ms=12)
                axes[2].plot(r["bm_max_dilatancy_rate"], r.get("ratio_mean", np.nan), "*",
                             color=colour, ms=12, label=f"default (air criterion), "
                             f"{g / 1e9:.3g} GPa")
    axes[0].axhspan(-2, -1, color="0.85", label="paper: 1–2 % dilation")
    axes[2].axhline(0.44, color="k", ls="--", lw=1, label="paper BM/CV 0.44 (29 GPa)")
    for ax, title in zip(axes, ("ε_v at critical state [%]", "p'_cs [MPa]", "BM/CV p'_cs")):
        ax.set_xlabel("bound D on |dε_v/dε_a|")
        ax.set_title(title)
        ax.legend(fontsize=7)
    axes[1].set_yscale("log")
    ratio_against_dilation(axes[3], rows)
    fig.savefig(out, dpi=120)
    plt.close(fig)


def ratio_against_dilation(ax, rows: list[dict]) -> None:
    """BM/CV p'_cs against ε_v at critical state, every variant (and G) a point with both
    intervals, beside the paper's 0.44 at its 1–2 % of dilation."""
    for g, colour in ((2.9e10, "C0"), (1.46e9, "C1")):
        mine = [r for r in rows if r["shear_modulus"] == g
                and math.isfinite(r.get("ratio_mean", math.nan))]
        for r in mine:
            x = 100 * np.array([r["vol_strain_cs_mean"], r["vol_strain_cs_ci_low"],
                                r["vol_strain_cs_ci_high"]])
            y = np.array([r["ratio_mean"], r["ratio_ci_low"], r["ratio_ci_high"]])
            ax.errorbar(x[0], y[0], xerr=[[x[0] - x[1]], [x[2] - x[0]]],
                        yerr=[[y[0] - y[1]], [y[2] - y[0]]], marker="*" if
                        r["variant"] == DEFAULT else "o", ms=10 if r["variant"] == DEFAULT
                        else 5, color=colour, capsize=2, lw=1)
            ax.annotate(r["variant"], (x[0], y[0]), textcoords="offset points", xytext=(4, 4),
                        fontsize=6.5, color=colour)
        if mine:
            ax.plot([], [], "o", color=colour, label=f"G = {g / 1e9:.3g} GPa")
    ax.errorbar([-1.5], [0.44], xerr=[[0.5], [0.5]], marker="D", color="k", ms=6, capsize=4,
                linestyle="none", label="paper: 0.44 at 1–2 % dilation (29 GPa)")
    ax.set(xlabel="ε_v at critical state [%] (negative: dilation)", title="BM/CV p'_cs "
           "against the dilation")
    ax.legend(fontsize=7)


def write_report(rows: list[dict], runs: dict, raw: dict, out: Path, failed: list[str],
                 source: str, code: str = "") -> None:
    import pandas as pd  # noqa: PLC0415

    out.mkdir(parents=True, exist_ok=True)
    flat = [{k: v for k, v in r.items() if not k.endswith("_values")} for r in rows]
    pd.DataFrame(flat).to_csv(out / "variants.csv", index=False)
    figure(rows, out / "bm_sensitivity.png")
    k = raw["sample"].get("replicates", 1)
    lines = [
        "# BM sensitivity benchmark", "",
        f"`python -m demtriax.bench.bm --config {source}`: the study `{raw['study']}` "
        f"({raw['sample']['n_particles']} particles, {k} replicates, "
        f"{raw['shear']['strain_rate']} /s to {raw['shear']['final_strain']}, f = "
        f"{raw['shear']['timestep_fraction']}) with each variant's overrides. Means over the "
        "replicates ± the half-width of their 95 % Student-t interval; BM/CV is paired per "
        "replicate (the runs share the sample). ε_v is compression positive (dilation < 0).",
        "",
        "The default is the paper's per-step cap and dissipation taken per axial strain of "
        "a step of its scene (1 /s, R_min 0.05 mm, f = 0.2 assumed): D = 0.22 at 29 GPa, "
        "0.049 at 1.46 GPa, with the paper's air-volume criterion (|ε_v| ≤ (1 − S_r)·n₀).", "",
        "| variant | overrides | run | D | " + " | ".join(h for h, _ in QUANTITIES.values())
        + " | BM/CV p'_cs | beyond the air |",
        "|---|---|---|---|" + "---|" * len(QUANTITIES) + "---|---|"]
    for r in rows:
        lines.append(f"| {r['variant']} | `{r['overrides']}` | {r['run']} | "
                     f"{r['bm_max_dilatancy_rate']:.3g} | "
                     + " | ".join(_fmt(r, q, s) for q, (_, s) in QUANTITIES.items())
                     + f" | {_ratio(r)} | {'YES' if r['exceeds_air'] else 'no'} |")
    lines += ["", "## Where the fluid law acts", "", *where_the_fluid_acts(rows)]
    lines += ["", "## The time step (acceptance: halving or doubling f moves ε_v at CS by "
              "less than the ensemble interval)", "",
              "| variant | run | Δε_v at CS vs default [%], paired, 95 % CI | default's "
              "half-width [%] | within |", "|---|---|---|---|---|", *timestep_check(rows), ""]
    if failed:
        lines += [f"Variants that failed (left out): {', '.join(failed)}", ""]
    lines += ["![BM sensitivity](bm_sensitivity.png)", "",
              f"Runs per variant: {runs}.", ""]
    if code:
        lines += [f"Code: {code}.", ""]
    (out / "index.md").write_text("\n".join(lines))


def main(argv=None) -> int:
    a, raw = variants_mod.command_line(__doc__, "bm", argv)
    study.load_config(raw)
    work = REPO / "build" / "bench" / "bm"
    work.mkdir(parents=True, exist_ok=True)
    rows, failed = [], []
    for name, overrides in variants(raw).items():
        nc = variants_mod.run_variant(raw, name, overrides, a.cores, work,
                                      "benchmark.bm.variants", reuse=a.reuse)
        if nc is None:
            failed.append(name)
            continue
        rows += summarise(name, overrides, nc)
    runs = sorted(study.run_table(study.load_config(variant_config(raw, {}))))
    write_report(rows, runs, raw, a.out, failed, shown(a.config),
                 variants_mod.kept_code(raw, list(variants(raw))))
    print(f"report: {a.out / 'index.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
