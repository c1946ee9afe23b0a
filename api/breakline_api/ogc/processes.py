"""The processes ``/ogcapi`` offers: their descriptions, their inputs, their synchronous runs and their job results.

Each process is the OGC face of work the API does already: its inputs are
validated by the models of ``/v1`` (plus the surface id), its limits and
lookups are those of :mod:`breakline_api.operations`, and run
asynchronously it is a job of the one queue (``/v1/jobs``), of the job
type :attr:`Process.job_type`. Every process has one output, so a ``raw``
response is that output alone.
"""

from __future__ import annotations

import time
import urllib.parse
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import orjson
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .. import operations
from ..errors import Problem
from ..http import COG, body_schema
from ..jobs.queue import JobFiles, JobRecord
from ..metrics import Metrics
from ..presenters import job_url, surface_url
from ..schemas import BuildParams, ContoursParams, DemParams, ElevationsRequest
from ..settings import Settings
from ..store import SurfaceStore

__all__ = ["PROCESSES", "Context", "Output", "Process", "Submission", "process_of_job"]

#: the longest pause (seconds) ``echo`` takes: the conformance suite's hook for a job that is still running
MAX_ECHO_PAUSE = 30.0


@dataclass(frozen=True)
class Context:
    """What a synchronous run works with."""

    store: SurfaceStore
    settings: Settings
    metrics: Metrics


@dataclass(frozen=True)
class Output:
    """One output: its JSON (``data``) by value, or a reference (``href``) to where it is served."""

    media_type: str
    data: bytes | None = None
    href: str | None = None

    def document_member(self) -> bytes:
        """The output as a member value of a results document (a reference is ``{href, type}``)."""
        if self.href is not None:
            return orjson.dumps({"href": self.href, "type": self.media_type})
        assert self.data is not None
        return self.data


@dataclass(frozen=True)
class Submission:
    """A validated execute request as a job: its type, surface, params and input file."""

    job_type: str
    surface: str | None
    params: dict[str, Any]
    inputs: bytes | None = None


# ---------------------------------------------------------------- inputs


class EchoInputs(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    message: str = Field(description="the text to send back")
    pause: float = Field(
        default=0.0, ge=0, le=MAX_ECHO_PAUSE, description="seconds to wait before answering (a job that runs)"
    )


class _OnSurface(BaseModel):
    surface: str = Field(description="the stored surface's id (`GET /v1/surfaces`)")


class ElevationsInputs(ElevationsRequest, _OnSurface):
    pass


class ContoursInputs(ContoursParams, _OnSurface):
    pass


class DemInputs(DemParams, _OnSurface):
    pass


def _validated(model: type[BaseModel], inputs: dict[str, Any]) -> Any:
    """``inputs`` as ``model``; 400 naming every failing input (``inputs.<id>``)."""
    try:
        return model.model_validate(inputs)
    except ValidationError as exc:
        errs = exc.errors(include_url=False, include_input=False)
        detail = "; ".join(f"inputs.{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in errs[:20])
        raise Problem(400, "invalid-input", detail, title="Invalid input") from None


def _input_descriptions(model: type[BaseModel]) -> dict[str, Any]:
    """The process description's ``inputs``: each field of ``model`` with its JSON Schema and occurrences."""
    schema = body_schema(model)
    required = set(schema.get("required", []))
    out: dict[str, Any] = {}
    for name, prop in schema.get("properties", {}).items():
        prop = dict(prop)
        title = prop.pop("title", name)
        description = prop.pop("description", "")
        out[name] = {
            "title": title,
            "description": description,
            "schema": prop,
            "minOccurs": 1 if name in required else 0,
            "maxOccurs": 1,
        }
    return out


# ---------------------------------------------------------------- the processes


@dataclass(frozen=True)
class Process:
    """One process: its description, how its inputs become a job, its synchronous run, its job's result."""

    id: str
    title: str
    description: str
    inputs_model: type[BaseModel]
    output_id: str
    output_schema: dict[str, Any]
    output_media_type: str
    transmission: str  # "value" or "reference"
    job_type: str
    submission: Callable[[Any], Submission]
    run: Callable[[Context, Any, str], Output]
    result: Callable[[JobRecord, JobFiles, str], Output]
    version: str = "1.0.0"

    def parse(self, inputs: dict[str, Any]) -> Any:
        return _validated(self.inputs_model, inputs)

    def summary(self, root: str) -> dict[str, Any]:
        """The process summary of ``GET /ogcapi/processes`` (``processSummary.yaml``)."""
        href = f"{root}/ogcapi/processes/{self.id}"
        return {
            "id": self.id,
            "title": self.title,
            "description": self.description,
            "version": self.version,
            "jobControlOptions": ["sync-execute", "async-execute", "dismiss"],
            "outputTransmission": [self.transmission],
            "links": [
                {"href": href, "rel": "self", "type": "application/json", "title": "process description"},
                {
                    "href": href,
                    "rel": "http://www.opengis.net/def/rel/ogc/1.0/process-desc",
                    "type": "application/json",
                },
                {
                    "href": f"{href}/execution",
                    "rel": "http://www.opengis.net/def/rel/ogc/1.0/execute",
                    "type": "application/json",
                },
            ],
        }

    def description_doc(self, root: str) -> dict[str, Any]:
        """The process description of ``GET /ogcapi/processes/{id}`` (``process.yaml``)."""
        return {
            **self.summary(root),
            "inputs": _input_descriptions(self.inputs_model),
            "outputs": {
                self.output_id: {
                    "title": self.output_id,
                    "schema": {**self.output_schema, "contentMediaType": self.output_media_type},
                }
            },
        }


def _json(value: Any, media_type: str = "application/json") -> Output:
    return Output(media_type, orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY))


# echo


def _echo_submission(p: EchoInputs) -> Submission:
    return Submission("echo", None, {"message": p.message, "pause": p.pause})


def _echo_run(ctx: Context, p: EchoInputs, root: str) -> Output:
    time.sleep(p.pause)
    return _json(p.message, "text/plain")


def _echo_result(rec: JobRecord, files: JobFiles, root: str) -> Output:
    assert rec.result is not None
    return _json(rec.result["message"], "text/plain")


# elevations


def _elevations_submission(p: ElevationsInputs) -> Submission:
    return Submission("elevations", p.surface, {"points": p.points, "crs": p.crs, "method": p.method})


def _elevations_run(ctx: Context, p: ElevationsInputs, root: str) -> Output:
    xy = np.asarray(p.points, dtype=np.float64).reshape(-1, 2)
    z = operations.point_elevations(
        ctx.store, p.surface, xy, p.crs, p.method, ctx.settings.max_elevation_points, "inputs.points"
    )
    return _json(z)


def _elevations_result(rec: JobRecord, files: JobFiles, root: str) -> Output:
    assert rec.result is not None
    return _json(rec.result["z"])


# contours


def _contours_params(p: ContoursInputs) -> dict[str, Any]:
    return p.model_dump(mode="json", exclude={"surface"})


def _contours_submission(p: ContoursInputs) -> Submission:
    return Submission("contours", p.surface, _contours_params(p))


def _contours_run(ctx: Context, p: ContoursInputs, root: str) -> Output:
    rec = operations.stored_record(ctx.store, p.surface)
    operations.check_contour_levels(rec.z_range, p.interval, p.base, "inputs.interval")
    surface = operations.stored_surface(ctx.store, p.surface)
    params = _contours_params(p)
    limit = ctx.settings.max_response_bytes
    operations.check_contour_answer(surface, params, limit, "BREAKLINE_MAX_RESPONSE_BYTES", "inputs.interval")
    return _json(surface.contours(**params), "application/geo+json")


def _contours_result(rec: JobRecord, files: JobFiles, root: str) -> Output:
    assert rec.result is not None
    return Output("application/geo+json", files.path(rec.result["file"]).read_bytes())


# dem


def _dem_submission(p: DemInputs) -> Submission:
    return Submission("dem", p.surface, p.model_dump(mode="json", exclude={"surface"}))


def _dem_run(ctx: Context, p: DemInputs, root: str) -> Output:
    """A reference to the DEM product (``GET /v1/surfaces/{id}/dem``: built on its first request, then cached)."""
    surface = operations.stored_surface(ctx.store, p.surface)
    operations.raster_grid(surface, p.resolution, p.crs, ctx.settings.max_raster_cells, "inputs.resolution")
    query = urllib.parse.urlencode({k: v for k, v in (("resolution", p.resolution), ("crs", p.crs)) if v is not None})
    return Output(COG, href=f"{root}{surface_url(p.surface)}/dem" + (f"?{query}" if query else ""))


def _dem_result(rec: JobRecord, files: JobFiles, root: str) -> Output:
    return Output(COG, href=f"{root}{job_url(rec.id)}/result/file")


# build-surface


def _build_submission(p: BuildParams) -> Submission:
    return Submission("build", None, {"options": p.options.model_dump(mode="json")}, orjson.dumps(p.geojson))


def _surface_output(surface_id: str, root: str) -> Output:
    link = {"href": f"{root}{surface_url(surface_id)}", "rel": "related", "type": "application/json"}
    return _json({"id": surface_id, "links": [link]})


def _build_run(ctx: Context, p: BuildParams, root: str) -> Output:
    body = orjson.dumps(p.geojson)
    operations.check_surface_points(p.geojson, ctx.settings.max_surface_points, "inputs.geojson")
    rec = operations.build_and_store(ctx.store, body, p.geojson, p.options.model_dump(mode="json"), ctx.metrics)
    return _surface_output(rec.id, root)


def _build_result(rec: JobRecord, files: JobFiles, root: str) -> Output:
    assert rec.result is not None
    return _surface_output(rec.result["surface"], root)


_SURFACE_SCHEMA = {
    "type": "object",
    "required": ["id", "links"],
    "properties": {"id": {"type": "string"}, "links": {"type": "array", "items": {"type": "object"}}},
}

PROCESSES: dict[str, Process] = {
    p.id: p
    for p in (
        Process(
            "echo",
            "Echo",
            "Sends its `message` back (after `pause` seconds): the process the conformance tests run.",
            EchoInputs,
            "message",
            {"type": "string"},
            "text/plain",
            "value",
            "echo",
            _echo_submission,
            _echo_run,
            _echo_result,
        ),
        Process(
            "elevations",
            "Elevations",
            "z of a stored surface at [x, y] points (in `crs`, default the surface's); null outside it.",
            ElevationsInputs,
            "z",
            {"type": "array", "items": {"type": ["number", "null"]}},
            "application/json",
            "value",
            "elevations",
            _elevations_submission,
            _elevations_run,
            _elevations_result,
        ),
        Process(
            "contours",
            "Contours",
            "Contour lines of a stored surface every `interval` from `base` (a GeoJSON FeatureCollection).",
            ContoursInputs,
            "contours",
            {"type": "object", "required": ["type", "features"]},
            "application/geo+json",
            "value",
            "contours",
            _contours_submission,
            _contours_run,
            _contours_result,
        ),
        Process(
            "dem",
            "DEM",
            "A Cloud-Optimized GeoTIFF of a stored surface at `resolution`, by reference.",
            DemInputs,
            "dem",
            {"type": "string", "contentEncoding": "binary"},
            COG,
            "reference",
            "dem",
            _dem_submission,
            _dem_run,
            _dem_result,
        ),
        Process(
            "build-surface",
            "Build a surface",
            "Builds and stores a surface from a GeoJSON FeatureCollection (by value); the new surface's id and link.",
            BuildParams,
            "surface",
            _SURFACE_SCHEMA,
            "application/json",
            "value",
            "build",
            _build_submission,
            _build_run,
            _build_result,
        ),
    )
}

_BY_JOB_TYPE = {p.job_type: p for p in PROCESSES.values()}


def process_of_job(rec: JobRecord) -> Process:
    """The process a job of the queue is a run of (``/v1/jobs`` jobs included)."""
    return _BY_JOB_TYPE[rec.type]
