#!/usr/bin/env python
"""Parallel speed-up of a shear run on the full-scale scene: 1 against 2 MPI ranks.

    .venv/bin/python benchmarks/bench_scaling.py [--steps 3000] [--repeats 2] [--neighbor bin|multi]

The scene is the paper's: 28,309 spheres on the project's grading curve (0.1-1.0 mm),
G = 29 GPa, isotropically compressed to 150 kPa with mu = 0 by the workflow's own
stages (demtriax.runner.make_sample and prepare, on 2 ranks, to a stationary state; cached
in build/bench/scaling/, delete it to rebuild).  The timed part is a CV shear at 1 /s with mu = 0.25 and
pair triax/contact (the production law), the same number of steps on 1 and on 2
ranks, in one run of this script on one machine.  It prints the wall time of the
LAMMPS loop ("Loop time") for each rank count, the speed-up t1/t2 and the
per-particle-step cost, and the speed-up of each section of LAMMPS's timing breakdown.
The target is a speed-up of at least 1.7 on 2 ranks for the pair style (the Pair
section); the whole loop also holds the ghost-atom communication, which on 2 ranks of
a periodic cell falls only to about 2/3 per rank (each rank's ghost shell is 2/3 of the
one rank's), and fix triax, damping and the integrator.
Run it on an otherwise idle machine: the 2-rank run needs both cores.
"""

from __future__ import annotations

import argparse
import copy
import re
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow"))

from demtriax import config, env, registry, runner, stages, study  # noqa: E402
from demtriax.paths import LMPDIR  # noqa: E402

WORK = REPO / "build" / "bench" / "scaling"
PLUGIN = REPO / "build" / "styles" / "triaxstyles.so"

SCRIPT = """
units si
atom_style sphere
boundary p p p
newton on
atom_modify map array
read_data ${data}
include ${lmpdir}/styles.lmp
variable mu_now string ${mu}
include ${lmpdir}/contact.lmp
include ${lmpdir}/neighbor.lmp
fix integrate all nve/sphere
fix damping all damping/cundall 0.2 0.2
timestep ${dt}
fix triax all triax path cv erate 1.0 alpha 0.2 maxrate 10.0 stiffness ${G} ${nu}
thermo 1000
run 200
run ${steps}
"""


def scene_config() -> dict:
    cfg = config.read_yaml(REPO / "configs" / "paper.yaml")
    cfg = copy.deepcopy(cfg)
    cfg["study"] = "bench-scaling"
    cfg["lammps"] = {"ranks": 2, "neighbor": "bin"}
    cfg["preparation"]["max_rate"] = 2000.0
    cfg["runs"] = {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                 "shear_moduli": [2.9e10]}}
    return study.load_config(cfg)


def prepared_scene(cfg: dict) -> tuple[Path, dict]:
    import json  # noqa: PLC0415

    WORK.mkdir(parents=True, exist_ok=True)
    loose, loose_info = WORK / "loose.data", WORK / "loose.json"
    [prep] = study.preparations(cfg)            # smooth, 29 GPa
    dense, dense_info = WORK / f"{prep}.data", WORK / f"{prep}.json"
    if not dense.exists():
        print("preparing the 28k scene (once; several minutes) ...", flush=True)
        runner.make_sample(stages.sample_settings(cfg, 0), loose, loose_info)
        runner.prepare(stages.prepare_settings(cfg, prep), loose, loose_info, PLUGIN,
                       WORK / f"{prep}.restart", dense, dense_info, WORK / "prepare.log",
                       ranks=2)
    return dense, json.loads(dense_info.read_text())


def loop_time(ranks: int, variables: dict) -> dict:
    """The timed run's loop time and its LAMMPS timing breakdown (section -> avg seconds)."""
    script = WORK / "shear_bench.lmp"
    script.write_text(SCRIPT)
    log = WORK / f"bench_{ranks}.log"
    cmd = [env.lmp_executable(), "-in", str(script), "-log", str(log), "-screen", "none",
           *runner.lammps_vars(variables)]
    cmd = [*env.mpi_launcher(ranks), *cmd]
    subprocess.run(cmd, check=True, env=env.runtime_env())
    text = log.read_text()
    times = re.findall(r"Loop time of (\S+) on (\d+) procs for (\d+) steps", text)
    t, procs, steps = times[-1]
    assert int(procs) == ranks and int(steps) == variables["steps"], times
    last = text[text.rindex("MPI task timing breakdown"):]
    sections = {m.group(1): float(m.group(2))
                for m in re.finditer(r"^(\w+)\s+\|\s+\S+\s+\|\s+(\S+)\s+\|", last, re.M)}
    return {"loop": float(t), **sections}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--neighbor", choices=["bin", "multi"], default="bin")
    a = ap.parse_args(argv)
    cfg = scene_config()
    dense, info = prepared_scene(cfg)
    dt = study.run_timestep(cfg, info["d_min"], 2.9e10)
    variables = {"data": str(dense), "plugin": str(PLUGIN), "lmpdir": str(LMPDIR),
                 "mu": 0.25, "neigh": a.neighbor, "skin": 0.3 * info["d_min"], "dt": dt,
                 "G": 2.9e10, "nu": 0.2, "steps": a.steps,
                 "pair_words": registry.pair_words("smooth", cfg),
                 **runner.multi_collections(info["d_min"], info["d_max"])}
    t = {1: [], 2: []}
    for _ in range(a.repeats):
        for ranks in (1, 2):
            t[ranks].append(loop_time(ranks, variables))

    def med(ranks, key):
        return statistics.median(r[key] for r in t[ranks])

    t1, t2 = med(1, "loop"), med(2, "loop")
    n = info["n"]
    print(f"scene: {n} spheres, d {info['d_min']*1e3:.3f}-{info['d_max']*1e3:.3f} mm, "
          f"dt {dt:.3g} s, {a.steps} steps, neighbor {a.neighbor}, {a.repeats} repeats "
          "(medians)")
    print(f"  1 rank : {t1:8.2f} s   {t1 / (n * a.steps) * 1e9:6.1f} ns per particle-step")
    print(f"  2 ranks: {t2:8.2f} s   {t2 / (n * a.steps) * 1e9:6.1f} ns per particle-step (wall)")
    print(f"  {'section':8s} {'1 rank [s]':>10s} {'2 ranks [s]':>11s} {'speed-up':>8s}")
    for key in ("Pair", "Neigh", "Comm", "Modify", "Output", "Other"):
        if key in t[1][0] and key in t[2][0]:
            s1, s2 = med(1, key), med(2, key)
            print(f"  {key:8s} {s1:10.2f} {s2:11.2f} {s1 / s2 if s2 > 0 else float('nan'):8.2f}")
    print(f"  pair style (Pair section) speed-up = {med(1, 'Pair') / med(2, 'Pair'):.3f}  "
          "(target >= 1.7)")
    print(f"  whole loop speed-up t1/t2 = {t1 / t2:.3f}   all loop times: "
          f"{ {k: [round(r['loop'], 2) for r in v] for k, v in t.items()} }")
    return 0


if __name__ == "__main__":
    sys.exit(main())
