"""Stopping at critical state: a run ends at the first segment end where the critical-state
test of demtriax.data.critical_state (no resolved trend of p' and q in the final window) passes,
and not before; and where it stopped, p' and q no longer move by more than the tolerance."""
import json

import pandas as pd
import pytest
import xarray as xr

from demtriax.data import series
from demtriax.data.critical_state import InsufficientDataError, critical_state

import tiny_study as tiny

RUN = "cv-smooth-G1e8"
# 180 particles are noisy: a 5 % window and 15 % per 1 % of strain, so that the run stops
# well before 30 % on any machine (measured: at 11 %, with 20 checks left), while the first
# checks, on the steep start, cannot pass
SHEAR = {"strain_rate": 20.0, "final_strain": 0.30, "output_strain": 0.002, "cs_window": 0.05,
         "checkpoint_strain": 0.01, "stop_at_cs": True, "cs_min_strain": 0.05,
         "cs_rate_tol": 0.15, "cs_e_tol": 0.01}
CONFIG = tiny.config(
    "stopcs", 5, {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]}},
    shear=SHEAR)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    work = tiny.study_dir(tmp_path_factory.mktemp("stopcs"), CONFIG)
    tiny.snakemake(work, "--cores", "1", "results/stopcs/study.nc")
    return work / "results" / "stopcs"


def _cs(df):
    return critical_state(df["axial_strain"], df["p_eff"], df["q"], df["void_ratio"],
                          window=SHEAR["cs_window"], rate_tol=SHEAR["cs_rate_tol"],
                          e_tol=SHEAR["cs_e_tol"])


def _reached(df) -> bool:
    """As the run's check: a series shorter than the window has not reached it."""
    try:
        return _cs(df)["cs_reached"]
    except InsufficientDataError:
        return False


def test_run_stops_at_the_first_check_that_passes(study):
    meta = json.loads((study / "runs" / RUN / "r0.json").read_text())
    assert meta["stop_at_cs"] == 1 and meta["stopped_at_cs"] == 1
    assert meta["n_steps"] < meta["n_steps_planned"]
    assert SHEAR["cs_min_strain"] <= meta["strain_end"] < SHEAR["final_strain"]
    df = pd.DataFrame(series.read(study / "runs" / RUN / "r0.series.txt"))
    assert int(df["step"].iloc[-1]) == meta["n_steps"]
    assert df["axial_strain"].iloc[-1] == pytest.approx(meta["strain_end"], rel=1e-5)
    # the same test, applied afterwards to the whole series, agrees that it is reached ...
    cs = _cs(df)
    assert cs["cs_reached"] is True
    # where it stopped, the whole 95 % interval of each trend is within the tolerance
    for key in ("p", "q"):
        assert abs(cs[f"{key}_trend"]) <= cs[f"{key}_trend_bound"] <= SHEAR["cs_rate_tol"]
    # ... and at the checkpoint before the stop (beyond the minimum strain) it was not:
    # a checkpoint every whole number of outputs (demtriax.run.runner.shear_variables)
    per_checkpoint = round(SHEAR["checkpoint_strain"] / SHEAR["output_strain"])
    assert (len(df) - 1) % per_checkpoint == 0
    earlier = df.iloc[:len(df) - per_checkpoint]
    assert earlier["axial_strain"].iloc[-1] >= SHEAR["cs_min_strain"] * (1 - 1e-6)
    assert _reached(earlier) is False


def test_study_records_where_runs_stopped(study):
    ds = xr.open_dataset(study / "study.nc").sel(replicate=0)
    assert int(ds["stopped_at_cs"].sel(run=RUN)) == 1
    assert int(ds["cs_reached"].sel(run=RUN)) == 1
    assert float(ds["strain_end"].sel(run=RUN)) < SHEAR["final_strain"]
    assert float(ds["cpu_time_s"].sel(run=RUN)) > 0
    assert float(ds["cs_p_trend_bound"].sel(run=RUN)) <= SHEAR["cs_rate_tol"]


def test_cs_min_strain_beyond_final_strain_is_rejected():
    from demtriax.plan import study

    bad = tiny.config("x", 1, CONFIG["runs"], shear={**SHEAR, "cs_min_strain": 0.4})
    with pytest.raises(study.ConfigError, match="shear.cs_min_strain"):
        study.load_config(bad)


def test_crushing_run_must_reach_its_last_grading_stage():
    from demtriax.plan import study

    runs = {**CONFIG["runs"], "crushing": {"method": "CV", "contact": "smooth",
                                           "shear_modulus": 1.0e8}}
    bad = tiny.config("x", 1, runs, shear=SHEAR)          # cs_min_strain 0.05 < 0.15
    with pytest.raises(study.ConfigError, match="crushing.psd_strains"):
        study.load_config(bad)
    study.load_config(tiny.config("x", 1, runs, shear={**SHEAR, "cs_min_strain": 0.15}))
