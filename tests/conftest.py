"""Shared pytest configuration for the Breakline test suite."""

from __future__ import annotations

import sys
from pathlib import Path

# the checker and strategies are plain modules next to the tests
sys.path.insert(0, str(Path(__file__).resolve().parent))


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: heavy test (large inputs or many examples); deselect with -m 'not slow'")
