"""The stability benchmark's cases and report (demtriax.bench.stability), on made-up case
results."""
import copy
import json
import math

import pandas as pd
import pytest
import yaml

from demtriax.bench import stability as bench
from demtriax.core.paths import REPO
from demtriax.plan import stages, study
from demtriax.plan.config import ConfigError


def bench_raw():
    return yaml.safe_load((REPO / "configs" / "bench-stability.yaml").read_text())


def loaded(raw):
    cfg = study.load_config(raw)
    return cfg, study.run_table(cfg)


# ------------------------------------------------------------------ the cases
def test_cases_cover_every_sweep_and_its_runs():
    cfg, runs = loaded(bench_raw())
    spec = cfg["benchmark"]["stability"]
    cases = bench.stability_cases(cfg, runs)
    expected = sum(len(spec[k.key]) * len(spec["runs"][k.key]) for k in bench.KNOBS.values())
    assert len(cases) == expected
    assert {c["knob"] for c in cases.values()} == set(bench.KNOBS)
    # the time-step ids of the first version of the benchmark are kept
    assert cases["cv-smooth-G2.9e10-f1.5e0"] == {
        "run": "cv-smooth-G2.9e10", "knob": "timestep_fraction", "value": 1.5, "default": 0.2,
        "job": "cv-smooth-G2.9e10-f1.5e0"}
    assert cases["constp-p1.5e5-gain5e-2"]["value"] == 0.05
    # the paper's per-step cap per axial strain of its scene at G = 1.46 GPa
    assert cases["bm-smooth-G1.46e9-D1e2"]["default"] == pytest.approx(0.0492, rel=2e-3)
    assert cases["cv-smooth-G1.46e9-rate5e3"]["knob"] == "strain_rate"
    # G and the confining stress: the default is the run's own
    assert cases["cv-rough-G1.46e9-G1e7"]["default"] == 1.46e9
    assert cases["constp-p1.5e5-sig1e9"]["default"] == 1.5e5
    # a value at the run's default is the run's baseline, computed once for every sweep
    for cid in ["cv-smooth-G2.9e10-f2e-1", "cv-smooth-G2.9e10-gain2e-1"]:
        assert cases[cid]["job"] == "cv-smooth-G2.9e10-default"
    assert cases["cv-smooth-G1.46e9-G1.46e9"]["job"] == "cv-smooth-G1.46e9-default"
    assert cases["cv-smooth-G1.46e9-sig1.5e5"]["job"] == "cv-smooth-G1.46e9-default"
    assert cases["cv-smooth-G1.46e9-rate5e1"]["job"] == "cv-smooth-G1.46e9-default"
    jobs = bench.stability_jobs(cases)
    assert jobs["cv-smooth-G1.46e9-default"] == {"run": "cv-smooth-G1.46e9", "knob": None,
                                                 "value": None}
    assert jobs["cv-smooth-G1.46e9-G1e7"] == {"run": "cv-smooth-G1.46e9", "knob": "shear_modulus",
                                              "value": 1e7}
    assert set(jobs) == {c["job"] for c in cases.values()}
    assert len(jobs) < len(cases)


def test_the_stiffness_step_and_rate_knobs_run_in_the_mode_they_act_in():
    """A study at a fixed rate and f dt_R: each knob of the stiffness step or of the rate
    that holds I sets its mode, so that its value is what the case moves (never a
    baseline), and the default is the schema's."""
    cfg, runs = loaded(bench_raw())
    run = runs["cv-smooth-G2.9e10"]
    cases = bench.stability_cases(cfg, runs)
    for knob, value, mode in [
            ("timestep_growth", 0.5, {"timestep": "stiffness"}),
            ("timestep_max_fraction", 1.5, {"timestep": "stiffness", "timestep_safety": 2.0}),
            ("rate_change", 0.2, {"inertial_number": 9.0e-4, "strain_rate": 1.0,
                                  "max_strain_rate": 1.0e5})]:
        sh = bench.case_settings(cfg, run, knob, value)["shear"]
        assert sh[bench.KNOBS[knob].keys[0].split(".")[1]] == value
        assert {k: sh[k] for k in mode} == mode
        # at its default the case still differs from the run's own settings (another mode)
        default = bench.KNOBS[knob].default(stages.shear_settings(cfg, run))
        assert default == {"timestep_growth": 0.01, "timestep_max_fraction": 1.0,
                           "rate_change": 0.02}[knob]
        cid = next(c for c, v in cases.items()
                   if v["knob"] == knob and v["run"] == run["run_id"] and v["value"] == default)
        assert cases[cid]["job"] == cid
        assert cases[cid]["default"] == default


def test_a_sweep_without_runs_shears_every_run_and_the_cap_every_bm_run():
    raw = bench_raw()
    raw["benchmark"]["stability"] = {"gains": [0.1, 0.2], "bm_dilatancy_rates": [0.1]}
    cfg, runs = loaded(raw)
    cases = bench.stability_cases(cfg, runs)
    gains = [c for c in cases.values() if c["knob"] == "gain"]
    caps = [c for c in cases.values() if c["knob"] == "bm_dilatancy"]
    assert sorted({c["run"] for c in gains}) == sorted(runs) and len(gains) == 2 * len(runs)
    assert sorted(c["run"] for c in caps) == sorted(r for r in runs if runs[r]["method"] == "BM")
    assert len(caps) == 4


def test_a_knob_overrides_the_runs_shear_settings_on_a_copy():
    cfg, runs = loaded(bench_raw())
    before = copy.deepcopy((cfg, runs))

    def changed(run_id, knob, value):
        """The dotted keys of the shear settings the case changes, with their new values."""
        base = stages.shear_settings(cfg, runs[run_id])
        case = bench.case_settings(cfg, runs[run_id], knob, value)
        assert set(case) == set(base)
        return {f"{sec}.{k}": v for sec in base if isinstance(base[sec], dict)
                for k, v in case[sec].items() if base[sec].get(k) != v}

    assert changed("constp-p1.5e5", "confining_stress", 3e8) == {
        "run.consolidation_stress": 3e8, "run.confining_stress": 3e8, "run.target": 3e8}
    # a run without a target keeps none
    assert changed("cv-smooth-G1.46e9", "confining_stress", 1e7) == {
        "run.consolidation_stress": 1e7, "run.confining_stress": 1e7}
    assert changed("cv-smooth-G1.46e9", "shear_modulus", 1e8) == {"run.shear_modulus": 1e8}
    assert changed("bm-smooth-G1.46e9", "bm_dilatancy", 0.3) == {"bm.max_dilatancy_rate": 0.3}
    assert changed("cv-smooth-G1.46e9", "gain", 0.5) == {"shear.gain": 0.5}
    assert changed("cv-smooth-G1.46e9", "strain_rate", 500.0) == {"shear.strain_rate": 500.0}
    assert changed("cv-smooth-G1.46e9", "timestep_fraction", 0.4) == {
        "shear.timestep_fraction": 0.4}
    assert changed("cv-smooth-G1.46e9", "gain", 0.2) == {}      # the default: the baseline
    assert bench.case_settings(cfg, runs["cv-smooth-G1.46e9"], None, None) == \
        stages.shear_settings(cfg, runs["cv-smooth-G1.46e9"])
    # a CV run's settings have no BM section: the cap cannot be set on one
    with pytest.raises(ConfigError, match="bm.max_dilatancy_rate is not among the settings"):
        bench.case_settings(cfg, runs["cv-smooth-G1.46e9"], "bm_dilatancy", 0.1)
    assert (cfg, runs) == before


def test_a_new_sweep_value_changes_no_other_cases_settings():
    cfg, runs = loaded(bench_raw())
    raw = bench_raw()
    raw["benchmark"]["stability"]["gains"].append(0.7)
    cfg2, runs2 = loaded(raw)
    jobs, jobs2 = (bench.stability_jobs(bench.stability_cases(c, r))
                   for c, r in ((cfg, runs), (cfg2, runs2)))
    assert set(jobs2) - set(jobs) == {"cv-smooth-G2.9e10-gain7e-1", "constp-p1.5e5-gain7e-1"}

    def settings(c, r, job):
        return bench.case_settings(c, r[job["run"]], job["knob"], job["value"])

    for jid, job in jobs.items():
        assert settings(cfg, runs, job) == settings(cfg2, runs2, jobs2[jid]), jid


def _with_stability(block):
    raw = bench_raw()
    raw["benchmark"]["stability"] = block
    return raw


@pytest.mark.parametrize("block, message", [
    ({"gains": [0.2, 1.5]}, "benchmark.stability.gains.1: 1.5 is greater than the maximum of 1"),
    ({"timestep_fractions": [25.0]}, "benchmark.stability.timestep_fractions.0: 25.0 is greater"),
    ({"strain_rates": [0.0]}, "benchmark.stability.strain_rates.0: 0.0 is less than or equal"),
    ({"shear_moduli": ["1 GPa"]}, "benchmark.stability.shear_moduli.0: '1 GPa' is not of type"),
    ({"confining_stresses": [2e9]}, "benchmark.stability.confining_stresses.0: 2000000000.0 is greater"),
    ({"bm_dilatancy_rates": [5000.0]}, "benchmark.stability.bm_dilatancy_rates.0: 5000.0 is greater than the maximum of 1000"),
    ({"gain": [0.2]}, "benchmark.stability: Additional properties are not allowed ('gain'"),
    ({"gains": [0.2], "runs": {"gain": ["cv-smooth-G2.9e10"]}},
     "benchmark.stability.runs: Additional properties are not allowed ('gain'"),
])
def test_bad_sweep_values_are_rejected_naming_the_field(block, message):
    with pytest.raises(ConfigError, match=None) as err:
        study.load_config(_with_stability(block))
    assert message in str(err.value)


@pytest.mark.parametrize("block, methods, message", [
    ({"gains": [0.2], "runs": {"gains": ["cv-smooth-G9e9"]}}, None,
     "benchmark.stability.runs.gains: ['cv-smooth-G9e9'] not in the study's run table"),
    ({"bm_dilatancy_rates": [0.1], "runs": {"bm_dilatancy_rates": ["cv-smooth-G1.46e9"]}}, None,
     "benchmark.stability.runs.bm_dilatancy_rates: ['cv-smooth-G1.46e9'] are not BM runs"),
    ({"bm_dilatancy_rates": [0.1]}, ["CV"], "benchmark.stability.bm_dilatancy_rates: the study has no BM run"),
    ({"gains": [0.2], "runs": {"strain_rates": ["cv-smooth-G1.46e9"]}}, None,
     "benchmark.stability.runs.strain_rates: names runs for a sweep that is not given"),
    ({"gains": [0.123451, 0.123452]}, None,
     "benchmark.stability.gains: 0.123451 and 0.123452 give the same case id"),
    ({"runs": {"gains": ["cv-smooth-G1.46e9"]}}, None, "benchmark.stability: give at least one sweep"),
])
def test_bad_sweep_runs_are_rejected_naming_the_field(block, methods, message):
    raw = _with_stability(block)
    if methods:
        raw["runs"]["undrained"]["methods"] = methods
    cfg, runs = loaded(raw)
    with pytest.raises(ConfigError) as err:
        bench.stability_cases(cfg, runs)
    assert message in str(err.value)


# ---------------------------------------------------------- the margin logic
def test_limits_larger_is_worse_a_stable_value_beyond_the_first_instability_does_not_count():
    lim = bench.stability_limits([0.1, 0.2, 0.5, 0.8, 1.0, 2.0],
                                 [True, True, True, False, True, False], 0.2, "larger")
    assert lim["largest_stable"] == 0.5 and lim["first_unstable"] == 0.8
    assert lim["margin"] == pytest.approx(4.0) and lim["meets_2x"] == "yes"
    assert math.isnan(lim["other_side_first_unstable"])


def test_limits_smaller_is_worse_gives_default_over_first_unstable():
    lim = bench.stability_limits([1e7, 3e7, 1e8, 1.46e9, 1e11],
                                 [False, True, True, True, True], 1.46e9, "smaller")
    assert lim["first_unstable"] == 1e7 and lim["largest_stable"] == 3e7
    assert lim["margin"] == pytest.approx(146.0)
    # larger G was never unstable: nothing on the other side
    assert math.isnan(lim["other_side_first_unstable"]) and lim["other_side_last_stable"] == 1e11


def test_limits_margin_below_two_and_the_other_side():
    lim = bench.stability_limits([0.01, 0.05, 0.2, 0.3, 1.0], [False, True, True, False, False],
                                 0.2, "larger")
    assert lim["margin"] == pytest.approx(1.5) and lim["meets_2x"] == "no"
    assert lim["other_side_first_unstable"] == 0.01 and lim["other_side_last_stable"] == 0.05


def test_limits_without_an_instability_give_a_lower_bound_only():
    lim = bench.stability_limits([0.05, 0.2, 0.5, 1.0], [True] * 4, 0.2, "larger")
    assert math.isnan(lim["margin"]) and math.isnan(lim["first_unstable"])
    assert lim["margin_at_least"] == pytest.approx(5.0)
    assert lim["meets_2x"] == "yes (no instability found)"
    short = bench.stability_limits([0.1, 0.2, 0.3], [True] * 3, 0.2, "larger")
    assert short["margin_at_least"] == pytest.approx(1.5) and short["meets_2x"].startswith("not shown")


def test_limits_an_unstable_default_has_no_margin():
    lim = bench.stability_limits([0.1, 0.2, 0.4], [True, False, False], 0.2, "larger")
    assert lim["first_unstable"] == 0.2 and lim["margin"] == 1.0 and lim["meets_2x"] == "no"
    assert math.isnan(lim["largest_stable"])
    with pytest.raises(ValueError, match="worse"):
        bench.stability_limits([1.0], [True], 1.0, "up")


def test_cause_kinds():
    assert bench.cause_kind("ERROR: Fix triax: an overlap of 31.5% of the smaller radius ...") == "overlap"
    assert bench.cause_kind("ERROR: Fix triax: the kinetic energy 1 J exceeds ...") == "kinetic energy"
    assert bench.cause_kind("ERROR: Fix triax: the servo cannot hold its target: ...") == "servo"
    assert bench.cause_kind("ERROR: Lost atoms: original 1000 current 998") == "lost atoms"
    assert bench.cause_kind("ERROR: the isotropic consolidation to 1e9 Pa did not become stationary within ...") == "not stationary"
    assert bench.cause_kind("ERROR: something else") == "other" and bench.cause_kind("") == ""


# ------------------------------------------------------------------ the report
def _job(tmp_path, job, run, stable, q=None, cause="", **extra):
    r = {"job": job, "run": run, "contact": run.split("-")[1], "method": run.split("-")[0].upper(),
         "run_shear_modulus": 1e9, "stable": stable, "cause": cause,
         "cause_kind": bench.cause_kind(cause), "stage": "" if stable else "shear",
         "fail_step": None if stable else 40, "wall_time_s": 1.0, "cpu_time_s": 0.5,
         "n_steps": 1000 if stable else 2000,
         "q_end": q if stable else float("nan"), "inertial_number": 1e-3, **extra}
    p = tmp_path / f"{job}.json"
    p.write_text(json.dumps(r))
    return p


def test_report_finds_the_first_instability_and_the_margin_per_sweep(tmp_path):
    run = "cv-smooth-G1e9"
    cases, paths = {}, []
    base = f"{run}-default"
    paths.append(_job(tmp_path, base, run, True, q=120.0))
    for f, stable in [(0.1, True), (0.2, True), (0.5, True), (0.8, False), (1.0, True), (2.0, False)]:
        cid = f"{run}-f{study.fmt_value(f)}"
        job = base if f == 0.2 else cid
        cases[cid] = {"run": run, "knob": "timestep_fraction", "value": f, "default": 0.2, "job": job}
        if job != base:
            paths.append(_job(tmp_path, job, run, stable, q=100.0 * (1 + f),
                              cause="" if stable else f"ERROR: Fix triax: an overlap of 99% at f={f}"))
    for g, stable in [(1e7, False), (3e7, True), (1e9, True), (1e11, True)]:
        cid = f"{run}-G{study.fmt_value(g)}"
        job = base if g == 1e9 else cid
        cases[cid] = {"run": run, "knob": "shear_modulus", "value": g, "default": 1e9, "job": job}
        if job != base:
            paths.append(_job(tmp_path, job, run, stable, q=50.0,
                              cause="" if stable else "ERROR: Fix triax: an overlap of 31.5% ..."))
    for a in [0.05, 0.2, 1.0]:
        cid = f"{run}-gain{study.fmt_value(a)}"
        job = base if a == 0.2 else cid
        cases[cid] = {"run": run, "knob": "gain", "value": a, "default": 0.2, "job": job}
        if job != base:
            paths.append(_job(tmp_path, job, run, True, q=110.0))
    out = tmp_path / "report"
    written = bench.stability_report(cases, paths, out)
    assert {p.name for p in written} == {
        "stability.csv", "stability_summary.csv", "index.md", "stability_timestep_fraction.png",
        "stability_shear_modulus.png", "stability_gain.png"}
    allc = pd.read_csv(out / "stability.csv")
    assert len(allc) == len(cases)
    assert (allc[allc.value.isin([0.2]) & (allc.knob != "shear_modulus")].job == base).all()
    s = pd.read_csv(out / "stability_summary.csv").set_index("knob")
    f = s.loc["timestep_fraction"]
    # a stable run above the first instability does not widen the stable range
    assert f.first_unstable == 0.8 and f.largest_stable == 0.5
    assert f.margin == pytest.approx(4.0) and f.cause == "ERROR: Fix triax: an overlap of 99% at f=0.8"
    # the default (120, the baseline) against the smallest f (110)
    assert f.q_end_dev_default_vs_reference == pytest.approx(120.0 / 110.0 - 1)
    g = s.loc["shear_modulus"]
    assert g.worse == "smaller" and g.first_unstable == 1e7 and g.largest_stable == 3e7
    assert g.margin == pytest.approx(100.0) and g.cause_kind == "overlap"
    a = s.loc["gain"]
    assert math.isnan(a.margin) and a.margin_at_least == pytest.approx(5.0)
    md = (out / "index.md").read_text()
    assert f"| {run} | 0.2 | 0.1 .. 2 (6) | 0.5 | 0.8 | 4.00x | shear, 40 |" in md
    assert "| shear_modulus (smaller is worse) | cv-smooth-G1e9 | 1e+09 | 3e+07 | 1e+07 | 100x | yes |" in md
    assert "| gain (larger is worse) | cv-smooth-G1e9 | 0.2 | 1 | - | > 5.00x | yes (no instability found) |" in md
    assert "![timestep_fraction](stability_timestep_fraction.png)" in md


def test_report_needs_every_job(tmp_path):
    cases = {"r-f1e0": {"run": "cv-smooth-G1e9", "knob": "timestep_fraction", "value": 1.0,
                        "default": 0.2, "job": "r-f1e0"}}
    with pytest.raises(ValueError, match="no result for jobs"):
        bench.stability_report(cases, [], tmp_path)


def test_the_case_command_rejects_settings_without_a_run_a_lone_knob_and_another_value(
        tmp_path, capsys):
    cfg, runs = loaded(bench_raw())
    settings = json.dumps(bench.case_settings(cfg, runs["cv-smooth-G1.46e9"], "gain", 0.5))
    files = [a for n in ("restart", "info", "plugin", "out", "log") for a in (f"--{n}", str(tmp_path / n))]
    for args, message in [
            (["--settings", json.dumps(cfg["shear"])], "--settings: not the JSON of a run's shear"),
            (["--settings", settings, "--knob", "gain"], "--knob and --value go together"),
            (["--settings", settings, "--knob", "gain", "--value", "1.0"],
             "--value 1: the settings have shear.gain = 0.5")]:
        with pytest.raises(SystemExit):
            bench.main(["case", *args, "--run-shear-modulus", "1.46e9", *files])
        assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
