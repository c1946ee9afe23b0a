"""Public views of stored surfaces and jobs: the response bodies and URLs built from their records."""

from __future__ import annotations

from fastapi import Response

from .jobs.queue import JobRecord
from .schemas import JobPublic, SurfaceCounts, SurfacePublic
from .store import SurfaceRecord

__all__ = ["JOBS_PATH", "SURFACES_PATH", "job_accepted", "job_public", "job_url", "surface_public", "surface_url"]

#: the collections' paths (the routers' prefixes)
SURFACES_PATH = "/v1/surfaces"
JOBS_PATH = "/v1/jobs"


def surface_url(surface_id: str) -> str:
    return f"{SURFACES_PATH}/{surface_id}"


def job_url(job_id: str) -> str:
    return f"{JOBS_PATH}/{job_id}"


def surface_public(rec: SurfaceRecord, damaged: str | None = None) -> SurfacePublic:
    """A surface's metadata as the API shows it (``damaged``: :meth:`SurfaceStore.damage`)."""
    return SurfacePublic(
        id=rec.id,
        name=rec.name,
        created=rec.created,
        crs=rec.crs,
        counts=SurfaceCounts(vertices=rec.vertices, triangles=rec.triangles, constrained_edges=rec.constrained_edges),
        bbox=rec.bbox,
        z_range=rec.z_range,
        warnings=rec.warnings,
        options=rec.options,
        damaged=damaged,
    )


def job_public(rec: JobRecord) -> JobPublic:
    """A job's state as the API shows it (``result``: the result's URL once it succeeded)."""
    return JobPublic.model_validate(
        {
            "id": rec.id,
            "type": rec.type,
            "surface": rec.surface,
            "params": rec.params,
            "status": rec.status,
            "progress": rec.progress,
            "stage": rec.stage,
            "created": rec.created,
            "started": rec.started,
            "finished": rec.finished,
            "cancel_requested": rec.cancel_requested,
            "error": rec.error,
            "result": f"{job_url(rec.id)}/result" if rec.status == "succeeded" else None,
        }
    )


def job_accepted(rec: JobRecord) -> Response:
    """202 with the job and its ``Location``."""
    return Response(
        job_public(rec).model_dump_json(),
        status_code=202,
        media_type="application/json",
        headers={"Location": job_url(rec.id)},
    )
