"""Tiled DEM on Dask vs the single-process DEM: same input, same grid, points per second end to end.

Writes a synthetic survey (a LAS file of random ground points on rolling
terrain, plus wavy 3D breaklines as GeoJSON) to ``bench/.cache/tiled``,
then times, one after the other in this process:

* ``single``: ``Surface.from_files(...).to_geotiff(...)`` (what ``breakline dem`` does);
* ``tiled``: ``breakline.tiled.dem(..., workers=W)`` on a new LocalCluster
  (cluster start-up included), which reads, bins, runs one task per tile and
  assembles the COG.

Both read the LAS file and write a COG. Reports seconds, points/s, the
ratio, whether the pixels are bit-identical, and the halo growths per tile.

    .venv/bin/python -m bench.tiled_dem --points 1000000 --workers 2 --tile-size 512
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from pathlib import Path

import numpy as np

CACHE = Path(__file__).resolve().parent / ".cache" / "tiled"
CRS = "EPSG:32616"


def write_survey(n: int, side: float, seed: int = 1) -> list[str]:
    import laspy

    CACHE.mkdir(parents=True, exist_ok=True)
    las_path, brk_path = CACHE / f"ground-{n}.las", CACHE / f"breaklines-{n}.geojson"
    if las_path.exists() and brk_path.exists():
        return [str(las_path), str(brk_path)]
    rng = np.random.default_rng(seed)
    x0, y0 = 500000.0, 4000000.0
    xy = rng.uniform(0.0, side, (n, 2)) + [x0, y0]
    z = 100 + 10 * np.sin((xy[:, 0] - x0) / 60) + 5 * np.cos((xy[:, 1] - y0) / 40) + rng.normal(0, 0.05, n)
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.array([x0, y0, 0.0])
    header.add_crs(__import__("pyproj").CRS.from_user_input(CRS))
    las = laspy.LasData(header)
    las.x, las.y, las.z = xy[:, 0], xy[:, 1], z
    las.classification = np.full(n, 2, dtype=np.uint8)
    las.write(las_path)
    t = np.linspace(0.0, 1.0, 200)
    feats = []
    for k in range(5):
        line = np.column_stack(
            [x0 + 0.05 * side + 0.9 * side * t, y0 + side * (0.1 + 0.18 * k) + 0.05 * side * np.sin(8 * t + k),
             100 + 2 * k + t]
        )  # fmt: skip
        feats.append({"type": "Feature", "properties": {"role": "breakline"},
                      "geometry": {"type": "LineString", "coordinates": line.tolist()}})  # fmt: skip
    crs = {"type": "name", "properties": {"name": CRS}}
    brk_path.write_text(json.dumps({"type": "FeatureCollection", "crs": crs, "features": feats}))
    return [str(las_path), str(brk_path)]


def main() -> None:
    import rasterio

    from breakline import Surface
    from breakline import tiled as bt

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--side", type=float, default=None, help="survey side (m); default 0.25 points per m^2")
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tile-size", type=int, default=512)
    ap.add_argument("--block-size", type=int, default=512)
    args = ap.parse_args()
    side = args.side if args.side is not None else float(np.sqrt(args.points / 0.25))  # 0.25 points per m^2
    inputs = write_survey(args.points, side)
    single_out, tiled_out = CACHE / "single.tif", CACHE / "tiled.tif"

    t0 = time.perf_counter()
    Surface.from_files(inputs).to_geotiff(single_out, resolution=args.resolution)
    single = time.perf_counter() - t0

    t0 = time.perf_counter()
    summary = bt.dem(
        inputs, tiled_out, args.resolution, tile_size=args.tile_size, workers=args.workers, block_size=args.block_size
    )
    tiled = time.perf_counter() - t0

    with rasterio.open(single_out) as a, rasterio.open(tiled_out) as b:
        ra, rb = a.read(1), b.read(1)
        same = a.transform == b.transform and ra.shape == rb.shape and bool(np.array_equal(ra, rb, equal_nan=True))
    growths = Counter(summary.growths.values())
    read = np.array(list(summary.points_read.values()))
    print(f"points {args.points}, side {side:.0f} m, raster {ra.shape[1]} x {ra.shape[0]} px at {args.resolution} m")
    print(f"single-process : {single:7.2f} s  {args.points / single:10.0f} points/s")
    print(
        f"tiled ({args.workers} workers, {summary.tiles} tiles of {args.tile_size} px): {tiled:7.2f} s  "
        f"{args.points / tiled:10.0f} points/s  (ratio single/tiled {single / tiled:.2f})"
    )
    print("tiled phases (s):", {k: round(v, 2) for k, v in summary.timings.items()})
    print("halo growths per tile (growths: tiles):", dict(sorted(growths.items())))
    secs = np.array(list(summary.tile_seconds.values()))
    print(f"seconds per tile task: median {np.median(secs):.2f}, max {secs.max():.2f}, sum {secs.sum():.1f}")
    print(f"points read per tile: median {int(np.median(read))}, max {int(read.max())}")
    print("pixels bit-identical:", same)


if __name__ == "__main__":
    main()
