"""Asynchronous jobs: a persistent queue (SQLite), a bounded pool of worker threads, recovery.

Job types:

``contours``
    ``Surface.contours(**params)`` of a stored surface; the result (GeoJSON)
    is stored as ``jobs/<id>.geojson`` and returned by value.
``dem``
    ``Surface.to_geotiff(..., progress=hook)`` of a stored surface; the COG
    is stored as ``jobs/<id>.tif`` and returned by reference.
``build``
    ``Surface.from_geojson`` of a FeatureCollection (kept as
    ``jobs/<id>.input.json`` until the job ends); the result is a new stored
    surface.

Rows live in the ``jobs`` table of the store's ``breakline.sqlite3``. A job
row is committed before :meth:`JobManager.submit` returns (so the job is
visible on the first poll); result files are written atomically before the
row says ``succeeded``.

Cancellation is cooperative: ``DELETE`` on a queued job cancels it at once;
on a running job it sets a flag that the progress hook checks, raising
:class:`Cancelled` between raster windows (``dem``). ``contours`` and
``build`` have no progress hook inside the service call: a cancelled one
runs to completion and its result is discarded (nothing is stored, the job
ends ``cancelled``).

Restart recovery (:meth:`JobManager.start`): every job left ``running`` by
a previous process is marked ``failed`` with the reason "interrupted by
server restart" (it is not re-run: the client may already have given up on
it, and a ``build`` re-run would create a surface nobody polls for);
``queued`` jobs are queued again, oldest first. No job vanishes.

A graceful shutdown interrupts running ``dem`` jobs at their next window
and marks every running job ``failed`` with "interrupted by server
shutdown"; queued jobs stay queued for the next start.
"""

from __future__ import annotations

import json
import logging
import queue
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import closing, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import orjson
from breakline.atomic import write_bytes_atomic

from .builder import rfc3339_now
from .errors import Problem, check_point_limit

__all__ = ["Cancelled", "JobManager", "JobRecord", "QueueFull"]

log = logging.getLogger("breakline_api.jobs")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY,
    type TEXT NOT NULL,
    surface TEXT,
    params TEXT NOT NULL,
    status TEXT NOT NULL,
    progress REAL NOT NULL,
    stage TEXT,
    created TEXT NOT NULL,
    started TEXT,
    finished TEXT,
    error TEXT,
    result TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs (status, created);
"""
_COLUMNS = "id, type, surface, params, status, progress, stage, created, started, finished, error, result, cancel_requested"
FINISHED = frozenset({"succeeded", "failed", "cancelled"})


class Cancelled(Exception):
    """Raised by a job's progress hook when the job was cancelled (or the server stops)."""


class QueueFull(Exception):
    """The queue holds ``max_queued`` jobs already."""


@dataclass(frozen=True)
class JobRecord:
    id: str
    type: str
    surface: str | None
    params: dict[str, Any]
    status: str
    progress: float
    stage: str | None
    created: str
    started: str | None
    finished: str | None
    error: dict[str, Any] | None
    result: dict[str, Any] | None
    cancel_requested: bool

    @classmethod
    def _from_row(cls, row: tuple[Any, ...]) -> JobRecord:
        (id_, type_, surface, params, status, progress, stage, created, started, finished, error, result, cancel) = row
        return cls(
            id_,
            type_,
            surface,
            json.loads(params),
            status,
            float(progress),
            stage,
            created,
            started,
            finished,
            json.loads(error) if error else None,
            json.loads(result) if result else None,
            bool(cancel),
        )


# a runner: (manager, job, progress hook) -> result dict stored in the row
Runner = Callable[["JobManager", JobRecord, Callable[[str, int, int], None]], dict[str, Any]]


class JobManager:
    """The job queue of one server process (see the module doc).

    Args:
        data_dir: the store's data dir (``breakline.sqlite3`` and ``jobs/``).
        runners: ``{type: runner}``; a runner does the work and returns the
            result dict (file names relative to ``jobs/``, ids).
        workers: worker threads.
        max_queued: jobs waiting at most; :meth:`submit` raises
            :class:`QueueFull` beyond.
    """

    def __init__(self, data_dir: Path, runners: dict[str, Runner], workers: int = 2, max_queued: int = 100) -> None:
        self.data_dir = Path(data_dir)
        self.dir = self.data_dir / "jobs"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.db_path = self.data_dir / "breakline.sqlite3"
        self.runners = runners
        self.workers = workers
        self.max_queued = max_queued
        self._queue: queue.Queue[str | None] = queue.Queue()
        self._waiting: set[str] = set()  # queued jobs not yet picked up by a worker
        self._lock = threading.Lock()
        self._cancel: dict[str, threading.Event] = {}  # running jobs
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        #: deletes a stored surface (a cancelled build's, when it could not be interrupted)
        self.discard_surface: Callable[[str], Any] | None = None
        with self._db() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)

    # ------------------------------------------------------------ database

    @contextmanager
    def _db(self) -> Iterator[sqlite3.Connection]:
        with closing(sqlite3.connect(self.db_path, timeout=30)) as conn, conn:
            yield conn

    def _update(self, job_id: str, where_status: tuple[str, ...] | None = None, **fields: Any) -> bool:
        sets = ", ".join(f"{k} = ?" for k in fields)
        sql = f"UPDATE jobs SET {sets} WHERE id = ?"
        args: list[Any] = [*fields.values(), job_id]
        if where_status:
            sql += f" AND status IN ({', '.join('?' * len(where_status))})"
            args += list(where_status)
        with self._db() as db:
            return db.execute(sql, args).rowcount > 0

    def get(self, job_id: str) -> JobRecord | None:
        with self._db() as db:
            row = db.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ?", (job_id,)).fetchone()
        return JobRecord._from_row(row) if row else None

    def list(self, limit: int = 100, offset: int = 0, status: str | None = None) -> tuple[list[JobRecord], int]:
        """Jobs newest first (``created``, then id, descending), optionally of one status; and their total."""
        where, args = ("WHERE status = ?", [status]) if status is not None else ("", [])
        with self._db() as db:
            rows = db.execute(
                f"SELECT {_COLUMNS} FROM jobs {where} ORDER BY created DESC, id DESC LIMIT ? OFFSET ?",
                [*args, limit, offset],
            ).fetchall()
            total = int(db.execute(f"SELECT COUNT(*) FROM jobs {where}", args).fetchone()[0])
        return [JobRecord._from_row(r) for r in rows], total

    def count(self, status: str) -> int:
        with self._db() as db:
            return int(db.execute("SELECT COUNT(*) FROM jobs WHERE status = ?", (status,)).fetchone()[0])

    def path(self, name: str) -> Path:
        return self.dir / name

    # ------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Recover the previous process's jobs, then start the workers."""
        now = rfc3339_now()
        with self._db() as db:
            rows = db.execute("SELECT id FROM jobs WHERE status = 'running'").fetchall()
            for (job_id,) in rows:
                db.execute(
                    "UPDATE jobs SET status = 'failed', finished = ?, error = ? WHERE id = ?",
                    (now, json.dumps(_interrupted("interrupted by server restart", job_id)), job_id),
                )
            queued = db.execute("SELECT id FROM jobs WHERE status = 'queued' ORDER BY created, id").fetchall()
        for (job_id,) in rows:
            self._cleanup_inputs(job_id)
            for scratch in self.dir.glob(f".{job_id}.*"):  # a DEM's scratch files
                scratch.unlink(missing_ok=True)
        if rows:
            log.warning("jobs: %d job(s) interrupted by the restart marked failed", len(rows))
        if queued:
            log.info("jobs: re-queued %d job(s)", len(queued))
        with self._lock:
            for (job_id,) in queued:
                self._waiting.add(job_id)
                self._queue.put(job_id)
        for i in range(self.workers):
            t = threading.Thread(target=self._work, name=f"breakline-job-{i}", daemon=True)
            t.start()
            self._threads.append(t)

    def stop(self, timeout: float = 10.0) -> None:
        """Interrupt running jobs (at their next progress step), stop the workers."""
        self._stopping.set()
        with self._lock:
            for ev in self._cancel.values():
                ev.set()
        for _ in self._threads:
            self._queue.put(None)
        deadline = time.monotonic() + timeout
        for t in self._threads:
            t.join(max(0.0, deadline - time.monotonic()))
        # jobs that could not be interrupted in time: failed now (the thread is a daemon)
        with self._lock:
            left = list(self._cancel)
        for job_id in left:
            self._update(
                job_id,
                ("running",),
                status="failed",
                finished=rfc3339_now(),
                error=json.dumps(_interrupted("interrupted by server shutdown", job_id)),
            )

    # ------------------------------------------------------------ API

    def submit(self, type_: str, surface: str | None, params: dict[str, Any], inputs: bytes | None = None) -> JobRecord:
        """Queue a job; the row is committed when this returns. Raises :class:`QueueFull`."""
        job_id = uuid.uuid4().hex
        with self._lock:
            if len(self._waiting) >= self.max_queued:
                raise QueueFull
            self._waiting.add(job_id)
        try:
            if inputs is not None:
                write_bytes_atomic(self.path(f"{job_id}.input.json"), inputs)
            with self._db() as db:
                db.execute(
                    "INSERT INTO jobs (id, type, surface, params, status, progress, created) "
                    "VALUES (?, ?, ?, ?, 'queued', 0.0, ?)",
                    (job_id, type_, surface, json.dumps(params), rfc3339_now()),
                )
        except BaseException:
            with self._lock:
                self._waiting.discard(job_id)
            self._cleanup_inputs(job_id)
            raise
        self._queue.put(job_id)
        rec = self.get(job_id)
        assert rec is not None
        return rec

    def cancel(self, job_id: str) -> JobRecord | None:
        """Cancel a queued job now, or ask a running one to stop; None if there is no such job."""
        rec = self.get(job_id)
        if rec is None or rec.status in FINISHED:
            return rec
        if rec.status == "queued" and self._update(
            job_id, ("queued",), status="cancelled", finished=rfc3339_now(), cancel_requested=1
        ):
            with self._lock:
                self._waiting.discard(job_id)  # frees its place in the queue now
            self._cleanup_inputs(job_id)
            return self.get(job_id)
        self._update(job_id, ("running",), cancel_requested=1)
        with self._lock:
            ev = self._cancel.get(job_id)
        if ev is not None:
            ev.set()
        return self.get(job_id)

    # ------------------------------------------------------------ workers

    def _cleanup_inputs(self, job_id: str) -> None:
        self.path(f"{job_id}.input.json").unlink(missing_ok=True)

    def _work(self) -> None:
        while True:
            job_id = self._queue.get()
            if job_id is None:
                return
            with self._lock:
                self._waiting.discard(job_id)
            if self._stopping.is_set():
                continue  # stays queued in the database for the next start
            try:
                self._run(job_id)
            except Exception:  # never let a worker die
                log.exception("job %s: unexpected error in the worker", job_id)

    def _run(self, job_id: str) -> None:
        ev = threading.Event()
        with self._lock:
            self._cancel[job_id] = ev
        try:
            if not self._update(job_id, ("queued",), status="running", started=rfc3339_now()):
                return  # cancelled while queued
            rec = self.get(job_id)
            assert rec is not None
            if rec.cancel_requested:
                ev.set()
            state = {"last": 0.0}

            def hook(stage: str, done: int, total: int) -> None:
                if ev.is_set():
                    raise Cancelled(job_id)
                frac = _fraction(rec.type, stage, done, total)
                now = time.monotonic()
                if frac > state["last"] and (now - state.get("t", 0.0) > 0.05 or frac >= 0.99):
                    state["last"], state["t"] = frac, now
                    self._update(job_id, ("running",), progress=frac, stage=stage)

            try:
                result = self.runners[rec.type](self, rec, hook)
            except Cancelled:
                self._end_cancelled(job_id, ev)
                return
            except Problem as exc:
                self._fail(job_id, _problem_dict(exc, job_id))
                return
            except Exception as exc:
                log.exception("job %s (%s) failed", job_id, rec.type)
                self._fail(
                    job_id,
                    {
                        "type": "urn:breakline:problem:internal-error",
                        "title": "Internal Server Error",
                        "status": 500,
                        "detail": f"the job failed: {type(exc).__name__}; the error is logged",
                        "instance": f"/v1/jobs/{job_id}",
                    },
                )
                return
            if ev.is_set():  # could not be interrupted: discard the result
                self._discard(rec, result)
                self._end_cancelled(job_id, ev)
                return
            self._update(
                job_id,
                ("running",),
                status="succeeded",
                progress=1.0,
                finished=rfc3339_now(),
                result=json.dumps(result),
            )
        finally:
            with self._lock:
                self._cancel.pop(job_id, None)
            self._cleanup_inputs(job_id)

    def _end_cancelled(self, job_id: str, ev: threading.Event) -> None:
        rec = self.get(job_id)
        if rec is not None and not rec.cancel_requested:  # stopped by a shutdown, not by the client
            self._fail(job_id, _interrupted("interrupted by server shutdown", job_id))
            return
        self._update(job_id, ("running",), status="cancelled", finished=rfc3339_now())

    def _fail(self, job_id: str, problem: dict[str, Any]) -> None:
        self._update(job_id, ("running",), status="failed", finished=rfc3339_now(), error=json.dumps(problem))

    def _discard(self, rec: JobRecord, result: dict[str, Any]) -> None:
        for key in ("file",):
            if key in result:
                self.path(result[key]).unlink(missing_ok=True)
        if "surface" in result and self.discard_surface is not None:
            self.discard_surface(result["surface"])

    def write_result(self, name: str, data: bytes) -> str:
        write_bytes_atomic(self.path(name), data)
        return name


def _fraction(type_: str, stage: str, done: int, total: int) -> float:
    f = min(1.0, done / total) if total > 0 else 0.0
    if type_ == "dem":  # windows 0..0.95, then the COG copy
        return 0.95 * f if stage == "dem" else 0.95 + 0.05 * f
    return f


def _interrupted(reason: str, job_id: str) -> dict[str, Any]:
    return {
        "type": "urn:breakline:problem:job-interrupted",
        "title": "Job interrupted",
        "status": 503,
        "detail": reason,
        "instance": f"/v1/jobs/{job_id}",
    }


def _problem_dict(exc: Problem, job_id: str) -> dict[str, Any]:
    return {
        "type": "urn:breakline:problem:" + exc.kind,
        "title": exc.title,
        "status": exc.status_code,
        "detail": str(exc.detail),
        "instance": f"/v1/jobs/{job_id}",
        **exc.extra,
    }


def dumps(obj: Any) -> bytes:
    return orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)


# ---------------------------------------------------------------- runners


def make_runners(store: Any, settings: Any, metrics: Any) -> dict[str, Runner]:
    """The job runners for ``store`` (blocking; called in a worker thread)."""
    from . import builder
    from .errors import client_errors

    def surface_of(rec: JobRecord) -> Any:
        surface = store.load(rec.surface) if rec.surface else None
        if surface is None:
            raise Problem(404, "surface-not-found", f"no surface with id {rec.surface!r}", title="Surface not found")
        return surface

    def contours(mgr: JobManager, rec: JobRecord, hook: Callable[[str, int, int], None]) -> dict[str, Any]:
        surface = surface_of(rec)
        hook("contours", 0, 1)
        with client_errors():
            try:
                fc = surface.contours(**rec.params)
            except ImportError as exc:
                raise Problem(501, "not-available", f"a package is not installed on this server ({exc.name})") from exc
        hook("contours", 1, 1)
        return {"file": mgr.write_result(f"{rec.id}.geojson", dumps(fc)), "features": len(fc.get("features", []))}

    def dem(mgr: JobManager, rec: JobRecord, hook: Callable[[str, int, int], None]) -> dict[str, Any]:
        from breakline import rasters

        surface = surface_of(rec)
        resolution, crs = rec.params.get("resolution"), rec.params.get("crs")
        with client_errors():
            spec = rasters.grid_spec(rasters.surface_bounds(surface, crs), resolution, None, snap=resolution is not None)
            h, w = spec.shape
            if h * w > settings.max_raster_cells:
                raise Problem(
                    422,
                    "too-many-pixels",
                    f"params.resolution: {resolution} gives a {h} x {w} grid ({h * w} pixels), more than the "
                    f"limit of {settings.max_raster_cells} (BREAKLINE_MAX_RASTER_CELLS)",
                    title="Raster too large",
                )
            name = f"{rec.id}.tif"
            spec = surface.to_geotiff(mgr.path(name), resolution=resolution, crs=crs, progress=hook)
        h, w = spec.shape
        return {"file": name, "width": int(w), "height": int(h), "transform": list(spec.transform)[:6]}

    def build(mgr: JobManager, rec: JobRecord, hook: Callable[[str, int, int], None]) -> dict[str, Any]:
        src = mgr.path(f"{rec.id}.input.json")
        if not src.exists():
            raise Problem(500, "job-input-missing", "the job's input file is missing", title="Job input missing")
        body = src.read_bytes()
        options = dict(rec.params.get("options", {}))
        obj = builder.parse_json(body)
        n = builder.count_positions(obj)
        check_point_limit(
            n, settings.max_surface_points, "params.geojson", "coordinates", "surface", "BREAKLINE_MAX_SURFACE_POINTS"
        )
        hook("build", 0, 1)
        t0 = time.perf_counter()
        surface = builder.build_surface(obj, options)  # not interruptible
        metrics.build.observe(time.perf_counter() - t0)
        hook("build", 1, 1)  # raises Cancelled if cancelled meanwhile: nothing is stored
        name = obj.get("name") if isinstance(obj.get("name"), str) else None
        meta = builder.summary(surface)
        srec = store.create(
            surface, body, {**meta, "name": name, "created": builder.rfc3339_now(), "options": options}
        )
        return {"surface": srec.id}

    return {"contours": contours, "dem": dem, "build": build}
