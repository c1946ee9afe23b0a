"""The work a request becomes, for the routes and the job runners alike: lookups, limits, build-and-store, DEMs.

Each rule the API adds to :mod:`breakline` is written here once: which
stored surface an id names (404), how many points, profile samples,
contour levels, answer bytes and DEM or preview pixels one request may ask
for (each checked before the work starts), how a built surface is stored. Everything
is blocking (SQLite, disk, triangulation): call it from a worker thread.

``where`` arguments name the request member a refusal is about, as the
client sent it: ``query.interval`` for a query parameter,
``params.interval`` for a job's parameter.
"""

from __future__ import annotations

import math
import os
import time
from typing import TYPE_CHECKING, Any

from breakline import Surface, contours, profile
from breakline.errors import InputError

from . import builder
from .db import rfc3339_now
from .errors import Problem
from .metrics import Metrics
from .store import SurfaceDamaged, SurfaceRecord, SurfaceStore

if TYPE_CHECKING:
    from breakline.progress import ProgressHook
    from breakline.rasters import GridSpec

__all__ = [
    "BAND_SEGMENT_BYTES",
    "CONTOUR_SEGMENT_BYTES",
    "MAX_CONTOUR_LEVELS",
    "build_and_store",
    "build_timed",
    "check_body_points",
    "check_contour_answer",
    "check_contour_levels",
    "check_point_limit",
    "check_preview_pixels",
    "check_profile_samples",
    "check_surface_points",
    "contour_answer_bytes",
    "contour_level_count",
    "point_elevations",
    "raster_grid",
    "store_built",
    "stored_record",
    "stored_surface",
    "surface_not_found",
    "write_dem",
]

#: most contour levels one request traces
MAX_CONTOUR_LEVELS = 2000

#: bytes of GeoJSON answer per contour segment, lines and filled bands: a vertex
#: ``[500123.4567890123,5000123.456789012],`` (about 40: interpolated coordinates carry about 16
#: digits) and a share of each line's Feature; measured 52 and 83 on a noisy surface (short lines,
#: the most Features per segment), so smooth surfaces' answers come about 25 % under the estimate
CONTOUR_SEGMENT_BYTES = 52
BAND_SEGMENT_BYTES = 84


# ---------------------------------------------------------------- stored surfaces


def surface_not_found(surface_id: str | None) -> Problem:
    return Problem(404, "surface-not-found", f"no surface with id {surface_id!r}", title="Surface not found")


def stored_record(store: SurfaceStore, surface_id: str) -> SurfaceRecord:
    """The surface's record, or the 404 problem."""
    rec = store.get(surface_id)
    if rec is None:
        raise surface_not_found(surface_id)
    return rec


def stored_surface(store: SurfaceStore, surface_id: str | None) -> Surface:
    """The loaded surface, or the 404 problem (also when it was deleted since its record was read)."""
    try:
        surface = store.load(surface_id) if surface_id else None
    except SurfaceDamaged as exc:
        raise Problem(500, "surface-damaged", str(exc), title="Stored surface damaged") from exc
    if surface is None:
        raise surface_not_found(surface_id)
    return surface


def point_elevations(
    store: SurfaceStore, surface_id: str, xy: Any, crs: str | None, method: str, limit: int, where: str
) -> Any:
    """z of the stored surface at the (m, 2) points ``xy`` (in ``crs``); 413 over ``limit`` points, 404."""
    rec = stored_record(store, surface_id)
    check_point_limit(xy.shape[0], limit, where, "points", "request", "BREAKLINE_MAX_ELEVATION_POINTS")
    surface = stored_surface(store, surface_id)
    return surface.elevations(xy, method=method, crs=None if crs is not None and crs == rec.crs else crs)


# ---------------------------------------------------------------- limits


def check_point_limit(n: int, limit: int, where: str, noun: str, per: str, setting: str) -> None:
    """Refuse (413, before any work) a request carrying more than ``limit`` points."""
    if n > limit:
        raise Problem(
            413,
            "too-many-points",
            f"{where}: {n} {noun} exceed the limit of {limit} per {per} ({setting})",
            title="Too many points",
        )


def check_surface_points(obj: Any, limit: int, where: str) -> int:
    """The coordinates of a GeoJSON input; 413 over ``limit`` (``BREAKLINE_MAX_SURFACE_POINTS``)."""
    n = builder.count_positions(obj)
    check_point_limit(n, limit, where, "coordinates", "surface", "BREAKLINE_MAX_SURFACE_POINTS")
    return n


def check_body_points(body: bytes, limit: int, where: str) -> None:
    """Refuse (413) a GeoJSON body with more than ``limit`` positions before it is parsed.

    Counted on the bytes by :func:`builder.count_positions_over` (the
    positions :func:`check_surface_points` counts after parsing, for
    GeoJSON): a parse costs about 17 times the body's size, the count about
    3 times.
    """
    n = builder.count_positions_over(body, limit)
    if n is not None:
        check_point_limit(n, limit, where, "coordinates", "surface", "BREAKLINE_MAX_SURFACE_POINTS")


def check_profile_samples(
    surface: Surface, line: Any, spacing: float | None, crs: str | None, limit: int, where: str
) -> None:
    """422 if the profile samples ``spacing`` makes along ``line`` exceed ``limit`` (``BREAKLINE_MAX_ELEVATION_POINTS``).

    Counted before sampling (:func:`breakline.profile.sample_count`): the
    vertices and a point every ``spacing`` along each segment.
    """
    n = profile.sample_count(surface, line, spacing, crs)
    if n > limit:
        raise Problem(
            422,
            "too-many-samples",
            f"{where}: spacing {spacing} gives {n} samples along the line, more than the limit of {limit} "
            "points per request (BREAKLINE_MAX_ELEVATION_POINTS); use a larger spacing",
            title="Too many profile samples",
        )


def contour_answer_bytes(surface: Surface, params: dict[str, Any]) -> tuple[int, int]:
    """(segments, estimated bytes) of the GeoJSON answer of ``surface.contours(**params)``, before tracing.

    The segments are counted exactly by
    :func:`breakline.contours.segment_count`; the bytes per segment are
    :data:`CONTOUR_SEGMENT_BYTES` (a line gains a vertex per segment) or
    :data:`BAND_SEGMENT_BYTES` (filled bands hold each contour segment in the
    bands on both its sides, with fewer Features).
    """
    segments = contours.segment_count(
        surface,
        params.get("interval"),
        params.get("base", 0.0),
        params.get("levels"),
        params.get("method", "tin"),
    )
    return segments, segments * (BAND_SEGMENT_BYTES if params.get("filled") else CONTOUR_SEGMENT_BYTES)


def check_contour_answer(surface: Surface, params: dict[str, Any], limit: int, setting: str, where: str) -> None:
    """Refuse (413) contours whose GeoJSON answer would exceed ``limit`` bytes, before tracing them.

    ``setting`` names the limit: ``BREAKLINE_MAX_RESPONSE_BYTES`` for an
    answer sent at once (the refusal suggests a job),
    ``BREAKLINE_MAX_JOB_RESULT_BYTES`` for a job's result file.
    """
    segments, size = contour_answer_bytes(surface, params)
    if size > limit:
        hint = (
            "POST /v1/jobs with type contours (its result is a file) or use a larger interval"
            if setting == "BREAKLINE_MAX_RESPONSE_BYTES"
            else "use a larger interval"
        )
        raise Problem(
            413,
            "answer-too-large",
            f"{where}: the answer would be about {size} bytes ({segments} contour segments), over the limit of "
            f"{limit} bytes ({setting}); {hint}",
            title="Answer too large",
        )


def check_preview_pixels(width: int, height: int, limit: int, where: str) -> None:
    """422 if a ``width`` x ``height`` preview exceeds ``limit`` pixels (``BREAKLINE_MAX_PREVIEW_PIXELS``)."""
    if width * height > limit:
        raise Problem(
            422,
            "too-many-pixels",
            f"{where}: {width} x {height} is {width * height} pixels, more than the limit of {limit} "
            "(BREAKLINE_MAX_PREVIEW_PIXELS)",
            title="Preview too large",
        )


def contour_level_count(z_range: list[float], interval: float, base: float) -> float:
    """Levels ``base + k * interval`` (k integer) with ``z_range[0] <= level <= z_range[1]``.

    Infinite when they cannot be counted: an interval so small (5e-324),
    or a base so far, that the quotients overflow.
    """
    hi, lo = (z_range[1] - base) / interval, (z_range[0] - base) / interval
    if not (math.isfinite(hi) and math.isfinite(lo)):
        return math.inf
    return math.floor(hi) - math.ceil(lo) + 1


def check_contour_levels(z_range: list[float] | None, interval: float, base: float, where: str) -> None:
    """422 if ``interval`` from ``base`` gives more than :data:`MAX_CONTOUR_LEVELS` levels over ``z_range``."""
    if z_range is None:  # an empty surface: no levels
        return
    levels = contour_level_count(z_range, interval, base)
    if levels > MAX_CONTOUR_LEVELS:
        raise Problem(
            422,
            "too-many-levels",
            f"{where}: {interval} gives {levels} levels over z {z_range[0]:.6g} .. {z_range[1]:.6g}, "
            f"more than the limit of {MAX_CONTOUR_LEVELS}",
            title="Too many contour levels",
        )


def raster_grid(surface: Surface, resolution: float | None, crs: str | None, max_cells: int, where: str) -> GridSpec:
    """The DEM grid a request asks for; 422 over ``max_cells`` pixels (``BREAKLINE_MAX_RASTER_CELLS``).

    The grid is the surface's bounds in ``crs`` at ``resolution`` (snapped
    to it), or about 1000 pixels on the long side without one: the grid
    :meth:`Surface.to_geotiff` writes.
    """
    try:  # the raster stack (rasterio) is imported on the first DEM only
        from breakline import rasters
    except ImportError as exc:
        raise Problem(501, "not-available", f"DEM export needs {exc.name}, not installed on this server") from exc
    try:
        spec = rasters.grid_spec(rasters.surface_bounds(surface, crs), resolution, None, snap=resolution is not None)
    except InputError as exc:  # the grid cannot be made (a resolution far too fine): named by its parameter
        raise Problem(422, "invalid-input", f"{where}: {exc}", title="Invalid input") from None
    try:
        rasters.check_pixels(spec.shape, max_cells, "BREAKLINE_MAX_RASTER_CELLS")
    except InputError as exc:
        raise Problem(422, "too-many-pixels", f"{where}: {resolution} gives {exc}", title="Raster too large") from None
    return spec


def write_dem(
    surface: Surface,
    path: str | os.PathLike[str],
    resolution: float | None,
    crs: str | None,
    max_cells: int,
    where: str,
    progress: ProgressHook | None = None,
) -> GridSpec:
    """Write the DEM (a COG) to ``path`` after :func:`raster_grid` accepted it; the grid written."""
    raster_grid(surface, resolution, crs, max_cells, where)
    spec: GridSpec = surface.to_geotiff(path, resolution=resolution, crs=crs, progress=progress)
    return spec


# ---------------------------------------------------------------- building


def build_timed(obj: Any, options: dict[str, Any], metrics: Metrics | None) -> Surface:
    """:func:`builder.build_surface`, its time observed in ``metrics`` (``breakline_surface_build_seconds``)."""
    t0 = time.perf_counter()
    surface = builder.build_surface(obj, options)
    if metrics is not None:
        metrics.build.observe(time.perf_counter() - t0)
    return surface


def store_built(
    store: SurfaceStore,
    surface: Surface,
    body: bytes,
    obj: dict[str, Any],
    options: dict[str, Any],
    default_name: str | None = None,
) -> SurfaceRecord:
    """Store a surface built from ``body`` (parsed: ``obj``) with ``options``; its record.

    The record's name is the FeatureCollection's ``name`` member (else
    ``default_name``).
    """
    name = obj.get("name") if isinstance(obj.get("name"), str) else default_name
    meta = builder.summary(surface)
    return store.create(surface, body, {**meta, "name": name, "created": rfc3339_now(), "options": options})


def build_and_store(
    store: SurfaceStore, body: bytes, obj: Any, options: dict[str, Any], metrics: Metrics | None
) -> SurfaceRecord:
    """Build the surface of ``body`` (parsed: ``obj``) and store it; its record.

    The caller drops its ``obj`` and then calls
    :func:`builder.give_back_free_memory`: the store serves the surface from
    its file from now on.
    """
    surface = build_timed(obj, options, metrics)
    return store_built(store, surface, body, obj, options)
