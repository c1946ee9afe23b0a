"""Checks of array arguments: each turns a caller's array into the dtype and shape the code needs, or raises InputError.

One function per check. Every message names the argument, and where a row is
at fault the index of the first bad row, so a caller can find it in their
data. The readers of input files (``breakline.io``) name features and
files on top of this; the functions here know only arrays.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import InputError

__all__ = [
    "coordinate_array",
    "finite",
    "index_array",
    "levels_array",
    "lonlat_array",
    "points_array",
    "values_array",
    "xy_array",
]

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int32]


def _float64(values: npt.ArrayLike, name: str) -> FloatArray:
    try:
        return np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(f"{name} must be numeric: {e}") from None


def _shapes(rows: str, columns: tuple[int, ...]) -> str:
    return " or ".join(f"({rows}, {c})" for c in columns)


def points_array(values: npt.ArrayLike, name: str, dims: tuple[int, ...] = (2, 3)) -> FloatArray:
    """``values`` as a C-contiguous float64 (n, d) array, d one of ``dims``.

    Integer input is converted; any other dtype (strings, objects) is refused.
    """
    arr = np.asarray(values)
    if arr.ndim != 2 or arr.shape[1] not in dims:
        raise InputError(f"{name} must be an {_shapes('n', dims)} array, got shape {arr.shape}")
    if arr.dtype.kind not in "fiu":
        raise InputError(f"{name} must be numeric (float64), got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def coordinate_array(values: npt.ArrayLike, name: str, *, min_rows: int = 0, rows: str = "m") -> FloatArray:
    """``values`` as float64 (m, 2 or more) coordinates: x, y first, then any others (z).

    Not necessarily a copy. ``min_rows``: the fewest rows accepted; ``rows``:
    the letter the message calls their number.
    """
    arr = _float64(values, name)
    if arr.ndim != 2 or arr.shape[1] < 2 or arr.shape[0] < min_rows:
        count = f"{rows} >= {min_rows}" if min_rows else rows
        raise InputError(f"{name} must be an {_shapes(count, (2, 3))} array, got shape {arr.shape}")
    return arr


def xy_array(values: npt.ArrayLike, name: str, *, min_rows: int = 0, rows: str = "m") -> FloatArray:
    """The x, y columns of :func:`coordinate_array` as a C-contiguous (m, 2) array.

    A view of ``values`` when it already is one, else a copy.
    """
    return np.ascontiguousarray(coordinate_array(values, name, min_rows=min_rows, rows=rows)[:, :2])


def finite(coords: FloatArray, name: str) -> FloatArray:
    """``coords`` ((m, k) rows) unchanged; refuses the first row with a NaN or an infinity."""
    bad = np.flatnonzero(~np.isfinite(coords).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{name} coordinate {i} is not finite: {coords[i].tolist()}")
    return coords


def lonlat_array(values: npt.ArrayLike, name: str) -> FloatArray:
    """(m, 2) lon, lat degrees from the first two columns of ``values``.

    Refuses the first row that is not finite or has |lat| > 90.
    """
    arr = coordinate_array(values, f"{name} (lon, lat in degrees)")[:, :2]
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1) | (np.abs(arr[:, 1]) > 90.0))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{name} coordinate {i} {tuple(arr[i].tolist())} is not a valid lon, lat")
    return arr


def index_array(
    values: npt.ArrayLike | None,
    name: str,
    cols: int,
    *,
    item: str,
    below: int | None = None,
    row: str = "row",
) -> IndexArray:
    """``values`` as a C-contiguous int32 (m, cols) array of ``item`` indices.

    None or an empty array gives (0, cols). With ``below``, every index must
    be in 0..below-1; the first bad ``row`` is named. The range is checked
    before narrowing to int32, so a huge index is reported, not wrapped.
    """
    if values is None:
        return np.empty((0, cols), dtype=np.int32)
    arr = np.asarray(values)
    if arr.size == 0:
        return np.empty((0, cols), dtype=np.int32)
    if arr.ndim != 2 or arr.shape[1] != cols:
        raise InputError(f"{name} must be an (m, {cols}) array of {item} indices, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        raise InputError(f"{name} must hold integer {item} indices, got dtype {arr.dtype}")
    # Two reductions first; the row-wise search only to name the culprit,
    # which would otherwise be serial time in front of every call.
    if below is not None and (arr.min() < 0 or arr.max() >= below):
        bad = np.flatnonzero((arr < 0).any(axis=1) | (arr >= below).any(axis=1))
        s = int(bad[0])
        raise InputError(f"{row} {s} refers to {item} {arr[s].tolist()}, outside 0..{below - 1}")
    return np.ascontiguousarray(arr, dtype=np.int32)


def values_array(values: npt.ArrayLike, name: str, n: int) -> FloatArray:
    """``values`` as a C-contiguous float64 (n,) array: one value per row of something else."""
    arr = np.ascontiguousarray(_float64(values, name))
    if arr.shape != (n,):
        raise InputError(f"{name} must have shape ({n},), got {arr.shape}")
    return arr


def levels_array(values: npt.ArrayLike, name: str) -> FloatArray:
    """A number or a 1-d sequence of numbers as a C-contiguous float64 (L,) array."""
    arr = np.ascontiguousarray(np.atleast_1d(_float64(values, name)))
    if arr.ndim != 1:
        raise InputError(f"{name} must be a 1-d sequence, got shape {arr.shape}")
    return arr
