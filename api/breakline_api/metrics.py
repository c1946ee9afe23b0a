"""Prometheus metrics in the text exposition format (0.0.4), written by hand.

Metrics:

``breakline_http_requests_total{method, route, status}``
    counter of finished requests; ``route`` is the route template
    (``/v1/surfaces/{surface_id}``), ``unmatched`` for unknown paths, so
    the label set stays small.
``breakline_http_request_duration_seconds{method, route}``
    histogram of the time to the end of the response.
``breakline_http_response_bytes_total{route}``
    counter of the response body bytes sent, by route template (as above).
``breakline_surface_build_seconds``
    histogram of surface builds (triangulation) time.
``breakline_product_builds_total{kind}``, ``breakline_product_cache_hits_total{kind}``
    counters of products (DEM, contours, mesh, preview) built and served
    from the product cache (:mod:`breakline_api.products_cache`);
    ``breakline_product_evictions_total``: products evicted from it.
``breakline_surfaces``
    gauge: stored surfaces (read from the store at scrape time).
``breakline_surface_cache_bytes``
    gauge: bytes of the surfaces held in the in-memory caches of the
    running server processes.
``breakline_jobs_queued``, ``breakline_jobs_running``
    gauges: background jobs waiting and running (read from the job table).

Several server processes (``breakline serve --workers N``): each counts
in memory (a request costs no I/O) and a background thread of each
(:meth:`Metrics.start`) writes the process's cumulative values, when they
changed, about every second and at shutdown, as one row of the
``metric_samples`` table of the data dir's SQLite database, keyed by the
process (``host:pid:start``). A scrape, whichever process answers it,
first writes that process's row, then renders the sum of all rows: exact
for one process, and never lower than an earlier scrape answered by any
process (every row only grows, and the process that answered that scrape
had written its row first). Counters are cumulative over the data dir's
life: the row of a process that exited keeps counting (a restart is not a
counter reset); rows of exited processes of this host are folded into one
``retired`` row from time to time, which keeps the sums. A process killed
without a shutdown loses at most its last second. Per-process gauges (the
cache bytes) count only for processes not known to have exited; the
others are read from SQLite at scrape time and are global already.
"""

from __future__ import annotations

import json
import logging
import math
import sqlite3
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .db import METRICS, Database

__all__ = ["CONTENT_TYPE", "Histogram", "Metrics", "MetricsMiddleware", "MetricsUnavailable"]

log = logging.getLogger("breakline_api.metrics")

CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"
_BUCKETS = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0)

#: the row holding the sums of the rows of processes that exited
RETIRED = "retired"
_VERSION = 1

_REQUESTS = "breakline_http_requests_total"


def _esc(value: str) -> str:
    return value.replace("\\", "\\\\").replace("\n", "\\n").replace('"', '\\"')


def _labels(names: Sequence[str], values: Sequence[str], extra: str = "") -> str:
    parts = [f'{n}="{_esc(v)}"' for n, v in zip(names, values, strict=True)]
    if extra:
        parts.append(extra)
    return "{" + ",".join(parts) + "}" if parts else ""


def _num(v: float) -> str:
    if math.isinf(v):
        return "+Inf" if v > 0 else "-Inf"
    return repr(float(v)) if not float(v).is_integer() else str(int(v))


class MetricsUnavailable(Exception):
    """The shared metrics could not be read or written (SQLite busy or failing)."""


class Histogram:
    """A labelled histogram with cumulative buckets."""

    def __init__(self, name: str, help_: str, labels: Sequence[str] = (), buckets: Sequence[float] = _BUCKETS):
        self.name, self.help, self.labels = name, help_, tuple(labels)
        self.buckets = tuple(sorted(buckets))
        self._data: dict[tuple[str, ...], list[float]] = {}  # counts per bucket..., +Inf count, sum
        self._lock = threading.Lock()

    def observe(self, value: float, *labels: str) -> None:
        with self._lock:
            d = self._data.setdefault(labels, [0.0] * (len(self.buckets) + 2))
            for i, b in enumerate(self.buckets):
                if value <= b:
                    d[i] += 1
            d[-2] += 1
            d[-1] += value

    def data(self) -> dict[tuple[str, ...], list[float]]:
        """A copy of the series: labels -> [cumulative bucket counts..., count, sum]."""
        with self._lock:
            return {k: list(d) for k, d in self._data.items()}

    def render(self, data: dict[tuple[str, ...], list[float]] | None = None) -> list[str]:
        """Exposition lines of ``data`` (default: this histogram's own)."""
        out = [f"# HELP {self.name} {self.help}", f"# TYPE {self.name} histogram"]
        items = sorted((self.data() if data is None else data).items())
        for key, d in items:
            for b, c in zip(self.buckets, d, strict=False):
                le = 'le="' + _num(b) + '"'
                out.append(f"{self.name}_bucket{_labels(self.labels, key, le)} {_num(c)}")
            inf = 'le="+Inf"'
            out.append(f"{self.name}_bucket{_labels(self.labels, key, inf)} {_num(d[-2])}")
            out.append(f"{self.name}_sum{_labels(self.labels, key)} {_num(d[-1])}")
            out.append(f"{self.name}_count{_labels(self.labels, key)} {_num(d[-2])}")
        return out


class _Totals:
    """Sums of snapshots (the JSON of a ``metric_samples`` row), for one bucket layout per histogram."""

    def __init__(self, layouts: dict[str, tuple[float, ...]]) -> None:
        self.layouts = layouts
        self.requests: dict[tuple[str, ...], int] = {}
        self.counters: dict[tuple[str, ...], float] = {}  # (name, *labels) -> value
        self.hists: dict[str, dict[tuple[str, ...], list[float]]] = {name: {} for name in layouts}
        self.gauges: dict[str, float] = {}

    def compatible(self, snap: Any) -> bool:
        """True if ``snap`` is a snapshot this process can add exactly (same format, same buckets)."""
        if not isinstance(snap, dict) or snap.get("v") != _VERSION:
            return False
        for name, h in snap.get("histograms", {}).items():
            if name in self.layouts and tuple(h.get("buckets", ())) != self.layouts[name]:
                return False
        return True

    def add(self, snap: dict[str, Any], gauges: bool = True) -> None:
        for *key, n in snap.get("requests", ()):
            k = tuple(key)
            self.requests[k] = self.requests.get(k, 0) + int(n)
        for *key, v in snap.get("counters", ()):  # absent in rows written before counters existed
            k = tuple(key)
            self.counters[k] = self.counters.get(k, 0.0) + float(v)
        for name, h in snap.get("histograms", {}).items():
            series = self.hists.get(name)
            if series is None:
                continue  # a histogram this version does not have
            width = len(self.layouts[name]) + 2
            for key, d in h.get("series", ()):
                if len(d) != width:
                    continue
                acc = series.setdefault(tuple(key), [0.0] * width)
                for i, v in enumerate(d):
                    acc[i] += v
        if gauges:
            for name, v in snap.get("gauges", {}).items():
                self.gauges[name] = self.gauges.get(name, 0.0) + float(v)

    def snapshot(self) -> dict[str, Any]:
        return {
            "v": _VERSION,
            "requests": [[*k, n] for k, n in sorted(self.requests.items())],
            "counters": [[*k, v] for k, v in sorted(self.counters.items())],
            "histograms": {
                name: {"buckets": list(self.layouts[name]), "series": [[list(k), d] for k, d in sorted(series.items())]}
                for name, series in self.hists.items()
            },
            "gauges": dict(sorted(self.gauges.items())),
        }


class Metrics:
    """The service's metrics registry (shared by the server processes once :meth:`share` is called)."""

    #: seconds between two writes of this process's row (when its values changed)
    FLUSH_INTERVAL = 1.0
    #: seconds between two foldings of exited processes' rows into the ``retired`` row
    COMPACT_INTERVAL = 60.0

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._requests: dict[tuple[str, str, str], int] = {}
        self.latency = Histogram(
            "breakline_http_request_duration_seconds", "HTTP request latency in seconds.", ("method", "route")
        )
        self.build = Histogram("breakline_surface_build_seconds", "Surface build (triangulation) time in seconds.")
        self.histograms = (self.latency, self.build)
        # labelled counters: name -> (help, label names); values by (name, *labels)
        self.counters: dict[str, tuple[str, tuple[str, ...]]] = {}
        self._counts: dict[tuple[str, ...], float] = {}
        self.counter("breakline_http_response_bytes_total", "Response body bytes sent, by route.", ("route",))
        self.gauges: dict[str, tuple[str, Callable[[], float]]] = {}
        self._per_process: set[str] = set()
        # shared mode (see share())
        self.db: Database | None = None
        self.owner = ""
        self._gone: Callable[[str], bool] = lambda owner: False
        self._flush_lock = threading.Lock()
        self._written: str | None = None  # the data of this process's row as last written
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None

    def request(self, method: str, route: str, status: int, seconds: float) -> None:
        key = (method, route, str(status))
        with self._lock:
            self._requests[key] = self._requests.get(key, 0) + 1
        self.latency.observe(seconds, method, route)

    def counter(self, name: str, help_: str, labels: Sequence[str] = ()) -> None:
        """Declare a counter (rendered from the first :meth:`inc` on)."""
        self.counters[name] = (help_, tuple(labels))

    def inc(self, name: str, *labels: str, n: float = 1.0) -> None:
        """Add ``n`` to the declared counter ``name`` with the values ``labels`` of its label names."""
        key = (name, *labels)
        with self._lock:
            self._counts[key] = self._counts.get(key, 0.0) + n

    def gauge(self, name: str, help_: str, read: Callable[[], float], per_process: bool = False) -> None:
        """A gauge read at scrape time; ``per_process``: a value of this process, summed over the live ones."""
        self.gauges[name] = (help_, read)
        if per_process:
            self._per_process.add(name)
        else:
            self._per_process.discard(name)

    # ------------------------------------------------------------ sharing

    def share(self, db: Database, owner: str, gone: Callable[[str], bool]) -> None:
        """Aggregate over the processes sharing ``db``; ``owner`` names this process.

        ``gone(owner)`` is True for a process known to have exited (its row
        is then folded into the ``retired`` row and its gauges no longer count).
        """
        # short timeout: a scrape rather fails than hangs past the scraper's timeout
        self.db, self.owner, self._gone = db.with_timeout(5.0), owner, gone
        self.db.create(METRICS, wal=False)

    def _layouts(self) -> dict[str, tuple[float, ...]]:
        return {h.name: h.buckets for h in self.histograms}

    def snapshot(self, final: bool = False) -> dict[str, Any]:
        """This process's cumulative values (a row's data); ``final``: without the per-process gauges."""
        with self._lock:
            reqs = sorted(self._requests.items())
            counts = sorted(self._counts.items())
        gauges: dict[str, float] = {}
        if not final:
            for name in sorted(self._per_process):
                try:
                    gauges[name] = float(self.gauges[name][1]())
                except Exception:
                    log.debug("metrics: gauge %s failed", name, exc_info=True)
        return {
            "v": _VERSION,
            "requests": [[*k, n] for k, n in reqs],
            "counters": [[*k, v] for k, v in counts],
            "histograms": {
                h.name: {"buckets": list(h.buckets), "series": [[list(k), d] for k, d in sorted(h.data().items())]}
                for h in self.histograms
            },
            "gauges": gauges,
        }

    def flush(self, final: bool = False) -> bool:
        """Write this process's row if its values changed; True if written. Raises ``sqlite3.Error``.

        Under a lock, snapshot and write in one step: a row never goes back
        to older values (two flushes cannot write in the other order).
        """
        if self.db is None:
            return False
        with self._flush_lock:
            data = json.dumps(self.snapshot(final), separators=(",", ":"))
            if data == self._written:
                return False
            with self.db.transaction() as db:
                db.execute(
                    "INSERT INTO metric_samples (owner, updated, data) VALUES (?, ?, ?) "
                    "ON CONFLICT (owner) DO UPDATE SET updated = excluded.updated, data = excluded.data",
                    (self.owner, time.time(), data),
                )
            self._written = data
            return True

    def compact(self) -> int:
        """Fold the rows of exited processes into the ``retired`` row (one transaction); their number."""
        if self.db is None:
            return 0
        with self.db.write() as db:  # nothing is written before a return: committing it is rolling back
            rows = db.execute("SELECT owner, data FROM metric_samples").fetchall()
            dead = [(o, d) for o, d in rows if o not in (RETIRED, self.owner) and self._gone(o)]
            if not dead:
                return 0
            totals = _Totals(self._layouts())
            retired = next((json.loads(d) for o, d in rows if o == RETIRED), None)
            if retired is not None:
                if not totals.compatible(retired):  # written by another version: leave everything as it is
                    return 0
                totals.add(retired, gauges=False)
            folded = []
            for owner, data in dead:
                snap = json.loads(data)
                if totals.compatible(snap):  # else: left as it is (still summed where compatible)
                    totals.add(snap, gauges=False)
                    folded.append(owner)
            db.execute(
                "INSERT INTO metric_samples (owner, updated, data) VALUES (?, ?, ?) "
                "ON CONFLICT (owner) DO UPDATE SET updated = excluded.updated, data = excluded.data",
                (RETIRED, time.time(), json.dumps(totals.snapshot(), separators=(",", ":"))),
            )
            db.executemany("DELETE FROM metric_samples WHERE owner = ?", [(o,) for o in folded])
        return len(folded)

    def start(self) -> None:
        """Fold exited processes' rows, write this process's row, then flush in the background."""
        if self.db is None or self._thread is not None:
            return
        try:
            self.compact()
            self.flush()
        except Exception:  # the server starts anyway
            log.warning("metrics: cannot write the shared metrics; retrying in the background", exc_info=True)
        self._stopping.clear()
        self._thread = threading.Thread(target=self._flusher, name="breakline-metrics", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the background flushes and write this process's final values."""
        if self._thread is None:
            return
        self._stopping.set()
        self._thread.join(5.0)
        self._thread = None
        try:
            self.flush(final=True)
        except sqlite3.Error:
            log.warning("metrics: cannot write the final metrics of this process", exc_info=True)

    def _flusher(self) -> None:
        next_compact = time.monotonic() + self.COMPACT_INTERVAL
        while not self._stopping.wait(self.FLUSH_INTERVAL):
            try:
                self.flush()
                if time.monotonic() >= next_compact:
                    next_compact = time.monotonic() + self.COMPACT_INTERVAL
                    self.compact()
            except Exception:  # never let the flusher die
                log.warning("metrics: cannot write the shared metrics; retrying", exc_info=True)

    def _totals(self) -> _Totals:
        """Sums over every process: this one's row written now, then all rows read."""
        totals = _Totals(self._layouts())
        if self.db is None:
            totals.add(self.snapshot())
            return totals
        try:
            self.flush()
            with self.db.transaction() as db:
                rows = db.execute("SELECT owner, data FROM metric_samples ORDER BY owner").fetchall()
        except sqlite3.Error as exc:
            raise MetricsUnavailable(str(exc)) from exc
        for owner, data in rows:
            try:
                snap = json.loads(data)
            except ValueError:
                continue
            if not isinstance(snap, dict) or snap.get("v") != _VERSION:
                continue
            if not totals.compatible(snap):  # other buckets (another version): its counters still count
                snap = {**snap, "histograms": {}}
            totals.add(snap, gauges=owner != RETIRED and (owner == self.owner or not self._gone(owner)))
        return totals

    # ------------------------------------------------------------ exposition

    def render(self) -> str:
        """The exposition text (gauges are read now; call from a worker thread). Raises :class:`MetricsUnavailable`."""
        totals = self._totals()
        name = _REQUESTS
        out = [f"# HELP {name} HTTP requests by method, route and status.", f"# TYPE {name} counter"]
        for key, n in sorted(totals.requests.items()):
            out.append(f"{name}{_labels(('method', 'route', 'status'), key)} {n}")
        for cname, (help_, label_names) in sorted(self.counters.items()):
            samples = sorted((k[1:], v) for k, v in totals.counters.items() if k[0] == cname)
            if samples:
                out += [f"# HELP {cname} {help_}", f"# TYPE {cname} counter"]
                out += [f"{cname}{_labels(label_names, key)} {_num(v)}" for key, v in samples]
        for h in self.histograms:
            out += h.render(totals.hists[h.name])
        for gname, (help_, read) in sorted(self.gauges.items()):
            if gname in self._per_process:
                value = totals.gauges.get(gname, 0.0)
            else:
                try:
                    value = float(read())
                except Exception:  # noqa: BLE001 - a failing gauge must not break the scrape
                    continue
            out += [f"# HELP {gname} {help_}", f"# TYPE {gname} gauge", f"{gname} {_num(value)}"]
        return "\n".join(out) + "\n"


class MetricsMiddleware:
    """ASGI middleware counting every HTTP request by route template and status."""

    def __init__(self, app: ASGIApp, metrics: Metrics) -> None:
        self.app = app
        self.metrics = metrics

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        start = time.perf_counter()
        status = 500
        sent = 0

        async def send_wrapper(message: Message) -> None:
            nonlocal status, sent
            if message["type"] == "http.response.start":
                status = int(message["status"])
            elif message["type"] == "http.response.body":
                sent += len(message.get("body", b""))
            await send(message)

        try:
            await self.app(scope, receive, send_wrapper)
        finally:
            route: Any = scope.get("route")
            template = getattr(route, "path", None) or "unmatched"
            self.metrics.request(scope.get("method", ""), template, status, time.perf_counter() - start)
            if sent:
                self.metrics.inc("breakline_http_response_bytes_total", template, n=sent)
