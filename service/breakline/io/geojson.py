"""The GeoJSON reader: a FeatureCollection or Feature (RFC 7946) -> :class:`SurfaceInput`."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import crs as _crs
from ..errors import InputError
from ..options import Role, values
from .model import FloatArray, Line, PointSet, Polygon, SurfaceInput, Where, shown
from .shapes import make_line, make_polygon, positions

if TYPE_CHECKING:
    import pyproj

__all__ = ["GeoJsonSource", "read_geojson"]

GeoJsonSource = Mapping[str, object] | str | bytes | bytearray | os.PathLike[str]
"""A parsed GeoJSON object, JSON text or bytes, or the path of a GeoJSON file."""

JsonObject = Mapping[str, object]

# The roles each geometry type may have; the first is the default.
_GEOMETRY_ROLES: dict[str, tuple[str, ...]] = {
    "Point": (Role.SURVEY.value,),
    "MultiPoint": (Role.SURVEY.value,),
    "LineString": (Role.BREAKLINE.value,),
    "MultiLineString": (Role.BREAKLINE.value,),
    "Polygon": (Role.LAKE.value, Role.BOUNDARY.value),
    "MultiPolygon": (Role.LAKE.value, Role.BOUNDARY.value),
}


def read_geojson(
    obj_or_path: GeoJsonSource, crs: _crs.CrsLike | None = None, *, default_crs: _crs.CrsLike | None = None
) -> SurfaceInput:
    """Read a GeoJSON FeatureCollection (RFC 7946) or a single Feature.

    Args:
        obj_or_path: a parsed dict, JSON text / bytes, or a file path.
        crs: the CRS of the coordinates. Default: the file's (GeoJSON 2008)
            ``crs`` member if present, else ``default_crs``.
        default_crs: the CRS of a file without a ``crs`` member; default
            WGS84 lon/lat as RFC 7946 says (another one states that the
            file is not RFC 7946 lon/lat).

    Raises:
        InputError: invalid structure, unknown role, missing lake elevation,
            NaN coordinates, unclosed or too short rings, unknown CRS.
    """
    obj, name = _load_json(obj_or_path)
    top = name or "GeoJSON"
    root, feats = _features(obj, top)
    fallback = default_crs if default_crs is not None else _crs.WGS84
    in_crs = _crs.as_crs(crs) if crs is not None else _geojson_crs(root, name) or _crs.as_crs(fallback)
    out = SurfaceInput(crs=in_crs)
    survey: list[tuple[int, FloatArray]] = []
    for i, feat in enumerate(feats):
        pos = _read_feature(feat, i, name, out)
        if pos is not None:
            survey.append((i, pos))
    if survey:
        out.points = _point_set(survey, name)
    return out


def _load_json(obj_or_path: GeoJsonSource) -> tuple[object, str | None]:
    """The parsed JSON and the file name (None for in-memory input)."""
    import orjson

    if isinstance(obj_or_path, Mapping):
        return obj_or_path, None
    if isinstance(obj_or_path, (bytes, bytearray)):
        data, name = bytes(obj_or_path), None
    elif isinstance(obj_or_path, str) and obj_or_path.lstrip().startswith("{"):
        data, name = obj_or_path.encode(), None
    elif isinstance(obj_or_path, (str, os.PathLike)):
        p = Path(obj_or_path)
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(f"cannot read GeoJSON file {str(p)!r}: {exc.strerror}") from None
        name = p.name
    else:
        raise InputError(f"expected a GeoJSON dict, JSON text or a path, got {type(obj_or_path).__name__}")
    try:
        return orjson.loads(data), name
    except orjson.JSONDecodeError as exc:
        raise InputError(f"{name or 'GeoJSON'}: invalid JSON: {exc}") from None


def _features(obj: object, top: str) -> tuple[JsonObject, list[object]]:
    """The GeoJSON object and its features (a lone Feature is a collection of one)."""
    if not isinstance(obj, Mapping) or "type" not in obj:
        raise InputError(f"{top}: not a GeoJSON object (no 'type' member)")
    if obj["type"] == "FeatureCollection":
        feats = obj.get("features")
        if not isinstance(feats, list):
            raise InputError(f"{top}: FeatureCollection 'features' must be an array")
        return obj, feats
    if obj["type"] == "Feature":
        return obj, [obj]
    raise InputError(f"{top}: expected a FeatureCollection or Feature, got type {shown(obj['type'])}")


def _geojson_crs(obj: JsonObject, name: str | None) -> pyproj.CRS | None:
    """The (pre-RFC 7946, GeoJSON 2008) ``crs`` member, if any."""
    member = obj.get("crs")
    if member is None:
        return None
    props = member.get("properties") if isinstance(member, Mapping) else None
    if not isinstance(props, Mapping) or "name" not in props:
        raise InputError(f"{name or 'GeoJSON'}: unsupported 'crs' member {shown(member)} (expected a named CRS)")
    return _crs.as_crs(props["name"])


def _read_feature(feat: object, i: int, name: str | None, out: SurfaceInput) -> FloatArray | None:
    """Add feature ``i``'s breaklines and polygons to ``out``; return its survey positions, if any."""
    top = name or "GeoJSON"
    props, geom = _feature_members(feat, i, name)
    if geom is None:
        out.warnings.append(f"{top}: feature {i} has no geometry; ignored")
        return None
    gtype = _geometry_type(geom, i, top)
    role = _role(props, gtype, i, top)
    where = Where(role, name, i)
    coords = geom.get("coordinates")
    if coords is None:
        raise InputError(f"{where.label()}: geometry has no 'coordinates'")
    if gtype in ("Point", "MultiPoint"):
        return _survey_positions([coords] if gtype == "Point" else coords, where)
    if gtype in ("LineString", "MultiLineString"):
        out.breaklines += _lines(coords, gtype, where)
    else:
        polys = _polygons(coords, gtype, where, props.get("elevation"))
        (out.lakes if role == Role.LAKE else out.boundaries).extend(polys)
    return None


def _feature_members(feat: object, i: int, name: str | None) -> tuple[JsonObject, JsonObject | None]:
    """A feature's ``properties`` (``{}`` when null) and ``geometry`` (None when null)."""
    top = name or "GeoJSON"
    if not isinstance(feat, Mapping) or feat.get("type") != "Feature":
        got = feat.get("type") if isinstance(feat, Mapping) else type(feat).__name__
        raise InputError(f"{top}: feature {i}: expected a Feature, got {shown(got)}")
    props = feat.get("properties") or {}
    if not isinstance(props, Mapping):
        raise InputError(f"{Where('feature', name, i).label()}: 'properties' must be an object or null")
    geom = feat.get("geometry")
    if geom is None:
        return props, None
    if not isinstance(geom, Mapping) or "type" not in geom:
        raise InputError(f"{top}: feature {i}: 'geometry' must be a geometry object or null")
    return props, geom


def _geometry_type(geom: JsonObject, i: int, top: str) -> str:
    """The geometry's type, one of :data:`_GEOMETRY_ROLES`."""
    gtype = geom["type"]
    if not isinstance(gtype, str) or gtype not in _GEOMETRY_ROLES:  # a list or object is unhashable
        raise InputError(
            f"{top}: feature {i}: unsupported geometry type {shown(gtype)} "
            "(expected Point, MultiPoint, LineString, MultiLineString, Polygon or MultiPolygon)"
        )
    return gtype


def _role(props: JsonObject, gtype: str, i: int, top: str) -> str:
    """``properties.role``, or the geometry type's default (polygons have none)."""
    role = props.get("role")
    if role is None:
        if gtype in ("Polygon", "MultiPolygon"):
            raise InputError(f"{top}: feature {i}: a {gtype} needs properties.role 'lake' or 'boundary'")
        role = _GEOMETRY_ROLES[gtype][0]
    if role not in values(Role):
        raise InputError(f"{top}: feature {i}: unknown role {shown(role)} (expected one of {', '.join(values(Role))})")
    if role not in _GEOMETRY_ROLES[gtype]:
        raise InputError(f"{top}: feature {i}: role {role!r} cannot be a {gtype}")
    return role


def _survey_positions(coords: object, where: Where) -> FloatArray:
    """The positions of a Point / MultiPoint, which must have z."""
    pos = positions(coords, where)
    if pos.shape[0] and pos.shape[1] < 3:
        raise InputError(f"{where.label(0, pos[0].tolist())}: survey point has no z")
    return pos


def _lines(coords: object, gtype: str, where: Where) -> list[Line]:
    """The breaklines of a LineString (one) or MultiLineString (one per part)."""
    if gtype == "LineString":
        return [make_line(positions(coords, where), where)]
    if not isinstance(coords, list):
        raise InputError(f"{where.label()}: MultiLineString coordinates must be an array of lines")
    return [make_line(positions(part, wk), wk) for wk, part in _parts(coords, where)]


def _polygons(coords: object, gtype: str, where: Where, elevation: object) -> list[Polygon]:
    """The polygons of a Polygon (one) or MultiPolygon (one per part); linear rings must be closed."""
    if gtype == "Polygon":
        return [make_polygon(coords, where, elevation, closed_required=True)]
    if not isinstance(coords, list):
        raise InputError(f"{where.label()}: MultiPolygon coordinates must be an array of polygons")
    return [make_polygon(pc, wk, elevation, closed_required=True) for wk, pc in _parts(coords, where)]


def _parts(coords: list[object], where: Where) -> list[tuple[Where, object]]:
    """Each part of a Multi* geometry with its :class:`Where`."""
    return [(replace(where, part=k), part) for k, part in enumerate(coords)]


def _point_set(survey: list[tuple[int, FloatArray]], name: str | None) -> PointSet:
    """One :class:`PointSet` from each feature's (index, positions)."""
    xyz = np.concatenate([pos for _, pos in survey])
    n = xyz.shape[0]
    return PointSet(
        xyz,
        np.zeros(n, dtype=np.int64),
        np.concatenate([np.full(pos.shape[0], i, dtype=np.int64) for i, pos in survey]),
        np.concatenate([np.arange(pos.shape[0], dtype=np.int64) for _, pos in survey]),
        [(name, "geojson")],
    )
