"""The ``breakline`` command line, run end to end as subprocesses on the demo data."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"
VALLEY = str(DEMO / "valley.geojson")
JACKSBORO = [str(DEMO / "jacksboro.csv"), "--crs", "EPSG:32616", "--max-edge-length", "2000"]


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "breakline.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


def test_help_documents_every_command() -> None:
    r = run("--help")
    assert r.returncode == 0
    for cmd in ("dem", "contours", "sample", "mesh", "preview", "version"):
        assert cmd in r.stdout
    for cmd, opts in {
        "dem": ("--resolution", "--shape", "--bounds", "--out-crs", "--crs", "--no-cog"),
        "contours": ("--interval", "--base", "--index-every", "--method", "--out-crs"),
        "sample": ("--points", "--points-crs", "-o"),
    }.items():
        r = run(cmd, "--help")
        assert r.returncode == 0
        for o in opts:
            assert o in r.stdout, (cmd, o)


def test_dem(tmp_path) -> None:
    rasterio = pytest.importorskip("rasterio")
    out = tmp_path / "dem.tif"
    r = run("dem", *JACKSBORO, "-o", str(out), "--resolution", "100")
    assert r.returncode == 0, r.stderr
    with rasterio.open(out) as ds:
        assert ds.crs.to_epsg() == 32616
        assert ds.res == (100.0, 100.0)
        assert ds.tags(ns="IMAGE_STRUCTURE").get("LAYOUT") == "COG"
        z = ds.read(1)
    assert float(z[~(z != z)].min()) >= 248.0 and float(z[z == z].max()) <= 1057.0


def test_dem_bounds_and_output_crs(tmp_path) -> None:
    rasterio = pytest.importorskip("rasterio")
    out = tmp_path / "dem.tif"
    bounds = ("440100", "5205100", "440600", "5205600")
    r = run("dem", VALLEY, "-q", "-o", str(out), "--resolution", "5", "--bounds", *bounds)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""  # --quiet
    with rasterio.open(out) as ds:
        assert ds.bounds == (440100.0, 5205100.0, 440600.0, 5205600.0)
        assert ds.crs.to_epsg() == 32632
    ll = tmp_path / "ll.tif"
    r = run("dem", VALLEY, "-q", "-o", str(ll), "--out-crs", "EPSG:4326", "--shape", "50", "60", "--no-cog")
    assert r.returncode == 0, r.stderr
    with rasterio.open(ll) as ds:
        assert ds.crs.to_epsg() == 4326 and ds.shape == (50, 60)


@pytest.mark.parametrize("method", ["tin", "raster"])
def test_contours(tmp_path, method) -> None:
    out = tmp_path / "c.geojson"
    r = run("contours", VALLEY, "-o", str(out), "--interval", "5", "--index-every", "4", "--method", method)
    assert r.returncode == 0, r.stderr
    fc = json.loads(out.read_text())
    assert fc["type"] == "FeatureCollection" and len(fc["features"]) > 10
    for f in fc["features"]:
        p = f["properties"]
        assert f["geometry"]["type"] == "LineString"
        assert p["elevation"] % 5 == 0 and p["index"] == (p["elevation"] % 20 == 0)
    assert "lines" in r.stderr  # the summary


def test_sample(tmp_path) -> None:
    pts = tmp_path / "pts.csv"
    pts.write_text("name,x,y\na,440500,5205400\nb,0,0\nc,440700.25,5205300.5\n")
    out = tmp_path / "out.csv"
    r = run("sample", VALLEY, "--points", str(pts), "-o", str(out), "-q")
    assert r.returncode == 0, r.stderr
    rows = list(csv.reader(out.read_text().splitlines()))
    assert rows[0] == ["x", "y", "z"]
    assert [row[:2] for row in rows[1:]] == [["440500", "5205400"], ["0", "0"], ["440700.25", "5205300.5"]]
    assert float(rows[1][2]) == 466.36  # in the lake: exactly its level
    assert rows[2][2] == ""  # outside the surface
    assert math.isfinite(float(rows[3][2]))


def test_sample_lonlat_points(tmp_path) -> None:
    pts = tmp_path / "pts.txt"
    pts.write_text("8.2168 47.0003\n")  # whitespace separated, no header
    out = tmp_path / "out.csv"
    r = run("sample", VALLEY, "--points", str(pts), "--points-crs", "EPSG:4326", "-o", str(out), "-q")
    assert r.returncode == 0, r.stderr
    (_, row) = list(csv.reader(out.read_text().splitlines()))
    assert row[:2] == ["8.2168", "47.0003"] and 400 < float(row[2]) < 700


def test_mesh_landxml_and_preview(tmp_path) -> None:
    xml = tmp_path / "v.xml"
    r = run("mesh", VALLEY, "-q", "-o", str(xml))  # format from the extension
    assert r.returncode == 0, r.stderr
    assert b"<LandXML" in xml.read_bytes()[:2000]
    png = tmp_path / "v.png"
    r = run("preview", VALLEY, "-q", "-o", str(png), "--size", "200", "150")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = run("mesh", VALLEY, "-q", "-o", str(tmp_path / "v.foo"))
    assert r.returncode == 2 and r.stderr.startswith("breakline: error: cannot tell the mesh format")


@pytest.mark.parametrize(
    "args, words",
    [
        (("dem", "missing.csv", "-o", "x.tif"), "missing.csv"),
        (("dem", str(DEMO / "jacksboro.csv"), "--crs", "EPSG:99999", "-o", "x.tif"), "EPSG:99999"),
        (("contours", VALLEY, "-o", "nodir/c.geojson", "--interval", "5"), "nodir"),
        (("dem", VALLEY, "-o", "x.tif", "--bounds", "1", "1", "0", "0", "--resolution", "1"), "bounds"),
        (("sample", VALLEY, "--points", "bad.csv", "-o", "out.csv"), "line 2"),
        (("contours", "bad.geojson", "-o", "c.geojson", "--interval", "5"), "bad.geojson"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, words) -> None:
    (tmp_path / "bad.csv").write_text("x,y\n1,oops\n")
    (tmp_path / "bad.geojson").write_text('{"type": "FeatureCollection", "features": [')
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("breakline: error: ") and words in lines[0]
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.tif").exists() and not (tmp_path / "out.csv").exists()


def test_bad_option_exits_2() -> None:
    r = run("contours", VALLEY, "-o", "c.geojson", "--interval", "-5")
    assert r.returncode == 2
    assert "breakline contours: error: argument --interval" in r.stderr


def test_engine_option_gives_the_same_dem(tmp_path) -> None:
    rasterio = pytest.importorskip("rasterio")
    outs = []
    for engine in ("incremental", "chew"):
        out = tmp_path / f"{engine}.tif"
        r = run("dem", VALLEY, "-o", str(out), "--resolution", "5", "--engine", engine, "-q")
        assert r.returncode == 0, r.stderr
        with rasterio.open(out) as ds:
            outs.append(ds.read(1))
    assert outs[0].tobytes() == outs[1].tobytes()
    assert run("dem", VALLEY, "-o", str(tmp_path / "x.tif"), "--resolution", "5", "--engine", "sweep").returncode == 2


def test_serve_comes_from_the_api_package_entry_point() -> None:
    from importlib.metadata import entry_points

    (ep,) = [e for e in entry_points(group="breakline.commands") if e.name == "serve"]
    assert ep.value == "breakline_api.cli:register"
    r = run("--help")
    assert r.returncode == 0 and "serve" in r.stdout and "run the HTTP API" in r.stdout
    r = run("serve", "--help")
    assert r.returncode == 0
    for o in ("--host", "--port", "--data-dir", "--workers", "--demo"):
        assert o in r.stdout, o


def test_the_cli_does_not_import_the_api() -> None:
    # the service layer does not depend on the API: only the entry point, when the parser is built, loads
    # breakline_api.cli (argparse only), never the app (FastAPI)
    code = (
        "import sys, breakline.cli\n"
        "api = sorted(m for m in sys.modules if m.split('.')[0] == 'breakline_api')\n"
        "assert not api, api\n"
        "breakline.cli.build_parser()\n"
        "assert 'breakline_api.main' not in sys.modules and 'fastapi' not in sys.modules\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
