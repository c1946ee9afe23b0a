"""Prometheus metrics in the text exposition format (0.0.4), written by hand.

Metrics:

``breakline_http_requests_total{method, route, status}``
    counter of finished requests; ``route`` is the route template
    (``/v1/surfaces/{surface_id}``), ``unmatched`` for unknown paths, so
    the label set stays small.
``breakline_http_request_duration_seconds{method, route}``
    histogram of the time to the end of the response.
``breakline_surface_build_seconds``
    histogram of surface builds (triangulation) time.
``breakline_surfaces``
    gauge: stored surfaces (read from the store at scrape time).
``breakline_surface_cache_bytes``
    gauge: bytes of the surfaces held in the in-memory cache.
``breakline_jobs_queued``, ``breakline_jobs_running``
    gauges: background jobs waiting and running (read from the job table).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

__all__ = ["CONTENT_TYPE", "Histogram", "Metrics", "MetricsMiddleware"]

CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"
_BUCKETS = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0)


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

    def render(self) -> list[str]:
        out = [f"# HELP {self.name} {self.help}", f"# TYPE {self.name} histogram"]
        with self._lock:
            items = sorted(self._data.items())
        for key, d in items:
            for b, c in zip(self.buckets, d, strict=False):
                le = 'le="' + _num(b) + '"'
                out.append(f"{self.name}_bucket{_labels(self.labels, key, le)} {_num(c)}")
            inf = 'le="+Inf"'
            out.append(f"{self.name}_bucket{_labels(self.labels, key, inf)} {_num(d[-2])}")
            out.append(f"{self.name}_sum{_labels(self.labels, key)} {_num(d[-1])}")
            out.append(f"{self.name}_count{_labels(self.labels, key)} {_num(d[-2])}")
        return out


class Metrics:
    """The service's metrics registry."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._requests: dict[tuple[str, str, str], int] = {}
        self.latency = Histogram(
            "breakline_http_request_duration_seconds", "HTTP request latency in seconds.", ("method", "route")
        )
        self.build = Histogram("breakline_surface_build_seconds", "Surface build (triangulation) time in seconds.")
        self.gauges: dict[str, tuple[str, Callable[[], float]]] = {}

    def request(self, method: str, route: str, status: int, seconds: float) -> None:
        key = (method, route, str(status))
        with self._lock:
            self._requests[key] = self._requests.get(key, 0) + 1
        self.latency.observe(seconds, method, route)

    def gauge(self, name: str, help_: str, read: Callable[[], float]) -> None:
        self.gauges[name] = (help_, read)

    def render(self) -> str:
        """The exposition text (gauges are read now; call from a worker thread)."""
        name = "breakline_http_requests_total"
        out = [f"# HELP {name} HTTP requests by method, route and status.", f"# TYPE {name} counter"]
        with self._lock:
            reqs = sorted(self._requests.items())
        for key, n in reqs:
            out.append(f"{name}{_labels(('method', 'route', 'status'), key)} {n}")
        out += self.latency.render()
        out += self.build.render()
        for gname, (help_, read) in sorted(self.gauges.items()):
            try:
                value = float(read())
            except Exception:  # a failing gauge must not break the scrape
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

        async def send_wrapper(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = int(message["status"])
            await send(message)

        try:
            await self.app(scope, receive, send_wrapper)
        finally:
            route: Any = scope.get("route")
            template = getattr(route, "path", None) or "unmatched"
            self.metrics.request(scope.get("method", ""), template, status, time.perf_counter() - start)
