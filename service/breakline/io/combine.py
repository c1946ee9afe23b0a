"""Combining inputs: the lon/lat sanity check, projection to the working CRS, and concatenation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from .. import crs as _crs
from ..errors import InputError
from .model import FloatArray, IndexArray, PointSet, SurfaceInput

if TYPE_CHECKING:
    import pyproj

__all__ = ["check_lonlat", "merge", "to_crs"]

_LONLAT_HINT = (
    "coordinates in a geographic CRS (GeoJSON default: WGS84 lon/lat, RFC 7946) "
    "must be lon, lat in degrees; pass crs= for projected data"
)


def check_lonlat(inp: SurfaceInput) -> None:
    """Geographic input must look like lon/lat (catches projected data without a CRS)."""
    j = _first_outside_lonlat(inp.points.xyz[:, :2]) if len(inp.points) else None
    if j is not None:
        raise InputError(f"{inp.points.label(j)}: {_LONLAT_HINT}")
    for ln in inp.breaklines:
        j = _first_outside_lonlat(ln.xy)
        if j is not None:
            raise InputError(f"{ln.where.label(int(ln.coordinate[j]), ln.xy[j].tolist())}: {_LONLAT_HINT}")
    for poly in inp.lakes + inp.boundaries:
        for r, ring in enumerate(poly.rings):
            j = _first_outside_lonlat(ring)
            if j is not None:
                w = poly.ring_where(r)
                raise InputError(f"{w.label(int(poly.ring_coordinate[r][j]), ring[j].tolist())}: {_LONLAT_HINT}")


def _first_outside_lonlat(xy: FloatArray) -> int | None:
    """Index of the first xy with |lon| > 360 or |lat| > 90 degrees, None if there is none."""
    m = (np.abs(xy[:, 0]) > 360.0) | (np.abs(xy[:, 1]) > 90.0)
    return int(np.argmax(m)) if m.any() else None


def to_crs(inp: SurfaceInput, dst: pyproj.CRS | None) -> SurfaceInput:
    """Project every coordinate of ``inp`` to ``dst`` (z unchanged).

    Input without a CRS (None) is taken to be in ``dst`` already.
    """
    if inp.crs is not None and _crs.is_geographic(inp.crs):
        check_lonlat(inp)
    src = inp.crs
    if dst is None or src is None or src == dst:
        return replace(inp, crs=dst if dst is not None else src)

    def tr(a: FloatArray) -> FloatArray:
        return _crs.transform_xy(a, src, dst)

    pts = inp.points
    new_pts = PointSet(tr(pts.xyz), pts.source, pts.feature, pts.coordinate, pts.sources)
    lines = [replace(ln, xy=tr(ln.xy)) for ln in inp.breaklines]
    lakes = [replace(p, rings=[tr(r) for r in p.rings]) for p in inp.lakes]
    bnds = [replace(p, rings=[tr(r) for r in p.rings]) for p in inp.boundaries]
    return SurfaceInput(new_pts, lines, lakes, bnds, dst, list(inp.warnings))


def merge(inputs: Sequence[SurfaceInput]) -> SurfaceInput:
    """Concatenate inputs (already in one CRS, see :func:`to_crs`)."""
    out = SurfaceInput(crs=next((i.crs for i in inputs if i.crs is not None), None))
    for inp in inputs:
        out.breaklines += inp.breaklines
        out.lakes += inp.lakes
        out.boundaries += inp.boundaries
        out.warnings += inp.warnings
    if inputs:
        out.points = _merge_points([i.points for i in inputs])
    return out


def _merge_points(sets: Sequence[PointSet]) -> PointSet:
    """One :class:`PointSet` of all points, each source index shifted past the earlier sets' sources."""
    src: list[IndexArray] = []
    sources: list[tuple[str | None, str]] = []
    for p in sets:
        src.append(p.source + len(sources))
        sources += p.sources
    return PointSet(
        np.concatenate([p.xyz for p in sets]),
        np.concatenate(src),
        np.concatenate([p.feature for p in sets]),
        np.concatenate([p.coordinate for p in sets]),
        sources,
    )
