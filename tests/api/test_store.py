"""SurfaceStore on a real data dir (SQLite file + surface files), without HTTP."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from breakline import Surface
from breakline_api.store import SurfaceStore


def test_a_created_surface_is_served_from_its_file(tmp_path: Path) -> None:
    # What a worker keeps after building a surface is the file's read-only
    # maps, which every worker shares, not a private copy of the arrays.
    rng = np.random.default_rng(4)
    xyz = np.column_stack([rng.uniform(0, 100, (500, 2)), rng.uniform(0, 10, 500)])
    built = Surface.from_points(xyz)

    def never_rebuild(source: bytes, options: dict) -> Surface:
        raise AssertionError("the surface file was not used")

    store = SurfaceStore(tmp_path / "data", never_rebuild)
    meta = {
        "name": "t",
        "created": "2026-12-13T00:00:00Z",
        "crs": None,
        "vertices": int(built.vertices.shape[0]),
        "triangles": int(built.triangles.shape[0]),
        "constrained_edges": 0,
        "bbox": None,
        "z_range": None,
        "warnings": [],
        "options": {},
    }
    rec = store.create(built, b"{}", meta)
    served = store.load(rec.id)
    assert served is not built
    for name in ("vertices", "triangles", "neighbors"):
        a = getattr(served, name)
        assert isinstance(a, np.memmap) or isinstance(a.base, np.memmap), name
    assert served.tin.index.borrows_topology
    q = rng.uniform(0, 100, (1000, 2))
    np.testing.assert_array_equal(served.elevations(q), built.elevations(q))
