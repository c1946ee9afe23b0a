"""Bad input raises ValueError naming the problem and index; degenerate input
returns 0 triangles; the GIL is released during the computation."""

from __future__ import annotations

import re
import threading
import time

import numpy as np
import pytest

import breakline  # must fail loudly when the package is missing
from tests.checker import cdt_checker as C

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.25]])


def _names_index(msg: str, idx: int) -> bool:
    return re.search(rf"(?<![\d.]){idx}(?![\d.])", msg) is not None


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", [(3, 0), (3, 1), (0, 0), (4, 1)])
def test_non_finite_coordinates(bad, where):
    pts = SQUARE.copy()
    pts[where] = bad
    with pytest.raises(ValueError) as ei:
        breakline.triangulate(pts)
    assert _names_index(str(ei.value), where[0]), str(ei.value)


def test_non_finite_in_large_input_names_index():
    pts = np.random.default_rng(0).random((10000, 2))
    pts[7777, 1] = np.nan
    with pytest.raises(ValueError) as ei:
        breakline.triangulate(pts)
    assert _names_index(str(ei.value), 7777), str(ei.value)


def test_non_finite_z_is_error_or_ignored_consistently():
    pts = np.column_stack([SQUARE, np.arange(5.0)])
    pts[2, 2] = np.nan
    # z is not used for the triangulation; either reject naming the point or keep it
    try:
        res = breakline.triangulate(pts)
    except ValueError as e:
        assert _names_index(str(e), 2)
    else:
        assert np.isnan(np.asarray(res.vertices)[2, 2])


@pytest.mark.parametrize(
    "pts",
    [
        np.zeros((4,)),
        np.zeros((4, 1)),
        np.zeros((4, 4)),
        np.zeros((2, 3, 2)),
        np.array([["a", "b"], ["c", "d"]]),
        np.array([[0, 0], [1, 0], [0, 1]], dtype=object),
    ],
    ids=["1d", "n1", "n4", "3d", "str", "object"],
)
def test_bad_point_shapes_and_dtypes(pts):
    with pytest.raises(ValueError):
        breakline.triangulate(pts)


def test_integer_or_float32_points_accepted_or_rejected_cleanly():
    # the spec asks for float64; anything else must not crash: accept or ValueError
    for pts in (SQUARE.astype(np.float32), (SQUARE * 4).astype(np.int64)):
        try:
            res = breakline.triangulate(pts)
        except ValueError:
            continue
        C.check_cdt(np.asarray(pts, dtype=np.float64), None, res)


@pytest.mark.parametrize(
    "segs",
    [
        np.zeros((3,), np.int64),
        np.zeros((3, 3), np.int64),
        np.zeros((2, 2, 2), np.int64),
        np.array([[0.0, 1.0]]),
        np.array([["0", "1"]]),
    ],
    ids=["1d", "m3", "3d", "float", "str"],
)
def test_bad_segment_shapes_and_dtypes(segs):
    with pytest.raises(ValueError):
        breakline.triangulate(SQUARE, segs)


@pytest.mark.parametrize("bad_value", [5, 6, 1000, -1, -6, 2**31 - 1])
@pytest.mark.parametrize("row", [0, 7])
def test_segment_index_out_of_range(bad_value, row):
    segs = np.tile(np.array([[1, 3]], dtype=np.int64), (12, 1))  # index 7 appears nowhere else
    segs[row, 1] = bad_value
    with pytest.raises(ValueError) as ei:
        breakline.triangulate(SQUARE, segs)
    assert _names_index(str(ei.value), row), str(ei.value)


def test_segment_index_out_of_range_int64_overflow():
    segs = np.array([[0, 1], [0, 2**40]], dtype=np.int64)
    with pytest.raises(ValueError) as ei:
        breakline.triangulate(SQUARE, segs)
    assert _names_index(str(ei.value), 1)


@pytest.mark.parametrize("row", [0, 1, 7])
def test_segment_to_itself(row):
    segs = np.tile(np.array([[1, 3]], dtype=np.int64), (12, 1))
    segs[row] = (4, 4)
    with pytest.raises(ValueError) as ei:
        breakline.triangulate(SQUARE, segs)
    assert _names_index(str(ei.value), row), str(ei.value)


def test_segment_between_coincident_points_is_not_an_error():
    # different indices, same coordinates: zero length after merging -> ignored
    pts = np.vstack([SQUARE, SQUARE[2]])
    segs = np.array([[2, 5], [0, 5]])
    res = breakline.triangulate(pts, segs)
    C.check_cdt(pts, segs, res)


@pytest.mark.parametrize("dtype", [np.int32, np.int64, np.uint32, np.intp])
def test_segment_integer_dtypes_accepted(dtype):
    segs = np.array([[0, 2]], dtype=dtype)
    res = breakline.triangulate(SQUARE, segs)
    C.check_cdt(SQUARE, segs, res)


def test_input_arrays_not_modified_and_noncontiguous_ok():
    big = np.random.default_rng(1).random((200, 4))
    pts = big[:, ::2]  # non-contiguous view
    segs = np.array([[0, 1], [2, 3], [4, 5]])[:, ::-1]
    keep_p, keep_s = pts.copy(), segs.copy()
    res = breakline.triangulate(pts, segs)
    assert np.array_equal(pts, keep_p) and np.array_equal(segs, keep_s)
    C.check_cdt(pts, segs, res)


def test_empty_segments_same_as_none():
    a = breakline.triangulate(SQUARE, None)
    b = breakline.triangulate(SQUARE, np.zeros((0, 2), np.int64))
    assert np.array_equal(a.triangles, b.triangles)


# ------------------------------------------------------------------ degenerate input


@pytest.mark.parametrize(
    "pts, vm",
    [
        (np.zeros((0, 2)), []),
        (np.array([[3.0, 4.0]]), [0]),
        (np.array([[3.0, 4.0], [5.0, 6.0]]), [0, 1]),
        (np.array([[3.0, 4.0], [3.0, 4.0]]), [0, 0]),
        (np.array([[1.0, 1.0]] * 7), [0] * 7),
        (np.array([[0.0, 0.0], [2.0, 2.0], [1.0, 1.0], [2.0, 2.0], [-5.0, -5.0]]), [0, 1, 2, 1, 4]),
        (np.array([[0.0, 7.0], [0.0, -1.0], [0.0, 3.0], [-0.0, 7.0]]), [0, 1, 2, 0]),
        (np.array([[x, 3 * x + 1] for x in range(100)], dtype=np.float64), list(range(100))),
        (np.zeros((0, 3)), []),
        (np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 9.0], [4.0, 4.0, 0.0]]), [0, 0, 2]),
    ],
    ids=["n0", "n1", "n2", "n2dup", "alldup", "collinear-dups", "vertical-negzero", "line100", "n0-3d", "n2-3d-dup"],
)
def test_degenerate_inputs_zero_triangles(pts, vm):
    res = breakline.triangulate(pts)
    assert np.asarray(res.triangles).shape == (0, 3)
    assert np.asarray(res.neighbors).shape == (0, 3)
    assert np.asarray(res.vertex_map).tolist() == vm
    assert np.asarray(res.vertex_map).dtype == np.int32
    assert np.array_equal(np.asarray(res.vertices)[: len(pts)], pts)
    C.check_cdt(pts, None, res)


def test_collinear_with_segments_zero_triangles():
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    segs = np.array([[0, 3], [1, 2]])
    res = breakline.triangulate(pts, segs)
    assert len(res.triangles) == 0
    C.check_cdt(pts, segs, res)


def test_duplicates_merged_to_earliest():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    res = breakline.triangulate(pts, np.array([[3, 2], [5, 6]]))
    assert np.asarray(res.vertex_map).tolist() == [0, 1, 2, 1, 4, 1, 0]
    used = set(np.asarray(res.triangles).ravel().tolist())
    assert used == {0, 1, 2, 4}
    C.check_cdt(pts, np.array([[3, 2], [5, 6]]), res)


# ------------------------------------------------------------------ GIL


@pytest.mark.slow
def test_gil_released_during_triangulate():
    """A ticker thread keeps running while a 1e6-point triangulation runs.

    Robustness: the longest gap between ticks is compared with the duration of
    the call (it must stay below half of it), and the call must be long enough
    (>= 0.2 s) for the measurement to mean anything; the sleep interval is 1 ms,
    so a gap of a whole call (GIL held) is unmistakable.
    """
    pts = np.random.default_rng(5).random((1_000_000, 2))
    stop = threading.Event()
    ticks: list[float] = []

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker, daemon=True)
    th.start()
    time.sleep(0.05)  # ticker is running
    t0 = time.perf_counter()
    res = breakline.triangulate(pts)
    t1 = time.perf_counter()
    time.sleep(0.02)
    stop.set()
    th.join()
    duration = t1 - t0
    assert len(res.triangles) > 1_900_000
    inside = [t for t in ticks if t0 <= t <= t1]
    window = [t0] + inside + [t1]
    longest = max(b - a for a, b in zip(window, window[1:]))
    if duration < 0.2:
        pytest.skip(f"call too fast ({duration:.3f} s) to measure GIL release")
    assert longest < 0.5 * duration, f"ticker stalled {longest:.3f} s during a {duration:.3f} s call: GIL not released?"
    assert len(inside) >= 10
