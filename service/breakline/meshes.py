"""Mesh export of a surface's TIN: PLY, VTP, STL, OBJ, LandXML 1.2 and GeoJSON.

Every format holds the triangles of :attr:`Surface.triangles` (CCW seen from
above) and only the vertices they use, renumbered in their order in
:attr:`Surface.vertices`. Coordinates are in the surface's working CRS
(GeoJSON: WGS84 lon/lat by default, RFC 7946).

``ply``, ``vtp``, ``stl``, ``obj``
    Coordinates are never rounded by more than :data:`MAX_ROUNDING` (1 mm
    in metres) without an error. PLY is binary little-endian, ``property
    float`` x, y, z where float32 keeps every coordinate within 1 mm,
    ``property double`` where it would not (UTM northings ~5e6 are rounded
    by up to 0.25 m in float32). VTP (VTK XML PolyData) keeps float64 points
    and a point array ``elevation`` (the true z, also when an ``offset`` is
    applied). OBJ is text with the shortest exact decimals. STL is float32
    by its specification: a surface that float32 would move by more than
    1 mm is refused (:class:`~breakline.errors.InputError` naming
    ``offset='auto'``) rather than shifted unasked, since an STL reader
    would not see a shift. ``offset="auto"`` (or an (x, y, z) triple)
    writes coordinates relative to a local origin, recorded in every
    format's header as the (x, y, z) to add back: PLY ``comment offset x y
    z``, OBJ ``# offset x y z``, the STL 80-byte header ``breakline offset
    x,y,z``, VTP field data ``offset``.
``landxml``
    LandXML 1.2 ``<Surface>`` with a TIN ``<Definition>``: ``<P id>`` points
    as "northing easting elevation" (y x z), 1-based ids, ``<F>`` faces
    (CCW in easting/northing) and the constrained edges (breaklines, lake
    shores, boundary) chained into ``<Breakline brkType="standard">``
    polylines of ``<PntList3D>``. The extent of the TIN is in
    ``<SourceData><Boundaries>``: one ``<Boundary bndType="outer">`` per
    connected part of the surface, ``bndType="void"`` for each hole in it
    (a boundary void, or a gap left by ``max_edge_length``) and
    ``bndType="island"`` for a part lying inside another part's void; each
    a closed ``<PntList3D>`` of TIN vertices (outer counter-clockwise, voids
    clockwise in easting/northing), ``edgeTrim="true"`` and its planar
    ``area``. The rings are the dissolved triangles (exact, see
    :meth:`breakline.tin.Tin.contour_bands`), so they match the faces.
    Streamed, so its size is not limited by memory; coordinates are written
    with the shortest exact decimal.
``geojson``
    A FeatureCollection of one Polygon per triangle (closed ring of 4
    positions with z), property ``triangle`` (the index in
    ``Surface.triangles``). Streamed in chunks via orjson.
"""

from __future__ import annotations

import datetime as _dt
import io
import math
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Literal
from xml.sax.saxutils import quoteattr

import numpy as np
import numpy.typing as npt

from . import crs as _crs
from .atomic import atomic_output
from .errors import InputError
from .options import MeshFormat, values

if TYPE_CHECKING:
    import pyvista as pv

    from .surface_data import SurfaceData

__all__ = ["FORMATS", "MAX_ROUNDING", "auto_offset", "chain_edges", "surface_boundaries", "write_mesh"]

FORMATS: tuple[str, ...] = values(MeshFormat)
_ALIASES = {"xml": "landxml", "json": "geojson"}
_OFFSET_FORMATS = ("ply", "vtp", "stl", "obj")
_CHUNK = 65536
LANDXML_NS = "http://www.landxml.org/schema/LandXML-1.2"
#: the most a coordinate may be rounded when written (coordinate units: 1 mm in metres)
MAX_ROUNDING = 1e-3
_STL_HEADER = 80

Offset = Sequence[float] | Literal["auto"] | None


# ---------------------------------------------------------------------------
# Shared helpers
# ---------------------------------------------------------------------------


def _compact(surface: SurfaceData) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """(used vertices, triangles renumbered to them, old -> new id map (-1 unused))."""
    v = np.asarray(surface.vertices, dtype=np.float64)
    t = np.asarray(surface.triangles, dtype=np.int64).reshape(-1, 3)
    used = np.zeros(v.shape[0], dtype=bool)
    used[t.ravel()] = True
    new_id = np.full(v.shape[0], -1, dtype=np.int64)
    new_id[used] = np.arange(int(used.sum()))
    return v[used], new_id[t], new_id


def auto_offset(xmin: float, ymin: float) -> tuple[float, float, float]:
    """The offset of ``offset="auto"`` for used vertices with least x, y ``xmin``, ``ymin``.

    The lower-left corner of their bounding box rounded down to 1000 units,
    z 0: a round origin near the data, the same for every format.
    """
    # in floats: at 1e308 the floor is an integer beyond float64, and an array of it an object array
    return (math.floor(xmin / 1000) * 1000.0, math.floor(ymin / 1000) * 1000.0, 0.0)


def format_offset(offset: npt.ArrayLike, sep: str = " ") -> str:
    """An offset as its three shortest exact decimals, joined by ``sep``."""
    return sep.join(repr(float(c)) for c in np.asarray(offset, dtype=np.float64).ravel())


def float32_rounding(coords: npt.NDArray[np.float64]) -> float:
    """The largest change float32 makes to any of ``coords`` (0 for none)."""
    if coords.size == 0:
        return 0.0
    with np.errstate(over="ignore", invalid="ignore"):  # beyond the float32 range: inf, an infinite error
        return float(np.abs(coords.astype(np.float32).astype(np.float64) - coords).max())


def _offset(vertices: npt.NDArray[np.float64], offset: Offset) -> npt.NDArray[np.float64]:
    if offset is None:
        return np.zeros(3)
    if isinstance(offset, str):
        if offset != "auto":
            raise InputError(f"offset must be 'auto', an (x, y, z) triple or None, got {offset!r}")
        if vertices.shape[0] == 0:
            return np.zeros(3)
        lo = vertices[:, :2].min(axis=0)
        return np.array(auto_offset(float(lo[0]), float(lo[1])))
    o = np.asarray(offset, dtype=np.float64).ravel()
    if o.shape != (3,) or not np.isfinite(o).all():
        raise InputError(f"offset must be a finite (x, y, z) triple, got {offset!r}")
    return o


def _write_atomic(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    with atomic_output(path) as f:
        write(f)


def chain_edges(edges: npt.ArrayLike) -> list[tuple[npt.NDArray[np.int64], bool]]:
    """Chain (E, 2) undirected edges into polylines.

    Lines run between vertices whose degree is not 2 (ends, junctions);
    what is left are closed rings. Returns ``[(vertex_ids, closed), ...]``;
    a closed ring repeats its first vertex at the end. Every edge is in
    exactly one polyline. Deterministic: lines start at the lowest vertex id.
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if e.shape[0] == 0:
        return []
    ends = e.ravel()
    order = np.argsort(ends, kind="stable")
    verts, start = np.unique(ends[order], return_index=True)
    count = np.diff(np.append(start, ends.size))
    inc_edge = (order // 2).tolist()  # incident edges, grouped by vertex
    pos = {int(v): (int(s), int(c)) for v, s, c in zip(verts, start, count, strict=True)}
    a, b = e[:, 0].tolist(), e[:, 1].tolist()
    used = [False] * e.shape[0]

    def walk(v0: int, k: int) -> list[int]:
        line = [v0]
        v = v0
        while True:
            used[k] = True
            v = b[k] if a[k] == v else a[k]
            line.append(v)
            s, c = pos[v]
            if c != 2 or v == v0:
                return line
            k = next((kk for kk in inc_edge[s : s + c] if not used[kk]), -1)
            if k < 0:
                return line

    out: list[tuple[npt.NDArray[np.int64], bool]] = []
    for v, s, c in zip(verts.tolist(), start.tolist(), count.tolist(), strict=True):
        if c == 2:
            continue
        for k in inc_edge[s : s + c]:
            if not used[k]:
                line = walk(v, k)
                out.append((np.array(line, dtype=np.int64), line[0] == line[-1] and len(line) > 2))
    for k in range(e.shape[0]):  # rings: every vertex of degree 2
        if not used[k]:
            line = walk(min(a[k], b[k]), k)
            out.append((np.array(line, dtype=np.int64), True))
    return out


# ---------------------------------------------------------------------------
# pyvista formats
# ---------------------------------------------------------------------------


def _local(
    surface: SurfaceData, fmt: str, offset: Offset
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """(used vertices relative to the offset, triangles renumbered to them, the offset)."""
    v, t, _ = _compact(surface)
    o = _offset(v, offset)
    local = v - o
    if not np.isfinite(local).all():  # coordinates near +-1.8e308 on both sides of the offset
        raise InputError(f"offset: the coordinates relative to the offset overflow ({fmt}); write them without one")
    return local, t, o


def _ply(local: npt.NDArray[np.float64], t: npt.NDArray[np.int64], offset: npt.NDArray[np.float64] | None) -> bytes:
    """Binary little-endian PLY: float x, y, z where float32 keeps them within :data:`MAX_ROUNDING`, else double."""
    double = float32_rounding(local) > MAX_ROUNDING
    kind, dtype = ("double", "<f8") if double else ("float", "<f4")
    lines = ["ply", "format binary_little_endian 1.0", "comment breakline mesh"]
    if offset is not None:
        lines += [
            "comment offset: add it to x y z for the surface's coordinates",
            f"comment offset {format_offset(offset)}",
        ]
    lines += [f"element vertex {local.shape[0]}", *(f"property {kind} {a}" for a in "xyz")]
    lines += [f"element face {t.shape[0]}", "property list uchar int vertex_indices", "end_header"]
    faces = np.empty(t.shape[0], dtype=[("n", "u1"), ("v", "<i4", (3,))])
    faces["n"] = 3
    faces["v"] = t
    return ("\n".join(lines) + "\n").encode() + local.astype(dtype).tobytes() + faces.tobytes()


def _polydata(
    local: npt.NDArray[np.float64], t: npt.NDArray[np.int64], o: npt.NDArray[np.float64] | None
) -> pv.PolyData:
    import pyvista as pv

    faces = np.empty((t.shape[0], 4), dtype=np.int64)
    faces[:, 0] = 3
    faces[:, 1:] = t
    mesh = pv.PolyData(local, faces.ravel() if t.shape[0] else None)
    mesh.point_data["elevation"] = local[:, 2] + (0.0 if o is None else o[2])
    if o is not None:
        mesh.field_data["offset"] = o
    return mesh


def _stl_header(local: npt.NDArray[np.float64], offset: npt.NDArray[np.float64] | None, auto: bool) -> bytes:
    """The STL header recording ``offset``; refuses coordinates float32 would move by more than MAX_ROUNDING.

    ``auto``: the offset is ``"auto"`` already (the error then suggests another format).
    """
    lost = float32_rounding(local)
    if lost > MAX_ROUNDING:
        big = float(np.abs(local).max())
        remedy = (
            "the surface is too large for float32 even relative to the offset: write ply, vtp or obj"
            if auto
            else "pass offset='auto' to write them relative to a local origin (recorded in the STL header), or "
            "write ply, vtp or obj"
        )
        raise InputError(
            f"STL stores float32 coordinates: at |coordinate| up to {big:.6g} they would be rounded by up to "
            f"{lost:.3g} units (more than {MAX_ROUNDING:g}); {remedy}"
        )
    text = "breakline mesh" if offset is None else f"breakline offset {format_offset(offset, ',')}"
    if len(text) > _STL_HEADER:
        raise InputError(f"offset: {text[17:]} does not fit the 80-byte STL header; round it")
    return text.encode().ljust(_STL_HEADER, b" ")


def _vtk_bytes(
    local: npt.NDArray[np.float64], t: npt.NDArray[np.int64], o: npt.NDArray[np.float64] | None, fmt: str
) -> bytes:
    mesh = _polydata(local, t, o)
    # VTK writers want a file name with the format's extension.
    with tempfile.TemporaryDirectory(prefix="breakline-") as tmp:
        out = Path(tmp) / f"mesh.{fmt}"
        if fmt == "obj":  # text only
            mesh.save(out)
        else:
            mesh.save(out, binary=True)
        return out.read_bytes()


def _mesh_bytes(surface: SurfaceData, fmt: str, offset: Offset) -> bytes:
    """The bytes of a ply/vtp/stl/obj file, the offset recorded in its header."""
    local, t, o = _local(surface, fmt, offset)
    recorded = None if offset is None else o
    if fmt == "ply":
        return _ply(local, t, recorded)
    header = _stl_header(local, recorded, isinstance(offset, str)) if fmt == "stl" else b""
    data = _vtk_bytes(local, t, recorded, fmt)
    if fmt == "stl":
        return header + data[_STL_HEADER:]
    if fmt == "obj" and recorded is not None:
        note = f"# offset: add it to x y z for the surface's coordinates\n# offset {format_offset(recorded)}\n"
        return note.encode() + data
    return data


# ---------------------------------------------------------------------------
# LandXML 1.2
# ---------------------------------------------------------------------------


def _units(surface: SurfaceData) -> str:
    unit = "metre"
    if surface.crs is not None and surface.crs.axis_info:
        unit = (surface.crs.axis_info[0].unit_name or "metre").lower()
    if "foot" in unit:
        lin = "USSurveyFoot" if "us survey" in unit else "foot"
        return (
            f'<Imperial areaUnit="squareFoot" linearUnit="{lin}" volumeUnit="cubicFeet" '
            'temperatureUnit="fahrenheit" pressureUnit="inHG" angularUnit="decimal degrees" '
            'directionUnit="decimal degrees"/>'
        )
    return (
        '<Metric areaUnit="squareMeter" linearUnit="meter" volumeUnit="cubicMeter" '
        'temperatureUnit="celsius" pressureUnit="milliBars" angularUnit="decimal degrees" '
        'directionUnit="decimal degrees"/>'
    )


# Characters XML 1.0 cannot hold at all, not even as a character reference
# (C0 controls but tab/newline/return, surrogates, U+FFFE/U+FFFF).
_XML_INVALID = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _xml_attr(value: str) -> str:
    """``value`` as a quoted XML attribute; characters XML cannot hold become U+FFFD."""
    return quoteattr(_XML_INVALID.sub("\ufffd", value))


def _coordinate_system(surface: SurfaceData) -> str:
    crs = surface.crs
    if crs is None:
        return ""
    attrs = [f"name={_xml_attr(crs.name)}"]
    epsg = crs.to_epsg()
    if epsg is not None:
        attrs.append(f'epsgCode="{epsg}"')
    try:
        attrs.append(f"ogcWktCode={_xml_attr(crs.to_wkt('WKT1_GDAL'))}")
    except Exception:  # noqa: BLE001 - some CRSs have no WKT1 form; the name and EPSG code remain
        pass
    return f"  <CoordinateSystem {' '.join(attrs)}/>\n"


def _rows(template: str, rows: Iterable[Sequence[object]]) -> str:
    return "".join([template.format(*r) for r in rows])


def surface_boundaries(surface: SurfaceData) -> list[tuple[str, npt.NDArray[np.float64]]]:
    """The extent of the TIN as LandXML boundaries: ``[(bndType, (k, 3) closed ring), ...]``.

    The triangles dissolved into polygons (one band, no levels): each
    polygon's shell is ``"outer"`` (``"island"`` when it lies inside another
    polygon's hole), its holes ``"void"``. Rings are closed and made of TIN
    vertices, with their z.
    """
    from ._geometry import points_in_rings

    if np.asarray(surface.triangles).shape[0] == 0:
        return []
    (polygons,) = surface.tin.contour_bands([])
    out: list[tuple[str, npt.NDArray[np.float64]]] = []
    for k, poly in enumerate(polygons):
        others = [h for j, p in enumerate(polygons) if j != k for h in p[1:]]
        inside = bool(others) and bool(points_in_rings(poly[0][:1], others)[0])
        for r, ring in enumerate(poly):
            kind = "void" if r else ("island" if inside else "outer")
            # ring vertices are TIN vertices: linear interpolation gives their z exactly
            z = np.asarray(surface.tin.interpolate_linear(ring), dtype=np.float64)
            out.append((kind, np.column_stack([ring, z])))
    return out


def write_landxml(
    surface: SurfaceData, f: IO[bytes], name: str = "breakline", timestamp: _dt.datetime | None = None
) -> None:
    """Stream the surface as LandXML 1.2 into the binary file ``f``."""
    from . import __version__

    v, t, new_id = _compact(surface)
    ts = (timestamp or _dt.datetime.now(_dt.UTC)).replace(microsecond=0)
    zmin, zmax = (float(v[:, 2].min()), float(v[:, 2].max())) if v.shape[0] else (0.0, 0.0)
    w = f.write
    w(b'<?xml version="1.0" encoding="UTF-8"?>\n')
    w(
        (
            f'<LandXML xmlns="{LANDXML_NS}" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" '
            f'xsi:schemaLocation="{LANDXML_NS} http://www.landxml.org/schema/LandXML-1.2/LandXML-1.2.xsd" '
            f'version="1.2" date="{ts.date().isoformat()}" time="{ts.time().isoformat()}">\n'
            f"  <Units>{_units(surface)}</Units>\n"
            f"{_coordinate_system(surface)}"
            f'  <Application name="breakline" manufacturer="Breakline" version="{__version__}"/>\n'
            f"  <Surfaces>\n    <Surface name={_xml_attr(name)}>\n"
        ).encode()
    )
    # breaklines: constrained edges of the kept triangles, chained
    ce = np.asarray(surface.constrained_edges, dtype=np.int64).reshape(-1, 2)
    ce = new_id[ce] if ce.size else ce
    ce = ce[(ce >= 0).all(axis=1)]
    lines = chain_edges(ce)
    bounds = surface_boundaries(surface)
    if lines or bounds:
        w(b"      <SourceData>\n")
    if bounds:
        w(b"        <Boundaries>\n")
        count = {"outer": 0, "void": 0, "island": 0}
        for kind, ring in bounds:
            count[kind] += 1
            xy = ring[:, :2] - ring[0, :2]
            area = 0.5 * abs(float(np.sum(xy[:-1, 0] * xy[1:, 1] - xy[1:, 0] * xy[:-1, 1])))
            coords = " ".join(f"{n!r} {e!r} {z!r}" for e, n, z in ring.tolist())
            w(
                f'          <Boundary name="{kind} {count[kind]}" bndType="{kind}" edgeTrim="true" '
                f'area="{area!r}"><PntList3D>{coords}</PntList3D></Boundary>\n'.encode()
            )
        w(b"        </Boundaries>\n")
    if lines:
        w(b"        <Breaklines>\n")
        for ids, _closed in lines:
            p = v[ids]
            coords = " ".join(f"{n!r} {e!r} {z!r}" for e, n, z in p.tolist())
            w(f'          <Breakline brkType="standard"><PntList3D>{coords}</PntList3D></Breakline>\n'.encode())
        w(b"        </Breaklines>\n")
    if lines or bounds:
        w(b"      </SourceData>\n")
    w(f'      <Definition surfType="TIN" elevMin="{zmin!r}" elevMax="{zmax!r}">\n        <Pnts>\n'.encode())
    for s in range(0, v.shape[0], _CHUNK):
        block = v[s : s + _CHUNK].tolist()
        w(
            "".join(
                [f'          <P id="{s + i + 1}">{n!r} {e!r} {z!r}</P>\n' for i, (e, n, z) in enumerate(block)]
            ).encode()
        )
    w(b"        </Pnts>\n        <Faces>\n")
    for s in range(0, t.shape[0], _CHUNK):
        w(_rows("          <F>{} {} {}</F>\n", (t[s : s + _CHUNK] + 1).tolist()).encode())
    w(b"        </Faces>\n      </Definition>\n    </Surface>\n  </Surfaces>\n</LandXML>\n")


# ---------------------------------------------------------------------------
# GeoJSON triangles
# ---------------------------------------------------------------------------


def write_geojson(surface: SurfaceData, f: IO[bytes], crs: _crs.CrsLike | None = None) -> None:
    """Stream the triangles as a GeoJSON FeatureCollection of Polygons with z.

    ``crs``: CRS of the output; default WGS84 lon/lat (RFC 7946, no ``crs``
    member) when the surface has a CRS, else its planar coordinates (not
    RFC 7946; no member). Another CRS is outside RFC 7946 and adds the
    GeoJSON 2008 ``crs`` member (:func:`breakline.crs.geojson_output_crs`).
    """
    import orjson

    v = np.asarray(surface.vertices, dtype=np.float64)
    tris = np.asarray(surface.triangles, dtype=np.int64).reshape(-1, 3)
    target = _crs.geojson_output_crs(surface.crs, crs)
    if target is not None and surface.crs is not None:
        used = np.unique(tris)
        out = v.copy()
        out[used] = _crs.transform_xy(v[used], surface.crs, target)
        v = out
    member = _crs.geojson_crs_member(target)
    f.write(b'{"type":"FeatureCollection",')
    if member is not None:
        f.write(b'"crs":%s,' % orjson.dumps(member))
    f.write(b'"features":[')
    ring = np.column_stack([tris, tris[:, :1]])  # closed: first position repeated
    for s in range(0, tris.shape[0], _CHUNK):
        # orjson writes the (k, 4, 3) block at C speed; features are then cut
        # at "]],[[", which only occurs between two rings.
        text = orjson.dumps(np.ascontiguousarray(v[ring[s : s + _CHUNK]]), option=orjson.OPT_SERIALIZE_NUMPY)
        parts = text[1:-1].split(b"]],[[")
        parts[0] = parts[0][2:]
        parts[-1] = parts[-1][:-2]
        if s:
            f.write(b",")
        f.write(
            b",".join(
                [
                    b'{"type":"Feature","geometry":{"type":"Polygon","coordinates":[[[%s]]]},'
                    b'"properties":{"triangle":%d}}' % (p, s + i)
                    for i, p in enumerate(parts)
                ]
            )
        )
    f.write(b"]}\n")


# ---------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------


def write_mesh(
    surface: SurfaceData,
    format: str,
    path: str | os.PathLike[str] | None = None,
    *,
    offset: Offset = None,
    name: str = "breakline",
    crs: _crs.CrsLike | None = None,
    timestamp: _dt.datetime | None = None,
) -> bytes | None:
    """Write the surface's TIN in ``format`` (see the module doc).

    Args:
        surface: the surface.
        format: one of :data:`FORMATS` (case-insensitive; ``"xml"`` and
            ``"json"`` are aliases of ``"landxml"`` and ``"geojson"``).
        path: output file, written atomically (temp file + rename); None to
            return the bytes.
        offset: ply/vtp/stl/obj: ``"auto"`` or (x, y, z) subtracted from the
            coordinates and recorded in the file's header (``"auto"``:
            :func:`auto_offset`).
        name: landxml: the ``<Surface name>``.
        crs: geojson: output CRS (default WGS84 lon/lat, RFC 7946, if the
            surface has one; another CRS is outside RFC 7946).
        timestamp: landxml: the ``date``/``time`` attributes (default now, UTC).

    Returns:
        The file's bytes if ``path`` is None, else None.
    """
    fmt = str(format).lower().lstrip(".")
    fmt = _ALIASES.get(fmt, fmt)
    if fmt not in FORMATS:
        raise InputError(f"unknown mesh format {format!r}; supported: {', '.join(FORMATS)}")
    if offset is not None and fmt not in _OFFSET_FORMATS:
        raise InputError(f"offset is not supported for {fmt}")
    if crs is not None and fmt != "geojson":
        raise InputError(f"crs applies to format geojson only, not to {fmt}")
    out = None if path is None else Path(path)

    def write(fh: IO[bytes]) -> None:
        if fmt in _OFFSET_FORMATS:
            fh.write(_mesh_bytes(surface, fmt, offset))
        elif fmt == "landxml":
            write_landxml(surface, fh, name=name, timestamp=timestamp)
        else:
            write_geojson(surface, fh, crs=crs)

    if out is None:
        buf = io.BytesIO()
        write(buf)
        return buf.getvalue()
    _write_atomic(out, write)
    return None
