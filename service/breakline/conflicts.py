"""Conflicts found while building a surface: resolved, counted, reported.

Nothing is resolved silently. Each conflict is a :class:`Conflict` with a
location (x, y in the surface's working CRS), the input item it concerns
(:class:`~breakline.io.Where` and coordinate index) and a message saying
what was found and how it was resolved. A build collects them in a
:class:`ConflictLog`; the surface keeps them as ``Surface.conflicts`` (a
tuple, in the order found), ``Surface.warnings`` lists the messages (capped
per kind, with a count: :func:`summary`) and ``Surface.diagnostics()`` gives
all of them as a GeoJSON FeatureCollection of Points.

Kinds:

``duplicate_z``
    survey points with the same x, y and different z (policy ``duplicate_z``).
``breakline_crossing``
    two breaklines (or one with itself) meet with different z (policy
    ``crossing_z``, beyond ``crossing_tolerance``).
``point_on_breakline``
    a survey point lies on a breakline or lake shore with another z; the
    line's z wins.
``lake_overlap``
    two lakes overlap; the first lake's level wins where they do.
``lake_breakline``
    a breakline enters or crosses a lake; inside the lake it is flat at
    the lake level.
``point_in_lake``
    a survey point inside a lake (not on an island): dropped.
``below_water_level``
    a survey point outside a lake, within ``shore_distance`` of its shore,
    lies below the water level: reported only.
``drape_outside``
    a 2D breakline or boundary leaves the area of the survey points; its z
    there is interpolated along the line (or from the nearest survey point).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import InputError
from .io import PointSet, Where
from .options import CrossingZ, DuplicateZ

__all__ = [
    "KINDS",
    "Conflict",
    "ConflictLog",
    "crossing_z",
    "resolve_duplicates",
    "summary",
]

KINDS: tuple[str, ...] = (
    "duplicate_z",
    "breakline_crossing",
    "point_on_breakline",
    "lake_overlap",
    "lake_breakline",
    "point_in_lake",
    "below_water_level",
    "drape_outside",
)


@dataclass(frozen=True)
class Conflict:
    """One conflict: kind, location (working CRS), input item, message."""

    kind: str
    x: float
    y: float
    message: str
    where: Where | None = None
    coordinate: int | None = None
    z: tuple[float, ...] = ()

    def properties(self) -> dict[str, Any]:
        props: dict[str, Any] = {"kind": self.kind}
        if self.where is not None:
            props.update(self.where.properties(self.coordinate))
        else:
            props.update(
                {
                    "role": None,
                    "source": None,
                    "feature": None,
                    "part": None,
                    "ring": None,
                    "coordinate": self.coordinate,
                }
            )
        props["z"] = list(self.z)
        props["message"] = self.message
        return props


@dataclass
class ConflictLog:
    """Collects conflicts in the order they are found."""

    items: list[Conflict] = field(default_factory=list)

    def add(
        self,
        kind: str,
        xy: npt.ArrayLike,
        message: str,
        where: Where | None = None,
        coordinate: int | None = None,
        z: tuple[float, ...] = (),
    ) -> None:
        assert kind in KINDS, kind
        x, y = (float(v) for v in np.asarray(xy, dtype=np.float64)[:2])
        self.items.append(Conflict(kind, x, y, message, where, coordinate, tuple(float(v) for v in z)))

    def counts(self) -> dict[str, int]:
        return dict(Counter(c.kind for c in self.items))

    def warnings(self, per_kind: int = 20) -> list[str]:
        """Messages, at most ``per_kind`` of each kind plus a count of the rest (:func:`summary`)."""
        return summary(self.items, per_kind)


def summary(conflicts: Iterable[Conflict], per_kind: int = 20) -> list[str]:
    """One ``"kind: message"`` line per conflict, at most ``per_kind`` of each
    kind, then a count of the rest of each kind (``Surface.warnings``)."""
    out: list[str] = []
    seen: Counter[str] = Counter()
    for c in conflicts:
        seen[c.kind] += 1
        if seen[c.kind] <= per_kind:
            out.append(f"{c.kind}: {c.message}")
    for kind, n in seen.items():
        if n > per_kind:
            out.append(f"{kind}: {n - per_kind} more (of {n}); see Surface.diagnostics()")
    return out


def _fmt(v: float) -> str:
    return f"{float(v):.10g}"


def resolve_duplicates(points: PointSet, policy: DuplicateZ, tolerance: float, log: ConflictLog) -> PointSet:
    """Merge survey points with identical x, y into one, z by ``policy``.

    ``"first"`` keeps the z of the first in input order, ``"mean"``, ``"min"``
    and ``"max"`` combine all of them. A group whose z differ by more than
    ``tolerance`` is logged as ``duplicate_z``. The merged point keeps the
    position in input order (and the provenance) of the first.
    """
    n = len(points)
    if n < 2:
        return points
    xy, z = points.xyz[:, :2], points.xyz[:, 2]
    order = np.lexsort((np.arange(n), xy[:, 1], xy[:, 0]))
    sxy = xy[order]
    new = np.ones(n, dtype=bool)
    new[1:] = np.any(sxy[1:] != sxy[:-1], axis=1)
    if new.all():
        return points
    starts = np.flatnonzero(new)
    sz = z[order]
    first = order[starts]  # lowest input index of each group (stable order)
    counts = np.diff(np.append(starts, n))
    zmin = np.minimum.reduceat(sz, starts)
    zmax = np.maximum.reduceat(sz, starts)
    if policy == DuplicateZ.FIRST:
        zsel = z[first]
    elif policy == DuplicateZ.MEAN:
        zsel = np.add.reduceat(sz, starts) / counts
        zsel = np.clip(zsel, zmin, zmax)
    elif policy == DuplicateZ.MIN:
        zsel = zmin
    elif policy == DuplicateZ.MAX:
        zsel = zmax
    else:  # pragma: no cover - validated by the options
        raise InputError(f"duplicate_z must be 'mean', 'first', 'min' or 'max', got {policy!r}")
    for g in np.flatnonzero((counts > 1) & (zmax - zmin > tolerance)):
        members = np.sort(order[starts[g] : starts[g] + counts[g]])
        i0 = int(members[0])
        others = "; ".join(points.label(int(i)) for i in members[1:4])
        more = f" and {counts[g] - 4} more" if counts[g] > 4 else ""
        log.add(
            "duplicate_z",
            xy[i0],
            f"{counts[g]} survey points at the same x, y with z {_fmt(zmin[g])} to {_fmt(zmax[g])}: "
            f"{points.label(i0)}; {others}{more}; merged with duplicate_z={str(policy)!r} -> z {_fmt(zsel[g])}",
            *points.where(i0),
            z=tuple(float(v) for v in z[members]),
        )
    keep = np.sort(first)
    out = points.subset(keep)
    zfinal = np.empty(n)
    zfinal[first] = zsel
    out.xyz = out.xyz.copy()
    out.xyz[:, 2] = zfinal[keep]
    return out


def crossing_z(values: npt.NDArray[np.float64], policy: CrossingZ, tolerance: float, describe: str) -> float:
    """The z where breaklines meet: ``values`` one per line, in input order."""
    if policy == CrossingZ.FIRST:
        return float(values[0])
    if policy == CrossingZ.MEAN:
        return float(values.mean())
    if policy == CrossingZ.ERROR:
        if float(values.max() - values.min()) > tolerance:
            raise InputError(f"{describe} (crossing_z='error', crossing_tolerance={tolerance:g})")
        return float(values[0])
    raise InputError(f"crossing_z must be 'first', 'mean' or 'error', got {policy!r}")  # pragma: no cover
