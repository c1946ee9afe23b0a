"""Every error as ``application/problem+json`` (RFC 9457).

Routes raise :class:`Problem` (or a subclass); service errors
(:class:`breakline.InputError`, bad options as ``ValueError``) are turned
into problems at the call site by :func:`client_errors`; the handlers
installed by :func:`install` also map Starlette/FastAPI HTTP errors and
request validation errors, and turn anything unexpected into a 500 problem
that does not leak internals (the traceback goes to the log).

Body members: ``type`` (a URN naming the kind of problem), ``title`` (the
same for every occurrence of that kind), ``status``, ``detail`` (this
occurrence: what is wrong and where) and ``instance`` (the request path).
Validation problems add ``errors``: every failing location.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from http import HTTPStatus
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

__all__ = [
    "PROBLEM_JSON",
    "BodyTooLarge",
    "Problem",
    "client_errors",
    "install",
    "problem_response",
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
    return {"type": _TYPE + kind, "title": title, "status": status, "detail": detail, "instance": instance, **extra}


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


@contextmanager
def client_errors(kind: str = "invalid-input", status: int = 422) -> Iterator[None]:
    """Turn service input errors raised in the block into a problem.

    ``InputError`` and ``ValueError`` from the service mean the request's
    data or options are wrong; their messages name what and where.
    """
    from breakline.errors import InputError

    try:
        yield
    except Problem:
        raise
    except (InputError, ValueError) as exc:
        raise Problem(status, kind, str(exc), title="Invalid input") from exc


def install(app: FastAPI) -> None:
    """Register the problem+json exception handlers on ``app``."""

    @app.exception_handler(Problem)
    async def _problem(request: Request, exc: Problem) -> JSONResponse:
        return problem_response(
            exc.status_code, exc.kind, str(exc.detail), _instance(request), exc.title, exc.headers, exc.extra
        )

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

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return problem_response(
            500,
            "internal-error",
            "the server failed to process the request; the error is logged",
            _instance(request),
        )


def check_point_limit(n: int, limit: int, where: str, noun: str, per: str, setting: str) -> None:
    """Refuse (413, before any work) a request carrying more than ``limit`` points."""
    if n > limit:
        raise Problem(
            413,
            "too-many-points",
            f"{where}: {n} {noun} exceed the limit of {limit} per {per} ({setting})",
            title="Too many points",
        )
