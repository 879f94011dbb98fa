"""Tiny studies through `--profile profiles/slurm` on a real single-node SLURM (conftest.py).

- `two_ranks`: every LAMMPS job on 2 MPI ranks (ranks started by srun inside the job).
  The jobs are submitted with the partition from the command line and the account from
  the config, tracked with sacct, and finish; the study is gathered.
- `failing`: the preparation gets an impossible step budget, so LAMMPS stops with an
  error; tracked with squeue (the accounting-off status command), the job is reported
  failed and snakemake exits non-zero.
"""
import json
import re
import subprocess
import time
from pathlib import Path

import pytest
import slurm_cluster  # tests/cluster/, put on sys.path by conftest.py
import xarray as xr

from demtriax.styles import env

import tiny_study as tiny

REPO = tiny.REPO

TINY = tiny.config("tiny", 11, {}, shear={"final_strain": 0.02})
TWO_RANKS = {**TINY, "study": "two_ranks", "lammps": {"ranks": 2},
             "slurm": {"account": "demtriax"},
             "runs": {"undrained": {"methods": ["CV"], "contacts": ["smooth"],
                                    "shear_moduli": [1.0e8]},
                      "drained": {"sigma3": [1.0e5]}}}
TWO_RANK_RUNS = ["cv-smooth-G1e8", "drained-s3_1e5"]
FAILING = {**TINY, "study": "failing",
           "preparation": {**TINY["preparation"], "max_steps": 1000},
           "runs": {"drained": {"sigma3": [1.0e5]}}}


def start_study(cluster, work: Path, cfg: dict, *extra: str):
    """Start the study `cfg` through the SLURM profile in `work` (the built plugin copied there)."""
    tiny.study_dir(work, cfg)
    cmd = tiny.snakemake_cmd(
           work, "--profile", str(REPO / "profiles" / "slurm"),
           # tiny jobs: poll often instead of the plugin's 40 s first wait
           "--slurm-init-seconds-before-status-checks", "1",
           "--seconds-between-status-checks", "1",
           "--latency-wait", "5", "--slurm-keep-successful-logs", *extra)
    out = open(work / "snakemake.out", "w")
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, text=True,
                            env=cluster.env(env.runtime_env()))
    out.close()
    return work, proc, time.monotonic()


def finish_study(started, timeout: float = 600) -> tuple[Path, int, str, float]:
    """(work dir, exit code, snakemake's output, wall time [s]) once the study has ended."""
    work, proc, t0 = started
    try:
        code = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise
    return work, code, (work / "snakemake.out").read_text(), time.monotonic() - t0


def submitted_jobs(output: str) -> list[str]:
    return re.findall(r"has been submitted with SLURM jobid (\d+)", output)


def sacct(cluster, jobs: list[str], fields: str, steps: bool = False) -> list[dict]:
    """sacct rows (as dicts) of `jobs`: the jobs alone, or with their steps."""
    out = cluster.client("sacct", "-P", "-n", *([] if steps else ["-X"]), "-j", ",".join(jobs),
                         f"--format={fields}")
    names = fields.split(",")
    return [dict(zip(names, line.split("|"))) for line in out.splitlines() if line.strip()]


def wait_for_accounting(cluster, jobs, done=("COMPLETED", "FAILED"), timeout=30.0) -> list[dict]:
    """sacct rows once slurmdbd has every job's final state (it lags the controller a little)."""
    t0 = time.monotonic()
    while True:
        rows = sacct(cluster, jobs, "JobID,JobName,State,Partition,Account,AllocCPUS,ExitCode")
        if len(rows) == len(jobs) and all(r["State"].split()[0] in done for r in rows):
            return rows
        if time.monotonic() - t0 > timeout:
            return rows
        time.sleep(0.5)


@pytest.fixture(scope="module")
def studies(slurm, tmp_path_factory):
    """Both studies, submitted side by side to the one 2-CPU node."""
    two = start_study(slurm, tmp_path_factory.mktemp("two_ranks"), TWO_RANKS,
                      "--default-resources", f"slurm_partition={slurm_cluster.PARTITION}")
    failing = start_study(slurm, tmp_path_factory.mktemp("failing"), FAILING,
                          "--slurm-status-command", "squeue")
    try:
        return {"two_ranks": finish_study(two), "failing": finish_study(failing)}
    finally:
        for _, proc, _ in (two, failing):
            if proc.poll() is None:
                proc.kill()
                proc.wait()


@pytest.fixture(scope="module")
def two_ranks(studies):
    return studies["two_ranks"]


@pytest.fixture(scope="module")
def failing(studies):
    return studies["failing"]


def test_two_rank_study_completes_through_slurm(slurm, two_ranks):
    work, code, out, _ = two_ranks
    assert code == 0, out[-6000:]
    jobs = submitted_jobs(out)
    # prepare and one job per run went through sbatch; the cheap steps ran locally
    assert len(jobs) == 1 + len(TWO_RANK_RUNS), out[-4000:]
    rows = wait_for_accounting(slurm, jobs)
    assert [r["State"] for r in rows] == ["COMPLETED"] * len(jobs), rows
    for r in rows:
        assert r["Partition"] == slurm_cluster.PARTITION, r         # from --default-resources
        assert r["Account"] == slurm_cluster.ACCOUNT, r        # from the config's slurm.account
        assert r["AllocCPUS"] == "2", r              # tasks=2 x cpus_per_task=1
    with xr.open_dataset(work / "results" / "two_ranks" / "study.nc") as ds:
        assert sorted(ds.run.values.tolist()) == sorted(TWO_RANK_RUNS)
        assert float(ds.sel(run="cv-smooth-G1e8").q.max()) > 0


def test_lammps_ran_as_one_two_rank_mpi_job_step(slurm, two_ranks):
    work, code, out, _ = two_ranks
    assert code == 0
    jobs = submitted_jobs(out)
    steps = sacct(slurm, jobs, "JobID,JobName,NTasks,State", steps=True)
    lmp_steps = [s for s in steps if s["JobName"] == "lmp"]
    # one srun step of 2 tasks per job: the ranks were placed by SLURM
    assert len(lmp_steps) == len(jobs), steps
    assert all(s["NTasks"] == "2" and s["State"] == "COMPLETED" for s in lmp_steps), steps
    res = work / "results" / "two_ranks"
    # ... and they formed one MPI world (not two 1-rank copies), with the plugin on both
    logs = [res / "logs" / "r0" / "prepare-smooth-G1e8.log"]
    for log in logs + [res / "logs" / "r0" / f"{r}.log" for r in TWO_RANK_RUNS]:
        text = log.read_text()
        assert re.search(r"Loop time of .* on 2 procs", text), log
        assert "on 1 procs" not in text, log
    for run in TWO_RANK_RUNS:
        assert json.loads((res / "runs" / run / "r0.json").read_text())["ranks"] == 2


def test_failing_job_is_reported_failed(slurm, failing):
    work, code, out, _ = failing
    assert code != 0, out[-4000:]
    assert "Error in rule prepare" in out, out[-4000:]
    jobs = submitted_jobs(out)
    assert len(jobs) == 1, out[-4000:]                # prepare; no run could start after it
    assert f"SLURM-job '{jobs[0]}' failed" in out, out[-4000:]
    assert "status command is not 'sacct'" in out, out[-4000:]   # squeue did the tracking
    # the cause reaches the user: the rule's log (LAMMPS's) is shown
    assert "did not become stationary" in out, out[-4000:]
    rows = wait_for_accounting(slurm, jobs)
    assert rows[0]["State"] == "FAILED", rows
    res = work / "results" / "failing"
    samples = res / "samples" / "r0"
    assert not (samples / "smooth-G1e8.restart").exists()
    assert not (samples / "smooth-G1e8.json").exists()
    assert not list(samples.glob(".smooth-G1e8*")), "temporary output left behind"
