"""Surface.save / Surface.load: round trip, memory mapping, corrupt files, atomic writes."""

from __future__ import annotations

import gc
import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest

from breakline import Surface
from breakline.errors import StorageError
from breakline.storage import FORMAT_VERSION, MAGIC

DEMO = Path(__file__).resolve().parents[2] / "data" / "demo" / "valley.geojson"
ARRAYS = ("vertices", "triangles", "neighbors", "constrained_edges")


@pytest.fixture(scope="module")
def valley() -> Surface:
    return Surface.from_geojson(DEMO)


@pytest.fixture(scope="module")
def planar() -> Surface:
    rng = np.random.default_rng(7)
    xy = rng.uniform(0, 100, (200, 2))
    xyz = np.column_stack([xy, 0.1 * xy[:, 0] + np.sin(xy[:, 1] / 10)])
    return Surface.from_points(xyz, breaklines=[np.array([[10.0, 10.0], [90.0, 80.0]])])


@pytest.fixture
def saved(valley: Surface, tmp_path: Path) -> Path:
    path = tmp_path / "valley.brk"
    valley.save(path)
    return path


def test_round_trip_arrays_crs_warnings(valley: Surface, saved: Path) -> None:
    back = Surface.load(saved)
    for name in ARRAYS:
        a, b = getattr(valley, name), getattr(back, name)
        assert b.dtype == a.dtype and b.shape == a.shape, name
        np.testing.assert_array_equal(b, a, err_msg=name)
    assert back.crs == valley.crs
    assert back.warnings == valley.warnings
    assert back.diagnostics() == valley.diagnostics()
    assert repr(back) == repr(valley)


def test_round_trip_without_crs(planar: Surface, tmp_path: Path) -> None:
    planar.save(tmp_path / "p.brk")
    back = Surface.load(tmp_path / "p.brk")
    assert back.crs is None
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(planar, name))


def test_loaded_surface_gives_identical_elevations(valley: Surface, saved: Path) -> None:
    back = Surface.load(saved)
    lo, hi = valley.vertices[:, :2].min(axis=0), valley.vertices[:, :2].max(axis=0)
    q = np.random.default_rng(3).uniform(lo, hi, (5000, 2))
    np.testing.assert_array_equal(back.elevations(q), valley.elevations(q))
    levels = [470.0, 500.0, 550.0]
    for (la, ca), (lb, cb) in zip(valley.tin.contours(levels), back.tin.contours(levels), strict=True):
        assert la == lb and len(ca) == len(cb)


def test_arrays_are_read_only_memory_maps(saved: Path) -> None:
    back = Surface.load(saved)
    for name in ARRAYS:
        a = getattr(back, name)
        assert isinstance(a, np.memmap) or isinstance(a.base, np.memmap), name
        assert not a.flags.writeable, name
        assert a.ctypes.data % 64 == 0 or a.size == 0, f"{name} is not 64-byte aligned"


def test_file_layout(saved: Path) -> None:
    raw = saved.read_bytes()
    magic, version, hlen, _crc, _ = struct.unpack("<8sIIII", raw[:24])
    assert magic == MAGIC == b"BRKLN\x00\r\n"
    assert version == FORMAT_VERSION
    head = json.loads(raw[24 : 24 + hlen])
    assert head["file_size"] == len(raw)
    for spec in head["arrays"].values():
        assert spec["offset"] % 64 == 0
        assert spec["dtype"].startswith("<")


def test_empty_surface_round_trips(tmp_path: Path) -> None:
    s = Surface.from_points(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 2.0]]))
    assert s.triangles.shape[0] == 0
    s.save(tmp_path / "e.brk")
    back = Surface.load(tmp_path / "e.brk")
    assert back.triangles.shape == (0, 3) and back.constrained_edges.shape == (0, 2)
    np.testing.assert_array_equal(back.vertices, s.vertices)
    assert back.warnings == s.warnings


def test_truncated_file(saved: Path) -> None:
    raw = saved.read_bytes()
    saved.write_bytes(raw[:-100])
    with pytest.raises(StorageError, match="truncated"):
        Surface.load(saved)
    saved.write_bytes(raw[:30])
    with pytest.raises(StorageError, match="truncated"):
        Surface.load(saved)
    saved.write_bytes(raw[:10])
    with pytest.raises(StorageError, match="not a Breakline surface file"):
        Surface.load(saved)


def test_corrupt_array_detected_by_checksum(valley: Surface, saved: Path) -> None:
    raw = bytearray(saved.read_bytes())
    hlen = struct.unpack("<I", raw[12:16])[0]
    head = json.loads(bytes(raw[24 : 24 + hlen]))
    off = head["arrays"]["vertices"]["offset"]
    raw[off + 5] ^= 0x10
    saved.write_bytes(bytes(raw))
    with pytest.raises(StorageError, match="vertices checksum mismatch"):
        Surface.load(saved)
    # without verification it opens (the caller chose speed over the check)
    back = Surface.load(saved, verify=False)
    assert back.vertices.shape == valley.vertices.shape


def test_corrupt_header(saved: Path) -> None:
    raw = bytearray(saved.read_bytes())
    raw[40] ^= 0x01
    saved.write_bytes(bytes(raw))
    with pytest.raises(StorageError, match="header checksum"):
        Surface.load(saved)


def test_not_a_surface_file(tmp_path: Path) -> None:
    p = tmp_path / "x.brk"
    p.write_bytes(b"PK\x03\x04" + b"\x00" * 100)
    with pytest.raises(StorageError, match="not a Breakline surface file"):
        Surface.load(p)
    p.write_bytes(b"BRKLN\x00\n" + b"\x00" * 100)  # \r\n became \n
    with pytest.raises(StorageError, match="text mode"):
        Surface.load(p)
    with pytest.raises(StorageError, match="cannot read"):
        Surface.load(tmp_path / "missing.brk")


def test_unknown_version_refused(saved: Path) -> None:
    raw = bytearray(saved.read_bytes())
    raw[8:12] = struct.pack("<I", 99)
    saved.write_bytes(bytes(raw))
    with pytest.raises(StorageError, match=r"version 99 is not supported.*upgrade Breakline"):
        Surface.load(saved)


def test_storage_error_is_a_breakline_value_error() -> None:
    from breakline.errors import BreaklineError

    assert issubclass(StorageError, BreaklineError) and issubclass(StorageError, ValueError)


def test_save_is_atomic(valley: Surface, planar: Surface, saved: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    before = saved.read_bytes()
    calls: list[tuple[str, str]] = []
    real_replace = os.replace

    def failing_replace(src: str, dst: str) -> None:
        calls.append((str(src), str(dst)))
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OSError, match="simulated"):
        planar.save(saved)
    # the new content went to a temporary file in the same directory, then was renamed
    assert len(calls) == 1 and Path(calls[0][0]).parent == saved.parent and calls[0][1] == str(saved)
    assert saved.read_bytes() == before, "the old file must be untouched"
    assert sorted(p.name for p in saved.parent.iterdir()) == [saved.name], "no temporary file left"

    monkeypatch.setattr(os, "replace", real_replace)
    planar.save(saved)
    assert Surface.load(saved).vertices.shape == planar.vertices.shape
    assert sorted(p.name for p in saved.parent.iterdir()) == [saved.name]


def test_save_over_a_loaded_memory_map(valley: Surface, saved: Path) -> None:
    back = Surface.load(saved)
    back.save(saved)  # reads from the map of the file being replaced
    np.testing.assert_array_equal(Surface.load(saved).vertices, valley.vertices)


def test_index_of_a_loaded_surface_reads_its_memory_maps(valley: Surface, saved: Path) -> None:
    # A loaded surface's index reads the read-only maps (pages shared by
    # every worker process) and the Tin's own x, y copy, not a copy of the
    # mesh per process.
    back = Surface.load(saved)
    index = back.tin.index
    assert index.borrows_topology and index.borrows_vertices
    assert not valley.tin.index.borrows_topology  # built in memory: writeable arrays, copied
    lo, hi = valley.vertices[:, :2].min(axis=0), valley.vertices[:, :2].max(axis=0)
    q = np.random.default_rng(5).uniform(lo, hi, (2000, 2))
    want = valley.tin.locate(q)
    np.testing.assert_array_equal(index.locate(q), want)
    # The index keeps what it reads alive: the maps outlive the surface.
    del back
    gc.collect()
    np.testing.assert_array_equal(index.locate(q), want)


def test_crs_comes_back_with_its_authoritys_definition(valley: Surface, saved: Path) -> None:
    # WKT2 keeps only the CRS's own identifier; the loaded CRS must still
    # write the full WKT1 (LandXML exports embed it).
    back = Surface.load(saved)
    assert valley.crs is not None and valley.crs.to_epsg() is not None
    assert back.crs.to_wkt("WKT1_GDAL") == valley.crs.to_wkt("WKT1_GDAL")
