"""Shared pytest configuration for the Breakline test suite."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

# the checker and strategies are plain modules next to the tests
sys.path.insert(0, str(Path(__file__).resolve().parent))


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: heavy test (large inputs or many examples); deselect with -m 'not slow'")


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
