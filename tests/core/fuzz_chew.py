"""Chew-versus-incremental fuzzer (a tool, not collected by pytest).

    python -m tests.core.fuzz_chew SEED SECONDS     (from the repository root)

Random medium inputs for ``engine="chew"``, drawn until SECONDS have passed:
(0) up to 800 random points with up to 40 random non-crossing segments;
(1) 2-60 nested near-horizontal segments with staggered ends over two rows
of up to 200 points, rows and ends slightly perturbed (the adversarial
benchmark's shape, small); (2) a 3 x 3 to 24 x 24 integer grid with up to
15 non-crossing diagonals (points on segments, cocircular sets). Each case
passes ``cdt_checker.check_cdt``; in kinds 0 and 1 (general position) the
edge set must equal the incremental engine's, in kind 2 the triangle count.
Prints the number of cases; an assertion names the first failure.

It aims at the open sentinel regions (``kOpen``, core/src/chew/strips.hpp),
whose cases the fixed tests cannot enumerate. Run it after changing
core/src/chew/.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import breakline
from tests.checker import cdt_checker as C


def edge_set(res) -> set[tuple[int, int]]:
    t = res.triangles.astype(np.int64)
    e = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return set(map(tuple, np.unique(e, axis=0).tolist()))


def _orient(a, b, c) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _crosses(p: np.ndarray, s: tuple[int, int], t: tuple[int, int]) -> bool:
    if len({*s, *t}) < 4:
        return False
    a, b, c, d = p[s[0]], p[s[1]], p[t[0]], p[t[1]]
    return _orient(a, b, c) * _orient(a, b, d) < 0 and _orient(c, d, a) * _orient(c, d, b) < 0


def _random_segments(rng, pts: np.ndarray, tries: int) -> list[tuple[int, int]]:
    segs: list[tuple[int, int]] = []
    for _ in range(tries):
        s = tuple(int(i) for i in rng.choice(len(pts), 2, replace=False))
        if all(not _crosses(pts, s, t) for t in segs):
            segs.append(s)
    return segs


def random_case(rng) -> tuple[int, np.ndarray, np.ndarray]:
    kind = int(rng.integers(0, 3))
    if kind == 0:
        pts = rng.random((int(rng.integers(20, 800)), 2)) * 100
        segs = _random_segments(rng, pts, int(rng.integers(1, 40)))
    elif kind == 1:
        m, length = int(rng.integers(2, 60)), 100.0
        rows: list[tuple[float, float]] = []
        for j in range(m):
            rows.append((-1 - j * 0.5 + rng.random() * 0.1, j * 0.01 + rng.random() * 0.001))
            rows.append((length + 1 + j * 0.5 + rng.random() * 0.1, j * 0.01 + rng.random() * 0.001))
        count = int(rng.integers(1, 200))
        for y in (1.0 + rng.random() * (rng.random() < 0.5), -1.0):
            for x in np.sort(rng.random(count) * length):
                rows.append((x, y if rng.random() < 0.5 else y + rng.random() * 0.1))
        pts = np.array(rows)
        segs = [(2 * j, 2 * j + 1) for j in range(m)]
    else:
        k = int(rng.integers(3, 25))
        pts = np.array([(i, j) for i in range(k) for j in range(k)], dtype=float)
        segs = _random_segments(rng, pts, int(rng.integers(1, 15)))
    return kind, pts, np.array(segs, dtype=np.int64).reshape(-1, 2)


def main(argv: list[str]) -> int:
    seed, seconds = int(argv[0]), float(argv[1])
    rng = np.random.default_rng(seed)
    start, cases = time.time(), 0
    while time.time() - start < seconds:
        kind, pts, segs = random_case(rng)
        a = breakline.triangulate(pts, segs, engine="incremental")
        b = breakline.triangulate(pts, segs, engine="chew")
        C.check_cdt(pts, segs, b)
        if kind == 2:
            assert len(a.triangles) == len(b.triangles), ("triangle counts differ", seed, cases)
        else:
            assert edge_set(a) == edge_set(b), ("edge sets differ", seed, cases, kind)
        cases += 1
    print(f"{cases} cases, none failing")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
