"""Per-job resources for the batch system, and the MPI launcher choice (no SLURM needed)."""
from types import SimpleNamespace

import pytest

from demtriax.core.paths import REPO
from demtriax.plan import resources, study
from demtriax.styles import env


@pytest.fixture
def paper():
    return study.load_config(REPO / "configs" / "paper.yaml")


def test_lammps_jobs_ask_for_one_cpu_per_rank_on_one_node(paper):
    res = resources.job_resources(paper, "shear", next(iter(study.run_table(paper).values())))
    assert res["tasks"] == paper["lammps"]["ranks"] == 4
    assert res["cpus_per_task"] == 1 and res["nodes"] == 1
    assert res["mpi"] == "srun"                      # the batch step runs the job itself
    assert res["runtime"] > 0 and res["mem_mb"] > 0
    assert "slurm_partition" not in res and "slurm_account" not in res


def test_threads_are_cpus_per_task_and_the_cores_a_job_holds():
    raw = study.read_yaml(REPO / "configs" / "paper.yaml")
    cfg = study.load_config({**raw, "lammps": {**raw["lammps"], "ranks": 2, "threads": 3}})
    res = resources.job_resources(cfg, "shear", next(iter(study.run_table(cfg).values())))
    assert res["tasks"] == 2 and res["cpus_per_task"] == 3
    assert resources.cpus(cfg) == 6
    # --cores below ranks x threads: as many 3-thread ranks as fit; below one rank's
    # threads, an error that names the field and the way out (not 3 threads on 2 cores)
    assert [resources.ranks_for(cfg, c) for c in (6, 5, 3)] == [2, 1, 1]
    with pytest.raises(ValueError, match=r"lammps.threads: 3 threads per rank need at least 3 "
                                         r"cores, but this job was given 2 .*--cores 3"):
        resources.ranks_for(cfg, 2)
    with pytest.raises(study.ConfigError, match="lammps.threads"):
        study.load_config({**raw, "lammps": {**raw["lammps"], "threads": 0}})


def test_srun_gives_every_rank_its_threads(monkeypatch):
    monkeypatch.setattr(env.shutil, "which", lambda name: f"/usr/bin/{name}")
    cmd = env.mpi_launcher(2, {"launcher": "srun"}, threads=4)
    assert cmd[-3:] == ["-n", "2", "--cpus-per-task=4"]
    assert env.mpi_launcher(2, {"launcher": "srun"})[-2:] == ["-n", "2"]
    assert env.mpi_launcher(1, {"launcher": "srun"}, threads=4) == []


def test_one_rank_is_not_an_mpi_job():
    cfg = study.load_config(REPO / "configs" / "smoke.yaml")
    res = resources.job_resources(cfg, "prepare")
    assert res["tasks"] == 1 and "mpi" not in res     # the plugin rejects mpi with 1 task


def test_partition_and_account_from_the_config(paper):
    cfg = study.load_config({**study.read_yaml(REPO / "configs" / "paper.yaml"),
                             "slurm": {"partition": "compute", "account": "geo"}})
    res = resources.job_resources(cfg, "prepare")
    assert res["slurm_partition"] == "compute" and res["slurm_account"] == "geo"


def test_unknown_slurm_key_is_rejected():
    raw = {**study.read_yaml(REPO / "configs" / "smoke.yaml"), "slurm": {"queue": "x"}}
    with pytest.raises(study.ConfigError, match="slurm"):
        study.load_config(raw)


def test_shear_resources_are_functions_of_the_run(paper):
    runs = study.run_table(paper)
    rule = resources.rule_resources(paper, "shear", runs)
    run_id = sorted(runs)[0]
    wc = SimpleNamespace(run=run_id)
    assert rule["runtime"](wc) == resources.job_resources(paper, "shear", runs[run_id])["runtime"]
    assert rule["tasks"] == 4


def test_launcher_is_srun_inside_a_slurm_job_and_mpirun_elsewhere(monkeypatch):
    monkeypatch.setattr(env.shutil, "which", lambda name: f"/usr/bin/{name}")
    assert env.mpi_launcher(1, environ={"SLURM_JOB_ID": "7"}) == []
    inside = env.mpi_launcher(2, environ={"SLURM_JOB_ID": "7"})
    assert inside[0].endswith("srun") and "--mpi=pmi2" in inside and inside[-2:] == ["-n", "2"]
    outside = env.mpi_launcher(2, environ={})
    assert outside[0].endswith("mpirun") and outside[-2:] == ["-np", "2"]
    forced = env.mpi_launcher(3, {"launcher": "mpirun"}, environ={"SLURM_JOB_ID": "7"})
    assert forced[0].endswith("mpirun")
    pmix = env.mpi_launcher(2, {"srun_mpi": "pmix"}, environ={"SLURM_JOB_ID": "7"})
    assert "--mpi=pmix" in pmix
