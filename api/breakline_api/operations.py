"""The work a request becomes, for the routes and the job runners alike: lookups, limits, build-and-store, DEMs.

Each rule the API adds to :mod:`breakline` is written here once: which
stored surface an id names (404), how many points, contour levels and DEM
pixels one request may ask for, how a built surface is stored. Everything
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

from breakline import Surface
from breakline.errors import InputError

from . import builder
from .db import rfc3339_now
from .errors import Problem
from .metrics import Metrics
from .store import SurfaceRecord, SurfaceStore

if TYPE_CHECKING:
    from breakline.progress import ProgressHook
    from breakline.rasters import GridSpec

__all__ = [
    "MAX_CONTOUR_LEVELS",
    "build_and_store",
    "build_timed",
    "check_contour_levels",
    "check_point_limit",
    "check_surface_points",
    "contour_level_count",
    "raster_grid",
    "store_built",
    "stored_record",
    "stored_surface",
    "surface_not_found",
    "write_dem",
]

#: most contour levels one request traces
MAX_CONTOUR_LEVELS = 2000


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
    surface = store.load(surface_id) if surface_id else None
    if surface is None:
        raise surface_not_found(surface_id)
    return surface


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
