"""Surface.mesh: PLY / VTP / STL / OBJ read back with pyvista, LandXML and GeoJSON parsed."""

from __future__ import annotations

import datetime as dt
import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import orjson
import pytest

from breakline import Surface
from breakline.errors import InputError
from breakline.meshes import FORMATS, chain_edges

pv = pytest.importorskip("pyvista")

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo" / "valley.geojson"
NS = "{http://www.landxml.org/schema/LandXML-1.2}"


@pytest.fixture(scope="module")
def valley() -> Surface:
    return Surface.from_geojson(DEMO)


@pytest.fixture(scope="module")
def planar() -> Surface:
    """Planar coordinates (no CRS), a breakline and a lake: small and exact."""
    g = np.linspace(0.0, 100.0, 11)
    X, Y = np.meshgrid(g, g)
    xyz = np.column_stack([X.ravel(), Y.ravel(), 0.05 * X.ravel() + 0.02 * Y.ravel() + 10])
    ring = np.array([[30.0, 30.0], [60.0, 32.0], [55.0, 60.0], [32.0, 58.0]])
    return Surface.from_points(
        xyz, breaklines=[np.array([[5.0, 80.0, 20.0], [95.0, 85.0, 21.0]])], lakes=[(ring, 11.0)]
    )


def used(s: Surface) -> tuple[np.ndarray, np.ndarray]:
    """(used vertices in order, triangles renumbered) as the writers define them."""
    ids = np.unique(s.triangles)
    new = np.full(s.vertices.shape[0], -1)
    new[ids] = np.arange(ids.size)
    return s.vertices[ids], new[s.triangles]


def faces_of(mesh) -> np.ndarray:  # noqa: ANN001 - pyvista type
    f = np.asarray(mesh.faces).reshape(-1, 4)
    assert (f[:, 0] == 3).all()
    return f[:, 1:]


@pytest.mark.parametrize("fmt", ["vtp", "obj"])
def test_float64_formats_read_back_exactly(planar: Surface, valley: Surface, tmp_path: Path, fmt: str) -> None:
    for s in (planar, valley):
        v, t = used(s)
        path = tmp_path / f"m.{fmt}"
        assert s.mesh(fmt, path) is None
        m = pv.read(path)
        assert m.n_points == v.shape[0] and m.n_cells == t.shape[0]
        np.testing.assert_allclose(np.asarray(m.points, dtype=np.float64), v, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(faces_of(m), t)
    assert path.read_bytes() == valley.mesh(fmt)


def test_vtp_has_elevation_and_offset(valley: Surface, tmp_path: Path) -> None:
    v, _ = used(valley)
    valley.mesh("vtp", tmp_path / "m.vtp", offset="auto")
    m = pv.read(tmp_path / "m.vtp")
    off = np.asarray(m.field_data["offset"])
    np.testing.assert_array_equal(off, [440000.0, 5205000.0, 0.0])
    np.testing.assert_array_equal(np.asarray(m.point_data["elevation"]), v[:, 2])
    np.testing.assert_allclose(np.asarray(m.points) + off, v, rtol=0, atol=1e-6)


@pytest.mark.parametrize("fmt", ["ply", "stl"])
def test_float32_formats_with_offset(valley: Surface, tmp_path: Path, fmt: str) -> None:
    v, t = used(valley)
    off = np.array([440000.0, 5205000.0, 0.0])
    path = tmp_path / f"m.{fmt}"
    valley.mesh(fmt, path, offset="auto")
    m = pv.read(path)
    assert m.n_cells == t.shape[0]
    pts = np.asarray(m.points, dtype=np.float64) + off
    if fmt == "ply":  # PLY keeps the vertex list and the faces
        assert m.n_points == v.shape[0]
        np.testing.assert_allclose(pts, v, rtol=0, atol=1e-3)
        np.testing.assert_array_equal(faces_of(m), t)
    else:  # STL is a triangle soup: compare the corners of each triangle
        assert m.n_points == v.shape[0]  # VTK merges the soup's corners back
        corners = pts[faces_of(m)]
        np.testing.assert_allclose(corners, v[t], rtol=0, atol=1e-3)


def test_utm_ply_is_double_and_stl_is_refused_without_offset(valley: Surface) -> None:
    ply = valley.mesh("ply")
    assert ply is not None and b"property double x" in ply.split(b"end_header")[0]
    with pytest.raises(InputError, match="offset='auto'"):
        valley.mesh("stl")


def test_offset_triple_and_errors(planar: Surface) -> None:
    data = planar.mesh("obj", offset=(10.0, 20.0, 5.0))
    assert data is not None
    with pytest.raises(ValueError, match="offset must be"):
        planar.mesh("ply", offset="origin")
    with pytest.raises(ValueError, match="offset is not supported for landxml"):
        planar.mesh("landxml", offset="auto")
    with pytest.raises(ValueError, match="unknown mesh format 'dxf'"):
        planar.mesh("dxf")
    assert set(FORMATS) == {"ply", "vtp", "stl", "obj", "landxml", "geojson"}


def parse_landxml(data: bytes) -> dict:
    out: dict = {"points": [], "faces": [], "breaklines": [], "root": None, "units": None}
    for event, el in ET.iterparse(io.BytesIO(data), events=("start", "end")):
        if event == "start":
            if out["root"] is None:
                out["root"] = dict(el.attrib, tag=el.tag)
            continue
        if el.tag == NS + "P":
            out["points"].append((int(el.get("id")), [float(v) for v in el.text.split()]))
            el.clear()
        elif el.tag == NS + "F":
            out["faces"].append([int(v) for v in el.text.split()])
            el.clear()
        elif el.tag == NS + "Breakline":
            assert el.get("brkType") == "standard"
            vals = [float(v) for v in el.find(NS + "PntList3D").text.split()]
            assert len(vals) % 3 == 0
            out["breaklines"].append(np.array(vals).reshape(-1, 3))
        elif el.tag == NS + "Units":
            out["units"] = [c.tag for c in el]
        elif el.tag == NS + "Definition":
            out["definition"] = dict(el.attrib)
        elif el.tag == NS + "Surface":
            out["surface"] = dict(el.attrib)
    return out


def test_landxml(valley: Surface, tmp_path: Path) -> None:
    v, t = used(valley)
    when = dt.datetime(2024, 5, 1, 12, 30, 0, tzinfo=dt.UTC)
    data = valley.mesh("landxml", name="valley", timestamp=when)
    assert data.startswith(
        b'<?xml version="1.0" encoding="UTF-8"?>\n<LandXML xmlns="http://www.landxml.org/schema/LandXML-1.2"'
    )
    x = parse_landxml(data)
    assert x["root"]["tag"] == NS + "LandXML" and x["root"]["version"] == "1.2"
    assert x["root"]["date"] == "2024-05-01" and x["root"]["time"] == "12:30:00"
    assert x["units"] == [NS + "Metric"]
    assert x["surface"]["name"] == "valley" and x["definition"]["surfType"] == "TIN"
    # points: 1-based consecutive ids, "northing easting elevation"
    ids = [i for i, _ in x["points"]]
    assert ids == list(range(1, v.shape[0] + 1))
    nez = np.array([p for _, p in x["points"]])
    np.testing.assert_array_equal(nez[:, 0], v[:, 1])  # N = y, exactly (shortest repr round-trips)
    np.testing.assert_array_equal(nez[:, 1], v[:, 0])  # E = x
    np.testing.assert_array_equal(nez[:, 2], v[:, 2])
    # faces: 1-based, the same triangles, CCW in (E, N)
    f = np.array(x["faces"]) - 1
    assert f.min() == 0 and f.max() == v.shape[0] - 1
    np.testing.assert_array_equal(f, t)
    e, n = nez[:, 1], nez[:, 0]
    de1, dn1 = e[f[:, 1]] - e[f[:, 0]], n[f[:, 1]] - n[f[:, 0]]
    de2, dn2 = e[f[:, 2]] - e[f[:, 0]], n[f[:, 2]] - n[f[:, 0]]
    cross = de1 * dn2 - dn1 * de2
    assert (cross > 0).all()
    # breaklines: every constrained edge exactly once, as consecutive points
    seg = []
    for line in x["breaklines"]:
        seg += [tuple(sorted((tuple(a), tuple(b)))) for a, b in zip(line[:-1], line[1:], strict=True)]
    assert len(seg) == len(set(seg)) == valley.constrained_edges.shape[0]
    want = {
        tuple(sorted((tuple(valley.vertices[a][[1, 0, 2]]), tuple(valley.vertices[b][[1, 0, 2]]))))
        for a, b in valley.constrained_edges
    }
    assert set(seg) == want
    assert float(x["definition"]["elevMin"]) == v[:, 2].min()
    # to a file: the same bytes
    valley.mesh("landxml", tmp_path / "v.xml", name="valley", timestamp=when)
    assert (tmp_path / "v.xml").read_bytes() == data


def test_landxml_coordinate_system(valley: Surface, planar: Surface) -> None:
    root = ET.fromstring(valley.mesh("landxml"))
    cs = root.find(NS + "CoordinateSystem")
    assert cs is not None and cs.get("epsgCode") == "32632" and "UTM zone 32N" in cs.get("ogcWktCode")
    assert ET.fromstring(planar.mesh("landxml")).find(NS + "CoordinateSystem") is None


def test_geojson_triangles(valley: Surface, planar: Surface) -> None:
    fc = orjson.loads(planar.mesh("geojson"))
    assert fc["type"] == "FeatureCollection"
    feats = fc["features"]
    assert len(feats) == planar.triangles.shape[0]
    for k, feat in enumerate(feats):
        assert feat["type"] == "Feature" and feat["properties"]["triangle"] == k
        geom = feat["geometry"]
        assert geom["type"] == "Polygon" and len(geom["coordinates"]) == 1
        ring = np.array(geom["coordinates"][0])
        assert ring.shape == (4, 3) and (ring[0] == ring[-1]).all()
        np.testing.assert_array_equal(ring[:3], planar.vertices[planar.triangles[k]])
        area2 = np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
        assert area2 > 0, "RFC 7946: exterior rings are counter-clockwise"
    # a surface with a CRS: WGS84 lon/lat by default (RFC 7946)
    fc = orjson.loads(valley.mesh("geojson"))
    ring = np.array(fc["features"][0]["geometry"]["coordinates"][0])
    assert 8.2 < ring[0, 0] < 8.23 and 46.99 < ring[0, 1] < 47.01
    assert len(fc["features"]) == valley.triangles.shape[0]
    with pytest.raises(ValueError, match="no CRS"):
        planar.mesh("geojson", crs=4326)


def test_chain_edges() -> None:
    # a path 0-1-2-3, a ring 10-11-12, a junction at 20 with three arms
    edges = [(2, 1), (0, 1), (3, 2), (10, 11), (12, 11), (10, 12), (20, 21), (20, 22), (23, 20)]
    lines = chain_edges(np.array(edges))
    got = {(tuple(ids.tolist()), closed) for ids, closed in lines}
    assert ((0, 1, 2, 3), False) in got
    assert ((10, 11, 12, 10), True) in got or ((10, 12, 11, 10), True) in got
    arms = {ids for ids, closed in got if 20 in ids}
    assert arms == {(20, 21), (20, 22), (20, 23)}
    assert sum(len(ids) - 1 for ids, _ in lines) == len(edges)
    assert chain_edges(np.empty((0, 2))) == []
