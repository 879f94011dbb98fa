"""The cost model (demtriax.plan.cost) and the wall times it gives the batch jobs."""
import math

import pytest
import yaml

from demtriax.core.paths import REPO
from demtriax.physics import timestep
from demtriax.plan import cost, resources, study


@pytest.fixture(scope="module")
def paper():
    cfg = study.load_config(REPO / "configs" / "paper.yaml")
    return cfg, study.run_table(cfg)


def fixed(cfg, rate=1.0):
    """The config at a fixed rate and the fixed fraction of the Rayleigh step."""
    return {**cfg, "shear": {**cfg["shear"], "inertial_number": None, "timestep": "rayleigh",
                             "strain_rate": rate}}


def no_own_rate(run):
    """A run without its set's own inertial number (it follows the shear section)."""
    return {k: v for k, v in run.items() if k != "inertial_number"}


def test_full_scale_steps_as_in_the_physics_notes(paper):
    cfg, runs = paper
    p = cost.predict_run(fixed(cfg), no_own_rate(runs["cv-smooth-G2.9e10"]))
    # 25 % at 1 /s with f = 0.2 of the Rayleigh step of a 0.05 mm radius at 29 GPa
    assert p["timestep_s"] == pytest.approx(0.2 * 5.24703e-8, rel=1e-5)
    assert p["steps"] == pytest.approx(2.38e7, rel=0.01)
    assert p["particles"] == 28309


def test_reduced_g_takes_sqrt20_fewer_steps(paper):
    cfg, runs = paper
    g29 = cost.predict_run(fixed(cfg), no_own_rate(runs["cv-smooth-G2.9e10"]))
    g146 = cost.predict_run(fixed(cfg), no_own_rate(runs["cv-smooth-G1.46e9"]))
    assert g146["timestep_s"] / g29["timestep_s"] == pytest.approx(math.sqrt(2.9e10 / 1.46e9))


def test_core_hours_scale_with_ranks(paper):
    cfg, runs = paper
    one = dict(cfg, lammps={**cfg["lammps"], "ranks": 1})
    p1 = cost.predict_run(one, runs["cv-smooth-G2.9e10"])
    p4 = cost.predict_run(cfg, runs["cv-smooth-G2.9e10"])
    assert p4["seconds"] == pytest.approx(p1["seconds"] / (4 * cost.PARALLEL_EFFICIENCY))
    assert p4["core_hours"] == pytest.approx(p1["core_hours"] / cost.PARALLEL_EFFICIENCY)


def test_batch_wall_time_is_the_prediction_with_a_margin(paper):
    cfg, runs = paper
    run = runs["drained-s3_3e5"]
    minutes = resources.runtime_minutes(cfg, "shear", run)
    predicted = cost.predict_run(cfg, run)["seconds"] / 60
    assert minutes == math.ceil(resources.RUNTIME_SAFETY * predicted) + resources.RUNTIME_MARGIN_MIN


def test_table_lists_every_run(paper):
    cfg, runs = paper
    text = cost.table(cfg, runs)
    for rid in runs:
        assert rid in text
    assert "prepare" in text and "total" in text


def test_predicted_cpu_for_the_steps_a_run_took():
    from demtriax.physics.timestep import steps_for_strain
    from demtriax.plan import cost, study

    cfg = study.load_config(REPO / "configs" / "smoke.yaml")
    run = study.run_table(cfg)["cv-smooth-G2.9e10"]
    pred = cost.predict_run(fixed(cfg, 50.0), run)
    planned = steps_for_strain(cfg["shear"]["final_strain"], 50.0, pred["timestep_s"])
    # an undrained run starts from its preparation's stress: no consolidation of its own
    consolidation = cost.consolidation_steps(cfg, run)
    assert consolidation == 0
    # a fixed rate and time step: final strain / (rate dt), to the step
    assert abs(pred["steps"] - planned) <= 1
    drained = study.run_table(cfg)["drained-s3_5e5"]
    assert cost.consolidation_steps(cfg, drained) > 0
    # a run to its final strain costs what predict_run says, one rank
    n = cost.particles(cfg)
    assert cost.run_cpu_seconds(n, pred["steps"], "smooth") == pytest.approx(pred["seconds"])
    # on two cores (ranks or threads): the same work at the parallel efficiency
    assert cost.run_cpu_seconds(n, 100, "smooth", cores=2) == pytest.approx(
        cost.run_cpu_seconds(n, 100, "smooth") / cost.PARALLEL_EFFICIENCY)
    # the wall time of 2 ranks x 2 threads is the work of 4 cores; core-hours count all 4
    hybrid = {**cfg, "lammps": {**cfg["lammps"], "ranks": 2, "threads": 2}}
    one = {**cfg, "lammps": {**cfg["lammps"], "ranks": 1, "threads": 1}}
    p4, p1 = cost.predict_run(hybrid, run), cost.predict_run(one, run)
    assert p4["seconds"] == pytest.approx(p1["seconds"] / (4 * cost.PARALLEL_EFFICIENCY))
    assert p4["core_hours"] == pytest.approx(p1["core_hours"] / cost.PARALLEL_EFFICIENCY)


def test_inertial_number_and_stiffness_step_cut_the_steps_as_the_path_needs(paper):
    cfg, runs = paper
    new = {**cfg, "shear": {**cfg["shear"], "inertial_number": 1e-4, "strain_rate": 0.5,
                            "max_strain_rate": 100.0, "timestep": "stiffness",
                            "timestep_safety": 0.7}}
    old = fixed(cfg)
    # (the drained runs at new's I = 1e-4, not their own 4e-4)
    cut = {r: cost.predict_run(old, no_own_rate(runs[r]))["steps"]
           / cost.predict_run(new, no_own_rate(runs[r]) if r.startswith("drained")
                              else runs[r])["steps"]
           for r in ("cv-smooth-G2.9e10", "drained-s3_1.5e5", "constp-p4e7")}
    # the rate rises with p' on the undrained and the constant-p' paths: an order of
    # magnitude fewer steps; drained runs stay near 150 kPa and gain from the step alone
    assert cut["cv-smooth-G2.9e10"] > 10 and cut["constp-p4e7"] > 10
    assert 2 < cut["drained-s3_1.5e5"] < 10
    p = cost.predict_run(new, runs["cv-smooth-G2.9e10"])
    # the undrained runs' own I (2e-4) near 150 kPa (the first strain interval, where p'
    # has begun to rise)
    assert runs["cv-smooth-G2.9e10"]["inertial_number"] == 2e-4
    assert 1.0 <= p["rate_start"] / (2e-4 * (1.5e5 / 2675) ** 0.5 / 5.16e-4) < 1.4
    assert p["rate_end"] > 10 * p["rate_start"]


def test_the_model_against_measured_runs():
    """The expected p'(eps) and the particle step, against runs of the smoke scene measured
    on the 2-core reference machine (steps to 25 %: CV 29 GPa 63,625; CV 1.46 GPa 51,431;
    BM 29 GPa 69,129; drained 150 kPa 310,242 at I = 9e-4, safety 0.7)."""
    from demtriax.plan.study import run_timestep

    cfg = study.load_config(REPO / "configs" / "smoke.yaml")
    cfg["shear"]["timestep_safety"] = 0.7
    runs = study.run_table(cfg)
    d_min, d50 = 3.0e-4, 7.1e-4     # the smoke sample r0 (the PSD cut at 0.3 mm)
    for rid, measured in (("cv-smooth-G2.9e10", 63625), ("cv-smooth-G1.46e9", 51431),
                          ("bm-smooth-G2.9e10", 69129), ("drained-s3_1.5e5", 310242)):
        run = runs[rid]
        dt_r = run_timestep(cfg, d_min, run["shear_modulus"], fraction=1.0)
        steps = cost.shear_steps(cfg["shear"], 2675.0, run, dt_r, d50, run["shear_modulus"])[0]
        assert 0.7 < steps / measured < 1.4, (rid, steps, measured)
    assert timestep.rate_limits(cfg["shear"]) == (5.0, 1000.0)


# preparations measured on the 2-core reference machine at the paper's grading
# (configs/validation.yaml and its ladder, I = 9e-4): (N, G, steps to stationary)
MEASURED_PREPARATIONS = [
    (4200, 2.9e10, 442000), (4200, 2.9e10, 638000), (4200, 2.9e10, 434000),
    (4200, 2.9e10, 632000), (4200, 2.9e10, 354000), (4200, 2.9e10, 362000),
    (4200, 1.46e9, 54000), (4200, 1.46e9, 82000), (4200, 1.46e9, 78000),
    (4200, 1.46e9, 54000), (4200, 1.46e9, 50000), (4200, 1.46e9, 68000),
    (6000, 2.9e10, 588000), (6000, 2.9e10, 790000), (6000, 2.9e10, 600000),
    (6000, 2.9e10, 418000), (6000, 1.46e9, 118000), (6000, 1.46e9, 72000),
]


def test_preparations_against_measured():
    """A preparation's steps: the compression at the rate cap, then the settling time,
    against preparations measured at the paper's grading: each within the scatter of
    replicates (0.6-1.6x) and the geometric mean within 15 %."""
    cfg0 = study.load_config(REPO / "configs" / "validation.yaml")
    ratios = []
    for n, g, measured in MEASURED_PREPARATIONS:
        # (these were measured without a preload)
        cfg = {**cfg0, "sample": {**cfg0["sample"], "n_particles": n},
               "preparation": {**cfg0["preparation"], "shear_modulus": g, "preload_ratio": 1.0}}
        prep = next(p for p, v in study.preparations(cfg).items()
                    if v["contact"] == "smooth" and v["shear_modulus"] == g)
        pred = cost.predict_preparation(cfg, prep)
        assert pred["particles"] == n
        ratios.append(pred["steps"] / measured)
        assert 0.6 < ratios[-1] < 1.6, (n, g, measured, pred["steps"])
    assert 0.87 < math.exp(sum(map(math.log, ratios)) / len(ratios)) < 1.15
    # a stiffer and a larger packing take longer to settle
    assert cost.settle_time(2.9e10, 4200) > cost.settle_time(1.46e9, 4200)
    assert cost.settle_time(2.9e10, 8400) > cost.settle_time(2.9e10, 4200)


# the preparation benchmark's 29 GPa preparations with preload_ratio 10 (N = 4,200, 10
# samples, reports/bench-prep/), and with no preload on the same samples
PRELOADED_PREPARATIONS = [178000, 228000, 278000, 186000, 942000, 254000, 130000, 214000,
                          350000, 240000]
UNLOADED_PREPARATIONS = [584000, 462000, 466000, 312000, 568000, 480000, 668000, 412000,
                         724000, 446000]


def test_a_preloaded_preparation_against_measured():
    """With a preload (k = 10 at 29 GPa) the model's steps against the benchmark's ten
    preparations: the geometric mean within 15 % (one sample took 942,000 steps, 3.7x the
    model: its unloaded stage waited 820,000 steps for a quiet window), and the model's
    saving against the same samples without a preload within 25 % of the measured one."""
    cfg0 = study.load_config(REPO / "configs" / "bench-prep.yaml")

    def predicted(k):
        cfg = {**cfg0, "preparation": {**cfg0["preparation"], "preload_ratio": k}}
        return cost.predict_preparation(cfg, "smooth-G2.9e10")["steps"]

    def gmean(xs):
        return math.exp(sum(map(math.log, xs)) / len(xs))

    assert 0.85 < predicted(10.0) / gmean(PRELOADED_PREPARATIONS) < 1.15
    assert 0.85 < predicted(1.0) / gmean(UNLOADED_PREPARATIONS) < 1.15
    saving = gmean(UNLOADED_PREPARATIONS) / gmean(PRELOADED_PREPARATIONS)
    assert 0.75 < (predicted(1.0) / predicted(10.0)) / saving < 1.25
    # auto is the same preload at 29 GPa and none at 1.46 GPa
    cfg = {**cfg0, "preparation": {**cfg0["preparation"], "preload_ratio": "auto"}}
    assert cost.predict_preparation(cfg, "smooth-G2.9e10")["steps"] == predicted(10.0)
    assert (cost.predict_preparation(cfg, "smooth-G1.46e9")["steps"]
            == cost.predict_preparation(cfg0, "smooth-G1.46e9")["steps"])


def test_preparations_at_the_papers_n_against_measured():
    """configs/bench-prep-n28309.yaml (N = 28,309, 2 ranks, the default preparation: k = 10
    at 29 GPa, none at 1.46 GPa), one sample each, measured on the 2-core reference machine:
    844,000 steps (2,173 s wall) at 29 GPa and 212,000 (596 s) at 1.46 GPa. The model errs
    on the safe side by 1.35x and 1.46x in steps, within the scatter of replicates."""
    cfg = study.load_config(REPO / "configs" / "bench-prep-n28309.yaml")
    for prep, steps, wall in (("smooth-G2.9e10", 844000, 2173.0),
                              ("smooth-G1.46e9", 212000, 596.0)):
        pred = cost.predict_preparation(cfg, prep)
        assert 1.0 < pred["steps"] / steps < 1.6, (prep, pred["steps"])
        assert 0.6 < pred["seconds"] / wall < 1.6, (prep, pred["seconds"])


def test_the_paper_studys_predicted_cost(paper):
    """What `snakemake -n` prints for configs/paper.yaml: at most 100 core-hours for its 3
    replicates with the undrained runs at I = 2e-4, the drained runs at 4e-4 and the rest at
    I = 1e-4, with the stiffness step and the preload at 29 GPa (70 predicted; 126 with the
    drained runs at 1e-4, 135 before the preload)."""
    cfg, runs = paper
    k = cfg["sample"]["replicates"]
    rows = {r: cost.predict_run(cfg, runs[r])["core_hours"] for r in runs}
    preps = sum(cost.predict_preparation(cfg, p)["core_hours"] for p in study.preparations(cfg))
    total = k * (sum(rows.values()) + preps)
    assert k == 3 and 60 < total <= 100
    text = cost.table(cfg, runs)
    assert f"{total:.3g}" in text
    # the rate line names each inertial number once, with the kinds of run that hold it
    assert ("rate: I = 0.0004 (drained), I = 0.0002 (BM, CV), I = 0.0001 (constant p, "
            "crushing);") in text


def test_a_rolling_run_costs_the_measured_factor_more():
    """A run with rolling resistance takes the same steps as without it, each shear step
    cost.ROLLING_COST times dearer (demtriax/bench/contact.py), its consolidation (without
    rolling) not; its twin at mu_roll = 0 is predicted as before."""
    raw = yaml.safe_load((REPO / "configs" / "smoke.yaml").read_text())
    raw["runs"]["drained"]["rolling_frictions"] = [0.0, 0.2]
    cfg = study.load_config(raw)
    runs = study.run_table(cfg)
    plain, rolled = cost.predict_run(cfg, runs["drained-s3_5e5"]), cost.predict_run(
        cfg, runs["drained-s3_5e5-mr2e-1"])
    assert rolled["steps"] == plain["steps"]
    # the shear steps at the rolling cost, the consolidation's (without rolling) as before
    assert cost.consolidation_steps(cfg, runs["drained-s3_5e5-mr2e-1"]) > 0
    shear = cost.run_cpu_seconds(cost.particles(cfg), plain["shear_steps"], "smooth")
    assert rolled["seconds"] == pytest.approx(plain["seconds"] + (cost.ROLLING_COST - 1) * shear)
    assert cost.ROLLING_COST > 1.0
    base = study.run_table(study.load_config(REPO / "configs" / "smoke.yaml"))
    assert plain == cost.predict_run(study.load_config(REPO / "configs" / "smoke.yaml"),
                                     base["drained-s3_5e5"])
