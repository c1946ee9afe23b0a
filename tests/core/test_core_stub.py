"""The checked-in type stub of the core is the one the build generates.

``service/breakline/_core.pyi`` is what type checkers read in the source
tree; the build generates ``breakline/_core.pyi`` from the compiled module
with nanobind's stubgen (``nanobind_add_stub`` in ``core/CMakeLists.txt``)
and installs it beside the module. A change to the binding that is not
copied back makes the two differ.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

CHECKED_IN = Path(__file__).resolve().parents[2] / "service" / "breakline" / "_core.pyi"


def _installed_stub() -> Path:
    spec = importlib.util.find_spec("breakline._core")
    assert spec is not None and spec.origin is not None, "breakline._core is not installed"
    return Path(spec.origin).with_name("_core.pyi")


def test_checked_in_stub_is_the_generated_one():
    installed = _installed_stub()
    assert installed.is_file(), f"the build installed no stub beside the module ({installed})"
    assert CHECKED_IN.read_text(encoding="utf-8") == installed.read_text(encoding="utf-8"), (
        f"stale stub: regenerate with `make install && cp {installed} {CHECKED_IN}`"
    )
