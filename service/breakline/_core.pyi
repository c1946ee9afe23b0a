"""Type stubs for the compiled core ``breakline._core``.

Public Python faces: :func:`breakline.triangulate` (triangulation.py) and
:class:`breakline.tin.Tin` (tin.py); see those for the conventions (CCW
triangles, neighbour i opposite vertex i, -1 on the boundary).
"""

from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]
_I32 = npt.NDArray[np.int32]

def triangulate(
    points: _F64, z: _F64 | None, segments: _I32, engine: str = "auto"
) -> dict[str, Any]:
    """CDT of (n, 2) points (optional (n,) z) and (m, 2) int32 segments.

    engine: "incremental" or "chew" (Chew's divide and conquer).

    Keys: vertices, z, triangles, neighbors, constrained_edges,
    constrained_edge_segment, vertex_map, crossing_vertex, crossing_segments,
    crossing_z. Raises ValueError on bad input. Releases the GIL.
    """

def spatial_order(points: _F64) -> _I32:
    """Indices of (n, 2) points in Hilbert-curve order (ties by index)."""

class TinIndex:
    """A TIN prepared for queries (copies the mesh); every call releases the GIL."""

    def __init__(self, vertices: _F64, triangles: _I32, neighbors: _I32) -> None: ...
    @property
    def num_vertices(self) -> int: ...
    @property
    def num_triangles(self) -> int: ...
    def locate(self, queries: _F64) -> _I32: ...
    def interpolate_linear(self, z: _F64, queries: _F64) -> _F64: ...
    @overload
    def interpolate_natural_neighbor(
        self, z: _F64, queries: _F64, constrained_edges: _I32, with_stats: bool = False
    ) -> _F64: ...
    @overload
    def interpolate_natural_neighbor(
        self, z: _F64, queries: _F64, constrained_edges: _I32, with_stats: bool
    ) -> tuple[_F64, dict[str, int]]: ...
    def rasterize(
        self,
        z: _F64,
        x0: float,
        y_top: float,
        dx: float,
        dy: float,
        width: int,
        height: int,
        row_begin: int,
        row_end: int,
        threads: int = 0,
    ) -> npt.NDArray[np.float32]: ...
    def contours(self, z: _F64, levels: _F64) -> list[tuple[list[_F64], list[bool]]]: ...
    @overload
    def contour_bands(
        self, z: _F64, levels: _F64, with_stats: Literal[False] = False
    ) -> list[list[list[_F64]]]: ...
    @overload
    def contour_bands(
        self, z: _F64, levels: _F64, with_stats: Literal[True]
    ) -> tuple[list[list[list[_F64]]], dict[str, int]]: ...
    def label_regions(self, constrained_edges: _I32) -> _I32: ...
