"""Instruction counts (callgrind) of one triangulation, for comparing builds.

Instruction counts do not depend on the machine's load, so a refactoring of
the core that should cost nothing can be checked on a busy machine:

    python -m bench.callgrind_chew [INPUT] [ENGINE]   # adversarial_16000 chew

saves the input as .npy files (so that generating it is not counted), runs
this module under ``valgrind --tool=callgrind --separate-threads=yes`` in
``run`` mode (load the arrays, triangulate once) and prints, in
instructions (Ir):

* ``calling thread``: the inclusive cost of ``blcore::triangulate`` on the
  thread that called it;
* ``other threads``: every other thread's total (the engine's helper
  threads: the split builders, the background frees);
* ``all threads``: the sum of the two;
* ``process``: every thread's total, Python start-up and imports included.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

FUNCTION = "blcore::triangulate("


def run(folder: Path, engine: str) -> None:
    """Triangulate the arrays saved in ``folder`` once (under valgrind)."""
    import breakline

    points = np.load(folder / "points.npy")
    segments = np.load(folder / "segments.npy")
    tin = breakline.triangulate(points, segments, engine=engine)
    print(f"{tin.triangles.shape[0]} triangles ({tin.engine})")


def _total(path: Path) -> int:
    for line in path.read_text().splitlines():
        if line.startswith(("summary:", "totals:")):
            return int(line.split()[1])
    raise ValueError(f"no totals in {path}")


def _inclusive(path: Path, function: str) -> int:
    out = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(path)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    for line in out.splitlines():
        if function in line:
            return int(re.match(r"\s*([\d,]+)", line).group(1).replace(",", ""))
    return 0


def measure(name: str, engine: str) -> dict[str, int]:
    from bench import inputs

    inp = inputs.load(name)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        np.save(folder / "points.npy", inp.points)
        np.save(folder / "segments.npy", inp.segments)
        subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--separate-threads=yes",
                f"--callgrind-out-file={folder}/callgrind.out",
                sys.executable,
                "-m",
                "bench.callgrind_chew",
                "run",
                str(folder),
                engine,
            ],
            check=True,
        )
        files = sorted(folder.glob("callgrind.out*"))
        totals = {f: _total(f) for f in files}
        calling = {f: _inclusive(f, FUNCTION) for f in files}
        caller = max(calling, key=calling.__getitem__)
        others = sum(t for f, t in totals.items() if f != caller)
        return {
            "calling thread": calling[caller],
            "other threads": others,
            "all threads": calling[caller] + others,
            "process": sum(totals.values()),
            "threads": len(files),
        }


def main(argv: list[str]) -> int:
    if argv and argv[0] == "run":
        run(Path(argv[1]), argv[2])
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
