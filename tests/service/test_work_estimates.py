"""The counts callers check limits against before the work: contour segments, profile samples, preview memory.

Each count is compared with the work itself on random surfaces: the segments
:meth:`Tin.contours` and ``find_contours`` trace, the points
:func:`breakline.profile.profile` samples; and the preview's peak memory
(numpy allocations, seen by tracemalloc) does not grow with its contours.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from breakline import Surface
from breakline.contours import contour_levels, segment_count
from breakline.preview import render


def _surface(n: int, seed: int, integer_z: bool = False) -> Surface:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 100, (n, 2))
    z = rng.integers(0, 8, n).astype(np.float64) if integer_z else rng.uniform(0, 8, n)
    return Surface.from_points(np.column_stack([xy, z]))


def _traced_segments(surface: Surface, levels: np.ndarray) -> int:
    return sum(coords.shape[0] - 1 for _, lines in surface.tin.contours(levels) for coords, _ in lines)


@pytest.mark.parametrize("seed", range(6))
def test_tin_segment_count_is_exact(seed: int) -> None:
    # z never on a level: every triangle whose z range holds a level is cut by it in one segment
    surface = _surface(300 + 100 * seed, seed)
    for interval in (0.37, 1.0, 2.5):
        lv = contour_levels(float(surface.tin.z.min()), float(surface.tin.z.max()), interval)
        assert segment_count(surface, interval) == _traced_segments(surface, lv) > 0


@pytest.mark.parametrize("seed", range(4))
def test_tin_segment_count_bounds_levels_through_vertices(seed: int) -> None:
    # integer z on integer levels: an edge lying on a level is traced once though two triangles count it
    surface = _surface(400, seed, integer_z=True)
    lv = contour_levels(float(surface.tin.z.min()), float(surface.tin.z.max()), 1.0)
    assert segment_count(surface, 1.0) >= _traced_segments(surface, lv) > 0


def test_segment_count_explicit_levels_and_base() -> None:
    surface = _surface(500, 7)
    levels = [0.5, 3.25, 3.25, 7.0, 100.0]  # duplicates and a level above the surface
    assert segment_count(surface, levels=levels) == _traced_segments(surface, np.unique(levels))
    lv = contour_levels(float(surface.tin.z.min()), float(surface.tin.z.max()), 0.8, 0.3)
    assert segment_count(surface, 0.8, 0.3) == _traced_segments(surface, lv)


def test_raster_segment_count_within_a_factor_two() -> None:
    from skimage.measure import find_contours

    surface = _surface(800, 3)
    img, _ = surface.grid(shape=(120, 120))
    lv = contour_levels(float(surface.tin.z.min()), float(surface.tin.z.max()), 0.5)
    traced = sum(c.shape[0] - 1 for h in lv for c in find_contours(img, float(h)))
    count = segment_count(surface, 0.5, method="raster", shape=(120, 120))
    assert count <= traced <= 2 * count


def test_segment_count_refuses_what_contours_refuses() -> None:
    from breakline.errors import InputError

    surface = _surface(100, 0)
    with pytest.raises(InputError, match="interval"):
        segment_count(surface, -1.0)
    with pytest.raises(InputError, match="method"):
        segment_count(surface, 1.0, method="marching")


def test_profile_sample_count_matches_samples_without_crossings() -> None:
    # one big triangle pair and a line inside one triangle: no TIN edge crossed, only vertices and spacing
    surface = Surface.from_points(np.array([[0, 0, 0], [100, 0, 1], [100, 100, 2], [0, 100, 3.0]]))
    line = np.array([[60.0, 10.0], [90.0, 10.0], [90.0, 40.0]])
    for spacing in (None, 0.7, 3.0, 30.0, 1000.0):
        n = surface.profile(line, spacing=spacing)["x"].size
        assert surface_samples(surface, line, spacing) == n, spacing


def test_profile_sample_count_bounds_the_samples_before_crossings() -> None:
    surface = _surface(300, 1)
    line = np.array([[1.0, 1.0], [99.0, 50.0], [20.0, 90.0]])
    for spacing in (0.05, 0.5, 5.0):
        n = surface.profile(line, spacing=spacing)["x"].size
        count = surface_samples(surface, line, spacing)
        assert count <= n <= count + 3 * surface.triangles.shape[0]


def test_profile_sample_count_of_a_tiny_spacing_is_counted_not_sampled() -> None:
    surface = _surface(50, 2)
    line = np.array([[0.0, 0.0], [100.0, 100.0]])
    assert surface_samples(surface, line, 1e-12) > 10**13
    assert surface_samples(surface, line, 5e-324) == 2**62  # clamped, never inf


def surface_samples(surface: Surface, line: np.ndarray, spacing: float | None) -> int:
    from breakline.profile import sample_count

    return sample_count(surface, line, spacing)


def _peak(surface: Surface, interval: float) -> int:
    tracemalloc.start()
    try:
        render(surface, (300, 300), interval=interval)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_preview_memory_does_not_grow_with_the_contours() -> None:
    surface = _surface(20_000, 4)  # noise: every level cuts most triangles
    few, many = _peak(surface, 4.0), _peak(surface, 0.05)
    assert segment_count(surface, 0.05) > 50 * segment_count(surface, 4.0)
    assert many < 1.3 * few, (few, many)
