"""Terrain surfaces: survey points, breaklines, lakes and a boundary -> a TIN.

How a surface is built (:meth:`Surface.from_input`, used by every ``from_*``):

1. Input is projected to the working CRS (:attr:`Surface.crs`): the input's
   projected CRS, or for lon/lat the UTM zone of the centroid. Never degrees.
2. Survey points strictly inside a lake (not on an island) are dropped;
   exact x, y duplicates are merged (option ``duplicate_z``).
3. 2D breaklines and boundary rings are draped on the TIN of the survey
   points alone: z interpolated linearly at their vertices, and vertices
   added where they cross that TIN's edges, so a draped line follows that
   surface exactly. Lake rings (shores and island shores) are at the level.
4. Everything is triangulated together by the exact core, lake rings,
   breaklines and boundary rings as constraints (in that order).
5. Vertex z on constraints is settled by priority: lake level, then
   breakline z (crossings: option ``crossing_z``), then draped boundary z;
   a survey point on a line takes the line's z. Vertices inside a lake are
   set to its level, so lakes are exactly flat.
6. Triangles are classified by region (flood fill across unconstrained
   edges, :meth:`Tin.regions`): with a boundary, regions outside it or in
   its holes are removed; ``max_edge_length`` trims long edges off the hull.

Every conflict met on the way is resolved and reported, never silently:
:attr:`Surface.warnings` and :meth:`Surface.diagnostics`
(see :mod:`breakline.conflicts`).

Units: x, y in the working CRS (metres for UTM), z as given.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from . import crs as _crs
from . import io as _in
from ._geometry import (
    point_segment_distance,
    points_in_rings,
    ring_edges,
    segment_intersections,
    unique_edges,
)
from .conflicts import ConflictLog, CrossingPolicy, DuplicatePolicy, crossing_z, resolve_duplicates
from .errors import InputError
from .lakes import Lake, lakes_from_input
from .tin import spatially_ordered
from .triangulation import triangulate

if TYPE_CHECKING:
    import pyproj

__all__ = ["Surface", "SurfaceOptions"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]

LAKE, BREAKLINE, BOUNDARY = 0, 1, 2
_ROLE_NAME = {LAKE: "lake", BREAKLINE: "breakline", BOUNDARY: "boundary"}
# Crossings this close to a segment end (as a fraction of its length) are the end.
_T_EPS = 1e-9


def _tin_class() -> Any:
    """The evaluation TIN class (``breakline.tin.Tin``), imported on first use."""
    from .tin import Tin

    return Tin


def _make_tin(vertices: FloatArray, triangles: IntArray, neighbors: IntArray) -> Any:
    """A ``Tin`` of (N, 3) vertices (x, y, z)."""
    return _tin_class()(vertices[:, :2], vertices[:, 2], triangles, neighbors)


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
    """

    duplicate_z: DuplicatePolicy = "mean"
    crossing_z: CrossingPolicy = "first"
    crossing_tolerance: float = 1e-3
    shore_distance: float | None = None
    max_edge_length: float | None = None
    engine: str = "auto"

    def __post_init__(self) -> None:
        if self.engine not in ("auto", "incremental", "chew"):
            raise ValueError(f"engine must be 'auto', 'incremental' or 'chew', got {self.engine!r}")
        if self.duplicate_z not in ("mean", "first", "min", "max"):
            raise ValueError(f"duplicate_z must be 'mean', 'first', 'min' or 'max', got {self.duplicate_z!r}")
        if self.crossing_z not in ("first", "mean", "error"):
            raise ValueError(f"crossing_z must be 'first', 'mean' or 'error', got {self.crossing_z!r}")
        for name in ("crossing_tolerance", "shore_distance", "max_edge_length"):
            v = getattr(self, name)
            if v is None and name != "crossing_tolerance":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


@dataclass
class _Chain:
    """A constraint polyline or ring in the working CRS, ready for the core."""

    xyz: FloatArray
    closed: bool
    role: int
    where: _in.Where
    coordinate: npt.NDArray[np.int64]  # input coordinate index (inserted vertices: of the segment start)
    owner: int = -1  # index of the lake / breakline / boundary it comes from


@dataclass
class _Build:
    """Scratch state of one build."""

    opts: SurfaceOptions
    log: ConflictLog = field(default_factory=ConflictLog)


class Surface:
    """A terrain surface (TIN) with breaklines, lakes and a boundary.

    Build with :meth:`from_geojson`, :meth:`from_points`, :meth:`from_files`
    (or :meth:`from_input`); evaluate with :meth:`elevations`.

    Attributes:
        vertices: (N, 3) float64 x, y (working CRS), z. Survey points first,
            then constraint vertices and crossings; vertices outside the
            surface or merged as duplicates may be unused by any triangle.
        triangles: (T, 3) int32, counter-clockwise; only triangles inside
            the surface (within the boundary, outside its voids, not trimmed).
        neighbors: (T, 3) int32, the triangle across the edge opposite
            vertex i, -1 on the outside of the surface.
        constrained_edges: (E, 2) int32 (a < b), the breakline, shore and
            boundary edges of ``triangles``.
        crs: the working CRS (``pyproj.CRS``), None for planar data without one.
        lakes: the lakes of the input (:class:`breakline.lakes.Lake`: level,
            rings in the working CRS, area, geodesic for lon/lat input), in
            input order; None only for a surface made directly from arrays.
        warnings: every conflict resolved while building, one message each
            (at most 20 per kind, then a count); see :meth:`diagnostics`.
        tin: the ``breakline.tin.Tin`` of ``triangles``, used for evaluation.
    """

    vertices: FloatArray
    triangles: IntArray
    neighbors: IntArray
    constrained_edges: IntArray
    crs: pyproj.CRS | None
    warnings: list[str]

    def __init__(
        self,
        vertices: FloatArray,
        triangles: IntArray,
        neighbors: IntArray,
        constrained_edges: IntArray,
        crs: pyproj.CRS | None,
        log: ConflictLog,
        notes: Sequence[str] = (),
        lakes: Sequence[Lake] | None = None,
    ) -> None:
        self.vertices = vertices
        self.triangles = triangles
        self.neighbors = neighbors
        self.constrained_edges = constrained_edges
        self.crs = crs
        self._log = log
        self.warnings = list(notes) + log.warnings()
        self.lakes: list[Lake] | None = list(lakes) if lakes is not None else None
        self._tin: Any = None

    # ------------------------------------------------------------------ API

    @classmethod
    def from_geojson(cls, obj_or_path: Any, crs: _crs.CrsLike | None = None, **options: Any) -> Surface:
        """A surface from a GeoJSON FeatureCollection (dict, JSON text or path).

        ``crs`` is the CRS of the coordinates; default the file's ``crs``
        member, else WGS84 lon/lat (RFC 7946). See :mod:`breakline.inputs`
        for roles and :class:`SurfaceOptions` for ``options``.
        """
        opts = SurfaceOptions(**options)
        return cls.from_input(_in.read_geojson(obj_or_path, crs=crs), **vars(opts))

    @classmethod
    def from_points(
        cls,
        xyz: npt.ArrayLike,
        breaklines: Sequence[npt.ArrayLike] | None = None,
        lakes: Sequence[Any] | None = None,
        boundary: Sequence[npt.ArrayLike] | npt.ArrayLike | None = None,
        crs: _crs.CrsLike | None = None,
        **options: Any,
    ) -> Surface:
        """A surface from numpy arrays.

        Args:
            xyz: (n, 3) survey points.
            breaklines: each a (k, 3) (z used) or (k, 2) (draped) array.
            lakes: each a ``(ring, level)`` pair (ring a (k, 2|3) array, open
                or closed) or a dict ``{"rings": [outer, *islands]}`` or
                ``{"ring": outer, "holes": [...]}`` with ``"level"``.
            boundary: list of rings, outer first, holes (voids) after; or a
                single ring array.
            crs: the CRS of all coordinates; None for planar coordinates
                without a CRS (then ``Surface.crs`` is None).
            **options: see :class:`SurfaceOptions`.
        """
        opts = SurfaceOptions(**options)
        return cls.from_input(_in.from_arrays(xyz, breaklines, lakes, boundary, crs), **vars(opts))

    @classmethod
    def from_files(
        cls, paths: Iterable[str | os.PathLike[str]], crs: _crs.CrsLike | None = None, **options: Any
    ) -> Surface:
        """A surface from GeoJSON, CSV/XYZ and LAS/LAZ files, merged.

        ``crs`` is the CRS of CSV/XYZ files (and of LAS files without one
        in their header); GeoJSON files follow their ``crs`` member or RFC
        7946 (WGS84 lon/lat). Files in different CRSs are projected to one
        working CRS: the first projected CRS, else the UTM zone.
        """
        opts = SurfaceOptions(**options)
        read = [
            _in.read_geojson(p)
            if str(p).lower().endswith((".geojson", ".json"))
            else _in.read_file(p, crs=crs)
            for p in paths
        ]
        if not read:
            raise InputError("from_files: no files given")
        return cls.from_inputs(read, **vars(opts))

    @classmethod
    def from_input(cls, inp: _in.SurfaceInput, **options: Any) -> Surface:
        """A surface from one parsed :class:`~breakline.inputs.SurfaceInput`."""
        return cls.from_inputs([inp], **options)

    @classmethod
    def from_inputs(cls, inputs: Sequence[_in.SurfaceInput], **options: Any) -> Surface:
        """A surface from several parsed inputs (projected to one working CRS)."""
        opts = SurfaceOptions(**options)
        work = _working_crs(inputs)
        merged = _in.merge([_in.to_crs(i, work) for i in inputs])
        merged.crs = work
        # lakes that came as lon/lat get geodesic areas
        geodesic = [i.crs is not None and _crs.is_geographic(i.crs) for i in inputs for _ in i.lakes]
        return _build(cls, merged, opts, geodesic)

    @property
    def tin(self) -> Any:
        if self._tin is None and self.triangles.shape[0]:
            self._tin = _make_tin(self.vertices, self.triangles, self.neighbors)
        return self._tin

    def elevations(
        self, xy: npt.ArrayLike, method: str = "linear", crs: _crs.CrsLike | None = None
    ) -> FloatArray:
        """z of the surface at (m, 2) points; NaN outside the surface.

        Args:
            xy: (m, 2) x, y (extra columns are ignored).
            method: ``"linear"``: linear in the triangle containing the point;
                ``"natural_neighbor"``: Sibson's natural-neighbour interpolation,
                whose insertion cavity stops at breaklines (so no height leaks
                across one); on a breakline, and where the cavity reaches the
                surface boundary, it equals the linear value.
            crs: the CRS of ``xy``; default the surface's working CRS.

        Returns:
            (m,) float64.
        """
        if method not in ("linear", "natural_neighbor"):
            raise ValueError(
                f"unknown method {method!r}; supported: 'linear', 'natural_neighbor'"
            )
        q = np.asarray(xy, dtype=np.float64)
        if q.ndim == 1 and q.shape[0] >= 2:
            q = q[None, :]
        if q.ndim != 2 or q.shape[1] < 2:
            raise ValueError(f"xy must be an (m, 2) array, got shape {q.shape}")
        q = np.ascontiguousarray(q[:, :2])
        if crs is not None:
            if self.crs is None:
                raise ValueError("this surface has no CRS, so crs= cannot be used")
            q = _crs.transform_xy(q, crs, self.crs)
        if self.triangles.shape[0] == 0 or q.shape[0] == 0:
            return np.full(q.shape[0], np.nan)
        if method == "natural_neighbor":
            # Sibson from the constrained cavity: never across a breakline.
            return np.array(
                self.tin.interpolate_natural_neighbor(q, self.constrained_edges), dtype=np.float64
            )
        # Flat (lake) triangles give exactly their level: the kernel
        # interpolates relative to one corner's z.
        z = np.array(self.tin.interpolate_linear(q), dtype=np.float64)
        return z

    def profile(
        self,
        line: npt.ArrayLike,
        spacing: float | None = None,
        crs: _crs.CrsLike | None = None,
        method: str = "linear",
    ) -> dict[str, Any]:
        """Heights along a polyline: ``{"distance", "x", "y", "z"}`` arrays.

        Samples at the line's vertices, every ``spacing`` (working units) and
        at every crossing with a TIN edge, so the profile is exact on the TIN.
        Distances are geodesic when ``crs`` is geographic. See
        :func:`breakline.profile.profile`.
        """
        from .profile import profile

        return profile(self, line, spacing=spacing, crs=crs, method=method)

    def grid(
        self,
        resolution: float | None = None,
        shape: tuple[int, int] | None = None,
        bounds: tuple[float, float, float, float] | None = None,
    ) -> tuple[npt.NDArray[np.float32], Any]:
        """The surface on a north-up grid: (float32 (rows, cols), ``affine.Affine``).

        Pixel centres sampled, NaN outside; at most one of ``resolution``
        and ``shape``; default bounds: the surface's box snapped outward to
        the resolution. See :func:`breakline.rasters.grid`.
        """
        from . import rasters

        return rasters.grid(self, resolution, shape, bounds)

    def to_geotiff(
        self,
        path: str | os.PathLike[str],
        resolution: float | None = None,
        shape: tuple[int, int] | None = None,
        bounds: tuple[float, float, float, float] | None = None,
        crs: _crs.CrsLike | None = None,
        **options: Any,
    ) -> Any:
        """Write a float32 Cloud-Optimized GeoTIFF (nodata NaN), window by window.

        See :func:`breakline.rasters.write_geotiff` (``options``: ``cog``,
        ``progress``); returns the :class:`~breakline.rasters.GridSpec` written.
        """
        from . import rasters

        return rasters.write_geotiff(self, path, resolution, shape, bounds, crs, **options)

    def contours(
        self,
        interval: float | None = None,
        base: float = 0.0,
        levels: Sequence[float] | None = None,
        index_every: int | None = None,
        method: str = "tin",
        crs: _crs.CrsLike | None = None,
        filled: bool = False,
        **options: Any,
    ) -> dict[str, Any]:
        """Contour lines as a GeoJSON FeatureCollection of LineStrings.

        Properties ``elevation``, ``index``, ``closed``; coordinates in the
        surface CRS unless ``crs``. See :func:`breakline.contours.contours`
        (``options``: ``resolution``, ``shape`` for ``method="raster"``).
        ``filled=True``: the bands between consecutive levels instead, one
        Polygon/MultiPolygon Feature per band with ``elevation_min`` and
        ``elevation_max``, exact on the TIN.
        """
        from . import contours

        return contours.contours(
            self, interval, base, levels, index_every, method, crs, filled=filled, **options
        )

    def diagnostics(self, crs: _crs.CrsLike | None = None) -> dict[str, Any]:
        """Every conflict as a GeoJSON FeatureCollection of Point features.

        Properties: ``kind`` (see :mod:`breakline.conflicts`), ``message``,
        ``role``, ``source``, ``feature``, ``part``, ``ring``, ``coordinate``
        (the input item concerned; None where it does not apply) and ``z``
        (the values in conflict).

        Args:
            crs: CRS of the output coordinates. Default WGS84 lon/lat (RFC
                7946) when the surface has a CRS, else the surface's planar
                coordinates.
        """
        items = self._log.items
        xy = np.array([[c.x, c.y] for c in items], dtype=np.float64).reshape(-1, 2)
        target = crs if crs is not None else (_crs.WGS84 if self.crs is not None else None)
        if target is not None:
            if self.crs is None:
                raise ValueError("this surface has no CRS, so crs= cannot be used")
            xy = _crs.transform_xy(xy, self.crs, target)
        feats = [
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [float(x), float(y)]},
                "properties": c.properties(),
            }
            for c, (x, y) in zip(items, xy, strict=True)
        ]
        return {"type": "FeatureCollection", "features": feats}

    def mesh(self, format: str, path: str | os.PathLike[str] | None = None, **options: Any) -> bytes | None:
        """The TIN as a mesh file: ``"ply"``, ``"vtp"``, ``"stl"``, ``"obj"``,
        ``"landxml"`` or ``"geojson"``; see :func:`breakline.meshes.write_mesh`.

        Returns the file's bytes, or None when written to ``path``.
        """
        from . import meshes

        return meshes.write_mesh(self, format, path, **options)

    def preview(
        self, path: str | os.PathLike[str] | None = None, size: tuple[int, int] = (1200, 900), **options: Any
    ) -> bytes:
        """A PNG picture of the surface (shaded relief, contours, breaklines,
        lakes); see :func:`breakline.preview.render_png`. Also written to
        ``path`` if given."""
        from . import preview

        return preview.render_png(self, path, size=size, **options)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the surface to a single binary file (atomically); see :mod:`breakline.storage`."""
        from . import storage

        storage.save(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str], verify: bool = True) -> Surface:
        """A surface saved by :meth:`save`, arrays memory-mapped read-only, not re-triangulated."""
        from . import storage

        return storage.load(cls, path, verify=verify)

    def __repr__(self) -> str:
        crs = self.crs.to_string() if self.crs is not None else "no CRS"
        return (
            f"Surface({self.vertices.shape[0]} vertices, {self.triangles.shape[0]} triangles, "
            f"{self.constrained_edges.shape[0]} constrained edges, {crs}, {len(self._log.items)} conflicts)"
        )


# ---------------------------------------------------------------------------
# Construction
# ---------------------------------------------------------------------------


def _working_crs(inputs: Sequence[_in.SurfaceInput]) -> pyproj.CRS | None:
    crss = [i.crs for i in inputs if i.crs is not None]
    projected = [c for c in crss if not _crs.is_geographic(c)]
    if projected:
        return projected[0]
    if not crss:
        return None
    lonlat = []
    for inp in inputs:
        if inp.crs is not None:
            _in.check_lonlat(inp)
            lonlat.append(_crs.transform_xy(inp.all_xy(), inp.crs, _crs.WGS84))
    return _crs.working_crs_for(_crs.as_crs(_crs.WGS84), np.concatenate(lonlat))


def _median_spacing(xy: FloatArray, triangles: IntArray, neighbors: IntArray) -> float | None:
    if triangles.shape[0] == 0:
        return None
    e = unique_edges(triangles, neighbors)
    length = np.hypot(*(xy[e[:, 1]] - xy[e[:, 0]]).T)
    near = np.full(xy.shape[0], np.inf)
    np.minimum.at(near, e[:, 0], length)
    np.minimum.at(near, e[:, 1], length)
    near = near[np.isfinite(near)]
    return float(np.median(near)) if near.size else None


def _drop_lake_points(b: _Build, pts: _in.PointSet, lakes: list[_in.Polygon]) -> _in.PointSet:
    keep = np.ones(len(pts), dtype=bool)
    for lake in lakes:
        inside = points_in_rings(pts.xyz[:, :2], lake.rings) & keep
        for i in np.flatnonzero(inside):
            b.log.add(
                "point_in_lake",
                pts.xyz[i],
                f"{pts.label(int(i))} lies inside lake {lake.where.label()} (level {lake.level:.10g}); dropped",
                *pts.where(int(i)),
                z=(float(pts.xyz[i, 2]), float(lake.level or 0.0)),
            )
        keep &= ~inside
    return pts.subset(keep)


def _check_lakes(b: _Build, lakes: list[_in.Polygon], lines: list[_in.Line]) -> None:
    """lake_overlap and lake_breakline reports (one per pair)."""
    for j, lj in enumerate(lakes):
        aj, bj = ring_edges(lj.rings)
        for i in range(j):
            li = lakes[i]
            ai, bi = ring_edges(li.rings)
            hit = None
            ii, _, t, _ = segment_intersections(aj, bj, ai, bi)
            if ii.size:
                hit = aj[ii[0]] + t[0] * (bj[ii[0]] - aj[ii[0]])
            else:
                inside = points_in_rings(np.concatenate(lj.rings), li.rings)
                if inside.any():
                    hit = np.concatenate(lj.rings)[np.argmax(inside)]
                else:
                    inside = points_in_rings(np.concatenate(li.rings), lj.rings)
                    if inside.any():
                        hit = np.concatenate(li.rings)[np.argmax(inside)]
            if hit is not None:
                b.log.add(
                    "lake_overlap",
                    hit,
                    f"lake {lj.where.label()} (level {lj.level:.10g}) overlaps lake {li.where.label()} "
                    f"(level {li.level:.10g}); the first, {li.where.label()}, wins where they overlap",
                    lj.where,
                    None,
                    z=(float(lj.level or 0.0), float(li.level or 0.0)),
                )
    for ln in lines:
        p, q = ln.xy[:-1], ln.xy[1:]
        for lake in lakes:
            a, bb = ring_edges(lake.rings)
            inside = points_in_rings(ln.xy, lake.rings)
            ii, _, t, _ = segment_intersections(p, q, a, bb)
            if not inside.any() and ii.size == 0:
                continue
            if inside.any():
                j = int(np.argmax(inside))
                at, coord, what = ln.xy[j], int(ln.coordinate[j]), "enters"
            else:
                j = int(ii[np.argmin(ii + t)])
                at, coord, what = (
                    ln.xy[j] + t[np.argmin(ii + t)] * (q[j] - p[j]),
                    int(ln.coordinate[j]),
                    "touches",
                )
            b.log.add(
                "lake_breakline",
                at,
                f"breakline {ln.where.label(coord)} {what} lake {lake.where.label()}; "
                f"inside the lake and on its shore it is at the lake level {lake.level:.10g}",
                ln.where,
                coord,
                z=(float(lake.level or 0.0),),
            )


def _check_shores(b: _Build, pts: _in.PointSet, lakes: list[_in.Polygon], distance: float) -> None:
    if distance <= 0 or len(pts) == 0:
        return
    xy, z = pts.xyz[:, :2], pts.xyz[:, 2]
    for lake in lakes:
        a, bb = ring_edges(lake.rings)
        lo, hi = a.min(axis=0) - distance, a.max(axis=0) + distance
        cand = np.flatnonzero(np.all((xy >= lo) & (xy <= hi), axis=1) & (z < lake.level))
        if cand.size == 0:
            continue
        d = point_segment_distance(xy[cand], a, bb)
        for i, di in zip(cand[d <= distance], d[d <= distance], strict=True):
            b.log.add(
                "below_water_level",
                xy[i],
                f"{pts.label(int(i))} is {di:.4g} from the shore of lake {lake.where.label()} and "
                f"{lake.level - z[i]:.4g} below its level {lake.level:.10g} (reported only)",
                *pts.where(int(i)),
                z=(float(z[i]), float(lake.level or 0.0)),
            )


class _Drape:
    """Drapes 2D lines on the TIN of the survey points."""

    def __init__(self, survey: FloatArray) -> None:
        self.survey = survey
        tri = triangulate(survey) if survey.shape[0] >= 3 else None
        self.triangles = tri.triangles if tri is not None else np.empty((0, 3), dtype=np.int32)
        self.neighbors = tri.neighbors if tri is not None else np.empty((0, 3), dtype=np.int32)
        self.vertices = tri.vertices if tri is not None else survey
        self._tin: Any = None
        self._edges: tuple[FloatArray, FloatArray] | None = None

    def edges(self) -> tuple[FloatArray, FloatArray]:
        """Start and end (x, y, z) of every edge of the survey TIN."""
        if self._edges is None:
            e = unique_edges(self.triangles, self.neighbors)
            self._edges = (self.vertices[e[:, 0]], self.vertices[e[:, 1]])
        return self._edges

    def interpolate(self, xy: FloatArray) -> FloatArray:
        if self.triangles.shape[0] == 0:
            return np.full(xy.shape[0], np.nan)
        if self._tin is None:
            self._tin = _make_tin(self.vertices, self.triangles, self.neighbors)
        return np.asarray(self._tin.interpolate_linear(np.ascontiguousarray(xy)), dtype=np.float64)

    def nearest_z(self, xy: FloatArray) -> FloatArray:
        out = np.empty(xy.shape[0])
        s = self.survey
        for k in range(0, xy.shape[0], 256):
            d = ((xy[k : k + 256, None, :] - s[None, :, :2]) ** 2).sum(axis=2)
            out[k : k + 256] = s[np.argmin(d, axis=1), 2]
        return out

    def drape(
        self, b: _Build, xy: FloatArray, closed: bool, where: _in.Where, coordinate: npt.NDArray[np.int64]
    ) -> tuple[FloatArray, npt.NDArray[np.int64]]:
        k = xy.shape[0]
        if self.survey.shape[0] == 0:
            raise InputError(
                f"{where.label()}: cannot drape a 2D {where.role} without survey points (give it z)"
            )
        z = self.interpolate(xy)
        key = np.arange(k, dtype=np.float64)
        pts, zz = xy, z
        if self.triangles.shape[0]:
            q = np.roll(xy, -1, axis=0) if closed else xy[1:]
            p = xy if closed else xy[:-1]
            ea, eb = self.edges()
            i, j, t, s = segment_intersections(p, q, ea[:, :2], eb[:, :2])
            ok = (t > _T_EPS) & (t < 1.0 - _T_EPS)
            i, j, t, s = i[ok], j[ok], t[ok], s[ok]
            if i.size:
                o = np.lexsort((t, i))
                i, j, t, s = i[o], j[o], t[o], s[o]
                dup = np.zeros(i.size, dtype=bool)
                dup[1:] = (i[1:] == i[:-1]) & (t[1:] - t[:-1] < _T_EPS)
                i, j, t, s = i[~dup], j[~dup], t[~dup], s[~dup]
                cxy = p[i] + t[:, None] * (q[i] - p[i])
                cz = ea[j, 2] + s * (eb[j, 2] - ea[j, 2])
                key = np.concatenate([key, i + t])
                pts = np.concatenate([xy, cxy])
                zz = np.concatenate([z, cz])
                coordinate = np.concatenate([coordinate, coordinate[i]])
        o = np.argsort(key, kind="stable")
        pts, zz, coordinate = pts[o], zz[o], coordinate[o]
        missing = np.isnan(zz)
        if missing.any():
            if missing.all():
                zz = self.nearest_z(pts)
                how = "z from the nearest survey point"
            else:
                seg = np.hypot(*np.diff(np.vstack([pts, pts[:1]]) if closed else pts, axis=0).T)
                arc = np.concatenate([[0.0], np.cumsum(seg)])[: pts.shape[0]]
                zz = zz.copy()
                zz[missing] = np.interp(
                    arc[missing],
                    arc[~missing],
                    zz[~missing],
                    period=float(arc[-1] + seg[-1]) if closed else None,
                )
                how = "z interpolated along the line"
            first = int(np.argmax(missing))
            b.log.add(
                "drape_outside",
                pts[first],
                f"2D {where.role} {where.label(int(coordinate[first]), pts[first].tolist())}: "
                f"{int(missing.sum())} of {pts.shape[0]} vertices lie outside the survey points; {how}",
                where,
                int(coordinate[first]),
            )
        return np.column_stack([pts, zz]), coordinate


def _chains(b: _Build, inp: _in.SurfaceInput, drape: _Drape) -> list[_Chain]:
    out: list[_Chain] = []
    for k, lake in enumerate(inp.lakes):
        for r, ring in enumerate(lake.rings):
            xyz = np.column_stack([ring, np.full(ring.shape[0], float(lake.level or 0.0))])
            out.append(_Chain(xyz, True, LAKE, lake.ring_where(r), lake.ring_coordinate[r], k))
    for ln in inp.breaklines:
        if ln.z is not None:
            out.append(_Chain(np.column_stack([ln.xy, ln.z]), False, BREAKLINE, ln.where, ln.coordinate))
        else:
            xyz, coord = drape.drape(b, ln.xy, False, ln.where, ln.coordinate)
            out.append(_Chain(xyz, False, BREAKLINE, ln.where, coord))
    for bd in inp.boundaries:
        for r, ring in enumerate(bd.rings):
            w = bd.ring_where(r)
            xyz, coord = drape.drape(b, ring, True, w, bd.ring_coordinate[r])
            out.append(_Chain(xyz, True, BOUNDARY, w, coord))
    return out


def _settle_z(
    b: _Build,
    tri: Any,
    m: int,
    seg_chain: npt.NDArray[np.int64],
    seg_start: npt.NDArray[np.int64],
    pts: FloatArray,
    segs: npt.NDArray[np.int64],
    chains: list[_Chain],
    survey: _in.PointSet,
) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """Final z of every vertex on a constraint (module docstring, step 5).

    Returns z and, per vertex, the lake whose shore settled it (-1: none).
    """
    V = tri.vertices
    z = V[:, 2].copy()
    lake_of = np.full(V.shape[0], -1, dtype=np.int64)
    ce, cs = tri.constrained_edges, tri.constrained_edge_segment
    if ce.shape[0] == 0:
        return z, lake_of
    v = np.concatenate([ce[:, 0], ce[:, 1]]).astype(np.int64)
    s = np.concatenate([cs, cs]).astype(np.int64)
    nseg = np.int64(segs.shape[0])
    key = np.unique(v * nseg + s)
    v, s = key // nseg, key % nseg
    A, B = pts[segs[s, 0]], pts[segs[s, 1]]
    d = B[:, :2] - A[:, :2]
    t = np.clip(np.einsum("ij,ij->i", V[v, :2] - A[:, :2], d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    cz = A[:, 2] + t * (B[:, 2] - A[:, 2])
    cz = np.where(t == 1.0, B[:, 2], cz)
    chain = seg_chain[s]
    role = np.array([chains[c].role for c in range(len(chains))], dtype=np.int64)[chain]
    o = np.lexsort((s, role, v))
    v, s, cz, chain, role = v[o], s[o], cz[o], chain[o], role[o]
    starts = np.flatnonzero(np.concatenate([[True], v[1:] != v[:-1]]))
    gid = np.repeat(np.arange(starts.size), np.diff(np.append(starts, v.size)))
    top = role == role[starts][gid]
    zt = np.where(top, cz, np.nan)
    zmin = np.fmin.reduceat(zt, starts)
    zmax = np.fmax.reduceat(zt, starts)
    gv = v[starts]
    groles = role[starts]
    zres = cz[starts].copy()
    tol = b.opts.crossing_tolerance
    for g in np.flatnonzero((groles == BREAKLINE) & (zmax - zmin > tol)):
        lo, hi = starts[g], (starts[g + 1] if g + 1 < starts.size else v.size)
        sel = np.arange(lo, hi)[top[lo:hi]]
        _, first = np.unique(chain[sel], return_index=True)
        sel = sel[np.sort(first)]  # one claim per line, in input order
        if sel.size < 2:  # a line crossing itself: two claims from one chain
            sel = np.arange(lo, hi)[top[lo:hi]]
        vals = cz[sel]
        names = [chains[chain[k]].where.label(int(seg_start[s[k]])) for k in sel]
        text = (
            f"breaklines {' and '.join(names)} meet at ({V[gv[g], 0]:.10g}, {V[gv[g], 1]:.10g}) "
            f"with z {', '.join(f'{x:.10g}' for x in vals)}"
        )
        zres[g] = crossing_z(vals, b.opts.crossing_z, tol, text)
        b.log.add(
            "breakline_crossing",
            V[gv[g]],
            f"{text}; crossing_z={b.opts.crossing_z!r} -> z {zres[g]:.10g}",
            chains[chain[sel[0]]].where,
            int(seg_start[s[sel[0]]]),
            z=tuple(vals),
        )
    # survey points lying on a breakline or shore take the line's z
    on = np.flatnonzero((gv < m) & (groles != BOUNDARY) & (np.abs(z[gv] - zres) > tol))
    for g in on:
        i = int(gv[g])
        k = starts[g]
        ch = chains[chain[k]]
        what = "the shore of lake" if ch.role == LAKE else "breakline"
        b.log.add(
            "point_on_breakline",
            V[i],
            f"{survey.label(i)} lies on {what} {ch.where.label(int(seg_start[s[k]]))} whose z there is "
            f"{zres[g]:.10g}; the line's z is used",
            *survey.where(i),
            z=(float(z[i]), float(zres[g])),
        )
    z[gv] = zres
    owner = np.array([ch.owner for ch in chains], dtype=np.int64)
    is_lake = groles == LAKE
    lake_of[gv[is_lake]] = owner[chain[starts[is_lake]]]
    return z, lake_of


def _trim(
    tris: IntArray,
    nbrs: IntArray,
    xy: FloatArray,
    keep: npt.NDArray[np.bool_],
    constrained: npt.NDArray[np.int64],
    limit: float,
) -> npt.NDArray[np.bool_]:
    n = np.int64(xy.shape[0])
    ckeys = np.sort(constrained, axis=1)
    ckeys = ckeys[:, 0] * n + ckeys[:, 1]
    keep = keep.copy()
    while True:
        remove = np.zeros_like(keep)
        for i in range(3):
            a, c = tris[:, (i + 1) % 3].astype(np.int64), tris[:, (i + 2) % 3].astype(np.int64)
            nb = nbrs[:, i]
            outer = keep & ((nb < 0) | ~keep[np.maximum(nb, 0)])
            long_ = np.hypot(*(xy[c] - xy[a]).T) > limit
            cand = outer & long_
            if cand.any():
                key = np.minimum(a, c) * n + np.maximum(a, c)
                cand &= ~np.isin(key, ckeys)
            remove |= cand
        if not remove.any():
            return keep
        keep &= ~remove


def _build(
    cls: type[Surface], inp: _in.SurfaceInput, opts: SurfaceOptions, lake_geodesic: Sequence[bool] | None = None
) -> Surface:
    b = _Build(opts)
    pts = _drop_lake_points(b, inp.points, inp.lakes)
    pts = resolve_duplicates(pts, opts.duplicate_z, opts.crossing_tolerance, b.log)
    survey = pts.xyz
    m = survey.shape[0]
    _check_lakes(b, inp.lakes, inp.breaklines)
    drape = _Drape(survey)
    chains = _chains(b, inp, drape)
    if inp.lakes:
        spacing = opts.shore_distance
        if spacing is None:
            med = _median_spacing(survey[:, :2], drape.triangles, drape.neighbors)
            spacing = 2.0 * med if med is not None else 0.0
        _check_shores(b, pts, inp.lakes, spacing)

    # assemble the core's input: survey points, then every chain's vertices
    parts = [survey]
    segs_l, seg_chain_l, seg_start_l = [], [], []
    off = m
    for c, ch in enumerate(chains):
        k = ch.xyz.shape[0]
        idx = np.arange(off, off + k, dtype=np.int64)
        nxt = np.roll(idx, -1) if ch.closed else idx[1:]
        cur = idx if ch.closed else idx[:-1]
        segs_l.append(np.column_stack([cur, nxt]))
        seg_chain_l.append(np.full(cur.size, c, dtype=np.int64))
        seg_start_l.append(ch.coordinate[: cur.size])
        parts.append(ch.xyz)
        off += k
    all_pts = np.concatenate(parts) if parts else np.empty((0, 3))
    segs = np.concatenate(segs_l) if segs_l else np.empty((0, 2), dtype=np.int64)
    seg_chain = np.concatenate(seg_chain_l) if seg_chain_l else np.empty(0, dtype=np.int64)
    seg_start = np.concatenate(seg_start_l) if seg_start_l else np.empty(0, dtype=np.int64)
    tri = triangulate(all_pts, segs, engine=opts.engine)

    z, lake_of = _settle_z(b, tri, m, seg_chain, seg_start, all_pts, segs, chains, pts)
    V = np.column_stack([tri.vertices[:, :2], z])
    # lakes are flat: the first lake wins where lakes overlap
    for k in range(len(inp.lakes) - 1, -1, -1):
        lake = inp.lakes[k]
        V[points_in_rings(V[:, :2], lake.rings) | (lake_of == k), 2] = lake.level

    tris, nbrs = tri.triangles, tri.neighbors
    keep = np.ones(tris.shape[0], dtype=bool)
    if tris.shape[0] and inp.boundaries:
        full = _make_tin(V, tris, nbrs)
        region = np.asarray(full.regions(tri.constrained_edges), dtype=np.int64)
        # labels are 0, 1, ... in order of each region's lowest triangle id
        rep = np.flatnonzero(np.diff(np.maximum.accumulate(region), prepend=-1) > 0)
        ids = region[rep]
        centroid = V[tris[rep], :2].mean(axis=1)
        inside = np.zeros(rep.size, dtype=bool)
        for bd in inp.boundaries:
            inside |= points_in_rings(centroid, bd.rings)
        lookup = np.zeros(int(ids.max()) + 1, dtype=bool)
        lookup[ids] = inside
        keep = lookup[region]
    if tris.shape[0] and opts.max_edge_length is not None:
        keep = _trim(tris, nbrs, V[:, :2], keep, tri.constrained_edges.astype(np.int64), opts.max_edge_length)

    new_id = np.cumsum(keep) - 1
    kt = tris[keep]
    kn = nbrs[keep]
    kn = np.where((kn >= 0) & keep[np.maximum(kn, 0)], new_id[np.maximum(kn, 0)], -1).astype(np.int32)
    ce = tri.constrained_edges
    if ce.shape[0] and kt.shape[0] and not keep.all():
        n = np.int64(V.shape[0])
        e = unique_edges(kt, kn)
        ce = ce[np.isin(ce[:, 0].astype(np.int64) * n + ce[:, 1], e[:, 0] * n + e[:, 1])]
    elif kt.shape[0] == 0:
        ce = np.empty((0, 2), dtype=np.int32)
    notes = list(inp.warnings)
    if kt.shape[0] == 0:
        notes.append(
            "the surface has no triangles "
            "(fewer than 3 distinct points, or all collinear, or all outside the boundary)"
        )
    V, kt, kn, ce = spatially_ordered(V, kt, kn, np.asarray(ce, dtype=np.int32))
    return cls(
        V,
        kt,
        kn,
        ce,
        inp.crs,
        b.log,
        notes,
        lakes_from_input(inp.lakes, lake_geodesic or [False] * len(inp.lakes), inp.crs),
    )
