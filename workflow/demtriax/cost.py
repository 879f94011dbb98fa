"""The cost model: steps, wall time and core-hours of every run, before it runs.

    steps   = shear steps (final strain / (rate dt)) + consolidation
    seconds = N x steps x c_law / (ranks x efficiency)

dt is the run's f dt_Rayleigh for the PSD's smallest particle (or a crushing run's
fines) and the run's G (demtriax.timestep), N the configured particle count (a
crushing run's growth in N is not predicted).  c_law is the measured
cost of one particle-step of a contact law on one rank of this project's
2-core reference machine (see the README's performance section); efficiency
is the parallel efficiency on more ranks.  `predicted_cpu_seconds` gives the
prediction for the steps a finished run took, which the runner records beside
the run's measured CPU time.
"""

from __future__ import annotations

import math

from .study import CONTACT_LAW, run_timestep, sample_psd
from .timestep import steps_for_strain

# CPU seconds per particle-step, one rank, of a whole workflow run (consolidation, fix
# triax, damping, contact statistics and output at the output interval, the critical-state
# checks), by contact-law input file (workflow/lammps/contact_<law>.lmp), measured on the
# 2-core reference machine: 2.53e-7 for pair triax/contact, least squares through the
# origin over the 14 runs of the smoke study on an idle machine (smooth and rough, BM, CV,
# drained, constant p', crushing; model/measured 0.80-1.22 with 2.5e-7), checked against the
# 38 runs of the accuracy benchmark (N 600-2000, 8-100 /s, f 0.1-0.7; 35 within 30 %).
# Stock pair granular: 2.9-3.9e-7 in the smoke scene (an older measurement).  The bare
# force loop costs less (benchmarks/bench_contact.py: 1.73e-7 at 4000 particles).
COST_PER_PARTICLE_STEP = {"hm_stock": 3.3e-7, "hm": 2.5e-7, "rough": 2.5e-7}
PARALLEL_EFFICIENCY = 0.85
# the isotropic consolidation of a run to its own stress, in servo checks
CONSOLIDATION_CHECKS = 3
# settling of the loose packing once compressed, in servo checks
PREPARATION_SETTLE_CHECKS = 10
DENSE_SOLID_FRACTION = 0.63


def particles(cfg: dict) -> int:
    """The configured particle count, or the count that fills the configured cell."""
    smp = cfg["sample"]
    if smp.get("n_particles"):
        return int(smp["n_particles"])
    from .sample import DENSE_POROSITY_GUESS  # noqa: PLC0415

    solid = smp["cell_size"] ** 3 * (1.0 - DENSE_POROSITY_GUESS)
    return int(round(solid * sample_psd(cfg).number_per_solid_volume()))


def _dt(cfg: dict, shear_modulus: float, crushing: bool = False) -> float:
    return run_timestep(cfg, sample_psd(cfg).d_min, shear_modulus, crushing)


def _seconds(cfg: dict, n: int, steps: int, law: str) -> float:
    ranks = int(cfg["lammps"]["ranks"])
    eff = 1.0 if ranks == 1 else PARALLEL_EFFICIENCY
    return n * steps * COST_PER_PARTICLE_STEP[law] / (ranks * eff)


def predict_run(cfg: dict, run: dict) -> dict:
    """Predicted steps, wall time [s] and core-hours of one shear run."""
    sh = cfg["shear"]
    dt = _dt(cfg, run["shear_modulus"], bool(run["crushing"]))
    steps = (steps_for_strain(sh["final_strain"], sh["strain_rate"], dt)
             + CONSOLIDATION_CHECKS * cfg["preparation"]["check_every"])
    n = particles(cfg)
    sec = _seconds(cfg, n, steps, CONTACT_LAW[run["contact"]])
    return {"run": run["run_id"], "particles": n, "timestep_s": dt, "steps": steps,
            "seconds": sec, "core_hours": sec * int(cfg["lammps"]["ranks"]) / 3600.0}


def predict_prepare(cfg: dict) -> dict:
    """Predicted steps and time of the isotropic compression of the loose packing."""
    prep = cfg["preparation"]
    dt = _dt(cfg, prep["shear_modulus"])
    # per-axis log strain from the loose to a dense solid fraction, at the rate cap
    strain = math.log(DENSE_SOLID_FRACTION / cfg["sample"]["loose_solid_fraction"]) / 3.0
    steps = (steps_for_strain(strain, prep["max_rate"], dt)
             + PREPARATION_SETTLE_CHECKS * prep["check_every"])
    n = particles(cfg)
    sec = _seconds(cfg, n, steps, CONTACT_LAW["smooth"])
    return {"run": "prepare", "particles": n, "timestep_s": dt, "steps": steps, "seconds": sec,
            "core_hours": sec * int(cfg["lammps"]["ranks"]) / 3600.0}


def table(cfg: dict, runs: dict) -> str:
    """A plain-text table of the predictions (what `snakemake -n` prints)."""
    rows = [predict_prepare(cfg)]
    rows += [predict_run(cfg, runs[r]) for r in sorted(runs)]
    lines = [f"Predicted cost of study '{cfg['study']}' ({cfg['lammps']['ranks']} rank(s) per run):",
             f"  {'run':<28} {'N':>7} {'dt [s]':>10} {'steps':>11} {'wall':>10} {'core-h':>9}"]
    for r in rows:
        lines.append(f"  {r['run']:<28} {r['particles']:>7d} {r['timestep_s']:>10.3g} "
                     f"{r['steps']:>11d} {_hms(r['seconds']):>10} {r['core_hours']:>9.3g}")
    total = sum(r["core_hours"] for r in rows)
    lines.append(f"  {'total':<28} {'':>7} {'':>10} {'':>11} {'':>10} {total:>9.3g}")
    if cfg["shear"].get("stop_at_cs"):
        lines.append("  (runs to final_strain; with shear.stop_at_cs a run ends earlier once it "
                     "reaches critical state)")
    return "\n".join(lines)


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def predicted_cpu_seconds(cfg: dict, run: dict, shear_steps: int) -> float:
    """The model's CPU time (core-seconds) of a run that sheared `shear_steps` steps
    (fewer than predicted if it stopped at critical state), its consolidation included."""
    pred = predict_run(cfg, run)
    sh = cfg["shear"]
    planned = steps_for_strain(sh["final_strain"], sh["strain_rate"], pred["timestep_s"])
    core_s_per_step = pred["core_hours"] * 3600.0 / pred["steps"]
    return core_s_per_step * (shear_steps + pred["steps"] - planned)
