"""Build the project's LAMMPS plugin (lammps_styles/ -> triaxstyles.so), through a cache.

    python -m demtriax.styles --out build/styles/triaxstyles.so [--lammps-dir DIR --lmp LMP]

Without --lammps-dir it builds against the installed PyPI lammps wheel, with
the wheel's MPICH compiler wrapper.  With --lammps-dir it builds against a
user's own LAMMPS install prefix (headers in include/lammps).

The compiled plugin is kept in build/styles/<key>/triaxstyles.so of this
checkout ($DEMTRIAX_PLUGIN_CACHE names another folder); the key hashes the
sources, the LAMMPS install, the compiler and the cmake arguments.  --out gets
a copy.  A build holds the lock build/styles/<key>.lock, so processes that
need the same plugin at once compile it once.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import fcntl
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from demtriax.core.paths import REPO, STYLES_SOURCE
from demtriax.styles import env as _env

SOURCE_DIR = STYLES_SOURCE
LIB = "triaxstyles.so"
CACHE_ENV = "DEMTRIAX_PLUGIN_CACHE"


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


def lammps_help(lmp: str) -> str:
    """The output of `lmp -h`: the version in its first lines, the installed packages."""
    return subprocess.run([lmp, "-h"], capture_output=True, text=True, env=_env.runtime_env(),
                          check=True).stdout


def installed_packages(help_text: str) -> list[str]:
    """The packages that `lmp -h` lists as installed."""
    m = re.search(r"Installed packages:\s*\n(.*?)\n\s*\n", help_text, re.S)
    return m.group(1).split() if m else []


def has_plugin_package(lmp: str, help_text: str | None = None) -> bool:
    """True if the LAMMPS executable `lmp` was built with the PLUGIN package."""
    out = lammps_help(lmp) if help_text is None else help_text
    return "PLUGIN" in installed_packages(out)


def cache_dir() -> Path:
    """The plugin cache: $DEMTRIAX_PLUGIN_CACHE if set, else build/styles of this checkout."""
    env = os.environ.get(CACHE_ENV)
    return Path(env).resolve() if env else REPO / "build" / "styles"


@dataclasses.dataclass(frozen=True)
class Setup:
    """What a build uses besides the sources: LAMMPS, the compiler, the cmake arguments."""
    lammps_dir: str
    cmake_args: tuple[str, ...]   # -DLAMMPS_DIR, -DCMAKE_CXX_COMPILER, ...
    identity: tuple[str, ...]     # LAMMPS version, size and mtime of its files, compiler version


def _stamp(path: Path) -> str:
    st = path.stat()
    return f"{path} {st.st_size} {st.st_mtime_ns}"


def setup(lammps_dir: Path | None = None, compiler: str | None = None,
          lmp: str | None = None) -> Setup:
    """The LAMMPS install and compiler to build against (default: the wheel and its mpicxx)."""
    exe = _env.lmp_executable(lmp)
    help_text = lammps_help(exe)
    if not has_plugin_package(exe, help_text):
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
    lammps_dir = Path(lammps_dir).resolve()
    cxx = shutil.which(compiler or os.environ.get("CXX") or "c++")
    if not cxx:
        raise FileNotFoundError(f"C++ compiler '{compiler or os.environ.get('CXX') or 'c++'}' "
                                "not found: give --compiler")
    cxx = os.path.abspath(cxx)   # one spelling of it; symlinks kept (a wrapper needs its name)
    # the force loop's threads use the OpenMP runtime of the LAMMPS process (the plugin
    # does not link one): only when LAMMPS has the OPENMP package, and so a runtime
    openmp = "ON" if "OPENMP" in installed_packages(help_text) else "OFF"
    cmake_args = [f"-DLAMMPS_DIR={lammps_dir}", f"-DCMAKE_CXX_COMPILER={cxx}",
                  f"-DTRIAX_OPENMP={openmp}", *cmake_args]
    # the version lines of `lmp -h` (before its usage example, which names the executable)
    version = help_text.split("Usage example")[0].strip()
    files = [Path(exe).resolve(), *sorted(lammps_dir.glob("liblammps*")),
             *sorted(lammps_dir.glob("lib*/liblammps*"))]
    cxx_version = subprocess.run([cxx, "--version"], capture_output=True, text=True,
                                 env=_env.runtime_env()).stdout
    return Setup(str(lammps_dir), tuple(cmake_args),
                 (version, *(_stamp(f) for f in files), cxx_version,
                  os.environ.get("CXXFLAGS", ""), os.environ.get("LDFLAGS", "")))


def cache_key(source_dir: Path, s: Setup) -> str:
    """A short sha256 of the name and contents of every source file and of the setup."""
    source_dir = Path(source_dir)
    h = hashlib.sha256()
    for f in sorted(p for p in source_dir.rglob("*") if p.is_file()):
        h.update(f.relative_to(source_dir).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(f.read_bytes()).digest())
    h.update(json.dumps(dataclasses.asdict(s)).encode())
    return h.hexdigest()[:16]


def cached_build(source_dir: Path = SOURCE_DIR, s: Setup | None = None, jobs: int = 2,
                 cache: Path | None = None) -> Path:
    """The cached plugin for these sources and setup, compiled first if it is not there.

    The build holds an exclusive lock on <cache>/<key>.lock and compiles in a folder of
    its own; the plugin appears at <cache>/<key>/triaxstyles.so by a rename, so a file
    there is always complete.  A process that waited on the lock finds it and returns.
    """
    source_dir = Path(source_dir).resolve()
    s = s or setup()
    cache = Path(cache) if cache else cache_dir()
    key = cache_key(source_dir, s)
    target = cache / key / LIB
    if target.is_file():
        return target
    cache.mkdir(parents=True, exist_ok=True)
    with open(cache / f"{key}.lock", "a") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"waiting for another process compiling plugin {key}", flush=True)
            fcntl.flock(lock, fcntl.LOCK_EX)
        if target.is_file():          # compiled by another process while this one waited
            return target
        for stale in cache.glob(f".{key}.build-*"):   # left by an interrupted build
            shutil.rmtree(stale, ignore_errors=True)
        t0 = time.monotonic()
        with tempfile.TemporaryDirectory(dir=cache, prefix=f".{key}.build-") as tmp:
            cmake = _env.tool("cmake")
            subprocess.run([cmake, "-S", str(source_dir), "-B", tmp, *s.cmake_args], check=True,
                           env=_env.runtime_env())
            subprocess.run([cmake, "--build", tmp, "-j", str(jobs)], check=True,
                           env=_env.runtime_env())
            target.parent.mkdir(exist_ok=True)
            os.replace(Path(tmp) / LIB, target)
        print(f"compiled plugin {key} in {time.monotonic() - t0:.1f} s", flush=True)
    return target


def install(src: Path, out: Path) -> Path:
    """Copy `src` to `out` atomically (a temporary file beside it, then a rename).

    A copy, not a hard link: it has a time stamp of its own, newer than its sources,
    and touching it never touches the cache or another study's copy.
    """
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    os.close(fd)
    try:
        shutil.copyfile(src, tmp)
        shutil.copymode(src, tmp)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def build(out: Path, lammps_dir: Path | None = None, compiler: str | None = None,
          lmp: str | None = None, jobs: int = 2, source_dir: Path = SOURCE_DIR) -> Path:
    """The plugin at `out`: a copy of the cached build (compiled first if needed)."""
    return install(cached_build(source_dir, setup(lammps_dir, compiler, lmp), jobs), out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "build" / "styles" / LIB)
    ap.add_argument("--lammps-dir", type=Path, default=None,
                    help="install prefix of your own LAMMPS build (default: the PyPI wheel)")
    ap.add_argument("--compiler", default=None, help="C++ compiler (default: the wheel's mpicxx)")
    ap.add_argument("--lmp", default=None, help="LAMMPS executable to check for PLUGIN")
    ap.add_argument("--source-dir", type=Path, default=SOURCE_DIR,
                    help="the plugin's sources (default: lammps_styles/ of this checkout)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel compile jobs")
    a = ap.parse_args(argv)
    path = build(a.out, a.lammps_dir, a.compiler, a.lmp, a.jobs, a.source_dir)
    print(f"built {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
