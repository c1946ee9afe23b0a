"""Contour lines (breakline.contours, Surface.contours)."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import breakline
from breakline import InputError
from breakline.contours import contour_levels, write_geojson

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"


def _hill(n: int = 61, size: float = 100.0) -> breakline.Surface:
    """A smooth Gaussian hill on a tilted plane, sampled on a fine lattice."""
    g = np.linspace(0.0, size, n)
    x, y = np.meshgrid(g, g)
    z = 10.0 * np.exp(-((x - 45.0) ** 2 + (y - 55.0) ** 2) / 600.0) + 0.025 * x  # no level runs along an edge
    return breakline.Surface.from_points(np.column_stack([x.ravel(), y.ravel(), z.ravel()]))


def _lines(fc):
    return [
        (f["properties"]["elevation"], np.array(f["geometry"]["coordinates"]), f["properties"]["closed"])
        for f in fc["features"]
    ]


def _slopes(s: breakline.Surface) -> np.ndarray:
    """|grad z| of each triangle."""
    p = s.vertices[s.triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return np.hypot(n[:, 0], n[:, 1]) / np.abs(n[:, 2])


def _boundary_edges(s: breakline.Surface) -> tuple[np.ndarray, np.ndarray]:
    t, nb = s.triangles, s.neighbors
    a = np.concatenate([t[nb[:, i] < 0, (i + 1) % 3] for i in range(3)])
    b = np.concatenate([t[nb[:, i] < 0, (i + 2) % 3] for i in range(3)])
    return a, b


# --------------------------------------------------------------------------- levels and properties


def test_contour_levels() -> None:
    np.testing.assert_array_equal(contour_levels(448.2, 470.0, 5.0), [450.0, 455.0, 460.0, 465.0, 470.0])
    np.testing.assert_array_equal(contour_levels(450.0, 461.0, 5.0, base=2.5), [452.5, 457.5])
    assert contour_levels(0.0, 1.0, 0.1)[2] == 0.3  # no binary noise (0.30000000000000004)
    assert contour_levels(450.0, 455.0, 5.0).tolist() == [455.0]  # nothing is below zmin
    with pytest.raises(ValueError, match="interval"):
        contour_levels(0.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="levels"):
        contour_levels(0.0, 1e6, 1e-3)


def test_features_and_index_contours(jacksboro) -> None:
    fc = jacksboro.contours(5.0, index_every=5, crs=jacksboro.crs)
    assert fc["type"] == "FeatureCollection"
    assert fc["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32616"
    feats = fc["features"]
    assert len(feats) > 1000
    levels = [f["properties"]["elevation"] for f in feats]
    assert levels == sorted(levels)
    for f in feats:
        p = f["properties"]
        assert f["geometry"]["type"] == "LineString"
        assert p["index"] == (p["elevation"] % 25.0 == 0.0)
        c = f["geometry"]["coordinates"]
        assert len(c) >= 2
        assert p["closed"] == (len(c) >= 4 and c[0] == c[-1])
    assert any(f["properties"]["index"] for f in feats)
    assert any(f["properties"]["closed"] for f in feats) and any(not f["properties"]["closed"] for f in feats)
    shifted = jacksboro.contours(5.0, base=2.5, index_every=2)["features"]
    assert all(((f["properties"]["elevation"] - 2.5) % 10.0 == 0.0) == f["properties"]["index"] for f in shifted)


def test_explicit_levels(valley) -> None:
    fc = valley.contours(levels=[500.0, 480.0, 480.0])
    assert {f["properties"]["elevation"] for f in fc["features"]} == {480.0, 500.0}
    assert not any(f["properties"]["index"] for f in fc["features"])
    with pytest.raises(ValueError, match="index_every needs the interval"):
        valley.contours(levels=[500.0], index_every=2)
    assert valley.contours(levels=[1e6])["features"] == []


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({}, "interval or levels"),
        ({"interval": -1.0}, "interval"),
        ({"interval": 5.0, "method": "spline"}, "method"),
        ({"interval": 5.0, "index_every": 0}, "index_every"),
        ({"interval": 5.0, "resolution": 2.0}, "method='raster' only"),
    ],
)
def test_bad_arguments(valley, kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        valley.contours(**kwargs)


def test_empty_surface() -> None:
    with pytest.raises(InputError, match="no triangles"):
        breakline.Surface.from_points([[0, 0, 1], [1, 0, 2]]).contours(1.0)


# --------------------------------------------------------------------------- exactness


@pytest.mark.parametrize("name", ["valley", "jacksboro"])
def test_tin_contour_vertices_interpolate_to_their_level(name, request) -> None:
    s = request.getfixturevalue(name)
    lines = _lines(s.contours(1.0 if name == "valley" else 5.0, crs=s.crs))
    assert len(lines) > 50
    xy = np.concatenate([c for _, c, _ in lines])
    level = np.concatenate([np.full(c.shape[0], h) for h, c, _ in lines])
    z = s.elevations(xy)
    eps = np.finfo(np.float64).eps
    # Vertices on the surface's outer edges may round to just outside it:
    # there the height is the edge's, at the nearest point of the edge.
    off = np.flatnonzero(np.isnan(z))
    assert off.size < 0.05 * z.size
    if off.size:
        a, b = _boundary_edges(s)
        pa, pb = s.vertices[a], s.vertices[b]
        for k in off:
            d = pb[:, :2] - pa[:, :2]
            t = np.clip(np.einsum("ij,ij->i", xy[k] - pa[:, :2], d) / np.einsum("ij,ij->i", d, d), 0, 1)
            gap = np.hypot(*(pa[:, :2] + t[:, None] * d - xy[k]).T)
            e = int(np.argmin(gap))
            assert gap[e] <= 8 * eps * np.abs(xy[k]).max()  # on the edge, up to rounding
            z[k] = pa[e, 2] + t[e] * (pb[e, 2] - pa[e, 2])
    slopes = _slopes(s)
    tri = s.tin.locate(xy)
    slope = np.where(tri >= 0, slopes[np.maximum(tri, 0)], slopes.max())
    tol = 1e-9 * np.abs(level) + 8 * eps * np.abs(xy).max(axis=1) * slope
    err = np.abs(z - level)
    assert (err <= tol).all(), f"max error {err.max():.3g} (tolerance {tol.max():.3g})"


def _exact_cross(p, q, r, s) -> bool:
    """Closed segments pq and rs share a point (exact rational arithmetic)."""

    def orient(a, b, c) -> int:
        d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (d > 0) - (d < 0)

    def on(a, b, c) -> bool:
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    P, Q, R, S = ([Fraction(v) for v in pt] for pt in (p, q, r, s))
    o1, o2, o3, o4 = orient(P, Q, R), orient(P, Q, S), orient(R, S, P), orient(R, S, Q)
    if o1 != o2 and o3 != o4 and 0 not in (o1, o2, o3, o4):
        return True
    return (
        (o1 == 0 and on(P, Q, R)) or (o2 == 0 and on(P, Q, S)) or (o3 == 0 and on(R, S, P)) or (o4 == 0 and on(R, S, Q))
    )


def test_contours_of_different_levels_never_meet() -> None:
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 100, size=(40, 2))
    z = np.round(rng.uniform(0, 10, size=40), 1)  # many vertices exactly at levels
    s = breakline.Surface.from_points(np.column_stack([pts, z]))
    segs, lvl = [], []
    for h, c, _ in _lines(s.contours(0.5)):
        segs.append(np.stack([c[:-1], c[1:]], axis=1))
        lvl.append(np.full(c.shape[0] - 1, h))
    seg, lv = np.concatenate(segs), np.concatenate(lvl)
    assert np.unique(lv).size > 10
    lo, hi = seg.min(axis=1), seg.max(axis=1)
    # candidate pairs: bounding boxes overlap and the levels differ
    i, j = np.triu_indices(seg.shape[0], k=1)
    cand = (lv[i] != lv[j]) & (lo[i] <= hi[j]).all(axis=1) & (lo[j] <= hi[i]).all(axis=1)
    assert cand.sum() > 0
    hits = [(a, b) for a, b in zip(i[cand], j[cand], strict=True) if _exact_cross(*seg[a], *seg[b])]
    assert hits == []


@pytest.mark.parametrize("method", ["tin", "raster"])
def test_higher_ground_on_the_left(method) -> None:
    s = _hill()
    lines = _lines(s.contours(1.0, method=method))
    assert len(lines) > 5
    for h, c, _ in lines:
        a, b = c[:-1], c[1:]
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        ok = length > 1e-3
        mid = (a + b)[ok] / 2
        # a step short enough to stay in the segment's triangle
        step = np.minimum(0.05, length[ok] / 4)
        left = np.column_stack([-d[ok, 1], d[ok, 0]]) / length[ok, None] * step[:, None]
        zl, zr = s.elevations(mid + left), s.elevations(mid - left)
        inside = np.isfinite(zl) & np.isfinite(zr)
        assert (zl[inside] > h).mean() > 0.99 and (zr[inside] < h).mean() > 0.99


def test_raster_contours_are_within_a_pixel_of_tin_contours() -> None:
    from scipy.spatial import cKDTree

    s = _hill()
    res = 0.5
    tin = _lines(s.contours(1.0))
    ras = _lines(s.contours(1.0, method="raster", resolution=res))
    assert {h for h, _, _ in tin} == {h for h, _, _ in ras}

    def dense(c: np.ndarray, step: float) -> np.ndarray:
        out = [c[:1]]
        for p, q in zip(c[:-1], c[1:], strict=True):
            k = max(1, int(np.ceil(np.hypot(*(q - p)) / step)))
            out.append(p + (q - p) * (np.arange(1, k + 1)[:, None] / k))
        return np.concatenate(out)

    worst = 0.0
    for h in {h for h, _, _ in tin}:
        a = np.concatenate([dense(c, res / 10) for lv, c, _ in tin if lv == h])
        b = np.concatenate([dense(c, res / 10) for lv, c, _ in ras if lv == h])
        worst = max(worst, cKDTree(a).query(b)[0].max(), cKDTree(b).query(a)[0].max())
    assert worst <= res  # one pixel (the raster lines end half a pixel inside the hull)


# --------------------------------------------------------------------------- CRS and files


def test_lonlat_output_round_trips(valley) -> None:
    native = valley.contours(5.0, crs=valley.crs)
    ll = valley.contours(5.0, crs="EPSG:4326")
    assert "crs" not in ll  # RFC 7946 default
    assert len(ll["features"]) == len(native["features"])
    a = np.concatenate([f["geometry"]["coordinates"] for f in native["features"]])
    b = np.concatenate([f["geometry"]["coordinates"] for f in ll["features"]])
    assert (np.abs(b[:, 0] - 8.2) < 0.1).all() and (np.abs(b[:, 1] - 47.0) < 0.1).all()
    back = breakline.crs.transform_xy(b, 4326, valley.crs)
    np.testing.assert_allclose(back, a, rtol=0, atol=1e-6)  # metres


def test_write_geojson(valley, tmp_path) -> None:
    fc = valley.contours(2.0, index_every=5, crs=valley.crs)
    fc["features"][0]["properties"]["n"] = np.int64(3)  # numpy scalars serialise
    out = tmp_path / "c.geojson"
    write_geojson(fc, out)
    back = json.loads(out.read_text())
    assert back["features"][0]["properties"]["n"] == 3
    assert len(back["features"]) == len(fc["features"])
    assert back["features"][5]["geometry"] == fc["features"][5]["geometry"]
    assert breakline.crs.as_crs(back["crs"]["properties"]["name"]) == valley.crs
    assert [p.name for p in tmp_path.iterdir()] == ["c.geojson"]


def test_lengths_planar_in_metres_and_geodesic_for_lonlat(valley) -> None:
    from geographiclib.geodesic import Geodesic

    native = valley.contours(5.0, crs=valley.crs)
    ll = valley.contours(5.0, crs="EPSG:4326")
    for f, g in zip(native["features"], ll["features"], strict=True):
        xy = np.asarray(f["geometry"]["coordinates"])
        assert f["properties"]["length"] == pytest.approx(np.hypot(*np.diff(xy, axis=0).T).sum(), rel=1e-12)
        lonlat = np.asarray(g["geometry"]["coordinates"])
        steps = [
            Geodesic.WGS84.Inverse(lonlat[k, 1], lonlat[k, 0], lonlat[k + 1, 1], lonlat[k + 1, 0])["s12"]
            for k in range(len(lonlat) - 1)
        ]
        assert g["properties"]["length"] == pytest.approx(sum(steps), rel=1e-12)
        # the UTM length differs from the ellipsoidal one by the zone's scale factor (< 0.1 %)
        assert g["properties"]["length"] == pytest.approx(f["properties"]["length"], rel=1e-3)
