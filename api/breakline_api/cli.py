"""``breakline serve``: run the HTTP API with uvicorn.

:func:`serve_main` is the entry point; :func:`add_serve_parser` adds the
same options to another parser (the ``breakline`` CLI's subcommands).
Settings come from the ``BREAKLINE_*`` environment; the options given here
override them. The server binds 127.0.0.1 unless ``--host`` says otherwise.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

__all__ = ["add_serve_arguments", "run_serve", "serve_main"]


def add_serve_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    parser.add_argument("--data-dir", default=None, help="metadata and surface files (env BREAKLINE_DATA_DIR)")
    parser.add_argument(
        "--max-body-bytes", type=int, default=None, help="request body limit (env BREAKLINE_MAX_BODY_BYTES)"
    )
    parser.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    parser.add_argument("--no-access-log", action="store_true", help="do not log every request")
    return parser


def run_serve(args: argparse.Namespace) -> int:
    """Run the server with parsed ``args`` (blocks until it is stopped)."""
    import uvicorn
    from pydantic import ValidationError

    from .main import create_app
    from .settings import Settings

    try:
        settings = Settings.from_env(data_dir=args.data_dir, max_body_bytes=args.max_body_bytes)
    except ValidationError as exc:
        print(f"breakline serve: invalid settings:\n{exc}", file=sys.stderr)
        return 2
    uvicorn.run(
        create_app(settings),
        host=args.host,
        port=args.port,
        log_level=args.log_level,
        access_log=not args.no_access_log,
        # the app's body limit applies per request; refuse absurd headers early too
        h11_max_incomplete_event_size=64 * 1024,
    )
    return 0


def serve_main(argv: Sequence[str] | None = None) -> int:
    """``breakline serve [--host H] [--port P] [--data-dir D] ...``."""
    parser = add_serve_arguments(argparse.ArgumentParser(prog="breakline serve", description="Run the HTTP API."))
    return run_serve(parser.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(serve_main())
