"""Build the project's LAMMPS plugin (lammps_styles/ -> triaxstyles.so).

    python -m demtriax.styles --out build/styles/triaxstyles.so [--lammps-dir DIR]

Without --lammps-dir it builds against the installed PyPI lammps wheel, with
the wheel's MPICH compiler wrapper.  With --lammps-dir it builds against a
user's own LAMMPS install prefix (headers in include/lammps).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from . import env as _env

REPO = Path(__file__).resolve().parents[2]
SOURCE_DIR = REPO / "lammps_styles"
STYLES = ("fix triax", "compute contact/stats", "pair triax/contact")


def version_string(number: int) -> str:
    """LAMMPS's version string ('22 Jul 2025') from its number (20250722)."""
    d = _dt.datetime.strptime(str(number), "%Y%m%d")
    return f"{d.day} {d.strftime('%b')} {d.year}"


def wheel_version() -> int:
    """The version number of the installed lammps wheel, read from its package metadata."""
    pkg = _env.wheel_package_dir()
    if pkg is None:
        raise RuntimeError("the lammps Python package is not installed (pip install lammps[mpi])")
    text = (pkg / "__init__.py").read_text()
    m = re.search(r"__version__\s*=\s*(\d{8})", text)
    if m:
        return int(m.group(1))
    import lammps  # noqa: PLC0415  (only when the source form is unusual)

    return int(lammps.__version__)


def has_plugin_package(lmp: str) -> bool:
    """True if the LAMMPS executable `lmp` was built with the PLUGIN package."""
    out = subprocess.run([lmp, "-h"], capture_output=True, text=True, env=_env.runtime_env(),
                         check=True).stdout
    m = re.search(r"Installed packages:\s*\n(.*?)\n\s*\n", out, re.S)
    return bool(m) and "PLUGIN" in m.group(1).split()


def build(out: Path, lammps_dir: Path | None = None, compiler: str | None = None,
          lmp: str | None = None, jobs: int = 2) -> Path:
    """Configure and compile the plugin; place it at `out` atomically."""
    out = Path(out).resolve()
    exe = lmp or _env.lmp_executable()
    if not has_plugin_package(exe):
        raise RuntimeError(f"LAMMPS '{exe}' lacks the PLUGIN package: rebuild it with "
                           "-DPKG_PLUGIN=on (the PyPI wheel has it)")
    cmake_args = []
    if lammps_dir is None:
        pkg = _env.wheel_package_dir()
        if pkg is None:
            raise RuntimeError("the lammps wheel is not installed and no --lammps-dir was given")
        lammps_dir = pkg
        cmake_args.append(f"-DLAMMPS_VERSION_STRING={version_string(wheel_version())}")
        compiler = compiler or _env.tool("mpicxx")
    if compiler:
        cmake_args.append(f"-DCMAKE_CXX_COMPILER={compiler}")
    build_dir = out.parent / "cmake-build"
    cmake = _env.tool("cmake")
    subprocess.run([cmake, "-S", str(SOURCE_DIR), "-B", str(build_dir),
                    f"-DLAMMPS_DIR={lammps_dir}", *cmake_args], check=True, env=_env.runtime_env())
    subprocess.run([cmake, "--build", str(build_dir), "-j", str(jobs)], check=True,
                   env=_env.runtime_env())
    built = build_dir / "triaxstyles.so"
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=".triaxstyles.", suffix=".so")
    os.close(fd)
    shutil.copy2(built, tmp)
    os.replace(tmp, out)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "build" / "styles" / "triaxstyles.so")
    ap.add_argument("--lammps-dir", type=Path, default=None,
                    help="install prefix of your own LAMMPS build (default: the PyPI wheel)")
    ap.add_argument("--compiler", default=None, help="C++ compiler (default: the wheel's mpicxx)")
    ap.add_argument("--lmp", default=None, help="LAMMPS executable to check for PLUGIN")
    a = ap.parse_args(argv)
    path = build(a.out, a.lammps_dir, a.compiler, a.lmp)
    print(f"built {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
