"""Geometry from positions, shared by the readers: checked positions, breaklines, rings, polygons.

Each function checks one shape rule and raises an :class:`~breakline.InputError`
naming the offending :class:`~breakline.io.model.Where` and coordinate.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..options import Role
from .model import FloatArray, IndexArray, Line, Polygon, Where, shown

__all__ = ["drop_repeats", "lake_level", "make_line", "make_polygon", "make_ring", "positions"]


def positions(coords: object, where: Where) -> FloatArray:
    """(k, 2|3) float64 from a nested list/array of positions, strictly checked."""
    if not isinstance(coords, (list, tuple, np.ndarray)):
        raise InputError(f"{where.label()}: coordinates must be an array of positions, got {type(coords).__name__}")
    arr = _numeric_table(coords)
    if arr is None:
        _check_each_position(coords, where)
        if len(coords) == 0:
            return np.empty((0, 2))
        arr = np.asarray([list(p)[:3] for p in coords], dtype=np.float64)
    arr = np.ascontiguousarray(arr[:, :3], dtype=np.float64)
    _check_finite(arr, where)
    return arr


def _numeric_table(coords: Sequence[object] | npt.NDArray[np.generic]) -> npt.NDArray[np.generic] | None:
    """``coords`` as one numeric (k, >=2) array, or None when it is not one (ragged, mixed, ...)."""
    try:
        arr = np.asarray(coords)
    except (ValueError, TypeError):
        return None
    if not (arr.ndim == 2 and arr.dtype.kind in "fiu" and arr.shape[1] >= 2):
        return None
    # numpy makes true/false among numbers 1.0/0.0: a position of parsed JSON must hold numbers only
    if isinstance(coords, list) and bool in set(map(type, itertools.chain.from_iterable(coords))):
        return None
    return arr


def _check_each_position(coords: Sequence[object] | npt.NDArray[np.generic], where: Where) -> None:
    """Raise at the first position that is not 2 or 3 numbers, or whose dimension differs from the first's."""
    dims = None
    for j, pos in enumerate(coords):
        if (
            not isinstance(pos, (list, tuple, np.ndarray))
            or len(pos) < 2
            or not all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in pos)
        ):
            raise InputError(f"{where.label(j)}: a position must be 2 or 3 numbers, got {shown(pos)}")
        d = min(len(pos), 3)
        if dims is None:
            dims = d
        elif d != dims:
            raise InputError(
                f"{where.label(j)}: mixes 2D and 3D positions (this one has {d} numbers, the first has {dims})"
            )


def _check_finite(arr: FloatArray, where: Where) -> None:
    """Raise at the first position with a NaN or infinite number."""
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if bad.size:
        j = int(bad[0])
        raise InputError(f"{where.label(j, arr[j].tolist())}: coordinate is NaN or infinite")


def drop_repeats(pos: FloatArray) -> IndexArray:
    """Indices of positions kept when consecutive exact xy repeats are dropped."""
    if pos.shape[0] == 0:
        return np.empty(0, dtype=np.int64)
    same = np.all(pos[1:, :2] == pos[:-1, :2], axis=1)
    return np.concatenate([[0], np.flatnonzero(~same) + 1]).astype(np.int64)


def make_line(pos: FloatArray, where: Where) -> Line:
    """A breakline from (k, 2|3) positions: 3D keeps its z, 2D is to be draped."""
    if pos.shape[0] < 2:
        raise InputError(f"{where.label()}: a breakline needs at least 2 positions, got {pos.shape[0]}")
    keep = drop_repeats(pos)
    if keep.size < 2:
        raise InputError(
            f"{where.label(0, pos[0].tolist())}: breakline has no length (all positions are the same point)"
        )
    p = pos[keep]
    z = np.ascontiguousarray(p[:, 2]) if p.shape[1] == 3 else None
    return Line(np.ascontiguousarray(p[:, :2]), z, where, keep)


def make_ring(pos: FloatArray, where: Where, *, closed_required: bool) -> tuple[FloatArray, IndexArray]:
    """Open (k, 2|3) ring and the original coordinate index of each vertex.

    ``closed_required``: GeoJSON linear rings must repeat their first
    position last (RFC 7946 3.1.6); array rings may be open or closed.
    """
    n = pos.shape[0]
    closed = n >= 2 and np.array_equal(pos[0, :2], pos[-1, :2])
    if closed_required:
        if n < 4:
            raise InputError(f"{where.label()}: a linear ring needs at least 4 positions (closed), got {n}")
        if not closed:
            raise InputError(
                f"{where.label(n - 1, pos[-1].tolist())}: ring is not closed "
                f"(last position differs from the first {tuple(pos[0].tolist())})"
            )
    if closed:
        pos = pos[:-1]
    keep = drop_repeats(pos)
    if keep.size < 3:
        raise InputError(f"{where.label()}: ring has fewer than 3 distinct positions")
    return pos[keep], keep


def lake_level(value: object, rings: Sequence[FloatArray], where: Where) -> float:
    """A lake's water level: ``value`` if given, else the (constant) z of its outer ring."""
    if value is not None:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{where.label()}: lake elevation must be a finite number, got {shown(value)}")
        return float(value)
    outer = rings[0]
    if outer.shape[1] < 3:
        raise InputError(f"{where.label()}: lake has no elevation (give properties.elevation or z on its ring)")
    lo, hi = float(outer[:, 2].min()), float(outer[:, 2].max())
    if lo != hi:
        j = int(np.argmax(outer[:, 2] != outer[0, 2]))
        raise InputError(
            f"{replace(where, ring=0).label(j, outer[j].tolist())}: lake ring z varies "
            f"({lo:.10g} to {hi:.10g}); give properties.elevation"
        )
    return lo


def make_polygon(rings: object, where: Where, level: object, *, closed_required: bool) -> Polygon:
    """A lake or boundary from its rings (outer first); ``level`` is used for lakes only."""
    if not isinstance(rings, (list, tuple)) or len(rings) == 0:
        raise InputError(f"{where.label()}: a polygon needs at least one ring")
    out: list[FloatArray] = []
    idx: list[IndexArray] = []
    for r, coords in enumerate(rings):
        w = replace(where, ring=r)
        ring, keep = make_ring(positions(coords, w), w, closed_required=closed_required)
        out.append(ring)
        idx.append(keep)
    lev = lake_level(level, out, where) if where.role == Role.LAKE else None
    return Polygon([np.ascontiguousarray(r[:, :2]) for r in out], where, idx, lev)
