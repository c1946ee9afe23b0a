"""GeoJSON outputs per RFC 7946 by default: lon/lat WGS84, no ``crs`` member; ``crs=`` projected output names its CRS.

Every GeoJSON product (contour lines, filled bands, diagnostics, mesh
geojson; library and CLI) is checked against pyproj's transformation of the
same product asked for in the surface's projected CRS.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import pyproj
import pytest

from breakline import Surface
from breakline.errors import NoCrsError
from tests.geojson_checks import assert_rfc7946_of, positions

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"


def _mesh_geojson(s: Surface, **kw: Any) -> dict[str, Any]:
    data = s.mesh("geojson", **kw)
    assert data is not None
    return dict(orjson.loads(data))


PRODUCTS: dict[str, Callable[..., dict[str, Any]]] = {
    "lines": lambda s, **kw: s.contours(5.0, **kw),
    "bands": lambda s, **kw: s.contours(5.0, filled=True, **kw),
    "raster lines": lambda s, **kw: s.contours(5.0, method="raster", **kw),
    "diagnostics": lambda s, **kw: s.diagnostics(**kw),
    "mesh": _mesh_geojson,
}


@pytest.mark.parametrize("kind", PRODUCTS)
def test_default_is_rfc7946_lonlat_of_the_projected_output(valley: Surface, kind: str) -> None:
    make = PRODUCTS[kind]
    assert_rfc7946_of(make(valley), make(valley, crs=valley.crs.to_string()), valley.crs)


@pytest.mark.parametrize("kind", PRODUCTS)
def test_explicit_wgs84_is_the_default(valley: Surface, kind: str) -> None:
    make = PRODUCTS[kind]
    assert orjson.dumps(make(valley, crs="EPSG:4326")) == orjson.dumps(make(valley))


@pytest.mark.parametrize("kind", PRODUCTS)
def test_other_projected_crs_carries_the_member(valley: Surface, kind: str) -> None:
    fc = PRODUCTS[kind](valley, crs="EPSG:3857")
    assert fc["crs"] == {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3857"}}
    assert np.abs(positions(fc)).max() > 1e5  # metres, not degrees


def test_contour_lengths_are_geodesic_metres_by_default(valley: Surface) -> None:
    ll, utm = valley.contours(5.0), valley.contours(5.0, crs=valley.crs)
    for f, g in zip(ll["features"], utm["features"], strict=True):
        # the UTM length differs from the ellipsoidal one by the zone's scale factor (< 0.1 %)
        assert f["properties"]["length"] == pytest.approx(g["properties"]["length"], rel=1e-3)
    assert ll["features"][0]["properties"]["length"] != utm["features"][0]["properties"]["length"]


def test_full_precision_not_rounded_to_six_decimals(valley: Surface) -> None:
    ll = positions(valley.contours(5.0))
    assert (np.abs(ll - np.round(ll, 6)) > 1e-9).any()


def test_surface_without_crs_keeps_planar_coordinates_without_member() -> None:
    s = Surface.from_points([[0, 0, 1], [10, 0, 2], [0, 10, 3], [10, 10, 7]])
    for kind, make in PRODUCTS.items():
        fc = make(s)
        assert "crs" not in fc, kind
        if fc["features"]:
            assert positions(fc).max() > 1.0  # planar units, not degrees
        with pytest.raises(NoCrsError):
            make(s, crs="EPSG:4326")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "breakline.cli", *args], capture_output=True, text=True, timeout=300, check=False
    )


def test_cli_contours_default_rfc7946_and_out_crs(valley: Surface, tmp_path: Path) -> None:
    out, proj = tmp_path / "c.geojson", tmp_path / "p.geojson"
    for path, extra in ((out, []), (proj, ["--out-crs", "EPSG:32632"])):
        r = _cli("contours", str(DEMO / "valley.geojson"), "-o", str(path), "--interval", "5", "--quiet", *extra)
        assert r.returncode == 0, r.stderr
    assert_rfc7946_of(json.loads(out.read_text()), json.loads(proj.read_text()), pyproj.CRS(32632))


def test_cli_mesh_geojson_default_rfc7946_and_out_crs(tmp_path: Path) -> None:
    out, proj = tmp_path / "m.geojson", tmp_path / "p.geojson"
    for path, extra in ((out, []), (proj, ["--out-crs", "EPSG:32632"])):
        r = _cli("mesh", str(DEMO / "valley.geojson"), "-o", str(path), "--quiet", *extra)
        assert r.returncode == 0, r.stderr
    assert_rfc7946_of(json.loads(out.read_text()), json.loads(proj.read_text()), pyproj.CRS(32632))
