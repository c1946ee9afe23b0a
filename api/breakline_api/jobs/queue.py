"""The job queue: the ``jobs`` table of the data dir's SQLite database and the job files beside it.

A job row is committed before :meth:`JobQueue.submit` returns (so the job
is visible on the first poll). Several server processes share the table:
it is the queue. A claim takes the oldest queued job with one
``UPDATE ... WHERE status = 'queued'`` under the write lock, so exactly one
process runs each job; with ``max_running`` the same statement counts the
running jobs of all processes, so the cap and the claim are one atomic
step and no two processes can both take the last place. The queue limit
(``max_queued``) counts queued rows of all processes in the same write
transaction as the insert.

A job's files live in ``jobs/`` of the data dir: ``<id>.input.json`` (a
build's input, until the job ends), ``<id>.geojson`` / ``<id>.tif`` (the
results) and ``.<id>.*`` (a DEM's scratch files while it is written).
"""

from __future__ import annotations

import json
import logging
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from breakline.atomic import sweep_stale_temps, write_bytes_atomic

from ..db import JOBS, Database, rfc3339_now
from ..errors import Problem

__all__ = ["FINISHED", "JobFiles", "JobQueue", "JobRecord", "QueueEvents", "QueueFull"]

log = logging.getLogger("breakline_api.jobs")

_COLUMNS = (
    "id, type, surface, params, status, progress, stage, created, started, finished, error, result, cancel_requested"
)
FINISHED = frozenset({"succeeded", "failed", "cancelled"})

#: (id, owner) of running jobs; (id, result) of deleted ones
Owners = list[tuple[str, str | None]]
Results = list[tuple[str, dict[str, Any] | None]]


class QueueFull(Problem):
    """429: the queue holds ``max_queued`` jobs already."""

    def __init__(self, max_queued: int) -> None:
        super().__init__(
            429,
            "too-many-jobs",
            f"{max_queued} jobs are waiting already (BREAKLINE_MAX_QUEUED_JOBS); retry later",
            title="Too many jobs",
            headers={"Retry-After": "5"},
        )


@dataclass(frozen=True)
class JobRecord:
    """One row of the ``jobs`` table."""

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
    def from_row(cls, row: tuple[Any, ...]) -> JobRecord:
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


class JobFiles:
    """The job files in ``dir`` (created if missing; temporary files of interrupted writes swept)."""

    def __init__(self, dir: Path) -> None:
        self.dir = Path(dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        for tmp in sweep_stale_temps(self.dir):
            log.warning("removed %s, left by an interrupted write", tmp)

    def path(self, name: str) -> Path:
        return self.dir / name

    def input(self, job_id: str) -> Path:
        """A build job's input (the FeatureCollection), kept until the job ends."""
        return self.path(f"{job_id}.input.json")

    def write(self, name: str, data: bytes) -> str:
        """Write a result file atomically; its name."""
        write_bytes_atomic(self.path(name), data)
        return name

    def remove_input(self, job_id: str) -> None:
        self.input(job_id).unlink(missing_ok=True)

    def remove_scratch(self, job_id: str) -> None:
        """A DEM's scratch files, left by a process that stopped while writing it."""
        for scratch in self.dir.glob(f".{job_id}.*"):
            scratch.unlink(missing_ok=True)

    def remove_job(self, job_id: str, result: dict[str, Any] | None) -> None:
        """Every file of a deleted job (its input, its results)."""
        names = {f"{job_id}.geojson", f"{job_id}.tif", f"{job_id}.input.json"}
        file = (result or {}).get("file")
        if isinstance(file, str):
            names.add(file)
        for name in names:
            self.path(name).unlink(missing_ok=True)

    def remove_strays(self, known: set[str], older_than: float) -> None:
        """Files of no ``known`` job last changed before ``older_than`` (epoch seconds): left by a crash."""
        for p in self.dir.iterdir():
            job_id = p.name.lstrip(".").split(".", 1)[0]
            try:
                if job_id not in known and p.is_file() and p.stat().st_mtime < older_than:
                    p.unlink(missing_ok=True)
            except FileNotFoundError:
                pass


class QueueEvents(Protocol):
    """What the job workers of this process hear from the queue (so they need not wait for their next poll)."""

    def job_submitted(self) -> None: ...

    def cancel_requested(self, job_id: str) -> None: ...


class JobQueue:
    """The jobs of a data dir (see the module doc).

    Args:
        db: the data dir's database (the table is created if missing).
        files: the job files.
        max_queued: jobs waiting at most (all processes); :meth:`submit`
            raises :class:`QueueFull` beyond.
        max_running: jobs running at once, all processes together (None:
            no cap but the workers of each process).
    """

    def __init__(self, db: Database, files: JobFiles, max_queued: int = 100, max_running: int | None = None) -> None:
        self.db = db
        self.files = files
        self.max_queued = max_queued
        self.max_running = max_running
        self._listeners: list[QueueEvents] = []
        db.create(JOBS)
        db.add_column("jobs", "owner", "TEXT")  # a data dir from before several processes

    def subscribe(self, listener: QueueEvents) -> None:
        """Tell ``listener`` of this process's submits and cancels."""
        self._listeners.append(listener)

    # ------------------------------------------------------------ reading

    def get(self, job_id: str) -> JobRecord | None:
        with self.db.transaction() as db:
            row = db.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ?", (job_id,)).fetchone()
        return JobRecord.from_row(row) if row else None

    def list(
        self,
        limit: int = 100,
        offset: int = 0,
        status: str | Sequence[str] | None = None,
        types: Sequence[str] | None = None,
    ) -> tuple[list[JobRecord], int]:
        """Jobs newest first (``created``, then id, descending), optionally of some statuses and types; and their total."""
        clauses: list[str] = []
        args: list[Any] = []
        for column, values in (("status", [status] if isinstance(status, str) else status), ("type", types)):
            if values is not None:
                clauses.append(f"{column} IN ({', '.join('?' * len(values))})" if values else "0")
                args += list(values)
        where = f"WHERE {' AND '.join(clauses)}" if clauses else ""
        with self.db.transaction() as db:
            rows = db.execute(
                f"SELECT {_COLUMNS} FROM jobs {where} ORDER BY created DESC, id DESC LIMIT ? OFFSET ?",
                [*args, limit, offset],
            ).fetchall()
            total = int(db.execute(f"SELECT COUNT(*) FROM jobs {where}", args).fetchone()[0])
        return [JobRecord.from_row(r) for r in rows], total

    def count(self, status: str) -> int:
        with self.db.transaction() as db:
            return int(db.execute("SELECT COUNT(*) FROM jobs WHERE status = ?", (status,)).fetchone()[0])

    def ids(self) -> set[str]:
        with self.db.transaction() as db:
            return {r[0] for r in db.execute("SELECT id FROM jobs")}

    def running(self) -> Owners:
        """(id, owner) of every running job (of all processes)."""
        with self.db.transaction() as db:
            return [(str(i), o) for i, o in db.execute("SELECT id, owner FROM jobs WHERE status = 'running'")]

    # ------------------------------------------------------------ submitting, cancelling

    def submit(self, type_: str, surface: str | None, params: dict[str, Any], inputs: bytes | None = None) -> JobRecord:
        """Queue a job; the row is committed when this returns. Raises :class:`QueueFull`."""
        job_id = uuid.uuid4().hex
        try:
            if inputs is not None:
                write_bytes_atomic(self.files.input(job_id), inputs)
            with self.db.write() as db:  # the count and the insert in one write transaction: exact across processes
                waiting = int(db.execute("SELECT COUNT(*) FROM jobs WHERE status = 'queued'").fetchone()[0])
                if waiting >= self.max_queued:
                    raise QueueFull(self.max_queued)
                db.execute(
                    "INSERT INTO jobs (id, type, surface, params, status, progress, created) "
                    "VALUES (?, ?, ?, ?, 'queued', 0.0, ?)",
                    (job_id, type_, surface, json.dumps(params), rfc3339_now()),
                )
        except BaseException:
            self.files.remove_input(job_id)
            raise
        for listener in self._listeners:
            listener.job_submitted()
        rec = self.get(job_id)
        assert rec is not None
        return rec

    def cancel(self, job_id: str) -> JobRecord | None:
        """Cancel a queued job now, or ask a running one to stop; None if there is no such job.

        A running job sees the request at its next progress step (a job of
        another process reads the row's ``cancel_requested``).
        """
        rec = self.get(job_id)
        if rec is None or rec.status in FINISHED:
            return rec
        if rec.status == "queued" and self.update(
            job_id, ("queued",), status="cancelled", finished=rfc3339_now(), cancel_requested=1
        ):
            self.files.remove_input(job_id)
            return self.get(job_id)
        self.update(job_id, ("running",), cancel_requested=1)
        for listener in self._listeners:
            listener.cancel_requested(job_id)
        return self.get(job_id)

    def cancel_for_surface(self, surface_id: str) -> tuple[str, ...]:
        """:meth:`cancel` every queued or running job of a surface (its deletion); their ids.

        A job that finishes before its cancel request is read keeps its
        result; one that sees the request ends ``cancelled`` with its
        result discarded (see :mod:`.worker`).
        """
        with self.db.transaction() as db:
            ids = tuple(
                str(r[0])
                for r in db.execute(
                    "SELECT id FROM jobs WHERE surface = ? AND status IN ('queued', 'running')", (surface_id,)
                )
            )
        for job_id in ids:
            self.cancel(job_id)
        return ids

    # ------------------------------------------------------------ running

    def update(self, job_id: str, where_status: tuple[str, ...] | None = None, **fields: Any) -> bool:
        """Set ``fields`` of a job (only while its status is one of ``where_status``); True if it was updated."""
        sets = ", ".join(f"{k} = ?" for k in fields)
        sql = f"UPDATE jobs SET {sets} WHERE id = ?"
        args: list[Any] = [*fields.values(), job_id]
        if where_status:
            sql += f" AND status IN ({', '.join('?' * len(where_status))})"
            args += list(where_status)
        with self.db.transaction() as db:
            return bool(db.execute(sql, args).rowcount > 0)

    def claim(self, owner: str) -> str | None:
        """Take the oldest queued job (of any process) for ``owner``; None if there is none (or no place).

        One ``UPDATE ... WHERE status = 'queued'`` under the write lock: of
        several processes (or threads) racing for a job exactly one gets it.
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
        with self.db.write() as db:  # the start time is taken with the write lock held
            row = db.execute(sql + " RETURNING id", (rfc3339_now(), owner, *cap)).fetchone()
        return str(row[0]) if row else None

    def report(self, job_id: str, owner: str, frac: float | None, stage: str) -> bool:
        """Store a running job's progress (``frac`` None: only look); True if it is to stop.

        To stop: cancellation was requested, or the job is no longer
        ``owner``'s running job (marked failed by a recovery meanwhile).
        """
        with self.db.transaction() as db:
            if frac is None:
                row = db.execute(
                    "SELECT cancel_requested FROM jobs WHERE id = ? AND status = 'running' AND owner = ?",
                    (job_id, owner),
                ).fetchone()
            else:
                row = db.execute(
                    "UPDATE jobs SET progress = ?, stage = ? WHERE id = ? AND status = 'running' AND owner = ? "
                    "RETURNING cancel_requested",
                    (frac, stage, job_id, owner),
                ).fetchone()
        return row is None or bool(row[0])

    def fail_orphan(self, job_id: str, owner: str | None, problem: dict[str, Any]) -> int:
        """Mark failed a running job of ``owner`` (a process that is gone); 1 if it was, else 0."""
        with self.db.transaction() as db:
            return int(
                db.execute(
                    "UPDATE jobs SET status = 'failed', finished = ?, error = ? "
                    "WHERE id = ? AND status = 'running' AND owner IS ?",
                    (rfc3339_now(), json.dumps(problem), job_id, owner),
                ).rowcount
            )

    def delete(self, job_id: str) -> bool:
        """Delete a finished job, row then files (a dismissed job); False if it is not there or not finished."""
        with self.db.transaction() as db:
            row = db.execute(
                "DELETE FROM jobs WHERE id = ? AND status IN ('succeeded', 'failed', 'cancelled') RETURNING result",
                (job_id,),
            ).fetchone()
        if row is None:
            return False
        self.files.remove_job(job_id, json.loads(row[0]) if row[0] else None)
        return True

    def delete_finished(self, before: str) -> Results:
        """Delete the jobs finished before ``before`` (a timestamp); their (id, result)."""
        with self.db.transaction() as db:
            rows = db.execute(
                "DELETE FROM jobs WHERE status IN ('succeeded', 'failed', 'cancelled') AND finished < ? "
                "RETURNING id, result",
                (before,),
            ).fetchall()
        return [(str(job_id), json.loads(result) if result else None) for job_id, result in rows]
