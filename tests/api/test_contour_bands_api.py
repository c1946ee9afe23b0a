"""GET /v1/surfaces/{id}/contours?filled=true: the filled bands, equal to the in-process service."""

from __future__ import annotations

import json
from typing import Any

from breakline import Surface


def test_filled_contours(client: Any, synthetic: dict[str, Any], problem: Any) -> None:
    r = client.post("/v1/surfaces", content=json.dumps(synthetic), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    sid = r.json()["id"]
    r = client.get(f"/v1/surfaces/{sid}/contours", params={"interval": 2.5, "filled": "true"})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/geo+json"
    fc = r.json()
    assert fc["features"] and {f["geometry"]["type"] for f in fc["features"]} <= {"Polygon", "MultiPolygon"}
    local = Surface.from_geojson(synthetic).contours(interval=2.5, filled=True)
    assert fc == json.loads(json.dumps(local))
    problem(
        client.get(f"/v1/surfaces/{sid}/contours", params={"interval": 2.5, "filled": "true", "method": "raster"}),
        422,
        "method='tin'",
    )
