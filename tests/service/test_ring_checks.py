"""Lake and boundary rings the build refuses (issue 18): bow-ties, holes outside their ring, a boundary without data.

Each decision is exact (:mod:`breakline.construction.rings`): the cases
include rings that touch themselves by one ulp and holes one ulp outside.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from breakline import Surface
from breakline.construction.rings import orient2d, point_in_ring, self_contact
from breakline.errors import InputError


def survey() -> np.ndarray:
    g = np.linspace(0.0, 100.0, 11)
    X, Y = np.meshgrid(g, g)
    return np.column_stack([X.ravel(), Y.ravel(), 0.05 * X.ravel() + 10.0])


SQUARE = np.array([[30.0, 30.0], [70.0, 30.0], [70.0, 70.0], [30.0, 70.0]])
BOWTIE = np.array([[30.0, 30.0], [70.0, 70.0], [70.0, 30.0], [30.0, 70.0]])


def test_bowtie_lake_is_refused_naming_the_ring() -> None:
    with pytest.raises(InputError, match=r"lakes\[0\], ring 0 \(outer\), coordinate 0: ring is not simple"):
        Surface.from_points(survey(), lakes=[(BOWTIE, 12.0)])


def test_bowtie_boundary_is_refused_too() -> None:
    with pytest.raises(InputError, match=r"ring is not simple"):
        Surface.from_points(survey(), boundary=[BOWTIE])


def test_island_outside_its_lake_is_refused() -> None:
    island = np.array([[80.0, 80.0], [90.0, 80.0], [90.0, 90.0], [80.0, 90.0]])
    with pytest.raises(InputError, match=r"lakes\[0\], ring 1 \(hole\), coordinate 0: the hole has a vertex outside"):
        Surface.from_points(survey(), lakes=[{"rings": [SQUARE, island], "level": 12.0}])


def test_island_crossing_its_lake_shore_is_refused() -> None:
    # every vertex inside or on the shore, but its edges cross it
    island = np.array([[50.0, 30.0], [60.0, 50.0], [50.0, 70.0], [40.0, 50.0]])
    Surface.from_points(survey(), lakes=[{"rings": [SQUARE, island], "level": 12.0}])  # touches: fine
    u_shape = np.array([[30, 30], [70, 30], [70, 70], [60, 70], [60, 40], [40, 40], [40, 70], [30, 70]], dtype=float)
    across = np.array([[35.0, 60.0], [50.0, 35.0], [65.0, 60.0]])  # vertices in the U, an edge across its notch
    with pytest.raises(
        InputError, match=r"lakes\[0\], ring 1 \(hole\), coordinate 0: the hole.s edge from here crosses"
    ):
        Surface.from_points(survey(), lakes=[{"rings": [u_shape, across], "level": 12.0}])
    outside_edge = np.array([[35.0, 35.0], [65.0, 35.0], [75.0 - 5.0, 50.0], [65.0, 65.0], [35.0, 65.0]])
    Surface.from_points(survey(), lakes=[{"rings": [SQUARE, outside_edge], "level": 12.0}])  # vertex on the shore


def test_island_one_ulp_outside_is_refused_and_on_the_shore_is_kept() -> None:
    x = np.nextafter(70.0, np.inf)
    out = np.array([[40.0, 40.0], [x, 50.0], [40.0, 60.0]])
    on = np.array([[40.0, 40.0], [70.0, 50.0], [40.0, 60.0]])
    with pytest.raises(InputError, match="outside its outer ring"):
        Surface.from_points(survey(), lakes=[{"rings": [SQUARE, out], "level": 12.0}])
    Surface.from_points(survey(), lakes=[{"rings": [SQUARE, on], "level": 12.0}])


def test_boundary_without_data_is_refused() -> None:
    far = SQUARE + 1000.0
    with pytest.raises(InputError, match=r"boundary feature 0 contains none of the survey points"):
        Surface.from_points(survey(), boundary=[far])
    # a boundary whose hole holds every point inside its outer ring: no data either
    outer = np.array([[25.0, 25.0], [75.0, 25.0], [75.0, 75.0], [25.0, 75.0]])
    hole = np.array([[26.0, 26.0], [26.0, 74.0], [74.0, 74.0], [74.0, 26.0]])  # the grid has no x or y in 25..26
    pts = survey()
    with pytest.raises(InputError, match=r"boundary feature 0 contains none"):
        Surface.from_points(pts, boundary=[outer, hole])
    s = Surface.from_points(survey(), boundary=[SQUARE])
    assert s.triangles.shape[0] > 0


def test_geojson_boundary_without_data_names_its_feature() -> None:
    fc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPoint", "coordinates": survey().tolist()}},
            {
                "type": "Feature",
                "properties": {"role": "boundary"},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [(SQUARE + 500).tolist() + [(SQUARE[0] + 500).tolist()]],
                },
            },
        ],
    }
    with pytest.raises(InputError, match=r"boundary feature 1 contains none of the survey points"):
        Surface.from_geojson(fc, crs="EPSG:32632")


def test_rings_touching_themselves_by_one_ulp() -> None:
    y = np.nextafter(50.0, np.inf)
    # a vertex on a non-adjacent edge (the ring touches itself there)
    touching = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [50.0, 0.0], [0.0, 100.0]])
    assert self_contact(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]])) is None
    assert self_contact(BOWTIE) is not None
    assert self_contact(touching) is not None
    pinch = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 50.0], [100.0, 100.0], [0.0, 100.0], [50.0, y]])
    assert self_contact(pinch) is None  # one ulp apart: simple
    pinch[-1, 1] = 50.0
    assert self_contact(pinch) is not None  # the two vertices coincide: not simple


def test_orient2d_is_exact_where_floats_are_not() -> None:
    # points nearly collinear at a large offset: the naive determinant's sign is noise
    a = np.array([[0.5, 0.5]])
    rng = np.random.default_rng(1)
    for _ in range(200):
        b = np.array([[12.0 + rng.integers(0, 64) * 2.0**-49, 12.0 + rng.integers(0, 64) * 2.0**-49]])
        c = np.array([[24.0, 24.0]])
        from fractions import Fraction as F

        d = (F(b[0, 0]) - F(0.5)) * (F(24.0) - F(0.5)) - (F(b[0, 1]) - F(0.5)) * (F(24.0) - F(0.5))
        assert orient2d(a, b, c)[0] == (d > 0) - (d < 0)
    assert point_in_ring(np.array([[70.0, 50.0], [50.0, 50.0], [71.0, 50.0]]), SQUARE).tolist() == [0, 1, -1]


def test_landxml_names_with_control_characters_are_well_formed() -> None:
    s = Surface.from_points(survey())
    data = s.mesh("landxml", name="bad\x01name\x1f\ud800 & <ok>\tend")
    root = ET.fromstring(data)
    (surf,) = root.iter("{http://www.landxml.org/schema/LandXML-1.2}Surface")
    assert surf.get("name") == "bad\ufffdname\ufffd\ufffd & <ok>\tend"
