"""DELETE of a surface cancels its jobs (issue 18): a DEM job running while its surface is deleted
no longer finishes and serves the deleted surface. Real server, real HTTP."""

from __future__ import annotations

import json
import time
from typing import Any

TERMINAL = ("succeeded", "failed", "cancelled")


def _wait(c: Any, job_id: str, until: Any, timeout: float = 60.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        job: dict[str, Any] = c.get(f"/v1/jobs/{job_id}").json()
        if until(job):
            return job
        assert time.monotonic() < deadline, job
        time.sleep(0.02)


def test_delete_cancels_the_surfaces_running_and_queued_jobs(
    start_server: Any, demo: dict[str, Any], tmp_path: Any, problem: Any
) -> None:
    srv = start_server(tmp_path / "data", env={"BREAKLINE_JOB_WORKERS": "1"})
    with srv.client() as c:
        r = c.post("/v1/surfaces", content=json.dumps(demo), headers={"Content-Type": "application/geo+json"})
        assert r.status_code == 201, r.text
        sid = r.json()["id"]
        # ~1 km x 0.8 km at 0.2 m: ~20 M pixels in several progress windows
        dem = c.post("/v1/jobs", json={"type": "dem", "surface": sid, "params": {"resolution": 0.2}}).json()
        queued = c.post("/v1/jobs", json={"type": "contours", "surface": sid, "params": {"interval": 5.0}}).json()
        _wait(c, dem["id"], lambda j: j["status"] == "running" and j["progress"] > 0)
        assert c.delete(f"/v1/surfaces/{sid}").status_code == 204
        for job_id in (dem["id"], queued["id"]):
            job = _wait(c, job_id, lambda j: j["status"] in TERMINAL)
            assert job["status"] == "cancelled", job
            problem(c.get(f"/v1/jobs/{job_id}/result"), 409, "cancelled")
        problem(c.get(f"/v1/surfaces/{sid}"), 404)
        # the API description says so
        spec = c.get("/openapi.json").json()
        assert "cancelled" in spec["paths"]["/v1/surfaces/{surface_id}"]["delete"]["description"]
        assert not [p for p in (srv.data_dir / "jobs").iterdir() if p.suffix == ".tif"]
