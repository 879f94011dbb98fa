"""Shared fixtures for the tests of the project's LAMMPS styles (triaxstyles.so)."""
import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_PLUGIN = REPO_ROOT / "build" / "styles" / "triaxstyles.so"


def plugin_path() -> Path:
    """The plugin to test: $TRIAX_PLUGIN if set, else build/styles/triaxstyles.so."""
    env = os.environ.get("TRIAX_PLUGIN")
    return Path(env).resolve() if env else DEFAULT_PLUGIN


@pytest.fixture(scope="session")
def triax_plugin() -> Path:
    """Absolute path of the built plugin; fails (does not skip) when it is missing."""
    path = plugin_path()
    if not path.is_file():
        pytest.fail(
            f"LAMMPS plugin not found at {path}. Build it with "
            "`cmake -S lammps_styles -B build/styles ... && cmake --build build/styles` "
            "or point TRIAX_PLUGIN at a built triaxstyles.so.",
            pytrace=False,
        )
    return path
