"""Hypothesis strategies for planar straight-line graphs (PSLGs).

Each strategy draws ``(points, segments)``: ``points`` an (n, 2) float64 array
(``with_z`` adds a third column), ``segments`` an (m, 2) int64 array of indices
(possibly empty).  Segments never join a point to itself (same index), and --
unless a strategy says otherwise -- never join two coincident points (what the
core should do with a zero-length-after-merging segment is tested separately).

Degenerate kinds covered: exact duplicates (also ``-0.0`` vs ``0.0``), collinear
runs, points exactly on segments, overlapping collinear segments, crossing
segments (inexact crossing points), three or more segments through one point
(both a representable and a non-representable common point), tiny inputs
(0, 1, 2 points, all collinear, all duplicates), integer lattices (everything
cocircular), huge UTM-like coordinates with 0.1 mm spacing, and random floats
in general position.

Exactness: degenerate configurations are built on integer lattices and then
mapped by ``_exact_affine`` (scale by a power of two, translate by a multiple of
that power, optional swap/reflection), which keeps every coordinate exact, so
collinearity / cocircularity / incidence survive the mapping.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

__all__ = [
    "collinear_runs",
    "concurrent_segments",
    "crossing_segments",
    "general_position",
    "lattices",
    "non_crossing_general",
    "overlapping_segments",
    "points_on_segments",
    "pslgs",
    "tiny_inputs",
    "utm_like",
    "with_duplicates",
    "with_z",
]

EMPTY_SEGS = np.zeros((0, 2), dtype=np.int64)


def _segs(lst) -> np.ndarray:
    if not len(lst):
        return EMPTY_SEGS.copy()
    return np.asarray(lst, dtype=np.int64).reshape(-1, 2)


def _drop_bad_segments(points: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Remove (i, i) and segments whose endpoints coincide."""
    if len(segs) == 0:
        return _segs([])
    a, b = segs[:, 0], segs[:, 1]
    keep = (a != b) & ~np.all(points[a, :2] == points[b, :2], axis=1)
    return segs[keep]


@st.composite
def _exact_affine(draw, pts_int: np.ndarray):
    """Map integer points exactly: (p * 2**e + t * 2**e), optional swap/reflect."""
    e = draw(st.integers(-20, 20))
    tx = draw(st.integers(-1000, 1000))
    ty = draw(st.integers(-1000, 1000))
    p = np.asarray(pts_int, dtype=np.float64).reshape(-1, 2).copy()
    if draw(st.booleans()):
        p = p[:, ::-1].copy()
    if draw(st.booleans()):
        p[:, 0] = -p[:, 0]
    return (p + (tx, ty)) * 2.0**e


@st.composite
def general_position(draw, max_points: int = 120, max_segments: int = 12):
    """Random floats (seeded numpy), random segments (they may cross)."""
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(3, max_points))
    rng = np.random.default_rng(seed)
    scale = draw(st.sampled_from([1e-6, 1.0, 1e3, 1e9]))
    off = draw(st.sampled_from([0.0, 1.0, -7.5e4, 1e6]))
    pts = rng.random((n, 2)) * scale + off
    m = draw(st.integers(0, max_segments))
    segs = rng.integers(0, n, (m, 2))
    return pts, _drop_bad_segments(pts, segs)


@st.composite
def non_crossing_general(draw, max_points: int = 150, max_segments: int = 15):
    """General position points + segments that neither cross nor touch (exact test).

    Used for the differential test against Triangle (unique CDT, no Steiner points).
    """
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(3, max_points))
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2)) * draw(st.sampled_from([1.0, 1e3])) + draw(st.sampled_from([0.0, 3e5]))
    m = draw(st.integers(0, max_segments))
    chosen: list[tuple[int, int]] = []
    for _ in range(4 * m):
        if len(chosen) >= m:
            break
        a, b = (int(v) for v in rng.integers(0, n, 2))
        if a == b:
            continue
        if all(not _segments_touch(pts, (a, b), s) for s in chosen) and not _point_on_segment(pts, (a, b)):
            chosen.append((a, b))
    return pts, _segs(chosen)


@st.composite
def stacked_breaklines(draw, max_points: int = 400, max_segments: int = 60):
    """Horizontal segments at distinct heights with random (or nested,
    longer further up) x-extents, over random points: regions between
    consecutive segments that only one half of a strip merge has vertices in,
    at every level of Chew's recursion. General position otherwise.
    """
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    k = draw(st.integers(1, max_segments))
    n = draw(st.integers(3, max_points))
    ys = np.sort(rng.random(k)) * 10.0
    x0 = rng.random(k) * 8.0
    x1 = x0 + rng.random(k) * (10.0 - x0) + 1e-3
    if draw(st.booleans()):  # nested: each segment longer than the one below
        order = np.argsort(x1 - x0)
        x0, x1 = x0[order], x1[order]
    ends = np.empty((2 * k, 2))
    ends[0::2, 0], ends[1::2, 0] = x0, x1
    ends[0::2, 1] = ends[1::2, 1] = ys
    pts = np.vstack([ends, rng.random((n, 2)) * 10.0])
    return pts, _segs([(2 * j, 2 * j + 1) for j in range(k)])


def _orient_f(p, q, r) -> int:
    from fractions import Fraction as F

    d = (F(q[0]) - F(p[0])) * (F(r[1]) - F(p[1])) - (F(q[1]) - F(p[1])) * (F(r[0]) - F(p[0]))
    return (d > 0) - (d < 0)


def _segments_touch(pts, s, t) -> bool:
    """Conservative: True unless closed segments s, t are disjoint or meet only at
    a shared endpoint index without being collinear."""
    if set(s) == set(t):
        return True
    a, b = pts[s[0]], pts[s[1]]
    c, d = pts[t[0]], pts[t[1]]
    o1, o2 = _orient_f(a, b, c), _orient_f(a, b, d)
    o3, o4 = _orient_f(c, d, a), _orient_f(c, d, b)
    if set(s) & set(t):
        return o1 == 0 and o2 == 0  # collinear with a shared endpoint: may overlap
    if 0 in (o1, o2, o3, o4):
        return True  # any collinear contact counts
    return o1 * o2 < 0 and o3 * o4 < 0


def _point_on_segment(pts, s) -> bool:
    a, b = pts[s[0]], pts[s[1]]
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    box = np.nonzero(np.all((pts >= lo) & (pts <= hi), axis=1))[0]
    return any(i not in s and _orient_f(a, b, pts[i]) == 0 for i in box)


@st.composite
def crossing_segments(draw, max_points: int = 60, max_segments: int = 25):
    """Few points, many long random segments: lots of inexact proper crossings."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(4, max_points))
    pts = rng.random((n, 2)) * draw(st.sampled_from([1.0, 1e4])) + draw(st.sampled_from([0.0, -50.0, 4e5]))
    m = draw(st.integers(2, max_segments))
    segs = rng.integers(0, n, (m, 2))
    return pts, _drop_bad_segments(pts, segs)


@st.composite
def collinear_runs(draw):
    """Several lines with integer steps, points along them, segments along them."""
    lines = draw(st.integers(1, 4))
    pts: list[tuple[int, int]] = []
    segs: list[tuple[int, int]] = []
    for _ in range(lines):
        x0 = draw(st.integers(-20, 20))
        y0 = draw(st.integers(-20, 20))
        dx = draw(st.integers(-3, 3))
        dy = draw(st.integers(-3, 3))
        if dx == 0 and dy == 0:
            dx = 1
        k = draw(st.integers(2, 12))
        ts = draw(st.permutations(list(range(k))))
        base = len(pts)
        pts.extend((x0 + t * dx, y0 + t * dy) for t in ts)
        nseg = draw(st.integers(0, 3))
        for _ in range(nseg):
            i = draw(st.integers(0, k - 1))
            j = draw(st.integers(0, k - 1))
            if i != j:
                segs.append((base + i, base + j))
    extra = draw(st.lists(st.tuples(st.integers(-25, 25), st.integers(-25, 25)), max_size=8))
    pts.extend(extra)
    P = draw(_exact_affine(np.array(pts)))
    return P, _drop_bad_segments(P, _segs(segs))


@st.composite
def points_on_segments(draw):
    """Long lattice segments with input points exactly on their interiors."""
    pts: list[tuple[int, int]] = []
    segs: list[tuple[int, int]] = []
    for _ in range(draw(st.integers(1, 4))):
        x0, y0 = draw(st.integers(-10, 10)), draw(st.integers(-10, 10))
        dx, dy = draw(st.integers(-3, 3)), draw(st.integers(-3, 3))
        if (dx, dy) == (0, 0):
            dy = 1
        k = draw(st.integers(2, 8))
        a = len(pts)
        pts.append((x0, y0))
        pts.append((x0 + k * dx, y0 + k * dy))
        segs.append((a, a + 1))
        for t in draw(st.lists(st.integers(1, k - 1), max_size=k - 1, unique=True)):
            pts.append((x0 + t * dx, y0 + t * dy))
    pts.extend(draw(st.lists(st.tuples(st.integers(-30, 30), st.integers(-30, 30)), min_size=1, max_size=10)))
    P = draw(_exact_affine(np.array(pts)))
    return P, _drop_bad_segments(P, _segs(segs))


@st.composite
def overlapping_segments(draw):
    """Many segments on one line, overlapping, nested, duplicated, reversed."""
    k = draw(st.integers(3, 10))
    dx, dy = draw(st.sampled_from([(1, 0), (0, 1), (1, 1), (2, -1), (3, 2)]))
    pts = [(t * dx, t * dy) for t in range(k)]
    order = draw(st.permutations(list(range(k))))
    pts = [pts[i] for i in order]
    segs = draw(st.lists(st.tuples(st.integers(0, k - 1), st.integers(0, k - 1)), min_size=1, max_size=10))
    off = draw(st.lists(st.tuples(st.integers(-12, 12), st.integers(-12, 12)), min_size=1, max_size=8))
    pts.extend(off)
    P = draw(_exact_affine(np.array(pts)))
    return P, _drop_bad_segments(P, _segs(segs))


def _egcd(a: int, b: int):
    if b == 0:
        return a, 1, 0
    g, x, y = _egcd(b, a % b)
    return g, y, x - (a // b) * y


@st.composite
def concurrent_segments(draw):
    """3+ segments through one common point.

    ``exact``: the common point is representable (symmetric lattice endpoints).
    otherwise: the common point is (1/3, 1/3) (not representable): lines
    a*x + b*y = (a+b)/3 with a + b divisible by 3 and integer endpoints on
    either side of the point.
    """
    exact = draw(st.booleans())
    k = draw(st.integers(3, 6))
    pts: list[tuple[int, int]] = []
    segs: list[tuple[int, int]] = []
    if exact:
        cx, cy = draw(st.integers(-5, 5)), draw(st.integers(-5, 5))
        dirs = draw(
            st.lists(
                st.tuples(st.integers(-4, 4), st.integers(-4, 4)).filter(lambda v: v != (0, 0)),
                min_size=k,
                max_size=k,
                unique=True,
            )
        )
        seen = set()
        for vx, vy in dirs:
            g = math.gcd(vx, vy)
            key = (vx // g, vy // g)
            if key in seen or (-key[0], -key[1]) in seen:
                continue
            seen.add(key)
            a = len(pts)
            pts.append((cx + vx, cy + vy))
            pts.append((cx - vx, cy - vy))
            segs.append((a, a + 1))
        if draw(st.booleans()):
            pts.append((cx, cy))  # the centre is also an input point
    else:
        seen = set()
        for a_ in range(-6, 7):
            for b_ in range(-6, 7):
                if (
                    (a_ or b_)
                    and (a_ + b_) % 3 == 0
                    and math.gcd(a_, b_) == 1
                    and (b_, -a_) not in seen
                    and (-b_, a_) not in seen
                ):
                    seen.add((b_, -a_))
        cands = sorted(seen)
        chosen = draw(st.lists(st.sampled_from(cands), min_size=k, max_size=k, unique=True))
        for a_, b_ in ((-d[1], d[0]) for d in chosen):
            c = (a_ + b_) // 3
            g, u, v = _egcd(a_, b_)
            # g == +-1: base solution of a x + b y = c
            x0, y0 = u * c * g, v * c * g
            # points (x0 + t*b, y0 - t*a); parameter of (1/3, 1/3): t* from x
            tstar = (1 / 3 - x0) / b_ if b_ else (y0 - 1 / 3) / a_
            t1 = math.floor(tstar) - draw(st.integers(0, 2))
            t2 = math.ceil(tstar) + draw(st.integers(0, 2))
            i = len(pts)
            pts.append((x0 + t1 * b_, y0 - t1 * a_))
            pts.append((x0 + t2 * b_, y0 - t2 * a_))
            segs.append((i, i + 1))
    pts.extend(draw(st.lists(st.tuples(st.integers(-8, 8), st.integers(-8, 8)), max_size=6)))
    # deduplicate endpoints shared by construction is fine (duplicates merge)
    P = draw(_exact_affine(np.array(pts)))
    return P, _drop_bad_segments(P, _segs(segs))


@st.composite
def tiny_inputs(draw):
    """0, 1, 2 points, all collinear, all duplicates (expect 0 triangles)."""
    kind = draw(st.sampled_from(["n0", "n1", "n2", "collinear", "alldup"]))
    if kind == "n0":
        return np.zeros((0, 2)), _segs([])
    if kind == "n1":
        return np.array([[draw(st.floats(-1e6, 1e6)), draw(st.floats(-1e6, 1e6))]]), _segs([])
    if kind == "n2":
        p = np.array([[0.0, 0.0], [draw(st.integers(-5, 5)), draw(st.integers(1, 5))]], dtype=np.float64)
        P = draw(_exact_affine(p))
        return P, _segs([(0, 1)] if draw(st.booleans()) else [])
    if kind == "collinear":
        k = draw(st.integers(3, 30))
        dx, dy = draw(st.sampled_from([(1, 0), (0, 1), (1, 1), (3, -2)]))
        ts = draw(st.lists(st.integers(-50, 50), min_size=k, max_size=k))
        P = draw(_exact_affine(np.array([(t * dx, t * dy) for t in ts])))
        segs = draw(st.lists(st.tuples(st.integers(0, k - 1), st.integers(0, k - 1)), max_size=5))
        return P, _drop_bad_segments(P, _segs(segs))
    k = draw(st.integers(2, 10))
    p = np.array([[draw(st.floats(-1e3, 1e3)), draw(st.floats(-1e3, 1e3))]] * k)
    return p, _segs([])


@st.composite
def lattices(draw, max_side: int = 14):
    """Shuffled integer grid (all cocircular), optional grid-line/diagonal segments."""
    kx = draw(st.integers(2, max_side))
    ky = draw(st.integers(2, max_side))
    g = np.array([(x, y) for x in range(kx) for y in range(ky)])
    perm = np.random.default_rng(draw(st.integers(0, 2**32 - 1))).permutation(len(g))
    g = g[perm]
    pos = {tuple(p): i for i, p in enumerate(g.tolist())}
    segs = []
    for _ in range(draw(st.integers(0, 4))):
        a = (draw(st.integers(0, kx - 1)), draw(st.integers(0, ky - 1)))
        b = (draw(st.integers(0, kx - 1)), draw(st.integers(0, ky - 1)))
        segs.append((pos[a], pos[b]))
    P = draw(_exact_affine(g))
    return P, _drop_bad_segments(P, _segs(segs))


@st.composite
def utm_like(draw, max_points: int = 150):
    """Coordinates near (5e5, 5e6) on a 0.1 mm grid (inexact decimal spacing)."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n = draw(st.integers(3, max_points))
    span = draw(st.sampled_from([20, 1000, 100000]))  # in units of 0.1 mm
    ij = rng.integers(0, span, (n, 2))
    x0 = 500000.0 + draw(st.integers(0, 999))
    y0 = 5000000.0 + draw(st.integers(0, 999))
    pts = np.column_stack([x0 + ij[:, 0] * 1e-4, y0 + ij[:, 1] * 1e-4])
    m = draw(st.integers(0, 10))
    segs = rng.integers(0, n, (m, 2))
    return pts, _drop_bad_segments(pts, segs)


@st.composite
def with_duplicates(draw, base):
    """Insert exact copies of some points at random positions (+ -0.0 twins)."""
    pts, segs = draw(base)
    n = len(pts)
    if n == 0:
        return pts, segs
    k = draw(st.integers(1, max(1, n // 2)))
    src = draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k))
    new = pts[src].copy()
    if draw(st.booleans()):
        new = np.where(new == 0.0, -0.0, new)
    allp = np.vstack([pts, new])
    perm = np.asarray(draw(st.permutations(list(range(len(allp))))))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    P = allp[perm]
    # old segments renumbered; some extra segments using the duplicates
    S = inv[segs] if len(segs) else _segs([])
    extra = [(int(inv[n + i]), int(inv[draw(st.integers(0, n - 1))])) for i in range(min(k, 3)) if draw(st.booleans())]
    S = np.vstack([S, _segs(extra)]) if extra else S
    return P, _drop_bad_segments(P, S)


@st.composite
def with_z(draw, base):
    pts, segs = draw(base)
    z = np.random.default_rng(draw(st.integers(0, 2**32 - 1))).random(len(pts)) * 100.0
    return np.column_stack([pts, z]) if len(pts) else np.zeros((0, 3)), segs


def pslgs():
    """Any of the above (the main property-test input)."""
    base = st.one_of(
        general_position(),
        crossing_segments(),
        collinear_runs(),
        points_on_segments(),
        overlapping_segments(),
        concurrent_segments(),
        tiny_inputs(),
        lattices(),
        utm_like(),
    )
    return st.one_of(base, with_duplicates(base))
