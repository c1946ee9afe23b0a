"""The surface build, step by step: parsed inputs -> the arrays, conflicts and lakes of a surface."""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..conflicts import Conflict, ConflictLog, resolve_duplicates
from ..io import SurfaceInput
from ..lakes import Lake, lakes_from_input
from ..tin import spatially_ordered
from ..triangulation import triangulate
from .checks import (
    check_input_polygons,
    check_lake_breaklines,
    check_lake_overlaps,
    check_shores,
    drop_lake_points,
    has_duplicate_xy,
    median_spacing,
)
from .constraints import assemble, constraint_chains
from .drape import Drape
from .options import SurfaceOptions
from .project import project
from .trim import compact, kept_triangles
from .zsettle import flatten_lakes, settle_z

if TYPE_CHECKING:
    import pyproj

__all__ = ["BuiltSurface", "build_surface"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]

_NO_TRIANGLES = (
    "the surface has no triangles (fewer than 3 distinct points, or all collinear, or all outside the boundary)"
)


@dataclass(frozen=True)
class BuiltSurface:
    """What a build makes: the fields of a :class:`~breakline.surface.Surface`.

    Attributes:
        vertices, triangles, neighbors, constrained_edges, crs, lakes: as on
            the Surface.
        conflicts: every conflict met, in the order found.
        notes: the inputs' warnings (and "no triangles"), before the conflicts'.
    """

    vertices: FloatArray
    triangles: IntArray
    neighbors: IntArray
    constrained_edges: IntArray
    crs: pyproj.CRS | None
    conflicts: tuple[Conflict, ...]
    notes: list[str]
    lakes: list[Lake]


def _shore_distance(opts: SurfaceOptions, drape: Drape) -> float:
    """The option, or twice the survey points' median nearest-neighbour spacing (0 without triangles)."""
    if opts.shore_distance is not None:
        return opts.shore_distance
    med = median_spacing(drape.survey[:, :2], drape.triangles)
    return 2.0 * med if med is not None else 0.0


def build_surface(inputs: Sequence[SurfaceInput], opts: SurfaceOptions) -> BuiltSurface:
    """Build a surface from parsed inputs (the steps of :mod:`breakline.construction`)."""
    inp, geodesic = project(inputs)
    check_input_polygons(inp)
    log = ConflictLog()
    pts = drop_lake_points(log, inp.points, inp.lakes)
    if has_duplicate_xy(pts.xyz[:, :2]):
        pts = resolve_duplicates(pts, opts.duplicate_z, opts.crossing_tolerance, log)
    check_lake_overlaps(log, inp.lakes)
    check_lake_breaklines(log, inp.lakes, inp.breaklines)
    drape = Drape(pts.xyz)
    chains = constraint_chains(log, inp, drape)
    core = assemble(pts.xyz, chains)
    if inp.lakes:
        # The shore check needs the survey TIN's spacing; when no draping
        # built that TIN, it is triangulated beside the surface's own (both
        # release the GIL), and nothing is logged in between, so the
        # conflicts keep their order.
        with ThreadPoolExecutor(max_workers=1) as pool:
            distance = pool.submit(_shore_distance, opts, drape)
            tri = triangulate(core.points, core.segments, engine=opts.engine)
            check_shores(log, pts, inp.lakes, distance.result())
    else:
        tri = triangulate(core.points, core.segments, engine=opts.engine)
    z, lake_of = settle_z(log, tri, core, chains, pts, opts)
    vertices = flatten_lakes(np.column_stack([tri.vertices[:, :2], z]), inp.lakes, lake_of)
    keep = kept_triangles(vertices, tri, inp.boundaries, opts.max_edge_length)
    triangles, neighbors, edges = compact(tri, keep, vertices.shape[0])
    notes = list(inp.warnings)
    if triangles.shape[0] == 0:
        notes.append(_NO_TRIANGLES)
    vertices, triangles, neighbors, edges = spatially_ordered(vertices, triangles, neighbors, edges)
    return BuiltSurface(
        vertices,
        triangles,
        neighbors,
        edges,
        inp.crs,
        tuple(log.items),
        notes,
        lakes_from_input(inp.lakes, geodesic, inp.crs),
    )
