"""Bounded loopback load test of the Breakline HTTP service.

Starts the real server (``python -m breakline_api.cli serve``) on 127.0.0.1
with a temporary data dir, creates a 1,000,000-vertex surface over HTTP
(``uniform_1e6`` scaled to a 10 km square in EPSG:32633, smooth z, one
MultiPoint survey feature), then for each concurrency level (default 1, 4
and 16 client threads, one ``httpx.Client`` each) sends
``POST /v1/surfaces/{id}/elevations`` requests of 1000 random points for a
fixed duration after a warm-up, and records latency p50/p99 and throughput.

Every level is bounded in time (``--duration``) and in count
(``--max-requests``); only loopback traffic. Results go to
``bench/load_results.json`` and into ``BENCHMARKS.md`` between
``<!-- load-test:begin -->`` and ``<!-- load-test:end -->`` (replaced if
present, else appended; other sections are kept).

Usage::

    python -m bench.load_test [--levels 1 4 16] [--duration 10] [--warmup 2]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import orjson

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from bench import inputs as bench_inputs  # noqa: E402
from bench import sections  # noqa: E402
from bench.freeze_probe import FreezeProbe, overlapping  # noqa: E402

TAG = "load-test"
BEGIN, END = sections.markers(TAG)
CRS = "EPSG:32633"
X0, Y0, SIDE = 500_000.0, 5_000_000.0, 10_000.0
TARGET_P99_MS = 50.0
CLIENT_TEXT = {
    "raw": "the clients are keep-alive connections driven by one asyncio loop in a separate process "
    "(`--client raw`: pre-encoded requests, responses read by Content-Length, each response parsed and "
    "its length checked), each with one request in flight.",
    "httpx": "the clients are threads in one separate process, one `httpx.Client` (keep-alive) each "
    "(`--client httpx`).",
}


def smooth_z(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A smooth terrain (metres) over the 10 km square."""
    u, v = (x - X0) / SIDE, (y - Y0) / SIDE
    return 400.0 + 80.0 * np.sin(2 * np.pi * u) * np.cos(2 * np.pi * v) + 50.0 * u + 20.0 * v * v


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(
    data_dir: Path, log_path: Path, timeout: float = 60.0, workers: int = 1
) -> tuple[subprocess.Popen[bytes], str, Any]:
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("BREAKLINE_") or k == "BREAKLINE_EVAL_THREADS"}
    env.update(
        {
            "BREAKLINE_MAX_BODY_BYTES": str(512 * 1024 * 1024),
            "BREAKLINE_MAX_SURFACE_POINTS": "5000000",
            "BREAKLINE_SYNC_BUILD_MAX_POINTS": "5000000",
            "BREAKLINE_CACHE_BYTES": str(2 * 1024 * 1024 * 1024),
        }
    )
    cmd = [sys.executable, "-m", "breakline_api.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
    cmd += ["--data-dir", str(data_dir), "--log-level", "warning", "--no-access-log", "--workers", str(workers)]
    log = open(log_path, "ab")  # noqa: SIM115 - closed by the caller
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout
    while True:
        if proc.poll() is not None:
            raise RuntimeError(f"server exited with {proc.returncode}: {log_path.read_text()[-3000:]}")
        try:
            if httpx.get(url + "/healthz", timeout=2.0).status_code == 200:
                return proc, url, log
        except httpx.TransportError:
            pass
        if time.monotonic() > deadline:
            proc.terminate()
            raise RuntimeError(f"server not ready after {timeout} s: {log_path.read_text()[-3000:]}")
        time.sleep(0.1)


def stop_server(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)


def survey_body(n_name: str) -> tuple[bytes, int]:
    pts = bench_inputs.load(n_name).points
    x = X0 + pts[:, 0] * SIDE
    y = Y0 + pts[:, 1] * SIDE
    xyz = np.column_stack([x, y, smooth_z(x, y)])
    # fast, compact JSON of the coordinates (json.dumps of 1e6 lists is slow)
    coords = ",".join(f"[{a:.3f},{b:.3f},{c:.3f}]" for a, b, c in xyz.tolist())
    head = '{"type":"FeatureCollection","name":"load-test uniform_1e6","features":[{"type":"Feature",'
    head += '"properties":{"role":"survey"},"geometry":{"type":"MultiPoint","coordinates":['
    return (head + coords + "]}}]}").encode(), int(xyz.shape[0])


def create_surface(url: str, body: bytes) -> tuple[str, dict[str, Any], float]:
    t0 = time.perf_counter()
    with httpx.Client(base_url=url, timeout=300.0) as c:
        r = c.post("/v1/surfaces", params={"crs": CRS}, content=body, headers={"Content-Type": "application/json"})
        if r.status_code == 202:  # built as a job: poll it
            job = r.json()
            deadline = time.monotonic() + 300
            while job["status"] not in ("succeeded", "failed", "cancelled"):
                if time.monotonic() > deadline:
                    raise RuntimeError("build job did not finish in 300 s")
                time.sleep(0.5)
                job = c.get(f"/v1/jobs/{job['id']}").json()
            if job["status"] != "succeeded":
                raise RuntimeError(f"build job {job['status']}: {job}")
            r = c.get(f"/v1/jobs/{job['id']}/result")
        r.raise_for_status()
        rec = r.json()
    return rec["id"], rec, time.perf_counter() - t0


def _bodies(n_bodies: int, n_points: int, seed: int) -> list[bytes]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_bodies):
        xy = np.column_stack([X0 + rng.random(n_points) * SIDE, Y0 + rng.random(n_points) * SIDE])
        out.append(json.dumps({"points": np.round(xy, 3).tolist()}).encode())
    return out


def run_level(
    url: str,
    sid: str,
    clients: int,
    duration: float,
    warmup: float,
    max_requests: int,
    bodies: list[bytes],
    n_points: int,
) -> dict[str, Any]:
    """``clients`` threads hammer the elevations endpoint; latencies of the measured window only."""
    path = f"/v1/surfaces/{sid}/elevations"
    headers = {"Content-Type": "application/json"}
    lock = threading.Lock()
    spans: list[tuple[float, float]] = []
    errors: list[str] = []
    count = [0]  # measured requests started (the max_requests bound)
    start_barrier = threading.Barrier(clients + 1)
    t_measure = [0.0]
    t_stop = [0.0]

    def worker(k: int) -> None:
        with httpx.Client(base_url=url, timeout=30.0) as c:
            c.get("/healthz")  # open the connection
            start_barrier.wait()
            i = k
            while True:
                now = time.perf_counter()
                if now >= t_stop[0]:
                    return
                measured = now >= t_measure[0]
                if measured:
                    with lock:
                        if count[0] >= max_requests:
                            return
                        count[0] += 1
                body = bodies[i % len(bodies)]
                i += clients
                t0 = time.perf_counter()
                try:
                    r = c.post(path, content=body, headers=headers)
                    ok = r.status_code == 200 and len(orjson.loads(r.content)["z"]) == n_points
                    err = None if ok else f"HTTP {r.status_code}"
                except Exception as e:
                    err = type(e).__name__
                t1 = time.perf_counter()
                if measured:
                    with lock:
                        if err is None:
                            spans.append((t0, t1))
                        else:
                            errors.append(err)

    threads = [threading.Thread(target=worker, args=(k,), daemon=True) for k in range(clients)]
    for t in threads:
        t.start()
    # set the window before releasing the workers
    t_measure[0] = time.perf_counter() + 1e9
    t_stop[0] = t_measure[0] + 1e9
    now = time.perf_counter()
    t_measure[0] = now + warmup
    t_stop[0] = now + warmup + duration
    with FreezeProbe() as probe:
        start_barrier.wait()
        for t in threads:
            t.join(timeout=warmup + duration + 60)
    # a request in flight at t_stop still counts (its latency is real); wall = until the last finished
    wall = max(time.perf_counter() - t_measure[0], 1e-9)
    return summarize(clients, min(wall, duration + 30), spans, errors, n_points, probe.result)


def _percentiles(lat_ms: np.ndarray) -> dict[str, float]:
    return {
        "latency_ms_p50": round(float(np.percentile(lat_ms, 50)), 2),
        "latency_ms_p90": round(float(np.percentile(lat_ms, 90)), 2),
        "latency_ms_p99": round(float(np.percentile(lat_ms, 99)), 2),
        "latency_ms_max": round(float(lat_ms.max()), 2),
    }


def summarize(
    clients: int,
    wall: float,
    spans: list[tuple[float, float]],
    errors: list[str],
    n_points: int,
    probe: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Latency percentiles (ms) and throughput of one level's measured window.

    ``spans`` are the (start, end) perf_counter times of the successful
    requests; ``probe`` the freeze probe's report for the window. The
    ``unfrozen`` figures leave out the requests a freeze overlapped: what
    the server did while the machine ran (a diagnostic, not the target).
    """
    lat = np.array([b - a for a, b in spans]) * 1000.0
    n_ok = int(lat.size)
    res: dict[str, Any] = {
        "clients": clients,
        "duration_s": round(wall, 3),
        "requests": n_ok,
        "errors": len(errors),
        "error_kinds": sorted(set(errors)),
        "points_per_request": n_points,
    }
    if n_ok:
        res.update(_percentiles(lat))
        res.update(
            {
                "latency_ms_mean": round(float(lat.mean()), 2),
                "requests_per_s": round(n_ok / wall, 1),
                "points_per_s": round(n_ok * n_points / wall, 0),
            }
        )
    if probe is not None:
        # spans are in completion order: the window is from the earliest start to the latest end
        t0 = min((a for a, _ in spans), default=0.0)
        t1 = max((b for _, b in spans), default=0.0)
        freezes = sorted(f for f in probe["freezes"] if f[1] > t0 and f[0] < t1)
        gaps_ms = [(b - a) * 1000.0 for a, b in freezes]
        hit = np.array(overlapping(spans, freezes), dtype=bool)
        res["freezes"] = {
            "realtime_probe": probe["realtime"],
            "threshold_ms": probe["threshold_ms"],
            "count": len(freezes),
            "frozen_ms": round(sum(gaps_ms), 1),
            "worst_ms": round(max(gaps_ms), 1) if gaps_ms else 0.0,
            "requests_overlapped": int(hit.sum()),
        }
        if n_ok and (~hit).any():
            res["unfrozen"] = _percentiles(lat[~hit])
    return res


async def _raw_level(
    url: str,
    sid: str,
    clients: int,
    duration: float,
    warmup: float,
    max_requests: int,
    bodies: list[bytes],
    n_points: int,
) -> dict[str, Any]:
    """``clients`` keep-alive connections from one asyncio loop, each with one request in flight.

    The requests are pre-encoded bytes and responses are read by their
    Content-Length, so the load generator (sharing the server's 2 CPUs) costs
    ~0.1 ms per request instead of httpx's ~1 ms: a closer stand-in for a
    client on another machine (what wrk does). Each response is still parsed
    and its length checked.
    """
    host, port = url.removeprefix("http://").split(":")
    path = f"/v1/surfaces/{sid}/elevations"
    requests = [
        f"POST {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {len(b)}\r\n\r\n".encode()
        + b
        for b in bodies
    ]
    spans: list[tuple[float, float]] = []
    errors: list[str] = []
    t_measure = time.perf_counter() + warmup
    t_stop = t_measure + duration
    started = [0]

    async def one(k: int) -> None:
        reader, writer = await asyncio.open_connection(host, int(port))
        i = k
        try:
            while True:
                now = time.perf_counter()
                if now >= t_stop:
                    return
                measured = now >= t_measure
                if measured:
                    if started[0] >= max_requests:
                        return
                    started[0] += 1
                t0 = time.perf_counter()
                try:
                    writer.write(requests[i % len(requests)])
                    head = await reader.readuntil(b"\r\n\r\n")
                    status = int(head.split(b" ", 2)[1])
                    length = next(
                        int(line.split(b":", 1)[1])
                        for line in head.split(b"\r\n")
                        if line.lower().startswith(b"content-length:")
                    )
                    payload = await reader.readexactly(length)
                    ok = status == 200 and len(orjson.loads(payload)["z"]) == n_points
                    err = None if ok else f"HTTP {status}"
                except Exception as e:
                    err = type(e).__name__
                t1 = time.perf_counter()
                i += clients
                if measured:
                    (spans.append((t0, t1)) if err is None else errors.append(err))
                if err is not None and not err.startswith("HTTP"):
                    return  # the connection is broken
        finally:
            writer.close()

    with FreezeProbe() as probe:
        await asyncio.gather(*(one(k) for k in range(clients)))
    wall = max(time.perf_counter() - t_measure, 1e-9)
    return summarize(clients, min(wall, duration + 30), spans, errors, n_points, probe.result)


def run_level_raw(*args: Any) -> dict[str, Any]:
    return asyncio.run(_raw_level(*args))


def _level_rows(levels: list[dict[str, Any]]) -> list[str]:
    rows = [
        "| clients | requests | errors | p50 (ms) | p90 (ms) | p99 (ms) | max (ms) | requests/s | points/s "
        "| machine frozen (ms, times) | requests a freeze overlapped | p99 of the others (ms) |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in levels:
        if not r["requests"]:
            rows.append(f"| {r['clients']} | 0 | {r['errors']} | | | | | | | | | |")
            continue
        f = r.get("freezes")
        frozen = f"{f['frozen_ms']:.0f} ({f['count']})" if f else "n/a"
        hit = f"{f['requests_overlapped']:,} ({100 * f['requests_overlapped'] / r['requests']:.1f}%)" if f else "n/a"
        clean = f"{r['unfrozen']['latency_ms_p99']:.1f}" if "unfrozen" in r else "n/a"
        rows.append(
            f"| {r['clients']} | {r['requests']:,} | {r['errors']} | {r['latency_ms_p50']:.1f} | "
            f"{r['latency_ms_p90']:.1f} | {r['latency_ms_p99']:.1f} | {r['latency_ms_max']:.1f} | "
            f"{r['requests_per_s']:.0f} | {r['points_per_s']:,.0f} | {frozen} | {hit} | {clean} |"
        )
    return rows


def render(results: dict[str, Any]) -> str:
    m = results["machine"]
    s = results["surface"]
    lines = [
        BEGIN,
        "## HTTP service load test\n",
        f"`python -m bench.load_test` — real server (`breakline serve --workers N`) on 127.0.0.1, loopback "
        f"only; {CLIENT_TEXT[results.get('client', 'httpx')]} "
        f"Machine: {m['cpus']} CPUs, {m['platform']}, Python {m['python']}.\n",
        f"Surface: `uniform_1e6` scaled to a 10 km square in {CRS}, smooth z, created by "
        f"`POST /v1/surfaces` ({s['body_mib']:.1f} MiB GeoJSON body) in {s['create_s']:.1f} s; "
        f"{s['vertices']:,} vertices, {s['triangles']:,} triangles.\n",
        f"Each request: `POST /v1/surfaces/{{id}}/elevations` with {results['points_per_request']} random points "
        f"in the square (linear). Per level: {results['warmup_s']:g} s warm-up, then {results['duration_s']:g} s "
        f"measured (at most {results['max_requests']:,} requests).\n",
    ]
    for cfg in results["configs"]:
        w = cfg["server_workers"]
        lines.append(f"### `--workers {w}` ({'one process' if w == 1 else f'{w} server processes'})\n")
        lines += _level_rows(cfg["levels"])
        lines.append("")
        c = cfg["checks"]
        lines.append(
            f"Target p99 < {TARGET_P99_MS:g} ms at {c['p99_clients']} clients: **{'met' if c['p99_met'] else 'NOT met'}** "
            f"(p99 {c['p99_ms']} ms). Throughput 1 → 4 clients: ×{c['speedup_1_to_4']} "
            f"({'grows' if c['grows_1_to_4'] else 'does not grow'}). Server peak RSS "
            f"{cfg['server_peak_rss_mib']} MiB (the parent process).\n"
        )
    load = m.get("load_start")
    if load:
        lines.append(
            f"Load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (1/5/15 min; other work shared the 2 CPUs).\n"
        )
    lines.append(
        "Where a request's time goes (one process, measured in-process and with py-spy): parsing the body "
        "(orjson, then numpy) ~0.22-0.34 ms, location + interpolation of the 1000 random points in C++ "
        "~0.32 ms (the misses of 16 queries are overlapped; it was ~1.1 ms before), HTTP + routing + the hop "
        "to the evaluation pool ~0.45 ms (a 404 on the same route runs at ~2,100 requests/s), serialising "
        "~0.02 ms. Everything but the C++ holds the GIL, so one process tops out near 700-750 requests/s "
        "and 16 clients queue on it; two processes (`--workers 2`) use the second core. Full collections of "
        "Python's cyclic GC paused the server 40-60 ms every few thousand requests (measured with gc "
        "callbacks) until the server froze its start-up objects (`gc.freeze()`). What is left of the tail is "
        "the machine. This VM (a Firecracker microVM) stops running anything at all, for 4 to over 100 ms, "
        "several times a second, and every request in flight then is late. `bench/freeze_probe.py` measures "
        "that during every level: a process at real-time priority (SCHED_FIFO) sleeps 1 ms at a time, and a "
        "wake-up more than 4 ms late means nothing ran (with real-time priority no other process can delay "
        "it). 'machine frozen' is the time lost that way in the measured window; 'p99 of the others' is p99 "
        "over the requests that no freeze overlapped, i.e. what the server does while the machine runs. That "
        "is a diagnostic, not the target (the target is p99 of all requests), and it still carries the "
        "freezes' after-effects: a request that starts just after a freeze waits for the backlog it left.\n"
    )
    lines.append(END)
    return "\n".join(lines) + "\n"


def write_markdown(path: Path, section: str) -> None:
    """Replace this script's section of BENCHMARKS.md (see :mod:`bench.sections`)."""
    sections.write_section(path, section, TAG)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--levels", nargs="+", type=int, default=[1, 4, 16])
    ap.add_argument("--duration", type=float, default=10.0, help="measured seconds per level")
    ap.add_argument("--warmup", type=float, default=2.0, help="unmeasured seconds per level first")
    ap.add_argument("--max-requests", type=int, default=100_000, help="measured requests per level at most")
    ap.add_argument("--points", type=int, default=1000, help="points per elevations request")
    ap.add_argument(
        "--client",
        choices=["raw", "httpx"],
        default="raw",
        help="load generator: raw = asyncio connections with pre-encoded requests; httpx = one thread + httpx.Client per client",
    )
    ap.add_argument(
        "--workers",
        nargs="+",
        type=int,
        default=[2, 1],
        help="server processes (breakline serve --workers), one run each",
    )
    ap.add_argument("--input", default="uniform_1e6", choices=list(bench_inputs.INPUTS))
    ap.add_argument("--out", default=str(REPO / "BENCHMARKS.md"))
    ap.add_argument("--json", default=str(REPO / "bench" / "load_results.json"))
    args = ap.parse_args(argv)

    load_start = [round(v, 2) for v in os.getloadavg()] if hasattr(os, "getloadavg") else None
    body, n_in = survey_body(args.input)
    bodies = _bodies(64, args.points, seed=7)
    configs = []
    for workers in args.workers:
        with tempfile.TemporaryDirectory(prefix="breakline-load-") as tmp:
            data_dir = Path(tmp) / "data"
            proc, url, log = start_server(data_dir, Path(tmp) / "server.log", workers=workers)
            try:
                sid, rec, create_s = create_surface(url, body)
                counts = rec.get("counts", {})
                print(
                    f"--workers {workers}: surface {sid}, {n_in:,} input points, created in {create_s:.1f} s: {counts}",
                    flush=True,
                )
                levels = []
                for k in args.levels:
                    run = run_level_raw if args.client == "raw" else run_level
                    r = run(url, sid, k, args.duration, args.warmup, args.max_requests, bodies, args.points)
                    levels.append(r)
                    print(json.dumps(r), flush=True)
                rss_kib = None
                try:
                    for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines():
                        if line.startswith("VmHWM:"):
                            rss_kib = int(line.split()[1])
                except OSError:
                    pass
            finally:
                stop_server(proc)
                log.close()
        by = {r["clients"]: r for r in levels}
        top = max(args.levels)
        p99 = by[top].get("latency_ms_p99")
        rps1, rps4 = by.get(1, {}).get("requests_per_s"), by.get(4, {}).get("requests_per_s")
        speed = round(rps4 / rps1, 2) if rps1 and rps4 else None
        configs.append(
            {
                "server_workers": workers,
                "create_s": round(create_s, 2),
                "server_peak_rss_mib": round(rss_kib / 1024, 1) if rss_kib else None,
                "levels": levels,
                "checks": {
                    "p99_clients": top,
                    "p99_ms": p99,
                    "p99_target_ms": TARGET_P99_MS,
                    "p99_met": p99 is not None and p99 < TARGET_P99_MS and by[top]["errors"] == 0,
                    "speedup_1_to_4": speed,
                    "grows_1_to_4": speed is not None and speed > 1.1,
                },
            }
        )

    results = {
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "load_start": load_start,
        },
        "surface": {
            "input": args.input,
            "crs": CRS,
            "input_points": n_in,
            "body_mib": round(len(body) / 2**20, 2),
            "create_s": configs[0]["create_s"],
            "vertices": counts.get("vertices"),
            "triangles": counts.get("triangles"),
        },
        "points_per_request": args.points,
        "client": args.client,
        "warmup_s": args.warmup,
        "duration_s": args.duration,
        "max_requests": args.max_requests,
        "configs": configs,
    }
    Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    write_markdown(Path(args.out), render(results))
    print(json.dumps([c["checks"] for c in configs]))
    print(f"wrote {args.json} and {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
