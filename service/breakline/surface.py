"""Terrain surfaces: the :class:`Surface` type, its evaluation and its products.

A surface is a TIN built from survey points, breaklines, lakes and a
boundary by the pipeline of :mod:`breakline.construction` (every ``from_*``), or
loaded from a file (:meth:`Surface.load`). Evaluation (:meth:`Surface.elevations`)
runs on :class:`breakline.tin.Tin`; the products (grids, GeoTIFF, contours,
profiles, meshes, previews, files) are thin calls into their own modules.

Every conflict met while building is resolved and reported, never silently:
:attr:`Surface.conflicts`, :attr:`Surface.warnings` and :meth:`Surface.diagnostics`
(see :mod:`breakline.conflicts`).

Units: x, y in the working CRS (metres for UTM), z as given.
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Unpack

import numpy as np
import numpy.typing as npt
from affine import Affine

from . import contours as _contours
from . import crs as _crs
from . import io as _in
from . import meshes as _meshes
from . import preview as _preview
from . import profile as _profile
from . import rasters as _rasters
from . import storage as _storage
from .conflicts import Conflict, summary
from .construction import SurfaceOptionArgs, SurfaceOptions, build_surface
from .errors import InputError, NoCrsError
from .lakes import Lake
from .progress import ProgressHook
from .tin import Tin

if TYPE_CHECKING:
    import pyproj

__all__ = ["GeoJsonSource", "LakeArg", "Surface", "SurfaceOptions"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]

GeoJsonSource = Mapping[str, object] | str | bytes | os.PathLike[str]
"""A GeoJSON FeatureCollection or Feature: parsed (a dict), JSON text or bytes, or a file path."""
LakeArg = tuple[npt.ArrayLike, float] | Mapping[str, object]
"""A lake for :meth:`Surface.from_points`: ``(ring, level)`` or a dict (see there)."""

_METHODS = ("linear", "natural_neighbor")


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
        conflicts: every conflict resolved while building
            (:class:`breakline.conflicts.Conflict`: kind, x, y, input item,
            message), in the order found; a read-only tuple.
        warnings: the input's warnings, then one message per conflict (at
            most 20 per kind, then a count); see :meth:`diagnostics`.
    """

    vertices: FloatArray
    triangles: IntArray
    neighbors: IntArray
    constrained_edges: IntArray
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
    ) -> None:
        self.vertices = vertices
        self.triangles = triangles
        self.neighbors = neighbors
        self.constrained_edges = constrained_edges
        self.crs = crs
        self.conflicts = tuple(conflicts)
        self.warnings = list(notes) + summary(self.conflicts)
        self.lakes = list(lakes) if lakes is not None else None
        self._tin: Tin | None = None

    # ------------------------------------------------------------ building

    @classmethod
    def from_geojson(
        cls,
        obj_or_path: GeoJsonSource,
        crs: _crs.CrsLike | None = None,
        **options: Unpack[SurfaceOptionArgs],
    ) -> Surface:
        """A surface from a GeoJSON FeatureCollection (dict, JSON text or path).

        ``crs`` is the CRS of the coordinates; default the file's ``crs``
        member, else WGS84 lon/lat (RFC 7946). See :mod:`breakline.io`
        for roles and :class:`SurfaceOptions` for ``options``.
        """
        opts = SurfaceOptions(**options)
        return cls._built([_in.read_geojson(obj_or_path, crs=crs)], opts)

    @classmethod
    def from_points(
        cls,
        xyz: npt.ArrayLike,
        breaklines: Sequence[npt.ArrayLike] | None = None,
        lakes: Sequence[LakeArg] | None = None,
        boundary: Sequence[npt.ArrayLike] | npt.ArrayLike | None = None,
        crs: _crs.CrsLike | None = None,
        **options: Unpack[SurfaceOptionArgs],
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
        return cls._built([_in.from_arrays(xyz, breaklines, lakes, boundary, crs)], opts)

    @classmethod
    def from_files(
        cls,
        paths: Iterable[str | os.PathLike[str]],
        crs: _crs.CrsLike | None = None,
        **options: Unpack[SurfaceOptionArgs],
    ) -> Surface:
        """A surface from GeoJSON, CSV/XYZ and LAS/LAZ files, merged.

        ``crs`` is the CRS of every file that names none of its own: CSV/XYZ,
        LAS without one in its header, GeoJSON without a ``crs`` member
        (without ``crs``, those are RFC 7946 WGS84 lon/lat). Files in
        different CRSs are projected to one working CRS: the first projected
        CRS, else the UTM zone.
        """
        opts = SurfaceOptions(**options)
        read = [_in.read_file(p, default_crs=crs) for p in paths]
        if not read:
            raise InputError("from_files: no files given")
        return cls._built(read, opts)

    @classmethod
    def from_input(cls, inp: _in.SurfaceInput, **options: Unpack[SurfaceOptionArgs]) -> Surface:
        """A surface from one parsed :class:`~breakline.io.SurfaceInput`."""
        return cls._built([inp], SurfaceOptions(**options))

    @classmethod
    def from_inputs(cls, inputs: Sequence[_in.SurfaceInput], **options: Unpack[SurfaceOptionArgs]) -> Surface:
        """A surface from several parsed inputs (projected to one working CRS)."""
        return cls._built(inputs, SurfaceOptions(**options))

    @classmethod
    def _built(cls, inputs: Sequence[_in.SurfaceInput], opts: SurfaceOptions) -> Surface:
        b = build_surface(inputs, opts)
        return cls(b.vertices, b.triangles, b.neighbors, b.constrained_edges, b.crs, b.conflicts, b.notes, b.lakes)

    # ---------------------------------------------------------- evaluation

    @property
    def tin(self) -> Tin:
        """The :class:`~breakline.tin.Tin` of ``triangles``, used for evaluation
        (built on first use; without triangles for a surface that has none)."""
        if self._tin is None:
            self._tin = Tin(self.vertices[:, :2], self.vertices[:, 2], self.triangles, self.neighbors)
        return self._tin

    def elevations(self, xy: npt.ArrayLike, method: str = "linear", crs: _crs.CrsLike | None = None) -> FloatArray:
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

        Raises:
            InputError: an unknown ``method`` or a badly shaped ``xy``;
                :class:`~breakline.errors.NoCrsError` for ``crs`` on a
                surface without a CRS.
        """
        if method not in _METHODS:
            raise InputError(f"unknown method {method!r}; supported: 'linear', 'natural_neighbor'")
        q = np.asarray(xy, dtype=np.float64)
        if q.ndim == 1 and q.shape[0] >= 2:
            q = q[None, :]
        if q.ndim != 2 or q.shape[1] < 2:
            raise InputError(f"xy must be an (m, 2) array, got shape {q.shape}")
        q = np.ascontiguousarray(q[:, :2])
        if crs is not None:
            if self.crs is None:
                raise NoCrsError()
            q = _crs.transform_xy(q, crs, self.crs)
        if self.triangles.shape[0] == 0 or q.shape[0] == 0:
            return np.full(q.shape[0], np.nan)
        if method == "natural_neighbor":
            # Sibson from the constrained cavity: never across a breakline.
            return np.array(self.tin.interpolate_natural_neighbor(q, self.constrained_edges), dtype=np.float64)
        # Flat (lake) triangles give exactly their level: the kernel
        # interpolates relative to one corner's z.
        return np.array(self.tin.interpolate_linear(q), dtype=np.float64)

    def diagnostics(self, crs: _crs.CrsLike | None = None) -> dict[str, Any]:
        """Every conflict as a GeoJSON FeatureCollection of Point features.

        Properties: ``kind`` (see :mod:`breakline.conflicts`), ``message``,
        ``role``, ``source``, ``feature``, ``part``, ``ring``, ``coordinate``
        (the input item concerned; None where it does not apply) and ``z``
        (the values in conflict).

        Args:
            crs: CRS of the output coordinates. Default WGS84 lon/lat (RFC
                7946, no ``crs`` member) when the surface has a CRS, else the
                surface's planar coordinates (not RFC 7946; no member). Any
                other CRS is outside RFC 7946 and adds the GeoJSON 2008
                ``crs`` member (:func:`breakline.crs.geojson_output_crs`).
        """
        items = self.conflicts
        xy = np.array([[c.x, c.y] for c in items], dtype=np.float64).reshape(-1, 2)
        target = _crs.geojson_output_crs(self.crs, crs)
        if target is not None and self.crs is not None:
            xy = _crs.transform_xy(xy, self.crs, target)
        feats = [
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [float(x), float(y)]},
                "properties": c.properties(),
            }
            for c, (x, y) in zip(items, xy, strict=True)
        ]
        member = _crs.geojson_crs_member(target)
        return {"type": "FeatureCollection", **({"crs": member} if member else {}), "features": feats}

    # ------------------------------------------------------------ products

    def profile(
        self,
        line: npt.ArrayLike,
        spacing: float | None = None,
        crs: _crs.CrsLike | None = None,
        method: str = "linear",
    ) -> dict[str, FloatArray]:
        """Heights along a polyline: ``{"distance", "x", "y", "z"}`` arrays.

        Samples at the line's vertices, every ``spacing`` (working units) and
        at every crossing with a TIN edge, so the profile is exact on the TIN.
        Distances are geodesic when ``crs`` is geographic. See
        :func:`breakline.profile.profile`.
        """
        return _profile.profile(self, line, spacing=spacing, crs=crs, method=method)

    def grid(
        self,
        resolution: float | None = None,
        shape: tuple[int, int] | None = None,
        bounds: tuple[float, float, float, float] | None = None,
    ) -> tuple[npt.NDArray[np.float32], Affine]:
        """The surface on a north-up grid: (float32 (rows, cols), ``affine.Affine``).

        Pixel centres sampled, NaN outside; at most one of ``resolution``
        and ``shape``; default bounds: the surface's box snapped outward to
        the resolution. See :func:`breakline.rasters.grid`.
        """
        return _rasters.grid(self, resolution, shape, bounds)

    def to_geotiff(
        self,
        path: str | os.PathLike[str],
        resolution: float | None = None,
        shape: tuple[int, int] | None = None,
        bounds: tuple[float, float, float, float] | None = None,
        crs: _crs.CrsLike | None = None,
        *,
        cog: bool = True,
        progress: ProgressHook | None = None,
        max_pixels: int = _rasters.MAX_PIXELS,
    ) -> _rasters.GridSpec:
        """Write a float32 Cloud-Optimized GeoTIFF (nodata NaN), window by window.

        See :func:`breakline.rasters.write_geotiff` (``cog``, ``progress``,
        ``max_pixels``); returns the :class:`~breakline.rasters.GridSpec` written.
        """
        return _rasters.write_geotiff(
            self, path, resolution, shape, bounds, crs, cog=cog, progress=progress, max_pixels=max_pixels
        )

    def contours(
        self,
        interval: float | None = None,
        base: float = 0.0,
        levels: Sequence[float] | npt.ArrayLike | None = None,
        index_every: int | None = None,
        method: str = "tin",
        crs: _crs.CrsLike | None = None,
        filled: bool = False,
        *,
        resolution: float | None = None,
        shape: tuple[int, int] | None = None,
    ) -> dict[str, Any]:
        """Contour lines as a GeoJSON FeatureCollection of LineStrings.

        Properties ``elevation``, ``index``, ``closed``, ``length``;
        coordinates WGS84 lon/lat (RFC 7946) unless ``crs`` (then outside RFC
        7946, with a ``crs`` member). See :func:`breakline.contours.contours`
        (``resolution``, ``shape`` for ``method="raster"``).
        ``filled=True``: the bands between consecutive levels instead, one
        Polygon/MultiPolygon Feature per band with ``elevation_min`` and
        ``elevation_max``, exact on the TIN.
        """
        return _contours.contours(
            self, interval, base, levels, index_every, method, crs,
            resolution=resolution, shape=shape, filled=filled,
        )  # fmt: skip

    def mesh(
        self,
        format: str,
        path: str | os.PathLike[str] | None = None,
        *,
        offset: _meshes.Offset = None,
        name: str = "breakline",
        crs: _crs.CrsLike | None = None,
        timestamp: _dt.datetime | None = None,
    ) -> bytes | None:
        """The TIN as a mesh file: ``"ply"``, ``"vtp"``, ``"stl"``, ``"obj"``,
        ``"landxml"`` or ``"geojson"``; see :func:`breakline.meshes.write_mesh`.

        Returns the file's bytes, or None when written to ``path``.
        """
        return _meshes.write_mesh(self, format, path, offset=offset, name=name, crs=crs, timestamp=timestamp)

    def preview(
        self,
        path: str | os.PathLike[str] | None = None,
        size: tuple[int, int] = (1200, 900),
        **options: Unpack[_preview.RenderOptions],
    ) -> bytes:
        """A PNG picture of the surface (shaded relief, contours, breaklines,
        lakes); see :func:`breakline.preview.render_png`. Also written to
        ``path`` if given."""
        return _preview.render_png(self, path, size=size, **options)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the surface to a single binary file (atomically); see :mod:`breakline.storage`."""
        _storage.save(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str], verify: bool = True) -> Surface:
        """A surface saved by :meth:`save`, arrays memory-mapped read-only, not re-triangulated."""
        return _storage.load(cls, path, verify=verify)

    def __repr__(self) -> str:
        crs = self.crs.to_string() if self.crs is not None else "no CRS"
        return (
            f"Surface({self.vertices.shape[0]} vertices, {self.triangles.shape[0]} triangles, "
            f"{self.constrained_edges.shape[0]} constrained edges, {crs}, {len(self.conflicts)} conflicts)"
        )
