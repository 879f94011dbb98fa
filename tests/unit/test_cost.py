"""The cost model (demtriax.cost) and the wall times it gives the batch jobs."""
import math

import pytest

from demtriax import cost, resources, study
from demtriax.paths import REPO


@pytest.fixture(scope="module")
def paper():
    cfg = study.load_config(REPO / "configs" / "paper.yaml")
    return cfg, study.run_table(cfg)


def test_full_scale_steps_as_in_the_physics_notes(paper):
    cfg, runs = paper
    p = cost.predict_run(cfg, runs["cv-smooth-G2.9e10"])
    # 25 % at 1 /s with f = 0.2 of the Rayleigh step of a 0.05 mm radius at 29 GPa
    assert p["timestep_s"] == pytest.approx(0.2 * 5.24703e-8, rel=1e-5)
    assert p["steps"] == pytest.approx(2.38e7, rel=0.01)
    assert p["particles"] == 28309


def test_reduced_g_takes_sqrt20_fewer_steps(paper):
    cfg, runs = paper
    g29 = cost.predict_run(cfg, runs["cv-smooth-G2.9e10"])
    g146 = cost.predict_run(cfg, runs["cv-smooth-G1.46e9"])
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
    from demtriax import cost, study
    from demtriax.timestep import steps_for_strain

    cfg = study.load_config(REPO / "configs" / "smoke.yaml")
    run = study.run_table(cfg)["cv-smooth-G2.9e10"]
    pred = cost.predict_run(cfg, run)
    planned = steps_for_strain(cfg["shear"]["final_strain"], cfg["shear"]["strain_rate"],
                               pred["timestep_s"])
    # an undrained run starts from its preparation's stress: no consolidation of its own
    consolidation = cost.consolidation_steps(cfg, run)
    assert consolidation == 0
    assert pred["steps"] == planned
    drained = study.run_table(cfg)["drained-s3_5e5"]
    assert cost.consolidation_steps(cfg, drained) > 0
    # a run to its final strain costs what predict_run says, one rank
    n = cost.particles(cfg)
    assert cost.run_cpu_seconds(n, planned + consolidation, "smooth") == \
        pytest.approx(pred["seconds"])
    # on two ranks: the same work at the parallel efficiency
    assert cost.run_cpu_seconds(n, 100, "smooth", ranks=2) == pytest.approx(
        cost.run_cpu_seconds(n, 100, "smooth") / cost.PARALLEL_EFFICIENCY)
