"""The linter (ruff, its rules in pyproject.toml) passes on the whole checkout: every
`noqa` names a selected rule that it does suppress (RUF100)."""
import subprocess
import sys
from pathlib import Path

from demtriax.core.paths import REPO


def test_ruff_passes():
    ruff = Path(sys.executable).parent / "ruff"
    assert ruff.is_file(), "ruff is in requirements.txt: make install installs it"
    out = subprocess.run([str(ruff), "check", "--no-cache", str(REPO)], cwd=REPO,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_no_function_of_the_package_is_over_120_lines():
    import ast

    long = []
    for path in sorted((REPO / "workflow" / "demtriax").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > 120:
                    long.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, "split these into named steps: " + "; ".join(long)
