"""Reliability of runs: a shear job killed with SIGKILL resumes from its last checkpoint,
and the same config and seed give identical results."""
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from demtriax.styles import env

import tiny_study as tiny

RUN = "cv-smooth-G1e8"
TARGET = f"results/resume/runs/{RUN}/r0.nc"

CONFIG = tiny.config(
    "resume", 5, {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]}},
    shear={"strain_rate": 1.0, "output_strain": 0.0005, "checkpoint_strain": 0.003})


def snakemake(work, *args, wait=True):
    if wait:
        return tiny.snakemake(work, "--cores", "1", *args)
    return subprocess.Popen(tiny.snakemake_cmd(work, "--cores", "1", *args), env=env.runtime_env(),
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def new_study(root: Path) -> Path:
    return tiny.study_dir(root, CONFIG)


@pytest.fixture(scope="module")
def unbroken(tmp_path_factory):
    work = new_study(tmp_path_factory.mktemp("resume") / "unbroken")
    snakemake(work, TARGET)
    return work


def test_same_seed_same_sample_and_result(unbroken, tmp_path):
    again = new_study(tmp_path / "again")
    snakemake(again, TARGET)
    for name in ("samples/r0/loose.data", "samples/r0/smooth-G1e8.data",
                 "samples/r0/smooth-G1e8.restart", f"runs/{RUN}/r0.series.txt"):
        a = (unbroken / "results" / "resume" / name).read_bytes()
        b = (again / "results" / "resume" / name).read_bytes()
        assert a == b, name


def test_the_run_log_reports_progress_to_the_final_strain(unbroken):
    """After every output interval: the strain reached, the steps per second and the time
    left for the whole run, in plain words; the thermo columns have plain names."""
    log = (unbroken / "results" / "resume" / "logs" / "r0" / f"{RUN}.log").read_text()
    rows = [line.split() for line in log.splitlines() if line.startswith("PROGRESS ")]
    assert len(rows) >= 50                  # 0.03 / 0.0005 output intervals
    strain = np.array([float(r[2]) for r in rows])
    assert all(r[1] == "axial_strain" and r[3] == "of" and r[5] == "steps_per_s"
               and r[7] == "time_left_s" for r in rows)
    assert np.all(np.diff(strain) > 0) and strain[-1] == pytest.approx(0.03, rel=1e-3)
    assert min(float(r[6]) for r in rows) > 0
    assert int(rows[-1][8]) == 0 and int(rows[0][8]) > 0
    headers = [line.split() for line in log.splitlines() if line.split()[:1] == ["Step"]]
    assert headers and all("axial_strain" in h and "p_eff_Pa" in h and "axial_rate_per_s" in h
                           and not any(w.startswith("f_") for w in h) for h in headers)


def kill_and_resume(work, target, run, prep_json):
    """Start the run, SIGKILL Snakemake, its job and LAMMPS after its first checkpoint,
    then resume it; returns the step it was killed at."""
    snakemake(work, prep_json)
    proc = snakemake(work, target, wait=False)
    workdir = work / Path(target).parent / "r0.work"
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
    assert not (work / target).exists()
    snakemake(work, "--unlock")
    snakemake(work, target, "--rerun-incomplete")
    assert not (workdir).exists()
    return killed_at


def unbroken_and_killed(tmp_path, config, target, run, prep_json) -> dict:
    """The run once unbroken and once killed after a checkpoint and resumed: their
    study folders, by name."""
    runs = {}
    for name in ("unbroken", "killed"):
        work = tiny.study_dir(tmp_path / name, config)
        if name == "unbroken":
            snakemake(work, target)
        else:
            kill_and_resume(work, target, run, prep_json)
        runs[name] = work
    return runs


def assert_same_run(res, ref):
    assert res.attrs["resumed"] == 1 and ref.attrs["resumed"] == 0
    assert res.sizes == ref.sizes
    np.testing.assert_array_equal(res.step.values, ref.step.values)
    # bit for bit on the same rank count: the resumed run takes the same steps
    for name in ("p_eff", "q", "void_ratio", "coordination", "axial_strain"):
        np.testing.assert_array_equal(res[name].values, ref[name].values, err_msg=name)


def test_sigkill_then_resume_matches_unbroken(unbroken, tmp_path):
    work = new_study(tmp_path / "killed")
    killed_at = kill_and_resume(work, TARGET, RUN, "results/resume/samples/r0/smooth-G1e8.json")
    with xr.open_dataset(work / TARGET) as res, xr.open_dataset(unbroken / TARGET) as ref:
        assert_same_run(res, ref)
        assert killed_at < int(res.step.values[-1])


ROLL_RUN = "drained-s3_2e5-mr2e-1"
ROLL_TARGET = f"results/resume-rolling/runs/{ROLL_RUN}/r0.nc"
ROLL_CONFIG = tiny.config(
    "resume-rolling", 5, {"drained": {"sigma3": [2.0e5], "rolling_frictions": [0.2]}},
    shear={"strain_rate": 1.0, "output_strain": 0.0005, "checkpoint_strain": 0.003})


def test_a_rolling_run_consolidates_without_it_and_resumes_bit_for_bit(tmp_path):
    """A drained run with rolling resistance (material.rolling's defaults, mu_roll 0.2):
    consolidated to its own stress without rolling, sheared with it (the pair style's
    words in its log and record), killed after a checkpoint and resumed: the same series
    as the unbroken run, bit for bit (the rolling springs go through the checkpoint)."""
    runs = unbroken_and_killed(tmp_path, ROLL_CONFIG, ROLL_TARGET, ROLL_RUN,
                               "results/resume-rolling/samples/r0/smooth-G1e8.json")
    log = (runs["unbroken"] / "results" / "resume-rolling" / "logs" / "r0"
           / f"{ROLL_RUN}.log").read_text()
    assert "rolling_stiffness kt rolling 1.0 0.0 0.2" in log and "rolling off" in log
    with (xr.open_dataset(runs["killed"] / ROLL_TARGET) as res,
          xr.open_dataset(runs["unbroken"] / ROLL_TARGET) as ref):
        assert_same_run(res, ref)
        assert ref.attrs["rolling_friction"] == 0.2
        assert "rolling 1.0 0.0 0.2" in ref.attrs["contact_law"]


CYC_RUN = "cyc-cv-smooth-G1e8-csr0.3"
CYC_TARGET = f"results/resume-cyclic/runs/{CYC_RUN}/r0.nc"
CYC_CONFIG = tiny.config(
    "resume-cyclic", 5, {"cyclic": {"methods": ["CV"], "contacts": ["smooth"],
                                    "shear_moduli": [1.0e8], "csr": [0.3], "n_max": 3,
                                    "outputs_per_cycle": 20, "double_amplitude_strain": 0.008}})


def test_a_cyclic_run_records_n_l_and_resumes_bit_for_bit(tmp_path):
    """A cyclic CV run (runs.cyclic, triangle, 3 cycles, a checkpoint every cycle): q
    reverses at +-q_cyc, the double-amplitude threshold's N_L is recorded where the series
    first reaches it and r_u's is not (NaN: not reached); killed after a checkpoint and
    resumed, it writes the same series as the unbroken run, bit for bit."""
    runs = unbroken_and_killed(tmp_path, CYC_CONFIG, CYC_TARGET, CYC_RUN,
                               "results/resume-cyclic/samples/r0/smooth-G1e8.json")
    with (xr.open_dataset(runs["killed"] / CYC_TARGET) as res,
          xr.open_dataset(runs["unbroken"] / CYC_TARGET) as ref):
        assert res.attrs["resumed"] == 1 and ref.attrs["resumed"] == 0
        np.testing.assert_array_equal(res.step.values, ref.step.values)
        for name in ("p_eff", "q", "axial_strain", "cycle", "double_amplitude",
                     "pore_pressure_ratio", "mech_coordination"):
            np.testing.assert_array_equal(res[name].values, ref[name].values, err_msg=name)
        q_cyc = 2 * 0.3 * 1.0e5
        assert ref.attrs["q_cyc"] == pytest.approx(q_cyc)
        q, legs = ref["q"].values, ref["legs"].values
        assert legs[-1] >= 6 and np.max(np.abs(q)) < 1.3 * q_cyc
        assert ref.attrs["cycles_end"] == pytest.approx(3.0, abs=0.01)
        da, n = ref["double_amplitude"].values, ref["cycle"].values
        first = int(np.argmax(da >= 0.008))
        assert da[first] >= 0.008 and np.all(da[:first] < 0.008)
        # recorded at the step it was crossed: between the outputs that bracket it
        assert n[first - 1] <= ref.attrs["n_liq_strain"] <= n[first]
        assert ref.attrs["liquefied_ru"] == 0 and np.isnan(ref.attrs["n_liq_ru"])
