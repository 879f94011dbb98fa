"""A tiny study run end to end through snakemake: sample, prepare, fan-out, gather, report."""
import pandas as pd
import pytest
import xarray as xr

import tiny_study as tiny

TINY = tiny.config("tiny", 11, {
    "undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8, 5.0e7]},
    "drained": {"sigma3": [1.0e5]},
    "constant_p": {"p": [1.5e5]}})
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
        for coord in ("method", "contact", "shear_modulus", "confining_stress", "crushing"):
            assert coord in ds.coords
        for attr in ("package_version", "lammps_version", "git_commit", "config_hash"):
            assert ds.attrs.get(attr), attr
        cv = ds.sel(run="cv-smooth-G1e8")
        assert float(cv.vol_strain.max()) < 1e-9                      # constant volume
        assert float(cv.excess_pore_pressure.dropna("axial_strain")[-1]) != 0.0
        dr = ds.sel(run="drained-s3_1e5")
        assert float(dr.excess_pore_pressure.max()) == 0.0
        assert float(ds.sel(run="cv-smooth-G1e8").q.max()) > float(ds.sel(run="cv-smooth-G5e7").q.max())


def test_cs_summary_and_report(tiny_study):
    cs = pd.read_csv(tiny_study / "results" / "tiny" / "cs_summary.csv")
    assert sorted(cs.run) == sorted(RUN_IDS)
    assert (cs.p_cs > 0).all()
    report = tiny_study / "reports" / "tiny"
    assert (report / "index.html").exists()
    assert len(list(report.glob("*.png"))) >= 3


def test_rerun_is_a_no_op(tiny_study):
    out = tiny.snakemake(tiny_study, "-n")
    assert "Nothing to be done" in out.stdout + out.stderr
