"""Progress reporting for long work (rasters written window by window, ...).

Long-running functions take ``progress: ProgressHook | None`` and call it as
``progress(stage, done, total)`` after each step: ``stage`` is a short label
(``"dem"``), ``done`` the steps finished so far (0 before the first) and
``total`` the number of steps. That one signature serves both the terminal
(:class:`TerminalBar`) and, later, the HTTP job API (a hook that stores the
fraction in the job record). A hook must be cheap and must not raise.

No dependency: the bar is a few lines of text on stderr, drawn only when
stderr is a terminal, so piped or logged output stays clean.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["ProgressHook", "TerminalBar", "report"]

#: ``hook(stage, done, total)``; see the module docstring.
ProgressHook = Callable[[str, int, int], None]


def report(hook: ProgressHook | None, stage: str, done: int, total: int) -> None:
    """Call ``hook`` if there is one (lets callers skip the None check)."""
    if hook is not None:
        hook(stage, done, total)


class TerminalBar:
    """A progress bar on a terminal: ``dem [#######.....]  58%  7/12  3.1 s``.

    Callable as a :data:`ProgressHook`. Draws nothing unless ``stream``
    (default stderr) is a TTY or ``force`` is set; redraws at most every
    ``interval`` seconds (plus the last step of a stage); ends the line
    when a stage completes.
    """

    def __init__(
        self, stream: TextIO | None = None, width: int = 30, interval: float = 0.1, force: bool = False
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.interval = interval
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = force or bool(isatty is not None and isatty())
        self._stage: str | None = None
        self._start = 0.0
        self._last = 0.0

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if stage != self._stage:
            self._stage, self._start, self._last = stage, now, 0.0
        finished = total > 0 and done >= total
        if not finished and now - self._last < self.interval:
            return
        self._last = now
        frac = min(1.0, done / total) if total > 0 else 0.0
        fill = round(frac * self.width)
        bar = "#" * fill + "." * (self.width - fill)
        line = f"\r{stage} [{bar}] {frac:4.0%}  {done}/{total}  {now - self._start:.1f} s"
        self.stream.write(line + ("\n" if finished else ""))
        self.stream.flush()
        if finished:
            self._stage = None
