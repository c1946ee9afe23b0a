"""Checks of survey points and breaklines against lakes: dropped, overlaps, contacts, shores."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._geometry import point_segment_distance, points_in_rings, ring_edges, segment_intersections
from ..conflicts import ConflictLog
from ..io import Line, PointSet, Polygon, SurfaceInput
from .rings import check_boundaries_hold_points, check_rings

__all__ = [
    "check_input_polygons",
    "check_lake_breaklines",
    "check_lake_overlaps",
    "check_shores",
    "drop_lake_points",
    "has_duplicate_xy",
    "median_spacing",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]


def check_input_polygons(inp: SurfaceInput) -> None:
    """Refuse (InputError) lake and boundary rings that are not simple, holes outside their ring, and a
    boundary holding none of the points that carry a z (:mod:`.rings`, exact predicates)."""
    check_rings(inp.lakes + inp.boundaries)
    if inp.boundaries:
        with_z = [inp.points.xyz[:, :2]]
        with_z += [ln.xy for ln in inp.breaklines if ln.z is not None]
        with_z += [r[:, :2] for lake in inp.lakes for r in lake.rings]
        check_boundaries_hold_points(inp.boundaries, np.concatenate(with_z))


def drop_lake_points(log: ConflictLog, pts: PointSet, lakes: list[Polygon]) -> PointSet:
    """``pts`` without the points strictly inside a lake (not on an island), each reported."""
    if not lakes:
        return pts
    keep = np.ones(len(pts), dtype=bool)
    for lake in lakes:
        inside = points_in_rings(pts.xyz[:, :2], lake.rings) & keep
        for i in np.flatnonzero(inside):
            log.add(
                "point_in_lake",
                pts.xyz[i],
                f"{pts.label(int(i))} lies inside lake {lake.where.label()} (level {lake.level:.10g}); dropped",
                *pts.where(int(i)),
                z=(float(pts.xyz[i, 2]), float(lake.level or 0.0)),
            )
        keep &= ~inside
    return pts.subset(keep)


def has_duplicate_xy(xy: FloatArray) -> bool:
    """True iff two rows of (n, 2) ``xy`` have the same x and y (as ``==`` says: -0 is 0).

    Sorting x alone is ~20x cheaper than sorting (x, y) pairs, and
    distinct x values (the usual survey) prove there are none; otherwise
    only the points whose x is shared (e.g. breakline vertices on a
    common grid) are compared on y.
    """
    x = xy[:, 0]
    xs = np.sort(x)
    tie = xs[1:] == xs[:-1]
    if not tie.any():
        return False
    order = np.argsort(x)
    tie = x[order[1:]] == x[order[:-1]]
    shared = np.zeros(x.size, dtype=bool)
    shared[1:] = tie
    shared[:-1] |= tie
    c = xy[order[shared]]
    c = c[np.lexsort((c[:, 1], c[:, 0]))]
    return bool(np.any(np.all(c[1:] == c[:-1], axis=1)))


def _overlap(lj: Polygon, li: Polygon) -> FloatArray | None:
    """A point where two lakes overlap: where their rings cross, else a
    vertex of one inside the other; None if they do not overlap."""
    aj, bj = ring_edges(lj.rings)
    ai, bi = ring_edges(li.rings)
    ii, _, t, _ = segment_intersections(aj, bj, ai, bi)
    if ii.size:
        return aj[ii[0]] + t[0] * (bj[ii[0]] - aj[ii[0]])
    inside = points_in_rings(np.concatenate(lj.rings), li.rings)
    if inside.any():
        return np.concatenate(lj.rings)[np.argmax(inside)]
    inside = points_in_rings(np.concatenate(li.rings), lj.rings)
    if inside.any():
        return np.concatenate(li.rings)[np.argmax(inside)]
    return None


def check_lake_overlaps(log: ConflictLog, lakes: list[Polygon]) -> None:
    """Report every pair of overlapping lakes (the first one's level wins there)."""
    for j, lj in enumerate(lakes):
        for i in range(j):
            li = lakes[i]
            hit = _overlap(lj, li)
            if hit is not None:
                log.add(
                    "lake_overlap",
                    hit,
                    f"lake {lj.where.label()} (level {lj.level:.10g}) overlaps lake {li.where.label()} "
                    f"(level {li.level:.10g}); the first, {li.where.label()}, wins where they overlap",
                    lj.where,
                    None,
                    z=(float(lj.level or 0.0), float(li.level or 0.0)),
                )


def _contact(ln: Line, lake: Polygon) -> tuple[FloatArray, int, str] | None:
    """Where a breakline first meets a lake: (x, y, its coordinate index,
    "enters" or "touches"); None if it stays outside."""
    p, q = ln.xy[:-1], ln.xy[1:]
    a, b = ring_edges(lake.rings)
    inside = points_in_rings(ln.xy, lake.rings)
    ii, _, t, _ = segment_intersections(p, q, a, b)
    if inside.any():
        j = int(np.argmax(inside))
        return ln.xy[j], int(ln.coordinate[j]), "enters"
    if ii.size == 0:
        return None
    j = int(ii[np.argmin(ii + t)])
    return ln.xy[j] + t[np.argmin(ii + t)] * (q[j] - p[j]), int(ln.coordinate[j]), "touches"


def check_lake_breaklines(log: ConflictLog, lakes: list[Polygon], lines: list[Line]) -> None:
    """Report every breakline that enters or touches a lake (flat at its level there)."""
    for ln in lines:
        for lake in lakes:
            contact = _contact(ln, lake)
            if contact is None:
                continue
            at, coord, what = contact
            log.add(
                "lake_breakline",
                at,
                f"breakline {ln.where.label(coord)} {what} lake {lake.where.label()}; "
                f"inside the lake and on its shore it is at the lake level {lake.level:.10g}",
                ln.where,
                coord,
                z=(float(lake.level or 0.0),),
            )


def median_spacing(xy: FloatArray, triangles: IntArray) -> float | None:
    """Median distance from a point to its nearest TIN neighbour; None without triangles."""
    if triangles.shape[0] == 0:
        return None
    # Each triangle's sides, not the distinct edges: an interior edge then
    # counts twice (with its ends swapped, the same length: hypot ignores
    # signs), which leaves every minimum as it is and saves finding them.
    near = np.full(xy.shape[0], np.inf)
    for i in range(3):
        a, b = triangles[:, (i + 1) % 3], triangles[:, (i + 2) % 3]
        length = np.hypot(*(xy[b] - xy[a]).T)
        np.minimum.at(near, a, length)
        np.minimum.at(near, b, length)
    near = near[np.isfinite(near)]
    return float(np.median(near)) if near.size else None


def check_shores(log: ConflictLog, pts: PointSet, lakes: list[Polygon], distance: float) -> None:
    """Report survey points outside a lake, within ``distance`` of its shore, below its level."""
    if distance <= 0 or len(pts) == 0:
        return
    xy, z = pts.xyz[:, :2], pts.xyz[:, 2]
    for lake in lakes:
        if lake.level is None:  # the readers give every lake a level; only boundaries have none
            continue
        a, b = ring_edges(lake.rings)
        lo, hi = a.min(axis=0) - distance, a.max(axis=0) + distance
        cand = np.flatnonzero(np.all((xy >= lo) & (xy <= hi), axis=1) & (z < lake.level))
        if cand.size == 0:
            continue
        d = point_segment_distance(xy[cand], a, b)
        for i, di in zip(cand[d <= distance], d[d <= distance], strict=True):
            log.add(
                "below_water_level",
                xy[i],
                f"{pts.label(int(i))} is {di:.4g} from the shore of lake {lake.where.label()} and "
                f"{lake.level - z[i]:.4g} below its level {lake.level:.10g} (reported only)",
                *pts.where(int(i)),
                z=(float(z[i]), float(lake.level or 0.0)),
            )
