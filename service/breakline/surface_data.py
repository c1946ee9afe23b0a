"""What the product modules read of a surface: a Protocol that :class:`~breakline.surface.Surface` satisfies.

The products (rasters, contours, profiles, meshes, previews, lake regions,
storage) are typed against this view instead of the ``Surface`` class, so
that ``surface.py`` can import them for its facade methods without an
import cycle: ``surface -> products -> surface_data``.

Conventions as on ``Surface``: coordinates in the surface's CRS units (x
right, y up), z in the survey's unit; triangles counter-clockwise.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Protocol, TypeVar

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import pyproj
    from affine import Affine

    from .conflicts import Conflict
    from .crs import CrsLike
    from .lakes import Lake
    from .tin import Tin

__all__ = ["SurfaceData", "SurfaceT"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]


class SurfaceData(Protocol):
    """A built surface's arrays, CRS, lakes, conflicts and evaluation."""

    vertices: FloatArray
    """(n, 3) float64: x, y, z."""
    triangles: IntArray
    """(t, 3) int32, counter-clockwise."""
    neighbors: IntArray
    """(t, 3) int32: neighbour i is opposite vertex i, -1 on the outside."""
    constrained_edges: IntArray
    """(e, 2) int32: the edges on breaklines, lake shores and boundaries."""
    crs: pyproj.CRS | None
    lakes: list[Lake] | None
    conflicts: tuple[Conflict, ...]
    warnings: list[str]

    def __init__(
        self,
        vertices: FloatArray,
        triangles: IntArray,
        neighbors: IntArray,
        constrained_edges: IntArray,
        crs: pyproj.CRS | None,
        conflicts: Iterable[Conflict] = (),
        notes: Sequence[str] = (),
        lakes: Sequence[Lake] | None = None,
    ) -> None: ...

    @property
    def tin(self) -> Tin:
        """The TIN with its point-location index."""
        ...

    def elevations(self, xy: npt.ArrayLike, method: str = "linear", crs: CrsLike | None = None) -> FloatArray:
        """z at each (x, y); NaN outside."""
        ...

    def grid(
        self,
        resolution: float | None = None,
        shape: tuple[int, int] | None = None,
        bounds: tuple[float, float, float, float] | None = None,
    ) -> tuple[npt.NDArray[np.float32], Affine]:
        """The surface on a north-up grid of pixel centres."""
        ...


#: a concrete surface class, for functions that construct one (storage.load)
SurfaceT = TypeVar("SurfaceT", bound=SurfaceData)
