"""Breakline: terrain surfaces from survey points and breaklines.

The core is an exact constrained Delaunay triangulation in C++
(``breakline._core``); :func:`triangulate` is its Python face.
"""

from .triangulation import Triangulation, triangulate

__all__ = ["Triangulation", "triangulate", "__version__"]
__version__ = "0.1.0"
