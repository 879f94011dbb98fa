"""The N-convergence ladder (demtriax.bench.ladder): its config, its rungs and its summary, on the
committed validation study (results/validation/study.nc, a real study's record)."""

import math
import shutil

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from demtriax.bench import ladder
from demtriax.core.paths import REPO
from demtriax.data.csl import fit_stress_ratio
from demtriax.data.results import read_study
from demtriax.plan import stages, study
from demtriax.plan.config import ConfigError
from demtriax.report.reference import load_reference

LADDER = REPO / "configs" / "validation-ladder.yaml"
VALIDATION_NC = REPO / "results" / "validation" / "study.nc"


def write_ladder(tmp_path, **change):
    raw = yaml.safe_load(LADDER.read_text())
    raw["base"] = str(REPO / "configs" / "validation.yaml")
    raw.update(change)
    path = tmp_path / "ladder.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_the_shipped_ladder_reuses_the_validation_study_at_its_n():
    rungs = ladder.rung_configs(ladder.read_ladder(LADDER))
    assert [r["n"] for r in rungs] == [4200, 6000, 8400]
    base, *others = rungs
    assert base["is_base"] and base["study"] == "validation"
    assert not any(r["is_base"] for r in others)
    assert [r["study"] for r in others] == ["validation-n6000", "validation-n8400"]
    assert base["runs"] == others[0]["runs"] == ["bm-smooth-G2.9e10", "cv-rough-G2.9e10",
                                                  "cv-smooth-G1.46e9", "cv-smooth-G2.9e10"]
    # a rung differs from the base study in its N alone
    cfg = others[0]["cfg"]
    assert cfg["sample"]["n_particles"] == 6000 and cfg["sample"]["replicates"] == 3
    a = stages.shear_settings(cfg, study.run_table(cfg)["cv-smooth-G2.9e10"], 0)
    b = stages.shear_settings(base["cfg"], study.run_table(base["cfg"])["cv-smooth-G2.9e10"], 0)
    assert {k for k in a if a[k] != b[k]} <= {"study", "n_particles", "sample"}


def test_other_replicates_make_the_base_n_a_rung_of_its_own(tmp_path):
    rungs = ladder.rung_configs(ladder.read_ladder(write_ladder(tmp_path, replicates=2)))
    assert not rungs[0]["is_base"] and rungs[0]["study"] == "validation-n4200"


@pytest.mark.parametrize("change, message", [
    ({"n_particles": [6000, 4200]}, "n_particles: .*increasing"),
    ({"n_particles": [4200]}, "n_particles: .*two or more"),
    ({"replicates": 1}, "replicates: 1; give 2 or more"),
    ({"bogus": 1}, "unknown field.*bogus"),
    ({"n_particles": [1000, 4200]}, r"n_particles: the rung N = 1000: sample.n_particles: "
                                    r"1000 particles fill a cell .* less than 4 d_max"),
    ({"runs": {"undrained": {"methods": ["XX"], "contacts": ["smooth"],
                             "shear_moduli": [2.9e10]}}}, "runs.undrained.methods.0: 'XX'"),
])
def test_bad_ladders_name_the_field(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message):
        ladder.rung_configs(ladder.read_ladder(write_ladder(tmp_path, **change)))


def test_a_rung_is_current_only_when_gathered_complete_from_its_config(tmp_path, monkeypatch):
    rung = ladder.rung_configs(ladder.read_ladder(LADDER))[0]
    results = tmp_path / "results" / "validation"
    results.mkdir(parents=True)
    monkeypatch.setattr(ladder, "REPO", tmp_path)
    ok, why = ladder.rung_is_current(rung)
    assert not ok and "does not exist" in why
    shutil.copy(VALIDATION_NC, results / "study.nc")
    with xr.open_dataset(results / "study.nc") as ds:
        ds = ds.load()
    want = ladder.dtx_config.digest(stages.gather_settings(rung["cfg"]))
    for attrs, expected in [({"config_hash": want}, (True, "complete and current")),
                            ({"config_hash": "0" * 16}, (False, "another config")),
                            ({"config_hash": want, "incomplete": "yes"}, (False, "incomplete"))]:
        out = ds.copy()
        out.attrs = {**{k: v for k, v in ds.attrs.items() if k != "incomplete"}, **attrs}
        out.to_netcdf(results / "study.nc")
        ok, why = ladder.rung_is_current(rung)
        assert (ok, expected[1] in why) == (expected[0], True), why


def test_the_summary_of_a_rung_is_the_study_s_own_ensemble(tmp_path):
    rung = ladder.rung_configs(ladder.read_ladder(LADDER))[0]
    ref = load_reference()
    ds = read_study(VALIDATION_NC)
    records = ladder.summarise(ds, 4200, rung["runs"], ref)
    by = {(r["quantity"], r["subject"]): r for r in records}
    ens = pd.read_csv(REPO / "results" / "validation" / "ensemble_summary.csv").set_index("run")
    for run in rung["runs"]:
        for q in ("p_cs", "q_cs"):
            r = by[(q, run)]
            assert r["mean"] == pytest.approx(ens.loc[run, f"{q}_mean"], rel=1e-12)
            assert r["ci_low"] == pytest.approx(ens.loc[run, f"{q}_ci_low"], rel=1e-12)
            assert r["replicates"] == 3
    # a ratio is the mean of the per-replicate ratios of the two runs
    i = {str(r): k for k, r in enumerate(ds["run"].values)}
    p = ds["p_cs"].values
    per = p[i["bm-smooth-G2.9e10"]] / p[i["cv-smooth-G2.9e10"]]
    assert by[("ratio_p_cs", "bm-smooth-G2.9e10/cv-smooth-G2.9e10")]["mean"] == pytest.approx(per.mean(), rel=1e-12)
    assert by[("ratio_p_cs", "bm-smooth-G2.9e10/cv-smooth-G2.9e10")]["paper"] == pytest.approx(41.9 / 95.18, rel=2e-3)
    assert by[("ratio_p_cs", "cv-smooth-G1.46e9/cv-smooth-G2.9e10")]["verdict"] == "not at critical state"
    # M is fitted over the ladder's runs only, once per replicate sample
    sel = [i[r] for r in rung["runs"]]
    per = [fit_stress_ratio(p[sel, k], ds["q_cs"].values[sel, k])["M"] for k in range(3)]
    assert by[("M", "csl")]["mean"] == pytest.approx(np.mean(per))
    assert by[("M", "csl")]["replicates"] == 3
    # the committed record's runs have not reached critical state in every replicate
    assert by[("M", "csl")]["verdict"] == "not at critical state"
    assert math.isclose(by[("M", "csl")]["paper"], 0.72)
    # a rung without one of the ladder's runs is an error that names it
    with pytest.raises(ValueError, match="the rung N = 4200 has no run.*cv-smooth-G9e9"):
        ladder.summarise(ds, 4200, rung["runs"] + ["cv-smooth-G9e9"], ref)


def test_the_report_has_every_rung_and_quantity(tmp_path):
    lad = ladder.read_ladder(LADDER)
    rung = ladder.rung_configs(lad)[0]
    written = ladder.write_report(lad, [rung], tmp_path, load_reference())
    assert {p.name for p in written} == {"ladder.csv", "predictions.csv", "ladder.md", "convergence.png",
                                         "convergence.svg"}
    table = pd.read_csv(tmp_path / "ladder.csv")
    assert set(table["quantity"]) == {"p_cs", "q_cs", "ratio_p_cs", "M"}
    assert len(table) == 4 * 2 + 3 + 1
    assert np.isfinite(table["mean"]).all() and (table["ci_low"] < table["ci_high"]).all()
    md = (tmp_path / "ladder.md").read_text()
    assert "| ratio of p'_cs | BM/CV | 4200 |" in md and "convergence.png" in md


def test_the_change_between_rungs_is_welch_s_interval():
    """stats.difference_ci is Welch's interval of two independent means (scipy's own);
    add_changes takes each record's change from the smallest N."""
    from scipy import stats as sst

    from demtriax.data.stats import difference_ci, mean_ci

    a, b = [100.3, 97.1, 103.6], [94.0, 91.2, 99.1, 95.5]
    d = difference_ci(mean_ci(a), mean_ci(b))
    ref = sst.ttest_ind(b, a, equal_var=False).confidence_interval(0.95)
    assert (d["ci_low"], d["ci_high"]) == pytest.approx((ref.low, ref.high), rel=1e-10)
    assert d["mean"] == pytest.approx(np.mean(b) - np.mean(a))
    assert math.isnan(difference_ci(mean_ci(a), mean_ci([95.0]))["ci_low"])
    recs = [{"quantity": "p_cs", "subject": "x", "n_particles": n, "mean": np.mean(v),
             "se": mean_ci(v)["se"], "replicates": len(v)}
            for n, v in ((6000, b), (4200, a), (8400, [60.0, 61.0, 59.5]))]
    ladder.add_changes(recs)
    by = {r["n_particles"]: r for r in recs}
    assert by[4200]["change_resolved"] is None and by[4200]["change"] == 0.0
    assert by[6000]["change_ci_low"] == pytest.approx(ref.low, rel=1e-10)
    assert by[6000]["change_resolved"] is False and by[8400]["change_resolved"] is True
