"""HTTP API, background jobs: real requests to real server processes.

Results are compared with the service computed in-process on the same data.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from typing import Any

import numpy as np
import pytest

from breakline import Surface

TERMINAL = ("succeeded", "failed", "cancelled")


def _create(client: Any, fc: dict[str, Any]) -> str:
    r = client.post("/v1/surfaces", content=json.dumps(fc), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


def _submit(client: Any, body: dict[str, Any]) -> dict[str, Any]:
    r = client.post("/v1/jobs", json=body)
    assert r.status_code == 202, r.text
    job = r.json()
    assert r.headers["location"] == f"/v1/jobs/{job['id']}"
    return job


def _wait(client: Any, job_id: str, until: Any = lambda j: j["status"] in TERMINAL, timeout: float = 120.0) -> Any:
    deadline = time.monotonic() + timeout
    seen = []
    while True:
        r = client.get(f"/v1/jobs/{job_id}")
        assert r.status_code == 200, r.text  # never 404
        job = r.json()
        seen.append(job)
        if until(job):
            return job, seen
        assert time.monotonic() < deadline, job
        time.sleep(0.02)


def test_job_visible_on_first_poll_and_contours_by_value(client: Any, demo: dict[str, Any], problem: Any) -> None:
    sid = _create(client, demo)
    job = _submit(client, {"type": "contours", "surface": sid, "params": {"interval": 5.0, "index_every": 5}})
    assert job["status"] in ("queued", "running", "succeeded")
    assert 0.0 <= job["progress"] <= 1.0
    r = client.get(f"/v1/jobs/{job['id']}")  # the first poll: the row is there
    assert r.status_code == 200, r.text
    job, _ = _wait(client, job["id"])
    assert job["status"] == "succeeded", job
    assert job["progress"] == 1.0
    assert job["created"] <= job["started"] <= job["finished"]
    assert job["result"] == f"/v1/jobs/{job['id']}/result"
    r = client.get(job["result"])
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("application/geo+json")
    local = Surface.from_geojson(demo).contours(interval=5.0, index_every=5)
    assert r.json() == json.loads(json.dumps(local))
    # a finished job cannot be cancelled; it has no result file
    problem(client.delete(f"/v1/jobs/{job['id']}"), 409, "has finished")
    problem(client.get(f"/v1/jobs/{job['id']}/result/file"), 404)


def test_dem_by_reference_equals_grid_and_progress_reaches_1(client: Any, demo: dict[str, Any]) -> None:
    rasterio = pytest.importorskip("rasterio")
    sid = _create(client, demo)
    job = _submit(client, {"type": "dem", "surface": sid, "params": {"resolution": 2.0}})
    job, seen = _wait(client, job["id"])
    assert job["status"] == "succeeded", job
    progress = [j["progress"] for j in seen]
    assert progress == sorted(progress)  # never decreases
    assert progress[-1] == 1.0
    ref = client.get(job["result"])
    assert ref.status_code == 200, ref.text
    ref = ref.json()
    assert ref["href"] == f"/v1/jobs/{job['id']}/result/file"
    r = client.get(ref["href"])
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("image/tiff")
    local, transform = Surface.from_geojson(demo).grid(resolution=2.0)
    with rasterio.MemoryFile(r.content) as mem, mem.open() as ds:
        got = ds.read(1)
        assert tuple(ds.transform)[:6] == tuple(transform)[:6]
    assert got.shape == local.shape
    assert np.array_equal(np.isnan(got), np.isnan(local))
    assert np.array_equal(got[~np.isnan(got)], local[~np.isnan(local)])


def test_build_job_and_large_post_returns_202(start_server: Any, demo: dict[str, Any], tmp_path: Any) -> None:
    srv = start_server(tmp_path / "data", env={"BREAKLINE_SYNC_BUILD_MAX_POINTS": "100"})
    local = Surface.from_geojson(demo)
    with srv.client() as c:
        job = _submit(c, {"type": "build", "params": {"geojson": demo, "options": {"duplicate_z": "mean"}}})
        job, _ = _wait(c, job["id"])
        assert job["status"] == "succeeded", job
        r = c.get(job["result"])
        assert r.status_code == 200, r.text
        meta = r.json()
        assert r.headers["location"] == f"/v1/surfaces/{meta['id']}"
        assert meta["counts"]["triangles"] == local.triangles.shape[0]
        assert c.get(r.headers["location"]).status_code == 200
        # POST /v1/surfaces over the threshold: 202 with a build job
        r = c.post("/v1/surfaces", content=json.dumps(demo), headers={"Content-Type": "application/geo+json"})
        assert r.status_code == 202, r.text
        assert r.headers["location"].startswith("/v1/jobs/")
        job, _ = _wait(c, r.json()["id"])
        assert job["status"] == "succeeded", job
        assert c.get("/v1/surfaces").json()["count"] == 2


def test_validation_and_404(client: Any, problem: Any) -> None:
    problem(client.get("/v1/jobs/" + "0" * 32), 404, "no job")
    problem(client.get("/v1/jobs/nope"), 404)
    problem(client.post("/v1/jobs", json={"type": "dem", "surface": "0" * 32, "params": {}}), 404, "no surface")
    problem(client.post("/v1/jobs", json={"type": "contours", "params": {"interval": 1}}), 422, "needs a surface")
    problem(client.post("/v1/jobs", json={"type": "nope", "params": {}}), 422)
    problem(client.post("/v1/jobs", json={"type": "dem", "surface": "0" * 32, "params": {"bogus": 1}}), 422, "bogus")


def _slow_dem(c: Any, demo: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    sid = _create(c, demo)
    # ~1 km x 0.8 km at 0.15 m: ~34 M pixels in 11 windows, several seconds
    return sid, _submit(c, {"type": "dem", "surface": sid, "params": {"resolution": 0.15}})


@pytest.mark.slow
def test_cancel_running_dem_and_queue_limit(
    start_server: Any, demo: dict[str, Any], tmp_path: Any, problem: Any
) -> None:
    env = {"BREAKLINE_JOB_WORKERS": "1", "BREAKLINE_MAX_QUEUED_JOBS": "1"}
    srv = start_server(tmp_path / "data", env=env)
    with srv.client() as c:
        sid, job = _slow_dem(c, demo)
        job, _ = _wait(c, job["id"], until=lambda j: j["status"] == "running" and j["progress"] > 0)
        # one worker busy: one job may wait, the next one is refused
        queued = _submit(c, {"type": "contours", "surface": sid, "params": {"interval": 5.0}})
        r = c.post("/v1/jobs", json={"type": "contours", "surface": sid, "params": {"interval": 5.0}})
        body = problem(r, 429, "BREAKLINE_MAX_QUEUED_JOBS")
        assert body["type"].endswith("too-many-jobs")
        # cancel the queued one (at once), then the running one (at its next window)
        r = c.delete(f"/v1/jobs/{queued['id']}")
        assert r.status_code == 200 and r.json()["status"] == "cancelled", r.text
        # which frees its place in the queue at once
        again = _submit(c, {"type": "contours", "surface": sid, "params": {"interval": 5.0}})
        r = c.delete(f"/v1/jobs/{job['id']}")
        assert r.status_code == 202, r.text
        assert r.json()["cancel_requested"] is True
        t0 = time.monotonic()
        job, _ = _wait(c, job["id"], timeout=60)
        assert job["status"] == "cancelled", job
        assert job["progress"] < 1.0
        assert time.monotonic() - t0 < 30
        problem(c.get(f"/v1/jobs/{job['id']}/result"), 409, "cancelled")
        again, _ = _wait(c, again["id"])  # the worker goes on with the next job
        assert again["status"] == "succeeded", again
        # no partial COG left in the jobs dir
        assert not [p for p in (srv.data_dir / "jobs").iterdir() if p.suffix == ".tif"]


@pytest.mark.slow
def test_restart_with_running_and_queued_jobs(start_server: Any, demo: dict[str, Any], tmp_path: Any) -> None:
    data = tmp_path / "data"
    srv = start_server(data, env={"BREAKLINE_JOB_WORKERS": "1"})
    with srv.client() as c:
        sid, running = _slow_dem(c, demo)
        _wait(c, running["id"], until=lambda j: j["status"] == "running")
        queued = _submit(c, {"type": "contours", "surface": sid, "params": {"interval": 5.0}})
        assert c.get(f"/v1/jobs/{queued['id']}").json()["status"] == "queued"
    assert srv.proc is not None
    os.kill(srv.proc.pid, signal.SIGKILL)  # a crash: no shutdown handler runs
    srv.proc.wait(timeout=15)
    srv.stop()
    srv2 = start_server(data, env={"BREAKLINE_JOB_WORKERS": "1"})
    with srv2.client() as c:
        r = c.get(f"/v1/jobs/{running['id']}")
        assert r.status_code == 200, r.text
        job = r.json()
        assert job["status"] == "failed", job
        assert job["error"]["detail"] == "interrupted by server restart"
        assert job["finished"] is not None
        job, _ = _wait(c, queued["id"])
        assert job["status"] == "succeeded", job
        assert c.get(job["result"]).status_code == 200


def test_concurrent_polls_while_jobs_run(client: Any, demo: dict[str, Any]) -> None:
    sid = _create(client, demo)
    ids = [_submit(client, {"type": "contours", "surface": sid, "params": {"interval": i}})["id"] for i in (2.0, 5.0)]
    errors: list[Any] = []

    def poll(job_id: str) -> None:
        try:
            _wait(client, job_id)
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=poll, args=(i,)) for i in ids]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


@pytest.mark.slow
def test_graceful_shutdown_fails_running_job_keeps_queued(
    start_server: Any, demo: dict[str, Any], tmp_path: Any
) -> None:
    data = tmp_path / "data"
    srv = start_server(data, env={"BREAKLINE_JOB_WORKERS": "1"})
    with srv.client() as c:
        sid, running = _slow_dem(c, demo)
        _wait(c, running["id"], until=lambda j: j["status"] == "running" and j["progress"] > 0)
        queued = _submit(c, {"type": "contours", "surface": sid, "params": {"interval": 5.0}})
    t0 = time.monotonic()
    srv.stop()  # SIGTERM: the DEM stops at its next window
    assert time.monotonic() - t0 < 15
    srv2 = start_server(data, env={"BREAKLINE_JOB_WORKERS": "1"})
    with srv2.client() as c:
        job = c.get(f"/v1/jobs/{running['id']}").json()
        assert job["status"] == "failed", job
        assert job["error"]["detail"] == "interrupted by server shutdown"
        job, _ = _wait(c, queued["id"])
        assert job["status"] == "succeeded", job
