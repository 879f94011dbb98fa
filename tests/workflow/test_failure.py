"""A study in which one run fails: the others finish, study.nc lists the failed run as
missing with its cause, and the failed run leaves no output that looks finished."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import xarray as xr
import yaml

from demtriax import env

REPO = Path(__file__).resolve().parents[2]

CONFIG = {
    "study": "failing",
    "seed": 3,
    "material": {"density": 2675, "poisson_ratio": 0.2, "friction_prep": 0.0,
                 "friction_shear": 0.25, "local_damping": 0.2},
    "sample": {"psd_mm": [[0.4, 0], [0.6, 100]], "n_particles": 180,
               "loose_solid_fraction": 0.3},
    "preparation": {"confining_stress": 1.0e5, "shear_modulus": 1.0e8, "max_rate": 200.0,
                    "tolerance": 0.01, "check_every": 1000},
    "shear": {"strain_rate": 20.0, "final_strain": 0.02, "output_strain": 0.001,
              "cs_window": 0.01},
    # p' = 500 MPa on G = 0.1 GPa particles: the overlaps pass 30 % of the radius
    "runs": {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]},
             "drained": {"sigma3": [1.0e5]},
             "constant_p": {"p": [5.0e8]}},
}
FAILING = "constp-p5e8"


def test_one_failed_run_does_not_stop_the_others(tmp_path):
    (tmp_path / "study.yaml").write_text(yaml.safe_dump(CONFIG))
    (tmp_path / "build" / "styles").mkdir(parents=True)
    shutil.copy2(REPO / "build" / "styles" / "triaxstyles.so", tmp_path / "build" / "styles")
    os.utime(tmp_path / "build" / "styles" / "triaxstyles.so")
    cmd = [str(Path(sys.executable).parent / "snakemake"), "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(tmp_path), "--configfile", str(tmp_path / "study.yaml"),
           "--cores", "2", "--keep-going"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env.runtime_env())
    assert proc.returncode != 0
    log = proc.stdout + proc.stderr
    assert "overlap" in log and FAILING in log

    res = tmp_path / "results" / "failing"
    assert (res / "runs" / "cv-smooth-G1e8.nc").exists()
    assert (res / "runs" / "drained-s3_1e5.nc").exists()
    for suffix in (".nc", ".json", ".series.txt"):
        assert not (res / "runs" / f"{FAILING}{suffix}").exists(), suffix
    cause = [ln for ln in (res / "logs" / f"{FAILING}.log").read_text().splitlines()
             if ln.startswith("ERROR")]
    assert len(cause) == 1 and "overlap" in cause[0] and "exceeds the limit of 30%" in cause[0]

    with xr.open_dataset(res / "study.nc") as ds:
        assert sorted(ds.run.values.tolist()) == ["cv-smooth-G1e8", "drained-s3_1e5"]
        assert ds.attrs["missing_runs"] == FAILING
        causes = json.loads(ds.attrs["missing_run_causes"])
        assert "overlap" in causes[FAILING]
