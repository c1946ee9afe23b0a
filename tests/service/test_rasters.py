"""DEM grids and GeoTIFF export (breakline.rasters, Surface.grid / to_geotiff)."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
import rasterio

import breakline
from breakline import InputError, rasters
from breakline import io as inputs
from breakline._geometry import points_in_rings
from breakline.rasters import GridSpec, grid_spec

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo"


def _centres(transform, shape) -> np.ndarray:
    return GridSpec(transform, shape).centres((0, shape[0]))


# --------------------------------------------------------------------------- grid definition


def test_grid_spec_resolution_snaps_outward() -> None:
    spec = grid_spec((3.0, 4.0, 95.5, 41.0), resolution=10.0, snap=True)
    assert spec.bounds == (0.0, 0.0, 100.0, 50.0)
    assert spec.shape == (5, 10)
    assert spec.transform.a == 10.0 and spec.transform.e == -10.0


def test_grid_spec_explicit_bounds_keep_top_left_corner() -> None:
    spec = grid_spec((3.0, 4.0, 95.5, 41.0), resolution=10.0)
    t = spec.transform
    assert (t.c, t.f) == (3.0, 41.0)
    assert spec.shape == (4, 10)  # 37 -> 4 rows, 92.5 -> 10 cols: covers the bounds
    # an extent that is a multiple of the resolution gets no extra pixel
    assert grid_spec((0.0, 0.0, 1.0, 0.3), resolution=0.1).shape == (3, 10)


def test_grid_spec_shape_and_default() -> None:
    spec = grid_spec((0.0, 0.0, 30.0, 20.0), shape=(4, 6))
    assert spec.bounds == (0.0, 0.0, 30.0, 20.0)
    assert (spec.transform.a, spec.transform.e) == (5.0, -5.0)
    default = grid_spec((0.0, 0.0, 300.0, 200.0))
    assert default.shape == (math.ceil(rasters.DEFAULT_SIZE * 2 / 3), rasters.DEFAULT_SIZE)  # covers


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"resolution": 1.0, "shape": (2, 2)}, "not both"),
        ({"resolution": 0.0}, "resolution"),
        ({"resolution": float("nan")}, "resolution"),
        ({"shape": (0, 3)}, "shape"),
    ],
)
def test_grid_spec_rejects(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        grid_spec((0.0, 0.0, 1.0, 1.0), **kwargs)


def test_grid_spec_rejects_bad_bounds() -> None:
    with pytest.raises(ValueError, match="bounds"):
        grid_spec((1.0, 0.0, 0.0, 1.0), resolution=1.0)
    with pytest.raises(ValueError, match="zero extent"):
        grid_spec((1.0, 1.0, 1.0, 1.0))


# --------------------------------------------------------------------------- pixels


@pytest.mark.parametrize("name, res", [("valley", 3.0), ("jacksboro", 97.0)])
def test_pixels_equal_elevations_at_pixel_centres(name, res, request) -> None:
    s = request.getfixturevalue(name)
    img, t = s.grid(resolution=res)
    assert img.dtype == np.float32
    assert t.b == 0 and t.d == 0 and t.a == res and t.e == -res
    assert t.c % res == 0 and t.f % res == 0  # snapped to the resolution
    want = s.elevations(_centres(t, img.shape)).astype(np.float32).reshape(img.shape)
    assert np.isfinite(img).sum() > 0.5 * img.size
    assert np.isnan(img).any()  # the hull / boundary leaves some pixels out
    np.testing.assert_array_equal(img, want)  # NaN in the same places


def test_default_grid_covers_the_surface(valley) -> None:
    img, t = valley.grid()
    assert max(img.shape) in (rasters.DEFAULT_SIZE, rasters.DEFAULT_SIZE + 1)
    xmin, ymin, xmax, ymax = GridSpec(t, img.shape).bounds
    used = valley.vertices[np.unique(valley.triangles)]
    assert xmin <= used[:, 0].min() and used[:, 0].max() <= xmax
    assert ymin <= used[:, 1].min() and used[:, 1].max() <= ymax


def test_lake_pixels_equal_the_lake_level_exactly(valley) -> None:
    inp = inputs.to_crs(inputs.read_geojson(DEMO / "valley.geojson"), valley.crs)
    (lake,) = inp.lakes
    assert len(lake.rings) == 2  # a shore and an island
    img, t = valley.grid(resolution=1.0)
    inside = points_in_rings(_centres(t, img.shape), lake.rings).reshape(img.shape)
    assert inside.sum() > 1000
    assert (img[inside] == np.float32(lake.level)).all()


def test_empty_surface_has_no_raster() -> None:
    s = breakline.Surface.from_points([[0, 0, 1], [1, 1, 2]])
    with pytest.raises(InputError, match="no triangles"):
        s.grid()


# --------------------------------------------------------------------------- GeoTIFF


def _tiff_ifds(path: Path) -> list[dict[int, list[int]]]:
    """Tags of every IFD of a little-endian classic TIFF or BigTIFF (ints only)."""
    data = path.read_bytes()
    assert data[:2] == b"II"
    big = struct.unpack_from("<H", data, 2)[0] == 43
    fmt = {3: "H", 4: "I", 16: "Q"}
    size = {3: 2, 4: 4, 16: 8}
    off = struct.unpack_from("<Q" if big else "<I", data, 8 if big else 4)[0]
    ifds = []
    while off:
        n = struct.unpack_from("<Q" if big else "<H", data, off)[0]
        entry, head = (20, 8) if big else (12, 2)
        tags: dict[int, list[int]] = {}
        for k in range(n):
            e = off + head + k * entry
            tag, typ = struct.unpack_from("<HH", data, e)
            count = struct.unpack_from("<Q" if big else "<I", data, e + 4)[0]
            if typ not in fmt:
                continue
            inline = count * size[typ] <= (8 if big else 4)
            at = e + (12 if big else 8)
            if not inline:
                at = struct.unpack_from("<Q" if big else "<I", data, at)[0]
            tags[tag] = list(struct.unpack_from(f"<{count}{fmt[typ]}", data, at))
        tags[-1] = [off, off + head + n * entry]
        ifds.append(tags)
        off = struct.unpack_from("<Q" if big else "<I", data, off + head + n * entry)[0]
    return ifds


def _check_cog_layout(path: Path) -> None:
    """The checks of GDAL's validate_cloud_optimized_geotiff.py that matter here."""
    assert b"LAYOUT=IFDS_BEFORE_DATA" in path.read_bytes()[:400]
    ifds = _tiff_ifds(path)
    assert len(ifds) >= 2  # full resolution + overviews
    TILE_OFFSETS, TILE_WIDTH, WIDTH = 324, 322, 256
    widths = [i[WIDTH][0] for i in ifds]
    assert widths == sorted(widths, reverse=True)  # main image first, overviews shrinking
    for i in ifds:
        assert TILE_WIDTH in i and TILE_OFFSETS in i  # tiled everywhere
    first_data = min(min(o for o in i[TILE_OFFSETS] if o) for i in ifds)
    assert max(i[-1][1] for i in ifds) <= first_data  # every IFD before any tile data
    # smallest overview's data first, full resolution last
    for smaller, larger in zip(ifds[:0:-1], ifds[-2::-1], strict=True):
        assert max(smaller[TILE_OFFSETS]) < min(o for o in larger[TILE_OFFSETS] if o)


def test_geotiff_is_a_cog_with_crs_transform_nodata(valley, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(rasters, "_WINDOW_BYTES", 1)  # one 512-row window at a time
    calls: list[tuple[str, int, int]] = []
    out = tmp_path / "dem.tif"
    spec = valley.to_geotiff(out, resolution=0.5, progress=lambda *a: calls.append(a))
    img, t = valley.grid(resolution=0.5)
    assert spec.transform == t and spec.shape == img.shape
    h = img.shape[0]
    n = math.ceil(h / 512)
    assert n >= 3
    assert [c for c in calls if c[0] == "dem"] == [("dem", k, n) for k in range(n + 1)]
    assert [c for c in calls if c[0] == "cog"] == [("cog", 0, 1), ("cog", 1, 1)]
    with rasterio.open(out) as ds:
        assert ds.driver == "GTiff"
        assert ds.dtypes == ("float32",)
        assert ds.count == 1
        assert math.isnan(ds.nodata)
        assert ds.crs == rasterio.crs.CRS.from_wkt(valley.crs.to_wkt())
        assert ds.crs.to_epsg() == 32632
        assert ds.transform == t
        prof = ds.profile
        assert prof["tiled"] and prof["blockxsize"] == 512 and prof["blockysize"] == 512
        assert ds.overviews(1)  # internal overviews
        assert ds.tags(ns="IMAGE_STRUCTURE").get("LAYOUT") == "COG"
        assert ds.tags()["AREA_OR_POINT"] == "Area"
        np.testing.assert_array_equal(ds.read(1), img)
        ov = ds.read(1, out_shape=(h // 4, img.shape[1] // 4))  # read from an overview
        assert np.isfinite(ov).any()
    _check_cog_layout(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dem.tif"]  # no scratch left


def test_geotiff_plain_tiled(jacksboro, tmp_path) -> None:
    out = tmp_path / "dem.tif"
    jacksboro.to_geotiff(out, shape=(300, 200), cog=False)
    img, t = jacksboro.grid(shape=(300, 200))
    with rasterio.open(out) as ds:
        assert ds.tags(ns="IMAGE_STRUCTURE").get("LAYOUT") != "COG"
        assert ds.profile["tiled"]
        assert ds.transform == t
        assert ds.crs.to_epsg() == 32616
        np.testing.assert_array_equal(ds.read(1), img)


def test_geotiff_in_another_crs_samples_the_surface(valley, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(rasters, "_CHUNK_PIXELS", 5000)  # several chunks per window
    out = tmp_path / "ll.tif"
    spec = valley.to_geotiff(out, resolution=2e-5, crs="EPSG:4326")
    with rasterio.open(out) as ds:
        assert ds.crs.to_epsg() == 4326
        z = ds.read(1)
        t = ds.transform
    assert t == spec.transform
    # the raster covers the surface: its lon/lat boundary is inside the bounds
    ll = breakline.crs.transform_xy(valley.vertices[np.unique(valley.triangles), :2], valley.crs, 4326)
    xmin, ymin, xmax, ymax = spec.bounds
    assert xmin <= ll[:, 0].min() and ll[:, 0].max() <= xmax
    assert ymin <= ll[:, 1].min() and ll[:, 1].max() <= ymax
    want = valley.elevations(_centres(t, z.shape), crs=4326).astype(np.float32).reshape(z.shape)
    np.testing.assert_array_equal(z, want)
    assert np.isfinite(z).mean() > 0.5


def test_geotiff_write_error_leaves_nothing(valley, tmp_path) -> None:
    with pytest.raises(OSError):
        valley.to_geotiff(tmp_path / "missing-dir" / "dem.tif", resolution=10.0)
    assert list(tmp_path.iterdir()) == []


def test_a_window_too_large_to_hold_is_an_input_error_naming_it() -> None:
    """Once the core's own "cannot create std::vector larger than max_size()", shown as the caller's mistake."""
    from breakline.tin import MAX_WINDOW_PIXELS, Tin

    tin = Tin(np.array([[0, 0], [1, 0], [0, 1.0]]), np.array([1, 2, 3.0]), np.array([[0, 1, 2]]), np.full((1, 3), -1))
    side = 2**31 - 1
    with pytest.raises(InputError, match=f"{side} x {side} pixels is more than {MAX_WINDOW_PIXELS}") as err:
        tin.rasterize((1e-9, 0, 0, 0, -1e-9, 1), (side, side))
    assert "std::" not in str(err.value)
