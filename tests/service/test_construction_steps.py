"""Steps of the surface build that skip work an input does not need, and must
not change a result: the duplicate check, the lazy survey TIN, the edge grid
that draping looks crossings up in."""

from __future__ import annotations

import numpy as np
import pytest

from breakline import Surface
from breakline._geometry import segment_intersections
from breakline.construction.checks import has_duplicate_xy
from breakline.construction.drape import Drape


def _has_duplicate_pairs(xy: np.ndarray) -> bool:
    o = np.lexsort((xy[:, 1], xy[:, 0]))
    s = xy[o]
    return bool(np.any(np.all(s[1:] == s[:-1], axis=1)))


def test_duplicate_check_is_exact():
    rng = np.random.default_rng(0)
    xy = rng.random((5000, 2))
    assert not has_duplicate_xy(xy)
    # many shared x (a lattice's columns), no shared point
    lattice = np.column_stack([np.repeat(np.arange(70.0), 70), np.tile(np.arange(70.0), 70)])
    assert not has_duplicate_xy(lattice)
    for case in (
        np.vstack([xy, xy[1234]]),
        np.vstack([lattice, lattice[99]]),
        np.array([[0.0, 1.0], [-0.0, 1.0]]),  # -0 is 0, as == says
        np.array([[2.0, 0.0], [2.0, -0.0], [3.0, 5.0]]),
    ):
        assert has_duplicate_xy(case) and _has_duplicate_pairs(case)
    assert not has_duplicate_xy(np.array([[2.0, 1.0], [2.0, 1.5], [2.5, 1.0]]))
    assert not has_duplicate_xy(np.empty((0, 2)))


def test_duplicates_still_merge():
    rng = np.random.default_rng(1)
    xyz = np.column_stack([rng.random((300, 2)) * 10, rng.random(300)])
    xyz = np.vstack([xyz, xyz[7] + [0, 0, 5.0]])
    s = Surface.from_points(xyz, duplicate_z="max")
    assert s.vertices.shape[0] == 300
    assert [c.kind for c in s.conflicts] == ["duplicate_z"]


def test_survey_tin_is_triangulated_only_when_used():
    rng = np.random.default_rng(2)
    d = Drape(np.column_stack([rng.random((500, 2)), rng.random(500)]))
    assert d._mesh is None
    assert d.triangles.shape[0] > 0 and d._mesh is not None
    few = Drape(np.zeros((2, 3)))
    assert few.triangles.shape == (0, 3) and few.vertices.shape == (2, 3)


def _brute_force(d: Drape, p: np.ndarray, q: np.ndarray):
    ea, eb = d.edges()
    return segment_intersections(p, q, ea[:, :2], eb[:, :2])


def test_crossings_through_the_edge_grid_are_all_of_them_in_order():
    # Against every edge of the survey TIN: the same (i, j, t, s), in the
    # same order, for lines that run through vertices, along edges and
    # along the grid's cell lines (a lattice survey puts edges there).
    rng = np.random.default_rng(3)
    scattered = np.column_stack([rng.random((3000, 2)) * 100, rng.random(3000)])
    g = np.arange(0.0, 41.0)
    lattice = np.column_stack([np.repeat(g, g.size), np.tile(g, g.size), rng.random(g.size**2)])
    for survey in (scattered, lattice):
        d = Drape(survey)
        span = survey[:, :2].max(axis=0)
        lines = [
            rng.random((40, 2)) * span * 1.2 - 0.1 * span,  # long random chords, partly outside
            np.cumsum(rng.normal(0, 2, (60, 2)), axis=0) + span / 2,  # a short-stepped walk
            survey[rng.choice(survey.shape[0], 30), :2],  # vertex to vertex
            np.column_stack([np.linspace(0, span[0], 25), np.full(25, span[1] / 2)]),  # horizontal
            np.column_stack([np.full(25, 10.0), np.linspace(0, span[1], 25)]),  # vertical
        ]
        for xy in lines:
            p, q = xy[:-1], xy[1:]
            got = d._intersections(p, q)
            want = _brute_force(d, p, q)
            assert want[0].size > 0
            for a, b in zip(got, want, strict=True):
                np.testing.assert_array_equal(a, b)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_edge_grid_of_extreme_extents_is_one_cell():
    # Extents that overflow (1e308 apart) or are subnormal: one cell on that
    # axis, so still every pair (a grid fitted to them was NaN-sized).
    huge = np.array([[-1.5e308, 0, 1], [1.5e308, 0, 2], [1.5e308, 1e308, 3], [-1.5e308, 1e308, 4], [0, 5e307, 5]])
    tiny = np.array([[5e-324, 0, 1], [1e-323, 0, 2], [0, 5e-324, 3], [1e-323, 1e-323, 4], [5e-324, 5e-324, 0]])
    for survey, line in ((huge, [[-1e308, 1e307], [1e308, 9e307]]), (tiny, [[0, 0], [1e-323, 1e-323]])):
        d = Drape(survey)
        xy = np.array(line, dtype=float)
        got = d._intersections(xy[:-1], xy[1:])
        for a, b in zip(got, _brute_force(d, xy[:-1], xy[1:]), strict=True):
            np.testing.assert_array_equal(a, b)
