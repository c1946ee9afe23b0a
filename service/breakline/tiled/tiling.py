"""The tile grid of a tiled DEM, aligned to the output COG's internal blocks.

The raster is the one :func:`breakline.rasters.grid_spec` defines for the
survey's bounding box at a resolution (snapped outward, as the
single-process DEM), so both write the same pixels on the same grid. A tile
is ``tile_size`` x ``tile_size`` pixels (the last row and column of tiles
may be smaller), ``tile_size`` a multiple of the COG block size, so every
block of the output belongs to exactly one tile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from affine import Affine

from ..errors import InputError
from ..rasters import Bounds, grid_spec

__all__ = ["TileGrid", "check_sizes", "tile_grid"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TileGrid:
    """The raster (``transform``, ``shape``) cut into square tiles of ``tile`` pixels.

    Tile ``(i, j)`` is the ``i``-th tile row (from the top), ``j``-th column.
    """

    transform: Affine
    shape: tuple[int, int]
    tile: int
    block: int

    @property
    def tiles_shape(self) -> tuple[int, int]:
        """(tile rows, tile columns)."""
        h, w = self.shape
        return (math.ceil(h / self.tile), math.ceil(w / self.tile))

    def tiles(self) -> list[tuple[int, int]]:
        """Every tile, row-major."""
        ni, nj = self.tiles_shape
        return [(i, j) for i in range(ni) for j in range(nj)]

    def window(self, i: int, j: int) -> tuple[int, int, int, int]:
        """(row0, row1, col0, col1) of tile (i, j)'s pixels in the raster."""
        h, w = self.shape
        r0, c0 = i * self.tile, j * self.tile
        return (r0, min(h, r0 + self.tile), c0, min(w, c0 + self.tile))

    def box(self, i: int, j: int) -> Bounds:
        """(xmin, ymin, xmax, ymax) of tile (i, j)'s pixel edges."""
        r0, r1, c0, c1 = self.window(i, j)
        t = self.transform
        return (t.c + c0 * t.a, t.f + r1 * t.e, t.c + c1 * t.a, t.f + r0 * t.e)

    def centres(self, i: int, j: int) -> FloatArray:
        """(n, 2) pixel centres of tile (i, j), row-major, computed exactly as
        the core's raster kernel does (``x0 + (col + 0.5) * dx``,
        ``y_top - (row + 0.5) * dy``) so a centre has the same bits in both."""
        r0, r1, c0, c1 = self.window(i, j)
        t = self.transform
        x = t.c + (np.arange(c0, c1, dtype=np.float64) + 0.5) * t.a
        y = t.f - (np.arange(r0, r1, dtype=np.float64) + 0.5) * (-t.e)
        xx, yy = np.meshgrid(x, y)
        return np.column_stack([xx.ravel(), yy.ravel()])

    def tile_of(self, xy: FloatArray) -> npt.NDArray[np.int64]:
        """The flat tile index (``i * columns + j``) each (x, y) is binned to
        (points beyond the raster go to the nearest edge tile)."""
        ni, nj = self.tiles_shape
        t = self.transform
        size = self.tile * t.a
        j = np.clip(np.floor((xy[:, 0] - t.c) / size), 0, nj - 1).astype(np.int64)
        i = np.clip(np.floor((t.f - xy[:, 1]) / (self.tile * -t.e)), 0, ni - 1).astype(np.int64)
        return i * nj + j


def check_sizes(tile_size: int, block_size: int) -> None:
    """Raise InputError unless ``block_size`` is a positive multiple of 16 (GeoTIFF tiles) and
    ``tile_size`` a positive multiple of it."""
    if block_size < 16 or block_size % 16:
        raise InputError(f"block_size must be a positive multiple of 16 pixels, got {block_size!r}")
    if tile_size < block_size or tile_size % block_size:
        raise InputError(f"tile_size must be a positive multiple of the block size {block_size}, got {tile_size!r}")


def tile_grid(bounds: Bounds, resolution: float, tile_size: int, block_size: int) -> TileGrid:
    """The tile grid over ``bounds`` (the survey's box, snapped outward to ``resolution``); sizes as
    :func:`check_sizes` requires."""
    check_sizes(tile_size, block_size)
    spec = grid_spec(bounds, resolution, snap=True)
    return TileGrid(spec.transform, spec.shape, tile_size, block_size)
