"""Atomic file output: readers never see a partial file, and a failed or
interrupted write leaves whatever was at the path before."""

from __future__ import annotations

import os
import re
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO

# mkstemp creates 0600 files; outputs (DEMs, meshes, surfaces) are meant to
# be shared like any file the user writes.
_FILE_MODE = 0o644

# Temporary names: ".<name>.<pid>.<random>.tmp" (and the DEM writer's
# ".<name>.<pid>.<random>.tmp.tif" / ".src.tif"). The pid tells a sweep
# whether the writer can still finish; names without one (older versions)
# are swept once they are an hour old.
_TEMP = re.compile(r"^\..+\.(?P<pid>\d+)\.\w+\.(?:tmp|tmp\.tif|src\.tif)$")
_LEGACY_TEMP = re.compile(r"^\..+\.\w{8}\.tmp$")
_LEGACY_AGE_S = 3600.0


@contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[IO[bytes]]:
    """A binary file to write ``path`` through.

    The data go to a temporary file in the same directory (so the final
    rename is atomic on POSIX), which is flushed to disk and renamed over
    ``path`` when the ``with`` block succeeds, and removed when it raises.
    """
    out = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.{os.getpid()}.", suffix=".tmp", dir=out.parent)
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


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (ours, or another user's that we may not signal)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def sweep_stale_temps(directory: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files of interrupted atomic writes in ``directory``; returns them.

    A temporary file is stale when the process named in it is gone (killed
    mid-write: a ``finally`` never ran), or, for names without a pid, when
    it is over an hour old. Files of live writers are left alone, so several
    processes sharing a directory may each sweep at start-up.
    """
    removed: list[Path] = []
    now = time.time()
    for p in Path(directory).iterdir():
        m = _TEMP.match(p.name)
        if m is not None:
            stale = not _alive(int(m.group("pid")))
        elif _LEGACY_TEMP.match(p.name):
            try:
                stale = now - p.stat().st_mtime > _LEGACY_AGE_S
            except FileNotFoundError:
                continue
        else:
            continue
        if stale and p.is_file():
            with suppress(FileNotFoundError):
                p.unlink()
                removed.append(p)
    return removed
