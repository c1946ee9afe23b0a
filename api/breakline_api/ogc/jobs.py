"""Jobs of the queue as the standard shows them: ``statusInfo`` (``statusInfo.yaml``) and the job list."""

from __future__ import annotations

from typing import Any, Literal

from ..jobs.queue import JobRecord
from .processes import process_of_job
from .schemas import OGC_PATH, REL

__all__ = ["STATUS", "OgcStatus", "job_link", "status_info"]

OgcStatus = Literal["accepted", "running", "successful", "failed", "dismissed"]

#: the queue's job status -> the standard's ``status`` (``statusCode.yaml``)
STATUS = {
    "queued": "accepted",
    "running": "running",
    "succeeded": "successful",
    "failed": "failed",
    "cancelled": "dismissed",
}


def job_link(root: str, job_id: str) -> str:
    return f"{root}{OGC_PATH}/jobs/{job_id}"


def ogc_status(rec: JobRecord) -> str:
    """The standard's status; a job asked to stop is ``dismissed`` already (it will give no result)."""
    if rec.cancel_requested and rec.status in ("queued", "running"):
        return "dismissed"
    return STATUS[rec.status]


def status_info(rec: JobRecord, root: str) -> dict[str, Any]:
    """The job's ``statusInfo``: ``jobID``, ``status``, ``type: process`` and the optional members."""
    status = ogc_status(rec)
    href = job_link(root, rec.id)
    links = [{"href": href, "rel": "self", "type": "application/json", "title": "job status"}]
    if status == "successful":
        links.append({"href": f"{href}/results", "rel": REL["results"], "type": "application/json"})
    info: dict[str, Any] = {
        "jobID": rec.id,
        "processID": process_of_job(rec).id,
        "type": "process",
        "status": status,
        "message": rec.stage or status,
        "created": rec.created,
        "progress": round(rec.progress * 100),
        "links": links,
    }
    for member, value in (("started", rec.started), ("finished", rec.finished)):
        if value is not None:
            info[member] = value
    info["updated"] = rec.finished or rec.started or rec.created
    if rec.error is not None:
        info["message"] = str(rec.error.get("detail", "failed"))
    return info
