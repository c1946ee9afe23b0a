"""Instruction counts (callgrind) of one triangulation, for comparing builds.

Instruction counts do not depend on the machine's load, so a refactoring of
the core that should cost nothing can be checked on a busy machine:

    python -m bench.callgrind_chew [INPUT] [ENGINE]   # adversarial_16000 chew

saves the input as .npy files (so that generating it is not counted), runs
this module under ``valgrind --tool=callgrind --separate-threads=yes`` in
``run`` mode (load the arrays, triangulate once) and prints, in
instructions (Ir):

* ``calling thread``: the instructions of the thread that called
  ``breakline.triangulate``, less those of the same run without the call
  (``idle`` mode: the same imports and loads; ``PYTHONHASHSEED=0`` makes
  the two start-ups alike, and ``OPENBLAS_NUM_THREADS=1`` keeps numpy's
  idle threads out). The module ``_core`` is stripped (nanobind
  strips release builds), so no function of it can be named here;
* ``other threads``: every other thread's total (the engine's helper
  threads: the split builders, the background frees), less the idle run's;
* ``all threads``: the sum of the two;
* ``process``: every thread's total, Python start-up and imports included.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np


def run(folder: Path, engine: str, idle: bool) -> None:
    """Triangulate the arrays saved in ``folder`` once (under valgrind), or
    (``idle``) only load them."""
    import breakline

    points = np.load(folder / "points.npy")
    segments = np.load(folder / "segments.npy")
    if not idle:
        tin = breakline.triangulate(points, segments, engine=engine)
        print(f"{tin.triangles.shape[0]} triangles ({tin.engine})")


def _total(path: Path) -> int | None:
    for line in path.read_text().splitlines():
        if line.startswith(("summary:", "totals:")):
            return int(line.split()[1])
    return None  # not a profile (valgrind's base file with --separate-threads)


def measure(name: str, engine: str) -> dict[str, int]:
    from bench import inputs

    inp = inputs.load(name)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        np.save(folder / "points.npy", inp.points)
        np.save(folder / "segments.npy", inp.segments)
        run_counts = _profile(folder, engine, "run")
        idle_counts = _profile(folder, engine, "idle")
    calling = run_counts[0] - idle_counts[0]
    others = sum(run_counts[1:]) - sum(idle_counts[1:])
    return {
        "calling thread": calling,
        "other threads": others,
        "all threads": calling + others,
        "process": sum(run_counts),
        "threads": len(run_counts),
    }


def _profile(folder: Path, engine: str, mode: str) -> list[int]:
    """Each thread's instructions (the calling thread first) in ``mode``."""
    out = folder / mode
    out.mkdir()
    subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            "--separate-threads=yes",
            f"--callgrind-out-file={out}/callgrind.out",
            sys.executable,
            "-m",
            "bench.callgrind_chew",
            mode,
            str(folder),
            engine,
        ],
        check=True,
        env={**os.environ, "PYTHONHASHSEED": "0", "OPENBLAS_NUM_THREADS": "1"},
    )
    totals = [_total(f) for f in sorted(out.glob("callgrind.out-*"))]
    return [t for t in totals if t is not None]


def main(argv: list[str]) -> int:
    if argv and argv[0] in ("run", "idle"):
        run(Path(argv[1]), argv[2], idle=argv[0] == "idle")
        return 0
    name = argv[0] if argv else "adversarial_16000"
    engine = argv[1] if len(argv) > 1 else "chew"
    counts = measure(name, engine)
    print(f"{name} {engine} (callgrind, Ir)")
    for key, value in counts.items():
        print(f"  {key:15s} {value:,}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
