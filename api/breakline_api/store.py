"""Surface store: SQLite metadata + surface files in the data dir, and an LRU cache.

Layout of ``data_dir``::

    breakline.sqlite3          metadata, one row per surface (stdlib sqlite3, WAL)
    surfaces/<id>.geojson      the request body as received (the source of truth)
    surfaces/<id>.brk          the built surface (``Surface.save``), when available

Every file is written to a temporary name in the same directory, flushed
and renamed (``os.replace``), so a crash leaves either no file or a
complete one; the metadata row is inserted only after the files exist and
deleted before them, so a row always has its files.

Loading a surface (:meth:`SurfaceStore.load`): from the cache, else from
``<id>.brk`` with ``Surface.load`` (checksums verified), else (no binary
file, an old format, a damaged file) by rebuilding from ``<id>.geojson`` and
the stored options with the ``builder`` given to the store, and writing the
rebuilt ``<id>.brk`` back. When neither file gives the surface, the load
raises :class:`SurfaceDamaged` naming both failures (the API answers 500
with that detail, never a client error) and :meth:`SurfaceStore.damage`
reports it until the surface is deleted. Loaded surfaces are kept in an
in-memory LRU cache bounded by the bytes of their arrays.

Start-up sweeps the temporary files of interrupted writes in ``surfaces/``
(:func:`breakline.atomic.sweep_stale_temps`: those of processes that are gone).

Records are cached in memory too (:meth:`SurfaceStore.get` reads SQLite
only on a miss): a record never changes once written, only disappears.
Several server processes may share one data dir, so a cache hit (record
or surface) is trusted only while one of its files exists (a ``stat`` or
two): a surface deleted by another process is gone here at once, not at
the next eviction. (The files outlive their row only while a delete runs;
a surface that lost one file is damaged, not gone.)

All methods are blocking (disk, SQLite, possibly a rebuild): call them from
a worker thread. They are thread-safe.
"""

from __future__ import annotations

import json
import logging
import os
import re
import threading
import uuid
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from breakline import Surface
from breakline.atomic import sweep_stale_temps, write_bytes_atomic

from .db import DB_NAME, SURFACES, Database

__all__ = ["SurfaceDamaged", "SurfaceRecord", "SurfaceStore", "surface_nbytes"]

log = logging.getLogger("breakline_api.store")

_ID = re.compile(r"^[0-9a-f]{32}$")
_COLUMNS = (
    "id, name, created, crs, vertices, triangles, constrained_edges, bbox, z_range, warnings, options, binary, "
    "source_bytes"
)

#: ``builder(source_bytes, options) -> Surface``: rebuilds a surface from its stored source
Builder = Callable[[bytes, dict[str, Any]], Surface]


class SurfaceDamaged(Exception):
    """A stored surface that neither of its files gives: the message names the surface and both failures."""

    def __init__(self, surface_id: str, detail: str) -> None:
        super().__init__(f"stored surface {surface_id} is damaged: {detail}")
        self.surface_id = surface_id
        self.detail = detail


@dataclass(frozen=True)
class SurfaceRecord:
    """Metadata of one stored surface."""

    id: str
    name: str | None
    created: str
    crs: str | None
    vertices: int
    triangles: int
    constrained_edges: int
    bbox: list[float] | None
    z_range: list[float] | None
    warnings: list[str]
    options: dict[str, Any]
    binary: bool
    source_bytes: int

    @classmethod
    def _from_row(cls, row: tuple[Any, ...]) -> SurfaceRecord:
        (id_, name, created, crs, nv, nt, ne, bbox, zr, warnings, options, binary, nbytes) = row
        return cls(
            id_,
            name,
            created,
            crs,
            int(nv),
            int(nt),
            int(ne),
            json.loads(bbox) if bbox else None,
            json.loads(zr) if zr else None,
            json.loads(warnings),
            json.loads(options),
            bool(binary),
            int(nbytes),
        )


def surface_nbytes(surface: Surface) -> int:
    """Bytes of a surface's arrays (its evaluation TIN roughly doubles them)."""
    arrays = (surface.vertices, surface.triangles, surface.neighbors, surface.constrained_edges)
    return 2 * sum(int(a.nbytes) for a in arrays)


class _LRU:
    """Thread-safe LRU of loaded surfaces, bounded by bytes."""

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes
        self._items: OrderedDict[str, tuple[Surface, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def get(self, key: str) -> Surface | None:
        with self._lock:
            item = self._items.get(key)
            if item is None:
                return None
            self._items.move_to_end(key)
            return item[0]

    def put(self, key: str, value: Surface, nbytes: int) -> None:
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= old[1]
            if nbytes > self.max_bytes:
                return
            self._items[key] = (value, nbytes)
            self._bytes += nbytes
            while self._bytes > self.max_bytes and self._items:
                _, (_, n) = self._items.popitem(last=False)
                self._bytes -= n

    def pop(self, key: str) -> None:
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= old[1]

    @property
    def nbytes(self) -> int:
        return self._bytes


class _Records:
    """Thread-safe LRU of surface records, bounded by count."""

    def __init__(self, max_items: int = 10_000) -> None:
        self.max_items = max_items
        self._items: OrderedDict[str, SurfaceRecord] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> SurfaceRecord | None:
        with self._lock:
            rec = self._items.get(key)
            if rec is not None:
                self._items.move_to_end(key)
            return rec

    def put(self, rec: SurfaceRecord) -> None:
        with self._lock:
            self._items[rec.id] = rec
            self._items.move_to_end(rec.id)
            while len(self._items) > self.max_items:
                self._items.popitem(last=False)

    def pop(self, key: str) -> None:
        with self._lock:
            self._items.pop(key, None)


class SurfaceStore:
    """Stored surfaces in ``data_dir`` (see the module doc).

    Args:
        data_dir: created if missing.
        builder: ``builder(source_bytes, options) -> Surface``, used to
            rebuild a surface whose binary file is missing or unreadable.
        cache_bytes: bound of the in-memory LRU cache (0: no caching).
    """

    def __init__(self, data_dir: str | os.PathLike[str], builder: Builder, cache_bytes: int = 512 << 20) -> None:
        self.data_dir = Path(data_dir)
        self.files = self.data_dir / "surfaces"
        self.files.mkdir(parents=True, exist_ok=True)
        for tmp in sweep_stale_temps(self.files):
            log.warning("removed %s, left by an interrupted write", tmp)
        self.db_path = self.data_dir / DB_NAME
        self._builder = builder
        self._cache = _LRU(cache_bytes)
        self._records = _Records()
        self._load_locks: dict[str, threading.Lock] = {}
        self._locks_lock = threading.Lock()
        self._damage: dict[str, str] = {}
        self._db = Database(self.db_path)
        self._db.create(SURFACES)

    # ------------------------------------------------------------ internals

    def _paths(self, surface_id: str) -> tuple[Path, Path]:
        return self.files / f"{surface_id}.geojson", self.files / f"{surface_id}.brk"

    @staticmethod
    def valid_id(surface_id: str) -> bool:
        return bool(_ID.match(surface_id))

    # ------------------------------------------------------------------ API

    def create(self, surface: Surface, source: bytes, record: dict[str, Any]) -> SurfaceRecord:
        """Persist a built surface, its source and metadata; returns the record.

        ``record`` holds every :class:`SurfaceRecord` field but ``id``,
        ``binary`` and ``source_bytes``.
        """
        surface_id = uuid.uuid4().hex
        src, brk = self._paths(surface_id)
        write_bytes_atomic(src, source)
        binary = True
        try:
            surface.save(brk)  # atomic itself (temp file + fsync + rename)
        except Exception:
            log.exception("could not save surface %s; it will be rebuilt from its source", surface_id)
            binary = False
        rec = SurfaceRecord(id=surface_id, binary=binary, source_bytes=len(source), **record)
        try:
            with self._db.transaction() as db:
                db.execute(
                    f"INSERT INTO surfaces ({_COLUMNS}) VALUES ({', '.join('?' * 13)})",
                    (
                        rec.id,
                        rec.name,
                        rec.created,
                        rec.crs,
                        rec.vertices,
                        rec.triangles,
                        rec.constrained_edges,
                        json.dumps(rec.bbox) if rec.bbox is not None else None,
                        json.dumps(rec.z_range) if rec.z_range is not None else None,
                        json.dumps(rec.warnings),
                        json.dumps(rec.options),
                        int(rec.binary),
                        rec.source_bytes,
                    ),
                )
        except BaseException:
            self._unlink(surface_id)
            raise
        self._records.put(rec)
        cached = self._file_backed(surface, brk) if binary else surface
        self._cache.put(surface_id, cached, surface_nbytes(cached))
        return rec

    @staticmethod
    def _file_backed(surface: Surface, brk: Path) -> Surface:
        """The surface read back from its file, whose read-only maps the OS
        shares between worker processes (and the TIN index reads in place),
        so this process keeps no private copy of what it built; the built
        surface itself if that fails."""
        try:
            # just written from these arrays (atomically): no need to read it all for checksums
            return type(surface).load(brk, verify=False)
        except Exception:
            log.warning("surface file %s: cannot read it back; keeping the built surface", brk, exc_info=True)
            return surface

    def _still_stored(self, surface_id: str) -> bool:
        """False (and the caches dropped) once the surface is deleted, by any process."""
        if any(p.exists() for p in self._paths(surface_id)):
            return True
        self._records.pop(surface_id)
        self._cache.pop(surface_id)
        return False

    def get(self, surface_id: str) -> SurfaceRecord | None:
        """The record (cached; SQLite on a miss); None if there is no surface with that id."""
        if not self.valid_id(surface_id):
            return None
        rec = self._records.get(surface_id)
        if rec is not None:
            return rec if self._still_stored(surface_id) else None
        with self._db.transaction() as db:
            row = db.execute(f"SELECT {_COLUMNS} FROM surfaces WHERE id = ?", (surface_id,)).fetchone()
        if not row:
            return None
        rec = SurfaceRecord._from_row(row)
        self._records.put(rec)
        return rec

    def list(self, limit: int = 100, offset: int = 0) -> tuple[list[SurfaceRecord], int]:
        """Records oldest first (``limit``, ``offset``), and the total count."""
        with self._db.transaction() as db:
            rows = db.execute(
                f"SELECT {_COLUMNS} FROM surfaces ORDER BY created, id LIMIT ? OFFSET ?", (limit, offset)
            ).fetchall()
            total = db.execute("SELECT COUNT(*) FROM surfaces").fetchone()[0]
        return [SurfaceRecord._from_row(r) for r in rows], int(total)

    def count(self) -> int:
        with self._db.transaction() as db:
            return int(db.execute("SELECT COUNT(*) FROM surfaces").fetchone()[0])

    def delete(self, surface_id: str) -> bool:
        """Remove a surface; False if there is none with that id."""
        if not self.valid_id(surface_id):
            return False
        with self._db.transaction() as db:
            gone = db.execute("DELETE FROM surfaces WHERE id = ?", (surface_id,)).rowcount > 0
        self._records.pop(surface_id)
        self._cache.pop(surface_id)
        self._damage.pop(surface_id, None)
        if gone:
            self._unlink(surface_id)
        return gone

    def damage(self, surface_id: str) -> str | None:
        """Why the surface's files could not give it, if a load in this process found so; else None."""
        return self._damage.get(surface_id)

    def _unlink(self, surface_id: str) -> None:
        for p in self._paths(surface_id):
            try:
                p.unlink()
            except FileNotFoundError:
                pass

    def load(self, surface_id: str) -> Surface | None:
        """The surface (cached, loaded or rebuilt); None if there is none with that id."""
        s = self._cache.get(surface_id)
        if s is not None:
            return s if self._still_stored(surface_id) else None
        with self._locks_lock:
            lock = self._load_locks.setdefault(surface_id, threading.Lock())
        with lock:  # one load per surface at a time; the others wait and hit the cache
            try:
                s = self._cache.get(surface_id)
                if s is not None:
                    return s
                rec = self.get(surface_id)
                if rec is None:
                    return None
                s = self._read(rec)
                if s.triangles.shape[0]:
                    _ = s.tin  # build the evaluation TIN once, here, not in concurrent requests
                self._cache.put(surface_id, s, surface_nbytes(s))
                return s
            finally:
                with self._locks_lock:
                    self._load_locks.pop(surface_id, None)

    def _read(self, rec: SurfaceRecord) -> Surface:
        """The surface from its binary file, else rebuilt from its source (and the binary written back)."""
        src, brk = self._paths(rec.id)
        binary_failure = "no binary file"
        if rec.binary and brk.exists():
            try:
                return Surface.load(brk)
            except Exception as exc:
                binary_failure = f"{brk.name}: {exc}"
                log.warning("surface %s: cannot load %s; rebuilding from its source", rec.id, brk, exc_info=True)
        try:
            source = src.read_bytes()
            surface = self._builder(source, rec.options)
        except Exception as exc:
            reason = getattr(exc, "detail", None) or str(exc) or type(exc).__name__
            detail = f"{binary_failure}; and {src.name}: {reason}"
            self._damage[rec.id] = detail
            log.error("surface %s: %s", rec.id, detail)
            raise SurfaceDamaged(rec.id, detail) from exc
        if rec.binary:
            try:
                surface.save(brk)  # atomic: the next load reads the rebuilt file
            except OSError:
                log.warning("surface %s: cannot write the rebuilt %s back", rec.id, brk, exc_info=True)
            else:
                return self._file_backed(surface, brk)
        return surface

    @property
    def cache_bytes(self) -> int:
        return self._cache.nbytes
