"""Reading a file by its extension: GeoJSON, CSV/XYZ text or LAS/LAZ."""

from __future__ import annotations

import os
from pathlib import Path

from .. import crs as _crs
from ..errors import InputError
from .geojson import read_geojson
from .las import read_las
from .model import SurfaceInput
from .text import read_points_text

__all__ = ["read_file"]


def read_file(
    path: str | os.PathLike[str], crs: _crs.CrsLike | None = None, *, default_crs: _crs.CrsLike | None = None
) -> SurfaceInput:
    """Read one file, by extension: .geojson/.json, .csv/.xyz/.txt/.pts, .las/.laz.

    ``crs`` is the CRS of its coordinates, whatever the file says;
    ``default_crs`` that of a file that names none (a GeoJSON file without
    a ``crs`` member, then not RFC 7946 lon/lat; CSV/XYZ; LAS without one).
    """
    suffix = Path(path).suffix.lower()
    if suffix in (".geojson", ".json"):
        return read_geojson(Path(path), crs=crs, default_crs=default_crs)
    if suffix in (".csv", ".xyz", ".txt", ".pts"):
        return read_points_text(path, crs=crs if crs is not None else default_crs)
    if suffix in (".las", ".laz"):
        return read_las(path, crs=crs, default_crs=default_crs)
    raise InputError(f"{Path(path).name}: unknown file type {suffix!r} (expected GeoJSON, CSV/XYZ or LAS/LAZ)")
