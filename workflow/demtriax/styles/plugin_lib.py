"""The plugin's C entry points (the laws as plain functions), for tests and figures.

The physics laws of the LAMMPS styles (BM pore-fluid update, contact laws) are
small inline C++ functions; `*_api.cpp` exports them with C linkage.  Loading
the plugin with ctypes gives Python the one implementation the styles use, so
no formula is written twice.
"""

from __future__ import annotations

import ctypes
import os
from functools import lru_cache
from pathlib import Path

from demtriax.core.paths import CHECKOUT_PLUGIN as DEFAULT_PLUGIN


def plugin_path() -> Path:
    """$TRIAX_PLUGIN if set, else build/styles/triaxstyles.so of this checkout."""
    env = os.environ.get("TRIAX_PLUGIN")
    return Path(env).resolve() if env else DEFAULT_PLUGIN


@lru_cache(maxsize=None)
def load(path: str | None = None) -> ctypes.CDLL:
    """Load the plugin library; liblammps (which it needs) is loaded globally first."""
    from demtriax.styles import env  # noqa: PLC0415

    plugin = Path(path) if path else plugin_path()
    if not plugin.is_file():
        raise FileNotFoundError(f"plugin {plugin} is not built: run `make plugin`")
    libmpi = env.venv_lib_dir() / "libmpi.so.12"
    if libmpi.exists():
        ctypes.CDLL(os.fspath(libmpi), mode=ctypes.RTLD_GLOBAL)
    pkg = env.wheel_package_dir()
    if pkg is not None and (pkg / "liblammps.so").exists():
        ctypes.CDLL(os.fspath(pkg / "liblammps.so"), mode=ctypes.RTLD_GLOBAL)
    return ctypes.CDLL(os.fspath(plugin), mode=ctypes.RTLD_GLOBAL)
