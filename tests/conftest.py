"""Test-suite set-up shared by every test folder."""
import ctypes
import os

from demtriax.styles import env

# The lammps wheel's liblammps needs the mpich wheel's libmpi, which is not on the
# loader's default path.  LD_LIBRARY_PATH only counts at process start, so load
# libmpi globally here; liblammps then finds it by its soname.  Child processes
# (lmp, mpirun, snakemake) get the variable itself.
env.ensure_runtime_env()
_libmpi = env.venv_lib_dir() / "libmpi.so.12"
if _libmpi.exists():
    ctypes.CDLL(os.fspath(_libmpi), mode=ctypes.RTLD_GLOBAL)
