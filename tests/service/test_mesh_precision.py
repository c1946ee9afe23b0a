"""Mesh files never round coordinates by more than 1 mm silently (UTM northings ~5.2e6, the valley demo).

Each file is read back (PLY and STL parsed, OBJ and VTP with pyvista) and
compared with the surface's vertices after adding the offset its header
records.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from breakline import Surface
from breakline.errors import InputError
from breakline.meshes import auto_offset, float32_rounding
from tests.mesh_files import max_error, read_obj, read_ply, read_stl, read_vtp, used_vertices

MM = 1e-3


@pytest.fixture(scope="module")
def utm(valley: Surface) -> tuple[Surface, np.ndarray, np.ndarray]:
    v, t = used_vertices(valley.vertices, valley.triangles)
    assert v[:, 1].min() > 5.2e6  # UTM northings: float32 would round them by up to 0.25 m
    assert float32_rounding(v) > 0.1
    return valley, v, t


def _expected_offset(v: np.ndarray) -> np.ndarray:
    return np.array(auto_offset(float(v[:, 0].min()), float(v[:, 1].min())))


def test_ply_without_offset_is_double(utm) -> None:  # noqa: ANN001 - fixture tuple
    s, v, t = utm
    data = s.mesh("ply")
    assert data is not None
    pts, faces, offset, kind = read_ply(data)
    assert kind == "double" and offset is None
    assert max_error(pts, v, None) == 0.0
    np.testing.assert_array_equal(faces, t)


def test_ply_stays_float_where_float32_is_within_a_millimetre(utm) -> None:  # noqa: ANN001
    s, v, _ = utm
    data = s.mesh("ply", offset="auto")
    assert data is not None
    pts, _, offset, kind = read_ply(data)
    assert kind == "float"
    np.testing.assert_array_equal(offset, _expected_offset(v))
    assert 0 < max_error(pts, v, offset) <= MM


@pytest.mark.parametrize("fmt", ["ply", "obj", "stl", "vtp"])
def test_offset_is_recorded_and_coordinates_within_a_millimetre(utm, tmp_path: Path, fmt: str) -> None:  # noqa: ANN001
    s, v, t = utm
    path = tmp_path / f"m.{fmt}"
    s.mesh(fmt, path, offset="auto")
    data = path.read_bytes()
    if fmt == "ply":
        pts, _, offset, _ = read_ply(data)
        err = max_error(pts, v, offset)
    elif fmt == "stl":
        corners, offset = read_stl(data)
        err = max_error(corners, v[t], offset)
    else:
        pts, offset = (read_obj if fmt == "obj" else read_vtp)(path)
        err = max_error(pts, v, offset)
    assert offset is not None
    np.testing.assert_array_equal(offset, _expected_offset(v))
    assert err <= MM


@pytest.mark.parametrize("fmt", ["obj", "vtp"])
def test_float64_formats_without_offset_are_exact(utm, tmp_path: Path, fmt: str) -> None:  # noqa: ANN001
    s, v, _ = utm
    path = tmp_path / f"m.{fmt}"
    s.mesh(fmt, path)
    pts, offset = (read_obj if fmt == "obj" else read_vtp)(path)
    assert offset is None and max_error(pts, v, None) <= 1e-9


def test_stl_at_utm_magnitudes_is_refused_without_offset(utm, tmp_path: Path) -> None:  # noqa: ANN001
    s, _, _ = utm
    with pytest.raises(InputError, match=r"offset='auto'"):
        s.mesh("stl", tmp_path / "m.stl")
    assert not list(tmp_path.iterdir())
    with pytest.raises(InputError, match=r"offset='auto'"):  # an offset that leaves UTM magnitudes
        s.mesh("stl", offset=(0.0, 0.0, 0.0))


def test_stl_too_large_for_float32_even_with_offset_is_refused(jacksboro: Surface) -> None:
    data = jacksboro.mesh("ply", offset="auto")  # 33 km across: float32 would round by ~2 mm at its far corner
    assert data is not None
    pts, _, offset, kind = read_ply(data)
    v, _ = used_vertices(jacksboro.vertices, jacksboro.triangles)
    assert kind == "double" and max_error(pts, v, offset) <= MM
    with pytest.raises(InputError, match="too large for float32 even relative to the offset") as err:
        jacksboro.mesh("stl", offset="auto")
    assert "pass offset" not in str(err.value)


def test_small_planar_stl_needs_no_offset() -> None:
    s = Surface.from_points([[0, 0, 1], [10, 0, 2], [0, 10, 3], [10, 10, 4]])
    data = s.mesh("stl")
    assert data is not None
    corners, offset = read_stl(data)
    assert offset is None
    v, t = used_vertices(s.vertices, s.triangles)
    assert max_error(corners, v[t], None) == 0.0


def test_explicit_offset_triple_is_recorded(utm) -> None:  # noqa: ANN001
    s, v, _ = utm
    data = s.mesh("ply", offset=(440123.5, 5205432.25, 100.0))
    assert data is not None
    pts, _, offset, _ = read_ply(data)
    np.testing.assert_array_equal(offset, [440123.5, 5205432.25, 100.0])
    assert max_error(pts, v, offset) <= MM
