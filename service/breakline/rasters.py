"""DEM rasters of a surface: grid definitions, in-memory grids, GeoTIFF export.

Conventions (every function here):

* Grids are north-up, pixel-is-area: the affine transform maps (col, row)
  of a pixel's top-left corner to x, y (rasterio / ``affine.Affine`` order
  ``x = a*col + b*row + c``, ``y = d*col + e*row + f``, with b = d = 0,
  a > 0, e < 0). Each pixel holds the surface **at its centre**,
  ``(c + (col + 0.5) * a, f + (row + 0.5) * e)``, so a pixel equals
  :meth:`Surface.elevations` there, cast to float32.
* Pixels whose centre is outside the surface (beyond its hull or
  boundary, in a void) are NaN. GeoTIFFs declare ``nodata = NaN``: the
  data is float32, NaN can never be a real elevation (a sentinel such as
  -9999 can be, in bathymetry or in feet below a datum), and the TIN
  kernel already yields NaN, so no pixel is rewritten.
* Units: x, y and the resolution in the units of the grid's CRS (metres
  for UTM; degrees for lon/lat output), z as the surface's.

Grid definition (:func:`grid_spec`): give at most one of ``resolution``
(square pixels) and ``shape`` (rows, cols); neither gives square pixels
with about ``DEFAULT_SIZE`` pixels on the long side.

* ``resolution`` without ``bounds``: the surface's bounding box snapped
  outward to multiples of the resolution, so grids of one resolution line
  up pixel for pixel across runs and surfaces.
* ``bounds`` given: the grid starts exactly at their top-left corner
  (xmin, ymax); with a resolution it extends right and down to whole
  pixels (by less than one pixel when the extent is not a multiple).
* ``shape`` given: pixels fill the bounds exactly (they may not be square).

Memory: :func:`write_geotiff` never holds the raster whole. It samples
windows of whole 512-pixel tile rows (about 8 MiB each) straight into a
tiled, ZSTD-1 compressed scratch GeoTIFF, then GDAL's COG driver copies
that block by block into the Cloud-Optimized GeoTIFF, building the
overviews in its own scratch file. Peak memory is one window plus GDAL's
block cache; peak disk about twice the output. The COG driver cannot be
written window by window itself (it only implements CreateCopy), hence
the scratch file.
"""

from __future__ import annotations

import math
import os
import secrets
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from affine import Affine

from . import crs as _crs
from .errors import InputError, NoCrsError
from .progress import ProgressHook, report

if TYPE_CHECKING:
    import pyproj
    from rasterio.crs import CRS as RasterioCrs

    from .surface_data import SurfaceData
    from .tin import Tin

__all__ = [
    "DEFAULT_SIZE",
    "MAX_PIXELS",
    "Bounds",
    "GridSpec",
    "check_pixels",
    "grid",
    "grid_spec",
    "surface_bounds",
    "write_geotiff",
]

#: (xmin, ymin, xmax, ymax)
Bounds = tuple[float, float, float, float]

#: Pixels on the long side of a grid given neither resolution nor shape.
DEFAULT_SIZE = 1000
#: Largest grid :func:`grid` builds in memory (4 GiB of float32); write bigger ones with write_geotiff.
MAX_GRID_PIXELS = 1 << 30
_TILE = 512
_WINDOW_BYTES = 8 << 20
_CHUNK_PIXELS = 1 << 18
# GDAL's block cache while writing (MB): the default, 5% of RAM, would let
# the COG copy keep hundreds of MB of tiles for no gain in a single pass.
_GDAL_CACHE_MB = 64
# Boundary edges are densified this much before transforming them to
# another CRS, so the bounding box follows their curved images.
_DENSIFY = 16


@dataclass(frozen=True)
class GridSpec:
    """A north-up grid: ``transform`` (pixel corner -> x, y) and ``shape`` (rows, cols)."""

    transform: Affine
    shape: tuple[int, int]

    @property
    def bounds(self) -> Bounds:
        """(xmin, ymin, xmax, ymax) of the pixel edges."""
        t, (h, w) = self.transform, self.shape
        return (t.c, t.f + h * t.e, t.c + w * t.a, t.f)

    def centres(self, rows: tuple[int, int]) -> npt.NDArray[np.float64]:
        """(n, 2) x, y of the pixel centres of ``rows`` (begin, end), row-major."""
        t, w = self.transform, self.shape[1]
        x = t.c + (np.arange(w) + 0.5) * t.a
        y = t.f + (np.arange(rows[0], rows[1]) + 0.5) * t.e
        xx, yy = np.meshgrid(x, y)
        return np.column_stack([xx.ravel(), yy.ravel()])


def _finite_bounds(bounds: Sequence[float]) -> Bounds:
    try:
        b = tuple(float(v) for v in bounds)
    except (TypeError, ValueError):
        raise InputError(f"bounds must be (xmin, ymin, xmax, ymax), got {bounds!r}") from None
    if len(b) != 4 or not all(math.isfinite(v) for v in b) or b[0] > b[2] or b[1] > b[3]:
        raise InputError(f"bounds must be finite (xmin, ymin, xmax, ymax) with min <= max, got {bounds!r}")
    return (b[0], b[1], b[2], b[3])


#: the most pixels :func:`write_geotiff` writes unless told otherwise: 400 M
#: float32 pixels are 1.6 GB uncompressed, minutes of sampling
MAX_PIXELS = 400_000_000

#: the most pixels a grid may have on a side (GDAL's int sizes)
_MAX_SIDE = 2**31 - 1


def check_pixels(shape: tuple[int, int], limit: int, name: str = "max_pixels") -> None:
    """Refuse a (rows, cols) grid of more than ``limit`` pixels (``name`` is the setting that sets it)."""
    h, w = shape
    if h * w > limit:
        raise InputError(f"a {h} x {w} grid is {h * w} pixels, more than the limit of {limit} ({name})")


def _pixels(extent: float, res: float) -> int:
    # A relative slack so an extent that is a multiple of res (up to
    # rounding) does not get an extra column.
    return max(1, math.ceil(extent / res - 1e-9))


def grid_spec(
    bounds: Bounds,
    resolution: float | None = None,
    shape: tuple[int, int] | None = None,
    snap: bool = False,
) -> GridSpec:
    """The grid covering ``bounds`` (see the module docstring for the rules).

    Args:
        bounds: (xmin, ymin, xmax, ymax) to cover.
        resolution: pixel size (square pixels), > 0.
        shape: (rows, cols) >= 1; exclusive with ``resolution``.
        snap: with a resolution, snap ``bounds`` outward to its multiples.

    Raises:
        InputError: both or invalid resolution / shape, a zero extent
            without a resolution, or a grid over 2**31 - 1 pixels a side.
    """
    xmin, ymin, xmax, ymax = _finite_bounds(bounds)
    if resolution is not None and shape is not None:
        raise InputError("give a resolution or a shape, not both")
    dx, dy = xmax - xmin, ymax - ymin
    if shape is not None:
        h, w = (int(v) for v in shape)
        if h < 1 or w < 1:
            raise InputError(f"shape must be (rows, cols) >= 1, got {shape!r}")
        if not (dx > 0 and dy > 0):
            raise InputError(f"bounds {bounds!r} have zero extent; give a resolution")
        spec = GridSpec(Affine(dx / w, 0.0, xmin, 0.0, -dy / h, ymax), (h, w))
    else:
        if resolution is None:
            if not max(dx, dy) > 0:
                raise InputError(f"bounds {bounds!r} have zero extent; give a resolution")
            res, snap = max(dx, dy) / DEFAULT_SIZE, False
            if not res > 0:  # a subnormal extent: its thousandth is zero
                raise InputError(f"bounds {bounds!r}: an extent of {max(dx, dy)!r} is too small to divide into pixels")
        else:
            res = float(resolution)
            if not (math.isfinite(res) and res > 0):
                raise InputError(f"resolution must be a finite number > 0, got {resolution!r}")
        # checked before any quotient is made an integer: a tiny resolution
        # (5e-324) over a real extent is an infinite pixel count, and
        # snapping divides the corners themselves by it
        cols, rows, corner = dx / res, dy / res, max(abs(xmin), abs(ymax), abs(xmax), abs(ymin)) / res
        if not (cols <= _MAX_SIDE and rows <= _MAX_SIDE and (math.isfinite(corner) or not snap)):
            raise InputError(
                f"resolution {res!r} gives a grid of {rows:.3g} x {cols:.3g} pixels, more than {_MAX_SIDE} on a side"
            )
        if snap:
            xmin, ymax = math.floor(xmin / res) * res, math.ceil(ymax / res) * res
            xmax, ymin = math.ceil(xmax / res) * res, math.floor(ymin / res) * res
        w, h = _pixels(xmax - xmin, res), _pixels(ymax - ymin, res)
        spec = GridSpec(Affine(res, 0.0, xmin, 0.0, -res, ymax), (h, w))
    if max(spec.shape) > _MAX_SIDE:
        raise InputError(f"a grid of {spec.shape[0]} x {spec.shape[1]} pixels is too large")
    return spec


def _tin(surface: SurfaceData) -> Tin:
    if surface.triangles.shape[0] == 0:
        raise InputError("the surface has no triangles, so it has no raster")
    return surface.tin


def _boundary_xy(surface: SurfaceData) -> npt.NDArray[np.float64]:
    """Points along the surface's outer and inner boundary edges, densified."""
    t, nb, v = surface.triangles, surface.neighbors, surface.vertices
    ends = [(t[:, (i + 1) % 3], t[:, (i + 2) % 3]) for i in range(3)]
    a = np.concatenate([e[0][nb[:, i] < 0] for i, e in enumerate(ends)])
    b = np.concatenate([e[1][nb[:, i] < 0] for i, e in enumerate(ends)])
    s = np.linspace(0.0, 1.0, _DENSIFY, endpoint=False)[None, :, None]
    pa, pb = v[a, None, :2], v[b, None, :2]
    return (pa + s * (pb - pa)).reshape(-1, 2)


def surface_bounds(surface: SurfaceData, crs: _crs.CrsLike | None = None) -> Bounds:
    """Bounding box of the surface's triangles, in ``crs`` (default its own CRS).

    In another CRS it is the box of its densified boundary edges, which
    bound the image of the whole surface.
    """
    _tin(surface)
    xy = _boundary_xy(surface)
    move = _reprojection(surface, crs)
    if move is not None:
        xy = _crs.transform_xy(xy, *move)
        xy = xy[np.isfinite(xy).all(axis=1)]
        if xy.shape[0] == 0:
            raise InputError(f"the surface cannot be projected to {move[1].to_string()}")
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _reprojection(surface: SurfaceData, crs: _crs.CrsLike | None) -> tuple[pyproj.CRS, pyproj.CRS] | None:
    """(the surface's CRS, ``crs``) when ``crs`` is another CRS than the surface's, else None."""
    if crs is None:
        return None
    if surface.crs is None:
        raise NoCrsError()
    target = _crs.as_crs(crs)
    return None if target == surface.crs else (surface.crs, target)


def _resolve(
    surface: SurfaceData,
    resolution: float | None,
    shape: tuple[int, int] | None,
    bounds: Bounds | None,
    crs: _crs.CrsLike | None,
) -> GridSpec:
    if bounds is None:
        return grid_spec(surface_bounds(surface, crs), resolution, shape, snap=True)
    return grid_spec(bounds, resolution, shape)


Sampler = Callable[[tuple[int, int]], npt.NDArray[np.float32]]


def _sampler(surface: SurfaceData, spec: GridSpec, crs: _crs.CrsLike | None) -> Sampler:
    """rows (begin, end) -> float32 (end - begin, cols) pixels of ``spec``."""
    tin = _tin(surface)
    move = _reprojection(surface, crs)
    if move is None:
        return lambda rows: tin.rasterize(spec.transform, spec.shape, rows=rows)
    import pyproj

    # Pixel centres in the output CRS, taken back to the surface's CRS
    # and interpolated there: the surface is never resampled twice.
    source, target = move
    back = pyproj.Transformer.from_crs(target, source, always_xy=True)

    def sample(rows: tuple[int, int]) -> npt.NDArray[np.float32]:
        w = spec.shape[1]
        out = np.empty((rows[1] - rows[0], w), dtype=np.float32)
        # a few rows at a time: the float64 centres cost 16 bytes a pixel
        step = max(1, _CHUNK_PIXELS // w)
        for r in range(rows[0], rows[1], step):
            r1 = min(rows[1], r + step)
            xy = spec.centres((r, r1))
            x, y = back.transform(xy[:, 0], xy[:, 1])
            z = tin.interpolate_linear(np.column_stack([x, y]))  # NaN where the transform failed (inf)
            out[r - rows[0] : r1 - rows[0]] = np.asarray(z).reshape(r1 - r, w)
        return out

    return sample


def grid(
    surface: SurfaceData,
    resolution: float | None = None,
    shape: tuple[int, int] | None = None,
    bounds: Bounds | None = None,
    crs: _crs.CrsLike | None = None,
) -> tuple[npt.NDArray[np.float32], Affine]:
    """The surface sampled on a grid, in memory.

    Args:
        surface: the surface.
        resolution, shape, bounds: the grid (module docstring); bounds in
            ``crs``.
        crs: CRS of the grid; default the surface's.

    Returns:
        (float32 (rows, cols) array, NaN outside the surface; its transform).

    Raises:
        InputError: the surface has no triangles, bad grid parameters, a
            grid over :data:`MAX_GRID_PIXELS`, or ``crs`` for a surface
            without one (:class:`~breakline.errors.NoCrsError`).
    """
    spec = _resolve(surface, resolution, shape, bounds, crs)
    h, w = spec.shape
    if h * w > MAX_GRID_PIXELS:
        raise InputError(f"a {h} x {w} grid is too large for memory; write it with to_geotiff")
    return _sampler(surface, spec, crs)((0, h)), spec.transform


def _rio_crs(surface: SurfaceData, crs: _crs.CrsLike | None) -> RasterioCrs | None:
    from rasterio.crs import CRS

    target = _crs.as_crs(crs) if crs is not None else surface.crs
    return None if target is None else CRS.from_wkt(target.to_wkt())


def write_geotiff(
    surface: SurfaceData,
    path: str | os.PathLike[str],
    resolution: float | None = None,
    shape: tuple[int, int] | None = None,
    bounds: Bounds | None = None,
    crs: _crs.CrsLike | None = None,
    *,
    cog: bool = True,
    progress: ProgressHook | None = None,
    max_pixels: int = MAX_PIXELS,
) -> GridSpec:
    """Write the surface as a float32 GeoTIFF, window by window.

    Args:
        surface: the surface.
        path: output file (replaced atomically: a failed write leaves no
            partial file).
        resolution, shape, bounds: the grid (module docstring); bounds in
            ``crs``.
        crs: CRS of the raster; default the surface's. Another CRS
            samples the surface at each pixel centre transformed back
            (pyproj), so pixels are still exact surface values.
        cog: True (default): a Cloud-Optimized GeoTIFF (512 px tiles,
            DEFLATE with the floating-point predictor, AVERAGE overviews
            down to one tile). False: a plain tiled GeoTIFF, no overviews.
        progress: called ``("dem", windows done, windows)``, then
            ``("cog", 0|1, 1)`` around the COG copy.
        max_pixels: a larger grid is refused before any work
            (:func:`check_pixels`).

    Returns:
        the grid written.

    Raises:
        InputError: the surface has no triangles, bad grid parameters, or
            ``crs`` for a surface without one
            (:class:`~breakline.errors.NoCrsError`).
        OSError: the file cannot be written (rasterio's errors are OSErrors).
    """
    import rasterio
    import rasterio.shutil
    from rasterio.windows import Window

    spec = _resolve(surface, resolution, shape, bounds, crs)
    check_pixels(spec.shape, max_pixels)
    sample = _sampler(surface, spec, crs)
    h, w = spec.shape
    step = _TILE * max(1, _WINDOW_BYTES // (_TILE * w * 4))
    windows = [(r, min(h, r + step)) for r in range(0, h, step)]
    out = Path(path)
    profile: dict[str, object] = {
        "driver": "GTiff",
        "width": w,
        "height": h,
        "count": 1,
        "dtype": "float32",
        "nodata": float("nan"),
        "crs": _rio_crs(surface, crs),
        "transform": spec.transform,
        "tiled": True,
        "blockxsize": _TILE,
        "blockysize": _TILE,
        "bigtiff": "IF_SAFER",
    }
    if cog:
        # scratch tiles only need to be cheap to write and read once
        profile.update(compress="zstd", zstd_level=1)
    else:
        profile.update(compress="deflate", predictor=3)
    # Scratch files beside the output: same file system (atomic rename,
    # and /tmp may be too small for a big DEM); plain names, not mkstemp,
    # so the result gets the usual umask permissions.
    tag = f"{os.getpid()}.{secrets.token_hex(4)}"
    tmp = out.with_name(f".{out.name}.{tag}.tmp.tif")
    scratch = out.with_name(f".{out.name}.{tag}.src.tif") if cog else tmp
    try:
        with rasterio.Env(GDAL_CACHEMAX=_GDAL_CACHE_MB), rasterio.open(scratch, "w", **profile) as ds:
            ds.update_tags(AREA_OR_POINT="Area")
            ds.set_band_description(1, "elevation")
            report(progress, "dem", 0, len(windows))
            for k, (r0, r1) in enumerate(windows):
                ds.write(sample((r0, r1)), 1, window=Window(0, r0, w, r1 - r0))
                report(progress, "dem", k + 1, len(windows))
        if cog:
            report(progress, "cog", 0, 1)
            with rasterio.Env(GDAL_CACHEMAX=_GDAL_CACHE_MB):
                rasterio.shutil.copy(
                    scratch,
                    tmp,
                    driver="COG",
                    compress="DEFLATE",
                    predictor="YES",  # floating-point predictor for float32
                    blocksize=_TILE,
                    overviews="AUTO",
                    resampling="AVERAGE",  # mean of the valid (non-NaN) pixels
                    bigtiff="IF_SAFER",
                )
            report(progress, "cog", 1, 1)
        os.replace(tmp, out)
    finally:
        for p in {tmp, scratch}:
            p.unlink(missing_ok=True)
    return spec
