"""Hostile inputs over real HTTP: each is a 4xx problem naming what is wrong, and the server stays up.

Each case was a 500 (or worse) once: found by hand and by schemathesis
against ``breakline serve`` (issue 18). A case sends its request(s) to the
shared server and checks the problem's status and that its ``detail``
names the parameter or the feature; ``/healthz`` must answer after each.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import httpx
import pytest

LOCAL_WKT = (
    'ENGCRS["site grid",EDATUM["site datum"],CS[Cartesian,2],'
    'AXIS["easting (X)",east,LENGTHUNIT["metre",1]],AXIS["northing (Y)",north,LENGTHUNIT["metre",1]]]'
)


def _points_collection(coords: Any, **top: Any) -> dict[str, Any]:
    return {
        "type": "FeatureCollection",
        **top,
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "survey"},
                "geometry": {"type": "MultiPoint", "coordinates": coords},
            }
        ],
    }


SQUARE = [[0.0, 0.0, 1.0], [10.0, 0.0, 2.0], [10.0, 10.0, 3.0], [0.0, 10.0, 4.0], [5.0, 5.0, 2.5]]
HUGE = [[-1.5e308, 0, 1], [1.5e308, 0, 2], [1.5e308, 1e308, 3], [-1.5e308, 1e308, 4]]


@pytest.fixture(scope="module")
def square(server: Any) -> str:
    """A small planar surface (EPSG:2056) to ask products of."""
    with server.client() as c:
        r = c.post("/v1/surfaces?crs=EPSG:2056", json=_points_collection(SQUARE))
        assert r.status_code == 201, r.text
        return str(r.json()["id"])


@pytest.fixture(scope="module")
def huge(server: Any) -> str:
    """A surface spanning coordinates near 1e308."""
    with server.client() as c:
        r = c.post("/v1/surfaces?crs=EPSG:32632", json=_points_collection(HUGE))
        assert r.status_code == 201, r.text
        return str(r.json()["id"])


@dataclass(frozen=True)
class Case:
    """One hostile request: ``send(client, ids)`` returns the response; the expected status and detail fragments."""

    send: Callable[[httpx.Client, dict[str, str]], httpx.Response]
    status: int | tuple[int, ...]
    fragments: tuple[str, ...]


def _post_raw(path: str, body: bytes) -> Callable[[httpx.Client, dict[str, str]], httpx.Response]:
    return lambda c, ids: c.post(path.format(**ids), content=body, headers={"Content-Type": "application/json"})


def _post_json(path: str, obj: Any) -> Callable[[httpx.Client, dict[str, str]], httpx.Response]:
    return lambda c, ids: c.post(path.format(**ids), json=obj)


def _get(path: str, **params: Any) -> Callable[[httpx.Client, dict[str, str]], httpx.Response]:
    return lambda c, ids: c.get(path.format(**ids), params=params)


def _upload(filename: bytes) -> Callable[[httpx.Client, dict[str, str]], httpx.Response]:
    """A multipart upload whose points part has ``filename`` byte for byte (httpx would escape a NUL)."""
    body = (
        b"--b0undary\r\n"
        b'Content-Disposition: form-data; name="points"; filename="' + filename + b'"\r\n'
        b"Content-Type: text/csv\r\n\r\n"
        b"x,y,z\n0,0,1\n10,0,2\n0,10,3\n\r\n"
        b"--b0undary--\r\n"
    )
    headers = {"Content-Type": "multipart/form-data; boundary=b0undary"}
    return lambda c, ids: c.post("/v1/surfaces?crs=EPSG:2056", content=body, headers=headers)


_BIG_INT = b"1" * 5000
_DEEP = "[" * 1000 + "0" + "]" * 1000

CASES: dict[str, Case] = {
    # Python's int-from-string limit (4,300 digits) in the stdlib parser the body falls back to
    "integer-over-4300-digits": Case(
        _post_raw(
            "/v1/surfaces?crs=EPSG:2056",
            b'{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},'
            b'"geometry":{"type":"Point","coordinates":[' + _BIG_INT + b",0,1]}}]}",
        ),
        400,
        ("request body", "digits"),
    ),
    "integer-over-4300-digits-elevations": Case(
        _post_raw("/v1/surfaces/{square}/elevations", b'{"points":[[' + _BIG_INT + b",1]]}"),
        (400, 422),
        ("body",),
    ),
    # a lone surrogate cannot be stored or written back as UTF-8
    "lone-surrogate-in-name": Case(
        _post_raw(
            "/v1/surfaces?crs=EPSG:2056",
            json.dumps(_points_collection(SQUARE, name="\ud800")).encode(),
        ),
        400,
        ("request body", "surrogate"),
    ),
    "coordinates-nested-1000-deep": Case(
        _post_raw(
            "/v1/surfaces?crs=EPSG:2056",
            (
                '{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},'
                '"geometry":{"type":"MultiPoint","coordinates":' + _DEEP + "}}]}"
            ).encode(),
        ),
        422,
        ("feature 0", "position"),
    ),
    "dem-resolution-subnormal": Case(_get("/v1/surfaces/{square}/dem", resolution=5e-324), 422, ("resolution",)),
    "contours-interval-subnormal": Case(_get("/v1/surfaces/{square}/contours", interval=5e-324), 422, ("interval",)),
    "contours-job-interval-subnormal": Case(
        lambda c, ids: c.post(
            "/v1/jobs", json={"type": "contours", "surface": ids["square"], "params": {"interval": 5e-324}}
        ),
        422,
        ("params.interval",),
    ),
    "profile-spacing-1e-12": Case(
        _post_json(
            "/v1/surfaces/{square}/profile",
            {"line": {"type": "LineString", "coordinates": [[0, 0], [10, 10]]}, "spacing": 1e-12},
        ),
        (413, 422),
        ("spacing",),
    ),
    # (CRSs go in the query parameter)
    "engineering-crs": Case(
        lambda c, ids: c.post("/v1/surfaces", params={"crs": LOCAL_WKT}, json=_points_collection(SQUARE)),
        422,
        ("crs", "engineering"),
    ),
    "geocentric-working-crs": Case(
        lambda c, ids: c.post("/v1/surfaces", params={"crs": "EPSG:4978"}, json=_points_collection(SQUARE)),
        422,
        ("crs", "geocentric"),
    ),
    "surfaces-offset-2-63": Case(_get("/v1/surfaces", offset=2**63), 422, ("offset",)),
    "jobs-offset-2-63": Case(_get("/v1/jobs", offset=2**63), 422, ("offset",)),
    "upload-filename-dotdot": Case(_upload(b".."), 422, ("form.points", "file name")),
    "upload-filename-nul": Case(_upload(b"pts\x00.csv"), 422, ("form.points", "file name")),
    "upload-filename-over-255-bytes": Case(_upload(b"p" * 300 + b".csv"), 422, ("form.points", "file name")),
    "mesh-ply-offset-auto-1e308": Case(
        _get("/v1/surfaces/{huge}/mesh", format="ply", offset="auto"), 422, ("offset", "ply")
    ),
    "string-coordinate-elevations": Case(
        _post_json("/v1/surfaces/{square}/elevations", {"points": [["5", "5"]]}), 422, ("body.points[0]",)
    ),
    "boolean-coordinate-elevations": Case(
        _post_json("/v1/surfaces/{square}/elevations", {"points": [[True, 5.0]]}), 422, ("body.points[0]",)
    ),
    "boolean-coordinate-profile": Case(
        _post_json(
            "/v1/surfaces/{square}/profile", {"line": {"type": "LineString", "coordinates": [[True, 0], [5, 5]]}}
        ),
        422,
        ("body.line.coordinates[0]",),
    ),
    "boolean-coordinate-survey": Case(
        _post_json("/v1/surfaces?crs=EPSG:2056", _points_collection([*SQUARE, [True, 2.0, 3.0]])),
        422,
        ("feature 0", "coordinate 5"),
    ),
    "string-coordinate-survey": Case(
        _post_json("/v1/surfaces?crs=EPSG:2056", _points_collection([*SQUARE, ["1", 2.0, 3.0]])),
        422,
        ("feature 0", "coordinate 5"),
    ),
}

#: cases another change fixes (the profile's sample limit, counted before sampling)
PENDING = {"profile-spacing-1e-12": "the profile sample limit (BREAKLINE_MAX_RESPONSE_BYTES work) refuses it"}


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.xfail(reason=PENDING[n])) if n in PENDING else n for n in CASES]
)
def test_hostile_input_is_a_4xx_problem(client: httpx.Client, square: str, huge: str, problem: Any, name: str) -> None:
    case = CASES[name]
    r = case.send(client, {"square": square, "huge": huge})
    statuses = case.status if isinstance(case.status, tuple) else (case.status,)
    assert r.status_code in statuses, (r.status_code, r.text)
    problem(r, r.status_code, *case.fragments)
    assert client.get("/healthz").status_code == 200


def _refs(node: Any) -> list[str]:
    if isinstance(node, dict):
        return [v for k, v in node.items() if k == "$ref" and isinstance(v, str)] + [
            r for k, v in node.items() if k != "$ref" for r in _refs(v)
        ]
    if isinstance(node, list):
        return [r for v in node for r in _refs(v)]
    return []


def test_every_openapi_ref_resolves(client: httpx.Client) -> None:
    doc = client.get("/openapi.json").json()
    refs = _refs(doc)
    assert refs
    for ref in refs:
        assert ref.startswith("#/"), ref
        node: Any = doc
        for part in ref[2:].split("/"):
            assert isinstance(node, dict) and part in node, f"unresolvable $ref {ref}"
            node = node[part]


def test_core_internals_do_not_leak_into_problems(client: httpx.Client, square: str) -> None:
    """A request the core cannot size (a vector over max_size) is refused before the core is asked."""
    for params in ({"interval": 5e-324}, {"interval": 1e-300, "base": -1e300}):
        r = client.get(f"/v1/surfaces/{square}/contours", params=params)
        assert 400 <= r.status_code < 500, r.text
        assert "std::" not in r.text and "max_size" not in r.text, r.text


def test_utf8_api_key_is_accepted(start_server: Any, tmp_path: Any) -> None:
    key = "clé-secrète-ünïcode"
    srv = start_server(tmp_path / "keyed", env={"BREAKLINE_API_KEYS": key})
    with srv.client() as c:
        ok = c.get("/v1/surfaces", headers=[(b"X-API-Key", key.encode("utf-8"))])
        assert ok.status_code == 200, ok.text
        bearer = c.get("/v1/surfaces", headers=[(b"Authorization", b"Bearer " + key.encode("utf-8"))])
        assert bearer.status_code == 200, bearer.text
        # the same text in latin-1 is other bytes: not the key
        other = c.get("/v1/surfaces", headers=[(b"X-API-Key", key.encode("latin-1"))])
        assert other.status_code == 401, other.text
        assert c.get("/healthz").status_code == 200
