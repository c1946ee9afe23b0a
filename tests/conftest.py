"""Shared pytest configuration for the Breakline test suite."""

from __future__ import annotations

from pathlib import Path

import pytest

DEMO = Path(__file__).resolve().parents[1] / "data" / "demo"


# The demo surfaces (data/demo), built once per test module that asks.
@pytest.fixture(scope="module")
def valley():
    import breakline

    return breakline.Surface.from_geojson(DEMO / "valley.geojson")


@pytest.fixture(scope="module")
def jacksboro():
    import breakline

    return breakline.Surface.from_files([DEMO / "jacksboro.csv"], crs=32616, max_edge_length=2000)
