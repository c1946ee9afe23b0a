"""The numpy reader: survey points, breaklines, lakes and a boundary as arrays -> :class:`SurfaceInput`."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import cast

import numpy as np
import numpy.typing as npt

from .. import crs as _crs
from ..errors import InputError
from ..options import Role
from .model import FloatArray, PointSet, Polygon, SurfaceInput, Where
from .shapes import make_line, make_polygon, positions

__all__ = ["ArrayLake", "from_arrays"]

ArrayLake = Mapping[str, object] | Sequence[object]
"""A lake: a ``(ring, level)`` pair, or a dict with ``rings`` (or ``ring`` and ``holes``) and ``level``."""

_LAKE_KEYS = {"ring", "rings", "holes", "level", "elevation"}


def from_arrays(
    xyz: npt.ArrayLike,
    breaklines: Sequence[npt.ArrayLike] | None = None,
    lakes: Sequence[ArrayLake] | None = None,
    boundary: Sequence[npt.ArrayLike] | npt.ArrayLike | None = None,
    crs: _crs.CrsLike | None = None,
) -> SurfaceInput:
    """Build a :class:`SurfaceInput` from numpy arrays (see ``Surface.from_points``)."""
    pts = _survey(xyz)
    out = SurfaceInput(
        points=PointSet.from_source(pts, np.arange(pts.shape[0], dtype=np.int64), None, "array"),
        crs=_crs.as_crs(crs) if crs is not None else None,
    )
    for i, bl in enumerate(breaklines or []):
        w = Where(Role.BREAKLINE.value, None, i, "breaklines")
        out.breaklines.append(make_line(positions(np.asarray(bl), w), w))
    for i, lake in enumerate(lakes or []):
        out.lakes.append(_lake(lake, Where(Role.LAKE.value, None, i, "lakes")))
    if boundary is not None:
        w = Where(Role.BOUNDARY.value, None, None, "boundary")
        out.boundaries.append(make_polygon(_ring_list(boundary), w, None, closed_required=False))
    return out


def _survey(xyz: npt.ArrayLike) -> FloatArray:
    """The survey points as a checked, contiguous (n, 3) float64 array."""
    pts = np.asarray(xyz)
    if pts.size == 0:
        pts = np.empty((0, 3))
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.dtype.kind not in "fiu":
        raise InputError(f"points must be a numeric (n, 3) array of x, y, z, got shape {pts.shape} dtype {pts.dtype}")
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(pts).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"points[{i}] {tuple(pts[i].tolist())}: coordinate is NaN or infinite")
    return pts


def _lake(lake: ArrayLake, where: Where) -> Polygon:
    """One lake, from a ``(ring, level)`` pair or a dict (rings may be open or closed)."""
    if isinstance(lake, Mapping):
        unknown = set(lake) - _LAKE_KEYS
        if unknown:
            raise InputError(f"{where.label()}: unknown key(s) {sorted(unknown)} (use rings, holes, level)")
        rings = _ring_list(lake["ring"]) if "ring" in lake else _ring_list(lake.get("rings", []))
        rings += list(cast(Iterable[object], lake.get("holes", [])))
        level = lake.get("level", lake.get("elevation"))
    elif isinstance(lake, (tuple, list)) and len(lake) == 2:
        rings, level = _ring_list(lake[0]), lake[1]
    else:
        raise InputError(f"{where.label()}: a lake is a (ring, level) pair or a dict with rings, holes, level")
    return make_polygon(rings, where, level, closed_required=False)


def _ring_list(obj: object) -> list[object]:
    """A single (k, 2|3) ring array, or a list of them."""
    if isinstance(obj, np.ndarray):
        return [obj] if obj.ndim == 2 else list(obj)
    try:
        if np.asarray(obj, dtype=np.float64).ndim == 2:
            return [obj]
    except (ValueError, TypeError):
        pass
    return list(cast(Iterable[object], obj))
