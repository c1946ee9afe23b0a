"""Breakline: terrain surfaces from survey points and breaklines.

The core is an exact constrained Delaunay triangulation in C++
(``breakline._core``); :func:`triangulate` is its Python face.
"""

from .errors import BreaklineError, InputError
from .surface import Surface, SurfaceOptions
from .triangulation import Triangulation, triangulate

__all__ = [
    "BreaklineError",
    "InputError",
    "Surface",
    "SurfaceOptions",
    "Triangulation",
    "__version__",
    "triangulate",
]
__version__ = "0.1.0"
