"""Two studies with different configs run at the same time in one working directory."""
import copy
import os
import shutil
import subprocess
import sys
from pathlib import Path

import xarray as xr
import yaml

from demtriax import env

REPO = Path(__file__).resolve().parents[2]

BASE = {
    "seed": 9,
    "material": {"density": 2675, "poisson_ratio": 0.2, "friction_prep": 0.0,
                 "friction_shear": 0.25, "local_damping": 0.2},
    "sample": {"psd_mm": [[0.4, 0], [0.6, 100]], "n_particles": 180,
               "loose_solid_fraction": 0.3},
    "preparation": {"confining_stress": 1.0e5, "shear_modulus": 1.0e8, "max_rate": 200.0,
                    "tolerance": 0.01, "check_every": 1000},
    "shear": {"strain_rate": 20.0, "final_strain": 0.015, "output_strain": 0.001,
              "cs_window": 0.005},
}


def test_two_studies_at_once(tmp_path):
    (tmp_path / "build" / "styles").mkdir(parents=True)
    shutil.copy2(REPO / "build" / "styles" / "triaxstyles.so", tmp_path / "build" / "styles")
    # an up-to-date plugin: neither study rebuilds it (two studies that both had to
    # build it would lock each other out, and the second would stop with a LockException)
    os.utime(tmp_path / "build" / "styles" / "triaxstyles.so")
    a = copy.deepcopy(BASE) | {"study": "conc_a",
                               "runs": {"drained": {"sigma3": [1.0e5]}}}
    b = copy.deepcopy(BASE) | {"study": "conc_b", "seed": 10,
                               "runs": {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                                      "shear_moduli": [1.0e8]}}}
    procs = []
    for cfg in (a, b):
        path = tmp_path / f"{cfg['study']}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        cmd = [str(Path(sys.executable).parent / "snakemake"), "--snakefile",
               str(REPO / "Snakefile"), "--directory", str(tmp_path), "--configfile", str(path),
               "--cores", "1"]
        procs.append(subprocess.Popen(cmd, env=env.runtime_env(), stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, text=True))
    outs = [p.communicate(timeout=600)[0] for p in procs]
    for p, out in zip(procs, outs):
        assert p.returncode == 0, out[-3000:]
    with xr.open_dataset(tmp_path / "results" / "conc_a" / "study.nc") as ds:
        assert ds.run.values.tolist() == ["drained-s3_1e5"]
    with xr.open_dataset(tmp_path / "results" / "conc_b" / "study.nc") as ds:
        assert ds.run.values.tolist() == ["cv-smooth-G1e8"]
    assert (tmp_path / "reports" / "conc_a" / "index.html").exists()
    assert (tmp_path / "reports" / "conc_b" / "index.html").exists()
