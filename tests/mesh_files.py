"""Readers of the mesh files breakline writes, for the precision tests: coordinates as stored, and the recorded offset.

PLY and STL are parsed here: pyvista (VTK) reads PLY points as float32,
which would hide the precision under test.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

Coords = npt.NDArray[np.float64]

_PLY_TYPES = {"float": "<f4", "double": "<f8"}


def _offset_words(words: list[str]) -> Coords:
    return np.array([float(w) for w in words], dtype=np.float64)


def read_ply(data: bytes) -> tuple[Coords, npt.NDArray[np.int64], Coords | None, str]:
    """(vertices as stored, triangles, recorded offset or None, the x property's type) of a binary PLY."""
    head, _, body = data.partition(b"end_header\n")
    lines = head.decode().splitlines()
    assert lines[:2] == ["ply", "format binary_little_endian 1.0"]
    nv = nf = 0
    kinds: list[str] = []
    offset = None
    for ln in lines:
        w = ln.split()
        if w[:2] == ["element", "vertex"]:
            nv = int(w[2])
        elif w[:2] == ["element", "face"]:
            nf = int(w[2])
        elif w[0] == "property" and w[1] in _PLY_TYPES:
            kinds.append(w[1])
        elif w[:2] == ["comment", "offset"]:
            offset = _offset_words(w[2:])
    assert len(set(kinds)) == 1 and len(kinds) == 3
    vdt = np.dtype(_PLY_TYPES[kinds[0]])
    verts = np.frombuffer(body, dtype=vdt, count=3 * nv).reshape(nv, 3).astype(np.float64)
    faces = np.frombuffer(body, dtype=[("n", "u1"), ("v", "<i4", (3,))], count=nf, offset=3 * nv * vdt.itemsize)
    assert (faces["n"] == 3).all()
    return verts, faces["v"].astype(np.int64), offset, kinds[0]


def read_stl(data: bytes) -> tuple[Coords, Coords | None]:
    """((n, 3, 3) triangle corners as stored, recorded offset or None) of a binary STL."""
    header = data[:80].decode().strip()
    offset = _offset_words(header.split()[2].split(",")) if header.startswith("breakline offset ") else None
    n = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    rec = np.frombuffer(
        data, dtype=[("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")], count=n, offset=84
    )
    assert len(data) == 84 + 50 * n
    return rec["v"].astype(np.float64), offset


def read_obj(path: Path) -> tuple[Coords, Coords | None]:
    """(vertices as pyvista reads them, recorded offset or None) of an OBJ file."""
    import pyvista as pv

    offset = None
    for ln in path.read_text().splitlines():
        if ln.startswith("# offset ") and ":" not in ln:
            offset = _offset_words(ln.split()[2:])
    return np.asarray(pv.read(path).points, dtype=np.float64), offset


def read_vtp(path: Path) -> tuple[Coords, Coords | None]:
    """(vertices, field data ``offset`` or None) of a VTP file."""
    import pyvista as pv

    m = pv.read(path)
    offset = np.asarray(m.field_data["offset"], dtype=np.float64) if "offset" in m.field_data else None
    return np.asarray(m.points, dtype=np.float64), offset


def used_vertices(vertices: Coords, triangles: npt.ArrayLike) -> tuple[Coords, npt.NDArray[np.int64]]:
    """(the vertices the triangles use, in order; the triangles renumbered to them), as the writers define them."""
    t = np.asarray(triangles, dtype=np.int64)
    ids = np.unique(t)
    new = np.full(vertices.shape[0], -1)
    new[ids] = np.arange(ids.size)
    return vertices[ids], new[t]


def max_error(read: Coords, true: Coords, offset: Coords | None) -> float:
    """Largest coordinate difference between a file's coordinates (plus its offset) and the true ones."""
    back = read + (0.0 if offset is None else offset)
    return float(np.abs(back - true).max())
