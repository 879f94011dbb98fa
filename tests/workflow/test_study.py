"""A tiny study of two replicates run end to end through snakemake: samples,
preparations, fan-out, gather, report."""
import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import tiny_study as tiny

TINY = tiny.config("tiny", 11, {
    "undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8, 5.0e7]},
    "drained": {"sigma3": [1.0e5]},
    "constant_p": {"p": [1.5e5]}}, sample={"replicates": 2})
RUN_IDS = ["cv-smooth-G1e8", "cv-smooth-G5e7", "drained-s3_1e5", "constp-p1.5e5"]
CONTRACT = ["p_eff", "q", "excess_pore_pressure", "void_ratio", "vol_strain", "shear_strain",
            "coordination", "mech_coordination", "fabric_dev", "overlap_mean", "overlap_max",
            "n_particles", "inertial_number", "p_cs", "q_cs", "M_cs", "e_cs", "cs_reached",
            "wall_time_s", "n_steps", "timestep_s"]


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    work = tiny.study_dir(tmp_path_factory.mktemp("study"), TINY)
    tiny.snakemake(work, "--cores", "2")
    return work


def test_study_nc_follows_the_contract(tiny_study):
    with xr.open_dataset(tiny_study / "results" / "tiny" / "study.nc") as ds:
        assert sorted(ds.run.values.tolist()) == sorted(RUN_IDS)
        for name in CONTRACT:
            assert name in ds, name
            assert "units" in ds[name].attrs, name
        for coord in ("stress_path", "contact", "shear_modulus", "confining_stress", "crushing"):
            assert coord in ds.coords
        for attr in ("package_version", "lammps_version", "git_commit", "config_hash"):
            assert ds.attrs.get(attr), attr
        # two replicates: their own samples (seed, seed + 1), a mean with an interval
        assert list(ds.replicate.values) == [0, 1] and list(ds.seed.values) == [11, 12]
        assert ds.p_cs.dims == ("run", "replicate") and np.isfinite(ds.p_cs).all()
        assert (ds.p_cs_n == 2).all() and (ds.p_cs_ci_low < ds.p_cs_mean).all()
        # a pair of runs that differ in G only
        assert "cv-smooth-G5e7/cv-smooth-G1e8" in ds.pair.values
        # the start state: the undrained and the drained run at the preparation's stress start
        # from the same prepared state; the constant-p' run consolidates to its own
        for k in (0, 1):
            e0 = ds.e0.sel(replicate=k)
            assert float(e0.sel(run="cv-smooth-G1e8")) == float(e0.sel(run="drained-s3_1e5"))
            steps = ds.consolidation_steps.sel(replicate=k)
            assert int(steps.sel(run="constp-p1.5e5")) > int(steps.sel(run="cv-smooth-G1e8")) > 0
        assert float(ds.e0.sel(run="cv-smooth-G1e8", replicate=0)) != \
            float(ds.e0.sel(run="cv-smooth-G1e8", replicate=1))
        cv = ds.sel(run="cv-smooth-G1e8", replicate=0)
        assert float(cv.vol_strain.max()) < 1e-9                      # constant volume
        assert float(cv.excess_pore_pressure.dropna("axial_strain")[-1]) != 0.0
        dr = ds.sel(run="drained-s3_1e5")
        assert float(dr.excess_pore_pressure.max()) == 0.0
        assert float(ds.sel(run="cv-smooth-G1e8").q.max()) > float(ds.sel(run="cv-smooth-G5e7").q.max())
    # the preparation's record beside its state: the same e0
    prep = json.loads((tiny_study / "results" / "tiny" / "samples" / "r1" /
                       "smooth-G1e8.json").read_text())
    with xr.open_dataset(tiny_study / "results" / "tiny" / "runs" / "cv-smooth-G1e8" /
                         "r1.nc") as run:
        assert run.attrs["e0"] == prep["e0"] and run.attrs["replicate"] == 1
        assert run.attrs["Z0"] == prep["Z0"] and run.attrs["seed"] == 12


def test_cs_summary_and_report(tiny_study):
    cs = pd.read_csv(tiny_study / "results" / "tiny" / "cs_summary.csv")
    assert sorted(cs.run) == sorted(RUN_IDS * 2)
    assert (cs.p_cs > 0).all() and set(cs.replicate) == {0, 1}
    assert {"e0", "Z0", "consolidation_steps"} <= set(cs.columns)
    ens = pd.read_csv(tiny_study / "results" / "tiny" / "ensemble_summary.csv")
    assert sorted(ens.run) == sorted(RUN_IDS) and (ens.p_cs_n == 2).all()
    report = tiny_study / "reports" / "tiny"
    assert (report / "index.html").exists()
    assert len(list(report.glob("*.png"))) >= 3


def test_rerun_is_a_no_op(tiny_study):
    out = tiny.snakemake(tiny_study, "-n")
    assert "Nothing to be done" in out.stdout + out.stderr
