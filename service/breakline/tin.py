"""Terrain surfaces on a TIN: location, linear heights, rasters, contours.

A :class:`Tin` is a triangulation with one height per vertex, e.g. the
result of :func:`breakline.triangulate` with (n, 3) points, possibly with
triangles removed (lakes, outside a boundary). The kernels run in C++
(``breakline._core.TinIndex``, built on first use) with the GIL released.

Which triangle owns a point on a shared edge or vertex is decided exactly
and consistently (see ``core/include/blcore/tin.hpp``): interior edges by the
top-left rule of rasterizers, boundary edges inclusively. ``locate``,
``interpolate_linear`` and ``rasterize`` all use that rule, so a pixel always
equals ``interpolate_linear`` at its centre, cast to float32.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import InputError, core_errors
from .triangulation import Triangulation
from .validation import index_array, levels_array, values_array, xy_array

__all__ = ["MAX_WINDOW_PIXELS", "Tin"]

#: the most pixels :meth:`Tin.rasterize` computes in one call: its answer is
#: one float32 array (2**32 pixels are 16 GiB); larger rasters go window by window
MAX_WINDOW_PIXELS = 2**32

Contour = tuple[npt.NDArray[np.float64], bool]
#: A band's polygons, each a list of closed (k, 2) rings (see :meth:`Tin.contour_bands`).
Band = list[list[npt.NDArray[np.float64]]]


def _own_read_only(a: npt.NDArray[np.float64]) -> bool:
    """True for the read-only x, y copy a Tin makes of its vertices."""
    return a.base is None and not a.flags.writeable


def _unchangeable(a: npt.NDArray[np.generic]) -> bool:
    """True iff no array or buffer can write a's memory: a and every array it
    views are read-only, down to a read-only root (bytes, a read-only mmap)."""
    root: object = a
    while isinstance(root, np.ndarray):
        if root.flags.writeable:
            return False
        if root.base is None:
            return False  # owns its memory, read-only for now only: setflags(write=True) undoes it
        root = root.base
    try:
        return memoryview(root).readonly  # type: ignore[arg-type]  # any object; TypeError if no buffer
    except TypeError:
        return False


@dataclass(frozen=True, eq=False)
class Tin:
    """A TIN: (N, 2) vertices, (N,) z, (T, 3) CCW triangles and their neighbours.

    ``neighbors[t, i]`` is the triangle across the edge opposite
    ``triangles[t, i]``, or -1 on the TIN's boundary (hull, holes).
    """

    vertices: npt.NDArray[np.float64]
    z: npt.NDArray[np.float64]
    triangles: npt.NDArray[np.int32]
    neighbors: npt.NDArray[np.int32]
    _index: list[_core.TinIndex] = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        vertices = xy_array(self.vertices, "vertices")
        if vertices.base is None:  # our own copy: read-only, so the index may read it in place
            vertices.setflags(write=False)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "z", values_array(self.z, "z", vertices.shape[0]))
        object.__setattr__(self, "triangles", index_array(self.triangles, "triangles", 3, item="vertex"))
        object.__setattr__(self, "neighbors", index_array(self.neighbors, "neighbors", 3, item="triangle"))

    @classmethod
    def from_triangulation(cls, tri: Triangulation, z: npt.ArrayLike | None = None) -> Tin:
        """The TIN of ``tri``; z defaults to its third vertex column."""
        if z is None:
            if tri.vertices.shape[1] != 3:
                raise InputError("the triangulation has no z column; pass z")
            z = tri.vertices[:, 2]
        return cls(tri.vertices[:, :2], np.asarray(z), tri.triangles, tri.neighbors)

    @property
    def index(self) -> _core.TinIndex:
        """The C++ location index (built on first use; O(N + T)).

        It reads the arrays in place where that is safe, and copies them
        otherwise. The vertices: when read-only (this Tin's own x, y copy is).
        Triangles and neighbours, whose ids index memory: only when nothing
        at all can change them, e.g. the read-only memory maps of a surface
        opened from its file, whose pages every process then shares.
        """
        if not self._index:
            with core_errors():
                index = _core.TinIndex(
                    self.vertices,
                    self.triangles,
                    self.neighbors,
                    borrow_vertices=_own_read_only(self.vertices) or _unchangeable(self.vertices),
                    borrow_topology=_unchangeable(self.triangles) and _unchangeable(self.neighbors),
                )
            self._index.append(index)
        return self._index[0]

    def locate(self, points: npt.ArrayLike) -> npt.NDArray[np.int32]:
        """Triangle id owning each (x, y) point, -1 outside the TIN (or NaN)."""
        return self.index.locate(xy_array(points, "points"))

    def interpolate_linear(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Facet-linear height at each point; NaN outside; exactly z[v] at vertex v."""
        return self.index.interpolate_linear(self.z, xy_array(points, "points"))

    def interpolate_natural_neighbor(
        self, points: npt.ArrayLike, constrained_edges: npt.ArrayLike | None = None
    ) -> npt.NDArray[np.float64]:
        """Sibson natural-neighbour height at each point; NaN outside.

        The insertion cavity never crosses ``constrained_edges`` ((E, 2)
        vertex pairs: breaklines), so heights do not leak across a break.
        Where Sibson's coordinates are undefined (on a constrained edge, or
        when the cavity reaches the TIN boundary) the facet-linear value is
        returned; on a breakline that is exactly the line's own height.
        """
        edges = np.empty((0, 2), np.int32) if constrained_edges is None else constrained_edges
        with core_errors():
            return self.index.interpolate_natural_neighbor(
                self.z, xy_array(points, "points"), np.ascontiguousarray(edges, dtype=np.int32)
            )

    def rasterize(
        self,
        transform: Iterable[float],
        shape: tuple[int, int],
        rows: tuple[int, int] | None = None,
        threads: int = 0,
    ) -> npt.NDArray[np.float32]:
        """The linear surface sampled at pixel centres of a north-up grid.

        Args:
            transform: affine ``(a, b, c, d, e, f)`` mapping (col, row) to
                ``x = a*col + b*row + c``, ``y = d*col + e*row + f``, in
                GDAL/rasterio order (an ``affine.Affine`` works). Must be
                north-up: ``b == d == 0``, ``a > 0``, ``e < 0``.
            shape: (height, width) of the whole raster.
            rows: optional window ``(row_begin, row_end)`` of the raster to
                compute; a huge raster can be written window by window and
                the pieces are bit-identical to one call.
            threads: worker threads; 0 uses every core.

        Returns:
            float32 array of shape (row_end - row_begin, width); pixel (r, c)
            is the height at (c + (col + 0.5) * a, f + (row + 0.5) * e), NaN
            where no triangle covers the centre.
        """
        a, b, c, d, e, f = (float(v) for v in tuple(transform)[:6])
        if b != 0 or d != 0 or not a > 0 or not e < 0:
            raise InputError(f"transform must be north-up (b == d == 0, a > 0, e < 0), got {(a, b, c, d, e, f)}")
        height, width = (int(v) for v in shape)
        row_begin, row_end = (0, height) if rows is None else (int(rows[0]), int(rows[1]))
        if (row_end - row_begin) * width > MAX_WINDOW_PIXELS:  # one array, allocated before any pixel
            raise InputError(
                f"a window of {row_end - row_begin} x {width} pixels is more than {MAX_WINDOW_PIXELS} "
                "to hold at once; rasterize it in windows (rows=)"
            )
        with core_errors():
            return self.index.rasterize(self.z, c, f, a, -e, width, height, row_begin, row_end, threads)

    def contours(self, levels: npt.ArrayLike) -> list[tuple[float, list[Contour]]]:
        """Contour lines traced exactly on the facets, one entry per level.

        Returns ``[(level, [(coords, closed), ...]), ...]`` in the order of
        ``levels``; coords is a (k, 2) float64 polyline with higher ground on
        its left, and a closed ring repeats its first point at the end. Open
        lines end on the TIN's boundary. A vertex with z >= level counts as
        above it, so lines through vertices at the level are unbroken and
        flat triangles at the level add nothing.
        """
        lv = levels_array(levels, "levels")
        with core_errors():
            traced = self.index.contours(self.z, lv)
        return [
            (float(h), list(zip(coords, closed, strict=True))) for h, (coords, closed) in zip(lv, traced, strict=True)
        ]

    def contour_bands(self, levels: npt.ArrayLike) -> list[Band]:
        """Filled contour bands, exact on the facets: L + 1 bands for L levels.

        ``levels`` must be strictly increasing. Band ``b`` is the part of the
        TIN with ``levels[b-1] <= z < levels[b]`` (band 0 below the first
        level, band L at or above the last), as a list of polygons; each
        polygon is a list of closed (k, 2) rings, the shell first
        (counter-clockwise), then its holes (clockwise). Band boundaries are
        exactly the :meth:`contours` lines plus the TIN boundary; pieces that
        touch only at a point are separate polygons.
        """
        lv = levels_array(levels, "levels")
        with core_errors():
            return self.index.contour_bands(self.z, lv)

    def regions(self, constrained_edges: npt.ArrayLike) -> npt.NDArray[np.int32]:
        """(T,) region label per triangle; regions are separated by constrained edges.

        Labels are 0, 1, ... in order of each region's lowest triangle id;
        classify a region (e.g. inside a lake) with one test on one of its
        triangles.
        """
        return self.index.label_regions(index_array(constrained_edges, "constrained_edges", 2, item="vertex"))


def spatially_ordered(
    vertices: npt.NDArray[np.float64],
    triangles: npt.NDArray[np.int32],
    neighbors: npt.NDArray[np.int32],
    edges: npt.NDArray[np.int32],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int32], npt.NDArray[np.int32], npt.NDArray[np.int32]]:
    """The same mesh renumbered along a Hilbert curve: vertices by position,
    triangles by centroid (neighbour ids and the (k, 2)
    vertex pairs ``edges`` follow, each pair with its lower id first).

    Survey points usually arrive in no spatial order; in that order a
    triangle's three vertices lie far apart in memory and every kernel
    (location, rasters, contours) waits on cache misses. Renumbering halves
    the DEM time of a shuffled 1e6-point survey (BENCHMARKS.md).
    ``vertices`` may have any number of columns (x, y first).
    """
    if triangles.shape[0] == 0:
        return vertices, triangles, neighbors, edges
    # One core call: both Hilbert orders (at once, on two cores when free)
    # and the renumbering, without the GIL.
    with core_errors():
        v, t, n, e = _core.spatially_ordered(
            np.ascontiguousarray(vertices, dtype=np.float64),
            np.ascontiguousarray(triangles, dtype=np.int32),
            np.ascontiguousarray(neighbors, dtype=np.int32),
            np.ascontiguousarray(edges, dtype=np.int32).reshape(-1, 2),
        )
    return v, t, n, e
