"""Contour lines of a surface as GeoJSON.

Output (:func:`contours`): a GeoJSON FeatureCollection with one
``LineString`` Feature per polyline (not one MultiLineString per level: a
line is the unit that styling, labelling and simplification work on, and
each carries its own ``closed`` flag). Properties:

* ``elevation``: the level (z units);
* ``index``: True on index contours, every ``index_every``-th level
  counted from ``base`` (level ``base + k * interval`` with ``k``
  divisible by ``index_every``); False when ``index_every`` is None;
* ``closed``: the line is a ring (first point repeated at the end);
* ``length``: the line's length: geodesic metres on the WGS84 ellipsoid
  (GeographicLib) when the output CRS is geographic (lon/lat, the default),
  else planar in the output CRS's units (``crs=`` a projected CRS, or a
  surface without a CRS).

Orientation: higher ground on the left of every line, so closed rings
run counter-clockwise around hills and clockwise around hollows.

Methods:

* ``"tin"`` (default): traced exactly on the TIN's facets
  (:meth:`breakline.tin.Tin.contours`): every vertex lies on a TIN edge at
  the level, lines of different levels never cross, breaklines and lake
  shores are honoured exactly. A vertex with z >= level counts as above,
  so flat areas exactly at a level (a lake at its level) add no line.
* ``"raster"``: marching squares (``skimage.measure.find_contours``) on
  :meth:`Surface.grid` (pixel centres; NaN pixels are masked, so lines
  stop at the edge of the data). Smoother looking, about one pixel from
  the TIN lines, but blind to features smaller than a pixel.

Coordinates (:func:`breakline.crs.geojson_output_crs`): WGS84 lon/lat by
default, per RFC 7946 (axis order lon, lat; no ``crs`` member; full float64
precision, not rounded to RFC 7946's "typical" 6 decimals). ``crs`` asks for
another CRS (transformed with pyproj, x, y order): that output is outside
RFC 7946 and carries the GeoJSON 2008 ``crs`` member (as GDAL and
:func:`breakline.io.read_geojson` read it), since an RFC 7946 reader would
otherwise take it for lon/lat. A surface without a CRS cannot be placed on
the globe: its contours keep its planar coordinates, without a ``crs``
member (not RFC 7946 either).

Filled bands (``filled=True``, :func:`contours` with method ``"tin"``):
one Feature per non-empty band between consecutive levels, a ``Polygon``
or, for a band in several pieces, a ``MultiPolygon``, with properties

* ``elevation_min``, ``elevation_max``: the band is the part of the surface
  with ``elevation_min <= z < elevation_max`` (the lowest band starts at
  the surface's minimum z, the highest ends at its maximum and includes it);

computed in C++ (:meth:`breakline.tin.Tin.contour_bands`): each triangle
is clipped into band pieces along the exact level crossings (the same
doubles as the contour lines) and the pieces of a band are dissolved into
polygons with holes. Shells run counter-clockwise, holes clockwise (RFC
7946); a band's polygons and holes meet at most at single points. A flat
area (a lake) lies whole in the band of its level, at a level in the band
above it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from . import crs as _crs
from .atomic import write_bytes_atomic
from .errors import InputError

if TYPE_CHECKING:
    import pyproj

    from .surface_data import SurfaceData
    from .tin import Band

__all__ = ["MAX_LEVELS", "contour_levels", "contours", "segment_count", "write_geojson"]

#: Most levels one call traces (a guard against an interval far too small).
MAX_LEVELS = 100_000

Line = tuple[npt.NDArray[np.float64], bool]


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _tidy(h: float) -> float:
    # base + k * interval carries binary noise (0.30000000000000004);
    # 15 significant digits keep the decimal level the user meant.
    return float(f"{h:.15g}")


def contour_levels(zmin: float, zmax: float, interval: float, base: float = 0.0) -> npt.NDArray[np.float64]:
    """Levels ``base + k * interval`` (k integer) with ``zmin < level <= zmax``.

    A level at ``zmin`` is left out: nothing is below it, so it has no line.

    Raises:
        InputError: interval not > 0, or more than :data:`MAX_LEVELS` levels.
    """
    step = _positive(interval, "interval")
    if not (math.isfinite(base) and math.isfinite(zmin) and math.isfinite(zmax)):
        raise InputError(f"base and the z range must be finite, got {base!r}, {zmin!r}..{zmax!r}")
    q0, q1 = (zmin - base) / step, (zmax - base) / step
    if not (math.isfinite(q0) and math.isfinite(q1)):  # 5e-324, or a base far away: uncountably many
        raise InputError(
            f"interval {interval!r} from base {base!r} gives more levels over z {zmin:g}..{zmax:g} than can be "
            f"counted; at most {MAX_LEVELS}"
        )
    k0, k1 = math.floor(q0), math.floor(q1)
    if k1 - k0 > MAX_LEVELS:
        raise InputError(
            f"interval {interval!r} gives {k1 - k0} levels over z {zmin:g}..{zmax:g}; at most {MAX_LEVELS}"
        )
    lv = np.array([_tidy(base + k * step) for k in range(k0, k1 + 1)], dtype=np.float64)
    return lv[(lv > zmin) & (lv <= zmax)]


def _levels(
    surface: SurfaceData, interval: float | None, base: float, levels: Sequence[float] | npt.ArrayLike | None
) -> tuple[npt.NDArray[np.float64], float | None]:
    """(sorted levels, interval or None) of a :func:`contours` call."""
    if levels is not None:
        lv = np.unique(np.asarray(levels, dtype=np.float64).ravel())
        if not np.isfinite(lv).all():
            raise InputError("levels must be finite numbers")
        return lv, _positive(interval, "interval") if interval is not None else None
    if interval is None:
        raise InputError("give an interval or levels")
    z = surface.tin.z[surface.triangles]
    step = _positive(interval, "interval")
    return contour_levels(float(z.min()), float(z.max()), step, float(base)), step


def _straddled(lo: npt.NDArray[np.float64], hi: npt.NDArray[np.float64], lv: npt.NDArray[np.float64]) -> int:
    """Sum over the cells (min ``lo``, max ``hi``) of the sorted levels ``h`` with ``lo < h <= hi``."""
    per_cell = np.searchsorted(lv, hi, side="right") - np.searchsorted(lv, lo, side="right")
    return int(per_cell.sum(dtype=np.int64))


def segment_count(
    surface: SurfaceData,
    interval: float | None = None,
    base: float = 0.0,
    levels: Sequence[float] | npt.ArrayLike | None = None,
    method: str = "tin",
    *,
    resolution: float | None = None,
    shape: tuple[int, int] | None = None,
) -> int:
    """The contour segments :func:`contours` with these arguments traces, counted before tracing.

    The size of its answer is about proportional to this count (every
    segment adds one vertex to a line; filled bands repeat each contour
    segment in the bands on both its sides), so a caller can refuse an
    answer too large before any of it is made. The count is the cheap part:
    per triangle (or grid cell) the levels within its z range, found by
    binary search over the sorted levels.

    ``"tin"``: a triangle yields exactly one segment at each level ``h``
    with ``min z < h <= max z`` (a vertex at ``z >= h`` counts as above, as
    in :meth:`breakline.tin.Tin.contours`), so the count is exact.
    ``"raster"``: the grid cells (2 x 2 pixel centres, on the grid
    :func:`contours` samples) whose range holds the level; marching squares
    draws one segment in each, two in a saddle cell, so the count is a
    lower bound within a factor 2.

    Raises:
        InputError: as :func:`contours` for the same arguments.
    """
    if method not in ("tin", "raster"):
        raise InputError(f"unknown contour method {method!r}; use 'tin' or 'raster'")
    if surface.triangles.shape[0] == 0:
        raise InputError("the surface has no triangles, so it has no contours")
    lv, _ = _levels(surface, interval, base, levels)
    if lv.size == 0:
        return 0
    if method == "tin":
        z = surface.tin.z[surface.triangles]
        return _straddled(z.min(axis=1), z.max(axis=1), lv)
    img, _ = surface.grid(resolution=resolution, shape=shape)
    corners = np.stack([img[:-1, :-1], img[:-1, 1:], img[1:, :-1], img[1:, 1:]])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    ok = np.isfinite(lo)  # a cell with a NaN corner has no line (find_contours masks it)
    return _straddled(lo[ok], hi[ok], lv)


def _is_index(levels: npt.NDArray[np.float64], interval: float | None, base: float, every: int | None) -> list[bool]:
    if every is None:
        return [False] * levels.size
    if isinstance(every, bool) or int(every) != every or every < 1:
        raise InputError(f"index_every must be an integer >= 1, got {every!r}")
    if interval is None:
        raise InputError("index_every needs the interval the index contours are counted in")
    k = (levels - base) / interval
    kr = np.round(k)
    on_step = np.abs(k - kr) <= 1e-9 * np.maximum(1.0, np.abs(k))
    return [bool(o and int(r) % int(every) == 0) for o, r in zip(on_step, kr, strict=True)]


def _tin_lines(surface: SurfaceData, levels: npt.NDArray[np.float64]) -> list[list[Line]]:
    return [lines for _, lines in surface.tin.contours(levels)]


def _raster_lines(
    surface: SurfaceData,
    levels: npt.NDArray[np.float64],
    resolution: float | None,
    shape: tuple[int, int] | None,
) -> list[list[Line]]:
    from skimage.measure import find_contours

    img, t = surface.grid(resolution=resolution, shape=shape)
    out: list[list[Line]] = []
    for h in levels:
        lines: list[Line] = []
        # NaN pixels are masked by find_contours itself. 'high': higher
        # pixels on the left in (row, col); (row, col) -> (x, y) is a
        # rotation (rows run south, columns east), so also in x, y.
        for rc in find_contours(img, float(h), positive_orientation="high"):
            xy = np.column_stack([t.c + (rc[:, 1] + 0.5) * t.a, t.f + (rc[:, 0] + 0.5) * t.e])
            lines.append((xy, bool(rc.shape[0] > 2 and np.array_equal(rc[0], rc[-1]))))
        out.append(lines)
    return out


def _tin_bands(surface: SurfaceData, levels: npt.NDArray[np.float64]) -> list[Band]:
    return surface.tin.contour_bands(levels)


def _to_output(
    surface: SurfaceData, parts: list[npt.NDArray[np.float64]], out_crs: pyproj.CRS | None
) -> list[npt.NDArray[np.float64]]:
    """``parts`` (coordinate arrays in the surface's CRS) in ``out_crs``: one transformation, split back."""
    if out_crs is None or surface.crs is None or not parts or out_crs == surface.crs:
        return parts
    split = np.cumsum([p.shape[0] for p in parts])[:-1]
    return np.split(_crs.transform_xy(np.concatenate(parts), surface.crs, out_crs), split)


def _band_features(
    surface: SurfaceData, lv: npt.NDArray[np.float64], out_crs: pyproj.CRS | None
) -> list[dict[str, Any]]:
    z = surface.tin.z[surface.triangles]
    zmin, zmax = float(z.min()), float(z.max())
    bands = _tin_bands(surface, lv)
    moved = iter(_to_output(surface, [r for band in bands for poly in band for r in poly], out_crs))
    bands = [[[next(moved) for _ in poly] for poly in band] for band in bands]
    feats = []
    for b, band in enumerate(bands):
        if not band:
            continue
        polys = [[r.tolist() for r in poly] for poly in band]
        geometry = (
            {"type": "Polygon", "coordinates": polys[0]}
            if len(polys) == 1
            else {"type": "MultiPolygon", "coordinates": polys}
        )
        props = {
            "elevation_min": float(lv[b - 1]) if b > 0 else zmin,
            "elevation_max": float(lv[b]) if b < lv.size else zmax,
        }
        feats.append({"type": "Feature", "geometry": geometry, "properties": props})
    return feats


def _geodesic_length(lonlat: npt.NDArray[np.float64]) -> float:
    """Length in metres of a lon/lat polyline on the WGS84 ellipsoid."""
    from geographiclib.geodesic import Geodesic

    g = Geodesic.WGS84
    return float(
        sum(
            g.Inverse(lonlat[k, 1], lonlat[k, 0], lonlat[k + 1, 1], lonlat[k + 1, 0], Geodesic.DISTANCE)["s12"]
            for k in range(lonlat.shape[0] - 1)
        )
    )


def _nondegenerate(line: Line) -> bool:
    xy = line[0]
    return bool(xy.shape[0] >= 2 and (xy != xy[0]).any())


def contours(
    surface: SurfaceData,
    interval: float | None = None,
    base: float = 0.0,
    levels: Sequence[float] | npt.ArrayLike | None = None,
    index_every: int | None = None,
    method: str = "tin",
    crs: _crs.CrsLike | None = None,
    *,
    resolution: float | None = None,
    shape: tuple[int, int] | None = None,
    filled: bool = False,
) -> dict[str, Any]:
    """Contour lines (or filled bands) of ``surface`` as a GeoJSON FeatureCollection.

    See the module docstring for the features' geometry and properties.

    Args:
        surface: the surface.
        interval: spacing of the levels (z units), from ``base``; levels
            within the surface's z range. Exclusive with ``levels``.
        base: the level the interval counts from (default 0).
        levels: explicit levels instead (any order; duplicates dropped).
            ``interval`` may still be given to count index contours.
        index_every: mark every k-th level from ``base`` as ``index``.
        method: ``"tin"`` (exact) or ``"raster"`` (marching squares on a grid).
        crs: CRS of the output coordinates; default WGS84 lon/lat (RFC
            7946) when the surface has a CRS, else its planar coordinates.
            Any other CRS is outside RFC 7946 and adds the ``crs`` member.
        resolution, shape: the grid of ``method="raster"`` (see
            :mod:`breakline.rasters`; default about 1000 px on the long side).
        filled: polygons of the bands between consecutive levels instead
            of lines (``method="tin"`` only; ``index_every`` does not apply).

    Features are ordered by level (ascending), then as traced.

    Raises:
        InputError: the surface has no triangles; bad interval / levels /
            index_every / method; ``crs`` for a surface without one
            (:class:`~breakline.errors.NoCrsError`).
    """
    if method not in ("tin", "raster"):
        raise InputError(f"unknown contour method {method!r}; use 'tin' or 'raster'")
    if method == "tin" and (resolution is not None or shape is not None):
        raise InputError("resolution and shape apply to method='raster' only")
    if filled and method != "tin":
        raise InputError("filled bands are computed on the TIN only; use method='tin'")
    if filled and index_every is not None:
        raise InputError("index_every applies to contour lines, not to filled bands")
    if surface.triangles.shape[0] == 0:
        raise InputError("the surface has no triangles, so it has no contours")
    base = float(base)
    lv, step = _levels(surface, interval, base, levels)
    out_crs = _crs.geojson_output_crs(surface.crs, crs)
    fc: dict[str, Any] = {"type": "FeatureCollection"}
    member = _crs.geojson_crs_member(out_crs)
    if member is not None:
        fc["crs"] = member
    if filled:
        fc["features"] = _band_features(surface, lv, out_crs)
        return fc
    index = _is_index(lv, step, base, index_every)
    if lv.size == 0:
        traced: list[list[Line]] = []
    elif method == "tin":
        traced = _tin_lines(surface, lv)
    else:
        traced = _raster_lines(surface, lv, resolution=resolution, shape=shape)

    kept = [(i, ln) for i, lines in enumerate(traced) for ln in lines if _nondegenerate(ln)]
    coords = _to_output(surface, [ln[0] for _, ln in kept], out_crs)
    geographic = out_crs is not None and _crs.is_geographic(out_crs)
    fc["features"] = [
        {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": xy.tolist()},
            "properties": {
                "elevation": float(lv[i]),
                "index": index[i],
                "closed": closed,
                "length": _geodesic_length(xy) if geographic else float(np.hypot(*np.diff(xy, axis=0).T).sum()),
            },
        }
        for (i, (_, closed)), xy in zip(kept, coords, strict=True)
    ]
    return fc


def write_geojson(obj: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """Write a GeoJSON object (dict) to ``path`` with orjson (fast for big collections).

    Written to a temporary file beside ``path`` and renamed, so readers never
    see a partial file. numpy scalars and arrays are serialised as numbers.
    """
    import orjson

    write_bytes_atomic(path, orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY))
