"""Exact checks of lake and boundary rings: simple rings, holes inside their ring, a boundary holding data.

Each decision is made with exact orientation signs: a floating-point
determinant is trusted only when its magnitude exceeds Shewchuk's error
bound for it (and nothing overflowed or went subnormal); every other
sign is recomputed with :class:`fractions.Fraction` from the float
coordinates, which are exact rationals. So a ring is refused only when
it really self-intersects, and always when it does.
"""

from __future__ import annotations

from collections.abc import Iterator
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..io import Polygon

__all__ = ["check_boundaries_hold_points", "check_rings", "orient2d", "point_in_ring"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int8]
IndexArray = npt.NDArray[np.intp]

# Shewchuk's ccwerrboundA, (3 + 16 eps) eps, for a determinant of two products.
_ERRBOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53
# Below this the products may have lost bits to underflow: decided exactly.
_TINY = 2.0**-960
# Entries of a (edges x edges) box work array per chunk.
_CHUNK = 2_000_000


def _exact_orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> int:
    fa, fb, fc = (Fraction(ax), Fraction(ay)), (Fraction(bx), Fraction(by)), (Fraction(cx), Fraction(cy))
    d = (fb[0] - fa[0]) * (fc[1] - fa[1]) - (fb[1] - fa[1]) * (fc[0] - fa[0])
    return (d > 0) - (d < 0)


def orient2d(a: FloatArray, b: FloatArray, c: FloatArray) -> IntArray:
    """Exact sign (+1 left turn, -1 right turn, 0 collinear) of each triple of (n, 2) points a, b, c."""
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        left = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
        right = (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        det = left - right
        bound = _ERRBOUND * (np.abs(left) + np.abs(right))
    sure = np.isfinite(det) & np.isfinite(bound) & (np.abs(det) > bound) & (np.abs(det) > _TINY)
    out = np.sign(np.where(sure, det, 0.0)).astype(np.int8)
    for i in np.flatnonzero(~sure):
        out[i] = _exact_orient(*a[i, :2].tolist(), *b[i, :2].tolist(), *c[i, :2].tolist())
    return out


def _sweep_pairs(a: FloatArray, b: FloatArray) -> Iterator[tuple[IndexArray, IndexArray]]:
    """Index pairs (i, j), i != j, of segments a[i]b[i], a[j]b[j] whose boxes meet (float comparisons: exact).

    A sweep over x: with the segments sorted by their left end, those whose
    x-range meets segment i's and that come after it are a contiguous run,
    so the work is the number of x-overlapping pairs (about linear for a
    shoreline), not all k^2 pairs. Pairs come in chunks of at most _CHUNK.
    """
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(lo[:, 0], kind="stable")
    xs = lo[order, 0]
    end = np.searchsorted(xs, hi[order, 0], side="right")
    counts = np.maximum(end - np.arange(order.size) - 1, 0)
    first = 0
    while first < order.size:
        run = np.cumsum(counts[first:])
        last = first + max(1, int(np.searchsorted(run, _CHUNK, side="right")))
        c = counts[first:last]
        total = int(c.sum())
        if total:
            i = np.repeat(np.arange(first, last), c)
            start = np.repeat(np.cumsum(c) - c, c)
            j = i + 1 + (np.arange(total) - start)
            oi, oj = order[i], order[j]
            meet = (lo[oj, 1] <= hi[oi, 1]) & (hi[oj, 1] >= lo[oi, 1])
            yield oi[meet], oj[meet]
        first = last


def _open_ring_edges(ring: FloatArray) -> tuple[FloatArray, FloatArray]:
    return ring[:, :2], np.roll(ring[:, :2], -1, axis=0)


def self_contact(ring: FloatArray) -> tuple[int, int] | None:
    """Two edges of an open ring that meet other than at their shared vertex (edge ``k`` runs from vertex
    ``k`` to ``k + 1``), or an edge doubling back on the previous one; None for a simple ring."""
    a, b = _open_ring_edges(ring)
    k = a.shape[0]
    # Spikes: consecutive edges collinear and pointing back.
    prev = np.roll(np.arange(k), 1)
    turn = orient2d(a[prev], a, b)
    back = (turn == 0) & (np.einsum("ij,ij->i", a[prev] - a, b - a) > 0)
    if back.any():
        e = int(np.argmax(back))
        return int(prev[e]), e
    for i, j in _sweep_pairs(a, b):
        gap = (j - i) % k
        far = (gap != 1) & (gap != k - 1)
        i, j = i[far], j[far]
        if i.size == 0:
            continue
        o1, o2 = orient2d(a[i], b[i], a[j]), orient2d(a[i], b[i], b[j])
        o3, o4 = orient2d(a[j], b[j], a[i]), orient2d(a[j], b[j], b[i])
        # Boxes meet, so collinear pairs (all four signs 0) overlap.
        hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
        if hit.any():
            h = int(np.argmax(hit))
            return int(i[h]), int(j[h])
    return None


def _proper_crossing(r1: FloatArray, r2: FloatArray) -> tuple[int, int] | None:
    """An edge of ring r1 and one of r2 that cross at a point interior to both; None if none do."""
    a1, b1 = _open_ring_edges(r1)
    a2, b2 = _open_ring_edges(r2)
    n1 = a1.shape[0]
    for p, q in _sweep_pairs(np.concatenate([a1, a2]), np.concatenate([b1, b2])):
        # pairs of one edge of each ring, as (edge of r1, edge of r2)
        mixed = (p < n1) != (q < n1)
        p, q = p[mixed], q[mixed]
        i, j = np.where(p < n1, p, q), np.where(p < n1, q, p) - n1
        if i.size == 0:
            continue
        o1, o2 = orient2d(a1[i], b1[i], a2[j]), orient2d(a1[i], b1[i], b2[j])
        o3, o4 = orient2d(a2[j], b2[j], a1[i]), orient2d(a2[j], b2[j], b1[i])
        hit = (o1 * o2 < 0) & (o3 * o4 < 0)
        if hit.any():
            h = int(np.argmax(hit))
            return int(i[h]), int(j[h])
    return None


def point_in_ring(xy: FloatArray, ring: FloatArray) -> IntArray:
    """Exact location of (m, 2) points against an open ring: 1 inside, 0 on it, -1 outside."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    a, b = _open_ring_edges(ring)
    inside = np.zeros(xy.shape[0], dtype=bool)
    on = np.zeros(xy.shape[0], dtype=bool)
    step = max(1, _CHUNK // max(1, a.shape[0]))
    for s in range(0, xy.shape[0], step):
        p = xy[s : s + step]
        m = p.shape[0]
        # Half-open straddle rule: an edge counts when exactly one end is above the point's y.
        pi, ei = np.nonzero((a[None, :, 1] > p[:, None, 1]) != (b[None, :, 1] > p[:, None, 1]))
        side = orient2d(a[ei], b[ei], p[pi])
        upward = b[ei, 1] > a[ei, 1]
        cross = np.where(upward, side > 0, side < 0)
        inside[s : s + m] = np.bincount(pi[cross], minlength=m) % 2 == 1
        on[s : s + m] = np.bincount(pi[side == 0], minlength=m) > 0
        # Points on a horizontal edge (never straddled) or at a vertex.
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        pj, ej = np.nonzero(np.all((p[:, None, :] >= lo[None]) & (p[:, None, :] <= hi[None]), axis=2))
        on[s : s + m] |= np.bincount(pj[orient2d(a[ej], b[ej], p[pj]) == 0], minlength=m) > 0
    return np.where(on, 0, np.where(inside, 1, -1)).astype(np.int8)


def check_rings(polys: list[Polygon]) -> None:
    """Refuse (InputError naming the ring) a ring that is not simple, or a hole not inside its outer ring.

    A hole may touch its outer ring at points but must not cross it or
    have a vertex strictly outside it.
    """
    for poly in polys:
        for r in range(len(poly.rings)):
            _check_simple(poly, r)
        for r in range(1, len(poly.rings)):
            _check_hole(poly, r)


def _check_simple(poly: Polygon, r: int) -> None:
    contact = self_contact(poly.rings[r])
    if contact is not None:
        coordinate = poly.ring_coordinate[r]
        raise InputError(
            f"{poly.ring_where(r).label(int(coordinate[contact[0]]))}: ring is not simple: its edge from this "
            f"coordinate meets its edge from coordinate {int(coordinate[contact[1]])} "
            "(a bow-tie or a ring touching itself)"
        )


def _check_hole(poly: Polygon, r: int) -> None:
    hole, outer, coordinate = poly.rings[r], poly.rings[0], poly.ring_coordinate[r]
    out = np.flatnonzero(point_in_ring(hole, outer) < 0)
    if out.size:
        where = poly.ring_where(r).label(int(coordinate[out[0]]))
        raise InputError(f"{where}: the hole has a vertex outside its outer ring")
    cross = _proper_crossing(hole, outer)
    if cross is not None:
        where = poly.ring_where(r).label(int(coordinate[cross[0]]))
        raise InputError(f"{where}: the hole's edge from here crosses its outer ring")


def check_boundaries_hold_points(boundaries: list[Polygon], xy: FloatArray) -> None:
    """Refuse a boundary whose area (outer ring minus holes, edges included) holds none of (n, 2) ``xy``,
    the points that carry a z (survey points, 3D breakline and lake vertices).

    Such a boundary would keep no data: every z inside it would be
    invented from the nearest point outside.
    """
    for k, bd in enumerate(boundaries):
        if not _holds_any(bd, xy):
            feature = bd.where.feature if bd.where.feature is not None else k
            raise InputError(
                f"boundary feature {feature} contains none of the survey points ({bd.where.label()}): "
                "its surface would hold no data, only z invented from points outside it"
            )


def _holds_any(bd: Polygon, xy: FloatArray) -> bool:
    """True iff a point of ``xy`` lies in the boundary's area (edges included): the points in its
    outer ring's box, a chunk at a time, until one is held (usually in the first chunk)."""
    outer = bd.rings[0][:, :2]
    box = np.all((xy >= outer.min(axis=0)) & (xy <= outer.max(axis=0)), axis=1)
    cand = xy[box]
    step = max(1, _CHUNK // max(1, outer.shape[0]))
    for s in range(0, cand.shape[0], step):
        part = cand[s : s + step]
        held = point_in_ring(part, outer) >= 0
        for hole in bd.rings[1:]:
            held[held] = point_in_ring(part[held], hole) <= 0
        if held.any():
            return True
    return False
