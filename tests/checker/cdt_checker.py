"""Exact, independent checker for constrained Delaunay triangulations (CDT).

Written without looking at (or importing) the Breakline core: it only reads the
arrays of a result.  All geometric decisions are exact:

* Every float64 is a dyadic rational ``M * 2**e``.  All coordinates of one result
  are scaled by one common power of two ``2**k`` so that they become Python
  integers (``_ExactCoords``).  Orientation and in-circle determinants are
  homogeneous, so their signs are unchanged by the scaling.
* Predicates are evaluated in batches with numpy: first a float64 evaluation with
  Shewchuk's static error bounds (``ccwerrboundA``, ``iccerrboundA``, plus a range
  guard against overflow/underflow); only the entries the filter cannot decide
  are recomputed exactly -- in int64 when the scaled coordinate differences are
  small enough to make int64 exact (integer lattices), else with numpy object
  arrays of Python integers.  This keeps ~10^6 triangles to seconds.

What is checked (``cdt_violations`` returns messages, ``check_cdt`` raises
``AssertionError`` with the first ones):

1.  shapes/dtypes of ``vertices``, ``triangles``, ``constrained_edges``,
    ``vertex_map``, ``neighbors``; the first n vertices are the input points.
2.  ``vertex_map``: each input point maps to the FIRST input point with exactly the
    same (x, y) (itself if it is the first), which is canonical; canonical
    vertices have pairwise distinct coordinates.
3.  every triangle strictly counter-clockwise (exact orientation > 0); triangles
    use only canonical vertices; every canonical vertex is used (when T > 0).
4.  every directed edge occurs once (so each undirected edge is in at most two
    triangles, with opposite orientations).
5.  ``neighbors[t, i]`` is the triangle holding the reversed edge opposite vertex
    i of t, and -1 exactly when there is none.
6.  coverage: the set of unmatched directed edges equals the counter-clockwise
    convex hull boundary of all canonical vertices, including the vertices lying
    on hull edges (exact monotone chain).  With 3.-5. this implies the triangles
    tile the convex hull exactly once (the 2-chain has boundary = hull loop, so
    the winding number is 1 everywhere inside); the exact total area is compared
    with the hull area as well, for a clearer message.
7.  constraints: for each input segment (after mapping its endpoints through
    vertex_map; zero-length ones are skipped) there is a chain of constrained
    edges from one endpoint to the other, each step moving strictly forward and
    every intermediate vertex on the open segment.  Input vertices must be
    EXACTLY on it, unless some crossing was rounded (a Steiner vertex exists,
    or a crossing is recorded at an input vertex): then, like Steiner
    vertices, within the tolerance below.  Steiner vertices (index >= n) may be off it by the rounding
    of an intersection point: their distance to the segment's line must be
    <= ``STEINER_REL_TOL * max(|x|, |y|)`` (the exact intersection is rounded to
    nearest per coordinate, i.e. <= 0.5 ulp each, which is < 2**-52 * max|coord|
    in Euclidean distance; we allow 2**-50).  Every constrained edge must be
    used by some chain (no spurious constrained edges), constrained edges are
    edges of the triangulation and are unique.
8.  every Steiner vertex lies on the chains of at least two input segments;
    with ``exact_steiner=True`` its coordinates must equal the correctly
    rounded exact intersection point of some such pair, unless the pair does
    not cross exactly (parallel ones included): then the vertex is where
    their rounded pieces met, held within tolerance of both by 7.
9.  every interior edge that is not constrained is locally Delaunay: the vertex
    of the neighbouring triangle opposite the edge is not strictly inside the
    circumcircle (exact in-circle <= 0).  Together with 3.-7. this means the
    result is the CDT of the (split) input.
10. every recorded crossing (``crossing_segments``, when the result has
    them) names two input segments that cross exactly at a point interior
    to both.

When the result has 0 triangles the input must be degenerate (fewer than 3
distinct points or all collinear), no Steiner vertex may exist, and the
constraint checks are skipped (there are no edges to check).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = [
    "ExactCoords",
    "Result",
    "cdt_violations",
    "check_cdt",
    "incircle_exact",
    "neighbors_from_triangles",
    "orient_exact",
]

EPS = 2.0**-53
CCW_ERRBOUND = (3.0 + 16.0 * EPS) * EPS
ICC_ERRBOUND = (10.0 + 96.0 * EPS) * EPS
#: relative distance tolerance for rounded Steiner (intersection) vertices
STEINER_REL_TOL_LOG2 = -50
MAX_MESSAGES_PER_CHECK = 5


@dataclass
class Result:
    """Plain container with the attributes of a ``breakline.Triangulation``."""

    vertices: np.ndarray
    triangles: np.ndarray
    constrained_edges: np.ndarray
    vertex_map: np.ndarray
    neighbors: np.ndarray


# ----------------------------------------------------------------------------
# exact coordinates
# ----------------------------------------------------------------------------


class ExactCoords:
    """All coordinates of one vertex array as integers times 2**-k (common k)."""

    def __init__(self, xy: np.ndarray) -> None:
        xy = np.ascontiguousarray(xy, dtype=np.float64)
        self.xy = xy
        m, e = np.frexp(xy)
        mant = (m * 2.0**53).astype(np.int64)  # exact: |m| < 1
        nz = mant != 0
        # trailing zeros of the mantissa -> reduced binary exponent of the denominator
        low = mant & -mant
        tz = np.zeros_like(mant)
        tz[nz] = np.round(np.log2(np.abs(low[nz]).astype(np.float64))).astype(np.int64)
        den_exp = 53 - e.astype(np.int64) - tz  # value = (mant >> tz) * 2**-den_exp
        self.k = int(max(0, den_exp[nz].max())) if nz.any() else 0
        self._odd = np.where(nz, mant >> np.where(nz, tz, 0), 0)  # odd mantissa
        self._shift = self.k - den_exp  # >= 0 where nz
        self._cache: dict[int, tuple[int, int]] = {}
        absmax = float(np.abs(xy).max()) if xy.size else 0.0
        # scaled integers fit in int64 (|X| < 2**62)?
        self.fits_int64 = absmax == 0.0 or math.log2(absmax) + self.k < 61.5

    def obj(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact scaled coordinates of vertices ``idx`` as object arrays of int."""
        idx = np.asarray(idx, dtype=np.int64)
        out = []
        for c in range(2):
            odd = self._odd[idx, c].astype(object)
            sh = np.where(self._odd[idx, c] != 0, self._shift[idx, c], 0).astype(object)
            out.append(odd << sh)
        return out[0], out[1]

    def i64(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self.fits_int64
        idx = np.asarray(idx, dtype=np.int64)
        out = []
        for c in range(2):
            odd = self._odd[idx, c]
            sh = np.where(odd != 0, self._shift[idx, c], 0)
            out.append(odd << sh)
        return out[0], out[1]

    def pt(self, i: int) -> tuple[int, int]:
        """Exact scaled coordinates of one vertex as Python ints (cached)."""
        r = self._cache.get(i)
        if r is None:
            vals = []
            for c in range(2):
                o = int(self._odd[i, c])
                vals.append(o << int(self._shift[i, c]) if o else 0)
            r = (vals[0], vals[1])
            self._cache[i] = r
        return r


def _sign_obj(a: np.ndarray) -> np.ndarray:
    return np.array([(v > 0) - (v < 0) for v in a], dtype=np.int8)


def _in_range(*diffs: np.ndarray, lo: float, hi: float) -> np.ndarray:
    ok = np.ones(diffs[0].shape, dtype=bool)
    for d in diffs:
        ad = np.abs(d)
        ok &= (ad == 0) | ((ad >= lo) & (ad <= hi))
    return ok


def orient_signs(ex: ExactCoords, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact sign of orient2d(a, b, c) (> 0: counter-clockwise) for index arrays."""
    a = np.asarray(a, np.int64)
    b = np.asarray(b, np.int64)
    c = np.asarray(c, np.int64)
    xy = ex.xy
    acx = xy[a, 0] - xy[c, 0]
    bcx = xy[b, 0] - xy[c, 0]
    acy = xy[a, 1] - xy[c, 1]
    bcy = xy[b, 1] - xy[c, 1]
    with np.errstate(all="ignore"):
        dl = acx * bcy
        dr = acy * bcx
        det = dl - dr
        bound = CCW_ERRBOUND * (np.abs(dl) + np.abs(dr))
        sure = np.isfinite(det) & np.isfinite(bound) & (np.abs(det) > bound)
        sure &= _in_range(acx, bcx, acy, bcy, lo=1e-140, hi=1e140)
    out = np.where(sure, np.sign(np.where(sure, det, 0.0)), 0).astype(np.int8)
    todo = np.nonzero(~sure)[0]
    if todo.size:
        out[todo] = _orient_exact_batch(ex, a[todo], b[todo], c[todo])
    return out


def _orient_exact_batch(ex, a, b, c):
    if ex.fits_int64:
        ax, ay = ex.i64(a)
        bx, by = ex.i64(b)
        cx, cy = ex.i64(c)
        acx, acy, bcx, bcy = ax - cx, ay - cy, bx - cx, by - cy
        dmax = max(int(np.abs(v).max()) for v in (acx, acy, bcx, bcy))
        if dmax < 2**30:
            return np.sign(acx * bcy - acy * bcx).astype(np.int8)
    ax, ay = ex.obj(a)
    bx, by = ex.obj(b)
    cx, cy = ex.obj(c)
    det = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
    return _sign_obj(det)


def incircle_signs(ex: ExactCoords, a, b, c, d) -> np.ndarray:
    """Exact sign of incircle(a, b, c, d) (> 0: d strictly inside circle of CCW abc)."""
    a, b, c, d = (np.asarray(v, np.int64) for v in (a, b, c, d))
    xy = ex.xy
    adx = xy[a, 0] - xy[d, 0]
    ady = xy[a, 1] - xy[d, 1]
    bdx = xy[b, 0] - xy[d, 0]
    bdy = xy[b, 1] - xy[d, 1]
    cdx = xy[c, 0] - xy[d, 0]
    cdy = xy[c, 1] - xy[d, 1]
    with np.errstate(all="ignore"):
        bdxcdy = bdx * cdy
        cdxbdy = cdx * bdy
        alift = adx * adx + ady * ady
        cdxady = cdx * ady
        adxcdy = adx * cdy
        blift = bdx * bdx + bdy * bdy
        adxbdy = adx * bdy
        bdxady = bdx * ady
        clift = cdx * cdx + cdy * cdy
        det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady)
        perm = (
            (np.abs(bdxcdy) + np.abs(cdxbdy)) * alift
            + (np.abs(cdxady) + np.abs(adxcdy)) * blift
            + (np.abs(adxbdy) + np.abs(bdxady)) * clift
        )
        bound = ICC_ERRBOUND * perm
        sure = np.isfinite(det) & np.isfinite(bound) & (np.abs(det) > bound)
        sure &= _in_range(adx, ady, bdx, bdy, cdx, cdy, lo=1e-70, hi=1e70)
    out = np.where(sure, np.sign(np.where(sure, det, 0.0)), 0).astype(np.int8)
    todo = np.nonzero(~sure)[0]
    if todo.size:
        out[todo] = _incircle_exact_batch(ex, a[todo], b[todo], c[todo], d[todo])
    return out


def _incircle_det(adx, ady, bdx, bdy, cdx, cdy):
    alift = adx * adx + ady * ady
    blift = bdx * bdx + bdy * bdy
    clift = cdx * cdx + cdy * cdy
    return alift * (bdx * cdy - cdx * bdy) + blift * (cdx * ady - adx * cdy) + clift * (adx * bdy - bdx * ady)


def _incircle_exact_batch(ex, a, b, c, d):
    if ex.fits_int64:
        (ax, ay), (bx, by), (cx, cy), (dx, dy) = (ex.i64(v) for v in (a, b, c, d))
        diffs = (ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy)
        dmax = max(int(np.abs(v).max()) for v in diffs)
        if dmax <= 2**14:  # 12 * D**4 < 2**63: every intermediate is exact in int64
            return np.sign(_incircle_det(*diffs)).astype(np.int8)
    (ax, ay), (bx, by), (cx, cy), (dx, dy) = (ex.obj(v) for v in (a, b, c, d))
    det = _incircle_det(ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy)
    return _sign_obj(det)


def orient_exact(p, q, r) -> int:
    """Sign of orient2d for three (x, y) float pairs, with Fractions (reference)."""
    px, py = map(Fraction, p)
    qx, qy = map(Fraction, q)
    rx, ry = map(Fraction, r)
    det = (qx - px) * (ry - py) - (qy - py) * (rx - px)
    return (det > 0) - (det < 0)


def incircle_exact(a, b, c, d) -> int:
    """Sign of incircle for four (x, y) float pairs, with Fractions (reference)."""
    ax, ay, bx, by, cx, cy, dx, dy = (Fraction(v) for v in (*a, *b, *c, *d))
    det = _incircle_det(ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy)
    return (det > 0) - (det < 0)


# ----------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------


def neighbors_from_triangles(triangles: np.ndarray) -> np.ndarray:
    """neighbors[t, i] = triangle sharing the edge opposite vertex i of t, or -1."""
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    T = len(tris)
    nb = np.full((T, 3), -1, dtype=np.int32)
    if T == 0:
        return nb
    N = int(tris.max()) + 1
    src = np.concatenate([tris[:, 1], tris[:, 2], tris[:, 0]])
    dst = np.concatenate([tris[:, 2], tris[:, 0], tris[:, 1]])
    owner = np.tile(np.arange(T), 3)
    slot = np.repeat(np.arange(3), T)
    key = src * N + dst
    rkey = dst * N + src
    order = np.argsort(key, kind="stable")
    sk = key[order]
    pos = np.searchsorted(sk, rkey)
    pos_c = np.minimum(pos, len(sk) - 1)
    found = sk[pos_c] == rkey
    nb[owner[found], slot[found]] = owner[order[pos_c[found]]]
    return nb


def _convex_hull_with_collinear(ex: ExactCoords, idx: np.ndarray) -> list[int]:
    """CCW hull of vertices ``idx`` (distinct coords) keeping points on hull edges.

    Returns the cyclic vertex sequence; [] if fewer than 3 points or all collinear.
    """
    xy = ex.xy
    if len(idx) < 3:
        return []
    x = xy[idx, 0]
    y = xy[idx, 1]
    order = np.lexsort((y, x))
    idx = idx[order]
    x = x[order]
    # only the lowest and highest point of each x column can be on the hull, plus
    # every point of the leftmost and rightmost column (vertical hull edges)
    first = np.ones(len(idx), dtype=bool)
    first[1:] = x[1:] != x[:-1]
    last = np.ones(len(idx), dtype=bool)
    last[:-1] = x[1:] != x[:-1]
    keep = first | last | (x == x[0]) | (x == x[-1])
    cand = [int(v) for v in idx[keep]]
    P = {v: ex.pt(v) for v in cand}

    def orient(a, b, c):
        (ax, ay), (bx, by), (cx, cy) = P[a], P[b], P[c]
        return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)

    # all collinear?
    a0, b0 = cand[0], cand[-1]
    if all(orient(a0, b0, c) == 0 for c in cand):
        return []
    lower: list[int] = []
    for p in cand:
        while len(lower) >= 2 and orient(lower[-2], lower[-1], p) < 0:
            lower.pop()
        lower.append(p)
    upper: list[int] = []
    for p in reversed(cand):
        while len(upper) >= 2 and orient(upper[-2], upper[-1], p) < 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def _exact_twice_area(ex: ExactCoords, tris: np.ndarray) -> int:
    if len(tris) == 0:
        return 0
    if ex.fits_int64:
        ax, ay = ex.i64(tris[:, 0])
        bx, by = ex.i64(tris[:, 1])
        cx, cy = ex.i64(tris[:, 2])
        diffs = (bx - ax, cy - ay, by - ay, cx - ax)
        dmax = max(int(np.abs(v).max()) for v in diffs)
        if dmax < 2**30:
            det = diffs[0] * diffs[1] - diffs[2] * diffs[3]
            return int(det.astype(object).sum())  # Python ints: no overflow
    ax, ay = ex.obj(tris[:, 0])
    bx, by = ex.obj(tris[:, 1])
    cx, cy = ex.obj(tris[:, 2])
    return int(((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)).sum())


def _polygon_twice_area(ex: ExactCoords, loop: list[int]) -> int:
    s = 0
    pts = [ex.pt(v) for v in loop]
    for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1]):
        s += x0 * y1 - x1 * y0
    return s


class _Collector:
    def __init__(self) -> None:
        self.msgs: list[str] = []

    def add(self, check: str, items: list[str], total: int | None = None) -> None:
        if not items:
            return
        total = len(items) if total is None else total
        shown = "; ".join(items[:MAX_MESSAGES_PER_CHECK])
        more = f" (and {total - MAX_MESSAGES_PER_CHECK} more)" if total > MAX_MESSAGES_PER_CHECK else ""
        self.msgs.append(f"[{check}] {total} violation(s): {shown}{more}")


def _get(tri: Any, name: str):
    if isinstance(tri, dict):
        return tri[name]
    return getattr(tri, name)


# ----------------------------------------------------------------------------
# main entry points
# ----------------------------------------------------------------------------


def cdt_violations(points_xy, segments, tri, *, exact_steiner: bool = True) -> list[str]:
    """Return a list of violation messages (empty when ``tri`` is a correct CDT)."""
    col = _Collector()
    pts = np.asarray(points_xy, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        pts = pts.reshape(-1, 2)
    n = len(pts)
    segs = np.zeros((0, 2), dtype=np.int64) if segments is None else np.asarray(segments, dtype=np.int64).reshape(-1, 2)

    # --- 1. structure ------------------------------------------------------
    V = np.asarray(_get(tri, "vertices"))
    Tr = np.asarray(_get(tri, "triangles"))
    CE = np.asarray(_get(tri, "constrained_edges"))
    VM = np.asarray(_get(tri, "vertex_map"))
    NB = np.asarray(_get(tri, "neighbors"))
    bad = []
    if V.dtype != np.float64 or V.ndim != 2 or V.shape[1] not in (2, 3):
        bad.append(f"vertices must be (N,2|3) float64, got {V.shape} {V.dtype}")
    for name, arr, width in (("triangles", Tr, 3), ("neighbors", NB, 3), ("constrained_edges", CE, 2)):
        if arr.dtype != np.int32 or arr.ndim != 2 or arr.shape[1] != width:
            bad.append(f"{name} must be (*,{width}) int32, got {arr.shape} {arr.dtype}")
    if VM.dtype != np.int32 or VM.shape != (n,):
        bad.append(f"vertex_map must be ({n},) int32, got {VM.shape} {VM.dtype}")
    if not bad and NB.shape != Tr.shape:
        bad.append(f"neighbors shape {NB.shape} != triangles shape {Tr.shape}")
    if not bad and len(V) < n:
        bad.append(f"only {len(V)} vertices for {n} input points")
    col.add("structure", bad)
    if bad:
        return col.msgs
    N = len(V)
    T = len(Tr)
    ncol = min(V.shape[1], pts.shape[1])
    if n and not np.array_equal(V[:n, :ncol], pts[:, :ncol]):
        rows = np.nonzero(~np.all(V[:n, :ncol] == pts[:, :ncol], axis=1))[0]
        col.add(
            "input-vertices",
            [f"vertices[{i}]={V[i].tolist()} != input point {pts[i].tolist()}" for i in rows[:5]],
            len(rows),
        )
    if not np.all(np.isfinite(V[:, :2])):
        col.add("input-vertices", ["non-finite vertex coordinates"])
        return col.msgs
    tris = Tr.astype(np.int64)
    for name, arr, hi in (
        ("triangles", tris, N),
        ("constrained_edges", CE.astype(np.int64), N),
        ("vertex_map", VM.astype(np.int64), N),
    ):
        oob = np.nonzero((arr < 0) | (arr >= hi))[0] if arr.size else []
        if len(oob):
            col.add(
                "index-range", [f"{name} row {i} = {arr[i].tolist()} out of range [0,{hi})" for i in oob[:5]], len(oob)
            )
    nb = NB.astype(np.int64)
    oob = np.nonzero(((nb < -1) | (nb >= T)).any(axis=1))[0] if nb.size else []
    if len(oob):
        col.add("index-range", [f"neighbors[{t}]={nb[t].tolist()}" for t in oob[:5]], len(oob))
    if col.msgs:
        return col.msgs
    segbad = np.nonzero(((segs < 0) | (segs >= n)).any(axis=1))[0] if segs.size else []
    if len(segbad):
        col.add("segments", [f"input segment {s} out of range (checker input)" for s in segbad[:5]])
        return col.msgs

    xy = np.ascontiguousarray(V[:, :2])
    ex = ExactCoords(xy)
    vm = VM.astype(np.int64)

    # --- 2. vertex_map / duplicates ----------------------------------------
    if n:
        order = np.lexsort((np.arange(n), pts[:, 1], pts[:, 0]))
        sx, sy = pts[order, 0], pts[order, 1]
        newgrp = np.ones(n, dtype=bool)
        newgrp[1:] = (sx[1:] != sx[:-1]) | (sy[1:] != sy[:-1])
        grp_first = order[np.maximum.accumulate(np.where(newgrp, np.arange(n), 0))]
        expected_vm = np.empty(n, dtype=np.int64)
        expected_vm[order] = grp_first
        wrong = np.nonzero(vm != expected_vm)[0]
        col.add(
            "vertex-map",
            [
                f"vertex_map[{i}]={vm[i]} but input point {i} {pts[i, :2].tolist()} first occurs at index {expected_vm[i]}"
                for i in wrong[:5]
            ],
            len(wrong),
        )
    canonical = np.ones(N, dtype=bool)
    canonical[:n] = vm == np.arange(n)
    can_idx = np.nonzero(canonical)[0]
    cx_, cy_ = xy[can_idx, 0], xy[can_idx, 1]
    o2 = np.lexsort((cy_, cx_))
    dup = np.nonzero((cx_[o2][1:] == cx_[o2][:-1]) & (cy_[o2][1:] == cy_[o2][:-1]))[0]
    col.add(
        "distinct-vertices",
        [
            f"canonical vertices {can_idx[o2][i]} and {can_idx[o2][i + 1]} have the same coordinates {xy[can_idx[o2][i]].tolist()}"
            for i in dup[:5]
        ],
        len(dup),
    )

    # --- 3. triangles -------------------------------------------------------
    if T:
        noncan = np.nonzero((~canonical[tris]).any(axis=1))[0]
        col.add(
            "canonical-only",
            [
                f"triangle {t} {tris[t].tolist()} uses merged duplicate(s) {[v for v in tris[t] if not canonical[v]]}"
                for t in noncan[:5]
            ],
            len(noncan),
        )
        s = orient_signs(ex, tris[:, 0], tris[:, 1], tris[:, 2])
        badt = np.nonzero(s <= 0)[0]
        col.add(
            "ccw",
            [
                f"triangle {t} {tris[t].tolist()} has orientation {'0 (degenerate)' if s[t] == 0 else '< 0 (clockwise)'}"
                for t in badt[:5]
            ],
            len(badt),
        )
        used = np.zeros(N, dtype=bool)
        used[tris.ravel()] = True
        unused = np.nonzero(canonical & ~used)[0]
        col.add(
            "all-used", [f"canonical vertex {v} {xy[v].tolist()} is in no triangle" for v in unused[:5]], len(unused)
        )
    else:
        # degenerate input only
        hull = _convex_hull_with_collinear(ex, can_idx)
        if hull:
            col.add("degenerate", [f"0 triangles but the {len(can_idx)} distinct points are not all collinear"])
        if n < N:
            col.add("degenerate", [f"0 triangles but {N - n} Steiner vertices"])
        if len(NB):
            col.add("degenerate", ["neighbors not empty"])
        return col.msgs
    if col.msgs:
        return col.msgs  # geometry below assumes valid triangles

    # --- 4. directed edges --------------------------------------------------
    src = np.concatenate([tris[:, 1], tris[:, 2], tris[:, 0]])
    dst = np.concatenate([tris[:, 2], tris[:, 0], tris[:, 1]])
    owner = np.tile(np.arange(T), 3)
    slot = np.repeat(np.arange(3), T)
    key = src * N + dst
    ukey = np.minimum(src, dst) * N + np.maximum(src, dst)
    order = np.argsort(ukey)
    su = ukey[order]
    eq = su[1:] == su[:-1]
    # a directed edge twice (same direction) or an undirected edge in >2 triangles
    same_dir = np.zeros(len(eq), dtype=bool)
    same_dir[eq] = src[order[:-1][eq]] == src[order[1:][eq]]
    triple = eq[1:] & eq[:-1]
    if same_dir.any() or triple.any():
        items = [
            f"directed edge {src[order[i]]}->{dst[order[i]]} is in triangles {owner[order[i]]} and {owner[order[i + 1]]} (overlap or duplicate triangle)"
            for i in np.nonzero(same_dir)[0][:5]
        ]
        items += [
            f"edge {src[order[i]]}-{dst[order[i]]} is in more than two triangles" for i in np.nonzero(triple)[0][:5]
        ]
        col.add("edge-manifold", items, int(same_dir.sum() + triple.sum()))
        return col.msgs
    twin = np.full(len(src), -1, dtype=np.int64)
    i_eq = np.nonzero(eq)[0]
    twin[order[i_eq]] = order[i_eq + 1]
    twin[order[i_eq + 1]] = order[i_eq]
    matched = twin >= 0
    twin_owner = np.where(matched, owner[np.maximum(twin, 0)], -1)

    # --- 5. neighbors -------------------------------------------------------
    got = nb[owner, slot]
    wrongn = np.nonzero(got != twin_owner)[0]
    col.add(
        "neighbors",
        [
            f"neighbors[{owner[j]}][{slot[j]}]={got[j]} but the triangle across edge {src[j]}-{dst[j]} is {twin_owner[j]}"
            for j in wrongn[:5]
        ],
        len(wrongn),
    )

    # --- 6. coverage of the convex hull ------------------------------------
    hull = _convex_hull_with_collinear(ex, can_idx)
    if not hull:
        col.add("hull", ["triangles exist but the canonical vertices are all collinear"])
        return col.msgs
    hs = np.array(hull, dtype=np.int64)
    hkey = np.sort(hs * N + np.roll(hs, -1))
    bkey = np.sort(key[~matched])
    if not np.array_equal(hkey, bkey):
        extra = np.setdiff1d(bkey, hkey)
        missing = np.setdiff1d(hkey, bkey)
        items = [f"boundary edge {int(k // N)}->{int(k % N)} is not a CCW convex-hull edge" for k in extra[:3]]
        items += [f"convex-hull edge {int(k // N)}->{int(k % N)} is not a boundary edge" for k in missing[:3]]
        col.add("hull-boundary", items, len(extra) + len(missing))
    area_t = _exact_twice_area(ex, tris)
    area_h = _polygon_twice_area(ex, hull)
    if area_t != area_h:
        col.add(
            "hull-area",
            [
                f"total triangle area {area_t / 2 / 4.0**ex.k!r} != convex hull area {area_h / 2 / 4.0**ex.k!r} (exact values differ)"
            ],
        )

    # --- 7./8. constraints --------------------------------------------------
    ce = CE.astype(np.int64)
    constrained_keys = set()
    if len(ce):
        lo = np.minimum(ce[:, 0], ce[:, 1])
        hi = np.maximum(ce[:, 0], ce[:, 1])
        ck = lo * N + hi
        loops = np.nonzero(lo == hi)[0]
        col.add(
            "constrained-edges", [f"constrained edge {i} is a loop {ce[i].tolist()}" for i in loops[:5]], len(loops)
        )
        cks = np.sort(ck)
        dd = np.nonzero(cks[1:] == cks[:-1])[0]
        col.add(
            "constrained-edges",
            [f"constrained edge {int(cks[i] // N)}-{int(cks[i] % N)} listed twice" for i in dd[:5]],
            len(dd),
        )
        ukey = np.minimum(src, dst) * N + np.maximum(src, dst)
        notedge = np.nonzero(~np.isin(ck, ukey))[0]
        col.add(
            "constrained-edges",
            [f"constrained edge {i} {ce[i].tolist()} is not an edge of the triangulation" for i in notedge[:5]],
            len(notedge),
        )
        constrained_keys = set(int(v) for v in ck)
    ces = (
        tri.get("constrained_edge_segment") if isinstance(tri, dict) else getattr(tri, "constrained_edge_segment", None)
    )
    # Some crossing was rounded: a Steiner vertex exists, or a crossing is
    # recorded at an input vertex (its correctly rounded point is that vertex).
    cv = tri.get("crossing_vertex") if isinstance(tri, dict) else getattr(tri, "crossing_vertex", None)
    rounded = n < N or (cv is not None and len(cv) > 0)
    _check_constraints(
        col, ex, n, N, pts, segs, vm, ce, exact_steiner, None if ces is None else np.asarray(ces), rounded
    )
    # --- 10. crossing records: each names two segments that cross exactly
    cs = tri.get("crossing_segments") if isinstance(tri, dict) else getattr(tri, "crossing_segments", None)
    if cs is not None and len(cs):
        cs = np.asarray(cs).reshape(-1, 2)
        wrong = [
            (int(a), int(b))
            for a, b in cs.tolist()
            if not (0 <= a < len(segs) and 0 <= b < len(segs)) or not _properly_cross(ex, vm, segs[a], segs[b])
        ]
        col.add(
            "crossing-records",
            [f"crossing recorded between segments {a} and {b}, which do not cross" for a, b in wrong[:5]],
            len(wrong),
        )

    # --- 9. local Delaunay --------------------------------------------------
    # each interior undirected edge once: the copy with src < dst
    sel = matched & (src < dst)
    if constrained_keys:
        ukey_sel = src[sel] * N + dst[sel]
        is_con = np.isin(ukey_sel, np.fromiter(constrained_keys, dtype=np.int64, count=len(constrained_keys)))
        idx_sel = np.nonzero(sel)[0][~is_con]
    else:
        idx_sel = np.nonzero(sel)[0]
    if len(idx_sel):
        t = owner[idx_sel]
        i = slot[idx_sel]
        a = tris[t, i]
        b = src[idx_sel]
        c = dst[idx_sel]
        t2 = twin_owner[idx_sel]
        # opposite vertex in t2: the one that is neither b nor c
        tv = tris[t2]
        d = tv.sum(axis=1) - b - c
        s = incircle_signs(ex, a, b, c, d)
        badd = np.nonzero(s > 0)[0]
        col.add(
            "delaunay",
            [
                f"unconstrained edge {b[j]}-{c[j]} (triangles {t[j]}, {t2[j]}): vertex {d[j]} is strictly inside the circumcircle of {a[j]},{b[j]},{c[j]}"
                for j in badd[:5]
            ],
            len(badd),
        )
    return col.msgs


def _check_constraints(col, ex, n, N, pts, segs, vm, ce, exact_steiner, ce_segment=None, rounded=None):
    if rounded is None:
        rounded = n < N
    adj: dict[int, list[int]] = {}
    for a, b in ce.tolist():
        if a == b:
            continue
        adj.setdefault(a, []).append(b)
        adj.setdefault(b, []).append(a)
    used_edges: set[tuple[int, int]] = set()
    steiner_segs: dict[int, list[int]] = {}
    problems: list[str] = []
    nprob = 0
    segment_tests = []
    for si, (p, q) in enumerate(segs.tolist()):
        P, Q = int(vm[p]), int(vm[q])
        if P == Q:
            continue  # zero length after merging duplicates
        Px, Py = ex.pt(P)
        Qx, Qy = ex.pt(Q)
        dx, dy = Qx - Px, Qy - Py
        L2 = dx * dx + dy * dy

        def on_seg(w: int, Px=Px, Py=Py, Qx=Qx, Qy=Qy, dx=dx, dy=dy, L2=L2) -> tuple[bool, int]:
            """(is w on the open segment, distance rank 0=exact 1=within tolerance)."""
            wx, wy = ex.pt(w)
            if (wx - Px) * dx + (wy - Py) * dy <= 0 or (wx - Qx) * dx + (wy - Qy) * dy >= 0:
                return False, 0
            cr = dx * (wy - Py) - dy * (wx - Px)
            if cr == 0:
                return True, 0
            if w < n and not rounded:
                # no crossing was rounded, so every piece is exact
                return False, 0
            # Within tolerance: a rounded intersection vertex, or (once some
            # crossing was rounded) an input point the rounded pieces pass
            # through, which is as close to the segment as the rounding:
            # dist(w, line)^2 = cr^2 / L2 <= (2^-50 * max|w|)^2
            m = max(abs(wx), abs(wy))
            return (cr * cr) << (-2 * STEINER_REL_TOL_LOG2) <= m * m * L2, 1

        segment_tests.append((P, Q, on_seg, si))

        # Depth-first search for a chain of constrained edges from P to Q
        # through vertices on the segment, with strict progress along it.
        # Exact vertices are tried before within-tolerance ones; with
        # tolerance several chains may look plausible, hence backtracking.
        def candidates(u: int) -> list[int]:
            ux, uy = ex.pt(u)
            found = []
            for w in adj.get(u, ()):
                wx, wy = ex.pt(w)
                prog = (wx - ux) * dx + (wy - uy) * dy  # noqa: B023 - used in this iteration only
                if prog <= 0:
                    continue
                if w == Q:  # noqa: B023
                    found.append(((0, prog), w))
                    continue
                on, rank = on_seg(w)
                if on:
                    found.append(((rank, prog), w))
            found.sort()
            return [w for _, w in found]

        chain = [P]
        pending = [candidates(P)]
        dead: set[int] = set()
        deepest = P
        while chain and chain[-1] != Q:
            if not pending[-1]:
                dead.add(chain.pop())
                pending.pop()
                continue
            w = pending[-1].pop(0)
            if w in dead or w in chain:
                continue
            chain.append(w)
            pending.append(candidates(w))
            deepest = w if len(chain) > 1 else deepest
        if not chain or chain[-1] != Q:
            nprob += 1
            if len(problems) < MAX_MESSAGES_PER_CHECK:
                problems.append(
                    f"input segment {si} ({p},{q}) -> vertices {P}->{Q}: no chain of constrained edges covers it"
                    f" (got as far as vertex {deepest} {ex.xy[deepest].tolist()})"
                )
            continue
        for u, w in zip(chain, chain[1:]):
            used_edges.add((min(u, w), max(u, w)))
            if w >= n and w != Q:
                steiner_segs.setdefault(w, []).append(si)
    col.add("segment-coverage", problems, nprob)

    def on_some_segment(a: int, b: int) -> bool:
        # Under tolerance a segment can have several plausible chains; an edge
        # off the one found is fine if both ends are on (or end) one segment.
        return any(
            (all(v in (P, Q) or on(v)[0] for v in (a, b)) and {a, b} != {P, Q}) or {a, b} == {P, Q}
            for P, Q, on, _ in segment_tests
        )

    spurious = [
        (int(a), int(b))
        for a, b in ce.tolist()
        if (min(a, b), max(a, b)) not in used_edges and not on_some_segment(int(a), int(b))
    ]
    col.add(
        "constrained-on-segment",
        [f"constrained edge {a}-{b} lies on no input segment" for a, b in spurious[:5]],
        len(spurious),
    )

    # Steiner vertices
    sprob: list[str] = []

    def rounded_intersection_of_a_pair(w: int, sl: list[int]) -> tuple[bool, bool]:
        """(sl has a pair, some pair's rounded intersection is w or w is a rounding artifact of it)."""
        pairs_ok = False
        nonparallel = False
        for i in range(len(sl)):
            for j in range(i + 1, len(sl)):
                r = _exact_intersection(ex, vm, segs[sl[i]], segs[sl[j]])
                # Input segments that do not cross exactly (parallel ones
                # included) can still meet as pieces once an earlier crossing
                # was rounded; such a vertex has no exact counterpart, and the
                # chain check above already holds it within tolerance of both
                # segments.
                artifact = r is None or not _properly_cross(ex, vm, segs[sl[i]], segs[sl[j]])
                nonparallel = True
                if not exact_steiner or artifact or (r[0] == ex.xy[w, 0] and r[1] == ex.xy[w, 1]):
                    pairs_ok = True
                    break
            if pairs_ok or (i > 30):
                break
        return nonparallel, pairs_ok

    for w in range(n, N):
        sl = steiner_segs.get(w, [])
        nonparallel, pairs_ok = rounded_intersection_of_a_pair(w, sl)
        if not pairs_ok and ce_segment is not None and len(ce_segment) == len(ce):
            # Crossings closer than the tolerance make the chains ambiguous:
            # the chain found for a segment may pass through a neighbouring
            # crossing vertex instead of its own. Then judge w by the input
            # segments the triangulation itself says its constrained edges
            # belong to, each of which w must lie on (within tolerance).
            claimed = sorted({int(ce_segment[k]) for k in np.nonzero((ce[:, 0] == w) | (ce[:, 1] == w))[0]})
            on_all = all(0 <= si < len(segs) for si in claimed) and all(
                any(on(w)[0] for _, _, on, sj in segment_tests if sj == si) for si in claimed
            )
            if on_all and claimed != sl:
                nonparallel, pairs_ok = rounded_intersection_of_a_pair(w, claimed)
                sl = claimed
        if not nonparallel:
            sprob.append(
                f"Steiner vertex {w} {ex.xy[w].tolist()} is on the chains of only {len(sl)} input segment(s) {sl[:4]} (no crossing pair)"
            )
        elif not pairs_ok:
            sprob.append(
                f"Steiner vertex {w} {ex.xy[w].tolist()} is not the correctly rounded intersection of any pair of its segments {sl[:4]}"
            )
    col.add("steiner", sprob[:MAX_MESSAGES_PER_CHECK], len(sprob))


def _properly_cross(ex, vm, s, t) -> bool:
    """Do input segments s and t cross at a point interior to both (exactly)?"""
    P, Q = ex.pt(int(vm[s[0]])), ex.pt(int(vm[s[1]]))
    R, S = ex.pt(int(vm[t[0]])), ex.pt(int(vm[t[1]]))

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (v > 0) - (v < 0)

    return orient(P, Q, R) * orient(P, Q, S) < 0 and orient(R, S, P) * orient(R, S, Q) < 0


def _exact_intersection(ex, vm, s, t):
    """Correctly rounded intersection of the lines of segments s, t (None if parallel)."""
    P, Q = ex.pt(int(vm[s[0]])), ex.pt(int(vm[s[1]]))
    R, S = ex.pt(int(vm[t[0]])), ex.pt(int(vm[t[1]]))
    d1 = (Q[0] - P[0], Q[1] - P[1])
    d2 = (S[0] - R[0], S[1] - R[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if den == 0:
        return None
    num = (R[0] - P[0]) * d2[1] - (R[1] - P[1]) * d2[0]
    scale = 1 << ex.k
    x = Fraction(P[0] * den + d1[0] * num, den * scale)
    y = Fraction(P[1] * den + d1[1] * num, den * scale)
    return float(x), float(y)  # Fraction -> float is correctly rounded


def _dump_failure(points_xy, segments) -> None:
    """With BREAKLINE_DUMP_FAILURES=DIR, save a failing input as DIR/case-N.npz
    (exact float64 bits, unlike the repr hypothesis prints) for debugging."""
    import os

    out = os.environ.get("BREAKLINE_DUMP_FAILURES")
    if not out:
        return
    os.makedirs(out, exist_ok=True)
    k = len(os.listdir(out))
    segs = np.empty((0, 2), np.int64) if segments is None else np.asarray(segments)
    np.savez(os.path.join(out, f"case-{k}.npz"), points=np.asarray(points_xy), segments=segs)


def check_cdt(points_xy, segments, tri, *, exact_steiner: bool = True) -> None:
    """Raise AssertionError describing the first violations if ``tri`` is not a CDT."""
    msgs = cdt_violations(points_xy, segments, tri, exact_steiner=exact_steiner)
    if msgs:
        _dump_failure(points_xy, segments)
        raise AssertionError("CDT check failed:\n  " + "\n  ".join(msgs))


# ----------------------------------------------------------------------------
# reference results from the ``triangle`` package (Shewchuk's Triangle), used by
# the checker's own tests and by the differential tests
# ----------------------------------------------------------------------------


def triangle_reference(points_xy, segments=None) -> Result:
    """CDT of the convex hull computed by Triangle (``pcQ``), as a ``Result``.

    Only for inputs WITHOUT duplicate points (Triangle drops/crashes on them).
    Triangles are made CCW, neighbors are rebuilt, constrained edges are the
    output edges lying (exactly) on an input segment.
    """
    import triangle as tr  # noqa: PLC0415  (optional dependency, imported lazily)

    pts = np.ascontiguousarray(np.asarray(points_xy, dtype=np.float64)[:, :2])
    n = len(pts)
    data: dict[str, np.ndarray] = {"vertices": pts}
    segs = None
    if segments is not None and len(segments):
        segs = np.asarray(segments, dtype=np.int32).reshape(-1, 2)
        data["segments"] = segs
    out = tr.triangulate(data, "pcQ")
    V = np.asarray(out["vertices"], dtype=np.float64)
    assert np.array_equal(V[:n], pts), "Triangle reordered the input vertices"
    T = np.asarray(out.get("triangles", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(T):
        ex = ExactCoords(V)
        s = orient_signs(ex, T[:, 0], T[:, 1], T[:, 2])
        cw = s < 0
        T[cw] = T[cw][:, [0, 2, 1]]
    ce = np.zeros((0, 2), dtype=np.int32)
    if segs is not None and "segments" in out:
        ex = ExactCoords(V)
        keep = []
        for a, b in np.asarray(out["segments"], dtype=np.int64).tolist():
            if _on_some_segment(ex, a, b, segs, n):
                keep.append((min(a, b), max(a, b)))
        if keep:
            ce = np.array(sorted(set(keep)), dtype=np.int32)
    T32 = T.astype(np.int32)
    return Result(
        vertices=V,
        triangles=T32,
        constrained_edges=ce,
        vertex_map=np.arange(n, dtype=np.int32),
        neighbors=neighbors_from_triangles(T32),
    )


def _on_some_segment(ex: ExactCoords, a: int, b: int, segs: np.ndarray, n: int) -> bool:
    # Steiner vertices (>= n, Triangle's intersection points) within the checker's tolerance
    for p, q in segs.tolist():
        P, Q = ex.pt(p), ex.pt(q)
        dx, dy = Q[0] - P[0], Q[1] - P[1]
        ok = True
        for w in (a, b):
            W = ex.pt(w)
            cr = dx * (W[1] - P[1]) - dy * (W[0] - P[0])
            m = max(abs(W[0]), abs(W[1]))
            if cr != 0 and (w < n or (cr * cr) << (-2 * STEINER_REL_TOL_LOG2) > m * m * (dx * dx + dy * dy)):
                ok = False
                break
            t = (W[0] - P[0]) * dx + (W[1] - P[1]) * dy
            if t < 0 or t > dx * dx + dy * dy:
                ok = False
                break
        if ok:
            return True
    return False
