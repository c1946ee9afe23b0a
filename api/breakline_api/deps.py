"""Request dependencies: the app's settings, store, product cache, metrics and jobs (``Annotated`` aliases).

The getters are ``async`` on purpose: FastAPI runs a plain ``def``
dependency in the thread pool, a hop per dependency per request.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from .jobs.queue import JobQueue
from .metrics import Metrics
from .products_cache import ProductCache
from .settings import Settings
from .store import SurfaceStore

__all__ = ["JobsDep", "MetricsDep", "ProductsDep", "SettingsDep", "StoreDep"]


async def get_settings(request: Request) -> Settings:
    settings: Settings = request.app.state.settings
    return settings


async def get_store(request: Request) -> SurfaceStore:
    store: SurfaceStore = request.app.state.store
    return store


async def get_metrics(request: Request) -> Metrics:
    metrics: Metrics = request.app.state.metrics
    return metrics


async def get_products(request: Request) -> ProductCache:
    products: ProductCache = request.app.state.products
    return products


async def get_jobs(request: Request) -> JobQueue:
    jobs: JobQueue = request.app.state.jobs
    return jobs


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[SurfaceStore, Depends(get_store)]
MetricsDep = Annotated[Metrics, Depends(get_metrics)]
JobsDep = Annotated[JobQueue, Depends(get_jobs)]
ProductsDep = Annotated[ProductCache, Depends(get_products)]
