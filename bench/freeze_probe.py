"""Detect moments when this machine stops running processes at all ("freezes").

    python -m bench.freeze_probe [--threshold-ms 4]

A process that asks for 1 ms sleeps, at real-time priority (SCHED_FIFO) when
it may, and records every wake-up that comes more than ``threshold`` late:
with real-time priority no ordinary process delays its wake-up, so a late one
means that nothing in the VM ran (the hypervisor paused it) or the kernel did
not schedule. It prints ``watching`` once it watches, then one JSON object on stdout
when stdin closes or on SIGTERM: ``{"realtime": bool, "threshold_ms": t, "watched": [t0, t1], "freezes": [[start, end], ...]}``
in ``time.perf_counter()`` seconds (CLOCK_MONOTONIC on Linux, the same clock
in every process), each freeze being the interval between the last on-time
wake-up and the late one.

The load test (``bench/load_test.py``) runs one beside the clients, to tell
the latency the server causes from the time the machine was frozen.
"""

from __future__ import annotations

import argparse
import bisect
import json
import os
import signal
import subprocess
import sys
import threading
import time
from types import TracebackType
from typing import Any


def _watch(threshold: float, stop: threading.Event, freezes: list[list[float]], last: float) -> None:
    while not stop.is_set():
        time.sleep(0.001)
        now = time.perf_counter()
        if now - last > threshold:
            freezes.append([last, now])
        last = now


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threshold-ms", type=float, default=4.0, help="a wake-up this late is a freeze")
    args = ap.parse_args(argv)
    realtime = True
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    except (AttributeError, PermissionError, OSError):
        realtime = False
    stop = threading.Event()
    freezes: list[list[float]] = []
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    # The main thread watches; a helper thread waits for stdin to close.
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    t0 = time.perf_counter()  # a pause from here on is a gap of the watch
    sys.stdout.write("watching\n")
    sys.stdout.flush()
    _watch(args.threshold_ms / 1000.0, stop, freezes, t0)
    out = {
        "realtime": realtime,
        "threshold_ms": args.threshold_ms,
        "watched": [t0, time.perf_counter()],
        "freezes": freezes,
    }
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()
    return 0


class FreezeProbe:
    """Runs the probe in its own process for the duration of a ``with`` block.

    After the block, ``result`` holds the probe's JSON object (``None`` if it
    failed to report).
    """

    def __init__(self, threshold_ms: float = 4.0) -> None:
        self.threshold_ms = threshold_ms
        self.result: dict[str, Any] | None = None
        self._proc: subprocess.Popen[str] | None = None

    def __enter__(self) -> FreezeProbe:
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "bench.freeze_probe", "--threshold-ms", str(self.threshold_ms)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
        )
        assert self._proc.stdout is not None
        self._proc.stdout.readline()  # "watching" (or "" if it died: then result stays None)
        return self

    def __exit__(self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None) -> None:
        assert self._proc is not None
        try:
            out, _ = self._proc.communicate(input="", timeout=10)
            self.result = json.loads(out) if out.strip() else None
        except (subprocess.TimeoutExpired, json.JSONDecodeError):
            self._proc.kill()
            self._proc.wait()
            self.result = None


def overlapping(spans: list[tuple[float, float]], freezes: list[list[float]]) -> list[bool]:
    """For each (start, end) span, whether one of the freezes (sorted by start) overlaps it."""
    starts = [f[0] for f in freezes]
    out = []
    for a, b in spans:
        j = bisect.bisect_left(starts, b) - 1  # the last freeze that starts before the span ends
        hit = False
        while j >= 0 and freezes[j][0] > a - 1.0:  # a freeze is far shorter than a second
            if freezes[j][1] > a:
                hit = True
                break
            j -= 1
        out.append(hit)
    return out


if __name__ == "__main__":
    raise SystemExit(main())
