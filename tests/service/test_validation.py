"""breakline.validation: each check returns the array the code needs, or an
InputError naming the argument (and the first bad row)."""

from __future__ import annotations

import numpy as np
import pytest

from breakline.errors import InputError
from breakline.validation import (
    coordinate_array,
    finite,
    index_array,
    levels_array,
    lonlat_array,
    points_array,
    values_array,
    xy_array,
)


def test_points_array_converts_numbers_and_refuses_other_dtypes_and_shapes():
    out = points_array([[0, 1], [2, 3]], "points")
    assert out.dtype == np.float64 and out.flags.c_contiguous
    with pytest.raises(InputError, match=r"points must be an \(n, 2\) or \(n, 3\) array, got shape \(4,\)"):
        points_array(np.zeros(4), "points")
    with pytest.raises(InputError, match="points must be numeric"):
        points_array(np.array([["a", "b"]]), "points")


def test_index_array_names_the_first_row_out_of_range_before_narrowing():
    segs = np.array([[0, 1], [1, 2], [2, 2**40], [3, -1]], dtype=np.int64)
    with pytest.raises(InputError, match=r"segment 2 refers to point \[2, 1099511627776\], outside 0\.\.3"):
        index_array(segs, "segments", 2, item="point", below=4, row="segment")
    assert index_array(None, "segments", 2, item="point").shape == (0, 2)
    assert index_array([], "segments", 2, item="point").dtype == np.int32
    with pytest.raises(InputError, match="segments must hold integer point indices"):
        index_array([[0.0, 1.0]], "segments", 2, item="point")
    with pytest.raises(InputError, match=r"triangles must be an \(m, 3\) array of vertex indices"):
        index_array([[0, 1]], "triangles", 3, item="vertex")


def test_coordinates_keep_their_columns_and_xy_takes_two():
    a = np.arange(12.0).reshape(4, 3)
    assert coordinate_array(a, "c").shape == (4, 3)
    xy = xy_array(a, "c")
    assert xy.shape == (4, 2) and xy.flags.c_contiguous
    np.testing.assert_array_equal(xy, a[:, :2])
    with pytest.raises(InputError, match=r"line must be an \(k >= 2, 2\)"):
        xy_array([[0.0, 0.0]], "line", min_rows=2, rows="k")
    with pytest.raises(InputError, match="c must be numeric"):
        coordinate_array([["x", "y"]], "c")


def test_finite_and_lonlat_name_the_first_bad_row():
    a = np.array([[0.0, 0.0], [1.0, np.nan], [np.inf, 0.0]])
    with pytest.raises(InputError, match=r"line coordinate 1 is not finite"):
        finite(a, "line")
    with pytest.raises(InputError, match=r"ring coordinate 1 \(10\.0, 91\.0\) is not a valid lon, lat"):
        lonlat_array([[10.0, 45.0], [10.0, 91.0]], "ring")


def test_values_and_levels():
    assert values_array([1, 2, 3], "z", 3).dtype == np.float64
    with pytest.raises(InputError, match=r"z must have shape \(3,\), got \(2,\)"):
        values_array([1.0, 2.0], "z", 3)
    assert levels_array(5.0, "levels").shape == (1,)
    with pytest.raises(InputError, match="levels must be a 1-d sequence"):
        levels_array([[1.0, 2.0]], "levels")
    assert issubclass(InputError, ValueError)
