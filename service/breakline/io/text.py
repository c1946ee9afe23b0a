"""The CSV / XYZ text reader: survey points, one per line -> :class:`SurfaceInput`."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import crs as _crs
from ..errors import InputError
from .model import FloatArray, IndexArray, PointSet, SurfaceInput, shown

__all__ = ["read_points_text"]

# Header names of the x, y and z columns (compared in lower case), first match wins.
_NAME_X = ("x", "e", "easting", "east", "lon", "long", "longitude")
_NAME_Y = ("y", "n", "northing", "north", "lat", "latitude")
_NAME_Z = ("z", "h", "elev", "elevation", "height", "alt", "altitude")
# Survey column codes (as in "PNEZD"): the axis each letter is, None for a column not read.
_LETTERS = {"X": "x", "E": "x", "Y": "y", "N": "y", "Z": "z", "P": None, "D": None, "-": None}


def read_points_text(
    path: str | os.PathLike[str],
    columns: str | Sequence[str] | None = None,
    delimiter: str | None = None,
    crs: _crs.CrsLike | None = None,
) -> SurfaceInput:
    """Read survey points from a CSV / XYZ text file.

    Args:
        path: the file. Blank lines and lines starting with ``#`` are skipped.
        columns: which columns are x, y, z:

            * ``None``: from the header (x/e/easting/lon, y/n/northing/lat,
              z/h/elevation/height, case-insensitive), or the first three
              columns x, y, z when there is no header;
            * a string of one letter per column, e.g. ``"PNEZD"``: P point
              id, N northing (y), E easting (x), X, Y, Z, D description,
              ``-`` skip;
            * a sequence of three header names for x, y and z.

        delimiter: ``","``, ``";"``, ``"\\t"``, or None to detect (comma,
            semicolon, tab, else whitespace).
        crs: the CRS of the coordinates, None if unknown (planar).

    A header is detected as a first line whose x, y or z field is not a number.
    Extra columns are ignored.

    Raises:
        InputError: unreadable file, unknown column names, a missing or
            non-numeric field, NaN (names the line and the field).
    """
    p = Path(path)
    name = p.name
    lines = _data_lines(_read_text(p))
    if not lines:
        raise InputError(f"{name}: no points")
    first_no, first = lines[0]
    if delimiter is None:
        delimiter = next((d for d in (",", ";", "\t") if d in first), None)
    col, has_header = _choose_columns(columns, _split(first, delimiter), name, first_no)
    xyz, line_no = _parse_rows(lines[1:] if has_header else lines, col, delimiter, name)
    pts = PointSet.from_source(xyz, line_no, name, "text")
    return SurfaceInput(points=pts, crs=_crs.as_crs(crs) if crs is not None else None)


def _read_text(p: Path) -> str:
    """The file's text (UTF-8, a byte-order mark dropped)."""
    try:
        return p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot read points file {str(p)!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p.name}: not a UTF-8 text file ({exc.reason})") from None


def _data_lines(text: str) -> list[tuple[int, str]]:
    """(1-based line number, line) of every line that is neither blank nor a ``#`` comment."""
    return [(k + 1, ln) for k, ln in enumerate(text.splitlines()) if ln.strip() and not ln.lstrip().startswith("#")]


def _split(line: str, delimiter: str | None) -> list[str]:
    """The fields of a line, stripped of blanks and double quotes (whitespace-separated when no delimiter)."""
    return [f.strip().strip('"') for f in (line.split(delimiter) if delimiter else line.split())]


def _is_float(s: str) -> bool:
    """Whether ``s`` parses as a number."""
    try:
        float(s)
    except ValueError:
        return False
    return True


def _choose_columns(
    columns: str | Sequence[str] | None, head: list[str], name: str, first_no: int
) -> tuple[list[int], bool]:
    """The x, y, z column indices and whether the first line (``head``) is a header."""
    if isinstance(columns, str):
        col = _letter_columns(columns)
        return col, not all(_is_float(head[c]) for c in col if c < len(head))
    has_header = not all(_is_float(f) for f in head[:3]) if columns is None else True
    if not has_header:
        return [0, 1, 2], False
    if columns is None:
        return _header_columns(head, name, first_no), True
    return _named_columns(columns, head, name, first_no), True


def _letter_columns(columns: str) -> list[int]:
    """The x, y, z column indices from one letter per column (``"PNEZD"``)."""
    letters = columns.upper()
    unknown = sorted(set(letters) - set(_LETTERS))
    if unknown:
        raise InputError(f"columns {columns!r}: unknown letter(s) {''.join(unknown)} (use P N E X Y Z D -)")
    roles = [_LETTERS[c] for c in letters]
    for axis in ("x", "y", "z"):
        if roles.count(axis) != 1:
            raise InputError(f"columns {columns!r}: need exactly one column for {axis}")
    return [roles.index(a) for a in ("x", "y", "z")]


def _header_columns(head: list[str], name: str, first_no: int) -> list[int]:
    """The x, y, z column indices found by the usual header names."""
    lower = [h.lower() for h in head]
    col = []
    for axis, names in (("x", _NAME_X), ("y", _NAME_Y), ("z", _NAME_Z)):
        hit = next((lower.index(nm) for nm in names if nm in lower), None)
        if hit is None:
            raise InputError(f"{name} line {first_no}: no {axis} column in header {shown(head)} (pass columns=)")
        col.append(hit)
    return col


def _named_columns(columns: Sequence[str], head: list[str], name: str, first_no: int) -> list[int]:
    """The x, y, z column indices of three given header names (case-insensitive)."""
    lower = [h.lower() for h in head]
    names = list(columns)
    if len(names) != 3:
        raise InputError(f"columns {columns!r}: give three names, for x, y and z")
    col = []
    for nm in names:
        if nm.lower() not in lower:
            raise InputError(f"{name} line {first_no}: no column {shown(nm)} in header {shown(head)}")
        col.append(lower.index(nm.lower()))
    return col


def _parse_rows(
    body: list[tuple[int, str]], col: list[int], delimiter: str | None, name: str
) -> tuple[FloatArray, IndexArray]:
    """(n, 3) xyz and the line number of each row, every field checked."""
    need = max(col) + 1
    xyz = np.empty((len(body), 3))
    line_no = np.empty(len(body), dtype=np.int64)
    for r, (no, ln) in enumerate(body):
        f = _split(ln, delimiter)
        if len(f) < need:
            raise InputError(f"{name} line {no}: expected at least {need} fields, got {len(f)}: {shown(ln.strip())}")
        for a, c in enumerate(col):
            xyz[r, a] = _number(f[c], "xyz"[a], name, no)
        line_no[r] = no
    return xyz, line_no


def _number(field: str, axis: str, name: str, no: int) -> float:
    """One coordinate field as a finite float."""
    try:
        v = float(field)
    except ValueError:
        raise InputError(f"{name} line {no}: {axis} is not a number: {shown(field)}") from None
    if not math.isfinite(v):
        raise InputError(f"{name} line {no}: {axis} is NaN or infinite: {shown(field)}")
    return v
