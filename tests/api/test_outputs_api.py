"""HTTP API, outputs: mesh files, PNG previews and the job list (real server process).

Mesh files and previews are compared with ``Surface.mesh`` / ``Surface.preview``
computed in-process from the same GeoJSON.
"""

from __future__ import annotations

import json
import re
import struct
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from breakline import Surface

FORMATS = ("ply", "vtp", "stl", "obj", "landxml", "geojson")
MEDIA = {
    "ply": "application/octet-stream",
    "vtp": "application/octet-stream",
    "stl": "model/stl",
    "obj": "model/obj",
    "landxml": "application/xml",
    "geojson": "application/geo+json",
}
EXT = {"landxml": "xml"}
LX = "{http://www.landxml.org/schema/LandXML-1.2}"


def _create(client: Any, fc: dict[str, Any]) -> str:
    r = client.post("/v1/surfaces", content=json.dumps(fc), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


def _local_mesh(surface: Surface, fmt: str, **kw: Any) -> bytes:
    data = surface.mesh(fmt, **kw)
    assert data is not None
    return data


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    return int(w), int(h)


def _without_timestamp(xml: bytes) -> bytes:
    return re.sub(rb' date="[^"]*" time="[^"]*"', b"", xml, count=1)


@pytest.fixture(scope="module")
def built(server: Any, make_synthetic: Any) -> tuple[str, Surface, dict[str, Any]]:
    fc = make_synthetic()
    with server.client() as c:
        sid = _create(c, fc)
    return sid, Surface.from_geojson(fc), fc


@pytest.mark.parametrize("fmt", FORMATS)
def test_mesh_matches_service(client: Any, built: Any, fmt: str, tmp_path: Path) -> None:
    sid, local, fc = built
    r = client.get(f"/v1/surfaces/{sid}/mesh", params={"format": fmt})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"].split(";")[0] == MEDIA[fmt]
    ext = EXT.get(fmt, fmt)
    assert r.headers["content-disposition"] == f'attachment; filename="{sid}.{ext}"'
    if fmt == "landxml":
        expected = _local_mesh(local, fmt, name=fc["name"])
        assert _without_timestamp(r.content) == _without_timestamp(expected)
        root = ET.fromstring(r.content)
        surf = root.find(f"{LX}Surfaces/{LX}Surface")
        assert surf is not None and surf.get("name") == fc["name"]
        pnts = surf.findall(f"{LX}Definition/{LX}Pnts/{LX}P")
        faces = surf.findall(f"{LX}Definition/{LX}Faces/{LX}F")
        assert len(faces) == local.triangles.shape[0]
        assert len(pnts) == np.unique(local.triangles).size
    elif fmt == "geojson":
        assert r.json() == json.loads(_local_mesh(local, fmt))
        assert len(r.json()["features"]) == local.triangles.shape[0]
    else:
        expected = _local_mesh(local, fmt)
        assert r.content == expected
        pv = pytest.importorskip("pyvista")
        path = tmp_path / f"mesh.{fmt}"
        path.write_bytes(r.content)
        m = pv.read(path)
        assert m.n_cells == local.triangles.shape[0]
        assert m.n_points == np.unique(local.triangles).size


def test_mesh_offset(client: Any, built: Any, problem: Any) -> None:
    sid, local, _ = built
    r = client.get(f"/v1/surfaces/{sid}/mesh", params={"format": "obj", "offset": "auto"})
    assert r.status_code == 200, r.text
    assert r.content == _local_mesh(local, "obj", offset="auto")
    problem(client.get(f"/v1/surfaces/{sid}/mesh", params={"format": "landxml", "offset": "auto"}), 422, "offset")


def test_mesh_bad_format_and_unknown_id(client: Any, built: Any, problem: Any) -> None:
    sid = built[0]
    body = problem(client.get(f"/v1/surfaces/{sid}/mesh", params={"format": "dxf"}), 422, "query.format")
    for f in FORMATS:
        assert f in body["detail"], body["detail"]
    problem(client.get(f"/v1/surfaces/{sid}/mesh"), 422, "query.format")
    missing = "0" * 32
    problem(client.get(f"/v1/surfaces/{missing}/mesh", params={"format": "ply"}), 404, missing)
    problem(client.get("/v1/surfaces/nope/mesh", params={"format": "ply"}), 404, "nope")


def test_preview_png(client: Any, built: Any) -> None:
    sid, local, _ = built
    r = client.get(f"/v1/surfaces/{sid}/preview.png", params={"width": 320, "height": 200})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "image/png"
    assert _png_size(r.content) == (320, 200)
    assert r.content == local.preview(size=(320, 200))
    r = client.get(f"/v1/surfaces/{sid}/preview.png")
    assert r.status_code == 200, r.text
    assert _png_size(r.content) == (1200, 900)
    for w, h in ((16, 16), (4000, 17)):
        r = client.get(f"/v1/surfaces/{sid}/preview.png", params={"width": w, "height": h})
        assert r.status_code == 200, r.text
        assert _png_size(r.content) == (w, h)


def test_preview_bounds_and_unknown_id(client: Any, built: Any, problem: Any) -> None:
    sid = built[0]
    cases = (({"width": 15}, "query.width"), ({"height": 4001}, "query.height"), ({"width": "x"}, "query.width"))
    for params, where in cases:
        problem(client.get(f"/v1/surfaces/{sid}/preview.png", params=params), 422, where)
    missing = "f" * 32
    problem(client.get(f"/v1/surfaces/{missing}/preview.png"), 404, missing)


def _wait(client: Any, job_id: str, timeout: float = 120.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        job = client.get(f"/v1/jobs/{job_id}").json()
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return job  # type: ignore[no-any-return]
        assert time.monotonic() < deadline, job
        time.sleep(0.02)


def test_job_list(start_server: Any, make_synthetic: Any, problem: Any) -> None:
    srv = start_server()  # own data dir: only this test's jobs
    with srv.client() as c:
        r = c.get("/v1/jobs")
        assert r.status_code == 200, r.text
        assert r.json() == {"data": [], "count": 0}
        sid = _create(c, make_synthetic())
        ids = []
        for interval in (1.0, 2.0, 5.0):
            r = c.post("/v1/jobs", json={"type": "contours", "surface": sid, "params": {"interval": interval}})
            assert r.status_code == 202, r.text
            ids.append(r.json()["id"])
        for jid in ids:
            assert _wait(c, jid)["status"] == "succeeded"
        r = c.get("/v1/jobs")
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["count"] == 3
        assert [j["id"] for j in body["data"]] == ids[::-1]  # newest first
        assert [j["params"]["interval"] for j in body["data"]] == [5.0, 2.0, 1.0]
        assert all(j["result"] == f"/v1/jobs/{j['id']}/result" for j in body["data"])
        page = c.get("/v1/jobs", params={"limit": 1, "offset": 1}).json()
        assert page["count"] == 3 and [j["id"] for j in page["data"]] == [ids[1]]
        done = c.get("/v1/jobs", params={"status": "succeeded"}).json()
        assert done["count"] == 3
        none = c.get("/v1/jobs", params={"status": "failed"}).json()
        assert none == {"data": [], "count": 0}
        problem(c.get("/v1/jobs", params={"status": "bogus"}), 422, "query.status")
        problem(c.get("/v1/jobs", params={"limit": 0}), 422, "query.limit")
        problem(c.get("/v1/jobs", params={"offset": -1}), 422, "query.offset")
