"""HTTP mesh downloads keep UTM coordinates within 1 mm (real server, the valley demo at northings ~5.2e6).

The files are read back (PLY and STL parsed, OBJ and VTP with pyvista);
with ``offset=auto`` the offset in the file and in ``X-Breakline-Offset``
is added back before comparing with the surface's vertices.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from breakline import Surface
from tests.mesh_files import max_error, read_obj, read_ply, read_stl, read_vtp, used_vertices

VALLEY = Path(__file__).resolve().parents[2] / "data" / "demo" / "valley.geojson"
MM = 1e-3


@pytest.fixture(scope="module")
def valley(server: Any) -> tuple[str, np.ndarray, np.ndarray]:
    with server.client() as c:
        r = c.post("/v1/surfaces", content=VALLEY.read_bytes(), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    s = Surface.from_geojson(VALLEY)
    v, t = used_vertices(s.vertices, s.triangles)
    assert v[:, 1].min() > 5.2e6
    return str(r.json()["id"]), v, t


def _read(fmt: str, data: bytes, tmp_path: Path, v: np.ndarray, t: np.ndarray) -> tuple[float, np.ndarray | None]:
    """(max coordinate error after the file's offset, the file's offset)."""
    if fmt == "ply":
        pts, _, offset, _ = read_ply(data)
        return max_error(pts, v, offset), offset
    if fmt == "stl":
        corners, offset = read_stl(data)
        return max_error(corners, v[t], offset), offset
    path = tmp_path / f"m.{fmt}"
    path.write_bytes(data)
    pts, offset = (read_obj if fmt == "obj" else read_vtp)(path)
    return max_error(pts, v, offset), offset


@pytest.mark.parametrize("fmt", ["ply", "obj", "stl", "vtp"])
def test_offset_auto_recorded_in_file_and_header(client: Any, valley: Any, tmp_path: Path, fmt: str) -> None:
    sid, v, t = valley
    r = client.get(f"/v1/surfaces/{sid}/mesh", params={"format": fmt, "offset": "auto"})
    assert r.status_code == 200, r.text
    header = np.array([float(c) for c in r.headers["x-breakline-offset"].split(",")])
    np.testing.assert_array_equal(header, [440000.0, 5205000.0, 0.0])
    err, offset = _read(fmt, r.content, tmp_path, v, t)
    assert offset is not None
    np.testing.assert_array_equal(offset, header)
    assert err <= MM
    head = client.head(f"/v1/surfaces/{sid}/mesh", params={"format": fmt, "offset": "auto"})
    assert head.headers["x-breakline-offset"] == r.headers["x-breakline-offset"]


@pytest.mark.parametrize("fmt", ["ply", "obj", "vtp"])
def test_without_offset_within_a_millimetre(client: Any, valley: Any, tmp_path: Path, fmt: str) -> None:
    sid, v, t = valley
    r = client.get(f"/v1/surfaces/{sid}/mesh", params={"format": fmt})
    assert r.status_code == 200, r.text
    assert "x-breakline-offset" not in r.headers
    err, offset = _read(fmt, r.content, tmp_path, v, t)
    assert offset is None and err <= MM
    if fmt == "ply":
        assert b"property double x" in r.content.split(b"end_header")[0]


def test_stl_without_offset_refused_naming_offset_auto(client: Any, valley: Any, problem: Any) -> None:
    sid = valley[0]
    body = problem(client.get(f"/v1/surfaces/{sid}/mesh", params={"format": "stl"}), 422, "offset='auto'")
    assert "float32" in body["detail"]


def test_openapi_documents_precision_and_offset_header(client: Any) -> None:
    op = client.get("/openapi.json").json()["paths"]["/v1/surfaces/{surface_id}/mesh"]["get"]
    assert "X-Breakline-Offset" in op["responses"]["200"]["headers"]
    assert "property double" in op["description"] and "1 mm" in op["description"]
