"""``engine="chew"``: Chew's divide-and-conquer CDT (1989, sections 2-5).

Same contract as the default engine: every result passes the exact checker;
in general position both engines give the same CDT (it is unique there); on
graphs with crossings or points on segments both see the same resolved graph
(the chew engine resolves them with the default engine's preprocessing), so
the checker must say the same about both.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import breakline
from tests.checker import cdt_checker as C
from tests.checker import strategies as S
from tests.core.test_triangulate_cases import case_files, read_case

FAST = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)


def edge_set(res) -> set[tuple[int, int]]:
    t = res.triangles.astype(np.int64)
    e = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return set(map(tuple, np.unique(e, axis=0).tolist()))


def chew(points, segments=None):
    return breakline.triangulate(points, segments, engine="chew")


@FAST
@given(S.non_crossing_general())
def test_same_cdt_as_incremental_in_general_position(case):
    pts, segs = case
    a = breakline.triangulate(pts, segs if len(segs) else None)
    b = chew(pts, segs if len(segs) else None)
    C.check_cdt(pts, segs, b)
    assert edge_set(a) == edge_set(b)
    assert sorted(map(tuple, a.constrained_edges.tolist())) == sorted(map(tuple, b.constrained_edges.tolist()))


@FAST
@given(S.stacked_breaklines())
def test_stacked_breaklines_same_cdt_as_incremental(case):
    # Most merges here keep a region one half alone has vertices in and move
    # its two infinite vertices to the merged strip's side (chew/strips.hpp).
    pts, segs = case
    a = breakline.triangulate(pts, segs, engine="incremental")
    b = chew(pts, segs)
    C.check_cdt(pts, segs, b)
    assert edge_set(a) == edge_set(b)


@FAST
@given(
    st.one_of(
        S.pslgs(),
        S.collinear_runs(),
        S.points_on_segments(),
        S.overlapping_segments(),
        S.concurrent_segments(),
        S.tiny_inputs(),
        S.lattices(),
        S.utm_like(),
        S.with_duplicates(S.pslgs()),
    )
)
def test_every_degenerate_kind_gives_what_the_default_engine_gives(case):
    pts, segs = case
    seg_arg = segs if len(segs) else None
    a = breakline.triangulate(pts, seg_arg)
    b = chew(pts, seg_arg)
    # the same resolved graph: vertices, constraint pieces, duplicates, crossings
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.vertex_map.tolist() == b.vertex_map.tolist()
    assert sorted(map(tuple, a.constrained_edges.tolist())) == sorted(map(tuple, b.constrained_edges.tolist()))
    assert a.triangles.shape == b.triangles.shape
    assert C.cdt_violations(pts, segs, b) == C.cdt_violations(pts, segs, a) == []


@FAST
@given(S.with_z(S.pslgs()))
def test_z_is_carried(case):
    pts, segs = case
    a = breakline.triangulate(pts, segs if len(segs) else None)
    b = chew(pts, segs if len(segs) else None)
    np.testing.assert_array_equal(a.vertices, b.vertices)


@pytest.mark.parametrize("path", case_files() or [None], ids=lambda p: p.stem if p else "absent")
def test_public_case(path):
    if path is None:
        pytest.skip("public cases not found (../shared/cases)")
    xy, segs = read_case(path)
    segs = segs[segs[:, 0] != segs[:, 1]] if len(segs) else segs
    res = chew(xy, segs if len(segs) else None)
    C.check_cdt(xy, segs, res)


def test_lattice_with_diagonal_and_row_constraints():
    k = 120
    g = np.stack(np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float)), axis=-1).reshape(-1, 2)
    order = np.random.default_rng(4).permutation(len(g))
    pts = g[order]
    where = np.empty(len(g), dtype=np.int64)
    where[order] = np.arange(len(g))
    segs = [(where[i * k + 3], where[i * k + k - 4]) for i in range(5, k - 5, 7)]  # whole rows
    segs += [(where[0], where[(k - 1) * k + (k - 1)])]  # the main diagonal (through k - 2 vertices)
    segs = np.array(segs)
    res = chew(pts, segs)
    C.check_cdt(pts, segs, res)


def test_nested_constraints_that_every_delaunay_edge_crosses():
    # the adversarial generator of bench/inputs.py, small: nested breaklines
    m = 300
    j = np.arange(m, dtype=float)
    ends = np.empty((2 * m, 2))
    ends[0::2] = np.column_stack([-1.0 - j * 0.01, j * 1e-5])
    ends[1::2] = np.column_stack([1001.0 + j * 0.01, j * 1e-5])
    rng = np.random.default_rng(3)
    rows = [np.column_stack([np.sort(rng.uniform(0, 1000, m)), np.full(m, y)]) for y in (1.0, -1.0)]
    pts = np.concatenate([ends, *rows])
    segs = np.column_stack([2 * np.arange(m), 2 * np.arange(m) + 1])
    a = breakline.triangulate(pts, segs, engine="incremental")
    b = chew(pts, segs)
    C.check_cdt(pts, segs, b)
    assert edge_set(a) == edge_set(b)
    # the default, "auto", sees the segments cross far more than 2 (n + m)
    # Delaunay edges and starts over with divide and conquer
    c = breakline.triangulate(pts, segs)
    assert (a.engine, b.engine, c.engine) == ("incremental", "chew", "chew")
    assert edge_set(c) == edge_set(a)


def test_auto_stays_incremental_on_terrain_like_input():
    rng = np.random.default_rng(12)
    pts = rng.random((5000, 2)) * 1000.0
    # 40 breaklines of 30 short segments each (neighbouring vertices 3 m apart)
    lines = [
        np.column_stack([100 + 3.0 * np.arange(30), np.full(30, 20.0 * k + 7) + rng.random(30)]) for k in range(40)
    ]
    first = len(pts)
    pts = np.concatenate([pts, *lines])
    segs = np.array([[first + 30 * k + i, first + 30 * k + i + 1] for k in range(40) for i in range(29)])
    auto = breakline.triangulate(pts, segs)
    inc = breakline.triangulate(pts, segs, engine="incremental")
    assert auto.engine == "incremental"
    assert np.array_equal(auto.triangles, inc.triangles)
    C.check_cdt(pts, segs, auto)


def test_huge_and_tiny_coordinates():
    rng = np.random.default_rng(9)
    for scale, offset in [(1e-3, 5e5), (1e-200, 0.0), (1e200, -1e200)]:
        pts = rng.random((2000, 2)) * scale + offset
        segs = np.array([[i, i + 1000] for i in range(0, 40, 3)])
        res = chew(pts, segs)
        C.check_cdt(pts, segs, res)


def test_unknown_engine_is_refused():
    with pytest.raises(ValueError, match="unknown engine"):
        breakline.triangulate(np.array([[0, 0], [1, 0], [0, 1]], dtype=float), engine="sweep")


@pytest.mark.slow
def test_lattice_1000x1000():
    """1e6 cocircular points, shuffled: every triangle half a unit square, locally Delaunay."""
    from tests.core.test_triangulate_cases import _lattice, _lattice_vectorised_checks

    g = _lattice(1000, seed=1)
    _lattice_vectorised_checks(g, chew(g))
