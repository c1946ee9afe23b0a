"""The COG of a tiled DEM, written by the driver from the tiles' pixel files.

Every tile file must be present (a missing one is an error, never a hole
in the DEM). The tiles are written window by window into a tiled scratch
GeoTIFF whose blocks they fill exactly (tiles are multiples of the block
size), then GDAL's COG driver copies it with overviews, as
:func:`breakline.rasters.write_geotiff` does; the output path is replaced
atomically, so a failure leaves nothing half-written there.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from typing import Any

import numpy as np

from .task import tile_path
from .tiling import TileGrid

__all__ = ["assemble_cog", "missing_tiles"]

_GDAL_CACHE_MB = 64


def missing_tiles(grid: TileGrid, tiles_dir: str | os.PathLike[str]) -> list[tuple[int, int]]:
    """The tiles whose pixel file is absent."""
    return [(i, j) for i, j in grid.tiles() if not tile_path(tiles_dir, i, j).is_file()]


def assemble_cog(grid: TileGrid, tiles_dir: str | os.PathLike[str], output: str | os.PathLike[str], crs: Any) -> None:
    """Write ``output`` (float32 COG, nodata NaN, overviews) from the tile files in ``tiles_dir``.

    Raises:
        RuntimeError: a tile file is missing or has the wrong shape.
    """
    import rasterio
    import rasterio.shutil
    from rasterio.crs import CRS
    from rasterio.windows import Window

    missing = missing_tiles(grid, tiles_dir)
    if missing:
        raise RuntimeError(f"tiled dem: {len(missing)} tile(s) missing, first {missing[0]}")
    h, w = grid.shape
    out = Path(output)
    tag = f"{os.getpid()}.{secrets.token_hex(4)}"
    scratch = out.with_name(f".{out.name}.{tag}.src.tif")
    tmp = out.with_name(f".{out.name}.{tag}.tmp.tif")
    profile: dict[str, object] = {
        "driver": "GTiff", "width": w, "height": h, "count": 1, "dtype": "float32",
        "nodata": float("nan"), "crs": None if crs is None else CRS.from_wkt(crs.to_wkt()), "transform": grid.transform, "tiled": True,
        "blockxsize": grid.block, "blockysize": grid.block, "bigtiff": "IF_SAFER",
        "compress": "zstd", "zstd_level": 1,
    }  # fmt: skip
    try:
        with rasterio.Env(GDAL_CACHEMAX=_GDAL_CACHE_MB), rasterio.open(scratch, "w", **profile) as ds:
            ds.update_tags(AREA_OR_POINT="Area")
            ds.set_band_description(1, "elevation")
            for i, j in grid.tiles():
                r0, r1, c0, c1 = grid.window(i, j)
                z = np.load(tile_path(tiles_dir, i, j))
                if z.shape != (r1 - r0, c1 - c0) or z.dtype != np.float32:
                    raise RuntimeError(f"tiled dem: tile {(i, j)} has shape {z.shape} {z.dtype}")
                ds.write(z, 1, window=Window(c0, r0, c1 - c0, r1 - r0))
        with rasterio.Env(GDAL_CACHEMAX=_GDAL_CACHE_MB):
            rasterio.shutil.copy(
                scratch, tmp, driver="COG", compress="DEFLATE", predictor="YES", blocksize=grid.block,
                overviews="AUTO", resampling="AVERAGE", bigtiff="IF_SAFER",
            )  # fmt: skip
        os.replace(tmp, out)
    finally:
        for p in (tmp, scratch):
            p.unlink(missing_ok=True)
