#!/usr/bin/env python
"""What stopping at critical state saves on the smoke study, and what it changes.

    .venv/bin/python benchmarks/bench_stop_at_cs.py [--cores 2]

Runs the smoke study twice through the workflow: as configured (configs/smoke.yaml,
shear.stop_at_cs true: every run ends at the first 1 % check from 15 % axial strain on
where critical state is reached) and the same study with stop_at_cs false (every run to
its final strain 25 %), under the study name smoke-fullstrain (its config is written to
build/bench/).  Both share nothing but the code; the sample is the same (same seed).
Up-to-date results are reused.  It prints, per run and in total, the steps and the CPU
time of both, and the study's critical-state stress ratio M (the CSL fit of study.nc)
with and without stopping.  The targets: at least 25 % fewer steps, M within 2 %.
"""

from __future__ import annotations

import argparse
import copy
import subprocess
import sys
from pathlib import Path

import xarray as xr
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow"))

from demtriax import config, env  # noqa: E402

FULL = "smoke-fullstrain"


def run_study(config: Path, cores: int) -> None:
    snakemake = str(Path(sys.executable).parent / "snakemake")
    subprocess.run([snakemake, "--cores", str(cores), "--keep-going", "--configfile", str(config),
                    "--directory", str(REPO), "--snakefile", str(REPO / "Snakefile")],
                   check=True, env=env.runtime_env(), cwd=REPO)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--cores", type=int, default=2)
    a = ap.parse_args(argv)
    smoke = REPO / "configs" / "smoke.yaml"
    raw = config.read_yaml(smoke)
    if not raw["shear"].get("stop_at_cs"):
        raise SystemExit("configs/smoke.yaml has shear.stop_at_cs false: nothing to compare")
    full = copy.deepcopy(raw)
    full["study"] = FULL
    full["shear"]["stop_at_cs"] = False
    out = REPO / "build" / "bench" / f"{FULL}.yaml"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(full, sort_keys=False))
    run_study(smoke, a.cores)
    run_study(out, a.cores)
    ds_s = xr.open_dataset(REPO / "results" / raw["study"] / "study.nc")
    ds_f = xr.open_dataset(REPO / "results" / FULL / "study.nc")
    runs = [str(r) for r in ds_f["run"].values]
    print(f"{'run':24s} {'steps full':>11s} {'steps stop':>11s} {'end strain':>10s} "
          f"{'CPU full s':>10s} {'CPU stop s':>10s} {'M_cs full':>9s} {'M_cs stop':>9s}")
    tot = {"sf": 0, "ss": 0, "cf": 0.0, "cs": 0.0}
    for r in runs:
        f, s = ds_f.sel(run=r), ds_s.sel(run=r)
        sf, ss = int(f["n_steps"]), int(s["n_steps"])
        cf, cs = float(f["cpu_time_s"]), float(s["cpu_time_s"])
        tot["sf"] += sf
        tot["ss"] += ss
        tot["cf"] += cf
        tot["cs"] += cs
        print(f"{r:24s} {sf:11d} {ss:11d} {float(s['strain_end']):10.3f} {cf:10.1f} {cs:10.1f} "
              f"{float(f['M_cs']):9.4f} {float(s['M_cs']):9.4f}")
    m_f, m_s = float(ds_f.attrs["csl_M"]), float(ds_s.attrs["csl_M"])
    saved = 1.0 - tot["ss"] / tot["sf"]
    print(f"total steps: {tot['sf']} full, {tot['ss']} with stop_at_cs: {saved * 100:.1f} % fewer "
          "(target >= 25 %)")
    print(f"total CPU time: {tot['cf']:.0f} s full, {tot['cs']:.0f} s with stop_at_cs: "
          f"{(1 - tot['cs'] / tot['cf']) * 100:.1f} % less (includes the checks)")
    print(f"study M_cs (CSL fit): {m_f:.4f} full, {m_s:.4f} with stop_at_cs: "
          f"{(m_s / m_f - 1) * 100:+.2f} % (target within 2 %)")
    stopped = int(ds_s["stopped_at_cs"].sum())
    print(f"runs ended at critical state before the final strain: {stopped} of {len(runs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
