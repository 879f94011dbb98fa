"""Where LAMMPS is, and the environment it needs to run."""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
from pathlib import Path


def venv_lib_dir() -> Path:
    """The lib/ folder of the running Python's prefix (the MPICH wheel puts libmpi there)."""
    return Path(sys.prefix) / "lib"


def runtime_env(base: dict | None = None) -> dict:
    """A copy of the environment with the MPICH libraries on LD_LIBRARY_PATH.

    The PyPI lammps wheel links against the mpich wheel's libmpi, which lives
    in the virtual environment's lib/ and is not on the default search path.
    """
    env = dict(os.environ if base is None else base)
    lib = str(venv_lib_dir())
    parts = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    if lib not in parts:
        parts.insert(0, lib)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(parts)
    env.setdefault("OMP_NUM_THREADS", "1")
    # LAMMPS calls the package at checkpoints (the critical-state check)
    pkg = str(Path(__file__).resolve().parents[2])   # workflow/, which holds the package
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    if pkg not in paths:
        env["PYTHONPATH"] = os.pathsep.join([pkg, *paths])
    return env


def ensure_runtime_env() -> None:
    """Put the MPICH libraries on this process's LD_LIBRARY_PATH (for child processes)."""
    os.environ.update(runtime_env())


def wheel_package_dir() -> Path | None:
    """The installed `lammps` Python package directory (the PyPI wheel), without importing it."""
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(list(spec.submodule_search_locations)[0])


def lmp_executable(configured: str | None = None) -> str:
    """The LAMMPS executable: the configured one, else the lammps wheel's own binary.

    The wheel's `lmp` on PATH is a Python script that starts the binary as its child
    (after putting the MPICH libraries on LD_LIBRARY_PATH, which runtime_env does):
    calling the binary itself spares a Python start per run, lets a batch system's
    SIGTERM reach LAMMPS, and counts its CPU time.
    """
    if configured:
        found = shutil.which(configured)
        if not found:
            raise FileNotFoundError(f"lammps.executable: '{configured}' is not an executable on PATH")
        return found
    pkg = wheel_package_dir()
    if pkg is not None and (pkg / "lmp").is_file() and os.access(pkg / "lmp", os.X_OK):
        return str(pkg / "lmp")
    beside = Path(sys.executable).parent / "lmp"
    if beside.exists():
        return str(beside)
    found = shutil.which("lmp")
    if not found:
        raise FileNotFoundError("no LAMMPS executable 'lmp' found: install the lammps wheel "
                                "(make install) or set lammps.executable in the config")
    return found


def tool(name: str) -> str:
    """A program installed beside this Python (the virtual environment), else on PATH."""
    beside = Path(sys.executable).parent / name
    if beside.exists():
        return str(beside)
    found = shutil.which(name)
    if not found:
        raise FileNotFoundError(f"'{name}' is neither beside {sys.executable} nor on PATH: "
                                "run `make install`")
    return found


def mpirun_executable() -> str:
    """mpirun of the MPICH wheel beside this Python, else the one on PATH."""
    return tool("mpirun")


def cpu_model() -> str:
    """The CPU model of this machine (from /proc/cpuinfo, else the platform), for provenance.

    A run is bit-identical only on the same CPU, build and rank count (docs/workflow.md
    "Reproducibility"); the run files record where they ran.
    """
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform  # noqa: PLC0415

    return platform.processor() or platform.machine() or "unknown"


def in_slurm_job(environ: dict | None = None) -> bool:
    """True inside a SLURM allocation (a batch job or salloc): SLURM_JOB_ID is set."""
    return bool((os.environ if environ is None else environ).get("SLURM_JOB_ID"))


def mpi_launcher(ranks: int, slurm: dict | None = None, environ: dict | None = None,
                 threads: int = 1) -> list[str]:
    """The command that starts `ranks` MPI ranks of a program; [] for one rank.

    `slurm` is the config's `slurm` section (launcher: auto|srun|mpirun, srun_mpi).
    auto = `srun --mpi=pmi2 -n N` inside a SLURM job (SLURM_JOB_ID set), else the
    MPICH wheel's `mpirun -np N`.  srun makes the ranks a job step SLURM accounts
    for and places in the allocation; `--mpi=pmi2` is given because the MPICH
    wheel's libmpi speaks PMI-2 and clusters often default to none or pmix (with
    MpiDefault=none, plain `srun -n 2` starts two separate 1-rank runs).  The
    wheel's mpirun also works inside a job (hydra starts its proxies with srun),
    as `launcher: mpirun`.  With threads > 1 srun gives every rank that many CPUs
    (--cpus-per-task).
    """
    ranks = int(ranks)
    if ranks <= 1:
        return []
    slurm = slurm or {}
    launcher = slurm.get("launcher") or "auto"
    if launcher == "auto":
        launcher = "srun" if in_slurm_job(environ) else "mpirun"
    if launcher == "srun":
        srun = shutil.which("srun")
        if not srun:
            raise FileNotFoundError("slurm.launcher is srun, but no 'srun' is on PATH")
        return [srun, f"--mpi={slurm.get('srun_mpi') or 'pmi2'}", "--kill-on-bad-exit=1",
                "-n", str(ranks), *([f"--cpus-per-task={threads}"] if threads > 1 else [])]
    if launcher == "mpirun":
        return [mpirun_executable(), "-np", str(ranks)]
    raise ValueError(f"slurm.launcher: unknown launcher {launcher!r} (auto, srun, mpirun)")
