#!/usr/bin/env python
"""Stopping at critical state, validated by replaying full-length runs.

    .venv/bin/python -m demtriax.bench.stop_at_cs [--config configs/smoke.yaml]
        [--cores 2] [--rate-tols 0.02,0.05,0.1] [--windows 0.05,0.1]

Runs the study of --config through the workflow with shear.stop_at_cs false (every run of
every replicate to its final strain): the study itself if it has stop_at_cs false, else
the same study under the name <study>-fullstrain (its config written to build/bench/);
up-to-date results are reused.  Then, for each critical-state
setting (the config's own, and every --windows x --rate-tols pair), it replays the stop
check on every series (demtriax.data.critical_state.first_stop: the check at every
checkpoint_strain from cs_min_strain on).  A run that stops is the same run up to its
stop, so the replay gives exactly the values a stopping run would have.

Per setting it prints how many runs would stop, the shear steps they would save, and per
run the ensemble means of p'_cs, q_cs and e_cs at the stop and at the final strain: the
difference of the means against the half-width of the final values' 95 % interval
(within: the stop changes the ensemble result by less than its own uncertainty).  It also
prints how much p' and q really still moved after each stop (the least-squares slope from
the stop to the final strain, per 1 % of strain, relative to the value at the stop).
"""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from demtriax.core.paths import REPO
from demtriax.data import series, stats
from demtriax.data.critical_state import critical_state, first_stop
from demtriax.plan import config, registry, study
from demtriax.styles import env

QUANTITIES = ("p_cs", "q_cs", "e_cs")


def run_study(cfg_path: Path, cores: int) -> None:
    snakemake = str(Path(sys.executable).parent / "snakemake")
    subprocess.run([snakemake, "--cores", str(cores), "--keep-going", "--configfile",
                    str(cfg_path), "--directory", str(REPO), "--snakefile",
                    str(REPO / "Snakefile")], check=True, env=env.runtime_env(), cwd=REPO)


def after_stop_trend(cols: dict, stop: dict, window: float) -> dict:
    """How p' and q moved from the stop to the end: slope per 1 % of strain, relative to the
    value at the stop; NaN where less than one window of strain is left after the stop (a
    slope over fewer outputs is the fluctuation, not the trend)."""
    ea = cols["axial_strain"]
    later = ea >= stop["strain_end"] - 1e-12
    out = {}
    for key, name in (("p", "p_eff"), ("q", "q")):
        if later.sum() < 3 or ea[-1] - stop["strain_end"] < window - 1e-9:
            out[key] = float("nan")
            continue
        slope = np.polyfit(ea[later] / 0.01, cols[name][later], 1)[0]
        out[key] = float(slope / abs(stop[f"{key}_cs"]))
    return out


def replay(runs: dict, cfg: dict, window: float, rate_tol: float, e_tol: float) -> list[dict]:
    """Per (run, replicate): the values at the stop (or the end) and at the final strain."""
    sh = cfg["shear"]
    rows = []
    for (rid, k), (cols, meta) in sorted(runs.items()):
        check_e = registry.path(meta["method"]).volume_changes
        every = max(1, round(sh["checkpoint_strain"] / sh["output_strain"]))
        final = critical_state(cols["axial_strain"], cols["p_eff"], cols["q"],
                               cols["void_ratio"], window=window, rate_tol=rate_tol,
                               e_tol=e_tol, check_e=check_e)
        stop = first_stop(cols["step"], cols["axial_strain"], cols["p_eff"], cols["q"],
                          cols["void_ratio"], every, sh["cs_min_strain"], window, rate_tol,
                          e_tol, check_e)
        row = {"run": rid, "replicate": k, "steps_full": int(cols["step"][-1]),
               "stopped": stop is not None}
        at = stop or final
        row["steps"] = int(stop["step"]) if stop else row["steps_full"]
        row["strain_stop"] = float(at["strain_end"])
        for q in QUANTITIES:
            row[f"{q}_stop"], row[f"{q}_final"] = float(at[q]), float(final[q])
        row["bound_p"], row["bound_q"] = at["p_trend_bound"], at["q_trend_bound"]
        moved = (after_stop_trend(cols, stop, window) if stop
                 else {"p": float("nan"), "q": float("nan")})
        row["after_p"], row["after_q"] = moved["p"], moved["q"]
        rows.append(row)
    return rows


def report(rows: list[dict], label: str) -> None:
    n_stop = sum(r["stopped"] for r in rows)
    full = sum(r["steps_full"] for r in rows)
    steps = sum(r["steps"] for r in rows)
    print(f"\n== {label}: {n_stop} of {len(rows)} runs stop; shear steps {steps} of {full} "
          f"({100 * (1 - steps / full):.1f} % saved)")
    print(f"  {'run':26s} {'stops':>5s} {'strain':>13s} "
          + " ".join(f"{'Δ' + q + ' / CI½':>22s}" for q in QUANTITIES))
    worst_after = {"p": float("nan"), "q": float("nan")}
    outside = 0
    for rid in dict.fromkeys(r["run"] for r in rows):
        rr = [r for r in rows if r["run"] == rid]
        strains = [r["strain_stop"] for r in rr]
        cells = []
        for q in QUANTITIES:
            fin = stats.mean_ci([r[f"{q}_final"] for r in rr])
            diff = float(np.mean([r[f"{q}_stop"] for r in rr])) - fin["mean"]
            half = fin["ci_high"] - fin["mean"]
            ok = abs(diff) <= half if np.isfinite(half) else False
            if not ok and any(r["stopped"] for r in rr):
                outside += 1
            cells.append(f"{diff:+10.4g} / {half:9.3g}{'' if ok else '!'}")
        for r in rr:
            for key in ("p", "q"):
                if np.isfinite(r[f"after_{key}"]):
                    worst_after[key] = np.nanmax([worst_after[key], abs(r[f"after_{key}"])])
        print(f"  {rid:26s} {sum(r['stopped'] for r in rr):5d} "
              f"{min(strains):6.3f}-{max(strains):5.3f} " + " ".join(f"{c:>22s}" for c in cells))
    bounds = [max(r["bound_p"], r["bound_q"]) for r in rows if r["stopped"]]
    print(f"  stop value outside the final ensemble's 95 % half-width: {outside} "
          "(run, quantity) pair(s) ('!')")
    if n_stop:
        n_after = sum(np.isfinite(r["after_p"]) for r in rows)
        print(f"  at the stops: the largest trend bound of p', q {max(bounds):.4f} per 1 %; "
              f"what they really still moved to the final strain (the {n_after} stops with at "
              f"least one window left): p' {worst_after['p']:.4f}, q {worst_after['q']:.4f} "
              "per 1 % (largest |slope|)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--config", type=Path, default=REPO / "configs" / "smoke.yaml")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--rate-tols", default="0.02,0.05,0.1")
    ap.add_argument("--windows", default="0.05,0.1")
    a = ap.parse_args(argv)
    raw = config.read_yaml(a.config)
    if (raw.get("shear") or {}).get("stop_at_cs"):
        full = copy.deepcopy(raw)
        full["study"] = f"{raw['study']}-fullstrain"
        full["shear"]["stop_at_cs"] = False
        out = REPO / "build" / "bench" / f"{full['study']}.yaml"
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(config.canonical(full))
    else:                       # the study itself runs to its final strain
        full, out = raw, a.config
    run_study(out, a.cores)
    cfg = study.load_config(full)
    res = REPO / "results" / full["study"] / "runs"
    runs = {}
    for meta_path in sorted(res.glob("*/r*.json")):
        meta = json.loads(meta_path.read_text())
        cols = series.read(meta_path.with_suffix("").with_suffix(".series.txt"))
        runs[(meta["run_id"], int(meta["replicate"]))] = (cols, meta)
    sh = cfg["shear"]
    print(f"{len(runs)} full-length runs of {full['study']} "
          f"({len({k for _, k in runs})} replicates); checks every {sh['checkpoint_strain']} "
          f"of strain from {sh['cs_min_strain']} on")
    settings = [(sh["cs_window"], sh["cs_rate_tol"], "the config's")]
    settings += [(float(w), float(t), "") for w in a.windows.split(",")
                 for t in a.rate_tols.split(",")
                 if (float(w), float(t)) != (sh["cs_window"], sh["cs_rate_tol"])]
    for window, tol, what in settings:
        rows = replay(runs, cfg, window, tol, sh["cs_e_tol"])
        report(rows, f"window {window}, rate_tol {tol}, e_tol {sh['cs_e_tol']}"
               + (f" ({what})" if what else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
