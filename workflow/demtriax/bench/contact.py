#!/usr/bin/env python
"""Cost of the contact laws per particle-step: ours against stock LAMMPS.

    .venv/bin/python -m demtriax.bench.contact [--n 4000] [--steps 2000] [--repeats 3]
                                                 [--check] [--plugin PATH]

(the script loads the wheel's libmpi from .venv/lib itself.)

One scene, one machine, one run of this script: a dense polydisperse packing of
N spheres (default 4000; sizes 0.3-1.0 mm on the project's grading curve, as the
smoke study; G = 29 GPa, nu = 0.2, compressed isotropically to 150 kPa with
mu = 0) is sheared at constant volume (fix triax path cv, 50 /s) with mu = 0.25,
Cundall damping 0.2, dt = 0.2 of the Rayleigh step and a skin of 0.3 d_min, on
one MPI rank.  The same scene is timed with each contact law:

    stock granular      pair granular hertz/material + mindlin/force (the earlier
                        stock law, written in this script)
    stock hertz/history pair gran/hertz/history (classic style, same stiffnesses)
    ours smooth         pair triax/contact, Sq = 0, affine yes (production setting)
    ours smooth, no aff pair triax/contact, Sq = 0, affine no (for reference)
    ours rough          pair triax/contact, Sq = 0.5 um (the paper's value), affine yes
    ours smooth, rolling
                        ours smooth with rolling resistance as the workflow sets it
                        (material.rolling: k_roll = 1.0 k_t, no dashpot, mu_roll 0.1)
    stock granular, rolling
                        stock granular with `rolling sds` (k_roll = 1.7e5 N/m, the k_t of
                        a typical contact of this scene, no dashpot, mu_roll 0.1)

Each law runs `--repeats` times (interleaved, fresh LAMMPS instance each time,
200 warm-up steps, then `--steps` timed steps).  Times are the CPU time of the
LAMMPS thread (other processes on a shared machine inflate wall-clock times);
the Pair share of it comes from LAMMPS's own timer.  The table gives medians of
the whole loop ("total", what a run costs: pair, neighbour lists, communication,
integration, damping, fix triax) and of the Pair section (the force loop alone)
in ns per particle-step, and the ratios the project asks for:
ours smooth / stock granular <= 0.55, ours smooth / stock hertz/history <= 1.1,
ours rough / ours smooth <= 1.15, ours smooth, rolling / ours smooth <= 1.15 (and ours
with rolling against stock with rolling, for the record).  `--check` exits 1 if a ratio of the totals
misses its target.  No timing is asserted in the test suite.

The dense packing is built once and cached in build/bench/ (delete it to rebuild).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

# one thread per process: numpy's BLAS threads would compete with LAMMPS for the cores
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from demtriax.core.paths import REPO  # noqa: E402
from demtriax.physics.psd import PAPER_PSD_POINTS_MM, PSD  # noqa: E402
from demtriax.physics.sample import make_loose_sample, write_lammps_data  # noqa: E402
from demtriax.physics.timestep import timestep  # noqa: E402
from demtriax.styles import env  # noqa: E402

RHO, NU, G = 2675.0, 0.2, 2.9e10
SIGMA0, MU, DAMPING = 1.5e5, 0.25, 0.2
SQ = 0.5e-6
SIZE_RANGE = (0.3e-3, 1.0e-3)
SKIN_FRACTION = 0.3
ERATE = 50.0
SEED = 20200401
MU_ROLL = 0.1
K_ROLL = 1.7e5    # N/m: 4 G a/(2 - nu) at a = sqrt(R* delta), R* = 0.17 mm, delta/R* = 2.6e-4

TARGETS = {  # (numerator, denominator): largest allowed ratio of total costs
    ("ours smooth", "stock granular"): 0.55,
    ("ours smooth", "stock hertz/history"): 1.1,
    ("ours rough", "ours smooth"): 1.15,
    ("ours smooth, rolling", "ours smooth"): 1.15,
}
RECORD = (("ours smooth, rolling", "stock granular, rolling"),
          ("stock granular, rolling", "stock granular"))   # ratios printed beside the targets


def pair_commands(law: str) -> list[str]:
    emod = 2.0 * G * (1.0 + NU)
    estar = G / (1.0 - NU)
    if law in ("stock granular", "stock granular, rolling"):
        roll = f" rolling sds {K_ROLL!r} 0.0 {MU_ROLL}" if law.endswith("rolling") else ""
        return ["pair_style granular",
                f"pair_coeff * * hertz/material {emod!r} 0.0 {NU} tangential mindlin/force "
                f"NULL 0.0 {MU} damping viscoelastic{roll}"]
    if law == "stock hertz/history":
        # F_n = Kn delta sqrt(R* delta), F_t = Kt a xi: Kn = 4/3 E*, Kt = 4G/(2-nu)
        return [f"pair_style gran/hertz/history {4.0 / 3.0 * estar!r} {4.0 * G / (2.0 - NU)!r} "
                f"0.0 0.0 {MU} 0", "pair_coeff * *"]
    if law == "ours smooth":
        return [f"pair_style triax/contact {G!r} {NU} {MU} 0", "pair_coeff * *"]
    if law == "ours smooth, no aff":
        return [f"pair_style triax/contact {G!r} {NU} {MU} 0 affine no", "pair_coeff * *"]
    if law == "ours rough":
        return [f"pair_style triax/contact {G!r} {NU} {MU} {SQ!r}", "pair_coeff * *"]
    if law == "ours smooth, rolling":
        return [f"pair_style triax/contact {G!r} {NU} {MU} 0 rolling_stiffness kt "
                f"rolling 1.0 0.0 {MU_ROLL}", "pair_coeff * *"]
    raise ValueError(law)


LAWS = ("stock granular", "stock hertz/history", "ours smooth", "ours smooth, no aff",
        "ours rough", "ours smooth, rolling", "stock granular, rolling")


def new_lammps(log: str | None = None):
    from lammps import lammps  # noqa: PLC0415

    return lammps(cmdargs=["-log", log or "none", "-screen", "none", "-nocite"])


def base_commands(plugin: Path, data: Path, skin: float, dt: float) -> list[str]:
    return [f"plugin load {plugin}", "units si", "atom_style sphere", "boundary p p p",
            "newton on", "atom_modify map array", f"read_data {data}", f"neighbor {skin!r} bin",
            "neigh_modify delay 0 every 1 check yes", "comm_modify vel yes"]


def integrate_commands(dt: float) -> list[str]:
    return ["fix integrate all nve/sphere", f"fix damping all damping/cundall {DAMPING} {DAMPING}",
            f"timestep {dt!r}"]


def dense_packing(n: int, plugin: Path, cache: Path) -> tuple[Path, float, float]:
    """The cached dense packing (data file), its skin and time step."""
    psd = PSD.from_mm([list(p) for p in PAPER_PSD_POINTS_MM]).truncated(*SIZE_RANGE)
    dt = timestep(SIZE_RANGE[0] / 2.0, RHO, G, NU, 0.2)
    skin = SKIN_FRACTION * SIZE_RANGE[0]
    cache.mkdir(parents=True, exist_ok=True)
    dense = cache / f"dense_n{n}_s{SEED}.data"
    if dense.exists():
        return dense, skin, dt
    print(f"building the dense packing of {n} spheres (cached in {dense}) ...", flush=True)
    loose = cache / f"loose_n{n}_s{SEED}.data"
    sample = make_loose_sample(psd, np.random.default_rng(SEED), n_particles=n,
                               loose_solid_fraction=0.3)
    write_lammps_data(loose, sample, RHO)
    lmp = new_lammps()
    lmp.commands_list(base_commands(plugin, loose, skin, dt) + [
        f"pair_style triax/contact {G!r} {NU} 0.0 0", "pair_coeff * *"] + integrate_commands(dt) + [
        f"fix iso all triax path iso target {SIGMA0!r} alpha 0.2 maxrate 500 stiffness {G!r} {NU}"])
    t0 = time.perf_counter()
    for _ in range(200):
        lmp.command("run 1000 post no")
        err = lmp.extract_fix("iso", 0, 1, 15)
        ke = lmp.get_thermo("ke")
        if err < 0.005 and ke < 1e-4 * n * SIGMA0 * (0.5e-3) ** 3:
            break
    else:
        raise RuntimeError("the dense packing did not settle")
    tmp = dense.with_suffix(".tmp")
    lmp.command(f"write_data {tmp} nocoeff nofix")
    lmp.close()
    os.replace(tmp, dense)
    print(f"  settled after {time.perf_counter() - t0:.0f} s (relative stress error {err:.2g})",
          flush=True)
    return dense, skin, dt


def parse_timing(log: Path) -> tuple[float, float, int]:
    text = log.read_text()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", text)
    pairs = re.findall(r"^Pair\s+\|\s*([0-9.eE+-]+)", text, re.M)
    loop, steps = loops[-1]
    return float(loop), float(pairs[-1]), int(steps)


def time_law(law: str, plugin: Path, data: Path, skin: float, dt: float, steps: int,
             n: int, workdir: Path) -> dict:
    log = workdir / f"log.{re.sub(r'[^a-z]+', '_', law)}"
    lmp = new_lammps(str(log))
    lmp.commands_list(base_commands(plugin, data, skin, dt) + pair_commands(law)
                      + integrate_commands(dt) + [
        f"fix tx all triax path cv erate {ERATE} alpha 0.2 maxrate 500 stiffness {G!r} {NU}",
        "thermo 1000", "run 200"])
    cpu0 = time.thread_time()
    lmp.command(f"run {steps} pre no")
    cpu = time.thread_time() - cpu0
    loop, pair, nsteps = parse_timing(log)
    ncontact, regimes = None, None
    if law.startswith("ours"):
        lmp.commands_list(["compute cp all pair triax/contact", "thermo_style custom step c_cp[1]",
                           "compute pl all pair/local p1 cutoff radius", "run 0 post no"])
        ncontact = lmp.extract_compute("cp", 0, 1)[0]
        if law == "ours rough":
            from demtriax.physics import contact_law  # noqa: PLC0415

            delta = np.array(lmp.numpy.extract_compute("pl", 2, 1), copy=True)
            th = contact_law.rough_thresholds(SQ)
            regimes = [float(np.mean(delta <= th["deltaT1"])),
                       float(np.mean((delta > th["deltaT1"]) & (delta <= th["deltaT2"]))),
                       float(np.mean(delta > th["deltaT2"]))]
    lmp.close()
    # CPU time of this thread (other processes on the machine inflate wall
    # times); the Pair share of it from LAMMPS's timer
    scale = 1e9 / (nsteps * n)
    return {"total": cpu * scale, "pair": cpu * pair / loop * scale, "wall": loop * scale,
            "contacts": ncontact, "regimes": regimes}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=int, default=4000, help="particles (default 4000)")
    ap.add_argument("--steps", type=int, default=2000, help="timed steps per measurement")
    ap.add_argument("--repeats", type=int, default=3, help="measurements per law (median)")
    ap.add_argument("--plugin", type=Path, default=None,
                    help="plugin to load (default $TRIAX_PLUGIN or build/styles/triaxstyles.so)")
    ap.add_argument("--cache", type=Path, default=REPO / "build" / "bench")
    ap.add_argument("--check", action="store_true", help="exit 1 if a target ratio is missed")
    a = ap.parse_args(argv)

    env.ensure_runtime_env()
    libmpi = env.venv_lib_dir() / "libmpi.so.12"
    if libmpi.exists():
        ctypes.CDLL(os.fspath(libmpi), mode=ctypes.RTLD_GLOBAL)
    from demtriax.styles import plugin_lib  # noqa: PLC0415

    plugin = (a.plugin or plugin_lib.plugin_path()).resolve()
    if not plugin.is_file():
        print(f"plugin {plugin} is not built: run `make plugin`", file=sys.stderr)
        return 2
    os.environ["TRIAX_PLUGIN"] = str(plugin)    # demtriax.physics.contact_law loads the same one

    data, skin, dt = dense_packing(a.n, plugin, a.cache)
    results: dict[str, list[dict]] = {law: [] for law in LAWS}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(a.repeats):
            for law in LAWS:
                results[law].append(time_law(law, plugin, data, skin, dt, a.steps, a.n, Path(tmp)))
            print(f"  repeat {rep + 1}/{a.repeats} done", flush=True)

    med = {law: {k: statistics.median(r[k] for r in rs) for k in ("total", "pair")}
           for law, rs in results.items()}
    print(f"\ncontact-law cost, N = {a.n}, {a.steps} steps x {a.repeats} repeats, 1 rank "
          f"(median ns per particle-step; all values: min..max)")
    print(f"{'law':22s} {'total':>8s} {'pair':>8s}   {'total min..max':>16s}  contacts")
    for law in LAWS:
        rs = results[law]
        tot = [r["total"] for r in rs]
        nc = rs[-1]["contacts"]
        print(f"{law:22s} {med[law]['total']:8.1f} {med[law]['pair']:8.1f}   "
              f"{min(tot):7.1f}..{max(tot):<7.1f}  {'' if nc is None else int(nc)}")
    reg = results["ours rough"][-1]["regimes"]
    print(f"rough contacts (Sq = {SQ:g} m, sigma* = sqrt(2) Sq): {100 * reg[0]:.0f} % asperity, "
          f"{100 * reg[1]:.0f} % transition, {100 * reg[2]:.0f} % shifted-Hertz regime")
    print(f"\n{'ratio':42s} {'total':>7s} {'pair':>7s} {'target':>7s}")
    ok = True
    for (num, den), target in TARGETS.items():
        rt = med[num]["total"] / med[den]["total"]
        rp = med[num]["pair"] / med[den]["pair"]
        flag = "ok" if rt <= target else "MISSED"
        ok &= rt <= target
        print(f"{num + ' / ' + den:42s} {rt:7.3f} {rp:7.3f} {target:7.2f}  {flag}")
    for num, den in RECORD:
        print(f"{num + ' / ' + den:42s} {med[num]['total'] / med[den]['total']:7.3f} "
              f"{med[num]['pair'] / med[den]['pair']:7.3f}")
    return 0 if (ok or not a.check) else 1


if __name__ == "__main__":
    sys.exit(main())
