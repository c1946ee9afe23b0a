"""What docker/Dockerfile does, without Docker: build the wheel from the source
tree with a fresh build dir (full C++ compile), install it (no deps: those
come from the test environment, so no network), start ``breakline serve`` from
outside the source tree and hit ``/healthz`` and one elevations request.

The full path with a fresh venv and the dependencies from PyPI is
``docker/smoke.sh``. ~60 s on 2 cores (mostly the compile).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "data" / "demo" / "valley.geojson"

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_wheel_installs_and_serves(tmp_path: Path) -> None:
    pytest.importorskip("scikit_build_core")
    pytest.importorskip("nanobind")
    wheels, site, run = tmp_path / "wheels", tmp_path / "site", tmp_path / "run"
    run.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("BREAKLINE_") and k != "PYTHONPATH"}
    bin_dir = str(Path(sys.executable).parent)  # cmake / ninja of this environment
    env["PATH"] = bin_dir + os.pathsep + env.get("PATH", "")
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check"]
    subprocess.run(
        [*pip, "wheel", ".", "-q", "--no-deps", "--no-build-isolation", "-w", str(wheels)]
        + [f"-Cbuild-dir={tmp_path / 'build'}"],
        cwd=REPO,
        env=env,
        check=True,
        timeout=600,
    )
    (wheel,) = wheels.glob("breakline-*.whl")
    subprocess.run([*pip, "install", "-q", "--no-deps", "--target", str(site), str(wheel)], env=env, check=True)
    env["PYTHONPATH"] = str(site)
    where = subprocess.run(
        [sys.executable, "-c", "import breakline, breakline_api, breakline._core; print(breakline.__file__)"],
        cwd=run,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    assert Path(where).is_relative_to(site), where  # the wheel's modules, not the source tree

    port = _free_port()
    log = open(tmp_path / "server.log", "wb")  # noqa: SIM115
    proc = subprocess.Popen(
        [sys.executable, "-m", "breakline.cli", "serve", "--port", str(port), "--data-dir", str(run / "data")]
        + ["--log-level", "warning", "--no-access-log"],
        cwd=run,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
    )
    try:
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 60
        while True:
            assert proc.poll() is None, (tmp_path / "server.log").read_text()
            try:
                r = httpx.get(url + "/healthz", timeout=2)
                if r.status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert time.monotonic() < deadline
            time.sleep(0.2)
        assert r.json()["status"] == "ok"
        if DEMO.exists():
            r = httpx.post(
                url + "/v1/surfaces",
                content=DEMO.read_bytes(),
                headers={"Content-Type": "application/geo+json"},
                timeout=60,
            )
            assert r.status_code == 201, r.text
            meta = r.json()
            x0, y0, x1, y1 = meta["bbox"]
            body = {"points": [[(x0 + x1) / 2, (y0 + y1) / 2]]}
            r = httpx.post(url + f"/v1/surfaces/{meta['id']}/elevations", content=json.dumps(body), timeout=60)
            assert r.status_code == 200, r.text
            assert isinstance(r.json()["z"][0], float)
    finally:
        proc.terminate()
        proc.wait(timeout=15)
        log.close()
