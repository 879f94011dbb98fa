"""An N-convergence ladder: the same runs of a base study at several particle counts.

A ladder config (configs/validation-ladder.yaml) names a base study config, the particle
counts, the replicates and the runs.  Every rung is a study of its own, run by Snakemake
like any other (resumable, rerunning only what a change touches): the base config with the
rung's `sample.n_particles`, `sample.replicates` and `runs`, named `<base study>-n<N>`.  The
rung whose N and replicates are the base study's, and whose runs the base study has, is the
base study itself: its study.nc already holds those runs.

`python -m demtriax.bench.ladder CONFIG --cores C` runs every rung whose study.nc is missing, is
incomplete or was gathered from another config (its `config_hash`), then writes the ladder's
report: for every rung the ensemble mean and t interval of p'_cs and q_cs of each run, of the
paired ratios (reduced G/G, BM/CV, rough/smooth: taken per replicate) and of M (the CSL fit
through the origin, demtriax.data.csl, over the ladder's runs only, so that every rung fits the
same runs; one fit per replicate sample, so that its interval is over the replicates), beside
the paper's values; then per quantity the prediction at the paper's N from every rung
(demtriax.data.comparison, physics.md section 9: extrapolated in N^(-1/3) where the rungs resolve
a trend) with its verdict; and the convergence figure.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from demtriax.core.paths import REPO, shown
from demtriax.data.comparison import KIND_OF, N_PAPER, at_critical_state, compare
from demtriax.data.results import read_study
from demtriax.plan import config as dtx_config
from demtriax.plan import stages, study
from demtriax.plan.config import ConfigError

__all__ = ["read_ladder", "rung_configs", "rung_is_current", "summarise", "write_report",
           "main"]

LADDER_KEYS = {"ladder", "base", "n_particles", "replicates", "runs"}


def read_ladder(path: str | Path) -> dict:
    """The ladder config, checked; `base` resolved against the ladder file's folder."""
    path = Path(path)
    raw = dtx_config.read_yaml(path)
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of fields")
    extra, missing = set(raw) - LADDER_KEYS, LADDER_KEYS - set(raw)
    if extra:
        raise ConfigError(f"{path}: unknown field(s) {', '.join(sorted(extra))}; a ladder has "
                          f"{', '.join(sorted(LADDER_KEYS))}")
    if missing:
        raise ConfigError(f"{path}: missing field(s) {', '.join(sorted(missing))}")
    raw = dtx_config.coerce_numbers(raw)
    name = raw["ladder"]
    if not isinstance(name, str) or not name or any(c in name for c in "/ "):
        raise ConfigError(f"ladder: {name!r} is not a name (reports/<ladder>/)")
    ns = raw["n_particles"]
    if (not isinstance(ns, list) or len(ns) < 2 or not all(isinstance(n, int) and n > 0 for n in ns)
            or sorted(set(ns)) != ns):
        raise ConfigError(f"n_particles: {ns!r}; give two or more particle counts, increasing")
    k = raw["replicates"]
    if not isinstance(k, int) or k < 2:
        raise ConfigError(f"replicates: {k!r}; give 2 or more (an interval needs replicates)")
    base = (path.parent / str(raw["base"])).resolve()
    return {"ladder": name, "base": base, "n_particles": ns, "replicates": k,
            "runs": raw["runs"], "source": path}


def rung_configs(ladder: dict) -> list[dict]:
    """Every rung: {n, study, config (raw), cfg (complete), runs, is_base}.

    A rung's config is the base config with the rung's N, replicates and runs; the rung that
    the base study already holds is the base study itself (its own config, `is_base`)."""
    base_raw = dtx_config.read_yaml(ladder["base"])
    base_cfg = study.load_config(base_raw)
    base_runs = study.run_table(base_cfg)
    out = []
    for n in ladder["n_particles"]:
        raw = yaml.safe_load(yaml.safe_dump(base_raw))  # a deep copy
        raw["study"] = f"{base_cfg['study']}-n{n}"
        raw["sample"]["n_particles"] = n
        raw["sample"]["replicates"] = ladder["replicates"]
        raw["runs"] = ladder["runs"]
        try:
            cfg = study.load_config(raw)
        except ConfigError as exc:
            raise ConfigError(f"n_particles: the rung N = {n}: {exc}") from exc
        runs = study.run_table(cfg)
        is_base = (base_cfg["sample"]["replicates"] == ladder["replicates"]
                   and set(runs) <= set(base_runs)
                   and all(_same_run(cfg, base_cfg, runs[r], base_runs[r], k)
                           for r in runs for k in range(ladder["replicates"])))
        if is_base:
            raw, cfg = base_raw, base_cfg
        out.append({"n": n, "study": cfg["study"], "config": raw, "cfg": cfg,
                    "runs": sorted(runs), "is_base": is_base})
    return out


def _same_run(cfg_a, cfg_b, run_a, run_b, replicate) -> bool:
    """Whether a run of two studies computes the same: the same settings of its sample, its
    preparation and its shear, the study's name apart."""
    def strip(settings):
        return {k: v for k, v in settings.items() if k != "study"}

    pairs = [(stages.sample_settings(cfg_a, replicate), stages.sample_settings(cfg_b, replicate)),
             (stages.prepare_settings(cfg_a, run_a["preparation"]),
              stages.prepare_settings(cfg_b, run_b["preparation"])),
             (stages.shear_settings(cfg_a, run_a, replicate),
              stages.shear_settings(cfg_b, run_b, replicate))]
    return all(strip(a) == strip(b) for a, b in pairs)


def study_nc(rung: dict) -> Path:
    return REPO / "results" / rung["study"] / "study.nc"


def rung_is_current(rung: dict) -> tuple[bool, str]:
    """(whether the rung's study.nc is complete and from this config, why not)."""
    import xarray as xr  # noqa: PLC0415

    nc = study_nc(rung)
    if not nc.exists():
        nc = shown(nc)
        return False, f"{nc} does not exist"
    with xr.open_dataset(nc) as ds:
        attrs = dict(ds.attrs)
        have = {str(r) for r in ds["run"].values}
    want = dtx_config.digest(stages.gather_settings(rung["cfg"]))
    nc = shown(nc)
    if attrs.get("config_hash") != want:
        return False, f"{nc} was gathered from another config (hash {attrs.get('config_hash')})"
    if "incomplete" in attrs:
        return False, f"{nc} is incomplete: {attrs['incomplete']}"
    missing = set(rung["runs"]) - have
    if missing:
        return False, f"{nc} lacks the run(s) {', '.join(sorted(missing))}"
    return True, f"{nc} is complete and current"


def rung_config_path(ladder: dict, rung: dict) -> Path:
    """Where a rung's config is written for Snakemake (the base study's is its own file)."""
    if rung["is_base"]:
        return ladder["base"]
    return REPO / "results" / ladder["ladder"] / "configs" / f"{rung['study']}.yaml"


def run_rung(ladder: dict, rung: dict, cores: int, dry_run: bool = False) -> None:
    """One rung's study through Snakemake (its default target: study.nc and its report)."""
    cfg_path = rung_config_path(ladder, rung)
    if not rung["is_base"]:
        cfg_path.parent.mkdir(parents=True, exist_ok=True)
        text = ("# written by demtriax.bench.ladder from " + ladder["source"].name
                + ": the base config with this rung's N, replicates and runs\n"
                + yaml.safe_dump(rung["config"], sort_keys=False))
        if not cfg_path.exists() or cfg_path.read_text() != text:
            cfg_path.write_text(text)
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--cores", str(cores),
           "--keep-going", "--configfile", str(cfg_path)] + (["-n"] if dry_run else [])
    print("ladder: " + " ".join(shown(c) if c.startswith(str(REPO)) else c for c in cmd),
          flush=True)
    done = subprocess.run(cmd, check=False, cwd=REPO)
    if done.returncode != 0 and not dry_run:
        raise SystemExit(f"ladder: the rung N = {rung['n']} ({rung['study']}) failed "
                         f"(snakemake exit {done.returncode}); its logs are in "
                         f"results/{rung['study']}/logs/. Rerun to continue from its finished runs.")


# --------------------------------------------------------------------------- #
# the ladder's summary: one record per rung and quantity
# --------------------------------------------------------------------------- #
# the three paired ratios of p'_cs the ladder follows: (kind, numerator, denominator)
LADDER_PAIRS = [("reduced G/G", "cv-smooth-G1.46e9", "cv-smooth-G2.9e10"),
                ("BM/CV", "bm-smooth-G2.9e10", "cv-smooth-G2.9e10"),
                ("rough/smooth", "cv-rough-G2.9e10", "cv-smooth-G2.9e10")]


def _record(n, quantity, subject, label, values, paper, reached=True):
    """One rung's record of a quantity: the replicates' mean and t interval, and the
    verdict of this rung alone against the paper's single realisation (section 9)."""
    from demtriax.data.stats import mean_ci  # noqa: PLC0415

    values = np.asarray(values, dtype=float).ravel()
    ci = mean_ci(values)
    paper = paper if paper is not None and math.isfinite(paper) else None
    c = compare({n: values}, paper, KIND_OF[quantity], reached=reached) if ci["n"] else None
    return {"n_particles": n, "quantity": quantity, "subject": subject, "label": label,
            "mean": ci["mean"], "se": ci["se"],
            "ci_low": ci["ci_low"], "ci_high": ci["ci_high"], "replicates": ci["n"],
            "paper": paper if paper is not None else math.nan,
            "prediction_low": c["low"] if c else math.nan,
            "prediction_high": c["high"] if c else math.nan,
            "verdict": c["verdict"] if c else "not given", "reached": bool(reached),
            "values": values}


def summarise(ds, n: int, runs: list[str], ref: dict) -> list[dict]:
    """The ladder's quantities for one rung's study: `ds` is its study.nc as written (the run
    ids on `run`, the stress path on `stress_path`; demtriax.data.results.read_study), not demtriax.data.results.open_study's view."""
    from demtriax.data.csl import CSLError, fit_stress_ratio  # noqa: PLC0415
    from demtriax.report.page import run_labels  # noqa: PLC0415
    from demtriax.report.reference import paper_run_of  # noqa: PLC0415
    from demtriax.report.tables import paper_ratio  # noqa: PLC0415

    index = {str(r): i for i, r in enumerate(ds["run"].values)}
    missing = [r for r in runs if r not in index]
    if missing:
        raise ValueError(f"the rung N = {n} has no run(s) {', '.join(missing)}")
    # labels among the ladder's runs alone, so that every rung labels a run alike
    label = dict(zip(runs, run_labels(ds.isel(run=[index[r] for r in runs]))))
    ref_runs = {}
    for r in runs:
        i = index[r]
        ref_runs[r] = paper_run_of(ref, ds, i)
    out = []
    for r in runs:
        for q in ("p_cs", "q_cs"):
            paper = ref_runs[r].get(f"{q}_Pa") if ref_runs[r] else None
            out.append(_record(n, q, r, label[r], ds[q].values[index[r]], paper,
                               reached=at_critical_state(ds, [index[r]])))
    pairs = {str(p): j for j, p in enumerate(ds["pair"].values)} if "pair" in ds.dims else {}
    for kind, num, den in LADDER_PAIRS:
        if num not in runs or den not in runs:
            continue
        key = f"{num}/{den}"
        if key not in pairs:
            raise ValueError(f"the rung N = {n} has no paired ratio {key}")
        paper, _ = paper_ratio(ref, ds, kind, num, den, "p_cs")
        paper = paper if math.isfinite(paper) else None
        out.append(_record(n, "ratio_p_cs", key, kind, ds["ratio_p_cs"].values[pairs[key]],
                           paper, reached=at_critical_state(ds, [index[num], index[den]])))
    # M: one fit per replicate sample through its end states of the ladder's runs (the end
    # states of one sample are correlated; the samples are independent)
    sel = [index[r] for r in runs]
    per_replicate = []
    for k in range(ds["p_cs"].values.shape[1]):
        p, q = ds["p_cs"].values[sel, k], ds["q_cs"].values[sel, k]
        ok = np.isfinite(p) & np.isfinite(q)
        try:
            per_replicate.append(fit_stress_ratio(p[ok], q[ok])["M"])
        except CSLError:
            per_replicate.append(math.nan)
    paper_m = ref.get("trends", {}).get("stress_ratio_cs_M")
    out.append(_record(n, "M", "csl", "M over the ladder's runs", per_replicate,
                       float(paper_m) if paper_m is not None else None,
                       reached=at_critical_state(ds, sel)))
    return out


def predictions(records: list[dict], n_paper: int) -> list[dict]:
    """Per quantity and subject, the prediction of one realisation at the paper's N from
    every rung's replicate values (demtriax.data.comparison.compare: extrapolated in N^(-1/3)
    where the rungs resolve a trend) and its verdict; no verdict unless every rung reached
    critical state in every replicate."""

    groups: dict = {}
    for r in records:
        groups.setdefault((r["quantity"], r["subject"]), []).append(r)
    out = []
    for (quantity, subject), rows in groups.items():
        rungs = {r["n_particles"]: r["values"] for r in rows}
        paper = rows[0]["paper"]
        c = compare(rungs, paper if math.isfinite(paper) else None, KIND_OF[quantity], n_paper,
                    reached=all(r["reached"] for r in rows))
        out.append({"quantity": quantity, "subject": subject, "label": rows[0]["label"],
                    "n_paper": n_paper, "centre": c["centre"], "se": c["se"],
                    "low": c["low"], "high": c["high"], "extrapolated": c["extrapolated"],
                    "slope": c["trend"]["slope"], "slope_ci_low": c["trend"]["slope_ci_low"],
                    "slope_ci_high": c["trend"]["slope_ci_high"], "rungs": len(rungs),
                    "paper": paper, "tolerance": c.get("tolerance", math.nan),
                    "verdict": c["verdict"]})
    return out


def add_changes(records: list[dict]) -> list[dict]:
    """Each record's change from the same quantity at the ladder's smallest N, with Welch's
    t interval (the rungs' samples are independent): `change`, `change_ci_low`,
    `change_ci_high`, and `change_resolved` (whether the interval excludes zero)."""
    from demtriax.data.stats import difference_ci  # noqa: PLC0415

    first = {}
    for r in sorted(records, key=lambda r: r["n_particles"]):
        key = (r["quantity"], r["subject"])
        first.setdefault(key, r)
        a = first[key]
        d = difference_ci({"mean": a["mean"], "se": a["se"], "n": a["replicates"]},
                          {"mean": r["mean"], "se": r["se"], "n": r["replicates"]})
        resolved = (math.isfinite(d["ci_low"]) and (d["ci_low"] > 0 or d["ci_high"] < 0))
        r.update(change=d["mean"], change_ci_low=d["ci_low"], change_ci_high=d["ci_high"],
                 change_resolved=bool(resolved) if r is not a else None)
    return records


QUANTITY_TEXT = {"p_cs": "p'_cs [MPa]", "q_cs": "q_cs [MPa]", "ratio_p_cs": "ratio of p'_cs",
                 "M": "M"}


def _unit(quantity):
    """The divisor of a quantity's values as shown: MPa for stresses."""
    return 1e6 if quantity in ("p_cs", "q_cs") else 1.0


def table_markdown(records: list[dict], paper_n: int | None) -> str:
    from demtriax.report.tables import fmt, fmt_ci  # noqa: PLC0415

    lines = ["| quantity | run or pair | N | ours (mean ± 95 % t half-width) | replicates | paper "
             f"(N = {paper_n if paper_n else '?'}) | verdict | change from the smallest N "
             "(Welch 95 % interval) |", "|---|---|---|---|---|---|---|---|"]
    for r in records:
        s = _unit(r["quantity"])
        paper = fmt(r["paper"], s, digits=3) if math.isfinite(r["paper"]) else "not given"
        if r.get("change_resolved") is None:
            change = "—"
        else:
            change = (f"{fmt(r['change'], s, digits=3)} [{fmt(r['change_ci_low'], s, digits=3)}, "
                      f"{fmt(r['change_ci_high'], s, digits=3)}]: "
                      + ("resolved" if r["change_resolved"] else "within the noise"))
        lines.append(f"| {QUANTITY_TEXT[r['quantity']]} | {r['label']} | {r['n_particles']} | "
                     f"{fmt_ci(r['mean'], r['ci_low'], r['ci_high'], s)} | {r['replicates']} | "
                     f"{paper} | {r['verdict']} | {change} |")
    return "\n".join(lines)


def predictions_markdown(preds: list[dict]) -> str:
    from demtriax.report.tables import fmt  # noqa: PLC0415

    lines = [f"| quantity | run or pair | one realisation at N = {preds[0]['n_paper']:,} "
             "(prediction interval) | from | slope in N^(−1/3) (95 % interval) | paper | "
             "verdict |", "|---|---|---|---|---|---|---|"] if preds else []
    for p in preds:
        s = _unit(p["quantity"])
        paper = fmt(p["paper"], s, digits=3) if math.isfinite(p["paper"]) else "not given"
        slope = (f"{fmt(p['slope'], s, digits=3)} [{fmt(p['slope_ci_low'], s, digits=3)}, "
                 f"{fmt(p['slope_ci_high'], s, digits=3)}]" if math.isfinite(p["slope"])
                 else "— (one rung)")
        lines.append(f"| {QUANTITY_TEXT[p['quantity']]} | {p['label']} | "
                     f"{fmt(p['centre'], s, digits=3)} [{fmt(p['low'], s, digits=3)}, "
                     f"{fmt(p['high'], s, digits=3)}] | "
                     + ("the line through the rungs" if p["extrapolated"]
                        else "the largest N (no trend resolved)")
                     + f" | {slope} | {paper} | {p['verdict']} |")
    return "\n".join(lines)


def figure(records: list[dict], paper_n: int | None, preds: list[dict] = ()):
    """The convergence figure: every quantity against N, mean and 95 % interval per rung,
    the paper's value (at its N) as a dotted line."""
    import matplotlib  # noqa: PLC0415
    import matplotlib.ticker  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from demtriax.report.figures import STYLE  # noqa: PLC0415

    groups = [("p_cs", "p'_cs, 29 GPa runs [MPa]", lambda r: r["subject"].endswith("G2.9e10")),
              ("p_cs", "p'_cs, CV smooth 1.46 GPa [MPa]",
               lambda r: r["subject"].endswith("G1.46e9")),
              ("ratio_p_cs", "paired ratios of p'_cs", lambda r: True),
              ("M", "M (q = M p')", lambda r: True)]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 4, figsize=(13, 3.4), constrained_layout=True)
        for ax, (quantity, title, keep) in zip(axes, groups):
            sel = [r for r in records if r["quantity"] == quantity and keep(r)]
            s = 1.0 / _unit(quantity)
            for k, subject in enumerate(dict.fromkeys(r["subject"] for r in sel)):
                rows = sorted((r for r in sel if r["subject"] == subject),
                              key=lambda r: r["n_particles"])
                n = np.array([r["n_particles"] for r in rows], float)
                mean = np.array([r["mean"] for r in rows]) * s
                lo = np.array([r["ci_low"] for r in rows]) * s
                hi = np.array([r["ci_high"] for r in rows]) * s
                colour = f"C{k}"
                ax.errorbar(n * (1 + 0.02 * k), mean, yerr=[mean - lo, hi - mean], color=colour,
                            marker="o", capsize=3, label=rows[0]["label"])
                if math.isfinite(rows[0]["paper"]) and paper_n:
                    ax.axhline(rows[0]["paper"] * s, color=colour, linestyle=":", linewidth=1.0)
                    ax.plot([paper_n], [rows[0]["paper"] * s], color=colour, marker="*",
                            markersize=9, linestyle="none")
                for pr in (p for p in preds if p["quantity"] == quantity
                           and p["subject"] == subject and math.isfinite(p["high"])):
                    c = pr["centre"] * s
                    ax.errorbar([pr["n_paper"] * (1 - 0.02 * k)], [c],
                                yerr=[[c - pr["low"] * s], [pr["high"] * s - c]], color=colour,
                                marker="o", markerfacecolor="white", capsize=3)
            ticks = sorted({r["n_particles"] for r in records} | ({paper_n} if paper_n else set()))
            ax.set_xscale("log")
            ax.set_xticks(ticks, [f"{t:,}" for t in ticks], rotation=45)
            ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
            ax.set_xlabel("N (particles)")
            ax.set_title(title)
            ax.legend(loc="best")
        fig.suptitle("N-convergence ladder: ensemble mean and 95 % t interval per N; star and "
                     f"dotted line: the paper's value (one realisation at N = {paper_n:,}); "
                     "open circle: where one realisation of ours at that N would fall (95 % "
                     "prediction interval, physics.md §9)"
                     if paper_n else "N-convergence ladder: ensemble mean and 95 % t interval "
                     "per N", fontsize=9)
    return fig


def write_report(ladder: dict, rungs: list[dict], out_dir: Path, ref: dict,
                 left_out: list[str] = (), as_recorded: list[str] = ()) -> list[Path]:
    """reports/<ladder>/: ladder.csv, predictions.csv, ladder.md, convergence.png and .svg,
    from `rungs`; `left_out` names the rungs not in it, and why, and `as_recorded` those used
    as recorded under an earlier config (the report says so)."""
    import pandas as pd  # noqa: PLC0415

    records = []
    for rung in rungs:
        records += summarise(read_study(study_nc(rung)), rung["n"], rung["runs"], ref)
    add_changes(records)
    order = {q: i for i, q in enumerate(QUANTITY_TEXT)}
    records.sort(key=lambda r: (order[r["quantity"]], r["subject"], r["n_particles"]))
    out_dir.mkdir(parents=True, exist_ok=True)
    paper_n = ref.get("sample", {}).get("n_particles")
    preds = predictions(records, int(paper_n) if paper_n else N_PAPER)
    written = []
    csv = out_dir / "ladder.csv"
    table = pd.DataFrame(records)
    table["values"] = [";".join(f"{v:.10g}" for v in r["values"]) for r in records]
    table.to_csv(csv, index=False)
    written.append(csv)
    pcsv = out_dir / "predictions.csv"
    pd.DataFrame(preds).to_csv(pcsv, index=False)
    written.append(pcsv)
    md = out_dir / "ladder.md"
    studies = ", ".join(f"N = {r['n']}: results/{r['study']}/study.nc" for r in rungs)
    md.write_text(
        f"# {ladder['ladder']}: the N-convergence ladder\n\n"
        f"From `{ladder['source'].name}` (base config `{ladder['base'].name}`), "
        f"{ladder['replicates']} replicates per rung; the rungs' studies: {studies}.\n\n"
        "Every value is the ensemble mean and its 95 % Student-t interval across replicates; "
        "a ratio is taken per replicate (the two runs share the replicate's sample); M is the "
        "CSL fit q = M p' through the origin (mean of q/p') over the ladder's runs, one fit "
        "per replicate sample (its end states are correlated), so its interval is over the "
        f"replicates. The paper's values are single realisations at N = {paper_n}. Verdicts "
        "by docs/physics.md §9 (demtriax.data.comparison): whether one realisation of ours at the "
        "paper's N could give the paper's value: the prediction interval centre ± "
        "t(0.975, dof)·√(SE² + s²·N/N_p); consistent = the paper's value inside and the "
        "half-width within the relevance tolerance (10 % of a stress, 0.03 on M, half the "
        "paper's effect |ratio − 1| on a ratio); unresolved = inside but wider; differs = "
        "outside; none where a run had not reached critical state in every replicate. In the "
        "per-rung table the centre is that rung's mean; in the table of predictions it is the "
        "line in N^(−1/3) through every rung's replicates where its slope's interval excludes "
        "zero, else the mean at the largest N. The change from the smallest N is the "
        "difference of the two rungs' means (their samples are independent) with Welch's t "
        "interval: resolved when it excludes zero, else within the noise.\n\n"
        + ("**Rungs left out** (not run or not current): " + "; ".join(left_out) + ".\n\n"
           if left_out else "")
        + ("**Rungs as recorded** (gathered under an earlier config, reported from their "
           "committed study.nc; rerunning them would change them): " + "; ".join(as_recorded)
           + ".\n\n" if as_recorded else "")
        + f"## One realisation at the paper's N = {preds[0]['n_paper'] if preds else paper_n:,}"
        "\n\n" + predictions_markdown(preds) + "\n\n## Per rung\n\n"
        + table_markdown(records, paper_n) + "\n\n![convergence](convergence.png)\n")
    written.append(md)
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig = figure(records, paper_n, preds)
    for ext in ("png", "svg"):
        path = out_dir / f"convergence.{ext}"
        fig.savefig(path, dpi=150)
        written.append(path)
    plt.close(fig)
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m demtriax.bench.ladder",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("config", help="the ladder config (configs/validation-ladder.yaml)")
    ap.add_argument("--cores", type=int, default=2, help="cores for each rung's Snakemake run")
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: write the report from the rungs that are complete and "
                         "current, naming the others")
    ap.add_argument("--as-recorded", action="store_true",
                    help="with --report-only: write the report from every rung's study.nc that "
                         "is complete, even one gathered from an earlier config (the committed "
                         "record, after the defaults changed); the report names them")
    ap.add_argument("-n", "--dry-run", action="store_true",
                    help="show each rung's Snakemake dry run (and the cost model's prediction)")
    args = ap.parse_args(argv)
    if args.as_recorded and not args.report_only:
        ap.error("--as-recorded needs --report-only (it reruns nothing)")
    from demtriax.report.reference import load_reference  # noqa: PLC0415

    try:
        ladder = read_ladder(args.config)
        rungs = rung_configs(ladder)
    except ConfigError as exc:
        print(f"ladder: {exc}", file=sys.stderr)
        return 2
    for rung in rungs:
        ok, why = rung_is_current(rung)
        base = ", the base study" if rung["is_base"] else ""
        print(f"ladder: N = {rung['n']} ({rung['study']}{base}): {why}", flush=True)
        if args.dry_run or (not ok and not args.report_only):
            run_rung(ladder, rung, args.cores, dry_run=args.dry_run)
    if args.dry_run:
        return 0
    state = [(r, *rung_is_current(r)) for r in rungs]
    earlier = []
    if args.as_recorded:
        # a rung gathered from an earlier config is used as it was recorded, and named
        earlier = [f"N = {r['n']}: {why}" for r, ok, why in state
                   if not ok and "another config" in why]
        state = [(r, ok or "another config" in why, why) for r, ok, why in state]
    stale = [f"N = {r['n']}: {why}" for r, ok, why in state if not ok]
    usable = [r for r, ok, _ in state if ok]
    if stale and (not args.report_only or not usable):
        print("ladder: no report; the rung(s) " + "; ".join(stale), file=sys.stderr)
        return 1
    out = REPO / "reports" / ladder["ladder"]
    for path in write_report(ladder, usable, out, load_reference(), left_out=stale,
                             as_recorded=earlier):
        print(f"ladder: wrote {shown(path)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
