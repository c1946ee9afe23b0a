"""The job workers of one server process: threads that claim and run jobs, liveness, recovery, cleanup.

A worker thread claims the oldest queued job (:meth:`JobQueue.claim`) and
records this process as the job's ``owner`` (host, pid, process start
time). A submit in this process wakes a worker at once; idle workers also
look for jobs every ``poll_interval`` seconds, so a job queued by a busy
(or crashed) process is taken by another. Workers over the queue's
``max_running`` cap stay idle and look again (at once when one of their
process's jobs ends, else every ``poll_interval``). A job of a crashed
process holds its place until recovery marks it failed (a few seconds).

Cancellation is cooperative: ``DELETE`` on a queued job cancels it at once;
on a running job it sets ``cancel_requested`` in the row (and a flag, when
the job runs in this process), which the progress hook sees at its next
step (the row is read at least every 0.25 s), raising :class:`Cancelled`.
Work between two steps cannot be interrupted; a job cancelled after its
last step ends ``cancelled`` with its result discarded (nothing is stored).

Recovery (:meth:`JobWorkers.start`, and every few seconds after it): a job
left ``running`` by a process that is gone (not alive on this host, or,
for another host, no heartbeat in ``job_processes`` for 30 s) is marked
``failed`` with the reason "interrupted by server restart" (at start) or
"interrupted: its server process is gone"; it is not re-run: the client
may already have given up on it, and a ``build`` re-run would create a
surface nobody polls for. ``queued`` jobs stay queued and are taken,
oldest first. No job vanishes.

Retention (:meth:`JobWorkers.cleanup`, at start and every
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
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Protocol

from breakline.errors import BreaklineError

from ..db import Database, rfc3339, rfc3339_now
from ..errors import Problem, input_problem, problem_body
from .progress import Cancelled, ProgressHook, ProgressReporter
from .queue import JobQueue, JobRecord

__all__ = ["JobWorkers", "Liveness", "Runners"]

log = logging.getLogger("breakline_api.jobs")


class Runners(Protocol):
    """What the workers run jobs with (:class:`breakline_api.jobs.runners.JobRunners`)."""

    def run(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]: ...

    def discard(self, result: dict[str, Any]) -> None: ...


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


class Liveness:
    """Which server processes are alive: this one's ``owner`` name and the heartbeats in ``job_processes``.

    A process of this host is alive while its pid runs with the same start
    time; a process of another host while its heartbeat is younger than
    :attr:`STALE_AFTER`.
    """

    #: heartbeat period of a process; a process silent for STALE_AFTER is taken for dead
    HEARTBEAT = 2.0
    STALE_AFTER = 30.0

    def __init__(self, db: Database) -> None:
        self.db = db
        self.host = socket.gethostname()
        self.owner = f"{self.host}:{os.getpid()}:{_process_start(os.getpid())}"

    def beat(self) -> None:
        """Record that this process is alive now."""
        with self.db.transaction() as db:
            db.execute(
                "INSERT INTO job_processes (owner, heartbeat) VALUES (?, ?) "
                "ON CONFLICT (owner) DO UPDATE SET heartbeat = excluded.heartbeat",
                (self.owner, time.time()),
            )

    def leave(self) -> None:
        """Remove this process's heartbeat (a graceful stop)."""
        with self.db.transaction() as db:
            db.execute("DELETE FROM job_processes WHERE owner = ?", (self.owner,))

    def beats(self) -> dict[str, float]:
        with self.db.transaction() as db:
            return dict(db.execute("SELECT owner, heartbeat FROM job_processes").fetchall())

    def forget_silent(self, before: float) -> None:
        """Drop the heartbeats older than ``before`` (epoch seconds)."""
        with self.db.transaction() as db:
            db.execute("DELETE FROM job_processes WHERE heartbeat < ?", (before,))

    def process_gone(self, owner: str) -> bool:
        """True if ``owner`` (an :attr:`owner` string) is a process of this host that has exited.

        Conservative: a process of another host, or an owner string that
        cannot be read, is never taken for gone.
        """
        host, _, rest = owner.partition(":")
        pid, _, start = rest.partition(":")
        return host == self.host and pid.isdigit() and not _pid_alive(int(pid), start)

    def alive(self, owner: str | None, beats: dict[str, float], now: float) -> bool:
        if not owner:
            return False  # claimed before owners were recorded: by a process gone since
        host, _, rest = owner.partition(":")
        pid, _, start = rest.partition(":")
        if host == self.host and pid.isdigit():
            return _pid_alive(int(pid), start)
        return now - beats.get(owner, 0.0) < self.STALE_AFTER  # another host: by its heartbeat


def _instance(job_id: str) -> str:
    """The ``instance`` of a job's problem: the job's URL."""
    return f"/v1/jobs/{job_id}"


def interrupted(reason: str, job_id: str) -> dict[str, Any]:
    """The problem a job ends with when its process stopped running it."""
    return {
        "type": "urn:breakline:problem:job-interrupted",
        "title": "Job interrupted",
        "status": 503,
        "detail": reason,
        "instance": _instance(job_id),
    }


def _internal(exc: Exception, job_id: str) -> dict[str, Any]:
    return {
        "type": "urn:breakline:problem:internal-error",
        "title": "Internal Server Error",
        "status": 500,
        "detail": f"the job failed: {type(exc).__name__}; the error is logged",
        "instance": _instance(job_id),
    }


class JobWorkers:
    """The worker threads of this process over ``jobs`` (see the module doc).

    Args:
        jobs: the queue.
        runners: what runs each job.
        liveness: this process's name and the others' heartbeats.
        workers: worker threads of this process.
        retention: seconds a finished job (row and result files) is kept.
        cleanup_interval: seconds between expired-job cleanups.
        poll_interval: seconds an idle worker waits before looking for
            jobs queued by another process.
    """

    def __init__(
        self,
        jobs: JobQueue,
        runners: Runners,
        liveness: Liveness,
        workers: int = 2,
        retention: float = 7 * 24 * 3600.0,
        cleanup_interval: float = 60.0,
        poll_interval: float = 1.0,
    ) -> None:
        self.jobs = jobs
        self.files = jobs.files
        self.runners = runners
        self.liveness = liveness
        self.owner = liveness.owner
        self.workers = workers
        self.retention = retention
        self.cleanup_interval = cleanup_interval
        self.poll_interval = poll_interval
        self._wake: queue.Queue[bool | None] = queue.Queue()  # a token per submitted job
        self._lock = threading.Lock()
        self._cancel: dict[str, threading.Event] = {}  # running jobs of this process
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        jobs.subscribe(self)

    # ------------------------------------------------------------ queue events

    def job_submitted(self) -> None:
        self._wake.put(True)

    def cancel_requested(self, job_id: str) -> None:
        with self._lock:
            ev = self._cancel.get(job_id)
        if ev is not None:
            ev.set()

    # ------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Recover the jobs of dead processes, drop expired ones, then start the workers."""
        self.liveness.beat()
        self.recover("interrupted by server restart")
        self.cleanup()
        queued = self.jobs.count("queued")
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
            self.jobs.update(
                job_id,
                ("running",),
                status="failed",
                finished=rfc3339_now(),
                error=json.dumps(interrupted("interrupted by server shutdown", job_id)),
            )
        self.liveness.leave()

    # ------------------------------------------------------------ maintenance

    def recover(self, reason: str) -> int:
        """Fail the running jobs whose process is gone (crashed, killed, restarted); their number."""
        now = time.time()
        rows = self.jobs.running()
        beats = self.liveness.beats()
        dead = [(job_id, owner) for job_id, owner in rows if not self.liveness.alive(owner, beats, now)]
        failed = 0
        for job_id, owner in dead:
            failed += self.jobs.fail_orphan(job_id, owner, interrupted(reason, job_id))
            self.files.remove_input(job_id)
            self.files.remove_scratch(job_id)
        if failed:
            log.warning("jobs: %d job(s) of a process that is gone marked failed", failed)
        self.liveness.forget_silent(now - 10 * self.liveness.STALE_AFTER)  # processes silent for long
        return failed

    def cleanup(self) -> int:
        """Delete finished jobs older than the retention, with their files; their number."""
        cutoff = rfc3339(datetime.fromtimestamp(time.time() - self.retention, UTC))
        rows = self.jobs.delete_finished(cutoff)
        for job_id, result in rows:  # the rows are gone first: a result is never half there
            self.files.remove_job(job_id, result)
        if rows:
            log.info("jobs: %d finished job(s) past the retention of %g s deleted", len(rows), self.retention)
        # files left by a crash between those two steps (not a build input being submitted now)
        self.files.remove_strays(self.jobs.ids(), time.time() - max(600.0, self.cleanup_interval))
        return len(rows)

    def _maintain(self) -> None:
        """Heartbeat, recovery of dead processes' jobs and cleanup, until stopped."""
        next_cleanup = time.monotonic() + self.cleanup_interval
        while not self._stopping.wait(min(self.liveness.HEARTBEAT, self.cleanup_interval)):
            try:
                self.liveness.beat()
                self.recover("interrupted: its server process is gone")
                if time.monotonic() >= next_cleanup:
                    next_cleanup = time.monotonic() + self.cleanup_interval
                    self.cleanup()
            except Exception:  # never let maintenance die
                log.exception("jobs: maintenance failed; retrying")

    # ------------------------------------------------------------ workers

    def _work(self) -> None:
        while not self._stopping.is_set():
            try:
                job_id = self.jobs.claim(self.owner)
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

    def _report(self, job_id: str) -> Callable[[float | None, str], bool]:
        return lambda frac, stage: self.jobs.report(job_id, self.owner, frac, stage)

    def _run(self, job_id: str) -> None:
        ev = threading.Event()
        with self._lock:
            self._cancel[job_id] = ev
        try:
            rec = self.jobs.get(job_id)
            assert rec is not None
            if rec.cancel_requested:
                ev.set()
            hook = ProgressReporter(job_id, rec.type, self._report(job_id), ev)
            try:
                result = self.runners.run(rec, hook)
            except Cancelled:
                self._end_cancelled(job_id)
                return
            except Problem as exc:
                self._fail(job_id, problem_body(exc, _instance(job_id)))
                return
            except BreaklineError as exc:  # the job's input is bad
                self._fail(job_id, problem_body(input_problem(exc), _instance(job_id)))
                return
            except Exception as exc:
                log.exception("job %s (%s) failed", job_id, rec.type)
                self._fail(job_id, _internal(exc, job_id))
                return
            if ev.is_set() or self.jobs.report(job_id, self.owner, None, ""):  # too late to interrupt: discard
                self.runners.discard(result)
                self._end_cancelled(job_id)
                return
            self.jobs.update(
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
            self.files.remove_input(job_id)

    def _end_cancelled(self, job_id: str) -> None:
        rec = self.jobs.get(job_id)
        if rec is not None and not rec.cancel_requested:  # stopped by a shutdown, not by the client
            self._fail(job_id, interrupted("interrupted by server shutdown", job_id))
            return
        self.jobs.update(job_id, ("running",), status="cancelled", finished=rfc3339_now())

    def _fail(self, job_id: str, problem: dict[str, Any]) -> None:
        self.jobs.update(job_id, ("running",), status="failed", finished=rfc3339_now(), error=json.dumps(problem))
