"""Atomic file output: readers never see a partial file, and a failed or
interrupted write leaves whatever was at the path before."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO

# mkstemp creates 0600 files; outputs (DEMs, meshes, surfaces) are meant to
# be shared like any file the user writes.
_FILE_MODE = 0o644


@contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[IO[bytes]]:
    """A binary file to write ``path`` through.

    The data go to a temporary file in the same directory (so the final
    rename is atomic on POSIX), which is flushed to disk and renamed over
    ``path`` when the ``with`` block succeeds, and removed when it raises.
    """
    out = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, out)
    except BaseException:
        with suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path) as f:
        f.write(data)
