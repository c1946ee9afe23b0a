"""The input model: what the readers produce and the surface builder consumes.

Coordinates are kept as given, in the CRS of :attr:`SurfaceInput.crs`;
every item carries a :class:`Where` so that any later message can name the
source, feature, part, ring and coordinate it came from.
"""

from __future__ import annotations

import reprlib
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..options import Role

if TYPE_CHECKING:
    import pyproj

__all__ = ["FloatArray", "IndexArray", "Line", "PointSet", "Polygon", "SurfaceInput", "Where", "shown"]

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int64]

# A value quoted in a message is the input's own: bounded in depth and
# length, so that a value nested 1,000 deep or a 128 KiB field makes a
# one-line message (the full repr recursed past Python's limit, or ran to
# the size of the input).
_SHOWN = reprlib.Repr()
_SHOWN.maxlevel, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxstring, _SHOWN.maxother = 3, 6, 4, 60, 60


def shown(value: object) -> str:
    """``repr(value)`` for an error message, cut to a few levels and characters."""
    return _SHOWN.repr(value)


@dataclass(frozen=True)
class Where:
    """Where an input item came from, for messages and diagnostics.

    Attributes:
        role: the item's role (a :class:`~breakline.options.Role` value, or
            ``"feature"`` before a GeoJSON feature's role is known).
        source: file name, or None for in-memory input.
        feature: feature index in the FeatureCollection, or index in the
            argument list (``container``) for array input.
        container: name of the array argument (``"breaklines"``), or None
            for GeoJSON.
        part: index of the part of a Multi* geometry, else None.
        ring: ring index in a polygon (0 outer, then holes), else None.
    """

    role: str
    source: str | None = None
    feature: int | None = None
    container: str | None = None
    part: int | None = None
    ring: int | None = None

    def label(self, coordinate: int | None = None, xy: Sequence[float] | None = None) -> str:
        """``"valley.geojson: feature 3 (lake), ring 0, coordinate 7 (1.0, 2.0)"``."""
        bits = [self._item()]
        if self.part is not None:
            bits.append(f"part {self.part}")
        if self.ring is not None:
            bits.append(f"ring {self.ring}" + (" (outer)" if self.ring == 0 else " (hole)"))
        if coordinate is not None:
            bits.append(_coordinate_label(coordinate, xy))
        text = ", ".join(bits)
        return f"{self.source}: {text}" if self.source else text

    def _item(self) -> str:
        """The item itself: ``"breaklines[2]"``, ``"feature 3 (lake)"`` or the role."""
        if self.container is not None:
            return f"{self.container}[{self.feature}]" if self.feature is not None else self.container
        if self.feature is not None:
            return f"feature {self.feature} ({self.role})"
        return self.role

    def properties(self, coordinate: int | None = None) -> dict[str, str | int | None]:
        """The location as GeoJSON properties (for diagnostics)."""
        return {
            "role": self.role,
            "source": self.source,
            "feature": self.feature,
            "part": self.part,
            "ring": self.ring,
            "coordinate": coordinate,
        }


def _coordinate_label(coordinate: int, xy: Sequence[float] | None) -> str:
    """``"coordinate 7 (1.0, 2.0)"``; the numbers with 10 significant digits."""
    text = f"coordinate {coordinate}"
    if xy is not None:
        text += " (" + ", ".join(f"{float(v):.10g}" for v in xy) + ")"
    return text


@dataclass
class PointSet:
    """Survey points with where each came from.

    Attributes:
        xyz: (n, 3) float64.
        source: (n,) int, index into ``sources``.
        feature: (n,) int, feature / list index, -1 when the source has none
            (text, LAS, an xyz array).
        coordinate: (n,) int, coordinate index within the feature (GeoJSON,
            0 for a Point), row index (arrays, LAS), or 1-based line number
            (CSV/XYZ).
        sources: (name or None, style) per source; style is ``"geojson"``,
            ``"array"``, ``"text"`` or ``"las"``.
    """

    xyz: FloatArray
    source: IndexArray
    feature: IndexArray
    coordinate: IndexArray
    sources: list[tuple[str | None, str]]

    @classmethod
    def empty(cls) -> PointSet:
        """No points, no sources."""
        e = np.empty(0, dtype=np.int64)
        return cls(np.empty((0, 3)), e, e.copy(), e.copy(), [])

    @classmethod
    def from_source(cls, xyz: FloatArray, coordinate: IndexArray, name: str | None, style: str) -> PointSet:
        """Points of one source without features (text, LAS, an xyz array)."""
        n = xyz.shape[0]
        return cls(xyz, np.zeros(n, dtype=np.int64), np.full(n, -1, dtype=np.int64), coordinate, [(name, style)])

    def __len__(self) -> int:
        """The number of points."""
        return int(self.xyz.shape[0])

    def where(self, i: int) -> tuple[Where, int]:
        """The :class:`Where` of point ``i`` and its coordinate index."""
        name, style = self.sources[int(self.source[i])]
        f = int(self.feature[i])
        if style == "array":
            return Where(Role.SURVEY.value, name, None, "points"), int(self.coordinate[i])
        return Where(Role.SURVEY.value, name, f if f >= 0 else None), int(self.coordinate[i])

    def label(self, i: int) -> str:
        """Point ``i`` for a message: its file line, LAS point or :meth:`Where.label`."""
        name, style = self.sources[int(self.source[i])]
        c = int(self.coordinate[i])
        xyz = ", ".join(f"{float(v):.10g}" for v in self.xyz[i])
        if style == "text":
            return f"{name}: line {c} ({xyz})"
        if style == "las":
            return f"{name}: point {c} ({xyz})"
        w, c = self.where(i)
        return w.label(c, self.xyz[i].tolist())

    def subset(self, keep: npt.NDArray[np.bool_] | npt.NDArray[np.intp]) -> PointSet:
        """The points selected by a mask or an index array (same sources)."""
        return PointSet(self.xyz[keep], self.source[keep], self.feature[keep], self.coordinate[keep], self.sources)


@dataclass
class Line:
    """A breakline: (k, 2) xy, optional (k,) z (None when 2D, to be draped)."""

    xy: FloatArray
    z: FloatArray | None
    where: Where
    coordinate: IndexArray  # original coordinate index of each vertex


@dataclass
class Polygon:
    """A lake or boundary: open rings (outer first, then holes)."""

    rings: list[FloatArray]  # (k, 2) each, open (closing vertex dropped)
    where: Where
    ring_coordinate: list[IndexArray]
    level: float | None = None  # lakes only

    def ring_where(self, r: int) -> Where:
        """The :class:`Where` of ring ``r``."""
        return replace(self.where, ring=r)


@dataclass
class SurfaceInput:
    """Everything a surface is built from, in one CRS (``crs``; None = planar, unknown)."""

    points: PointSet = field(default_factory=PointSet.empty)
    breaklines: list[Line] = field(default_factory=list)
    lakes: list[Polygon] = field(default_factory=list)
    boundaries: list[Polygon] = field(default_factory=list)
    crs: pyproj.CRS | None = None
    warnings: list[str] = field(default_factory=list)

    def all_xy(self) -> FloatArray:
        """Every xy of the input, (n, 2): points, then breaklines, lakes, boundaries."""
        parts = [self.points.xyz[:, :2]]
        parts += [ln.xy for ln in self.breaklines]
        parts += [r for p in self.lakes + self.boundaries for r in p.rings]
        return np.concatenate(parts) if parts else np.empty((0, 2))
