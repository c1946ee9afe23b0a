"""Saving and loading surfaces: a compact, versioned, memory-mappable file.

A saved surface loads without re-triangulating: the arrays are mapped
read-only from the file (``np.memmap``), so opening even a huge surface
reads only its header; pages are read as the arrays are used.

File layout (all integers little-endian)::

    offset  size  field
    0       8     magic b"BRKLN\\x00\\r\\n" (the \\r\\n catches text-mode mangling)
    8       4     uint32 format version (FORMAT_VERSION)
    12      4     uint32 header length H (bytes of UTF-8 JSON)
    16      4     uint32 CRC-32 of the header bytes
    20      4     uint32 reserved, 0
    24      H     JSON header
    ...           zero padding; every array starts on a 64-byte boundary
                  raw C-order little-endian arrays, in header order

The JSON header holds ``crs`` (WKT2 or null), ``warnings``, ``conflicts``
(every :class:`~breakline.conflicts.Conflict`, so ``Surface.diagnostics()``
works after loading), ``lakes`` (since version 2: every
:class:`~breakline.lakes.Lake` as level, area, geodesic, label, detected and
rings, coordinates as JSON numbers, which round-trip exactly; null for a
surface without lake records), ``file_size``, and ``arrays``: for each of
``vertices`` ``(N, 3) <f8``, ``triangles`` ``(T, 3) <i4``, ``neighbors``
``(T, 3) <i4`` and ``constrained_edges`` ``(E, 2) <i4`` its ``dtype``,
``shape``, ``offset`` (from the start of the file), ``nbytes`` and
``crc32``.

Compatibility: a reader refuses a file whose version it does not know
(newer files need a newer Breakline); a new version bumps
:data:`FORMAT_VERSION` and keeps reading the older ones:

* version 1 (no ``lakes``): loaded with the lakes recovered from the TIN
  (:func:`breakline.lake_regions.detect_lakes`: flat regions bounded by constrained
  edges, ``Lake.detected`` True, planar areas); saving it again writes
  version 2. :func:`migrate` rewrites a file in place.
* version 2: as above.
"""

from __future__ import annotations

import dataclasses
import json
import os
import struct
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .atomic import atomic_output
from .conflicts import Conflict
from .errors import InputError, StorageError
from .io import Where
from .lake_regions import detect_lakes
from .lakes import Lake

if TYPE_CHECKING:
    from .surface_data import SurfaceData, SurfaceT

__all__ = ["FORMAT_VERSION", "MAGIC", "READABLE_VERSIONS", "load", "migrate", "save"]

MAGIC = b"BRKLN\x00\r\n"
FORMAT_VERSION = 2
#: Versions this reader understands (older ones are migrated on load).
READABLE_VERSIONS = (1, 2)
_PREFIX = struct.Struct("<8sIIII")  # magic, version, header length, header crc, reserved
_ALIGN = 64
# name -> (dtype, number of columns); every array is (rows, columns)
_ARRAYS: dict[str, tuple[str, int]] = {
    "vertices": ("<f8", 3),
    "triangles": ("<i4", 3),
    "neighbors": ("<i4", 3),
    "constrained_edges": ("<i4", 2),
}
# A header larger than this is not ours (protects against reading garbage).
_MAX_HEADER = 1 << 28


def _align(n: int) -> int:
    return (n + _ALIGN - 1) // _ALIGN * _ALIGN


def _flat_bytes(a: np.ndarray) -> memoryview:
    """The bytes of a C-contiguous array as a flat buffer (no copy; works for empty arrays)."""
    return np.ascontiguousarray(a).reshape(-1).view(np.uint8).data


def _conflict_to_json(c: Conflict) -> dict[str, Any]:
    d = {"kind": c.kind, "x": c.x, "y": c.y, "message": c.message, "coordinate": c.coordinate, "z": list(c.z)}
    d["where"] = dataclasses.asdict(c.where) if c.where is not None else None
    return d


def _conflict_from_json(d: dict[str, Any]) -> Conflict:
    where = Where(**d["where"]) if d.get("where") is not None else None
    return Conflict(
        d["kind"],
        float(d["x"]),
        float(d["y"]),
        d["message"],
        where,
        d.get("coordinate"),
        tuple(float(v) for v in d.get("z", ())),
    )


def save(surface: SurfaceData, path: str | os.PathLike[str]) -> None:
    """Write ``surface`` to ``path`` (see the module doc for the format).

    The file is written to a temporary file in the same directory, flushed
    to disk and renamed over ``path`` (``os.replace``), so readers see the
    old file or the complete new one, never a partial write.
    """
    path = Path(path)
    lakes = getattr(surface, "lakes", None)
    arrays: dict[str, np.ndarray] = {}
    for name, (dtype, cols) in _ARRAYS.items():
        a = np.asarray(getattr(surface, name))
        if a.size == 0:
            a = a.reshape(0, cols)
        if a.ndim != 2 or a.shape[1] != cols:
            raise InputError(f"Surface.{name} must be an (n, {cols}) array, got shape {a.shape}")
        arrays[name] = np.ascontiguousarray(a, dtype=dtype)

    def header_bytes(offsets: dict[str, int], file_size: int) -> bytes:
        head = {
            "format": "breakline-surface",
            "version": FORMAT_VERSION,
            "crs": surface.crs.to_wkt() if surface.crs is not None else None,
            "warnings": list(surface.warnings),
            "conflicts": [_conflict_to_json(c) for c in surface.conflicts],
            "lakes": [lake.to_json() for lake in lakes] if lakes is not None else None,
            "file_size": file_size,
            "arrays": {
                name: {
                    "dtype": a.dtype.str,
                    "shape": list(a.shape),
                    "offset": offsets[name],
                    "nbytes": a.nbytes,
                    "crc32": zlib.crc32(_flat_bytes(a)),
                }
                for name, a in arrays.items()
            },
        }
        return json.dumps(head, ensure_ascii=False, separators=(",", ":")).encode("utf-8")

    # The offsets depend on the header length, which depends on the offsets'
    # digits: iterate until stable (two rounds at most in practice).
    offsets = dict.fromkeys(arrays, 0)
    size = 0
    for _ in range(8):
        head = header_bytes(offsets, size)
        pos = _align(_PREFIX.size + len(head))
        new_offsets = {}
        for name, a in arrays.items():
            new_offsets[name] = pos
            pos = _align(pos + a.nbytes)
        if new_offsets == offsets and pos == size:
            break
        offsets, size = new_offsets, pos
    else:  # pragma: no cover - the lengths converge
        raise RuntimeError("could not lay out the surface file header")

    with atomic_output(path) as f:
        f.write(_PREFIX.pack(MAGIC, FORMAT_VERSION, len(head), zlib.crc32(head), 0))
        f.write(head)
        for name, a in arrays.items():
            f.write(b"\x00" * (offsets[name] - f.tell()))
            f.write(_flat_bytes(a))
        f.write(b"\x00" * (size - f.tell()))


def _read_header(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            prefix = f.read(_PREFIX.size)
            if len(prefix) < _PREFIX.size or prefix[:5] != MAGIC[:5]:
                raise StorageError(f"{path}: not a Breakline surface file (no BRKLN signature)")
            magic, version, hlen, hcrc, _ = _PREFIX.unpack(prefix)
            if magic != MAGIC:
                raise StorageError(f"{path}: damaged signature {magic!r} (written or copied in text mode?)")
            if version not in READABLE_VERSIONS:
                raise StorageError(
                    f"{path}: surface file format version {version} is not supported "
                    f"(this Breakline reads versions {', '.join(map(str, READABLE_VERSIONS))}); "
                    + ("upgrade Breakline" if version > FORMAT_VERSION else "re-build it from its input")
                )
            if hlen > _MAX_HEADER:
                raise StorageError(f"{path}: corrupt header (length {hlen})")
            head_bytes = f.read(hlen)
    except OSError as e:
        raise StorageError(f"{path}: cannot read surface file: {e}") from e
    if len(head_bytes) != hlen:
        raise StorageError(f"{path}: truncated surface file (header incomplete)")
    if zlib.crc32(head_bytes) != hcrc:
        raise StorageError(f"{path}: corrupt surface file (header checksum mismatch)")
    try:
        head = json.loads(head_bytes.decode("utf-8"))
    except ValueError as e:  # pragma: no cover - the CRC catches damage first
        raise StorageError(f"{path}: corrupt surface file header: {e}") from e
    if not isinstance(head, dict) or head.get("format") != "breakline-surface":
        raise StorageError(f"{path}: not a Breakline surface file (header format {head.get('format')!r})")
    if head.get("version") != version:
        raise StorageError(f"{path}: corrupt surface file (header version {head.get('version')!r}, prefix {version})")
    return head


def _with_authority(crs: Any) -> Any:
    """The authority's own definition of ``crs`` when it is exactly that one.

    WKT2 keeps the CRS's identifier but not those of its datum, ellipsoid
    and so on, so a CRS read back from it would write a poorer WKT1 (e.g.
    in LandXML) than the one it was saved from.
    """
    import pyproj

    auth = crs.to_authority(min_confidence=100)
    if auth is None:
        return crs
    try:
        same = pyproj.CRS.from_authority(*auth)
    except pyproj.exceptions.CRSError:
        return crs
    return same if same == crs else crs


def load(cls: type[SurfaceT], path: str | os.PathLike[str], verify: bool = True) -> SurfaceT:
    """Read a surface written by :func:`save`; arrays are read-only memory maps.

    Args:
        cls: the Surface class to instantiate.
        path: the file.
        verify: check each array's CRC-32 and that triangle, neighbour and
            edge indices are in range. This reads the whole file once (about
            a second per GB); ``False`` opens a file of any size at once and
            only checks the header and the file size.

    Raises:
        StorageError: not a Breakline file, unsupported version, truncated
            or corrupt.
    """
    path = Path(path)
    head = _read_header(path)
    size = path.stat().st_size
    if size < int(head.get("file_size", -1)):
        raise StorageError(f"{path}: truncated surface file ({size} of {head['file_size']} bytes)")
    if size != int(head.get("file_size", -1)):
        raise StorageError(f"{path}: corrupt surface file (size {size}, header says {head['file_size']})")
    arrays: dict[str, np.ndarray] = {}
    try:
        specs = head["arrays"]
        for name, (dtype, cols) in _ARRAYS.items():
            spec = specs[name]
            shape = tuple(int(v) for v in spec["shape"])
            if spec["dtype"] != dtype or len(shape) != 2 or shape[1] != cols or shape[0] < 0:
                raise StorageError(f"{path}: corrupt surface file ({name}: {spec['dtype']} {shape})")
            offset = int(spec["offset"])
            nbytes = shape[0] * cols * np.dtype(dtype).itemsize
            if offset % _ALIGN or offset + nbytes > size or nbytes != int(spec["nbytes"]):
                raise StorageError(f"{path}: corrupt surface file ({name} at {offset}, {nbytes} bytes)")
            if shape[0] == 0:  # np.memmap cannot map zero bytes
                a: np.ndarray = np.empty(shape, dtype=dtype)
                a.setflags(write=False)
            else:
                a = np.memmap(path, dtype=dtype, mode="r", offset=offset, shape=shape)
            if verify and zlib.crc32(_flat_bytes(a)) != int(spec["crc32"]):
                raise StorageError(f"{path}: corrupt surface file ({name} checksum mismatch)")
            arrays[name] = a
    except (KeyError, TypeError, ValueError) as e:
        if isinstance(e, StorageError):
            raise
        raise StorageError(f"{path}: corrupt surface file header ({type(e).__name__}: {e})") from e
    n, t = arrays["vertices"].shape[0], arrays["triangles"].shape[0]
    if verify:
        for name, lo, hi in (("triangles", 0, n), ("neighbors", -1, t), ("constrained_edges", 0, n)):
            a = arrays[name]
            if a.size and (int(a.min()) < lo or int(a.max()) >= hi):
                raise StorageError(f"{path}: corrupt surface file ({name} index out of range)")
    crs = None
    if head.get("crs") is not None:
        import pyproj

        try:
            crs = pyproj.CRS.from_wkt(head["crs"])
        except pyproj.exceptions.CRSError as e:
            raise StorageError(f"{path}: the saved CRS cannot be read by this PROJ: {e}") from e
        crs = _with_authority(crs)
    try:
        conflicts = [_conflict_from_json(c) for c in head.get("conflicts", [])]
    except (KeyError, TypeError, ValueError) as e:
        raise StorageError(f"{path}: corrupt surface file header (conflicts: {e})") from e
    surface = cls(
        arrays["vertices"],
        arrays["triangles"],
        arrays["neighbors"],
        arrays["constrained_edges"],
        crs,
        conflicts,
    )
    surface.warnings = [str(w) for w in head.get("warnings", [])]
    if head["version"] == 1:
        # migration: version 1 kept no lake records; recover them from the TIN
        surface.lakes = detect_lakes(surface)
    else:
        try:
            raw = head.get("lakes")
            surface.lakes = [Lake.from_json(d) for d in raw] if raw is not None else None
        except (KeyError, TypeError, ValueError) as e:
            raise StorageError(f"{path}: corrupt surface file header (lakes: {e})") from e
    return surface


def migrate(path: str | os.PathLike[str], cls: type[SurfaceData]) -> int:
    """Rewrite a surface file in the current format (atomically); returns the version it had.

    ``cls`` is the surface class to load it as (:class:`~breakline.surface.Surface`).
    A file already at :data:`FORMAT_VERSION` is left untouched.
    """
    path = Path(path)
    old = int(_read_header(path)["version"])
    if old != FORMAT_VERSION:
        surface = load(cls, path)
        # the maps must not outlive the rename on platforms that lock mapped files
        save(surface, path)
    return old
