"""Shared pytest configuration for the Breakline test suite."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# CI (``.ci/run``) draws hypothesis examples from a fixed seed, so that a run
# of the same commit always tests the same cases; by hand they are random
# (and failures are replayed from the local example database).
settings.register_profile("ci", derandomize=True, database=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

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
