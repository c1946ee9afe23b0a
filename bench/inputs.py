"""Deterministic benchmark inputs for Breakline.

Every input is a pair of numpy arrays:

* ``points``   -- float64 array of shape (N, 2)
* ``segments`` -- int64 array of shape (M, 2): indices into ``points`` of the
  endpoints of each constraint segment (breakline); shape (0, 2) if none.

Generated arrays are cached in ``bench/.cache/<name>-v<GEN_VERSION>.npz``.
Bump ``GEN_VERSION`` whenever a generator changes.

Command line::

    python -m bench.inputs                # list the inputs
    python -m bench.inputs NAME [NAME..]  # generate (and cache) them, print stats
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

GEN_VERSION = 1
CACHE_DIR = Path(__file__).resolve().parent / ".cache"

# UTM-like origin of the terrain survey (metres).
X0 = 500_000.0
Y0 = 5_000_000.0


@dataclass(frozen=True)
class BenchInput:
    name: str
    points: np.ndarray  # (N, 2) float64
    segments: np.ndarray  # (M, 2) int64
    description: str

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_segments(self) -> int:
        return int(self.segments.shape[0])


def _no_segments() -> np.ndarray:
    return np.empty((0, 2), dtype=np.int64)


# ---------------------------------------------------------------------------
# Generators
# ---------------------------------------------------------------------------


def uniform_points(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """n points uniformly at random in the unit square."""
    rng = np.random.default_rng(seed)
    return rng.random((n, 2)), _no_segments()


def integer_lattice(k: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """The k x k integer lattice {0..k-1}^2 (maximally degenerate: every
    lattice square is cocircular). Row-major order."""
    i = np.arange(k, dtype=np.float64)
    xx, yy = np.meshgrid(i, i, indexing="xy")
    return np.column_stack([xx.ravel(), yy.ravel()]), _no_segments()


def terrain_survey(
    n_points: int = 1_000_000,
    n_lines: int = 500,
    grid: int = 200,
    min_len: int = 80,
    max_len: int = 120,
    size: float = 5_000.0,
    seed: int = 7,
) -> tuple[np.ndarray, np.ndarray]:
    """A synthetic terrain survey: ``n_points`` points in total in a
    ``size`` x ``size`` metre square at a UTM-like origin, of which
    ~``n_lines`` * 100 are vertices of ``n_lines`` meandering breaklines
    (ridges / ditches) with ``min_len``..``max_len`` vertices each, and the
    rest are survey points scattered uniformly over the square.

    Breakline k follows

        y_k(x) = y0 + margin + k * spacing + C(x) + P_k(x) + noise

    where C is a meander common to all lines (amplitude ~210 m) and P_k +
    noise is a per-line perturbation bounded by 0.4 * spacing. All lines are
    sampled on one shared (jittered) grid of x positions, each line on a
    contiguous window of it, so at every grid column the lines are strictly
    ordered in y; since adjacent chords share their x extent, no two
    breaklines cross or touch (checked by ``_check_terrain``).
    """
    rng = np.random.default_rng(seed)

    # Shared x grid: uniform spacing with jitter, strictly increasing.
    dx = size / (grid - 1)
    gx = np.linspace(0.0, size, grid)
    gx[1:-1] += rng.uniform(-0.3 * dx, 0.3 * dx, grid - 2)

    a0, a1 = 150.0, 60.0
    margin = a0 + a1 + 90.0
    spacing = (size - 2.0 * margin) / (n_lines - 1)
    lam0, lam1 = 1_900.0, 710.0
    ph0, ph1 = rng.uniform(0, 2 * math.pi, 2)
    common = a0 * np.sin(2 * math.pi * gx / lam0 + ph0) + a1 * np.sin(2 * math.pi * gx / lam1 + ph1)

    lengths = rng.integers(min_len, max_len + 1, n_lines)
    starts = np.array([rng.integers(0, grid - n + 1) for n in lengths])

    amp = rng.uniform(0.05, 0.3, n_lines) * spacing
    lam = rng.uniform(250.0, 1_200.0, n_lines)
    phase = rng.uniform(0, 2 * math.pi, n_lines)

    line_pts = []
    line_cols = []
    for k in range(n_lines):
        cols = np.arange(starts[k], starts[k] + lengths[k])
        x = gx[cols]
        pert = amp[k] * np.sin(2 * math.pi * x / lam[k] + phase[k])
        noise = rng.uniform(-0.1, 0.1, cols.size) * spacing
        y = margin + k * spacing + common[cols] + pert + noise
        line_pts.append(np.column_stack([x, y]))
        line_cols.append(cols)

    _check_terrain(line_pts, line_cols, grid)

    n_line_vertices = int(lengths.sum())
    n_survey = n_points - n_line_vertices
    if n_survey < 0:
        raise ValueError("n_points smaller than the number of breakline vertices")
    survey = rng.uniform(0.0, size, (n_survey, 2))

    pts = np.concatenate([survey, *line_pts])
    segs = []
    base = n_survey
    for p in line_pts:
        idx = np.arange(base, base + p.shape[0], dtype=np.int64)
        segs.append(np.column_stack([idx[:-1], idx[1:]]))
        base += p.shape[0]
    seg = np.concatenate(segs)

    # Shuffle the points (real survey files are not sorted) and remap.
    perm = rng.permutation(pts.shape[0])
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size)
    pts = pts[perm]
    seg = inv[seg].astype(np.int64)

    pts[:, 0] += X0
    pts[:, 1] += Y0
    return pts, seg


def _check_terrain(line_pts: list[np.ndarray], line_cols: list[np.ndarray], grid: int) -> None:
    """Assert that at every grid column the breaklines present are strictly
    increasing in y in line order (=> no two breaklines cross or touch)."""
    ycol = np.full((len(line_pts), grid), np.nan)
    for k, (p, cols) in enumerate(zip(line_pts, line_cols)):
        ycol[k, cols] = p[:, 1]
    for c in range(grid):
        y = ycol[:, c]
        y = y[~np.isnan(y)]
        if y.size > 1 and not np.all(np.diff(y) > 0):
            raise AssertionError(f"terrain breaklines cross at grid column {c}")


def adversarial_nested(
    m: int,
    length: float = 1_000.0,
    d: float = 0.01,
    e: float = 1e-5,
    seed: int = 3,
) -> tuple[np.ndarray, np.ndarray]:
    """m nested near-horizontal constraint segments with staggered endpoints,
    segment j from (-1 - j*d, j*e) to (L + 1 + j*d, j*e), plus m points in a
    row above (y = 1) and m below (y = -1) at sorted random x in [0, L].

    Inserting these constraints one at a time makes each new segment cross
    the O(m) fan edges left by the previous one: Theta(m^2) work for a naive
    incremental CDT.

    Point order: the 2m segment endpoints (segment j uses points 2j, 2j+1),
    then the m points above, then the m points below.
    """
    rng = np.random.default_rng(seed)
    j = np.arange(m, dtype=np.float64)
    left = np.column_stack([-1.0 - j * d, j * e])
    right = np.column_stack([length + 1.0 + j * d, j * e])
    ends = np.empty((2 * m, 2))
    ends[0::2] = left
    ends[1::2] = right
    above = np.column_stack([np.sort(rng.uniform(0.0, length, m)), np.full(m, 1.0)])
    below = np.column_stack([np.sort(rng.uniform(0.0, length, m)), np.full(m, -1.0)])
    pts = np.concatenate([ends, above, below])
    idx = np.arange(m, dtype=np.int64)
    seg = np.column_stack([2 * idx, 2 * idx + 1])
    return pts, seg


# ---------------------------------------------------------------------------
# Registry
# ---------------------------------------------------------------------------

Generator = Callable[[], tuple[np.ndarray, np.ndarray]]

INPUTS: dict[str, tuple[Generator, str]] = {
    "uniform_1e5": (lambda: uniform_points(100_000, seed=1), "100,000 uniform random points in the unit square"),
    "uniform_1e6": (lambda: uniform_points(1_000_000, seed=2), "1,000,000 uniform random points in the unit square"),
    "lattice_1000": (
        lambda: integer_lattice(1000),
        "1000 x 1000 integer lattice (1,000,000 points, all cocircular quads)",
    ),
    "terrain_1e6": (
        lambda: terrain_survey(1_000_000),
        "terrain survey: 1,000,000 points in 5 km x 5 km (UTM-like coordinates), "
        "500 non-crossing meandering breaklines of 80-120 vertices (~50,000 segments)",
    ),
    **{
        f"adversarial_{m}": (
            lambda m=m: adversarial_nested(m),
            f"adversarial: {m} nested near-horizontal segments with staggered endpoints + 2 x {m} points above/below",
        )
        for m in (1000, 2000, 4000, 8000, 16000)
    },
}

DEFAULT_INPUTS = list(INPUTS)


def cache_path(name: str) -> Path:
    return CACHE_DIR / f"{name}-v{GEN_VERSION}.npz"


def load(name: str) -> BenchInput:
    """Load input ``name`` from the cache, generating it on first use."""
    if name not in INPUTS:
        raise KeyError(f"unknown input {name!r}; known: {', '.join(INPUTS)}")
    gen, desc = INPUTS[name]
    path = cache_path(name)
    if path.exists():
        with np.load(path) as z:
            pts, seg = z["points"], z["segments"]
    else:
        pts, seg = gen()
        pts = np.ascontiguousarray(pts, dtype=np.float64)
        seg = np.ascontiguousarray(seg, dtype=np.int64).reshape(-1, 2)
        CACHE_DIR.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, points=pts, segments=seg)
        tmp.replace(path)
    return BenchInput(name, pts, seg, desc)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        for name, (_, desc) in INPUTS.items():
            print(f"{name:18s} {desc}")
        return 0
    for name in argv:
        t = time.perf_counter()
        inp = load(name)
        print(
            f"{name}: {inp.n_points} points, {inp.n_segments} segments, "
            f"bbox x [{inp.points[:, 0].min():.3f}, {inp.points[:, 0].max():.3f}] "
            f"y [{inp.points[:, 1].min():.3f}, {inp.points[:, 1].max():.3f}] "
            f"({time.perf_counter() - t:.2f} s)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
