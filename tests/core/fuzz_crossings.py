"""Crossing-resolution fuzzer (a tool, not collected by pytest).

    python -m tests.core.fuzz_crossings SEED CASES [--save DIR]     (from the repository root)

Random crowded inputs at UTM offsets: 3-60 points on a grid of 10-200 steps
of 0.1 mm (inexact decimal spacing near 5e5, 5e6), 1-25 random segments, so
that many crossings fall within a few ulps of each other and of input
points. Each case is triangulated by both engines, with the segments in
order and reversed, and checked by ``cdt_checker.check_cdt``. Prints the
failures and a summary; with ``--save``, writes each failing case as a
regression file (``tests/regression`` format, see its README) for
minimizing.

Crossings within ulps of each other and of input points are where exact
crossing resolution is hardest (``tests/regression/README.md`` lists the
cases it found). A fixed
slice (one seed, 1,000 cases) runs in every test run
(``tests/core/test_crossing_fuzz.py``); run longer ones by hand after changing
``constraint_inserter.cpp``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import breakline
from tests.checker.cdt_checker import check_cdt
from tests.checker.strategies import _drop_bad_segments


def crowded_case(rng: np.random.Generator, max_segments: int = 25) -> tuple[np.ndarray, np.ndarray]:
    n = int(rng.integers(3, 60))
    span = int(rng.choice([10, 20, 50, 200]))
    ij = rng.integers(0, span, (n, 2))
    pts = np.column_stack([500000.0 + ij[:, 0] * 1e-4, 5000000.0 + ij[:, 1] * 1e-4])
    segs = _drop_bad_segments(pts, rng.integers(0, n, (int(rng.integers(1, max_segments)), 2)))
    return pts, segs


def write_case(path: Path, pts: np.ndarray, segs: np.ndarray) -> None:
    lines = [f"{len(pts)} {len(segs)}"]
    lines += [f"{float(x)!r} {float(y)!r}" for x, y in pts]
    lines += [f"{int(a)} {int(b)}" for a, b in segs]
    path.write_text("\n".join(lines) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("seed", type=int)
    ap.add_argument("cases", type=int)
    ap.add_argument("--save", type=Path, help="directory for failing cases")
    ap.add_argument("--max-segments", type=int, default=25)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    failed = 0
    t0 = time.perf_counter()
    for case in range(args.cases):
        pts, segs = crowded_case(rng, args.max_segments)
        bad = []
        for order in (segs, segs[::-1]):
            for engine in ("incremental", "chew"):
                try:
                    check_cdt(pts, order, breakline.triangulate(pts, order, engine=engine))
                except Exception as exc:  # a checker violation or an engine error
                    bad.append(f"{engine}: {type(exc).__name__}: {str(exc).splitlines()[-1][:200]}")
        if bad:
            failed += 1
            print(f"case {case}: " + "; ".join(bad), flush=True)
            if args.save:
                args.save.mkdir(parents=True, exist_ok=True)
                write_case(args.save / f"fuzz-{args.seed}-{case}.txt", pts, segs)
    print(f"seed {args.seed}: {failed} of {args.cases} cases failed ({time.perf_counter() - t0:.0f} s)")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
