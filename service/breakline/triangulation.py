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

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import InputError, core_errors
from .options import Engine, values
from .validation import index_array, points_array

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

    def __repr__(self) -> str:
        return (
            f"Triangulation({self.vertices.shape[0]} vertices, "
            f"{self.triangles.shape[0]} triangles, "
            f"{self.constrained_edges.shape[0]} constrained edges)"
        )


#: The core's enum for each engine of :class:`~breakline.options.Engine`.
_CORE_ENGINE: dict[Engine, _core.Engine] = {
    Engine.AUTO: _core.Engine.auto,
    Engine.INCREMENTAL: _core.Engine.incremental,
    Engine.CHEW: _core.Engine.chew,
}


def _engine(engine: Engine | str) -> _core.Engine:
    try:
        return _CORE_ENGINE[Engine(engine)]
    except ValueError:
        *first, last = (repr(v) for v in values(Engine))
        raise InputError(f"unknown engine {engine!r} (use {', '.join(first)} or {last})") from None


def triangulate(
    points: npt.ArrayLike,
    segments: npt.ArrayLike | None = None,
    engine: Engine | str = Engine.AUTO,
) -> Triangulation:
    """Constrained Delaunay triangulation of ``points`` with ``segments``.

    Args:
        points: (n, 2) or (n, 3) float64 array; a third column is z, carried
            through untouched (and interpolated at constraint crossings).
        segments: optional (m, 2) integer array of indices into ``points``.
        engine: an :class:`~breakline.options.Engine` or its value:
            ``"auto"`` (default), ``"incremental"`` or ``"chew"``.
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
        InputError: wrong shape or dtype, NaN or infinite coordinates (names
            the point), segment indices out of range or a segment from a point
            to itself (names the segment), or an unknown engine.
    """
    pts = points_array(points, "points")
    segs = index_array(segments, "segments", 2, item="point", below=pts.shape[0], row="segment")
    which = _engine(engine)
    has_z = pts.shape[1] == 3
    xy = pts if not has_z else np.ascontiguousarray(pts[:, :2])
    z = np.ascontiguousarray(pts[:, 2]) if has_z else None
    with core_errors():  # the core checks the coordinates and the segments' ends
        r = _core.triangulate(xy, z, segs, which)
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
        engine=Engine(r["engine"].name).value,
    )
