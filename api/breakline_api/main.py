"""The app factory: ``create_app(settings)``.

Run with ``breakline serve`` or
``uvicorn breakline_api.main:create_app --factory`` (settings from the
``BREAKLINE_*`` environment, see :mod:`breakline_api.settings`).

Middleware, outermost first: CORS (when origins are configured, so that
errors carry CORS headers too), metrics, API-key auth, body limit, HEAD
(as GET without the body); then FastAPI's routing and the problem+json
exception handlers.
"""

from __future__ import annotations

import functools
import gc
import logging
from collections.abc import AsyncIterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.concurrency import run_in_threadpool
from fastapi.middleware.cors import CORSMiddleware
from fastapi.routing import APIRoute
from starlette.middleware import Middleware

from . import __version__, errors
from .builder import rebuild
from .db import Database
from .jobs.queue import JobFiles, JobQueue
from .jobs.runners import JobRunners
from .jobs.worker import JobWorkers, Liveness
from .metrics import Metrics, MetricsMiddleware
from .middleware import PUBLIC_PATHS, ApiKeyMiddleware, BodyLimitMiddleware, HeadMiddleware
from .ogc import routes as ogc
from .products_cache import ProductCache
from .routes import evaluation, health, jobs, products, surfaces
from .settings import Settings, data_dir_problem
from .store import SurfaceStore

__all__ = ["create_app"]

log = logging.getLogger("breakline_api")


def _operation_id(route: APIRoute) -> str:
    return f"{route.tags[0]}-{route.name}" if route.tags else route.name


def create_app(settings: Settings | None = None) -> FastAPI:
    """The Breakline HTTP app; ``settings`` default: :meth:`Settings.from_env`."""
    settings = settings if settings is not None else Settings.from_env()
    problem = data_dir_problem(settings.data_dir)
    if problem is not None:  # a message, not a traceback from the first write (uvicorn prints SystemExit's text)
        raise SystemExit(f"breakline api: {problem}")
    metrics = Metrics()
    store = SurfaceStore(settings.data_dir, builder=rebuild, cache_bytes=settings.cache_bytes)
    metrics.gauge("breakline_surfaces", "Stored surfaces.", store.count)
    metrics.gauge(
        "breakline_surface_cache_bytes",
        "Bytes of surfaces in the in-memory caches (all server processes).",
        lambda: store.cache_bytes,
        per_process=True,
    )

    product_cache = ProductCache(
        settings.data_dir, settings.product_cache_bytes, metrics, lambda surface_id: store.get(surface_id) is not None
    )
    db = Database.in_dir(settings.data_dir)
    files = JobFiles(settings.data_dir / "jobs")
    queue = JobQueue(db, files, max_queued=settings.max_queued_jobs, max_running=settings.max_running_jobs)
    liveness = Liveness(db)
    workers = JobWorkers(
        queue,
        JobRunners(store, files, settings, metrics),
        liveness,
        workers=settings.job_workers,
        retention=settings.job_retention_seconds,
        cleanup_interval=settings.job_cleanup_seconds,
    )
    # counters summed over the server processes sharing the data dir (rows in its SQLite database)
    metrics.share(db, liveness.owner, liveness.process_gone)
    for status in ("queued", "running"):
        metrics.gauge(f"breakline_jobs_{status}", f"Jobs {status}.", functools.partial(queue.count, status))

    # point evaluations (elevations, profile) run here, first come first served:
    # a few threads keep both cores busy (the core releases the GIL) without
    # the convoy of many threads taking turns at the GIL, which stretches the tail
    eval_pool = ThreadPoolExecutor(max_workers=settings.eval_threads, thread_name_prefix="breakline-eval")

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        workers.start()  # restart recovery, then the workers
        await run_in_threadpool(metrics.start)  # the background flushes of this process's counters
        # Everything allocated so far (modules, the app, its routes and
        # schemas) lives as long as the process: keep it out of the cyclic
        # collector's full passes, which otherwise scan it every few thousand
        # requests (a request's JSON makes thousands of objects) and paused
        # the server 40-60 ms each time (measured), the load test's p99.
        gc.freeze()
        try:
            yield
        finally:
            workers.stop()
            metrics.stop()  # this process's final counters
            eval_pool.shutdown(wait=False, cancel_futures=True)

    middleware: list[Middleware] = []
    if settings.cors_origins:
        middleware.append(
            Middleware(
                CORSMiddleware,
                allow_origins=list(settings.cors_origins),
                allow_methods=["GET", "POST", "DELETE", "OPTIONS"],
                allow_headers=["Content-Type", "Authorization", "X-API-Key"],
                expose_headers=["Location", "Preference-Applied", "Link"],  # the OGC API's execution headers
            )
        )
    middleware += [
        Middleware(MetricsMiddleware, metrics=metrics),
        Middleware(ApiKeyMiddleware, keys=list(settings.api_keys)),
        Middleware(BodyLimitMiddleware, limit=settings.max_body_bytes),
        Middleware(HeadMiddleware),
    ]

    app = FastAPI(
        title="Breakline",
        version=__version__,
        summary="Breakline-respecting terrain TINs (exact constrained Delaunay triangulation).",
        description=(
            "Build terrain surfaces from survey points, breaklines, lakes and a boundary (GeoJSON), "
            "store them, and evaluate them. Every error is `application/problem+json` (RFC 9457)."
        ),
        middleware=middleware,
        lifespan=lifespan,
        generate_unique_id_function=_operation_id,
        openapi_tags=[
            {"name": "surfaces", "description": "Terrain surfaces (TINs)"},
            {"name": "jobs", "description": "Contours, DEMs and builds in the background"},
            {"name": "health", "description": "Liveness and metrics"},
            {"name": "ogcapi", "description": "OGC API - Processes - Part 1: Core (OGC 18-062r2)"},
        ],
    )
    app.state.settings = settings
    app.state.store = store
    app.state.products = product_cache
    app.state.metrics = metrics
    app.state.jobs = queue
    app.state.eval_pool = eval_pool
    errors.install(app)
    app.include_router(health.router)
    app.include_router(surfaces.router)
    app.include_router(evaluation.router)
    app.include_router(products.router)
    app.include_router(jobs.router)
    app.include_router(ogc.router)  # OGC API - Processes beside /v1, over the same operations and job queue

    if settings.auth_enabled:
        _document_auth(app)
    log.info("breakline api: data dir %s, auth %s", settings.data_dir, "on" if settings.auth_enabled else "off")
    return app


def _document_auth(app: FastAPI) -> None:
    """Declare the API-key schemes in the OpenAPI document (auth itself is a middleware)."""
    base = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        schema = base()
        schema.setdefault("components", {})["securitySchemes"] = {
            "apiKey": {"type": "apiKey", "in": "header", "name": "X-API-Key"},
            "bearer": {"type": "http", "scheme": "bearer"},
        }
        for path, ops in schema.get("paths", {}).items():
            if path in PUBLIC_PATHS:
                continue
            for op in ops.values():
                if isinstance(op, dict):
                    op["security"] = [{"apiKey": []}, {"bearer": []}]
        app.openapi_schema = schema
        return schema

    app.openapi = openapi  # type: ignore[method-assign]
