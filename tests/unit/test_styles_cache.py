"""The plugin cache of demtriax.styles: its key, and its lock against concurrent builds.

The lock and interruption tests build a tiny stand-in plugin (one .cpp, with a pause in
cmake's configure step so that a second process surely arrives during the build) with the
real cmake and compiler; tests/workflow/test_concurrency.py builds the real plugin.
"""
import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from demtriax.styles import build as styles
from demtriax.styles import env

FAKE_CMAKE = """cmake_minimum_required(VERSION 3.16)
project(fake LANGUAGES CXX)
execute_process(COMMAND ${CMAKE_COMMAND} -E sleep 3)
add_library(triaxstyles MODULE fake.cpp)
set_target_properties(triaxstyles PROPERTIES PREFIX "" SUFFIX ".so")
"""


@pytest.fixture(scope="module")
def setup():
    return styles.setup()           # the lammps wheel and its mpicxx


@pytest.fixture
def fake_src(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(FAKE_CMAKE)
    (src / "fake.cpp").write_text('extern "C" int fake_answer() { return 42; }\n')
    return src


def start(src, cache, out):
    """`python -m demtriax.styles` building `src` through `cache` into `out`."""
    e = env.runtime_env()
    e["PYTHONPATH"] = str(styles.REPO / "workflow")
    e[styles.CACHE_ENV] = str(cache)
    return subprocess.Popen([sys.executable, "-m", "demtriax.styles", "--source-dir", str(src),
                             "--out", str(out)], env=e, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def finished(cache):
    return sorted(cache.glob("*/triaxstyles.so"))


def test_setup_of_the_wheel(setup):
    assert f"-DLAMMPS_DIR={env.wheel_package_dir().resolve()}" in setup.cmake_args
    assert any(a.startswith("-DCMAKE_CXX_COMPILER=") and a.endswith("mpicxx")
               for a in setup.cmake_args)
    assert f"-DLAMMPS_VERSION_STRING={styles.version_string(styles.wheel_version())}" \
        in setup.cmake_args
    assert styles.version_string(styles.wheel_version()) in setup.identity[0]
    assert any("liblammps" in i for i in setup.identity)     # its size and mtime


def test_key_follows_names_and_contents_of_the_sources(setup, tmp_path):
    src = tmp_path / "lammps_styles"
    shutil.copytree(styles.SOURCE_DIR, src)
    key = styles.cache_key(styles.SOURCE_DIR, setup)
    assert len(key) == 16
    assert styles.cache_key(src, setup) == key                 # the folder's place does not count
    assert styles.cache_key(src, styles.setup()) == key        # nor the call
    os.utime(src / "fix_triax.cpp", (0, 0))
    assert styles.cache_key(src, setup) == key                 # nor a time stamp

    f = src / "fix_triax.cpp"
    text = f.read_text()
    f.write_text(text + "\n// edited\n")
    edited = styles.cache_key(src, setup)
    assert edited != key
    f.write_text(text)
    assert styles.cache_key(src, setup) == key

    (src / "new_style.h").write_text("")
    assert styles.cache_key(src, setup) not in (key, edited)
    (src / "new_style.h").unlink()
    (src / "bm_law.h").rename(src / "bm_law2.h")
    assert styles.cache_key(src, setup) not in (key, edited)


def test_key_follows_the_setup(setup):
    key = styles.cache_key(styles.SOURCE_DIR, setup)
    other_args = dataclasses.replace(setup,
                                     cmake_args=setup.cmake_args + ("-DLAMMPS_SIZES=BIGBIG",))
    other_lammps = dataclasses.replace(setup, identity=("another LAMMPS",) + setup.identity[1:])
    assert styles.cache_key(styles.SOURCE_DIR, other_args) != key
    assert styles.cache_key(styles.SOURCE_DIR, other_lammps) != key


def test_two_processes_at_once_compile_once(fake_src, tmp_path):
    cache = tmp_path / "cache"
    outs = [tmp_path / f"study{i}" / "triaxstyles.so" for i in range(2)]
    procs = [start(fake_src, cache, out) for out in outs]
    logs = [p.communicate(timeout=120)[0] for p in procs]
    for p, log in zip(procs, logs):
        assert p.returncode == 0, log
    assert sum("compiled plugin" in log for log in logs) == 1, logs
    assert sum("waiting for another process" in log for log in logs) == 1, logs  # they overlapped
    [cached] = finished(cache)
    assert sorted(p.name for p in cached.parent.iterdir()) == ["triaxstyles.so"]
    assert not list(cache.glob(".*")), "a build folder was left behind"
    for out in outs:
        assert out.read_bytes() == cached.read_bytes()

    # a third caller finds it at once
    t0 = time.monotonic()
    again = start(fake_src, cache, tmp_path / "again.so")
    log = again.communicate(timeout=60)[0]
    assert again.returncode == 0 and "compiled" not in log, log
    assert time.monotonic() - t0 < 3


def test_interrupted_build_leaves_no_finished_file(fake_src, tmp_path):
    cache = tmp_path / "cache"
    p = start(fake_src, cache, tmp_path / "out.so")
    t_end = time.monotonic() + 30
    while not list(cache.glob(".*.build-*")) and time.monotonic() < t_end:
        time.sleep(0.05)
    assert list(cache.glob(".*.build-*")), "the build did not start"
    os.killpg(p.pid, signal.SIGKILL)          # the build and its cmake, in cmake's pause
    p.communicate(timeout=30)
    assert finished(cache) == []
    assert not (tmp_path / "out.so").exists()

    again = start(fake_src, cache, tmp_path / "out.so")
    log = again.communicate(timeout=120)[0]
    assert again.returncode == 0 and "compiled plugin" in log, log
    assert len(finished(cache)) == 1
    assert not list(cache.glob(".*.build-*")), "the killed build's folder was not cleared"


def test_failed_build_leaves_no_finished_file(fake_src, tmp_path):
    (fake_src / "CMakeLists.txt").write_text(FAKE_CMAKE.replace("sleep 3", "sleep 0"))
    (fake_src / "fake.cpp").write_text("this is not C++\n")
    cache = tmp_path / "cache"
    p = start(fake_src, cache, tmp_path / "out.so")
    log = p.communicate(timeout=120)[0]
    assert p.returncode != 0, log
    assert finished(cache) == []
    assert not list(cache.glob(".*.build-*"))
    assert not (tmp_path / "out.so").exists()
