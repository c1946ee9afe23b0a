"""``engine="chew"``: the divide-and-conquer engine (Chew 1989, sections 2-5).

For now it takes point sets only. Every result passes the exact checker, and
in general position it is the same triangulation as the default engine (the
Delaunay triangulation is unique there). Degenerate point sets (duplicates,
collinear runs, cocircular lattices, huge coordinates) are normal input.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import breakline
import cdt_checker as C
import strategies as S

FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def edge_set(res) -> set[tuple[int, int]]:
    t = res.triangles.astype(np.int64)
    e = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return set(map(tuple, np.unique(e, axis=0).tolist()))


def chew(points):
    res = breakline.triangulate(points, engine="chew")
    C.check_cdt(points, np.empty((0, 2), dtype=np.int64), res)
    return res


@FAST
@given(S.general_position(max_segments=0))
def test_same_triangulation_as_incremental_in_general_position(case):
    pts, _ = case
    assert edge_set(chew(pts)) == edge_set(breakline.triangulate(pts))


@FAST
@given(st.one_of(S.lattices(), S.utm_like(), S.tiny_inputs(), S.collinear_runs(), S.with_duplicates(S.lattices())))
def test_degenerate_point_sets(case):
    pts, _ = case
    chew(pts)


def test_shuffled_lattice_and_huge_coordinates():
    rng = np.random.default_rng(3)
    g = np.stack(np.meshgrid(np.arange(60.0), np.arange(45.0)), axis=-1).reshape(-1, 2)
    rng.shuffle(g)
    res = chew(g)
    assert res.triangles.shape[0] == 2 * (60 - 1) * (45 - 1)  # every cell split once
    utm = np.array([500_000.0, 5_000_000.0]) + rng.random((3000, 2)) * 1e-3
    assert edge_set(chew(utm)) == edge_set(breakline.triangulate(utm))


def test_vertex_map_and_z_like_incremental():
    pts = np.array([[0, 0, 1], [2, 0, 2], [0, 1, 3], [2, 0, 9], [1.5, 1.25, 4]], dtype=float)
    a = breakline.triangulate(pts)
    b = breakline.triangulate(pts, engine="chew")
    assert b.vertex_map.tolist() == a.vertex_map.tolist() == [0, 1, 2, 1, 4]
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert edge_set(a) == edge_set(b)


def test_segments_are_refused_with_a_clear_error():
    pts = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=float)
    with pytest.raises(ValueError, match="engine 'chew' does not take segments"):
        breakline.triangulate(pts, [[0, 3]], engine="chew")
    with pytest.raises(ValueError, match="unknown engine"):
        breakline.triangulate(pts, engine="sweep")
