"""Between HTTP bodies and :mod:`breakline`: parse, check limits, build, summarise.

Blocking functions (JSON parsing of large bodies, triangulation): call them
from a worker thread (``run_in_threadpool``), never on the event loop.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import json
from datetime import UTC, datetime
from typing import Any

import numpy as np
import orjson

from .errors import Problem, client_errors

__all__ = [
    "build_surface",
    "count_positions",
    "crs_string",
    "parse_json",
    "rfc3339_now",
    "summary",
]


def parse_json(body: bytes, what: str = "request body") -> Any:
    """JSON from bytes; 400 problem naming line and column if it is not JSON.

    orjson first (fast); if it refuses, the stdlib parser, which also takes
    ``NaN``/``Infinity`` tokens, so that non-finite coordinates are reported
    by the GeoJSON reader with their feature and coordinate index.
    """
    if not body.strip():
        raise Problem(400, "invalid-json", f"{what} is empty; expected a JSON document", title="Invalid JSON")
    try:
        return orjson.loads(body)
    except orjson.JSONDecodeError:
        pass
    try:
        return json.loads(body)
    except UnicodeDecodeError as exc:
        raise Problem(400, "invalid-json", f"{what} is not UTF-8: {exc}", title="Invalid JSON") from None
    except json.JSONDecodeError as exc:
        raise Problem(
            400,
            "invalid-json",
            f"{what} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno} (byte {exc.pos})",
            title="Invalid JSON",
        ) from None
    except RecursionError:
        raise Problem(400, "invalid-json", f"{what} is nested too deeply", title="Invalid JSON") from None


def count_positions(obj: Any) -> int:
    """Number of coordinate positions in a GeoJSON object (malformed parts are skipped).

    Counting only: validation is the reader's job.
    """
    n = 0
    stack: list[Any] = [obj]
    while stack:
        o = stack.pop()
        if isinstance(o, dict):
            t = o.get("type")
            if t == "FeatureCollection":
                feats = o.get("features")
                if isinstance(feats, list):
                    stack.extend(feats)
            elif t == "Feature":
                stack.append(o.get("geometry"))
            elif t == "GeometryCollection":
                geoms = o.get("geometries")
                if isinstance(geoms, list):
                    stack.extend(geoms)
            else:
                coords = o.get("coordinates")
                if isinstance(coords, list):
                    stack.append(("coords", coords))
        elif isinstance(o, tuple):
            coords = o[1]
            if coords and not isinstance(coords[0], list):
                n += 1  # a position
            else:
                stack.extend(("coords", c) for c in coords if isinstance(c, list))
    return n


def build_surface(obj: Any, options: dict[str, Any]) -> Any:
    """``Surface.from_geojson`` with the stored options (``crs`` + build options)."""
    from breakline import Surface

    opts = dict(options)
    crs = opts.pop("crs", None)
    with client_errors():
        if not isinstance(obj, dict):
            raise Problem(
                422,
                "invalid-geojson",
                f"request body: expected a GeoJSON FeatureCollection object, got a JSON {type(obj).__name__}",
                title="Invalid GeoJSON",
            )
        return Surface.from_geojson(obj, crs=crs, **opts)


@functools.cache
def _malloc_trim() -> Any:
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name).malloc_trim if name else None
    except (OSError, AttributeError):  # not glibc
        return None


def give_back_free_memory() -> None:
    """Return the heap's free pages to the OS (glibc's malloc_trim; a no-op elsewhere).

    Call it after a build, once its temporaries are gone: the parsed body's
    Python objects and the triangulation's buffers are freed then, but glibc
    keeps their pages, so a worker that built a big surface would stay
    hundreds of MB larger than one that only loaded it.
    """
    trim = _malloc_trim()
    if trim is not None:
        trim(0)


def rebuild(source: bytes, options: dict[str, Any]) -> Any:
    """Store builder: the surface from its stored request body and options."""
    return build_surface(parse_json(source), options)


def crs_string(crs: Any) -> str | None:
    """``"EPSG:n"`` when the CRS is an EPSG one, else its WKT2; None for no CRS."""
    if crs is None:
        return None
    code = crs.to_epsg()
    if code is not None:
        return f"EPSG:{code}"
    return str(crs.to_wkt())


def rfc3339_now() -> str:
    return datetime.now(UTC).isoformat(timespec="microseconds").replace("+00:00", "Z")


def summary(surface: Any) -> dict[str, Any]:
    """Counts, bbox and z range of a surface (of the vertices its triangles use)."""
    tris = np.asarray(surface.triangles)
    bbox = z_range = None
    if tris.shape[0]:
        v = np.asarray(surface.vertices)[np.unique(tris)]
        lo, hi = v.min(axis=0), v.max(axis=0)
        bbox = [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])]
        z_range = [float(lo[2]), float(hi[2])]
    return {
        "crs": crs_string(surface.crs),
        "vertices": int(surface.vertices.shape[0]),
        "triangles": int(tris.shape[0]),
        "constrained_edges": int(surface.constrained_edges.shape[0]),
        "bbox": bbox,
        "z_range": z_range,
        "warnings": list(surface.warnings),
    }
