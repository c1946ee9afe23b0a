"""The constraint chains of a surface (lake rings, breaklines, boundary rings) and the core's input made of them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..conflicts import ConflictLog
from ..io import SurfaceInput, Where
from .drape import Drape

__all__ = ["BOUNDARY", "BREAKLINE", "LAKE", "Chain", "CoreInput", "assemble", "constraint_chains"]

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int64]

# A chain's role, which is also its z priority on a shared vertex: the lowest wins.
LAKE, BREAKLINE, BOUNDARY = 0, 1, 2


@dataclass
class Chain:
    """A constraint polyline or ring in the working CRS, ready for the core.

    Attributes:
        xyz: (k, 3) vertices (open rings: the last does not repeat the first).
        closed: a ring (its last vertex joins its first).
        role: ``LAKE``, ``BREAKLINE`` or ``BOUNDARY``.
        where: the input item.
        coordinate: (k,) input coordinate index per vertex (a vertex added
            by draping: that of its segment's start).
        owner: the index of the lake it comes from (-1 for other roles).
    """

    xyz: FloatArray
    closed: bool
    role: int
    where: Where
    coordinate: IndexArray
    owner: int = -1


def constraint_chains(log: ConflictLog, inp: SurfaceInput, drape: Drape) -> list[Chain]:
    """Every constraint, in priority order: lake rings at their level,
    breaklines (2D ones draped), boundary rings (draped)."""
    out: list[Chain] = []
    for k, lake in enumerate(inp.lakes):
        for r, ring in enumerate(lake.rings):
            xyz = np.column_stack([ring, np.full(ring.shape[0], float(lake.level or 0.0))])
            out.append(Chain(xyz, True, LAKE, lake.ring_where(r), lake.ring_coordinate[r], k))
    for ln in inp.breaklines:
        if ln.z is not None:
            out.append(Chain(np.column_stack([ln.xy, ln.z]), False, BREAKLINE, ln.where, ln.coordinate))
        else:
            xyz, coord = drape.drape(log, ln.xy, False, ln.where, ln.coordinate)
            out.append(Chain(xyz, False, BREAKLINE, ln.where, coord))
    for bd in inp.boundaries:
        for r, ring in enumerate(bd.rings):
            w = bd.ring_where(r)
            xyz, coord = drape.drape(log, ring, True, w, bd.ring_coordinate[r])
            out.append(Chain(xyz, True, BOUNDARY, w, coord))
    return out


@dataclass(frozen=True)
class CoreInput:
    """The points and segments given to the core, and where each segment came from.

    Attributes:
        points: (n, 3) the survey points, then every chain's vertices.
        survey_count: how many of ``points`` are survey points (the first).
        segments: (s, 2) point indices.
        segment_chain: (s,) the chain of each segment (index into the chains).
        segment_start: (s,) the input coordinate index of each segment's start.
    """

    points: FloatArray
    survey_count: int
    segments: IndexArray
    segment_chain: IndexArray
    segment_start: IndexArray


def assemble(survey: FloatArray, chains: list[Chain]) -> CoreInput:
    """The core's input: ``survey`` points first, then each chain's vertices and segments."""
    m = survey.shape[0]
    parts = [survey]
    segs, seg_chain, seg_start = [], [], []
    off = m
    for c, ch in enumerate(chains):
        k = ch.xyz.shape[0]
        idx = np.arange(off, off + k, dtype=np.int64)
        nxt = np.roll(idx, -1) if ch.closed else idx[1:]
        cur = idx if ch.closed else idx[:-1]
        segs.append(np.column_stack([cur, nxt]))
        seg_chain.append(np.full(cur.size, c, dtype=np.int64))
        seg_start.append(ch.coordinate[: cur.size])
        parts.append(ch.xyz)
        off += k
    return CoreInput(
        points=np.concatenate(parts),
        survey_count=m,
        segments=np.concatenate(segs) if segs else np.empty((0, 2), dtype=np.int64),
        segment_chain=np.concatenate(seg_chain) if seg_chain else np.empty(0, dtype=np.int64),
        segment_start=np.concatenate(seg_start) if seg_start else np.empty(0, dtype=np.int64),
    )
