"""``/healthz`` (liveness, no auth) and ``/metrics`` (Prometheus text)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from .. import __version__
from ..deps import MetricsDep
from ..errors import Problem
from ..metrics import CONTENT_TYPE, MetricsUnavailable
from ..schemas import Health

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health, summary="Liveness")
async def healthz() -> Health:
    return Health(status="ok", version=__version__)


@router.get(
    "/metrics",
    summary="Prometheus metrics",
    description=(
        "Counters and histograms summed over all server processes sharing the data dir (`--workers N`), "
        "cumulative over the data dir's life; 503 when the shared values cannot be read."
    ),
    response_class=Response,
    responses={200: {"content": {CONTENT_TYPE: {"example": "breakline_surfaces 3\n"}}}},
)
async def metrics(registry: MetricsDep) -> Response:
    try:
        text = await run_in_threadpool(registry.render)
    except MetricsUnavailable as exc:  # a failed scrape, not counters that seem to go back
        raise Problem(
            503,
            "metrics-unavailable",
            f"the metrics shared by the server processes cannot be read now ({exc}); retry later",
            title="Metrics unavailable",
            headers={"Retry-After": "1"},
        ) from None
    return Response(text, media_type=CONTENT_TYPE)
