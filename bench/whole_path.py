"""The whole path: ``Surface.from_points`` against ``breakline.triangulate`` on the same points, first products.

    python -m bench.whole_path [--reps 5] [--sizes 1e6] [--tasks ...] [--json OUT] [--before PKG_DIR] [--out MD]
    python -m bench.whole_path --one TASK SIZE      # one measurement (internal)
    python -m bench.whole_path --profile TASK SIZE  # cProfile of one timed call, top of the cumulative list
    python -m bench.whole_path --digest             # sha256 of built surfaces' arrays (same before and after a change)

Run from the repository root. Each measurement is its own fresh process;
the timed region starts once the process is quiet (``bench.run_one``'s
``wait_until_quiet``). A row reports the median, minimum and maximum of
``--reps`` processes and the median peak RSS (VmHWM).

The scene of a size is the ``terrain_1e6`` bench input (``terrain_survey``
with 1e7 points for 1e7) with the z of ``bench.terrain_eval.synthetic_z``:
its breakline vertices and segments, and the other points as the survey.
Tasks, each timing one call:

* ``surface``: ``Surface.from_points`` of all points (no breaklines);
  ``triangulate``: ``breakline.triangulate`` of the same (n, 3) points.
* ``surface-3d``: the survey points and the breaklines with z;
  ``surface-2d``: the same breaklines without z (draped on the survey);
  ``triangulate-lines``: ``triangulate`` of all points and the segments.
* ``surface-lakes``: all points and four round lakes (48-vertex rings, 120 m
  radius, level the smooth z at the centre); ``triangulate-lakes``: the
  points and the rings' vertices and segments.
* ``grid``: the first ``grid(shape=(2000, 2000))`` on a new surface of all
  points (built before timing); ``grid-second``: the same call again, in the
  same process. ``contours`` / ``contours-second``: ``contours(interval=5)``
  likewise (a GeoJSON dict).
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import json
import os
import pstats
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from bench import inputs as bench_inputs
from bench import sections
from bench.run_all import _cpu_model, _git_rev, _loadavg, _mem_total
from bench.run_one import _vm_status, wait_until_quiet
from bench.terrain_eval import synthetic_z

REPO = Path(__file__).resolve().parent.parent
TAG = "whole-path"
BEGIN, END = sections.markers(TAG)
SIZES = {"1e6": 1_000_000, "1e7": 10_000_000}
GRID = (2000, 2000)
INTERVAL = 5.0
# Rows in table order: the task, what it times, and the triangulate task it is compared with.
ROWS: dict[str, tuple[str, str | None]] = {
    "triangulate": ("`triangulate`, all points (n, 3)", None),
    "surface": ("`Surface.from_points`, no breaklines", "triangulate"),
    "triangulate-lines": ("`triangulate`, points + breakline segments", None),
    "surface-3d": ("`Surface.from_points`, 3D breaklines", "triangulate-lines"),
    "surface-2d": ("`Surface.from_points`, 2D (draped) breaklines", "triangulate-lines"),
    "triangulate-lakes": ("`triangulate`, points + lake ring segments", None),
    "surface-lakes": ("`Surface.from_points`, 4 lakes", "triangulate-lakes"),
    "grid": (f"first `grid(shape={GRID})` on a new surface", None),
    "grid-second": ("the same `grid` again", "grid"),
    "contours": (f"first `contours(interval={INTERVAL:g})` on a new surface", None),
    "contours-second": ("the same `contours` again", "contours"),
}
# Tasks measured by one process each; a "-second" row comes from its first's process.
TASKS = [t for t in ROWS if not t.endswith("-second")]


# ---------------------------------------------------------------------------
# The scene
# ---------------------------------------------------------------------------


def _input(size: str) -> tuple[np.ndarray, np.ndarray]:
    if size == "1e6":
        inp = bench_inputs.load("terrain_1e6")
        return inp.points, inp.segments
    path = bench_inputs.CACHE_DIR / f"whole_path_terrain_{size}-v{bench_inputs.GEN_VERSION}.npz"
    if path.exists():
        with np.load(path) as f:
            return f["points"], f["segments"]
    pts, seg = bench_inputs.terrain_survey(SIZES[size])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, points=pts, segments=seg)
    tmp.replace(path)
    return pts, seg


def _chains(segments: np.ndarray) -> list[np.ndarray]:
    """The breaklines' vertex indices: the generator writes each line's segments consecutively."""
    cut = np.flatnonzero(segments[1:, 0] != segments[:-1, 1]) + 1
    return [np.append(s[:, 0], s[-1, 1]) for s in np.split(segments, cut)]


def _lakes() -> list[tuple[np.ndarray, float]]:
    angle = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    out = []
    for cx, cy in ((800.0, 900.0), (4100.0, 1200.0), (1500.0, 3900.0), (3600.0, 4200.0)):
        x, y = bench_inputs.X0 + cx, bench_inputs.Y0 + cy
        ring = np.column_stack([x + 120.0 * np.cos(angle), y + 120.0 * np.sin(angle)])
        level = 100.0 * np.sin(cx / 300.0) + 50.0 * np.cos(cy / 500.0)
        out.append((ring, float(level)))
    return out


def scene(size: str) -> dict[str, Any]:
    pts, seg = _input(size)
    z = synthetic_z(pts)
    xyz = np.column_stack([pts, z])
    chains = _chains(seg)
    on_line = np.zeros(pts.shape[0], dtype=bool)
    on_line[seg.ravel()] = True
    lakes = _lakes()
    rings = [r for r, _ in lakes]
    n = pts.shape[0]
    ring_pts = np.concatenate([np.column_stack([r, np.full(r.shape[0], lv)]) for r, lv in lakes])
    ring_seg, off = [], n
    for r in rings:
        idx = np.arange(off, off + r.shape[0])
        ring_seg.append(np.column_stack([idx, np.roll(idx, -1)]))
        off += r.shape[0]
    return {
        "xyz": xyz,
        "segments": np.ascontiguousarray(seg, dtype=np.int32),
        "survey": np.ascontiguousarray(xyz[~on_line]),
        "lines3d": [xyz[c] for c in chains],
        "lines2d": [np.ascontiguousarray(pts[c]) for c in chains],
        "lakes": lakes,
        "lake_points": np.concatenate([xyz, ring_pts]),
        "lake_segments": np.concatenate(ring_seg).astype(np.int32),
    }


# ---------------------------------------------------------------------------
# One measurement
# ---------------------------------------------------------------------------


def prepare(task: str, s: dict[str, Any]) -> tuple[Callable[[], Any], Callable[[], Any] | None]:
    """The timed call of ``task`` and, for a product, the same call again (the "-second" row)."""
    import breakline
    from breakline import Surface

    if task == "triangulate":
        return lambda: breakline.triangulate(s["xyz"]), None
    if task == "surface":
        return lambda: Surface.from_points(s["xyz"]), None
    if task == "triangulate-lines":
        return lambda: breakline.triangulate(s["xyz"], s["segments"]), None
    if task == "surface-3d":
        return lambda: Surface.from_points(s["survey"], breaklines=s["lines3d"]), None
    if task == "surface-2d":
        return lambda: Surface.from_points(s["survey"], breaklines=s["lines2d"]), None
    if task == "triangulate-lakes":
        return lambda: breakline.triangulate(s["lake_points"], s["lake_segments"]), None
    if task == "surface-lakes":
        return lambda: Surface.from_points(s["xyz"], lakes=s["lakes"]), None
    surface = Surface.from_points(s["xyz"])
    if task == "grid":
        call: Callable[[], Any] = lambda: surface.grid(shape=GRID)  # noqa: E731
    elif task == "contours":
        call = lambda: surface.contours(interval=INTERVAL)  # noqa: E731
    else:
        raise KeyError(task)
    return call, call


def _timed(call: Callable[[], Any]) -> float:
    gc.collect()
    wait_until_quiet()
    t0 = time.perf_counter()
    call()
    return time.perf_counter() - t0


def measure(task: str, size: str) -> dict[str, Any]:
    s = scene(size)
    first, again = prepare(task, s)
    rss_before = _vm_status("VmRSS")
    res: dict[str, Any] = {"task": task, "size": size, "seconds": _timed(first)}
    if again is not None:
        res["second"] = _timed(again)
    res["rss_before_kib"] = rss_before
    res["peak_rss_kib"] = _vm_status("VmHWM")
    return res


def profile(task: str, size: str, top: int = 30) -> None:
    s = scene(size)
    first, _ = prepare(task, s)
    gc.collect()
    wait_until_quiet()
    prof = cProfile.Profile()
    prof.runcall(first)
    pstats.Stats(prof).sort_stats("cumulative").print_stats(top)


# ---------------------------------------------------------------------------
# Digests: a speed-up must leave every surface byte for byte the same
# ---------------------------------------------------------------------------


def _digest_cases() -> dict[str, Callable[[], Any]]:
    from breakline import Surface

    rng = np.random.default_rng(5)
    pts, seg = bench_inputs.terrain_survey(60_000, n_lines=40, grid=60, min_len=20, max_len=40)
    z = synthetic_z(pts)
    xyz = np.column_stack([pts, z])
    chains = _chains(seg)
    on_line = np.zeros(pts.shape[0], dtype=bool)
    on_line[seg.ravel()] = True
    survey = xyz[~on_line]
    dup = np.concatenate([survey, survey[:500] + [0.0, 0.0, 1.0], survey[1000:1200]])
    dup = dup[rng.permutation(dup.shape[0])]
    box = np.array([[300.0, 300.0], [4700.0, 300.0], [4700.0, 4700.0], [300.0, 4700.0]]) + [
        bench_inputs.X0,
        bench_inputs.Y0,
    ]
    demo = REPO / "data" / "demo"
    return {
        "demo-valley": lambda: Surface.from_files([demo / "valley.geojson"]),
        "demo-jacksboro": lambda: Surface.from_files([demo / "jacksboro.csv"], crs=32616, max_edge_length=2000),
        "plain": lambda: Surface.from_points(xyz),
        "lines-3d": lambda: Surface.from_points(survey, breaklines=[xyz[c] for c in chains]),
        "lines-2d": lambda: Surface.from_points(survey, breaklines=[pts[c] for c in chains]),
        "lakes": lambda: Surface.from_points(xyz, lakes=_lakes()),
        "lakes-lines-boundary": lambda: Surface.from_points(
            survey,
            breaklines=[pts[c] for c in chains[::2]] + [xyz[c] for c in chains[1::2]],
            lakes=_lakes(),
            boundary=box,
        ),
        "duplicates": lambda: Surface.from_points(dup, duplicate_z="mean"),
        "duplicates-first": lambda: Surface.from_points(dup, duplicate_z="first", breaklines=[xyz[c] for c in chains]),
    }


def digest() -> dict[str, str]:
    import hashlib

    out = {}
    for name, build in _digest_cases().items():
        s = build()
        h = hashlib.sha256()
        for a in (s.vertices, s.triangles, s.neighbors, s.constrained_edges):
            h.update(str((a.dtype, a.shape)).encode())
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(json.dumps(s.warnings).encode())
        h.update(repr([(c.kind, c.x, c.y, c.message, c.coordinate, c.z) for c in s.conflicts]).encode())
        out[name] = f"{h.hexdigest()[:16]} ({s.triangles.shape[0]} triangles, {len(s.conflicts)} conflicts)"
    return out


# ---------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------


def run_process(task: str, size: str, timeout: float, package: Path | None = None) -> dict[str, Any]:
    """One measurement in a fresh process; ``package``: a directory holding another build's
    ``breakline`` package, imported instead of the installed one."""
    cmd = [sys.executable, "-m", "bench.whole_path", "--one", task, size]
    env = dict(os.environ)
    if package is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(package), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    try:
        proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout, check=False, env=env)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"error": f"exit status {proc.returncode}: {proc.stderr.strip().splitlines()[-1:]}"}
    return dict(json.loads(lines[-1]))


def summarize(times: list[float], peaks: list[int]) -> dict[str, Any]:
    return {
        "median": statistics.median(times),
        "min": min(times),
        "max": max(times),
        "n": len(times),
        "peak_kib": statistics.median(peaks) if peaks else None,
    }


def collect(
    tasks: list[str], sizes: list[str], reps: int, timeout: float, packages: dict[str, Path | None]
) -> dict[str, dict[str, dict[str, Any]]]:
    """{build: {size: {row: summary}}}. The runs alternate between builds and
    tasks, so drift in the machine's load hits all of them alike."""
    runs: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for size in sizes:
        for _ in range(reps):
            for task in tasks:
                for build, package in packages.items():
                    done = runs.get((build, size, task), [])
                    if done and "timeout" in str(done[0].get("error", "")):
                        continue  # once is enough to say a build takes too long
                    r = run_process(task, size, timeout, package)
                    print(f"{build} {size} {task}: {r.get('seconds', r.get('error'))}", file=sys.stderr)
                    runs.setdefault((build, size, task), []).append(r)
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for (build, size, task), rs in runs.items():
        rows = out.setdefault(build, {}).setdefault(size, {})
        ok = [r for r in rs if "seconds" in r]
        if not ok:
            rows[task] = {"error": rs[0].get("error")}
            continue
        peaks = [r["peak_rss_kib"] for r in ok if r.get("peak_rss_kib")]
        rows[task] = summarize([r["seconds"] for r in ok], peaks)
        if "second" in ok[0]:
            rows[f"{task}-second"] = summarize([r["second"] for r in ok], [])
    return out


def _cell(r: dict[str, Any] | None) -> str:
    if r is None:
        return "—"
    if "median" not in r:
        return f"n/a ({r.get('error')})"
    return f"{r['median']:.3f} ({r['min']:.3f}–{r['max']:.3f})"


def _ratio(rows: dict[str, Any], task: str) -> str:
    ref = ROWS[task][1]
    if ref is None or "median" not in rows.get(task, {}) or "median" not in rows.get(ref, {}):
        return ""
    return f"{rows[task]['median'] / rows[ref]['median']:.2f}× `{ref}`"


def render(results: dict[str, dict[str, Any]], before: dict[str, dict[str, Any]] | None, reps: int) -> str:
    out = [BEGIN, "## Whole path (`python -m bench.whole_path`)\n"]
    out.append(
        "What a user waits for: `Surface.from_points` against `breakline.triangulate` of the same points, and "
        "the first product on a new surface against the second. The scene is `terrain_1e6` (at 1e7: "
        "`terrain_survey(10_000_000)`) with z = 100 sin(x'/300) + 50 cos(y'/500) + U(±0.05) m; see the module "
        f"docstring of `bench/whole_path.py` for each call. Seconds: median (min–max) of {reps} fresh processes, "
        "each timed once the process is quiet; ratios are of medians; peak RSS is the median VmHWM.\n"
    )
    out.append(
        f"Machine: {_cpu_model()}, {_mem_total()}; load average {_loadavg()} (1/5/15 min) at the end; "
        f"git {_git_rev()}.\n"
    )
    for size, rows in results.items():
        old = (before or {}).get(size)
        out.append(f"### {size} points\n")
        head = "| step | " + ("before (s) | before ratio | " if old else "") + "now (s) | ratio | peak RSS (MiB) |"
        out.append(head)
        out.append("| --- |" + (" ---: | ---: |" if old else "") + " ---: | ---: | ---: |")
        for task, (label, _) in ROWS.items():
            if task not in rows and not (old and task in old):
                continue
            r = rows.get(task)
            peak = r.get("peak_kib") if r else None
            cells = [label]
            if old:
                cells += [_cell(old.get(task)), _ratio(old, task)]
            cells += [_cell(r), _ratio(rows, task), "" if not peak else f"{peak / 1024:.0f}"]
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
    out.append(END)
    return "\n".join(out) + "\n"


def write_section(path: Path, section: str) -> None:
    """Replace this script's section of BENCHMARKS.md (see :mod:`bench.sections`)."""
    sections.write_section(path, section, TAG)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--one", nargs=2, metavar=("TASK", "SIZE"))
    ap.add_argument("--profile", nargs=2, metavar=("TASK", "SIZE"))
    ap.add_argument("--tasks", nargs="+", default=TASKS, choices=TASKS)
    ap.add_argument("--sizes", nargs="+", default=["1e6"], choices=list(SIZES))
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--json", type=Path, help="write the summaries here")
    ap.add_argument(
        "--before", type=Path, help="a directory with an earlier build's breakline package, measured beside this one"
    )
    ap.add_argument("--out", type=Path, help="write the table into this markdown file (its whole-path section)")
    ap.add_argument("--digest", action="store_true")
    args = ap.parse_args(argv)
    if args.digest:
        print(json.dumps(digest(), indent=1))
        return 0
    if args.one:
        print(json.dumps(measure(*args.one)))
        return 0
    if args.profile:
        profile(*args.profile)
        return 0
    packages: dict[str, Path | None] = {"now": None}
    if args.before:
        packages["before"] = args.before.resolve()
    results = collect(args.tasks, args.sizes, args.reps, args.timeout, packages)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    md = render(results["now"], results.get("before"), args.reps)
    print(md)
    if args.out:
        write_section(args.out, md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
