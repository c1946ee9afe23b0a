"""Surfaces are stored renumbered along a Hilbert curve (``tin.spatially_ordered``).

The renumbering is a pure relabelling: the same triangles, the same
neighbours, the same constrained edges, the same heights everywhere.
"""

from __future__ import annotations

import numpy as np
import pytest

import breakline
from breakline import _core
from breakline.errors import InputError
from breakline.tin import Tin, spatially_ordered


def _mesh(seed: int = 0, n: int = 4000):
    rng = np.random.default_rng(seed)
    xyz = np.column_stack([rng.random((n, 2)) * 1000, rng.random(n) * 50])
    segs = np.array([[i, i + 1] for i in range(0, 40, 2)])
    tri = breakline.triangulate(xyz, segs)
    return tri


def _triangle_set(vertices, triangles):
    # a triangle as its three corner coordinates, rotation-normalised
    out = set()
    for t in triangles:
        corners = [tuple(vertices[v, :2]) for v in t]
        k = corners.index(min(corners))
        out.add(tuple(corners[k:] + corners[:k]))
    return out


def test_order_is_a_permutation_and_follows_space():
    pts = np.random.default_rng(1).random((10_000, 2))
    order = np.asarray(_core.spatial_order(pts))
    assert sorted(order.tolist()) == list(range(10_000))
    step = np.linalg.norm(np.diff(pts[order], axis=0), axis=1)
    shuffled = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.median(step) < np.median(shuffled) / 10


def test_relabelling_keeps_the_mesh():
    tri = _mesh()
    V, T, N, E = spatially_ordered(tri.vertices, tri.triangles, tri.neighbors, tri.constrained_edges)
    assert _triangle_set(V, T) == _triangle_set(tri.vertices, tri.triangles)
    # neighbour i is across the edge opposite vertex i, in the new ids too
    for t in range(T.shape[0]):
        for i in range(3):
            n = N[t, i]
            a, b = T[t, (i + 1) % 3], T[t, (i + 2) % 3]
            if n >= 0:
                assert {a, b} <= set(T[n].tolist()) and t in N[n].tolist()
    old = {tuple(sorted(map(tuple, tri.vertices[e, :2]))) for e in tri.constrained_edges}
    new = {tuple(sorted(map(tuple, V[e, :2]))) for e in E}
    assert old == new and (E[:, 0] < E[:, 1]).all()


def test_relabelled_tin_gives_the_same_heights():
    tri = _mesh(2)
    V, T, N, _ = spatially_ordered(tri.vertices, tri.triangles, tri.neighbors, tri.constrained_edges)
    q = np.random.default_rng(5).random((5000, 2)) * 1100 - 50
    a = Tin.from_triangulation(tri).interpolate_linear(q)
    b = Tin(V[:, :2], V[:, 2], T, N).interpolate_linear(q)
    np.testing.assert_array_equal(a, b)


def test_surfaces_are_stored_in_spatial_order():
    rng = np.random.default_rng(7)
    xyz = np.column_stack([rng.random((3000, 2)) * 100, rng.random(3000)])
    s = breakline.Surface.from_points(xyz, crs=32633)
    step = np.linalg.norm(np.diff(s.vertices[:, :2], axis=0), axis=1)
    assert np.median(step) < 5.0  # point spacing ~1.8; shuffled input: median step ~50
    c = s.vertices[s.triangles, :2].mean(axis=1)
    assert np.median(np.linalg.norm(np.diff(c, axis=0), axis=1)) < 5.0
    # the surface still interpolates its own survey points exactly
    z = s.elevations(xyz[:, :2])
    np.testing.assert_array_equal(z, xyz[:, 2])


def _two_orders(vertices, triangles, neighbors, edges):
    """The renumbering spelled out in numpy: vertices by spatial_order of x, y;
    triangles by spatial_order of their corner sums."""
    order = np.asarray(_core.spatial_order(np.ascontiguousarray(vertices[:, :2])))
    new_vertex = np.empty(order.size, dtype=np.int32)
    new_vertex[order] = np.arange(order.size, dtype=np.int32)
    xs, ys = vertices[:, 0], vertices[:, 1]
    centroid3 = np.column_stack([xs[triangles].sum(axis=1), ys[triangles].sum(axis=1)])
    t_order = np.asarray(_core.spatial_order(centroid3))
    new_tri = np.full(t_order.size + 1, -1, dtype=np.int32)  # index -1 (no neighbour) stays -1
    new_tri[t_order] = np.arange(t_order.size, dtype=np.int32)
    return (
        vertices[order],
        new_vertex[triangles][t_order],
        new_tri[neighbors[t_order]],
        np.sort(new_vertex[edges], axis=1),
    )


def test_one_call_renumbering_is_the_two_orders():
    # 3 columns and a mesh with holes (-1 neighbours inside), and a big one:
    # the core orders vertices and triangles on two threads from 50,000 on.
    for seed, n in ((3, 4000), (4, 60_000)):
        tri = _mesh(seed, n)
        keep = np.ones(tri.triangles.shape[0], dtype=bool)
        keep[::7] = False
        new_id = np.cumsum(keep) - 1
        t = tri.triangles[keep]
        nb = tri.neighbors[keep]
        nb = np.where((nb >= 0) & keep[np.maximum(nb, 0)], new_id[np.maximum(nb, 0)], -1).astype(np.int32)
        got = spatially_ordered(tri.vertices, t, nb, tri.constrained_edges)
        want = _two_orders(tri.vertices, t, nb, tri.constrained_edges)
        for g, w in zip(got, want, strict=True):
            assert g.dtype == w.dtype and g.flags.c_contiguous
            np.testing.assert_array_equal(g, w)


def test_renumbering_rejects_ids_out_of_range():
    tri = _mesh(5, 200)
    bad = tri.triangles.copy()
    bad[3, 1] = tri.vertices.shape[0]
    with pytest.raises(InputError, match="triangles row 3"):
        spatially_ordered(tri.vertices, bad, tri.neighbors, tri.constrained_edges)
    nb = tri.neighbors.copy()
    nb[5, 0] = tri.triangles.shape[0]
    with pytest.raises(InputError, match="neighbors row 5"):
        spatially_ordered(tri.vertices, tri.triangles, nb, tri.constrained_edges)
    edges = np.array([[0, tri.vertices.shape[0]]], dtype=np.int32)
    with pytest.raises(InputError, match="edges row 0"):
        spatially_ordered(tri.vertices, tri.triangles, tri.neighbors, edges)
