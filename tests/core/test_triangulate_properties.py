"""Property tests: ``breakline.triangulate`` returns the exact CDT on every PSLG kind.

Every result is verified by the independent exact checker (``cdt_checker``):
CCW, manifold, neighbours, convex-hull coverage, constraint coverage, local
Delaunay of every unconstrained edge, vertex_map semantics and correctly rounded
intersection vertices.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import breakline  # must fail loudly when the package is missing
from tests.checker import cdt_checker as C
from tests.checker import strategies as S

FAST = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
MANY = settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)


def run_and_check(points, segments):
    res = breakline.triangulate(points, segments)
    C.check_cdt(points, segments, res)
    return res


def _seg_arg(segs):
    return segs if len(segs) else None


@MANY
@given(S.pslgs())
def test_any_pslg(case):
    pts, segs = case
    run_and_check(pts, segs)


@FAST
@given(S.general_position())
def test_general_position(case):
    run_and_check(*case)


@FAST
@given(S.crossing_segments())
def test_crossing_segments(case):
    pts, segs = case
    res = run_and_check(pts, segs)
    # at least as many vertices as distinct inputs (crossings add some)
    assert len(res.vertices) >= len(pts)


@FAST
@given(S.collinear_runs())
def test_collinear_runs(case):
    run_and_check(*case)


@FAST
@given(S.points_on_segments())
def test_points_on_segments(case):
    pts, segs = case
    res = run_and_check(pts, segs)
    # all exact incidences, no crossing between different lines is guaranteed
    # absent, so only check: no vertex was added for lattice points on segments
    assert len(res.vertices) >= len(pts)


@FAST
@given(S.overlapping_segments())
def test_overlapping_segments(case):
    pts, segs = case
    res = run_and_check(pts, segs)
    assert len(res.vertices) == len(pts)  # all segments on one line: nothing can cross


@FAST
@given(S.concurrent_segments())
def test_concurrent_segments(case):
    run_and_check(*case)


@FAST
@given(S.tiny_inputs())
def test_tiny_inputs(case):
    pts, segs = case
    res = run_and_check(pts, _seg_arg(segs))
    assert len(res.triangles) == 0


@FAST
@given(S.lattices())
def test_lattices(case):
    pts, segs = case
    res = run_and_check(pts, _seg_arg(segs))
    kx = len(np.unique(pts[:, 0]))
    ky = len(np.unique(pts[:, 1]))
    if len(res.vertices) == len(pts):  # no crossing vertices
        assert len(res.triangles) == 2 * (kx - 1) * (ky - 1)


@FAST
@given(S.utm_like())
def test_utm_like(case):
    run_and_check(*case)


@FAST
@given(S.with_duplicates(S.pslgs()))
def test_duplicates(case):
    pts, segs = case
    res = run_and_check(pts, segs)
    vm = np.asarray(res.vertex_map)
    assert np.all(vm <= np.arange(len(pts)))


@FAST
@given(S.with_z(S.pslgs()))
def test_3d_points_keep_z(case):
    pts, segs = case
    res = run_and_check(pts, segs)
    V = np.asarray(res.vertices)
    assert V.shape[1] == 3
    assert np.array_equal(V[: len(pts)], pts)


@FAST
@given(S.pslgs())
def test_deterministic(case):
    pts, segs = case
    a = breakline.triangulate(pts, segs)
    b = breakline.triangulate(pts.copy(), segs.copy())
    for name in ("vertices", "triangles", "constrained_edges", "vertex_map", "neighbors"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def _geometric_triangles(res):
    V = np.asarray(res.vertices)[:, :2]
    out = set()
    for t in np.asarray(res.triangles).tolist():
        k = [tuple(V[v]) for v in t]
        i = k.index(min(k))  # rotate: orientation preserved
        out.add(tuple(k[i:] + k[:i]))
    return out


@pytest.mark.slow
@MANY
@given(S.non_crossing_general(), st.integers(0, 2**32 - 1))
def test_input_order_does_not_matter_in_general_position(case, seed):
    """In general position the CDT is unique: permuting inputs gives the same triangles."""
    pts, segs = case
    perm = np.random.default_rng(seed).permutation(len(pts))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    a = run_and_check(pts, segs)
    p2, s2 = pts[perm], (inv[segs] if len(segs) else segs)
    s2 = s2[:, ::-1] if len(s2) and seed % 2 else s2  # reversed segment direction too
    b = run_and_check(p2, s2)
    assert _geometric_triangles(a) == _geometric_triangles(b)


@pytest.mark.slow
@MANY
@given(S.crossing_segments(), st.integers(0, 2**32 - 1))
def test_crossing_result_independent_of_segment_order(case, seed):
    """Intersection vertices are correctly rounded -> independent of segment order."""
    pts, segs = case
    a = run_and_check(pts, segs)
    s2 = segs[np.random.default_rng(seed).permutation(len(segs))]
    b = run_and_check(pts, s2)
    va = {tuple(v) for v in np.asarray(a.vertices)[len(pts) :, :2].tolist()}
    vb = {tuple(v) for v in np.asarray(b.vertices)[len(pts) :, :2].tolist()}
    assert va == vb
