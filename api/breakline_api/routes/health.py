"""``/healthz`` (liveness, no auth) and ``/metrics`` (Prometheus text)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from .. import __version__
from ..deps import MetricsDep
from ..metrics import CONTENT_TYPE
from ..schemas import Health

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health, summary="Liveness")
async def healthz() -> Health:
    return Health(status="ok", version=__version__)


@router.get(
    "/metrics",
    summary="Prometheus metrics",
    response_class=Response,
    responses={200: {"content": {CONTENT_TYPE: {"example": "breakline_surfaces 3\n"}}}},
)
async def metrics(registry: MetricsDep) -> Response:
    text = await run_in_threadpool(registry.render)
    return Response(text, media_type=CONTENT_TYPE)
