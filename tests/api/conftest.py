"""Fixtures for the HTTP API tests: the REAL server, as a uvicorn subprocess.

Each server binds 127.0.0.1 on a free port with its own temporary data dir
(settings through ``BREAKLINE_*`` environment variables) and is ready when
``GET /healthz`` answers; it is terminated at teardown. Requests are real
HTTP (httpx).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import httpx
import pytest

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "data" / "demo" / "valley.geojson"

# limits of the shared test server (small, so the limit tests are cheap)
MAX_BODY_BYTES = 1_000_000
MAX_SURFACE_POINTS = 20_000
MAX_ELEVATION_POINTS = 5_000


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Server:
    """A breakline API server process on 127.0.0.1."""

    def __init__(self, data_dir: Path, env: Mapping[str, str] | None = None, use_cli: bool = False) -> None:
        self.data_dir = Path(data_dir)
        self.env = dict(env or {})
        self.use_cli = use_cli
        self.proc: subprocess.Popen[bytes] | None = None
        self.port = 0
        self.log_path = self.data_dir.parent / f"{self.data_dir.name}-server.log"

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self, timeout: float = 60.0) -> Server:
        self.port = free_port()
        if self.use_cli:
            cmd = [sys.executable, "-m", "breakline_api.cli", "--data-dir", str(self.data_dir)]
            cmd += ["--host", "127.0.0.1", "--port", str(self.port), "--log-level", "warning", "--no-access-log"]
        else:
            cmd = [sys.executable, "-m", "uvicorn", "breakline_api.main:create_app", "--factory"]
            cmd += ["--host", "127.0.0.1", "--port", str(self.port), "--log-level", "warning", "--no-access-log"]
        env = {k: v for k, v in os.environ.items() if not k.startswith("BREAKLINE_")}
        env.update(
            {
                "BREAKLINE_DATA_DIR": str(self.data_dir),
                "BREAKLINE_MAX_BODY_BYTES": str(MAX_BODY_BYTES),
                "BREAKLINE_MAX_SURFACE_POINTS": str(MAX_SURFACE_POINTS),
                "BREAKLINE_MAX_ELEVATION_POINTS": str(MAX_ELEVATION_POINTS),
                **self.env,
            }
        )
        log = open(self.log_path, "ab")  # noqa: SIM115 - closed in stop()
        self._log = log
        self.proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout
        while True:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}:\n{self.log_text()}")
            try:
                r = httpx.get(self.url + "/healthz", timeout=2.0)
                if r.status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"server not ready after {timeout} s:\n{self.log_text()}")
            time.sleep(0.1)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=15)
        self.proc = None
        if getattr(self, "_log", None) is not None:
            self._log.close()
            self._log = None

    def log_text(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")[-5000:]
        except FileNotFoundError:
            return ""

    def client(self, **kwargs: Any) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=60.0, **kwargs)


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """The shared server: no auth, small limits."""
    srv = Server(tmp_path_factory.mktemp("api") / "data").start()
    try:
        yield srv
    finally:
        srv.stop()


@pytest.fixture()
def client(server: Server) -> Iterator[httpx.Client]:
    with server.client() as c:
        yield c


@pytest.fixture()
def start_server(tmp_path: Path) -> Iterator[Any]:
    """Start extra servers (own data dir, env); all stopped at teardown."""
    started: list[Server] = []

    def start(data_dir: Path | None = None, env: Mapping[str, str] | None = None, use_cli: bool = False) -> Server:
        srv = Server(data_dir or tmp_path / "data", env, use_cli)
        started.append(srv)
        return srv.start()

    try:
        yield start
    finally:
        for srv in started:
            srv.stop()


def _synthetic() -> dict[str, Any]:
    """A small planar FeatureCollection (EPSG:2056): a tilted plane with a ridge, a lake, a boundary."""
    pts = []
    for i in range(11):
        for j in range(11):
            x, y = 2600000.0 + 10.0 * i, 1200000.0 + 10.0 * j
            pts.append([x, y, round(400.0 + 0.5 * i + 0.25 * j + ((i * 7 + j * 3) % 5) * 0.1, 3)])
    return {
        "type": "FeatureCollection",
        "name": "synthetic",
        "crs": {"type": "name", "properties": {"name": "EPSG:2056"}},
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "survey"},
                "geometry": {"type": "MultiPoint", "coordinates": pts},
            },
            {
                "type": "Feature",
                "properties": {"role": "breakline"},
                "geometry": {
                    "type": "LineString",
                    "coordinates": [[2600005.0, 1200005.0, 401.0], [2600095.0, 1200045.0, 446.0]],
                },
            },
            {
                "type": "Feature",
                "properties": {"role": "lake", "elevation": 405.0},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [
                        [[2600062.0, 1200062.0], [2600078.0, 1200062.0], [2600070.0, 1200078.0], [2600062.0, 1200062.0]]
                    ],
                },
            },
            {
                "type": "Feature",
                "properties": {"role": "boundary"},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [
                        [
                            [2600001.0, 1200001.0],
                            [2600099.0, 1200001.0],
                            [2600099.0, 1200099.0],
                            [2600001.0, 1200099.0],
                            [2600001.0, 1200001.0],
                        ]
                    ],
                },
            },
        ],
    }


@pytest.fixture(scope="session")
def demo() -> dict[str, Any]:
    """The demo valley (lon/lat) if present, else the synthetic collection."""
    if DEMO.exists():
        return json.loads(DEMO.read_text())
    return _synthetic()


@pytest.fixture()
def synthetic() -> dict[str, Any]:
    return _synthetic()


def assert_problem(r: httpx.Response, status: int, *fragments: str) -> dict[str, Any]:
    """``r`` is an RFC 9457 problem with ``status`` whose detail contains every fragment."""
    assert r.status_code == status, (r.status_code, r.text)
    assert r.headers["content-type"].startswith("application/problem+json"), r.headers["content-type"]
    body = r.json()
    for key in ("type", "title", "status", "detail", "instance"):
        assert key in body, (key, body)
    assert body["status"] == status
    assert body["instance"] == r.request.url.path
    for f in fragments:
        assert f in body["detail"], (f, body["detail"])
    return body


@pytest.fixture(scope="session")
def problem() -> Any:
    """:func:`assert_problem`, as a fixture (conftest modules are not importable by name)."""
    return assert_problem


@pytest.fixture(scope="session")
def make_synthetic() -> Any:
    """The synthetic FeatureCollection factory (a fresh copy per call)."""
    return _synthetic


@pytest.fixture(scope="session")
def limits() -> dict[str, int]:
    """The limits the shared server runs with."""
    return {"body": MAX_BODY_BYTES, "surface_points": MAX_SURFACE_POINTS, "elevation_points": MAX_ELEVATION_POINTS}
