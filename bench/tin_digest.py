"""SHA-256 digests of the triangulations of the benchmark inputs, per engine.

For checking that a change to the core leaves every result byte-identical:
run it before and after, and diff the outputs. Each line is

    <input> <engine asked> <engine used> <triangles> <sha256>

where the digest covers the bytes (and shapes) of ``vertices``,
``triangles``, ``neighbors``, ``constrained_edges``,
``constrained_edge_segment`` and ``vertex_map``, in that order.

Command line::

    python -m bench.tin_digest                  # every input of bench.inputs
    python -m bench.tin_digest NAME [NAME ...]  # only these
"""

from __future__ import annotations

import hashlib
import sys

import numpy as np

import breakline
from bench import inputs

ENGINES = ("incremental", "chew", "auto")
FIELDS = (
    "vertices",
    "triangles",
    "neighbors",
    "constrained_edges",
    "constrained_edge_segment",
    "vertex_map",
)


def digest(tin: breakline.Triangulation) -> str:
    """The SHA-256 of FIELDS of ``tin``: each array's shape, dtype and bytes."""
    h = hashlib.sha256()
    for field in FIELDS:
        arr = np.ascontiguousarray(getattr(tin, field))
        h.update(f"{field} {arr.shape} {arr.dtype}\n".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def main(argv: list[str] | None = None) -> int:
    names = (sys.argv[1:] if argv is None else argv) or inputs.DEFAULT_INPUTS
    for name in names:
        inp = inputs.load(name)
        for engine in ENGINES:
            tin = breakline.triangulate(inp.points, inp.segments, engine=engine)
            print(f"{name} {engine} {tin.engine} {tin.triangles.shape[0]} {digest(tin)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
