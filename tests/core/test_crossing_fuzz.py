"""Crowded crossings at UTM offsets, from a fixed seed (deterministic).

The generator is ``tests/core/fuzz_crossings.py``'s: 3-60 points on 10-200 grid
steps of 0.1 mm, up to 25 random segments, so crossings fall within ulps of
each other and of input points. The fuzzer's longer runs are for by hand;
this keeps a fixed slice of them in every test run.
"""

from __future__ import annotations

import numpy as np
import pytest

import breakline
from tests.checker import cdt_checker as C
from tests.core.fuzz_crossings import crowded_case

CASES = 1000


@pytest.mark.parametrize("engine", ["incremental", "chew"])
def test_crowded_crossings_pass_the_checker(engine):
    rng = np.random.default_rng(20261214)
    failures = []
    for case in range(CASES):
        pts, segs = crowded_case(rng)
        for order in (segs, segs[::-1]):
            try:
                C.check_cdt(pts, order, breakline.triangulate(pts, order, engine=engine))
            except AssertionError as exc:
                failures.append(f"case {case}: {str(exc).splitlines()[1][:160]}")
    assert not failures, f"{len(failures)} failures, first: {failures[:3]}"
