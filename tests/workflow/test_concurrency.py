"""Two studies with different configs run at the same time in one working directory."""
import subprocess

import xarray as xr
import yaml

import tiny_study as tiny
from demtriax import env


def test_two_studies_at_once(tmp_path):
    # the plugin is up to date (study_dir), so neither study rebuilds it: two studies
    # that both had to build it would lock each other out (a LockException for the second)
    shear = {"final_strain": 0.015, "cs_window": 0.005}
    a = tiny.config("conc_a", 9, {"drained": {"sigma3": [1.0e5]}}, shear=shear)
    b = tiny.config("conc_b", 10, {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                                 "shear_moduli": [1.0e8]}}, shear=shear)
    tiny.study_dir(tmp_path, a)
    procs = []
    for cfg in (a, b):
        path = tmp_path / f"{cfg['study']}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        procs.append(subprocess.Popen(tiny.snakemake_cmd(tmp_path, "--cores", "1", config_file=path),
                                      env=env.runtime_env(), stdout=subprocess.PIPE,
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
