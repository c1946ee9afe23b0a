"""The LAS / LAZ reader (optional: laspy): a point cloud -> :class:`SurfaceInput`."""

from __future__ import annotations

import os
import struct
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import crs as _crs
from ..errors import InputError
from .model import FloatArray, PointSet, SurfaceInput

if TYPE_CHECKING:
    import laspy
    import pyproj

__all__ = ["check_header", "read_las"]


def read_las(
    path: str | os.PathLike[str],
    crs: _crs.CrsLike | None = None,
    classes: Iterable[int] | None = None,
    *,
    default_crs: _crs.CrsLike | None = None,
) -> SurfaceInput:
    """Read survey points from a LAS / LAZ file (needs the ``las`` extra: laspy).

    Args:
        path: the file.
        crs: the CRS of the coordinates; default the CRS in the file header
            (if any), else ``default_crs`` (None: planar, unknown).
        classes: keep only these ASPRS classification codes (e.g. ``[2]`` for
            ground); None keeps every point.

    Raises:
        ImportError: laspy is not installed.
        InputError: unreadable file, NaN coordinates.
    """
    p = Path(path)
    las = _read(p)
    xyz = _xyz(las)
    index = np.arange(xyz.shape[0], dtype=np.int64)
    if classes is not None:
        keep = np.isin(np.asarray(las.classification), np.fromiter(classes, dtype=np.int64))
        xyz, index = xyz[keep], index[keep]
    bad = np.flatnonzero(~np.isfinite(xyz).all(axis=1))
    if bad.size:
        raise InputError(f"{p.name}: point {int(index[bad[0]])}: coordinate is NaN or infinite")
    pts = PointSet.from_source(xyz, index, p.name, "las")
    own = _crs.as_crs(crs) if crs is not None else _file_crs(las)
    return SurfaceInput(points=pts, crs=own if own is not None or default_crs is None else _crs.as_crs(default_crs))


# The public header block (ASPRS LAS 1.0-1.4): the fields that size the
# file, at their fixed offsets. laspy trusts them: a header claiming 2**40
# points, or random bytes after "LASF", made it allocate and read for
# minutes. They are checked against the file's size first.
_HEADER_MIN = 227  # LAS 1.0-1.2; 1.3 is 235, 1.4 is 375 bytes
_VLR_HEADER = 54  # bytes of a variable-length record's header
# the smallest record of each point format (0..10); compressed (LAZ) files set bit 7 (and 6) of the id
_RECORD_MIN = (20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67)
# LAZ cannot be checked exactly: no real compressor stores 64 points in a byte
_LAZ_POINTS_PER_BYTE = 64


def check_header(p: Path) -> None:
    """Refuse a LAS/LAZ file whose header does not fit the file, before laspy reads any of it.

    Raises:
        InputError: not a LAS file, an unknown version or point format, or
            a header whose VLRs or points would need more bytes than the
            file has (names the field and the sizes).
    """
    try:
        size = p.stat().st_size
        with open(p, "rb") as f:
            head = f.read(375)
    except OSError as exc:
        raise InputError(f"cannot read LAS file {str(p)!r}: {exc.strerror}") from None
    bad = f"{p.name}: not a valid LAS file"
    if len(head) < _HEADER_MIN or head[:4] != b"LASF":
        raise InputError(f"{bad}: {len(head)} bytes, no LAS header")
    major, minor = head[24], head[25]
    header_size, offset, n_vlrs, fmt, record = struct.unpack_from("<HIIBH", head, 94)
    count = struct.unpack_from("<I", head, 107)[0]
    if major != 1 or minor > 4:
        raise InputError(f"{bad}: version {major}.{minor} (expected 1.0 to 1.4)")
    if minor >= 4 and len(head) >= 255:
        count = struct.unpack_from("<Q", head, 247)[0] or count
    compressed, fmt = bool(fmt & 0xC0), fmt & 0x3F
    if fmt >= len(_RECORD_MIN) or record < _RECORD_MIN[fmt]:
        raise InputError(f"{bad}: point format {fmt} with {record}-byte records")
    if not _HEADER_MIN <= header_size <= offset <= size:
        raise InputError(f"{bad}: header size {header_size} and point offset {offset} do not fit {size} bytes")
    if header_size + n_vlrs * _VLR_HEADER > offset:
        raise InputError(f"{bad}: {n_vlrs} VLRs do not fit between the header and the points (byte {offset})")
    room = size - offset
    if (count * record > room) if not compressed else (count > room * _LAZ_POINTS_PER_BYTE):
        raise InputError(f"{bad}: the header claims {count} points, more than the file's {room} bytes of points hold")


# What laspy raises on a damaged file whose header fits it, besides LaspyException (found by
# tests/fuzz/fuzz_readers.py): its own errors, and the plain ones of its
# parsing (a compressed point format without the LAZ VLR is a ValueError, a
# short record a struct.error). MemoryError is not among them: the header
# check bounds what laspy allocates.
_PARSE_ERRORS = (OSError, ValueError, EOFError, IndexError, KeyError, struct.error)


def _read(p: Path) -> laspy.LasData:
    """The whole file, read by laspy once its header is known to fit it."""
    try:
        import laspy
    except ImportError:
        raise ImportError("reading LAS/LAZ files needs laspy: pip install 'breakline[las]'") from None
    check_header(p)
    try:
        return laspy.read(p)
    except (laspy.errors.LaspyException, *_PARSE_ERRORS) as exc:
        raise InputError(f"cannot read LAS file {str(p)!r}: {exc}") from None


def _xyz(las: laspy.LasData) -> FloatArray:
    """(n, 3) float64 x, y, z (scaled and offset, as the file means them).

    A header's scale can overflow them: the caller refuses non-finite
    coordinates, so numpy's overflow warning is not raised as well.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return np.column_stack(
            [
                np.asarray(las.x, dtype=np.float64),
                np.asarray(las.y, dtype=np.float64),
                np.asarray(las.z, dtype=np.float64),
            ]
        )


def _file_crs(las: laspy.LasData) -> pyproj.CRS | None:
    """The CRS in the file's header, None if it has none or it cannot be parsed."""
    try:
        crs: pyproj.CRS | None = las.header.parse_crs()
    except Exception:  # noqa: BLE001 - a broken CRS VLR should not stop reading points
        return None
    return crs
