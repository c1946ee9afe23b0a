"""Which triangles of a surface are water: from its lake records, or recovered from a TIN without them.

A region is a maximal set of triangles connected across unconstrained edges
(:meth:`breakline.tin.Tin.regions`); lake shores are constraints, so a
region is wholly water or wholly land.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ._geometry import points_in_rings
from .lakes import Lake, planar_area
from .tin import Tin

if TYPE_CHECKING:
    from .surface_data import SurfaceData

__all__ = ["detect_lakes", "lake_triangles"]


def _regions(surface: SurfaceData) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Region label per triangle and one representative triangle per label."""
    region = np.asarray(surface.tin.regions(surface.constrained_edges), dtype=np.int64)
    # labels are 0, 1, ... in order of each region's lowest triangle id
    rep = np.flatnonzero(np.diff(np.maximum.accumulate(region), prepend=-1) > 0)
    return region, rep


def lake_triangles(surface: SurfaceData) -> npt.NDArray[np.bool_]:
    """(T,) True for the triangles of ``surface`` that are water.

    From :attr:`Surface.lakes` when the surface has them: a region of
    triangles between constrained edges is water iff a triangle of it has
    its centroid inside a lake (shore minus islands; shores are constraints,
    so a region is wholly in or out). Surfaces without lake records
    (``lakes is None``) fall back to :func:`detect_lakes`' rule.
    """
    tris = np.asarray(surface.triangles)
    out = np.zeros(tris.shape[0], dtype=bool)
    lakes = getattr(surface, "lakes", None)
    if lakes is None:
        return _detected_triangles(surface)
    if tris.shape[0] == 0 or not lakes:
        return out
    region, rep = _regions(surface)
    centroid = np.asarray(surface.vertices)[tris[rep], :2].mean(axis=1)
    water = np.zeros(rep.size, dtype=bool)
    for lake in lakes:
        water |= points_in_rings(centroid, list(lake.rings))
    return water[region]


def _detected_triangles(surface: SurfaceData) -> npt.NDArray[np.bool_]:
    tris = np.asarray(surface.triangles)
    out = np.zeros(tris.shape[0], dtype=bool)
    if tris.shape[0] == 0 or np.asarray(surface.constrained_edges).shape[0] == 0:
        return out
    z = np.asarray(surface.vertices)[:, 2][tris]
    flat = (z[:, 0] == z[:, 1]) & (z[:, 1] == z[:, 2])
    if not flat.any():
        return out
    region = np.asarray(surface.tin.regions(surface.constrained_edges), dtype=np.int64)
    nreg = int(region.max()) + 1
    steep = np.bincount(region, weights=~flat, minlength=nreg)
    zlo = np.full(nreg, np.inf)
    zhi = np.full(nreg, -np.inf)
    np.minimum.at(zlo, region, z[:, 0])
    np.maximum.at(zhi, region, z[:, 0])
    lake = (steep == 0) & (zlo == zhi)
    if lake.all():  # a flat surface is not a lake
        return out
    return lake[region]


def detect_lakes(surface: SurfaceData) -> list[Lake]:
    """Lakes recovered from the TIN alone (for files saved without lake records).

    A lake is a region of triangles bounded by constrained edges in which
    every triangle is flat at one common level. The water of each level is
    dissolved into polygons (:meth:`breakline.tin.Tin.contour_bands` with
    no levels on those triangles); each polygon is one lake, its holes the
    islands. Areas are planar.
    """
    water = _detected_triangles(surface)
    if not water.any():
        return []
    tris = np.asarray(surface.triangles)
    nbrs = np.asarray(surface.neighbors)
    verts = np.asarray(surface.vertices)
    level = verts[tris[:, 0], 2]
    out = []
    for h in np.unique(level[water]):
        keep = water & (level == h)
        new_id = np.cumsum(keep) - 1
        kn = nbrs[keep]
        kn = np.where((kn >= 0) & keep[np.maximum(kn, 0)], new_id[np.maximum(kn, 0)], -1)
        sub = Tin(verts[:, :2], verts[:, 2], tris[keep], kn.astype(np.int32))
        (polygons,) = sub.contour_bands([])
        for poly in polygons:
            rings = tuple(np.ascontiguousarray(r[:-1]) for r in poly)
            out.append(Lake(float(h), rings, planar_area(rings), False, f"lake at {float(h):.10g} (detected)", True))
    return out
