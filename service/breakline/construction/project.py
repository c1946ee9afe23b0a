"""Step 1 of a build: the inputs projected to one working CRS and merged."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .. import crs as _crs
from ..io import SurfaceInput, check_lonlat, merge, to_crs

if TYPE_CHECKING:
    import pyproj

__all__ = ["project", "working_crs"]


def working_crs(inputs: Sequence[SurfaceInput]) -> pyproj.CRS | None:
    """The CRS a surface is built in: the first projected CRS of the inputs,
    else (all lon/lat) the UTM zone of their centroid; None without any CRS.
    Never degrees: the core's geometry is planar."""
    crss = [_crs.check_surface_crs(i.crs) for i in inputs if i.crs is not None]
    projected = [c for c in crss if not _crs.is_geographic(c)]
    if projected:
        return projected[0]
    if not crss:
        return None
    lonlat = []
    for inp in inputs:
        if inp.crs is not None:
            check_lonlat(inp)
            lonlat.append(_crs.transform_xy(inp.all_xy(), inp.crs, _crs.WGS84))
    return _crs.working_crs_for(_crs.as_crs(_crs.WGS84), np.concatenate(lonlat))


def project(inputs: Sequence[SurfaceInput]) -> tuple[SurfaceInput, list[bool]]:
    """The inputs in their working CRS, merged into one; and per lake (in
    merged order) whether it came as lon/lat, so its area is geodesic."""
    work = working_crs(inputs)
    merged = merge([to_crs(i, work) for i in inputs])
    merged.crs = work
    geodesic = [i.crs is not None and _crs.is_geographic(i.crs) for i in inputs for _ in i.lakes]
    return merged, geodesic
