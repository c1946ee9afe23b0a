"""The CDT checker must accept correct results and reject every kind of corruption.

Runs WITHOUT breakline: valid results come from the ``triangle`` package
(Shewchuk's Triangle, ``pcQ`` = CDT of the convex hull) and are then corrupted.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.checker import cdt_checker as C

pytest.importorskip("triangle")  # the checker's own tests need the reference

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _kinds(msgs):
    return {m.split("]")[0].lstrip("[") for m in msgs}


def _rebuild(r: C.Result) -> C.Result:
    r = copy.deepcopy(r)
    r.neighbors = C.neighbors_from_triangles(r.triangles)
    return r


@pytest.fixture
def general():
    """Random points in general position, two non-crossing constraints."""
    rng = np.random.default_rng(12345)
    pts = rng.random((300, 2))
    # two short segments far apart, not crossing each other
    pts[0] = (0.1, 0.1)
    pts[1] = (0.4, 0.3)
    pts[2] = (0.6, 0.8)
    pts[3] = (0.9, 0.6)
    segs = np.array([[0, 1], [2, 3]])
    return pts, segs, C.triangle_reference(pts, segs)


@pytest.fixture
def lattice():
    """Integer 12x9 lattice (cocircular everywhere), shuffled, one diagonal constraint."""
    g = np.array([(x, y) for x in range(12) for y in range(9)], dtype=np.float64)
    rng = np.random.default_rng(7)
    g = g[rng.permutation(len(g))]
    a = int(np.nonzero((g == (0, 0)).all(1))[0][0])
    b = int(np.nonzero((g == (8, 8)).all(1))[0][0])
    segs = np.array([[a, b]])
    return g, segs, C.triangle_reference(g, segs)


# ---------------------------------------------------------------- valid inputs


def test_valid_general(general):
    pts, segs, ref = general
    assert len(ref.constrained_edges) >= 2
    C.check_cdt(pts, segs, ref)


def test_valid_lattice_with_points_on_constraint(lattice):
    pts, segs, ref = lattice
    # the diagonal (0,0)-(8,8) passes through 7 lattice points -> 8 constrained pieces
    assert len(ref.constrained_edges) == 8
    C.check_cdt(pts, segs, ref)


def test_valid_crossing_with_rounded_steiner_points():
    rng = np.random.default_rng(3)
    pts = rng.random((400, 2))
    segs = rng.integers(0, 400, (25, 2))
    segs = segs[segs[:, 0] != segs[:, 1]]
    ref = C.triangle_reference(pts, segs)
    assert len(ref.vertices) > 400  # crossings created Steiner vertices
    # Triangle's intersection points are NOT always correctly rounded: accepted
    # within the tolerance, rejected by the strict rounding check
    C.check_cdt(pts, segs, ref, exact_steiner=False)
    assert "steiner" in _kinds(C.cdt_violations(pts, segs, ref, exact_steiner=True))


def test_crossings_closer_than_the_tolerance():
    # Crossings 1x3 and 2x3 of these four UTM segments are 5e-12 apart, so the
    # tolerant chain search may route a segment through its neighbour's
    # crossing; the Steiner check must still accept the engine's correct
    # vertices, and reject a vertex its edges claim for the wrong pair. The
    # triangulation keeps the two crossings as separate vertices (the engine
    # now snaps crossings this close into one), kept as data
    # (tests/data/checker-crossings-5e-12-apart.npz): it is still a valid CDT.
    import breakline

    data = np.load(Path(__file__).resolve().parents[1] / "data" / "checker-crossings-5e-12-apart.npz")
    pts, segs = data["points"], data["segments"]
    fields = {f.name for f in dataclasses.fields(breakline.Triangulation)}
    res = breakline.Triangulation(**{k: (str(data[k]) if k == "engine" else data[k]) for k in fields})
    assert len(res.vertices) == 10  # four crossings
    C.check_cdt(pts, segs, res)
    # Edges around vertex 8 (the 2x3 crossing) claimed for segments 1 and 3
    # instead: 8 is not the rounded 1x3 crossing (vertex 9 is).
    ces = np.array(res.constrained_edge_segment)
    at8 = (res.constrained_edges[:, 0] == 8) | (res.constrained_edges[:, 1] == 8)
    ces[at8 & (ces == 2)] = 1
    bad = dataclasses.replace(res, constrained_edge_segment=ces)
    assert "steiner" in _kinds(C.cdt_violations(pts, segs, bad))
    # The engine now merges the two crossings: fewer vertices, still valid.
    now = breakline.triangulate(pts, segs)
    assert len(now.vertices) < 10
    C.check_cdt(pts, segs, now)


def test_exact_steiner_accepts_correctly_rounded_point():
    # diagonals of a quad crossing at a non-representable point
    pts = np.array([[0.0, 0.0], [3.0, 1.0], [2.0, 3.0], [0.0, 1.0]])
    segs = np.array([[0, 2], [1, 3]])  # cross at (2/3, 1)
    ref = C.triangle_reference(pts, segs)
    assert len(ref.vertices) == 5
    ex = C.ExactCoords(ref.vertices)
    x, y = C._exact_intersection(ex, np.arange(4), segs[0], segs[1])
    ref.vertices[4] = (x, y)  # correctly rounded exact intersection
    C.check_cdt(pts, segs, ref, exact_steiner=True)
    # one ulp off in x: still within the tolerance, but not correctly rounded
    bad = copy.deepcopy(ref)
    bad.vertices[4, 0] = np.nextafter(x, 10.0)
    assert C.cdt_violations(pts, segs, bad, exact_steiner=False) == []
    assert "steiner" in _kinds(C.cdt_violations(pts, segs, bad, exact_steiner=True))
    # far off (1e-9 relative): no longer on the segment
    far = copy.deepcopy(ref)
    far.vertices[4] = (x * (1 + 1e-9), y)
    assert {"segment-coverage", "constrained-on-segment"} <= _kinds(
        C.cdt_violations(pts, segs, far, exact_steiner=False)
    )


def test_valid_degenerate_results():
    empty = C.Result(
        vertices=np.zeros((0, 2)),
        triangles=np.zeros((0, 3), np.int32),
        constrained_edges=np.zeros((0, 2), np.int32),
        vertex_map=np.zeros(0, np.int32),
        neighbors=np.zeros((0, 3), np.int32),
    )
    C.check_cdt(np.zeros((0, 2)), None, empty)
    col = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0], [1.0, 1.0]])
    r = C.Result(
        col.copy(),
        np.zeros((0, 3), np.int32),
        np.zeros((0, 2), np.int32),
        np.array([0, 1, 2, 1], np.int32),
        np.zeros((0, 3), np.int32),
    )
    C.check_cdt(col, None, r)
    # 0 triangles for a non-degenerate input is wrong
    tri3 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    r3 = C.Result(
        tri3.copy(),
        np.zeros((0, 3), np.int32),
        np.zeros((0, 2), np.int32),
        np.arange(3, dtype=np.int32),
        np.zeros((0, 3), np.int32),
    )
    assert "degenerate" in _kinds(C.cdt_violations(tri3, None, r3))
    # wrong vertex_map in a degenerate result
    r.vertex_map = np.array([0, 1, 2, 3], np.int32)
    assert "vertex-map" in _kinds(C.cdt_violations(col, None, r))


def test_duplicates_mapping(general):
    pts, segs, ref = general
    # input with duplicates of points 5 and 7 appended (and a -0.0 variant)
    pts2 = np.vstack([pts, pts[5], pts[7], pts[5]])
    n = len(pts)
    res = C.Result(
        vertices=np.vstack([ref.vertices[:n], pts[[5, 7, 5]], ref.vertices[n:]]),
        triangles=ref.triangles.copy(),
        constrained_edges=ref.constrained_edges.copy(),
        vertex_map=np.concatenate([np.arange(n), [5, 7, 5]]).astype(np.int32),
        neighbors=ref.neighbors.copy(),
    )
    assert len(ref.vertices) == n  # no Steiner vertices in this fixture
    C.check_cdt(pts2, segs, res)
    bad = copy.deepcopy(res)
    bad.vertex_map[n + 2] = n  # mapped to the later duplicate, not the first
    assert "vertex-map" in _kinds(C.cdt_violations(pts2, segs, bad))
    bad = copy.deepcopy(res)
    bad.vertex_map[n] = n  # not merged at all
    assert {"vertex-map", "distinct-vertices"} <= _kinds(C.cdt_violations(pts2, segs, bad))
    bad = copy.deepcopy(res)
    bad.triangles[bad.triangles == 5] = n  # triangles use the merged duplicate
    k = _kinds(C.cdt_violations(pts2, segs, bad))
    assert "canonical-only" in k


def test_zero_signed_duplicates():
    # -0.0 == 0.0: the same point, must be merged
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-0.0, 0.0]])
    ref = C.triangle_reference(pts[:3])
    res = C.Result(pts.copy(), ref.triangles, ref.constrained_edges, np.array([0, 1, 2, 0], np.int32), ref.neighbors)
    C.check_cdt(pts, None, res)
    res.vertex_map = np.arange(4, dtype=np.int32)
    assert "vertex-map" in _kinds(C.cdt_violations(pts, None, res))


# ---------------------------------------------------------------- corruptions


def test_flip_triangle_orientation(general):
    pts, segs, ref = general
    bad = copy.deepcopy(ref)
    bad.triangles[10] = bad.triangles[10][[0, 2, 1]]
    assert "ccw" in _kinds(C.cdt_violations(pts, segs, bad))
    bad = _rebuild(bad)
    assert "ccw" in _kinds(C.cdt_violations(pts, segs, bad))


def _flippable_edges(ref):
    """(t, i, t2) for interior edges whose quad is strictly convex."""
    ex = C.ExactCoords(ref.vertices)
    out = []
    for t in range(len(ref.triangles)):
        for i in range(3):
            t2 = int(ref.neighbors[t, i])
            if t2 < t:
                continue
            a = int(ref.triangles[t, i])
            b = int(ref.triangles[t, (i + 1) % 3])
            c = int(ref.triangles[t, (i + 2) % 3])
            d = int(sum(ref.triangles[t2]) - b - c)
            if C.orient_signs(ex, [a], [b], [d])[0] > 0 and C.orient_signs(ex, [a], [d], [c])[0] > 0:
                strict = C.incircle_signs(ex, [a], [b], [c], [d])[0] < 0
                out.append((t, i, t2, a, b, c, d, strict))
    return out


def _flip(ref, t, t2, a, b, c, d):
    bad = copy.deepcopy(ref)
    bad.triangles[t] = (a, b, d)
    bad.triangles[t2] = (a, d, c)
    return _rebuild(bad)


def test_flip_delaunay_edge(general):
    pts, segs, ref = general
    cons = {tuple(e) for e in np.sort(ref.constrained_edges, axis=1).tolist()}
    cand = [f for f in _flippable_edges(ref) if f[7] and (min(f[4], f[5]), max(f[4], f[5])) not in cons]
    assert cand
    for t, _i, t2, a, b, c, d, _ in cand[:20]:
        bad = _flip(ref, t, t2, a, b, c, d)
        msgs = C.cdt_violations(pts, segs, bad)
        assert _kinds(msgs) == {"delaunay"}, msgs


def test_flip_cocircular_edge_is_fine(lattice):
    # in a lattice both diagonals of a unit square are Delaunay
    pts, segs, ref = lattice
    cons = {tuple(e) for e in np.sort(ref.constrained_edges, axis=1).tolist()}
    cand = [f for f in _flippable_edges(ref) if not f[7] and (min(f[4], f[5]), max(f[4], f[5])) not in cons]
    assert cand
    t, _i, t2, a, b, c, d, _ = cand[0]
    C.check_cdt(pts, segs, _flip(ref, t, t2, a, b, c, d))


def test_flip_constrained_edge(lattice):
    pts, segs, ref = lattice
    cons = {tuple(e) for e in np.sort(ref.constrained_edges, axis=1).tolist()}
    cand = [f for f in _flippable_edges(ref) if (min(f[4], f[5]), max(f[4], f[5])) in cons]
    assert cand
    t, _i, t2, a, b, c, d, _ = cand[0]
    bad = _flip(ref, t, t2, a, b, c, d)
    # the constrained edge is no longer an edge of the triangulation
    assert "constrained-edges" in _kinds(C.cdt_violations(pts, segs, bad))


def test_drop_triangle(general):
    pts, segs, ref = general
    for t in (0, len(ref.triangles) // 2, len(ref.triangles) - 1):
        bad = copy.deepcopy(ref)
        bad.triangles = np.delete(bad.triangles, t, axis=0)
        bad = _rebuild(bad)
        k = _kinds(C.cdt_violations(pts, segs, bad))
        assert k & {"hull-boundary", "all-used", "hull-area", "constrained-edges"}, k


def test_drop_interior_triangle_keeps_vertices_used(lattice):
    pts, segs, ref = lattice
    # an interior triangle: all three neighbours exist
    t = int(np.nonzero((ref.neighbors >= 0).all(1))[0][0])
    bad = copy.deepcopy(ref)
    bad.triangles = np.delete(bad.triangles, t, axis=0)
    bad = _rebuild(bad)
    k = _kinds(C.cdt_violations(pts, segs, bad))
    assert {"hull-boundary", "hull-area"} <= k


def test_duplicate_triangle(general):
    pts, segs, ref = general
    bad = copy.deepcopy(ref)
    bad.triangles = np.vstack([bad.triangles, bad.triangles[3:4]])
    bad = _rebuild(bad)
    assert "edge-manifold" in _kinds(C.cdt_violations(pts, segs, bad))


def test_drop_constrained_edge(general, lattice):
    for pts, segs, ref in (general, lattice):
        for j in range(len(ref.constrained_edges)):
            bad = copy.deepcopy(ref)
            bad.constrained_edges = np.delete(bad.constrained_edges, j, axis=0)
            assert "segment-coverage" in _kinds(C.cdt_violations(pts, segs, bad))


def test_spurious_constrained_edge(general):
    pts, segs, ref = general
    bad = copy.deepcopy(ref)
    t = ref.triangles[50]
    bad.constrained_edges = np.vstack([bad.constrained_edges, [[t[0], t[1]]]]).astype(np.int32)
    assert "constrained-on-segment" in _kinds(C.cdt_violations(pts, segs, bad))
    bad2 = copy.deepcopy(ref)
    bad2.constrained_edges = np.vstack([bad2.constrained_edges, bad2.constrained_edges[:1]]).astype(np.int32)
    assert "constrained-edges" in _kinds(C.cdt_violations(pts, segs, bad2))


def test_constraint_missing_from_triangulation(general):
    """The plain Delaunay triangulation with the segment merely *listed* as constrained."""
    pts, _, _ = general
    dt = C.triangle_reference(pts)
    edges = {tuple(sorted(e)) for t in dt.triangles.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    a, b = next((a, b) for a in range(10, 300) for b in range(a + 1, 300) if (a, b) not in edges)
    segs = np.array([[a, b]])
    bad = copy.deepcopy(dt)
    bad.constrained_edges = np.array([[a, b]], np.int32)
    assert "constrained-edges" in _kinds(C.cdt_violations(pts, segs, bad))
    bad.constrained_edges = np.zeros((0, 2), np.int32)
    assert "segment-coverage" in _kinds(C.cdt_violations(pts, segs, bad))


def test_swap_neighbor(general):
    pts, segs, ref = general
    bad = copy.deepcopy(ref)
    t = int(np.nonzero((ref.neighbors >= 0).all(1))[0][0])
    bad.neighbors[t] = bad.neighbors[t][[1, 0, 2]]
    assert _kinds(C.cdt_violations(pts, segs, bad)) == {"neighbors"}
    bad = copy.deepcopy(ref)
    tb = int(np.nonzero((ref.neighbors == -1).any(1))[0][0])
    i = int(np.nonzero(ref.neighbors[tb] == -1)[0][0])
    bad.neighbors[tb, i] = 0 if tb != 0 else 1  # boundary edge given a neighbour
    assert _kinds(C.cdt_violations(pts, segs, bad)) == {"neighbors"}
    bad = copy.deepcopy(ref)
    j = int(np.nonzero(ref.neighbors[t] >= 0)[0][0])
    bad.neighbors[t, j] = -1  # interior edge claimed boundary
    assert _kinds(C.cdt_violations(pts, segs, bad)) == {"neighbors"}


def test_map_vertex_wrongly(general):
    pts, segs, ref = general
    bad = copy.deepcopy(ref)
    bad.vertex_map[17] = 16
    assert "vertex-map" in _kinds(C.cdt_violations(pts, segs, bad))
    bad = copy.deepcopy(ref)
    bad.vertex_map[17] = 18  # later index: also wrong
    assert "vertex-map" in _kinds(C.cdt_violations(pts, segs, bad))


def test_changed_input_vertex_and_types(general):
    pts, segs, ref = general
    bad = copy.deepcopy(ref)
    bad.vertices[4, 0] = np.nextafter(bad.vertices[4, 0], 2.0)
    assert "input-vertices" in _kinds(C.cdt_violations(pts, segs, bad))
    bad = copy.deepcopy(ref)
    bad.triangles = bad.triangles.astype(np.int64)
    assert "structure" in _kinds(C.cdt_violations(pts, segs, bad))
    bad = copy.deepcopy(ref)
    bad.triangles[0, 0] = len(bad.vertices)
    assert "index-range" in _kinds(C.cdt_violations(pts, segs, bad))


def test_collinear_hull_vertex_skipped():
    # square with a point exactly on its bottom side
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 0.0]])
    ref = C.triangle_reference(pts)
    C.check_cdt(pts, None, ref)
    # hull edge 0-1 jumps over vertex 4: vertex 4 unused + boundary != hull
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    bad = C.Result(
        pts.copy(), tris, np.zeros((0, 2), np.int32), np.arange(5, dtype=np.int32), C.neighbors_from_triangles(tris)
    )
    k = _kinds(C.cdt_violations(pts, None, bad))
    assert "all-used" in k
    # flat triangle 0-4-1 added: degenerate orientation
    tris2 = np.array([[0, 1, 2], [0, 2, 3], [0, 4, 1]], np.int32)
    bad2 = C.Result(
        pts.copy(), tris2, np.zeros((0, 2), np.int32), np.arange(5, dtype=np.int32), C.neighbors_from_triangles(tris2)
    )
    assert "ccw" in _kinds(C.cdt_violations(pts, None, bad2))
    # a valid triangulation using vertex 4 whose diagonal 1-3 may or may not be
    # Delaunay: the only possible complaint is "delaunay", and it must agree with
    # the exact in-circle test of that single interior edge pair
    tris3 = np.array([[0, 4, 3], [4, 1, 3], [1, 2, 3]], np.int32)
    other = C.Result(
        pts.copy(), tris3, np.zeros((0, 2), np.int32), np.arange(5, dtype=np.int32), C.neighbors_from_triangles(tris3)
    )
    k = _kinds(C.cdt_violations(pts, None, other))
    assert k <= {"delaunay"}


def test_overlapping_triangles_detected():
    # two triangulations of the same square stacked: every directed edge of the
    # hull occurs twice
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    tris = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]], np.int32)
    bad = C.Result(
        pts.copy(), tris, np.zeros((0, 2), np.int32), np.arange(4, dtype=np.int32), C.neighbors_from_triangles(tris)
    )
    assert "edge-manifold" in _kinds(C.cdt_violations(pts, None, bad))


def test_non_convex_union_detected():
    # "C" shaped union: the hull's notch is not covered
    pts = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 2], [3, 2], [3, 3], [0, 3]], dtype=np.float64)
    tris = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 7], [3, 4, 7], [4, 5, 6], [4, 6, 7]], np.int32)
    bad = C.Result(
        pts.copy(), tris, np.zeros((0, 2), np.int32), np.arange(8, dtype=np.int32), C.neighbors_from_triangles(tris)
    )
    k = _kinds(C.cdt_violations(pts, None, bad))
    assert {"hull-boundary", "hull-area"} <= k


# ---------------------------------------------------------------- predicates / hull


finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e30, max_value=1e30)
small_int = st.integers(-6, 6).map(float)


@SETTINGS
@given(st.lists(st.tuples(finite, finite), min_size=4, max_size=4), st.integers(0, 3))
def test_predicates_match_fractions(pts4, nudge):
    # make near-degenerate cases common: a nudged copy of a collinear/cocircular set
    arr = np.array(pts4, dtype=np.float64)
    ex = C.ExactCoords(arr)
    assert C.orient_signs(ex, [0], [1], [2])[0] == C.orient_exact(arr[0], arr[1], arr[2])
    assert C.incircle_signs(ex, [0], [1], [2], [3])[0] == C.incircle_exact(arr[0], arr[1], arr[2], arr[3])


@SETTINGS
@given(
    st.lists(st.tuples(small_int, small_int), min_size=4, max_size=4),
    st.integers(-3, 3),
    st.sampled_from([1e-300, 1e-5, 1.0, 3e5, 1e30, 1e150]),
)
def test_predicates_degenerate_scales(pts4, ulps, scale):
    arr = np.array(pts4, dtype=np.float64) * scale + scale * 7
    # perturb one coordinate by a few ulps
    x = arr[3, 0]
    for _ in range(abs(ulps)):
        x = np.nextafter(x, np.inf if ulps > 0 else -np.inf)
    arr[3, 0] = x
    ex = C.ExactCoords(arr)
    assert C.orient_signs(ex, [0], [1], [3])[0] == C.orient_exact(arr[0], arr[1], arr[3])
    assert C.incircle_signs(ex, [0], [1], [2], [3])[0] == C.incircle_exact(arr[0], arr[1], arr[2], arr[3])


def test_exact_coords_roundtrip():
    vals = np.array([[0.0, -0.0], [1e-310, 5e-324], [1.5, -3.25], [1e300, 0.1], [5e5 + 1e-4, 5e6 + 1e-4]])
    ex = C.ExactCoords(vals)
    for i in range(len(vals)):
        X, Y = ex.pt(i)
        assert Fraction(X, 2**ex.k) == Fraction(vals[i, 0])
        assert Fraction(Y, 2**ex.k) == Fraction(vals[i, 1])
    xo, _yo = ex.obj(np.arange(len(vals)))
    assert list(xo) == [ex.pt(i)[0] for i in range(len(vals))]


@SETTINGS
@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=3, max_size=25, unique=True))
def test_hull_with_collinear_matches_bruteforce(ptlist):
    arr = np.array(ptlist, dtype=np.float64)
    ex = C.ExactCoords(arr)
    hull = C._convex_hull_with_collinear(ex, np.arange(len(arr)))
    n = len(arr)
    all_collinear = all(C.orient_exact(arr[0], arr[1], arr[k]) == 0 for k in range(n))
    if all_collinear:
        assert hull == []
        return
    # a point is on the hull boundary iff some line through it has all points on one side;
    # brute force: it lies on a segment between two points p, q with all points left of or on pq
    on_boundary = set()
    for i, j in itertools.permutations(range(n), 2):
        if all(C.orient_exact(arr[i], arr[j], arr[k]) >= 0 for k in range(n)):
            for k in range(n):
                if C.orient_exact(arr[i], arr[j], arr[k]) == 0:
                    on_boundary.add(k)
    assert set(hull) == on_boundary and len(hull) == len(on_boundary)
    # CCW and consecutive: every hull edge keeps all points on its left
    for a, b in zip(hull, hull[1:] + hull[:1]):
        assert all(C.orient_exact(arr[a], arr[b], arr[k]) >= 0 for k in range(n))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(3, 60), st.integers(0, 8))
def test_random_reference_valid_and_corruptions_caught(seed, npts, nsegs):
    rng = np.random.default_rng(seed)
    pts = np.round(rng.random((npts, 2)) * 64) / 8  # coarse grid: many degeneracies
    pts = np.unique(pts, axis=0)
    pts = pts[rng.permutation(len(pts))]
    assume(len(pts) >= 3)
    ex = C.ExactCoords(pts)
    assume(any(C.orient_signs(ex, [0], [1], [k])[0] != 0 for k in range(2, len(pts))))
    # non-crossing segments: keep Delaunay edges of a first pass (they never cross)
    dt = C.triangle_reference(pts)
    edges = sorted(
        {tuple(sorted(e)) for t in dt.triangles.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    )
    pick = rng.permutation(len(edges))[:nsegs]
    segs = np.array([edges[i] for i in pick], dtype=np.int64).reshape(-1, 2)
    ref = C.triangle_reference(pts, segs)
    C.check_cdt(pts, segs, ref)
    # corruption: flip orientation of a random triangle
    bad = copy.deepcopy(ref)
    t = rng.integers(len(ref.triangles))
    bad.triangles[t] = bad.triangles[t][[1, 0, 2]]
    assert C.cdt_violations(pts, segs, bad)
    # corruption: drop a random triangle
    bad = _rebuild(ref)
    bad.triangles = np.delete(bad.triangles, t, axis=0)
    bad = _rebuild(bad)
    assert C.cdt_violations(pts, segs, bad)


def test_checker_speed_100k():
    import time

    rng = np.random.default_rng(0)
    pts = rng.random((60000, 2)) * 1e3 + 5e5
    ref = C.triangle_reference(pts)
    assert len(ref.triangles) > 100000
    t0 = time.perf_counter()
    C.check_cdt(pts, None, ref)
    assert time.perf_counter() - t0 < 30


def _dedupe(pts, segs):
    """Merge exact duplicates (Triangle crashes on them); renumber segments."""
    _, first, inv = np.unique(pts[:, :2], axis=0, return_index=True, return_inverse=True)
    inv = inv.ravel()
    keep = np.sort(first)
    newidx = {int(o): k for k, o in enumerate(keep)}
    remap = np.array([newidx[int(first[g])] for g in inv], dtype=np.int64)
    P = pts[keep]
    S = remap[segs] if len(segs) else segs
    if len(S):
        S = S[S[:, 0] != S[:, 1]]
        # Triangle inserts two near-identical intersection vertices for a segment
        # given twice; keep each undirected segment once
        S = np.unique(np.sort(S, axis=1), axis=0) if len(S) else S
    return P, S


@pytest.mark.parametrize(
    "strategy",
    # not concurrent_segments / crossing_segments: Triangle itself fails ("invalid
    # geometry") or loops forever on some of those; crossings are covered above
    ["collinear_runs", "points_on_segments", "overlapping_segments", "lattices", "utm_like"],
)
def test_triangle_on_degenerate_strategies_passes_checker(strategy):
    """Cross-validation of the checker: Triangle's results on every degenerate kind pass."""
    from tests.checker import strategies as S

    def no_proper_crossings(pts, segs):
        # Triangle's inexact intersection points can give flat triangles or make it
        # fail ("invalid geometry"), on UTM-like coordinates and on segments that
        # cross at an input point: keep only segments that do not properly cross
        kept = []
        for a, b in segs.tolist():
            ok = True
            for c, d in kept:
                o1, o2 = S._orient_f(pts[a], pts[b], pts[c]), S._orient_f(pts[a], pts[b], pts[d])
                o3, o4 = S._orient_f(pts[c], pts[d], pts[a]), S._orient_f(pts[c], pts[d], pts[b])
                if o1 * o2 < 0 and o3 * o4 < 0:
                    ok = False
                    break
            if ok:
                kept.append((a, b))
        return np.array(kept, dtype=np.int64).reshape(-1, 2)

    @settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck))
    @given(getattr(S, strategy)())
    def run(case):
        pts, segs = _dedupe(*case)
        segs = no_proper_crossings(pts, segs)
        ex = C.ExactCoords(pts)
        assume(len(pts) >= 3 and any(C.orient_signs(ex, [0], [1], [k])[0] != 0 for k in range(2, len(pts))))
        ref = C.triangle_reference(pts, segs)
        C.check_cdt(pts, segs, ref, exact_steiner=False)

    run()
