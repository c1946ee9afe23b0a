"""Products over HTTP: what a DEM costs a GIS client, cold and warm, against the real server.

Starts the real server (:func:`bench.load_test.start_server`: ``breakline
serve`` on 127.0.0.1, a temporary data dir), uploads the demo ``jacksboro``
survey (``data/demo/jacksboro.csv``, EPSG:32616, ``max_edge_length=2000``,
multipart) and asks for its DEM at ``--resolution`` metres
(``/v1/surfaces/{id}/dem?resolution=10``: a 3066 x 3254 float32 COG). It times:

``range16``
    a GET of bytes 0-15, one ``httpx`` request.
``full``
    a GET of the whole file.
``window``
    a 256 x 256 window from the middle of the raster, read by rasterio
    through ``/vsicurl/`` (``GDAL_DISABLE_READDIR_ON_OPEN=EMPTY_DIR``) in a
    fresh Python process (so GDAL's own cache is empty); the time of the
    open and the read, without the process's start and imports.

each once against a product nobody asked for yet (``cold``: a new
surface, same survey) and again once it was asked for (``warm``), and
reads from ``/metrics`` how many products the server built
(``breakline_product_builds_total``; a server without it builds on every
``/dem`` GET: their count is used) and how many response bytes the
``/dem`` route sent (``breakline_http_response_bytes_total``, when the
server counts them). Then ``--clients`` threads (one keep-alive
``httpx.Client`` each) GET random 16 KiB ranges of the warm DEM for
``--seconds``: requests per second.

``--compare DIR`` runs a second server whose ``breakline_api`` is
imported from ``DIR`` (``PYTHONPATH``; e.g. ``git archive`` of an older
commit's ``api/``) in the same run, alternating with this one
``--rounds`` times; the table gives the medians and the ratios.

Usage::

    python -m bench.products_http [--resolution 10] [--clients 16] [--seconds 10] [--compare DIR --rounds 2]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from bench.load_test import start_server, stop_server  # noqa: E402

JACKSBORO = REPO / "data" / "demo" / "jacksboro.csv"
DEM_ROUTE = "/v1/surfaces/{surface_id}/dem"

#: run by a fresh interpreter: open the DEM through /vsicurl/, read the middle 256 x 256 window
WINDOW_SCRIPT = """
import json, sys, time
import rasterio
from rasterio.windows import Window
url = sys.argv[1]
t0 = time.perf_counter()
with rasterio.Env(GDAL_DISABLE_READDIR_ON_OPEN="EMPTY_DIR", GDAL_HTTP_MAX_RETRY="0"):
    with rasterio.open("/vsicurl/" + url) as ds:
        h, w = ds.height, ds.width
        a = ds.read(1, window=Window(w // 2 - 128, h // 2 - 128, 256, 256))
dt = time.perf_counter() - t0
print(json.dumps({"seconds": dt, "shape": list(a.shape), "width": w, "height": h}))
"""


def upload(url: str) -> str:
    """A new surface of the jacksboro survey; its id."""
    with JACKSBORO.open("rb") as f:
        r = httpx.post(
            url + "/v1/surfaces",
            params={"crs": "EPSG:32616", "max_edge_length": 2000},
            files={"points": ("jacksboro.csv", f, "text/csv")},
            timeout=120.0,
        )
    r.raise_for_status()
    return str(r.json()["id"])


def metric_sum(url: str, name: str, **labels: str) -> float:
    """The sum of the samples of ``name`` whose labels include ``labels`` (0 if there are none)."""
    text = httpx.get(url + "/metrics", timeout=30.0).text
    total = 0.0
    for line in text.splitlines():
        m = re.match(rf"^{re.escape(name)}(\{{.*\}})? (\S+)$", line)
        if not m:
            continue
        have = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1) or ""))
        if all(have.get(k) == v for k, v in labels.items()):
            total += float(m.group(2))
    return total


def counters(url: str) -> dict[str, float]:
    """DEM builds (the product counter, else the GET count of the route) and bytes the route sent."""
    builds = metric_sum(url, "breakline_product_builds_total", kind="dem")
    if not builds:
        builds = metric_sum(url, "breakline_http_requests_total", method="GET", route=DEM_ROUTE)
    sent = metric_sum(url, "breakline_http_response_bytes_total", route=DEM_ROUTE)
    return {"builds": builds, "bytes": sent}


def timed_get(client: httpx.Client, url: str, headers: dict[str, str] | None = None) -> tuple[float, int, int]:
    t0 = time.perf_counter()
    r = client.get(url, headers=headers or {})
    dt = time.perf_counter() - t0
    r.raise_for_status()
    return dt, r.status_code, len(r.content)


def window_read(dem_url: str) -> dict[str, Any]:
    out = subprocess.run(
        [sys.executable, "-c", WINDOW_SCRIPT, dem_url], capture_output=True, text=True, timeout=600, check=True
    )
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def measure(url: str, dem_url: str, what: str, warm: bool) -> dict[str, Any]:
    """One measurement ``what`` of ``dem_url``; the builds and bytes it cost the server."""
    before = counters(url)
    with httpx.Client(timeout=600.0) as c:
        if what == "range16":
            dt, status, n = timed_get(c, dem_url, {"Range": "bytes=0-15"})
            row: dict[str, Any] = {"seconds": dt, "status": status, "body_bytes": n}
        elif what == "full":
            dt, status, n = timed_get(c, dem_url)
            row = {"seconds": dt, "status": status, "body_bytes": n}
        else:
            row = window_read(dem_url)
    after = counters(url)
    row.update(what=what, warm=warm, builds=after["builds"] - before["builds"], sent=after["bytes"] - before["bytes"])
    return row


def ranges_per_second(dem_url: str, size: int, clients: int, seconds: float) -> dict[str, Any]:
    """``clients`` threads GET random 16 KiB ranges of ``dem_url`` for ``seconds``."""
    counts = [0] * clients
    errors = [0] * clients
    stop = time.perf_counter() + seconds

    def worker(k: int) -> None:
        rng = random.Random(k)
        with httpx.Client(timeout=60.0) as c:
            while time.perf_counter() < stop:
                start = rng.randrange(0, max(1, size - 16384))
                try:
                    r = c.get(dem_url, headers={"Range": f"bytes={start}-{start + 16383}"})
                except httpx.HTTPError:  # a timeout (a server rebuilding on every request)
                    errors[k] += 1
                    continue
                if r.status_code == 206 and len(r.content) == min(16384, size - start):
                    counts[k] += 1
                else:
                    errors[k] += 1

    t0 = time.perf_counter()
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - t0
    return {
        "clients": clients,
        "seconds": elapsed,
        "requests": sum(counts),
        "errors": sum(errors),
        "rps": sum(counts) / elapsed,
    }


def run(url: str, resolution: float, clients: int, seconds: float) -> dict[str, Any]:
    rows = []
    for what in ("range16", "full", "window"):
        dem_url = f"{url}/v1/surfaces/{upload(url)}/dem?resolution={resolution:g}"
        rows.append(measure(url, dem_url, what, warm=False))
        rows.append(measure(url, dem_url, what, warm=True))
    size = httpx.head(dem_url, timeout=600.0)
    length = int(size.headers["content-length"]) if size.status_code == 200 else len(httpx.get(dem_url).content)
    load = ranges_per_second(dem_url, length, clients, seconds)
    return {"resolution": resolution, "dem_bytes": length, "rows": rows, "ranges": load}


def serve_and_run(api_path: str | None, args: argparse.Namespace) -> dict[str, Any]:
    """:func:`run` against a fresh server; ``api_path``: the ``breakline_api`` it imports comes from there."""
    saved = os.environ.get("PYTHONPATH")
    if api_path is not None:  # start_server passes the environment on to the server process
        os.environ["PYTHONPATH"] = api_path
    try:
        with tempfile.TemporaryDirectory(prefix="breakline-products-") as tmp:
            proc, url, log = start_server(Path(tmp) / "data", Path(tmp) / "server.log")
            try:
                return run(url, args.resolution, args.clients, args.seconds)
            finally:
                stop_server(proc)
                log.close()
    finally:
        if saved is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = saved


def _median(values: list[float]) -> float:
    return float(statistics.median(values))


def summarize(results: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """Per version: the median over the rounds of each row's time, and its builds and bytes (the same each round)."""
    out: dict[str, Any] = {}
    for label, rounds in results.items():
        rows = []
        for k, row in enumerate(rounds[0]["rows"]):
            rows.append({**row, "seconds": _median([r["rows"][k]["seconds"] for r in rounds])})
        rps = _median([r["ranges"]["rps"] for r in rounds])
        errors = sum(r["ranges"]["errors"] for r in rounds)
        out[label] = {"dem_bytes": rounds[0]["dem_bytes"], "rows": rows, "rps": rps, "errors": errors}
        out[label]["rounds"] = len(rounds)
    return out


def render(summary: dict[str, Any], clients: int) -> str:
    labels = list(summary)
    head = " | ".join(f"{lab}: time (s) | builds | bytes sent" for lab in labels)
    ratio = " | before / after" if len(labels) == 2 else ""
    lines = [
        f"| request | product | {head}{ratio} |",
        "| --- | --- |" + " ---: | ---: | ---: |" * len(labels) + (" ---: |" if ratio else ""),
    ]
    first = summary[labels[0]]["rows"]
    for k, row in enumerate(first):
        cells = []
        for lab in labels:
            r = summary[lab]["rows"][k]
            sent = f"{int(r['sent']):,}" if r["sent"] else "not counted"
            cells.append(f"{r['seconds']:.3f} | {int(r['builds'])} | {sent}")
        tail = ""
        if ratio:
            tail = f" | {row['seconds'] / summary[labels[1]]['rows'][k]['seconds']:.0f}x"
        lines.append(f"| {row['what']} | {'warm' if row['warm'] else 'cold'} | {' | '.join(cells)}{tail} |")
    rps = [f"{lab}: {summary[lab]['rps']:.1f}" for lab in labels]
    errors = [f"{lab}: {summary[lab]['errors']}" for lab in labels]
    lines += [
        "",
        f"Random 16 KiB ranges of the warm DEM, {clients} clients, requests/s: {', '.join(rps)} "
        f"(failed requests: {', '.join(errors)}).",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--resolution", type=float, default=10.0, help="DEM pixel size in metres")
    ap.add_argument("--clients", type=int, default=16, help="threads requesting cached ranges")
    ap.add_argument("--seconds", type=float, default=10.0, help="duration of the ranges load")
    ap.add_argument(
        "--compare",
        metavar="DIR",
        help="also run a server importing breakline_api from DIR (e.g. an older version's api/), alternating",
    )
    ap.add_argument("--rounds", type=int, default=1, help="runs of each server (medians are reported)")
    ap.add_argument("--json", type=Path, help="write the results here too")
    args = ap.parse_args(argv)
    servers: dict[str, str | None] = {"before": args.compare, "after": None} if args.compare else {"this": None}
    results: dict[str, list[dict[str, Any]]] = {label: [] for label in servers}
    for _ in range(args.rounds):
        for label, api_path in servers.items():
            results[label].append(serve_and_run(api_path, args))
    summary = summarize(results)
    print(render(summary, args.clients))
    if args.json:
        args.json.write_text(json.dumps({"summary": summary, "runs": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
