"""HTTP API, happy paths: real requests to the real server process.

Results are compared with the service computed in-process on the same data
(``Surface.from_geojson(...)``): the API only parses and serialises, so they
are equal, not close.
"""

from __future__ import annotations

import json
import re
import threading
from datetime import datetime
from typing import Any

import numpy as np
import pytest

from breakline import Surface


def _z(values: list[float | None]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=np.float64)


def _assert_same_z(api: list[float | None], local: np.ndarray) -> None:
    got = _z(api)
    assert got.shape == local.shape
    assert np.array_equal(np.isnan(got), np.isnan(local))
    assert np.array_equal(got[~np.isnan(got)], local[~np.isnan(local)])  # exact


def _query_points(surface: Surface, n: int = 400, seed: int = 0) -> np.ndarray:
    """Points over the surface's box and a margin around it (some outside)."""
    rng = np.random.default_rng(seed)
    v = surface.vertices[np.unique(surface.triangles)]
    lo, hi = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
    pad = 0.1 * (hi - lo)
    xy = rng.uniform(lo - pad, hi + pad, size=(n, 2))
    return np.vstack([xy, v[:5, :2]])  # plus a few vertices exactly


def _create(client: Any, fc: dict[str, Any], **params: Any) -> dict[str, Any]:
    r = client.post(
        "/v1/surfaces", content=json.dumps(fc), params=params, headers={"Content-Type": "application/geo+json"}
    )
    assert r.status_code == 201, r.text
    return r.json()


def test_create_get_list_elevations_delete(client: Any, demo: dict[str, Any], problem: Any) -> None:
    local = Surface.from_geojson(demo)
    r = client.post("/v1/surfaces", content=json.dumps(demo), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    meta = r.json()
    sid = meta["id"]
    assert re.fullmatch(r"[0-9a-f]{32}", sid)
    assert r.headers["location"] == f"/v1/surfaces/{sid}"
    assert meta["counts"] == {
        "vertices": local.vertices.shape[0],
        "triangles": local.triangles.shape[0],
        "constrained_edges": local.constrained_edges.shape[0],
    }
    assert meta["crs"] == f"EPSG:{local.crs.to_epsg()}"
    assert meta["warnings"] == local.warnings
    used = local.vertices[np.unique(local.triangles)]
    assert meta["bbox"] == [*used[:, :2].min(axis=0).tolist(), *used[:, :2].max(axis=0).tolist()]
    assert meta["z_range"] == [float(used[:, 2].min()), float(used[:, 2].max())]
    assert datetime.fromisoformat(meta["created"]).tzinfo is not None  # RFC 3339 with offset

    got = client.get(f"/v1/surfaces/{sid}")
    assert got.status_code == 200
    assert got.json() == meta
    listed = client.get("/v1/surfaces").json()
    assert listed["count"] >= 1
    assert meta in listed["data"]

    # elevations in the surface CRS (the default) ...
    xy = _query_points(local)
    r = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": xy.tolist()})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/json"
    z = r.json()["z"]
    assert any(v is None for v in z) and any(v is not None for v in z)
    _assert_same_z(z, local.elevations(xy))
    # ... and in lon/lat
    lonlat = [[8.216, 46.999], [8.2185, 47.0], [0.0, 0.0]]
    r = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": lonlat, "crs": "EPSG:4326", "method": "linear"})
    assert r.status_code == 200, r.text
    _assert_same_z(r.json()["z"], local.elevations(lonlat, crs="EPSG:4326"))
    # an empty request is fine
    r = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": []})
    assert r.json() == {"z": []}

    assert client.delete(f"/v1/surfaces/{sid}").status_code == 204
    problem(client.get(f"/v1/surfaces/{sid}"), 404, sid)
    problem(client.post(f"/v1/surfaces/{sid}/elevations", json={"points": [[0, 0]]}), 404, sid)
    problem(client.delete(f"/v1/surfaces/{sid}"), 404, sid)
    assert sid not in [m["id"] for m in client.get("/v1/surfaces").json()["data"]]


def test_build_options_are_applied(client: Any, synthetic: dict[str, Any]) -> None:
    opts = {"duplicate_z": "max", "crossing_z": "mean", "max_edge_length": 12.5}
    local = Surface.from_geojson(synthetic, **opts)
    meta = _create(client, synthetic, **opts)
    assert meta["crs"] == "EPSG:2056"
    assert meta["name"] == "synthetic"
    assert meta["options"]["max_edge_length"] == 12.5
    assert meta["options"]["duplicate_z"] == "max"
    assert meta["counts"]["triangles"] == local.triangles.shape[0]
    assert meta["warnings"] == local.warnings
    xy = _query_points(local, 200, seed=1)
    r = client.post(f"/v1/surfaces/{meta['id']}/elevations", json={"points": xy.tolist()})
    _assert_same_z(r.json()["z"], local.elevations(xy))
    # the crs query parameter overrides the collection's crs member
    lv95 = {k: v for k, v in synthetic.items() if k != "crs"}
    meta2 = _create(client, lv95, crs="EPSG:2056")
    assert meta2["crs"] == "EPSG:2056" and meta2["counts"] == _create(client, synthetic)["counts"]


def test_restart_keeps_surfaces(
    start_server: Any, tmp_path: Any, demo: dict[str, Any], synthetic: dict[str, Any]
) -> None:
    data = tmp_path / "persist"
    srv = start_server(data)
    with srv.client() as c:
        a = _create(c, demo)
        b = _create(c, synthetic, max_edge_length=15)
    srv.stop()

    local_a = Surface.from_geojson(demo)
    local_b = Surface.from_geojson(synthetic, max_edge_length=15)
    xa, xb = _query_points(local_a, 300, 2), _query_points(local_b, 300, 3)

    # the same data dir, a new process (started through the CLI entry this time)
    srv2 = start_server(data, use_cli=True)
    with srv2.client() as c:
        assert c.get(f"/v1/surfaces/{a['id']}").json() == a
        assert {m["id"] for m in c.get("/v1/surfaces").json()["data"]} == {a["id"], b["id"]}
        _assert_same_z(
            c.post(f"/v1/surfaces/{a['id']}/elevations", json={"points": xa.tolist()}).json()["z"],
            local_a.elevations(xa),
        )
        _assert_same_z(
            c.post(f"/v1/surfaces/{b['id']}/elevations", json={"points": xb.tolist()}).json()["z"],
            local_b.elevations(xb),
        )
    srv2.stop()

    # without the built surface files, surfaces are rebuilt from their stored source and options
    for f in (data / "surfaces").glob("*.brk"):
        f.unlink()
    srv3 = start_server(data)
    with srv3.client() as c:
        _assert_same_z(
            c.post(f"/v1/surfaces/{b['id']}/elevations", json={"points": xb.tolist()}).json()["z"],
            local_b.elevations(xb),
        )


def test_concurrent_elevations(server: Any, demo: dict[str, Any]) -> None:
    local = Surface.from_geojson(demo)
    with server.client() as c:
        sid = _create(c, demo)["id"]
    batches = [_query_points(local, 500, seed=10 + k) for k in range(12)]
    expected = [local.elevations(xy) for xy in batches]
    results: dict[int, list[float | None]] = {}
    errors: list[BaseException] = []

    def work(k: int) -> None:
        try:
            with server.client() as c:
                for i in range(k, len(batches), 6):
                    r = c.post(f"/v1/surfaces/{sid}/elevations", json={"points": batches[i].tolist()})
                    assert r.status_code == 200, r.text
                    results[i] = r.json()["z"]
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors, errors
    assert sorted(results) == list(range(len(batches)))
    for i, exp in enumerate(expected):
        _assert_same_z(results[i], exp)


def test_contours(client: Any, synthetic: dict[str, Any]) -> None:
    local = Surface.from_geojson(synthetic)
    sid = _create(client, synthetic)["id"]
    r = client.get(f"/v1/surfaces/{sid}/contours", params={"interval": 2.5, "base": 0.5})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/geo+json"
    fc = r.json()
    assert fc["type"] == "FeatureCollection" and fc["features"]
    assert fc == json.loads(json.dumps(local.contours(interval=2.5, base=0.5)))
    r = client.get(f"/v1/surfaces/{sid}/contours", params={"interval": 5, "crs": "EPSG:4326"})
    assert r.status_code == 200
    x, y = r.json()["features"][0]["geometry"]["coordinates"][0]
    assert 5 < x < 11 and 45 < y < 48  # Switzerland in lon/lat


def test_health_metrics_openapi(client: Any, synthetic: dict[str, Any]) -> None:
    assert client.get("/healthz").json()["status"] == "ok"
    _create(client, synthetic)
    client.get("/v1/surfaces/0123456789abcdef0123456789abcdef")
    r = client.get("/metrics")
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/plain; version=0.0.4")
    text = r.text
    assert 'breakline_http_requests_total{method="POST",route="/v1/surfaces",status="201"}' in text
    assert 'breakline_http_requests_total{method="GET",route="/v1/surfaces/{surface_id}",status="404"}' in text
    assert 'breakline_http_request_duration_seconds_bucket{method="POST",route="/v1/surfaces",le="+Inf"}' in text
    assert "breakline_surface_build_seconds_count " in text
    n = int(re.search(r"^breakline_surfaces (\d+)$", text, re.M).group(1))
    assert n == client.get("/v1/surfaces").json()["count"]

    spec = client.get("/openapi.json").json()
    paths = spec["paths"]
    for path in (
        "/v1/surfaces",
        "/v1/surfaces/{surface_id}",
        "/v1/surfaces/{surface_id}/elevations",
        "/healthz",
        "/metrics",
    ):
        assert path in paths, path
    post = paths["/v1/surfaces"]["post"]
    assert post["operationId"] == "surfaces-create_surface"
    assert "example" in post["requestBody"]["content"]["application/geo+json"]
    assert {p["name"] for p in post["parameters"]} >= {"crs", "duplicate_z", "crossing_z", "max_edge_length"}
    assert (
        "examples"
        in paths["/v1/surfaces/{surface_id}/elevations"]["post"]["requestBody"]["content"]["application/json"]
    )
    assert "404" in paths["/v1/surfaces/{surface_id}"]["get"]["responses"]


def test_dem_cog(client: Any, synthetic: dict[str, Any], tmp_path: Any) -> None:
    rasterio = pytest.importorskip("rasterio")
    if not hasattr(Surface, "to_geotiff"):
        pytest.skip("Surface.to_geotiff is not available")
    local = Surface.from_geojson(synthetic)
    sid = _create(client, synthetic)["id"]
    with client.stream("GET", f"/v1/surfaces/{sid}/dem", params={"resolution": 2.5}) as r:
        assert r.status_code == 200, r.read()
        assert r.headers["content-type"].startswith("image/tiff")
        out = tmp_path / "dem.tif"
        with open(out, "wb") as f:
            for chunk in r.iter_bytes():
                f.write(chunk)
    expected, transform = local.grid(resolution=2.5)
    with rasterio.open(out) as ds:
        assert ds.crs.to_epsg() == 2056
        assert ds.dtypes[0] == "float32"
        assert tuple(ds.transform) == tuple(transform)
        got = ds.read(1)
    assert np.array_equal(got, expected, equal_nan=True)


def test_profile(client: Any, synthetic: dict[str, Any], problem: Any) -> None:
    local = Surface.from_geojson(synthetic)
    sid = _create(client, synthetic)["id"]
    v = local.vertices[np.unique(local.triangles)]
    lo, hi = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
    line = [[float(lo[0]), float(lo[1])], [float(hi[0]), float(hi[1])]]
    r = client.post(
        f"/v1/surfaces/{sid}/profile",
        json={"line": {"type": "LineString", "coordinates": line}, "spacing": 5.0},
    )
    assert r.status_code == 200, r.text
    got = r.json()
    exp = local.profile(np.array(line), spacing=5.0)
    assert np.array_equal(np.array(got["distance"]), exp["distance"])
    assert np.array_equal(np.array(got["x"]), exp["x"])
    _assert_same_z(got["z"], exp["z"])
    bad = client.post(f"/v1/surfaces/{sid}/profile", json={"line": {"type": "LineString", "coordinates": [line[0]]}})
    problem(bad, 422)
    bad = client.post(
        f"/v1/surfaces/{sid}/profile",
        json={"line": {"type": "LineString", "coordinates": line}, "spacing": -1},
    )
    problem(bad, 422)
    assert "spacing" in bad.json()["detail"]


def test_engine_query_parameter(client: Any, demo: dict[str, Any], problem: Any) -> None:
    body = json.dumps(demo)
    headers = {"Content-Type": "application/geo+json"}
    a = client.post("/v1/surfaces", content=body, headers=headers)
    b = client.post("/v1/surfaces?engine=chew", content=body, headers=headers)
    assert a.status_code == b.status_code == 201, b.text
    assert a.json()["counts"] == b.json()["counts"]
    q = [[x, y] for x, y in np.random.default_rng(2).uniform(*np.array(a.json()["bbox"]).reshape(2, 2).T, (200, 2))]
    za = client.post(f"/v1/surfaces/{a.json()['id']}/elevations", json={"points": q}).json()["z"]
    zb = client.post(f"/v1/surfaces/{b.json()['id']}/elevations", json={"points": q}).json()["z"]
    assert za == zb
    problem(client.post("/v1/surfaces?engine=sweep", content=body, headers=headers), 422, "engine")
