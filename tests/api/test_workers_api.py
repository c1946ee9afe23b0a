"""``breakline serve --workers 2``: two processes on one port and one data dir.

Jobs are claimed by exactly one process (each ends once, with the right
result); a surface deleted through one process is gone in the other too
(its in-memory caches are not trusted once the surface's files are gone).
"""

from __future__ import annotations

import json
import time
from typing import Any

import httpx
from breakline import Surface


def test_two_processes_share_jobs_and_surfaces(start_server: Any, demo: dict[str, Any], tmp_path: Any) -> None:
    srv = start_server(tmp_path / "data", env={"BREAKLINE_WORKERS": "2", "BREAKLINE_JOB_WORKERS": "1"}, use_cli=True)
    local = Surface.from_geojson(demo)
    with srv.client() as c:
        r = c.post("/v1/surfaces", content=json.dumps(demo), headers={"Content-Type": "application/geo+json"})
        assert r.status_code == 201, r.text
        sid = r.json()["id"]
        intervals = [2.0, 2.5, 4.0, 5.0, 8.0, 10.0]
        # new connections: the submits spread over both processes
        ids = [httpx.post(srv.url + "/v1/jobs", json={"type": "contours", "surface": sid,
                                                       "params": {"interval": i}}, timeout=30).json()["id"]
               for i in intervals]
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
            assert httpx.post(srv.url + f"/v1/surfaces/{sid}/elevations", json={"points": xy}, timeout=30).status_code == 200
        assert c.delete(f"/v1/surfaces/{sid}").status_code == 204
        for _ in range(8):
            r = httpx.post(srv.url + f"/v1/surfaces/{sid}/elevations", json={"points": xy}, timeout=30)
            assert r.status_code == 404, r.text
            assert httpx.get(srv.url + f"/v1/surfaces/{sid}", timeout=30).status_code == 404
