"""Constrained Delaunay triangulation: the Python face of the C++ core.

Conventions (shared by every array below):

* Coordinates are float64 in the caller's planar unit (metres for a
  projected CRS); x to the right, y up. No tolerance is applied anywhere:
  points are duplicates only when both coordinates are exactly equal.
* Triangles are counter-clockwise. ``neighbors[t, i]`` is the triangle
  across the edge opposite ``triangles[t, i]``, or -1 on the convex hull.
* Vertex ids ``0..n-1`` are the input points in input order; vertices
  created where constraints cross are appended after them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from . import _core

__all__ = ["Triangulation", "triangulate"]


@dataclass(frozen=True, eq=False)
class Triangulation:
    """The CDT of a set of points and segments (see module docstring).

    Attributes:
        vertices: (N, 2) or (N, 3) float64. The first n rows are the input
            points, then intersection vertices (their z, if any, is the one
            interpolated along the first of the two crossing segments; both
            values are in ``crossing_z``).
        triangles: (T, 3) int32, counter-clockwise vertex ids; only canonical
            vertices appear (never a merged duplicate).
        neighbors: (T, 3) int32, neighbour i is opposite vertex i, -1 on the hull.
        constrained_edges: (E, 2) int32, every output edge lying on an input
            segment, as (a, b) with a < b.
        constrained_edge_segment: (E,) int32, an input segment each
            constrained edge lies on (the first inserted, where they overlap).
        vertex_map: (n,) int32, the vertex each input point became: itself, or
            the lowest-index exact duplicate it was merged into.
        crossing_vertex: (K,) int32, vertex where two input segments cross.
        crossing_segments: (K, 2) int32, the two input segments.
        crossing_z: (K, 2) float64, z at the crossing along each of the two
            segments (linear along each input segment; 0 without z).
        engine: the engine that built it, ``"incremental"`` or ``"chew"``
            (``engine="auto"`` picks one).
    """

    vertices: npt.NDArray[np.float64]
    triangles: npt.NDArray[np.int32]
    neighbors: npt.NDArray[np.int32]
    constrained_edges: npt.NDArray[np.int32]
    constrained_edge_segment: npt.NDArray[np.int32]
    vertex_map: npt.NDArray[np.int32]
    crossing_vertex: npt.NDArray[np.int32]
    crossing_segments: npt.NDArray[np.int32]
    crossing_z: npt.NDArray[np.float64]
    engine: str = "incremental"

    @property
    def num_input_points(self) -> int:
        return int(self.vertex_map.shape[0])

    def __repr__(self) -> str:
        return (
            f"Triangulation({self.vertices.shape[0]} vertices, "
            f"{self.triangles.shape[0]} triangles, "
            f"{self.constrained_edges.shape[0]} constrained edges)"
        )


def _as_points(points: npt.ArrayLike) -> npt.NDArray[np.float64]:
    arr = np.asarray(points)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(f"points must be an (n, 2) or (n, 3) array, got shape {arr.shape}")
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"points must be numeric (float64), got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def _as_segments(segments: npt.ArrayLike | None, n: int) -> npt.NDArray[np.int32]:
    if segments is None:
        return np.empty((0, 2), dtype=np.int32)
    arr = np.asarray(segments)
    if arr.size == 0:
        return np.empty((0, 2), dtype=np.int32)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"segments must be an (m, 2) array of point indices, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        raise ValueError(f"segments must hold integer point indices, got dtype {arr.dtype}")
    # Range-check before narrowing to int32 so a huge index is reported, not
    # wrapped; two reductions first, the row-wise search only to name the
    # culprit (that search was 0.5 ms for 16,000 segments, serial time in
    # front of every call).
    if arr.min() < 0 or arr.max() >= n:
        bad = np.flatnonzero((arr < 0).any(axis=1) | (arr >= n).any(axis=1))
        s = int(bad[0])
        raise ValueError(
            f"segment {s} refers to point {arr[s].tolist()}, outside 0..{n - 1}"
        )
    return np.ascontiguousarray(arr, dtype=np.int32)


def triangulate(
    points: npt.ArrayLike,
    segments: npt.ArrayLike | None = None,
    engine: Literal["auto", "incremental", "chew"] = "auto",
) -> Triangulation:
    """Constrained Delaunay triangulation of ``points`` with ``segments``.

    Args:
        points: (n, 2) or (n, 3) float64 array; a third column is z, carried
            through untouched (and interpolated at constraint crossings).
        segments: optional (m, 2) integer array of indices into ``points``.
        engine: ``"auto"`` (default), ``"incremental"`` or ``"chew"``.
            ``"incremental"``: incremental Delaunay, then constraints by
            flips; fastest on typical terrain, but the flips cost the number
            of Delaunay edges a segment crosses, quadratic for many long
            parallel breaklines over dense points. ``"chew"``: Chew's divide
            and conquer over vertical strips (1989), O(n log n) however the
            segments lie. ``"auto"`` runs ``"incremental"`` until the
            segments have crossed 2 (n + m) Delaunay edges in all (predicted
            before any flip by walking a sample of the segments), then
            starts over with ``"chew"``; ``Triangulation.engine`` says which
            one built the result. All give a CDT of the same graph, the same
            one when no four vertices are cocircular. With crossing segments
            or points on segments, ``"chew"`` first resolves them as
            ``"incremental"`` does.

    Returns:
        A :class:`Triangulation`. Degenerate input is normal input: fewer
        than three distinct points or all points collinear give zero
        triangles; duplicates are merged (see ``vertex_map``); points on a
        segment split it; overlapping segments merge; crossing segments are
        split at a new vertex with correctly rounded coordinates.

    Raises:
        ValueError: wrong shape or dtype, NaN or infinite coordinates (names
            the point), segment indices out of range or a segment from a point
            to itself (names the segment), or an unknown engine.
    """
    pts = _as_points(points)
    segs = _as_segments(segments, pts.shape[0])
    has_z = pts.shape[1] == 3
    xy = pts if not has_z else np.ascontiguousarray(pts[:, :2])
    z = np.ascontiguousarray(pts[:, 2]) if has_z else None
    r = _core.triangulate(xy, z, segs, engine)
    vertices = r["vertices"]
    if has_z:
        vertices = np.column_stack([vertices, r["z"]])
    return Triangulation(
        vertices=vertices,
        triangles=r["triangles"],
        neighbors=r["neighbors"],
        constrained_edges=r["constrained_edges"],
        constrained_edge_segment=r["constrained_edge_segment"],
        vertex_map=r["vertex_map"],
        crossing_vertex=r["crossing_vertex"],
        crossing_segments=r["crossing_segments"],
        crossing_z=r["crossing_z"],
        engine=r["engine"],
    )
