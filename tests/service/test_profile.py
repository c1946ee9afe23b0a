"""Surface.profile: exact on the TIN (edge crossings included), distances,
lon/lat input, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import breakline
from breakline import InputError


@pytest.fixture(scope="module")
def bumpy() -> breakline.Surface:
    rng = np.random.default_rng(9)
    xy = rng.random((400, 2)) * 1000 + [500000.0, 5000000.0]
    return breakline.Surface.from_points(np.c_[xy, rng.random(400) * 50], crs=32633)


def test_profile_is_exact_on_the_tin(bumpy: breakline.Surface) -> None:
    line = np.array([[500100.0, 5000100.0], [500900.0, 5000300.0], [500500.0, 5000900.0]])
    p = bumpy.profile(line, spacing=250.0)
    xy = np.c_[p["x"], p["y"]]
    assert np.array_equal(xy[0], line[0]) and np.array_equal(xy[-1], line[-1])
    assert np.all(np.diff(p["distance"]) >= 0)
    total = np.hypot(*np.diff(line, axis=0).T).sum()
    assert p["distance"][-1] == pytest.approx(total, rel=1e-12)
    # Random heights kink at every edge: the profile is linear between its
    # points only if every edge crossing is one of them.
    mid = 0.5 * (xy[1:] + xy[:-1])
    between = 0.5 * (p["z"][1:] + p["z"][:-1])
    inside = np.isfinite(between)
    # (a missed crossing would be off by metres; rounding at UTM magnitudes is ~1e-9)
    np.testing.assert_allclose(bumpy.elevations(mid)[inside], between[inside], rtol=0, atol=1e-6)
    assert len(p["z"]) > 40  # crossings, not just the 9 spaced samples


def test_profile_spacing_and_vertices_only(bumpy: breakline.Surface) -> None:
    line = np.array([[500200.0, 5000500.0], [500800.0, 5000500.0]])
    coarse = bumpy.profile(line)
    fine = bumpy.profile(line, spacing=10.0)
    assert len(fine["z"]) >= len(coarse["z"]) + 59
    np.testing.assert_allclose(np.interp(fine["distance"], coarse["distance"], coarse["z"]), fine["z"], atol=1e-6)


def test_lonlat_line_gets_geodesic_distances(bumpy: breakline.Surface) -> None:
    from breakline.crs import geodesic_length, transform_xy

    line_utm = np.array([[500100.0, 5000100.0], [500900.0, 5000800.0]])
    line_ll = transform_xy(line_utm, 32633, 4326)
    p = bumpy.profile(line_ll, spacing=100.0, crs=4326)
    assert p["distance"][-1] == pytest.approx(geodesic_length(line_ll), rel=1e-6)
    assert abs(p["x"][0] - line_ll[0, 0]) < 1e-9
    np.testing.assert_allclose(p["z"], bumpy.profile(line_utm, spacing=100.0)["z"], atol=1e-6)


def test_profile_bad_input(bumpy: breakline.Surface) -> None:
    with pytest.raises(InputError, match="k >= 2"):
        bumpy.profile([[500100.0, 5000100.0]])
    with pytest.raises(InputError, match="coordinate 1"):
        bumpy.profile([[500100.0, 5000100.0], [np.nan, 5000100.0]])
    with pytest.raises(InputError, match="spacing"):
        bumpy.profile([[500100.0, 5000100.0], [500200.0, 5000100.0]], spacing=0)


def test_outside_is_nan(bumpy: breakline.Surface) -> None:
    p = bumpy.profile([[499000.0, 5000500.0], [500500.0, 5000500.0]], spacing=100.0)
    assert np.isnan(p["z"][0]) and np.isfinite(p["z"][-1])
