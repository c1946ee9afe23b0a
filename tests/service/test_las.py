"""LAS / LAZ point clouds as surface input (the ``las`` extra: laspy, lazrs for LAZ).

Skipped only where the extra is not installed; ``breakline[test]`` includes
it, so ``make test`` runs these.
"""

from __future__ import annotations

import numpy as np
import pytest

import breakline

laspy = pytest.importorskip("laspy")


def _cloud() -> np.ndarray:
    rng = np.random.default_rng(5)
    xy = rng.random((300, 2)) * 200 + [500_000.0, 6_600_000.0]
    z = 50 + 10 * np.sin((xy[:, 0] - 500_000) / 40) + 0.05 * (xy[:, 1] - 6_600_000)
    return np.round(np.column_stack([xy, z]), 2)  # on the 1 cm grid of the files' scale


def _write(path, xyz, point_format, version, crs=None, compress=False):
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = np.array([0.01, 0.01, 0.01])
    header.offsets = np.array([500_000.0, 6_600_000.0, 0.0])
    if crs is not None:
        header.add_crs(crs)
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    cls = np.full(xyz.shape[0], 2, dtype=np.uint8)
    cls[::10] = 5  # some vegetation, to filter out
    las.classification = cls
    if compress:
        las.write(str(path), do_compress=True, laz_backend=laspy.LazBackend.Lazrs)
    else:
        las.write(str(path))


def test_las_file_builds_the_same_surface_as_its_points(tmp_path) -> None:
    xyz = _cloud()
    p = tmp_path / "cloud.las"
    _write(p, xyz, point_format=3, version="1.2")
    s = breakline.Surface.from_files([p], crs=32633)
    ref = breakline.Surface.from_points(xyz, crs=32633)
    np.testing.assert_allclose(s.vertices, ref.vertices, rtol=0, atol=1e-6)
    assert s.triangles.shape == ref.triangles.shape and s.crs.to_epsg() == 32633
    q = xyz[:50, :2] + 0.3
    np.testing.assert_allclose(s.elevations(q), ref.elevations(q), rtol=0, atol=1e-6)


def test_laz_file_with_crs_in_its_header(tmp_path) -> None:
    pytest.importorskip("lazrs")
    import pyproj

    xyz = _cloud()
    laz = tmp_path / "cloud.laz"
    las = tmp_path / "cloud-plain.las"
    crs = pyproj.CRS.from_epsg(25833)
    _write(laz, xyz, point_format=6, version="1.4", crs=crs, compress=True)
    _write(las, xyz, point_format=6, version="1.4", crs=crs)
    raw = laz.read_bytes()
    assert b"laszip encoded" in raw and len(raw) < las.stat().st_size  # really compressed
    s = breakline.Surface.from_files([laz])  # no crs given: the file's own
    assert s.crs == crs
    ref = breakline.Surface.from_points(xyz, crs=25833)
    np.testing.assert_allclose(s.vertices, ref.vertices, rtol=0, atol=1e-6)
    ground = breakline.io.read_las(laz, classes=[2])
    assert len(ground.points) == xyz.shape[0] - xyz[::10].shape[0]
    np.testing.assert_allclose(ground.points.xyz, np.delete(xyz, np.s_[::10], axis=0), rtol=0, atol=1e-6)
