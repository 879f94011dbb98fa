"""Run time against error: the accuracy benchmark (configs/bench-accuracy.yaml).

A normal study config (the scene and its run table: one undrained run and one
drained run) plus `benchmark.accuracy`:

- `reference:` overrides (dotted keys, e.g. ``shear.strain_rate: 8``) that give
  conservative settings; its results are the yardstick;
- `cases:` case name -> overrides, each applied on top of the study's own
  settings (the case `baseline` has none) by demtriax.bench.cases; every case
  config is checked with study.load_config, so a bad override stops the workflow
  with the field named.

Each case runs every run of the study's run table from its prepared sample (the
first replicate's packing, prepared with the run's contact law and G), with the run's
shear settings of the case's config (demtriax.plan.stages) as its job's params.  Cases
whose sample, preparation, material and seed are equal share one prepared sample,
made with the study's own settings otherwise (time-step fraction, neighbour list,
the shear scales of the stationarity test) and keyed by the digest of its sample and
prepare settings.  Per case the
measures are

- M_cs: the mean of the undrained and the drained run's q/p' at critical state,
- p'_cs and q_peak of the undrained run, e_cs of the drained run,

with critical state from demtriax.data.measures (final-window means), and
their errors against the reference: relative [%] for M_cs, p'_cs and q_peak,
absolute for e_cs.  The cost of a case is the CPU time of its LAMMPS
processes (and its wall time and steps); speed-ups are the reference's and the
baseline's time over the case's.  Cases that change only the seed measure the
sample-to-sample noise floor, drawn as a band on every figure.

The CPU times are the runner's: user + system time of each LAMMPS process
(runner.run_lammps), its own whatever else the workflow runs at the same time.
"""

from __future__ import annotations

import copy
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np

from demtriax.bench import cases as case_mod
from demtriax.core.files import atomic_output, write_json
from demtriax.data import measures, series
from demtriax.plan import stages, study
from demtriax.plan.config import ConfigError, coerce_numbers, digest
from demtriax.run import runner

REFERENCE = "reference"
BASELINE = "baseline"
# the quasi-static limit the reference is held against (physics.md; the paper keeps I < 7.9e-5)
I_QUASI_STATIC = measures.I_QUASI_STATIC
# sections a case may not override: they name the study or change what is measured
FIXED_SECTIONS = ("study", "runs", "benchmark", "slurm")
# the sections through which a case changes its prepared sample
SAMPLE_SECTIONS = ("sample", "preparation", "material", "seed")
# a run's record name -> its measure (demtriax.data.measures.run_measures)
RUN_MEASURES = {"p_cs": "p_cs", "q_cs": "q_cs", "M_cs": "M_cs", "e_cs": "e_cs",
                "cs_samples": "cs_n_samples", "q_peak": "q_peak", "strain_end": "strain_end",
                # the state the shearing starts from (after the run's own consolidation)
                "e_start": "e_start", "p_start": "p_start",
                "I_max": "inertial_number_max", "I_min": "inertial_number_min",
                "I_cs": "inertial_number_cs", "I_frac_above": "inertial_fraction_above_limit",
                "I_below_from_strain": "inertial_below_limit_from_strain"}

KNOB_LABELS = {
    "shear.strain_rate": "strain rate [1/s]",
    "shear.timestep_fraction": "time-step fraction f",
    "sample.n_particles": "particles N",
    "lammps.neighbor": "neighbour list",
    "lammps.skin_fraction": "skin / d_min",
    "shear.output_strain": "output interval (axial strain)",
    "shear.stop_at_cs": "stop at critical state",
    "seed": "sample seed",
}
# measure -> (label, unit of the value, error kind: rel = % of the reference, abs = difference)
MEASURES = {
    "M_cs": ("M_cs", "", "rel"),
    "p_cs": ("p'_cs", "MPa", "rel"),
    "q_peak": ("q_peak", "MPa", "rel"),
    "e_cs": ("e_cs", "", "abs"),
}
NOISE = "seed"
# knobs that leave the model as it is (the same contacts act; only the order of the sums changes)
SAME_MODEL_KNOBS = ("lammps.neighbor", "lammps.skin_fraction")


# ----------------------------------------------------------------- case configs
def case_config(raw: dict, overrides: dict | None, where: str) -> dict:
    """A case's full config: overrides on the study's settings (all but `benchmark`),
    validated by load_config."""
    base = {k: v for k, v in coerce_numbers(raw).items() if k != "benchmark"}
    cfg_raw = case_mod.apply(base, overrides, where, fixed=FIXED_SECTIONS)
    try:
        return study.load_config(cfg_raw)
    except ConfigError as exc:
        raise ConfigError(f"{where} (overrides {json.dumps(overrides or {}, default=str)}): "
                          f"{exc}") from exc


def sample_settings(cfg: dict, prep_id: str) -> dict:
    """What a prepared sample is made with: the first replicate's sample settings and the
    settings of the preparation `prep_id` (demtriax.plan.study.preparations)."""
    return {"sample": stages.sample_settings(cfg, 0),
            "prepare": stages.prepare_settings(cfg, prep_id)}


def knob_of(overrides: dict | None) -> str:
    """The knob a case varies: its one override key, 'baseline', or 'combined'."""
    keys = sorted(overrides or {})
    if not keys:
        return BASELINE
    return keys[0] if len(keys) == 1 else "combined"


def plan(raw: dict) -> dict:
    """Everything the rules need, from the raw study config (as read from YAML).

    Returns {"cases": name -> {config, overrides, knob, samples: run id -> sample key},
    "samples": key -> sample_settings to prepare it with, "runs": run id -> run (the
    study's run table), "undrained": run id, "drained": run id, "chosen": [case names]}.
    A sample's key is the digest of its settings.
    """
    raw = coerce_numbers(raw)
    study_cfg = study.load_config(raw)
    spec = (study_cfg.get("benchmark") or {}).get("accuracy")
    if not spec:
        raise ConfigError("benchmark.accuracy: missing; this config has no accuracy benchmark")
    if (study_cfg.get("benchmark") or {}).get("stability"):
        raise ConfigError("benchmark: give either stability or accuracy in one config (both "
                          "write the study's reports/<study>/index.md)")
    runs = study.run_table(study_cfg)
    undrained = sorted(r for r, v in runs.items() if v["method"] in ("CV", "BM"))
    drained = sorted(r for r, v in runs.items() if v["method"] == "drained")
    if len(undrained) != 1 or len(drained) != 1 or len(runs) != 2:
        raise ConfigError(
            "runs: the accuracy benchmark needs exactly one undrained run (runs.undrained with "
            "one method, contact and G) and one drained run (runs.drained with one sigma3); "
            f"this config has {sorted(runs)}")
    cases_spec = dict(spec["cases"])
    if BASELINE not in cases_spec or cases_spec[BASELINE]:
        raise ConfigError(f"benchmark.accuracy.cases: needs a case '{BASELINE}' with no "
                          "overrides (the study's own settings)")
    cases: dict[str, dict] = {}
    samples: dict[str, dict] = {}
    for name, over in [(REFERENCE, spec["reference"])] + sorted(cases_spec.items()):
        where = ("benchmark.accuracy.reference" if name == REFERENCE
                 else f"benchmark.accuracy.cases.{name}")
        cfg = case_config(raw, over, where)
        if set(study.run_table(cfg)) != set(runs):
            raise ConfigError(f"{where}: the overrides change the run table "
                              f"({sorted(study.run_table(cfg))} instead of {sorted(runs)})")
        # the study's own settings, with this case's sample-making sections
        scfg = copy.deepcopy(study_cfg)
        for k in SAMPLE_SECTIONS:
            scfg[k] = copy.deepcopy(cfg[k])
        keys = {}
        for rid, run in runs.items():
            made_with = sample_settings(scfg, run["preparation"])
            keys[rid] = "s" + digest(made_with, 10)
            samples[keys[rid]] = made_with
        cases[name] = {"config": cfg, "overrides": dict(over or {}),
                       "knob": REFERENCE if name == REFERENCE else knob_of(over),
                       "samples": keys}
    chosen = list(spec.get("chosen") or [BASELINE])
    for c in chosen:
        if c not in cases_spec:
            raise ConfigError(f"benchmark.accuracy.chosen: '{c}' is not one of the cases "
                              f"{sorted(cases_spec)}")
    return {"cases": cases, "samples": samples, "runs": runs, "undrained": undrained[0],
            "drained": drained[0], "chosen": chosen, "study": study_cfg["study"]}


def cost_table(p: dict) -> str:
    """The cost model's prediction for every case (its runs to the final strain) and sample."""
    from demtriax.plan import cost  # noqa: PLC0415

    lines = [f"Predicted cost of the accuracy benchmark '{p['study']}' (runs to their final "
             "strain; a run that stops at critical state costs less):",
             f"  {'case':<20} {'N':>6} {'steps':>10} {'CPU':>9}"]
    total = 0.0
    for key, made_with in sorted(p["samples"].items()):
        # the model reads the prepare settings and the sample section
        prep = made_with["prepare"]
        pr = cost.predict_preparation({**prep, "sample": made_with["sample"]["sample"]},
                                      prep["preparation_of"]["id"])
        total += pr["seconds"]
        lines.append(f"  {'sample ' + key:<20} {pr['particles']:>6d} {pr['steps']:>10d} "
                     f"{pr['seconds']:>8.0f}s")
    for name, c in sorted(p["cases"].items()):
        preds = [cost.predict_run(c["config"], r) for r in p["runs"].values()]
        sec = sum(x["seconds"] for x in preds)
        total += sec
        lines.append(f"  {name:<20} {preds[0]['particles']:>6d} "
                     f"{sum(x['steps'] for x in preds):>10d} {sec:>8.0f}s")
    lines.append(f"  {'total':<20} {'':>6} {'':>10} {total / 60:>8.1f}min")
    return "\n".join(lines)


# ----------------------------------------------------------------- running
def prepare_sample(made_with: dict, key: str, plugin: Path, out_dir: Path, log: Path,
                   users: list[str]) -> dict:
    """make_sample + prepare of one shared sample (`made_with`: sample_settings);
    sample.json adds their times and users."""
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    runner.make_sample(made_with["sample"], out_dir / "loose.data", out_dir / "loose.json")
    info = runner.prepare(made_with["prepare"], out_dir / "loose.data", out_dir / "loose.json",
                          Path(plugin), out_dir / "prepared.restart", out_dir / "prepared.data",
                          out_dir / "prepared.json", Path(log))
    rec = {"sample": key, "users": sorted(users), "n": info["n"],
           "seed": made_with["sample"]["seed"], "preparation": info["preparation"],
           "dense_void_ratio": info["e0"], "p_eff": info["p_eff"],
           "coordination": info["Z0"], "preparation_steps": info["consolidation_steps"],
           "prepare_wall_time_s": info["wall_time_s"],
           "wall_time_s": time.perf_counter() - t0, "cpu_time_s": info["cpu_time_s"],
           "timestep_s": info["timestep_s"], "settings": made_with}
    write_json(out_dir / "sample.json", rec)
    return rec


def run_measures(cols: dict, window: float, rate: float, d50: float, density: float,
                 rate_tol: float, e_tol: float) -> dict:
    """The measures of one run's series (demtriax.data.measures) under this benchmark's names."""
    m = measures.run_measures(cols, window, rate_tol, e_tol, rate, d50, density)
    return {**{name: m[measure] for name, measure in RUN_MEASURES.items()},
            "cs_reached": bool(m["cs_reached"]),
            "cs_note": "" if m["cs_status"] == "ok" else m["cs_status"],
            "steps_run": int(cols["step"][-1])}


def run_case(settings: dict, case: str, overrides: dict, knob: str, sample: str,
             prep_restart: Path, prep_json: Path, plugin: Path, out_json: Path,
             out_series: Path, log: Path) -> dict:
    """One run of one case (`settings`: its shear settings): shear, keep the series, write
    the run's measures and costs.

    The run works in a fixed folder beside its outputs, so a killed run continues
    from its last checkpoint (runner.shear) when started again.
    """
    out_json = Path(out_json)
    work = out_json.parent / f".{out_json.stem}.work"
    work.mkdir(parents=True, exist_ok=True)
    meta = runner.shear(settings, Path(prep_restart), Path(prep_json), Path(plugin),
                        work / "run.nc",
                        work / "run.series.txt", Path(log))
    cols = series.read(work / "run.series.txt")
    sh, lmp = settings["shear"], settings["lammps"]
    rec = {"case": case, "overrides": overrides, "knob": knob, "sample": sample,
           "run": settings["run"]["run_id"], "method": settings["run"]["method"],
           "strain_rate": sh["strain_rate"], "timestep_fraction": sh["timestep_fraction"],
           "output_strain": sh["output_strain"], "final_strain": sh["final_strain"],
           "cs_window": sh["cs_window"], "stop_at_cs": bool(sh["stop_at_cs"]),
           "neighbor": lmp["neighbor"], "skin_fraction": lmp["skin_fraction"],
           "seed": settings["seed"], "n_particles": meta["n_particles"],
           "timestep_s": meta["timestep_s"], "n_steps": meta["n_steps"],
           "wall_time_s": meta["wall_time_s"], "cpu_time_s": meta["cpu_time_s"],
           "resumed": meta["resumed"], "n_steps_planned": meta["n_steps_planned"],
           "stopped_at_cs": meta["stopped_at_cs"],
           "settings_digest": meta["settings_digest"], "lammps_version": meta["lammps_version"],
           "git_commit": meta["git_commit"]}
    rec.update(run_measures(cols, sh["cs_window"], sh["strain_rate"], meta["d50"],
                            meta["density"], rate_tol=sh["cs_rate_tol"], e_tol=sh["cs_e_tol"]))
    with atomic_output(Path(out_series)) as tmp:
        shutil.copyfile(work / "run.series.txt", tmp)
    write_json(out_json, rec)
    shutil.rmtree(work, ignore_errors=True)
    return rec


# ----------------------------------------------------------------- analysis
def case_table(run_records: list[dict], undrained: str, drained: str):
    """One row per case from its runs' records: the measures and the costs."""
    import pandas as pd  # noqa: PLC0415

    by_case: dict[str, dict[str, dict]] = {}
    for r in run_records:
        by_case.setdefault(r["case"], {})[r["run"]] = r
    rows = []
    for case, rr in by_case.items():
        if undrained not in rr or drained not in rr:
            raise ValueError(f"case {case}: needs runs {undrained} and {drained}, has {sorted(rr)}")
        u, d = rr[undrained], rr[drained]
        rows.append({
            "case": case, "knob": u["knob"], "overrides": json.dumps(u["overrides"], sort_keys=True),
            "sample": u["sample"],
            "M_cs": 0.5 * (u["M_cs"] + d["M_cs"]), "M_cs_undrained": u["M_cs"],
            "M_cs_drained": d["M_cs"], "p_cs": u["p_cs"], "q_cs": u["q_cs"],
            "q_peak": u["q_peak"], "e_cs": d["e_cs"], "p_cs_drained": d["p_cs"],
            "cs_reached_undrained": u["cs_reached"], "cs_reached_drained": d["cs_reached"],
            "strain_end_undrained": u["strain_end"], "strain_end_drained": d["strain_end"],
            "steps": u["n_steps"] + d["n_steps"],
            "steps_planned": u["n_steps_planned"] + d["n_steps_planned"],
            "stopped_at_cs_undrained": bool(u["stopped_at_cs"]),
            "stopped_at_cs_drained": bool(d["stopped_at_cs"]),
            "e_start_undrained": u["e_start"], "e_start_drained": d["e_start"],
            "cpu_time_s": u["cpu_time_s"] + d["cpu_time_s"],
            "wall_time_s": u["wall_time_s"] + d["wall_time_s"],
            "n_particles": u["n_particles"], "strain_rate": u["strain_rate"],
            "timestep_fraction": u["timestep_fraction"], "output_strain": u["output_strain"],
            "neighbor": u["neighbor"], "skin_fraction": u["skin_fraction"],
            "stop_at_cs": u["stop_at_cs"], "seed": u["seed"], "cs_window": u["cs_window"],
            "cs_samples_undrained": u["cs_samples"], "cs_samples_drained": d["cs_samples"],
            "cs_note": "; ".join(f"{r['run']}: {r['cs_note']}" for r in (u, d) if r.get("cs_note")),
            "I_cs_undrained": u["I_cs"], "I_cs_drained": d["I_cs"],
            "I_max_undrained": u["I_max"], "I_max_drained": d["I_max"],
            "I_frac_above_undrained": u["I_frac_above"], "I_frac_above_drained": d["I_frac_above"],
            "I_below_from_strain_undrained": u["I_below_from_strain"],
            "I_below_from_strain_drained": d["I_below_from_strain"],
        })
    return pd.DataFrame(rows).set_index("case")


def add_errors(df, reference: str = REFERENCE, baseline: str = BASELINE):
    """Errors against the reference (rel % or abs) and speed-ups, as new columns."""
    df = df.copy()
    if reference not in df.index:
        raise ValueError(f"no '{reference}' case among {sorted(df.index)}")
    ref = df.loc[reference]
    for m, (_, _, kind) in MEASURES.items():
        if kind == "rel":
            df[f"err_{m}"] = 100.0 * (df[m] - ref[m]) / ref[m]
        else:
            df[f"err_{m}"] = df[m] - ref[m]
    df["speedup_vs_reference"] = ref["cpu_time_s"] / df["cpu_time_s"]
    df["speedup_vs_reference_wall"] = ref["wall_time_s"] / df["wall_time_s"]
    if baseline in df.index:
        df["speedup_vs_baseline"] = df.loc[baseline, "cpu_time_s"] / df["cpu_time_s"]
    return df


def noise_floor(df, baseline: str = BASELINE) -> dict:
    """Per measure: the largest |seed replicate - baseline|, in the error's units."""
    seeds = df[df.knob == NOISE]
    out = {}
    for m, (_, _, kind) in MEASURES.items():
        if not len(seeds) or baseline not in df.index:
            out[m] = float("nan")
            continue
        diff = (seeds[f"err_{m}"] - df.loc[baseline, f"err_{m}"]).abs()
        out[m] = float(diff.max())
    return out


def pareto_front(times, errors) -> list[int]:
    """Indices of the points no other point beats: lower-or-equal time and error, one strictly.

    Returned in order of increasing time.  Non-finite points are never on the front.
    """
    t = np.asarray(times, dtype=float)
    e = np.asarray(errors, dtype=float)
    idx = [i for i in range(t.size) if np.isfinite(t[i]) and np.isfinite(e[i])]
    front = []
    for i in idx:
        dominated = any((t[j] <= t[i] and e[j] <= e[i]) and (t[j] < t[i] or e[j] < e[i])
                        for j in idx if j != i)
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: (t[i], e[i]))


def knob_value(row, knob: str):
    """The value of a case's knob, from its row (the baseline's own value for the baseline)."""
    col = {"shear.strain_rate": "strain_rate", "shear.timestep_fraction": "timestep_fraction",
           "sample.n_particles": "n_particles", "lammps.neighbor": "neighbor",
           "lammps.skin_fraction": "skin_fraction", "shear.output_strain": "output_strain",
           "shear.stop_at_cs": "stop_at_cs", "seed": "seed"}.get(knob)
    if col is None:
        return json.loads(row["overrides"]).get(knob)
    return row[col]


# ----------------------------------------------------------------- report
def _fmt(x, spec=".3g", unit=""):
    """format(x, spec) + unit, or 'n/a' for a missing or non-finite x."""
    if x is None or (isinstance(x, (float, np.floating)) and not math.isfinite(x)):
        return "n/a"
    return format(x, spec) + unit


def _value_label(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):g}"
    return str(v)


def accuracy_report(run_jsons: list[Path], sample_jsons: list[Path], out_dir: Path,
                    undrained: str, drained: str, chosen: list[str]) -> list[Path]:
    """index.md, cases.csv and the figures in out_dir, from the runs' and samples' JSONs."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = [json.loads(Path(p).read_text()) for p in run_jsons]
    samples = [json.loads(Path(p).read_text()) for p in sample_jsons]
    df = add_errors(case_table(records, undrained, drained))
    noise = noise_floor(df)
    written: list[Path] = []

    def atomic(name: str, write):
        path = out_dir / name
        with atomic_output(path) as tmp:
            write(tmp)
        written.append(path)

    csv_df = df.reset_index()
    atomic("cases.csv", lambda t: csv_df.to_csv(t, index=False, float_format="%.6g"))
    knobs, fig_names, figs = _accuracy_figures(df, noise, records, run_jsons, undrained, drained,
                                               chosen)
    for name, fig in figs:
        atomic(name, lambda t, fig=fig: fig.savefig(t, format="png", dpi=130))
        plt.close(fig)
    ctx = {"df": df, "ref": df.loc[REFERENCE],
           "base": df.loc[BASELINE] if BASELINE in df.index else None, "noise": noise,
           "samples": samples, "records": records,
           "by_case_run": {(r["case"], r["run"]): Path(p) for r, p in zip(records, run_jsons)},
           "undrained": undrained, "drained": drained, "chosen": chosen, "knobs": knobs,
           "fig_names": fig_names}
    lines = [line for part in (_md_intro, _md_inertial_number, _md_all_cases, _md_chosen,
                               _md_per_knob, _md_savings, _md_totals)
             for line in part(**ctx)]
    text = "\n".join(lines)
    atomic("index.md", lambda t: Path(t).write_text(text))
    return written


def _accuracy_figures(df, noise, records, run_jsons, undrained, drained, chosen):
    """The figures: per knob and measure, error against CPU time with its Pareto front;
    every case per measure; the stress paths of the reference, baseline and chosen cases.
    Returns (the knobs, measure -> its figure's name, [(name, figure)])."""
    import matplotlib.pyplot as plt  # noqa: PLC0415
    import pandas as pd  # noqa: PLC0415

    figs = []
    ref = df.loc[REFERENCE]
    knobs = [k for k in KNOB_LABELS if k != NOISE and (df.knob == k).any()]
    others = sorted(set(df.knob) - set(KNOB_LABELS) - {REFERENCE, BASELINE, "combined"})
    knobs += others
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    knob_color = {k: colors[i % len(colors)] for i, k in enumerate(knobs + ["combined", NOISE])}

    def err_abs(sub, m):
        return sub[f"err_{m}"].abs().clip(lower=1e-6)

    def err_axis_label(m):
        label, _, kind = MEASURES[m]
        return f"|error of {label}| [%]" if kind == "rel" else f"|error of {label}| (absolute)"

    def decorate(ax, m):
        if math.isfinite(noise[m]) and noise[m] > 0:
            ax.axhspan(1e-6, noise[m], color="0.85", zorder=0,
                       label="seed noise floor (|replicate - baseline|)")
        ax.axvline(ref["cpu_time_s"], color="k", ls=":", lw=1, label="reference CPU time")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU time of the case's two runs [s]")
        ax.set_ylabel(err_axis_label(m))

    def ylims(ax, values, m):
        v = np.asarray([x for x in values if np.isfinite(x) and x > 1e-6] +
                       ([noise[m]] if math.isfinite(noise[m]) and noise[m] > 0 else []))
        if v.size:
            ax.set_ylim(v.min() / 3.0, v.max() * 3.0)

    # per knob, one figure per measure: error against time with the Pareto front
    fig_names = {}
    for m in MEASURES:
        ncol = 3
        nrow = max(1, math.ceil(len(knobs) / ncol))
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.3 * ncol, 3.5 * nrow), squeeze=False)
        for ax in axes.flat[len(knobs):]:
            ax.set_visible(False)
        for ax, k in zip(axes.flat, knobs):
            sub = df[(df.knob == k) | (df.index == BASELINE)]
            t, e = sub["cpu_time_s"].to_numpy(), err_abs(sub, m).to_numpy()
            decorate(ax, m)
            is_base = (sub.index == BASELINE)
            ax.scatter(t[~is_base], e[~is_base], color=knob_color[k], zorder=3)
            ax.scatter(t[is_base], e[is_base], color=knob_color[k], marker="*", s=120, zorder=3,
                       label="baseline")
            for (case, row), ti, ei in zip(sub.iterrows(), t, e):
                lbl = _value_label(knob_value(row, k)) + (" (baseline)" if case == BASELINE else "")
                ax.annotate(lbl, (ti, ei), textcoords="offset points", xytext=(4, 4), fontsize=7)
            front = pareto_front(t, e)
            ax.plot(t[front], e[front], "-o", color=knob_color[k], lw=1, mfc="none", mec="k",
                    ms=11, zorder=2, label="Pareto front")
            ax.set_title(KNOB_LABELS.get(k, k), fontsize=9)
            ylims(ax, e, m)
        axes.flat[0].legend(fontsize=6, loc="best")
        fig.suptitle(f"error of {MEASURES[m][0]} against the reference, per knob "
                     "(each varied alone from the baseline)", fontsize=10)
        fig.tight_layout()
        fig_names[m] = f"knobs_{m}.png"
        figs.append((fig_names[m], fig))

    # all cases, one panel per measure
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5), squeeze=False)
    cases = df.drop(index=REFERENCE)
    for ax, m in zip(axes.flat, MEASURES):
        decorate(ax, m)
        t, e = cases["cpu_time_s"].to_numpy(), err_abs(cases, m).to_numpy()
        for k in list(dict.fromkeys(cases.knob)):
            sub = cases[cases.knob == k]
            ax.scatter(sub["cpu_time_s"], err_abs(sub, m), zorder=3,
                       color="k" if k == BASELINE else knob_color.get(k, "0.4"),
                       marker="*" if k in (BASELINE, "combined") else "o",
                       s=90 if k in (BASELINE, "combined") else 30,
                       label=KNOB_LABELS.get(k, k))
        for case, ti, ei in zip(cases.index, t, e):
            ax.annotate(case, (ti, ei), textcoords="offset points", xytext=(3, 3), fontsize=6)
        front = pareto_front(t, e)
        ax.plot(t[front], e[front], "-", color="k", lw=1, label="Pareto front (all cases)")
        ylims(ax, e, m)
        ax.set_title(MEASURES[m][0], fontsize=9)
    axes.flat[0].legend(fontsize=6, loc="best")
    fig.suptitle("all cases: error against the reference and CPU time", fontsize=10)
    fig.tight_layout()
    figs.append(("all_cases.png", fig))

    # the stress paths behind the numbers: reference, baseline and the chosen cases
    series_cases = [c for c in dict.fromkeys([REFERENCE, BASELINE, *chosen]) if c in df.index]
    by_case_run = {(r["case"], r["run"]): Path(p) for r, p in zip(records, run_jsons)}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for c in series_cases:
        su = pd.DataFrame(series.read(by_case_run[(c, undrained)].with_suffix(".series.txt")))
        sd = pd.DataFrame(series.read(by_case_run[(c, drained)].with_suffix(".series.txt")))
        axes[0].plot(su.axial_strain, su.q / 1e6, label=c)
        axes[1].plot(su.axial_strain, su.q / su.p_eff.where(su.p_eff > 0), label=f"{c} undrained")
        axes[1].plot(sd.axial_strain, sd.q / sd.p_eff.where(sd.p_eff > 0), ls="--",
                     label=f"{c} drained")
        axes[2].plot(sd.axial_strain, sd.void_ratio, label=c)
    axes[0].set_ylabel(f"q [MPa] ({undrained})")
    axes[1].set_ylabel("q/p'")
    axes[2].set_ylabel(f"void ratio ({drained})")
    for ax in axes:
        ax.set_xlabel("axial strain")
        ax.legend(fontsize=6)
    fig.tight_layout()
    figs.append(("series.png", fig))

    return knobs, fig_names, figs


def _md_intro(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: the benchmark in words, and the reference's settings."""
    L: list[str] = []
    ref_over = json.loads(ref["overrides"])
    L += ["# Run time against error", "",
          "Each case changes one setting of the study (the smoke scene; `baseline` = the smoke "
          "defaults) and runs the study's two runs from its prepared sample: "
          f"`{undrained}` (undrained) gives p'_cs, q_peak and q/p' at critical state; "
          f"`{drained}` gives e_cs and q/p' at critical state. M_cs is the mean of the two "
          "stress ratios. Critical-state values are the means over the final "
          f"{_fmt(ref['cs_window'], 'g')} of axial strain (demtriax.data.critical_state). Errors "
          "are against the reference case: relative for M_cs, p'_cs, q_peak, absolute for e_cs. "
          "Time is the CPU time of the case's two LAMMPS runs (shearing, with their "
          "consolidation; the shared sample's preparation is counted apart, under *measured "
          "savings*). The grey band on every figure is the noise floor: the largest difference "
          "between a seed replicate of the baseline and the baseline itself, i.e. what another "
          "sample of the same scene changes.", ""]
    L += ["Reference settings: the study's, with "
          + ", ".join(f"`{k}: {_value_label(v)}`" for k, v in ref_over.items()) + ".", ""]

    return L


def _md_inertial_number(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: the reference's inertial number, per run."""
    L: list[str] = []
    # inertial number of the reference
    L += ["## The reference and its inertial number", "",
          f"I = strain rate x d50 x sqrt(density / p'), from each run's series; the limit "
          f"taken as quasi-static is I <= {I_QUASI_STATIC:g}.", "",
          "| case | run | strain rate [1/s] | max I | I at critical state | share of the run "
          "with I above the limit | I stays below the limit from axial strain |",
          "|---|---|---|---|---|---|---|"]
    for c in [REFERENCE, BASELINE]:
        if c not in df.index:
            continue
        row = df.loc[c]
        for run_id, tag in [(undrained, "undrained"), (drained, "drained")]:
            below = row[f"I_below_from_strain_{tag}"]
            L.append(f"| {c} | {run_id} | {_fmt(row['strain_rate'], 'g')} | "
                     f"{_fmt(row[f'I_max_{tag}'], '.2e')} | {_fmt(row[f'I_cs_{tag}'], '.2e')} | "
                     f"{_fmt(100 * row[f'I_frac_above_{tag}'], '.0f')} % | "
                     f"{'never' if not math.isfinite(below) else _fmt(below, '.3f')} |")
    ru, rd = ref["I_frac_above_undrained"], ref["I_frac_above_drained"]
    L += ["", f"The reference exceeds I = {I_QUASI_STATIC:g} over {100 * ru:.0f} % of its "
          f"undrained run and {100 * rd:.0f} % of its drained run (share of the output samples, "
          "which are evenly spaced in axial strain)."
          + (" The drained run stays near its confining stress, where I is largest, so it is "
             "the one the reference cannot hold quasi-static within the time budget."
             if rd > ru else ""), ""]

    return L


def _md_all_cases(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: every case's values and errors, the noise floor and the start states."""
    L: list[str] = []
    # the table of all cases
    L += ["## All cases", "",
          "| case | knob = value | M_cs | err | p'_cs [MPa] | err | q_peak [MPa] | err | e_cs | err "
          "| e_0 | CS reached (U/D) | end strain (U/D) | steps | CPU [s] | wall [s] | speed-up vs ref "
          "| vs baseline |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    order = [REFERENCE, BASELINE] + [c for c in df.sort_values(["knob"]).index
                                     if c not in (REFERENCE, BASELINE)]
    for c in order:
        row = df.loc[c]
        over = json.loads(row["overrides"])
        kv = ", ".join(f"{k} = {_value_label(v)}" for k, v in over.items()) or "(study's settings)"
        cells = [c, kv, _fmt(row["M_cs"], ".4f"), _fmt(row["err_M_cs"], "+.2f", " %"),
                 _fmt(row["p_cs"] / 1e6, ".3f"), _fmt(row["err_p_cs"], "+.1f", " %"),
                 _fmt(row["q_peak"] / 1e6, ".3f"), _fmt(row["err_q_peak"], "+.1f", " %"),
                 _fmt(row["e_cs"], ".4f"), _fmt(row["err_e_cs"], "+.4f"),
                 _fmt(row["e_start_undrained"], ".4f"),
                 f"{'y' if row['cs_reached_undrained'] else 'n'}/"
                 f"{'y' if row['cs_reached_drained'] else 'n'}",
                 f"{row['strain_end_undrained']:.3f}/{row['strain_end_drained']:.3f}",
                 str(int(row["steps"])), f"{row['cpu_time_s']:.0f}", f"{row['wall_time_s']:.0f}",
                 f"{row['speedup_vs_reference']:.2f}x",
                 _fmt(row.get("speedup_vs_baseline", float("nan")), ".2f", "x")]
        L.append("| " + " | ".join(cells) + " |")
    L += ["", "e_0: void ratio at the start of shearing, after the run's own consolidation to its "
          "stress from the shared sample. Steps: time steps of the two shear stages, as the "
          "runner counts them (without the consolidation). "
          "CPU time: user + system time of the LAMMPS processes. All columns, with more: "
          "`cases.csv`.", ""]
    bad = df[df["cs_note"].astype(str).str.len() > 0]
    for c, row in bad.iterrows():
        L += [f"`{c}`: no critical-state values ({row['cs_note']}).", ""]
    # the start state: the runs' own consolidation moves it
    e0 = df["e_start_undrained"]
    dense_e = {s["sample"]: s["dense_void_ratio"] for s in samples}
    L += [f"The void ratio at the start of shearing ranges from {e0.min():.4f} (`{e0.idxmin()}`) to "
          f"{e0.max():.4f} (`{e0.idxmax()}`); the prepared samples' void ratios are "
          + ", ".join(f"{v:.4f}" for v in sorted(dense_e.values())) + ". The runs' consolidation "
          "to their stress is part of each case, so its effect on the start state is part of the "
          "errors above.", ""]
    nf = ", ".join(MEASURES[m][0] + " " + (_fmt(noise[m], ".2f", " %") if MEASURES[m][2] == "rel"
                                           else _fmt(noise[m], ".4f")) for m in MEASURES)
    n_seeds = int((df.knob == NOISE).sum())
    L += [f"Noise floor ({n_seeds} seed replicate(s) of the baseline): {nf}." if n_seeds
          else "No seed replicates: no noise floor.", ""]
    if n_seeds:
        above = []
        for m in MEASURES:
            if not math.isfinite(noise[m]):
                continue
            names = [c for c in df.index if c not in (REFERENCE,) and df.loc[c, "knob"] != NOISE
                     and abs(df.loc[c, f"err_{m}"]) > noise[m]]
            above.append(f"{MEASURES[m][0]}: " + (", ".join(f"`{c}`" for c in names) or "none"))
        L += ["Cases whose |error| is above the noise floor (the others are within what another "
              "sample of the scene changes): " + "; ".join(above) + ".", ""]
    # cases that leave the model as it is: only the order of the floating-point sums changes
    same_model = df[df.knob.isin(SAME_MODEL_KNOBS)]
    if len(same_model) and base is not None:
        spread = []
        for m in MEASURES:
            d = (same_model[f"err_{m}"] - base[f"err_{m}"]).abs().max()
            spread.append(MEASURES[m][0] + " " + (_fmt(d, ".2f", " %") if MEASURES[m][2] == "rel"
                                                  else _fmt(d, ".4f")))
        L += ["Round-off spread: the cases that leave the model as it is ("
              + ", ".join(f"`{c}`" for c in same_model.index) + ": the neighbour list is checked "
              "every step, so the same contacts act and only the order of the floating-point sums "
              "changes) differ from the baseline by up to " + ", ".join(spread) + " (in the units "
              "of the errors).", ""]
    # the start state per knob value
    e0_lines = []
    for k in [k for k in KNOB_LABELS if (df.knob == k).any()]:
        sub = df[(df.knob == k) | (df.index == BASELINE)]
        vals = sorted(((knob_value(r, k), r["e_start_undrained"]) for _, r in sub.iterrows()),
                      key=lambda x: (str(type(x[0])), x[0]))
        e0_lines.append(f"{KNOB_LABELS[k]}: " + ", ".join(f"{_value_label(v)} -> {e:.4f}"
                                                         for v, e in vals))
    if e0_lines:
        L += ["e_0 by knob value (the baseline included; the reference: "
              f"{ref['e_start_undrained']:.4f}):", ""] + [f"- {x}" for x in e0_lines] + [""]

    return L


def _md_chosen(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: the chosen defaults' errors and speed-ups."""
    L: list[str] = []
    # chosen defaults
    L += ["## The chosen smoke defaults", "",
          "| case | settings | error of M_cs | error of p'_cs | error of q_peak | error of e_cs "
          "| CPU [s] | speed-up over the reference |", "|---|---|---|---|---|---|---|---|"]
    for c in chosen:
        if c not in df.index:
            continue
        row = df.loc[c]
        over = json.loads(row["overrides"])
        kv = ", ".join(f"{k} = {_value_label(v)}" for k, v in over.items()) or "the smoke defaults"
        cells = [c, kv, _fmt(row["err_M_cs"], "+.2f", " %"), _fmt(row["err_p_cs"], "+.1f", " %"),
                 _fmt(row["err_q_peak"], "+.1f", " %"), _fmt(row["err_e_cs"], "+.4f"),
                 _fmt(row["cpu_time_s"], ".0f"), f"{row['speedup_vs_reference']:.1f}x"]
        L.append("| " + " | ".join(cells) + " |")
    L += [""]

    return L


def _md_per_knob(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: the per-knob Pareto fronts and the figures."""
    L: list[str] = []
    # per-knob Pareto fronts
    L += ["## Per knob", "",
          "Each knob varied alone from the baseline; the Pareto front holds the settings that "
          "no other setting of the same knob beats on both CPU time and |error|.", ""]
    for m in MEASURES:
        L += [f"![error of {MEASURES[m][0]} per knob]({fig_names[m]})", ""]
    L += ["| knob | Pareto front in M_cs (value: |err|, CPU s) | Pareto front in p'_cs |", "|---|---|---|"]
    for k in knobs:
        sub = df[(df.knob == k) | (df.index == BASELINE)]
        cells = []
        for m in ("M_cs", "p_cs"):
            t, e = sub["cpu_time_s"].to_numpy(), sub[f"err_{m}"].abs().to_numpy()
            front = pareto_front(t, e)
            cells.append("; ".join(f"{_value_label(knob_value(sub.iloc[i], k))}: {e[i]:.2f} %, "
                                   f"{t[i]:.0f} s" for i in front))
        L.append(f"| {KNOB_LABELS.get(k, k)} | {cells[0]} | {cells[1]} |")
    L += ["", "![all cases](all_cases.png)", "",
          "Stress paths of the reference, the baseline and the chosen cases:", "",
          "![series](series.png)", ""]

    return L


def _md_savings(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: the savings measured: stopping at critical state, outputs, neighbour lists,
    shared samples."""
    import pandas as pd  # noqa: PLC0415

    L: list[str] = []
    # measured savings
    L += ["## Measured savings", ""]

    def single(knob):
        return df[df.knob == knob]

    if base is not None:
        stop = single("shear.stop_at_cs")
        if len(stop):
            for c, row in stop.iterrows():
                # the pair: this case and the baseline, one stopping at CS and one not
                if bool(row["stop_at_cs"]) == bool(base["stop_at_cs"]):
                    continue
                on, off = (row, base) if row["stop_at_cs"] else (base, row)
                on_n, off_n = (c, BASELINE) if row["stop_at_cs"] else (BASELINE, c)
                ds = off["steps"] - on["steps"]
                L.append(
                    f"- **Stop at critical state** (`{on_n}` stops, `{off_n}` runs to the final "
                    f"strain): {int(on['steps'])} steps instead of {int(off['steps'])} "
                    f"({100 * ds / off['steps']:.0f} % fewer), CPU {on['cpu_time_s']:.0f} s instead "
                    f"of {off['cpu_time_s']:.0f} s ({off['cpu_time_s'] - on['cpu_time_s']:.0f} s "
                    f"saved, {off['cpu_time_s'] / on['cpu_time_s']:.2f}x); the stopping runs ended at "
                    f"axial strain {on['strain_end_undrained']:.3f} (undrained, "
                    f"{'stopped at CS' if on['stopped_at_cs_undrained'] else 'not stopped'}) and "
                    f"{on['strain_end_drained']:.3f} (drained, "
                    f"{'stopped at CS' if on['stopped_at_cs_drained'] else 'not stopped'}). "
                    f"Stopping changed M_cs by {on['M_cs'] - off['M_cs']:+.4f} "
                    f"({100 * (on['M_cs'] - off['M_cs']) / off['M_cs']:+.2f} %), p'_cs by "
                    f"{100 * (on['p_cs'] - off['p_cs']) / off['p_cs']:+.1f} %, e_cs by "
                    f"{on['e_cs'] - off['e_cs']:+.4f}; the errors against the reference: M_cs "
                    f"{on['err_M_cs']:+.2f} % stopping, {off['err_M_cs']:+.2f} % not.")
                # where the stopping undrained run ended on its q curve
                su = pd.DataFrame(series.read(
                    by_case_run[(on_n, undrained)].with_suffix(".series.txt")))
                ipk = int(np.nanargmax(su.q.to_numpy(float)))
                q_end, q_pk = float(su.q.iloc[-1]), float(su.q.iloc[ipk])
                win = su.axial_strain >= su.axial_strain.iloc[-1] - on["cs_window"]
                L.append(
                    f"  In `{on_n}`'s undrained run q peaked at {q_pk / 1e6:.1f} MPa (axial strain "
                    f"{su.axial_strain.iloc[ipk]:.3f}) and was {q_end / 1e6:.1f} MPa at the stop "
                    f"({100 * (q_end / q_pk - 1):+.0f} %); over the final window q went from "
                    f"{su.q[win].iloc[0] / 1e6:.1f} to {q_end / 1e6:.1f} MPa.")
        else:
            L.append("- **Stop at critical state**: no case in this benchmark.")
        for knob, what in [("shear.output_strain", "Output interval"),
                           ("lammps.neighbor", "Neighbour list")]:
            sub = single(knob)
            if not len(sub):
                L.append(f"- **{what}**: no case in this benchmark.")
                continue
            parts = []
            for c, row in sub.sort_values("cpu_time_s").iterrows():
                parts.append(
                    f"`{c}` ({_value_label(knob_value(row, knob))}): CPU {row['cpu_time_s']:.0f} s "
                    f"vs {base['cpu_time_s']:.0f} s ({row['speedup_vs_baseline']:.2f}x), "
                    f"M_cs {100 * (row['M_cs'] - base['M_cs']) / base['M_cs']:+.2f} %, "
                    f"p'_cs {100 * (row['p_cs'] - base['p_cs']) / base['p_cs']:+.2f} % vs the baseline")
            L.append(f"- **{what}** (baseline {_value_label(knob_value(base, knob))}): "
                     + "; ".join(parts) + ".")
    # sample sharing
    L.append("- **Sample sharing**: cases with the same sample, preparation, material and seed "
             "run from one prepared sample. Without sharing, every run would prepare its own:")
    L += ["", "| sample | N | seed | cases | runs using it | preparation wall [s] | "
          "preparation CPU [s] | saved by sharing: (runs - 1) x preparation CPU [s] |",
          "|---|---|---|---|---|---|---|---|"]
    total_saved = 0.0
    for s in sorted(samples, key=lambda s: (s["n"], s["seed"])):
        users = sorted({r["case"] for r in records if r["sample"] == s["sample"]})
        n_runs = sum(r["sample"] == s["sample"] for r in records)
        saved = (n_runs - 1) * s["cpu_time_s"]
        total_saved += saved
        L.append(f"| {s['sample']} | {s['n']} | {s['seed']} | {', '.join(users)} | {n_runs} | "
                 f"{s['prepare_wall_time_s']:.1f} | {s['cpu_time_s']:.1f} | {saved:.0f} |")
    L += ["", f"In all, sharing saved {total_saved:.0f} CPU-s of preparation in this benchmark.", ""]

    return L


def _md_totals(df, ref, base, noise, samples, records, by_case_run, undrained, drained, chosen,
        knobs, fig_names) -> list[str]:
    """index.md: what the benchmark cost and what it does not cover; provenance."""
    n_seeds = int((df.knob == NOISE).sum())
    L: list[str] = []
    # totals and what is not covered
    tot_cpu = df["cpu_time_s"].sum() + sum(s["cpu_time_s"] for s in samples)
    # the reference's cost per particle-step, and the N its two runs could have in an hour
    c_ps = ref["cpu_time_s"] / (ref["n_particles"] * ref["steps"]) if ref["steps"] else float("nan")
    n_hour = 2 * 3600.0 / (c_ps * ref["steps"]) if math.isfinite(c_ps) and c_ps > 0 else float("nan")
    L += ["## Cost of this benchmark", "",
          f"{len(df)} cases ({len(df) * 2} runs) and {len(samples)} samples: "
          f"{tot_cpu / 60:.1f} CPU-minutes of LAMMPS in all; the reference alone "
          f"{ref['cpu_time_s'] / 60:.1f} CPU-minutes. The runs' wall time was "
          f"{df['wall_time_s'].sum() / df['cpu_time_s'].sum():.1f} times their CPU time in all "
          "(one rank per run: the excess is time spent waiting for a core on the shared "
          "machine, or on I/O), which is why the cost measure here is CPU time.", "",
          "## What this benchmark does not cover", "",
          "- The size of the scene: the issue asks for the largest N that fits in about an "
          "hour as the reference; the budget of this benchmark (about 40 minutes on 2 cores for "
          "all of it) does not allow that. The reference is the smoke scene's sample, so the "
          "errors above are those of the run settings on this scene, not of the scene against "
          "a larger one; the N cases show only how the results move with N."
          + (f" At the reference's settings, its measured {1e9 * c_ps:.0f} ns of CPU per "
             f"particle-step (its two runs, {int(ref['steps'])} shear steps) would allow about "
             f"N = {n_hour:,.0f} for its two runs in an hour on 2 cores, if the cost grows as N "
             "(an extrapolation, not a measurement)." if math.isfinite(n_hour) else ""),
          "- The reference itself is not converged: its errors against a slower, finer run are "
          "unknown, and it is not quasi-static everywhere (the inertial number table above).",
          f"- One sample per case: the noise floor comes from {n_seeds} replicate(s) only.", ""]
    L += ["Provenance: LAMMPS " + str(records[0].get("lammps_version", "unknown"))
          + ", commit " + str(records[0].get("git_commit", "unknown")).split("+")[0][:12]
          + ("+local changes" if "+dirty" in str(records[0].get("git_commit", "")) else "") + ".", ""]
    return L
