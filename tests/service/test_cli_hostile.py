"""The ``breakline`` CLI on hostile files and options: exit 2 and one line on stderr, fast.

Each case ran the real CLI into a traceback (or a minute-long hang) once
(issue 18). The CLI runs as a subprocess; the message must name the
problem, and no case may take long: a LAS header claiming more points
than its file holds is refused before laspy reads it.
"""

from __future__ import annotations

import json
import random
import struct
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

SQUARE = [[0.0, 0.0, 1.0], [10.0, 0.0, 2.0], [10.0, 10.0, 3.0], [0.0, 10.0, 4.0], [5.0, 5.0, 2.5]]
SUBNORMAL = [[5e-324, 0, 1], [1e-323, 0, 2], [0, 5e-324, 3], [1e-323, 1e-323, 4]]


def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "breakline.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def _collection(coords: Any, gtype: Any = "MultiPoint", **top: Any) -> dict[str, Any]:
    return {
        "type": "FeatureCollection",
        **top,
        "features": [
            {"type": "Feature", "properties": {"role": "survey"}, "geometry": {"type": gtype, "coordinates": coords}}
        ],
    }


def _write_json(path: Path, obj: Any) -> str:
    path.write_text(json.dumps(obj))
    return str(path)


def _las(path: Path, n: int = 10) -> Path:
    laspy = pytest.importorskip("laspy")
    las = laspy.LasData(laspy.LasHeader(point_format=3, version="1.2"))
    xyz = np.random.default_rng(0).random((n, 3)) * 100
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    las.write(str(path))
    return path


def _las_claiming(tmp: Path) -> list[str]:
    """A valid LAS file of 10 points whose header then claims 2**32 - 1 (the legacy count field, LAS 1.2)."""
    p = _las(tmp / "claims.las")
    raw = bytearray(p.read_bytes())
    struct.pack_into("<I", raw, 107, 2**32 - 1)
    p.write_bytes(bytes(raw))
    return ["dem", str(p), "--crs", "EPSG:32633", "-o", str(tmp / "o.tif")]


def _las_random(tmp: Path) -> list[str]:
    """404 bytes: ``LASF`` and 400 random ones."""
    rnd = random.Random(0)
    p = tmp / "random.las"
    p.write_bytes(b"LASF" + bytes(rnd.randrange(256) for _ in range(400)))
    return ["dem", str(p), "-o", str(tmp / "o.tif")]


def _csv_long_field(tmp: Path) -> list[str]:
    p = tmp / "long.csv"
    p.write_text("x,y,z\n0,0,1\n10,0,2\n0,10,3\n" + "1" * (200 * 1024) + ",5,5\n")
    return ["dem", str(p), "--crs", "EPSG:32633", "-o", str(tmp / "o.tif")]


def _sample_long_field(tmp: Path) -> list[str]:
    surface = _write_json(
        tmp / "s.geojson", _collection(SQUARE, crs={"type": "name", "properties": {"name": "EPSG:2056"}})
    )
    pts = tmp / "pts.csv"
    pts.write_text('x,y\n1,2\n"' + "1" * (200 * 1024) + '",5\n')
    return ["sample", surface, "--points", str(pts), "-o", str(tmp / "o.csv")]


def _deep(tmp: Path) -> str:
    """A MultiPoint whose coordinates are nested 1,000 deep."""
    p = tmp / "deep.geojson"
    p.write_text(json.dumps(_collection(None)).replace("null", "[" * 1000 + "0" + "]" * 1000))
    return str(p)


def _square(tmp: Path) -> str:
    return _write_json(
        tmp / "square.geojson", _collection(SQUARE, crs={"type": "name", "properties": {"name": "EPSG:2056"}})
    )


#: name -> (the arguments for a temporary dir, fragments the one-line message must hold)
CASES: dict[str, tuple[Callable[[Path], list[str]], tuple[str, ...]]] = {
    "list-geometry-type": (
        lambda t: ["dem", _write_json(t / "a.geojson", _collection(SQUARE, ["MultiPoint"])), "-o", str(t / "o.tif")],
        ("feature 0", "geometry type"),
    ),
    "coordinates-nested-1000-deep": (
        lambda t: ["dem", _deep(t), "-o", str(t / "o.tif")],
        ("feature 0", "position"),
    ),
    "csv-field-over-128-KiB": (_csv_long_field, ("long.csv", "line 5")),
    "sample-csv-field-over-128-KiB": (_sample_long_field, ("pts.csv", "field limit")),
    "resolution-subnormal": (
        lambda t: ["dem", _square(t), "--resolution", "5e-324", "-o", str(t / "o.tif")],
        ("resolution", "pixels"),
    ),
    "contour-interval-subnormal": (
        lambda t: ["contours", _square(t), "--interval", "5e-324", "-o", str(t / "o.geojson")],
        ("interval",),
    ),
    "las-header-claims-huge-count": (_las_claiming, ("claims.las", "points")),
    "las-random-bytes": (_las_random, ("random.las", "not a valid LAS file")),
    "preview-size-100000": (
        lambda t: ["preview", _square(t), "--size", "100000", "100000", "-o", str(t / "o.png")],
        ("size", "at most"),
    ),
    "subnormal-dem": (
        lambda t: [
            "dem",
            _write_json(t / "sub.geojson", _collection(SUBNORMAL)),
            "--crs",
            "EPSG:32632",
            "-o",
            str(t / "o.tif"),
        ],
        ("extent", "too small"),
    ),
    "dem-shape-over-max-pixels": (
        lambda t: ["dem", _square(t), "--shape", "100000", "100000", "-o", str(t / "o.tif")],
        ("100000 x 100000", "--max-pixels"),
    ),
    "dem-bounds-shape-over-max-pixels": (
        lambda t: [
            "dem",
            _square(t),
            "--bounds",
            "0",
            "0",
            "10",
            "10",
            "--shape",
            "30000",
            "30000",
            "--max-pixels",
            "1000",
            "-o",
            str(t / "o.tif"),
        ],
        ("30000 x 30000", "--max-pixels"),
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_hostile_cli_input_exits_2_with_one_line(tmp_path: Path, name: str) -> None:
    make, fragments = CASES[name]
    r = run(*make(tmp_path))
    assert r.returncode == 2, (r.returncode, r.stderr[-3000:])
    # one error line (after any warnings about the input), no traceback
    lines = [ln for ln in r.stderr.strip().splitlines() if not ln.startswith("breakline: warning: ")]
    assert len(lines) == 1, r.stderr[-3000:]
    assert lines[0].startswith("breakline: error: "), lines[0]
    assert len(lines[0]) < 1000, lines[0][:300]  # the message quotes the input briefly
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def test_max_pixels_is_the_cap_a_small_dem_passes(tmp_path: Path) -> None:
    ok = run("dem", _square(tmp_path), "--shape", "20", "20", "--max-pixels", "400", "-o", str(tmp_path / "a.tif"))
    assert ok.returncode == 0, ok.stderr
    over = run("dem", _square(tmp_path), "--shape", "20", "21", "--max-pixels", "400", "-o", str(tmp_path / "b.tif"))
    assert over.returncode == 2, over.stderr
    assert "420 pixels" in over.stderr


def test_crs_applies_to_geojson_without_a_crs_member(tmp_path: Path) -> None:
    """A UTM GeoJSON without a ``crs`` member: ``--crs`` says what it is (it is not RFC 7946 lon/lat)."""
    utm = [[500000.0 + x, 5200000.0 + y, z] for x, y, z in SQUARE]
    path = _write_json(tmp_path / "survey.geojson", _collection(utm))
    out = tmp_path / "dem.tif"
    r = run("dem", path, "--crs", "EPSG:32633", "--resolution", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    rasterio = pytest.importorskip("rasterio")
    with rasterio.open(out) as ds:
        assert ds.crs.to_epsg() == 32633
        assert ds.bounds.left == 500000.0
    # a crs member of its own wins over --crs
    own = _write_json(
        tmp_path / "own.geojson", _collection(utm, crs={"type": "name", "properties": {"name": "EPSG:32632"}})
    )
    r = run("dem", own, "--crs", "EPSG:32633", "--resolution", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    with rasterio.open(out) as ds:
        assert ds.crs.to_epsg() == 32632
    # without --crs it is lon/lat, and these are no degrees
    r = run("dem", path, "--resolution", "1", "-o", str(out))
    assert r.returncode == 2
    assert "lon, lat" in r.stderr
