"""The load test's freeze probe (bench/freeze_probe.py): it must see a pause
of its own process, and tell which requests a freeze overlapped."""

from __future__ import annotations

import os
import signal
import time

from hypothesis import given, settings
from hypothesis import strategies as st

from bench.freeze_probe import FreezeProbe, overlapping


def test_probe_reports_a_pause_of_its_process() -> None:
    # SIGSTOP freezes the probe as a paused VM would: its next wake-up is late.
    with FreezeProbe(threshold_ms=20.0) as probe:
        assert probe._proc is not None
        os.kill(probe._proc.pid, signal.SIGSTOP)
        t_stop = time.perf_counter()
        time.sleep(0.3)
        os.kill(probe._proc.pid, signal.SIGCONT)
        t_cont = time.perf_counter()
        time.sleep(0.1)
    r = probe.result
    assert r is not None and r["threshold_ms"] == 20.0
    # one gap spans the pause we made (the probe's clock is this process's)
    spanning = [f for f in r["freezes"] if f[0] <= t_stop + 0.05 and f[1] >= t_cont - 0.05]
    assert len(spanning) == 1, r["freezes"]
    start, end = spanning[0]
    assert end - start < 1.0
    assert r["watched"][0] <= start < end <= r["watched"][1]


intervals = st.lists(
    st.tuples(st.floats(0, 100), st.floats(0.001, 0.9)).map(lambda t: (t[0], t[0] + t[1])), max_size=30
)


@settings(max_examples=200, deadline=None)
@given(spans=intervals, freezes=intervals)
def test_overlapping_agrees_with_brute_force(
    spans: list[tuple[float, float]], freezes: list[tuple[float, float]]
) -> None:
    fs = sorted([list(f) for f in freezes])
    want = [any(f0 < b and f1 > a for f0, f1 in fs) for a, b in spans]
    assert overlapping(spans, fs) == want
