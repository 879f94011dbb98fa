"""A shear job killed at its SLURM time limit resumes when the same command is run again.

One tiny run (1 rank, CV smooth, G = 0.1 GPa) sized from this machine's measured speed to
shear for about 200 s, with 108 outputs and 36 checkpoints, goes through `--profile profiles/slurm` with
the shear rule's wall time overridden as a user would (`--set-resources shear:runtime=1`).
SLURM's smallest limit is one minute and slurmctld checks limits on its own 30-s period,
so the job lives 60-90 s; then it gets SIGTERM (and SIGKILL KillWait = 5 s later).

- first invocation: snakemake reports the shear job failed (sacct: TIMEOUT, 1-minute
  limit; the preparation job kept its cost-model limit) and exits non-zero; the run's
  work folder holds a checkpoint after several written, and no output is there; no
  lock is left, so no `--unlock` is needed.
- second invocation: the same command without the override; the job resumes from that
  checkpoint (log: RESUMED at its step; json: resumed = 1) and finishes.
- its series equals, byte for byte, the one of the same run done without interruption
  on the same rank count (run locally, beside the limited job, on the node's other CPU).
"""
import json
import re
import subprocess
import time
from pathlib import Path

import pytest
from test_slurm import sacct, wait_for_accounting  # tests/cluster/, on sys.path by conftest.py

from demtriax.styles import env

import tiny_study as tiny

REPO = tiny.REPO
STUDY = "timelimit"
RUN = "cv-smooth-G1e8"
TARGET = f"results/{STUDY}/runs/{RUN}/r0.nc"
SHEAR_SECONDS = 200      # of shear on one core: the job lives 60-90 s, so it is still
                         # shearing when killed even on a CPU twice as fast as measured
OUTPUTS, CHECKPOINT_EVERY = 108, 3                  # outputs per run; outputs per checkpoint


def config(final_strain: float) -> dict:
    """The tiny CV run to `final_strain`, with 108 outputs and a checkpoint every third."""
    out = float(f"{final_strain / OUTPUTS:.3g}")
    return tiny.config(
        STUDY, 13, {"undrained": {"methods": ["CV"], "contacts": ["smooth"], "shear_moduli": [1.0e8]}},
        shear={"strain_rate": 0.02, "final_strain": out * OUTPUTS, "output_strain": out,
               "checkpoint_strain": out * CHECKPOINT_EVERY, "stop_at_cs": False})


def sized_config(root: Path) -> dict:
    """The run sized in strain from this machine's measured speed on the same run.

    The steps per second of a tiny run differ by more than 4x between the machines seen
    (one finished 1.9 million steps in 72 s, another does 5,700 steps/s), so a run sized in
    steps is either finished before the kill on one or takes ten minutes on the other.  A
    short local run of the same sample (0.3 % of strain) measures the speed; the strain
    scales with the steps at the fixed rate and time step.
    """
    calib = tiny.study_dir(root / "calibration", config(0.003))
    tiny.snakemake(calib, "--cores", "1", TARGET)
    meta = json.loads((calib / "results" / STUDY / "runs" / RUN / "r0.json").read_text())
    steps_per_s = meta["n_steps"] / meta["wall_time_s"]
    strain = 0.003 * steps_per_s * SHEAR_SECONDS / meta["n_steps"]
    print(f"\ntime limit test: {steps_per_s:.0f} steps/s measured, run sized to {strain:.4f} strain")
    return config(strain)


LIMIT = ("--set-resources", "shear:runtime=1")       # minutes: SLURM's smallest


def profile_cmd(work: Path, *extra: str) -> list[str]:
    """The user's command (profiles/slurm) with the fast polling of the cluster tests."""
    # the target before the options that take a list (--configfile, --set-resources)
    return tiny.snakemake_cmd(
        work, "--profile", str(REPO / "profiles" / "slurm"), TARGET,
        "--slurm-init-seconds-before-status-checks", "1", "--seconds-between-status-checks", "1",
        "--latency-wait", "5", *extra)


def run_logged(cmd: list[str], out: Path, env_: dict, timeout: float = 600) -> tuple[int, str, float]:
    """(exit code, output, wall time [s]) of `cmd`, its output also kept in `out`."""
    t0 = time.monotonic()
    with open(out, "w") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, text=True, env=env_)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise
    return code, out.read_text(), time.monotonic() - t0


def submitted(output: str) -> dict[str, str]:
    """rule -> SLURM job id, from snakemake's submission lines."""
    return {rule: jobid for jobid, rule in re.findall(
        r"has been submitted with SLURM jobid (\d+) \(log: \S*/rule_(\w+)/", output)}


def accounting(cluster, jobs: list[str]) -> list[dict]:
    """sacct rows of `jobs` with their state and time limit, once slurmdbd has them final."""
    wait_for_accounting(cluster, jobs, done=("COMPLETED", "TIMEOUT", "FAILED"))
    return sacct(cluster, jobs, "JobID,State,Timelimit,Elapsed")


@pytest.fixture(scope="module")
def timelimit(slurm, tmp_path_factory):
    root = tmp_path_factory.mktemp("timelimit")
    cfg = sized_config(root)
    work = tiny.study_dir(root / "slurm", cfg)
    ref = tiny.study_dir(root / "unbroken", cfg)
    res = work / "results" / STUDY
    t_start = time.monotonic()
    # the unbroken reference, locally on 1 rank, on the CPU the SLURM job leaves free
    with open(root / "unbroken.out", "w") as ref_out:
        reference = subprocess.Popen(tiny.snakemake_cmd(ref, "--cores", "1", TARGET),
                                     stdout=ref_out, stderr=subprocess.STDOUT, env=env.runtime_env())
    try:
        code1, out1, wall1 = run_logged(profile_cmd(work, *LIMIT), root / "first.out",
                                        slurm.env(env.runtime_env()))
        workdir = res / "runs" / RUN / "r0.work"
        after_kill = {
            "files": sorted(p.name for p in workdir.iterdir()) if workdir.is_dir() else [],
            "outputs": (sorted(p.name for p in (res / "runs" / RUN).iterdir() if p.is_file())
                        if (res / "runs" / RUN).is_dir() else []),
            "log": (res / "logs" / "r0" / f"{RUN}.log").read_text(errors="replace"),
            "series": (workdir / "series.txt").read_text() if (workdir / "series.txt").exists() else "",
            "locks": sorted(p.name for p in (work / ".snakemake" / "locks").glob("*")),
            "incomplete": sorted(p.name for p in (work / ".snakemake" / "incomplete").glob("*")),
        }
        # the same command, without the override: the cost model's wall time applies
        code2, out2, wall2 = run_logged(profile_cmd(work), root / "second.out",
                                        slurm.env(env.runtime_env()))
        ref_code = reference.wait(timeout=600)
    finally:
        if reference.poll() is None:
            reference.kill()
            reference.wait()
    total = time.monotonic() - t_start
    print(f"\ntime limit test: first invocation {wall1:.0f} s, second {wall2:.0f} s, "
          f"whole {total:.0f} s")
    return {"work": work, "res": res, "ref": ref / "results" / STUDY, "ref_code": ref_code,
            "ref_out": (root / "unbroken.out").read_text(),
            "first": (code1, out1, wall1), "second": (code2, out2, wall2),
            "after_kill": after_kill}


def test_first_invocation_stops_at_the_time_limit(slurm, timelimit):
    code, out, _ = timelimit["first"]
    assert code != 0, out[-4000:]
    jobs = submitted(out)
    assert set(jobs) == {"prepare", "shear"}, out[-4000:]
    assert "Error in rule shear" in out, out[-4000:]
    assert f"SLURM-job '{jobs['shear']}' failed, SLURM status is: 'TIMEOUT'" in out, out[-4000:]
    rows = {r["JobID"]: r for r in accounting(slurm, list(jobs.values()))}
    shear, prep = rows[jobs["shear"]], rows[jobs["prepare"]]
    assert shear["State"] == "TIMEOUT", rows
    assert shear["Timelimit"] == "00:01:00", rows          # from --set-resources shear:runtime=1
    assert shear["Elapsed"] >= "00:01:00", rows
    assert prep["State"] == "COMPLETED", rows
    assert prep["Timelimit"] != "00:01:00", rows            # the override is the shear rule's only


def test_killed_run_left_a_checkpoint_and_no_outputs(timelimit):
    after = timelimit["after_kill"]
    ckpts = [f for f in after["files"] if re.fullmatch(r"ckpt\.\d+\.restart", f)]
    assert ckpts and "series.txt" in after["files"], after["files"]
    # several checkpoints were written before the kill (each one replaces the one before)
    assert after["log"].count("System init for write_restart") >= 3, after["log"][-3000:]
    assert not re.search(r"^SHEARED ", after["log"], re.M)     # killed, not finished
    # nothing that looks finished: outputs appear only by rename at the end
    assert not [f for f in after["outputs"] if f.startswith("r0")], after["outputs"]
    # every series row is whole (fix print flushes each line; SIGTERM cannot split one)
    rows = [ln.split() for ln in after["series"].splitlines() if ln and not ln.startswith("#")]
    assert len(rows) > 10 and len({len(r) for r in rows}) == 1
    # snakemake itself ended normally: no lock, no incomplete marker (no --unlock, and
    # --rerun-incomplete, which the profile sets anyway, is not what reruns the job)
    assert after["locks"] == [] and after["incomplete"] == [], after


def test_same_command_resumes_and_matches_the_unbroken_run(slurm, timelimit):
    code, out, _ = timelimit["second"]
    assert code == 0, out[-6000:]
    jobs = submitted(out)
    assert set(jobs) == {"shear"}, out[-4000:]             # the sample was kept
    rows = accounting(slurm, [jobs["shear"]])
    assert rows[0]["State"] == "COMPLETED" and rows[0]["Timelimit"] != "00:01:00", rows
    res = timelimit["res"]
    ckpt = next(f for f in timelimit["after_kill"]["files"] if re.fullmatch(r"ckpt\.\d+\.restart", f))
    step = int(ckpt.split(".")[1])
    log = (res / "logs" / "r0" / f"{RUN}.log").read_text()
    assert re.search(rf"^RESUMED from \S*/{re.escape(ckpt)} at step {step}$", log, re.M), \
        (ckpt, [ln for ln in log.splitlines() if "RESUMED" in ln or ln.startswith("ERROR")])
    meta = json.loads((res / "runs" / RUN / "r0.json").read_text())
    assert meta["resumed"] == 1 and meta["ranks"] == 1, meta
    assert not (res / "runs" / RUN / "r0.work").exists()
    # the unbroken run, on the same rank count: same sample, same series, byte for byte
    ref = timelimit["ref"]
    assert timelimit["ref_code"] == 0, timelimit["ref_out"][-4000:]
    assert json.loads((ref / "runs" / RUN / "r0.json").read_text())["resumed"] == 0
    prep = "samples/r0/smooth-G1e8.restart"
    assert (res / prep).read_bytes() == (ref / prep).read_bytes()
    series = (res / "runs" / RUN / "r0.series.txt").read_bytes()
    assert series == (ref / "runs" / RUN / "r0.series.txt").read_bytes()
    assert series.count(b"\n") > OUTPUTS // 2                # more than half the run's outputs
    assert meta["n_steps"] > step
