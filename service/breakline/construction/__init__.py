"""Surface construction, the build pipeline: survey points, breaklines, lakes and a boundary -> a TIN.

The steps, in order (:func:`~breakline.construction.pipeline.build_surface`), each
in its own module:

1. :mod:`~.project`: input is projected to the working CRS
   (``Surface.crs``): the input's projected CRS, or for lon/lat the UTM zone
   of the centroid. Never degrees.
2. :mod:`~.checks`: survey points strictly inside a lake (not on an island)
   are dropped; exact x, y duplicates are merged (option ``duplicate_z``,
   :func:`breakline.conflicts.resolve_duplicates`); overlapping lakes and
   breaklines entering lakes are reported.
3. :mod:`~.drape`: 2D breaklines and boundary rings are draped on the TIN of
   the survey points alone: z interpolated linearly at their vertices, and
   vertices added where they cross that TIN's edges, so a draped line
   follows that surface exactly. Lake rings (shores and island shores) are
   at the level (:mod:`~.constraints`). Survey points below a lake's level
   near its shore are reported (:mod:`~.checks`).
4. Everything is triangulated together by the exact core
   (:func:`breakline.triangulate`), lake rings, breaklines and boundary
   rings as constraints (in that order).
5. :mod:`~.zsettle`: vertex z on constraints is settled by priority: lake
   level, then breakline z (crossings: option ``crossing_z``), then draped
   boundary z; a survey point on a line takes the line's z. Vertices inside
   a lake are set to its level, so lakes are exactly flat.
6. :mod:`~.trim`: triangles are classified by region (flood fill across
   unconstrained edges, :meth:`breakline.tin.Tin.regions`): with a boundary,
   regions outside it or in its holes are removed; ``max_edge_length`` trims
   long edges off the hull.

Every conflict met on the way is resolved and reported, never silently
(:mod:`breakline.conflicts`). Options: :class:`~.options.SurfaceOptions`.
"""

from .options import SurfaceOptionArgs, SurfaceOptions
from .pipeline import BuiltSurface, build_surface

__all__ = ["BuiltSurface", "SurfaceOptionArgs", "SurfaceOptions", "build_surface"]
