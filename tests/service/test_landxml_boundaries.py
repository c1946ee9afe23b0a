"""LandXML 1.2 export: the surface's extent as <Boundaries> (outer, void, island), parsed back."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import shapely

import breakline

NS = "{http://www.landxml.org/schema/LandXML-1.2}"


def _boundaries(data: bytes) -> tuple[list[tuple[str, np.ndarray, dict]], ET.Element]:
    root = ET.fromstring(data)
    src = root.find(f"{NS}Surfaces/{NS}Surface/{NS}SourceData")
    assert src is not None
    out = []
    for b in src.findall(f"{NS}Boundaries/{NS}Boundary"):
        vals = np.array(b.find(f"{NS}PntList3D").text.split(), dtype=np.float64).reshape(-1, 3)
        out.append((b.get("bndType"), vals, dict(b.attrib)))
    return out, src


def _check(s: breakline.Surface, data: bytes) -> list[tuple[str, np.ndarray, dict]]:
    bnds, src = _boundaries(data)
    assert next(c.tag for c in src) == NS + "Boundaries"  # before the breaklines
    root = ET.fromstring(data)
    pts = {tuple(map(float, p.text.split())) for p in root.iter(NS + "P")}
    for kind, nez, attrs in bnds:
        assert kind in ("outer", "void", "island") and attrs["edgeTrim"] == "true" and attrs["name"]
        assert (nez[0] == nez[-1]).all() and nez.shape[0] >= 4
        assert all(tuple(p) in pts for p in nez)  # every boundary point is a TIN point, z included
        e, n = nez[:, 1] - nez[0, 1], nez[:, 0] - nez[0, 0]  # relative: UTM magnitudes cancel
        signed = 0.5 * np.sum(e[:-1] * n[1:] - e[1:] * n[:-1])
        assert (signed > 0) == (kind != "void"), kind  # outer/island CCW, void CW in (E, N)
        assert abs(float(attrs["area"]) - shapely.Polygon(nez[:, [1, 0]]).area) <= 1e-9 * abs(signed)
    # the boundaries enclose exactly the triangles: outers minus voids plus islands
    polys = {
        k: shapely.union_all([shapely.Polygon(r[:, [1, 0]]) for kk, r, _ in bnds if kk == k])
        for k in ("outer", "void", "island")
    }
    region = polys["outer"].difference(polys["void"]).union(polys["island"])
    tris = shapely.union_all(shapely.polygons(s.vertices[s.triangles][:, :, :2]))
    assert shapely.symmetric_difference(region, tris).area <= 1e-9 * tris.area
    # and each TIN boundary edge lies on exactly one boundary ring
    t, nb = s.triangles, s.neighbors
    edges = {
        frozenset((tuple(s.vertices[t[k, (i + 1) % 3], :2]), tuple(s.vertices[t[k, (i + 2) % 3], :2])))
        for i in range(3)
        for k in np.flatnonzero(nb[:, i] < 0)
    }
    ring_edges = [
        frozenset((tuple(a[[1, 0]]), tuple(b[[1, 0]]))) for _, r, _ in bnds for a, b in zip(r[:-1], r[1:], strict=True)
    ]
    assert len(ring_edges) == len(set(ring_edges)) and set(ring_edges) == edges
    return bnds


def test_valley_has_its_survey_limit_and_void(valley) -> None:
    bnds = _check(valley, valley.mesh("landxml"))
    assert sorted(k for k, _, _ in bnds) == ["outer", "void"]  # the lake is surface, not a void


def test_convex_surface_has_one_outer_boundary() -> None:
    rng = np.random.default_rng(2)
    s = breakline.Surface.from_points(np.column_stack([rng.random((80, 2)) * 50, rng.random(80)]))
    bnds = _check(s, s.mesh("landxml"))
    assert [k for k, _, _ in bnds] == ["outer"]


def test_island_inside_a_void() -> None:
    g = np.linspace(0, 100, 21)
    x, y = np.meshgrid(g, g)
    xyz = np.column_stack([x.ravel(), y.ravel(), (0.1 * x + 0.05 * y).ravel()])

    def ring(lo, hi):
        return [[lo, lo], [hi, lo], [hi, hi], [lo, hi], [lo, lo]]

    fc = {
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32633"}},
        "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPoint", "coordinates": xyz.tolist()}},
            {
                "type": "Feature",
                "properties": {"role": "boundary"},
                "geometry": {"type": "Polygon", "coordinates": [ring(0, 100), ring(30, 70)]},
            },
            {
                "type": "Feature",
                "properties": {"role": "boundary"},
                "geometry": {"type": "Polygon", "coordinates": [ring(40, 60)]},
            },
        ],
    }
    s = breakline.Surface.from_geojson(fc)
    bnds = _check(s, s.mesh("landxml"))
    assert sorted(k for k, _, _ in bnds) == ["island", "outer", "void"]
    area = {k: float(a["area"]) for k, _, a in bnds}
    assert area == {"outer": 10000.0, "void": 1600.0, "island": 400.0}
