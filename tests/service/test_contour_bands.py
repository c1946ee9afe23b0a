"""Filled contour bands (Surface.contours(filled=True), Tin.contour_bands).

The reference for the band areas is independent of the C++ clipping: the
area of a triangle below height h has a closed form (the distribution of a
linear function over a triangle), so each band's area is a sum over
triangles of differences of that function, in numpy.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import shape

import breakline
from breakline.contours import contour_levels

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"


def _triangle_areas(s: breakline.Surface) -> np.ndarray:
    p = s.vertices[s.triangles]
    return 0.5 * np.abs(
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    )


def _fraction_below(zs: np.ndarray, h: float) -> np.ndarray:
    """Fraction of each triangle's area with z < h; zs (T, 3) sorted per row.

    For z0 <= z1 <= z2 and z0 < h <= z1 the region below h is a triangle
    similar to the corner at z0, of relative area (h-z0)^2 / ((z2-z0)(z1-z0));
    above z1 the complement is the similar corner at z2. Flat triangles are
    wholly below h iff their z < h.
    """
    z0, z1, z2 = zs[:, 0], zs[:, 1], zs[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        low = (h - z0) ** 2 / ((z2 - z0) * (z1 - z0))
        high = 1.0 - (z2 - h) ** 2 / ((z2 - z0) * (z2 - z1))
    f = np.where(h <= z1, low, high)
    f = np.where(h <= z0, 0.0, np.where(h > z2, 1.0, f))
    return np.where(z0 == z2, (z0 < h).astype(float), f)


def _reference_band_areas(s: breakline.Surface, levels: np.ndarray) -> np.ndarray:
    zs = np.sort(s.vertices[s.triangles, 2], axis=1)
    area = _triangle_areas(s)
    cuts = [np.zeros_like(area)] + [_fraction_below(zs, float(h)) for h in levels] + [np.ones_like(area)]
    return np.array([float((area * (cuts[b + 1] - cuts[b])).sum()) for b in range(levels.size + 1)])


def _geoms(fc):
    return [
        (f["properties"]["elevation_min"], f["properties"]["elevation_max"], shape(f["geometry"]))
        for f in fc["features"]
    ]


def _check_rings(fc) -> None:
    """RFC 7946 orientation, closed rings, valid polygons."""
    for f in fc["features"]:
        g = f["geometry"]
        polys = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
        assert g["type"] in ("Polygon", "MultiPolygon")
        for poly in polys:
            for k, ring in enumerate(poly):
                r = np.array(ring)
                assert r.shape[0] >= 4 and (r[0] == r[-1]).all()
                area2 = np.sum(r[:-1, 0] * r[1:, 1] - r[1:, 0] * r[:-1, 1])
                assert (area2 > 0) == (k == 0), "shells CCW, holes CW"
        geom = shape(g)
        assert geom.is_valid, shapely.is_valid_reason(geom)


def _lattice(z_of, n: int = 21, **options) -> breakline.Surface:
    g = np.arange(n, dtype=np.float64)
    x, y = np.meshgrid(g, g)
    return breakline.Surface.from_points(np.column_stack([x.ravel(), y.ravel(), z_of(x, y).ravel()]), **options)


def _surfaces():
    rng = np.random.default_rng(7)
    xy = rng.random((600, 2)) * 100
    bumpy = breakline.Surface.from_points(
        np.column_stack([xy, 10 * np.sin(xy[:, 0] / 13) + 8 * np.cos(xy[:, 1] / 17) + 0.05 * xy[:, 0]])
    )
    return {
        "bumpy": (bumpy, np.arange(-15.0, 20.0, 2.5)),
        # integer heights at integer levels: vertices on levels, whole edges at a level,
        # ridges and valleys exactly at a level between lower / higher facets
        "lattice_exact": (
            _lattice(lambda x, y: np.abs((x % 6) - 3) + np.abs((y % 4) - 2)),
            np.array([1.0, 2.0, 3.0, 4.0]),
        ),
        "saddle": (_lattice(lambda x, y: (x - 10) * (y - 10)), np.array([-50.0, -10.0, 0.0, 10.0, 50.0])),
        # a cone with a void: the bands are annuli with holes cut by the void
        "void": (
            breakline.Surface.from_points(
                np.column_stack([xy, np.hypot(xy[:, 0] - 50, xy[:, 1] - 50)]),
                boundary=[
                    np.array([[0, 0], [100, 0], [100, 100], [0, 100.0]]),
                    np.array([[40, 40], [40, 60], [60, 60], [60, 40.0]]),
                ],
            ),
            np.arange(5.0, 70.0, 5.0),
        ),
    }


SURFACES = _surfaces()


@pytest.mark.parametrize("name", [*SURFACES, "valley", "jacksboro"])
def test_band_areas_equal_the_per_triangle_reference(name, request) -> None:
    if name in SURFACES:
        s, levels = SURFACES[name]
    else:
        s = request.getfixturevalue(name)
        z = s.vertices[s.triangles, 2]
        levels = contour_levels(float(z.min()), float(z.max()), 2.0 if name == "valley" else 10.0)
    bands, stats = s.tin.index.contour_bands(s.tin.z, np.ascontiguousarray(levels), True)
    assert stats["orphan_holes"] == 0 and stats["extra_shells"] == 0
    got = np.zeros(levels.size + 1)
    for b, polys in enumerate(bands):
        for poly in polys:
            got[b] += shapely.Polygon(poly[0], poly[1:]).area
    ref = _reference_band_areas(s, levels)
    total = float(_triangle_areas(s).sum())
    assert np.abs(got - ref).max() <= 1e-9 * total, np.abs(got - ref).max()
    assert abs(got.sum() - total) <= 1e-10 * total  # the bands tile the surface


@pytest.mark.parametrize("name", [*SURFACES, "valley"])
def test_bands_are_valid_disjoint_and_cover_the_surface(name, request) -> None:
    if name in SURFACES:
        s, levels = SURFACES[name]
        fc = s.contours(levels=levels, filled=True, crs=s.crs)
    else:
        s = request.getfixturevalue(name)
        fc = s.contours(interval=2.0, filled=True, crs=s.crs)
    _check_rings(fc)
    geoms = [g for _, _, g in _geoms(fc)]
    union = shapely.union_all(geoms)
    total = float(_triangle_areas(s).sum())
    # no two bands overlap (the union has the sum of the areas) and together
    # they are the surface (the union of its triangles)
    assert abs(union.area - sum(g.area for g in geoms)) <= 1e-9 * total
    tris = shapely.union_all(shapely.polygons(s.vertices[s.triangles][:, :, :2]))
    assert shapely.symmetric_difference(union, tris).area <= 1e-9 * total


@pytest.mark.parametrize("name", ["valley", "jacksboro"])
def test_band_boundaries_are_contour_lines_or_the_surface_boundary(name, request) -> None:
    s = request.getfixturevalue(name)
    interval = 1.0 if name == "valley" else 5.0
    fc = s.contours(interval=interval, filled=True, crs=s.crs)
    lines = s.contours(interval=interval, crs=s.crs)
    on_level: dict[float, set[tuple[float, float]]] = {}
    for f in lines["features"]:
        on_level.setdefault(f["properties"]["elevation"], set()).update(map(tuple, f["geometry"]["coordinates"]))
    # the TIN boundary edges
    t, nb = s.triangles, s.neighbors
    a = np.concatenate([t[nb[:, i] < 0, (i + 1) % 3] for i in range(3)])
    b = np.concatenate([t[nb[:, i] < 0, (i + 2) % 3] for i in range(3)])
    pa, pb = s.vertices[a, :2], s.vertices[b, :2]
    scale = np.abs(s.vertices[:, :2]).max()
    n_level = n_boundary = 0
    seen: set[tuple[float, float]] = set()
    for f in fc["features"]:
        lo, hi = f["properties"]["elevation_min"], f["properties"]["elevation_max"]
        polys = [f["geometry"]["coordinates"]] if f["geometry"]["type"] == "Polygon" else f["geometry"]["coordinates"]
        for poly in polys:
            for ring in poly:
                for x, y in ring:
                    seen.add((x, y))
                    # bit for bit a vertex of a contour line of one of the band's levels ...
                    if (x, y) in on_level.get(lo, ()) or (x, y) in on_level.get(hi, ()):
                        n_level += 1
                        continue
                    # ... or on the surface's boundary
                    d = pb - pa
                    tt = np.clip(np.einsum("ij,ij->i", [x, y] - pa, d) / np.einsum("ij,ij->i", d, d), 0, 1)
                    gap = np.hypot(*(pa + tt[:, None] * d - [x, y]).T).min()
                    assert gap <= 1e-12 * scale, (x, y, lo, hi, gap)
                    n_boundary += 1
    assert n_level > 100 and n_boundary > 10
    # and every contour vertex is on a band boundary, except where the line
    # is a ridge exactly at the level between lower facets (traced from both
    # sides, see contour.hpp): that is inside the band below, with no area above
    missing = set().union(*on_level.values()) - seen
    at_vertex = {(x, y): z for x, y, z in s.vertices.tolist()}
    assert all(at_vertex.get(p) in on_level_of(p, on_level) for p in missing)
    assert len(missing) < 0.001 * len(seen)


def on_level_of(p, on_level) -> set[float]:
    return {h for h, pts in on_level.items() if p in pts}


def test_lake_lies_in_one_flat_band(valley) -> None:
    lake = next(
        f
        for f in json.loads((DEMO / "valley.geojson").read_text())["features"]
        if f["properties"].get("role") == "lake"
    )
    level = lake["properties"]["elevation"]
    from breakline import crs as bcrs

    rings = [bcrs.transform_xy(np.array(r)[:, :2], bcrs.WGS84, valley.crs) for r in lake["geometry"]["coordinates"]]
    water = shapely.Polygon(rings[0], rings[1:])
    for levels in (np.arange(455.0, 490.0, 1.0), np.array([460.0, level, 470.0])):  # the second: lake at a level
        fc = valley.contours(levels=levels, filled=True, crs=valley.crs)
        hit = [(lo, hi, g) for lo, hi, g in _geoms(fc) if g.intersection(water).area > 1e-9 * water.area]
        assert len(hit) == 1, [(lo, hi) for lo, hi, _ in hit]
        lo, hi, g = hit[0]
        assert lo <= level < hi
        assert g.intersection(water).area == pytest.approx(water.area, rel=1e-9)


def test_flat_surface_is_one_band() -> None:
    s = _lattice(lambda x, y: np.full_like(x, 7.0), n=5)
    fc = s.contours(levels=[5.0, 7.0, 9.0], filled=True)
    assert len(fc["features"]) == 1
    f = fc["features"][0]
    assert f["properties"] == {"elevation_min": 7.0, "elevation_max": 9.0}
    assert f["geometry"]["type"] == "Polygon" and len(f["geometry"]["coordinates"]) == 1
    assert shape(f["geometry"]).area == 16.0


def test_band_properties_and_crs(valley) -> None:
    fc = valley.contours(interval=5.0, filled=True, crs=valley.crs)
    z = valley.vertices[valley.triangles, 2]
    props = [f["properties"] for f in fc["features"]]
    assert props[0]["elevation_min"] == z.min() and props[-1]["elevation_max"] == z.max()
    for p, q in zip(props, props[1:], strict=False):
        assert p["elevation_max"] == q["elevation_min"] and q["elevation_min"] % 5 == 0
    assert fc["crs"]["properties"]["name"].startswith("urn:ogc:def:crs:EPSG::326")
    ll = valley.contours(interval=5.0, filled=True, crs="EPSG:4326")
    assert "crs" not in ll
    x, y = np.array(ll["features"][0]["geometry"]["coordinates"][0][0])
    assert -180 < x < 180 and -90 < y < 90
    assert len(ll["features"]) == len(fc["features"])


def test_band_errors(valley) -> None:
    with pytest.raises(ValueError, match="method='tin'"):
        valley.contours(interval=5.0, filled=True, method="raster")
    with pytest.raises(ValueError, match="index_every"):
        valley.contours(interval=5.0, filled=True, index_every=2)
    with pytest.raises(ValueError, match="strictly increasing"):
        valley.tin.contour_bands([2.0, 1.0])


def test_cli_filled(tmp_path) -> None:
    out = tmp_path / "bands.geojson"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "breakline.cli",
            "contours",
            str(DEMO / "valley.geojson"),
            "-o",
            str(out),
            "--interval",
            "5",
            "--filled",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    fc = json.loads(out.read_text())
    assert fc["features"] and all(f["geometry"]["type"] in ("Polygon", "MultiPolygon") for f in fc["features"])
    assert "bands" in r.stderr
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "breakline.cli",
            "contours",
            str(DEMO / "valley.geojson"),
            "-o",
            str(out),
            "--interval",
            "5",
            "--filled",
            "--method",
            "raster",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2 and "--filled" in r.stderr
