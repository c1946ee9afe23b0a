"""UTM zone choice with the Norway (32V) and Svalbard (31X-37X) exceptions (breakline.crs)."""

from __future__ import annotations

import numpy as np
import pytest

import breakline
from breakline import crs as bcrs


@pytest.mark.parametrize(
    ("place", "lon", "lat", "zone"),
    [
        # southwestern Norway, band V: zone 32 reaches west to 3 E
        ("Bergen", 5.32, 60.39, 32),
        ("Stavanger", 5.73, 58.97, 32),
        ("Utsira (west of 5 E)", 4.88, 59.31, 32),
        ("band V, 3 E exactly", 3.0, 60.0, 32),
        ("band V, just west of 3 E", 2.999, 60.0, 31),
        ("band V, 12 E is zone 33", 12.0, 60.0, 33),
        ("south of band V (Denmark)", 8.0, 55.9, 32),  # plain zone 32 anyway
        ("south of band V, west", 4.0, 55.99, 31),
        ("north of band V (Kristiansund)", 4.0, 64.0, 31),
        ("Oslo", 10.75, 59.91, 32),
        # Svalbard, band X: zones 31, 33, 35, 37 only
        ("Longyearbyen", 15.63, 78.22, 33),
        ("Ny-Alesund", 11.93, 78.92, 33),
        ("Prins Karls Forland west", 8.9, 78.5, 31),
        ("band X, 9 E exactly", 9.0, 78.0, 33),
        ("Nordaustlandet", 22.5, 79.8, 35),
        ("band X, 20.99 E", 20.99, 78.0, 33),
        ("band X, 33 E exactly", 33.0, 80.0, 37),
        ("Kvitoya", 32.7, 80.1, 35),
        ("Franz Josef Land west", 41.9, 80.5, 37),
        ("band X, 42 E is zone 38", 42.0, 80.5, 38),
        ("Bjornoya (band X starts at 72 N)", 19.0, 74.43, 33),
        ("band W below 72 N", 19.0, 71.99, 34),
        ("Jan Mayen (west of 0)", -8.5, 71.0, 29),
        ("band X west of 0", -1.0, 75.0, 30),
        ("north of 84 N: plain zones", 10.0, 84.0, 32),
        # elsewhere: plain 6-degree zones
        ("Greenwich", 0.0, 51.48, 31),
        ("antimeridian", 180.0, 10.0, 1),
        ("Sydney", 151.2, -33.9, 56),
    ],
)
def test_utm_zone(place, lon, lat, zone) -> None:
    assert bcrs.utm_zone(lon, lat) == zone, place
    epsg = (32600 if lat >= 0 else 32700) + zone
    assert bcrs.utm_crs_for(lon, lat).to_epsg() == epsg, place


def test_lonlat_input_in_bergen_is_triangulated_in_32v() -> None:
    rng = np.random.default_rng(3)
    lonlat = np.column_stack([5.30 + 0.02 * rng.random(50), 60.38 + 0.01 * rng.random(50), 10 * rng.random(50)])
    fc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPoint", "coordinates": lonlat.tolist()}}
        ],
    }
    s = breakline.Surface.from_geojson(fc)
    assert s.crs.to_epsg() == 32632
    x = s.vertices[:, 0]
    assert np.all((x > 280_000) & (x < 310_000))  # ~5.3 E lies ~3.7 degrees west of 32's central meridian (9 E)
