"""The crushing benchmark's verdicts against the paper (demtriax/bench/crush.py) on
hand-made ensembles, and its config."""

import pytest

from demtriax.bench import crush as bench_crush
from demtriax.core.paths import REPO
from demtriax.plan import config, study

PAPER = {"n_ratio": 1.87, "ratio": 0.37}
T2 = 4.302652729911275      # Student t, 97.5 %, 2 degrees of freedom


def row(name, n_ratios, p_ratios):
    return {"variant": name, "crush_n_ratio_15pct": bench_crush.interval(n_ratios),
            "ratio_p_eff_at_15pct": bench_crush.interval(p_ratios)}


def test_an_interval_holds_or_misses_the_papers_value():
    # 1.8, 1.9, 2.0: mean 1.9, half-width t2 0.1/sqrt(3) = 0.248
    d = bench_crush.interval([1.8, 1.9, 2.0])
    assert d["ci_low"] == pytest.approx(1.9 - T2 * 0.1 / 3 ** 0.5)
    assert bench_crush.verdict(d, 1.87) == "holds the paper's"
    assert bench_crush.verdict(bench_crush.interval([1.05, 1.07, 1.09]), 1.87) == "below the paper's"
    assert bench_crush.verdict(bench_crush.interval([2.5, 2.6, 2.7]), 1.87) == "above the paper's"
    assert bench_crush.verdict(bench_crush.interval([1.9]), 1.87) == "unresolved (one replicate)"


def test_the_report_names_what_reproduces_the_paper_or_what_comes_nearest():
    near = row("weak", [1.8, 1.9, 2.0], [0.3, 0.4, 0.5])
    far = row("default", [1.05, 1.07, 1.09], [0.80, 0.82, 0.84])
    assert "Reproduces the paper" in bench_crush.reproduces([far, near], PAPER)
    assert bench_crush.reproduces([far, near], PAPER).endswith(": weak.")
    # the N right but the p' ratio not: no variant reproduces it; the nearest of each named
    half = row("half", [1.8, 1.9, 2.0], [0.70, 0.72, 0.74])
    text = bench_crush.reproduces([far, half], PAPER)
    assert text.startswith("No variant reproduces the paper")
    assert "N₁₅/N₀: half (1.9 against 1.87)" in text
    assert "p' ratio at 15 %: half (0.72 against 0.37)" in text


def test_the_config_is_a_study_whose_variants_change_crushing_or_add_samples():
    raw = config.read_yaml(REPO / "configs" / "bench-crush.yaml")
    cfg = study.load_config(raw)
    assert cfg["sample"]["n_particles"] == 4200 and cfg["sample"]["replicates"] >= 3
    assert cfg["crushing"]["criterion"] == "max_force"
    variants = raw["benchmark"]["crush"]["variants"]
    assert all(k.startswith("crushing.") or k == "sample.replicates"
               for ov in variants.values() for k in ov)
    # each criterion with the Aio line (the default) and with the earlier fit, and sigma_0 swept
    crits = {(ov.get("crushing.criterion", "max_force"), ov.get("crushing.survival_slope", "aio"))
             for ov in variants.values()}
    assert {("max_force", "weibull_fit"), ("christensen", "aio"),
            ("christensen", "weibull_fit")} <= crits
    assert len({ov["crushing.sigma0_Pa"] for ov in variants.values()
                if "crushing.sigma0_Pa" in ov}) >= 3
