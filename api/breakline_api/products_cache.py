"""Products as cached resources: built once into the data dir, then served as files with validators and ranges.

A product (a DEM, contours or bands, a mesh, a preview) is named by its
surface (id and creation stamp: a surface never changes once stored), its
kind and its parameters, canonicalised (sorted, numbers as floats,
defaults filled in by the route), plus the library version and
:data:`PRODUCT_FORMAT`: the sha256 of that is the product's **key**. The
first request builds it into ``<data dir>/products/<surface>/<key>.<ext>``
(atomically: the builders write through a temporary file and a rename);
later requests serve the file. Concurrent first requests for one key build
once: a lock per key, across the threads of one server process (several
processes sharing a data dir may each build a product once; the rename
keeps every file whole).

Served as HTTP resources (RFC 9110): a strong ``ETag`` (the sha256 of the
file's bytes, so equal bytes have the same tag, across restarts and
rebuilds, and different bytes never do), ``Last-Modified`` (the file's
mtime) and ``Cache-Control: private, max-age=0, must-revalidate`` (private:
the API may require a key; revalidated on every use, which costs a 304,
because a deleted surface must stop being served at once). ``If-None-Match``
and ``If-Modified-Since`` give 304; ``Range`` (one range: 206, several:
206 ``multipart/byteranges``; overlapping ones merged) is honoured unless
``If-Range`` names another version; no satisfiable range: 416
problem+json. Starlette's :class:`~starlette.responses.FileResponse`
sends the bytes and the ranges; this module first decides the range set
(:func:`usable_ranges`), because FileResponse answers a range unit it
does not know with 400 (RFC 9110 section 14.2: ignore it) and refuses a
set in which one range is unsatisfiable (416 only when none is).

The cache is bounded in bytes (``BREAKLINE_PRODUCT_CACHE_BYTES``): after
a build, the least recently used products are deleted until the rest fit,
except those a response is sending (pinned), so it may exceed the bound by
the products in flight. Its index is the ``products`` table of the data
dir's SQLite database (a row per file, written once after the file); the
recency is the file's atime, set on use (at most once a minute per file),
so the order survives a restart. At start the index and the directory are
reconciled: rows without their file, files without their row (older
than an hour: a younger one may be another process's build) and the
products of deleted surfaces go. A deleted surface's directory goes with
it (:meth:`ProductCache.drop_surface`). Several server processes sharing
a data dir (``--workers N``) each keep their own index in memory, and
each keeps the bound over the products it built or found at start; a
product another process evicted is built again when asked.

Methods are blocking (disk, SQLite, builds) unless ``async``: call them
from a worker thread. They are thread-safe.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import math
import os
import shutil
import threading
import time
from collections import OrderedDict
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, field
from email.utils import formatdate, parsedate_to_datetime
from enum import Enum
from pathlib import Path
from typing import Any

from fastapi import Request
from fastapi.concurrency import run_in_threadpool
from starlette.datastructures import Headers
from starlette.responses import FileResponse, Response
from starlette.types import Receive, Scope, Send

import breakline

from . import operations
from .db import PRODUCTS, Database
from .errors import Problem
from .metrics import Metrics
from .middleware import HEAD_REQUEST
from .store import SurfaceRecord

__all__ = [
    "CACHE_CONTROL",
    "PRODUCT_FORMAT",
    "Builder",
    "Product",
    "ProductCache",
    "ProductSpec",
    "canonical_params",
    "usable_ranges",
]

log = logging.getLogger("breakline_api.products")

#: bump when a product's bytes change for the same parameters and library version
PRODUCT_FORMAT = 2
CACHE_CONTROL = "private, max-age=0, must-revalidate"
#: a Range header with more ranges than this is answered with the whole file (not worth a multipart)
MAX_RANGES = 100
#: seconds between two atime updates of one product file
_TOUCH_INTERVAL = 60.0
#: an unindexed file younger than this may be another server process's build in progress: kept at start
_ORPHAN_AGE = 3600.0

#: ``build(path)`` writes the product to ``path`` atomically (temporary file + rename)
Builder = Callable[[Path], None]


def _canonical_value(value: Any) -> Any:
    if isinstance(value, Enum):
        value = value.value
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | float):
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(f"product parameter {value!r} is not finite")
        return v + 0.0  # -0.0 -> 0.0
    raise TypeError(f"product parameter of type {type(value).__name__} has no canonical form")


def canonical_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """``params`` sorted by name, enums as their values, numbers as floats (so 10 and 10.0 are one product)."""
    return {k: _canonical_value(params[k]) for k in sorted(params)}


@dataclass(frozen=True)
class ProductSpec:
    """What a request asks for: ``kind`` of ``surface`` with ``params`` (every parameter, defaults filled in)."""

    surface: SurfaceRecord
    kind: str
    params: Mapping[str, Any]
    ext: str
    media_type: str
    #: extra response headers (``Content-Disposition``)
    headers: Mapping[str, str] = field(default_factory=dict)

    @property
    def key(self) -> str:
        name = {
            "format": PRODUCT_FORMAT,
            "breakline": breakline.__version__,
            "surface": self.surface.id,
            "created": self.surface.created,
            "kind": self.kind,
            "params": canonical_params(self.params),
        }
        return hashlib.sha256(json.dumps(name, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


@dataclass
class Product:
    """One built product file of the cache."""

    key: str
    surface: str
    kind: str
    path: Path
    size: int
    etag: str  # the sha256 of the bytes, without quotes
    mtime: float
    touched: float  # last atime written
    pins: int = 0  # responses sending it now

    @property
    def last_modified(self) -> str:
        return formatdate(self.mtime, usegmt=True)

    def validators(self) -> dict[str, str]:
        return {"ETag": f'"{self.etag}"', "Last-Modified": self.last_modified, "Cache-Control": CACHE_CONTROL}


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        while chunk := f.read(1 << 20):
            h.update(chunk)
    return h.hexdigest()


class ProductCache:
    """Built products in ``data_dir/products`` (see the module doc).

    Args:
        data_dir: the data dir (its SQLite database holds the index).
        max_bytes: bound of the files' total size.
        metrics: counts builds, hits and evictions.
        surface_exists: ``surface_exists(id)``: False once the surface is
            deleted (a product built meanwhile is thrown away).
    """

    def __init__(self, data_dir: Path, max_bytes: int, metrics: Metrics, surface_exists: Callable[[str], bool]) -> None:
        self.root = Path(data_dir) / "products"
        self.root.mkdir(parents=True, exist_ok=True)
        self.max_bytes = max_bytes
        self.metrics = metrics
        self._exists = surface_exists
        self._db = Database.in_dir(Path(data_dir))
        self._db.create(PRODUCTS)
        self._lock = threading.Lock()
        self._items: OrderedDict[str, Product] = OrderedDict()  # least recently used first
        self._bytes = 0
        self._build_locks: dict[str, tuple[threading.Lock, int]] = {}
        for name, help_ in (
            ("breakline_product_builds_total", "Products built (a cache miss), by kind."),
            ("breakline_product_cache_hits_total", "Products served from the product cache, by kind."),
        ):
            metrics.counter(name, help_, ("kind",))
        metrics.counter("breakline_product_evictions_total", "Products evicted from the product cache.")
        metrics.gauge("breakline_product_cache_bytes", "Bytes of the product cache's files.", lambda: self.nbytes)
        self._reconcile()

    # ------------------------------------------------------------ start

    def _reconcile(self) -> None:
        """Index and files agree: rows of deleted surfaces or missing files, and unindexed files, go."""
        with self._db.transaction() as db:
            db.execute("DELETE FROM products WHERE surface NOT IN (SELECT id FROM surfaces)")
            rows = db.execute("SELECT key, surface, kind, file, bytes, etag FROM products").fetchall()
        found: list[Product] = []
        stale: list[str] = []
        for key, surface, kind, file, size, etag in rows:
            path = self.root / file
            try:
                st = path.stat()
            except FileNotFoundError:
                stale.append(key)
                continue
            if st.st_size != size:
                stale.append(key)
                continue
            found.append(Product(key, surface, kind, path, size, etag, st.st_mtime, st.st_atime))
        if stale:
            with self._db.transaction() as db:
                db.executemany("DELETE FROM products WHERE key = ?", [(k,) for k in stale])
        known = {p.path for p in found}
        old = time.time() - _ORPHAN_AGE
        for path in self.root.rglob("*"):
            if path.is_file() and path not in known and path.stat().st_mtime < old:
                path.unlink(missing_ok=True)  # a build interrupted before its row, a stale key's file
        for d in self.root.iterdir():
            if d.is_dir() and not any(d.iterdir()):
                d.rmdir()
        for p in sorted(found, key=lambda p: p.touched):
            self._items[p.key] = p
            self._bytes += p.size
        self.evict()

    # ------------------------------------------------------------ lookups and builds

    def _hit(self, key: str) -> Product | None:
        """The pinned product ``key`` if it is cached (and its file is there)."""
        with self._lock:
            p = self._items.get(key)
            if p is None:
                return None
            if not p.path.exists():  # removed behind this process's back
                self._items.pop(key)
                self._bytes -= p.size
                return None
            p.pins += 1
            self._items.move_to_end(key)
        self.metrics.inc("breakline_product_cache_hits_total", p.kind)
        self._touch(p)
        return p

    def _touch(self, p: Product) -> None:
        """Record the use in the file's atime (the order after a restart); mtime is kept (Last-Modified)."""
        now = time.time()
        if now - p.touched < _TOUCH_INTERVAL:
            return
        p.touched = now
        try:
            os.utime(p.path, (now, p.mtime))
        except OSError:
            pass

    def _key_lock(self, key: str, delta: int) -> threading.Lock:
        with self._lock:
            lock, users = self._build_locks.get(key, (threading.Lock(), 0))
            users += delta
            if users:
                self._build_locks[key] = (lock, users)
            else:
                self._build_locks.pop(key, None)
            return lock

    def get(self, spec: ProductSpec, build: Builder) -> Product:
        """The product ``spec`` (built now if it is not cached), pinned: :meth:`release` it once sent."""
        key = spec.key
        p = self._hit(key)
        if p is not None:
            return p
        lock = self._key_lock(key, +1)
        try:
            with lock:  # the first request builds; the others wait here and find it built
                p = self._hit(key)
                return p if p is not None else self._build(spec, key, build)
        finally:
            self._key_lock(key, -1)

    def _build(self, spec: ProductSpec, key: str, build: Builder) -> Product:
        surface = spec.surface.id
        path = self.root / surface / f"{key}.{spec.ext}"
        path.parent.mkdir(parents=True, exist_ok=True)
        build(path)
        self.metrics.inc("breakline_product_builds_total", spec.kind)
        try:
            st = path.stat()
            etag = _file_sha256(path)
            p = Product(key, surface, spec.kind, path, st.st_size, etag, st.st_mtime, st.st_atime, pins=1)
            with self._db.transaction() as db:
                db.execute(
                    "INSERT OR REPLACE INTO products (key, surface, kind, file, bytes, etag) VALUES (?, ?, ?, ?, ?, ?)",
                    (key, surface, spec.kind, str(path.relative_to(self.root)), p.size, p.etag),
                )
        except BaseException:
            path.unlink(missing_ok=True)
            raise
        if not self._exists(surface):  # deleted while it was built: its products dir is gone or going
            self._remove([p])
            with contextlib.suppress(OSError):
                path.parent.rmdir()
            raise operations.surface_not_found(surface)
        with self._lock:
            self._items[key] = p
            self._bytes += p.size
        self.evict()
        return p

    def release(self, p: Product) -> bool:
        """The response sending ``p`` is done; True if the cache is over its bound now (call :meth:`evict`)."""
        with self._lock:
            p.pins -= 1
            return self._bytes > self.max_bytes

    async def release_async(self, p: Product) -> None:
        """:meth:`release`, and the eviction it calls for in a worker thread (from the event loop)."""
        if self.release(p):
            await run_in_threadpool(self.evict)

    # ------------------------------------------------------------ eviction and removal

    def evict(self) -> None:
        """Delete the least recently used unpinned products until the rest fit in ``max_bytes``."""
        victims: list[Product] = []
        with self._lock:
            excess = self._bytes - self.max_bytes
            for p in list(self._items.values()):
                if excess <= 0:
                    break
                if p.pins == 0:
                    del self._items[p.key]
                    self._bytes -= p.size
                    excess -= p.size
                    victims.append(p)
        if victims:
            self.metrics.inc("breakline_product_evictions_total", n=len(victims))
            self._remove(victims)

    def _remove(self, products: list[Product]) -> None:
        """The rows, then the files (a file without its row is cleaned at start; a row without its file is not)."""
        with self._db.transaction() as db:
            db.executemany("DELETE FROM products WHERE key = ?", [(p.key,) for p in products])
        for p in products:
            p.path.unlink(missing_ok=True)

    def drop_surface(self, surface_id: str) -> None:
        """Remove the products of a deleted surface: their index entries and their directory."""
        with self._lock:
            gone = [p for p in self._items.values() if p.surface == surface_id]
            for p in gone:
                del self._items[p.key]
                self._bytes -= p.size
        with self._db.transaction() as db:
            db.execute("DELETE FROM products WHERE surface = ?", (surface_id,))
        shutil.rmtree(self.root / surface_id, ignore_errors=True)

    @property
    def nbytes(self) -> int:
        return self._bytes

    # ------------------------------------------------------------ HTTP

    async def respond(self, request: Request, spec: ProductSpec, build: Builder) -> Response:
        """The product ``spec`` (built on first use, in a worker thread) as the answer to ``request``."""
        p = await run_in_threadpool(self.get, spec, build)
        try:
            early = _not_modified(request.headers, p) or _unsatisfiable(request.headers, p)
        except BaseException:
            await self.release_async(p)
            raise
        if early is not None:
            await self.release_async(p)
            return early
        return _ProductFile(p, spec, self.release_async)


def _etags(value: str) -> list[str]:
    return [t.strip().removeprefix("W/") for t in value.split(",") if t.strip()]


def _not_modified(headers: Headers, p: Product) -> Response | None:
    """304 if the client's copy is current (If-None-Match, else If-Modified-Since; RFC 9110 section 13.2.2)."""
    inm = headers.get("if-none-match")
    if inm is not None:
        tags = _etags(inm)
        fresh = "*" in tags or f'"{p.etag}"' in tags  # weak comparison
    else:
        ims = _http_date(headers.get("if-modified-since"))
        fresh = ims is not None and int(p.mtime) <= ims
    return Response(status_code=304, headers=p.validators()) if fresh else None


def _http_date(value: str | None) -> float | None:
    if not value:
        return None
    try:
        return parsedate_to_datetime(value).timestamp()
    except (TypeError, ValueError, IndexError):
        return None


def _range_applies(headers: Headers, p: Product) -> bool:
    """False if If-Range names another version (strong comparison: an ETag, or exactly the Last-Modified date)."""
    if_range = headers.get("if-range")
    if if_range is None:
        return True
    return if_range.strip() in (f'"{p.etag}"', p.last_modified)


def usable_ranges(header: str, size: int) -> list[tuple[int, int]] | None:
    """The satisfiable ranges ``(first, last)`` of a ``Range`` header over ``size`` bytes (RFC 9110 section 14.1).

    None: the header is to be ignored (another unit, not valid syntax, more
    than :data:`MAX_RANGES` ranges); the whole file is sent. ``[]``: no
    range is satisfiable (416).
    """
    unit, sep, spec = header.partition("=")
    if not sep or unit.strip().lower() != "bytes":
        return None
    parts = [s.strip() for s in spec.split(",")]
    if len(parts) > MAX_RANGES:
        return None
    out: list[tuple[int, int]] = []
    for part in parts:
        first, sep, last = part.partition("-")
        first, last = first.strip(), last.strip()
        if not sep or not (first.isdigit() or (not first and last.isdigit())) or (last and not last.isdigit()):
            return None
        if not first:  # suffix: the last N bytes
            n = int(last)
            if n and size:
                out.append((max(0, size - n), size - 1))
            continue
        a = int(first)
        if last and int(last) < a:
            return None
        b = int(last) if last else size - 1
        if a < size:
            out.append((a, min(b, size - 1)))
    return out


def _unsatisfiable(headers: Headers, p: Product) -> Response | None:
    """416 problem+json (with ``Content-Range: bytes */size``) if a Range that applies has no satisfiable range."""
    header = headers.get("range")
    if header is None or not _range_applies(headers, p):
        return None
    ranges = usable_ranges(header, p.size)
    if ranges is None or ranges:
        return None
    raise Problem(
        416,
        "range-not-satisfiable",
        f"Range {header!r}: no range starts within the {p.size} bytes of the product",
        title="Range not satisfiable",
        headers={"Content-Range": f"bytes */{p.size}", **p.validators()},
    )


class _ProductFile(FileResponse):
    """The product's file, with its validators; the range decision of this module; unpinned once sent."""

    def __init__(self, p: Product, spec: ProductSpec, release: Callable[[Product], Awaitable[None]]) -> None:
        stat = os.stat_result((0o100644, 0, 0, 1, 0, 0, p.size, p.touched, p.mtime, p.mtime))
        super().__init__(
            p.path,
            media_type=spec.media_type,
            headers={**p.validators(), **spec.headers},
            stat_result=stat,
        )
        self.product = p
        self._release = release

    def _scope(self, scope: Scope) -> Scope:
        """The scope FileResponse reads: HEAD restored, and the Range header as this module decided it."""
        headers = Headers(scope=scope)
        keep = [(k, v) for k, v in scope["headers"] if k not in (b"range", b"if-range")]
        header = headers.get("range")
        if header is not None and _range_applies(headers, self.product):
            ranges = usable_ranges(header, self.product.size)
            if ranges:
                spec = ",".join(f"{a}-{b}" for a, b in ranges)
                keep.append((b"range", f"bytes={spec}".encode("latin-1")))
        method = "HEAD" if scope.get(HEAD_REQUEST) else scope["method"]
        return {**scope, "method": method, "headers": keep}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        try:
            await super().__call__(self._scope(scope), receive, send)
        finally:
            await self._release(self.product)
