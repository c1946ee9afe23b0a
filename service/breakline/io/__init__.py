"""Readers: GeoJSON, CSV/XYZ text, LAS/LAZ and numpy arrays -> :class:`SurfaceInput`.

Readers only parse and validate; they compute nothing (the surface is built
by :mod:`breakline.surface`). Every error is an :class:`~breakline.InputError`
whose message says where: source, feature index, part / ring, coordinate
index and the coordinate.

Roles (:class:`~breakline.options.Role`; GeoJSON ``properties.role``;
default by geometry type):

``survey``
    Point, MultiPoint (the default for points): measured x, y, z. z required.
``breakline``
    LineString, MultiLineString (the default for lines): a hard breakline.
    All vertices 3D (their z is used) or all 2D (draped on the surface).
``lake``
    Polygon, MultiPolygon: a water body at ``properties.elevation``, or at
    the z of its outer ring (which must then be constant). Holes are islands.
``boundary``
    Polygon, MultiPolygon: the survey limit; holes are voids.

Polygons have no default role. Coordinates are kept as given (in the input
CRS); :func:`to_crs` projects a :class:`SurfaceInput` to the working CRS.

Modules: :mod:`.model` (the data classes), :mod:`.shapes` (positions, lines,
rings and polygons, checked), one per format (:mod:`.geojson`, :mod:`.text`,
:mod:`.las`, :mod:`.arrays`), :mod:`.files` (by file extension) and
:mod:`.combine` (CRS check, projection, concatenation).
"""

from __future__ import annotations

from .arrays import from_arrays
from .combine import check_lonlat, merge, to_crs
from .files import read_file
from .geojson import read_geojson
from .las import read_las
from .model import Line, PointSet, Polygon, SurfaceInput, Where
from .text import read_points_text

__all__ = [
    "Line",
    "PointSet",
    "Polygon",
    "SurfaceInput",
    "Where",
    "check_lonlat",
    "from_arrays",
    "merge",
    "read_file",
    "read_geojson",
    "read_las",
    "read_points_text",
    "to_crs",
]
