"""What a LAMMPS job asks a batch system for: ranks, CPUs, memory, wall time.

`job_resources(cfg, stage, run)` is the one place the workflow asks; the rules
`prepare` and `shear` pass its answer to Snakemake as `resources:` (which the
SLURM executor turns into `sbatch --ntasks --cpus-per-task --mem -t -p -A`).

The wall time of a job is the cost model's prediction (demtriax.plan.cost) times a
safety factor, plus a margin; override per rule from the command line, e.g.
`--set-resources shear:runtime=600`.
"""

from __future__ import annotations

import math

# the limit asked for: the predicted wall time times this, plus the margin
RUNTIME_SAFETY = 2.0
RUNTIME_MARGIN_MIN = 10
# LAMMPS needs well under 100 MB per rank for 28k spheres; the rest is Python.
BASE_MEM_MB = 1000
MEM_MB_PER_RANK = 500

LAMMPS_STAGES = ("prepare", "shear")


def ranks(cfg: dict) -> int:
    """MPI ranks of every LAMMPS run of the study (lammps.ranks)."""
    return int(cfg["lammps"]["ranks"])


def threads(cfg: dict) -> int:
    """OpenMP threads per rank of every LAMMPS run (lammps.threads)."""
    return int(cfg["lammps"]["threads"])


def cpus(cfg: dict) -> int:
    """Cores of one LAMMPS run: ranks x threads (a rule's `threads`)."""
    return ranks(cfg) * threads(cfg)


def ranks_for(cfg: dict, cores: int) -> int:
    """The ranks a job starts on the `cores` Snakemake gave it (its `threads`, which
    --cores may have lowered below ranks x threads): as many ranks of lammps.threads
    threads as fit.  Fewer cores than one rank's threads is an error, not a rank that
    oversubscribes them."""
    t = threads(cfg)
    if int(cores) < t:
        raise ValueError(f"lammps.threads: {t} threads per rank need at least {t} cores, but "
                         f"this job was given {int(cores)} (snakemake --cores); run with "
                         f"--cores {t} or more, or set lammps.threads to {int(cores)} or less")
    return int(cores) // t


def runtime_minutes(cfg: dict, stage: str, job: dict | str | None = None) -> int:
    """Wall-time limit of one job [min]: the cost model's prediction, with a safety factor.

    `job`: a run (shear) or a preparation id (prepare); without one, the longest job's.
    """
    from demtriax.plan import cost  # noqa: PLC0415
    from demtriax.plan.study import preparations, run_table  # noqa: PLC0415

    if stage == "prepare":
        ids = [job] if job is not None else list(preparations(cfg))
        seconds = max(cost.predict_preparation(cfg, p)["seconds"] for p in ids)
    elif job is not None:
        seconds = cost.predict_run(cfg, job)["seconds"]
    else:
        seconds = max(cost.predict_run(cfg, r)["seconds"] for r in run_table(cfg).values())
    return int(math.ceil(RUNTIME_SAFETY * seconds / 60.0)) + RUNTIME_MARGIN_MIN


def mem_mb(cfg: dict, stage: str, job=None) -> int:
    """Memory of one job, all ranks together [MB].  Hook for the cost model."""
    return BASE_MEM_MB + MEM_MB_PER_RANK * ranks(cfg)


def job_resources(cfg: dict, stage: str, job=None) -> dict:
    """Snakemake resources of one LAMMPS job of `stage` ('prepare' or 'shear').

    tasks = MPI ranks, lammps.threads CPUs each, all on one node (the rule's `threads`,
    ranks x threads, which set the rank count the job starts, are then the CPUs the
    job sees there).
    With more than one rank the job is marked `mpi`: the SLURM executor then
    runs the job's Snakemake in the batch step itself (not inside `srun -n1`),
    and the runner starts the ranks with `srun` (see demtriax.styles.env.mpi_launcher).
    slurm_partition and slurm_account come from the config's `slurm` section;
    when it has none, they are left out, so that
    `--default-resources slurm_partition=... slurm_account=...` applies.
    """
    if stage not in LAMMPS_STAGES:
        raise ValueError(f"no resources for stage {stage!r}; stages: {LAMMPS_STAGES}")
    n = ranks(cfg)
    res: dict = {
        "tasks": n,
        "cpus_per_task": threads(cfg),
        "nodes": 1,
        "mem_mb": mem_mb(cfg, stage, job),
        "runtime": runtime_minutes(cfg, stage, job),
    }
    if n > 1:
        res["mpi"] = "srun"
    slurm = cfg.get("slurm") or {}
    if slurm.get("partition"):
        res["slurm_partition"] = slurm["partition"]
    if slurm.get("account"):
        res["slurm_account"] = slurm["account"]
    return res


def rule_resources(cfg: dict, stage: str, runs: dict | None = None) -> dict:
    """`job_resources` in the form of a rule's `resources:` (use as `**rule_resources(...)`).

    The per-job values are functions of the job's wildcards (`run` for the shear rule,
    `prep` for the prepare rule), so the cost model sizes each job on its own.
    """
    base = job_resources(cfg, stage)
    per_job = {"mem_mb", "runtime"}
    out = {k: v for k, v in base.items() if k not in per_job}

    def job_of(wildcards):
        return wildcards.prep if stage == "prepare" else runs[wildcards.run]

    for key in per_job:
        out[key] = lambda wildcards, _key=key: job_resources(cfg, stage, job_of(wildcards))[_key]
    return out
