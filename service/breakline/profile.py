"""Height profiles along a polyline over a surface.

The profile samples the surface at the line's vertices, every ``spacing``
along each segment, and at every point where the line crosses a TIN edge.
Between two consecutive profile points the line stays inside one triangle,
so the surface is exactly linear there: drawing the profile as a polyline
reproduces the TIN along the line (kinks included), whatever the spacing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from . import crs as _crs
from .errors import InputError, NoCrsError
from .validation import finite, xy_array

if TYPE_CHECKING:
    from .surface_data import SurfaceData

__all__ = ["profile", "sample_count"]

FloatArray = npt.NDArray[np.float64]


def _edge_crossings(a: FloatArray, b: FloatArray, edges_p: FloatArray, edges_q: FloatArray) -> FloatArray:
    """Parameters t in (0, 1) along a->b where it crosses the edges p-q."""
    d = b - a
    e = edges_q - edges_p
    w = edges_p - a
    den = d[0] * e[:, 1] - d[1] * e[:, 0]
    ok = den != 0
    t = np.full(den.shape, np.nan)
    u = np.full(den.shape, np.nan)
    t[ok] = (w[ok, 0] * e[ok, 1] - w[ok, 1] * e[ok, 0]) / den[ok]
    u[ok] = (w[ok, 0] * d[1] - w[ok, 1] * d[0]) / den[ok]
    hit = ok & (t > 0) & (t < 1) & (u >= 0) & (u <= 1)
    crossings: FloatArray = t[hit]
    return crossings


def _working_line(surface: SurfaceData, line: npt.ArrayLike, crs: _crs.CrsLike | None) -> FloatArray:
    """The checked (k, 2) vertices of ``line``, in the surface's working CRS."""
    pts = finite(xy_array(line, "profile line", min_rows=2, rows="k"), "profile line")
    if crs is not None and surface.crs is None:
        raise NoCrsError()
    return pts if crs is None or surface.crs is None else _crs.transform_xy(pts, crs, surface.crs)


def _check_spacing(spacing: float | None) -> None:
    if spacing is not None and not (np.isfinite(spacing) and spacing > 0):
        raise InputError(f"profile spacing must be a positive number, got {spacing!r}")


def sample_count(
    surface: SurfaceData, line: npt.ArrayLike, spacing: float | None = None, crs: _crs.CrsLike | None = None
) -> int:
    """The points :func:`profile` samples at the vertices and every ``spacing``, counted before sampling.

    Its answer holds these plus one point per TIN edge the line crosses.
    Counted from the segments' lengths in the working CRS, so a caller can
    refuse a spacing far too small for the line before any array is made.

    Raises:
        InputError: as :func:`profile` for the same line, spacing and crs.
    """
    work = _working_line(surface, line, crs)
    _check_spacing(spacing)
    count = float(work.shape[0])
    if spacing is not None:
        lengths = np.hypot(*np.diff(work, axis=0).T)
        # np.arange(spacing, length, spacing) has ceil(length / spacing) - 1 points (none when length <= spacing);
        # a subnormal spacing overflows to inf, clamped below
        with np.errstate(over="ignore"):
            count += float(np.maximum(np.ceil(lengths / spacing) - 1.0, 0.0).sum())
    return int(min(count, float(2**62)))


def profile(
    surface: SurfaceData,
    line: npt.ArrayLike,
    spacing: float | None = None,
    crs: _crs.CrsLike | None = None,
    method: str = "linear",
) -> dict[str, FloatArray]:
    """Distance along ``line``, x, y and z of the surface (see module docstring).

    Args:
        line: (k, 2) vertices of the polyline.
        spacing: extra samples every ``spacing`` along each segment, in the
            surface's working units (metres for a projected CRS); None: only
            vertices and TIN edge crossings.
        crs: the CRS of ``line`` and of the returned x, y; default the
            surface's working CRS. For a geographic CRS (lon/lat) the
            distances are geodesic on the ellipsoid (GeographicLib).
        method: ``"linear"`` or ``"natural_neighbor"`` (see Surface.elevations).

    Returns:
        ``{"distance", "x", "y", "z"}`` numpy arrays of equal length; z is NaN
        where the line is outside the surface.

    Raises:
        InputError: fewer than two vertices, a non-finite coordinate (named
            by index), or a spacing that is not a positive number.
    """
    work = _working_line(surface, line, crs)
    _check_spacing(spacing)
    own = surface.crs
    tris = surface.triangles
    vxy = np.ascontiguousarray(surface.vertices[:, :2])
    corner = vxy[tris] if tris.shape[0] else np.empty((0, 3, 2))
    tmin, tmax = corner.min(axis=1), corner.max(axis=1)

    pieces: list[FloatArray] = []
    for i in range(work.shape[0] - 1):
        a, b = work[i], work[i + 1]
        length = float(np.hypot(*(b - a)))
        ts = [np.zeros(1)]
        if length > 0:
            if spacing is not None:
                ts.append(np.arange(spacing, length, spacing) / length)
            # Only triangles whose box meets the segment's box can be crossed.
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            near = np.flatnonzero(((tmin <= hi) & (tmax >= lo)).all(axis=1))
            if near.size:
                e = np.sort(tris[near][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
                e = np.unique(e, axis=0)
                ts.append(_edge_crossings(a, b, vxy[e[:, 0]], vxy[e[:, 1]]))
        t = np.unique(np.concatenate(ts))
        pieces.append(a + t[:, None] * (b - a))
    pieces.append(work[-1:])
    xy = np.concatenate(pieces)
    z = surface.elevations(xy, method=method)

    out_xy = xy if crs is None or own is None else _crs.transform_xy(xy, own, crs)
    if crs is not None and _crs.is_geographic(_crs.as_crs(crs)):
        from geographiclib.geodesic import Geodesic

        g = Geodesic.WGS84
        steps = [
            g.Inverse(out_xy[k, 1], out_xy[k, 0], out_xy[k + 1, 1], out_xy[k + 1, 0])["s12"]
            for k in range(out_xy.shape[0] - 1)
        ]
    else:
        steps = np.hypot(*np.diff(xy, axis=0).T)
    distance = np.concatenate([[0.0], np.cumsum(steps)])
    return {"distance": distance, "x": out_xy[:, 0].copy(), "y": out_xy[:, 1].copy(), "z": z}
