"""The whole-path benchmark's scene and report (bench/whole_path.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench import inputs as bench_inputs
from bench.whole_path import _chains, render, write_section


def test_chains_are_the_generated_breaklines() -> None:
    pts, seg = bench_inputs.terrain_survey(20_000, n_lines=12, grid=40, min_len=10, max_len=20)
    chains = _chains(seg)
    assert len(chains) == 12
    # each chain is one line's vertices in order: its consecutive pairs are exactly the segments
    pairs = np.concatenate([np.column_stack([c[:-1], c[1:]]) for c in chains])
    np.testing.assert_array_equal(pairs, seg)
    assert all(np.all(np.diff(pts[c, 0]) > 0) for c in chains)  # lines run left to right


def test_report_replaces_its_own_section(tmp_path: Path) -> None:
    rows = {"1e6": {"triangulate": {"median": 0.5, "min": 0.4, "max": 0.6, "n": 5, "peak_kib": 1024},
                    "surface": {"median": 1.0, "min": 0.9, "max": 1.1, "n": 5, "peak_kib": 2048}}}  # fmt: skip
    md = render(rows, None, 5)
    assert "| `Surface.from_points`, no breaklines | 1.000 (0.900–1.100) | 2.00× `triangulate` | 2 |" in md
    path = tmp_path / "B.md"
    path.write_text("# Benchmarks\n\nkept\n")
    write_section(path, md)
    write_section(path, md.replace("1.000", "0.800"))
    text = path.read_text()
    assert text.count("whole-path:begin") == 1 and "0.800 (0.900" in text and "kept" in text
