"""Fixed cases: a 1000x1000 lattice, huge coordinates, and the public CDT inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import breakline  # must fail loudly when the package is missing
from tests.checker import cdt_checker as C

CASES_DIR = Path(__file__).resolve().parents[3] / "shared" / "cases" / "cdt-inputs"


def read_case(path: Path):
    """Read a CDT input file (see README there): 'nV nE', nV 'x y', nE 'a b'."""
    tok = path.read_text().split()
    nv, ne = int(tok[0]), int(tok[1])
    xy = np.array(tok[2 : 2 + 2 * nv], dtype=np.float64).reshape(nv, 2)
    e = np.array(tok[2 + 2 * nv : 2 + 2 * nv + 2 * ne], dtype=np.int64).reshape(ne, 2)
    return xy, e


def case_files():
    if not CASES_DIR.is_dir():
        return []
    return sorted(CASES_DIR.glob("*.txt"))


@pytest.mark.parametrize("path", case_files() or [None], ids=lambda p: p.stem if p else "absent")
def test_public_case(path):
    if path is None:
        pytest.skip(f"public cases not found at {CASES_DIR}")
    xy, segs = read_case(path)
    loops = segs[:, 0] == segs[:, 1] if len(segs) else np.zeros(0, bool)
    if loops.any():
        # a segment from a point to itself is invalid input: ValueError naming it
        first = int(np.nonzero(loops)[0][0])
        with pytest.raises(ValueError, match=rf"\b{first}\b"):
            breakline.triangulate(xy, segs)
        segs = segs[~loops]
    res = breakline.triangulate(xy, segs if len(segs) else None)
    C.check_cdt(xy, segs, res)


# ------------------------------------------------------------------ the lattice


def _lattice(k: int, seed: int = 0):
    g = np.stack(
        np.meshgrid(np.arange(k, dtype=np.float64), np.arange(k, dtype=np.float64), indexing="ij"), -1
    ).reshape(-1, 2)
    return g[np.random.default_rng(seed).permutation(len(g))]


def _lattice_vectorised_checks(g, res):
    """Exact int64 checks for an integer lattice: counts, CCW, local Delaunay."""
    k = int(round(np.sqrt(len(g))))
    T = np.asarray(res.triangles, dtype=np.int64)
    assert len(T) == 2 * (k - 1) ** 2
    P = np.asarray(res.vertices)[:, :2].astype(np.int64)  # exact: small integers
    assert np.array_equal(P[: len(g)], g.astype(np.int64))
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    orient = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (orient > 0).all(), f"{int((orient <= 0).sum())} triangles not strictly CCW"
    # every lattice triangle of a Delaunay triangulation is half a unit square
    assert (orient == 1).all()
    nb = np.asarray(res.neighbors, dtype=np.int64)
    for i in range(3):
        t = np.nonzero(nb[:, i] >= 0)[0]
        u = nb[t, i]
        va, vb, vc = T[t, i], T[t, (i + 1) % 3], T[t, (i + 2) % 3]
        # opposite vertex in the neighbour: the one that is not vb / vc
        vd = T[u].sum(axis=1) - vb - vc
        assert ((T[u] == vb[:, None]).any(1) & (T[u] == vc[:, None]).any(1)).all(), "neighbour does not share the edge"
        A, B, Cc = P[va] - P[vd], P[vb] - P[vd], P[vc] - P[vd]  # |coords| <= 2: int64 exact
        al = (A**2).sum(1)
        bl = (B**2).sum(1)
        cl = (Cc**2).sum(1)
        det = (
            al * (B[:, 0] * Cc[:, 1] - Cc[:, 0] * B[:, 1])
            + bl * (Cc[:, 0] * A[:, 1] - A[:, 0] * Cc[:, 1])
            + cl * (A[:, 0] * B[:, 1] - B[:, 0] * A[:, 1])
        )
        assert (det <= 0).all(), f"{int((det > 0).sum())} edges not locally Delaunay"
    assert (nb == -1).sum() == 4 * (k - 1)  # hull: 4(k-1) boundary edges


@pytest.mark.slow
def test_lattice_1000x1000():
    """1e6 cocircular points (shuffled): exact counts, CCW, local Delaunay (int64).

    The full exact checker also runs (vectorised; ~10-20 s for 2e6 triangles).
    """
    g = _lattice(1000)
    res = breakline.triangulate(g)
    _lattice_vectorised_checks(g, res)
    C.check_cdt(g, None, res)


def test_lattice_small_sorted_and_shuffled():
    for seed in range(3):
        g = _lattice(40, seed)
        res = breakline.triangulate(g)
        _lattice_vectorised_checks(g, res)
        C.check_cdt(g, None, res)
    g = _lattice(40)
    g = g[np.lexsort((g[:, 1], g[:, 0]))]  # sorted: worst case for some insertions
    res = breakline.triangulate(g)
    _lattice_vectorised_checks(g, res)


# ------------------------------------------------------------------ huge coordinates


def test_huge_utm_coordinates():
    """x ~ 5e5, y ~ 5e6, 0.1 mm grid + jitter, with breaklines (crossing ones too)."""
    rng = np.random.default_rng(42)
    n = 20000
    ij = rng.integers(0, 200000, (n, 2))
    pts = np.column_stack([512345.0 + ij[:, 0] * 1e-4, 5432100.0 + ij[:, 1] * 1e-4])
    # a 0.1 mm lattice patch (nearly cocircular after decimal rounding)
    gi = np.stack(np.meshgrid(np.arange(30), np.arange(30), indexing="ij"), -1).reshape(-1, 2)
    patch = np.column_stack([512350.0 + gi[:, 0] * 1e-4, 5432105.0 + gi[:, 1] * 1e-4])
    pts = np.vstack([pts, patch])
    segs = rng.integers(0, n, (60, 2))
    segs = segs[segs[:, 0] != segs[:, 1]]
    res = breakline.triangulate(pts, segs)
    C.check_cdt(pts, segs, res)
    pts3 = np.column_stack([pts, rng.random(len(pts)) * 300.0])
    res3 = breakline.triangulate(pts3, segs)
    assert np.array_equal(np.asarray(res3.vertices)[: len(pts)], pts3)
    C.check_cdt(pts3, segs, res3)


@pytest.mark.parametrize("scale", [1e-300, 1e-30, 1e30, 1e150, 1e300])
def test_extreme_scales(scale):
    """The same small PSLG at extreme magnitudes (predicates must stay exact)."""
    g = _lattice(6).astype(np.float64)
    base = np.vstack([g, [[0.5, 0.5], [2.25, 3.75], [4.0, 1.0 / 3.0]]])
    segs = np.array([[0, 1], [2, 3], [len(g), len(g) + 1]])
    pts = base * scale
    res = breakline.triangulate(pts, segs)
    C.check_cdt(pts, segs, res)


def test_nearly_collinear_and_needle():
    # points ulps away from a line: exact predicates must see them as off the line
    x = np.linspace(0.0, 1.0, 50)
    y = x.copy()
    y[1::2] = np.nextafter(y[1::2], 2.0)
    pts = np.column_stack([x, y])
    res = breakline.triangulate(pts)
    C.check_cdt(pts, None, res)
    # the first point ulp off: still not all collinear -> triangles
    pts2 = np.column_stack([x, x])
    pts2[25, 1] = np.nextafter(pts2[25, 1], -1.0)
    res2 = breakline.triangulate(pts2)
    assert len(res2.triangles) > 0
    C.check_cdt(pts2, None, res2)


# ------------------------------------------------------------------ regressions

REGRESSION_DIR = Path(__file__).resolve().parents[1] / "regression"


@pytest.mark.parametrize("path", sorted(REGRESSION_DIR.glob("*.txt")), ids=lambda p: p.stem)
def test_regression_case(path):
    xy, segs = read_case(path)
    for order in (segs, segs[::-1], segs[:, ::-1]):  # segment order / direction must not matter
        for engine in ("incremental", "chew"):
            res = breakline.triangulate(xy, order if len(order) else None, engine=engine)
            C.check_cdt(xy, order, res)
