#!/usr/bin/env python
"""Parallel speed-up of a shear run on the full-scale scene: ranks x threads layouts.

    .venv/bin/python -m demtriax.bench.scaling [--steps 3000] [--repeats 2]
        [--neighbor bin|multi] [--layouts 1x1,2x1,1x2] [--plugin PATH]

The scene is the paper's: 28,309 spheres on the project's grading curve (0.1-1.0 mm),
G = 29 GPa, isotropically compressed to 150 kPa with mu = 0 by the workflow's own
stages (demtriax.run.runner.make_sample and prepare, on 2 ranks; its creep and kinetic energy
only brought below limits far above the paper study's, see scene_config; cached in
build/bench/scaling/, delete it to rebuild).  The timed part is a CV shear at 1 /s with
mu = 0.25 and pair triax/contact (the production law), the same number of steps for every
layout, in one run of this script on one machine.  A layout RxT is R MPI ranks of T
OpenMP threads each (lammps.threads: the pair style's force loop runs on T threads;
the rest of the step on one thread per rank).  It prints, for each layout, the wall time
of the LAMMPS loop ("Loop time"), the speed-up against 1x1 and the per-particle-step
cost, and the speed-up of each section of LAMMPS's timing breakdown.  Each repeat also
starts two 1x1 runs together: their loop time against one 1x1 alone is the machine's own
2-core ceiling (what two cores give work that communicates nothing), and each layout's
speed-up is given per repeat and as a share of that ceiling.
With ranks, the whole loop also holds the ghost-atom communication, which on 2 ranks of
a periodic cell falls only to about 2/3 per rank (each rank's ghost shell is 2/3 of the
one rank's); threads share one rank's atoms and need no ghost exchange between them.
Run it on an otherwise idle machine: a 2-core layout needs both cores.
"""

from __future__ import annotations

import argparse
import copy
import re
import statistics
import subprocess
import sys
from pathlib import Path

from demtriax.core.paths import LMPDIR, REPO
from demtriax.plan import config, registry, stages, study
from demtriax.run import runner
from demtriax.styles import env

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
variable roll_now string "rolling off"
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
    cfg["lammps"] = {"ranks": 2, "neighbor": "multi"}
    cfg["preparation"]["max_rate"] = 2000.0
    # a packing on its stress target is all the timing needs: the creep of e is let fall
    # only below 17 /s (creep_tolerance 3 over the 0.18 s of the paper's shear at its start
    # rate, 1.45 /s) and the kinetic energy below 2.1e-5 J (ke_tolerance 1e5), not to the
    # paper study's 5.5e-4 /s and 2.1e-12 J, which 28k spheres at mu = 0 did not reach in
    # 126k steps (creep still 2.1 /s there, falling about as 1/steps; 1.5e-6 J at 86k)
    cfg["preparation"]["creep_tolerance"] = 3.0
    cfg["preparation"]["ke_tolerance"] = 1.0e5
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


def start(ranks: int, threads: int, variables: dict, log: Path) -> subprocess.Popen:
    """The timed run on `ranks` ranks of `threads` threads, started as the workflow's runner
    starts them, writing its LAMMPS log to `log`."""
    script = WORK / "shear_bench.lmp"
    script.write_text(SCRIPT)
    cmd = [env.lmp_executable(), "-in", str(script), "-log", str(log), "-screen", "none",
           *runner.lammps_vars(variables)]
    cmd = [*env.mpi_launcher(ranks, threads=threads), *cmd]
    return subprocess.Popen(cmd, env={**env.runtime_env(), "OMP_NUM_THREADS": str(threads)})


def loop_time(ranks: int, threads: int, variables: dict) -> dict:
    """The timed run's loop time and its LAMMPS timing breakdown (section -> avg seconds)
    on `ranks` ranks of `threads` threads."""
    log = WORK / f"bench_{ranks}x{threads}.log"
    proc = start(ranks, threads, variables, log)
    if proc.wait() != 0:
        raise SystemExit(f"the {ranks}x{threads} run failed (exit {proc.returncode}): see {log}")
    return parse_log(log, ranks, threads, variables["steps"])


def two_at_once(variables: dict) -> float:
    """The mean loop time of two 1-rank runs started together: each has one core while the
    other core is busy, as each rank of a 2-rank run has.  Two independent runs exchange
    nothing, so 2 x (1x1 alone) / (this) is the speed-up on 2 cores of a code with no
    communication and no serial part: what the machine itself allows (shared caches and
    memory bandwidth, the virtual machine's second core)."""
    logs = [WORK / f"bench_1x1_together{k}.log" for k in (1, 2)]
    procs = [start(1, 1, variables, log) for log in logs]
    for proc, log in zip(procs, logs):
        if proc.wait() != 0:
            raise SystemExit(f"a 1-rank run started with another failed: see {log}")
    return statistics.mean(parse_log(log, 1, 1, variables["steps"])["loop"] for log in logs)


def parse_log(log: Path, ranks: int, threads: int, nsteps: int) -> dict:
    text = log.read_text()
    times = re.findall(r"Loop time of (\S+) on (\d+) procs for (\d+) steps", text)
    t, procs, steps = times[-1]
    # (LAMMPS counts ranks x threads as its procs)
    assert int(procs) == ranks * threads and int(steps) == nsteps, times
    assert f"MPI tasks x {threads} OpenMP threads" in text, f"not {ranks}x{threads}"
    last = text[text.rindex("MPI task timing breakdown"):]
    # section | min | avg | max | ... (Other has only avg)
    sections = {m.group(1): float(m.group(2))
                for m in re.finditer(r"^(\w+)\s+\|[^|]*\|\s+(\S+)\s+\|", last, re.M)}
    return {"loop": float(t), **sections}


def layouts(text: str) -> list[tuple[int, int]]:
    """'1x1,2x1,1x2' -> [(1, 1), (2, 1), (1, 2)] (ranks, threads); 1x1 first (the baseline)."""
    out = []
    for word in text.split(","):
        m = re.fullmatch(r"\s*(\d+)x(\d+)\s*", word)
        if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
            raise SystemExit(f"--layouts: '{word}' is not RxT (ranks x threads, e.g. 2x1)")
        out.append((int(m.group(1)), int(m.group(2))))
    return [(1, 1)] + [x for x in out if x != (1, 1)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--neighbor", choices=["bin", "multi"], default="bin")
    ap.add_argument("--layouts", default="1x1,2x1,1x2", help="ranks x threads, comma-separated")
    ap.add_argument("--plugin", type=Path, default=PLUGIN,
                    help="the plugin to time (default: the checkout's build)")
    a = ap.parse_args(argv)
    todo = layouts(a.layouts)
    cfg = scene_config()
    dense, info = prepared_scene(cfg)
    dt = study.run_timestep(cfg, info["d_min"], 2.9e10)
    variables = {"data": str(dense), "plugin": str(a.plugin.resolve()), "lmpdir": str(LMPDIR),
                 "mu": 0.25, "neigh": a.neighbor, "skin": 0.3 * info["d_min"], "dt": dt,
                 "G": 2.9e10, "nu": 0.2, "steps": a.steps,
                 "pair_words": registry.pair_words("smooth", cfg),
                 **runner.multi_collections(info["d_min"], info["d_max"])}
    t = {lay: [] for lay in todo}
    together = []
    for _ in range(a.repeats):          # interleaved: drifts of the machine hit every layout
        for lay in todo:
            t[lay].append(loop_time(*lay, variables))
        together.append(two_at_once(variables))

    def med(lay, key):
        return statistics.median(r.get(key, float("nan")) for r in t[lay])

    def per_repeat(lay):
        """1x1 / lay within each repeat: the machine's speed drifts between repeats (the
        same 1-rank loop has taken 13-17 s here within minutes), less within one."""
        return [b["loop"] / x["loop"] for b, x in zip(t[base], t[lay])]

    def spread(v):
        return f"{statistics.median(v):.3f} ({min(v):.2f}-{max(v):.2f})"

    n = info["n"]
    base = (1, 1)
    ceiling = [2.0 * b["loop"] / tt for b, tt in zip(t[base], together)]
    print(f"scene: {n} spheres, d {info['d_min']*1e3:.3f}-{info['d_max']*1e3:.3f} mm, "
          f"dt {dt:.3g} s, {a.steps} steps, neighbor {a.neighbor}, {a.repeats} repeats "
          "(medians)")
    print(f"  {'layout':8s} {'loop [s]':>9s} {'speed-up':>8s} {'ns/particle-step':>17s}   "
          + "  ".join(f"{k:>6s}" for k in ("Pair", "Neigh", "Comm", "Modify", "Other")))
    for lay in todo:
        tl = med(lay, "loop")
        secs = "  ".join(f"{med(lay, k):6.2f}" for k in ("Pair", "Neigh", "Comm", "Modify",
                                                          "Other"))
        print(f"  {lay[0]}x{lay[1]:<6d} {tl:9.2f} {med(base, 'loop') / tl:8.3f} "
              f"{tl / (n * a.steps) * 1e9:17.1f}   {secs}")
    print(f"  two 1x1 runs at once: {statistics.median(together):.2f} s each; the machine's "
          f"2-core ceiling 2 x 1x1 / that = {spread(ceiling)} (median, range over repeats)")
    for lay in todo[1:]:
        ups = per_repeat(lay)
        share = [u / c for u, c in zip(ups, ceiling)]
        print(f"  {lay[0]}x{lay[1]}: section speed-ups "
              + ", ".join(f"{k} {med(base, k) / med(lay, k):.2f}"
                          for k in ("Pair", "Neigh", "Comm", "Modify") if med(lay, k) > 0)
              + f"; whole loop {spread(ups)} per repeat (target >= 1.8 on 2 cores), "
              f"{spread(share)} of the ceiling")
    print(f"  all loop times: { {f'{r}x{th}': [round(x['loop'], 2) for x in v] for (r, th), v in t.items()} }"
          f", two at once: {[round(x, 2) for x in together]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
