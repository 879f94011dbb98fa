"""The cost model: steps, wall time and core-hours of every run, before it runs.

    steps   = shear steps (final strain / (rate dt)) + consolidation
    seconds = N x steps x c_law / (ranks x efficiency)

dt is the run's f dt_Rayleigh for the PSD's smallest particle (or a crushing run's
fines) and the run's G (demtriax.timestep), N the configured particle count (a
crushing run's growth in N is not predicted).  c_law is the measured cost of one
particle-step of a contact law on one rank of this project's 2-core reference
machine (demtriax.registry, ContactLaw.cost_per_particle_step); efficiency is the
parallel efficiency on more ranks.  `run_cpu_seconds` gives the prediction for the
steps a finished run took, which the runner records beside the run's measured
CPU time.
"""

from __future__ import annotations

import math

from . import registry
from .study import run_timestep, sample_psd
from .timestep import steps_for_strain

PARALLEL_EFFICIENCY = 0.85
# the isotropic consolidation of a run to its own stress, in servo checks
CONSOLIDATION_CHECKS = 3
# settling of the loose packing once compressed, in servo checks
PREPARATION_SETTLE_CHECKS = 10
DENSE_SOLID_FRACTION = 0.63


def particles(cfg: dict) -> int:
    """The configured particle count, or the count that fills the configured cell."""
    smp = cfg["sample"]
    if smp["n_particles"]:
        return int(smp["n_particles"])
    from .sample import DENSE_POROSITY_GUESS  # noqa: PLC0415

    solid = smp["cell_size"] ** 3 * (1.0 - DENSE_POROSITY_GUESS)
    return int(round(solid * sample_psd(cfg).number_per_solid_volume()))


def consolidation_steps(prep: dict) -> int:
    """The steps the model expects a run's consolidation to its own stress to take."""
    return CONSOLIDATION_CHECKS * prep["check_every"]


def run_cpu_seconds(n_particles: int, steps: int, law: str, ranks: int = 1) -> float:
    """CPU time (core-seconds) of `steps` steps of `n_particles` with contact law `law`."""
    eff = 1.0 if ranks == 1 else PARALLEL_EFFICIENCY
    return n_particles * steps * registry.contact(law).cost_per_particle_step / eff


def _wall_seconds(cfg: dict, n: int, steps: int, law: str) -> float:
    ranks = int(cfg["lammps"]["ranks"])
    return run_cpu_seconds(n, steps, law, ranks) / ranks


def predict_run(cfg: dict, run: dict) -> dict:
    """Predicted steps, wall time [s] and core-hours of one shear run."""
    sh = cfg["shear"]
    dt = run_timestep(cfg, sample_psd(cfg).d_min, run["shear_modulus"], bool(run["crushing"]))
    steps = (steps_for_strain(sh["final_strain"], sh["strain_rate"], dt)
             + consolidation_steps(cfg["preparation"]))
    n = particles(cfg)
    sec = _wall_seconds(cfg, n, steps, run["contact"])
    return {"run": run["run_id"], "particles": n, "timestep_s": dt, "steps": steps,
            "seconds": sec, "core_hours": sec * int(cfg["lammps"]["ranks"]) / 3600.0}


def predict_prepare(cfg: dict) -> dict:
    """Predicted steps and time of the isotropic compression of the loose packing."""
    prep = cfg["preparation"]
    dt = run_timestep(cfg, sample_psd(cfg).d_min, prep["shear_modulus"])
    # per-axis log strain from the loose to a dense solid fraction, at the rate cap
    strain = math.log(DENSE_SOLID_FRACTION / cfg["sample"]["loose_solid_fraction"]) / 3.0
    steps = (steps_for_strain(strain, prep["max_rate"], dt)
             + PREPARATION_SETTLE_CHECKS * prep["check_every"])
    n = particles(cfg)
    sec = _wall_seconds(cfg, n, steps, "smooth")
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
    if cfg["shear"]["stop_at_cs"]:
        lines.append("  (runs to final_strain; with shear.stop_at_cs a run ends earlier once it "
                     "reaches critical state)")
    return "\n".join(lines)


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
