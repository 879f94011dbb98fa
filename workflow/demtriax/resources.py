"""What a LAMMPS job asks a batch system for: ranks, CPUs, memory, wall time.

`job_resources(cfg, stage, run)` is the one place the workflow asks; the rules
`prepare` and `shear` pass its answer to Snakemake as `resources:` (which the
SLURM executor turns into `sbatch --ntasks --cpus-per-task --mem -t -p -A`).

Wall time and memory are fixed defaults per stage for now.  The cost model
(the fast-and-accurate issue) is to replace `runtime_minutes` and `mem_mb`:
both receive the full config and the run's row of the run table, so a model of
steps x particles x cost per particle-step / ranks drops in without touching
the rules.  Until then, override per run from the command line, e.g.
`--set-resources shear:runtime=600`.
"""

from __future__ import annotations

# [default] until the cost model lands.  The paper's CV run at G = 29 GPa is
# ~24M steps of 28,309 particles: ~55 core-hours with stock pair granular,
# so 2 days covers it on 2+ ranks; the smoke study needs minutes.
DEFAULT_RUNTIME_MIN = {"prepare": 12 * 60, "shear": 48 * 60}
# LAMMPS needs well under 100 MB per rank for 28k spheres; the rest is Python.
BASE_MEM_MB = 1000
MEM_MB_PER_RANK = 500

LAMMPS_STAGES = ("prepare", "shear")


def ranks(cfg: dict) -> int:
    """MPI ranks of every LAMMPS run of the study (lammps.ranks)."""
    return int(cfg["lammps"]["ranks"])


def runtime_minutes(cfg: dict, stage: str, run: dict | None = None) -> int:
    """Wall-time limit of one job [min].  Hook for the cost model: a fixed default now."""
    return DEFAULT_RUNTIME_MIN[stage]


def mem_mb(cfg: dict, stage: str, run: dict | None = None) -> int:
    """Memory of one job, all ranks together [MB].  Hook for the cost model."""
    return BASE_MEM_MB + MEM_MB_PER_RANK * ranks(cfg)


def job_resources(cfg: dict, stage: str, run: dict | None = None) -> dict:
    """Snakemake resources of one LAMMPS job of `stage` ('prepare' or 'shear').

    tasks = MPI ranks, one CPU each, all on one node (the rule's `threads`, which
    set the rank count the job starts, are then the CPUs the job sees there).
    With more than one rank the job is marked `mpi`: the SLURM executor then
    runs the job's Snakemake in the batch step itself (not inside `srun -n1`),
    and the runner starts the ranks with `srun` (see demtriax.env.mpi_launcher).
    slurm_partition and slurm_account come from the config's `slurm` section;
    when it has none, they are left out, so that
    `--default-resources slurm_partition=... slurm_account=...` applies.
    """
    if stage not in LAMMPS_STAGES:
        raise ValueError(f"no resources for stage {stage!r}; stages: {LAMMPS_STAGES}")
    n = ranks(cfg)
    res: dict = {
        "tasks": n,
        "cpus_per_task": 1,
        "nodes": 1,
        "mem_mb": mem_mb(cfg, stage, run),
        "runtime": runtime_minutes(cfg, stage, run),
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

    For the shear rule (one job per run) the per-run values are functions of the
    `run` wildcard, so a cost model can size each run on its own.
    """
    base = job_resources(cfg, stage)
    if runs is None:
        return base
    per_run = {"mem_mb", "runtime"}
    out = {k: v for k, v in base.items() if k not in per_run}
    for key in per_run:
        out[key] = (lambda wildcards, _key=key:
                    job_resources(cfg, stage, runs[wildcards.run])[_key])
    return out
