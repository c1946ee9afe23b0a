"""Terrain *evaluation* benchmarks: DEM rasterization and contouring on a TIN.

    python -m bench.terrain_eval [--reps 3] [--tools ...] [--out BENCHMARKS.md]
    python -m bench.terrain_eval --one TASK TOOL     # one measurement (internal)

Run from the repository root. The TIN is the CDT (``breakline.triangulate``)
of the points and breaklines of the ``terrain_1e6`` bench input (1e6 points,
5 km x 5 km, UTM-like origin) with a smooth synthetic height

    z = 100 sin(x' / 300) + 50 cos(y' / 500) + U(-0.05, 0.05)

(x', y' relative to the survey origin). Only the *evaluation* is timed; the
triangulation / interpolator / index construction of every tool happens
before the timed region. Each (task, tool) measurement is its own fresh
process; the table reports the median of ``--reps`` processes and the
median peak RSS (VmHWM) of those processes.

Tasks and tools:

* ``dem``: a 2000 x 2000 DEM (2.5 m pixels, values at pixel centres) of the
  facet-linear surface.
  - breakline: ``Tin.rasterize(transform, shape, threads=0)``; ``Tin.index``
    built before timing.
  - startinpy: ``dt.interpolate({"method": "TIN"}, centres)``; the DT of the
    same points (startinpy has no constraints) inserted before timing; the
    (4e6, 2) centre array built before timing.
  - scipy: ``LinearNDInterpolator(delaunay, z)(centres)``; the
    ``scipy.spatial.Delaunay`` of the points built before timing, the
    interpolator constructed from it inside the timed region (it is cheap: it
    only wraps the Delaunay object), then evaluated.
  - matplotlib: ``LinearTriInterpolator(Triangulation(x, y, our triangles), z)``
    built before timing, including the trifinder; the call on the grid
    (meshgrid arrays) timed.
  - GDAL ``gdal_grid -a linear``: only if a ``gdal_grid`` executable is on
    PATH (pip does not provide one); otherwise reported as n/a.
* ``contours``: contour lines every 5 m over the z range (~60 levels).
  - breakline: ``Tin.contours(levels)``.
  - matplotlib: ``matplotlib._tri.TriContourGenerator`` on the same TIN,
    ``create_contour(level)`` per level (what ``plt.tricontour`` calls;
    nothing is drawn).
  - scikit-image: ``skimage.measure.find_contours(dem, level)`` per level on
    the 2000 x 2000 float64 DEM (computed by breakline before timing) --
    a raster method, for scale.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from bench import inputs as bench_inputs
from bench import sections
from bench.run_all import _cpu_model, _git_rev, _loadavg, _mem_total
from bench.run_one import _vm_status

REPO = Path(__file__).resolve().parent.parent
INPUT = "terrain_1e6"
SIZE = 2000  # DEM width = height
CELL = 5_000.0 / SIZE
CONTOUR_STEP = 5.0
CACHE = bench_inputs.CACHE_DIR / f"terrain_eval_tin-v{bench_inputs.GEN_VERSION}.npz"

TASKS = {
    "dem": ("breakline", "startinpy", "scipy", "matplotlib", "gdal"),
    "contours": ("breakline", "matplotlib", "scikit-image", "gdal_contour"),
}
LABELS = {
    "breakline": "breakline",
    "startinpy": "startinpy (`TIN`)",
    "scipy": "scipy `LinearNDInterpolator`",
    "matplotlib": "matplotlib",
    "gdal": "GDAL `gdal_grid -a linear`",
    "scikit-image": "scikit-image `find_contours` (raster)",
    "gdal_contour": "GDAL `gdal_contour` (raster)",
}
TAG = "terrain-eval"
BEGIN, END = sections.markers(TAG)


class Unavailable(Exception):
    pass


# ---------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------


def synthetic_z(points: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(11)
    x = points[:, 0] - bench_inputs.X0
    y = points[:, 1] - bench_inputs.Y0
    return 100.0 * np.sin(x / 300.0) + 50.0 * np.cos(y / 500.0) + rng.uniform(-0.05, 0.05, x.size)


def load_tin() -> dict[str, np.ndarray]:
    """points (n, 2), z (n,), and breakline's CDT (vertices, triangles, neighbors), cached."""
    if CACHE.exists():
        with np.load(CACHE) as f:
            return {k: f[k] for k in f.files}
    import breakline

    inp = bench_inputs.load(INPUT)
    tri = breakline.triangulate(inp.points, inp.segments)
    verts = np.ascontiguousarray(tri.vertices[:, :2])
    # The first n vertices are the input points (intersection vertices, none
    # in terrain_1e6, follow); they share one z so every tool sees the same data.
    zv = synthetic_z(verts)
    n = inp.points.shape[0]
    data = {
        "points": np.ascontiguousarray(verts[:n]),
        "z_points": np.ascontiguousarray(zv[:n]),
        "vertices": verts,
        "z": zv,
        "triangles": tri.triangles,
        "neighbors": tri.neighbors,
    }
    CACHE.parent.mkdir(parents=True, exist_ok=True)
    tmp = CACHE.with_suffix(".tmp.npz")
    np.savez(tmp, **data)
    tmp.replace(CACHE)
    return data


def grid_geometry(vertices: np.ndarray) -> tuple[float, float]:
    """(x0, y_top) of the DEM: the survey square."""
    return bench_inputs.X0, bench_inputs.Y0 + 5_000.0


def centres(x0: float, y_top: float) -> tuple[np.ndarray, np.ndarray]:
    xs = x0 + (np.arange(SIZE) + 0.5) * CELL
    ys = y_top - (np.arange(SIZE) + 0.5) * CELL
    return np.meshgrid(xs, ys)


def levels(z: np.ndarray) -> np.ndarray:
    lo = np.ceil(z.min() / CONTOUR_STEP) * CONTOUR_STEP
    return np.arange(lo, z.max(), CONTOUR_STEP)


def make_tin(data: dict[str, np.ndarray]):
    """The TIN as a Surface stores it: renumbered in Hilbert order."""
    from breakline.tin import Tin, spatially_ordered

    xyz = np.column_stack([data["vertices"], data["z"]])
    v, t, n, _ = spatially_ordered(xyz, data["triangles"], data["neighbors"], np.empty((0, 2), np.int32))
    tin = Tin(v[:, :2], v[:, 2], t, n)
    _ = tin.index  # build outside timing
    return tin


def breakline_dem(data: dict[str, np.ndarray]) -> np.ndarray:
    tin = make_tin(data)
    x0, y_top = grid_geometry(data["vertices"])
    return tin.rasterize((CELL, 0.0, x0, 0.0, -CELL, y_top), (SIZE, SIZE))


# ---------------------------------------------------------------------------
# Tools: prepare_* return a timed callable returning an info dict
# ---------------------------------------------------------------------------


def _version(dist: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(dist)
    except Exception:
        return None


def _gdal_tool(name: str) -> tuple[str, Path]:
    """A GDAL command-line tool's path and a scratch directory for its files."""
    exe = shutil.which(name)
    if exe is None:
        raise Unavailable(f"no {name} executable on PATH (pip provides none)")
    return exe, Path(tempfile.mkdtemp())


def prepare(task: str, tool: str, data: dict[str, np.ndarray]):
    x0, y_top = grid_geometry(data["vertices"])
    if task == "dem":
        if tool == "breakline":
            tin = make_tin(data)
            transform = (CELL, 0.0, x0, 0.0, -CELL, y_top)
            return (lambda: tin.rasterize(transform, (SIZE, SIZE), threads=0)), _version("breakline")
        if tool == "startinpy":
            try:
                import startinpy
            except ImportError as exc:
                raise Unavailable(f"import startinpy failed: {exc!r}") from exc
            dt = startinpy.DT()
            # Inserted "AsIs", startinpy walks from the last point: shuffled
            # survey points take minutes. A snake order over 1000 row bands
            # (outside timing) brings construction down to seconds.
            p = data["points"]
            band = np.floor((p[:, 1] - p[:, 1].min()) / (np.ptp(p[:, 1]) / 1000.0 + 1e-300)).astype(np.int64)
            xkey = np.where(band % 2 == 0, p[:, 0], -p[:, 0])
            order = np.lexsort((xkey, band))
            dt.insert(np.column_stack([p[order], data["z_points"][order]]))
            gx, gy = centres(x0, y_top)
            locs = np.column_stack([gx.ravel(), gy.ravel()])
            del gx, gy
            return (lambda: dt.interpolate({"method": "TIN"}, locs)), _version("startinpy")
        if tool == "scipy":
            try:
                from scipy.interpolate import LinearNDInterpolator
                from scipy.spatial import Delaunay
            except ImportError as exc:
                raise Unavailable(f"import scipy failed: {exc!r}") from exc
            dl = Delaunay(data["points"])
            z = data["z_points"]
            gx, gy = centres(x0, y_top)
            return (lambda: LinearNDInterpolator(dl, z)(gx, gy)), _version("scipy")
        if tool == "matplotlib":
            try:
                import matplotlib.tri as mtri
            except ImportError as exc:
                raise Unavailable(f"import matplotlib failed: {exc!r}") from exc
            v = data["vertices"]
            tri = mtri.Triangulation(v[:, 0], v[:, 1], data["triangles"])
            interp = mtri.LinearTriInterpolator(tri, data["z"])
            gx, gy = centres(x0, y_top)
            return (lambda: interp(gx, gy)), _version("matplotlib")
        if tool == "gdal":
            exe, tmp = _gdal_tool("gdal_grid")
            csv = tmp / "pts.csv"
            np.savetxt(
                csv,
                np.column_stack([data["points"], data["z_points"]]),
                delimiter=",",
                header="x,y,z",
                comments="",
                fmt="%.6f",
            )
            vrt = tmp / "pts.vrt"
            vrt.write_text(
                '<OGRVRTDataSource><OGRVRTLayer name="pts"><SrcDataSource>'
                f"{csv}</SrcDataSource><GeometryType>wkbPoint</GeometryType>"
                '<GeometryField encoding="PointFromColumns" x="x" y="y" z="z"/>'
                "</OGRVRTLayer></OGRVRTDataSource>"
            )
            cmd = [
                exe,
                "-q",
                "-a",
                "linear",
                "-txe",
                str(x0),
                str(x0 + SIZE * CELL),
                "-tye",
                str(y_top),
                str(y_top - SIZE * CELL),
                "-outsize",
                str(SIZE),
                str(SIZE),
                "-ot",
                "Float32",
                "-l",
                "pts",
                str(vrt),
                str(tmp / "out.tif"),
            ]
            # includes GDAL's own triangulation: cannot be separated from the CLI
            return (lambda: subprocess.run(cmd, check=True)), "gdal_grid (includes its triangulation)"
    if task == "contours":
        lv = levels(data["z"])
        if tool == "breakline":
            tin = make_tin(data)
            return (lambda: tin.contours(lv)), _version("breakline")
        if tool == "matplotlib":
            try:
                import matplotlib.tri as mtri
                from matplotlib import _tri
            except ImportError as exc:
                raise Unavailable(f"import matplotlib failed: {exc!r}") from exc
            v = data["vertices"]
            tri = mtri.Triangulation(v[:, 0], v[:, 1], data["triangles"])
            cpp_tri = tri.get_cpp_triangulation()  # builds edges/neighbours: outside timing
            gen = _tri.TriContourGenerator(cpp_tri, data["z"])
            return (lambda: [gen.create_contour(float(h)) for h in lv]), _version("matplotlib")
        if tool == "scikit-image":
            try:
                from skimage.measure import find_contours
            except ImportError as exc:
                raise Unavailable(f"import scikit-image failed: {exc!r}") from exc
            dem = breakline_dem(data).astype(np.float64)
            return (lambda: [find_contours(dem, float(h)) for h in lv]), _version("scikit-image")
        if tool == "gdal_contour":
            exe, tmp = _gdal_tool("gdal_contour")
            import rasterio
            from rasterio.transform import from_origin

            src = tmp / "dem.tif"
            dem = breakline_dem(data)
            with rasterio.open(
                src,
                "w",
                driver="GTiff",
                width=SIZE,
                height=SIZE,
                count=1,
                dtype="float32",
                transform=from_origin(x0, y_top, CELL, CELL),
                nodata=float("nan"),
            ) as ds:
                ds.write(dem, 1)
            out = tmp / "contours.gpkg"
            cmd = [exe, "-q", "-a", "elevation", "-i", str(CONTOUR_STEP), "-f", "GPKG", str(src), str(out)]
            # the same DEM as scikit-image's, written before timing; the CLI's start-up is timed
            return (lambda: subprocess.run(cmd, check=True)), "gdal_contour (on the DEM, GPKG output)"
    raise KeyError(f"unknown task/tool {task}/{tool}")


def measure(task: str, tool: str) -> dict[str, Any]:
    data = load_tin()
    run, version = prepare(task, tool, data)
    gc.collect()
    rss_before = _vm_status("VmRSS")
    t0 = time.perf_counter()
    out = run()
    seconds = time.perf_counter() - t0
    peak = _vm_status("VmHWM")
    res: dict[str, Any] = {
        "task": task,
        "tool": tool,
        "seconds": seconds,
        "tool_version": version,
        "rss_before_kib": rss_before,
        "peak_rss_kib": peak,
        "delta_rss_kib": None if rss_before is None or peak is None else peak - rss_before,
    }
    if task == "dem" and isinstance(out, np.ndarray):
        res["finite_pixels"] = int(np.isfinite(out).sum())
    if task == "contours":
        res["n_levels"] = int(levels(data["z"]).size)
    return res


# ---------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------


def run_process(python: str, task: str, tool: str, timeout: float) -> dict[str, Any]:
    cmd = [python, "-m", "bench.terrain_eval", "--one", task, tool]
    try:
        proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    res = json.loads(lines[-1]) if lines else {"error": f"exit status {proc.returncode}, no result"}
    if "error" in res and proc.stderr.strip():
        res["stderr_tail"] = proc.stderr.strip().splitlines()[-3:]
    return res


def _mib(kib: float | None) -> str:
    return "—" if kib is None else f"{kib / 1024:.0f}"


def _fmt(s: float) -> str:
    return f"{s:.2f}" if s >= 1 else f"{s:.3f}"


def render(results: dict, info: dict, reps: int) -> str:
    out = [BEGIN, "## Terrain evaluation (`python -m bench.terrain_eval`)\n"]
    out.append(
        f"TIN: breakline's CDT of `{INPUT}` (1,000,000 points, ~50,000 breakline segments) with "
        "z = 100 sin(x'/300) + 50 cos(y'/500) + U(±0.05) m. Only the evaluation is timed: every tool's "
        "triangulation / interpolator / index is built before the timed region (startinpy and scipy "
        "build their own Delaunay triangulation of the same points; matplotlib uses breakline's triangles). "
        f"Median of {reps} runs, each a fresh process; peak RSS is the process's VmHWM (median over runs), "
        "Δ RSS is peak minus the RSS just before the timed region. The GDAL rows run the command-line tools "
        "(Debian's gdal-bin, installed by hand for this run; pip ships no GDAL executables) in a child "
        "process: their time includes the tool's start-up (and, for `gdal_grid`, its own triangulation), "
        "and their RSS columns are the Python driver's, not GDAL's. See the module docstring of "
        "`bench/terrain_eval.py` for the exact calls.\n"
    )
    out.append(
        f"Machine: {info['cpu']}, {info['nproc']} CPUs, {info['memory']}; load average at start "
        f"{info['load_start']}, at end {info['load_end']} (1/5/15 min); {info['date']}; git {info['git']}.\n"
    )
    titles = {
        "dem": f"### DEM: {SIZE} x {SIZE} pixel centres (2.5 m), facet-linear\n",
        "contours": f"### Contours every {CONTOUR_STEP:g} m ({results.get('_n_levels', '?')} levels)\n",
    }
    for task, tools in TASKS.items():
        if task not in results:
            continue
        out.append(titles[task])
        out.append("| tool | version | time (s) | min–max (s) | runs | × fastest | peak RSS (MiB) | Δ RSS (MiB) |")
        out.append("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        times = [r["median"] for r in results[task].values() if "median" in r]
        fastest = min(times) if times else float("nan")
        for tool in tools:
            r = results[task].get(tool)
            if r is None:
                continue
            if "median" not in r:
                out.append(f"| {LABELS[tool]} | | n/a: {r.get('error', '?')} | | | | | |")
                continue
            out.append(
                f"| {LABELS[tool]} | {r.get('version') or ''} | {_fmt(r['median'])} | {_fmt(r['min'])}–{_fmt(r['max'])} "
                f"| {r['n']} | {r['median'] / fastest:.1f} | {r['peak_kib'] / 1024:.0f} | "
                f"{_mib(r.get('delta_kib'))} |"
            )
        out.append("")
    out.append(END)
    return "\n".join(out) + "\n"


def write_section(path: Path, section: str) -> None:
    """Replace this script's section of BENCHMARKS.md (see :mod:`bench.sections`)."""
    sections.write_section(path, section, TAG)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--one", nargs=2, metavar=("TASK", "TOOL"))
    ap.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    ap.add_argument("--tools", nargs="+", default=None, help="restrict to these tools")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--out", default=str(REPO / "BENCHMARKS.md"))
    ap.add_argument("--json", default=str(REPO / "bench" / "terrain_results.json"))
    ap.add_argument(
        "--keep",
        action="store_true",
        help="with --tools: keep the other tools' results from --json instead of dropping them",
    )
    args = ap.parse_args(argv)

    if args.one:
        task, tool = args.one
        try:
            res = measure(task, tool)
        except Unavailable as exc:
            print(json.dumps({"task": task, "tool": tool, "error": str(exc), "unavailable": True}))
            return 2
        except Exception as exc:
            traceback.print_exc()
            print(json.dumps({"task": task, "tool": tool, "error": f"{type(exc).__name__}: {exc}"}))
            return 1
        print(json.dumps(res))
        return 0

    # Build + cache the TIN once, in a child (keeps this process small).
    subprocess.run([args.python, "-c", "from bench.terrain_eval import load_tin; load_tin()"], cwd=REPO, check=True)
    info = {
        "cpu": _cpu_model(),
        "nproc": str(len(os.sched_getaffinity(0))),
        "memory": _mem_total(),
        "load_start": _loadavg(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "git": _git_rev(),
    }
    results: dict[str, Any] = {}
    if args.keep and Path(args.json).exists():
        saved = json.loads(Path(args.json).read_text())
        results = saved["results"]
        first = saved["machine"]["load_start"].split(" (earlier tools)")[0]
        info["load_start"] = f"{first} (earlier tools) / {info['load_start']} (this run: {' '.join(args.tools or [])})"
    for task in args.tasks:
        results.setdefault(task, {})
        for tool in TASKS[task]:
            if args.tools and tool not in args.tools:
                continue
            runs = []
            for rep in range(args.reps):
                r = run_process(args.python, task, tool, args.timeout)
                runs.append(r)
                if "error" in r:
                    print(f"  {task:8s} {tool:12s} {r['error']}", flush=True)
                    break
                print(
                    f"  {task:8s} {tool:12s} run {rep + 1}: {r['seconds']:.3f} s, "
                    f"peak {r['peak_rss_kib'] / 1024:.0f} MiB",
                    flush=True,
                )
                if "n_levels" in r:
                    results["_n_levels"] = r["n_levels"]
            ok = [r for r in runs if "error" not in r]
            if ok:
                deltas = [r["delta_rss_kib"] for r in ok if r.get("delta_rss_kib") is not None]
                results[task][tool] = {
                    "median": statistics.median(r["seconds"] for r in ok),
                    "min": min(r["seconds"] for r in ok),
                    "max": max(r["seconds"] for r in ok),
                    "n": len(ok),
                    "peak_kib": statistics.median(r["peak_rss_kib"] for r in ok),
                    "delta_kib": statistics.median(deltas) if deltas else None,
                    "version": ok[0].get("tool_version"),
                    "runs": runs,
                }
            else:
                results[task][tool] = {"error": runs[0].get("error", "no runs"), "runs": runs}
    info["load_end"] = _loadavg()
    section = render(results, info, args.reps)
    write_section(Path(args.out), section)
    Path(args.json).write_text(json.dumps({"machine": info, "reps": args.reps, "results": results}, indent=1) + "\n")
    print(section)
    print(f"wrote {args.out} and {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
