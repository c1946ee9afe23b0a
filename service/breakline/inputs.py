"""Readers: GeoJSON, CSV/XYZ text, LAS/LAZ and numpy arrays -> :class:`SurfaceInput`.

Readers only parse and validate; they compute nothing (the surface is built
by :mod:`breakline.surface`). Every error is an :class:`~breakline.InputError`
whose message says where: source, feature index, part / ring, coordinate
index and the coordinate.

Roles (GeoJSON ``properties.role``; default by geometry type):

``survey``
    Point, MultiPoint (the default for points): measured x, y, z. z required.
``breakline``
    LineString, MultiLineString (the default for lines): a hard breakline.
    All vertices 3D (their z is used) or all 2D (draped on the surface).
``lake``
    Polygon, MultiPolygon: a water body at ``properties.elevation``, or at
    the z of its outer ring (which must then be constant). Holes are islands.
``boundary``
    Polygon, MultiPolygon: the survey limit; holes are voids.

Polygons have no default role. Coordinates are kept as given (in the input
CRS); :func:`to_crs` projects a :class:`SurfaceInput` to the working CRS.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from . import crs as _crs
from .errors import InputError

if TYPE_CHECKING:
    import pyproj

__all__ = [
    "Line",
    "PointSet",
    "Polygon",
    "SurfaceInput",
    "Where",
    "check_lonlat",
    "from_arrays",
    "merge",
    "read_file",
    "read_geojson",
    "read_las",
    "read_points_text",
    "to_crs",
]

Role = Literal["survey", "breakline", "lake", "boundary"]
ROLES: tuple[str, ...] = ("survey", "breakline", "lake", "boundary")
FloatArray = npt.NDArray[np.float64]

_GEOMETRY_ROLES: dict[str, tuple[str, ...]] = {
    "Point": ("survey",),
    "MultiPoint": ("survey",),
    "LineString": ("breakline",),
    "MultiLineString": ("breakline",),
    "Polygon": ("lake", "boundary"),
    "MultiPolygon": ("lake", "boundary"),
}


# --------------------------------------------------------------------------
# Data model
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Where:
    """Where an input item came from, for messages and diagnostics.

    Attributes:
        role: the item's role.
        source: file name, or None for in-memory input.
        feature: feature index in the FeatureCollection, or index in the
            argument list (``container``) for array input.
        container: name of the array argument (``"breaklines"``), or None
            for GeoJSON.
        part: index of the part of a Multi* geometry, else None.
        ring: ring index in a polygon (0 outer, then holes), else None.
    """

    role: str
    source: str | None = None
    feature: int | None = None
    container: str | None = None
    part: int | None = None
    ring: int | None = None

    def label(self, coordinate: int | None = None, xy: Sequence[float] | None = None) -> str:
        """``"valley.geojson: feature 3 (lake), ring 0, coordinate 7 (1.0, 2.0)"``."""
        bits: list[str] = []
        if self.container is not None:
            bits.append(f"{self.container}[{self.feature}]" if self.feature is not None else self.container)
        elif self.feature is not None:
            bits.append(f"feature {self.feature} ({self.role})")
        else:
            bits.append(self.role)
        if self.part is not None:
            bits.append(f"part {self.part}")
        if self.ring is not None:
            bits.append(f"ring {self.ring}" + (" (outer)" if self.ring == 0 else " (hole)"))
        if coordinate is not None:
            c = f"coordinate {coordinate}"
            if xy is not None:
                c += " (" + ", ".join(f"{float(v):.10g}" for v in xy) + ")"
            bits.append(c)
        text = ", ".join(bits)
        return f"{self.source}: {text}" if self.source else text

    def properties(self, coordinate: int | None = None) -> dict[str, Any]:
        """The location as GeoJSON properties (for diagnostics)."""
        return {
            "role": self.role,
            "source": self.source,
            "feature": self.feature,
            "part": self.part,
            "ring": self.ring,
            "coordinate": coordinate,
        }


@dataclass
class PointSet:
    """Survey points with where each came from.

    Attributes:
        xyz: (n, 3) float64.
        source: (n,) int, index into ``sources``.
        feature: (n,) int, feature / list index, -1 when the source has none
            (text, LAS, an xyz array).
        coordinate: (n,) int, coordinate index within the feature (GeoJSON,
            0 for a Point), row index (arrays, LAS), or 1-based line number
            (CSV/XYZ).
        sources: (name or None, style) per source; style is ``"geojson"``,
            ``"array"``, ``"text"`` or ``"las"``.
    """

    xyz: FloatArray
    source: npt.NDArray[np.int64]
    feature: npt.NDArray[np.int64]
    coordinate: npt.NDArray[np.int64]
    sources: list[tuple[str | None, str]]

    @classmethod
    def empty(cls) -> PointSet:
        e = np.empty(0, dtype=np.int64)
        return cls(np.empty((0, 3)), e, e.copy(), e.copy(), [])

    def __len__(self) -> int:
        return int(self.xyz.shape[0])

    def where(self, i: int) -> tuple[Where, int]:
        """The :class:`Where` of point ``i`` and its coordinate index."""
        name, style = self.sources[int(self.source[i])]
        f = int(self.feature[i])
        if style == "array":
            return Where("survey", name, None, "points"), int(self.coordinate[i])
        return Where("survey", name, f if f >= 0 else None), int(self.coordinate[i])

    def label(self, i: int) -> str:
        name, style = self.sources[int(self.source[i])]
        c = int(self.coordinate[i])
        xyz = ", ".join(f"{float(v):.10g}" for v in self.xyz[i])
        if style == "text":
            return f"{name}: line {c} ({xyz})"
        if style == "las":
            return f"{name}: point {c} ({xyz})"
        w, c = self.where(i)
        return w.label(c, self.xyz[i].tolist())

    def subset(self, keep: npt.NDArray[np.bool_] | npt.NDArray[np.intp]) -> PointSet:
        return PointSet(
            self.xyz[keep], self.source[keep], self.feature[keep], self.coordinate[keep], self.sources
        )


@dataclass
class Line:
    """A breakline: (k, 2) xy, optional (k,) z (None when 2D, to be draped)."""

    xy: FloatArray
    z: FloatArray | None
    where: Where
    coordinate: npt.NDArray[np.int64]  # original coordinate index of each vertex


@dataclass
class Polygon:
    """A lake or boundary: open rings (outer first, then holes)."""

    rings: list[FloatArray]  # (k, 2) each, open (closing vertex dropped)
    where: Where
    ring_coordinate: list[npt.NDArray[np.int64]]
    level: float | None = None  # lakes only

    def ring_where(self, r: int) -> Where:
        return replace(self.where, ring=r)


@dataclass
class SurfaceInput:
    """Everything a surface is built from, in one CRS (``crs``; None = planar, unknown)."""

    points: PointSet = field(default_factory=PointSet.empty)
    breaklines: list[Line] = field(default_factory=list)
    lakes: list[Polygon] = field(default_factory=list)
    boundaries: list[Polygon] = field(default_factory=list)
    crs: pyproj.CRS | None = None
    warnings: list[str] = field(default_factory=list)

    def all_xy(self) -> FloatArray:
        parts = [self.points.xyz[:, :2]]
        parts += [ln.xy for ln in self.breaklines]
        parts += [r for p in self.lakes + self.boundaries for r in p.rings]
        return np.concatenate(parts) if parts else np.empty((0, 2))


# --------------------------------------------------------------------------
# Position parsing shared by all readers
# --------------------------------------------------------------------------


def _positions(coords: Any, where: Where, *, what: str = "coordinates") -> FloatArray:
    """(k, 2|3) float64 from a nested list/array of positions, strictly checked."""
    if not isinstance(coords, (list, tuple, np.ndarray)):
        raise InputError(
            f"{where.label()}: {what} must be an array of positions, got {type(coords).__name__}"
        )
    try:
        arr = np.asarray(coords)
        ok = arr.ndim == 2 and arr.dtype.kind in "fiu" and arr.shape[1] >= 2
    except (ValueError, TypeError):
        ok = False
    if not ok:
        # find the first offending position for the message
        dims = None
        for j, pos in enumerate(coords):
            if (
                not isinstance(pos, (list, tuple, np.ndarray))
                or len(pos) < 2
                or not all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in pos)
            ):
                raise InputError(f"{where.label(j)}: a position must be 2 or 3 numbers, got {pos!r}")
            d = min(len(pos), 3)
            if dims is None:
                dims = d
            elif d != dims:
                raise InputError(
                    f"{where.label(j)}: mixes 2D and 3D positions (this one has {d} numbers, the first has {dims})"
                )
        if len(coords) == 0:
            return np.empty((0, 2))
        arr = np.asarray([list(p)[:3] for p in coords], dtype=np.float64)
    arr = np.ascontiguousarray(arr[:, :3], dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if bad.size:
        j = int(bad[0])
        raise InputError(f"{where.label(j, arr[j].tolist())}: coordinate is NaN or infinite")
    return arr


def _drop_repeats(pos: FloatArray) -> npt.NDArray[np.int64]:
    """Indices of positions kept when consecutive exact xy repeats are dropped."""
    if pos.shape[0] == 0:
        return np.empty(0, dtype=np.int64)
    same = np.all(pos[1:, :2] == pos[:-1, :2], axis=1)
    return np.concatenate([[0], np.flatnonzero(~same) + 1]).astype(np.int64)


def _line(pos: FloatArray, where: Where) -> Line:
    if pos.shape[0] < 2:
        raise InputError(f"{where.label()}: a breakline needs at least 2 positions, got {pos.shape[0]}")
    keep = _drop_repeats(pos)
    if keep.size < 2:
        raise InputError(
            f"{where.label(0, pos[0].tolist())}: breakline has no length (all positions are the same point)"
        )
    p = pos[keep]
    z = np.ascontiguousarray(p[:, 2]) if p.shape[1] == 3 else None
    return Line(np.ascontiguousarray(p[:, :2]), z, where, keep)


def _ring(
    pos: FloatArray, where: Where, *, closed_required: bool
) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """Open (k, 2|3) ring and the original coordinate index of each vertex."""
    n = pos.shape[0]
    closed = n >= 2 and np.array_equal(pos[0, :2], pos[-1, :2])
    if closed_required:
        if n < 4:
            raise InputError(f"{where.label()}: a linear ring needs at least 4 positions (closed), got {n}")
        if not closed:
            raise InputError(
                f"{where.label(n - 1, pos[-1].tolist())}: ring is not closed "
                f"(last position differs from the first {tuple(pos[0].tolist())})"
            )
    if closed:
        pos = pos[:-1]
    keep = _drop_repeats(pos)
    if keep.size < 3:
        raise InputError(f"{where.label()}: ring has fewer than 3 distinct positions")
    return pos[keep], keep


def _level(value: Any, rings: list[FloatArray], where: Where) -> float:
    if value is not None:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{where.label()}: lake elevation must be a finite number, got {value!r}")
        return float(value)
    outer = rings[0]
    if outer.shape[1] < 3:
        raise InputError(
            f"{where.label()}: lake has no elevation (give properties.elevation or z on its ring)"
        )
    lo, hi = float(outer[:, 2].min()), float(outer[:, 2].max())
    if lo != hi:
        j = int(np.argmax(outer[:, 2] != outer[0, 2]))
        raise InputError(
            f"{replace(where, ring=0).label(j, outer[j].tolist())}: lake ring z varies "
            f"({lo:.10g} to {hi:.10g}); give properties.elevation"
        )
    return lo


def _polygon(rings_coords: Any, where: Where, role: str, level: Any, *, closed_required: bool) -> Polygon:
    if not isinstance(rings_coords, (list, tuple)) or len(rings_coords) == 0:
        raise InputError(f"{where.label()}: a polygon needs at least one ring")
    rings: list[FloatArray] = []
    idx: list[npt.NDArray[np.int64]] = []
    for r, rc in enumerate(rings_coords):
        w = replace(where, ring=r)
        ring, keep = _ring(_positions(rc, w), w, closed_required=closed_required)
        rings.append(ring)
        idx.append(keep)
    lev = _level(level, rings, where) if role == "lake" else None
    return Polygon([np.ascontiguousarray(r[:, :2]) for r in rings], where, idx, lev)


# --------------------------------------------------------------------------
# GeoJSON
# --------------------------------------------------------------------------


def _load_json(obj_or_path: Any) -> tuple[Any, str | None]:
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


def _geojson_crs(obj: Mapping[str, Any], name: str | None) -> pyproj.CRS | None:
    """The (pre-RFC 7946, GeoJSON 2008) ``crs`` member, if any."""
    member = obj.get("crs")
    if member is None:
        return None
    try:
        value = member["properties"]["name"]
    except (TypeError, KeyError):
        raise InputError(
            f"{name or 'GeoJSON'}: unsupported 'crs' member {member!r} (expected a named CRS)"
        ) from None
    return _crs.as_crs(value)


def read_geojson(obj_or_path: Any, crs: _crs.CrsLike | None = None) -> SurfaceInput:
    """Read a GeoJSON FeatureCollection (RFC 7946) or a single Feature.

    Args:
        obj_or_path: a parsed dict, JSON text / bytes, or a file path.
        crs: the CRS of the coordinates. Default: the file's (GeoJSON 2008)
            ``crs`` member if present, else WGS84 lon/lat as RFC 7946 says.

    Raises:
        InputError: invalid structure, unknown role, missing lake elevation,
            NaN coordinates, unclosed or too short rings, unknown CRS.
    """
    obj, name = _load_json(obj_or_path)
    top = name or "GeoJSON"
    if not isinstance(obj, Mapping) or "type" not in obj:
        raise InputError(f"{top}: not a GeoJSON object (no 'type' member)")
    if obj["type"] == "FeatureCollection":
        feats = obj.get("features")
        if not isinstance(feats, list):
            raise InputError(f"{top}: FeatureCollection 'features' must be an array")
    elif obj["type"] == "Feature":
        feats = [obj]
    else:
        raise InputError(f"{top}: expected a FeatureCollection or Feature, got type {obj['type']!r}")

    in_crs = _crs.as_crs(crs) if crs is not None else _geojson_crs(obj, name) or _crs.as_crs(_crs.WGS84)
    out = SurfaceInput(crs=in_crs)
    pts: list[FloatArray] = []
    pfeat: list[npt.NDArray[np.int64]] = []
    pcoord: list[npt.NDArray[np.int64]] = []
    for i, feat in enumerate(feats):
        w0 = Where("feature", name, i)
        if not isinstance(feat, Mapping) or feat.get("type") != "Feature":
            got = feat.get("type") if isinstance(feat, Mapping) else type(feat).__name__
            raise InputError(f"{top}: feature {i}: expected a Feature, got {got!r}")
        props = feat.get("properties") or {}
        if not isinstance(props, Mapping):
            raise InputError(f"{w0.label()}: 'properties' must be an object or null")
        geom = feat.get("geometry")
        if geom is None:
            out.warnings.append(f"{top}: feature {i} has no geometry; ignored")
            continue
        if not isinstance(geom, Mapping) or "type" not in geom:
            raise InputError(f"{top}: feature {i}: 'geometry' must be a geometry object or null")
        gtype = geom["type"]
        if gtype not in _GEOMETRY_ROLES:
            raise InputError(
                f"{top}: feature {i}: unsupported geometry type {gtype!r} "
                "(expected Point, MultiPoint, LineString, MultiLineString, Polygon or MultiPolygon)"
            )
        role = props.get("role")
        if role is None:
            if gtype in ("Polygon", "MultiPolygon"):
                raise InputError(f"{top}: feature {i}: a {gtype} needs properties.role 'lake' or 'boundary'")
            role = _GEOMETRY_ROLES[gtype][0]
        if role not in ROLES:
            raise InputError(
                f"{top}: feature {i}: unknown role {role!r} (expected one of {', '.join(ROLES)})"
            )
        if role not in _GEOMETRY_ROLES[gtype]:
            raise InputError(f"{top}: feature {i}: role {role!r} cannot be a {gtype}")
        where = Where(role, name, i)
        coords = geom.get("coordinates")
        if coords is None:
            raise InputError(f"{where.label()}: geometry has no 'coordinates'")

        if gtype in ("Point", "MultiPoint"):
            pos = _positions([coords] if gtype == "Point" else coords, where)
            if pos.shape[0] and pos.shape[1] < 3:
                raise InputError(f"{where.label(0, pos[0].tolist())}: survey point has no z")
            pts.append(pos)
            pfeat.append(np.full(pos.shape[0], i, dtype=np.int64))
            pcoord.append(np.arange(pos.shape[0], dtype=np.int64))
        elif gtype == "LineString":
            out.breaklines.append(_line(_positions(coords, where), where))
        elif gtype == "MultiLineString":
            if not isinstance(coords, list):
                raise InputError(f"{where.label()}: MultiLineString coordinates must be an array of lines")
            for k, part in enumerate(coords):
                wk = replace(where, part=k)
                out.breaklines.append(_line(_positions(part, wk), wk))
        else:
            polys = [coords] if gtype == "Polygon" else coords
            if not isinstance(polys, list):
                raise InputError(f"{where.label()}: MultiPolygon coordinates must be an array of polygons")
            for k, pc in enumerate(polys):
                wk = replace(where, part=k) if gtype == "MultiPolygon" else where
                poly = _polygon(pc, wk, role, props.get("elevation"), closed_required=True)
                (out.lakes if role == "lake" else out.boundaries).append(poly)
    if pts:
        xyz = np.concatenate(pts)
        n = xyz.shape[0]
        out.points = PointSet(
            xyz,
            np.zeros(n, dtype=np.int64),
            np.concatenate(pfeat),
            np.concatenate(pcoord),
            [(name, "geojson")],
        )
    return out


# --------------------------------------------------------------------------
# CSV / XYZ text
# --------------------------------------------------------------------------

_NAME_X = ("x", "e", "easting", "east", "lon", "long", "longitude")
_NAME_Y = ("y", "n", "northing", "north", "lat", "latitude")
_NAME_Z = ("z", "h", "elev", "elevation", "height", "alt", "altitude")
_LETTERS = {"X": "x", "E": "x", "Y": "y", "N": "y", "Z": "z", "P": None, "D": None, "-": None}


def _split(line: str, delimiter: str | None) -> list[str]:
    return [f.strip().strip('"') for f in (line.split(delimiter) if delimiter else line.split())]


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def read_points_text(
    path: str | os.PathLike[str],
    columns: str | Sequence[str] | None = None,
    delimiter: str | None = None,
    crs: _crs.CrsLike | None = None,
) -> SurfaceInput:
    """Read survey points from a CSV / XYZ text file.

    Args:
        path: the file. Blank lines and lines starting with ``#`` are skipped.
        columns: which columns are x, y, z:

            * ``None``: from the header (x/e/easting/lon, y/n/northing/lat,
              z/h/elevation/height, case-insensitive), or the first three
              columns x, y, z when there is no header;
            * a string of one letter per column, e.g. ``"PNEZD"``: P point
              id, N northing (y), E easting (x), X, Y, Z, D description,
              ``-`` skip;
            * a sequence of three header names for x, y and z.

        delimiter: ``","``, ``";"``, ``"\\t"``, or None to detect (comma,
            semicolon, tab, else whitespace).
        crs: the CRS of the coordinates, None if unknown (planar).

    A header is detected as a first line whose x, y or z field is not a number.
    Extra columns are ignored.

    Raises:
        InputError: unreadable file, unknown column names, a missing or
            non-numeric field, NaN (names the line and the field).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot read points file {str(p)!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p.name}: not a UTF-8 text file ({exc.reason})") from None
    name = p.name
    lines = [
        (k + 1, ln)
        for k, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise InputError(f"{name}: no points")
    first_no, first = lines[0]
    if delimiter is None:
        delimiter = next((d for d in (",", ";", "\t") if d in first), None)
    head = _split(first, delimiter)

    letters: str | None = None
    if isinstance(columns, str):
        letters = columns.upper()
        unknown = sorted(set(letters) - set(_LETTERS))
        if unknown:
            raise InputError(
                f"columns {columns!r}: unknown letter(s) {''.join(unknown)} (use P N E X Y Z D -)"
            )
        roles = [_LETTERS[c] for c in letters]
        for axis in ("x", "y", "z"):
            if roles.count(axis) != 1:
                raise InputError(f"columns {columns!r}: need exactly one column for {axis}")
        col = [roles.index(a) for a in ("x", "y", "z")]
        has_header = not all(_is_float(head[c]) for c in col if c < len(head))
    else:
        has_header = not all(_is_float(f) for f in head[:3]) if columns is None else True
        if has_header:
            lower = [h.lower() for h in head]
            if columns is None:
                col = []
                for axis, names in (("x", _NAME_X), ("y", _NAME_Y), ("z", _NAME_Z)):
                    hit = next((lower.index(nm) for nm in names if nm in lower), None)
                    if hit is None:
                        raise InputError(
                            f"{name} line {first_no}: no {axis} column in header {head} (pass columns=)"
                        )
                    col.append(hit)
            else:
                names = list(columns)
                if len(names) != 3:
                    raise InputError(f"columns {columns!r}: give three names, for x, y and z")
                col = []
                for nm in names:
                    if nm.lower() not in lower:
                        raise InputError(f"{name} line {first_no}: no column {nm!r} in header {head}")
                    col.append(lower.index(nm.lower()))
        else:
            col = [0, 1, 2]
    body = lines[1:] if has_header else lines
    need = max(col) + 1
    xyz = np.empty((len(body), 3))
    line_no = np.empty(len(body), dtype=np.int64)
    axes = "xyz"
    for r, (no, ln) in enumerate(body):
        f = _split(ln, delimiter)
        if len(f) < need:
            raise InputError(
                f"{name} line {no}: expected at least {need} fields, got {len(f)}: {ln.strip()!r}"
            )
        for a, c in enumerate(col):
            try:
                v = float(f[c])
            except ValueError:
                raise InputError(f"{name} line {no}: {axes[a]} is not a number: {f[c]!r}") from None
            if not math.isfinite(v):
                raise InputError(f"{name} line {no}: {axes[a]} is NaN or infinite: {f[c]!r}")
            xyz[r, a] = v
        line_no[r] = no
    n = xyz.shape[0]
    pts = PointSet(
        xyz, np.zeros(n, dtype=np.int64), np.full(n, -1, dtype=np.int64), line_no, [(name, "text")]
    )
    return SurfaceInput(points=pts, crs=_crs.as_crs(crs) if crs is not None else None)


# --------------------------------------------------------------------------
# LAS / LAZ (optional: laspy)
# --------------------------------------------------------------------------


def read_las(
    path: str | os.PathLike[str],
    crs: _crs.CrsLike | None = None,
    classes: Iterable[int] | None = None,
) -> SurfaceInput:
    """Read survey points from a LAS / LAZ file (needs the ``las`` extra: laspy).

    Args:
        path: the file.
        crs: the CRS of the coordinates; default the CRS in the file header
            (if any), else None (planar, unknown).
        classes: keep only these ASPRS classification codes (e.g. ``[2]`` for
            ground); None keeps every point.

    Raises:
        ImportError: laspy is not installed.
        InputError: unreadable file, NaN coordinates.
    """
    try:
        import laspy
    except ImportError:
        raise ImportError("reading LAS/LAZ files needs laspy: pip install 'breakline[las]'") from None
    p = Path(path)
    try:
        las = laspy.read(p)
    except (OSError, laspy.errors.LaspyException) as exc:
        raise InputError(f"cannot read LAS file {str(p)!r}: {exc}") from None
    xyz = np.column_stack(
        [
            np.asarray(las.x, dtype=np.float64),
            np.asarray(las.y, dtype=np.float64),
            np.asarray(las.z, dtype=np.float64),
        ]
    )
    index = np.arange(xyz.shape[0], dtype=np.int64)
    if classes is not None:
        keep = np.isin(np.asarray(las.classification), np.fromiter(classes, dtype=np.int64))
        xyz, index = xyz[keep], index[keep]
    bad = np.flatnonzero(~np.isfinite(xyz).all(axis=1))
    if bad.size:
        raise InputError(f"{p.name}: point {int(index[bad[0]])}: coordinate is NaN or infinite")
    file_crs = None
    if crs is None:
        try:
            file_crs = las.header.parse_crs()
        except Exception:  # noqa: BLE001 - a broken CRS VLR should not stop reading points
            file_crs = None
    n = xyz.shape[0]
    pts = PointSet(xyz, np.zeros(n, dtype=np.int64), np.full(n, -1, dtype=np.int64), index, [(p.name, "las")])
    return SurfaceInput(points=pts, crs=_crs.as_crs(crs) if crs is not None else file_crs)


def read_file(path: str | os.PathLike[str], crs: _crs.CrsLike | None = None) -> SurfaceInput:
    """Read one file, by extension: .geojson/.json, .csv/.xyz/.txt, .las/.laz."""
    suffix = Path(path).suffix.lower()
    if suffix in (".geojson", ".json"):
        return read_geojson(Path(path), crs=crs)
    if suffix in (".csv", ".xyz", ".txt", ".pts"):
        return read_points_text(path, crs=crs)
    if suffix in (".las", ".laz"):
        return read_las(path, crs=crs)
    raise InputError(
        f"{Path(path).name}: unknown file type {suffix!r} (expected GeoJSON, CSV/XYZ or LAS/LAZ)"
    )


# --------------------------------------------------------------------------
# numpy arrays
# --------------------------------------------------------------------------


def _array_polygon(rings: Sequence[Any], where: Where, level: float | None) -> Polygon:
    if len(rings) == 0:
        raise InputError(f"{where.label()}: a polygon needs at least one ring")
    out, idx = [], []
    for r, ring in enumerate(rings):
        w = replace(where, ring=r)
        pos, keep = _ring(_positions(ring, w), w, closed_required=False)
        out.append(pos)
        idx.append(keep)
    if where.role == "lake":
        level = _level(level, out, where)
    return Polygon([np.ascontiguousarray(r[:, :2]) for r in out], where, idx, level)


def _ring_list(obj: Any) -> list[Any]:
    """A single (k, 2|3) ring array, or a list of them."""
    if isinstance(obj, np.ndarray):
        return [obj] if obj.ndim == 2 else list(obj)
    try:
        if np.asarray(obj, dtype=np.float64).ndim == 2:
            return [obj]
    except (ValueError, TypeError):
        pass
    return list(obj)


def from_arrays(
    xyz: npt.ArrayLike,
    breaklines: Sequence[npt.ArrayLike] | None = None,
    lakes: Sequence[Any] | None = None,
    boundary: Sequence[npt.ArrayLike] | npt.ArrayLike | None = None,
    crs: _crs.CrsLike | None = None,
) -> SurfaceInput:
    """Build a :class:`SurfaceInput` from numpy arrays (see ``Surface.from_points``)."""
    pts = np.asarray(xyz)
    if pts.size == 0:
        pts = np.empty((0, 3))
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.dtype.kind not in "fiu":
        raise InputError(
            f"points must be a numeric (n, 3) array of x, y, z, got shape {pts.shape} dtype {pts.dtype}"
        )
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(pts).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"points[{i}] {tuple(pts[i].tolist())}: coordinate is NaN or infinite")
    n = pts.shape[0]
    out = SurfaceInput(
        points=PointSet(
            pts,
            np.zeros(n, dtype=np.int64),
            np.full(n, -1, dtype=np.int64),
            np.arange(n, dtype=np.int64),
            [(None, "array")],
        ),
        crs=_crs.as_crs(crs) if crs is not None else None,
    )
    for i, bl in enumerate(breaklines or []):
        w = Where("breakline", None, i, "breaklines")
        out.breaklines.append(_line(_positions(np.asarray(bl), w), w))
    for i, lake in enumerate(lakes or []):
        w = Where("lake", None, i, "lakes")
        if isinstance(lake, Mapping):
            unknown = set(lake) - {"ring", "rings", "holes", "level", "elevation"}
            if unknown:
                raise InputError(f"{w.label()}: unknown key(s) {sorted(unknown)} (use rings, holes, level)")
            rings = _ring_list(lake["ring"]) if "ring" in lake else _ring_list(lake.get("rings", []))
            rings += list(lake.get("holes", []))
            level = lake.get("level", lake.get("elevation"))
        elif isinstance(lake, (tuple, list)) and len(lake) == 2:
            rings, level = _ring_list(lake[0]), lake[1]
        else:
            raise InputError(
                f"{w.label()}: a lake is a (ring, level) pair or a dict with rings, holes, level"
            )
        out.lakes.append(_array_polygon(rings, w, level))
    if boundary is not None:
        w = Where("boundary", None, None, "boundary")
        out.boundaries.append(_array_polygon(_ring_list(boundary), w, None))
    return out


# --------------------------------------------------------------------------
# CRS handling of whole inputs
# --------------------------------------------------------------------------


def check_lonlat(inp: SurfaceInput) -> None:
    """Geographic input must look like lon/lat (catches projected data without a CRS)."""

    def bad(xy: FloatArray) -> int | None:
        m = (np.abs(xy[:, 0]) > 360.0) | (np.abs(xy[:, 1]) > 90.0)
        return int(np.argmax(m)) if m.any() else None

    hint = (
        "coordinates in a geographic CRS (GeoJSON default: WGS84 lon/lat, RFC 7946) "
        "must be lon, lat in degrees; pass crs= for projected data"
    )
    j = bad(inp.points.xyz[:, :2]) if len(inp.points) else None
    if j is not None:
        raise InputError(f"{inp.points.label(j)}: {hint}")
    for ln in inp.breaklines:
        j = bad(ln.xy)
        if j is not None:
            raise InputError(f"{ln.where.label(int(ln.coordinate[j]), ln.xy[j].tolist())}: {hint}")
    for poly in inp.lakes + inp.boundaries:
        for r, ring in enumerate(poly.rings):
            j = bad(ring)
            if j is not None:
                w = poly.ring_where(r)
                raise InputError(f"{w.label(int(poly.ring_coordinate[r][j]), ring[j].tolist())}: {hint}")


def to_crs(inp: SurfaceInput, dst: pyproj.CRS | None) -> SurfaceInput:
    """Project every coordinate of ``inp`` to ``dst`` (z unchanged).

    Input without a CRS (None) is taken to be in ``dst`` already.
    """
    if inp.crs is not None and _crs.is_geographic(inp.crs):
        check_lonlat(inp)
    if dst is None or inp.crs is None or inp.crs == dst:
        return replace(inp, crs=dst if dst is not None else inp.crs)

    def tr(a: FloatArray) -> FloatArray:
        return _crs.transform_xy(a, inp.crs, dst)

    pts = inp.points
    new_pts = PointSet(tr(pts.xyz), pts.source, pts.feature, pts.coordinate, pts.sources)
    lines = [replace(ln, xy=tr(ln.xy)) for ln in inp.breaklines]
    lakes = [replace(p, rings=[tr(r) for r in p.rings]) for p in inp.lakes]
    bnds = [replace(p, rings=[tr(r) for r in p.rings]) for p in inp.boundaries]
    return SurfaceInput(new_pts, lines, lakes, bnds, dst, list(inp.warnings))


def merge(inputs: Sequence[SurfaceInput]) -> SurfaceInput:
    """Concatenate inputs (already in one CRS, see :func:`to_crs`)."""
    out = SurfaceInput(crs=next((i.crs for i in inputs if i.crs is not None), None))
    xyz, src, feat, coord = [], [], [], []
    sources: list[tuple[str | None, str]] = []
    for inp in inputs:
        p = inp.points
        xyz.append(p.xyz)
        src.append(p.source + len(sources))
        feat.append(p.feature)
        coord.append(p.coordinate)
        sources += p.sources
        out.breaklines += inp.breaklines
        out.lakes += inp.lakes
        out.boundaries += inp.boundaries
        out.warnings += inp.warnings
    if xyz:
        out.points = PointSet(
            np.concatenate(xyz), np.concatenate(src), np.concatenate(feat), np.concatenate(coord), sources
        )
    return out
