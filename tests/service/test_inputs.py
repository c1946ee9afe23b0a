"""Readers (GeoJSON, CSV/XYZ, LAS, arrays), InputError messages, CRS helpers."""

from __future__ import annotations

import builtins
import copy
import math
import sys

import numpy as np
import pytest

import breakline
from breakline import InputError
from breakline import crs as bcrs
from breakline import io as bin

LON0, LAT0 = 8.5, 47.0


def _pt(lon, lat, z):
    return {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [lon, lat, z]}}


def _fc(*features, **extra):
    return {"type": "FeatureCollection", "features": list(features), **extra}


def _square(x0, y0, d, z=None):
    ring = [[x0, y0], [x0 + d, y0], [x0 + d, y0 + d], [x0, y0 + d], [x0, y0]]
    return [p + [z] for p in ring] if z is not None else ring


def _good():
    d = 0.001
    return _fc(
        _pt(LON0, LAT0, 1.0),
        {
            "type": "Feature",
            "properties": {"name": "mp"},
            "geometry": {"type": "MultiPoint", "coordinates": [[LON0 + d, LAT0, 2.0], [LON0, LAT0 + d, 3.0]]},
        },
        {
            "type": "Feature",
            "properties": None,
            "geometry": {"type": "LineString", "coordinates": [[LON0, LAT0, 1.0], [LON0 + d, LAT0 + d, 2.0]]},
        },
        {
            "type": "Feature",
            "properties": {"role": "breakline"},
            "geometry": {
                "type": "MultiLineString",
                "coordinates": [[[LON0, LAT0], [LON0 + d, LAT0]], [[LON0, LAT0 + d], [LON0 + d, LAT0 + d]]],
            },
        },
        {
            "type": "Feature",
            "properties": {"role": "lake", "elevation": 5.5},
            "geometry": {
                "type": "Polygon",
                "coordinates": [_square(LON0, LAT0, d), _square(LON0 + d / 4, LAT0 + d / 4, d / 4)],
            },
        },
        {
            "type": "Feature",
            "properties": {"role": "lake"},
            "geometry": {"type": "Polygon", "coordinates": [_square(LON0 + 2 * d, LAT0, d, z=7.0)]},
        },
        {
            "type": "Feature",
            "properties": {"role": "boundary"},
            "geometry": {"type": "MultiPolygon", "coordinates": [[_square(LON0 - d, LAT0 - d, 5 * d)]]},
        },
        {"type": "Feature", "properties": {}, "geometry": None},
    )


# ---------------------------------------------------------------- GeoJSON


def test_geojson_roles_and_defaults():
    inp = bin.read_geojson(_good())
    assert inp.crs == bcrs.as_crs(4326)
    assert len(inp.points) == 3
    np.testing.assert_array_equal(inp.points.feature, [0, 1, 1])
    np.testing.assert_array_equal(inp.points.coordinate, [0, 0, 1])
    assert [ln.z is not None for ln in inp.breaklines] == [True, False, False]
    assert [ln.where.part for ln in inp.breaklines] == [None, 0, 1]
    assert [lk.level for lk in inp.lakes] == [5.5, 7.0]
    assert len(inp.lakes[0].rings) == 2 and inp.lakes[0].rings[0].shape == (4, 2)  # open rings
    assert len(inp.boundaries) == 1 and inp.boundaries[0].where.part == 0
    assert any("feature 7 has no geometry" in w for w in inp.warnings)


def test_geojson_text_bytes_and_path(tmp_path):
    import orjson

    data = orjson.dumps(_good())
    p = tmp_path / "g.geojson"
    p.write_bytes(data)
    for src in (data, data.decode(), p, str(p)):
        assert len(bin.read_geojson(src).points) == 3
    assert bin.read_geojson(p).points.sources[0][0] == "g.geojson"


def test_geojson_crs_member_and_argument():
    g = _fc(
        _pt(500000.0, 5200000.0, 1.0),
        crs={"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32632"}},
    )
    assert bin.read_geojson(g).crs.to_epsg() == 32632
    assert bin.read_geojson(g, crs="EPSG:2056").crs.to_epsg() == 2056  # the argument wins


def _mutate(fn):
    g = _good()
    fn(g)
    return g


def _set_nan(g):
    g["features"][1]["geometry"]["coordinates"][1][1] = float("nan")


BAD_GEOJSON = [
    ("not-fc", {"type": "Topology"}, r"expected a FeatureCollection or Feature"),
    ("no-type", {"features": []}, r"no 'type' member"),
    ("features-not-list", {"type": "FeatureCollection", "features": {}}, r"'features' must be an array"),
    (
        "not-feature",
        _mutate(lambda g: g["features"].__setitem__(2, {"type": "LineString"})),
        r"feature 2: expected a Feature",
    ),
    (
        "unknown-role",
        _mutate(lambda g: g["features"][2].__setitem__("properties", {"role": "river"})),
        r"feature 2: unknown role 'river'",
    ),
    (
        "role-vs-geometry",
        _mutate(lambda g: g["features"][2].__setitem__("properties", {"role": "lake"})),
        r"feature 2: role 'lake' cannot be a LineString",
    ),
    (
        "polygon-without-role",
        _mutate(lambda g: g["features"][6].__setitem__("properties", {})),
        r"feature 6: a MultiPolygon needs properties.role",
    ),
    (
        "lake-without-elevation",
        _mutate(lambda g: g["features"][4]["properties"].pop("elevation")),
        r"feature 4 \(lake\).*no elevation",
    ),
    (
        "lake-ring-z-varies",
        _mutate(lambda g: g["features"][5]["geometry"]["coordinates"][0][2].__setitem__(2, 8.0)),
        r"feature 5 \(lake\), ring 0 \(outer\), coordinate 2 .*z varies",
    ),
    (
        "lake-elevation-not-number",
        _mutate(lambda g: g["features"][4]["properties"].__setitem__("elevation", "high")),
        r"feature 4 \(lake\): lake elevation must be a finite number",
    ),
    ("nan", _mutate(_set_nan), r"feature 1 \(survey\), coordinate 1 \(.*nan.*\): coordinate is NaN"),
    (
        "ring-not-closed",
        _mutate(lambda g: g["features"][4]["geometry"]["coordinates"][1].pop()),
        r"feature 4 \(lake\), ring 1 \(hole\), coordinate 3 \(.*\): ring is not closed",
    ),
    (
        "ring-too-short",
        _mutate(lambda g: g["features"][6]["geometry"]["coordinates"][0].__setitem__(0, [[0, 0], [1, 0], [0, 0]])),
        r"feature 6 \(boundary\), part 0, ring 0 \(outer\): .*at least 4 positions",
    ),
    (
        "line-one-point",
        _mutate(lambda g: g["features"][2]["geometry"].__setitem__("coordinates", [[1, 2, 3]])),
        r"feature 2 \(breakline\): a breakline needs at least 2 positions",
    ),
    (
        "line-no-length",
        _mutate(lambda g: g["features"][3]["geometry"]["coordinates"].__setitem__(1, [[1, 2], [1, 2]])),
        r"feature 3 \(breakline\), part 1, coordinate 0 .*no length",
    ),
    (
        "mixed-2d-3d",
        _mutate(lambda g: g["features"][2]["geometry"]["coordinates"][1].pop()),
        r"feature 2 \(breakline\), coordinate 1: mixes 2D and 3D",
    ),
    (
        "survey-without-z",
        _mutate(lambda g: g["features"][0]["geometry"].__setitem__("coordinates", [8.5, 47.0])),
        r"feature 0 \(survey\), coordinate 0 .*no z",
    ),
    (
        "non-numeric",
        _mutate(lambda g: g["features"][1]["geometry"]["coordinates"][0].__setitem__(0, "8.5")),
        r"feature 1 \(survey\), coordinate 0: a position must be 2 or 3 numbers",
    ),
    (
        "geometry-collection",
        _mutate(lambda g: g["features"][0].__setitem__("geometry", {"type": "GeometryCollection", "geometries": []})),
        r"feature 0: unsupported geometry type",
    ),
    (
        "geometry-type-a-list",
        _mutate(lambda g: g["features"][0]["geometry"].__setitem__("type", ["Point"])),
        r"feature 0: unsupported geometry type \['Point'\]",
    ),
    (
        "role-an-object",
        _mutate(lambda g: g["features"][0]["properties"].__setitem__("role", {"a": 1})),
        r"feature 0: unknown role \{'a': 1\}",
    ),
    (
        "no-coordinates",
        _mutate(lambda g: g["features"][0]["geometry"].pop("coordinates")),
        r"feature 0 \(survey\): geometry has no 'coordinates'",
    ),
    ("bad-crs-member", _fc(_pt(1, 2, 3), crs={"type": "link"}), r"unsupported 'crs' member"),
    (
        "unknown-crs-member",
        _fc(_pt(1, 2, 3), crs={"type": "name", "properties": {"name": "EPSG:999999"}}),
        r"unknown CRS 'EPSG:999999'",
    ),
]


@pytest.mark.parametrize(("obj", "match"), [c[1:] for c in BAD_GEOJSON], ids=[c[0] for c in BAD_GEOJSON])
def test_geojson_bad_input(obj, match):
    with pytest.raises(InputError, match=match):
        bin.read_geojson(copy.deepcopy(obj))


def test_input_error_is_value_error():
    assert issubclass(InputError, ValueError) and issubclass(InputError, breakline.BreaklineError)


def test_invalid_json_text():
    with pytest.raises(InputError, match="invalid JSON"):
        bin.read_geojson('{"type": "FeatureCollection", ')


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read GeoJSON file"):
        bin.read_geojson(tmp_path / "nope.geojson")


def test_unknown_crs_argument():
    with pytest.raises(InputError, match="unknown CRS 'EPSG:999999'"):
        bin.read_geojson(_good(), crs="EPSG:999999")
    with pytest.raises(InputError, match="unknown CRS"):
        breakline.Surface.from_points(np.zeros((3, 3)), crs="not a crs")


def test_projected_coordinates_without_crs_are_rejected():
    g = _fc(_pt(440000.0, 5205000.0, 1.0), _pt(440010.0, 5205000.0, 1.0), _pt(440000.0, 5205010.0, 1.0))
    with pytest.raises(InputError, match=r"feature 0 \(survey\), coordinate 0 .*lon, lat in degrees.*crs="):
        breakline.Surface.from_geojson(g)
    assert breakline.Surface.from_geojson(g, crs=32632).crs.to_epsg() == 32632


# ---------------------------------------------------------------- CSV / XYZ


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_csv_with_header(tmp_path):
    p = _write(tmp_path, "a.csv", "id,x,y,z,code\n1,10.5,20,3.25,A\n\n# comment\n2,11,21,4,B\n")
    inp = bin.read_points_text(p)
    np.testing.assert_array_equal(inp.points.xyz, [[10.5, 20, 3.25], [11, 21, 4]])
    np.testing.assert_array_equal(inp.points.coordinate, [2, 5])  # 1-based line numbers
    assert inp.crs is None


def test_xyz_without_header_whitespace(tmp_path):
    p = _write(tmp_path, "a.xyz", "1 2 3\n4\t5   6 extra\n")
    np.testing.assert_array_equal(bin.read_points_text(p).points.xyz, [[1, 2, 3], [4, 5, 6]])


def test_pnezd_letters(tmp_path):
    p = _write(tmp_path, "a.txt", "101,5000.0,3000.0,12.5,TREE\n102,5001,3002,13,CURB\n")
    inp = bin.read_points_text(p, columns="PNEZD")
    # N is northing (y), E is easting (x)
    np.testing.assert_array_equal(inp.points.xyz, [[3000.0, 5000.0, 12.5], [3002, 5001, 13]])


def test_pnezd_with_header_and_semicolons(tmp_path):
    p = _write(tmp_path, "a.csv", "P;N;E;Z;D\n1;5000;3000;12.5;x\n")
    np.testing.assert_array_equal(bin.read_points_text(p, columns="PNEZD").points.xyz, [[3000, 5000, 12.5]])


def test_column_names(tmp_path):
    p = _write(tmp_path, "a.csv", "Elev,East,North\n3,1,2\n")
    np.testing.assert_array_equal(bin.read_points_text(p).points.xyz, [[1, 2, 3]])
    np.testing.assert_array_equal(bin.read_points_text(p, columns=["east", "NORTH", "elev"]).points.xyz, [[1, 2, 3]])


@pytest.mark.parametrize(
    ("text", "kw", "match"),
    [
        ("x,y,z\n1,2,3\n4,5\n", {}, r"a.csv line 3: expected at least 3 fields"),
        ("x,y,z\n1,2,3\n4,five,6\n", {}, r"a.csv line 3: y is not a number: 'five'"),
        ("1,2,3\n4,5,nan\n", {}, r"a.csv line 2: z is NaN"),
        ("a,b,c\n1,2,3\n", {}, r"a.csv line 1: no x column in header"),
        ("x,y,z\n1,2,3\n", {"columns": ["x", "y", "height"]}, r"no column 'height'"),
        ("1,2,3\n", {"columns": "PNQ"}, r"unknown letter\(s\) Q"),
        ("1,2,3\n", {"columns": "NEN"}, r"need exactly one column for y"),
        ("# only a comment\n", {}, r"a.csv: no points"),
    ],
)
def test_csv_bad_input(tmp_path, text, kw, match):
    p = _write(tmp_path, "a.csv", text)
    with pytest.raises(InputError, match=match):
        bin.read_points_text(p, **kw)


def test_read_file_dispatch(tmp_path):
    p = _write(tmp_path, "a.csv", "1,2,3\n")
    assert len(bin.read_file(p).points) == 1
    with pytest.raises(InputError, match=r"unknown file type '\.shp'"):
        bin.read_file(tmp_path / "a.shp")


# ---------------------------------------------------------------- LAS


def test_las_without_laspy_is_a_clear_import_error(monkeypatch, tmp_path):
    real_import = builtins.__import__

    def fake(name, *a, **k):
        if name == "laspy":
            raise ImportError("No module named 'laspy'")
        return real_import(name, *a, **k)

    monkeypatch.delitem(sys.modules, "laspy", raising=False)
    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(ImportError, match=r"pip install 'breakline\[las\]'"):
        bin.read_las(tmp_path / "a.las")


def test_las_roundtrip(tmp_path):
    laspy = pytest.importorskip("laspy")
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.01, 0.01, 0.01])
    header.offsets = np.array([0.0, 0.0, 0.0])
    las = laspy.LasData(header)
    las.x = np.array([1.0, 2.0, 3.0])
    las.y = np.array([4.0, 5.0, 6.0])
    las.z = np.array([7.0, 8.0, 9.0])
    las.classification = np.array([2, 1, 2], dtype=np.uint8)
    p = tmp_path / "a.las"
    las.write(p)
    np.testing.assert_allclose(bin.read_las(p).points.xyz, [[1, 4, 7], [2, 5, 8], [3, 6, 9]])
    np.testing.assert_allclose(bin.read_las(p, classes=[2]).points.xyz, [[1, 4, 7], [3, 6, 9]])


# ---------------------------------------------------------------- arrays


def test_arrays_forms():
    ring = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], dtype=float)
    hole = ring * 0.25 + 1.5
    inp = bin.from_arrays(
        np.zeros((3, 3)),
        breaklines=[np.array([[0, 0, 1], [1, 1, 2]]), [[0, 1], [1, 0]]],
        lakes=[
            (ring, 3.0),
            {"rings": [ring, hole], "level": 2.0},
            {"ring": np.vstack([ring, ring[:1]]), "holes": [hole], "level": 1},
        ],
        boundary=[ring * 3 - 1, hole],
    )
    assert [ln.z is not None for ln in inp.breaklines] == [True, False]
    assert [len(lk.rings) for lk in inp.lakes] == [1, 2, 2]
    assert inp.lakes[2].rings[0].shape == (4, 2)  # closing vertex dropped
    assert [lk.level for lk in inp.lakes] == [3.0, 2.0, 1.0]
    assert len(inp.boundaries[0].rings) == 2


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"xyz": [[0, 0, 0], [1, 0, np.nan]]}, r"points\[1\] .*NaN"),
        ({"xyz": np.zeros((3, 2))}, r"points must be a numeric \(n, 3\) array"),
        (
            {"breaklines": [np.array([[0, 0], [np.inf, 1]])]},
            r"breaklines\[0\], coordinate 1 .*NaN or infinite",
        ),
        ({"lakes": [(np.array([[0, 0], [1, 0], [1, 1]]), None)]}, r"lakes\[0\]: lake has no elevation"),
        (
            {"lakes": [{"rings": [np.array([[0, 0], [1, 0], [1, 1]])], "depth": 2}]},
            r"lakes\[0\]: unknown key",
        ),
        (
            {"lakes": [(np.array([[0, 0], [1, 0]]), 1.0)]},
            r"lakes\[0\], ring 0 \(outer\): ring has fewer than 3",
        ),
        (
            {"boundary": [np.array([[0, 0], [1, 0], [1, 1]]), np.array([[0, 0], [0, 0], [0, 0]])]},
            r"boundary, ring 1 \(hole\): ring has fewer than 3",
        ),
    ],
)
def test_arrays_bad_input(kw, match):
    kw = {"xyz": np.zeros((3, 3)), **kw}
    with pytest.raises(InputError, match=match):
        bin.from_arrays(**kw)


# ---------------------------------------------------------------- CRS helpers


def test_as_crs_forms():
    c = bcrs.as_crs(32632)
    assert bcrs.as_crs("EPSG:32632") == c
    assert bcrs.as_crs(c.to_wkt()) == c
    assert bcrs.as_crs(c) is c
    for bad in ("EPSG:999999", "nonsense", 3.5, None):
        with pytest.raises(InputError, match="unknown CRS"):
            bcrs.as_crs(bad)


@pytest.mark.parametrize(
    ("lon", "lat", "epsg"),
    [
        (8.5, 47.0, 32632),
        (-84.2, 36.6, 32616),
        (151.2, -33.9, 32756),
        (-180.0, 0.0, 32601),
        (179.99, 10.0, 32660),
    ],
)
def test_utm_zone(lon, lat, epsg):
    assert bcrs.utm_crs_for(lon, lat).to_epsg() == epsg


def test_working_crs_for_lonlat_and_projected():
    ll = bcrs.as_crs(4326)
    assert bcrs.working_crs_for(ll, [[8.4, 47.0], [8.6, 47.1]]).to_epsg() == 32632
    # straddling the antimeridian: the centroid is near 180, not 0
    assert bcrs.working_crs_for(ll, [[179.9, 10.0], [-179.9, 10.0]]).to_epsg() in (32601, 32660)
    utm = bcrs.as_crs(32632)
    assert bcrs.working_crs_for(utm, [[0.0, 0.0]]) is utm


def test_transform_roundtrip_keeps_z():
    xyz = np.array([[8.5, 47.0, 123.4], [8.6, 47.1, -5.0]])
    utm = bcrs.transform_xy(xyz, 4326, 32632)
    assert np.all(utm[:, 0] > 400_000) and np.all(utm[:, 1] > 5_000_000)
    np.testing.assert_array_equal(utm[:, 2], xyz[:, 2])
    np.testing.assert_allclose(bcrs.transform_xy(utm, 32632, 4326), xyz, atol=1e-10)


def test_geodesic_length():
    # one degree of longitude on the WGS84 equator: a * pi / 180
    assert bcrs.geodesic_length([[0, 0], [1, 0]]) == pytest.approx(6378137.0 * math.pi / 180, rel=1e-12)
    assert bcrs.geodesic_length([[0, 0], [0.5, 0], [1, 0]]) == pytest.approx(6378137.0 * math.pi / 180, rel=1e-12)
    # a meridian quadrant (pole to equator) on WGS84 is 10001965.729 m
    assert bcrs.geodesic_length([[0, 0], [0, 90]]) == pytest.approx(10001965.729, abs=1e-3)
    assert bcrs.geodesic_length([[5, 5]]) == 0.0
    with pytest.raises(InputError, match="coordinate 1"):
        bcrs.geodesic_length([[0, 0], [0, 95]])


def _zone_area(lat_deg: float) -> float:
    """Ellipsoidal area (m^2) between the equator and a parallel, per degree of longitude."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    e = math.sqrt(e2)
    b2 = (a * (1 - f)) ** 2
    s = math.sin(math.radians(lat_deg))
    q = s / (1 - e2 * s * s) + math.log((1 + e * s) / (1 - e * s)) / (2 * e)
    return math.pi * b2 * q / 360.0


def test_geodesic_area():
    # a 0.1 x 0.1 degree cell at the equator; its geodesic top edge adds ~3e-7 to the parallel-bounded area
    ring = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]
    expect = 0.1 * _zone_area(0.1)
    area = bcrs.geodesic_area(ring)
    assert area == pytest.approx(expect, rel=1e-6)
    assert area > expect  # the geodesic top edge bulges poleward of the parallel
    assert bcrs.geodesic_area(ring[::-1]) == pytest.approx(area, rel=1e-12)  # orientation-free
    assert bcrs.geodesic_area(ring + [ring[0]]) == pytest.approx(area, rel=1e-12)  # closed or open
    assert bcrs.geodesic_area(ring[:2]) == 0.0
