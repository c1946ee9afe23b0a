"""Which triangles a surface keeps: inside its boundary, not trimmed off the hull by ``max_edge_length``."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._geometry import points_in_rings, unique_edges
from ..io import Polygon
from ..tin import Tin
from ..triangulation import Triangulation

__all__ = ["compact", "inside_boundary", "kept_triangles", "trim_long_edges"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]
Mask = npt.NDArray[np.bool_]


def kept_triangles(
    vertices: FloatArray, tri: Triangulation, boundaries: list[Polygon], max_edge_length: float | None
) -> Mask:
    """(T,) True for the triangles of ``tri`` that the surface keeps."""
    tris = tri.triangles
    keep = np.ones(tris.shape[0], dtype=bool)
    if tris.shape[0] and boundaries:
        keep = inside_boundary(vertices, tri, boundaries)
    if tris.shape[0] and max_edge_length is not None:
        constrained = tri.constrained_edges.astype(np.int64)
        keep = trim_long_edges(tris, tri.neighbors, vertices[:, :2], keep, constrained, max_edge_length)
    return keep


def inside_boundary(vertices: FloatArray, tri: Triangulation, boundaries: list[Polygon]) -> Mask:
    """(T,) True for the triangles inside a boundary (not in its holes).

    Boundary rings are constraints, so each region of triangles between
    constrained edges (:meth:`Tin.regions`) is wholly in or out: one
    centroid decides for the region.
    """
    tris, nbrs = tri.triangles, tri.neighbors
    full = Tin(vertices[:, :2], vertices[:, 2], tris, nbrs)
    region = np.asarray(full.regions(tri.constrained_edges), dtype=np.int64)
    # labels are 0, 1, ... in order of each region's lowest triangle id
    rep = np.flatnonzero(np.diff(np.maximum.accumulate(region), prepend=-1) > 0)
    ids = region[rep]
    centroid = vertices[tris[rep], :2].mean(axis=1)
    inside = np.zeros(rep.size, dtype=bool)
    for bd in boundaries:
        inside |= points_in_rings(centroid, bd.rings)
    lookup = np.zeros(int(ids.max()) + 1, dtype=bool)
    lookup[ids] = inside
    return lookup[region]


def trim_long_edges(
    tris: IntArray,
    nbrs: IntArray,
    xy: FloatArray,
    keep: Mask,
    constrained: npt.NDArray[np.int64],
    limit: float,
) -> Mask:
    """``keep`` without the triangles peeled off the outside, repeatedly,
    whose outer edge is unconstrained and longer than ``limit``."""
    n = np.int64(xy.shape[0])
    ckeys = np.sort(constrained, axis=1)
    ckeys = ckeys[:, 0] * n + ckeys[:, 1]
    keep = keep.copy()
    while True:
        remove = np.zeros_like(keep)
        for i in range(3):
            a, c = tris[:, (i + 1) % 3].astype(np.int64), tris[:, (i + 2) % 3].astype(np.int64)
            nb = nbrs[:, i]
            outer = keep & ((nb < 0) | ~keep[np.maximum(nb, 0)])
            long_ = np.hypot(*(xy[c] - xy[a]).T) > limit
            cand = outer & long_
            if cand.any():
                key = np.minimum(a, c) * n + np.maximum(a, c)
                cand &= ~np.isin(key, ckeys)
            remove |= cand
        if not remove.any():
            return keep
        keep &= ~remove


def compact(tri: Triangulation, keep: Mask, n: int) -> tuple[IntArray, IntArray, IntArray]:
    """The triangles, neighbours (-1 across a removed one) and constrained
    edges of the ``keep`` triangles of ``tri`` (``n`` vertices)."""
    tris, nbrs = tri.triangles, tri.neighbors
    if tris.shape[0] and keep.all():  # nothing removed (no boundary, lake or edge limit cut any): as they are
        return tris, np.asarray(nbrs, dtype=np.int32), np.asarray(tri.constrained_edges, dtype=np.int32)
    new_id = np.cumsum(keep) - 1
    kt = tris[keep]
    kn = nbrs[keep]
    kn = np.where((kn >= 0) & keep[np.maximum(kn, 0)], new_id[np.maximum(kn, 0)], -1).astype(np.int32)
    ce = tri.constrained_edges
    if ce.shape[0] and kt.shape[0]:
        nn = np.int64(n)
        e = unique_edges(kt, kn)
        ce = ce[np.isin(ce[:, 0].astype(np.int64) * nn + ce[:, 1], e[:, 0] * nn + e[:, 1])]
    elif kt.shape[0] == 0:
        ce = np.empty((0, 2), dtype=np.int32)
    return kt, kn, np.asarray(ce, dtype=np.int32)
