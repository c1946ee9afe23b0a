"""Request bodies in, problem documentation out: media-type checks, JSON and model parsing, response docs.

Parsing is blocking for large bodies: call :func:`parse_json` and
:func:`parse_model` from a worker thread, never on the event loop.
"""

from __future__ import annotations

import json
from typing import Any, TypeVar

import orjson
from fastapi import Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError

from .errors import PROBLEM_JSON, Problem
from .schemas import ProblemDetails

__all__ = [
    "COG",
    "JSON_TYPES",
    "MULTIPART",
    "body_schema",
    "check_json_media",
    "check_json_type",
    "media_type",
    "parse_json",
    "parse_model",
    "problems",
]

#: the media types of a JSON request body (and any ``+json`` suffix)
JSON_TYPES = ("application/json", "application/geo+json")
MULTIPART = "multipart/form-data"
#: a DEM download
COG = "image/tiff; application=geotiff; profile=cloud-optimized"

M = TypeVar("M", bound=BaseModel)


def problems(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The OpenAPI ``responses`` entries of the problem+json errors ``codes``."""
    return {c: {"model": ProblemDetails, "content": {PROBLEM_JSON: {}}} for c in codes}


def body_schema(model: type[BaseModel]) -> dict[str, Any]:
    """``model``'s JSON schema with every ``$defs`` member written in place, for an ``openapi_extra`` body.

    pydantic refers to nested models as ``#/$defs/Name``, a pointer into the
    model's own schema; placed inside the OpenAPI document it points at
    nothing (the document has no ``$defs`` at its root). The body models
    nest without cycles, so writing the definitions in place terminates.
    """
    schema = model.model_json_schema()
    defs = schema.pop("$defs", {})

    def inline(node: Any) -> Any:
        if isinstance(node, dict):
            ref = node.get("$ref")
            if isinstance(ref, str) and ref.startswith("#/$defs/"):
                rest = {k: v for k, v in node.items() if k != "$ref"}
                return {**inline(defs[ref.removeprefix("#/$defs/")]), **inline(rest)}
            return {k: inline(v) for k, v in node.items()}
        if isinstance(node, list):
            return [inline(v) for v in node]
        return node

    result: dict[str, Any] = inline(schema)
    return result


def media_type(ctype: str | None) -> str:
    """The media type of a Content-Type header, lower case, without parameters ("" when absent)."""
    return (ctype or "").split(";", 1)[0].strip().lower()


def check_json_media(ctype: str | None) -> None:
    """415 unless ``ctype`` (a Content-Type header; absent is fine) is JSON."""
    if ctype is None:
        return
    media = media_type(ctype)
    if media not in JSON_TYPES and not media.endswith("+json"):
        raise Problem(
            415,
            "unsupported-media-type",
            f"Content-Type {media!r} is not accepted; send application/json or application/geo+json "
            "(or multipart/form-data to POST /v1/surfaces)",
        )


def check_json_type(request: Request) -> None:
    """415 unless the request's body is declared JSON (or not declared)."""
    check_json_media(request.headers.get("content-type"))


def parse_model(model: type[M], body: bytes) -> M:
    """Validate a JSON body against ``model``; 400 (not JSON) and 422 (invalid, with ``body.`` locations) problems."""
    if not body.strip():
        raise Problem(400, "invalid-json", "request body is empty; expected a JSON object", title="Invalid JSON")
    try:
        return model.model_validate_json(body)
    except ValidationError as exc:
        errors = exc.errors(include_url=False, include_input=False)
        if errors and errors[0]["type"] == "json_invalid":
            raise Problem(400, "invalid-json", f"request body: {errors[0]['msg']}", title="Invalid JSON") from None
        raise RequestValidationError([{**e, "loc": ("body", *e["loc"])} for e in errors]) from None


def parse_json(body: bytes, what: str = "request body") -> Any:
    """JSON from bytes; 400 problem naming line and column if it is not JSON.

    orjson first (fast); if it refuses, the stdlib parser, which also takes
    ``NaN``/``Infinity`` tokens, so that non-finite coordinates are reported
    by the GeoJSON reader with their feature and coordinate index.
    """
    if not body.strip():
        raise Problem(400, "invalid-json", f"{what} is empty; expected a JSON document", title="Invalid JSON")
    try:
        return orjson.loads(body)
    except orjson.JSONDecodeError:
        pass
    try:
        obj = json.loads(body)
    except UnicodeDecodeError as exc:
        raise Problem(400, "invalid-json", f"{what} is not UTF-8: {exc}", title="Invalid JSON") from None
    except json.JSONDecodeError as exc:
        raise Problem(
            400,
            "invalid-json",
            f"{what} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno} (byte {exc.pos})",
            title="Invalid JSON",
        ) from None
    except RecursionError:
        raise Problem(400, "invalid-json", f"{what} is nested too deeply", title="Invalid JSON") from None
    except ValueError as exc:  # an integer literal over Python's int-from-string limit (4,300 digits)
        raise Problem(400, "invalid-json", f"{what}: {exc}", title="Invalid JSON") from None
    _check_encodable(obj, what)
    return obj


def _check_encodable(obj: Any, what: str) -> None:
    """400 if the document holds a string with a lone surrogate (``"\\ud800"``).

    The stdlib parser accepts one, but such a string has no UTF-8 form: it
    could be neither stored nor sent back. orjson, which refuses it, is the
    test (on this fallback path only, taken for NaN/Infinity tokens).
    """
    try:
        orjson.dumps(obj)
    except orjson.JSONEncodeError as exc:
        raise Problem(400, "invalid-json", f"{what}: {exc}", title="Invalid JSON") from None
