"""``breakline serve --demo``: an empty data dir gets the demo valley, a second start adds nothing."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "data" / "demo" / "valley.geojson"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


pytestmark = pytest.mark.skipif(not DEMO.exists(), reason="data/demo/valley.geojson is not in this checkout")


def _serve(data_dir: Path, log: Path) -> tuple[subprocess.Popen[bytes], str]:
    port = free_port()
    cmd = [sys.executable, "-m", "breakline_api.cli", "serve", "--demo", "--port", str(port)]
    cmd += ["--data-dir", str(data_dir), "--log-level", "warning", "--no-access-log"]
    out = open(log, "ab")  # noqa: SIM115 - closed with the process
    # the working directory is the repo: the installed package finds data/demo there
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    out.close()
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        assert proc.poll() is None, log.read_text()
        try:
            if httpx.get(url + "/healthz", timeout=2).status_code == 200:
                return proc, url
        except httpx.TransportError:
            pass
        assert time.monotonic() < deadline, log.read_text()
        time.sleep(0.1)


def _stop(proc: subprocess.Popen[Any]) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=15)


def test_serve_demo_lists_the_demo_surface(tmp_path: Path) -> None:
    data, log = tmp_path / "data", tmp_path / "server.log"
    proc, url = _serve(data, log)
    try:
        surfaces = httpx.get(url + "/v1/surfaces", timeout=10).json()
        assert surfaces["count"] == 1, surfaces
        demo = surfaces["data"][0]
        assert demo["counts"]["triangles"] > 0
        r = httpx.post(url + f"/v1/surfaces/{demo['id']}/elevations", json={"points": [demo["bbox"][:2]]}, timeout=10)
        assert r.status_code == 200, r.text
    finally:
        _stop(proc)
    text = log.read_text()
    assert "/docs" in text and "loaded" in text, text
    # a second start with the same data dir does not add another copy
    proc, url = _serve(data, log)
    try:
        assert httpx.get(url + "/v1/surfaces", timeout=10).json()["count"] == 1
    finally:
        _stop(proc)
