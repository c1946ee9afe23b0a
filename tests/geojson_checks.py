"""Checks of GeoJSON outputs against RFC 7946, shared by the library, CLI and HTTP tests."""

from __future__ import annotations

from typing import Any

import numpy as np
import pyproj

#: degrees: pyproj's lon/lat and the output's agree to this
DEG = 1e-9


def positions(obj: Any) -> np.ndarray:
    """Every position of a GeoJSON FeatureCollection, (n, 2) x, y, in order."""
    out: list[list[float]] = []

    def walk(c: Any) -> None:
        if isinstance(c[0], (int, float)):
            out.append(c[:2])
        else:
            for p in c:
                walk(p)

    for f in obj["features"]:
        walk(f["geometry"]["coordinates"])
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def assert_rfc7946_of(default: dict[str, Any], projected: dict[str, Any], crs: pyproj.CRS) -> None:
    """``default`` is RFC 7946 and is pyproj's lon/lat of ``projected`` (which names ``crs``)."""
    assert "crs" not in default
    assert pyproj.CRS(projected["crs"]["properties"]["name"]) == crs
    ll, xy = positions(default), positions(projected)
    assert ll.shape == xy.shape and ll.shape[0] > 0
    assert (np.abs(ll[:, 0]) <= 180).all() and (np.abs(ll[:, 1]) <= 90).all()
    lon, lat = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(xy[:, 0], xy[:, 1])
    np.testing.assert_allclose(ll, np.column_stack([lon, lat]), rtol=0, atol=DEG)
