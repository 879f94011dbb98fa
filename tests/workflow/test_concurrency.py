"""Two studies with different configs start at the same moment in one fresh working directory,
with an empty plugin cache: both need the plugin, it is compiled once, both finish."""
import subprocess

import xarray as xr
import yaml

from demtriax.styles import build as styles
from demtriax.styles import env

import tiny_study as tiny


def test_two_studies_at_once(tmp_path):
    work, cache = tmp_path / "work", tmp_path / "plugin-cache"
    work.mkdir()
    shear = {"final_strain": 0.015, "cs_window": 0.005}
    a = tiny.config("conc_a", 9, {"drained": {"sigma3": [1.0e5]}}, shear=shear)
    b = tiny.config("conc_b", 10, {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                                 "shear_moduli": [1.0e8]}}, shear=shear)
    e = env.runtime_env()
    e[styles.CACHE_ENV] = str(cache)         # empty: each study's build_styles needs a compile
    paths = []
    for cfg in (a, b):
        paths.append(work / f"{cfg['study']}.yaml")
        paths[-1].write_text(yaml.safe_dump(cfg))
    procs = [subprocess.Popen(tiny.snakemake_cmd(work, "--cores", "1", config_file=path), env=e,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for path in paths]
    outs = [p.communicate(timeout=900)[0] for p in procs]
    for p, out in zip(procs, outs):
        assert p.returncode == 0, out[-3000:]
    with xr.open_dataset(work / "results" / "conc_a" / "study.nc") as ds:
        assert ds.run.values.tolist() == ["drained-s3_1e5"]
    with xr.open_dataset(work / "results" / "conc_b" / "study.nc") as ds:
        assert ds.run.values.tolist() == ["cv-smooth-G1e8"]
    assert (work / "reports" / "conc_a" / "index.html").exists()
    assert (work / "reports" / "conc_b" / "index.html").exists()

    # the plugin was compiled once, into the cache, and each study has its own copy of it
    logs = [(work / "results" / s / "logs" / "build_styles.log").read_text()
            for s in ("conc_a", "conc_b")]
    assert sum("compiled plugin" in log for log in logs) == 1, logs
    [cached] = sorted(cache.glob("*/triaxstyles.so"))
    assert not list(cache.glob(".*")), "a build folder was left behind"
    for s in ("conc_a", "conc_b"):
        assert (work / "results" / s / "plugin" / "triaxstyles.so").read_bytes() == \
            cached.read_bytes()
    assert not (work / "build").exists()     # nothing in Snakemake's working directory
