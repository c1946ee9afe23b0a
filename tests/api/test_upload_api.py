"""HTTP API: ``POST /v1/surfaces`` as multipart/form-data (a CSV/XYZ points file + optional GeoJSON).

The surface built from the upload must equal the one the service builds
from the same data in-process; bad files are 4xx problems naming the line.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from breakline import Surface


def _survey(fc: dict[str, Any]) -> np.ndarray:
    feat = next(f for f in fc["features"] if f["properties"]["role"] == "survey")
    return np.asarray(feat["geometry"]["coordinates"], dtype=np.float64)


def _others(fc: dict[str, Any]) -> dict[str, Any]:
    return {**fc, "features": [f for f in fc["features"] if f["properties"]["role"] != "survey"]}


def _pnezd(xyz: np.ndarray) -> str:
    rows = [f"{i + 1},{y!r},{x!r},{z!r},pt{i}" for i, (x, y, z) in enumerate(xyz.tolist())]
    return "\n".join(rows) + "\n"


def test_csv_plus_geojson_equals_in_process(client: Any, make_synthetic: Any) -> None:
    fc = make_synthetic()
    xyz = _survey(fc)
    rest = _others(fc)
    local = Surface.from_geojson(fc)
    r = client.post(
        "/v1/surfaces",
        params={"crs": "EPSG:2056"},
        files={
            "points": ("survey.csv", _pnezd(xyz), "text/csv"),
            "geojson": ("lines.geojson", json.dumps(rest), "application/geo+json"),
        },
        data={"columns": "PNEZD"},
    )
    assert r.status_code == 201, r.text
    meta = r.json()
    assert r.headers["location"] == f"/v1/surfaces/{meta['id']}"
    assert meta["crs"] == "EPSG:2056"
    assert meta["counts"] == {
        "vertices": local.vertices.shape[0],
        "triangles": local.triangles.shape[0],
        "constrained_edges": local.constrained_edges.shape[0],
    }
    rng = np.random.default_rng(3)
    q = np.column_stack([2600000 + rng.random(300) * 100, 1200000 + rng.random(300) * 100])
    z = client.post(f"/v1/surfaces/{meta['id']}/elevations", json={"points": q.tolist()}).json()["z"]
    want = local.elevations(q)
    assert [v is None for v in z] == np.isnan(want).tolist()
    assert np.array_equal(np.array([v for v in z if v is not None]), want[~np.isnan(want)])


def test_xyz_text_only_with_header_detection(client: Any, make_synthetic: Any) -> None:
    xyz = _survey(make_synthetic())
    text = "# survey, whitespace separated\n" + "\n".join(f"{x} {y} {z}" for x, y, z in xyz.tolist())
    r = client.post("/v1/surfaces", params={"crs": "EPSG:2056"}, files={"points": ("pts.xyz", text, "text/plain")})
    assert r.status_code == 201, r.text
    local = Surface.from_points(xyz, crs="EPSG:2056")
    assert r.json()["counts"]["triangles"] == local.triangles.shape[0]


def test_upload_errors_are_problems(client: Any, problem: Any, make_synthetic: Any) -> None:
    xyz = _survey(make_synthetic())[:10]
    good = _pnezd(xyz)
    bad_z = good.splitlines()
    bad_z[6] = "7,1200000.0,2600000.0,abc,pt6"
    r = client.post(
        "/v1/surfaces",
        params={"crs": "EPSG:2056"},
        files={"points": ("s.csv", "\n".join(bad_z))},
        data={"columns": "PNEZD"},
    )
    problem(r, 422, "form.points", "s.csv line 7", "z is not a number", "'abc'")
    short = good.splitlines()
    short[2] = "3,1200000.0"
    r = client.post("/v1/surfaces", files={"points": ("s.csv", "\n".join(short))}, data={"columns": "PNEZD"})
    problem(r, 422, "line 3", "expected at least 4 fields")
    r = client.post("/v1/surfaces", files={"points": ("s.csv", good)}, data={"columns": "PNQZD"})
    problem(r, 422, "unknown letter", "Q")
    r = client.post("/v1/surfaces", files={"geojson": ("g.json", json.dumps(_others(make_synthetic())))})
    problem(r, 422, "form.points", "required")
    r = client.post(
        "/v1/surfaces", files={"points": ("s.csv", good), "geojson": ("g.json", "{not json")}, data={"columns": "PNEZD"}
    )
    problem(r, 400, "form.geojson")
    r = client.post(
        "/v1/surfaces", files={"points": ("s.csv", good), "geojson": ("g.json", "[1, 2]")}, data={"columns": "PNEZD"}
    )
    problem(r, 422, "form.geojson", "FeatureCollection")
    r = client.post("/v1/surfaces", files={"points": ("s.csv", good), "extra": ("x", "1")}, data={"columns": "PNEZD"})
    problem(r, 422, "form.extra", "unknown part")
    r = client.post("/v1/surfaces", files={"points": ("s.csv", good)}, data={"delimiter": "|"})
    problem(r, 422, "form.delimiter")
    r = client.post(
        "/v1/surfaces", content=b"--x\r\nbroken", headers={"Content-Type": "multipart/form-data; boundary=x"}
    )
    assert 400 <= r.status_code < 500, r.text
    assert r.headers["content-type"].startswith("application/problem+json")


def test_upload_over_point_limit_is_413(client: Any, problem: Any, limits: dict[str, int]) -> None:
    n = limits["surface_points"] + 1
    text = "\n".join(f"{i % 1000},{i // 1000},{(i * 7) % 13}" for i in range(n))
    problem(client.post("/v1/surfaces", files={"points": ("big.csv", text)}), 413, "BREAKLINE_MAX_SURFACE_POINTS")
