"""The cost model: steps, wall time and core-hours of every run, before it runs.

    steps   = shear steps (final strain / (rate dt)) [+ consolidation to its own stress]
    seconds = N x steps x c_law / (ranks x efficiency)

every run and preparation once per replicate (sample.replicates).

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
# a drained or constant-p' run's consolidation from its preparation to its own stress,
# in stationarity checks
CONSOLIDATION_CHECKS = 10
# a preparation's way from compressed to stationary, in stationarity checks
PREPARATION_SETTLE_CHECKS = 40
DENSE_SOLID_FRACTION = 0.63


def particles(cfg: dict) -> int:
    """The configured particle count, or the count that fills the configured cell."""
    smp = cfg["sample"]
    if smp["n_particles"]:
        return int(smp["n_particles"])
    from .sample import DENSE_POROSITY_GUESS  # noqa: PLC0415

    solid = smp["cell_size"] ** 3 * (1.0 - DENSE_POROSITY_GUESS)
    return int(round(solid * sample_psd(cfg).number_per_solid_volume()))


def consolidation_steps(cfg: dict, run: dict) -> int:
    """The steps the model expects a run's consolidation to its own stress to take (0 for
    a run at its preparation's stress)."""
    if math.isclose(run["consolidation_stress"], cfg["preparation"]["confining_stress"],
                    rel_tol=1e-12):
        return 0
    return CONSOLIDATION_CHECKS * cfg["preparation"]["check_every"]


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
             + consolidation_steps(cfg, run))
    n = particles(cfg)
    sec = _wall_seconds(cfg, n, steps, run["contact"])
    return {"run": run["run_id"], "particles": n, "timestep_s": dt, "steps": steps,
            "seconds": sec, "core_hours": sec * int(cfg["lammps"]["ranks"]) / 3600.0}


def predict_preparation(cfg: dict, prep_id: str) -> dict:
    """Predicted steps and time of one preparation (the loose packing compressed to
    sigma'_0 with one contact law and G, to a stationary state)."""
    from .study import preparations  # noqa: PLC0415

    prep = preparations(cfg)[prep_id]
    st = cfg["preparation"]
    dt = run_timestep(cfg, sample_psd(cfg).d_min, prep["shear_modulus"],
                      fraction=st["timestep_fraction"])
    # per-axis log strain from the loose to a dense solid fraction, at the rate cap
    strain = math.log(DENSE_SOLID_FRACTION / cfg["sample"]["loose_solid_fraction"]) / 3.0
    steps = (steps_for_strain(strain, st["max_rate"], dt)
             + PREPARATION_SETTLE_CHECKS * st["check_every"])
    n = particles(cfg)
    sec = _wall_seconds(cfg, n, steps, prep["contact"])
    return {"run": f"prepare {prep_id}", "particles": n, "timestep_s": dt, "steps": steps,
            "seconds": sec, "core_hours": sec * int(cfg["lammps"]["ranks"]) / 3600.0}


def table(cfg: dict, runs: dict) -> str:
    """A plain-text table of the predictions (what `snakemake -n` prints)."""
    from .study import preparations  # noqa: PLC0415

    k = int(cfg["sample"]["replicates"])
    rows = [predict_preparation(cfg, p) for p in preparations(cfg)]
    rows += [predict_run(cfg, runs[r]) for r in sorted(runs)]
    lines = [f"Predicted cost of study '{cfg['study']}' ({cfg['lammps']['ranks']} rank(s) per "
             f"run; every line once per replicate, {k} replicate(s)):",
             f"  {'job':<32} {'N':>7} {'dt [s]':>10} {'steps':>11} {'wall':>10} {'core-h':>9}"]
    for r in rows:
        lines.append(f"  {r['run']:<32} {r['particles']:>7d} {r['timestep_s']:>10.3g} "
                     f"{r['steps']:>11d} {_hms(r['seconds']):>10} {r['core_hours']:>9.3g}")
    total = k * sum(r["core_hours"] for r in rows)
    lines.append(f"  {'total (all replicates)':<32} {'':>7} {'':>10} {'':>11} {'':>10} "
                 f"{total:>9.3g}")
    if cfg["shear"]["stop_at_cs"]:
        lines.append("  (runs to final_strain; with shear.stop_at_cs a run ends earlier once it "
                     "reaches critical state)")
    return "\n".join(lines)


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
