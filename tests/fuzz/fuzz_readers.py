"""Coverage-guided fuzzing of the readers (GeoJSON, CSV/XYZ text, LAS) and, for small inputs, the build.

The oracle: a reader (and the surface build after it) may refuse its input
only with a :class:`~breakline.errors.BreaklineError` (InputError,
NoCrsError, ...); any other exception is a finding, and so is an input
that takes longer than ``--per-input-seconds`` (a hang).

An input's first byte picks the reader (and, for GeoJSON, whether the
coordinates are lon/lat or planar); the rest is the file. Run:

    python tests/fuzz/fuzz_readers.py [libFuzzer flags] CORPUS_DIR...

e.g. ``-runs=2000 -seed=1`` (what tests/fuzz/test_fuzz_readers.py does) or
``-max_total_time=300`` (``make fuzz``). With ``--seed-corpus DIR`` it only
writes the seed corpus: the files of tests/fuzz/corpus/ (the findings,
kept as regression inputs), data/demo, and generated degenerate shapes.
"""

from __future__ import annotations

import io
import json
import os
import signal
import struct
import sys
import tempfile
import warnings
from pathlib import Path
from types import FrameType
from typing import Any

import atheris
import numpy as np

with atheris.instrument_imports(include=["breakline"]):
    from breakline.construction.options import SurfaceOptions
    from breakline.construction.pipeline import build_surface
    from breakline.errors import BreaklineError
    from breakline.io import read_geojson, read_las, read_points_text

ROOT = Path(__file__).resolve().parents[2]
CORPUS = Path(__file__).with_name("corpus")
READERS = ("geojson-lonlat", "geojson-planar", "text", "las")
# Builds are tried on inputs this small (the build is the exact core's; the readers are what is fuzzed here).
BUILD_MAX_POINTS = 200
PER_INPUT_SECONDS = 5


class Hang(Exception):
    """An input ran past its time limit (raised by SIGALRM in the main thread)."""


def _alarm(signum: int, frame: FrameType | None) -> None:
    raise Hang(f"an input ran for over {PER_INPUT_SECONDS} s")


_SCRATCH = Path(tempfile.mkdtemp(prefix="fuzz-readers-"))


def _size(inp: Any) -> int:
    return int(len(inp.points) + sum(ln.xy.shape[0] for ln in inp.breaklines)) + sum(
        r.shape[0] for p in inp.lakes + inp.boundaries for r in p.rings
    )


def read(data: bytes) -> Any:
    """The reader that ``data[0]`` picks, on ``data[1:]``."""
    kind = READERS[data[0] % len(READERS)] if data else READERS[0]
    body = data[1:]
    if kind.startswith("geojson"):
        return read_geojson(body, crs=None if kind == "geojson-planar" else "EPSG:4326")
    path = _SCRATCH / ("input.csv" if kind == "text" else "input.las")
    path.write_bytes(body)
    if kind == "text":
        return read_points_text(path)
    return read_las(path)


def one_input(data: bytes) -> None:
    """Read ``data`` (and build a surface of it when small); only a BreaklineError may come out.

    A RuntimeWarning (numpy's overflow or invalid value) is a finding too:
    a bad file is to be refused with a message, not with a warning first.
    """
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(PER_INPUT_SECONDS)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            inp = read(data)
            if inp.crs is None and _size(inp) <= BUILD_MAX_POINTS:
                build_surface([inp], SurfaceOptions())
    except BreaklineError:
        pass
    finally:
        signal.alarm(0)


# ---------------------------------------------------------------- seed corpus


def _fc(*features: dict[str, Any]) -> dict[str, Any]:
    return {"type": "FeatureCollection", "features": list(features)}


def _feature(gtype: str, coords: Any, **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": props, "geometry": {"type": gtype, "coordinates": coords}}


def degenerate_geojson() -> list[dict[str, Any]]:
    """Small GeoJSON inputs at the edges: degenerate extents, rings, nesting, types."""
    sq = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [0.0, 0.0]]
    grid = [[float(x), float(y), float(x + y)] for x in range(5) for y in range(5)]
    return [
        _fc(_feature("MultiPoint", grid)),
        _fc(_feature("MultiPoint", [[5e-324, 0, 1], [1e-323, 0, 2], [0, 5e-324, 3], [1e-323, 1e-323, 4]])),
        _fc(_feature("MultiPoint", [[1e308, 0, 1], [-1e308, 0, 2], [0, 1e308, 3]])),
        _fc(_feature("MultiPoint", grid), _feature("LineString", [[0, 0], [4, 4]])),
        _fc(_feature("MultiPoint", grid), _feature("LineString", [[0, 0, 1], [4, 4, 2], [0, 4, 3]])),
        _fc(_feature("MultiPoint", grid), _feature("Polygon", [sq], role="lake", elevation=1.0)),
        _fc(
            _feature("MultiPoint", grid),
            _feature("Polygon", [[[0, 0], [4, 4], [4, 0], [0, 4], [0, 0]]], role="lake", elevation=1),
        ),
        _fc(
            _feature("MultiPoint", grid),
            _feature("Polygon", [sq, [[9, 9], [9, 8], [8, 8], [9, 9]]], role="lake", elevation=1),
        ),
        _fc(_feature("MultiPoint", grid), _feature("Polygon", [[[c + 50 for c in p] for p in sq]], role="boundary")),
        _fc(_feature("MultiPolygon", [[sq]], role="boundary"), _feature("MultiPoint", grid)),
        _fc(_feature("Point", [1, 2, 3]), _feature("Point", [1, 2, 4]), _feature("Point", [2, 2, 4])),
        _fc(_feature("MultiPoint", [[0, 0, 0], [1, 1, 1], [2, 2, 2]])),
        _fc({"type": "Feature", "properties": None, "geometry": {"type": ["Point"], "coordinates": [1, 2, 3]}}),
        _fc(_feature("Point", [[[[[[[[1]]]]]]]])),
        _fc(_feature("MultiLineString", [[[0, 0, 1]], [[1, 1, 1], [1, 1, 1]]])),
        _fc(_feature("Point", ["1", True, None])),
        {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [0, 0, 0]}},
        {"type": "FeatureCollection", "features": [], "crs": {"type": "name", "properties": {"name": "EPSG:32632"}}},
    ]


def _las(n: int, scale: float | None = None) -> bytes:
    """A LAS 1.2 file of n points; with ``scale``, its header's x/y/z scales patched to it (laspy refuses to write them)."""
    import laspy

    rng = np.random.default_rng(n)
    las = laspy.create(point_format=0, file_version="1.2")
    las.header.scales = [0.01, 0.01, 0.01]
    las.header.offsets = [500000.0, 5000000.0, 0.0]
    las.x = 500000.0 + rng.uniform(0, 10, n)
    las.y = 5000000.0 + rng.uniform(0, 10, n)
    las.z = rng.uniform(0, 2, n)
    buf = io.BytesIO()
    las.write(buf)
    data = bytearray(buf.getvalue())
    if scale is not None:
        data[131:155] = struct.pack("<3d", scale, scale, scale)  # the header's scale factors
    return bytes(data)


def seeds() -> list[bytes]:
    """The seed inputs: reader byte + file bytes."""
    out: list[bytes] = []
    for fc in degenerate_geojson():
        text = json.dumps(fc).encode()
        out += [bytes([0]) + text, bytes([1]) + text]
    out.append(bytes([0]) + (ROOT / "data" / "demo" / "valley.geojson").read_bytes())
    csv = (ROOT / "data" / "demo" / "jacksboro.csv").read_text().splitlines()
    out.append(bytes([2]) + "\n".join(csv[:40]).encode())
    out += [
        bytes([2]) + b"x,y,z\n0,0,0\n1,0,1\n0,1,2\n",
        bytes([2]) + b"# c\n0 0 0\n1 0 nan\n",
        bytes([2]) + b"E;N;Z\n1e308;0;0\n0;1e308;1\n5e-324;0;2\n",
        bytes([2]) + b"\xef\xbb\xbfP,N,E,Z,D\n1,2,3,4,x\n",
    ]
    las = _las(20)
    out += [bytes([3]) + las, bytes([3]) + las[:227], bytes([3]) + las[:400], bytes([3]) + b"LASF" + bytes(400)]
    out += [bytes([3]) + _las(5, scale=1e-300)]
    if CORPUS.is_dir():
        out += [p.read_bytes() for p in sorted(CORPUS.iterdir()) if p.is_file() and p.name != "README.md"]
    return out


def write_seed_corpus(directory: Path) -> int:
    directory.mkdir(parents=True, exist_ok=True)
    s = seeds()
    for i, data in enumerate(s):
        (directory / f"seed-{i:03d}").write_bytes(data)
    return len(s)


def main(argv: list[str]) -> None:
    if len(argv) == 3 and argv[1] == "--seed-corpus":
        print(write_seed_corpus(Path(argv[2])), "seed inputs")
        return
    os.environ.setdefault("PYTHONHASHSEED", "0")
    atheris.Setup(argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv)
