"""Small vectorised planar geometry helpers (numpy only, float64, no tolerance).

Rings are open (k, 2+) arrays: the closing vertex is not repeated. These are
used to classify and diagnose, never to decide the topology of the
triangulation (that is the exact core's job), so plain floating point is
enough here.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

# Entries of a (points x edges) work array per chunk: bounds memory (~32 MB).
_CHUNK = 4_000_000


def ring_edges(rings: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """The edges of open rings as two (k, 2) arrays of start and end points."""
    if not rings:
        empty = np.empty((0, 2))
        return empty, empty
    a = np.concatenate([r[:, :2] for r in rings])
    b = np.concatenate([np.roll(r[:, :2], -1, axis=0) for r in rings])
    return a, b


def points_in_rings(xy: FloatArray, rings: Sequence[FloatArray]) -> npt.NDArray[np.bool_]:
    """Even-odd point-in-polygon test of (m, 2) points against a set of rings.

    With the outer ring and its holes this is "inside the polygon"; points
    exactly on an edge may land on either side.
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    inside = np.zeros(xy.shape[0], dtype=bool)
    a, b = ring_edges(rings)
    if a.shape[0] == 0 or xy.shape[0] == 0:
        return inside
    lo, hi = a.min(axis=0), a.max(axis=0)
    cand = np.flatnonzero(np.all((xy >= lo) & (xy <= hi), axis=1))
    step = max(1, _CHUNK // a.shape[0])
    x1, y1, x2, y2 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    for s in range(0, cand.size, step):
        idx = cand[s : s + step]
        px = xy[idx, 0:1]
        py = xy[idx, 1:2]
        straddle = (y1 > py) != (y2 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
        cross = straddle & (px < xint)
        inside[idx] = (np.count_nonzero(cross, axis=1) % 2) == 1
    return inside


def point_segment_distance(xy: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance from each of (m, 2) points to the nearest of segments a-b ((k, 2) each)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = np.full(xy.shape[0], np.inf)
    if a.shape[0] == 0:
        return out
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    dd = np.where(dd == 0.0, 1.0, dd)
    step = max(1, _CHUNK // a.shape[0])
    for s in range(0, xy.shape[0], step):
        p = xy[s : s + step, None, :]
        t = np.clip(np.einsum("mkj,kj->mk", p - a, d) / dd, 0.0, 1.0)
        q = a + t[..., None] * d
        out[s : s + step] = np.sqrt(((p - q) ** 2).sum(axis=2)).min(axis=1)
    return out


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segment_intersections(
    p: FloatArray, q: FloatArray, a: FloatArray, b: FloatArray
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], FloatArray, FloatArray]:
    """All intersections of segments p-q ((m, 2)) with segments a-b ((k, 2)).

    Returns ``(i, j, t, s)``: segment ``p[i]q[i]`` meets ``a[j]b[j]`` at
    ``p + t (q - p) == a + s (b - a)`` with ``0 <= t, s <= 1``. Parallel pairs
    (including collinear overlaps) are not reported.
    """
    ii: list[npt.NDArray[np.intp]] = []
    jj: list[npt.NDArray[np.intp]] = []
    tt: list[FloatArray] = []
    ss: list[FloatArray] = []
    if p.shape[0] and a.shape[0]:
        alo, ahi = np.minimum(a, b), np.maximum(a, b)
        step = max(1, _CHUNK // a.shape[0])
        for s0 in range(0, p.shape[0], step):
            pp, qq = p[s0 : s0 + step, None, :], q[s0 : s0 + step, None, :]
            plo, phi = np.minimum(pp, qq), np.maximum(pp, qq)
            boxes = np.all((plo <= ahi) & (phi >= alo), axis=2)
            i, j = np.nonzero(boxes)
            if i.size == 0:
                continue
            d = (qq[:, 0, :])[i] - (pp[:, 0, :])[i]
            e = b[j] - a[j]
            w = a[j] - (pp[:, 0, :])[i]
            den = _cross(d, e)
            ok = den != 0.0
            with np.errstate(divide="ignore", invalid="ignore"):
                t = _cross(w, e) / den
                s = _cross(w, d) / den
            ok &= (t >= 0.0) & (t <= 1.0) & (s >= 0.0) & (s <= 1.0)
            ii.append(i[ok] + s0)
            jj.append(j[ok])
            tt.append(t[ok])
            ss.append(s[ok])
    if not ii:
        e_i = np.empty(0, dtype=np.intp)
        return e_i, e_i.copy(), np.empty(0), np.empty(0)
    return np.concatenate(ii), np.concatenate(jj), np.concatenate(tt), np.concatenate(ss)


def unique_edges(
    triangles: npt.NDArray[np.integer], neighbors: npt.NDArray[np.integer] | None = None
) -> npt.NDArray[np.int64]:
    """The (E, 2) undirected edges (a < b) of a triangle array.

    With ``neighbors`` (neighbour i opposite vertex i, -1 outside) this is
    O(T) without sorting: each edge is taken from the lower-numbered side.
    """
    t = np.asarray(triangles, dtype=np.int64)
    if t.shape[0] == 0:
        return np.empty((0, 2), dtype=np.int64)
    if neighbors is not None:
        nb = np.asarray(neighbors, dtype=np.int64)
        own = np.arange(t.shape[0])
        parts = []
        for i in range(3):
            sel = (nb[:, i] < 0) | (nb[:, i] > own)
            parts.append(t[sel][:, [(i + 1) % 3, (i + 2) % 3]])
        e = np.concatenate(parts)
        e.sort(axis=1)
        return e
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    e.sort(axis=1)
    n = np.int64(t.max()) + 1
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.column_stack([key // n, key % n])
