"""Generate the demo data set in this directory (deterministic, < 1 MB).

    python data/demo/make_demo.py

Writes:

valley.geojson
    A synthetic valley (RFC 7946: WGS84 lon/lat, so it is triangulated in
    UTM zone 32N) of ~1 km x 0.8 km: survey points (one MultiPoint plus a few
    Point features, one of them a duplicate with another z), a 3D ridge
    breakline, a 2D ditch breakline (draped), a lake with an island, and a
    survey boundary with a hole (a void, e.g. a building).
jacksboro.csv
    4000 points (x, y, z with a header) sampled from matplotlib's
    ``sample_data/jacksboro_fault_dem.npz`` (a USGS 3 arc-second DEM of the
    Jacksboro fault, Tennessee), projected from lon/lat to UTM zone 16N
    (EPSG:32616); use ``crs=32616``.

Needs numpy, pyproj and matplotlib (for its sample data).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyproj

HERE = Path(__file__).resolve().parent
UTM32 = "EPSG:32632"
E0, N0 = 440_000.0, 5_205_000.0  # local origin in UTM 32N (central Switzerland)


def valley_z(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The synthetic terrain: a valley along x, rising to the east."""
    return 450.0 + 0.0008 * (y - 400.0) ** 2 + 0.02 * x + 2.0 * np.sin(x / 90.0) * np.cos(y / 70.0)


def _lonlat(xy: np.ndarray) -> list[list[float]]:
    tr = pyproj.Transformer.from_crs(UTM32, "EPSG:4326", always_xy=True)
    lon, lat = tr.transform(xy[:, 0] + E0, xy[:, 1] + N0)
    return [[round(float(a), 8), round(float(b), 8)] for a, b in zip(lon, lat, strict=True)]


def _with_z(pos: list[list[float]], z: np.ndarray) -> list[list[float]]:
    return [[p[0], p[1], round(float(v), 3)] for p, v in zip(pos, z, strict=True)]


def _ring(cx: float, cy: float, rx: float, ry: float, n: int, phase: float = 0.0) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False) + phase
    ring = np.column_stack([cx + rx * np.cos(a), cy + ry * np.sin(a)])
    return np.vstack([ring, ring[:1]])  # closed, as GeoJSON wants


def make_valley(rng: np.random.Generator) -> dict:
    feats: list[dict] = []
    xy = rng.uniform([0.0, 0.0], [1000.0, 800.0], size=(1500, 2))
    z = valley_z(xy[:, 0], xy[:, 1]) + rng.normal(0.0, 0.05, xy.shape[0])
    feats.append(
        {
            "type": "Feature",
            "properties": {"role": "survey", "name": "tacheometry"},
            "geometry": {"type": "MultiPoint", "coordinates": _with_z(_lonlat(xy), z)},
        }
    )
    # spot heights as single Points (default role: survey); the last two are
    # the same point measured twice with different z -> a duplicate_z report
    spots = np.array([[100.0, 100.0], [900.0, 700.0], [300.0, 650.0], [300.0, 650.0]])
    sz = valley_z(spots[:, 0], spots[:, 1]) + np.array([0.0, 0.0, 0.0, 0.12])
    for p in _with_z(_lonlat(spots), sz):
        feats.append(
            {
                "type": "Feature",
                "properties": {"name": "spot height"},
                "geometry": {"type": "Point", "coordinates": p},
            }
        )
    # 3D ridge breakline along the northern crest, 3 m above the terrain
    rx = np.linspace(60.0, 940.0, 23)
    ry = 700.0 + 15.0 * np.sin(rx / 120.0)
    feats.append(
        {
            "type": "Feature",
            "properties": {"role": "breakline", "name": "ridge"},
            "geometry": {
                "type": "LineString",
                "coordinates": _with_z(_lonlat(np.column_stack([rx, ry])), valley_z(rx, ry) + 3.0),
            },
        }
    )
    # 2D ditch breakline along the valley floor (draped on the survey surface)
    dx = np.linspace(40.0, 380.0, 12)
    dy = 400.0 + 30.0 * np.sin(dx / 80.0)
    feats.append(
        {
            "type": "Feature",
            "properties": {"name": "ditch"},
            "geometry": {"type": "LineString", "coordinates": _lonlat(np.column_stack([dx, dy]))},
        }
    )
    # lake with an island, level above the valley floor there
    shore = _ring(620.0, 400.0, 120.0, 70.0, 40)
    island = _ring(650.0, 415.0, 25.0, 18.0, 12)[::-1]
    feats.append(
        {
            "type": "Feature",
            "properties": {
                "role": "lake",
                "name": "lake",
                "elevation": round(float(valley_z(620.0, 400.0)) + 3.0, 2),
            },
            "geometry": {"type": "Polygon", "coordinates": [_lonlat(shore), _lonlat(island)]},
        }
    )
    # survey boundary (irregular) with a void (a building footprint)
    outer = np.array(
        [
            [15.0, 20.0],
            [500.0, 5.0],
            [985.0, 25.0],
            [990.0, 420.0],
            [975.0, 785.0],
            [480.0, 795.0],
            [20.0, 770.0],
            [8.0, 390.0],
            [15.0, 20.0],
        ]
    )
    void = np.array([[200.0, 150.0], [200.0, 200.0], [260.0, 200.0], [260.0, 150.0], [200.0, 150.0]])
    feats.append(
        {
            "type": "Feature",
            "properties": {"role": "boundary", "name": "survey limit"},
            "geometry": {"type": "Polygon", "coordinates": [_lonlat(outer), _lonlat(void)]},
        }
    )
    return {"type": "FeatureCollection", "name": "synthetic valley", "features": feats}


def make_jacksboro(rng: np.random.Generator, n: int = 4000) -> str:
    from matplotlib import cbook

    dem = cbook.get_sample_data("jacksboro_fault_dem.npz")
    elev = np.asarray(dem["elevation"], dtype=np.float64)
    rows, cols = elev.shape
    # grid geometry as stored (ymin is the first row, ymax the last)
    lon = float(dem["xmin"]) + np.arange(cols) * float(dem["dx"])
    lat = float(dem["ymin"]) - np.arange(rows) * float(dem["dy"])
    pick = rng.choice(rows * cols, size=n, replace=False)
    r, c = np.divmod(pick, cols)
    tr = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32616", always_xy=True)
    x, y = tr.transform(lon[c], lat[r])
    lines = ["x,y,z"] + [f"{a:.2f},{b:.2f},{v:.0f}" for a, b, v in zip(x, y, elev[r, c], strict=True)]
    return "\n".join(lines) + "\n"


def main() -> None:
    rng = np.random.default_rng(20240611)
    (HERE / "valley.geojson").write_text(json.dumps(make_valley(rng), separators=(",", ":")) + "\n")
    (HERE / "jacksboro.csv").write_text(make_jacksboro(rng))
    for f in ("valley.geojson", "jacksboro.csv"):
        print(f, (HERE / f).stat().st_size, "bytes")


if __name__ == "__main__":
    main()
