"""HTTP API errors: every bad input is a 4xx RFC 9457 problem naming what and where.

Real requests to the real server process (see conftest.py).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterator
from typing import Any

import httpx
import pytest

UNKNOWN = "0123456789abcdef0123456789abcdef"


def _post(client: httpx.Client, fc: Any, **params: Any) -> httpx.Response:
    body = fc if isinstance(fc, (bytes, str)) else json.dumps(fc)  # json.dumps writes NaN as NaN
    return client.post("/v1/surfaces", content=body, params=params, headers={"Content-Type": "application/json"})


@pytest.fixture(scope="module")
def sid(server: Any, make_synthetic: Any) -> str:
    with server.client() as c:
        r = _post(c, make_synthetic())
        assert r.status_code == 201, r.text
        return str(r.json()["id"])


# --------------------------------------------------------------- surface input


def test_invalid_json(client: httpx.Client, problem: Any) -> None:
    body = problem(_post(client, b'{"type": "FeatureCollection", "features": [}'), 400, "not valid JSON", "line 1")
    assert body["type"].endswith("invalid-json")
    problem(_post(client, b""), 400, "empty")
    problem(_post(client, b"\xff\xfe{}"), 400)


def test_not_geojson(client: httpx.Client, problem: Any, synthetic: dict[str, Any]) -> None:
    problem(_post(client, [1, 2, 3]), 422, "FeatureCollection")
    fc = copy.deepcopy(synthetic)
    fc["features"][1]["geometry"]["type"] = "Curve"
    problem(_post(client, fc), 422, "feature 1", "Curve")


def test_lake_without_elevation(client: httpx.Client, problem: Any, synthetic: dict[str, Any]) -> None:
    fc = copy.deepcopy(synthetic)
    del fc["features"][2]["properties"]["elevation"]
    problem(_post(client, fc), 422, "feature 2 (lake)", "elevation")


def test_nan_coordinate(client: httpx.Client, problem: Any, synthetic: dict[str, Any]) -> None:
    fc = copy.deepcopy(synthetic)
    fc["features"][0]["geometry"]["coordinates"][7][2] = float("nan")
    problem(_post(client, fc), 422, "feature 0", "coordinate 7", "NaN")
    fc = copy.deepcopy(synthetic)
    fc["features"][1]["geometry"]["coordinates"][1][0] = float("inf")
    problem(_post(client, fc), 422, "feature 1", "coordinate 1")


def test_unknown_crs(client: httpx.Client, problem: Any, synthetic: dict[str, Any]) -> None:
    problem(_post(client, synthetic, crs="EPSG:999999"), 422, "unknown CRS", "EPSG:999999")
    fc = copy.deepcopy(synthetic)
    fc["crs"]["properties"]["name"] = "urn:ogc:def:crs:EPSG::nonsense"
    problem(_post(client, fc), 422, "nonsense")


def test_bad_build_options(client: httpx.Client, problem: Any, synthetic: dict[str, Any]) -> None:
    body = problem(_post(client, synthetic, duplicate_z="median"), 422, "query.duplicate_z")
    assert body["errors"][0]["loc"] == ["query", "duplicate_z"]
    problem(_post(client, synthetic, max_edge_length=-1), 422, "query.max_edge_length")
    problem(_post(client, synthetic, crossing_tolerance="nan"), 422, "query.crossing_tolerance")
    fc = copy.deepcopy(synthetic)
    fc["features"].append(
        {
            "type": "Feature",
            "properties": {"role": "breakline"},
            "geometry": {
                "type": "LineString",
                "coordinates": [[2600005.0, 1200045.0, 300.0], [2600095.0, 1200005.0, 300.0]],
            },
        }
    )
    problem(_post(client, fc, crossing_z="error"), 422, "feature 1", "feature 4")


def test_unsupported_media_type(client: httpx.Client, problem: Any, synthetic: dict[str, Any]) -> None:
    r = client.post("/v1/surfaces", content=json.dumps(synthetic), headers={"Content-Type": "text/csv"})
    problem(r, 415, "text/csv")


def test_surface_point_limit(client: httpx.Client, problem: Any, limits: dict[str, int]) -> None:
    n = limits["surface_points"] + 1
    fc = {
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": "EPSG:2056"}},
        "features": [
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "MultiPoint", "coordinates": [[i, i % 7, 1] for i in range(n)]},
            }
        ],
    }
    assert len(json.dumps(fc)) < limits["body"]
    problem(_post(client, fc), 413, str(n), str(limits["surface_points"]))


# --------------------------------------------------------------- body limit


def test_body_over_limit_content_length(client: httpx.Client, problem: Any, limits: dict[str, int]) -> None:
    body = b'{"type": "FeatureCollection", "features": [], "pad": "' + b"x" * limits["body"] + b'"}'
    body = problem(_post(client, body), 413, str(limits["body"]))
    assert body["type"].endswith("body-too-large")


def test_body_over_limit_streamed(server: Any, problem: Any, limits: dict[str, int]) -> None:
    def chunks() -> Iterator[bytes]:
        yield b'{"type": "FeatureCollection", "features": [], "pad": "'
        for _ in range(limits["body"] // 65536 + 2):
            yield b"x" * 65536
        yield b'"}'

    with server.client() as c:  # no Content-Length: chunked transfer encoding
        r = c.post("/v1/surfaces", content=chunks(), headers={"Content-Type": "application/json"})
    problem(r, 413, str(limits["body"]))


# --------------------------------------------------------------- unknown surface, routes


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("GET", "/v1/surfaces/{id}"),
        ("DELETE", "/v1/surfaces/{id}"),
        ("POST", "/v1/surfaces/{id}/elevations"),
        ("GET", "/v1/surfaces/{id}/contours?interval=1"),
    ],
)
@pytest.mark.parametrize("surface_id", [UNKNOWN, "not-an-id", "..%2F..%2Fetc"])
def test_unknown_surface(client: httpx.Client, problem: Any, method: str, path: str, surface_id: str) -> None:
    kw = {"json": {"points": [[0, 0]]}} if method == "POST" else {}
    r = client.request(method, path.format(id=surface_id), **kw)
    if "%2F" in surface_id and r.status_code == 404 and "no resource" in r.text:
        return  # the router refused the path itself (also a 404 problem)
    body = problem(r, 404, "no surface with id")
    assert body["type"].endswith("surface-not-found")


def test_unknown_route_and_method(client: httpx.Client, problem: Any) -> None:
    problem(client.get("/v2/nothing"), 404, "/v2/nothing")
    problem(client.put("/v1/surfaces"), 405, "PUT")


# --------------------------------------------------------------- elevations input


def test_elevations_bad_points(client: httpx.Client, problem: Any, sid: str) -> None:
    url = f"/v1/surfaces/{sid}/elevations"
    hdr = {"Content-Type": "application/json"}
    body = problem(
        client.post(url, content=b'{"points": [[1, 2], [NaN, 3]]}', headers=hdr), 422, "body.points[1][0]", "finite"
    )
    assert body["errors"][0]["loc"] == ["body", "points", 1, 0]
    problem(client.post(url, json={"points": [[1, 2], [3, 4], [5]]}), 422, "body.points[2]")
    problem(client.post(url, json={"points": [[1, 2], ["a", 4]]}), 422, "body.points[1][0]")
    problem(client.post(url, json={"pts": [[1, 2]]}), 422, "body.points")
    problem(client.post(url, json={"points": [[1, 2]], "method": "cubic"}), 422, "cubic")
    problem(client.post(url, json={"points": [[1, 2]], "crs": "EPSG:999999"}), 422, "unknown CRS")
    problem(client.post(url, content=b'{"points": [[1, 2]', headers=hdr), 400, "JSON")


def test_elevations_point_limit(client: httpx.Client, problem: Any, sid: str, limits: dict[str, int]) -> None:
    n = limits["elevation_points"]
    pts = [[2600000.0 + i * 1e-3, 1200050.0] for i in range(n + 1)]
    problem(client.post(f"/v1/surfaces/{sid}/elevations", json={"points": pts}), 413, str(n))
    r = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": pts[:n]})
    assert r.status_code == 200


def test_contours_bad_query(client: httpx.Client, problem: Any, sid: str) -> None:
    url = f"/v1/surfaces/{sid}/contours"
    problem(client.get(url), 422, "query.interval")
    problem(client.get(url, params={"interval": 0}), 422, "query.interval")
    problem(client.get(url, params={"interval": 1e-6}), 422, "query.interval", "levels")
    problem(client.get(url, params={"interval": 1, "method": "spline"}), 422, "query.method")
    problem(client.get(url, params={"interval": 1, "crs": "EPSG:999999"}), 422, "unknown CRS")


# --------------------------------------------------------------- auth


KEYS = ("test-key-0123456789", "second-key-abcdefgh")


def test_auth(start_server: Any, tmp_path: Any, problem: Any, synthetic: dict[str, Any]) -> None:
    srv = start_server(tmp_path / "auth", env={"BREAKLINE_API_KEYS": ",".join(KEYS)})
    with srv.client() as c:
        assert c.get("/healthz").status_code == 200  # liveness needs no key
        assert c.get("/openapi.json").status_code == 200
        r = problem(c.get("/v1/surfaces"), 401, "X-API-Key")
        assert r["type"].endswith("unauthorized")
        assert problem(c.get("/metrics"), 401)
        problem(c.get("/v1/surfaces", headers={"X-API-Key": "wrong-key-000000"}), 401, "not valid")
        problem(c.get("/v1/surfaces", headers={"Authorization": "Bearer nope-nope-nope"}), 401, "not valid")
        problem(c.get("/v1/surfaces", headers={"Authorization": f"Basic {KEYS[0]}"}), 401)
        # refused before the body is read or parsed
        problem(_post(c, b"{not json"), 401)
        assert c.get("/v1/surfaces", headers={"X-API-Key": KEYS[0]}).status_code == 200
        assert c.get("/v1/surfaces", headers={"Authorization": f"Bearer {KEYS[1]}"}).status_code == 200
        r = c.post("/v1/surfaces", content=json.dumps(synthetic), headers={"X-API-Key": KEYS[1]})
        assert r.status_code == 201, r.text
        assert c.get("/metrics", headers={"X-API-Key": KEYS[0]}).status_code == 200
        spec = c.get("/openapi.json").json()
        assert "apiKey" in spec["components"]["securitySchemes"]


def test_auth_off_by_default(client: httpx.Client) -> None:
    assert client.get("/v1/surfaces").status_code == 200


def test_cors(start_server: Any, tmp_path: Any) -> None:
    srv = start_server(tmp_path / "cors", env={"BREAKLINE_CORS_ORIGINS": "https://maps.example.org"})
    with srv.client() as c:
        r = c.options(
            "/v1/surfaces",
            headers={"Origin": "https://maps.example.org", "Access-Control-Request-Method": "POST"},
        )
        assert r.status_code == 200
        assert r.headers["access-control-allow-origin"] == "https://maps.example.org"
        r = c.get("/v1/surfaces/nope", headers={"Origin": "https://maps.example.org"})
        assert r.status_code == 404 and r.headers["access-control-allow-origin"] == "https://maps.example.org"
        r = c.get("/v1/surfaces", headers={"Origin": "https://evil.example.com"})
        assert "access-control-allow-origin" not in r.headers


def test_dem_bad_query(client: httpx.Client, problem: Any, sid: str) -> None:
    url = f"/v1/surfaces/{sid}/dem"
    problem(client.get(url, params={"resolution": 0}), 422, "query.resolution")
    problem(client.get(url, params={"resolution": 1e-4}), 422, "query.resolution", "pixels")
    problem(client.get(url, params={"resolution": 1, "crs": "EPSG:999999"}), 422, "unknown CRS")


# --------------------------------------------------------------- server faults


def test_a_server_fault_is_a_500_with_a_request_id(
    start_server: Any, tmp_path: Any, problem: Any, synthetic: dict[str, Any]
) -> None:
    # A genuine server fault through the real server: a damaged row in the data dir's database. Reading it
    # raises a ValueError (a JSON decode error) that is no fault of the client: 500, not 422.
    import sqlite3

    data = tmp_path / "damaged"
    srv = start_server(data)
    with srv.client() as c:
        r = _post(c, synthetic)
        assert r.status_code == 201, r.text
        with sqlite3.connect(data / "breakline.sqlite3") as db:
            db.execute("UPDATE surfaces SET bbox = 'not json' WHERE id = ?", (r.json()["id"],))
        r = c.get("/v1/surfaces")
        body = problem(r, 500, "request id")
        assert body["type"].endswith("internal-error")
        rid = body["request_id"]
        assert len(rid) == 32 and r.headers["x-request-id"] == rid and rid in body["detail"]
        assert "JSONDecodeError" not in r.text and "Traceback" not in r.text  # no internals leak
    given = "trace-4711.abc"
    with srv.client() as c:  # a new connection: the server closes one whose request failed
        r = c.get("/v1/surfaces", headers={"X-Request-ID": given})  # a proxy's id is kept
        assert problem(r, 500)["request_id"] == given and r.headers["x-request-id"] == given
    srv.stop()
    log = srv.log_path.read_text(errors="replace")
    assert f"(request id {rid})" in log and f"(request id {given})" in log
    assert "Traceback" in log and "JSONDecodeError" in log


def test_error_mapping_of_the_handlers() -> None:
    # Which exception becomes which status, for exceptions raised where the real server cannot be made to
    # raise them on purpose (without a test-only route in the product): the handlers create_app installs
    # (errors.install), on a small app in-process, over httpx's ASGI transport.
    import asyncio

    from fastapi import FastAPI
    from pydantic import BaseModel

    from breakline.errors import InputError, NoCrsError
    from breakline_api import errors

    class Model(BaseModel):
        n: int

    app = FastAPI()
    errors.install(app)

    @app.get("/input")
    async def raise_input() -> None:
        raise InputError("feature 3 (lake), ring 0: ring is not closed")

    @app.get("/nocrs")
    async def raise_nocrs() -> None:
        raise NoCrsError()

    @app.get("/model")
    async def raise_model() -> None:
        Model.model_validate({"n": "many"})

    @app.get("/bug")
    async def raise_bug() -> None:
        raise ValueError("a bug, not bad input")

    async def get_all() -> list[httpx.Response]:
        transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)
        async with httpx.AsyncClient(transport=transport, base_url="http://test") as c:
            return [await c.get(p) for p in ("/input", "/nocrs", "/model", "/bug")]

    inp, nocrs, model, bug = asyncio.run(get_all())
    assert_problem(inp, 422, "feature 3 (lake), ring 0")
    assert inp.json()["type"].endswith("invalid-input")
    assert_problem(nocrs, 422, "no CRS")
    body = assert_problem(model, 422, "n:")
    assert body["errors"][0]["loc"] == ["n"]
    body = assert_problem(bug, 500, "request id")
    assert "a bug" not in bug.text and bug.headers["x-request-id"] == body["request_id"]


def assert_problem(r: httpx.Response, status: int, *fragments: str) -> dict[str, Any]:
    assert r.status_code == status, (r.status_code, r.text)
    assert r.headers["content-type"].startswith("application/problem+json")
    body = r.json()
    assert body["status"] == status and body["instance"] == r.request.url.path
    for f in fragments:
        assert f in body["detail"], (f, body["detail"])
    return dict(body)
