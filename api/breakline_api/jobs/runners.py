"""What each job type does: ``contours``, ``dem`` and ``build`` runners over the store.

``contours``
    ``Surface.contours(**params)`` of a stored surface; the result (GeoJSON)
    is stored as ``jobs/<id>.geojson`` and returned by value. Its size is
    estimated before tracing and bounded by ``BREAKLINE_MAX_JOB_RESULT_BYTES``
    (the job fails with a 413 problem), a larger bound than the
    ``BREAKLINE_MAX_RESPONSE_BYTES`` of ``GET .../contours``.
``dem``
    ``Surface.to_geotiff(..., progress=hook)`` of a stored surface; the COG
    is stored as ``jobs/<id>.tif`` and returned by reference.
``echo``, ``elevations``
    the OGC API processes of the same names (``/ogcapi``): the message back
    after ``pause`` seconds (in steps, so a dismiss stops it), the surface's
    z at ``points``; the result is stored in the row.
``build``
    ``Surface.from_geojson`` of a FeatureCollection (kept as
    ``jobs/<id>.input.json`` until the job ends); the result is a new stored
    surface.

A runner is blocking (it runs in a worker thread) and returns the result
dict stored in the job's row (file names relative to ``jobs/``, ids).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import orjson

from breakline import Surface
from breakline.contours import contour_levels

from .. import builder, operations
from ..errors import Problem
from ..http import parse_json
from ..metrics import Metrics
from ..settings import Settings
from ..store import SurfaceStore
from .progress import ProgressHook
from .queue import JobFiles, JobRecord

__all__ = ["CONTOUR_BATCHES", "JobRunners", "contours_in_batches"]

#: contour jobs trace their levels in about this many batches (one progress step each)
CONTOUR_BATCHES = 20
#: seconds between two progress steps of an ``echo`` job's pause (how soon a dismiss stops it)
ECHO_STEP = 0.05


def contours_in_batches(surface: Surface, params: dict[str, Any], hook: ProgressHook) -> dict[str, Any]:
    """``surface.contours(**params)``, traced a batch of levels at a time with a progress step per batch.

    Only for exact (``tin``) line contours over an interval: levels are
    traced independently there and the index flag depends on the level's
    value only, so the features, concatenated in level order, are those of
    one call. Everything else is one call.
    """
    batchable = params.get("method", "tin") == "tin" and not params.get("filled") and params.get("levels") is None
    levels = np.empty(0)
    if batchable and surface.triangles.shape[0]:
        z = surface.tin.z[surface.triangles]
        interval, base = float(params["interval"]), float(params.get("base", 0.0))
        levels = contour_levels(float(z.min()), float(z.max()), interval, base)
    if levels.size <= 1:  # not batchable, or nothing to divide
        fc = surface.contours(**params)
        hook("contours", 1, 1)
        return fc
    size = -(-levels.size // CONTOUR_BATCHES)
    batches = [levels[i : i + size] for i in range(0, levels.size, size)]
    first: dict[str, Any] | None = None
    features: list[Any] = []
    for k, batch in enumerate(batches):
        part = surface.contours(**{**params, "levels": batch.tolist()})
        features += part["features"]
        first = first if first is not None else part
        hook("contours", k + 1, len(batches))
    assert first is not None
    return {**first, "features": features}


def _dumps(obj: Any) -> bytes:
    return orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)


class JobRunners:
    """The runners of the job types, over ``store`` (limits from ``settings``; build times into ``metrics``)."""

    def __init__(self, store: SurfaceStore, files: JobFiles, settings: Settings, metrics: Metrics) -> None:
        self.store = store
        self.files = files
        self.settings = settings
        self.metrics = metrics

    def run(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]:
        """Do ``job``'s work; its result. Raises :class:`Problem` (the job fails with it) or ``Cancelled``."""
        runners = {
            "contours": self.contours,
            "dem": self.dem,
            "build": self.build,
            "echo": self.echo,
            "elevations": self.elevations,
        }
        runner = runners[job.type]
        return runner(job, hook)

    def discard(self, result: dict[str, Any]) -> None:
        """Remove what a run stored (a job cancelled too late to be interrupted): its file, its surface."""
        if "file" in result:
            self.files.path(result["file"]).unlink(missing_ok=True)
        if "surface" in result:
            self.store.delete(result["surface"])

    def contours(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]:
        hook("load", 0, 1)
        surface = operations.stored_surface(self.store, job.surface)
        hook("load", 1, 1)
        max_bytes = self.settings.max_job_result_bytes
        operations.check_contour_answer(
            surface, job.params, max_bytes, "BREAKLINE_MAX_JOB_RESULT_BYTES", "params.interval"
        )
        try:
            fc = contours_in_batches(surface, job.params, hook)
        except ImportError as exc:
            raise Problem(501, "not-available", f"a package is not installed on this server ({exc.name})") from exc
        hook("write", 0, 1)  # the last point a cancel stops the job (after it, the result is discarded)
        name = self.files.write(f"{job.id}.geojson", _dumps(fc))
        return {"file": name, "features": len(fc.get("features", []))}

    def dem(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]:
        surface = operations.stored_surface(self.store, job.surface)
        name = f"{job.id}.tif"
        spec = operations.write_dem(
            surface,
            self.files.path(name),
            job.params.get("resolution"),
            job.params.get("crs"),
            self.settings.max_raster_cells,
            "params.resolution",
            progress=hook,
        )
        h, w = spec.shape
        return {"file": name, "width": int(w), "height": int(h), "transform": list(spec.transform)[:6]}

    def echo(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]:
        steps = max(1, math.ceil(float(job.params.get("pause", 0.0)) / ECHO_STEP))
        for k in range(steps):
            hook("echo", k, steps)  # raises Cancelled once the job is dismissed
            time.sleep(float(job.params.get("pause", 0.0)) / steps)
        hook("echo", steps, steps)
        return {"message": job.params["message"]}

    def elevations(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]:
        assert job.surface is not None
        xy = np.asarray(job.params["points"], dtype=np.float64).reshape(-1, 2)
        limit = self.settings.max_elevation_points
        z = operations.point_elevations(
            self.store, job.surface, xy, job.params.get("crs"), job.params["method"], limit, "inputs.points"
        )
        hook("elevations", 1, 1)
        return {"z": [None if not np.isfinite(v) else float(v) for v in z]}

    def build(self, job: JobRecord, hook: ProgressHook) -> dict[str, Any]:
        src = self.files.input(job.id)
        if not src.exists():
            raise Problem(500, "job-input-missing", "the job's input file is missing", title="Job input missing")
        hook("parse", 0, 1)
        body = src.read_bytes()
        options = dict(job.params.get("options", {}))
        obj = builder.check_geojson_object(parse_json(body))
        operations.check_surface_points(obj, self.settings.max_surface_points, "params.geojson")
        hook("parse", 1, 1)
        surface = operations.build_timed(obj, options, self.metrics)  # not interruptible
        hook("triangulate", 1, 1)  # raises Cancelled if cancelled meanwhile: nothing is stored
        hook("store", 0, 1)  # after this a cancel discards the stored surface
        rec = operations.store_built(self.store, surface, body, obj, options)
        del obj, surface  # the store serves the surface from its file now
        builder.give_back_free_memory()
        return {"surface": rec.id}
