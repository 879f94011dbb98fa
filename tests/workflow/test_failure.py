"""A study in which one run fails: the others finish, study.partial.nc lists the failed
run as missing with its cause, and the failed run leaves no output that looks finished
(no run file, and no study.nc, which would tell Snakemake the study is done)."""
import json

import xarray as xr

import tiny_study as tiny

# p' = 500 MPa on G = 0.1 GPa particles: the overlaps pass the radius (the default limit)
CONFIG = tiny.config("failing", 3, {
    "undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]},
    "drained": {"sigma3": [1.0e5]},
    "constant_p": {"p": [5.0e8]}}, shear={"final_strain": 0.02})
FAILING = "constp-p5e8"


def test_one_failed_run_does_not_stop_the_others(tmp_path):
    tiny.study_dir(tmp_path, CONFIG)
    proc = tiny.snakemake(tmp_path, "--cores", "2", "--keep-going", check=False)
    assert proc.returncode != 0
    log = proc.stdout + proc.stderr
    assert "overlap" in log and FAILING in log

    res = tmp_path / "results" / "failing"
    assert (res / "runs" / "cv-smooth-G1e8" / "r0.nc").exists()
    assert (res / "runs" / "drained-s3_1e5" / "r0.nc").exists()
    for suffix in (".nc", ".json", ".series.txt"):
        assert not (res / "runs" / FAILING / f"r0{suffix}").exists(), suffix
    cause = [ln for ln in (res / "logs" / "r0" / f"{FAILING}.log").read_text().splitlines()
             if ln.startswith("ERROR")]
    assert len(cause) == 1 and "overlap" in cause[0] and "exceeds the limit of 100%" in cause[0]
    assert "with the kinetic energy at" in cause[0]

    assert not (res / "study.nc").exists()
    with xr.open_dataset(res / "study.partial.nc") as ds:
        assert sorted(ds.run.values.tolist()) == ["cv-smooth-G1e8", "drained-s3_1e5"]
        assert ds.attrs["missing_runs"] == f"{FAILING}/r0"
        assert ds.attrs["incomplete"].startswith("yes")
        causes = json.loads(ds.attrs["missing_run_causes"])
        assert "overlap" in causes[f"{FAILING}/r0"]
    # the next invocation runs what is missing (here: fails again on the same run)
    again = tiny.snakemake(tmp_path, "-n", check=False)
    assert FAILING in again.stdout + again.stderr
