"""A tiny study run end to end through snakemake: sample, prepare, fan-out, gather, report."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import xarray as xr
import yaml

from demtriax import env

REPO = Path(__file__).resolve().parents[2]
PLUGIN = REPO / "build" / "styles" / "triaxstyles.so"

TINY = {
    "study": "tiny",
    "seed": 11,
    "material": {"density": 2675, "poisson_ratio": 0.2, "friction_prep": 0.0,
                 "friction_shear": 0.25, "local_damping": 0.2},
    "sample": {"psd_mm": [[0.4, 0], [0.6, 100]], "n_particles": 180,
               "loose_solid_fraction": 0.3},
    "preparation": {"confining_stress": 1.0e5, "shear_modulus": 1.0e8, "max_rate": 200.0,
                    "tolerance": 0.01, "check_every": 1000},
    "shear": {"strain_rate": 20.0, "final_strain": 0.03, "output_strain": 0.001,
              "cs_window": 0.01},
    "runs": {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                           "shear_moduli": [1.0e8, 5.0e7]},
             "drained": {"sigma3": [1.0e5]},
             "constant_p": {"p": [1.5e5]}},
}
RUN_IDS = ["cv-smooth-G1e8", "cv-smooth-G5e7", "drained-s3_1e5", "constp-p1.5e5"]
CONTRACT = ["p_eff", "q", "excess_pore_pressure", "void_ratio", "vol_strain", "shear_strain",
            "coordination", "mech_coordination", "fabric_dev", "overlap_mean", "overlap_max",
            "n_particles", "inertial_number", "p_cs", "q_cs", "M_cs", "e_cs", "cs_reached",
            "wall_time_s", "n_steps", "timestep_s"]


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    work = tmp_path_factory.mktemp("study")
    cfg = work / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY))
    # reuse the plugin built for this checkout instead of compiling it again
    (work / "build" / "styles").mkdir(parents=True)
    shutil.copy2(PLUGIN, work / "build" / "styles" / "triaxstyles.so")
    os.utime(work / "build" / "styles" / "triaxstyles.so")
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(work), "--configfile", str(cfg), "--cores", "2"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env.runtime_env())
    assert proc.returncode == 0, proc.stderr[-4000:]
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
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(tiny_study), "--configfile", str(tiny_study / "tiny.yaml"), "-n"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env.runtime_env())
    assert out.returncode == 0
    assert "Nothing to be done" in out.stdout + out.stderr
