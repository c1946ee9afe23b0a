"""Terrain kernels on a TIN (breakline.tin.Tin over _core.TinIndex).

References: matplotlib's LinearTriInterpolator (same triangles, its own
trapezoid-map locator) and scipy's LinearNDInterpolator (its own Delaunay,
identical to ours for points in general position) for linear heights;
the kernels' own ``interpolate_linear`` for rasters (bit-exact in float32);
geometric invariants for contours (on level, closed rings, higher ground on
the left, no crossings between levels, ends on the boundary).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import breakline
from breakline.tin import Tin
from tests.checker import strategies as S

matplotlib_tri = pytest.importorskip("matplotlib.tri")
scipy_interpolate = pytest.importorskip("scipy.interpolate")


# ---------------------------------------------------------------- helpers


def terrain(xy: np.ndarray) -> np.ndarray:
    x, y = xy[:, 0], xy[:, 1]
    return 50.0 + 20.0 * np.sin(x * 0.07) * np.cos(y * 0.05) + 0.3 * x


def random_tin(n: int, seed: int, hole: tuple[float, float, float] | None = None) -> Tin:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 100.0, size=(n, 2))
    tri = breakline.triangulate(np.column_stack([xy, terrain(xy)]))
    tin = Tin.from_triangulation(tri)
    if hole is not None:
        cx, cy, r = hole
        c = tin.vertices[tin.triangles].mean(axis=1)
        tin = remove_triangles(tin, np.hypot(c[:, 0] - cx, c[:, 1] - cy) < r)
    return tin


def remove_triangles(tin: Tin, drop: np.ndarray) -> Tin:
    """The TIN without the triangles flagged in ``drop`` (neighbours become -1)."""
    keep = ~drop
    new_id = np.full(len(tin.triangles) + 1, -1, dtype=np.int32)  # slot -1 maps -1
    new_id[:-1][keep] = np.arange(keep.sum(), dtype=np.int32)
    return Tin(tin.vertices, tin.z, tin.triangles[keep], new_id[tin.neighbors[keep]])


def plane_at(tin: Tin, t: int, p: np.ndarray) -> float:
    """Height of triangle t's plane at p (independent of the C++ code)."""
    a, b, c = tin.vertices[tin.triangles[t]]
    za, zb, zc = tin.z[tin.triangles[t]]
    m = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
    s, u = np.linalg.solve(m, p - a)
    return float(za + s * (zb - za) + u * (zc - za))


def gradient(tin: Tin, t: int) -> np.ndarray:
    a, b, c = tin.vertices[tin.triangles[t]]
    za, zb, zc = tin.z[tin.triangles[t]]
    return np.linalg.solve(np.array([b - a, c - a]), np.array([zb - za, zc - za]))


def nearby_triangles(tin: Tin, p: np.ndarray, tol: float) -> np.ndarray:
    """Triangles that p is inside of, or outside by at most distance tol."""
    a, b, c = (tin.vertices[tin.triangles[:, i]] for i in range(3))

    def inner_distance(u, v):  # signed distance of p from line u->v, + inside
        d = v - u
        return (d[:, 0] * (p[1] - u[:, 1]) - d[:, 1] * (p[0] - u[:, 0])) / np.hypot(d[:, 0], d[:, 1])

    dist = np.stack([inner_distance(b, c), inner_distance(c, a), inner_distance(a, b)])
    return np.flatnonzero((dist >= -tol).all(axis=0))


def pixel_centres(transform, shape) -> np.ndarray:
    # Same evaluation order as the C++ kernel: x0 + (c + 0.5) * dx.
    a, _, c, _, e, f = transform
    height, width = shape
    xs = c + (np.arange(width) + 0.5) * a
    ys = f - (np.arange(height) + 0.5) * (-e)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def check_contours(tin: Tin, levels, rel: float = 1e-9) -> int:
    """Per-line invariants; returns the number of lines checked."""
    # Tolerance: relative to the heights, plus what rounding the crossing
    # point's coordinates (a few ulps of the largest coordinate) can change
    # the height on the steepest facet -- dominant for UTM-like coordinates.
    steepest = max((float(np.hypot(*gradient(tin, t))) for t in range(len(tin.triangles))), default=0.0)
    ulp = np.spacing(float(np.abs(tin.vertices).max(initial=1.0)))
    tol = rel * (1.0 + float(np.abs(tin.z).max(initial=0.0))) + 8.0 * ulp * steepest
    boundary = np.array(
        [
            (tin.triangles[t, (i + 1) % 3], tin.triangles[t, (i + 2) % 3])
            for t, i in zip(*np.nonzero(tin.neighbors == -1), strict=True)
        ]
    ).reshape(-1, 2)
    n = 0
    out = tin.contours(levels)
    assert [h for h, _ in out] == [float(h) for h in np.atleast_1d(levels)]
    for h, lines in out:
        for coords, closed in lines:
            n += 1
            assert coords.ndim == 2 and coords.shape[1] == 2 and len(coords) >= 2
            assert closed == bool((coords[0] == coords[-1]).all())
            steps = np.diff(coords, axis=0)
            assert (np.abs(steps).sum(axis=1) > 0).all(), "repeated consecutive point"
            # Every vertex is at the level. A point on a boundary edge may round
            # to just outside the TIN: then use the planes of the triangles it
            # is within rounding of.
            zs = tin.interpolate_linear(coords)
            np.testing.assert_allclose(zs[~np.isnan(zs)], h, rtol=0, atol=tol)
            for k in np.flatnonzero(np.isnan(zs)):
                near = nearby_triangles(tin, coords[k], 64.0 * ulp)
                assert len(near) > 0
                for t in near:
                    assert abs(plane_at(tin, int(t), coords[k]) - h) <= tol
            # Higher ground on the left: just left of each segment's midpoint
            # the surface is higher than just right of it (or, where one side
            # is outside the TIN, above / below the level).
            mids = (coords[:-1] + coords[1:]) / 2
            length = np.hypot(steps[:, 0], steps[:, 1])[:, None]
            left_normal = np.column_stack([-steps[:, 1], steps[:, 0]]) / length
            eps = np.maximum(1e-7 * length, 64.0 * ulp)  # an offset that survives rounding
            zl = tin.interpolate_linear(mids + eps * left_normal)
            zr = tin.interpolate_linear(mids - eps * left_normal)
            both = ~np.isnan(zl) & ~np.isnan(zr)
            # Exempt: a ridge exactly at the level between lower facets (no
            # area above it, traced from both sides; see contour.hpp).
            ridge = both & (zl < h) & (zr < h)
            assert (zl[both & ~ridge] > zr[both & ~ridge]).all()
            assert (zl[np.isnan(zr)] >= h - tol).all()
            assert (zr[np.isnan(zl)] <= h + tol).all()
            assert not (np.isnan(zl) & np.isnan(zr)).any()
            if not closed:
                for end in (coords[0], coords[-1]):
                    assert on_boundary(tin, boundary, end)
    return n


def on_boundary(tin: Tin, boundary: np.ndarray, p: np.ndarray) -> bool:
    a = tin.vertices[boundary[:, 0]]
    b = tin.vertices[boundary[:, 1]]
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    dist = np.abs(d[:, 0] * (p[1] - a[:, 1]) - d[:, 1] * (p[0] - a[:, 0])) / length
    along = ((p - a) * d).sum(axis=1) / length
    span = 1.0 + float(np.abs(tin.vertices).max())
    tol = 1e-12 * span
    return bool(((dist <= tol) & (along >= -tol) & (along <= length + tol)).any())


def _orient_exact(p, q, r) -> int:
    px, py, qx, qy, rx, ry = (Fraction(float(v)) for v in (*p, *q, *r))
    d = (qx - px) * (ry - py) - (qy - py) * (rx - px)
    return (d > 0) - (d < 0)


def crossing_pairs(segs_a: np.ndarray, segs_b: np.ndarray) -> list[tuple[int, int]]:
    """Pairs (i, j) of segments (k, 2, 2) from a and b that properly cross or touch.

    A float filter (bounding boxes) picks candidates; exact rational
    orientation decides.
    """
    out = []
    lo_a, hi_a = segs_a.min(axis=1), segs_a.max(axis=1)
    lo_b, hi_b = segs_b.min(axis=1), segs_b.max(axis=1)
    for i in range(len(segs_a)):
        cand = np.flatnonzero(
            (lo_b[:, 0] <= hi_a[i, 0])
            & (hi_b[:, 0] >= lo_a[i, 0])
            & (lo_b[:, 1] <= hi_a[i, 1])
            & (hi_b[:, 1] >= lo_a[i, 1])
        )
        p, q = segs_a[i]
        for j in cand:
            r, s = segs_b[j]
            o1, o2 = _orient_exact(p, q, r), _orient_exact(p, q, s)
            o3, o4 = _orient_exact(r, s, p), _orient_exact(r, s, q)
            if o1 * o2 <= 0 and o3 * o4 <= 0 and not (o1 == o2 == o3 == o4 == 0):
                out.append((i, int(j)))
    return out


def segments_of(lines) -> np.ndarray:
    parts = [np.stack([c[:-1], c[1:]], axis=1) for c, _ in lines]
    return np.concatenate(parts) if parts else np.empty((0, 2, 2))


# ---------------------------------------------------------- interpolation


def test_linear_matches_matplotlib_with_a_hole():
    tin = random_tin(400, seed=1, hole=(40.0, 60.0, 12.0))
    rng = np.random.default_rng(2)
    q = rng.uniform(-5.0, 105.0, size=(5000, 2))
    ours = tin.interpolate_linear(q)
    mpl = matplotlib_tri.Triangulation(tin.vertices[:, 0], tin.vertices[:, 1], tin.triangles)
    ref = matplotlib_tri.LinearTriInterpolator(mpl, tin.z)(q[:, 0], q[:, 1])
    ref = np.ma.filled(ref.astype(np.float64), np.nan)
    assert np.isnan(ours).any() and not np.isnan(ours).all()
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-10)
    # The owning triangle really contains the query.
    t = tin.locate(q)
    inside = t >= 0
    np.testing.assert_array_equal(inside, ~np.isnan(ours))
    assert (mpl.get_trifinder()(q[inside, 0], q[inside, 1]) == t[inside]).all()


def test_linear_matches_scipy_delaunay():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0.0, 1000.0, size=(300, 2))
    z = rng.uniform(-50.0, 50.0, size=300)
    tin = Tin.from_triangulation(breakline.triangulate(xy), z)
    q = rng.uniform(0.0, 1000.0, size=(3000, 2))
    ref = scipy_interpolate.LinearNDInterpolator(xy, z)(q)
    np.testing.assert_allclose(tin.interpolate_linear(q), ref, rtol=1e-12, atol=1e-9)


def test_vertices_get_their_z_exactly_and_outside_is_nan():
    tin = random_tin(200, seed=4)
    np.testing.assert_array_equal(tin.interpolate_linear(tin.vertices), tin.z)
    out = tin.interpolate_linear([[-1.0, -1.0], [np.nan, 5.0], [1e300, 0.0]])
    assert np.isnan(out).all()
    assert (tin.locate([[-1.0, -1.0], [np.nan, 5.0]]) == -1).all()


def test_bad_input_is_a_value_error():
    tin = random_tin(30, seed=5)
    with pytest.raises(ValueError, match="z must have shape"):
        Tin(tin.vertices, tin.z[:-1], tin.triangles, tin.neighbors)
    with pytest.raises(ValueError, match="not strictly counter-clockwise"):
        _ = Tin(tin.vertices, tin.z, tin.triangles[:, ::-1], tin.neighbors[:, ::-1]).index
    with pytest.raises(ValueError, match="north-up"):
        tin.rasterize((1.0, 0.5, 0.0, 0.0, -1.0, 10.0), (10, 10))
    with pytest.raises(ValueError, match="row window"):
        tin.rasterize((1.0, 0.0, 0.0, 0.0, -1.0, 10.0), (10, 10), rows=(5, 11))
    with pytest.raises(ValueError, match="not finite"):
        tin.contours([np.nan])


# ---------------------------------------------------------- rasterization


@pytest.mark.parametrize("threads", [1, 2])
def test_raster_equals_interpolation_at_centres(threads):
    tin = random_tin(500, seed=6, hole=(70.0, 30.0, 10.0))
    transform = (0.37, 0.0, -2.0, 0.0, -0.41, 103.0)
    shape = (260, 290)
    img = tin.rasterize(transform, shape, threads=threads)
    assert img.dtype == np.float32 and img.shape == shape
    ref = tin.interpolate_linear(pixel_centres(transform, shape)).astype(np.float32)
    np.testing.assert_array_equal(img.ravel(), ref)  # NaN == NaN here
    assert np.isnan(img).any() and not np.isnan(img).all()
    # Window by window gives the same bits.
    pieces = [tin.rasterize(transform, shape, rows=(r, min(r + 37, 260))) for r in range(0, 260, 37)]
    np.testing.assert_array_equal(np.vstack(pieces), img)


def test_raster_centres_on_lattice_edges_and_vertices():
    # Integer lattice, centres every 0.5: many centres lie exactly on
    # vertices, edges and the hull; each gets the value of its owner.
    g = np.stack(np.meshgrid(np.arange(6.0), np.arange(6.0)), axis=-1).reshape(-1, 2)
    z = 3.0 * g[:, 0] + 17.0 * g[:, 1] ** 2
    tin = Tin.from_triangulation(breakline.triangulate(g), z)
    transform = (0.5, 0.0, -0.75, 0.0, -0.5, 5.75)
    img = tin.rasterize(transform, (14, 14))
    ref = tin.interpolate_linear(pixel_centres(transform, (14, 14))).astype(np.float32)
    np.testing.assert_array_equal(img.ravel(), ref)
    assert np.count_nonzero(~np.isnan(img)) == 11 * 11  # centres 0, 0.5, ..., 5


# ---------------------------------------------------------------- contours


def test_contours_on_terrain():
    tin = random_tin(600, seed=7, hole=(30.0, 30.0, 12.0))
    levels = np.arange(20.0, 90.0, 2.5)
    n = check_contours(tin, levels)
    assert n > 20
    out = tin.contours(levels)
    assert any(c for _, lines in out for _, c in lines)
    assert any(not c for _, lines in out for _, c in lines)


def test_contours_of_different_levels_never_cross():
    tin = random_tin(150, seed=8)
    out = tin.contours(np.arange(30.0, 80.0, 1.0))
    segs = [segments_of(lines) for _, lines in out]
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            assert crossing_pairs(segs[i], segs[j]) == []


def test_contour_through_vertices_at_level_is_unbroken():
    g = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), axis=-1).reshape(-1, 2)
    tin = Tin.from_triangulation(breakline.triangulate(g), g[:, 0].copy())
    [(h, lines)] = tin.contours([2.0])
    assert h == 2.0 and len(lines) == 1
    coords, closed = lines[0]
    assert not closed
    np.testing.assert_array_equal(coords, [[2.0, 4.0], [2.0, 3.0], [2.0, 2.0], [2.0, 1.0], [2.0, 0.0]])
    flat = Tin(tin.vertices, np.full(25, 5.0), tin.triangles, tin.neighbors)
    assert all(lines == [] for _, lines in flat.contours([4.0, 5.0, 6.0]))


# ----------------------------------------------------------------- regions


def test_regions_inside_and_outside_a_constrained_ring():
    g = np.stack(np.meshgrid(np.arange(7.0), np.arange(7.0)), axis=-1).reshape(-1, 2)

    def vid(x, y):
        return y * 7 + x

    ring = [(vid(1, 1), vid(5, 1)), (vid(5, 1), vid(5, 5)), (vid(5, 5), vid(1, 5)), (vid(1, 5), vid(1, 1))]
    tri = breakline.triangulate(g, ring)
    tin = Tin.from_triangulation(tri, np.zeros(len(tri.vertices)))
    labels = tin.regions(tri.constrained_edges)
    assert labels.shape == (len(tri.triangles),) and labels.dtype == np.int32
    c = tin.vertices[tin.triangles].mean(axis=1)
    inside = (c[:, 0] > 1) & (c[:, 0] < 5) & (c[:, 1] > 1) & (c[:, 1] < 5)
    assert len(set(labels[inside])) == 1 and len(set(labels[~inside])) == 1
    assert labels[inside][0] != labels[~inside][0]
    assert (tin.regions(np.empty((0, 2), dtype=np.int32)) == 0).all()


# ------------------------------------------------------------ properties


@st.composite
def random_tins(draw):
    """TINs from the shared PSLG strategies, with integer z (so levels often
    hit vertices exactly) and optionally a few triangles removed."""
    pts, segs = draw(st.one_of(S.non_crossing_general(max_points=60), S.lattices(max_side=8)))
    tri = breakline.triangulate(pts[:, :2], segs if len(segs) else None)
    if len(tri.triangles) == 0:
        return None
    z = np.array(
        draw(st.lists(st.integers(-5, 5), min_size=len(tri.vertices), max_size=len(tri.vertices))), dtype=np.float64
    )
    tin = Tin.from_triangulation(tri, z)
    drop = np.array(draw(st.lists(st.booleans(), min_size=len(tri.triangles), max_size=len(tri.triangles))))
    drop &= draw(st.booleans())  # half the cases keep every triangle
    if drop.all():
        drop[0] = False
    return remove_triangles(tin, drop)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(random_tins())
def test_property_kernels_agree_and_contours_are_sound(tin):
    if tin is None:
        return
    lo, hi = tin.vertices.min(axis=0), tin.vertices.max(axis=0)
    size = np.maximum(hi - lo, 1e-300)
    shape = (23, 19)
    transform = (size[0] / 17, 0.0, lo[0] - size[0] / 17, 0.0, -size[1] / 21, hi[1] + size[1] / 21)
    img = tin.rasterize(transform, shape, threads=2)
    ref = tin.interpolate_linear(pixel_centres(transform, shape)).astype(np.float32)
    np.testing.assert_array_equal(img.ravel(), ref)
    np.testing.assert_array_equal(
        tin.interpolate_linear(tin.vertices[np.unique(tin.triangles)]), tin.z[np.unique(tin.triangles)]
    )
    levels = np.array([-4.0, -2.5, -1.0, 0.0, 0.5, 3.0])
    check_contours(tin, levels)
    out = tin.contours(levels)
    segs = [segments_of(lines) for _, lines in out]
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            assert crossing_pairs(segs[i], segs[j]) == []


def test_index_copies_arrays_the_caller_can_change():
    rng = np.random.default_rng(12)
    pts = np.column_stack([rng.random(500), rng.random(500), rng.random(500)])
    tri = breakline.triangulate(pts)
    xy = np.ascontiguousarray(tri.vertices[:, :2])
    triangles, neighbors = tri.triangles.copy(), tri.neighbors.copy()
    tin = Tin(xy, tri.vertices[:, 2], triangles, neighbors)
    q = rng.random((1000, 2))
    want_t, want_z = tin.locate(q), tin.interpolate_linear(q)
    assert not tin.index.borrows_topology
    # a read-only view of arrays that stay writeable is no promise either
    ro = triangles.view()
    ro.flags.writeable = False
    assert not Tin(xy, tri.vertices[:, 2], ro, neighbors).index.borrows_topology
    triangles[:] = triangles[::-1]  # the caller reuses its arrays
    xy[:] = 0.5
    np.testing.assert_array_equal(tin.locate(q), want_t)
    np.testing.assert_array_equal(tin.interpolate_linear(q), want_z)


def test_location_grid_built_on_first_use_by_any_thread():
    # The grid is built by whichever call first locates points; threads that
    # ask at once (the GIL is released) all wait for the one build.
    import threading

    rng = np.random.default_rng(8)
    pts = rng.random((60_000, 2)) * 100
    tri = breakline.triangulate(np.column_stack([pts, rng.random(60_000)]))
    q = rng.random((50_000, 2)) * 110 - 5
    want = Tin.from_triangulation(tri).locate(q)
    for _ in range(3):
        tin = Tin.from_triangulation(tri)
        out: list[np.ndarray] = [np.empty(0)] * 4
        go = threading.Barrier(4)

        def run(k: int, tin: Tin = tin, out: list[np.ndarray] = out, go: threading.Barrier = go) -> None:
            go.wait()
            out[k] = tin.locate(q)

        threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for got in out:
            np.testing.assert_array_equal(got, want)


def test_a_raster_before_any_location_is_the_same():
    # rasterize does not build the location grid; pixels still equal
    # interpolate_linear at their centres, whichever comes first.
    rng = np.random.default_rng(9)
    pts = rng.random((5000, 2)) * 100
    tri = breakline.triangulate(np.column_stack([pts, rng.random(5000) * 10]))
    first = Tin.from_triangulation(tri).rasterize((0.5, 0, 0, 0, -0.5, 100), (200, 200))
    tin = Tin.from_triangulation(tri)
    xs = (np.arange(200) + 0.5) * 0.5
    gx, gy = np.meshgrid(xs, 100 - xs)
    z = tin.interpolate_linear(np.column_stack([gx.ravel(), gy.ravel()])).reshape(200, 200)
    np.testing.assert_array_equal(first, z.astype(np.float32))
    np.testing.assert_array_equal(first, tin.rasterize((0.5, 0, 0, 0, -0.5, 100), (200, 200)))
