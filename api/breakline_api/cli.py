"""``breakline serve``: run the HTTP API with uvicorn.

:func:`register` adds the ``serve`` command to the ``breakline`` CLI: this
package registers it in the ``breakline.commands`` entry-point group, so
the ``breakline`` package finds it without importing this one.
:func:`serve_main` runs it on its own (``python -m breakline_api.cli``).
Settings come from the ``BREAKLINE_*`` environment; the options given here
override them. The server binds 127.0.0.1 unless ``--host`` says otherwise.

``--workers N``: N server processes (uvicorn's multi-process mode) on one
port and one data dir; they share the SQLite metadata and job queue (a job
is claimed by exactly one process), each keeps its own surface cache.

``--demo``: when the data dir holds no surface, build the demo valley
(``data/demo/valley.geojson``) into it first. The wheel does not ship
``data/``: the file is looked up at ``BREAKLINE_DEMO_FILE``, next to the
source tree this module runs from, then under the working directory; when
it is absent the server starts without it (one log line).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .settings import Settings

__all__ = ["add_serve_arguments", "register", "run_serve", "serve_main"]


def add_serve_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    parser.add_argument("--data-dir", default=None, help="metadata and surface files (env BREAKLINE_DATA_DIR)")
    parser.add_argument(
        "--max-body-bytes", type=int, default=None, help="request body limit (env BREAKLINE_MAX_BODY_BYTES)"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="server processes sharing the data dir (env BREAKLINE_WORKERS, default 1); each has its own "
        "surface cache and BREAKLINE_JOB_WORKERS job threads",
    )
    parser.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    parser.add_argument("--no-access-log", action="store_true", help="do not log every request")
    parser.add_argument(
        "--demo",
        action="store_true",
        help="if the data dir has no surfaces, load the demo valley (data/demo/valley.geojson) first",
    )
    return parser


DEMO_RELATIVE = Path("data") / "demo" / "valley.geojson"


def find_demo() -> Path | None:
    """The demo FeatureCollection: ``$BREAKLINE_DEMO_FILE``, the source tree, the working directory."""
    candidates = []
    if os.environ.get("BREAKLINE_DEMO_FILE"):
        candidates.append(Path(os.environ["BREAKLINE_DEMO_FILE"]))
    candidates += [Path(__file__).resolve().parents[2] / DEMO_RELATIVE, Path.cwd() / DEMO_RELATIVE]
    return next((p for p in candidates if p.is_file()), None)


def load_demo(settings: Settings) -> str | None:
    """Build the demo surface into an empty data dir; its id, or None (not needed, or no demo file)."""
    from . import builder, operations
    from .http import parse_json
    from .store import SurfaceStore

    store = SurfaceStore(settings.data_dir, builder=builder.rebuild)
    if store.count():
        print(f"breakline serve --demo: {store.count()} surface(s) stored already; no demo loaded", file=sys.stderr)
        return None
    path = find_demo()
    if path is None:
        print(f"breakline serve --demo: {DEMO_RELATIVE} not found; starting without the demo", file=sys.stderr)
        return None
    body = path.read_bytes()
    obj = builder.check_geojson_object(parse_json(body))
    surface = builder.build_surface(obj, {})
    rec = operations.store_built(store, surface, body, obj, {}, default_name="demo valley")
    print(f"breakline serve --demo: loaded {path} as surface {rec.id}", file=sys.stderr)
    return rec.id


def run_serve(args: argparse.Namespace) -> int:
    """Run the server with parsed ``args`` (blocks until it is stopped)."""
    import uvicorn
    from pydantic import ValidationError

    from .main import create_app
    from .settings import Settings, data_dir_problem

    try:
        settings = Settings.from_env(data_dir=args.data_dir, max_body_bytes=args.max_body_bytes)
        workers = int(
            args.workers if getattr(args, "workers", None) is not None else os.environ.get("BREAKLINE_WORKERS", "1")
        )
    except (ValidationError, ValueError) as exc:
        print(f"breakline serve: invalid settings:\n{exc}", file=sys.stderr)
        return 2
    if workers < 1:
        print(f"breakline serve: --workers must be at least 1, got {workers}", file=sys.stderr)
        return 2
    problem = data_dir_problem(settings.data_dir)
    if problem is not None:
        print(f"breakline serve: {problem}", file=sys.stderr)
        return 2
    if getattr(args, "demo", False):
        load_demo(settings)
        host = "localhost" if args.host in ("0.0.0.0", "::") else args.host
        print(f"breakline serve: API docs at http://{host}:{args.port}/docs", file=sys.stderr, flush=True)
    options: dict[str, Any] = {
        "host": args.host,
        "port": args.port,
        "log_level": args.log_level,
        "access_log": not args.no_access_log,
        # the app's body limit applies per request; refuse absurd headers early too
        "h11_max_incomplete_event_size": 64 * 1024,
    }
    if workers == 1:
        uvicorn.run(create_app(settings), **options)
        return 0
    # several processes: uvicorn imports the app factory in each; the
    # settings reach them through the environment (command-line overrides too)
    os.environ["BREAKLINE_DATA_DIR"] = str(Path(settings.data_dir).resolve())
    os.environ["BREAKLINE_MAX_BODY_BYTES"] = str(settings.max_body_bytes)
    uvicorn.run("breakline_api.main:create_app", factory=True, workers=workers, **options)
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``serve`` to the ``breakline`` CLI's subcommands (the ``breakline.commands`` entry point)."""
    srv = subparsers.add_parser(
        "serve",
        help="run the HTTP API (settings from BREAKLINE_* environment variables)",
        description="Run the Breakline HTTP API with uvicorn; binds 127.0.0.1 unless --host is given.",
    )
    add_serve_arguments(srv)
    srv.set_defaults(func=run_serve)


def serve_main(argv: Sequence[str] | None = None) -> int:
    """``breakline serve [--host H] [--port P] [--data-dir D] [--demo] ...`` (a leading ``serve`` is allowed)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["serve"]:
        argv = argv[1:]
    parser = add_serve_arguments(argparse.ArgumentParser(prog="breakline serve", description="Run the HTTP API."))
    return run_serve(parser.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(serve_main())
