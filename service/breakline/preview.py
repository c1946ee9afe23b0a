"""A PNG preview of a surface: shaded relief, contours, breaklines and lakes.

The picture is composed in numpy, without a renderer, so it is the same
bytes on every machine (no X server, OpenGL or fonts involved):

- elevation sampled on the TIN at pixel centres (``Tin.rasterize``);
- hillshade from that grid (light from azimuth 315, altitude 45 degrees)
  multiplied into a hypsometric colour ramp (green - tan - brown - white);
- lakes (the surface's lake records, :attr:`Surface.lakes`: the regions
  between constrained edges inside a lake's shore, see :func:`lake_triangles`)
  filled blue;
- contour lines at a "nice" interval (10 to 20 levels, every 5th an index
  contour drawn thicker), traced exactly on the TIN (``Tin.contours``) one
  level at a time and stamped into a line mask in bounded batches, so the
  memory is that of the image, however many contour segments there are;
- constrained edges: breaklines red, lake shores dark blue, the surface
  outline dark grey;
- a scale bar and a north arrow (north is up: the image is in the working
  CRS, x east, y north).

Lines are anti-aliased by drawing them on a 3x supersampled mask and
averaging it down. The PNG is encoded with zlib (8-bit RGB).
"""

from __future__ import annotations

import math
import os
import struct
import zlib
from collections.abc import Callable
from typing import TYPE_CHECKING, TypedDict, Unpack

import numpy as np
import numpy.typing as npt

from .atomic import write_bytes_atomic
from .errors import InputError

if TYPE_CHECKING:
    from .surface_data import SurfaceData

__all__ = [
    "MAX_SIZE",
    "RenderOptions",
    "contour_levels",
    "encode_png",
    "hillshade",
    "lake_triangles",
    "layout",
    "render",
    "render_png",
]

#: the largest preview side, in pixels (8192 x 8192 is a 1.5 GiB canvas)
MAX_SIZE = 8192

FloatArray = npt.NDArray[np.float64]

# hypsometric ramp: (position in the z range, RGB 0..1)
_RAMP = np.array(
    [
        (0.00, 0.33, 0.56, 0.33),
        (0.20, 0.56, 0.71, 0.40),
        (0.45, 0.87, 0.84, 0.56),
        (0.70, 0.78, 0.60, 0.42),
        (0.88, 0.66, 0.52, 0.44),
        (1.00, 0.96, 0.95, 0.94),
    ]
)
_BACKGROUND = (1.0, 1.0, 1.0)
_WATER = (0.56, 0.76, 0.93)
_CONTOUR = (0.30, 0.18, 0.08)
_BREAKLINE = (0.84, 0.09, 0.11)
_SHORE = (0.08, 0.30, 0.62)
_OUTLINE = (0.25, 0.25, 0.25)
_SS = 3  # supersampling factor of line masks

# 5x7 bitmap glyphs for the scale bar and north arrow labels
_GLYPHS = {
    "0": ["01110", "10001", "10011", "10101", "11001", "10001", "01110"],
    "1": ["00100", "01100", "00100", "00100", "00100", "00100", "01110"],
    "2": ["01110", "10001", "00001", "00010", "00100", "01000", "11111"],
    "3": ["11111", "00010", "00100", "00010", "00001", "10001", "01110"],
    "4": ["00010", "00110", "01010", "10010", "11111", "00010", "00010"],
    "5": ["11111", "10000", "11110", "00001", "00001", "10001", "01110"],
    "6": ["00110", "01000", "10000", "11110", "10001", "10001", "01110"],
    "7": ["11111", "00001", "00010", "00100", "01000", "01000", "01000"],
    "8": ["01110", "10001", "10001", "01110", "10001", "10001", "01110"],
    "9": ["01110", "10001", "10001", "01111", "00001", "00010", "01100"],
    ".": ["00000", "00000", "00000", "00000", "00000", "01100", "01100"],
    " ": ["00000"] * 7,
    "m": ["00000", "00000", "11010", "10101", "10101", "10001", "10001"],
    "k": ["10000", "10000", "10010", "10100", "11000", "10100", "10010"],
    "f": ["00110", "01001", "01000", "11100", "01000", "01000", "01000"],
    "t": ["01000", "01000", "11100", "01000", "01000", "01001", "00110"],
    "u": ["00000", "00000", "10001", "10001", "10001", "10011", "01101"],
    "c": ["00000", "00000", "01110", "10000", "10000", "10001", "01110"],
    "o": ["00000", "00000", "01110", "10001", "10001", "10001", "01110"],
    "n": ["00000", "00000", "10110", "11001", "10001", "10001", "10001"],
    "r": ["00000", "00000", "10110", "11001", "10000", "10000", "10000"],
    "s": ["00000", "00000", "01110", "10000", "01110", "00001", "11110"],
    "i": ["00100", "00000", "01100", "00100", "00100", "00100", "01110"],
    "l": ["01100", "00100", "00100", "00100", "00100", "00100", "01110"],
    "e": ["00000", "00000", "01110", "10001", "11111", "10000", "01110"],
    "v": ["00000", "00000", "10001", "10001", "10001", "01010", "00100"],
    "a": ["00000", "00000", "01110", "00001", "01111", "10001", "01111"],
    "-": ["00000", "00000", "00000", "11111", "00000", "00000", "00000"],
    "N": ["10001", "11001", "10101", "10011", "10001", "10001", "10001"],
}


# ---------------------------------------------------------------------------
# Analysis helpers
# ---------------------------------------------------------------------------


def contour_levels(zmin: float, zmax: float, target: int = 15) -> tuple[FloatArray, float, int]:
    """Nice contour levels for a z range: (levels, interval, index_every).

    The interval is 1, 2, 2.5 or 5 times a power of ten, chosen so that the
    number of levels is closest to ``target`` (10 to 20 for the default);
    every ``index_every``-th level (multiples of 5 intervals, of 4 for 2.5)
    is an index contour.
    """
    span = float(zmax) - float(zmin)
    if not (math.isfinite(span) and span > 0):
        return np.empty(0), 0.0, 5
    mag = 10.0 ** math.floor(math.log10(span / target))
    best = None
    for m in (0.1, 0.2, 0.25, 0.5, 1, 2, 2.5, 5, 10, 20, 25, 50):
        step = m * mag
        lo, hi = math.ceil(zmin / step), math.floor(zmax / step)
        n = hi - lo + 1
        score = abs(n - target)
        if best is None or score < best[0]:
            best = (score, step, lo, hi)
    assert best is not None
    _, step, lo, hi = best
    levels = np.arange(lo, hi + 1, dtype=np.float64) * step
    every = 4 if round(step / 10 ** math.floor(math.log10(step)), 6) == 2.5 else 5
    return levels, step, every


def lake_triangles(surface: SurfaceData) -> npt.NDArray[np.bool_]:
    """(T,) True for triangles in lakes: from the surface's lake records
    (:attr:`Surface.lakes`), see :func:`breakline.lake_regions.lake_triangles`."""
    from .lake_regions import lake_triangles as water

    return water(surface)


def hillshade(z: FloatArray, cell: float, azimuth: float = 315.0, altitude: float = 45.0) -> FloatArray:
    """Lambertian hillshade in [0, 1] of a north-up grid (row 0 is north).

    NaN cells (and their neighbours' gradients) give the flat-ground value.
    """
    zz = np.where(np.isfinite(z), z, np.nan)
    dzdx = np.gradient(zz, cell, axis=1)
    dzdy = -np.gradient(zz, cell, axis=0)  # rows go south
    az, alt = math.radians(azimuth), math.radians(altitude)
    lx, ly, lz = math.sin(az) * math.cos(alt), math.cos(az) * math.cos(alt), math.sin(alt)
    shade = (-dzdx * lx - dzdy * ly + lz) / np.sqrt(1.0 + dzdx * dzdx + dzdy * dzdy)
    return np.clip(np.where(np.isfinite(shade), shade, lz), 0.0, 1.0)


def _ramp(t: FloatArray) -> FloatArray:
    t = np.clip(t, 0.0, 1.0)
    return np.stack([np.interp(t, _RAMP[:, 0], _RAMP[:, k]) for k in (1, 2, 3)], axis=-1)


# ---------------------------------------------------------------------------
# Drawing
# ---------------------------------------------------------------------------


def _disk(radius: float) -> npt.NDArray[np.int64]:
    r = max(radius, 0.5)
    k = int(math.ceil(r))
    dy, dx = np.mgrid[-k : k + 1, -k : k + 1]
    keep = dx * dx + dy * dy <= r * r + 1e-9
    return np.column_stack([dy[keep], dx[keep]]).astype(np.int64)


class _Canvas:
    """An RGB float image with anti-aliased drawing on bounding-box windows."""

    def __init__(self, rgb: FloatArray) -> None:
        self.rgb = rgb
        self.h, self.w = rgb.shape[:2]

    def _window(self, lo: FloatArray, hi: FloatArray) -> tuple[int, int, int, int] | None:
        """Pixel window (y0, y1, x0, x1) covering pixel-space box lo..hi (x, y), clipped."""
        x0, y0 = max(int(math.floor(lo[0])) - 1, 0), max(int(math.floor(lo[1])) - 1, 0)
        x1, y1 = min(int(math.ceil(hi[0])) + 2, self.w), min(int(math.ceil(hi[1])) + 2, self.h)
        if x1 <= x0 or y1 <= y0:
            return None
        return y0, y1, x0, x1

    def _reduce(self, mask: npt.NDArray[np.bool_], win: tuple[int, int, int, int]) -> None:
        """Supersampled mask of window ``win`` -> coverage, stored for paint."""
        y0, y1, x0, x1 = win
        s = _SS
        self._cov = mask.reshape(y1 - y0, s, x1 - x0, s).sum(axis=(1, 3), dtype=np.uint8) / float(s * s)

    def paint_window(
        self, cov: FloatArray, win: tuple[int, int, int, int], color: tuple[float, float, float], alpha: float
    ) -> None:
        y0, y1, x0, x1 = win
        a = (cov * alpha)[..., None]
        sub = self.rgb[y0:y1, x0:x1]
        sub *= 1.0 - a
        sub += a * np.asarray(color)

    def lines(self, segments: FloatArray, color: tuple[float, float, float], width: float, alpha: float = 1.0) -> None:
        """Draw (k, 2, 2) pixel-space segments (x, y) ``width`` pixels wide."""
        if segments.shape[0] == 0:
            return
        pts2 = segments.reshape(-1, 2)
        mask = self.line_mask(pts2.min(axis=0), pts2.max(axis=0), width)
        if mask is not None:
            mask.add(segments)
            mask.paint(color, alpha)

    def line_mask(self, lo: FloatArray, hi: FloatArray, width: float) -> _LineMask | None:
        """An empty mask for lines ``width`` wide within the pixel-space box lo..hi; None if off the canvas."""
        r = width / 2.0 + 1.0
        win = self._window(lo - r, hi + r)
        return None if win is None else _LineMask(self, win, width)

    def text(self, s: str, x: int, y: int, scale: int = 2, color: tuple[float, float, float] = (0, 0, 0)) -> None:
        """Bitmap text with its top-left corner at pixel (x, y), on a white halo."""
        glyphs = [np.array([[c == "1" for c in row] for row in _GLYPHS.get(ch, _GLYPHS[" "])]) for ch in s]
        if not glyphs:
            return
        gap = np.zeros((7, 1), dtype=bool)
        bitmap = np.hstack([np.hstack([g, gap]) for g in glyphs])[:, :-1]
        bitmap = np.kron(bitmap, np.ones((scale, scale), dtype=bool))
        halo = np.zeros((bitmap.shape[0] + 2 * scale, bitmap.shape[1] + 2 * scale), dtype=bool)
        for dy, dx in _disk(scale):
            halo[scale + dy : scale + dy + bitmap.shape[0], scale + dx : scale + dx + bitmap.shape[1]] |= bitmap
        self._stamp(halo, x - scale, y - scale, (1.0, 1.0, 1.0), 0.8)
        self._stamp(bitmap, x, y, color, 1.0)

    def text_width(self, s: str, scale: int) -> int:
        return (6 * len(s) - 1) * scale

    def _stamp(self, m: npt.NDArray[np.bool_], x: int, y: int, color: tuple[float, float, float], alpha: float) -> None:
        y0, x0 = max(y, 0), max(x, 0)
        y1, x1 = min(y + m.shape[0], self.h), min(x + m.shape[1], self.w)
        if y1 <= y0 or x1 <= x0:
            return
        sub = m[y0 - y : y1 - y, x0 - x : x1 - x].astype(np.float64)
        self.paint_window(sub, (y0, y1, x0, x1), color, alpha)

    def polygon(self, xy: FloatArray, color: tuple[float, float, float], alpha: float = 1.0) -> None:
        """Fill a convex polygon (pixel coordinates x, y), anti-aliased."""
        win = self._window(xy.min(axis=0), xy.max(axis=0))
        if win is None:
            return
        y0, y1, x0, x1 = win
        s = _SS
        ys, xs = np.mgrid[y0 * s : y1 * s, x0 * s : x1 * s]
        px = (xs + 0.5) / s
        py = (ys + 0.5) / s
        inside = np.ones(px.shape, dtype=bool)
        n = xy.shape[0]
        area = np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
        for i in range(n):
            (ax, ay), (bx, by) = xy[i], xy[(i + 1) % n]
            cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
            inside &= cross * np.sign(area) >= 0
        self._reduce(inside, win)
        self.paint_window(self._cov, win, color, alpha)


#: samples stamped per batch of line segments: the memory of drawing lines does not grow with their number
_BATCH_SAMPLES = 1 << 20


class _LineMask:
    """The supersampled mask of lines ``width`` wide over a canvas window, filled batch by batch.

    Its memory is the window's (``_SS**2`` bytes a pixel) plus one batch of
    samples, however many segments are added; painted once, so lines that
    overlap are not darkened twice.
    """

    def __init__(self, canvas: _Canvas, win: tuple[int, int, int, int], width: float) -> None:
        self.canvas, self.win, self.width = canvas, win, width
        y0, y1, x0, x1 = win
        self.mask = np.zeros(((y1 - y0) * _SS, (x1 - x0) * _SS), dtype=bool)
        self.disk = _disk(width * _SS / 2.0)

    def add(self, segments: FloatArray) -> None:
        """Stamp (k, 2, 2) pixel-space segments (x, y), about :data:`_BATCH_SAMPLES` samples at a time."""
        if segments.shape[0] == 0:
            return
        y0, _, x0, _ = self.win
        p0 = (segments[:, 0] - [x0, y0]) * _SS
        p1 = (segments[:, 1] - [x0, y0]) * _SS
        n = np.ceil(np.hypot(*(p1 - p0).T) / 0.7).astype(np.int64) + 1  # samples 0.7 subpixels apart
        bounds = np.searchsorted(np.cumsum(n), np.arange(_BATCH_SAMPLES, int(n.sum()), _BATCH_SAMPLES))
        for a, b in zip(np.concatenate([[0], bounds]), np.concatenate([bounds, [n.size]]), strict=True):
            if b > a:
                self._stamp(p0[a:b], p1[a:b], n[a:b])

    def _stamp(self, p0: FloatArray, p1: FloatArray, n: npt.NDArray[np.int64]) -> None:
        mask, s = self.mask, _SS
        r = self.width / 2.0 + 1.0
        seg = np.repeat(np.arange(n.size), n)
        first = np.repeat(np.cumsum(n) - n, n)
        frac = (np.arange(seg.size) - first) / np.maximum(n[seg] - 1, 1)
        pts = p0[seg] + (p1[seg] - p0[seg]) * frac[:, None]
        ij = np.floor(pts[:, ::-1]).astype(np.int64)
        ij = ij[(ij[:, 0] >= -s * r) & (ij[:, 0] < mask.shape[0] + s * r)]
        key = np.sort(ij[:, 0] * (mask.shape[1] + 64) + ij[:, 1])  # sorted and deduplicated: faster than np.unique
        key = np.concatenate([key[:1], key[1:][key[1:] != key[:-1]]])
        ii, jj = np.divmod(key, mask.shape[1] + 64)
        for dy, dx in self.disk:
            y, x = ii + dy, jj + dx
            ok = (y >= 0) & (y < mask.shape[0]) & (x >= 0) & (x < mask.shape[1])
            mask[y[ok], x[ok]] = True

    def paint(self, color: tuple[float, float, float], alpha: float) -> None:
        self.canvas._reduce(self.mask, self.win)
        self.canvas.paint_window(self.canvas._cov, self.win, color, alpha)


def _nice_length(limit: float) -> float:
    """The largest 1, 2 or 5 times a power of ten not above ``limit``."""
    mag = 10.0 ** math.floor(math.log10(limit))
    for m in (5, 2, 1):
        if m * mag <= limit:
            return m * mag
    return mag  # pragma: no cover


def _fmt_length(length: float, unit: str) -> str:
    if unit == "m" and length >= 1000:
        return f"{length / 1000:g} km"
    return f"{length:g} {unit}"


def _unit(surface: SurfaceData) -> str:
    if surface.crs is not None and surface.crs.axis_info:
        name = (surface.crs.axis_info[0].unit_name or "").lower()
        if "foot" in name:
            return "ft"
        if "metre" not in name and "meter" not in name:
            return ""
    return "m"


# ---------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------


def layout(surface: SurfaceData, size: tuple[int, int], margin: int = 24) -> tuple[float, float, float]:
    """(cell size, x of the left edge, y of the top edge) of the preview's pixel grid.

    Pixel (col, row) covers x in ``x0 + [col, col + 1) * cell`` and y in
    ``ytop - [row, row + 1) * cell``; the surface is centred with at least
    ``margin`` pixels around it.
    """
    w, h = (int(v) for v in size)
    verts = np.asarray(surface.vertices)
    used = np.unique(np.asarray(surface.triangles))
    if used.size == 0:
        return 1.0, 0.0, float(h)
    lo = verts[used, :2].min(axis=0)
    hi = verts[used, :2].max(axis=0)
    margin = min(margin, (min(w, h) - 4) // 4)
    ext = np.maximum(hi - lo, 1e-9)
    cell = float(max(ext[0] / (w - 2 * margin), ext[1] / (h - 2 * margin)))
    centre = (lo + hi) / 2
    return cell, float(centre[0] - w / 2 * cell), float(centre[1] + h / 2 * cell)


def render(
    surface: SurfaceData,
    size: tuple[int, int] = (1200, 900),
    *,
    azimuth: float = 315.0,
    altitude: float = 45.0,
    z_factor: float = 1.0,
    interval: float | None = None,
    margin: int = 24,
) -> npt.NDArray[np.uint8]:
    """The preview as an (h, w, 3) uint8 RGB array (see the module doc).

    Args:
        surface: the surface.
        size: (width, height) in pixels.
        azimuth, altitude: light direction, degrees (clockwise from north,
            above the horizon).
        z_factor: vertical exaggeration of the hillshade.
        interval: contour interval (z units); default a nice one giving 10
            to 20 levels.
        margin: pixels of background around the surface.
    """
    w, h = (int(v) for v in size)
    if w < 16 or h < 16:
        raise InputError(f"size must be at least (16, 16), got {size}")
    if w > MAX_SIZE or h > MAX_SIZE:  # the canvas is float64 RGB: 24 bytes a pixel, allocated first
        raise InputError(f"size must be at most ({MAX_SIZE}, {MAX_SIZE}), got {size}")
    rgb = np.empty((h, w, 3))
    rgb[:] = _BACKGROUND
    canvas = _Canvas(rgb)
    tris = np.asarray(surface.triangles)
    if tris.shape[0] == 0:
        return np.round(rgb * 255).astype(np.uint8)
    verts = np.asarray(surface.vertices)
    used = np.unique(tris)
    cell, x0, ytop = layout(surface, size, margin)

    def to_px(xy: FloatArray) -> FloatArray:
        return np.column_stack([(xy[..., 0].ravel() - x0) / cell, (ytop - xy[..., 1].ravel()) / cell]).reshape(
            xy.shape[:-1] + (2,)
        )

    # relief
    z = np.asarray(surface.tin.rasterize((cell, 0.0, x0, 0.0, -cell, ytop), (h, w)), dtype=np.float64)
    inside = np.isfinite(z)
    zmin, zmax = float(verts[used, 2].min()), float(verts[used, 2].max())
    t = (z - zmin) / (zmax - zmin) if zmax > zmin else np.full(z.shape, 0.5)
    colour = _ramp(np.where(inside, t, 0.0))
    shade = hillshade(z * z_factor, cell, azimuth, altitude)
    flat = math.sin(math.radians(altitude))
    light = np.clip(0.3 + 0.7 * shade / flat, 0.0, 1.3)[..., None]
    relief = np.clip(colour * light, 0.0, 1.0)
    rgb[inside] = relief[inside]

    # lakes
    lake = lake_triangles(surface)
    if lake.any():
        xs = x0 + (np.arange(w) + 0.5) * cell
        ys = ytop - (np.arange(h) + 0.5) * cell
        X, Y = np.meshgrid(xs, ys)
        tid = np.asarray(surface.tin.locate(np.column_stack([X.ravel(), Y.ravel()]))).reshape(h, w)
        water = (tid >= 0) & lake[np.maximum(tid, 0)]
        rgb[water] = _WATER

    # contours
    levels: FloatArray | None
    levels, step, every = contour_levels(zmin, zmax) if interval is None else (None, float(interval), 5)
    if levels is None:
        if not interval or interval <= 0:
            raise InputError(f"interval must be > 0, got {interval!r}")
        levels = np.arange(math.ceil(zmin / step), math.floor(zmax / step) + 1, dtype=np.float64) * step
    # one level traced at a time into the mask of its kind: memory does not grow with the contours drawn
    box = to_px(np.array([verts[used, :2].min(axis=0), verts[used, :2].max(axis=0)]))
    is_major = np.array([(int(round(level / step)) if step else 0) % every == 0 for level in levels], dtype=bool)
    for kind, width, alpha in ((False, 1.0, 0.45), (True, 2.0, 0.7)):
        mask = canvas.line_mask(box.min(axis=0), box.max(axis=0), width)
        if mask is None or not (is_major == kind).any():
            continue
        for level in levels[is_major == kind]:
            segs = [np.stack([p[:-1], p[1:]], axis=1) for p in _level_lines(surface, level, to_px)]
            if segs:
                mask.add(np.concatenate(segs))
        mask.paint(_CONTOUR, alpha)

    # constrained edges, by kind
    ce = np.asarray(surface.constrained_edges, dtype=np.int64).reshape(-1, 2)
    if ce.shape[0]:
        nbrs = np.asarray(surface.neighbors)
        n = np.int64(verts.shape[0])
        a = np.concatenate([tris[:, 1], tris[:, 2], tris[:, 0]]).astype(np.int64)
        b = np.concatenate([tris[:, 2], tris[:, 0], tris[:, 1]]).astype(np.int64)
        nb = np.concatenate([nbrs[:, 0], nbrs[:, 1], nbrs[:, 2]])
        tid_e = np.tile(np.arange(tris.shape[0]), 3)
        key = np.minimum(a, b) * n + np.maximum(a, b)
        outline_keys = key[nb < 0]
        shore_keys = key[lake[tid_e] & ((nb < 0) | ~lake[np.maximum(nb, 0)])]
        ckey = ce.min(axis=1) * n + ce.max(axis=1)
        is_outline = np.isin(ckey, outline_keys)
        is_shore = np.isin(ckey, shore_keys) & ~is_outline
        seg = to_px(verts[ce][:, :, :2])
        canvas.lines(seg[is_shore], _SHORE, 1.8, 0.9)
        canvas.lines(seg[~is_outline & ~is_shore], _BREAKLINE, 2.2, 0.95)
    # the surface outline: every edge without a neighbour
    a, b = np.concatenate([tris[:, 1], tris[:, 2], tris[:, 0]]), np.concatenate([tris[:, 2], tris[:, 0], tris[:, 1]])
    nb = np.concatenate([surface.neighbors[:, 0], surface.neighbors[:, 1], surface.neighbors[:, 2]])
    out = nb < 0
    canvas.lines(to_px(np.stack([verts[a[out], :2], verts[b[out], :2]], axis=1)), _OUTLINE, 1.5, 0.9)

    _decorations(canvas, cell, _unit(surface), f"{step:g}")
    return np.round(np.clip(rgb, 0.0, 1.0) * 255).astype(np.uint8)


def _level_lines(surface: SurfaceData, level: float, to_px: Callable[[FloatArray], FloatArray]) -> list[FloatArray]:
    """The contour lines of one level, in pixel coordinates."""
    return [to_px(np.asarray(coords)) for _, lines in surface.tin.contours(np.array([level])) for coords, _ in lines]


def _decorations(canvas: _Canvas, cell: float, unit: str, interval: str) -> None:
    """Scale bar (bottom left), north arrow (top right), contour interval."""
    w, h = canvas.w, canvas.h
    scale = 2 if min(w, h) >= 400 else 1
    pad = 12 * scale
    # scale bar: about a fifth of the width, 4 alternating blocks
    length = _nice_length(w / 5 * cell)
    bar = length / cell
    x, y = pad, h - pad - 6 * scale
    label = _fmt_length(length, unit) if unit else f"{length:g}"
    legend = "contours " + interval + (f" {unit}" if unit else "")
    right = max(x + bar + 6 * scale + canvas.text_width(label, scale), x + canvas.text_width(legend, scale))
    top, bottom = y - 16 * scale, y + 4 * scale + 4 * scale
    left, right = x - 6 * scale, right + 6 * scale
    box = np.array([[left, top], [right, top], [right, bottom], [left, bottom]])
    canvas.polygon(box, (1.0, 1.0, 1.0), 0.75)
    for i in range(4):
        x0, x1 = x + bar * i / 4, x + bar * (i + 1) / 4
        c = (0.1, 0.1, 0.1) if i % 2 == 0 else (1.0, 1.0, 1.0)
        canvas.polygon(np.array([[x0, y], [x1, y], [x1, y + 4 * scale], [x0, y + 4 * scale]]), c)
    edges = np.array([[[x, y], [x + bar, y]], [[x, y + 4 * scale], [x + bar, y + 4 * scale]]])
    canvas.lines(edges, (0.1, 0.1, 0.1), 1.0)
    canvas.text(label, int(x + bar + 6 * scale), int(y - 1.5 * scale), scale)
    # contour interval, above the scale bar
    canvas.text(legend, int(x), int(y - 13 * scale), scale, _CONTOUR)
    # north arrow
    cx, top = w - pad - 8 * scale, pad + 12 * scale
    arrow = np.array([[cx, top], [cx + 7 * scale, top + 20 * scale], [cx, top + 15 * scale]], dtype=np.float64)
    canvas.polygon(arrow, (0.1, 0.1, 0.1))
    arrow2 = np.array([[cx, top], [cx, top + 15 * scale], [cx - 7 * scale, top + 20 * scale]], dtype=np.float64)
    canvas.polygon(arrow2, (1.0, 1.0, 1.0), 0.9)
    canvas.lines(np.array([[arrow2[0], arrow2[2]], [arrow2[2], arrow2[1]]]), (0.1, 0.1, 0.1), 1.0)
    canvas.text("N", int(cx - 2.5 * scale), int(pad), scale)


def encode_png(rgb: npt.NDArray[np.uint8]) -> bytes:
    """8-bit RGB PNG of an (h, w, 3) uint8 array (filter 'up' on every row)."""
    a = np.ascontiguousarray(rgb, dtype=np.uint8)
    if a.ndim != 3 or a.shape[2] != 3:
        raise InputError(f"rgb must be an (h, w, 3) array, got shape {a.shape}")
    h, w = a.shape[:2]
    up = a.astype(np.int16)
    up[1:] -= a[:-1]
    rows = np.empty((h, 1 + 3 * w), dtype=np.uint8)
    rows[:, 0] = 2  # 'up' filter: small residuals compress well on smooth relief
    rows[0, 0] = 0
    rows[0, 1:] = a[0].ravel()
    rows[1:, 1:] = (up[1:] & 0xFF).astype(np.uint8).reshape(h - 1, 3 * w)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6))
        + chunk(b"IEND", b"")
    )


class RenderOptions(TypedDict, total=False):
    """The keyword options of :func:`render` (see there), for :func:`render_png`."""

    azimuth: float
    altitude: float
    z_factor: float
    interval: float | None
    margin: int


def render_png(
    surface: SurfaceData,
    path: str | os.PathLike[str] | None = None,
    size: tuple[int, int] = (1200, 900),
    **options: Unpack[RenderOptions],
) -> bytes:
    """The preview as PNG bytes, also written to ``path`` if given.

    ``options`` are those of :func:`render` (``azimuth``, ``altitude``,
    ``z_factor``, ``interval``, ``margin``).
    """
    png = encode_png(render(surface, size, **options))
    if path is not None:
        write_bytes_atomic(path, png)
    return png
