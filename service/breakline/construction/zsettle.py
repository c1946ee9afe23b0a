"""The final z of the vertices on constraints: lake level, then breakline z, then draped boundary z.

A vertex on several constraints (where lines cross, a survey point on a
line, a shore on a breakline) gets the z of the highest-priority role
(:data:`~breakline.construction.constraints.LAKE` first); where breaklines cross
with different z the option ``crossing_z`` decides, and a survey point on a
breakline or shore takes the line's z. Vertices inside a lake then take its
level, so lakes are exactly flat.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._geometry import points_in_rings
from ..conflicts import ConflictLog, crossing_z
from ..io import PointSet, Polygon
from ..triangulation import Triangulation
from .constraints import BOUNDARY, BREAKLINE, LAKE, Chain, CoreInput
from .options import SurfaceOptions

__all__ = ["flatten_lakes", "settle_z"]

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class _Claims:
    """The z each constraint segment gives each vertex on it.

    One row per (vertex ``v``, input segment ``s``): the z along the
    segment there ``cz``, its ``chain`` and the chain's ``role``; sorted by
    vertex, then role (top priority first), then segment. Group ``g`` is
    one vertex, its rows from ``starts[g]``; ``top`` marks the rows with
    their group's top-priority role.
    """

    v: IndexArray
    s: IndexArray
    cz: FloatArray
    chain: IndexArray
    role: IndexArray
    starts: IndexArray
    top: npt.NDArray[np.bool_]

    @property
    def vertex(self) -> IndexArray:
        return self.v[self.starts]

    @property
    def group_role(self) -> IndexArray:
        return self.role[self.starts]

    def rows(self, g: int) -> IndexArray:
        """The rows of group ``g`` with its top priority."""
        lo = self.starts[g]
        hi = self.starts[g + 1] if g + 1 < self.starts.size else self.v.size
        return np.arange(lo, hi)[self.top[lo:hi]]


def _claims(tri: Triangulation, core: CoreInput, chains: list[Chain]) -> _Claims:
    V, pts, segs = tri.vertices, core.points, core.segments
    ce, cs = tri.constrained_edges, tri.constrained_edge_segment
    v = np.concatenate([ce[:, 0], ce[:, 1]]).astype(np.int64)
    s = np.concatenate([cs, cs]).astype(np.int64)
    nseg = np.int64(segs.shape[0])
    key = np.unique(v * nseg + s)
    v, s = key // nseg, key % nseg
    # z along the input segment at the vertex (exactly the end's z at an end)
    A, B = pts[segs[s, 0]], pts[segs[s, 1]]
    d = B[:, :2] - A[:, :2]
    t = np.clip(np.einsum("ij,ij->i", V[v, :2] - A[:, :2], d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    cz = A[:, 2] + t * (B[:, 2] - A[:, 2])
    cz = np.where(t == 1.0, B[:, 2], cz)
    chain = core.segment_chain[s]
    role = np.array([chains[c].role for c in range(len(chains))], dtype=np.int64)[chain]
    o = np.lexsort((s, role, v))
    v, s, cz, chain, role = v[o], s[o], cz[o], chain[o], role[o]
    starts = np.flatnonzero(np.concatenate([[True], v[1:] != v[:-1]]))
    gid = np.repeat(np.arange(starts.size), np.diff(np.append(starts, v.size)))
    top = role == role[starts][gid]
    return _Claims(v, s, cz, chain, role, starts, top)


def _settle_crossings(
    log: ConflictLog,
    claims: _Claims,
    zres: FloatArray,
    V: FloatArray,
    core: CoreInput,
    chains: list[Chain],
    opts: SurfaceOptions,
) -> None:
    """z (in ``zres``, per group) where breaklines meet with different z, by ``crossing_z``."""
    c, tol = claims, opts.crossing_tolerance
    zt = np.where(c.top, c.cz, np.nan)
    zmin = np.fmin.reduceat(zt, c.starts)
    zmax = np.fmax.reduceat(zt, c.starts)
    gv = c.vertex
    for g in np.flatnonzero((c.group_role == BREAKLINE) & (zmax - zmin > tol)):
        sel = c.rows(int(g))
        _, first = np.unique(c.chain[sel], return_index=True)
        sel = sel[np.sort(first)]  # one claim per line, in input order
        if sel.size < 2:  # a line crossing itself: two claims from one chain
            sel = c.rows(int(g))
        vals = c.cz[sel]
        names = [chains[c.chain[k]].where.label(int(core.segment_start[c.s[k]])) for k in sel]
        text = (
            f"breaklines {' and '.join(names)} meet at ({V[gv[g], 0]:.10g}, {V[gv[g], 1]:.10g}) "
            f"with z {', '.join(f'{x:.10g}' for x in vals)}"
        )
        zres[g] = crossing_z(vals, opts.crossing_z, tol, text)
        log.add(
            "breakline_crossing",
            V[gv[g]],
            f"{text}; crossing_z={str(opts.crossing_z)!r} -> z {zres[g]:.10g}",
            chains[c.chain[sel[0]]].where,
            int(core.segment_start[c.s[sel[0]]]),
            z=tuple(vals),
        )


def _report_points_on_lines(
    log: ConflictLog,
    claims: _Claims,
    z: FloatArray,
    zres: FloatArray,
    V: FloatArray,
    core: CoreInput,
    chains: list[Chain],
    survey: PointSet,
    tolerance: float,
) -> None:
    """Report survey points on a breakline or shore whose z differs from the line's."""
    c = claims
    gv = c.vertex
    on = np.flatnonzero((gv < core.survey_count) & (c.group_role != BOUNDARY) & (np.abs(z[gv] - zres) > tolerance))
    for g in on:
        i = int(gv[g])
        k = c.starts[g]
        ch = chains[c.chain[k]]
        what = "the shore of lake" if ch.role == LAKE else "breakline"
        log.add(
            "point_on_breakline",
            V[i],
            f"{survey.label(i)} lies on {what} {ch.where.label(int(core.segment_start[c.s[k]]))} whose z there is "
            f"{zres[g]:.10g}; the line's z is used",
            *survey.where(i),
            z=(float(z[i]), float(zres[g])),
        )


def settle_z(
    log: ConflictLog,
    tri: Triangulation,
    core: CoreInput,
    chains: list[Chain],
    survey: PointSet,
    opts: SurfaceOptions,
) -> tuple[FloatArray, IndexArray]:
    """Final z of every vertex of ``tri`` (the module docstring's rule).

    Returns z and, per vertex, the lake whose shore settled it (-1: none).
    """
    V = tri.vertices
    z = V[:, 2].copy()
    lake_of = np.full(V.shape[0], -1, dtype=np.int64)
    if tri.constrained_edges.shape[0] == 0:
        return z, lake_of
    claims = _claims(tri, core, chains)
    zres = claims.cz[claims.starts].copy()
    _settle_crossings(log, claims, zres, V, core, chains, opts)
    _report_points_on_lines(log, claims, z, zres, V, core, chains, survey, opts.crossing_tolerance)
    gv, groles = claims.vertex, claims.group_role
    z[gv] = zres
    owner = np.array([ch.owner for ch in chains], dtype=np.int64)
    is_lake = groles == LAKE
    lake_of[gv[is_lake]] = owner[claims.chain[claims.starts[is_lake]]]
    return z, lake_of


def flatten_lakes(vertices: FloatArray, lakes: list[Polygon], lake_of: IndexArray) -> FloatArray:
    """``vertices`` (n, 3) with z at the lake level inside each lake and on
    its shore (in place); the first lake wins where lakes overlap."""
    for k in range(len(lakes) - 1, -1, -1):
        lake = lakes[k]
        vertices[points_in_rings(vertices[:, :2], lake.rings) | (lake_of == k), 2] = lake.level
    return vertices
