"""Lakes of a surface: what the input said, kept on the surface.

Every lake given to a surface builder (GeoJSON ``role: lake``, or
``from_points(lakes=...)``) is recorded as a :class:`Lake` on
:attr:`Surface.lakes <breakline.surface.Surface.lakes>`: its level, its
rings in the working CRS (shore first, then islands) and its water area
(shore minus islands). For lon/lat input the area is geodesic, in square
metres on the WGS84 ellipsoid (GeographicLib, :func:`breakline.crs.geodesic_area`,
on the input's own vertices); otherwise it is planar, in squared CRS units.

The lakes are saved with the surface (:mod:`breakline.storage`, format
version 2). Files of version 1 carried no lakes: loading one recovers them
with :func:`breakline.lake_regions.detect_lakes` (regions of flat triangles at one level bounded by
constrained edges, as the builder makes lakes; ``Lake.detected`` is True,
areas planar).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from . import crs as _crs

if TYPE_CHECKING:
    import pyproj

    from .io import Polygon

__all__ = ["Lake", "lakes_from_input", "planar_area"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Lake:
    """One lake of a surface.

    Attributes:
        level: the water level (z units); the surface is exactly flat at it
            inside the shore.
        rings: open (k, 2) float64 rings in the surface's working CRS: the
            shore first, then the islands.
        area: the water area, shore minus islands: square metres on WGS84
            when ``geodesic``, else planar in squared CRS units.
        geodesic: whether ``area`` is geodesic (the lake came as lon/lat).
        label: the input item, e.g. ``"valley.geojson: feature 3 (lake)"``.
        detected: recovered from a version 1 file without lake metadata.
    """

    level: float
    rings: tuple[FloatArray, ...]
    area: float
    geodesic: bool = False
    label: str = ""
    detected: bool = False

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (the storage header's form); floats round-trip exactly."""
        return {
            "level": self.level,
            "area": self.area,
            "geodesic": self.geodesic,
            "label": self.label,
            "detected": self.detected,
            "rings": [r.tolist() for r in self.rings],
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Lake:
        rings = tuple(np.asarray(r, dtype=np.float64).reshape(-1, 2) for r in d["rings"])
        return cls(
            float(d["level"]),
            rings,
            float(d["area"]),
            bool(d.get("geodesic", False)),
            str(d.get("label", "")),
            bool(d.get("detected", False)),
        )


def planar_area(rings: Sequence[FloatArray]) -> float:
    """Area of the first ring minus the others (shoelace, relative to each ring's first point)."""
    total = 0.0
    for k, r in enumerate(rings):
        p = np.asarray(r, dtype=np.float64)[:, :2] - np.asarray(r, dtype=np.float64)[0, :2]
        a = 0.5 * abs(float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])))
        total += a if k == 0 else -a
    return total


def lakes_from_input(lakes: Sequence[Polygon], geodesic: Sequence[bool], crs: pyproj.CRS | None) -> list[Lake]:
    """The :class:`Lake` records of parsed lakes (rings already in the working CRS ``crs``).

    ``geodesic[k]``: lake k came as lon/lat, so its area is computed on the
    ellipsoid from its rings taken back to WGS84 lon/lat.
    """
    out = []
    for lake, geo in zip(lakes, geodesic, strict=True):
        rings = tuple(np.ascontiguousarray(r[:, :2], dtype=np.float64) for r in lake.rings)
        if geo and crs is not None:
            ll = [_crs.transform_xy(r, crs, _crs.WGS84) for r in rings]
            area = _crs.geodesic_area(ll[0]) - sum(_crs.geodesic_area(r) for r in ll[1:])
        else:
            area = planar_area(rings)
        out.append(
            Lake(float(lake.level or 0.0), rings, float(area), bool(geo and crs is not None), lake.where.label())
        )
    return out
