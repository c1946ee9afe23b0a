"""The LAS / LAZ reader (optional: laspy): a point cloud -> :class:`SurfaceInput`."""

from __future__ import annotations

import os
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

__all__ = ["read_las"]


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
    return SurfaceInput(points=pts, crs=_crs.as_crs(crs) if crs is not None else _file_crs(las))


def _read(p: Path) -> laspy.LasData:
    """The whole file, read by laspy."""
    try:
        import laspy
    except ImportError:
        raise ImportError("reading LAS/LAZ files needs laspy: pip install 'breakline[las]'") from None
    try:
        return laspy.read(p)
    except (OSError, laspy.errors.LaspyException) as exc:
        raise InputError(f"cannot read LAS file {str(p)!r}: {exc}") from None


def _xyz(las: laspy.LasData) -> FloatArray:
    """(n, 3) float64 x, y, z (scaled and offset, as the file means them)."""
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
