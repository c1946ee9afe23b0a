"""Tiled DEMs on Dask: a survey to one seamless COG, tile by tile, with the single-process DEM's pixels.

:func:`dem` reads the inputs once, in the driver (:mod:`.spill`: so the
survey must still fit one process), bins the survey points per tile into a spill store on local disk,
and runs one task per tile (:mod:`.task`) on a Dask cluster: the tile's
points plus a halo and every breakline touching that region, whole, are
triangulated, and a pixel is written only when the triangle covering its
centre is certified to be a triangle of the whole survey's CDT
(:mod:`.certify`); otherwise the halo doubles and the tile is done again.
The driver then writes the COG from the tiles (:mod:`.assemble`).

Supported: survey points (CSV/XYZ, LAS/LAZ, GeoJSON) and 3D
breaklines. Lakes, boundaries, draped (2D) breaklines and
``max_edge_length`` are refused with an InputError.

Ties: where four or more vertices are cocircular (lattices), the local and
the global CDT may choose different diagonals; a pixel on such a
triangle can then differ. The core does not yet break ties by a symbolic
rule independent of the point subset, so only non-degenerate input is
bit-identical (tests/service/test_tiled.py shows both).
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from .. import crs as _crs
from ..errors import InputError
from ..progress import ProgressHook, report
from .assemble import assemble_cog
from .spill import SpillStore, read_survey
from .task import TileJob, TileResult, run_tile
from .tiling import TileGrid, check_sizes, tile_grid

__all__ = ["TileGrid", "TiledSummary", "dem"]

_REFUSED_OPTIONS = ("max_edge_length",)


@dataclass(frozen=True)
class TiledSummary:
    """What :func:`dem` did.

    Attributes:
        tiles: the number of tiles (rows x columns of ``grid``).
        points: survey points in the input.
        grid: the tile grid (raster transform and shape).
        growths: halo growths per tile, ``{(i, j): n}``.
        points_read: points each tile read in its last try.
        tile_seconds: seconds each tile's task took (all its tries).
        timings: seconds per phase: ``read`` (pre-pass), ``spill``, ``tiles`` (the cluster's wall time), ``assemble``.
        dashboard: the Dask dashboard link, if any.
    """

    tiles: int
    points: int
    grid: TileGrid
    growths: dict[tuple[int, int], int]
    points_read: dict[tuple[int, int], int]
    tile_seconds: dict[tuple[int, int], float]
    timings: dict[str, float] = field(default_factory=dict)
    dashboard: str | None = None


def _default_halo(bounds: tuple[float, float, float, float], n: int, resolution: float) -> float:
    """Eight mean point spacings (of n points spread over the box), at least two pixels: enough for the
    circumcircles of most triangles; the few that need more grow the halo (bench/tiled_dem.py)."""
    area = max((bounds[2] - bounds[0]) * (bounds[3] - bounds[1]), 0.0)
    return max(8.0 * (area / max(n, 1)) ** 0.5, 2.0 * resolution)


def _client(client: Any, workers: int | None, memory_limit: str | int | None) -> tuple[Any, Callable[[], None]]:
    """The Dask client to use and how to let it go: ``client`` as is (a Client, or a scheduler address),
    or a new LocalCluster of ``workers`` single-threaded processes."""
    from distributed import Client, LocalCluster

    if client is not None and not isinstance(client, str):
        return client, lambda: None
    if isinstance(client, str) and client != "local":
        c = Client(client)
        return c, c.close
    import dask

    # Dask starts workers with MALLOC_TRIM_THRESHOLD_=64 KiB, which also pins glibc's mmap threshold at
    # 128 KiB: every large array of a tile is then mmapped and faulted in afresh, and a tile task ran
    # about 1.7x slower than in the driver (bench/tiled_dem.py); tiles free their arrays when done.
    environ = {"MALLOC_TRIM_THRESHOLD_": 1 << 28, "MALLOC_MMAP_THRESHOLD_": 1 << 25}
    with dask.config.set({f"distributed.nanny.pre-spawn-environ.{k}": v for k, v in environ.items()}):
        cluster = LocalCluster(
            n_workers=workers or 2,
            threads_per_worker=1,
            memory_limit=memory_limit if memory_limit is not None else "auto",
            dashboard_address=":0",
        )
    c = Client(cluster)

    def close() -> None:
        c.close()
        cluster.close()

    return c, close


def dem(
    inputs: Sequence[str | os.PathLike[str]],
    output: str | os.PathLike[str],
    resolution: float,
    tile_size: int = 2048,
    client: Any = None,
    workers: int | None = None,
    memory_limit: str | int | None = None,
    *,
    block_size: int = 512,
    halo: float | None = None,
    crs: _crs.CrsLike | None = None,
    scratch: str | os.PathLike[str] | None = None,
    progress: ProgressHook | None = None,
    announce: Callable[[str], None] | None = None,
    **surface_options: Any,
) -> TiledSummary:
    """Write the DEM of ``inputs`` at ``resolution`` to ``output`` (a float32 COG), tile by tile on Dask.

    The pixels equal those of ``Surface.from_files(inputs).to_geotiff(output,
    resolution)`` for input without cocircular ties (package docstring).

    Args:
        inputs: survey files (CSV/XYZ, LAS/LAZ, GeoJSON) and GeoJSON 3D breaklines.
        output: the COG, replaced atomically.
        resolution: pixel size (working CRS units).
        tile_size: tile side in pixels, a multiple of ``block_size``.
        client: a ``distributed.Client``, a scheduler address (``"tcp://host:port"``),
            or None / ``"local"`` for a new LocalCluster of ``workers`` processes
            (default 2), one thread each, ``memory_limit`` per worker. Workers
            must see ``scratch`` (local disk: the same machine).
        block_size: the COG's internal block size (pixels, multiple of 16).
        halo: the first halo (x, y units); default eight mean point spacings, at least two pixels.
        crs: CRS of inputs that carry none (as :meth:`breakline.Surface.from_files`).
        scratch: the directory for the spill store and tile files (default a new temporary one).
        progress: called ``("tiles", done, total)``.
        announce: called with the Dask dashboard's link once the cluster is up.
        **surface_options: :class:`breakline.SurfaceOptions` fields (``max_edge_length`` is not supported).

    Raises:
        InputError: bad input or options (naming the file or option).
    """
    from distributed import as_completed

    for name in _REFUSED_OPTIONS:
        if surface_options.get(name) is not None:
            raise InputError(f"{name} is not supported by tiled DEMs yet")
    check_sizes(tile_size, block_size)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    survey = read_survey(inputs, crs=crs)
    grid = tile_grid(survey.bounds, resolution, tile_size, block_size)
    timings["read"] = time.perf_counter() - t0
    first_halo = halo if halo is not None else _default_halo(survey.bounds, survey.points.shape[0], resolution)
    with tempfile.TemporaryDirectory(prefix="breakline-tiled-", dir=scratch) as work:
        spill, tiles_dir = os.path.join(work, "spill"), os.path.join(work, "tiles")
        os.makedirs(tiles_dir)
        t0 = time.perf_counter()
        SpillStore(spill, grid).write(survey.points)
        timings["spill"] = time.perf_counter() - t0
        jobs = [
            TileJob(i, j, grid, spill, tiles_dir, survey.bounds, survey.hull, survey.breaklines, first_halo,
                    survey.crs, dict(surface_options))
            for i, j in grid.tiles()
        ]  # fmt: skip
        dask, release = _client(client, workers, memory_limit)
        try:
            dashboard = getattr(dask, "dashboard_link", None)
            if announce is not None and dashboard:
                announce(str(dashboard))
            t0 = time.perf_counter()
            results: list[TileResult] = []
            report(progress, "tiles", 0, len(jobs))
            for fut in as_completed(dask.map(run_tile, jobs, pure=False, retries=2)):
                results.append(fut.result())
                report(progress, "tiles", len(results), len(jobs))
            timings["tiles"] = time.perf_counter() - t0
        finally:
            release()
        t0 = time.perf_counter()
        assemble_cog(grid, tiles_dir, output, survey.crs)
        timings["assemble"] = time.perf_counter() - t0
    return TiledSummary(
        tiles=len(jobs),
        points=int(survey.points.shape[0]),
        grid=grid,
        growths={(r.i, r.j): r.growths for r in results},
        points_read={(r.i, r.j): r.points for r in results},
        tile_seconds={(r.i, r.j): r.seconds for r in results},
        timings=timings,
        dashboard=dashboard,
    )
