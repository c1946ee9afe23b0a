"""HTTP GeoJSON products per RFC 7946 by default (real server): lon/lat, no ``crs`` member; ``crs=`` names its CRS.

The valley demo (EPSG:32632): the default answer of contours, bands and
mesh geojson is pyproj's lon/lat of the answer asked for in EPSG:32632.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyproj
import pytest

from tests.geojson_checks import assert_rfc7946_of

VALLEY = Path(__file__).resolve().parents[2] / "data" / "demo" / "valley.geojson"
UTM = pyproj.CRS(32632)


@pytest.fixture(scope="module")
def valley_id(server: Any) -> str:
    with server.client() as c:
        r = c.post("/v1/surfaces", content=VALLEY.read_bytes(), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


PRODUCTS = {
    "lines": ("contours", {"interval": 5}),
    "bands": ("contours", {"interval": 5, "filled": "true"}),
    "mesh": ("mesh", {"format": "geojson"}),
}


@pytest.mark.parametrize("kind", PRODUCTS)
def test_default_is_rfc7946_and_crs_names_the_projection(client: Any, valley_id: str, kind: str) -> None:
    path, params = PRODUCTS[kind]
    url = f"/v1/surfaces/{valley_id}/{path}"
    default = client.get(url, params=params)
    projected = client.get(url, params={**params, "crs": "EPSG:32632"})
    assert default.status_code == projected.status_code == 200, (default.text, projected.text)
    assert default.headers["content-type"] == "application/geo+json"
    assert_rfc7946_of(default.json(), projected.json(), UTM)


def _builds(client: Any, kind: str) -> float:
    """``breakline_product_builds_total`` of ``kind``, summed over the sample lines naming it."""
    lines = client.get("/metrics").text.splitlines()
    return sum(
        float(ln.split()[-1])
        for ln in lines
        if ln.startswith("breakline_product_builds_total{") and f'kind="{kind}"' in ln
    )


@pytest.fixture()
def fresh_id(client: Any) -> str:
    """A surface of its own, so that none of its products is built before the test asks."""
    r = client.post("/v1/surfaces", content=VALLEY.read_bytes(), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


@pytest.mark.parametrize("kind", PRODUCTS)
def test_default_and_explicit_wgs84_are_one_product(client: Any, fresh_id: str, kind: str) -> None:
    path, params = PRODUCTS[kind]
    url = f"/v1/surfaces/{fresh_id}/{path}"
    wgs84 = client.get(url, params={**params, "crs": "EPSG:4326"})
    builds = _builds(client, path)
    default = client.get(url, params=params)
    assert wgs84.content == default.content
    # the key spells the default out (it changed from the surface's CRS to WGS84): not built again
    assert _builds(client, path) == builds
    assert default.headers["etag"] == wgs84.headers["etag"]


def test_contour_lengths_geodesic_by_default(client: Any, valley_id: str) -> None:
    url = f"/v1/surfaces/{valley_id}/contours"
    ll = client.get(url, params={"interval": 5}).json()["features"]
    utm = client.get(url, params={"interval": 5, "crs": "EPSG:32632"}).json()["features"]
    a = np.array([f["properties"]["length"] for f in ll])
    b = np.array([f["properties"]["length"] for f in utm])
    np.testing.assert_allclose(a, b, rtol=1e-3)
    assert (a != b).any()


def test_openapi_says_projected_output_is_outside_rfc7946(client: Any) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for path in ("/v1/surfaces/{surface_id}/contours", "/v1/surfaces/{surface_id}/mesh"):
        op = paths[path]["get"]
        assert "RFC 7946" in op["description"] and "outside RFC 7946" in op["description"]
        (crs,) = [p for p in op["parameters"] if p["name"] == "crs"]
        assert "RFC 7946" in crs["description"]


def test_crs_on_a_binary_mesh_is_refused(client: Any, valley_id: str, problem: Any) -> None:
    r = client.get(f"/v1/surfaces/{valley_id}/mesh", params={"format": "ply", "crs": "EPSG:4326"})
    problem(r, 422, "query.crs")
