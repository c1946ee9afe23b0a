"""Natural-neighbour (Sibson) interpolation: against an independent
Voronoi-area computation (scipy), linear precision, and breaklines."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Voronoi

import breakline
from breakline.tin import Tin


def _tin(points: np.ndarray, segments=None) -> tuple[Tin, breakline.Triangulation]:
    tri = breakline.triangulate(points, segments)
    return Tin(tri.vertices[:, :2], tri.vertices[:, 2], tri.triangles, tri.neighbors), tri


def _cell_areas(pts: np.ndarray, which: np.ndarray) -> np.ndarray:
    vor = Voronoi(pts)
    out = np.empty(len(which))
    for k, i in enumerate(which):
        region = vor.regions[vor.point_region[i]]
        assert -1 not in region and region, "test data must keep these cells finite"
        out[k] = ConvexHull(vor.vertices[region]).volume
    return out


def _sibson_reference(xy: np.ndarray, z: np.ndarray, q: np.ndarray, n_inner: int) -> float:
    """Sibson's definition directly: areas stolen from each Voronoi cell
    (only the first n_inner points can be natural neighbours of q here)."""
    inner = np.arange(n_inner)
    before = _cell_areas(xy, inner)
    after = _cell_areas(np.vstack([xy, q]), inner)
    stolen = np.clip(before - after, 0.0, None)
    return float(stolen @ z[:n_inner] / stolen.sum())


def test_matches_voronoi_area_definition() -> None:
    rng = np.random.default_rng(3)
    inner = rng.random((60, 2)) * 10
    # A ring of far points keeps every inner Voronoi cell finite.
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.c_[5 + 40 * np.cos(ang), 5 + 40 * np.sin(ang)]
    xy = np.vstack([inner, ring])
    z = np.sin(xy[:, 0]) + 0.3 * xy[:, 1]
    tin, _ = _tin(np.c_[xy, z])
    queries = 2 + 6 * rng.random((25, 2))
    got = tin.index.interpolate_natural_neighbor(tin.z, queries, np.empty((0, 2), np.int32), with_stats=True)
    values, stats = got
    assert stats["sibson"] == len(queries)
    expected = [_sibson_reference(xy, z, q, len(inner)) for q in queries]
    np.testing.assert_allclose(values, expected, rtol=1e-9, atol=1e-9)


def test_linear_precision_and_vertices_exact() -> None:
    rng = np.random.default_rng(5)
    xy = rng.random((400, 2)) * 100 + [500000.0, 5000000.0]
    z = 3.0 + 0.25 * (xy[:, 0] - 500000) - 0.5 * (xy[:, 1] - 5000000)
    tin, _tri = _tin(np.c_[xy, z])
    q = xy[:50] * 0.5 + xy[50:100] * 0.5
    nn = tin.interpolate_natural_neighbor(q)
    plane = 3.0 + 0.25 * (q[:, 0] - 500000) - 0.5 * (q[:, 1] - 5000000)
    np.testing.assert_allclose(nn, plane, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(tin.interpolate_natural_neighbor(xy[:20]), z[:20])
    assert np.isnan(tin.interpolate_natural_neighbor([[0.0, 0.0]])[0])


def test_is_a_convex_combination_and_smoother_than_linear() -> None:
    rng = np.random.default_rng(8)
    xy = rng.random((300, 2))
    z = rng.random(300)
    tin, _ = _tin(np.c_[xy, z])
    q = 0.2 + 0.6 * rng.random((500, 2))
    values, stats = tin.index.interpolate_natural_neighbor(tin.z, q, np.empty((0, 2), np.int32), with_stats=True)
    assert stats["sibson"] > 450  # interior queries: Sibson, not the fallback
    assert np.all(values >= z.min() - 1e-12) and np.all(values <= z.max() + 1e-12)
    assert not np.allclose(values, tin.interpolate_linear(q))


def test_breakline_blocks_the_other_side() -> None:
    # A cliff: the left side at 0, the right side at 100, a breakline along x = 0
    # whose own vertices are at the foot (0). Sibson across the line would mix
    # in the high side; the constrained cavity must not.
    rng = np.random.default_rng(2)
    left = np.c_[-10 * rng.random(80) - 0.05, 20 * rng.random(80) - 10, np.zeros(80)]
    right = np.c_[10 * rng.random(80) + 0.05, 20 * rng.random(80) - 10, np.full(80, 100.0)]
    line = np.c_[np.zeros(11), np.linspace(-12, 12, 11), np.zeros(11)]
    pts = np.vstack([left, right, line])
    n0 = len(left) + len(right)
    segments = np.c_[np.arange(n0, n0 + 10), np.arange(n0 + 1, n0 + 11)]
    q = np.c_[np.full(20, -0.02), np.linspace(-5, 5, 20)]
    free, _ = _tin(pts)
    constrained, tri = _tin(pts, segments)
    assert np.all(free.interpolate_natural_neighbor(q) > 0.1)  # leaks without the line
    blocked = constrained.interpolate_natural_neighbor(q, tri.constrained_edges)
    np.testing.assert_array_equal(blocked, np.zeros(20))
    # On the line itself the surface is the line (linear along the edge).
    on_line = np.c_[np.zeros(5), np.linspace(-4.4, 4.4, 5)]
    np.testing.assert_array_equal(constrained.interpolate_natural_neighbor(on_line, tri.constrained_edges), np.zeros(5))


def test_surface_method_natural_neighbor() -> None:
    from breakline import Surface

    rng = np.random.default_rng(4)
    xyz = np.c_[rng.random((200, 2)) * 100, rng.random(200)]
    s = Surface.from_points(xyz, crs=32633)
    q = 20 + 60 * rng.random((30, 2))
    nn = s.elevations(q, method="natural_neighbor")
    lin = s.elevations(q, method="linear")
    assert nn.shape == lin.shape and np.all(np.isfinite(nn))
    with pytest.raises(ValueError, match="natural_neighbor"):
        s.elevations(q, method="cubic")
