"""The Python face of the binding: engines by enum, the core's bad-input errors as InputError."""

from __future__ import annotations

import numpy as np
import pytest

import breakline
from breakline import _core
from breakline.errors import InputError
from breakline.options import Engine, values

TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])


def test_core_engine_enum_mirrors_options_engine():
    assert {m.name for m in _core.Engine} == set(values(Engine))


@pytest.mark.parametrize("engine", [Engine.INCREMENTAL, "incremental", Engine.CHEW, "chew"])
def test_engine_by_member_or_value(engine):
    tri = breakline.triangulate(TRIANGLE, engine=engine)
    assert type(tri.engine) is str and tri.engine == engine


def test_the_cores_value_error_reaches_the_caller_as_input_error():
    pts = TRIANGLE.copy()
    pts[2, 0] = np.nan
    with pytest.raises(InputError, match=r"\b2\b") as ei:
        breakline.triangulate(pts)
    assert type(ei.value.__cause__) is ValueError  # the binding's own error, kept as the cause
    with pytest.raises(InputError, match="unknown engine 'sweep'"):
        breakline.triangulate(TRIANGLE, engine="sweep")
