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

Several server processes (``breakline serve --workers N``) share the
table: it is the queue. A worker thread claims the oldest queued job with
one ``UPDATE ... WHERE status = 'queued'`` inside a ``BEGIN IMMEDIATE``
transaction, so exactly one process runs each job, and records itself as
the job's ``owner`` (host, pid, process start time). A submit wakes a
worker of its own process at once; idle workers also look for jobs every
``poll_interval`` seconds, so a job queued by a busy (or crashed) process
is taken by another. The queue limit counts queued rows of all processes.

``max_running`` (``BREAKLINE_MAX_RUNNING_JOBS``) caps the jobs running at
once in all processes together: the claim's ``UPDATE`` also requires
fewer than ``max_running`` rows ``running``, evaluated in the same
write transaction, so no two processes can both take the last place.
Workers over the cap stay idle and look again (at once when one of their
process's jobs ends, else every ``poll_interval``). A job of a crashed
process holds its place until recovery marks it failed (a few seconds).

Progress: the runner's hook is called with ``(stage, done, total)``;
``dem`` per raster window, ``contours`` per batch of levels, ``build``
per stage of the build (see :func:`_fraction`). The fraction stored never
decreases and is 1 when the job succeeds.

Cancellation is cooperative: ``DELETE`` on a queued job cancels it at once;
on a running job it sets ``cancel_requested`` in the row (and a flag, when
the job runs in the same process), which the progress hook sees at its
next step (the row is read at least every 0.25 s), raising
:class:`Cancelled`. Work between two steps cannot be interrupted; a job
cancelled after its last step ends ``cancelled`` with its result
discarded (nothing is stored).

Recovery (:meth:`JobManager.start`, and every few seconds after it): a job
left ``running`` by a process that is gone (not alive on this host, or,
for another host, no heartbeat in ``job_processes`` for 30 s) is marked
``failed`` with the reason "interrupted by server restart" (at start) or
"interrupted: its server process is gone"; it is not re-run: the client
may already have given up on it, and a ``build`` re-run would create a
surface nobody polls for. ``queued`` jobs stay queued and are taken,
oldest first. No job vanishes.

Retention (:meth:`JobManager.cleanup`, at start and every
``cleanup_interval``): a finished job is deleted, row and result files,
``retention`` seconds after it finished (a ``build`` job's surface stays:
it is a stored surface like any other). Then ``GET /v1/jobs/{id}`` is 404.

A graceful shutdown interrupts the running jobs of the process at their
next progress step and marks them ``failed`` with "interrupted by server
shutdown"; queued jobs stay queued for the next start.
"""

from __future__ import annotations

import json
import logging
import os
import queue
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import closing, contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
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
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    owner TEXT
);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs (status, created);
CREATE TABLE IF NOT EXISTS job_processes (
    owner TEXT PRIMARY KEY,
    heartbeat REAL NOT NULL
);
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


def _process_start(pid: int) -> str:
    """A token that tells a process from a later one with the same pid ("" where unknown)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return ""
    return stat.rsplit(")", 1)[1].split()[19]  # field 22: start time in clock ticks since boot


def _pid_alive(pid: int, start: str) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # exists, owned by someone else
    return not start or _process_start(pid) == start


class JobManager:
    """The job queue shared by the server processes on one data dir (see the module doc).

    Args:
        data_dir: the store's data dir (``breakline.sqlite3`` and ``jobs/``).
        runners: ``{type: runner}``; a runner does the work and returns the
            result dict (file names relative to ``jobs/``, ids).
        workers: worker threads of this process.
        max_queued: jobs waiting at most (all processes); :meth:`submit`
            raises :class:`QueueFull` beyond.
        max_running: jobs running at once, all processes together (None:
            no cap but ``workers`` per process).
        retention: seconds a finished job (row and result files) is kept.
        cleanup_interval: seconds between expired-job cleanups.
        poll_interval: seconds an idle worker waits before looking for
            jobs queued by another process.
    """

    #: heartbeat period of a process; a process silent for STALE_AFTER is taken for dead
    HEARTBEAT = 2.0
    STALE_AFTER = 30.0

    def __init__(
        self,
        data_dir: Path,
        runners: dict[str, Runner],
        workers: int = 2,
        max_queued: int = 100,
        max_running: int | None = None,
        retention: float = 7 * 24 * 3600.0,
        cleanup_interval: float = 60.0,
        poll_interval: float = 1.0,
    ) -> None:
        self.data_dir = Path(data_dir)
        self.dir = self.data_dir / "jobs"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.db_path = self.data_dir / "breakline.sqlite3"
        self.runners = runners
        self.workers = workers
        self.max_queued = max_queued
        self.max_running = max_running
        self.retention = retention
        self.cleanup_interval = cleanup_interval
        self.poll_interval = poll_interval
        self.host = socket.gethostname()
        self.owner = f"{self.host}:{os.getpid()}:{_process_start(os.getpid())}"
        self._wake: queue.Queue[bool | None] = queue.Queue()  # a token per submitted job
        self._lock = threading.Lock()
        self._cancel: dict[str, threading.Event] = {}  # running jobs of this process
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        #: deletes a stored surface (a cancelled build's, when it could not be interrupted)
        self.discard_surface: Callable[[str], Any] | None = None
        with self._db() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)
            columns = {row[1] for row in db.execute("PRAGMA table_info(jobs)")}
            if "owner" not in columns:  # a data dir from before several processes
                try:
                    db.execute("ALTER TABLE jobs ADD COLUMN owner TEXT")
                except sqlite3.OperationalError:  # another process added it just now
                    pass

    # ------------------------------------------------------------ database

    @contextmanager
    def _db(self) -> Iterator[sqlite3.Connection]:
        with closing(sqlite3.connect(self.db_path, timeout=30)) as conn, conn:
            yield conn

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction that holds the database's write lock from its start."""
        with closing(sqlite3.connect(self.db_path, timeout=30, isolation_level=None)) as conn:
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
            except BaseException:
                conn.execute("ROLLBACK")
                raise
            conn.execute("COMMIT")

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
        """Recover the jobs of dead processes, drop expired ones, then start the workers."""
        self._heartbeat()
        self.recover("interrupted by server restart")
        self.cleanup()
        with self._db() as db:
            queued = int(db.execute("SELECT COUNT(*) FROM jobs WHERE status = 'queued'").fetchone()[0])
        if queued:
            log.info("jobs: %d queued job(s) waiting", queued)
        for i in range(self.workers):
            t = threading.Thread(target=self._work, name=f"breakline-job-{i}", daemon=True)
            t.start()
            self._threads.append(t)
        t = threading.Thread(target=self._maintain, name="breakline-job-maintenance", daemon=True)
        t.start()
        self._threads.append(t)

    def stop(self, timeout: float = 10.0) -> None:
        """Interrupt running jobs (at their next progress step), stop the workers."""
        self._stopping.set()
        with self._lock:
            for ev in self._cancel.values():
                ev.set()
        for _ in range(self.workers):
            self._wake.put(None)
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
        with self._db() as db:
            db.execute("DELETE FROM job_processes WHERE owner = ?", (self.owner,))

    # ------------------------------------------------------------ maintenance

    def _heartbeat(self) -> None:
        with self._db() as db:
            db.execute(
                "INSERT INTO job_processes (owner, heartbeat) VALUES (?, ?) "
                "ON CONFLICT (owner) DO UPDATE SET heartbeat = excluded.heartbeat",
                (self.owner, time.time()),
            )

    def process_gone(self, owner: str) -> bool:
        """True if ``owner`` (an :attr:`owner` string) is a process of this host that has exited.

        Conservative: a process of another host, or an owner string that
        cannot be read, is never taken for gone.
        """
        host, _, rest = owner.partition(":")
        pid, _, start = rest.partition(":")
        return host == self.host and pid.isdigit() and not _pid_alive(int(pid), start)

    def _owner_alive(self, owner: str | None, beats: dict[str, float], now: float) -> bool:
        if not owner:
            return False  # claimed before owners were recorded: by a process gone since
        host, _, rest = owner.partition(":")
        pid, _, start = rest.partition(":")
        if host == self.host and pid.isdigit():
            return _pid_alive(int(pid), start)
        return now - beats.get(owner, 0.0) < self.STALE_AFTER  # another host: by its heartbeat

    def recover(self, reason: str) -> int:
        """Fail the running jobs whose process is gone (crashed, killed, restarted); their number."""
        now = time.time()
        with self._db() as db:
            rows = db.execute("SELECT id, owner FROM jobs WHERE status = 'running'").fetchall()
            beats = dict(db.execute("SELECT owner, heartbeat FROM job_processes").fetchall())
        dead = [(job_id, owner) for job_id, owner in rows if not self._owner_alive(owner, beats, now)]
        failed = 0
        for job_id, owner in dead:
            with self._db() as db:
                failed += db.execute(
                    "UPDATE jobs SET status = 'failed', finished = ?, error = ? "
                    "WHERE id = ? AND status = 'running' AND owner IS ?",
                    (rfc3339_now(), json.dumps(_interrupted(reason, job_id)), job_id, owner),
                ).rowcount
            self._cleanup_inputs(job_id)
            for scratch in self.dir.glob(f".{job_id}.*"):  # a DEM's scratch files
                scratch.unlink(missing_ok=True)
        if failed:
            log.warning("jobs: %d job(s) of a process that is gone marked failed", failed)
        with self._db() as db:  # forget processes silent for long
            db.execute("DELETE FROM job_processes WHERE heartbeat < ?", (now - 10 * self.STALE_AFTER,))
        return failed

    def cleanup(self) -> int:
        """Delete finished jobs older than the retention, with their files; their number."""
        cutoff = datetime.fromtimestamp(time.time() - self.retention, UTC)
        cutoff_s = cutoff.isoformat(timespec="microseconds").replace("+00:00", "Z")
        with self._db() as db:
            rows = db.execute(
                "DELETE FROM jobs WHERE status IN ('succeeded', 'failed', 'cancelled') AND finished < ? "
                "RETURNING id, result",
                (cutoff_s,),
            ).fetchall()
        for job_id, result in rows:  # the rows are gone first: a result is never half there
            names = {f"{job_id}.geojson", f"{job_id}.tif", f"{job_id}.input.json"}
            if result:
                file = json.loads(result).get("file")
                if isinstance(file, str):
                    names.add(file)
            for name in names:
                self.path(name).unlink(missing_ok=True)
        if rows:
            log.info("jobs: %d finished job(s) past the retention of %g s deleted", len(rows), self.retention)
        # files left by a crash between those two steps (not a build input being submitted now)
        with self._db() as db:
            known = {r[0] for r in db.execute("SELECT id FROM jobs")}
        old = time.time() - max(600.0, self.cleanup_interval)
        for p in self.dir.iterdir():
            job_id = p.name.lstrip(".").split(".", 1)[0]
            try:
                if job_id not in known and p.is_file() and p.stat().st_mtime < old:
                    p.unlink(missing_ok=True)
            except FileNotFoundError:
                pass
        return len(rows)

    def _maintain(self) -> None:
        """Heartbeat, recovery of dead processes' jobs and cleanup, until stopped."""
        next_cleanup = time.monotonic() + self.cleanup_interval
        while not self._stopping.wait(min(self.HEARTBEAT, self.cleanup_interval)):
            try:
                self._heartbeat()
                self.recover("interrupted: its server process is gone")
                if time.monotonic() >= next_cleanup:
                    next_cleanup = time.monotonic() + self.cleanup_interval
                    self.cleanup()
            except Exception:  # never let maintenance die
                log.exception("jobs: maintenance failed; retrying")

    # ------------------------------------------------------------ API

    def submit(self, type_: str, surface: str | None, params: dict[str, Any], inputs: bytes | None = None) -> JobRecord:
        """Queue a job; the row is committed when this returns. Raises :class:`QueueFull`."""
        job_id = uuid.uuid4().hex
        try:
            if inputs is not None:
                write_bytes_atomic(self.path(f"{job_id}.input.json"), inputs)
            with self._write() as db:  # the count and the insert in one write transaction: exact across processes
                waiting = int(db.execute("SELECT COUNT(*) FROM jobs WHERE status = 'queued'").fetchone()[0])
                if waiting >= self.max_queued:
                    raise QueueFull
                db.execute(
                    "INSERT INTO jobs (id, type, surface, params, status, progress, created) "
                    "VALUES (?, ?, ?, ?, 'queued', 0.0, ?)",
                    (job_id, type_, surface, json.dumps(params), rfc3339_now()),
                )
        except BaseException:
            self._cleanup_inputs(job_id)
            raise
        self._wake.put(True)
        rec = self.get(job_id)
        assert rec is not None
        return rec

    def cancel(self, job_id: str) -> JobRecord | None:
        """Cancel a queued job now, or ask a running one to stop; None if there is no such job.

        A running job of another process sees the request at its next
        progress step (it reads the row's ``cancel_requested``).
        """
        rec = self.get(job_id)
        if rec is None or rec.status in FINISHED:
            return rec
        if rec.status == "queued" and self._update(
            job_id, ("queued",), status="cancelled", finished=rfc3339_now(), cancel_requested=1
        ):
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

    def _claim(self) -> str | None:
        """Take the oldest queued job (of any process) for this process; None if there is none (or no place).

        One ``UPDATE ... WHERE status = 'queued'`` under the write lock: of
        several processes (or threads) racing for a job exactly one gets it.
        With ``max_running``, the same statement counts the running jobs of
        all processes: the cap and the claim are one atomic step.
        """
        sql = (
            "UPDATE jobs SET status = 'running', started = ?, owner = ? "
            "WHERE id = (SELECT id FROM jobs WHERE status = 'queued' ORDER BY rowid LIMIT 1) "
            "AND status = 'queued'"
        )
        cap: tuple[int, ...] = ()
        if self.max_running is not None:
            sql += " AND (SELECT COUNT(*) FROM jobs WHERE status = 'running') < ?"
            cap = (self.max_running,)
        with self._write() as db:  # the start time is taken with the write lock held
            row = db.execute(sql + " RETURNING id", (rfc3339_now(), self.owner, *cap)).fetchone()
        return str(row[0]) if row else None

    def _work(self) -> None:
        while not self._stopping.is_set():
            try:
                job_id = self._claim()
            except sqlite3.Error:
                log.exception("jobs: cannot claim a job; retrying")
                job_id = None
            if job_id is None:
                try:
                    if self._wake.get(timeout=self.poll_interval) is None:
                        return
                except queue.Empty:
                    pass
                continue
            try:
                self._run(job_id)
            except Exception:  # never let a worker die
                log.exception("job %s: unexpected error in the worker", job_id)

    def _progress(self, job_id: str, frac: float | None, stage: str) -> bool:
        """Store progress (``frac`` None: only look); True if the job is to stop (cancelled, no longer ours)."""
        with self._db() as db:
            if frac is None:
                row = db.execute(
                    "SELECT cancel_requested FROM jobs WHERE id = ? AND status = 'running' AND owner = ?",
                    (job_id, self.owner),
                ).fetchone()
            else:
                row = db.execute(
                    "UPDATE jobs SET progress = ?, stage = ? WHERE id = ? AND status = 'running' AND owner = ? "
                    "RETURNING cancel_requested",
                    (frac, stage, job_id, self.owner),
                ).fetchone()
        return row is None or bool(row[0])

    def _run(self, job_id: str) -> None:
        ev = threading.Event()
        with self._lock:
            self._cancel[job_id] = ev
        try:
            rec = self.get(job_id)
            assert rec is not None
            if rec.cancel_requested:
                ev.set()
            state = {"last": 0.0, "t": 0.0, "checked": time.monotonic()}

            def hook(stage: str, done: int, total: int) -> None:
                if ev.is_set():
                    raise Cancelled(job_id)
                frac = _fraction(rec.type, stage, done, total)
                now = time.monotonic()
                write = frac > state["last"] and (now - state["t"] > 0.05 or frac >= 0.99)
                if write or now - state["checked"] > 0.25:  # cancelled through another process?
                    if write:
                        state["last"], state["t"] = frac, now
                    state["checked"] = now
                    if self._progress(job_id, frac if write else None, stage):
                        ev.set()
                        raise Cancelled(job_id)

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
            if ev.is_set() or self._progress(job_id, None, ""):  # could not be interrupted: discard the result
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


#: the share of a job's progress each stage takes, in order: (type, stage) -> (from, to)
_STAGES: dict[tuple[str, str], tuple[float, float]] = {
    ("dem", "dem"): (0.0, 0.95),  # raster windows
    ("dem", "cog"): (0.95, 1.0),  # the COG copy
    ("contours", "load"): (0.0, 0.05),
    ("contours", "contours"): (0.05, 0.95),  # batches of levels
    ("contours", "write"): (0.95, 1.0),
    ("build", "parse"): (0.0, 0.1),
    ("build", "triangulate"): (0.1, 0.85),  # one call into the core: not divided further
    ("build", "store"): (0.85, 1.0),
}


def _fraction(type_: str, stage: str, done: int, total: int) -> float:
    """Overall progress of a ``type_`` job at ``done`` of ``total`` steps of ``stage``."""
    f = min(1.0, done / total) if total > 0 else 0.0
    lo, hi = _STAGES.get((type_, stage), (0.0, 1.0))
    return lo + (hi - lo) * f


#: contour jobs trace their levels in about this many batches (one progress step each)
CONTOUR_BATCHES = 20


def _contours_in_batches(surface: Any, params: dict[str, Any], hook: Callable[[str, int, int], None]) -> Any:
    """``surface.contours(**params)``, traced a batch of levels at a time with a progress step per batch.

    Only for exact (``tin``) line contours over an interval: levels are
    traced independently there and the index flag depends on the level's
    value only, so the features, concatenated in level order, are those of
    one call. Everything else is one call.
    """
    from breakline.contours import contour_levels

    batchable = params.get("method", "tin") == "tin" and not params.get("filled") and params.get("levels") is None
    if not batchable or not surface.triangles.shape[0]:
        fc = surface.contours(**params)
        hook("contours", 1, 1)
        return fc
    z = surface.tin.z[surface.triangles]
    levels = contour_levels(float(z.min()), float(z.max()), float(params["interval"]), float(params.get("base", 0.0)))
    if levels.size <= 1:
        fc = surface.contours(**params)
        hook("contours", 1, 1)
        return fc
    size = -(-levels.size // CONTOUR_BATCHES)
    batches = [levels[i : i + size] for i in range(0, levels.size, size)]
    fc: dict[str, Any] | None = None
    features: list[Any] = []
    for k, batch in enumerate(batches):
        part = surface.contours(**{**params, "levels": batch.tolist()})
        features += part["features"]
        fc = fc if fc is not None else part
        hook("contours", k + 1, len(batches))
    assert fc is not None
    return {**fc, "features": features}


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
        hook("load", 0, 1)
        surface = surface_of(rec)
        hook("load", 1, 1)
        with client_errors():
            try:
                fc = _contours_in_batches(surface, rec.params, hook)
            except ImportError as exc:
                raise Problem(501, "not-available", f"a package is not installed on this server ({exc.name})") from exc
        hook("write", 0, 1)  # the last point a cancel stops the job (after it, the result is discarded)
        name = mgr.write_result(f"{rec.id}.geojson", dumps(fc))
        return {"file": name, "features": len(fc.get("features", []))}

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
        hook("parse", 0, 1)
        body = src.read_bytes()
        options = dict(rec.params.get("options", {}))
        obj = builder.parse_json(body)
        n = builder.count_positions(obj)
        check_point_limit(
            n, settings.max_surface_points, "params.geojson", "coordinates", "surface", "BREAKLINE_MAX_SURFACE_POINTS"
        )
        hook("parse", 1, 1)
        t0 = time.perf_counter()
        surface = builder.build_surface(obj, options)  # not interruptible
        metrics.build.observe(time.perf_counter() - t0)
        hook("triangulate", 1, 1)  # raises Cancelled if cancelled meanwhile: nothing is stored
        name = obj.get("name") if isinstance(obj.get("name"), str) else None
        meta = builder.summary(surface)
        hook("store", 0, 1)  # after this a cancel discards the stored surface
        srec = store.create(
            surface, body, {**meta, "name": name, "created": builder.rfc3339_now(), "options": options}
        )
        del obj, surface  # the store serves the surface from its file now
        builder.give_back_free_memory()
        return {"surface": srec.id}

    return {"contours": contours, "dem": dem, "build": build}
