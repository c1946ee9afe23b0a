"""The OGC API – Processes vocabulary: conformance URIs, link relations, exception types, the execute request."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "CONFORMANCE",
    "EXCEPTIONS",
    "OGC_PATH",
    "REL",
    "ExecuteRequest",
    "OutputRequest",
    "ogc_exception",
]

#: the prefix of every OGC API route
OGC_PATH = "/ogcapi"

_CONF = "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/"
#: the requirement classes this server implements (OGC 18-062r2, Annex A). Not ``oas30``: the
#: service description FastAPI writes is OpenAPI 3.1, which that class does not cover.
CONFORMANCE = [_CONF + c for c in ("core", "ogc-process-description", "json", "job-list", "dismiss")]

_REL = "http://www.opengis.net/def/rel/ogc/1.0/"
#: the OGC link relations of the landing page, process lists and jobs
REL = {name: _REL + name for name in ("conformance", "processes", "process-desc", "execute", "job-list", "results")}

#: the exception types of the standard (section 7.13.3), by short name
EXCEPTIONS = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"


def ogc_exception(name: str) -> str:
    """The problem ``type`` URI of the standard's exception ``name`` (``no-such-process``, ``no-such-job``, ...)."""
    return EXCEPTIONS + name


class OutputRequest(BaseModel):
    """One member of the execute request's ``outputs``."""

    model_config = ConfigDict(extra="allow")
    transmissionMode: Literal["value", "reference"] | None = None
    format: dict[str, Any] | None = None


class ExecuteRequest(BaseModel):
    """The body of ``POST /ogcapi/processes/{id}/execution`` (``execute.yaml`` of the standard)."""

    model_config = ConfigDict(extra="allow")
    inputs: dict[str, Any] = Field(default_factory=dict, description="the process's inputs by id")
    outputs: dict[str, OutputRequest] | None = Field(default=None, description="the outputs wanted (default all)")
    response: Literal["raw", "document"] = Field(default="raw", description="results as a document or raw")
