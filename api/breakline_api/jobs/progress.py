"""A running job's progress: the stages' shares of it, and the hook a runner reports its steps to.

A runner calls its hook with ``(stage, done, total)``: ``dem`` per raster
window, ``contours`` per batch of levels, ``build`` per stage of the build
(see :data:`STAGES`). The fraction stored never decreases and is 1 when the
job succeeds. The hook is also where a job stops: it raises
:class:`Cancelled` once the job was cancelled (or the server stops).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from breakline.progress import ProgressHook

__all__ = ["STAGES", "Cancelled", "ProgressHook", "ProgressReporter", "fraction"]


#: the share of a job's progress each stage takes, in order: (type, stage) -> (from, to)
STAGES: dict[tuple[str, str], tuple[float, float]] = {
    ("dem", "dem"): (0.0, 0.95),  # raster windows
    ("dem", "cog"): (0.95, 1.0),  # the COG copy
    ("contours", "load"): (0.0, 0.05),
    ("contours", "contours"): (0.05, 0.95),  # batches of levels
    ("contours", "write"): (0.95, 1.0),
    ("build", "parse"): (0.0, 0.1),
    ("build", "triangulate"): (0.1, 0.85),  # one call into the core: not divided further
    ("build", "store"): (0.85, 1.0),
}


class Cancelled(Exception):
    """Raised by a job's progress hook when the job was cancelled (or the server stops)."""


def fraction(type_: str, stage: str, done: int, total: int) -> float:
    """Overall progress of a ``type_`` job at ``done`` of ``total`` steps of ``stage``."""
    f = min(1.0, done / total) if total > 0 else 0.0
    lo, hi = STAGES.get((type_, stage), (0.0, 1.0))
    return lo + (hi - lo) * f


class ProgressReporter:
    """The progress hook of one running job.

    Writes the fraction when it grew (at most every 0.05 s, and always near
    the end) and otherwise looks at the row at least every 0.25 s, so a
    cancel through another process is seen within that time.

    Args:
        job_id: the job.
        job_type: its type (the stages' shares, :data:`STAGES`).
        report: ``report(frac or None, stage) -> stop?`` stores the
            progress (None: only looks) and says whether the job is to stop.
        stop: set when this process stops the job (cancel, shutdown).
    """

    #: seconds between two progress writes, and between two looks at the row
    WRITE_EVERY = 0.05
    LOOK_EVERY = 0.25

    def __init__(
        self, job_id: str, job_type: str, report: Callable[[float | None, str], bool], stop: threading.Event
    ) -> None:
        self.job_id = job_id
        self.job_type = job_type
        self.report = report
        self.stop = stop
        self.last = 0.0
        self.written = 0.0
        self.looked = time.monotonic()

    def __call__(self, stage: str, done: int, total: int) -> None:
        if self.stop.is_set():
            raise Cancelled(self.job_id)
        frac = fraction(self.job_type, stage, done, total)
        now = time.monotonic()
        write = frac > self.last and (now - self.written > self.WRITE_EVERY or frac >= 0.99)
        if write or now - self.looked > self.LOOK_EVERY:  # cancelled through another process?
            if write:
                self.last, self.written = frac, now
            self.looked = now
            if self.report(frac if write else None, stage):
                self.stop.set()
                raise Cancelled(self.job_id)
