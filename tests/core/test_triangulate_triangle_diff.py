"""Differential tests against Shewchuk's Triangle (``triangle`` package, ``pcQ``).

Inputs are in general position (random floats, segments that neither cross nor
touch, no point on a segment), where the CDT is unique -- unless four points
happen to be cocircular, which is checked exactly and then ``assume``d away.
Both results must then have identical undirected edge sets.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

import breakline  # must fail loudly when the package is missing
from tests.checker import cdt_checker as C
from tests.checker import strategies as S

triangle = pytest.importorskip("triangle")  # reference implementation (test extra)


def _edges(tris) -> set[tuple[int, int]]:
    t = np.asarray(tris, dtype=np.int64)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    e.sort(axis=1)
    return set(map(tuple, np.unique(e, axis=0).tolist())) if len(e) else set()


def _unique_cdt(ref: C.Result) -> bool:
    """No unconstrained interior edge is cocircular (then the CDT is unique)."""
    ex = C.ExactCoords(ref.vertices)
    cons = {tuple(sorted(e)) for e in ref.constrained_edges.tolist()}
    T = ref.triangles.astype(np.int64)
    A, B, Cc, D = [], [], [], []
    for t in range(len(T)):
        for i in range(3):
            u = int(ref.neighbors[t, i])
            if u < t:
                continue
            b, c = int(T[t, (i + 1) % 3]), int(T[t, (i + 2) % 3])
            if (min(b, c), max(b, c)) in cons:
                continue
            A.append(T[t, i])
            B.append(b)
            Cc.append(c)
            D.append(int(T[u].sum()) - b - c)
    if not A:
        return True
    return bool((C.incircle_signs(ex, A, B, Cc, D) != 0).all())


def _compare(pts, segs, *, in_hypothesis=True):
    ref = C.triangle_reference(pts, segs)
    C.check_cdt(pts, segs, ref)  # the reference itself is a valid CDT
    if in_hypothesis:
        assume(_unique_cdt(ref))
    elif not _unique_cdt(ref):
        pytest.skip("cocircular points: CDT not unique")
    res = breakline.triangulate(pts, segs if len(segs) else None)
    assert len(res.vertices) == len(pts)
    got, want = _edges(res.triangles), _edges(ref.triangles)
    assert got == want, f"edges only in breakline: {sorted(got - want)[:5]}, only in Triangle: {sorted(want - got)[:5]}"
    got_c = {tuple(sorted(e)) for e in np.asarray(res.constrained_edges).tolist()}
    want_c = {tuple(sorted(e)) for e in ref.constrained_edges.tolist()}
    assert got_c == want_c


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(S.non_crossing_general())
def test_same_edges_as_triangle(case):
    _compare(*case)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_same_edges_as_triangle_large(seed):
    rng = np.random.default_rng(seed)
    n = 50000
    pts = rng.random((n, 2)) * 1e4 + (3e5, 4e6)
    # non-crossing segments: edges of a coarse Delaunay triangulation of a subset
    sub = rng.choice(n, 400, replace=False)
    dt = triangle.triangulate({"vertices": pts[sub]}, "Q")
    e = np.array(sorted(_edges(dt["triangles"])))
    segs = sub[e[rng.permutation(len(e))[:200]]]
    # long segments may pass exactly through other points only with probability ~0
    _compare(pts, segs, in_hypothesis=False)
