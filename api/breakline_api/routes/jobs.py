"""``/v1/jobs``: contours, DEMs and surface builds in the background (see :mod:`breakline_api.jobs`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import orjson
from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError
from starlette.responses import FileResponse

from .. import operations
from ..db import MAX_INTEGER
from ..deps import JobsDep, StoreDep
from ..errors import Problem
from ..http import COG, body_schema, check_json_type, parse_model, problems
from ..jobs.queue import FINISHED, JobQueue, JobRecord
from ..presenters import JOBS_PATH, job_accepted, job_public, job_url, surface_public, surface_url
from ..schemas import BuildParams, ContoursParams, DemParams, JobPublic, JobRequest, JobsPublic
from ..store import SurfaceStore

router = APIRouter(prefix=JOBS_PATH, tags=["jobs"])

#: the params model of each job type
_PARAMS: dict[str, type[BaseModel]] = {"contours": ContoursParams, "dem": DemParams, "build": BuildParams}


def _not_found(job_id: str) -> Problem:
    return Problem(404, "job-not-found", f"no job with id {job_id!r}", title="Job not found")


async def _job_or_404(jobs: JobQueue, job_id: str) -> JobRecord:
    rec = await run_in_threadpool(jobs.get, job_id) if SurfaceStore.valid_id(job_id) else None
    if rec is None:
        raise _not_found(job_id)
    return rec


def _prepare(req: JobRequest, store: SurfaceStore) -> tuple[dict[str, Any], bytes | None]:
    """Validated params (what the row stores) and the input file (build); blocking."""
    try:
        p = _PARAMS[req.type].model_validate(req.params)
    except ValidationError as exc:
        errs = exc.errors(include_url=False, include_input=False)
        raise RequestValidationError([{**e, "loc": ("body", "params", *e["loc"])} for e in errs]) from None
    if isinstance(p, BuildParams):
        if req.surface is not None:
            raise Problem(422, "invalid-input", "body.surface: a build job takes no surface", title="Invalid input")
        return {"options": p.options.model_dump(mode="json")}, orjson.dumps(p.geojson)
    if req.surface is None:
        raise Problem(422, "invalid-input", f"body.surface: a {req.type} job needs a surface id", title="Invalid input")
    rec = operations.stored_record(store, req.surface)
    if isinstance(p, ContoursParams):
        operations.check_contour_levels(rec.z_range, p.interval, p.base, "params.interval")
    return p.model_dump(mode="json"), None


@router.post(
    "",
    status_code=202,
    response_model=JobPublic,
    summary="Start a job (contours, dem, build)",
    description=(
        "Queues a job and returns it (202, `Location: /v1/jobs/{id}`); the job is stored before the "
        "response is sent. `contours`: `params` as the contours query (`interval`, `base`, ...); `dem`: "
        "`resolution`, `crs`; `build`: `geojson` (a FeatureCollection) and `options` (the build options "
        "of `POST /v1/surfaces`). 429 when `BREAKLINE_MAX_QUEUED_JOBS` jobs are waiting."
    ),
    responses={
        202: {"headers": {"Location": {"description": "the job's URL", "schema": {"type": "string"}}}},
        **problems(400, 401, 404, 413, 415, 422, 429),
    },
    openapi_extra={
        "requestBody": {"required": True, "content": {"application/json": {"schema": body_schema(JobRequest)}}}
    },
)
async def create_job(request: Request, store: StoreDep, jobs: JobsDep) -> Response:
    check_json_type(request)
    body = await request.body()
    req = await run_in_threadpool(parse_model, JobRequest, body)
    params, inputs = await run_in_threadpool(_prepare, req, store)
    rec = await run_in_threadpool(jobs.submit, req.type, req.surface, params, inputs)
    return job_accepted(rec)


@router.get(
    "",
    response_model=JobsPublic,
    summary="List jobs",
    description="Jobs newest first (by `created`), optionally only those with `status`; `count` is their total.",
    responses=problems(401, 422),
)
async def list_jobs(
    jobs: JobsDep,
    limit: Annotated[int, Query(ge=1, le=1000, description="at most this many")] = 100,
    offset: Annotated[int, Query(ge=0, le=MAX_INTEGER, description="skip this many (newest first)")] = 0,
    status: Annotated[
        Literal["queued", "running", "succeeded", "failed", "cancelled"] | None,
        Query(description="only jobs with this status"),
    ] = None,
) -> JobsPublic:
    recs, total = await run_in_threadpool(jobs.list, limit, offset, status)
    return JobsPublic(data=[job_public(r) for r in recs], count=total)


@router.get("/{job_id}", response_model=JobPublic, summary="A job's state", responses=problems(401, 404))
async def get_job(job_id: str, jobs: JobsDep) -> JobPublic:
    return job_public(await _job_or_404(jobs, job_id))


@router.delete(
    "/{job_id}",
    response_model=JobPublic,
    summary="Cancel a job",
    description=(
        "A queued job is cancelled at once (200). A running job is asked to stop (202, "
        "`cancel_requested: true`): a DEM stops between raster windows; contours and builds cannot be "
        "interrupted, they run to the end and their result is discarded. The job ends `cancelled`. "
        "409 if the job has finished already."
    ),
    responses={202: {"model": JobPublic}, **problems(401, 404, 409)},
)
async def cancel_job(job_id: str, jobs: JobsDep) -> Response:
    rec = await _job_or_404(jobs, job_id)
    if rec.status in FINISHED:
        raise Problem(409, "job-finished", f"job {job_id} has finished ({rec.status})", title="Job finished")
    now = await run_in_threadpool(jobs.cancel, job_id)
    assert now is not None
    status = 202 if now.status == "running" else 200
    return Response(job_public(now).model_dump_json(), status_code=status, media_type="application/json")


def _result_file(jobs: JobQueue, rec: JobRecord) -> Path:
    assert rec.result is not None
    path = jobs.files.path(rec.result["file"])
    if not path.exists():
        raise Problem(410, "result-gone", f"the result of job {rec.id} is no longer stored", title="Result gone")
    return path


async def _succeeded(jobs: JobQueue, job_id: str) -> JobRecord:
    rec = await _job_or_404(jobs, job_id)
    if rec.status != "succeeded":
        detail = f"job {job_id} is {rec.status}"
        if rec.error:
            detail += f": {rec.error.get('detail', '')}"
        raise Problem(409, "job-not-succeeded", detail, title="No result", extra={"job_status": rec.status})
    return rec


@router.get(
    "/{job_id}/result",
    summary="The result of a succeeded job",
    description=(
        "`contours`: the GeoJSON FeatureCollection (by value). `dem`: a reference "
        '`{"href": "/v1/jobs/{id}/result/file", ...}` to the stored COG. `build`: the new surface\'s '
        "metadata, `Location: /v1/surfaces/{id}`. 409 while the job is not `succeeded`."
    ),
    response_class=Response,
    responses={200: {"content": {"application/geo+json": {}, "application/json": {}}}, **problems(401, 404, 409, 410)},
)
async def job_result(job_id: str, jobs: JobsDep, store: StoreDep) -> Response:
    rec = await _succeeded(jobs, job_id)
    assert rec.result is not None
    if rec.type == "contours":
        path = _result_file(jobs, rec)
        return Response(await run_in_threadpool(path.read_bytes), media_type="application/geo+json")
    if rec.type == "dem":
        _result_file(jobs, rec)
        ref = {
            "href": f"{job_url(job_id)}/result/file",
            "media_type": COG,
            **{k: v for k, v in rec.result.items() if k != "file"},
        }
        return Response(orjson.dumps(ref), media_type="application/json")
    if rec.type != "build":  # echo, elevations (jobs of /ogcapi): the result is in the row
        return Response(orjson.dumps(rec.result), media_type="application/json")
    sid = rec.result["surface"]
    srec = await run_in_threadpool(store.get, sid)
    if srec is None:
        raise Problem(410, "result-gone", f"surface {sid} built by job {job_id} was deleted", title="Result gone")
    body = surface_public(srec)
    return Response(body.model_dump_json(), media_type="application/json", headers={"Location": surface_url(sid)})


@router.get(
    "/{job_id}/result/file",
    summary="The COG of a succeeded dem job",
    response_class=Response,
    responses={200: {"content": {COG: {}}}, **problems(401, 404, 409, 410)},
)
async def job_result_file(job_id: str, jobs: JobsDep) -> Response:
    rec = await _succeeded(jobs, job_id)
    if rec.type != "dem":
        raise Problem(404, "not-found", f"job {job_id} ({rec.type}) has no result file; see its result")
    return FileResponse(_result_file(jobs, rec), media_type=COG, filename=f"{rec.surface}-{job_id}.tif")
