"""Jobs: retention (expired jobs and their files deleted, periodically and at startup) and fine-grained progress.

Real servers (uvicorn subprocesses); the batching of contour levels is also
checked in-process against one ``Surface.contours`` call.
"""

from __future__ import annotations

import json
import time
from typing import Any

from breakline import Surface


def _create(c: Any, fc: dict[str, Any]) -> str:
    r = c.post("/v1/surfaces", content=json.dumps(fc), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


def _run(c: Any, body: dict[str, Any], timeout: float = 60.0) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    r = c.post("/v1/jobs", json=body)
    assert r.status_code == 202, r.text
    job = r.json()
    seen = [job]
    deadline = time.monotonic() + timeout
    while job["status"] not in ("succeeded", "failed", "cancelled"):
        assert time.monotonic() < deadline, job
        time.sleep(0.01)
        job = c.get(f"/v1/jobs/{job['id']}").json()
        seen.append(job)
    return job, seen


def test_finished_jobs_expire_periodically(start_server: Any, demo: dict[str, Any], tmp_path: Any) -> None:
    env = {"BREAKLINE_JOB_RETENTION_SECONDS": "1", "BREAKLINE_JOB_CLEANUP_SECONDS": "0.3"}
    srv = start_server(tmp_path / "data", env=env)
    with srv.client() as c:
        sid = _create(c, demo)
        job, _ = _run(c, {"type": "contours", "surface": sid, "params": {"interval": 10.0}})
        assert job["status"] == "succeeded", job
        result = srv.data_dir / "jobs" / f"{job['id']}.geojson"
        assert result.exists()
        assert c.get(job["result"]).status_code == 200  # still there right after it finished
        deadline = time.monotonic() + 15
        while c.get(f"/v1/jobs/{job['id']}").status_code != 404:
            assert time.monotonic() < deadline, "the job did not expire"
            time.sleep(0.1)
        assert not result.exists()
        assert c.get(f"/v1/surfaces/{sid}").status_code == 200  # the surface is not a job's to delete


def test_expired_jobs_are_deleted_at_startup(start_server: Any, demo: dict[str, Any], tmp_path: Any) -> None:
    data = tmp_path / "data"
    srv = start_server(data)
    with srv.client() as c:
        sid = _create(c, demo)
        old, _ = _run(c, {"type": "contours", "surface": sid, "params": {"interval": 10.0}})
        build, _ = _run(c, {"type": "build", "params": {"geojson": demo}})
        assert old["status"] == build["status"] == "succeeded"
        built = c.get(build["result"]).json()["id"]
    srv.stop()
    time.sleep(1.2)
    # retention 1 s, no periodic cleanup during the test: only the startup one can delete them
    env = {"BREAKLINE_JOB_RETENTION_SECONDS": "1", "BREAKLINE_JOB_CLEANUP_SECONDS": "3600"}
    srv2 = start_server(data, env=env)
    with srv2.client() as c:
        assert c.get(f"/v1/jobs/{old['id']}").status_code == 404
        assert c.get(f"/v1/jobs/{build['id']}").status_code == 404
        assert not (data / "jobs" / f"{old['id']}.geojson").exists()
        assert c.get(f"/v1/surfaces/{built}").status_code == 200
        # a fresh job is kept until its own retention has passed
        fresh, _ = _run(c, {"type": "contours", "surface": sid, "params": {"interval": 10.0}})
        assert c.get(f"/v1/jobs/{fresh['id']}").status_code == 200


def test_contours_and_build_progress_is_monotone_and_reaches_1(client: Any, demo: dict[str, Any]) -> None:
    sid = _create(client, demo)
    local = Surface.from_geojson(demo)
    for params in ({"interval": 0.1, "index_every": 10}, {"interval": 5.0, "method": "raster"}):
        job, seen = _run(client, {"type": "contours", "surface": sid, "params": params})
        assert job["status"] == "succeeded", job
        progress = [j["progress"] for j in seen]
        assert progress == sorted(progress), progress
        assert progress[-1] == 1.0
        if params.get("method") != "raster":
            got = client.get(job["result"]).json()
            assert got == json.loads(json.dumps(local.contours(**params)))  # batches == one call
    job, seen = _run(client, {"type": "build", "params": {"geojson": demo}})
    assert job["status"] == "succeeded", job
    progress = [j["progress"] for j in seen]
    assert progress == sorted(progress) and progress[-1] == 1.0


def test_contour_batches_report_each_step_and_equal_one_call(demo: dict[str, Any]) -> None:
    from breakline_api.jobs.progress import fraction
    from breakline_api.jobs.runners import CONTOUR_BATCHES, contours_in_batches

    surface = Surface.from_geojson(demo)
    steps: list[tuple[str, int, int]] = []
    params = {"interval": 0.5, "base": 0.25, "index_every": 4, "method": "tin", "crs": None}
    fc = contours_in_batches(surface, params, lambda stage, done, total: steps.append((stage, done, total)))
    assert fc == surface.contours(**params)
    assert len(steps) == CONTOUR_BATCHES
    assert [d for _, d, _ in steps] == list(range(1, CONTOUR_BATCHES + 1))
    # the overall fraction over a contours job's stages never decreases and ends at 1
    sequence = [("load", 0, 1), ("load", 1, 1), *steps, ("write", 0, 1), ("write", 1, 1)]
    fractions = [fraction("contours", *s) for s in sequence]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and 0.05 < fractions[3] < 0.95
    build = [fraction("build", *s) for s in (("parse", 0, 1), ("parse", 1, 1), ("triangulate", 1, 1), ("store", 1, 1))]
    assert build == sorted(build) and build[-1] == 1.0
