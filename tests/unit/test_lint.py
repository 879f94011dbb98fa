"""The linter (ruff, its rules in pyproject.toml) passes on the whole checkout: every
`noqa` names a selected rule that it does suppress (RUF100)."""
import subprocess
import sys
from pathlib import Path

from demtriax.paths import REPO


def test_ruff_passes():
    ruff = Path(sys.executable).parent / "ruff"
    assert ruff.is_file(), "ruff is in requirements.txt: make install installs it"
    out = subprocess.run([str(ruff), "check", "--no-cache", str(REPO)], cwd=REPO,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
