"""Request and response bodies (pydantic v2), with OpenAPI examples."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictFloat

from breakline.options import CrossingZ, DuplicateZ, ElevationMethod, Engine

__all__ = [
    "ELEVATIONS_EXAMPLES",
    "GEOJSON_EXAMPLE",
    "PROFILE_EXAMPLE",
    "BuildOptions",
    "BuildParams",
    "ContoursParams",
    "DemParams",
    "ElevationsRequest",
    "ElevationsResponse",
    "Health",
    "JobPublic",
    "JobRequest",
    "JobsPublic",
    "ProblemDetails",
    "SurfaceCounts",
    "SurfacePublic",
    "SurfacesPublic",
]

GEOJSON_EXAMPLE: dict[str, Any] = {
    "type": "FeatureCollection",
    "crs": {"type": "name", "properties": {"name": "EPSG:2056"}},
    "features": [
        {
            "type": "Feature",
            "properties": {"role": "survey"},
            "geometry": {
                "type": "MultiPoint",
                "coordinates": [[0, 0, 10.0], [100, 0, 12.0], [100, 100, 15.0], [0, 100, 11.0], [50, 50, 9.5]],
            },
        },
        {
            "type": "Feature",
            "properties": {"role": "breakline"},
            "geometry": {"type": "LineString", "coordinates": [[10, 10, 10.2], [90, 90, 14.1]]},
        },
        {
            "type": "Feature",
            "properties": {"role": "lake", "elevation": 9.0},
            "geometry": {"type": "Polygon", "coordinates": [[[40, 55], [60, 55], [50, 70], [40, 55]]]},
        },
    ],
}


#: elevations request bodies: in the surface's CRS, and in lon/lat
ELEVATIONS_EXAMPLES: list[dict[str, Any]] = [
    {"points": [[2600010.0, 1200020.0], [2600050.5, 1200075.25]]},
    {"points": [[8.216, 46.999]], "crs": "EPSG:4326", "method": "linear"},
]

PROFILE_EXAMPLE: dict[str, Any] = {
    "line": {"type": "LineString", "coordinates": [[2600010.0, 1200020.0], [2600500.0, 1200300.0]]},
    "spacing": 10.0,
}


class SurfaceCounts(BaseModel):
    vertices: int = Field(description="vertices of the TIN (survey points, constraint vertices, crossings)")
    triangles: int = Field(description="triangles inside the surface")
    constrained_edges: int = Field(description="breakline, shore and boundary edges")


class SurfacePublic(BaseModel):
    """Metadata of a stored surface."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "id": "3f2b8c0e9a1d4b7c8e6f5a4b3c2d1e0f",
                    "name": "synthetic valley",
                    "created": "2025-01-31T12:00:00.000000Z",
                    "crs": "EPSG:32632",
                    "counts": {"vertices": 1842, "triangles": 3236, "constrained_edges": 387},
                    "bbox": [440180.1, 5205050.3, 441010.4, 5205720.9],
                    "z_range": [452.1, 590.3],
                    "warnings": ["point_in_lake: feature 0 (survey), coordinate 25 ... lies inside lake feature 7"],
                    "options": {"duplicate_z": "mean", "crossing_z": "first"},
                }
            ]
        }
    )

    id: str = Field(description="surface id (32 hex digits)")
    name: str | None = Field(default=None, description="the FeatureCollection's `name` member, if any")
    created: str = Field(description="creation time, RFC 3339 (UTC)")
    crs: str | None = Field(description='working CRS: "EPSG:n", else WKT2; null for planar data without a CRS')
    counts: SurfaceCounts
    bbox: list[float] | None = Field(description="[min x, min y, max x, max y] of the triangles, in `crs`")
    z_range: list[float] | None = Field(description="[min z, max z] of the triangles' vertices")
    warnings: list[str] = Field(description="every conflict resolved while building")
    options: dict[str, Any] = Field(description="the build options and input `crs` the surface was built with")
    damaged: str | None = Field(
        default=None,
        description="why neither stored file gives the surface, once a load on this server found so "
        "(its operations then answer 500 surface-damaged); null otherwise",
    )


class SurfacesPublic(BaseModel):
    data: list[SurfacePublic]
    count: int = Field(description="total number of stored surfaces")


class ElevationsRequest(BaseModel):
    """Points to evaluate the surface at."""

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        json_schema_extra={"examples": [*ELEVATIONS_EXAMPLES]},
    )

    # strict: "5" and true are not numbers (lax pydantic took them as 5.0 and 1.0)
    points: list[tuple[StrictFloat, StrictFloat]] = Field(description="[x, y] pairs (finite numbers)")
    crs: str | None = Field(default=None, description="CRS of the points; default the surface's CRS")
    method: str = Field(default="linear", description='"linear" (in the containing triangle)')


class LineString(BaseModel):
    """A GeoJSON LineString (RFC 7946); extra coordinates (z) are ignored."""

    model_config = ConfigDict(extra="allow", allow_inf_nan=False)

    type: Literal["LineString"]
    coordinates: list[Annotated[list[StrictFloat], Field(min_length=2)]] = Field(
        min_length=2, description="[x, y] (or [x, y, z]) positions"
    )


class ProfileRequest(BaseModel):
    """A line to sample the surface along."""

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        json_schema_extra={"examples": [PROFILE_EXAMPLE]},
    )

    line: LineString
    spacing: float | None = Field(default=None, gt=0, description="extra samples every `spacing` (surface units)")
    crs: str | None = Field(default=None, description="CRS of the line and of the returned x, y; default the surface's")
    method: str = Field(default="linear", description='"linear" or "natural_neighbor"')


class ProfileResponse(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={"examples": [{"distance": [0.0, 4.2], "x": [1.0, 4.0], "y": [2.0, 5.0], "z": [12.5, None]}]}
    )

    distance: list[float] = Field(description="distance along the line (geodesic metres for a lon/lat crs)")
    x: list[float]
    y: list[float]
    z: list[float | None] = Field(description="null outside the surface")


class ElevationsResponse(BaseModel):
    model_config = ConfigDict(json_schema_extra={"examples": [{"z": [12.25, None]}]})

    z: list[float | None] = Field(description="z at each point, in order; null outside the surface")


class ProblemDetails(BaseModel):
    """An error (RFC 9457, `application/problem+json`)."""

    model_config = ConfigDict(
        extra="allow",
        json_schema_extra={
            "examples": [
                {
                    "type": "urn:breakline:problem:invalid-input",
                    "title": "Invalid input",
                    "status": 422,
                    "detail": "feature 0 (survey), coordinate 5 (8.2, nan, 455.3): coordinate is NaN or infinite",
                    "instance": "/v1/surfaces",
                }
            ]
        },
    )

    type: str
    title: str
    status: int
    detail: str
    instance: str


class Health(BaseModel):
    status: str = Field(examples=["ok"])
    version: str = Field(examples=["0.1.0"])


# ---------------------------------------------------------------- jobs


class ContoursParams(BaseModel):
    """``type: contours``: the query parameters of ``GET /v1/surfaces/{id}/contours``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    interval: float = Field(gt=0, description="spacing of the levels (z units)")
    base: float = Field(default=0.0, description="the level the interval counts from")
    index_every: int | None = Field(default=None, ge=1, description="mark every k-th level as index")
    method: ElevationMethod = Field(default=ElevationMethod.TIN, description="tin: exact; raster: on a grid")
    crs: str | None = Field(
        default=None,
        description=(
            "CRS of the output coordinates; default WGS84 lon/lat (RFC 7946, no `crs` member); another CRS is "
            "outside RFC 7946 and adds the `crs` member"
        ),
    )


class DemParams(BaseModel):
    """``type: dem``: the query parameters of ``GET /v1/surfaces/{id}/dem``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    resolution: float | None = Field(default=None, gt=0, description="pixel size in `crs` units")
    crs: str | None = Field(default=None, description="CRS of the raster")


class BuildOptions(BaseModel):
    """The build options (the query parameters of ``POST /v1/surfaces``)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    crs: str | None = None
    duplicate_z: DuplicateZ = DuplicateZ.MEAN
    crossing_z: CrossingZ = CrossingZ.FIRST
    crossing_tolerance: float = Field(default=1e-3, ge=0)
    shore_distance: float | None = Field(default=None, ge=0)
    max_edge_length: float | None = Field(default=None, gt=0)
    engine: Engine = Engine.AUTO


class BuildParams(BaseModel):
    """``type: build``: the FeatureCollection and the build options."""

    model_config = ConfigDict(extra="forbid")

    geojson: dict[str, Any] = Field(description="the GeoJSON FeatureCollection (as for POST /v1/surfaces)")
    options: BuildOptions = Field(default_factory=BuildOptions)


class JobRequest(BaseModel):
    """A job to run in the background."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"type": "contours", "surface": "3f2b8c0e9a1d4b7c8e6f5a4b3c2d1e0f", "params": {"interval": 5}},
                {"type": "dem", "surface": "3f2b8c0e9a1d4b7c8e6f5a4b3c2d1e0f", "params": {"resolution": 1.0}},
                {"type": "build", "params": {"geojson": GEOJSON_EXAMPLE, "options": {"duplicate_z": "mean"}}},
            ]
        },
    )

    type: Literal["contours", "dem", "build"]
    surface: str | None = Field(default=None, description="the surface (contours, dem); none for build")
    params: dict[str, Any] = Field(default_factory=dict, description="parameters of the job type")


class JobPublic(BaseModel):
    """A job's state."""

    id: str = Field(description="job id (32 hex digits)")
    # echo and elevations: jobs of the OGC API processes (/ogcapi)
    type: Literal["contours", "dem", "build", "echo", "elevations"]
    surface: str | None = Field(description="the input surface (contours, dem)")
    params: dict[str, Any] = Field(description="the job's parameters (build: the options only)")
    status: Literal["queued", "running", "succeeded", "failed", "cancelled"]
    progress: float = Field(ge=0, le=1, description="fraction done, 0..1 (1 when succeeded)")
    stage: str | None = Field(default=None, description="what the job is doing (dem, cog, build, contours)")
    created: str = Field(description="RFC 3339 (UTC)")
    started: str | None = None
    finished: str | None = None
    cancel_requested: bool = Field(description="DELETE was called; the job stops at its next step")
    error: dict[str, Any] | None = Field(default=None, description="why it failed: a problem (RFC 9457)")
    result: str | None = Field(default=None, description="URL of the result, once succeeded")


class JobsPublic(BaseModel):
    data: list[JobPublic] = Field(description="the jobs, newest first")
    count: int = Field(description="total number of jobs (of the `status` asked for)")
