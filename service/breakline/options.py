"""The vocabularies of Breakline's options, defined once: engines, z policies, roles, formats.

Every layer takes its choices from here: the binding's ``Engine`` enum
mirrors :class:`Engine`, the CLI's ``choices=`` and the API's schemas and
query models list the members, and the service validates against them. Each
is a :class:`enum.StrEnum`, so a member compares equal to its plain string
(``Engine.CHEW == "chew"``) and callers may pass either.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = [
    "CrossingZ",
    "DuplicateZ",
    "ElevationMethod",
    "Engine",
    "MeshFormat",
    "Role",
    "values",
]


class Engine(StrEnum):
    """Which CDT engine builds a triangulation (see :func:`breakline.triangulate`)."""

    AUTO = "auto"
    """The incremental engine, switching to Chew's when the segments cross many edges."""
    INCREMENTAL = "incremental"
    """Delaunay insertion in Hilbert order, then each segment by flips."""
    CHEW = "chew"
    """Chew's divide and conquer (1989): O(n log n) whatever the segments cross."""


class DuplicateZ(StrEnum):
    """The z kept for survey points at the same x, y."""

    MEAN = "mean"
    FIRST = "first"
    MIN = "min"
    MAX = "max"


class CrossingZ(StrEnum):
    """The z at a point where two breaklines with different z cross."""

    FIRST = "first"
    """The z of the first breakline in input order."""
    MEAN = "mean"
    """The mean of the crossing breaklines' z."""
    ERROR = "error"
    """Refuse the input (an :class:`~breakline.errors.InputError` naming both)."""


class Role(StrEnum):
    """What an input feature is to the surface."""

    SURVEY = "survey"
    """Survey points: vertices of the TIN."""
    BREAKLINE = "breakline"
    """A polyline that must appear as TIN edges (ridge, ditch, kerb)."""
    LAKE = "lake"
    """A polygon whose interior is flat water at its level; a hole in the TIN."""
    BOUNDARY = "boundary"
    """A polygon that clips the TIN to its interior."""


class ElevationMethod(StrEnum):
    """How elevations are evaluated."""

    TIN = "tin"
    """Exactly on the TIN (linear in the triangle that holds the point)."""
    RASTER = "raster"
    """Bilinear on a grid sampled from the TIN."""


class MeshFormat(StrEnum):
    """Mesh download formats."""

    PLY = "ply"
    VTP = "vtp"
    STL = "stl"
    OBJ = "obj"
    LANDXML = "landxml"
    GEOJSON = "geojson"


def values(enum: type[StrEnum]) -> tuple[str, ...]:
    """The members' string values in definition order (for ``choices=`` and messages)."""
    return tuple(m.value for m in enum)
