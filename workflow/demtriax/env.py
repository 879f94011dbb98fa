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
    """The LAMMPS executable: the configured one, else `lmp` beside this Python."""
    if configured:
        found = shutil.which(configured)
        if not found:
            raise FileNotFoundError(f"lammps.executable: '{configured}' is not an executable on PATH")
        return found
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
