"""``/ogcapi``: OGC API – Processes – Part 1: Core (OGC 18-062r2): landing page, conformance, processes, jobs.

Execution follows the ``Prefer`` header (RFC 7240): without
``respond-async`` a process runs synchronously (200, the results document
or the raw output as the request's ``response`` asks; a raw reference is
204 with a ``Link``); with it the execution is a job of the one queue
(``/v1/jobs``): the row is written before the 201 (``Location``, the
``statusInfo``, ``Preference-Applied: respond-async``), and it survives a
restart like every job. ``DELETE /ogcapi/jobs/{id}`` dismisses: a queued
job is cancelled, a running one is stopped at its next progress step and
waited for (up to :data:`DISMISS_WAIT` seconds); then the job and its
results are deleted (later requests: 404 ``no-such-job``). Exceptions are
RFC 7807 problems whose ``type`` is the standard's exception URI.
"""

from __future__ import annotations

import asyncio
import time
from typing import Annotated, Any, Literal

import orjson
from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool

from .. import operations
from ..deps import JobsDep, MetricsDep, SettingsDep, StoreDep
from ..errors import PROBLEM_JSON, Problem
from ..http import body_schema, check_json_type, parse_model, problems
from ..jobs.queue import FINISHED, JobQueue, JobRecord
from ..store import SurfaceStore
from .jobs import STATUS, OgcStatus, job_link, status_info
from .processes import PROCESSES, Context, Output, Process, process_of_job
from .schemas import CONFORMANCE, OGC_PATH, REL, ExecuteRequest, ogc_exception

router = APIRouter(prefix=OGC_PATH, tags=["ogcapi"])

#: seconds a dismiss waits for a running job to stop
DISMISS_WAIT = 20.0
_JSON = "application/json"


def _root(request: Request) -> str:
    return str(request.base_url).rstrip("/")


def _json(body: Any, status: int = 200, headers: dict[str, str] | None = None) -> Response:
    return Response(orjson.dumps(body), status_code=status, media_type=_JSON, headers=headers)


def _no_such_process(process_id: str) -> Problem:
    return Problem(404, ogc_exception("no-such-process"), f"no process with id {process_id!r}", "No such process")


def _no_such_job(job_id: str, why: str = "") -> Problem:
    return Problem(404, ogc_exception("no-such-job"), f"no job with id {job_id!r}{why}", "No such job")


def _process(process_id: str) -> Process:
    process = PROCESSES.get(process_id)
    if process is None:
        raise _no_such_process(process_id)
    return process


async def _job(jobs: JobQueue, job_id: str) -> JobRecord:
    """The job of an OGC process (``/v1`` jobs too: one queue), or 404 ``no-such-job``."""
    rec = await run_in_threadpool(jobs.get, job_id) if SurfaceStore.valid_id(job_id) else None
    if rec is None:
        raise _no_such_job(job_id)
    return rec


# ---------------------------------------------------------------- landing page, conformance


@router.get("", summary="OGC API landing page", responses=problems(401))
async def landing(request: Request) -> Response:
    root = _root(request)
    base = f"{root}{OGC_PATH}"
    links = [
        {"href": base, "rel": "self", "type": _JSON, "title": "this document"},
        {
            "href": f"{root}/openapi.json",
            "rel": "service-desc",
            "type": "application/vnd.oai.openapi+json;version=3.1",
            "title": "the API definition",
        },
        {"href": f"{root}/docs", "rel": "service-doc", "type": "text/html", "title": "the API documentation"},
        {"href": f"{base}/conformance", "rel": REL["conformance"], "type": _JSON, "title": "conformance"},
        {"href": f"{base}/processes", "rel": REL["processes"], "type": _JSON, "title": "processes"},
        {"href": f"{base}/jobs", "rel": REL["job-list"], "type": _JSON, "title": "jobs"},
    ]
    return _json(
        {
            "title": "Breakline OGC API – Processes",
            "description": "Terrain surfaces (exact constrained Delaunay TINs) as OGC API processes.",
            "links": links,
        }
    )


@router.get("/conformance", summary="The requirement classes implemented", responses=problems(401))
async def conformance() -> Response:
    return _json({"conformsTo": CONFORMANCE})


# ---------------------------------------------------------------- processes


@router.get("/processes", summary="The processes", responses=problems(401))
async def processes(request: Request) -> Response:
    root = _root(request)
    self_link = {"href": f"{root}{OGC_PATH}/processes", "rel": "self", "type": _JSON}
    return _json({"processes": [p.summary(root) for p in PROCESSES.values()], "links": [self_link]})


@router.get("/processes/{process_id}", summary="A process's description", responses=problems(401, 404))
async def process_description(process_id: str, request: Request) -> Response:
    return _json(_process(process_id).description_doc(_root(request)))


def _prefers_async(request: Request) -> bool:
    """Whether the ``Prefer`` header (RFC 7240) asks for ``respond-async``."""
    prefs = [p.split(";", 1)[0].strip().lower() for h in request.headers.getlist("prefer") for p in h.split(",")]
    return "respond-async" in prefs


def _selected(process: Process, req: ExecuteRequest) -> None:
    """400 if the request's ``outputs`` names an output the process does not have, or a mode it cannot send."""
    for output_id, wanted in (req.outputs or {}).items():
        if output_id != process.output_id:
            raise Problem(400, "invalid-input", f"outputs.{output_id}: process {process.id} has no such output")
        if wanted.transmissionMode not in (None, process.transmission):
            raise Problem(
                400,
                "invalid-input",
                f"outputs.{output_id}.transmissionMode: {process.id} sends {output_id} by {process.transmission}",
            )


def _results(process: Process, output: Output, response: str) -> Response:
    """A synchronous run's answer: the results document, or the raw output (a reference: 204 with ``Link``)."""
    if response == "document":
        body = b'{"' + process.output_id.encode() + b'":' + output.document_member() + b"}"
        return Response(body, media_type=_JSON)
    if output.href is not None:
        return Response(status_code=204, headers={"Link": f'<{output.href}>; rel="{process.output_id}"'})
    assert output.data is not None
    data = orjson.loads(output.data) if output.media_type == "text/plain" else None
    if isinstance(data, str):
        return Response(data.encode(), media_type="text/plain; charset=utf-8")
    return Response(output.data, media_type=output.media_type)


@router.post(
    "/processes/{process_id}/execution",
    summary="Execute a process",
    description=(
        "The body is the standard's execute request: `inputs` (by id, as the process description says), "
        "optional `outputs`, `response` (`raw`, the default, or `document`). Synchronous (200) unless the "
        "request sends `Prefer: respond-async`: then a job (201, `Location`, the job's statusInfo, "
        "`Preference-Applied`), one of the queue of `/v1/jobs`."
    ),
    responses={
        201: {"description": "the job (asynchronous execution)"},
        204: {"description": "raw response of an output sent by reference (`Link` header)"},
        **problems(400, 401, 404, 413, 415, 422, 429, 501),
    },
    openapi_extra={
        "requestBody": {"required": True, "content": {_JSON: {"schema": body_schema(ExecuteRequest)}}},
    },
)
async def execute(
    process_id: str,
    request: Request,
    store: StoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    metrics: MetricsDep,
) -> Response:
    process = _process(process_id)
    check_json_type(request)
    req = await run_in_threadpool(parse_model, ExecuteRequest, await request.body())
    inputs = await run_in_threadpool(process.parse, req.inputs)
    _selected(process, req)
    root = _root(request)
    if _prefers_async(request):
        sub = process.submission(inputs)
        if sub.surface is not None:  # 404 now, not in the job
            await run_in_threadpool(operations.stored_record, store, sub.surface)
        rec = await run_in_threadpool(jobs.submit, sub.job_type, sub.surface, sub.params, sub.inputs)
        headers = {"Location": job_link(root, rec.id), "Preference-Applied": "respond-async"}
        return _json(status_info(rec, root), 201, headers)
    output = await run_in_threadpool(process.run, Context(store, settings, metrics), inputs, root)
    return _results(process, output, req.response)


# ---------------------------------------------------------------- jobs


@router.get(
    "/jobs",
    summary="The jobs (job-list)",
    description="Every job of the queue (`/v1/jobs` too), newest first, filtered by `processID`, `status`, `type`.",
    responses=problems(401, 422),
)
async def job_list(
    request: Request,
    jobs: JobsDep,
    limit: Annotated[int, Query(ge=1, le=1000, description="at most this many, newest first")] = 100,
    process_ids: Annotated[list[str] | None, Query(alias="processID", description="only these processes")] = None,
    status: Annotated[list[OgcStatus] | None, Query(description="only jobs with these statuses")] = None,
    kind: Annotated[list[Literal["process"]] | None, Query(alias="type", description="only jobs of this type")] = None,
) -> Response:
    root = _root(request)
    types = None if process_ids is None else [PROCESSES[p].job_type for p in process_ids if p in PROCESSES]
    statuses = None if status is None else [s for s, o in STATUS.items() if o in status]
    recs, _ = await run_in_threadpool(jobs.list, limit, 0, statuses, types)
    self_link = {"href": f"{root}{OGC_PATH}/jobs", "rel": "self", "type": _JSON}
    return _json({"jobs": [status_info(r, root) for r in recs], "links": [self_link]})


@router.get("/jobs/{job_id}", summary="A job's status (statusInfo)", responses=problems(401, 404))
async def job_status(job_id: str, request: Request, jobs: JobsDep) -> Response:
    return _json(status_info(await _job(jobs, job_id), _root(request)))


@router.get("/jobs/{job_id}/results", summary="A job's results", responses=problems(401, 404, 410))
async def job_results(job_id: str, request: Request, jobs: JobsDep) -> Response:
    rec = await _job(jobs, job_id)
    if rec.status == "failed":  # the job's own exception, with its status
        error = rec.error or {"status": 500, "title": "Job failed", "detail": "the job failed"}
        return Response(orjson.dumps(error), status_code=int(error.get("status", 500)), media_type=PROBLEM_JSON)
    if rec.status == "cancelled" or rec.cancel_requested:
        raise _no_such_job(job_id, " with results: it was dismissed")
    if rec.status != "succeeded":
        raise Problem(
            404, ogc_exception("result-not-ready"), f"job {job_id} is {rec.status}: no result yet", "Result not ready"
        )
    process = process_of_job(rec)
    try:
        output = await run_in_threadpool(process.result, rec, jobs.files, _root(request))
    except FileNotFoundError:
        raise Problem(410, "result-gone", f"the result of job {job_id} is no longer stored", "Result gone") from None
    return _results(process, output, "document")


@router.delete("/jobs/{job_id}", summary="Dismiss a job", responses=problems(401, 404))
async def dismiss(job_id: str, request: Request, jobs: JobsDep) -> Response:
    rec = await _job(jobs, job_id)
    if rec.status not in FINISHED:
        await run_in_threadpool(jobs.cancel, job_id)
        deadline = time.monotonic() + DISMISS_WAIT
        while rec.status not in FINISHED and time.monotonic() < deadline:
            await asyncio.sleep(0.05)
            now: JobRecord | None = await run_in_threadpool(jobs.get, job_id)
            if now is None:  # dismissed by another request meanwhile
                raise _no_such_job(job_id)
            rec = now
    info = {**status_info(rec, _root(request)), "status": "dismissed", "message": "dismissed"}
    if rec.status in FINISHED:
        await run_in_threadpool(jobs.delete, job_id)
    return _json(info)
