"""Lake records on the surface (breakline.lakes): levels, rings, areas, storage, preview."""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pyproj
import pytest
import shapely

import breakline
from breakline import storage
from breakline.lake_regions import detect_lakes, lake_triangles

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"
V1_FILE = Path(__file__).resolve().parents[1] / "data" / "lake-surface-v1.brk"

SHORE = np.array([[10, 10], [30, 10], [30, 30], [10, 30.0]])
ISLAND = np.array([[17, 17], [17, 23], [23, 23], [23, 17.0]])


def _bowl(**kw) -> breakline.Surface:
    g = np.linspace(0, 40, 9)
    x, y = np.meshgrid(g, g)
    z = 100 + 0.2 * np.hypot(x - 20, y - 20)
    return breakline.Surface.from_points(
        np.column_stack([x.ravel(), y.ravel(), z.ravel()]), lakes=[{"rings": [SHORE, ISLAND], "level": 99.5}], **kw
    )


def test_planar_lake_record() -> None:
    s = _bowl()
    assert s.lakes is not None and len(s.lakes) == 1
    (lake,) = s.lakes
    assert lake.level == 99.5 and lake.area == 400.0 - 36.0 and not lake.geodesic and not lake.detected
    assert [r.tolist() for r in lake.rings] == [SHORE.tolist(), ISLAND.tolist()]
    assert lake.label == "lakes[0]"


def test_lonlat_lake_area_is_geodesic(valley) -> None:
    fc = json.loads((DEMO / "valley.geojson").read_text())
    src = next(f for f in fc["features"] if f["properties"].get("role") == "lake")
    (lake,) = valley.lakes
    assert lake.level == src["properties"]["elevation"] and lake.geodesic
    assert len(lake.rings) == len(src["geometry"]["coordinates"]) == 2  # shore and island
    # reference: PROJ's geodesic polygon area (Karney's algorithm, C port) on the input lon/lat
    geod = pyproj.Geod(ellps="WGS84")
    ref = [abs(geod.polygon_area_perimeter(*np.array(r)[:, :2].T)[0]) for r in src["geometry"]["coordinates"]]
    assert lake.area == pytest.approx(ref[0] - ref[1], rel=1e-9)
    planar = breakline.lakes.planar_area(lake.rings)  # in UTM: off by the zone's scale factor
    assert lake.area != pytest.approx(planar, rel=1e-6) and lake.area == pytest.approx(planar, rel=2e-3)


def test_lakes_survive_save_and_load(tmp_path, valley) -> None:
    for s in (valley, _bowl(crs=32633)):
        path = tmp_path / "s.brk"
        s.save(path)
        raw = path.read_bytes()
        assert struct.unpack("<8sI", raw[:12])[1] == storage.FORMAT_VERSION == 2
        back = breakline.Surface.load(path)
        assert len(back.lakes) == len(s.lakes)
        for a, b in zip(s.lakes, back.lakes, strict=True):
            assert (a.level, a.area, a.geodesic, a.label, a.detected) == (
                b.level,
                b.area,
                b.geodesic,
                b.label,
                b.detected,
            )
            assert all(np.array_equal(p, q) for p, q in zip(a.rings, b.rings, strict=True))


def test_version_1_file_migrates(tmp_path) -> None:
    raw = V1_FILE.read_bytes()
    assert struct.unpack("<8sI", raw[:12])[1] == 1  # written by the version-1 writer
    s = breakline.Surface.load(V1_FILE)
    assert s.triangles.shape == (108, 3)
    (lake,) = s.lakes
    assert lake.detected and lake.level == 99.5 and lake.area == 364.0
    assert shapely.Polygon(lake.rings[0], lake.rings[1:]).equals(shapely.Polygon(SHORE, [ISLAND]))
    copy = tmp_path / "old.brk"
    shutil.copy(V1_FILE, copy)
    assert storage.migrate(copy, breakline.Surface) == 1
    assert struct.unpack("<8sI", copy.read_bytes()[:12])[1] == 2
    again = breakline.Surface.load(copy)
    assert [lk.to_json() for lk in again.lakes] == [lake.to_json()]
    assert np.array_equal(again.vertices, s.vertices) and again.warnings == s.warnings
    assert storage.migrate(copy, breakline.Surface) == 2  # already current


def test_preview_water_follows_the_records() -> None:
    # a flat plateau fenced by a level 3D breakline looks like a lake to the
    # old heuristic (flat, bounded by constraints) but is none
    g = np.linspace(0, 40, 9)
    x, y = np.meshgrid(g, g)
    z = np.where((np.abs(x - 20) < 10) & (np.abs(y - 20) < 10), 120.0, 100 + 0.5 * np.hypot(x - 20, y - 20))
    fence = np.array([[10, 10, 120], [30, 10, 120], [30, 30, 120], [10, 30, 120], [10, 10, 120.0]])
    s = breakline.Surface.from_points(np.column_stack([x.ravel(), y.ravel(), z.ravel()]), breaklines=[fence])
    assert s.lakes == []
    assert not lake_triangles(s).any()
    assert detect_lakes(s)  # the heuristic would have painted it blue
    s.lakes = None  # a surface without records falls back to the heuristic
    assert lake_triangles(s).any()


def test_preview_water_is_the_lake(valley) -> None:
    water = lake_triangles(valley)
    tris = valley.triangles[water]
    assert (valley.vertices[tris, 2] == valley.lakes[0].level).all()
    lake = shapely.Polygon(valley.lakes[0].rings[0], valley.lakes[0].rings[1:])
    area = shapely.union_all(shapely.polygons(valley.vertices[tris][:, :, :2])).area
    assert area == pytest.approx(lake.area, rel=1e-9)
