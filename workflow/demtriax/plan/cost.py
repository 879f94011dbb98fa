"""The cost model: steps, wall time and core-hours of every run, before it runs.

    shear steps = integral over axial strain of d eps / (rate(eps) dt(eps))
                  [+ consolidation to its own stress]
    seconds     = N x steps x c_law / (cores x efficiency),   cores = ranks x threads

every run and preparation once per replicate (sample.replicates).

rate and dt follow the run's modes (physics.md section 7):
- a fixed rate is shear.strain_rate; with shear.inertial_number I the rate is
  I sqrt(p'/rho)/d50 within its limits (demtriax.physics.timestep.shear_rate, the rate law);
- a Rayleigh step is f dt_R for the PSD's smallest particle (a crushing run's fines)
  and the run's G; a stiffness step is safety x the smallest particle step
  sqrt(m/K), which for Hertz contacts scales as dt_R (p'/G)^(-1/6):
  PARTICLE_STEP_FACTOR dt_R (p'/G)^(-1/6), at most timestep_max_fraction x dt_R.
Both need p'(eps), the path's expected mean stress (`expected_p`): it rises linearly
from the consolidation stress to its end value over RISE_STRAIN; that value is
KAPPA[path] x G on the undrained paths (their stresses scale with the particle
stiffness), sigma'_3 / (1 - M/3) drained and the target at constant p'.  The constants
come from measured runs (docs/performance.md "Cost model").

A preparation is its compression from the loose to a dense solid fraction at the servo's
rate cap, then the physical time its packing creeps before it is stationary (`settle_time`,
fitted to measured preparations; with a preload, at the preload's stress and then at
sigma'_0), at PREPARATION_COST_FACTOR of a shear step's cost.

N is the configured particle count (a crushing run's growth in N is not predicted).
c_law is the measured cost of one particle-step of a contact law on one rank of this
project's 2-core reference machine (demtriax.plan.registry, ContactLaw.cost_per_particle_step);
efficiency is the parallel efficiency on more cores (ranks or threads).  `run_cpu_seconds` gives the
prediction for the steps a finished run took, which the runner records beside the run's
measured CPU time.
"""

from __future__ import annotations

import math

import numpy as np

from demtriax.physics.preparation import preload_ratio
from demtriax.physics.timestep import shear_rate, steps_for_strain
from demtriax.plan import registry
from demtriax.plan.study import run_shear, run_timestep, sample_psd

PARALLEL_EFFICIENCY = 0.85
# a run with rolling resistance against one without, per particle-step (whole loop,
# demtriax/bench/contact.py: ours smooth, rolling / ours smooth; docs/performance.md)
ROLLING_COST = 1.28
# a drained or constant-p' run's consolidation from its preparation to its own stress,
# in stationarity checks
CONSOLIDATION_CHECKS = 10
# a preparation's way from compressed to stationary: the physical time the servo-held
# packing creeps before the stationarity checks pass,
#   SETTLE_TIME_S (G / SETTLE_G_REF)^SETTLE_G_EXPONENT (N / SETTLE_N_REF)^SETTLE_N_EXPONENT
# (docs/performance.md "Cost model": a least-squares fit in logs to the validation study's
# preparations and its ladder's, at the paper's grading and I = 9e-4)
SETTLE_TIME_S = 11.4e-3
SETTLE_G_REF = 2.9e10
SETTLE_G_EXPONENT = 0.16
SETTLE_N_REF = 4200
SETTLE_N_EXPONENT = 0.85
# with a preload (preparation.preload_ratio k > 1) the packing settles first at k sigma'_0,
# for the settling time above times k^-PRELOAD_EXPONENT (the creep runs faster at the higher
# stress), then, unloaded, at sigma'_0 for UNLOADED_SETTLE_FRACTION of it
# (docs/performance.md "Cost model": k = 10 at 29 GPa in the preparation benchmark,
# reports/bench-prep/: the preload stage's median of 4 samples, and the geometric mean of the
# 10 samples' whole preparations; one k measured, so the exponent is a fit through one point)
PRELOAD_EXPONENT = 0.8
UNLOADED_SETTLE_FRACTION = 0.35
# a preparation's particle-step costs this fraction of a shear run's (Z ~ 4 at sigma'_0,
# no outputs; measured 0.43-0.79 of the shear's 2.5e-7 CPU-s on the reference machine)
PREPARATION_COST_FACTOR = 0.6
DENSE_SOLID_FRACTION = 0.63

# expected p'(eps) of a shear run: a linear rise over RISE_STRAIN to its end value
# (docs/performance.md "Cost model": measured on the smoke scene and the paper's values)
KAPPA = {"CV": 3.0e-3, "BM": 1.5e-3}      # p' at the end / G on the undrained paths
RISE_STRAIN = 0.25
M_CS = 0.78                               # q/p' at critical state (drained runs' p'_cs)
# the smallest particle step sqrt(m/K) over dt_R at p'/G = 1: Hertz contacts give
# x (p'/G)^(-1/6); measured 0.086-0.104 over p'/G from 5e-6 to 3e-3 (smoke scene)
PARTICLE_STEP_FACTOR = 0.095
# a cyclic run (runs.cyclic): the axial strain it travels per cycle, 4 q_cyc / E_s, with the
# sample's secant Young's modulus E_s = CYCLIC_MODULUS_FACTOR (G/(1-nu))^(2/3) p'^(1/3) (the
# Hertz scaling of a packing's stiffness) at the mean effective stress CYCLIC_P_FRACTION
# sigma'_0, for n_max cycles (an upper bound: a run ends at liquefaction); plus, at its end,
# the liquefied sample's run to the double-amplitude threshold, twice over, at the rate
# floor (shear.strain_rate: p' ~ 0) and the largest time step (docs/performance.md "Cost
# model": fitted to configs/cyclic.yaml's runs)
CYCLIC_MODULUS_FACTOR = 4.0
CYCLIC_P_FRACTION = 0.5
STRAIN_POINTS = 400


def particles(cfg: dict) -> int:
    """The configured particle count, or the count that fills the configured cell."""
    smp = cfg["sample"]
    if smp["n_particles"]:
        return int(smp["n_particles"])
    from demtriax.physics.sample import DENSE_POROSITY_GUESS  # noqa: PLC0415

    solid = smp["cell_size"] ** 3 * (1.0 - DENSE_POROSITY_GUESS)
    return int(round(solid * sample_psd(cfg).number_per_solid_volume()))


def consolidation_steps(cfg: dict, run: dict) -> int:
    """The steps the model expects a run's consolidation to its own stress to take (0 for
    a run at its preparation's stress)."""
    if math.isclose(run["consolidation_stress"], cfg["preparation"]["confining_stress"],
                    rel_tol=1e-12):
        return 0
    return CONSOLIDATION_CHECKS * cfg["preparation"]["check_every"]


def run_cpu_seconds(n_particles: int, steps: int, law: str, cores: int = 1,
                    rolling: bool = False) -> float:
    """CPU time (core-seconds) of `steps` steps of `n_particles` with contact law `law`
    (with rolling resistance: ROLLING_COST times it) on `cores` cores (ranks x threads)."""
    eff = 1.0 if cores == 1 else PARALLEL_EFFICIENCY
    per = registry.contact(law).cost_per_particle_step * (ROLLING_COST if rolling else 1.0)
    return n_particles * steps * per / eff


def _cores(cfg: dict) -> int:
    return int(cfg["lammps"]["ranks"]) * int(cfg["lammps"]["threads"])


def _wall_seconds(cfg: dict, n: int, steps: int, law: str, rolling: bool = False) -> float:
    return run_cpu_seconds(n, steps, law, _cores(cfg), rolling) / _cores(cfg)


def rolls(run: dict) -> bool:
    """Whether a run shears with rolling resistance (mu_roll > 0)."""
    return run.get("rolling_friction", 0.0) > 0


def expected_p(run: dict, strain: np.ndarray) -> np.ndarray:
    """The mean effective stress [Pa] the model expects of a run at these axial strains."""
    p0 = float(run["consolidation_stress"])
    method = run["method"]
    if method in KAPPA:
        p_end = max(p0, KAPPA[method] * float(run["shear_modulus"]))
    elif run.get("target") is not None and registry.path(method).target_key == "p":
        p_end = p0
    else:   # drained: sigma'_3 held, p' = sigma'_3 / (1 - M/3) at critical state
        p_end = p0 / (1.0 - M_CS / 3.0)
    return p0 + (p_end - p0) * np.minimum(1.0, np.asarray(strain) / RISE_STRAIN)


def shear_steps(sh: dict, density: float, run: dict, dt_rayleigh: float, d50: float,
                shear_modulus: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(steps, rate [1/s], dt [s]) of a shear stage to final_strain: the rate and time
    step on STRAIN_POINTS strains of the expected p'(eps)."""
    eps = np.linspace(0.0, sh["final_strain"], STRAIN_POINTS + 1)
    mid = 0.5 * (eps[1:] + eps[:-1])
    p = expected_p(run, mid)
    rate = shear_rate(sh, density, d50, p)
    dt = _timestep(sh, dt_rayleigh, p, shear_modulus)
    steps = int(math.ceil(float(np.sum(np.diff(eps) / (rate * dt)))))
    return steps, rate, dt


def _timestep(sh: dict, dt_rayleigh: float, p: np.ndarray, shear_modulus: float) -> np.ndarray:
    """The time step [s] the model expects at mean stresses p: the stiffness step
    PARTICLE_STEP_FACTOR dt_R (p'/G)^(-1/6) capped at timestep_max_fraction dt_R, or f dt_R."""
    if sh["timestep"] == "stiffness":
        return np.minimum(sh["timestep_max_fraction"] * dt_rayleigh,
                          sh["timestep_safety"] * PARTICLE_STEP_FACTOR * dt_rayleigh
                          * (p / shear_modulus) ** (-1.0 / 6.0))
    return np.full_like(p, sh["timestep_fraction"] * dt_rayleigh)


def cyclic_strain_path(run: dict, poisson_ratio: float) -> float:
    """The axial strain [-] a cyclic run is expected to travel in its n_max cycles, at most
    (the run to the threshold after liquefaction not counted)."""
    cyc = run["cyclic"]
    p = CYCLIC_P_FRACTION * float(run["confining_stress"])
    e_s = (CYCLIC_MODULUS_FACTOR * (float(run["shear_modulus"]) / (1.0 - poisson_ratio))
           ** (2.0 / 3.0) * p ** (1.0 / 3.0))
    return cyc["n_max"] * 4.0 * cyc["q_cyc"] / e_s


def cyclic_steps(sh: dict, density: float, run: dict, dt_rayleigh: float, d50: float,
                 shear_modulus: float, poisson_ratio: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(steps, rate [1/s], dt [s]) of a cyclic stage: its cycles' strain path
    (`cyclic_strain_path`) at the rate and time step of the mean stress it expects, and the
    run to the double-amplitude threshold, twice over, at the rate floor and largest step."""
    p = np.array([CYCLIC_P_FRACTION * float(run["confining_stress"])])
    rate = shear_rate(sh, density, d50, p)
    dt = _timestep(sh, dt_rayleigh, p, shear_modulus)
    cycles = cyclic_strain_path(run, poisson_ratio) / (rate[0] * dt[0])
    runaway = (2.0 * run["cyclic"]["double_amplitude_strain"]
               / (sh["strain_rate"] * sh["timestep_max_fraction"] * dt_rayleigh))
    return int(math.ceil(float(cycles + runaway))), rate, dt


def stage_steps(cfg: dict, sh: dict, run: dict, dt_rayleigh: float, d50: float):
    """(steps, rate, dt) of a run's stage: its shear (`shear_steps`) or cyclic loading."""
    g = float(run["shear_modulus"])
    rho = cfg["material"]["density"]
    if run.get("cyclic"):
        return cyclic_steps(sh, rho, run, dt_rayleigh, d50, g, cfg["material"]["poisson_ratio"])
    return shear_steps(sh, rho, run, dt_rayleigh, d50, g)


def predict_run(cfg: dict, run: dict) -> dict:
    """Predicted steps, wall time [s] and core-hours of one shear or cyclic run."""
    sh = run_shear(cfg, run)
    psd = sample_psd(cfg)
    g = float(run["shear_modulus"])
    dt_r = run_timestep(cfg, psd.d_min, g, bool(run["crushing"]), fraction=1.0)
    shear, rate, dt = stage_steps(cfg, sh, run, dt_r, psd.d50)
    consolidation = consolidation_steps(cfg, run)
    steps = shear + consolidation
    n = particles(cfg)
    # a consolidation runs without rolling resistance, the shear with the run's
    sec = (_wall_seconds(cfg, n, shear, run["contact"], rolls(run))
           + _wall_seconds(cfg, n, consolidation, run["contact"]))
    return {"run": run["run_id"], "particles": n, "timestep_s": float(dt[0]),
            "timestep_end_s": float(dt[-1]), "rate_start": float(rate[0]),
            "rate_end": float(rate[-1]), "shear_steps": shear, "steps": steps,
            "seconds": sec, "core_hours": sec * _cores(cfg) / 3600.0}


def settle_time(shear_modulus: float, n_particles: int) -> float:
    """The physical time [s] a compressed packing of N particles of this G creeps before it
    is stationary (the fit above)."""
    return (SETTLE_TIME_S * (float(shear_modulus) / SETTLE_G_REF) ** SETTLE_G_EXPONENT
            * (float(n_particles) / SETTLE_N_REF) ** SETTLE_N_EXPONENT)


def settle_steps(cfg: dict, shear_modulus: float, stress: float, dt: float) -> int:
    """The steps a compressed packing takes to become stationary (whole checks of
    preparation.check_every): with a preload, at the preload's stress and then unloaded."""
    t = settle_time(shear_modulus, particles(cfg))
    every = int(cfg["preparation"]["check_every"])
    ratio = preload_ratio(cfg["preparation"]["preload_ratio"], shear_modulus,
                          cfg["material"]["poisson_ratio"], stress)
    if ratio <= 1.0:
        return every * max(1, math.ceil(t / dt / every))
    stages = (t * ratio ** -PRELOAD_EXPONENT, t * UNLOADED_SETTLE_FRACTION)
    return sum(every * max(1, math.ceil(ts / dt / every)) for ts in stages)


def predict_preparation(cfg: dict, prep_id: str) -> dict:
    """Predicted steps and time of one preparation (the loose packing compressed to
    sigma'_0 with one contact law and G, to a stationary state)."""
    from demtriax.plan.study import preparations  # noqa: PLC0415

    prep = preparations(cfg)[prep_id]
    st = cfg["preparation"]
    dt = run_timestep(cfg, sample_psd(cfg).d_min, prep["shear_modulus"],
                      fraction=st["timestep_fraction"])
    # per-axis log strain from the loose to a dense solid fraction, at the rate cap
    # (a user's sample already denser than that has no compression in the model, only checks)
    strain = max(0.0, math.log(DENSE_SOLID_FRACTION / cfg["sample"]["loose_solid_fraction"])
                 / 3.0)
    steps = (steps_for_strain(strain, st["max_rate"], dt)
             + settle_steps(cfg, prep["shear_modulus"], prep["stress"], dt))
    n = particles(cfg)
    sec = PREPARATION_COST_FACTOR * _wall_seconds(cfg, n, steps, prep["contact"])
    return {"run": f"prepare {prep_id}", "particles": n, "timestep_s": dt, "steps": steps,
            "seconds": sec, "core_hours": sec * _cores(cfg) / 3600.0}


def table(cfg: dict, runs: dict) -> str:
    """A plain-text table of the predictions (what `snakemake -n` prints)."""
    from demtriax.plan.study import preparations  # noqa: PLC0415

    k = int(cfg["sample"]["replicates"])
    rows = [predict_preparation(cfg, p) for p in preparations(cfg)]
    rows += [predict_run(cfg, runs[r]) for r in sorted(runs)]
    lines = [f"Predicted cost of study '{cfg['study']}' ({cfg['lammps']['ranks']} rank(s) x "
             f"{cfg['lammps']['threads']} thread(s) per run; every line once per replicate, "
             f"{k} replicate(s)):",
             f"  {'job':<32} {'N':>7} {'dt [s] start-end':>19} {'rate [1/s] start-end':>21} "
             f"{'steps':>11} {'wall':>10} {'core-h':>9}"]
    for r in rows:
        dt = f"{r['timestep_s']:.3g}-{r.get('timestep_end_s', r['timestep_s']):.3g}"
        rate = (f"{r['rate_start']:.3g}-{r['rate_end']:.3g}" if "rate_start" in r else "-")
        lines.append(f"  {r['run']:<32} {r['particles']:>7d} {dt:>19} {rate:>21} "
                     f"{r['steps']:>11d} {_hms(r['seconds']):>10} {r['core_hours']:>9.3g}")
    total = k * sum(r["core_hours"] for r in rows)
    lines.append(f"  {'total (all replicates)':<32} {'':>7} {'':>19} {'':>21} {'':>11} {'':>10} "
                 f"{total:>9.3g}")
    sh = cfg["shear"]
    rates = _rate_modes(cfg, runs)
    lines.append(f"  (rate: {rates}; time step: {sh['timestep']}; a shear line's steps follow "
                 "the path's expected p'(eps), demtriax.plan.cost)")
    if cfg["shear"]["stop_at_cs"]:
        lines.append("  (runs to final_strain; with shear.stop_at_cs a run ends earlier once it "
                     "reaches critical state)")
    if any(r.get("cyclic") for r in runs.values()):
        lines.append("  (cyc-* runs: runs.cyclic.n_max cycles at the strain per cycle the "
                     "model expects; a run ends earlier at liquefaction)")
    return "\n".join(lines)


def _rate_modes(cfg: dict, runs: dict) -> str:
    """How the runs' rates are set: 'I = 0.0002 (BM, CV), I = 0.0001 (crushing, drained)'
    (the inertial number held, or 'fixed'); one mode alone is named without its runs."""
    kinds: dict = {}
    for r in runs.values():
        kind = "crushing" if r["crushing"] else r["method"].replace("_", " ")
        kinds.setdefault(run_shear(cfg, r)["inertial_number"], set()).add(kind)
    held = sorted(kinds, key=lambda i: 1.0 if i is None else -i)
    text = ["fixed" if i is None else f"I = {i:g}" for i in held]
    if len(held) > 1:
        text = [f"{x} ({', '.join(sorted(kinds[i]))})" for x, i in zip(text, held)]
    return ", ".join(text)


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
