"""Surfaces at the ends of the double range, over real HTTP: the server answers and stays up.

Subnormal survey coordinates once gave the point-location grid an infinite
scale (a segfault on the first evaluation, or on the POST itself with a 2D
breakline to drape); coordinates near 1e308 overflowed its extent.
"""

from __future__ import annotations

from typing import Any

import pytest

SUBNORMAL = [[5e-324, 0, 1], [1e-323, 0, 2], [0, 5e-324, 3], [1e-323, 1e-323, 4]]
HUGE = [[-1.5e308, 0, 1], [1.5e308, 0, 2], [1.5e308, 1e308, 3], [-1.5e308, 1e308, 4]]


def _collection(points: list[list[float]], line: list[list[float]] | None) -> dict[str, Any]:
    features: list[dict[str, Any]] = [
        {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPoint", "coordinates": points}}
    ]
    if line is not None:
        features.append(
            {
                "type": "Feature",
                "properties": {"role": "breakline"},
                "geometry": {"type": "LineString", "coordinates": line},
            }
        )
    return {"type": "FeatureCollection", "features": features}


@pytest.mark.parametrize(
    ("points", "line"),
    [
        (SUBNORMAL, None),
        (SUBNORMAL, [[0, 0], [1e-323, 1e-323]]),
        (HUGE, None),
        (HUGE, [[-1e308, 1e307], [1e308, 9e307]]),
    ],
    ids=["subnormal", "subnormal-2d-breakline", "huge", "huge-2d-breakline"],
)
def test_extreme_surfaces_never_take_the_server_down(client: Any, points: list[list[float]], line: Any) -> None:
    # a projected CRS, as in the report: GeoJSON without one is lon/lat
    r = client.post("/v1/surfaces?crs=EPSG:32632", json=_collection(points, line))
    assert r.status_code in (201, 422), r.text
    if r.status_code == 201:
        sid = r.json()["id"]
        xy = [p[:2] for p in points] + [[points[0][0] / 2 + points[3][0] / 2, points[0][1] / 2 + points[3][1] / 2]]
        e = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": xy})
        assert e.status_code == 200, e.text
        # a vertex is evaluated exactly at its own z
        assert e.json()["z"][0] == points[0][2]
        if line is None:
            # (a 2D breakline draped at these scales gets a NaN z: issue 18)
            c = client.get(f"/v1/surfaces/{sid}/contours", params={"interval": 1})
            assert c.status_code == 200, c.text
    assert client.get("/healthz").status_code == 200
