"""Surface.preview: a PNG of shaded relief, contours, breaklines and lakes."""

from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from breakline import Surface
from breakline.preview import contour_levels, encode_png, hillshade, lake_triangles, layout, render

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo" / "valley.geojson"


@pytest.fixture(scope="module")
def valley() -> Surface:
    return Surface.from_geojson(DEMO)


@pytest.fixture(scope="module")
def valley_png(valley: Surface) -> bytes:
    return valley.preview()


def decode(png: bytes) -> np.ndarray:
    """Decode with Pillow (matplotlib's dependency) if present, else a minimal decoder."""
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover
        return _decode_rgb8(png)
    with Image.open(io.BytesIO(png)) as im:
        assert im.mode == "RGB"
        return np.asarray(im)


def _decode_rgb8(png: bytes) -> np.ndarray:
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(png):
        n, kind = struct.unpack(">I4s", png[pos : pos + 8])
        data = png[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            w, h = struct.unpack(">II", data[:8])
        elif kind == b"IDAT":
            idat += data
        pos += 12 + n
    rows = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + 3 * w)
    out = np.zeros((h, 3 * w), np.uint8)
    for r in range(h):
        f, line = rows[r, 0], rows[r, 1:]
        assert f in (0, 2)
        out[r] = line if f == 0 or r == 0 else (line.astype(np.int16) + out[r - 1]) & 0xFF
    return out.reshape(h, w, 3)


def pixel_of(surface: Surface, xy: np.ndarray, size: tuple[int, int]) -> tuple[int, int]:
    cell, x0, ytop = layout(surface, size)
    return int((ytop - xy[1]) / cell), int((xy[0] - x0) / cell)


def test_png_signature_and_size(valley_png: bytes) -> None:
    assert valley_png[:8] == b"\x89PNG\r\n\x1a\n"
    assert valley_png[12:16] == b"IHDR"
    w, h, depth, colour = struct.unpack(">IIBB", valley_png[16:26])
    assert (w, h, depth, colour) == (1200, 900, 8, 2)
    img = decode(valley_png)
    assert img.shape == (900, 1200, 3)
    np.testing.assert_array_equal(_decode_rgb8(valley_png), img)


def test_picture_is_not_one_colour(valley_png: bytes) -> None:
    img = decode(valley_png)
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert colours.shape[0] > 1000
    assert img.std() > 20


def test_lake_is_blue_and_land_is_not(valley: Surface, valley_png: bytes) -> None:
    img = decode(valley_png).astype(int)
    lake = lake_triangles(valley)
    assert lake.any() and not lake.all()
    # the centroid of the largest lake triangle, and of the largest land triangle
    v = valley.vertices
    d1 = v[valley.triangles[:, 1], :2] - v[valley.triangles[:, 0], :2]
    d2 = v[valley.triangles[:, 2], :2] - v[valley.triangles[:, 0], :2]
    area = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    for want_lake in (True, False):
        k = np.flatnonzero(lake == want_lake)[np.argmax(area[lake == want_lake])]
        r, c = pixel_of(valley, v[valley.triangles[k], :2].mean(axis=0), (1200, 900))
        red, green, blue = img[r, c]
        if want_lake:
            assert blue > red + 40 and blue > green, img[r, c]
        else:
            assert not (blue > red + 40 and blue > green), img[r, c]
    # and a good part of the picture is water
    blueish = (img[..., 2] > img[..., 0] + 40) & (img[..., 2] > img[..., 1])
    assert 0.02 < blueish.mean() < 0.2


def test_breaklines_are_drawn_red(valley: Surface, valley_png: bytes) -> None:
    img = decode(valley_png).astype(int)
    red = (img[..., 0] > 180) & (img[..., 1] < 90) & (img[..., 2] < 90)
    assert red.sum() > 500


def test_outside_is_background(valley: Surface, valley_png: bytes) -> None:
    img = decode(valley_png)
    assert (img[:5, :300] == 255).all()  # top-left margin, outside the surface


def test_size_option_and_determinism(valley: Surface, tmp_path: Path) -> None:
    a = valley.preview(tmp_path / "p.png", size=(320, 200))
    assert (tmp_path / "p.png").read_bytes() == a
    assert decode(a).shape == (200, 320, 3)
    assert valley.preview(size=(320, 200)) == a
    with pytest.raises(ValueError, match="size must be at least"):
        valley.preview(size=(8, 8))


def test_no_lakes_without_constraints_and_flat_plane() -> None:
    g = np.linspace(0, 10, 6)
    X, Y = np.meshgrid(g, g)
    hill = Surface.from_points(np.column_stack([X.ravel(), Y.ravel(), X.ravel() * Y.ravel()]))
    assert not lake_triangles(hill).any()
    flat = Surface.from_points(
        np.column_stack([X.ravel(), Y.ravel(), np.zeros(36)]), breaklines=[np.array([[1.0, 1.0], [9.0, 2.0]])]
    )
    assert not lake_triangles(flat).any()
    img = render(flat, (64, 48))  # a flat surface renders (one contour-free colour)
    assert img.shape == (48, 64, 3)


def test_empty_surface_renders_background() -> None:
    s = Surface.from_points(np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 2.0]]))
    img = decode(s.preview(size=(40, 30)))
    assert (img == 255).all()


@pytest.mark.parametrize(("lo", "hi"), [(0.0, 1.0), (449.98, 594.1), (-3.0, 2500.0), (100.0, 100.7), (0.0, 37.0)])
def test_contour_levels_are_nice(lo: float, hi: float) -> None:
    levels, step, every = contour_levels(lo, hi)
    assert 10 <= levels.size <= 20
    mant = step / 10 ** np.floor(np.log10(step))
    assert round(mant, 9) in (1, 2, 2.5, 5)
    assert (levels >= lo).all() and (levels <= hi).all()
    np.testing.assert_allclose(levels / step, np.round(levels / step), atol=1e-9)
    assert every == (4 if round(mant, 9) == 2.5 else 5)


def test_hillshade_faces_the_light() -> None:
    x = np.arange(50.0)
    faces_west = np.tile(x, (50, 1))  # rises to the east: its slope faces the NW light
    faces_east = np.tile(-x, (50, 1))
    rises_north = np.tile(-x[:, None], (1, 50))  # row 0 is north
    flat = hillshade(np.zeros((50, 50)), 1.0).mean()
    assert hillshade(faces_west, 1.0).mean() > flat > hillshade(faces_east, 1.0).mean()
    # z = -row rises northwards: its slope faces south, away from the light
    assert hillshade(rises_north, 1.0).mean() < flat
    np.testing.assert_allclose(hillshade(np.zeros((5, 5)), 1.0), np.sin(np.radians(45)))


def test_encode_png_round_trip() -> None:
    rgb = np.random.default_rng(0).integers(0, 256, (17, 23, 3), dtype=np.uint8)
    png = encode_png(rgb)
    np.testing.assert_array_equal(decode(png), rgb)
    np.testing.assert_array_equal(_decode_rgb8(png), rgb)
