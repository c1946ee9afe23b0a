"""Exceptions raised by the Breakline service layer.

One root, :class:`BreaklineError`; errors that a caller would expect as a
builtin type also derive from it (``InputError`` is a ``ValueError``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["BreaklineError", "InputError", "NoCrsError", "StorageError", "core_errors"]


class BreaklineError(Exception):
    """Root of all Breakline errors."""


class InputError(BreaklineError, ValueError):
    """Bad input data: the message names what is wrong and where.

    "Where" is as precise as the input allows: the source (file name), the
    feature index in a GeoJSON FeatureCollection (or the row of a text file),
    the part / ring index, the coordinate index and the coordinate itself,
    e.g. ``"feature 3 (lake), ring 0, coordinate 7 (512.0, 88.5): ring is not
    closed"``.
    """


class StorageError(BreaklineError, ValueError):
    """A saved surface file cannot be read: not a Breakline file, an
    unsupported format version, truncated or corrupted. The message names the
    file and what is wrong with it."""


class NoCrsError(InputError):
    """A coordinate reference system was asked of a surface that has none
    (``crs=`` on a product of a surface built without a CRS)."""

    def __init__(self, what: str = "crs=") -> None:
        super().__init__(f"this surface has no CRS, so {what} cannot be used")


@contextmanager
def core_errors() -> Iterator[None]:
    """Around a call into ``breakline._core``: its ValueError becomes an :class:`InputError`.

    The core raises ValueError for bad input, with a message naming it (the
    point, segment or triangle); anything else it raises is left as is. A
    standard-library length error ("cannot create std::vector larger than
    max_size()") arrives as a ValueError too, but names no input: it is an
    allocation that could not be made, so a MemoryError, never a message
    shown as the caller's mistake.
    """
    try:
        yield
    except ValueError as e:
        if "std::" in str(e) or "vector::" in str(e):
            raise MemoryError(str(e)) from e
        raise InputError(str(e)) from e
