"""Certification: is a triangle of a tile's local CDT a triangle of the whole survey's CDT?

A task triangulates only the points inside its *read region* (the tile's
box grown by a halo, :class:`ReadRegion`) together with every breakline
that touches that region, whole. A triangle ``t`` of that local CDT is
certified when its circumcircle (the closed disk) lies strictly inside
the read region. Then ``t`` is a triangle of the global CDT:

* Chew (1989, *Constrained Delaunay triangulations*, Algorithmica 4, §2)
  defines the CDT of points P and segments S: a triangle (or edge) is in
  it when it crosses no segment and there is a circle through its corners
  containing no point of P *visible* from its interior (visibility being
  blocked by segments). For a triangle that circle is its circumcircle.
* Every global point inside the disk is inside the read region, so it was
  read: survey points by the region filter, breakline vertices and their
  crossings because every line touching the region is present whole.
* Every segment that could block visibility inside the disk, or that
  could cross ``t``, meets the disk, hence the region, so it is present:
  a point is visible from ``t`` locally exactly when it is globally.

So ``t`` satisfies Chew's condition for the global input, and is in the
global CDT (which is unique when no four visible vertices are cocircular;
ties are the caveat, see the package docstring).

The survey has nothing beyond its bounding box, so a side of the read
region that reaches past the box is open (unbounded): hull triangles,
whose circumcircles reach far outside, are certified once the halo covers
the survey's extent on that side. Pixels outside the global TIN are NaN in
both; a pixel is certified NaN only if it lies outside the survey's convex
hull by a margin (:func:`outside_hull`).

The tests are conservative, never exact: circumcentre and radius are
computed in floating point and the disk's bounding box is grown by a bound
on their rounding error (a relative ``16 eps`` on every term, scaled by the
triangle's conditioning ``1 / |d|``, plus ``1e-12`` of the radius and four
ulps of the coordinates) before it must lie strictly inside; a triangle
that fails only by rounding is merely not certified, which costs a halo
growth, never a wrong pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..rasters import Bounds

__all__ = ["Chords", "ReadRegion", "certified", "crossing_chords", "outside_hull"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_EPS = float(np.finfo(np.float64).eps)


@dataclass(frozen=True)
class ReadRegion:
    """The box a task read, each side None where it reaches past the survey's box (open)."""

    xmin: float | None
    ymin: float | None
    xmax: float | None
    ymax: float | None

    @classmethod
    def around(cls, tile: Bounds, halo: float, survey: Bounds) -> ReadRegion:
        """The tile's box grown by ``halo``, sides past the survey's box open."""
        xmin, ymin, xmax, ymax = tile[0] - halo, tile[1] - halo, tile[2] + halo, tile[3] + halo
        return cls(
            None if xmin <= survey[0] else xmin,
            None if ymin <= survey[1] else ymin,
            None if xmax >= survey[2] else xmax,
            None if ymax >= survey[3] else ymax,
        )

    @property
    def box(self) -> Bounds:
        """The region as a finite box (open sides at +-inf)."""
        inf = float("inf")
        return (
            -inf if self.xmin is None else self.xmin,
            -inf if self.ymin is None else self.ymin,
            inf if self.xmax is None else self.xmax,
            inf if self.ymax is None else self.ymax,
        )

    @property
    def everything(self) -> bool:
        """All sides open: the region holds the whole survey, so every local triangle is global."""
        return self.xmin is None and self.ymin is None and self.xmax is None and self.ymax is None


def _disk(
    a: FloatArray, b: FloatArray, c: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
    """Circumcentre x, y, radius grown by the rounding bound (module docstring), that growth, and whether
    they are finite."""
    bx, by = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    cx, cy = c[:, 0] - a[:, 0], c[:, 1] - a[:, 1]
    d = 2.0 * (bx * cy - by * cx)
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    nx = cy * b2 - by * c2
    ny = bx * c2 - cx * b2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ux, uy = nx / d, ny / d
        r = np.hypot(ux, uy)
        dabs = 2.0 * (np.abs(bx * cy) + np.abs(by * cx))
        nabs = np.maximum(np.abs(cy) * b2 + np.abs(by) * c2, np.abs(bx) * c2 + np.abs(cx) * b2)
        err = 16.0 * _EPS * (nabs + r * dabs) / np.abs(d)
        scale = np.maximum(np.abs(a).max(axis=1), np.abs(np.column_stack([b, c])).max(axis=1))
        reach = r + 2.0 * err + 1e-12 * r + 4.0 * _EPS * scale
    ok = np.isfinite(reach) & np.isfinite(ux) & np.isfinite(uy) & (d != 0)
    return a[:, 0] + ux, a[:, 1] + uy, reach, reach - r, ok


def _beyond(u: FloatArray, v: FloatArray, w: FloatArray, p: FloatArray, margin: FloatArray) -> BoolArray:
    """Per row: ``p`` is surely on the other side of the line u-v than ``w``, by more than ``margin``."""
    ex, ey = v[:, 0] - u[:, 0], v[:, 1] - u[:, 1]
    dp = ex * (p[:, 1] - u[:, 1]) - ey * (p[:, 0] - u[:, 0])
    dw = ex * (w[:, 1] - u[:, 1]) - ey * (w[:, 0] - u[:, 0])
    length = np.hypot(ex, ey)
    slack = 8.0 * _EPS * (np.abs(ex * (p[:, 1] - u[:, 1])) + np.abs(ey * (p[:, 0] - u[:, 0])))
    with np.errstate(invalid="ignore"):
        return (np.sign(dp) * np.sign(dw) < 0) & (np.abs(dp) - slack > 2.0 * margin * length)


@dataclass(frozen=True)
class Chords:
    """Constraint pieces that cut a triangle's circumdisk, each ``(tri, u, v, w)``.

    ``tri`` ((k,) int) the triangle; ``u``, ``v`` ((k, 2)) the ends of a
    constraint piece whose line meets the disk only inside the piece (its ends
    on the circle, i.e. corners of the triangle, or surely outside the disk);
    ``w`` ((k, 2)) a corner of the triangle strictly on its side. The part of
    the disk beyond such a chord cannot be seen from the triangle.
    """

    tri: npt.NDArray[np.intp]
    u: FloatArray
    v: FloatArray
    w: FloatArray

    @classmethod
    def own(cls, a: FloatArray, b: FloatArray, c: FloatArray, constrained: BoolArray) -> Chords:
        """The triangles' own constrained edges ((t, 3): edge k, opposite corner k, is a constraint)."""
        corners = (a, b, c)
        idx = [np.nonzero(constrained[:, k])[0] for k in range(3)]
        return cls(
            np.concatenate(idx),
            np.concatenate([corners[(k + 1) % 3][idx[k]] for k in range(3)]),
            np.concatenate([corners[(k + 2) % 3][idx[k]] for k in range(3)]),
            np.concatenate([corners[k][idx[k]] for k in range(3)]),
        )

    def __add__(self, other: Chords) -> Chords:
        return Chords(
            np.concatenate([self.tri, other.tri]),
            np.concatenate([self.u, other.u]),
            np.concatenate([self.v, other.v]),
            np.concatenate([self.w, other.w]),
        )


def circumdisks(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(x, y, reach) of each circumdisk: centre and radius grown by the rounding bound; reach NaN if degenerate."""
    x, y, reach, _, ok = _disk(a, b, c)
    return x, y, np.where(ok, reach, np.nan)


def _hull_cut(box: list[FloatArray], x: FloatArray, y: FloatArray, reach: FloatArray, hull: FloatArray) -> None:
    """Tighten each disk's box to the disk's part inside the convex ``hull`` (counter-clockwise), edge by edge.

    Beyond a hull edge's line there is nothing, so the disk's extreme point
    in a direction, where surely beyond, is replaced by the farther end of
    the chord the line cuts from the (grown) disk, itself grown by a
    relative 1e-9 (the half chord is computed as sqrt((R - |h|)(R + |h|)),
    well conditioned even near tangency).
    """
    p0, p1 = hull, np.roll(hull, -1, axis=0)
    d = p1 - p0
    length = np.hypot(d[:, 0], d[:, 1])
    ok = length > 0
    p0, d = p0[ok], d[ok] / length[ok, None]
    n = np.column_stack([-d[:, 1], d[:, 0]])  # left normal: the hull's inside
    for k in range(p0.shape[0]):
        h = (x - p0[k, 0]) * n[k, 0] + (y - p0[k, 1]) * n[k, 1]  # signed distance of the centre, inside > 0
        with np.errstate(invalid="ignore"):
            half = np.sqrt(np.maximum(reach - np.abs(h), 0.0) * (reach + np.abs(h)))
        fx, fy = x - h * n[k, 0], y - h * n[k, 1]
        ends_x = (fx - half * d[k, 0], fx + half * d[k, 0])
        ends_y = (fy - half * d[k, 1], fy + half * d[k, 1])
        slack = 1e-9 * reach + 4.0 * _EPS * (np.abs(x) + np.abs(y))
        for side, (dx, dy) in enumerate(((-1.0, 0.0), (0.0, -1.0), (1.0, 0.0), (0.0, 1.0))):
            # signed distance of the disk's extreme point from the line: surely outside when below -slack
            outside = h + reach * (dx * n[k, 0] + dy * n[k, 1]) < -slack
            axis_ends = ends_x if side % 2 == 0 else ends_y
            if side < 2:
                bound = np.minimum(*axis_ends) - slack
                box[side] = np.where(outside, np.maximum(box[side], bound), box[side])
            else:
                bound = np.maximum(*axis_ends) + slack
                box[side] = np.where(outside, np.minimum(box[side], bound), box[side])


def certified(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    region: ReadRegion,
    chords: Chords | None = None,
    hull: FloatArray | None = None,
) -> BoolArray:
    """Per triangle (corners (t, 2) ``a``, ``b``, ``c``): surely every point that could decide it (module
    docstring) lies strictly inside ``region``.

    ``chords``: constraint pieces cutting the disks (:class:`Chords`). Only
    the disk on the triangle's side of each chord must lie inside: its
    bounding box is taken side by side (the disk's extreme point where it is
    not surely beyond the chord, else the nearer end of the piece, which
    bounds the chord's ends), which is conservative. Without this, a triangle
    beside a breakline, whose circumcircle reaches across it, would grow the
    halo for no reason.

    ``hull``: the survey's convex hull ((h, 2), counter-clockwise); nothing
    exists outside it, so only the disk's part inside it must lie inside the
    region (:func:`_hull_cut`): hull triangles, whose circumcircles are huge,
    are certified without reading the whole survey.
    """
    if region.everything:
        return np.ones(a.shape[0], dtype=bool)
    x, y, reach, grown, ok = _disk(a, b, c)
    box = [x - reach, y - reach, x + reach, y + reach]
    if chords is not None and chords.tri.size:
        t, u, v, w = chords.tri, chords.u, chords.v, chords.w
        xm, ym, rm, gm = x[t], y[t], reach[t], grown[t]
        for side, (dx, dy) in enumerate(((-1.0, 0.0), (0.0, -1.0), (1.0, 0.0), (0.0, 1.0))):
            extreme = np.column_stack([xm + dx * rm, ym + dy * rm])
            # the computed extreme is within 2 * growth of the true one
            cut = _beyond(u, v, w, extreme, 2.0 * gm) & ok[t]
            axis = side % 2
            if side < 2:
                np.maximum.at(box[side], t[cut], np.minimum(u[cut, axis], v[cut, axis]))
            else:
                np.minimum.at(box[side], t[cut], np.maximum(u[cut, axis], v[cut, axis]))
    if hull is not None and hull.shape[0] >= 3:
        _hull_cut(box, x, y, reach, hull)
    xmin, ymin, xmax, ymax = region.box
    with np.errstate(invalid="ignore"):
        ok &= (box[0] > xmin) & (box[1] > ymin) & (box[2] < xmax) & (box[3] < ymax)
    return ok


def crossing_chords(
    a: FloatArray, b: FloatArray, c: FloatArray, tri: npt.NDArray[np.intp], pu: FloatArray, pv: FloatArray
) -> Chords:
    """The constraint pieces (``pu``, ``pv``: (e, 2) ends) that cut the circumdisks of triangles ``tri``
    ((f,) indices into the corners) through and through: each end a corner of the triangle (on the circle)
    or surely outside the disk, and the centre's foot on the piece strictly inside it (so the chord, whose
    midpoint the foot is, is part of the piece)."""
    x, y, reach = circumdisks(a[tri], b[tri], c[tri])
    f = np.repeat(np.arange(tri.size), pu.shape[0])
    e = np.tile(np.arange(pu.shape[0]), tri.size)
    cen = np.column_stack([x[f], y[f]])
    u, v = pu[e], pv[e]
    r = reach[f]
    tri_corners = np.stack([a[tri], b[tri], c[tri]], axis=1)[f]  # (k, 3, 2)
    with np.errstate(invalid="ignore"):
        # an end on the circle is a corner of the triangle itself
        out_u = (np.hypot(*(u - cen).T) > r * (1 + 4 * _EPS)) | (tri_corners == u[:, None, :]).all(axis=2).any(axis=1)
        out_v = (np.hypot(*(v - cen).T) > r * (1 + 4 * _EPS)) | (tri_corners == v[:, None, :]).all(axis=2).any(axis=1)
        d = v - u
        s = ((cen - u) * d).sum(axis=1) / (d * d).sum(axis=1)
        keep = out_u & out_v & (s > 1e-9) & (s < 1.0 - 1e-9)
    f, e = f[keep], e[keep]
    corners = np.stack([a[tri[f]], b[tri[f]], c[tri[f]]], axis=1)  # (k, 3, 2)
    u, v = pu[e], pv[e]
    d = v - u
    side = d[:, None, 0] * (corners[:, :, 1] - u[:, None, 1]) - d[:, None, 1] * (corners[:, :, 0] - u[:, None, 0])
    w = corners[np.arange(f.size), np.argmax(np.abs(side), axis=1)]
    return Chords(tri[f], u, v, w)


def outside_hull(q: FloatArray, hull: FloatArray) -> BoolArray:
    """Per (m, 2) query: surely strictly outside the convex polygon ``hull`` ((h, 2), counter-clockwise).

    Outside when some edge has the point on its right by more than a bound
    on the rounding of the orientation determinant.
    """
    out = np.zeros(q.shape[0], dtype=bool)
    if hull.shape[0] < 3:
        return ~out
    a, b = hull, np.roll(hull, -1, axis=0)
    ex, ey = (b - a)[:, 0], (b - a)[:, 1]
    for k in range(0, q.shape[0], 1 << 14):
        p = q[k : k + (1 << 14)]
        px, py = p[:, None, 0] - a[None, :, 0], p[:, None, 1] - a[None, :, 1]
        det = ex[None, :] * py - ey[None, :] * px
        # each difference is rounded relative to itself, each product and the sum once more
        bound = 8.0 * _EPS * (np.abs(ex[None, :] * py) + np.abs(ey[None, :] * px))
        out[k : k + p.shape[0]] = (det < -bound).any(axis=1)
    return out
