"""``/v1/surfaces/{id}/elevations`` and ``/profile``: the surface evaluated at points and along a line.

The hot path of the API: each request is one hop to the evaluation pool
(``BREAKLINE_EVAL_THREADS``, first come first served) for everything after
its body is read: look up, parse, check, evaluate, serialise.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import orjson
from fastapi import APIRouter, Request, Response

from .. import operations
from ..http import body_schema, check_json_media, parse_model, problems
from ..presenters import SURFACES_PATH
from ..schemas import (
    ELEVATIONS_EXAMPLES,
    PROFILE_EXAMPLE,
    ElevationsRequest,
    ElevationsResponse,
    ProfileRequest,
    ProfileResponse,
)
from ..settings import Settings
from ..store import SurfaceRecord, SurfaceStore

router = APIRouter(prefix=SURFACES_PATH, tags=["surfaces"])

FloatArray = npt.NDArray[np.float64]


def _request_crs(crs: str | None, rec: SurfaceRecord) -> str | None:
    """``crs`` of a request, None when it is the surface's own (no transformation)."""
    return None if crs is not None and rec.crs is not None and crs == rec.crs else crs


_ELEVATIONS_KEYS = frozenset({"points", "crs", "method"})


def _fast_elevations_body(body: bytes) -> tuple[FloatArray, str | None, str] | None:
    """A valid elevations body parsed straight into an (m, 2) array; None: let pydantic judge it.

    Accepts only what :class:`ElevationsRequest` accepts (finite numbers,
    pairs, no extra members); anything else, and every error, goes to the
    pydantic model, whose messages name the failing location.
    """
    if b"true" in body or b"false" in body:  # numpy takes booleans among numbers as 1.0 / 0.0
        return None
    try:
        obj = orjson.loads(body)
    except orjson.JSONDecodeError:  # also NaN / Infinity tokens: the model reports them
        return None
    if type(obj) is not dict or not obj.keys() <= _ELEVATIONS_KEYS:
        return None
    points, crs, method = obj.get("points"), obj.get("crs"), obj.get("method", "linear")
    if type(points) is not list or (crs is not None and type(crs) is not str) or type(method) is not str:
        return None
    if not points:
        return np.empty((0, 2)), crs, method
    try:
        xy = np.array(points)
    except (ValueError, TypeError):  # ragged
        return None
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.dtype.kind not in "fi":
        return None  # strings, booleans, nulls, integers beyond 64 bits, nesting
    xy = xy.astype(np.float64, copy=False)
    if not np.isfinite(xy).all():
        return None
    return xy, crs, method


def _parse_elevations(body: bytes) -> tuple[FloatArray, str | None, str]:
    """(points, crs, method) of an elevations body; 400/422 problems."""
    fast = _fast_elevations_body(body)
    if fast is not None:
        return fast
    req = parse_model(ElevationsRequest, body)
    return np.asarray(req.points, dtype=np.float64).reshape(-1, 2), req.crs, req.method


EvalStep = Callable[[SurfaceStore, Settings, str, str | None, bytes], bytes]


async def _on_eval_pool(request: Request, step: EvalStep, surface_id: str) -> Response:
    """The body read here, then ``step`` (parse, evaluate, serialise) in one hop to the evaluation pool.

    The hot path: no dependencies, so nothing else runs on the event loop per request.
    """
    state = request.app.state
    body = await request.body()
    content = await asyncio.get_running_loop().run_in_executor(
        state.eval_pool, step, state.store, state.settings, surface_id, request.headers.get("content-type"), body
    )
    return Response(content, media_type="application/json")


def _elevations(
    store: SurfaceStore, settings: Settings, surface_id: str, content_type: str | None, body: bytes
) -> bytes:
    """The whole elevations request in one worker-thread call: look up, parse, check, evaluate, serialise."""
    rec = operations.stored_record(store, surface_id)
    check_json_media(content_type)
    xy, crs, method = _parse_elevations(body)
    operations.check_point_limit(
        xy.shape[0],
        settings.max_elevation_points,
        "body.points",
        "points",
        "request",
        "BREAKLINE_MAX_ELEVATION_POINTS",
    )
    surface = operations.stored_surface(store, surface_id)
    z = surface.elevations(xy, method=method, crs=_request_crs(crs, rec))
    return orjson.dumps({"z": np.asarray(z, dtype=np.float64)}, option=orjson.OPT_SERIALIZE_NUMPY)


@router.post(
    "/{surface_id}/elevations",
    summary="z of the surface at points",
    description="z at each [x, y] (in `crs`, default the surface's CRS); `null` outside the surface.",
    responses={200: {"model": ElevationsResponse}, **problems(400, 401, 404, 413, 415, 422)},
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": body_schema(ElevationsRequest),
                    "examples": {
                        "surface CRS": {"value": ELEVATIONS_EXAMPLES[0]},
                        "lon/lat": {"value": ELEVATIONS_EXAMPLES[1]},
                    },
                }
            },
        }
    },
)
async def elevations(surface_id: str, request: Request) -> Response:
    return await _on_eval_pool(request, _elevations, surface_id)


def _profile(store: SurfaceStore, settings: Settings, surface_id: str, content_type: str | None, body: bytes) -> bytes:
    """The whole profile request in one worker-thread call."""
    rec = operations.stored_record(store, surface_id)
    check_json_media(content_type)
    req = parse_model(ProfileRequest, body)
    operations.check_point_limit(
        len(req.line.coordinates),
        settings.max_elevation_points,
        "body.line.coordinates",
        "positions",
        "request",
        "BREAKLINE_MAX_ELEVATION_POINTS",
    )
    surface = operations.stored_surface(store, surface_id)
    line = np.array([c[:2] for c in req.line.coordinates], dtype=np.float64)
    crs = _request_crs(req.crs, rec)
    operations.check_profile_samples(surface, line, req.spacing, crs, settings.max_elevation_points, "body.spacing")
    p = surface.profile(line, spacing=req.spacing, crs=crs, method=req.method)
    return orjson.dumps(p, option=orjson.OPT_SERIALIZE_NUMPY)


@router.post(
    "/{surface_id}/profile",
    summary="heights along a line",
    description="Distance along the LineString, x, y and z at its vertices, every `spacing` and at every "
    "crossing with a TIN edge (so the profile is exact on the TIN); `null` z outside the surface.",
    responses={200: {"model": ProfileResponse}, **problems(400, 401, 404, 413, 415, 422)},
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": body_schema(ProfileRequest),
                    "example": PROFILE_EXAMPLE,
                }
            },
        }
    },
)
async def profile(surface_id: str, request: Request) -> Response:
    return await _on_eval_pool(request, _profile, surface_id)
