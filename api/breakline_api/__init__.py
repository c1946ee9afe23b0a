"""Breakline HTTP API: a thin FastAPI shell over :mod:`breakline`.

Parse, validate, call the service, serialise; no geometry here. Build the
app with :func:`breakline_api.main.create_app`; run it with
``breakline serve`` (:func:`breakline_api.cli.serve_main`).
"""

from __future__ import annotations

__all__ = ["__version__"]
__version__ = "0.1.0"
