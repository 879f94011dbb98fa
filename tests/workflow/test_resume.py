"""Reliability of runs: a shear job killed with SIGKILL resumes from its last checkpoint,
and the same config and seed give identical results."""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from demtriax import env

REPO = Path(__file__).resolve().parents[2]
PLUGIN = REPO / "build" / "styles" / "triaxstyles.so"
RUN = "cv-smooth-G1e8"

CONFIG = {
    "study": "resume",
    "seed": 5,
    "material": {"density": 2675, "poisson_ratio": 0.2, "friction_prep": 0.0,
                 "friction_shear": 0.25, "local_damping": 0.2},
    "sample": {"psd_mm": [[0.4, 0], [0.6, 100]], "n_particles": 180,
               "loose_solid_fraction": 0.3},
    "preparation": {"confining_stress": 1.0e5, "shear_modulus": 1.0e8, "max_rate": 200.0,
                    "tolerance": 0.01, "check_every": 1000},
    "shear": {"strain_rate": 1.0, "final_strain": 0.03, "output_strain": 0.0005,
              "checkpoint_strain": 0.003, "cs_window": 0.01},
    "runs": {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]}},
}


def snakemake(work, *args, wait=True):
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(work), "--configfile", str(work / "study.yaml"), "--cores", "1",
           *args]
    if not wait:
        return subprocess.Popen(cmd, env=env.runtime_env(), start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env.runtime_env())
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def new_study(root: Path) -> Path:
    root.mkdir(parents=True)
    (root / "study.yaml").write_text(yaml.safe_dump(CONFIG))
    (root / "build" / "styles").mkdir(parents=True)
    shutil.copy2(PLUGIN, root / "build" / "styles" / "triaxstyles.so")
    os.utime(root / "build" / "styles" / "triaxstyles.so")
    return root


@pytest.fixture(scope="module")
def unbroken(tmp_path_factory):
    work = new_study(tmp_path_factory.mktemp("resume") / "unbroken")
    snakemake(work, f"results/resume/runs/{RUN}.nc")
    return work


def test_same_seed_same_sample_and_result(unbroken, tmp_path):
    again = new_study(tmp_path / "again")
    snakemake(again, f"results/resume/runs/{RUN}.nc")
    for name in ("sample/loose.data", "sample/dense.data", f"runs/{RUN}.series.txt"):
        a = (unbroken / "results" / "resume" / name).read_bytes()
        b = (again / "results" / "resume" / name).read_bytes()
        assert a == b, name


def test_sigkill_then_resume_matches_unbroken(unbroken, tmp_path):
    work = new_study(tmp_path / "killed")
    snakemake(work, "results/resume/sample/dense.json")
    proc = snakemake(work, f"results/resume/runs/{RUN}.nc", wait=False)
    workdir = work / "results" / "resume" / "runs" / f"{RUN}.work"
    deadline = time.time() + 120
    killed_at = None
    while time.time() < deadline and proc.poll() is None:
        steps = [int(f.name.split(".")[1]) for f in workdir.glob("ckpt.*.restart")]
        if steps and max(steps) > 0:          # killed after the first segment
            killed_at = max(steps)
            os.killpg(proc.pid, signal.SIGKILL)       # snakemake, its job and LAMMPS
            break
        time.sleep(0.02)
    proc.wait()
    assert killed_at is not None, "the run finished or stalled before a checkpoint was seen"
    assert not (work / "results" / "resume" / "runs" / f"{RUN}.nc").exists()
    snakemake(work, "--unlock")
    snakemake(work, f"results/resume/runs/{RUN}.nc", "--rerun-incomplete")
    out = work / "results" / "resume" / "runs"
    with xr.open_dataset(out / f"{RUN}.nc") as res, \
            xr.open_dataset(unbroken / "results" / "resume" / "runs" / f"{RUN}.nc") as ref:
        assert res.attrs["resumed"] == 1 and ref.attrs["resumed"] == 0
        assert res.sizes == ref.sizes
        np.testing.assert_array_equal(res.step.values, ref.step.values)
        # bit for bit on the same rank count: the resumed run takes the same steps
        for name in ("p_eff", "q", "void_ratio", "coordination", "axial_strain"):
            np.testing.assert_array_equal(res[name].values, ref[name].values, err_msg=name)
    assert killed_at < int(res.step.values[-1])
    assert not (out / f"{RUN}.work").exists()
