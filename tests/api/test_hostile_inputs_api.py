"""Hostile inputs over real HTTP: each is a 4xx problem naming what is wrong, and the server stays up.

Each case was a 500 (or worse) once: found by hand and by schemathesis
against ``breakline serve`` (issue 18). A case sends its request(s) to the
shared server and checks the problem's status and that its ``detail``
names the parameter or the feature; ``/healthz`` must answer after each.
Then the server's own fault, a data dir it cannot write: refused at
start-up in one line; turned read-only while serving, a 503 for writes
while reads still work (the server runs as another user when the tests
run as root, to whom every directory is writable).
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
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


@pytest.fixture(scope="module")
def subnormal(server: Any) -> str:
    """A surface of subnormal coordinates (its extent is 1e-323)."""
    pts = [[5e-324, 0, 1], [1e-323, 0, 2], [0, 5e-324, 3], [1e-323, 1e-323, 4]]
    with server.client() as c:
        r = c.post("/v1/surfaces?crs=EPSG:32632", json=_points_collection(pts))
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
    "dem-of-subnormal-surface": Case(_get("/v1/surfaces/{subnormal}/dem"), 422, ("query.resolution", "extent")),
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
    "profile-position-of-one-number": Case(
        _post_json("/v1/surfaces/{square}/profile", {"line": {"type": "LineString", "coordinates": [[1], [5, 5]]}}),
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


@pytest.mark.parametrize("name", list(CASES))
def test_hostile_input_is_a_4xx_problem(
    client: httpx.Client, square: str, huge: str, subnormal: str, problem: Any, name: str
) -> None:
    case = CASES[name]
    r = case.send(client, {"square": square, "huge": huge, "subnormal": subnormal})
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


# ---------------------------------------------------------------- a data dir that cannot be written

# as root every directory is writable: the server then runs as nobody
_AS_OTHER = (
    ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
    if os.geteuid() == 0 and shutil.which("setpriv")
    else []
)
_NOBODY = 65534


@functools.cache
def _why_not_read_only() -> str | None:
    """Why a read-only data dir cannot be shown here (None: it can).

    As root every directory is writable, so the server must run as nobody,
    who must be able to run this interpreter and import the server (a venv
    in a 0700 temporary clone is root's alone).
    """
    if os.geteuid() != 0:
        return None
    if not _AS_OTHER:
        return "running as root without setpriv: every dir is writable"
    probe = subprocess.run(
        [*_AS_OTHER, sys.executable, "-c", "import breakline_api.main, uvicorn"], capture_output=True, timeout=60
    )
    return None if probe.returncode == 0 else "nobody cannot import the server from this venv (its folders are root's)"


def _own_dir(path: Path) -> Path:
    """A data dir the server's user may write (nobody's when the tests run as root)."""
    path.mkdir(parents=True)
    if _AS_OTHER:
        os.chown(path, _NOBODY, _NOBODY)
    return path


def _serve(data_dir: Path, *args: str) -> subprocess.Popen[str]:
    port = socket.socket()
    port.bind(("127.0.0.1", 0))
    number = port.getsockname()[1]
    port.close()
    env = {k: v for k, v in os.environ.items() if not k.startswith("BREAKLINE_")}
    cmd = [*_AS_OTHER, sys.executable, "-m", *args, "--host", "127.0.0.1", "--port", str(number)]
    if "uvicorn" not in args:
        cmd += ["--data-dir", str(data_dir)]
    env["BREAKLINE_DATA_DIR"] = str(data_dir)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.port = number  # type: ignore[attr-defined]
    return proc


@pytest.fixture()
def world_tmp() -> Iterator[Path]:
    """A temporary dir another user can reach (pytest's tmp_path is root's alone)."""
    path = Path(tempfile.mkdtemp(prefix="breakline-ro-"))
    path.chmod(0o755)
    try:
        yield path
    finally:
        for p in path.rglob("*"):
            if p.is_dir():
                p.chmod(0o755)
        shutil.rmtree(path)


@pytest.mark.parametrize(
    "command",
    [["breakline_api.cli", "--log-level", "warning"], ["uvicorn", "breakline_api.main:create_app", "--factory"]],
    ids=["breakline-serve", "uvicorn-factory"],
)
def test_read_only_data_dir_is_refused_at_startup_in_one_line(world_tmp: Path, command: list[str]) -> None:
    if (why := _why_not_read_only()) is not None:
        pytest.skip(why)
    data = world_tmp / "data"
    data.mkdir()
    data.chmod(0o555)  # and, as root's, not nobody's
    proc = _serve(data, *command)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    assert proc.returncode != 0
    assert "Traceback" not in err, err
    lines = [ln for ln in err.strip().splitlines() if "not writable" in ln]
    assert len(lines) == 1 and str(data) in lines[0], err


def test_data_dir_turned_read_only_gives_503_on_writes_and_reads_still_work(world_tmp: Path, problem: Any) -> None:
    if (why := _why_not_read_only()) is not None:
        pytest.skip(why)
    data = _own_dir(world_tmp / "data")
    proc = _serve(data, "uvicorn", "breakline_api.main:create_app", "--factory", "--log-level", "warning")
    url = f"http://127.0.0.1:{proc.port}"  # type: ignore[attr-defined]
    try:
        with httpx.Client(base_url=url, timeout=60) as c:
            for _ in range(600):
                try:
                    if c.get("/healthz").status_code == 200:
                        break
                except httpx.TransportError:
                    time.sleep(0.1)
            r = c.post("/v1/surfaces?crs=EPSG:2056", json=_points_collection(SQUARE))
            assert r.status_code == 201, r.text
            sid = r.json()["id"]
            (data / "surfaces").chmod(0o555)  # as if remounted read-only
            w = c.post("/v1/surfaces?crs=EPSG:2056", json=_points_collection(SQUARE))
            body = problem(w, 503, "data dir")
            assert body["type"].endswith("storage-unavailable")
            assert "/" not in body["detail"]  # no server paths
            assert c.get("/v1/surfaces").status_code == 200
            assert c.get(f"/v1/surfaces/{sid}").status_code == 200
            e = c.post(f"/v1/surfaces/{sid}/elevations", json={"points": [[5, 5]]})
            assert e.status_code == 200 and e.json()["z"] == [2.5], e.text
            assert c.get("/healthz").status_code == 200
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
