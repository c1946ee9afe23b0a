"""From a GeoJSON body to a :class:`breakline.Surface` and the summary its record stores.

Blocking functions (triangulation): call them from a worker thread
(``run_in_threadpool``), never on the event loop.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import re
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import pyproj

from breakline import Surface

from .errors import Problem
from .http import parse_json

__all__ = [
    "build_surface",
    "check_geojson_object",
    "count_positions",
    "count_positions_over",
    "crs_string",
    "give_back_free_memory",
    "rebuild",
    "summary",
]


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


# A JSON string, rewritten by _STRING_MARK: "coordinates" stays, a string with an escape becomes "\" (it may
# spell "coordinates"), every other string "" -- what is left outside strings is the document's structure.
_STRING = re.compile(rb'"(?:(coordinates)"|[^"\\]*(?:(\\).[^"\\]*)?(?:\\.[^"\\]*)*")', re.DOTALL)
_STRING_MARK = rb'"\1\2"'
_COORDINATES_KEYS = (b'"coordinates":[', b'"\\":[')
_JSON_BLANKS = b" \t\n\r"


def _key_openings(text: npt.NDArray[np.uint8]) -> npt.NDArray[np.int64]:
    """Indices in ``text`` of the ``[`` opening each ``coordinates`` member's value (sorted)."""
    quotes = np.flatnonzero(text == ord('"'))
    found = []
    for key in _COORDINATES_KEYS:
        q = quotes[quotes + len(key) <= text.size]
        hit = np.ones(q.size, dtype=bool)
        for i, byte in enumerate(key):
            hit &= text[q + i] == byte
        found.append(q[hit] + len(key) - 1)
    return np.sort(np.concatenate(found))


def count_positions_over(body: bytes, limit: int) -> int | None:
    """None if the GeoJSON ``body`` holds at most ``limit`` positions; else an upper bound of them (> ``limit``).

    Decided on the bytes, before parsing (which costs about 17 times the
    body's size in Python objects; this about 3 times: two rewritten copies
    of the bytes and index arrays of its brackets). A position
    (as :func:`count_positions` counts them) is a non-empty array, outside
    strings, whose first element is not an array, inside the value of a
    ``coordinates`` member: the count is all of those. It is
    :func:`count_positions` of the parsed body for GeoJSON, and more only
    when ``coordinates`` members also appear where the parsed count does
    not look (in properties, in a Feature) or a position holds arrays.

    Steps, each skipping the rest when it settles the question: a body
    shorter than ``limit + 1`` of the shortest positions (``[0],``); the
    non-empty innermost arrays of the whole body (positions, bboxes, arrays
    in properties); those inside ``coordinates`` values, whose ends are
    found by bracket depth. The arrays are indices of brackets only.
    """
    if len(body) < 4 * limit + 3:
        return None
    text = np.frombuffer(_STRING.sub(_STRING_MARK, body).translate(None, _JSON_BLANKS), dtype=np.uint8)
    opens = np.flatnonzero(text == ord("["))
    first = text[np.minimum(opens + 1, text.size - 1)]
    inner = opens[(first != ord("[")) & (first != ord("]"))]  # non-empty, first element not an array
    del first
    if inner.size <= limit:
        return None
    starts = _key_openings(text)
    if starts.size == 0:
        return None
    closes = np.flatnonzero(text == ord("]"))
    # depth after each "]"; a value opened at depth d ends at the first "]" after it that is back at d
    close_depth = np.searchsorted(opens, closes, "right") - np.arange(1, closes.size + 1)
    level = np.searchsorted(opens, starts) - np.searchsorted(closes, starts)
    span = np.int64(text.size + 1)
    at_levels = np.isin(close_depth, np.unique(level))
    keys = np.sort(close_depth[at_levels] * span + closes[at_levels])
    del close_depth, at_levels
    found = np.append(keys, -1)[np.searchsorted(keys, level * span + starts)]
    ends = np.where(found // span == level, found % span, text.size)  # never closed: to the end
    outer = ends > np.maximum.accumulate(np.concatenate([[-1], ends[:-1]]))  # drop values inside another
    n = int((np.searchsorted(inner, ends[outer], "right") - np.searchsorted(inner, starts[outer], "left")).sum())
    return n if n > limit else None


def check_geojson_object(obj: Any) -> dict[str, Any]:
    """``obj`` (a parsed body) if it is a JSON object; else the 422 problem."""
    if not isinstance(obj, dict):
        raise Problem(
            422,
            "invalid-geojson",
            f"request body: expected a GeoJSON FeatureCollection object, got a JSON {type(obj).__name__}",
            title="Invalid GeoJSON",
        )
    return obj


def build_surface(obj: Any, options: dict[str, Any]) -> Surface:
    """``Surface.from_geojson`` with the stored options (``crs`` + build options)."""
    opts = dict(options)
    crs = opts.pop("crs", None)
    return Surface.from_geojson(check_geojson_object(obj), crs=crs, **opts)


@functools.cache
def _malloc_trim() -> Callable[[int], int] | None:
    name = ctypes.util.find_library("c")
    if not name:
        return None
    try:
        trim: Callable[[int], int] = ctypes.CDLL(name).malloc_trim
    except (OSError, AttributeError):  # not glibc
        return None
    return trim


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


def rebuild(source: bytes, options: dict[str, Any]) -> Surface:
    """Store builder: the surface from its stored request body and options."""
    return build_surface(parse_json(source), options)


def crs_string(crs: pyproj.CRS | None) -> str | None:
    """``"EPSG:n"`` when the CRS is an EPSG one, else its WKT2; None for no CRS."""
    if crs is None:
        return None
    code = crs.to_epsg()
    if code is not None:
        return f"EPSG:{code}"
    return str(crs.to_wkt())


def summary(surface: Surface) -> dict[str, Any]:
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
