"""A ``breakline dem`` stopped by SIGTERM leaves neither scratch files nor a partial output (real CLI process)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest


@pytest.mark.slow
def test_sigterm_mid_dem_removes_its_scratch_files(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    xyz = np.column_stack([rng.uniform(0, 1000, (20_000, 2)), rng.uniform(100, 200, 20_000)])
    pts = tmp_path / "pts.csv"
    np.savetxt(pts, xyz, delimiter=",", header="x,y,z", comments="", fmt="%.4f")
    out = tmp_path / "dem.tif"
    # 0.1 m over 1 km: 1e8 pixels, far more than the test waits for
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "breakline.cli",
            "dem",
            str(pts),
            "--crs",
            "EPSG:32632",
            "-q",
            "-o",
            str(out),
            "--resolution",
            "0.1",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".dem.tif.*")):  # the scratch raster exists: the writing has begun
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the DEM never started writing"
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "terminated" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pts.csv"]
