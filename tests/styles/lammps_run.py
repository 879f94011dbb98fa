"""Running the venv's LAMMPS on several MPI ranks, for the style tests."""
import subprocess

from demtriax.styles import env


def run_lmp(script, nprocs, cwd, timeout=300):
    """Run `lmp -in script` on `nprocs` ranks (the wheel's mpirun); returns stdout.

    Fails the test with LAMMPS's output if it exits non-zero.
    """
    cmd = [*env.mpi_launcher(nprocs, {"launcher": "mpirun"}), env.lmp_executable(), "-in",
           str(script), "-log", "none", "-nocite"]
    proc = subprocess.run(cmd, cwd=cwd, env=env.runtime_env(), capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout
