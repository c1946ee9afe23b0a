"""``/v1/surfaces``: build (from GeoJSON or an upload), list, read and delete stored surfaces."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool

from breakline.options import CrossingZ, DuplicateZ, Engine

from .. import builder, operations, uploads
from ..db import MAX_INTEGER
from ..deps import JobsDep, MetricsDep, ProductsDep, SettingsDep, StoreDep
from ..http import MULTIPART, check_json_type, media_type, parse_json, problems
from ..jobs.queue import JobQueue, JobRecord
from ..metrics import Metrics
from ..presenters import SURFACES_PATH, job_accepted, surface_public, surface_url
from ..schemas import GEOJSON_EXAMPLE, BuildOptions, SurfacePublic, SurfacesPublic
from ..settings import Settings
from ..store import SurfaceRecord, SurfaceStore

router = APIRouter(prefix=SURFACES_PATH, tags=["surfaces"])


# ---------------------------------------------------------------- create


def _create(
    body: bytes, options: dict[str, Any], settings: Settings, store: SurfaceStore, metrics: Metrics, jobs: JobQueue
) -> SurfaceRecord | JobRecord:
    """The new surface's record; or, over ``sync_build_max_points`` coordinates, a queued build job."""
    operations.check_body_points(body, settings.max_surface_points, "request body")
    obj = parse_json(body)
    n = operations.check_surface_points(obj, settings.max_surface_points, "request body")
    if n > settings.sync_build_max_points:
        builder.check_geojson_object(obj)  # the 422 problem now, not in the job
        return jobs.submit("build", None, {"options": options}, body)
    rec = operations.build_and_store(store, body, obj, options, metrics)
    del obj  # the store serves the surface from its file now
    builder.give_back_free_memory()
    return rec


@router.post(
    "",
    status_code=201,
    response_model=SurfacePublic,
    summary="Build a surface from a GeoJSON FeatureCollection",
    description=(
        "The body is a GeoJSON FeatureCollection: survey points (Point/MultiPoint, `role: survey`), "
        "breaklines (LineString/MultiLineString, `role: breakline`, 3D or 2D = draped), lakes "
        "(Polygon, `role: lake`, `properties.elevation` or constant ring z) and a boundary "
        "(Polygon, `role: boundary`). Coordinates are in the `crs` query parameter, else the "
        "FeatureCollection's `crs` member, else WGS84 lon/lat (RFC 7946). Or `multipart/form-data`: "
        "a `points` file (CSV or XYZ text; `columns` gives the column order, e.g. `PNEZD`) and an optional "
        "`geojson` FeatureCollection of breaklines, lakes and a boundary, all in the same CRS. The surface is built "
        "in a projected working CRS (the input's, or the UTM zone for lon/lat). "
        "Every conflict resolved while building is listed in `warnings`. "
        "A body with more than `BREAKLINE_SYNC_BUILD_MAX_POINTS` coordinates is built in the background: "
        "202 with a `build` job (`Location: /v1/jobs/{id}`; its result is the surface)."
    ),
    responses={
        201: {"headers": {"Location": {"description": "the surface's URL", "schema": {"type": "string"}}}},
        202: {"description": "a large input: a build job was queued", "content": {"application/json": {}}},
        **problems(400, 401, 413, 415, 422, 429),
    },
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                "application/geo+json": {"schema": {"type": "object"}, "example": GEOJSON_EXAMPLE},
                "application/json": {"schema": {"type": "object"}, "example": GEOJSON_EXAMPLE},
                MULTIPART: {
                    "schema": {
                        "type": "object",
                        "required": ["points"],
                        "properties": {
                            "points": {
                                "type": "string",
                                "format": "binary",
                                "description": "CSV or XYZ text of survey points (header x/y/z, easting/northing/"
                                "elevation, ... or the first three columns)",
                            },
                            "geojson": {
                                "type": "string",
                                "format": "binary",
                                "description": "optional GeoJSON FeatureCollection: breaklines, lakes, boundary "
                                "(and more survey points)",
                            },
                            "columns": {
                                "type": "string",
                                "description": "column order, one letter per column: P point id, N northing, "
                                "E easting, X, Y, Z, D description, - skip; e.g. PNEZD",
                                "example": "PNEZD",
                            },
                            "delimiter": {
                                "type": "string",
                                "enum": [",", ";", "tab", "whitespace"],
                                "description": "default: detected",
                            },
                        },
                    },
                    "encoding": {"points": {"contentType": "text/csv, text/plain"}},
                },
            },
        }
    },
)
async def create_surface(
    request: Request,
    response: Response,
    settings: SettingsDep,
    store: StoreDep,
    metrics: MetricsDep,
    jobs: JobsDep,
    crs: Annotated[
        str | None,
        Query(description='CRS of the coordinates: "EPSG:2056", an EPSG code or WKT', examples=["EPSG:2056"]),
    ] = None,
    duplicate_z: Annotated[DuplicateZ, Query(description="z of survey points at the same x, y")] = DuplicateZ.MEAN,
    crossing_z: Annotated[CrossingZ, Query(description="z where breaklines cross with different z")] = CrossingZ.FIRST,
    crossing_tolerance: Annotated[
        float, Query(ge=0, allow_inf_nan=False, description="z difference that is not a conflict")
    ] = 1e-3,
    shore_distance: Annotated[
        float | None, Query(ge=0, allow_inf_nan=False, description="report survey points below a lake this near")
    ] = None,
    max_edge_length: Annotated[
        float | None, Query(gt=0, allow_inf_nan=False, description="trim outer triangles with longer edges")
    ] = None,
    engine: Annotated[
        Engine,
        Query(
            description="CDT engine; auto (incremental, or divide and conquer once the breaklines cross many "
            "Delaunay edges), incremental, or chew (divide and conquer, much faster with many long breaklines)"
        ),
    ] = Engine.AUTO,
) -> SurfacePublic | Response:
    if media_type(request.headers.get("content-type")) == MULTIPART:
        body = await uploads.multipart_source(request, settings.data_dir / "tmp")
    else:
        check_json_type(request)
        body = await request.body()
    options = BuildOptions(
        crs=crs,
        duplicate_z=duplicate_z,
        crossing_z=crossing_z,
        crossing_tolerance=crossing_tolerance,
        shore_distance=shore_distance,
        max_edge_length=max_edge_length,
        engine=engine,
    ).model_dump(mode="json")
    rec = await run_in_threadpool(_create, body, options, settings, store, metrics, jobs)
    if isinstance(rec, JobRecord):  # a build job (over BREAKLINE_SYNC_BUILD_MAX_POINTS)
        return job_accepted(rec)
    response.headers["Location"] = surface_url(rec.id)
    return surface_public(rec)


# ---------------------------------------------------------------- read / delete


@router.get("", response_model=SurfacesPublic, summary="List stored surfaces", responses=problems(401, 422))
async def list_surfaces(
    store: StoreDep,
    limit: Annotated[int, Query(ge=1, le=1000, description="at most this many")] = 100,
    offset: Annotated[int, Query(ge=0, le=MAX_INTEGER, description="skip this many (oldest first)")] = 0,
) -> SurfacesPublic:
    recs, total = await run_in_threadpool(store.list, limit, offset)
    return SurfacesPublic(data=[surface_public(r, store.damage(r.id)) for r in recs], count=total)


@router.get("/{surface_id}", response_model=SurfacePublic, summary="A surface's metadata", responses=problems(401, 404))
async def get_surface(surface_id: str, store: StoreDep) -> SurfacePublic:
    rec = await run_in_threadpool(operations.stored_record, store, surface_id)
    return surface_public(rec, store.damage(rec.id))


@router.delete(
    "/{surface_id}",
    status_code=204,
    summary="Delete a surface",
    description=(
        "Removes the surface and its cached products. Its jobs are cancelled first: queued ones at once, "
        "running ones at their next progress step; they end `cancelled` with no result, so nothing is served "
        "for a deleted surface. A job that had already finished keeps its result."
    ),
    responses=problems(401, 404),
)
async def delete_surface(surface_id: str, store: StoreDep, products: ProductsDep, jobs: JobsDep) -> Response:
    await run_in_threadpool(jobs.cancel_for_surface, surface_id)  # a surface that is not there has no jobs
    if not await run_in_threadpool(store.delete, surface_id):
        raise operations.surface_not_found(surface_id)
    await run_in_threadpool(products.drop_surface, surface_id)
    return Response(status_code=204)
