"""``/v1/surfaces``: build, list, read, delete and evaluate surfaces."""

from __future__ import annotations

import asyncio
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import orjson
from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError
from starlette.background import BackgroundTask
from starlette.responses import FileResponse

from .. import builder
from ..deps import MetricsDep, SettingsDep, StoreDep
from ..errors import PROBLEM_JSON, Problem, check_point_limit, client_errors
from ..schemas import (
    GEOJSON_EXAMPLE,
    ElevationsRequest,
    ElevationsResponse,
    ProblemDetails,
    ProfileRequest,
    ProfileResponse,
    SurfaceCounts,
    SurfacePublic,
    SurfacesPublic,
)
from ..store import SurfaceRecord, SurfaceStore

router = APIRouter(prefix="/v1/surfaces", tags=["surfaces"])

_JSON_TYPES = ("application/json", "application/geo+json")


def _problems(*codes: int) -> dict[int | str, dict[str, Any]]:
    return {c: {"model": ProblemDetails, "content": {PROBLEM_JSON: {}}} for c in codes}


def _public(rec: SurfaceRecord) -> SurfacePublic:
    return SurfacePublic(
        id=rec.id,
        name=rec.name,
        created=rec.created,
        crs=rec.crs,
        counts=SurfaceCounts(vertices=rec.vertices, triangles=rec.triangles, constrained_edges=rec.constrained_edges),
        bbox=rec.bbox,
        z_range=rec.z_range,
        warnings=rec.warnings,
        options=rec.options,
    )


def _not_found(surface_id: str) -> Problem:
    return Problem(404, "surface-not-found", f"no surface with id {surface_id!r}", title="Surface not found")


def _check_json_type(request: Request) -> None:
    _check_json_media(request.headers.get("content-type"))


def _check_json_media(ctype: str | None) -> None:
    """415 unless ``ctype`` (a Content-Type header; absent is fine) is JSON."""
    if ctype is None:
        return
    media = ctype.split(";", 1)[0].strip().lower()
    if media not in _JSON_TYPES and not media.endswith("+json"):
        raise Problem(
            415,
            "unsupported-media-type",
            f"Content-Type {media!r} is not accepted; send application/json or application/geo+json "
            "(or multipart/form-data to POST /v1/surfaces)",
        )


def _parse_model(model: type[BaseModel], body: bytes) -> Any:
    """Validate a JSON body against ``model`` (in a worker thread); 400/422 problems."""
    if not body.strip():
        raise Problem(400, "invalid-json", "request body is empty; expected a JSON object", title="Invalid JSON")
    try:
        return model.model_validate_json(body)
    except ValidationError as exc:
        errors = exc.errors(include_url=False, include_input=False)
        if errors and errors[0]["type"] == "json_invalid":
            raise Problem(400, "invalid-json", f"request body: {errors[0]['msg']}", title="Invalid JSON") from None
        raise RequestValidationError([{**e, "loc": ("body", *e["loc"])} for e in errors]) from None


def _record(store: SurfaceStore, surface_id: str) -> SurfaceRecord:
    """The surface's record, or the 404 problem (blocking: call off the event loop)."""
    rec = store.get(surface_id)
    if rec is None:
        raise _not_found(surface_id)
    return rec


def _loaded(store: SurfaceStore, surface_id: str) -> Any:
    """The loaded surface, or the 404 problem (blocking: call off the event loop)."""
    surface = store.load(surface_id)
    if surface is None:  # also: deleted since its record was read
        raise _not_found(surface_id)
    return surface


def _request_crs(crs: str | None, rec: SurfaceRecord) -> str | None:
    """``crs`` of a request, None when it is the surface's own (no transformation)."""
    return None if crs is not None and rec.crs is not None and crs == rec.crs else crs


async def _record_or_404(store: SurfaceStore, surface_id: str) -> SurfaceRecord:
    return await run_in_threadpool(_record, store, surface_id)


async def _surface_or_404(store: SurfaceStore, surface_id: str) -> Any:
    return await run_in_threadpool(_loaded, store, surface_id)


# ---------------------------------------------------------------- create

MULTIPART = "multipart/form-data"
_FORM_FIELDS = ("points", "geojson", "columns", "delimiter")
_DELIMITERS = {",": ",", ";": ";", "tab": "\t", "\t": "\t", "whitespace": None, " ": None}


def _form_problem(detail: str) -> Problem:
    return Problem(422, "invalid-input", detail, title="Invalid input")


def _multipart_source(
    points: bytes, points_name: str, geojson: bytes | None, columns: str | None, delimiter: str | None, tmp_dir: Path
) -> bytes:
    """One GeoJSON FeatureCollection (the stored source) from an uploaded points file + optional GeoJSON.

    The points file is read by :func:`breakline.io.read_points_text`
    (its errors name the line and the column); its points become one
    ``survey`` MultiPoint feature appended after the GeoJSON's features (so
    their indexes in error messages stay those of the uploaded file).
    """
    from breakline import io as inputs

    fc: dict[str, Any] = {"type": "FeatureCollection", "features": []}
    if geojson is not None:
        obj = builder.parse_json(geojson, "form.geojson")
        if not isinstance(obj, dict) or obj.get("type") != "FeatureCollection" or not isinstance(
            obj.get("features"), list
        ):
            raise _form_problem("form.geojson: expected a GeoJSON FeatureCollection with a features array")
        fc = {**obj, "features": list(obj["features"])}
    name = Path(points_name or "points.csv").name or "points.csv"
    fc.setdefault("name", Path(name).stem)
    Path(tmp_dir).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=tmp_dir, prefix="upload-") as tmp:
        path = Path(tmp) / name
        path.write_bytes(points)
        try:
            read = inputs.read_points_text(path, columns=columns or None, delimiter=delimiter)
        except ValueError as exc:  # InputError: names the line and the column
            raise _form_problem(f"form.points: {exc}") from None
    xyz = read.points.xyz
    if xyz.shape[0]:
        fc["features"].append(
            {
                "type": "Feature",
                "properties": {"role": "survey", "source": name},
                "geometry": {"type": "MultiPoint", "coordinates": xyz},
            }
        )
    return orjson.dumps(fc, option=orjson.OPT_SERIALIZE_NUMPY)


async def _multipart_body(request: Request, tmp_dir: Path) -> bytes:
    """The stored source of a multipart ``POST /v1/surfaces`` (see :func:`_multipart_source`)."""
    from starlette.datastructures import UploadFile

    try:
        form = await request.form(max_files=2, max_fields=8)
    except Problem:
        raise
    except Exception as exc:  # malformed multipart (python-multipart's or starlette's error)
        detail = getattr(exc, "detail", None) or str(exc) or type(exc).__name__
        raise Problem(400, "invalid-multipart", f"request body: {detail}", title="Invalid multipart body") from None
    try:
        unknown = sorted(set(form.keys()) - set(_FORM_FIELDS))
        if unknown:
            raise _form_problem(f"form.{unknown[0]}: unknown part; expected {', '.join(_FORM_FIELDS)}")

        async def data(key: str) -> tuple[bytes, str] | None:
            values = form.getlist(key)
            if len(values) > 1:
                raise _form_problem(f"form.{key}: given {len(values)} times")
            if not values:
                return None
            v = values[0]
            if isinstance(v, UploadFile):
                return await v.read(), v.filename or ""
            return v.encode(), ""

        pts = await data("points")
        if pts is None:
            raise _form_problem("form.points: required (a CSV or XYZ text file of survey points)")
        gj = await data("geojson")
        texts = {}
        for key in ("columns", "delimiter"):
            got = await data(key)
            texts[key] = got[0].decode("utf-8", "replace").strip() if got is not None else None
    finally:
        await form.close()
    delimiter = texts["delimiter"]
    if delimiter is not None:
        if delimiter.lower() not in _DELIMITERS:
            raise _form_problem(f"form.delimiter: {delimiter!r} is not one of ',', ';', 'tab', 'whitespace'")
        delimiter = _DELIMITERS[delimiter.lower()]
    return await run_in_threadpool(
        _multipart_source, pts[0], pts[1], gj[0] if gj else None, texts["columns"], delimiter, tmp_dir
    )



def _create(
    body: bytes, options: dict[str, Any], settings: Any, store: SurfaceStore, metrics: Any, jobs: Any = None
) -> Any:
    """The new surface's record; or, over ``sync_build_max_points`` coordinates, a queued build job."""
    obj = builder.parse_json(body)
    n = builder.count_positions(obj)
    check_point_limit(
        n, settings.max_surface_points, "request body", "coordinates", "surface", "BREAKLINE_MAX_SURFACE_POINTS"
    )
    if jobs is not None and n > settings.sync_build_max_points:
        from .jobs import submit

        if not isinstance(obj, dict):
            builder.build_surface(obj, options)  # raises the 422 problem now, not in the job
        return submit(jobs, "build", None, {"options": options}, body)
    t0 = time.perf_counter()
    surface = builder.build_surface(obj, options)
    metrics.build.observe(time.perf_counter() - t0)
    name = obj.get("name") if isinstance(obj.get("name"), str) else None
    meta = builder.summary(surface)
    rec = store.create(surface, body, {**meta, "name": name, "created": builder.rfc3339_now(), "options": options})
    del obj, surface  # the store serves the surface from its file now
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
        **_problems(400, 401, 413, 415, 422, 429),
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
    crs: Annotated[
        str | None,
        Query(description='CRS of the coordinates: "EPSG:2056", an EPSG code or WKT', examples=["EPSG:2056"]),
    ] = None,
    duplicate_z: Annotated[
        Literal["mean", "first", "min", "max"], Query(description="z of survey points at the same x, y")
    ] = "mean",
    crossing_z: Annotated[
        Literal["first", "mean", "error"], Query(description="z where breaklines cross with different z")
    ] = "first",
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
        Literal["auto", "incremental", "chew"],
        Query(
            description="CDT engine; auto (incremental, or divide and conquer once the breaklines cross many "
            "Delaunay edges), incremental, or chew (divide and conquer, much faster with many long breaklines)"
        ),
    ] = "auto",
) -> SurfacePublic:
    media = (request.headers.get("content-type") or "").split(";", 1)[0].strip().lower()
    if media == MULTIPART:
        body = await _multipart_body(request, settings.data_dir / "tmp")
    else:
        _check_json_type(request)
        body = await request.body()
    options: dict[str, Any] = {
        "crs": crs,
        "duplicate_z": duplicate_z,
        "crossing_z": crossing_z,
        "crossing_tolerance": crossing_tolerance,
        "shore_distance": shore_distance,
        "max_edge_length": max_edge_length,
        "engine": engine,
    }
    rec = await run_in_threadpool(_create, body, options, settings, store, metrics, request.app.state.jobs)
    if not isinstance(rec, SurfaceRecord):  # a build job (over BREAKLINE_SYNC_BUILD_MAX_POINTS)
        from .jobs import accepted

        return accepted(rec)  # type: ignore[return-value]
    response.headers["Location"] = f"{router.prefix}/{rec.id}"
    return _public(rec)


# ---------------------------------------------------------------- read / delete


@router.get("", response_model=SurfacesPublic, summary="List stored surfaces", responses=_problems(401, 422))
async def list_surfaces(
    store: StoreDep,
    limit: Annotated[int, Query(ge=1, le=1000, description="at most this many")] = 100,
    offset: Annotated[int, Query(ge=0, description="skip this many (oldest first)")] = 0,
) -> SurfacesPublic:
    recs, total = await run_in_threadpool(store.list, limit, offset)
    return SurfacesPublic(data=[_public(r) for r in recs], count=total)


@router.get(
    "/{surface_id}", response_model=SurfacePublic, summary="A surface's metadata", responses=_problems(401, 404)
)
async def get_surface(surface_id: str, store: StoreDep) -> SurfacePublic:
    return _public(await _record_or_404(store, surface_id))


@router.delete("/{surface_id}", status_code=204, summary="Delete a surface", responses=_problems(401, 404))
async def delete_surface(surface_id: str, store: StoreDep) -> Response:
    if not await run_in_threadpool(store.delete, surface_id):
        raise _not_found(surface_id)
    return Response(status_code=204)


# ---------------------------------------------------------------- evaluate


_ELEVATIONS_KEYS = frozenset({"points", "crs", "method"})


def _fast_elevations_body(body: bytes) -> tuple[np.ndarray, str | None, str] | None:
    """A valid elevations body parsed straight into an (m, 2) array; None: let pydantic judge it.

    Accepts only what :class:`ElevationsRequest` accepts (finite numbers,
    pairs, no extra members); anything else, and every error, goes to the
    pydantic model, whose messages name the failing location.
    """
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


def _parse_elevations(body: bytes) -> tuple[np.ndarray, str | None, str]:
    """(points, crs, method) of an elevations body; 400/422 problems."""
    fast = _fast_elevations_body(body)
    if fast is not None:
        return fast
    req = _parse_model(ElevationsRequest, body)
    return np.asarray(req.points, dtype=np.float64).reshape(-1, 2), req.crs, req.method


def _elevations(
    store: SurfaceStore, settings: Any, surface_id: str, content_type: str | None, body: bytes
) -> bytes:
    """The whole elevations request in one worker-thread call: look up, parse, check, evaluate, serialise."""
    rec = _record(store, surface_id)
    _check_json_media(content_type)
    xy, crs, method = _parse_elevations(body)
    check_point_limit(
        xy.shape[0], settings.max_elevation_points, "body.points", "points", "request",
        "BREAKLINE_MAX_ELEVATION_POINTS",
    )
    surface = _loaded(store, surface_id)
    with client_errors():
        z = surface.elevations(xy, method=method, crs=_request_crs(crs, rec))
    return orjson.dumps({"z": np.asarray(z, dtype=np.float64)}, option=orjson.OPT_SERIALIZE_NUMPY)


@router.post(
    "/{surface_id}/elevations",
    summary="z of the surface at points",
    description="z at each [x, y] (in `crs`, default the surface's CRS); `null` outside the surface.",
    responses={200: {"model": ElevationsResponse}, **_problems(400, 401, 404, 413, 415, 422)},
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": ElevationsRequest.model_json_schema(),
                    "examples": {
                        "surface CRS": {"value": ElevationsRequest.model_config["json_schema_extra"]["examples"][0]},  # type: ignore[index]
                        "lon/lat": {"value": ElevationsRequest.model_config["json_schema_extra"]["examples"][1]},  # type: ignore[index]
                    },
                }
            },
        }
    },
)
async def elevations(surface_id: str, request: Request) -> Response:
    # the hot path: no dependencies, one hop to the evaluation pool for everything after the body is read
    state = request.app.state
    body = await request.body()
    content = await asyncio.get_running_loop().run_in_executor(
        state.eval_pool, _elevations, state.store, state.settings, surface_id, request.headers.get("content-type"), body
    )
    return Response(content, media_type="application/json")


def _profile(
    store: SurfaceStore, settings: Any, surface_id: str, content_type: str | None, body: bytes
) -> bytes:
    """The whole profile request in one worker-thread call."""
    rec = _record(store, surface_id)
    _check_json_media(content_type)
    req = _parse_model(ProfileRequest, body)
    check_point_limit(
        len(req.line.coordinates), settings.max_elevation_points, "body.line.coordinates", "positions", "request",
        "BREAKLINE_MAX_ELEVATION_POINTS",
    )
    surface = _loaded(store, surface_id)
    line = np.array([c[:2] for c in req.line.coordinates], dtype=np.float64)
    with client_errors():
        p = surface.profile(line, spacing=req.spacing, crs=_request_crs(req.crs, rec), method=req.method)
    return orjson.dumps(p, option=orjson.OPT_SERIALIZE_NUMPY)


@router.post(
    "/{surface_id}/profile",
    summary="heights along a line",
    description="Distance along the LineString, x, y and z at its vertices, every `spacing` and at every "
    "crossing with a TIN edge (so the profile is exact on the TIN); `null` z outside the surface.",
    responses={200: {"model": ProfileResponse}, **_problems(400, 401, 404, 413, 415, 422)},
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": ProfileRequest.model_json_schema(),
                    "example": ProfileRequest.model_config["json_schema_extra"]["examples"][0],  # type: ignore[index]
                }
            },
        }
    },
)
async def profile(surface_id: str, request: Request) -> Response:
    state = request.app.state
    body = await request.body()
    content = await asyncio.get_running_loop().run_in_executor(
        state.eval_pool, _profile, state.store, state.settings, surface_id, request.headers.get("content-type"), body
    )
    return Response(content, media_type="application/json")


# ---------------------------------------------------------------- contours

MAX_CONTOUR_LEVELS = 2000


def _contours(surface: Any, kwargs: dict[str, Any]) -> bytes:
    with client_errors():
        try:
            fc = surface.contours(**kwargs)
        except ImportError as exc:
            raise Problem(
                501,
                "not-available",
                f"method={kwargs['method']!r} needs a package that is not installed on this server ({exc.name})",
            ) from exc
    return orjson.dumps(fc, option=orjson.OPT_SERIALIZE_NUMPY)


@router.get(
    "/{surface_id}/contours",
    summary="Contour lines (GeoJSON)",
    description=(
        "Contour lines every `interval` z units from `base`, as a GeoJSON FeatureCollection of "
        "LineStrings with properties `elevation`, `index`, `closed`; coordinates in `crs` "
        "(default the surface's CRS)."
    ),
    responses={
        200: {
            "content": {
                "application/geo+json": {
                    "example": {
                        "type": "FeatureCollection",
                        "features": [
                            {
                                "type": "Feature",
                                "geometry": {"type": "LineString", "coordinates": [[0.0, 5.0], [5.0, 0.0]]},
                                "properties": {"elevation": 10.0, "index": False, "closed": False},
                            }
                        ],
                    }
                }
            }
        },
        **_problems(401, 404, 422, 501),
    },
    response_class=Response,
)
async def contours(
    surface_id: str,
    store: StoreDep,
    interval: Annotated[float, Query(gt=0, allow_inf_nan=False, description="spacing of the levels (z units)")],
    base: Annotated[float, Query(allow_inf_nan=False, description="the level the interval counts from")] = 0.0,
    index_every: Annotated[int | None, Query(ge=1, description="mark every k-th level as index")] = None,
    method: Annotated[Literal["tin", "raster"], Query(description="tin: exact; raster: on a grid")] = "tin",
    crs: Annotated[str | None, Query(description="CRS of the output coordinates")] = None,
    filled: Annotated[
        bool,
        Query(description="filled bands between levels (Polygon/MultiPolygon, elevation_min/max); tin only"),
    ] = False,
) -> Response:
    rec = await _record_or_404(store, surface_id)
    if rec.z_range is not None:
        levels = math.floor((rec.z_range[1] - base) / interval) - math.ceil((rec.z_range[0] - base) / interval) + 1
        if levels > MAX_CONTOUR_LEVELS:
            raise Problem(
                422,
                "too-many-levels",
                f"query.interval: {interval} gives {levels} levels over z {rec.z_range[0]:.6g} .. "
                f"{rec.z_range[1]:.6g}, more than the limit of {MAX_CONTOUR_LEVELS}",
                title="Too many contour levels",
            )
    surface = await _surface_or_404(store, surface_id)
    kwargs = {"interval": interval, "base": base, "index_every": index_every, "method": method, "crs": crs}
    if filled:
        kwargs["filled"] = True
    content = await run_in_threadpool(_contours, surface, kwargs)
    return Response(content, media_type="application/geo+json")


# ---------------------------------------------------------------- DEM

COG = "image/tiff; application=geotiff; profile=cloud-optimized"


def _dem(surface: Any, resolution: float | None, crs: str | None, max_cells: int, tmp_dir: Any) -> Any:
    """Write the COG to a temporary file (refused first if over the pixel limit)."""
    with client_errors():
        try:
            from breakline import rasters
        except ImportError as exc:
            raise Problem(501, "not-available", f"DEM export needs {exc.name}, not installed on this server") from exc
        spec = rasters.grid_spec(rasters.surface_bounds(surface, crs), resolution, None, snap=resolution is not None)
        h, w = spec.shape
        if h * w > max_cells:
            raise Problem(
                422,
                "too-many-pixels",
                f"query.resolution: {resolution} gives a {h} x {w} grid ({h * w} pixels), more than the limit "
                f"of {max_cells} (BREAKLINE_MAX_RASTER_CELLS)",
                title="Raster too large",
            )
        Path(tmp_dir).mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix="dem-", suffix=".tif", dir=tmp_dir)
        os.close(fd)
        try:
            surface.to_geotiff(tmp, resolution=resolution, crs=crs)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    return tmp


@router.get(
    "/{surface_id}/dem",
    summary="DEM as a Cloud-Optimized GeoTIFF",
    description=(
        "The surface sampled at pixel centres on a north-up grid, float32, nodata NaN outside the "
        "surface; `resolution` in the units of `crs` (default the surface's CRS; without a "
        "resolution about 1000 pixels on the long side). Streamed as a COG."
    ),
    responses={200: {"content": {COG: {}}}, **_problems(401, 404, 422, 501)},
    response_class=Response,
)
async def dem(
    surface_id: str,
    settings: SettingsDep,
    store: StoreDep,
    resolution: Annotated[
        float | None, Query(gt=0, allow_inf_nan=False, description="pixel size in `crs` units", examples=[1.0])
    ] = None,
    crs: Annotated[str | None, Query(description="CRS of the raster", examples=["EPSG:2056"])] = None,
) -> Response:
    await _record_or_404(store, surface_id)
    surface = await _surface_or_404(store, surface_id)
    tmp = await run_in_threadpool(_dem, surface, resolution, crs, settings.max_raster_cells, settings.data_dir / "tmp")

    def cleanup() -> None:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass

    return FileResponse(
        tmp,
        media_type=COG,
        filename=f"{surface_id}.tif",
        background=BackgroundTask(cleanup),
    )


# ---------------------------------------------------------------- mesh

MeshFormat = Literal["ply", "vtp", "stl", "obj", "landxml", "geojson"]

#: media type and file extension of each mesh format. PLY and VTP have no
#: registered media type: application/octet-stream (binary PLY; VTK XML
#: PolyData with appended binary data). STL and OBJ: the IANA ``model/``
#: types. LandXML has no registered type: application/xml.
MESH_TYPES: dict[str, tuple[str, str]] = {
    "ply": ("application/octet-stream", "ply"),
    "vtp": ("application/octet-stream", "vtp"),
    "stl": ("model/stl", "stl"),
    "obj": ("model/obj", "obj"),
    "landxml": ("application/xml", "xml"),
    "geojson": ("application/geo+json", "geojson"),
}


def _mesh(surface: Any, fmt: str, kwargs: dict[str, Any]) -> bytes:
    with client_errors():
        try:
            data = surface.mesh(fmt, **kwargs)
        except ImportError as exc:
            raise Problem(
                501, "not-available", f"format={fmt!r} needs {exc.name}, not installed on this server"
            ) from exc
    assert data is not None
    return bytes(data)


@router.get(
    "/{surface_id}/mesh",
    summary="The TIN as a mesh file",
    description=(
        "The surface's triangles (and only the vertices they use) as a file: `ply` (binary, float32, "
        "`application/octet-stream`), `vtp` (VTK XML PolyData, float64, `application/octet-stream`), "
        "`stl` (binary, float32, `model/stl`), `obj` (text, `model/obj`), `landxml` (LandXML 1.2 TIN "
        "with breaklines, `application/xml`) or `geojson` (one Polygon per triangle, WGS84 lon/lat when "
        "the surface has a CRS, `application/geo+json`). Coordinates in the surface's CRS except "
        "geojson. PLY and STL store float32: pass `offset=auto` to write ply/vtp/stl/obj coordinates "
        "relative to a local origin (the bounding box's lower-left corner rounded down to 1000 units). "
        "Sent as an attachment (`Content-Disposition`)."
    ),
    responses={
        200: {"content": {t: {} for t in dict.fromkeys(t for t, _ in MESH_TYPES.values())}},
        **_problems(401, 404, 422, 501),
    },
    response_class=Response,
)
async def mesh(
    surface_id: str,
    store: StoreDep,
    format: Annotated[MeshFormat, Query(description="the file format")],
    offset: Annotated[
        Literal["auto"] | None, Query(description="ply/vtp/stl/obj: write coordinates relative to a local origin")
    ] = None,
) -> Response:
    rec = await _record_or_404(store, surface_id)
    if offset is not None and format in ("landxml", "geojson"):
        raise Problem(
            422,
            "invalid-input",
            f"query.offset: not supported for format={format!r} (only ply, vtp, stl, obj)",
            title="Invalid input",
        )
    kwargs: dict[str, Any] = {}
    if offset is not None:
        kwargs["offset"] = offset
    if format == "landxml":
        kwargs["name"] = rec.name or "breakline"
    surface = await _surface_or_404(store, surface_id)
    content = await run_in_threadpool(_mesh, surface, format, kwargs)
    media_type, ext = MESH_TYPES[format]
    return Response(
        content,
        media_type=media_type,
        headers={"Content-Disposition": f'attachment; filename="{surface_id}.{ext}"'},
    )


# ---------------------------------------------------------------- preview

MIN_PREVIEW, MAX_PREVIEW = 16, 4000


def _preview(surface: Any, size: tuple[int, int]) -> bytes:
    with client_errors():
        return bytes(surface.preview(size=size))


@router.get(
    "/{surface_id}/preview.png",
    summary="A PNG picture of the surface",
    description=(
        "Shaded relief with contours, breaklines and lakes, `width` x `height` pixels "
        f"({MIN_PREVIEW}..{MAX_PREVIEW} each)."
    ),
    responses={200: {"content": {"image/png": {}}}, **_problems(401, 404, 422)},
    response_class=Response,
)
async def preview(
    surface_id: str,
    store: StoreDep,
    width: Annotated[int, Query(ge=MIN_PREVIEW, le=MAX_PREVIEW, description="pixels")] = 1200,
    height: Annotated[int, Query(ge=MIN_PREVIEW, le=MAX_PREVIEW, description="pixels")] = 900,
) -> Response:
    await _record_or_404(store, surface_id)
    surface = await _surface_or_404(store, surface_id)
    content = await run_in_threadpool(_preview, surface, (width, height))
    return Response(content, media_type="image/png")
