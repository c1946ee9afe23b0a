"""The pre-pass of a tiled DEM: the inputs read once, the survey points binned per tile into a spill store.

The driver reads every input file itself (the readers of
:mod:`breakline.io`, projected and merged exactly as
:meth:`breakline.Surface.from_files` does, so coordinates have the same
bits); scaling past one process's memory needs per-file header boxes and
chunked binning instead, which is a remaining item.

The spill store is a directory on local disk with one ``.npy`` per tile:
an (n, 4) float64 array ``x, y, z, i`` of the points binned to that tile,
``i`` the point's index in the merged input (so a task can restore input
order, which decides duplicate merging and ties). A task reads the bins
of the tiles its read region touches (:meth:`SpillStore.points_in`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .. import crs as _crs
from .. import io as _in
from ..construction.project import project
from ..errors import InputError
from ..rasters import Bounds
from ..triangulation import triangulate
from .tiling import TileGrid

__all__ = ["SpillStore", "Survey", "read_survey"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Survey:
    """What the pre-pass keeps of the inputs.

    Attributes:
        points: (n, 3) survey points in the working CRS, merged input order.
        breaklines: each (k, 3) x, y, z in the working CRS, in input order.
        crs: the working CRS.
        bounds: the bounding box of every point and breakline vertex (nothing exists beyond it).
        hull: (h, 2) the convex hull of all of them, counter-clockwise.
    """

    points: FloatArray
    breaklines: list[FloatArray]
    crs: object
    bounds: Bounds
    hull: FloatArray


def _read(path: str | os.PathLike[str], crs: _crs.CrsLike | None) -> _in.SurfaceInput:
    if str(path).lower().endswith((".geojson", ".json")):
        return _in.read_geojson(path)
    return _in.read_file(path, crs=crs)


def _check_supported(inp: _in.SurfaceInput) -> None:
    """Refuse what tiled DEMs do not certify yet (lakes, boundaries, draped lines)."""
    if inp.lakes:
        raise InputError(f"{inp.lakes[0].where.label()}: lakes are not supported by tiled DEMs yet")
    if inp.boundaries:
        raise InputError(f"{inp.boundaries[0].where.label()}: boundaries are not supported by tiled DEMs yet")
    for ln in inp.breaklines:
        if ln.z is None:
            raise InputError(f"{ln.where.label()}: 2D (draped) breaklines are not supported by tiled DEMs yet")


def convex_hull(xy: FloatArray) -> FloatArray:
    """The convex hull of (n, 2) points, counter-clockwise: the boundary of their Delaunay triangulation."""
    if xy.shape[0] < 3:
        return xy.copy()
    tri = triangulate(xy)
    t, nb = tri.triangles, tri.neighbors
    a = np.concatenate([t[nb[:, i] < 0, (i + 1) % 3] for i in range(3)])
    b = np.concatenate([t[nb[:, i] < 0, (i + 2) % 3] for i in range(3)])
    nxt = dict(zip(a.tolist(), b.tolist()))
    ring = [int(a[0])]
    while len(ring) < len(nxt):
        ring.append(nxt[ring[-1]])
    return np.ascontiguousarray(tri.vertices[ring, :2])


def read_survey(paths: Sequence[str | os.PathLike[str]], crs: _crs.CrsLike | None = None) -> Survey:
    """Read and project every input (see the module docstring).

    Raises:
        InputError: no inputs, no survey points, or input tiled DEMs do not support yet.
    """
    if not paths:
        raise InputError("tiled dem: no files given")
    inputs = [_read(p, crs) for p in paths]
    for inp in inputs:
        _check_supported(inp)
    merged, _ = project(inputs)
    if len(merged.points) == 0:
        raise InputError("tiled dem: the inputs have no survey points")
    lines = [np.column_stack([ln.xy, ln.z]) for ln in merged.breaklines if ln.z is not None]
    xy = merged.all_xy()
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    return Survey(
        points=merged.points.xyz,
        breaklines=lines,
        crs=merged.crs,
        bounds=(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])),
        hull=convex_hull(xy),
    )


class SpillStore:
    """One ``.npy`` of binned points per tile in ``root`` (see the module docstring)."""

    def __init__(self, root: str | os.PathLike[str], grid: TileGrid) -> None:
        self.root = Path(root)
        self.grid = grid

    def path(self, k: int) -> Path:
        return self.root / f"points-{k}.npy"

    def write(self, points: FloatArray) -> list[int]:
        """Bin (n, 3) points by tile; returns the count per flat tile index."""
        self.root.mkdir(parents=True, exist_ok=True)
        ni, nj = self.grid.tiles_shape
        k = self.grid.tile_of(points[:, :2])
        order = np.argsort(k, kind="stable")
        table = np.column_stack([points, np.arange(points.shape[0], dtype=np.float64)])[order]
        counts = np.bincount(k, minlength=ni * nj)
        start = 0
        for t, n in enumerate(counts.tolist()):
            np.save(self.path(t), table[start : start + n])
            start += n
        return counts.tolist()

    def points_in(self, box: Bounds) -> FloatArray:
        """(n, 3) every stored point with ``xmin <= x <= xmax`` and ``ymin <= y <= ymax``, in input order."""
        g = self.grid
        ni, nj = g.tiles_shape
        xmin, ymin, xmax, ymax = box
        t = g.transform
        sx, sy = g.tile * t.a, g.tile * -t.e
        j0 = max(0, int(np.floor((xmin - t.c) / sx)) - 1)
        j1 = min(nj - 1, int(np.floor((xmax - t.c) / sx)) + 1)
        i0 = max(0, int(np.floor((t.f - ymax) / sy)) - 1)
        i1 = min(ni - 1, int(np.floor((t.f - ymin) / sy)) + 1)
        parts = [np.load(self.path(i * nj + j)) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)]
        table = np.concatenate(parts) if parts else np.empty((0, 4))
        x, y = table[:, 0], table[:, 1]
        table = table[(x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)]
        return np.ascontiguousarray(table[np.argsort(table[:, 3], kind="stable"), :3])
