"""Every error as ``application/problem+json`` (RFC 9457).

Routes raise :class:`Problem` (or a subclass). The handlers installed by
:func:`install` map the rest: the library's bad-input errors
(:class:`breakline.errors.BreaklineError`) to 422, request validation
errors (FastAPI's and pydantic's) to 422 naming every failing location,
Starlette/FastAPI HTTP errors to their status; anything else is a bug or a
server fault, not the client's: a 500 problem that does not leak internals,
whose ``request_id`` member (and ``X-Request-ID`` header) names the log
line with the traceback; except a data dir that refuses a write (read-only,
full): a 503 ``storage-unavailable`` problem, with ``Retry-After``.

Body members: ``type`` (a URN naming the kind of problem), ``title`` (the
same for every occurrence of that kind), ``status``, ``detail`` (this
occurrence: what is wrong and where) and ``instance`` (the request path).
Validation problems add ``errors``: every failing location.
"""

from __future__ import annotations

import errno
import logging
import re
import sqlite3
import uuid
from collections.abc import Mapping, Sequence
from http import HTTPStatus
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException

from breakline.errors import BreaklineError

__all__ = [
    "PROBLEM_JSON",
    "BodyTooLarge",
    "Problem",
    "input_problem",
    "install",
    "problem_body",
    "problem_response",
    "request_id",
    "validation_problem",
]

log = logging.getLogger("breakline_api")

PROBLEM_JSON = "application/problem+json"
_TYPE = "urn:breakline:problem:"


class Problem(StarletteHTTPException):
    """An HTTP error with an RFC 9457 body.

    A Starlette ``HTTPException`` so that FastAPI passes it through
    unchanged even when raised while the request body is being read.
    """

    def __init__(
        self,
        status: int,
        kind: str,
        detail: str,
        title: str | None = None,
        headers: dict[str, str] | None = None,
        extra: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(status_code=status, detail=detail, headers=headers)
        self.kind = kind
        self.title = title or HTTPStatus(status).phrase
        self.extra = extra or {}


class BodyTooLarge(Problem):
    """The request body is over ``max_body_bytes`` (raised while reading it)."""

    def __init__(self, limit: int, seen: int | None = None) -> None:
        what = f"{seen} bytes or more" if seen is not None else "the request body"
        super().__init__(
            413,
            "body-too-large",
            f"request body: {what} exceeds the limit of {limit} bytes (BREAKLINE_MAX_BODY_BYTES)",
            title="Request body too large",
            extra={"limit": limit},
        )


def _body(status: int, kind: str, title: str, detail: str, instance: str, extra: dict[str, Any]) -> dict[str, Any]:
    # a kind that is a URI already (the OGC API's exception types) is the type itself
    return {
        "type": kind if "://" in kind else _TYPE + kind,
        "title": title,
        "status": status,
        "detail": detail,
        "instance": instance,
        **extra,
    }


def problem_response(
    status: int,
    kind: str,
    detail: str,
    instance: str,
    title: str | None = None,
    headers: Mapping[str, str] | None = None,
    extra: dict[str, Any] | None = None,
) -> JSONResponse:
    """A problem+json response (also used by the ASGI middlewares)."""
    body = _body(status, kind, title or HTTPStatus(status).phrase, detail, instance, extra or {})
    return JSONResponse(body, status_code=status, headers=headers, media_type=PROBLEM_JSON)


def _instance(request: Request) -> str:
    return request.url.path


_GENERIC_KIND = {
    400: "bad-request",
    401: "unauthorized",
    404: "not-found",
    405: "method-not-allowed",
    406: "not-acceptable",
    413: "body-too-large",
    415: "unsupported-media-type",
    422: "invalid-input",
}


def _loc(loc: Sequence[Any]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def validation_problem(errors: Sequence[Any], instance: str) -> JSONResponse:
    """422 for pydantic/FastAPI validation errors, naming every failing location."""
    items = [
        {"loc": list(e.get("loc", ())), "msg": str(e.get("msg", "")), "type": str(e.get("type", ""))} for e in errors
    ]
    parts = [f"{_loc(i['loc'])}: {i['msg']}" for i in items[:5]]
    if len(items) > 5:
        parts.append(f"and {len(items) - 5} more")
    return problem_response(
        422,
        "validation-error",
        "; ".join(parts) or "request validation failed",
        instance,
        title="Request validation failed",
        extra={"errors": items[:100]},
    )


def problem_body(exc: Problem, instance: str) -> dict[str, Any]:
    """The problem+json body of ``exc`` at ``instance`` (a request path, or a job's URL)."""
    return _body(exc.status_code, exc.kind, exc.title, str(exc.detail), instance, exc.extra)


def input_problem(exc: BreaklineError | ValueError) -> Problem:
    """422 for the library's bad-input errors; their messages name what is wrong and where."""
    return Problem(422, "invalid-input", str(exc), title="Invalid input")


#: an X-Request-ID a client (or a proxy) sent that is safe to log and echo
_REQUEST_ID = re.compile(r"^[A-Za-z0-9._:-]{1,128}$")


def request_id(request: Request) -> str:
    """The request's ``X-Request-ID`` if it is a plain token, else a new random id (32 hex digits)."""
    given = request.headers.get("x-request-id")
    return given if given is not None and _REQUEST_ID.match(given) else uuid.uuid4().hex


#: errors of a data dir that cannot be written (read-only, full, permissions)
_STORAGE_ERRNOS = frozenset({errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOSPC, errno.EDQUOT})
_STORAGE_SQLITE = ("readonly", "read-only", "disk is full", "disk i/o error")


def _storage_unwritable(exc: BaseException) -> bool:
    """Whether ``exc`` is a write to the data dir that the file system refused."""
    if isinstance(exc, sqlite3.OperationalError):
        return any(m in str(exc).lower() for m in _STORAGE_SQLITE)
    return isinstance(exc, OSError) and exc.errno in _STORAGE_ERRNOS


def install(app: FastAPI) -> None:
    """Register the problem+json exception handlers on ``app``."""

    def respond(request: Request, exc: Problem) -> JSONResponse:
        return problem_response(
            exc.status_code, exc.kind, str(exc.detail), _instance(request), exc.title, exc.headers, exc.extra
        )

    @app.exception_handler(Problem)
    async def _problem(request: Request, exc: Problem) -> JSONResponse:
        return respond(request, exc)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        status = exc.status_code
        detail = exc.detail if isinstance(exc.detail, str) else HTTPStatus(status).description
        if status == 404 and detail == "Not Found":
            detail = f"no resource at {request.method} {request.url.path}"
        elif status == 405:
            detail = f"method {request.method} is not allowed on {request.url.path}"
        return problem_response(
            status, _GENERIC_KIND.get(status, "http-error"), detail, _instance(request), headers=exc.headers
        )

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        return validation_problem(exc.errors(), _instance(request))

    @app.exception_handler(ValidationError)
    async def _model(request: Request, exc: ValidationError) -> JSONResponse:
        return validation_problem(exc.errors(include_url=False, include_input=False), _instance(request))

    @app.exception_handler(BreaklineError)
    async def _input(request: Request, exc: BreaklineError) -> JSONResponse:
        return respond(request, input_problem(exc))

    def internal_error(request: Request, exc: Exception) -> JSONResponse:
        # a bug or a server fault, never the client's: the trace goes to the log under the id the client gets
        rid = request_id(request)
        log.error("unhandled error on %s %s (request id %s)", request.method, request.url.path, rid, exc_info=exc)
        return problem_response(
            500,
            "internal-error",
            f"the server failed to process the request; the error is logged with request id {rid}",
            _instance(request),
            headers={"X-Request-ID": rid},
            extra={"request_id": rid},
        )

    # (its own handler, not the catch-all's: Starlette re-raises what that one handled and drops the connection)
    @app.exception_handler(OSError)
    @app.exception_handler(sqlite3.Error)
    async def _storage(request: Request, exc: Exception) -> JSONResponse:
        if not _storage_unwritable(exc):
            return internal_error(request, exc)
        # the server's fault too, but one the client can wait out: 503, and the reads still work
        rid = request_id(request)
        log.error("data dir not writable on %s %s (request id %s): %s", request.method, request.url.path, rid, exc)
        return problem_response(
            503,
            "storage-unavailable",
            "the server cannot write its data dir now (read-only or full); requests that only read still "
            f"work (request id {rid})",
            _instance(request),
            title="Storage unavailable",
            headers={"X-Request-ID": rid, "Retry-After": "60"},
            extra={"request_id": rid},
        )

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        return internal_error(request, exc)
