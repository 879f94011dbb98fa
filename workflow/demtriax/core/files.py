"""Writing files so that a failed stage leaves nothing that looks finished.

`atomic_output(path)` yields a temporary path in the destination's folder and
renames it into place only when the block ends without an exception; on an
exception the temporary file is removed and `path` is left as it was.  Every
output of the package is written through it.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_output(out_path):
    """Yield a temporary path next to ``out_path``; ``os.replace`` it on success."""
    out_path = Path(out_path)
    parent = out_path.parent
    parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{out_path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out_path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_json(path, data: dict) -> None:
    """JSON (sorted keys, indented), atomically."""
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=float) + "\n")


def write_text(path, text: str) -> None:
    with atomic_output(path) as tmp:
        tmp.write_text(text)
