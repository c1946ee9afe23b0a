"""Tiled DEMs on Dask (breakline.tiled): pixels bit-identical to the single-process DEM.

The clusters are real: LocalClusters of worker processes, and once a
``dask scheduler`` with two ``dask worker`` processes started here.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rasterio

from breakline import InputError, Surface
from breakline import tiled as bt
from breakline.tiled import certify

distributed = pytest.importorskip("distributed")

CRS = "EPSG:32616"
X0, Y0 = 500000.0, 4000000.0
SIDE = 300.0


def _write_survey(root: Path, xyz: np.ndarray, lines: list[np.ndarray]) -> list[str]:
    pts = root / "points.csv"
    np.savetxt(pts, xyz, delimiter=",", header="x,y,z", comments="", fmt="%.6f")
    feats = [
        {"type": "Feature", "properties": {"role": "breakline"},
         "geometry": {"type": "LineString", "coordinates": ln.tolist()}}
        for ln in lines
    ]  # fmt: skip
    brk = root / "breaklines.geojson"
    crs = {"type": "name", "properties": {"name": CRS}}
    brk.write_text(json.dumps({"type": "FeatureCollection", "crs": crs, "features": feats}))
    return [str(pts), str(brk)]


def _terrain(n: int, seed: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """n random survey points on rolling terrain, and three wavy 3D breaklines across it."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, SIDE, (n, 2)) + [X0, Y0]
    z = 100 + 10 * np.sin((xy[:, 0] - X0) / 30) + 5 * np.cos((xy[:, 1] - Y0) / 20) + rng.normal(0, 0.1, n)
    t = np.linspace(0.0, 1.0, 20)
    lines = [
        np.column_stack([X0 + 20 + 260 * t, Y0 + 50 + 90 * k + 30 * np.sin(6 * t + k), 100 + 2 * k + t])
        for k in range(3)
    ]
    return np.column_stack([xy, z]), lines


@pytest.fixture(scope="module")
def survey(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    root = tmp_path_factory.mktemp("tiled-survey")
    return _write_survey(root, *_terrain(20_000, seed=1))


def _pixels(path: str | Path) -> tuple[np.ndarray, Any]:
    with rasterio.open(path) as ds:
        return ds.read(1), ds.transform


def _reference(inputs: list[str], out: Path, engine: str = "auto") -> tuple[np.ndarray, Any]:
    Surface.from_files(inputs, crs=CRS, engine=engine).to_geotiff(out, resolution=1.0)
    return _pixels(out)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))


@pytest.fixture(scope="module")
def clients() -> Iterator[dict[int, Any]]:
    """A LocalCluster client with 1 and one with 2 single-threaded worker processes."""
    made = {}
    for n in (1, 2):
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, dashboard_address=":0")
        made[n] = (cluster, distributed.Client(cluster))
    yield {n: c for n, (_, c) in made.items()}
    for cluster, client in made.values():
        client.close()
        cluster.close()


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["incremental", "chew"])
def test_tiled_dem_equals_single_process(
    survey: list[str], clients: dict[int, Any], tmp_path: Path, engine: str
) -> None:
    ref, ref_transform = _reference(survey, tmp_path / "ref.tif", engine)
    assert np.isfinite(ref).mean() > 0.9
    # 32-pixel tiles start from a 1 m halo (the points are ~2 m apart), so nearly every tile grows it
    # several times and every certification rule (chords, hull, open sides) decides pixels
    for tile, halo in ((32, 1.0), (64, None), (128, None)):
        for workers, client in clients.items():
            out = tmp_path / f"tiled-{tile}-{workers}.tif"
            s = bt.dem(
                survey, out, 1.0, tile_size=tile, client=client, block_size=16, crs=CRS, engine=engine, halo=halo
            )
            got, transform = _pixels(out)
            assert transform == ref_transform
            assert _same(got, ref), (tile, workers, int((got != ref).sum()))
            assert s.tiles == len(s.growths) == s.grid.tiles_shape[0] * s.grid.tiles_shape[1]
            assert s.points == 20_000
            # interior tiles read a fraction of the survey: the halo is local, not the whole survey
            assert min(s.points_read.values()) < 20_000 // 2


@pytest.mark.slow
def test_cog_has_blocks_of_the_tiles_and_overviews(survey: list[str], clients: dict[int, Any], tmp_path: Path) -> None:
    out = tmp_path / "tiled.tif"
    bt.dem(survey, out, 0.5, tile_size=128, client=clients[2], block_size=64, crs=CRS)
    with rasterio.open(out) as ds:
        assert ds.block_shapes == [(64, 64)]
        assert ds.overviews(1)
        assert ds.crs.to_epsg() == 32616


@pytest.mark.slow
def test_uncertified_tiles_differ(survey: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Break certification on purpose (every triangle accepted, a tiny halo): the equality test catches it."""
    ref, _ = _reference(survey, tmp_path / "ref.tif")
    monkeypatch.setattr(certify, "certified", lambda a, *args, **kw: np.ones(a.shape[0], dtype=bool))
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as client:
        out = tmp_path / "broken.tif"
        s = bt.dem(survey, out, 1.0, tile_size=64, client=client, block_size=16, crs=CRS, halo=1.0)
    got, _ = _pixels(out)
    assert s.tiles == 25
    assert not _same(got, ref)


@pytest.mark.xfail(
    strict=True,
    reason="ties: without a symbolic tie-break in the core (a remaining item of issue 20), the local and the "
    "global TIN choose the diagonals of cocircular lattice cells differently",
)
def test_lattice_ties(tmp_path: Path) -> None:
    """A gridded survey: every cell's four corners are cocircular, so a tile's TIN may pick the other diagonal."""
    g = np.arange(0.0, 120.0, 3.0)
    xx, yy = np.meshgrid(g, g)
    xy = np.column_stack([xx.ravel() + X0, yy.ravel() + Y0])
    rng = np.random.default_rng(3)
    xyz = np.column_stack([xy, 50 + rng.normal(0, 1.0, xy.shape[0])])
    inputs = _write_survey(tmp_path, xyz, [])
    ref, _ = _reference(inputs, tmp_path / "ref.tif")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as client:
        bt.dem(inputs, tmp_path / "tiled.tif", 1.0, tile_size=32, client=client, block_size=16, crs=CRS)
    got, _ = _pixels(tmp_path / "tiled.tif")
    assert _same(got, ref), f"{int((got != ref).sum())} of {ref.size} lattice pixels differ"


def test_unsupported_input_is_refused(tmp_path: Path) -> None:
    lake = {
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": CRS}},
        "features": [{"type": "Feature", "properties": {"role": "lake", "elevation": 1.0},
                      "geometry": {"type": "Polygon", "coordinates": [[[X0, Y0], [X0 + 5, Y0], [X0, Y0 + 5], [X0, Y0]]]}}],
    }  # fmt: skip
    path = tmp_path / "lake.geojson"
    path.write_text(json.dumps(lake))
    with pytest.raises(InputError, match=r"lake\.geojson.*lakes are not supported"):
        bt.dem([str(path)], tmp_path / "x.tif", 1.0, tile_size=64, block_size=16)
    with pytest.raises(InputError, match="tile_size must be a positive multiple"):
        bt.dem([str(path)], tmp_path / "x.tif", 1.0, tile_size=40, block_size=16)
    assert not (tmp_path / "x.tif").exists()


def test_assembly_refuses_a_missing_tile(tmp_path: Path) -> None:
    from breakline.tiled.assemble import assemble_cog
    from breakline.tiled.tiling import tile_grid

    grid = tile_grid((0.0, 0.0, 64.0, 64.0), 1.0, 32, 16)
    for i, j in grid.tiles()[:-1]:
        np.save(tmp_path / f"tile-{i}-{j}.npy", np.zeros((32, 32), dtype=np.float32))
    with pytest.raises(RuntimeError, match="1 tile\\(s\\) missing"):
        assemble_cog(grid, tmp_path, tmp_path / "out.tif", None)
    assert not (tmp_path / "out.tif").exists()


def test_circumdisk_test_is_strict() -> None:
    """A triangle whose circumcircle touches the read region's side is not certified; one just inside is."""
    a, b, c = np.array([[0.0, -1.0]]), np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])  # unit circle at 0
    region = certify.ReadRegion(-1.0, -10.0, 10.0, 10.0)
    assert not certify.certified(a, b, c, region)[0]
    assert certify.certified(a, b, c, certify.ReadRegion(-1.0 - 1e-9, -10.0, 10.0, 10.0))[0]
    # beyond a constrained chord the disk does not count: edge (b, c) cut off the right side
    tight = certify.ReadRegion(-2.0, -2.0, 0.5, 2.0)
    chords = certify.Chords(np.array([0]), b, c, a)
    assert not certify.certified(a, b, c, tight)[0]
    assert not certify.certified(a, b, c, tight, chords)[0]  # the chord's end b (x = 1) is still outside
    assert certify.certified(a, b, c, certify.ReadRegion(-2.0, -2.0, 1.0 + 1e-9, 2.0), chords)[0]


@pytest.mark.slow
def test_cli_tiled_dem_equals_plain_dem(survey: list[str], tmp_path: Path) -> None:
    plain, tiled = tmp_path / "plain.tif", tmp_path / "tiled.tif"
    base = [sys.executable, "-m", "breakline.cli", "dem", *survey, "--crs", CRS, "--resolution", "0.25"]
    r = subprocess.run([*base, "-o", str(plain)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        [*base, "-o", str(tiled), "--tile-size", "512", "--workers", "2", "--memory-limit", "1GB"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Dask dashboard http" in r.stderr and "9 tiles" in r.stderr
    assert _same(_pixels(tiled)[0], _pixels(plain)[0])
    r = subprocess.run([*base, "-o", str(tiled), "--tile-size", "500"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "multiple of the block size 512" in r.stderr


@pytest.mark.slow
def test_dask_scheduler_and_worker_processes(survey: list[str], tmp_path: Path) -> None:
    """A real ``dask scheduler`` and two ``dask worker`` processes on localhost; then one worker killed mid-job."""
    bin_dir = Path(sys.executable).parent
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [
        subprocess.Popen(
            [str(bin_dir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address", ":0",
             "--scheduler-file", str(sched_file)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
        )
    ]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [str(bin_dir / "dask"), "worker", address, "--nthreads", "1", "--nworkers", "1",
                     "--no-dashboard"],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                )
            )  # fmt: skip
        with distributed.Client(address) as client:
            client.wait_for_workers(2, timeout=60)
            ref, _ = _reference(survey, tmp_path / "ref.tif")
            s = bt.dem(survey, tmp_path / "tiled.tif", 1.0, tile_size=64, client=address, block_size=16, crs=CRS)
            ran_on = client.run(os.getpid)
            assert len(ran_on) == 2
            assert s.tiles == 25
            assert _same(_pixels(tmp_path / "tiled.tif")[0], ref)

            # a worker killed in the middle of the job (its nanny starts a new one): retries, the same DEM
            victim = next(iter(ran_on.values()))
            killed: list[int] = []

            def kill_one(stage: str, done: int, total: int) -> None:
                if done == 3 and not killed:
                    os.kill(victim, signal.SIGKILL)
                    killed.append(victim)

            s = bt.dem(
                survey, tmp_path / "again.tif", 1.0, tile_size=32, client=client, block_size=16, crs=CRS,
                progress=kill_one,
            )  # fmt: skip
            assert killed and s.tiles == len(s.growths) == 100
            assert victim not in client.run(os.getpid).values()
        assert _same(_pixels(tmp_path / "again.tif")[0], ref)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
