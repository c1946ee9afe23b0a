"""Run one benchmark measurement in this (fresh) process and print JSON.

    python -m bench.run_one TOOL INPUT

TOOL is one of ``breakline``, ``breakline-incremental``, ``breakline-chew``, ``triangle``,
``cgal``; INPUT a name from
``bench.inputs.INPUTS``. Prints one JSON object on stdout:

* ``seconds``            wall time of the timed region (perf_counter), which
                         starts once no other thread of the process has used
                         the CPU for 50 ms (``wait_until_quiet``, a busy
                         wait; numpy's OpenBLAS threads spin for ~0.15 s
                         after import)
* ``quiet_wait_s``       how long that wait took
* ``rss_before_kib``     resident set size (VmRSS) just before the timed
                         region, i.e. after loading the input, importing the
                         tool and any untimed preparation
* ``peak_rss_kib``       peak RSS of the process: VmHWM from /proc/self/status,
                         falling back to getrusage(RUSAGE_SELF).ru_maxrss
                         (``ru_maxrss_kib``, also reported). On Linux
                         ru_maxrss can carry the *parent's* high-water mark
                         across fork+exec, so it overstates small runs
                         started from a big parent; VmHWM is per address space.
* ``delta_rss_kib``      peak_rss_kib - rss_before_kib: memory the timed
                         region needed on top of its input
* ``n_triangles``, ``n_vertices``  size of the output, where the tool tells

On failure (tool not importable, exception) prints ``{"error": ...}`` and
exits with status 2 (not importable) or 1 (failed).

What is timed, per tool:

* breakline: ``breakline.triangulate(points, segments)`` on the numpy arrays
  (the default engine, ``"auto"``); breakline-incremental and breakline-chew:
  the same with ``engine="incremental"`` / ``engine="chew"``.
* triangle:  ``triangle.triangulate({...}, "pcQ")`` (CDT of the convex hull).
  Duplicate points are merged and segments remapped *before* timing.
* cgal:      ``Constrained_Delaunay_triangulation_2.insert(list_of_Point_2)``
  (CGAL's range insert, which spatially sorts) followed by one
  ``insert_constraint(vh_a, vh_b)`` per segment, the vertex handles looked up
  with face hints (see ``prepare_cgal``). The Point_2 Python objects are
  built *before* timing.
"""

from __future__ import annotations

import gc
import json
import os
import platform
import resource
import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

import numpy as np

from bench import inputs as bench_inputs

TOOLS = ("breakline", "breakline-incremental", "breakline-chew", "triangle", "cgal")


class ToolUnavailable(Exception):
    pass


def _vm_status(field: str) -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])  # kB
    except OSError:
        pass
    return None


def _other_threads_cpu_ns() -> dict[str, int] | None:
    """CPU time (ns, /proc/.../schedstat) of every thread of this process but the calling one."""
    try:
        me = str(threading.get_native_id())
        out: dict[str, int] = {}
        for tid in os.listdir("/proc/self/task"):
            if tid != me:
                with open(f"/proc/self/task/{tid}/schedstat") as f:
                    out[tid] = int(f.read().split()[0])
        return out
    except (OSError, ValueError, IndexError):
        return None  # not Linux: no wait


def wait_until_quiet(window_s: float = 0.05, limit_s: float = 2.0) -> float:
    """Waits until the other threads of this process used under 1 ms of CPU in a window.

    Why: numpy's OpenBLAS starts worker threads at import that busy-wait for
    work for ~0.15 s before they sleep. A run right after the imports and the
    input's generation shared the machine's two cores with one of them: it
    took 10-30 ms of CPU during the 60 ms of `engine="chew"` at m = 16,000
    (0 after a 0.5 s pause); a single-threaded tool is barely touched. No
    timed tool uses BLAS. The wait is busy, not a sleep: a vCPU of this VM
    that has slept runs the next ~0.1 s slowly (with a sleeping wait, a
    0.1 s spin before the call took chew's median from 62.2 to 51.8 ms over
    10 fresh processes), and a program that calls the tool has been busy
    before it. Returns the seconds waited.
    """
    start = time.perf_counter()
    before = _other_threads_cpu_ns()
    while before is not None and time.perf_counter() - start < limit_s:
        window_end = time.perf_counter() + window_s
        while time.perf_counter() < window_end:
            pass
        after = _other_threads_cpu_ns()
        if after is None or sum(after.get(t, v) - v for t, v in before.items()) < 1_000_000:
            break
        before = after
    return time.perf_counter() - start


def _maxrss_kib() -> int:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(r // 1024) if sys.platform == "darwin" else int(r)


def _dedupe(points: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge duplicate points; remap segments; drop degenerate / repeated segments."""
    uniq, inv = np.unique(points, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    if uniq.shape[0] == points.shape[0] and segments.size == 0:
        return points, segments
    seg = inv[segments] if segments.size else segments
    if seg.size:
        seg = seg[seg[:, 0] != seg[:, 1]]
        seg = np.unique(np.sort(seg, axis=1), axis=0)
    return np.ascontiguousarray(uniq), np.ascontiguousarray(seg, dtype=np.int32)


# Each prepare_* returns (timed_callable, info_dict). The callable returns a
# dict with output sizes.


def prepare_breakline(
    points: np.ndarray, segments: np.ndarray, engine: str | None = None
) -> tuple[Callable[[], dict], dict]:
    try:
        import breakline
    except Exception as exc:  # ImportError, or a broken extension module
        raise ToolUnavailable(f"import breakline failed: {exc!r}") from exc
    if not hasattr(breakline, "triangulate"):
        raise ToolUnavailable("breakline has no triangulate()")
    version = getattr(breakline, "__version__", None)

    def run() -> dict:
        res = breakline.triangulate(points, segments, **({} if engine is None else {"engine": engine}))
        return _output_sizes(res)

    return run, {"tool_version": version}


def _output_sizes(res: Any) -> dict:
    out: dict[str, int | None] = {"n_triangles": None, "n_vertices": None}
    for key, names in (("n_triangles", ("triangles",)), ("n_vertices", ("vertices", "points"))):
        for nm in names:
            v = None
            v = res.get(nm) if isinstance(res, dict) else getattr(res, nm, None)
            if v is not None:
                try:
                    out[key] = len(v)
                except TypeError:
                    pass
                break
    if out["n_triangles"] is None and isinstance(res, tuple) and len(res) >= 2:
        try:
            out["n_vertices"], out["n_triangles"] = len(res[0]), len(res[1])
        except TypeError:
            pass
    return out


def prepare_triangle(points: np.ndarray, segments: np.ndarray) -> tuple[Callable[[], dict], dict]:
    try:
        import triangle
    except Exception as exc:
        raise ToolUnavailable(f"import triangle failed: {exc!r}") from exc
    pts, seg = _dedupe(points, segments)
    data: dict[str, np.ndarray] = {"vertices": pts}
    if seg.size:
        data["segments"] = seg
        opts = "pcQ"
    else:
        opts = "cQ"  # no segments: plain Delaunay triangulation of the convex hull
    info = {"tool_version": _dist_version("triangle"), "options": opts, "n_points_deduped": int(pts.shape[0])}

    def run() -> dict:
        res = triangle.triangulate(data, opts)
        return {"n_triangles": int(res["triangles"].shape[0]), "n_vertices": int(res["vertices"].shape[0])}

    return run, info


def prepare_cgal(points: np.ndarray, segments: np.ndarray) -> tuple[Callable[[], dict], dict]:
    try:
        from CGAL.CGAL_Kernel import Point_2
        from CGAL.CGAL_Triangulation_2 import Constrained_Delaunay_triangulation_2
    except Exception as exc:
        raise ToolUnavailable(f"import CGAL failed: {exc!r}") from exc
    cgal_points = [Point_2(x, y) for x, y in points.tolist()]
    seg_list = [(int(a), int(b)) for a, b in segments.tolist()]

    def run() -> dict:
        cdt = Constrained_Delaunay_triangulation_2()
        cdt.insert(cgal_points)  # range insert: spatial sort + hinted insertion
        # Constraints by vertex handle. The binding's insert_constraint(p, q)
        # / insert_constraint_range locate both endpoints from scratch
        # (a walk of O(sqrt n) per endpoint: ~5x slower on terrain_1e6), so
        # look up each endpoint's existing vertex with a face hint taken from
        # the previous endpoint instead.
        handles: dict[int, Any] = {}
        last = None
        for a, b in seg_list:
            va = handles.get(a)
            if va is None:
                pa = cgal_points[a]
                va = cdt.insert(pa) if last is None else cdt.insert(pa, cdt.incident_faces(last).next())
                handles[a] = va
            vb = handles.get(b)
            if vb is None:
                vb = cdt.insert(cgal_points[b], cdt.incident_faces(va).next())
                handles[b] = vb
            cdt.insert_constraint(va, vb)
            last = vb
        return {"n_triangles": int(cdt.number_of_faces()), "n_vertices": int(cdt.number_of_vertices())}

    return run, {"tool_version": _dist_version("cgal")}


def _dist_version(dist: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(dist)
    except Exception:
        return None


PREPARE = {
    "breakline": prepare_breakline,
    "breakline-incremental": lambda points, segments: prepare_breakline(points, segments, engine="incremental"),
    "breakline-chew": lambda points, segments: prepare_breakline(points, segments, engine="chew"),
    "triangle": prepare_triangle,
    "cgal": prepare_cgal,
}


def measure(tool: str, input_name: str) -> dict:
    inp = bench_inputs.load(input_name)
    result: dict[str, Any] = {
        "tool": tool,
        "input": input_name,
        "n_points": inp.n_points,
        "n_segments": inp.n_segments,
        "python": platform.python_version(),
    }
    run, info = PREPARE[tool](inp.points, inp.segments)
    result.update(info)
    gc.collect()
    result["quiet_wait_s"] = wait_until_quiet()
    rss_before = _vm_status("VmRSS")
    t0 = time.perf_counter()
    out = run()
    seconds = time.perf_counter() - t0
    ru_maxrss = _maxrss_kib()
    hwm = _vm_status("VmHWM")
    peak = hwm if hwm is not None else ru_maxrss
    result.update(out)
    result.update(
        {
            "seconds": seconds,
            "rss_before_kib": rss_before,
            "peak_rss_kib": peak,
            "delta_rss_kib": (peak - rss_before) if rss_before is not None else None,
            "ru_maxrss_kib": ru_maxrss,
        }
    )
    return result


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] not in TOOLS or argv[1] not in bench_inputs.INPUTS:
        print(
            f"usage: python -m bench.run_one {{{','.join(TOOLS)}}} {{{','.join(bench_inputs.INPUTS)}}}", file=sys.stderr
        )
        return 64
    tool, name = argv
    try:
        res = measure(tool, name)
    except ToolUnavailable as exc:
        print(json.dumps({"tool": tool, "input": name, "error": str(exc), "unavailable": True}))
        return 2
    except Exception as exc:
        traceback.print_exc()
        print(json.dumps({"tool": tool, "input": name, "error": f"{type(exc).__name__}: {exc}"}))
        return 1
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
