"""Request dependencies: the app's settings, store and metrics (``Annotated`` aliases).

The getters are ``async`` on purpose: FastAPI runs a plain ``def``
dependency in the thread pool, a hop per dependency per request.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from .metrics import Metrics
from .settings import Settings
from .store import SurfaceStore

__all__ = ["MetricsDep", "SettingsDep", "StoreDep"]


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings  # type: ignore[no-any-return]


async def get_store(request: Request) -> SurfaceStore:
    return request.app.state.store  # type: ignore[no-any-return]


async def get_metrics(request: Request) -> Metrics:
    return request.app.state.metrics  # type: ignore[no-any-return]


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[SurfaceStore, Depends(get_store)]
MetricsDep = Annotated[Metrics, Depends(get_metrics)]
