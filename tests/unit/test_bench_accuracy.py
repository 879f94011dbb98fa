"""The accuracy benchmark (demtriax.bench.accuracy): case configs, errors, Pareto fronts and the
report, on the shipped config and on made-up case results (no LAMMPS)."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from demtriax.bench import accuracy as acc
from demtriax.bench import cases
from demtriax.core.paths import REPO
from demtriax.data import series
from demtriax.plan import stages, study
from demtriax.plan.config import ConfigError, digest

CONFIG = REPO / "configs" / "bench-accuracy.yaml"
U, D = "cv-smooth-G2.9e10", "drained-s3_1.5e5"


def raw_config():
    return study.read_yaml(CONFIG)


@pytest.fixture(scope="module")
def shipped_plan():
    # every case config goes through study.load_config: about a second each on a busy machine
    return acc.plan(raw_config())


# ----------------------------------------------------------------- Pareto front
def test_pareto_front_keeps_only_the_undominated_points_in_order_of_time():
    times = [10.0, 20.0, 5.0, 40.0, 20.0, 8.0, float("nan")]
    errors = [3.0, 1.0, 9.0, 0.5, 2.0, 3.0, 0.0]
    # (10, 3) is beaten by (8, 3); (20, 2) by (20, 1); the NaN point never counts
    assert acc.pareto_front(times, errors) == [2, 5, 1, 3]


def test_pareto_front_of_equal_points_keeps_both_and_of_one_point_that_point():
    assert acc.pareto_front([1.0, 1.0], [2.0, 2.0]) == [0, 1]
    assert acc.pareto_front([3.0], [0.1]) == [0]
    assert acc.pareto_front([], []) == []


# ----------------------------------------------------------------- errors
def _table(**cols):
    return pd.DataFrame(cols).set_index("case")


def test_errors_are_relative_percent_for_stresses_and_absolute_for_the_void_ratio():
    df = _table(case=["reference", "baseline", "seed-2", "fast"],
                knob=["reference", "baseline", "seed", "shear.strain_rate"],
                M_cs=[0.80, 0.84, 0.82, 0.90], p_cs=[2e6, 2.5e6, 2.4e6, 3e6],
                q_peak=[2e6, 2.2e6, 2.1e6, 2.6e6], e_cs=[0.55, 0.54, 0.545, 0.53],
                cpu_time_s=[1000.0, 100.0, 100.0, 25.0], wall_time_s=[1200.0, 150.0, 130.0, 40.0])
    out = acc.add_errors(df)
    assert out.loc["baseline", "err_M_cs"] == pytest.approx(5.0)
    assert out.loc["fast", "err_p_cs"] == pytest.approx(50.0)
    assert out.loc["reference", "err_q_peak"] == 0.0
    assert out.loc["fast", "err_e_cs"] == pytest.approx(-0.02)
    assert out.loc["fast", "speedup_vs_reference"] == pytest.approx(40.0)
    assert out.loc["fast", "speedup_vs_baseline"] == pytest.approx(4.0)
    assert out.loc["baseline", "speedup_vs_reference_wall"] == pytest.approx(8.0)
    noise = acc.noise_floor(out)
    # |seed replicate - baseline| in the error's units
    assert noise["M_cs"] == pytest.approx(2.5)
    assert noise["p_cs"] == pytest.approx(5.0)
    assert noise["e_cs"] == pytest.approx(0.005)


def test_errors_need_the_reference():
    df = _table(case=["baseline"], knob=["baseline"], M_cs=[0.8], p_cs=[1e6], q_peak=[1e6],
                e_cs=[0.5], cpu_time_s=[1.0], wall_time_s=[1.0])
    with pytest.raises(ValueError, match="reference"):
        acc.add_errors(df)


# ----------------------------------------------------------------- case configs
def test_every_case_is_its_overrides_on_the_studys_settings(shipped_plan):
    p = shipped_plan
    cases = p["cases"]
    base = cases["baseline"]["config"]
    smoke = study.load_config(REPO / "configs" / "smoke.yaml")
    for sec in ("material", "preparation"):
        assert base[sec] == smoke[sec], sec
    # the smoke study's scene at 1000 particles (the smoke study has 600 on 3 replicates;
    # the benchmark uses one sample per case)
    same = lambda s, **k: {**s, "n_particles": 0, "replicates": 0, **k}  # noqa: E731
    assert same(base["sample"]) == same(smoke["sample"])
    assert base["sample"]["n_particles"] == 1000
    # the smoke study's shearing at a fixed rate and time step (the rate that holds an
    # inertial number and the stiffness time step have their own benchmark on ensembles,
    # demtriax/bench/pace.py), with the stop at critical state (the default test)
    cs_keys = ("cs_window", "cs_rate_tol", "cs_e_tol", "stop_at_cs", "strain_rate",
               "inertial_number", "max_strain_rate", "timestep")
    assert {k: v for k, v in base["shear"].items() if k not in cs_keys} == \
        {k: v for k, v in smoke["shear"].items() if k not in cs_keys}
    assert base["shear"]["stop_at_cs"] is True
    assert cases["rate-10"]["config"]["shear"]["strain_rate"] == 10.0
    assert cases["rate-10"]["config"]["shear"]["timestep_fraction"] == 0.2
    assert cases["neighbor-multi"]["config"]["lammps"]["neighbor"] == "multi"
    assert cases["rate-10"]["knob"] == "shear.strain_rate"
    assert cases["baseline"]["knob"] == "baseline"
    ref = cases["reference"]["config"]["shear"]
    assert ref["timestep_fraction"] == 0.1 and ref["strain_rate"] < base["shear"]["strain_rate"]
    assert ref["stop_at_cs"] is False
    assert p["undrained"] == U and p["drained"] == D


def test_samples_are_shared_unless_sample_preparation_or_seed_differ(shipped_plan):
    cases = shipped_plan["cases"]
    # both runs start from the same preparation (smooth, the preparation's G)
    assert all(v["samples"][U] == v["samples"][D] for v in cases.values())
    shared = {c for c, v in cases.items() if v["samples"][U] == cases["baseline"]["samples"][U]}
    assert {"reference", "rate-10", "f-0.4", "skin-0.1", "neighbor-multi", "output-0.005", "no-stop"} <= shared
    for own in ("N-2000", "N-600", "seed-2"):
        assert own not in shared
    assert cases["N-2000"]["samples"][U] != cases["seed-2"]["samples"][U]


@pytest.mark.parametrize("override, message", [
    ({"shear.strain_rat": 10}, r"cases\.typo.*strain_rat"),
    ({"shear.strain_rate": -1.0}, r"cases\.typo.*shear\.strain_rate"),
    ({"sample.n_particles": 100}, r"cases\.typo.*sample\.n_particles"),
    ({"material.density.x": 1}, r"material\.density is not a section"),
    ({"runs.drained.sigma3": [2e5]}, r"cannot change 'runs'"),
])
def test_a_bad_override_is_rejected_with_the_case_and_the_field_named(override, message):
    with pytest.raises(ConfigError, match=message):
        acc.case_config(raw_config(), override, "benchmark.accuracy.cases.typo")


def test_the_baseline_is_required_and_has_no_overrides():
    raw = raw_config()
    raw["benchmark"]["accuracy"]["cases"]["baseline"] = {"seed": 3}
    with pytest.raises(ConfigError, match="baseline"):
        acc.plan(raw)


def test_overrides_do_not_touch_the_studys_config():
    raw = raw_config()
    out = acc.case_config(raw, {"shear.strain_rate": 1.0}, "x")
    assert out["shear"]["strain_rate"] == 1.0 and raw["shear"]["strain_rate"] == 50.0
    assert "benchmark" not in out
    over = cases.apply(raw, {"shear.strain_rate": 1.0, "bm.cap.x": 2}, "x")
    assert over["shear"]["strain_rate"] == 1.0 and over["bm"]["cap"] == {"x": 2}
    assert raw == raw_config()
    with pytest.raises(ConfigError, match="'shear..strain_rate' is not a dotted key"):
        cases.apply(raw, {"shear..strain_rate": 1.0}, "x")


def test_a_samples_key_is_the_digest_of_its_settings_and_a_run_job_has_its_cases_settings(
        shipped_plan):
    p = shipped_plan
    for key, made_with in p["samples"].items():
        assert set(made_with) == {"sample", "prepare"}
        assert key == "s" + digest(made_with, 10)
    # a case that changes the time-step fraction shares the study's sample (prepared with the
    # study's f) and runs with its own f
    f04 = p["cases"]["f-0.4"]
    assert f04["samples"][U] == p["cases"]["baseline"]["samples"][U]
    assert stages.shear_settings(f04["config"], p["runs"][U])["shear"]["timestep_fraction"] == 0.4
    # a case that changes the rate shares it too: prepared with the study's stationarity scales
    rate10 = p["cases"]["rate-10"]
    assert rate10["samples"][U] == p["cases"]["baseline"]["samples"][U]
    assert p["samples"][rate10["samples"][U]]["prepare"]["shear"]["strain_rate"] == 50.0
    n600 = p["samples"][p["cases"]["N-600"]["samples"][U]]
    assert n600["sample"]["sample"]["n_particles"] == 600


# ----------------------------------------------------------------- the report
HEADER = "# " + " ".join(series.COLUMNS)


def _series(path, p_cs, m_cs, e_cs, e0=0.51, n=101, final=0.25):
    """A made-up series: q/p' and e approach their critical-state values."""
    ea = np.linspace(0.0, final, n)
    ramp = 1.0 - np.exp(-ea / 0.02)
    p = 1.5e5 + (p_cs - 1.5e5) * ramp
    q = m_cs * p * ramp
    e = e0 + (e_cs - e0) * ramp
    rows = []
    for i in range(n):
        vals = {c: 0.0 for c in series.COLUMNS}
        vals.update(step=i * 100, axial_strain=ea[i], p_eff=p[i], q=q[i], void_ratio=e[i],
                    n_particles=1000, n_contacts=2000)
        rows.append(" ".join(repr(float(vals[c])) for c in series.COLUMNS))
    path.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    return series.read(path)


def _fake_case(tmp, case, knob, overrides, m_u, m_d, p_cs, e_cs, cpu, sample="s1", rate=50.0):
    paths = []
    for run, m, p, e in ((U, m_u, p_cs, 0.51), (D, m_d, 2.0e5, e_cs)):
        d = tmp / "runs" / case
        d.mkdir(parents=True, exist_ok=True)
        cols = _series(d / f"{run}.series.txt", p, m, e)
        rec = {"case": case, "overrides": overrides, "knob": knob, "sample": sample, "run": run,
               "method": "CV" if run == U else "drained", "strain_rate": rate,
               "timestep_fraction": 0.2, "output_strain": 0.0025, "cs_window": 0.05,
               "stop_at_cs": False, "neighbor": "bin", "skin_fraction": 0.3, "seed": 1,
               "n_particles": 1000, "n_steps": 1000, "n_steps_planned": 1000, "stopped_at_cs": 0,
               "wall_time_s": 1.5 * cpu / 2,
               "cpu_time_s": cpu / 2,
               **acc.run_measures(cols, 0.05, rate, 7e-4, 2675.0, 0.05, 0.005)}
        (d / f"{run}.json").write_text(json.dumps(rec))
        paths.append(d / f"{run}.json")
    return paths


def test_report_from_made_up_cases(tmp_path):
    runs = []
    runs += _fake_case(tmp_path, "reference", "reference", {"shear.strain_rate": 8.0},
                       0.80, 0.80, 4.0e7, 0.56, 1200.0, rate=8.0)
    runs += _fake_case(tmp_path, "baseline", "baseline", {}, 0.84, 0.84, 4.4e7, 0.55, 100.0)
    runs += _fake_case(tmp_path, "rate-100", "shear.strain_rate", {"shear.strain_rate": 100.0},
                       0.90, 0.88, 5.0e7, 0.54, 50.0, rate=100.0)
    runs += _fake_case(tmp_path, "seed-2", "seed", {"seed": 2}, 0.82, 0.82, 4.2e7, 0.552, 100.0,
                       sample="s2")
    samples = []
    for key, users in (("s1", ["reference", "baseline", "rate-100"]), ("s2", ["seed-2"])):
        p = tmp_path / f"{key}.json"
        p.write_text(json.dumps({"sample": key, "users": users, "n": 1000, "seed": 1,
                                 "dense_void_ratio": 0.51, "prepare_wall_time_s": 10.0,
                                 "cpu_time_s": 9.0}))
        samples.append(p)
    out = tmp_path / "report"
    written = acc.accuracy_report(runs, samples, out, U, D, ["baseline"])
    assert {p.name for p in written} == {"cases.csv", "index.md", "all_cases.png", "series.png",
                                        *(f"knobs_{m}.png" for m in acc.MEASURES)}
    df = pd.read_csv(out / "cases.csv").set_index("case")
    # M_cs of a case is the mean of its two runs' stress ratios
    assert df.loc["rate-100", "M_cs"] == pytest.approx(0.89, rel=1e-3)
    assert df.loc["rate-100", "err_M_cs"] == pytest.approx(100 * (0.89 / 0.80 - 1), rel=1e-3)
    assert df.loc["baseline", "err_p_cs"] == pytest.approx(10.0, rel=1e-3)
    assert df.loc["baseline", "speedup_vs_reference"] == pytest.approx(12.0)
    text = (out / "index.md").read_text()
    assert "| baseline | the smoke defaults | +5.00 % | +10.0 % |" in text
    # the sample shared by three cases (six runs) saved five preparations
    assert "| s1 | 1000 | 1 | baseline, rate-100, reference | 6 | 10.0 | 9.0 | 45 |" in text
    assert "Noise floor (1 seed replicate(s) of the baseline): M_cs 2.50 %" in text
    assert not any(math.isnan(v) for v in df["err_e_cs"])
