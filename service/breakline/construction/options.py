"""The options of a surface build (:class:`SurfaceOptions`), validated once.

Every ``Surface.from_*`` takes them as keyword arguments
(:class:`SurfaceOptionArgs`). Choices are the enums of
:mod:`breakline.options`; plain strings are accepted and become members.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import TypedDict, TypeVar

from ..errors import InputError
from ..options import CrossingZ, DuplicateZ, Engine, values

__all__ = ["SurfaceOptionArgs", "SurfaceOptions"]

_E = TypeVar("_E", bound=StrEnum)


class SurfaceOptionArgs(TypedDict, total=False):
    """The keyword arguments of every ``Surface.from_*`` (the fields of :class:`SurfaceOptions`)."""

    duplicate_z: DuplicateZ
    crossing_z: CrossingZ
    crossing_tolerance: float
    shore_distance: float | None
    max_edge_length: float | None
    engine: Engine


@dataclass(frozen=True)
class SurfaceOptions:
    """Options of surface construction (keyword arguments of every ``from_*``).

    Attributes:
        duplicate_z: z of survey points at the same x, y: ``"mean"``,
            ``"first"`` (input order), ``"min"`` or ``"max"``.
        crossing_z: z where breaklines cross: ``"first"`` (the line that
            comes first in the input), ``"mean"``, or ``"error"`` (raise
            :class:`InputError` if they differ by more than the tolerance).
        crossing_tolerance: z difference (z units) below which two values
            at one place (crossing lines, a point on a line, duplicates) are
            not a conflict. Default 0.001 (1 mm for metres).
        shore_distance: survey points outside a lake within this distance
            (x, y units) of its shore and below its level are reported.
            None: twice the median nearest-neighbour spacing of the points.
        max_edge_length: trim triangles off the outside of the surface
            whose outer, unconstrained edge is longer than this (x, y
            units), repeatedly. None: keep the convex hull (or boundary).
        engine: the CDT engine (see :func:`breakline.triangulate`):
            ``"auto"`` (default: incremental, or divide and conquer once the
            breaklines cross many Delaunay edges), ``"incremental"`` or
            ``"chew"`` (much faster when many long breaklines run across
            dense points: contour-digitised lines, terraces). All give the
            same surface.

    The three choices are stored as members of :class:`~breakline.options.DuplicateZ`,
    :class:`~breakline.options.CrossingZ` and :class:`~breakline.options.Engine`
    (plain strings are converted). Bad values raise :class:`InputError`
    naming the option.
    """

    duplicate_z: DuplicateZ = DuplicateZ.MEAN
    crossing_z: CrossingZ = CrossingZ.FIRST
    crossing_tolerance: float = 1e-3
    shore_distance: float | None = None
    max_edge_length: float | None = None
    engine: Engine = Engine.AUTO

    def __post_init__(self) -> None:
        object.__setattr__(self, "engine", _choice("engine", Engine, self.engine))
        object.__setattr__(self, "duplicate_z", _choice("duplicate_z", DuplicateZ, self.duplicate_z))
        object.__setattr__(self, "crossing_z", _choice("crossing_z", CrossingZ, self.crossing_z))
        _check_length("crossing_tolerance", self.crossing_tolerance)
        for name in ("shore_distance", "max_edge_length"):
            value = getattr(self, name)
            if value is not None:
                _check_length(name, value)


def _choice(name: str, enum: type[_E], value: object) -> _E:
    """``value`` as a member of ``enum``, or an InputError listing the choices."""
    choices = values(enum)
    if value not in choices:
        quoted = [repr(c) for c in choices]
        listed = f"{', '.join(quoted[:-1])} or {quoted[-1]}"
        raise InputError(f"{name} must be {listed}, got {value!r}")
    return enum(str(value))


def _check_length(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise InputError(f"{name} must be a finite number >= 0, got {value!r}")
