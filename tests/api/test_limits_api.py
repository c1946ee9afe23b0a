"""HTTP API: the limits that bound the work and the answer, checked before the work (real server processes).

Each limit refuses a request just above it, with a problem naming the
parameter, the limit and its ``BREAKLINE_*`` setting, and answers one below
it. The body limit is also shown to refuse before parsing: the server's peak
memory (``VmHWM``, reset through ``/proc/<pid>/clear_refs``) stays within a
small factor of the body, where parsing it whole takes about 20 times.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

from breakline import Surface
from tests.api.conftest import Server

MAX_RESPONSE_BYTES = 200_000
MAX_JOB_RESULT_BYTES = 400_000
MAX_PREVIEW_PIXELS = 100_000
MAX_ELEVATION_POINTS = 5_000
MAX_SURFACE_POINTS = 1_000


def _noisy(n: int = 300, seed: int = 0) -> dict[str, Any]:
    """A survey of ``n`` points with z uniform in 0..20 (UTM 32N): every contour level cuts many triangles."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 100, (n, 2)) + [500000.0, 5000000.0]
    pts = np.column_stack([xy, rng.uniform(0, 20, n)]).round(3).tolist()
    return {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "survey"},
                "geometry": {"type": "MultiPoint", "coordinates": pts},
            }
        ],
    }


@pytest.fixture(scope="module")
def limited(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """A server with small limits and the surface of :func:`_noisy` on it: (server, surface id)."""
    env = {
        "BREAKLINE_MAX_RESPONSE_BYTES": str(MAX_RESPONSE_BYTES),
        "BREAKLINE_MAX_JOB_RESULT_BYTES": str(MAX_JOB_RESULT_BYTES),
        "BREAKLINE_MAX_PREVIEW_PIXELS": str(MAX_PREVIEW_PIXELS),
        "BREAKLINE_MAX_ELEVATION_POINTS": str(MAX_ELEVATION_POINTS),
        "BREAKLINE_MAX_SURFACE_POINTS": str(MAX_SURFACE_POINTS),
        "BREAKLINE_MAX_BODY_BYTES": str(64 * 1024 * 1024),
    }
    srv = Server(tmp_path_factory.mktemp("limits") / "data", env).start()
    try:
        with srv.client() as c:
            r = c.post("/v1/surfaces", params={"crs": "EPSG:32632"}, json=_noisy())
            assert r.status_code == 201, r.text
            yield srv, r.json()["id"]
    finally:
        srv.stop()


@pytest.fixture()
def c(limited: Any) -> Any:
    with limited[0].client() as client:
        yield client


@pytest.fixture()
def sid(limited: Any) -> str:
    return str(limited[1])


# ---------------------------------------------------------------- profile samples


def test_profile_refuses_a_spacing_over_the_sample_limit(c: httpx.Client, sid: str, problem: Any) -> None:
    line = {"type": "LineString", "coordinates": [[500000.0, 5000000.0], [500100.0, 5000000.0]]}
    spacing = 100.0 / MAX_ELEVATION_POINTS  # 2 vertices + 4999 samples: just over
    r = c.post(f"/v1/surfaces/{sid}/profile", json={"line": line, "spacing": spacing})
    body = problem(r, 422, "body.spacing", str(MAX_ELEVATION_POINTS), "BREAKLINE_MAX_ELEVATION_POINTS", "5001")
    assert body["type"].endswith("too-many-samples")
    r = c.post(f"/v1/surfaces/{sid}/profile", json={"line": line, "spacing": 1e-300})
    problem(r, 422, "body.spacing", "BREAKLINE_MAX_ELEVATION_POINTS")


def test_profile_answers_a_spacing_under_the_sample_limit(c: httpx.Client, sid: str) -> None:
    line = {"type": "LineString", "coordinates": [[500000.0, 5000000.0], [500100.0, 5000000.0]]}
    spacing = 100.0 / (MAX_ELEVATION_POINTS - 200)
    r = c.post(f"/v1/surfaces/{sid}/profile", json={"line": line, "spacing": spacing})
    assert r.status_code == 200, r.text
    assert len(r.json()["x"]) >= MAX_ELEVATION_POINTS - 200


# ---------------------------------------------------------------- contour answers


def _interval_over(surface: Surface, limit: int, per_segment: int) -> float:
    """The largest interval (of a few) whose estimated answer exceeds ``limit`` bytes."""
    from breakline.contours import segment_count

    for interval in (2.0, 1.0, 0.5, 0.25, 0.1, 0.05, 0.02):
        if segment_count(surface, interval) * per_segment > limit:
            return interval
    raise AssertionError("no interval over the limit")


def _local() -> Surface:
    """The limited server's surface, built here to count its segments."""
    return Surface.from_geojson(_noisy(), crs="EPSG:32632")


@pytest.mark.parametrize("filled", [False, True])
def test_contours_refuse_an_answer_over_the_response_limit(
    c: httpx.Client, sid: str, limited: Any, problem: Any, filled: bool
) -> None:
    from breakline_api.operations import BAND_SEGMENT_BYTES, CONTOUR_SEGMENT_BYTES

    per = BAND_SEGMENT_BYTES if filled else CONTOUR_SEGMENT_BYTES
    interval = _interval_over(_local(), MAX_RESPONSE_BYTES, per)
    params: dict[str, Any] = {"interval": interval, **({"filled": "true"} if filled else {})}
    r = c.get(f"/v1/surfaces/{sid}/contours", params=params)
    body = problem(r, 413, "query.interval", str(MAX_RESPONSE_BYTES), "BREAKLINE_MAX_RESPONSE_BYTES", "/v1/jobs")
    assert body["type"].endswith("answer-too-large")


@pytest.mark.parametrize("filled", [False, True])
def test_contours_answer_under_the_response_limit(c: httpx.Client, sid: str, filled: bool) -> None:
    params: dict[str, Any] = {"interval": 5.0, **({"filled": "true"} if filled else {})}
    r = c.get(f"/v1/surfaces/{sid}/contours", params=params)
    assert r.status_code == 200, r.text
    assert 0 < len(r.content) <= MAX_RESPONSE_BYTES
    assert r.json()["features"]


def test_contour_estimate_is_close_to_the_answer(c: httpx.Client, sid: str, limited: Any) -> None:
    # the estimate the limit is checked against, against the real answer's size
    from breakline.contours import segment_count
    from breakline_api.operations import BAND_SEGMENT_BYTES, CONTOUR_SEGMENT_BYTES

    segments = segment_count(_local(), 4.0)
    for per, params in ((CONTOUR_SEGMENT_BYTES, {}), (BAND_SEGMENT_BYTES, {"filled": "true"})):
        r = c.get(f"/v1/surfaces/{sid}/contours", params={"interval": 4.0, **params})
        assert r.status_code == 200, r.text
        assert 0.6 * segments * per <= len(r.content) <= 1.4 * segments * per, (len(r.content), segments * per)


def _job(c: httpx.Client, sid: str, params: dict[str, Any]) -> dict[str, Any]:
    r = c.post("/v1/jobs", json={"type": "contours", "surface": sid, "params": params})
    assert r.status_code == 202, r.text
    for _ in range(600):
        job = c.get(f"/v1/jobs/{r.json()['id']}").json()
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return dict(job)
        time.sleep(0.05)
    raise AssertionError(job)


def test_contour_jobs_have_their_own_larger_limit(c: httpx.Client, sid: str, limited: Any) -> None:
    from breakline_api.operations import CONTOUR_SEGMENT_BYTES

    surface = _local()
    over_response = _interval_over(surface, MAX_RESPONSE_BYTES, CONTOUR_SEGMENT_BYTES)
    if _interval_over(surface, MAX_JOB_RESULT_BYTES, CONTOUR_SEGMENT_BYTES) == over_response:
        pytest.skip("no interval between the two limits on this surface")
    job = _job(c, sid, {"interval": over_response})  # too large to send, small enough for a job
    assert job["status"] == "succeeded", job
    over_job = _interval_over(surface, MAX_JOB_RESULT_BYTES, CONTOUR_SEGMENT_BYTES)
    job = _job(c, sid, {"interval": over_job})
    assert job["status"] == "failed", job
    assert job["error"]["status"] == 413, job
    for fragment in ("BREAKLINE_MAX_JOB_RESULT_BYTES", str(MAX_JOB_RESULT_BYTES)):
        assert fragment in job["error"]["detail"], job


# ---------------------------------------------------------------- preview pixels


def test_preview_refuses_a_size_over_the_pixel_limit(c: httpx.Client, sid: str, problem: Any) -> None:
    r = c.get(f"/v1/surfaces/{sid}/preview.png", params={"width": 400, "height": 251})  # 100,400 pixels
    problem(r, 422, "query.width", "query.height", str(MAX_PREVIEW_PIXELS), "BREAKLINE_MAX_PREVIEW_PIXELS", "100400")


def test_preview_answers_a_size_under_the_pixel_limit(c: httpx.Client, sid: str) -> None:
    r = c.get(f"/v1/surfaces/{sid}/preview.png", params={"width": 400, "height": 250})
    assert r.status_code == 200, r.text
    assert r.content.startswith(b"\x89PNG")


# ---------------------------------------------------------------- body positions


def _multipoint_body(n: int) -> bytes:
    rng = np.random.default_rng(5)
    pts = ",".join(f"[{x:.2f},{y:.2f},1.5]" for x, y in rng.uniform(0, 1000, (n, 2)) + [500000, 5000000])
    return (
        b'{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"role":"survey"},'
        b'"geometry":{"type":"MultiPoint","coordinates":[' + pts.encode() + b"]}}]}"
    )


def test_body_refuses_positions_over_the_limit(c: httpx.Client, problem: Any) -> None:
    for n, status in ((MAX_SURFACE_POINTS + 1, 413), (MAX_SURFACE_POINTS, 201)):
        body = _multipoint_body(n)
        r = c.post(
            "/v1/surfaces", params={"crs": "EPSG:32632"}, content=body, headers={"content-type": "application/json"}
        )
        if status == 413:
            problem(r, 413, str(n), str(MAX_SURFACE_POINTS), "BREAKLINE_MAX_SURFACE_POINTS")
        else:
            assert r.status_code == 201, r.text
            assert r.json()["counts"]["vertices"] == n


def _status(pid: int, key: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    raise KeyError(key)


@pytest.mark.skipif(not Path("/proc/self/clear_refs").exists(), reason="needs Linux /proc peak-memory counters")
def test_body_over_the_position_limit_is_refused_before_parsing(limited: Any, c: httpx.Client, problem: Any) -> None:
    server = limited[0]
    body = _multipoint_body(400_000)  # about 9 MB; parsed whole it takes about 170 MB
    Path(f"/proc/{server.proc.pid}/clear_refs").write_text("5")  # the peak restarts from the current RSS
    before = _status(server.proc.pid, "VmRSS")
    r = c.post("/v1/surfaces", params={"crs": "EPSG:32632"}, content=body, headers={"content-type": "application/json"})
    problem(r, 413, "400000", "BREAKLINE_MAX_SURFACE_POINTS")
    grew = _status(server.proc.pid, "VmHWM") - before
    assert grew < 6 * len(body), (grew, len(body))


def test_body_scan_counts_what_the_parsed_count_counts() -> None:
    # random GeoJSON with bboxes, arrays and brackets in properties, escaped strings: the count on the bytes
    # equals the count of the parsed body, never less
    import random

    from breakline_api.builder import count_positions, count_positions_over

    rng = random.Random(1)

    def pos() -> list[float]:
        return [rng.random(), rng.random()] + ([1.0] if rng.random() < 0.5 else [])

    for _ in range(150):
        feats = []
        for _ in range(rng.randint(0, 6)):
            kind = rng.choice(["Point", "MultiPoint", "LineString", "Polygon", "MultiPolygon", "GeometryCollection"])
            if kind == "Point":
                geom: dict[str, Any] = {"type": kind, "coordinates": pos()}
            elif kind in ("MultiPoint", "LineString"):
                geom = {"type": kind, "coordinates": [pos() for _ in range(rng.randint(0, 5))]}
            elif kind == "Polygon":
                geom = {"type": kind, "coordinates": [[pos() for _ in range(rng.randint(0, 5))] for _ in range(2)]}
            elif kind == "MultiPolygon":
                geom = {"type": kind, "coordinates": [[[pos() for _ in range(3)]] for _ in range(rng.randint(0, 3))]}
            else:
                geom = {"type": kind, "geometries": [{"type": "Point", "coordinates": pos()}]}
            name = rng.choice(["a", 'co\\"[[', "[[1,2]]", "\u00e9", "coordinates"])
            props = {"name": name, "tags": [[1, 2]] if rng.random() < 0.5 else []}
            feats.append({"type": "Feature", "properties": props, "geometry": geom, "bbox": [0, 0, 1, 1]})
        obj = {"type": "FeatureCollection", "features": feats}
        body = json.dumps(obj, indent=rng.choice([None, 1]), ensure_ascii=rng.random() < 0.5).encode()
        n = count_positions(obj)
        for limit in range(n + 2):
            assert count_positions_over(body, limit) == (n if n > limit else None), (limit, n, body)
    # a key spelled with an escape is still the coordinates key
    fc = {"type": "FeatureCollection", "features": [{"type": "MultiPoint", "coordinates": [[1, 2]] * 10}]}
    body = json.dumps(fc).replace('"coordinates"', '"coordin\\u0061tes"').encode()
    assert count_positions_over(body, 3) == 10
