"""Surface construction: lakes, breaklines (3D and draped), boundary, CRS, conflicts.

Evaluation goes through ``breakline.tin.Tin`` (the C++ kernels).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import orjson
import pytest

import breakline
from breakline import InputError, Surface, SurfaceOptions
from breakline import crs as bcrs
from breakline.conflicts import Conflict
from breakline.construction import SurfaceOptionArgs
from breakline.options import CrossingZ, DuplicateZ, Engine
from breakline.tin import Tin

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"


def terrain(x, y):
    return 100.0 + 0.05 * x + 0.002 * (y - 50.0) ** 2 + np.sin(x / 9.0) * np.cos(y / 13.0)


def survey(n=600, size=100.0, seed=1):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, size, (n, 2))
    corners = np.array([[0, 0], [size, 0], [size, size], [0, size]], dtype=float)
    xy = np.vstack([corners, xy])
    return np.column_stack([xy, terrain(xy[:, 0], xy[:, 1])])


def along(line, per_segment=7):
    """Sample points strictly inside each segment of a (k, 2|3) line, with the line's linear z."""
    t = (np.arange(per_segment) + 0.5) / per_segment
    a, b = line[:-1], line[1:]
    out = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    return out.reshape(-1, line.shape[1])


def kinds(s: Surface) -> list[str]:
    return [f["properties"]["kind"] for f in s.diagnostics()["features"]]


def _orient(a, b, c):
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def edges_crossing(s: Surface, line) -> int:
    """Number of (triangle edge, line segment) pairs that cross properly."""
    t = s.triangles
    e = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    p, q = s.vertices[e[:, 0], :2][:, None], s.vertices[e[:, 1], :2][:, None]
    a, b = line[None, :-1, :2], line[None, 1:, :2]
    d1, d2 = _orient(a, b, p), _orient(a, b, q)
    d3, d4 = _orient(p, q, a), _orient(p, q, b)
    eps = 1e-9 * 100.0 * 100.0  # |orient| below this: on the line (rounded crossing vertices)

    def opposite(u, v):
        return ((u > eps) & (v < -eps)) | ((u < -eps) & (v > eps))

    return int((opposite(d1, d2) & opposite(d3, d4)).sum())


def covered(s: Surface, line) -> None:
    """Every segment of ``line`` is a chain of constrained edges (lengths add up, vertices on it)."""
    v = s.vertices[:, :2]
    ce = s.constrained_edges
    for a, b in zip(line[:-1, :2], line[1:, :2], strict=True):
        d = b - a
        L = float(np.hypot(*d))

        def on(P, a=a, d=d, L=L):
            cross = (P[:, 0] - a[0]) * d[1] - (P[:, 1] - a[1]) * d[0]
            t = ((P - a) @ d) / (L * L)
            return (np.abs(cross) <= 1e-9 * L * L) & (t >= -1e-12) & (t <= 1 + 1e-12)

        sel = on(v[ce[:, 0]]) & on(v[ce[:, 1]])
        total = np.hypot(*(v[ce[sel, 1]] - v[ce[sel, 0]]).T).sum()
        assert total == pytest.approx(L, rel=1e-9), (a, b)


# ------------------------------------------------------------------ basics


def test_points_only_is_the_delaunay_hull():
    pts = survey()
    s = Surface.from_points(pts)
    assert s.crs is None and s.warnings == []
    assert s.vertices.shape == (pts.shape[0], 3) and s.triangles.dtype == np.int32
    np.testing.assert_allclose(s.elevations(pts[:, :2]), pts[:, 2], rtol=0, atol=1e-9)
    assert np.isnan(s.elevations([[-1.0, 5.0], [50.0, 101.0]])).all()
    assert s.elevations(np.empty((0, 2))).shape == (0,)


def test_options_are_validated():
    with pytest.raises(ValueError, match="duplicate_z must be"):
        Surface.from_points(survey(), duplicate_z="median")
    with pytest.raises(ValueError, match="crossing_z must be"):
        Surface.from_points(survey(), crossing_z="last")
    with pytest.raises(ValueError, match="max_edge_length must be"):
        Surface.from_points(survey(), max_edge_length=-1)
    with pytest.raises(TypeError):
        Surface.from_points(survey(), no_such_option=1)
    with pytest.raises(ValueError, match="unknown method"):
        Surface.from_points(survey()).elevations([[1.0, 1.0]], method="cubic")


# ------------------------------------------------------------------ lakes

LAKE = np.column_stack(
    [
        50 + 25 * np.cos(np.linspace(0, 2 * np.pi, 24, endpoint=False)),
        50 + 15 * np.sin(np.linspace(0, 2 * np.pi, 24, endpoint=False)),
    ]
)
ISLAND = np.array([[55.0, 47.0], [62.0, 47.0], [62.0, 53.0], [55.0, 53.0]])
LEVEL = 101.37


def test_lake_is_flat_at_its_level_and_island_keeps_points():
    pts = survey()
    s = Surface.from_points(pts, lakes=[{"rings": [LAKE, ISLAND], "level": LEVEL}])
    rng = np.random.default_rng(5)
    q = rng.uniform([25, 35], [75, 65], (4000, 2))
    from breakline._geometry import points_in_rings

    water = points_in_rings(q, [LAKE, ISLAND])
    assert water.sum() > 1000
    z = s.elevations(q[water])
    assert np.all(z == LEVEL), np.unique(z[z != LEVEL])[:5]
    # survey points in the water are gone, island points are kept with their z
    in_water = points_in_rings(pts[:, :2], [LAKE, ISLAND])
    in_island = points_in_rings(pts[:, :2], [ISLAND])
    assert in_water.any() and in_island.any()
    used = np.unique(s.triangles)
    for p in pts[in_water]:
        hit = np.flatnonzero(np.all(s.vertices[used, :2] == p[:2], axis=1))
        assert hit.size == 0
    np.testing.assert_allclose(s.elevations(pts[in_island, :2]), pts[in_island, 2], atol=1e-9)
    assert kinds(s).count("point_in_lake") == int(in_water.sum())
    # the shore is a breakline: no triangle edge crosses it
    assert edges_crossing(s, np.vstack([LAKE, LAKE[:1]])) == 0


def test_lake_tuple_form_and_ring_z():
    ring3 = np.column_stack([LAKE, np.full(len(LAKE), LEVEL)])
    a = Surface.from_points(survey(), lakes=[(LAKE, LEVEL)])
    b = Surface.from_points(survey(), lakes=[{"ring": ring3, "level": None}])
    q = np.array([[50.0, 50.0], [40.0, 52.0]])
    assert np.all(a.elevations(q) == LEVEL) and np.all(b.elevations(q) == LEVEL)


def test_points_below_water_near_the_shore_are_reported():
    pts = survey()
    # a point just outside the shore, 2 m below the level
    extra = np.array([[50.0 + 25.6, 50.0, LEVEL - 2.0], [50.0 + 40.0, 50.0, LEVEL - 2.0]])
    s = Surface.from_points(np.vstack([pts, extra]), lakes=[(LAKE, LEVEL)], shore_distance=1.0)
    below = [f for f in s.diagnostics(crs=None)["features"] if f["properties"]["kind"] == "below_water_level"]
    coords = [f["properties"]["coordinate"] for f in below]
    assert pts.shape[0] in coords and pts.shape[0] + 1 not in coords


def test_overlapping_lakes_and_lake_breakline_are_reported():
    other = LAKE + [20.0, 0.0]
    line = np.array([[10.0, 50.0, 100.0], [40.0, 50.0, 100.0]])
    s = Surface.from_points(survey(), breaklines=[line], lakes=[(LAKE, LEVEL), (other, LEVEL + 1)])
    k = kinds(s)
    assert k.count("lake_overlap") == 1 and k.count("lake_breakline") == 1
    # the first lake wins where they overlap
    assert s.elevations([[70.0, 50.0]])[0] == LEVEL


# ------------------------------------------------------------------ breaklines

RIDGE = np.array([[5.0, 80.0, 120.0], [30.0, 85.0, 123.5], [60.0, 78.0, 121.0], [95.0, 88.0, 126.0]])
DITCH = np.array([[5.0, 20.0], [25.0, 30.0], [45.0, 18.0], [70.0, 27.0], [94.0, 15.0]])


def test_surface_follows_3d_breakline():
    s = Surface.from_points(survey(), breaklines=[RIDGE])
    samples = along(RIDGE)
    np.testing.assert_allclose(s.elevations(samples[:, :2]), samples[:, 2], rtol=0, atol=1e-9)
    assert edges_crossing(s, RIDGE) == 0
    covered(s, RIDGE)
    # the ridge's own vertices keep their z
    np.testing.assert_allclose(s.elevations(RIDGE[:, :2]), RIDGE[:, 2], atol=1e-12)


def test_draped_2d_line_follows_the_surface_without_it():
    pts = survey()
    plain = Surface.from_points(pts)
    s = Surface.from_points(pts, breaklines=[DITCH])
    assert s.warnings == []
    samples = along(DITCH, per_segment=101)
    np.testing.assert_allclose(s.elevations(samples), plain.elevations(samples), rtol=0, atol=1e-9)
    assert edges_crossing(s, DITCH) == 0
    covered(s, DITCH)
    # vertices were added where the line crosses the survey TIN's edges
    assert s.constrained_edges.shape[0] > 10 * (len(DITCH) - 1)


def test_draped_line_leaving_the_survey_area_is_reported():
    line = np.array([[50.0, 50.0], [50.0, 130.0]])
    s = Surface.from_points(survey(), breaklines=[line])
    assert kinds(s) == ["drape_outside"]
    assert "breaklines[0]" in s.warnings[0]


def test_survey_point_on_breakline_takes_the_line_z():
    pts = np.vstack([survey(), [[20.0, 50.0, 140.0]]])  # on the line below, z very different
    line = np.array([[10.0, 50.0, 100.0], [30.0, 50.0, 104.0]])
    s = Surface.from_points(pts, breaklines=[line])
    assert s.elevations([[20.0, 50.0]])[0] == pytest.approx(102.0, abs=1e-12)
    d = s.diagnostics(crs=None)["features"]
    assert [f["properties"]["kind"] for f in d] == ["point_on_breakline"]
    assert d[0]["properties"]["coordinate"] == len(pts) - 1
    assert d[0]["properties"]["z"] == [140.0, pytest.approx(102.0)]


CROSS_A = np.array([[20.0, 20.0, 110.0], [80.0, 80.0, 130.0]])  # z 120 at (50, 50)
CROSS_B = np.array([[20.0, 80.0, 100.0], [80.0, 20.0, 104.0]])  # z 102 at (50, 50)


@pytest.mark.parametrize(("policy", "expect"), [("first", 120.0), ("mean", 111.0)])
def test_crossing_breaklines_policy(policy, expect):
    s = Surface.from_points(survey(), breaklines=[CROSS_A, CROSS_B], crossing_z=policy)
    assert s.elevations([[50.0, 50.0]])[0] == pytest.approx(expect, abs=1e-9)
    d = [f for f in s.diagnostics(crs=None)["features"] if f["properties"]["kind"] == "breakline_crossing"]
    assert len(d) == 1
    assert d[0]["geometry"]["coordinates"] == pytest.approx([50.0, 50.0])
    assert d[0]["properties"]["z"] == pytest.approx([120.0, 102.0])
    assert "breaklines[0]" in d[0]["properties"]["message"] and "breaklines[1]" in d[0]["properties"]["message"]
    assert edges_crossing(s, CROSS_A) == 0 and edges_crossing(s, CROSS_B) == 0


def test_crossing_policy_error_raises_beyond_tolerance():
    with pytest.raises(InputError, match=r"breaklines\[0\].*breaklines\[1\].*120.*102"):
        Surface.from_points(survey(), breaklines=[CROSS_A, CROSS_B], crossing_z="error")
    # within the tolerance: no error, no report
    b = CROSS_B.copy()
    b[:, 2] += 18.0 - 0.0005  # z 119.9995 at the crossing
    s = Surface.from_points(survey(), breaklines=[CROSS_A, b], crossing_z="error", crossing_tolerance=0.001)
    assert "breakline_crossing" not in kinds(s)
    assert s.elevations([[50.0, 50.0]])[0] == pytest.approx(120.0, abs=1e-9)


# ------------------------------------------------------------------ duplicates


@pytest.mark.parametrize(("policy", "expect"), [("mean", 3.0), ("first", 2.0), ("min", 1.0), ("max", 6.0)])
def test_duplicate_z_policies(policy, expect):
    pts = survey()
    dup = np.array([[40.0, 40.0, 2.0], [40.0, 40.0, 6.0], [40.0, 40.0, 1.0]])
    s = Surface.from_points(np.vstack([pts[:300], dup[:1], pts[300:], dup[1:]]), duplicate_z=policy)
    assert s.elevations([[40.0, 40.0]])[0] == expect
    d = s.diagnostics(crs=None)["features"]
    assert [f["properties"]["kind"] for f in d] == ["duplicate_z"]
    assert d[0]["properties"]["coordinate"] == 300  # the first of them
    assert sorted(d[0]["properties"]["z"]) == [1.0, 2.0, 6.0]


def test_equal_duplicates_are_not_a_conflict():
    pts = survey()
    s = Surface.from_points(np.vstack([pts, pts[:5]]))
    assert s.warnings == []


# ------------------------------------------------------------------ boundary

OUTER = np.array([[10.0, 10.0], [90.0, 12.0], [85.0, 90.0], [50.0, 60.0], [12.0, 88.0]])
VOID = np.array([[30.0, 30.0], [40.0, 30.0], [40.0, 40.0], [30.0, 40.0]])


def test_boundary_and_void_give_nan_outside():
    s = Surface.from_points(survey(), boundary=[OUTER, VOID])
    from breakline._geometry import points_in_rings

    q = np.random.default_rng(2).uniform(0, 100, (5000, 2))
    inside = points_in_rings(q, [OUTER, VOID])
    z = s.elevations(q)
    assert np.isfinite(z[inside]).all()
    assert np.isnan(z[~inside]).all()
    assert np.isnan(s.elevations([[35.0, 35.0], [50.0, 80.0], [5.0, 5.0]])).all()  # void, notch, outside
    # every triangle is inside
    c = s.vertices[s.triangles, :2].mean(axis=1)
    assert points_in_rings(c, [OUTER, VOID]).all()
    # neighbours across the boundary are -1 and consistent inside
    t, nb = s.triangles, s.neighbors
    for i in range(3):
        j = np.flatnonzero(nb[:, i] >= 0)
        a, b = t[j, (i + 1) % 3], t[j, (i + 2) % 3]
        other = t[nb[j, i]]
        assert np.all(((other == a[:, None]).any(axis=1)) & ((other == b[:, None]).any(axis=1)))


def test_boundary_is_draped_on_the_surface_without_it():
    pts = survey()
    plain = Surface.from_points(pts)
    s = Surface.from_points(pts, boundary=[OUTER, VOID])
    assert s.warnings == []
    for ring, side in ((OUTER, 1.0), (VOID, -1.0)):  # both CCW: inside is left of OUTER, right of VOID
        closed = np.vstack([ring, ring[:1]])
        samples = along(closed, per_segment=51)
        # nudge 1e-7 into the surface: points exactly on the boundary may fall either side
        d = np.repeat(np.diff(closed, axis=0), 51, axis=0)
        normal = side * np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(*d.T)[:, None]
        samples = samples + 1e-7 * normal
        z = s.elevations(samples)
        assert np.isfinite(z).all()
        np.testing.assert_allclose(z, plain.elevations(samples), rtol=0, atol=1e-6)
        assert edges_crossing(s, closed) == 0
        covered(s, closed)


def test_max_edge_length_trims_the_hull():
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 100, (800, 2))
    xy = xy[(xy[:, 0] < 40) | (xy[:, 1] < 40)]  # an L shape: the hull spans the notch
    pts = np.column_stack([xy, terrain(xy[:, 0], xy[:, 1])])
    full = Surface.from_points(pts)
    s = Surface.from_points(pts, max_edge_length=12.0)
    assert s.triangles.shape[0] < full.triangles.shape[0]
    assert np.isnan(s.elevations([[65.0, 65.0]]))[0] and np.isfinite(full.elevations([[65.0, 65.0]]))[0]
    t, nb = s.triangles, s.neighbors
    for i in range(3):
        outer = nb[:, i] < 0
        a, b = s.vertices[t[outer, (i + 1) % 3], :2], s.vertices[t[outer, (i + 2) % 3], :2]
        assert np.all(np.hypot(*(b - a).T) <= 12.0)


# ------------------------------------------------------------------ CRS


def test_lonlat_input_equals_the_same_data_projected_by_hand():
    pts = survey(400)
    utm = pts.copy()
    utm[:, 0] += 440_000.0
    utm[:, 1] += 5_205_000.0
    ridge = RIDGE + [440_000.0, 5_205_000.0, 0.0]
    lonlat = bcrs.transform_xy(utm, 32632, 4326)
    ridge_ll = bcrs.transform_xy(ridge, 32632, 4326)
    g = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "MultiPoint", "coordinates": lonlat.tolist()},
            },
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "LineString", "coordinates": ridge_ll.tolist()},
            },
        ],
    }
    a = Surface.from_geojson(g)
    assert a.crs.to_epsg() == 32632  # the UTM zone of the centroid, never degrees
    # "by hand": project with pyproj ourselves, then build in UTM
    import pyproj

    tr = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    x, y = tr.transform(lonlat[:, 0], lonlat[:, 1])
    rx, ry = tr.transform(ridge_ll[:, 0], ridge_ll[:, 1])
    b = Surface.from_points(
        np.column_stack([x, y, lonlat[:, 2]]),
        breaklines=[np.column_stack([rx, ry, ridge_ll[:, 2]])],
        crs=32632,
    )
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.triangles, b.triangles)
    q = np.random.default_rng(6).uniform(0, 100, (500, 2)) + [440_000.0, 5_205_000.0]
    za, zb = a.elevations(q), b.elevations(q)
    np.testing.assert_array_equal(za, zb)
    # and queries in lon/lat
    q_ll = bcrs.transform_xy(q, 32632, 4326)
    np.testing.assert_allclose(a.elevations(q_ll, crs=4326), za, atol=1e-6)


def test_elevations_crs_needs_a_surface_crs():
    with pytest.raises(ValueError, match="no CRS"):
        Surface.from_points(survey()).elevations([[1.0, 1.0]], crs=4326)


def test_geographic_crs_for_arrays_is_projected():
    ll = bcrs.transform_xy(survey(100) + [440_000.0, 5_205_000.0, 0.0], 32632, 4326)
    s = Surface.from_points(ll, crs="EPSG:4326")
    assert s.crs.to_epsg() == 32632 and s.vertices[:, 0].min() > 400_000


# ------------------------------------------------------------------ diagnostics and demo


def test_diagnostics_is_geojson():
    pts = np.vstack([survey(), [[40.0, 40.0, 1.0], [40.0, 40.0, 2.0]]])
    s = Surface.from_points(pts + [440_000.0, 5_205_000.0, 0.0], crs=32632)
    d = s.diagnostics()
    assert d["type"] == "FeatureCollection" and len(d["features"]) == 1
    f = d["features"][0]
    assert f["geometry"]["type"] == "Point"
    lon, lat = f["geometry"]["coordinates"]
    assert 8.0 < lon < 9.0 and 46.5 < lat < 47.5  # RFC 7946 lon/lat by default
    assert set(f["properties"]) >= {"kind", "feature", "coordinate", "message", "role", "source"}
    orjson.dumps(d)
    utm = s.diagnostics(crs=32632)["features"][0]["geometry"]["coordinates"]
    assert utm == pytest.approx([440_040.0, 5_205_040.0])


def test_warnings_are_capped_with_a_count():
    pts = survey()
    dups = np.column_stack([pts[:30, :2], pts[:30, 2] + 1.0])
    s = Surface.from_points(np.vstack([pts, dups]))
    assert len(s.diagnostics(crs=None)["features"]) == 30
    assert len(s.warnings) == 21 and "10 more (of 30)" in s.warnings[-1]


@pytest.mark.skipif(not (DEMO / "valley.geojson").exists(), reason="demo data not generated")
def test_demo_valley():
    s = Surface.from_geojson(DEMO / "valley.geojson")
    assert s.crs.to_epsg() == 32632
    k = kinds(s)
    assert k.count("duplicate_z") == 1
    assert "point_in_lake" in k
    g = orjson.loads((DEMO / "valley.geojson").read_bytes())
    lake = next(f for f in g["features"] if f["properties"].get("role") == "lake")
    level = lake["properties"]["elevation"]
    shore = bcrs.transform_xy(np.array(lake["geometry"]["coordinates"][0]), 4326, 32632)
    # the lake centre (west of the island) is flat at the level
    centre = shore[:, :2].mean(axis=0) - [60.0, 0.0]
    assert s.elevations(centre[None])[0] == level
    ridge = next(f for f in g["features"] if f["properties"].get("name") == "ridge")
    r = bcrs.transform_xy(np.array(ridge["geometry"]["coordinates"]), 4326, 32632)
    samples = along(r)
    np.testing.assert_allclose(s.elevations(samples[:, :2]), samples[:, 2], atol=1e-6)


@pytest.mark.skipif(not (DEMO / "jacksboro.csv").exists(), reason="demo data not generated")
def test_demo_jacksboro_csv(tmp_path):
    s = Surface.from_files([DEMO / "jacksboro.csv"], crs=32616)
    assert s.crs.to_epsg() == 32616 and s.vertices.shape[0] == 4000 and s.warnings == []
    # merged with a GeoJSON breakline in lon/lat: projected to the CSV's CRS (the file names its CRS:
    # crs= is the CRS of files that name none, GeoJSON included)
    x0, y0 = np.median(s.vertices[:, :2], axis=0)
    line = bcrs.transform_xy(np.array([[x0 - 500, y0, 500.0], [x0 + 500, y0, 520.0]]), 32616, 4326)
    p = tmp_path / "line.geojson"
    p.write_bytes(
        orjson.dumps(
            {
                "type": "FeatureCollection",
                "crs": {"type": "name", "properties": {"name": "EPSG:4326"}},
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {"type": "LineString", "coordinates": line.tolist()},
                    }
                ],
            }
        )
    )
    m = Surface.from_files([DEMO / "jacksboro.csv", p], crs=32616)
    assert m.crs.to_epsg() == 32616
    assert m.elevations([[x0, y0]])[0] == pytest.approx(510.0, abs=1e-6)


def test_public_names():
    assert breakline.Surface is Surface
    assert breakline.InputError is InputError


def test_options_take_the_enums_and_their_strings():
    opts = SurfaceOptions(duplicate_z="max", crossing_z=CrossingZ.MEAN, engine="chew")
    assert opts.duplicate_z is DuplicateZ.MAX and opts.crossing_z is CrossingZ.MEAN and opts.engine is Engine.CHEW
    # every option is a keyword of the from_* builders
    assert set(SurfaceOptionArgs.__annotations__) == {f.name for f in dataclasses.fields(SurfaceOptions)}
    with pytest.raises(InputError, match="engine must be 'auto', 'incremental' or 'chew', got 'sweep'"):
        SurfaceOptions(engine="sweep")


def test_conflicts_are_a_typed_tuple():
    pts = survey()
    s = Surface.from_points(np.vstack([pts, np.column_stack([pts[:3, :2], pts[:3, 2] + 1.0])]))
    assert isinstance(s.conflicts, tuple) and all(isinstance(c, Conflict) for c in s.conflicts)
    assert [c.kind for c in s.conflicts] == ["duplicate_z"] * 3
    assert [f["properties"]["message"] for f in s.diagnostics()["features"]] == [c.message for c in s.conflicts]
    assert isinstance(s.tin, Tin)


def test_chew_engine_builds_the_same_surface(valley):
    """``engine="chew"`` (divide and conquer) gives the same TIN as the default."""
    a = valley
    b = Surface.from_geojson(Path(__file__).resolve().parents[2] / "data" / "demo" / "valley.geojson", engine="chew")

    def triangles(s):
        corners = np.round(s.vertices[s.triangles], 9)
        return {tuple(sorted(map(tuple, c.tolist()))) for c in corners}

    assert triangles(a) == triangles(b)
    np.testing.assert_array_equal(np.sort(a.vertices, axis=0), np.sort(b.vertices, axis=0))
    with pytest.raises(ValueError, match="engine must be"):
        Surface.from_points(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]), engine="sweep")
