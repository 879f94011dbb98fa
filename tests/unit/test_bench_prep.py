"""The preparation benchmark's comparisons (demtriax/bench/prep.py): paired differences,
their intervals and verdicts against hand-computed cases, and its configs."""
import math

import numpy as np
import pytest

from demtriax.bench import prep as bench_prep
from demtriax.bench import variants
from demtriax.core.paths import REPO
from demtriax.plan import config, study

TOLS = {"tolerance": 0.05, "e0_tolerance": 0.005, "fabric_tolerance": 0.01}
T2 = 4.302652729911275      # Student t, 97.5 %, 2 degrees of freedom


def test_an_absolute_difference_its_interval_and_harmless():
    # e0 differences 0.001, 0.002, 0.003: mean 0.002, sd 0.001, half-width t2 0.001/sqrt(3)
    d = bench_prep.difference([0.35, 0.36, 0.37], [0.351, 0.362, 0.373], "abs_e0", TOLS)
    half = T2 * 0.001 / math.sqrt(3)
    assert d["mean"] == pytest.approx(0.002)
    assert d["ci_low"] == pytest.approx(0.002 - half) and d["ci_high"] == pytest.approx(0.002 + half)
    assert d["ci_low"] < 0 < d["ci_high"] and d["ci_high"] < 0.005
    assert d["verdict"] == "harmless"


def test_a_shift_outside_the_noise_differs():
    # relative differences 10 %, 11 %, 12 %: the interval excludes zero
    d = bench_prep.difference([1.0, 2.0, 4.0], [1.10, 2.22, 4.48], "rel", TOLS)
    assert d["mean"] == pytest.approx(0.11)
    assert d["verdict"] == "differs"


def test_an_interval_that_holds_zero_but_reaches_past_the_tolerance_is_unresolved():
    # relative differences -10 %, 0, +10 %: mean 0, half-width t2 0.1/sqrt(3) = 25 %
    d = bench_prep.difference([1.0, 1.0, 1.0], [0.9, 1.0, 1.1], "rel", TOLS)
    assert d["mean"] == pytest.approx(0.0, abs=1e-15)
    assert d["ci_high"] == pytest.approx(T2 * 0.1 / math.sqrt(3))
    assert d["verdict"].startswith("unresolved")


def test_missing_pairs_are_left_out_and_one_pair_resolves_nothing():
    d = bench_prep.difference([0.35, np.nan, 0.37], [0.351, 0.36, np.nan], "abs_e0", TOLS)
    assert d["n"] == 1 and d["verdict"].startswith("unresolved")
    f = bench_prep.difference([0.0, 0.01, 0.02], [0.005, 0.012, 0.02], "abs_fabric", TOLS)
    assert f["tol"] == 0.01


def test_cost_is_the_reference_over_the_variant_paired_and_by_medians():
    ref = {"preparation_steps": np.array([400e3, 500e3, 600e3]),
           "preparation_cpu_time_s": np.array([200.0, 250.0, 300.0])}
    var = {"preparation_steps": np.array([100e3, 100e3, 200e3]),
           "preparation_cpu_time_s": np.array([50.0, 50.0, 100.0])}
    c = bench_prep.cost_rows(ref, var)["preparation_steps"]
    assert c["median_ratio"] == pytest.approx(5.0)
    assert c["ratio_mean"] == pytest.approx((4 + 5 + 3) / 3)
    assert c["var_min"] == 100e3 and c["ref_max"] == 600e3


def test_the_benchmark_configs_are_studies_whose_reference_has_no_preload():
    for name in ("bench-prep.yaml", "bench-prep-n8400.yaml"):
        raw = config.read_yaml(REPO / "configs" / name)
        cfg = study.load_config(raw)
        assert cfg["preparation"]["preload_ratio"] == 1.0
        for overrides in raw["benchmark"]["prep"]["variants"].values():
            var = study.load_config(variants.variant_config(raw, overrides,
                                                            bench_prep.WHERE))
            assert var["preparation"]["preload_ratio"] > 1.0
            assert "benchmark" not in var
