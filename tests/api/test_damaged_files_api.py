"""Damaged or interrupted files in the data dir, over real HTTP: rebuilt, reported, or swept; never a client error.

Each test builds a surface on a server, stops it, damages the data dir as a
crash or a disk would, starts a new server on the same dir and asks again.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from breakline import Surface

QUERY = {"points": [[2600020.0, 1200030.0], [2600055.5, 1200061.25]]}


def _stored(start_server: Any, data: Path, synthetic: dict[str, Any]) -> tuple[str, list[float]]:
    """A surface created on a first server (stopped again), and its elevations at QUERY."""
    srv = start_server(data)
    with srv.client() as c:
        r = c.post("/v1/surfaces", json=synthetic)
        assert r.status_code == 201, r.text
        sid = r.json()["id"]
        z = c.post(f"/v1/surfaces/{sid}/elevations", json=QUERY).json()["z"]
    srv.stop()
    return sid, z


def _truncate(path: Path, keep: int) -> None:
    with open(path, "r+b") as f:
        f.truncate(keep)


def test_a_damaged_binary_is_rebuilt_from_its_source_and_written_back(
    start_server: Any, tmp_path: Path, synthetic: dict[str, Any]
) -> None:
    data = tmp_path / "data"
    sid, z = _stored(start_server, data, synthetic)
    brk = data / "surfaces" / f"{sid}.brk"
    size = brk.stat().st_size
    _truncate(brk, size // 2)
    srv = start_server(data)
    with srv.client() as c:
        r = c.post(f"/v1/surfaces/{sid}/elevations", json=QUERY)
        assert r.status_code == 200, r.text
        assert r.json()["z"] == z
        assert c.get(f"/v1/surfaces/{sid}").json()["damaged"] is None
    # the rebuilt file is whole again, checksums and all
    assert brk.stat().st_size == size
    back = Surface.load(brk, verify=True)
    assert back.triangles.shape[0] > 0


def test_a_surface_whose_files_are_both_damaged_is_a_server_error_naming_them(
    start_server: Any, tmp_path: Path, synthetic: dict[str, Any], problem: Any
) -> None:
    data = tmp_path / "data"
    sid, _ = _stored(start_server, data, synthetic)
    files = data / "surfaces"
    _truncate(files / f"{sid}.brk", 100)
    (files / f"{sid}.geojson").write_bytes(b'{"type": "FeatureCollection", "features": [')
    srv = start_server(data)
    with srv.client() as c:
        r = c.post(f"/v1/surfaces/{sid}/elevations", json=QUERY)
        body = problem(r, 500, f"stored surface {sid} is damaged", f"{sid}.brk", f"{sid}.geojson")
        assert body["type"].endswith("surface-damaged")
        meta = c.get(f"/v1/surfaces/{sid}")
        assert meta.status_code == 200
        assert f"{sid}.geojson" in meta.json()["damaged"]
        assert c.get("/healthz").status_code == 200
        # deleting it still works and forgets the damage
        assert c.delete(f"/v1/surfaces/{sid}").status_code == 204
        assert c.get(f"/v1/surfaces/{sid}").status_code == 404


def test_a_missing_source_file_does_not_hide_a_stored_surface(
    start_server: Any, tmp_path: Path, synthetic: dict[str, Any]
) -> None:
    data = tmp_path / "data"
    sid, z = _stored(start_server, data, synthetic)
    (data / "surfaces" / f"{sid}.geojson").unlink()
    srv = start_server(data)
    with srv.client() as c:
        assert c.get(f"/v1/surfaces/{sid}").status_code == 200
        r = c.post(f"/v1/surfaces/{sid}/elevations", json=QUERY)
        assert r.status_code == 200, r.text
        assert r.json()["z"] == z


def _dead_pid() -> int:
    """The pid of a process that has exited (and been reaped)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_start_up_sweeps_the_temporary_files_of_dead_writers_only(
    start_server: Any, tmp_path: Path, synthetic: dict[str, Any]
) -> None:
    data = tmp_path / "data"
    sid, _ = _stored(start_server, data, synthetic)
    files = data / "surfaces"
    dead = _dead_pid()
    stale = [
        files / f".{sid}.geojson.{dead}.k2j_3xq9.tmp",
        files / f".{sid}.brk.{dead}.ab12cd34.tmp",
        files / f".{sid}.geojson.x7y8z9w0.tmp",  # an old name without a pid, over an hour old
    ]
    live = files / f".{sid}.geojson.{os.getpid()}.qwerty12.tmp"  # this process is alive: a write in flight
    for p in [*stale, live]:
        p.write_bytes(b"\0" * 4096)
    old = stale[2].stat().st_mtime - 7200
    os.utime(stale[2], (old, old))
    srv = start_server(data)
    with srv.client() as c:
        assert c.get(f"/v1/surfaces/{sid}").status_code == 200
    assert not any(p.exists() for p in stale)
    assert live.exists()
    assert np.all([p.exists() for p in (files / f"{sid}.geojson", files / f"{sid}.brk")])
