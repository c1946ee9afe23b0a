"""``/v1/surfaces/{id}/contours``, ``/dem``, ``/mesh`` and ``/preview.png``: products made from a stored surface.

Each is a cached resource (:mod:`breakline_api.products_cache`): built on
the first request, served as a file with validators and ranges after it.
A route checks the request, names the product (:class:`ProductSpec`, every
parameter with its default) and says how to build it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

import orjson
from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool

from breakline import Surface
from breakline.atomic import write_bytes_atomic
from breakline.crs import WGS84
from breakline.meshes import auto_offset, format_offset
from breakline.options import ElevationMethod, MeshFormat

from .. import operations
from ..deps import ProductsDep, SettingsDep, StoreDep
from ..errors import Problem
from ..http import COG, problems
from ..presenters import SURFACES_PATH
from ..products_cache import Builder, ProductSpec
from ..store import SurfaceRecord, SurfaceStore

router = APIRouter(prefix=SURFACES_PATH, tags=["surfaces"])

#: what every product's description ends with
CACHED = (
    " Built on the first request and kept (`BREAKLINE_PRODUCT_CACHE_BYTES`, least recently used go first): "
    "a strong `ETag` (the bytes' sha256), `Last-Modified`, `If-None-Match`/`If-Modified-Since` (304), "
    "`Range` (one or several: 206, `multipart/byteranges`), `If-Range`, HEAD."
)
#: how every GeoJSON product places its coordinates
GEOJSON_CRS = (
    "Coordinates per RFC 7946 by default: WGS84 longitude, latitude (in that order), no `crs` member, "
    "full double precision. `crs` asks for another CRS: that output is outside RFC 7946 and carries the "
    "GeoJSON 2008 `crs` member naming it (read by GDAL). A surface without a CRS keeps its planar "
    "coordinates, without a `crs` member (not RFC 7946 either: they cannot be placed on the globe)."
)
#: the ``crs`` query parameter of a GeoJSON product
CRS_QUERY = Query(
    description="CRS of the output coordinates (outside RFC 7946 unless WGS84); default WGS84 lon/lat",
    examples=["EPSG:32632"],
)
#: the conditional and range responses of a product
CACHE_RESPONSES: dict[int | str, dict[str, Any]] = {
    206: {"description": "the requested range(s) (`Range`)"},
    304: {"description": "not modified (`If-None-Match`, `If-Modified-Since`)"},
    **problems(416),
}


def _bytes_builder(store: SurfaceStore, surface_id: str, make: Callable[..., bytes], *args: Any) -> Builder:
    """A product builder writing ``make(surface, *args)`` (bytes) atomically."""

    def build(path: Path) -> None:
        write_bytes_atomic(path, make(operations.stored_surface(store, surface_id), *args))

    return build


# ---------------------------------------------------------------- contours


def _output_crs(rec: SurfaceRecord, crs: str | None) -> str | None:
    """The output CRS of a GeoJSON product as its key names it: the default spelled out (WGS84, or none without a CRS)."""
    if crs is not None:
        return crs
    return WGS84 if rec.crs is not None else None


def _contours(surface: Surface, kwargs: dict[str, Any], max_bytes: int) -> bytes:
    operations.check_contour_answer(surface, kwargs, max_bytes, "BREAKLINE_MAX_RESPONSE_BYTES", "query.interval")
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
        "LineStrings with properties `elevation`, `index`, `closed`, `length` (geodesic metres in lon/lat, "
        "else planar in the output CRS's units). "
        + GEOJSON_CRS
        + " An answer estimated over `BREAKLINE_MAX_RESPONSE_BYTES` is refused "
        "(413) before tracing: ask for it as a job (`POST /v1/jobs`, type `contours`)." + CACHED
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
        **CACHE_RESPONSES,
        **problems(401, 404, 413, 422, 501),
    },
    response_class=Response,
)
async def contours(
    request: Request,
    surface_id: str,
    settings: SettingsDep,
    store: StoreDep,
    products: ProductsDep,
    interval: Annotated[float, Query(gt=0, allow_inf_nan=False, description="spacing of the levels (z units)")],
    base: Annotated[float, Query(allow_inf_nan=False, description="the level the interval counts from")] = 0.0,
    index_every: Annotated[int | None, Query(ge=1, description="mark every k-th level as index")] = None,
    method: Annotated[ElevationMethod, Query(description="tin: exact; raster: on a grid")] = ElevationMethod.TIN,
    crs: Annotated[str | None, CRS_QUERY] = None,
    filled: Annotated[
        bool,
        Query(description="filled bands between levels (Polygon/MultiPolygon, elevation_min/max); tin only"),
    ] = False,
) -> Response:
    rec = await run_in_threadpool(operations.stored_record, store, surface_id)
    operations.check_contour_levels(rec.z_range, interval, base, "query.interval")
    kwargs: dict[str, Any] = {
        "interval": interval,
        "base": base,
        "index_every": index_every,
        "method": method.value,
        "crs": crs,
    }
    if filled:
        kwargs["filled"] = True
    params = {**kwargs, "filled": filled, "crs": _output_crs(rec, crs)}
    spec = ProductSpec(rec, "contours", params, "geojson", "application/geo+json")
    build = _bytes_builder(store, surface_id, _contours, kwargs, settings.max_response_bytes)
    return await products.respond(request, spec, build)


# ---------------------------------------------------------------- DEM


@router.get(
    "/{surface_id}/dem",
    summary="DEM as a Cloud-Optimized GeoTIFF",
    description=(
        "The surface sampled at pixel centres on a north-up grid, float32, nodata NaN outside the "
        "surface; `resolution` in the units of `crs` (default the surface's CRS; without a "
        "resolution about 1000 pixels on the long side). A COG: a GIS client reads a window with a few "
        "ranges (GDAL `/vsicurl/`)." + CACHED
    ),
    responses={200: {"content": {COG: {}}}, **CACHE_RESPONSES, **problems(401, 404, 422, 501)},
    response_class=Response,
)
async def dem(
    request: Request,
    surface_id: str,
    settings: SettingsDep,
    store: StoreDep,
    products: ProductsDep,
    resolution: Annotated[
        float | None, Query(gt=0, allow_inf_nan=False, description="pixel size in `crs` units", examples=[1.0])
    ] = None,
    crs: Annotated[str | None, Query(description="CRS of the raster", examples=["EPSG:2056"])] = None,
) -> Response:
    rec = await run_in_threadpool(operations.stored_record, store, surface_id)

    def build(path: Path) -> None:  # to_geotiff writes atomically (temporary file + rename)
        surface = operations.stored_surface(store, surface_id)
        operations.write_dem(surface, path, resolution, crs, settings.max_raster_cells, "query.resolution")

    disposition = {"Content-Disposition": f'attachment; filename="{surface_id}.tif"'}
    spec = ProductSpec(rec, "dem", {"resolution": resolution, "crs": crs}, "tif", COG, disposition)
    return await products.respond(request, spec, build)


# ---------------------------------------------------------------- mesh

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


#: the response header recording ``offset=auto``
OFFSET_HEADER = "X-Breakline-Offset"


def _invalid(detail: str) -> Problem:
    return Problem(422, "invalid-input", detail, title="Invalid input")


def _mesh(surface: Surface, fmt: str, kwargs: dict[str, Any]) -> bytes:
    try:
        data = surface.mesh(fmt, **kwargs)
    except ImportError as exc:
        raise Problem(501, "not-available", f"format={fmt!r} needs {exc.name}, not installed on this server") from exc
    assert data is not None
    return bytes(data)


@router.get(
    "/{surface_id}/mesh",
    summary="The TIN as a mesh file",
    description=(
        "The surface's triangles (and only the vertices they use) as a file: `ply` (binary, "
        "`application/octet-stream`), `vtp` (VTK XML PolyData, float64, `application/octet-stream`), "
        "`stl` (binary, float32, `model/stl`), `obj` (text, shortest exact decimals, `model/obj`), `landxml` "
        "(LandXML 1.2 TIN with breaklines, `application/xml`) or `geojson` (one Polygon per triangle, "
        "`application/geo+json`). Coordinates in the surface's CRS except geojson. Never rounded by more "
        "than 1 mm: PLY is `property float` x, y, z where float32 keeps them within 1 mm and `property "
        "double` where it would not (UTM coordinates); STL is float32 by its specification, so an STL "
        "that float32 would move by more than 1 mm is refused (422) unless `offset=auto`. `offset=auto` "
        "writes ply/vtp/stl/obj coordinates relative to a local origin (the lower-left corner of the "
        "triangles' bounding box rounded down to 1000 units, z 0), recorded in the file (PLY `comment "
        "offset x y z`, OBJ `# offset x y z`, the STL header `breakline offset x,y,z`, VTP field data "
        "`offset`) and in the response header `X-Breakline-Offset: x,y,z`: add it back for the surface's "
        "coordinates. geojson: " + GEOJSON_CRS + " Sent as an attachment (`Content-Disposition`)." + CACHED
    ),
    responses={
        200: {
            "content": {t: {} for t in dict.fromkeys(t for t, _ in MESH_TYPES.values())},
            "headers": {
                OFFSET_HEADER: {
                    "description": "with `offset=auto`: the x,y,z subtracted from the coordinates",
                    "schema": {"type": "string", "example": "440000.0,5204000.0,0.0"},
                }
            },
        },
        **CACHE_RESPONSES,
        **problems(401, 404, 422, 501),
    },
    response_class=Response,
)
async def mesh(
    request: Request,
    surface_id: str,
    store: StoreDep,
    products: ProductsDep,
    format: Annotated[MeshFormat, Query(description="the file format")],
    offset: Annotated[
        Literal["auto"] | None,
        Query(description="ply/vtp/stl/obj: write coordinates relative to a local origin (recorded)"),
    ] = None,
    crs: Annotated[str | None, CRS_QUERY] = None,
) -> Response:
    rec = await run_in_threadpool(operations.stored_record, store, surface_id)
    if offset is not None and format in (MeshFormat.LANDXML, MeshFormat.GEOJSON):
        raise _invalid(f"query.offset: not supported for format={format.value!r} (only ply, vtp, stl, obj)")
    if crs is not None and format != MeshFormat.GEOJSON:
        raise _invalid(f"query.crs: applies to format=geojson only, not to {format.value!r}")
    kwargs: dict[str, Any] = {}
    headers = {}
    if offset is not None:
        kwargs["offset"] = offset
        xmin, ymin = rec.bbox[:2] if rec.bbox else (0.0, 0.0)
        headers[OFFSET_HEADER] = format_offset(auto_offset(xmin, ymin), ",")
    if format == MeshFormat.LANDXML:
        kwargs["name"] = rec.name or "breakline"
    params: dict[str, Any] = {"format": format, "offset": offset}
    if format == MeshFormat.GEOJSON:
        kwargs["crs"] = crs
        params["crs"] = _output_crs(rec, crs)
    media_type, ext = MESH_TYPES[format]
    headers["Content-Disposition"] = f'attachment; filename="{surface_id}.{ext}"'
    spec = ProductSpec(rec, "mesh", params, ext, media_type, headers)
    return await products.respond(request, spec, _bytes_builder(store, surface_id, _mesh, format.value, kwargs))


# ---------------------------------------------------------------- preview

MIN_PREVIEW, MAX_PREVIEW = 16, 4000


def _preview(surface: Surface, size: tuple[int, int]) -> bytes:
    return bytes(surface.preview(size=size))


@router.get(
    "/{surface_id}/preview.png",
    summary="A PNG picture of the surface",
    description=(
        "Shaded relief with contours, breaklines and lakes, `width` x `height` pixels "
        f"({MIN_PREVIEW}..{MAX_PREVIEW} each, at most `BREAKLINE_MAX_PREVIEW_PIXELS` in all)." + CACHED
    ),
    responses={200: {"content": {"image/png": {}}}, **CACHE_RESPONSES, **problems(401, 404, 422)},
    response_class=Response,
)
async def preview(
    request: Request,
    surface_id: str,
    settings: SettingsDep,
    store: StoreDep,
    products: ProductsDep,
    width: Annotated[int, Query(ge=MIN_PREVIEW, le=MAX_PREVIEW, description="pixels")] = 1200,
    height: Annotated[int, Query(ge=MIN_PREVIEW, le=MAX_PREVIEW, description="pixels")] = 900,
) -> Response:
    operations.check_preview_pixels(width, height, settings.max_preview_pixels, "query.width, query.height")
    rec = await run_in_threadpool(operations.stored_record, store, surface_id)
    spec = ProductSpec(rec, "preview", {"width": width, "height": height}, "png", "image/png")
    return await products.respond(request, spec, _bytes_builder(store, surface_id, _preview, (width, height)))
