"""Draping 2D lines (breaklines, boundary rings) on the TIN of the survey points alone.

z is interpolated linearly at the line's vertices, and a vertex is added
wherever the line crosses an edge of that TIN, so the draped line follows
the survey surface exactly. Vertices outside the survey points get z along
the line (or from the nearest survey point), reported as ``drape_outside``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._geometry import segment_intersections, unique_edges
from ..conflicts import ConflictLog
from ..errors import InputError
from ..io import Where
from ..tin import Tin
from ..triangulation import triangulate

__all__ = ["Drape"]

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int64]
IntArray = npt.NDArray[np.int32]

# Crossings this close to a segment end (as a fraction of its length) are the end.
_T_EPS = 1e-9
# Segments of a line looked up in the edge grid together: fewer numpy calls
# against more candidate pairs per call.
_SEGMENTS_PER_LOOKUP = 8


def _expand(lo: IndexArray, hi: IndexArray) -> tuple[IndexArray, IndexArray]:
    """For inclusive ranges lo[k]..hi[k]: (k, value) for every value of every range."""
    n = hi - lo + 1
    k = np.repeat(np.arange(lo.size), n)
    start = np.cumsum(n) - n
    return k, lo[k] + np.arange(int(n.sum())) - start[k]


def _distinct(a: IndexArray) -> IndexArray:
    """The distinct values of a small array, ascending (np.unique hashes: slower at this size)."""
    a = np.sort(a)
    keep = np.ones(a.size, dtype=bool)
    keep[1:] = a[1:] != a[:-1]
    return a[keep]


class _EdgeGrid:
    """The survey TIN's edges by the cells of a uniform grid that their boxes overlap.

    A query returns, in ascending order, every edge whose closed box meets
    one of the given closed boxes (and some more): boxes that meet share a
    point, and the cell of that point, since the cell of a coordinate is
    monotone in it. So testing only these edges finds exactly the pairs a
    test against all edges finds, in the same order.
    """

    def __init__(self, lo: FloatArray, hi: FloatArray) -> None:
        self.origin = lo.min(axis=0)
        side = max(1.0, min(4096.0, float(np.sqrt(lo.shape[0] / 8.0))))
        with np.errstate(over="ignore", invalid="ignore"):
            size = (hi.max(axis=0) - self.origin) / side
        # An axis whose extent is 0, subnormal-small or overflows is one cell
        # (of infinite size: every coordinate maps to cell 0 there).
        usable = np.isfinite(size) & (size >= np.finfo(np.float64).tiny)
        self.size = np.where(usable, size, np.inf)
        self.cells = np.where(usable, int(side), 1).astype(np.int64)
        c0, c1 = self._cell(lo), self._cell(hi)
        ex, cx = _expand(c0[:, 0], c1[:, 0])
        ey, cy = _expand(c0[ex, 1], c1[ex, 1])
        edge = ex[ey]
        cell = cy * self.cells[0] + cx[ey]
        # The order inside a cell does not matter: a query sorts what it gathers.
        o = np.argsort(cell)
        self.items = edge[o]
        self.first = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=int(self.cells.prod())))])

    def _cell(self, xy: FloatArray) -> IndexArray:
        with np.errstate(over="ignore", invalid="ignore"):
            c = np.floor((xy - self.origin) / self.size)
        return np.clip(np.nan_to_num(c), 0, self.cells - 1).astype(np.int64)

    def edges_near(self, lo: FloatArray, hi: FloatArray) -> IndexArray:
        """Ascending ids of the edges that may meet any of the boxes lo[k]..hi[k]."""
        c0, c1 = self._cell(lo), self._cell(hi)
        bx, cx = _expand(c0[:, 0], c1[:, 0])
        by, cy = _expand(c0[bx, 1], c1[bx, 1])
        cells = _distinct(cy * self.cells[0] + cx[by])
        start, stop = self.first[cells], self.first[cells + 1]
        _, at = _expand(start, stop - 1)
        return _distinct(self.items[at])


class Drape:
    """The TIN of the survey points, and 2D lines draped on it.

    The TIN is triangulated on first use: a build without 2D lines (and
    without lakes, whose shore check reads its spacing) never needs it.

    Attributes:
        survey: (m, 3) the survey points.
        vertices, triangles, neighbors: their Delaunay triangulation (no
            triangles for fewer than 3 points or all collinear).
    """

    def __init__(self, survey: FloatArray) -> None:
        self.survey = survey
        self._mesh: tuple[FloatArray, IntArray, IntArray] | None = None
        self._tin: Tin | None = None
        self._edges: tuple[FloatArray, FloatArray] | None = None
        self._grid: _EdgeGrid | None = None

    def _triangulated(self) -> tuple[FloatArray, IntArray, IntArray]:
        if self._mesh is None:
            if self.survey.shape[0] >= 3:
                tri = triangulate(self.survey)
                self._mesh = (tri.vertices, tri.triangles, tri.neighbors)
            else:
                none = np.empty((0, 3), dtype=np.int32)
                self._mesh = (self.survey, none, none)
        return self._mesh

    @property
    def vertices(self) -> FloatArray:
        return self._triangulated()[0]

    @property
    def triangles(self) -> IntArray:
        return self._triangulated()[1]

    @property
    def neighbors(self) -> IntArray:
        return self._triangulated()[2]

    def edges(self) -> tuple[FloatArray, FloatArray]:
        """Start and end (x, y, z) of every edge of the survey TIN."""
        if self._edges is None:
            e = unique_edges(self.triangles, self.neighbors)
            self._edges = (self.vertices[e[:, 0]], self.vertices[e[:, 1]])
        return self._edges

    def interpolate(self, xy: FloatArray) -> FloatArray:
        """Linear z of the survey TIN at (k, 2) ``xy``; NaN outside it."""
        if self.triangles.shape[0] == 0:
            return np.full(xy.shape[0], np.nan)
        if self._tin is None:
            v = self.vertices
            self._tin = Tin(v[:, :2], v[:, 2], self.triangles, self.neighbors)
        return np.asarray(self._tin.interpolate_linear(np.ascontiguousarray(xy)), dtype=np.float64)

    def nearest_z(self, xy: FloatArray) -> FloatArray:
        """z of the nearest survey point to each of (k, 2) ``xy`` (in blocks of 256 to bound memory)."""
        out = np.empty(xy.shape[0])
        s = self.survey
        for k in range(0, xy.shape[0], 256):
            d = ((xy[k : k + 256, None, :] - s[None, :, :2]) ** 2).sum(axis=2)
            out[k : k + 256] = s[np.argmin(d, axis=1), 2]
        return out

    def crossings(self, xy: FloatArray, closed: bool) -> tuple[IndexArray, FloatArray, FloatArray, FloatArray]:
        """Where the line ``xy`` crosses TIN edges strictly inside its segments.

        Returns (segment index i, parameter t along it, x, y) and z on the
        TIN edge, ordered along the line, one per place.
        """
        q = np.roll(xy, -1, axis=0) if closed else xy[1:]
        p = xy if closed else xy[:-1]
        ea, eb = self.edges()
        i, j, t, s = self._intersections(p, q)
        ok = (t > _T_EPS) & (t < 1.0 - _T_EPS)
        i, j, t, s = i[ok], j[ok], t[ok], s[ok]
        o = np.lexsort((t, i))
        i, j, t, s = i[o], j[o], t[o], s[o]
        # one crossing per place: a line through a TIN vertex crosses its edges there
        dup = np.zeros(i.size, dtype=bool)
        dup[1:] = (i[1:] == i[:-1]) & (t[1:] - t[:-1] < _T_EPS)
        i, j, t, s = i[~dup], j[~dup], t[~dup], s[~dup]
        cxy = p[i] + t[:, None] * (q[i] - p[i])
        cz = ea[j, 2] + s * (eb[j, 2] - ea[j, 2])
        return i, t, cxy, cz

    def _intersections(
        self, p: FloatArray, q: FloatArray
    ) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], FloatArray, FloatArray]:
        """segment_intersections of p-q with every TIN edge, by testing only the
        edges near each group of segments (the same pairs in the same order)."""
        ea, eb = self.edges()
        if self._grid is None:
            self._grid = _EdgeGrid(np.minimum(ea[:, :2], eb[:, :2]), np.maximum(ea[:, :2], eb[:, :2]))
        parts = []
        for k in range(0, p.shape[0], _SEGMENTS_PER_LOOKUP):
            pk, qk = p[k : k + _SEGMENTS_PER_LOOKUP], q[k : k + _SEGMENTS_PER_LOOKUP]
            near = self._grid.edges_near(np.minimum(pk, qk), np.maximum(pk, qk))
            i, j, t, s = segment_intersections(pk, qk, ea[near, :2], eb[near, :2])
            parts.append((i + k, near[j], t, s))
        if not parts:
            return segment_intersections(p, q, ea[:0, :2], eb[:0, :2])
        i, j, t, s = (np.concatenate(c) for c in zip(*parts, strict=True))
        return i, j, t, s

    def drape(
        self, log: ConflictLog, xy: FloatArray, closed: bool, where: Where, coordinate: IndexArray
    ) -> tuple[FloatArray, IndexArray]:
        """The (k', 3) draped line and, per vertex, its input coordinate index
        (an added vertex: that of its segment's start)."""
        if self.survey.shape[0] == 0:
            raise InputError(f"{where.label()}: cannot drape a 2D {where.role} without survey points (give it z)")
        z = self.interpolate(xy)
        key = np.arange(xy.shape[0], dtype=np.float64)
        pts, zz = xy, z
        if self.triangles.shape[0]:
            i, t, cxy, cz = self.crossings(xy, closed)
            if i.size:
                key = np.concatenate([key, i + t])
                pts = np.concatenate([xy, cxy])
                zz = np.concatenate([z, cz])
                coordinate = np.concatenate([coordinate, coordinate[i]])
        o = np.argsort(key, kind="stable")
        pts, zz, coordinate = pts[o], zz[o], coordinate[o]
        missing = np.isnan(zz)
        if missing.any():
            zz = self._fill_outside(log, pts, zz, missing, closed, where, coordinate)
        return np.column_stack([pts, zz]), coordinate

    def _fill_outside(
        self,
        log: ConflictLog,
        pts: FloatArray,
        zz: FloatArray,
        missing: npt.NDArray[np.bool_],
        closed: bool,
        where: Where,
        coordinate: IndexArray,
    ) -> FloatArray:
        """z of the vertices outside the survey TIN, reported once per line."""
        if missing.all():
            zz = self.nearest_z(pts)
            how = "z from the nearest survey point"
        else:
            seg = np.hypot(*np.diff(np.vstack([pts, pts[:1]]) if closed else pts, axis=0).T)
            arc = np.concatenate([[0.0], np.cumsum(seg)])[: pts.shape[0]]
            zz = zz.copy()
            zz[missing] = np.interp(
                arc[missing],
                arc[~missing],
                zz[~missing],
                period=float(arc[-1] + seg[-1]) if closed else None,
            )
            how = "z interpolated along the line"
        first = int(np.argmax(missing))
        log.add(
            "drape_outside",
            pts[first],
            f"2D {where.role} {where.label(int(coordinate[first]), pts[first].tolist())}: "
            f"{int(missing.sum())} of {pts.shape[0]} vertices lie outside the survey points; {how}",
            where,
            int(coordinate[first]),
        )
        return zz
