"""Command-line interface for Breakline (``breakline`` console script).

Minimal skeleton; extend with real subcommands.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("breakline")
    except Exception:  # pragma: no cover - not installed as a distribution
        return "unknown"


def _core_version() -> str:
    try:
        from breakline import _core  # type: ignore[attr-defined]
    except ImportError:
        return "not built"
    fn = getattr(_core, "version", None)
    return str(fn()) if callable(fn) else "unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="breakline",
        description="Constrained Delaunay triangulation of survey points with breaklines.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("version", help="print the package and core versions")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "version":
        print(f"breakline {_version()} (core {_core_version()})")
        return 0
    parser.print_help()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
