"""``breakline serve --workers 2``: two processes on one port and one data dir.

Jobs are claimed by exactly one process (each ends once, with the right
result); a surface deleted through one process is gone in the other too
(its in-memory caches are not trusted once the surface's files are gone).
``GET /metrics`` counts the requests of both processes, whichever answers,
never goes back, and keeps counting those of a process that was killed;
``BREAKLINE_MAX_RUNNING_JOBS`` and ``BREAKLINE_MAX_QUEUED_JOBS`` hold for
the two processes together.
"""

from __future__ import annotations

import json
import os
import re
import signal
import sqlite3
import threading
import time
from contextlib import closing
from pathlib import Path
from typing import Any

import httpx
import pytest

from breakline import Surface

TERMINAL = ("succeeded", "failed", "cancelled")


def _workers(supervisor_pid: int) -> set[int]:
    """The pids of the uvicorn worker processes of ``breakline serve --workers N`` (its spawned children)."""
    try:
        children = Path(f"/proc/{supervisor_pid}/task/{supervisor_pid}/children").read_text().split()
    except OSError:
        pytest.skip("no /proc/<pid>/task/<pid>/children here")
    pids = set()
    for c in children:
        try:
            if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes():
                pids.add(int(c))
        except OSError:
            pass  # exited meanwhile
    return pids


def _series(text: str, name: str, **labels: str) -> float:
    """The value of one series in a Prometheus exposition (0 if absent)."""
    want = ",".join(f'{k}="{v}"' for k, v in labels.items())
    for line in text.splitlines():
        if line.startswith(f"{name}{{{want}}} "):
            return float(line.rsplit(" ", 1)[1])
    return 0.0


def _total(text: str, name: str) -> float:
    return sum(float(m.group(1)) for m in re.finditer(rf"^{name}(?:\{{.*\}})? (\S+)$", text, re.M))


def test_two_processes_share_jobs_and_surfaces(start_server: Any, demo: dict[str, Any], tmp_path: Any) -> None:
    srv = start_server(tmp_path / "data", env={"BREAKLINE_WORKERS": "2", "BREAKLINE_JOB_WORKERS": "1"}, use_cli=True)
    local = Surface.from_geojson(demo)
    with srv.client() as c:
        r = c.post("/v1/surfaces", content=json.dumps(demo), headers={"Content-Type": "application/geo+json"})
        assert r.status_code == 201, r.text
        sid = r.json()["id"]
        intervals = [2.0, 2.5, 4.0, 5.0, 8.0, 10.0]
        # new connections: the submits spread over both processes
        ids = [
            httpx.post(
                srv.url + "/v1/jobs", json={"type": "contours", "surface": sid, "params": {"interval": i}}, timeout=30
            ).json()["id"]
            for i in intervals
        ]
        deadline = time.monotonic() + 120
        for job_id, interval in zip(ids, intervals, strict=True):
            while (job := c.get(f"/v1/jobs/{job_id}").json())["status"] not in ("succeeded", "failed", "cancelled"):
                assert time.monotonic() < deadline, job
                time.sleep(0.05)
            assert job["status"] == "succeeded", job
            got = c.get(job["result"]).json()
            assert got == json.loads(json.dumps(local.contours(interval=interval)))
        xy = [[float(local.vertices[0, 0]), float(local.vertices[0, 1])]]
        for _ in range(6):  # load the surface into both processes' caches
            assert (
                httpx.post(srv.url + f"/v1/surfaces/{sid}/elevations", json={"points": xy}, timeout=30).status_code
                == 200
            )
        assert c.delete(f"/v1/surfaces/{sid}").status_code == 204
        for _ in range(8):
            r = httpx.post(srv.url + f"/v1/surfaces/{sid}/elevations", json={"points": xy}, timeout=30)
            assert r.status_code == 404, r.text
            assert httpx.get(srv.url + f"/v1/surfaces/{sid}", timeout=30).status_code == 404


MISSING = "/v1/surfaces/" + "0" * 32
SERIES = {"method": "GET", "route": "/v1/surfaces/{surface_id}", "status": "404"}


def test_metrics_count_all_processes_and_survive_a_killed_one(start_server: Any, tmp_path: Any) -> None:
    srv = start_server(tmp_path / "data", env={"BREAKLINE_WORKERS": "2", "BREAKLINE_JOB_WORKERS": "1"}, use_cli=True)
    assert srv.proc is not None
    for _ in range(40):  # new connections: spread over both processes
        assert httpx.get(srv.url + MISSING, timeout=30).status_code == 404

    def scrape() -> tuple[float, float]:
        """(our 404s, all requests) as counted by whichever process answers."""
        r = httpx.get(srv.url + "/metrics", timeout=30)
        assert r.status_code == 200, r.text
        name = "breakline_http_requests_total"
        return _series(r.text, name, **SERIES), _total(r.text, name)

    def rows() -> dict[str, Any]:
        with closing(sqlite3.connect(srv.data_dir / "breakline.sqlite3")) as db:
            return {o: json.loads(d) for o, d in db.execute("SELECT owner, data FROM metric_samples")}

    # every scrape, whichever process answers it, sums both; a process's own
    # requests count at once, the other's within about a second (its flush)
    seen: list[tuple[float, float]] = []
    deadline = time.monotonic() + 15
    while not seen or seen[-1][0] < 40 or len(seen) < 20:
        seen.append(scrape())
        assert time.monotonic() < deadline, seen
        time.sleep(0.05)
    assert [n for n, _ in seen] == sorted(n for n, _ in seen), seen  # never goes back
    assert [t for _, t in seen] == sorted(t for _, t in seen), seen
    assert max(n for n, _ in seen) == 40, seen  # never more than were sent
    assert seen[-1][1] >= 40 + len(seen) - 1  # the earlier scrapes are counted too

    # the 404s were served by both processes (else this test would prove nothing)
    served = {o: sum(n for *k, n in d["requests"] if k == list(SERIES.values())) for o, d in rows().items()}
    assert len(served) == 2 and all(served.values()) and sum(served.values()) == 40, served

    # a worker killed (no shutdown): its row keeps counting; uvicorn starts
    # another, which folds the row into the "retired" one: the sums stay
    before = _workers(srv.proc.pid)
    assert len(before) == 2, before
    victim = min(before)
    os.kill(victim, signal.SIGKILL)
    last = seen[-1][1]
    deadline = time.monotonic() + 30
    while True:
        n, total = scrape()
        assert n == 40 and total >= last, (n, total, last)
        last = total
        new = _workers(srv.proc.pid) - before
        if new and any(f":{pid}:" in o for o in rows() for pid in new):  # the new worker has started
            break
        assert time.monotonic() < deadline
        time.sleep(0.05)
    for _ in range(12):
        n, total = scrape()
        assert n == 40 and total >= last, (n, total, last)
        last = total
    owners = list(rows())
    assert "retired" in owners and not [o for o in owners if f":{victim}:" in o], owners


def test_running_job_cap_and_queue_limit_hold_across_processes(
    start_server: Any, demo: dict[str, Any], tmp_path: Any, problem: Any
) -> None:
    pytest.importorskip("rasterio")
    env = {
        "BREAKLINE_WORKERS": "2",
        "BREAKLINE_JOB_WORKERS": "2",  # four worker threads in all, one job at a time
        "BREAKLINE_MAX_RUNNING_JOBS": "1",
        "BREAKLINE_MAX_QUEUED_JOBS": "3",
    }
    srv = start_server(tmp_path / "data", env=env, use_cli=True)
    with srv.client() as c:
        r = c.post("/v1/surfaces", content=json.dumps(demo), headers={"Content-Type": "application/geo+json"})
        assert r.status_code == 201, r.text
        sid = r.json()["id"]

    # watch the job table itself, as often as it can be read
    most = {"running": 0, "queued": 0}
    done = threading.Event()

    def watch() -> None:
        with closing(sqlite3.connect(srv.data_dir / "breakline.sqlite3", timeout=30)) as db:
            while not done.is_set():
                for status, n in db.execute("SELECT status, COUNT(*) FROM jobs GROUP BY status"):
                    if status in most:
                        most[status] = max(most[status], n)
                time.sleep(0.002)

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        # ~0.7 s each; new connections: the submits and the claims spread over both processes
        body = {"type": "dem", "surface": sid, "params": {"resolution": 0.5}}
        answers = [httpx.post(srv.url + "/v1/jobs", json=body, timeout=30) for _ in range(6)]
        ids = [r.json()["id"] for r in answers if r.status_code == 202]
        refused = [r for r in answers if r.status_code != 202]
        # one running, three waiting: the others refused, whichever process they reached
        assert 4 <= len(ids) <= 5 and refused, [r.status_code for r in answers]
        for r in refused:
            problem(r, 429, "BREAKLINE_MAX_QUEUED_JOBS")
            assert r.headers["retry-after"]
        jobs = []
        deadline = time.monotonic() + 60
        with srv.client() as c:
            for job_id in ids:
                while (job := c.get(f"/v1/jobs/{job_id}").json())["status"] not in TERMINAL:
                    running = c.get("/v1/jobs", params={"status": "running"}).json()["count"]
                    assert running <= 1, running
                    assert time.monotonic() < deadline, job
                    time.sleep(0.02)
                jobs.append(job)
    finally:
        done.set()
        watcher.join()
    assert [j["status"] for j in jobs] == ["succeeded"] * len(ids), jobs
    assert most["running"] == 1 and 1 <= most["queued"] <= 3, most
    # one after the other: each started after the one before it had finished
    spans = sorted((j["started"], j["finished"]) for j in jobs)
    for (_, end), (start, _) in zip(spans, spans[1:], strict=False):
        assert start >= end, spans
