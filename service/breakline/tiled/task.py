"""One tile's work: read its points plus a halo, triangulate, certify, sample, write the tile's pixels atomically.

:func:`run_tile` runs on a Dask worker (or anywhere): it needs only the
:class:`TileJob` (small: the grid, the survey's box and hull, the
breaklines) and the spill store on a file system it can read. Where a
pixel's triangle is not certified (:mod:`.certify`) the halo is doubled
and the tile done again; once the read region covers the whole survey
every triangle is certified, so the loop ends.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import io as _in
from ..atomic import atomic_output
from ..options import Role
from ..rasters import Bounds
from ..surface import Surface
from . import certify
from .spill import SpillStore
from .tiling import TileGrid

__all__ = ["TileJob", "TileResult", "run_tile", "tile_path"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TileJob:
    """Everything a tile task needs besides the spill store's files.

    Attributes:
        i, j: the tile.
        grid: the tile grid.
        spill: the spill store's directory.
        out: the directory the tile's pixels are written to (:func:`tile_path`).
        bounds: the survey's bounding box; hull: its convex hull.
        breaklines: every breakline, (k, 3), in input order.
        halo: the first halo (x, y units).
        crs: the working CRS.
        options: the surface options (:class:`breakline.SurfaceOptions` fields).
    """

    i: int
    j: int
    grid: TileGrid
    spill: str
    out: str
    bounds: Bounds
    hull: FloatArray
    breaklines: list[FloatArray]
    halo: float
    crs: Any = None
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TileResult:
    """What a tile task reports: points read (last try), halo growths, the halo used, seconds."""

    i: int
    j: int
    points: int
    growths: int
    halo: float
    seconds: float


def tile_path(out: str | os.PathLike[str], i: int, j: int) -> Path:
    """The file of tile (i, j)'s float32 pixels."""
    return Path(out) / f"tile-{i}-{j}.npy"


def _lines_touching(lines: list[FloatArray], box: Bounds) -> list[tuple[int, FloatArray]]:
    """(input index, line) of every line whose bounding box meets ``box`` (a superset of those touching it)."""
    xmin, ymin, xmax, ymax = box
    out = []
    for k, ln in enumerate(lines):
        lo, hi = ln[:, :2].min(axis=0), ln[:, :2].max(axis=0)
        if lo[0] <= xmax and hi[0] >= xmin and lo[1] <= ymax and hi[1] >= ymin:
            out.append((k, ln))
    return out


def _local_input(points: FloatArray, lines: list[tuple[int, FloatArray]], crs: Any) -> _in.SurfaceInput:
    pts = _in.PointSet.from_source(points, np.arange(points.shape[0], dtype=np.int64), None, "array")
    brk = [
        _in.Line(ln[:, :2].copy(), ln[:, 2].copy(), _in.Where(Role.BREAKLINE.value, None, k, "breaklines"),
                 np.arange(ln.shape[0], dtype=np.int64))
        for k, ln in lines
    ]  # fmt: skip
    return _in.SurfaceInput(points=pts, breaklines=brk, crs=crs)


def _constrained(triangles: npt.NDArray[np.int32], edges: npt.NDArray[np.int32]) -> npt.NDArray[np.bool_]:
    """(t, 3): edge k of each triangle (opposite corner k) is one of ``edges`` ((e, 2) vertex pairs, a < b)."""
    if edges.shape[0] == 0:
        return np.zeros(triangles.shape, dtype=bool)
    n = np.int64(max(int(triangles.max()), int(edges.max())) + 1)
    keys = np.sort(edges[:, 0].astype(np.int64) * n + edges[:, 1])
    out = np.empty(triangles.shape, dtype=bool)
    for k in range(3):
        u, w = triangles[:, (k + 1) % 3].astype(np.int64), triangles[:, (k + 2) % 3].astype(np.int64)
        out[:, k] = np.isin(np.minimum(u, w) * n + np.maximum(u, w), keys)
    return out


def _certified(
    v: FloatArray,
    t: npt.NDArray[np.int32],
    edges: npt.NDArray[np.int32],
    region: certify.ReadRegion,
    hull: FloatArray,
) -> npt.NDArray[np.bool_]:
    """Certify triangles ``t`` (:func:`.certify.certified`): first with their own constrained edges as
    chords, then the failures again with every constraint piece that cuts their disk and the survey's hull."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    own = certify.Chords.own(a, b, c, _constrained(t, edges))
    good = certify.certified(a, b, c, region, own)
    (bad,) = np.nonzero(~good)
    if bad.size:
        chords = own
        if edges.shape[0]:
            chords = chords + certify.crossing_chords(a, b, c, bad, v[edges[:, 0]], v[edges[:, 1]])
        # the second pass on the failures only: chords renumbered into them
        renumber = np.full(t.shape[0], -1, dtype=np.intp)
        renumber[bad] = np.arange(bad.size)
        keep = renumber[chords.tri] >= 0
        mine = certify.Chords(renumber[chords.tri[keep]], chords.u[keep], chords.v[keep], chords.w[keep])
        good[bad] = certify.certified(a[bad], b[bad], c[bad], region, mine, hull)
    return good


def _finite(region: certify.ReadRegion, survey: Bounds) -> Bounds:
    """The region clipped to the survey's box (open sides end there)."""
    xmin, ymin, xmax, ymax = region.box
    return (max(xmin, survey[0]), max(ymin, survey[1]), min(xmax, survey[2]), min(ymax, survey[3]))


def sample_tile(job: TileJob, centres: FloatArray, halo: float) -> tuple[npt.NDArray[np.float32], bool, int]:
    """(pixels, every pixel certified, points read) of one try with ``halo``."""
    region = certify.ReadRegion.around(job.grid.box(job.i, job.j), halo, job.bounds)
    box = _finite(region, job.bounds)
    points = SpillStore(job.spill, job.grid).points_in(box)
    nan = np.full(centres.shape[0], np.nan, dtype=np.float32)
    lines = _lines_touching(job.breaklines, box)
    if points.shape[0] + sum(ln.shape[0] for _, ln in lines) < 3:
        return nan, region.everything or bool(certify.outside_hull(centres, job.hull).all()), int(points.shape[0])
    surface = Surface.from_input(_local_input(points, lines, job.crs), **job.options)
    if surface.triangles.shape[0] == 0:
        return nan, region.everything or bool(certify.outside_hull(centres, job.hull).all()), int(points.shape[0])
    tin = surface.tin
    tri = tin.locate(centres)
    inside = tri >= 0
    # a pixel outside the local TIN is NaN in the global one only if surely outside the survey's hull
    ok = np.zeros(centres.shape[0], dtype=bool)
    if not region.everything:
        ok[~inside] = certify.outside_hull(centres[~inside], job.hull)
    else:
        ok[~inside] = True
    used = np.unique(tri[inside])
    lookup = np.zeros(surface.triangles.shape[0], dtype=bool)
    lookup[used] = _certified(
        surface.vertices[:, :2], surface.triangles[used], surface.constrained_edges, region, job.hull
    )
    ok[inside] = lookup[tri[inside]]
    if not ok.all():
        return nan, False, int(points.shape[0])
    return tin.interpolate_linear(centres).astype(np.float32), True, int(points.shape[0])


def run_tile(job: TileJob) -> TileResult:
    """Do tile (i, j): grow the halo until every pixel is certified, then write its pixels atomically."""
    start = time.perf_counter()
    centres = job.grid.centres(job.i, job.j)
    halo, growths = job.halo, 0
    while True:
        z, ok, n = sample_tile(job, centres, halo)
        if ok:
            break
        halo, growths = 2.0 * halo, growths + 1
    r0, r1, c0, c1 = job.grid.window(job.i, job.j)
    with atomic_output(tile_path(job.out, job.i, job.j)) as f:
        np.save(f, z.reshape(r1 - r0, c1 - c0))
    return TileResult(job.i, job.j, n, growths, halo, time.perf_counter() - start)
