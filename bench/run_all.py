"""Run every benchmark and write BENCHMARKS.md (and bench/results.json).

    python -m bench.run_all [--tools breakline triangle cgal] [--inputs NAME ...]
                            [--reps 3] [--timeout 900] [--out BENCHMARKS.md]

Run from the repository root. Each measurement is its own fresh process
(``python -m bench.run_one TOOL INPUT``); a (tool, input) cell reports the
median over ``--reps`` processes. A tool that cannot be imported is shown as
"n/a".
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

from bench import inputs as bench_inputs
from bench import sections
from bench.run_one import TOOLS

REPO = Path(__file__).resolve().parent.parent

# Short runs are repeated more: a 0.1 s run that meets one of this VM's
# stalls (10-80 ms, up to 0.5 s at times; see the load test section) is off
# by up to 80% or more, and with 7 runs the median still moved by a third
# between sessions at m = 16,000.
SHORT_RUN_S = 0.5
SHORT_REPS = 15


def _short(runs: list[dict[str, Any]]) -> bool:
    return bool(runs) and runs[0].get("seconds", float("inf")) < SHORT_RUN_S


TOOL_LABELS = {
    "breakline": 'breakline (default, `engine="auto"`)',
    "breakline-incremental": 'breakline `engine="incremental"`',
    "breakline-chew": 'breakline `engine="chew"`',
    "triangle": "Triangle (`pcQ`)",
    "cgal": "CGAL CDT_2",
}


# ---------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------


def run_process(python: str, tool: str, name: str, timeout: float) -> dict[str, Any]:
    cmd = [python, "-m", "bench.run_one", tool, name]
    try:
        proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"tool": tool, "input": name, "error": f"timeout after {timeout:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip().startswith("{")]
    if lines:
        try:
            res = json.loads(lines[-1])
        except json.JSONDecodeError:
            res = {"error": "unparseable output"}
    else:
        res = {"error": f"exit status {proc.returncode}, no result"}
    res.setdefault("tool", tool)
    res.setdefault("input", name)
    if proc.returncode != 0 and "error" not in res:
        res["error"] = f"exit status {proc.returncode}"
    if "error" in res and proc.stderr.strip():
        res["stderr_tail"] = proc.stderr.strip().splitlines()[-5:]
    return res


def summarize(runs: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in runs if "error" not in r]
    if not ok:
        first = runs[0] if runs else {}
        return {
            "status": "n/a" if first.get("unavailable") else "error",
            "error": first.get("error", "no runs"),
            "runs": runs,
        }
    secs = [r["seconds"] for r in ok]
    return {
        "status": "ok" if len(ok) == len(runs) else "partial",
        "seconds_median": statistics.median(secs),
        "seconds_min": min(secs),
        "seconds_max": max(secs),
        "peak_rss_kib": statistics.median(r["peak_rss_kib"] for r in ok),
        "delta_rss_kib": statistics.median(r["delta_rss_kib"] for r in ok if r.get("delta_rss_kib") is not None)
        if any(r.get("delta_rss_kib") is not None for r in ok)
        else None,
        "n_triangles": ok[0].get("n_triangles"),
        "n_vertices": ok[0].get("n_vertices"),
        "tool_version": ok[0].get("tool_version"),
        "n_runs": len(ok),
        "runs": runs,
    }


# ---------------------------------------------------------------------------
# Machine info
# ---------------------------------------------------------------------------


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _mem_total() -> str:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return f"{int(line.split()[1]) / 1024 / 1024:.1f} GiB"
    except OSError:
        pass
    return "unknown"


def _dist_version(dist: str) -> str:
    try:
        from importlib.metadata import version

        return version(dist)
    except Exception:
        return "not installed"


def _git_rev() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True, timeout=10
        )
        rev = out.stdout.strip()
        if out.returncode != 0 or not rev:
            return "no commit"
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=REPO, capture_output=True, text=True, timeout=10)
        return rev + (" (dirty)" if dirty.stdout.strip() else "")
    except Exception:
        return "unknown"


def _loadavg() -> str:
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "unknown"


def machine_info(python: str) -> dict[str, str]:
    try:
        nproc = str(len(os.sched_getaffinity(0)))
    except AttributeError:
        nproc = str(os.cpu_count())
    pyver = subprocess.run(
        [python, "-c", "import platform; print(platform.python_version())"], capture_output=True, text=True
    ).stdout.strip()
    vers = subprocess.run(
        [
            python,
            "-c",
            "from importlib.metadata import version\n"
            "for d in ('breakline', 'triangle', 'cgal', 'numpy'):\n"
            "    try: print(d, version(d))\n"
            "    except Exception: print(d, 'not installed')",
        ],
        capture_output=True,
        text=True,
    ).stdout.split("\n")
    packages = ", ".join(v.strip() for v in vers if v.strip())
    return {
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": _cpu_model(),
        "nproc": nproc,
        "memory": _mem_total(),
        "os": f"{platform.system()} {platform.release()}",
        "python": pyver or platform.python_version(),
        "packages": packages,
        "git": _git_rev(),
    }


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------


def _mib(kib: float | None) -> str:
    return "—" if kib is None else f"{kib / 1024:.0f}"


def _fmt_s(s: float) -> str:
    if s >= 10:
        return f"{s:.1f}"
    if s >= 1:
        return f"{s:.2f}"
    return f"{s:.3f}"


def _growth(results: dict, tool: str, small: str, large: str, factor: float) -> str | None:
    a = results.get(small, {}).get(tool, {})
    b = results.get(large, {}).get(tool, {})
    if "seconds_median" not in a or "seconds_median" not in b or a["seconds_median"] <= 0:
        return None
    r = b["seconds_median"] / a["seconds_median"]
    k = math.log(r) / math.log(factor)
    return f"{TOOL_LABELS.get(tool, tool)}: ×{r:.1f} (≈ n^{k:.2f})"


def render(results: dict, info: dict, tools: list[str], names: list[str], reps: int) -> str:
    out: list[str] = []
    out.append("# Benchmarks\n")
    out.append(
        "Generated by `make bench` (`python -m bench.run_all`). Every number is the median of "
        f"{reps} runs, each in a fresh Python process (`python -m bench.run_one TOOL INPUT`); "
        "a measurement whose first run took over a minute is run once, and one whose first run took under "
        f"{SHORT_RUN_S:g} s is run {SHORT_REPS} times, since this VM stalls every process for 10-80 ms about "
        "twice a second (the `runs` column). A tool's runs go round-robin over the inputs, one run of each "
        "per round, so that a slow stretch of the VM is shared by all sizes of a series.\n"
    )
    out.append("## Machine\n")
    out.append("| | |\n| --- | --- |")
    for key in ("date", "cpu", "nproc", "memory", "load at start", "os", "python", "packages", "git"):
        if key in info:
            out.append(f"| {key} | {info[key]} |")
    out.append("")
    out.append("## What is measured\n")
    out.append(
        "- **time**: wall time of the triangulation call only; loading the input, importing the tool "
        "and tool-specific preparation are outside the timed region, which starts once no other thread "
        "of the process has used the CPU for 50 ms (numpy's OpenBLAS threads busy-wait for ~0.15 s after "
        "import; one took 10-30 ms of CPU from the 60 ms of a two-threaded run on these two cores). The "
        "wait is busy, not a sleep: a vCPU of this VM that slept runs the next ~0.1 s slowly. Runs before "
        "commit 90467af did not wait; runs of 90467af slept.\n"
        "- **breakline**: `breakline.triangulate(points, segments)` on the numpy arrays (the default "
        'engine, `"auto"`); **breakline `engine="incremental"`** and **`engine="chew"`**: the same '
        "call with the incremental engine and with Chew's divide and conquer.\n"
        "- **Triangle**: `triangle.triangulate({'vertices', 'segments'}, 'pcQ')` (CDT of the convex hull; "
        "`cQ` when there are no segments); duplicate points merged beforehand.\n"
        "- **CGAL**: `Constrained_Delaunay_triangulation_2` from the `cgal` SWIG bindings: range `insert` "
        "of a prebuilt list of `Point_2` (spatially sorted by CGAL), then one `insert_constraint` per "
        "segment by vertex handle (handles found with a face hint; the bindings' "
        "`insert_constraint_range` re-locates every endpoint from scratch and is ~5× slower on terrain). "
        "This loop runs in Python, so CGAL pays ~10 µs of interpreter overhead per segment.\n"
        "- **peak RSS**: peak resident set size of the measuring process (`VmHWM`; `getrusage` `ru_maxrss` is in "
        "`bench/results.json` too, but on Linux it can inherit the parent's high-water mark across fork+exec); **Δ RSS**: peak minus the "
        "RSS just before the timed region (input arrays, imports and prepared objects), i.e. the memory "
        "the triangulation itself needed.\n"
        "- **× fastest**: median time divided by the fastest tool's median time on that input.\n"
    )
    for name in names:
        _, desc = bench_inputs.INPUTS[name]
        row0 = next(
            (r for r in results[name].values() if "runs" in r and r["runs"] and "n_points" in r["runs"][0]), None
        )
        sizes = ""
        if row0:
            sizes = f" — {row0['runs'][0]['n_points']:,} points, {row0['runs'][0]['n_segments']:,} segments"
        out.append(f"## `{name}`\n")
        out.append(f"{desc}{sizes}.\n")
        out.append("| tool | time (s) | min–max (s) | runs | × fastest | peak RSS (MiB) | Δ RSS (MiB) | triangles |")
        out.append("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        times = [r["seconds_median"] for r in results[name].values() if "seconds_median" in r]
        fastest = min(times) if times else None
        for tool in tools:
            r = results[name].get(tool, {})
            label = TOOL_LABELS.get(tool, tool)
            if "seconds_median" not in r:
                status = r.get("status", "n/a")
                note = "n/a" if status == "n/a" else f"error: {r.get('error', '?')}"
                out.append(f"| {label} | {note} | | | | | | |")
                continue
            ratio = r["seconds_median"] / fastest if fastest else float("nan")
            tri = f"{r['n_triangles']:,}" if r.get("n_triangles") is not None else "—"
            out.append(
                f"| {label} | {_fmt_s(r['seconds_median'])} | {_fmt_s(r['seconds_min'])}–{_fmt_s(r['seconds_max'])} "
                f"| {r['n_runs']} | {ratio:.2f} | {_mib(r['peak_rss_kib'])} | {_mib(r['delta_rss_kib'])} | {tri} |"
            )
        out.append("")
    growth = [g for t in tools if (g := _growth(results, t, "uniform_1e5", "uniform_1e6", 10.0))]
    if growth:
        out.append("## Scaling\n")
        out.append("Time from `uniform_1e5` to `uniform_1e6` (10× the points): " + "; ".join(growth) + ".\n")
    out.extend(_adversarial_series(results, tools))
    return "\n".join(out).rstrip() + "\n"


def _adversarial_series(results: dict, tools: list[str]) -> list[str]:
    """Issue 3's table: time per doubling of m on the nested-constraint input."""
    ms = [m for m in (1000, 2000, 4000, 8000, 16000) if f"adversarial_{m}" in results]
    if len(ms) < 2:
        return []
    out = [
        "## Adversarial series: time per doubling\n",
        "m nested segments, 2m points (`bench/inputs.py: adversarial_nested`); every Delaunay edge between "
        "the two rows crosses the whole stack. Seconds, and in brackets the ratio to the previous m: first "
        "the median of the runs, then the fastest run (least touched by the VM's stalls).\n",
    ]
    for stat, title in (("seconds_median", "median"), ("seconds_min", "fastest run")):
        out += [
            f"**{title}**\n",
            "| tool | " + " | ".join(f"m = {m:,}" for m in ms) + " |",
            "| --- |" + " ---: |" * len(ms),
        ]
        for tool in tools:
            cells, prev = [], None
            for m in ms:
                t = results[f"adversarial_{m}"].get(tool, {}).get(stat)
                if t is None:
                    cells.append("n/a")
                    prev = None
                    continue
                cells.append(_fmt_s(t) + (f" (×{t / prev:.2f})" if prev else ""))
                prev = t
            out.append(f"| {TOOL_LABELS.get(tool, tool)} | " + " | ".join(cells) + " |")
        out.append("")
    last = f"adversarial_{ms[-1]}"
    chew = results[last].get("breakline-chew", {}).get("seconds_median")
    peers = {t: results[last].get(t, {}).get("seconds_median") for t in ("breakline-incremental", "triangle", "cgal")}
    said = [f"{TOOL_LABELS[t]} {v / chew:.0f}×" for t, v in peers.items() if chew and v]
    if said:
        out.append(f'At m = {ms[-1]:,} (medians), `engine="chew"` is faster than: ' + "; ".join(said) + ".\n")
    return out


def _write_keeping_terrain(out_path: Path, md: str) -> None:
    """Write md to out_path, keeping the sections the other bench scripts wrote there (terrain_eval,
    load_test, products_http, whole_path)."""
    if out_path.exists():
        old = out_path.read_text()
        for tag in ("terrain-eval", "load-test", "products-http", "whole-path"):
            begin, end = sections.markers(tag)
            if begin in old and end in old:
                md += "\n" + begin + old.split(begin, 1)[1].split(end, 1)[0] + end + "\n"
    out_path.write_text(md)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tools", nargs="+", default=list(TOOLS), choices=TOOLS)
    ap.add_argument("--inputs", nargs="+", default=bench_inputs.DEFAULT_INPUTS, choices=list(bench_inputs.INPUTS))
    ap.add_argument("--reps", type=int, default=3, help="processes per (tool, input); the median is reported")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per process")
    ap.add_argument(
        "--single-above", type=float, default=60.0, help="do not repeat a measurement whose first run took longer"
    )
    ap.add_argument("--python", default=sys.executable, help="interpreter for the measurement processes")
    ap.add_argument("--out", default=str(REPO / "BENCHMARKS.md"))
    ap.add_argument("--json", default=str(REPO / "bench" / "results.json"))
    ap.add_argument("--from-json", metavar="RESULTS", help="only re-render --out from a saved results.json")
    args = ap.parse_args(argv)

    if args.from_json:
        saved = json.loads(Path(args.from_json).read_text())
        res = saved["results"]
        names = [n for n in res if n in bench_inputs.INPUTS]
        tools = [t for t in TOOLS if any(t in res[n] for n in names)]
        _write_keeping_terrain(Path(args.out), render(res, saved["machine"], tools, names, saved["reps"]))
        print(f"wrote {args.out}")
        return 0

    # Generate + cache every input up front, in a child process so that this
    # (parent) process stays small.
    subprocess.run([args.python, "-m", "bench.inputs", *args.inputs], cwd=REPO, check=True)

    load_at_start = _loadavg()
    results: dict[str, dict[str, Any]] = {name: {} for name in args.inputs}
    for tool in args.tools:
        # Round-robin over the inputs, one run of each per round: a stretch of
        # the VM's stalls is then shared by every size of a series instead of
        # landing on one size's block of runs (it did: 10 of the 15 runs at
        # m = 8,000 came out 25-100% slow in one run of this benchmark, and
        # the time per doubling with them).
        runs: dict[str, list[dict[str, Any]]] = {name: [] for name in args.inputs}
        open_inputs = list(args.inputs)
        while open_inputs:
            for name in list(open_inputs):
                rs = runs[name]
                wanted = max(args.reps, SHORT_REPS) if args.reps > 1 and _short(rs) else args.reps
                if len(rs) >= wanted:
                    open_inputs.remove(name)
                    continue
                res = run_process(args.python, tool, name, args.timeout)
                rs.append(res)
                if res.get("unavailable"):
                    open_inputs = []  # the tool is missing: nothing else to run with it
                    break
                if "error" in res:
                    print(f"  {tool:10s} {name:18s} run {len(rs)}: ERROR {res['error']}", flush=True)
                    open_inputs.remove(name)
                    continue
                print(
                    f"  {tool:10s} {name:18s} run {len(rs)}: {res['seconds']:.3f} s, "
                    f"peak {res['peak_rss_kib'] / 1024:.0f} MiB",
                    flush=True,
                )
                if res["seconds"] > args.single_above:
                    open_inputs.remove(name)  # too slow to repeat: report the single run
        for name in args.inputs:
            summary = summarize(runs[name])
            if summary["status"] == "n/a":
                print(f"  {tool:10s} {name:18s} n/a: {summary['error']}", flush=True)
            results[name][tool] = summary

    info = machine_info(args.python)
    info["load at start"] = f"{load_at_start} (1/5/15-min load average; > 0.5 means other work shared the CPUs)"
    md = render(results, info, args.tools, args.inputs, args.reps)
    _write_keeping_terrain(Path(args.out), md)
    Path(args.json).write_text(json.dumps({"machine": info, "reps": args.reps, "results": results}, indent=1) + "\n")
    print(f"wrote {args.out} and {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
