"""Command-line interface for Breakline (``breakline`` console script).

Every surface command reads one or more input files (GeoJSON, CSV/XYZ,
LAS/LAZ), merged into one surface with :meth:`Surface.from_files`, and
writes one output file. User errors (bad input, bad options, unreadable
or unwritable files) print one line, ``breakline: error: <message>``, on
stderr and exit with status 2; a progress bar is drawn on stderr for long
work when stderr is a terminal (``--quiet`` turns it off).

``--crs`` is the CRS of the *inputs* that carry none (CSV/XYZ, LAS without
one in its header, GeoJSON without a ``crs`` member: the user's statement
that the file is not RFC 7946 lon/lat); outputs are in the surface's working CRS (the
inputs' projected CRS, or the UTM zone for lon/lat input), GeoJSON outputs
in WGS84 lon/lat (RFC 7946), unless ``--out-crs`` says otherwise.

More commands come from other installed packages, as entry points in the
``breakline.commands`` group (``breakline serve`` from ``breakline_api``):
each names a ``register(subparsers)`` callable that adds its subparser and
sets ``func`` (parsed args -> exit status). This package never imports
them otherwise, so it does not depend on them.
"""

from __future__ import annotations

import argparse
import csv
import math
import signal
import sys
from collections.abc import Callable, Sequence
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from .options import ElevationMethod, Engine, MeshFormat, values

#: the entry-point group of the commands other packages add
COMMANDS_GROUP = "breakline.commands"

# Status for every user error (argparse uses it for bad usage too).
EXIT_USAGE = 2


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("breakline")
    except PackageNotFoundError:  # pragma: no cover - not installed as a distribution
        return "unknown"


def _core_version() -> str:
    """The compiled core's file name (it carries the Python ABI it was built for), or "not built"."""
    try:
        from breakline import _core
    except ImportError:
        return "not built"
    return Path(_core.__file__ or "_core").name


# --------------------------------------------------------------------------- helpers


def _checked(convert: Callable[[str], Any], ok: Callable[[Any], bool], requirement: str) -> Callable[[str], Any]:
    """An argparse type: ``convert`` the text, then require ``ok`` of it."""
    noun = "an integer" if convert is int else "a number"

    def parse(text: str) -> Any:
        try:
            v = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {noun}: {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(f"must be {requirement}, got {text!r}")
        return v

    return parse


_positive_float = _checked(float, lambda v: math.isfinite(v) and v > 0, "a number > 0")
_finite_float = _checked(float, math.isfinite, "a finite number")
_positive_int = _checked(int, lambda v: v >= 1, "an integer >= 1")


def _check_output(path: str) -> None:
    """Fail before the (slow) surface build when the output cannot be written."""
    parent = Path(path).parent
    if not parent.is_dir():
        raise OSError(f"cannot write {path}: directory {str(parent)!r} does not exist")


def _surface(args: argparse.Namespace) -> Any:
    from .surface import Surface

    _check_output(args.output)

    options: dict[str, Any] = {}
    if args.max_edge_length is not None:
        options["max_edge_length"] = args.max_edge_length
    if args.engine != "auto":
        options["engine"] = args.engine
    surface = Surface.from_files(args.inputs, crs=args.crs, **options)
    if not args.quiet:
        # the full list is in Surface.diagnostics(); a terminal gets a taste
        for w in surface.warnings[:3]:
            print(f"breakline: warning: {w}", file=sys.stderr)
        if len(surface.warnings) > 3:
            print(f"breakline: warning: ... and {len(surface.warnings) - 3} more", file=sys.stderr)
    return surface


def _progress(args: argparse.Namespace) -> Any:
    if args.quiet:
        return None
    from .progress import TerminalBar

    return TerminalBar()


# --------------------------------------------------------------------------- commands


def _cmd_tiled_dem(args: argparse.Namespace) -> int:
    """``dem --tile-size``: the DEM tile by tile on Dask (:func:`breakline.tiled.dem`)."""
    from .errors import InputError
    from .tiled import dem

    if args.resolution is None:
        raise InputError("--tile-size needs --resolution")
    for flag, given in (("--shape", args.shape), ("--bounds", args.bounds), ("--out-crs", args.out_crs),
                        ("--no-cog", args.no_cog), ("--max-edge-length", args.max_edge_length)):  # fmt: skip
        if given:
            raise InputError(f"{flag} is not supported with --tile-size yet")
    _check_output(args.output)
    options: dict[str, Any] = {} if args.engine == "auto" else {"engine": args.engine}

    def announce(link: str) -> None:
        if not args.quiet:
            print(f"breakline: Dask dashboard {link}", file=sys.stderr)

    summary = dem(
        args.inputs,
        args.output,
        args.resolution,
        tile_size=args.tile_size,
        client=args.scheduler,
        workers=args.workers,
        memory_limit=args.memory_limit,
        crs=args.crs,
        progress=_progress(args),
        announce=announce,
        **options,
    )
    if not args.quiet:
        h, w = summary.grid.shape
        grown = sum(1 for g in summary.growths.values() if g)
        print(
            f"breakline: wrote {args.output} ({w} x {h} px, {summary.tiles} tiles, {summary.points} points, "
            f"{grown} tiles grew their halo)",
            file=sys.stderr,
        )
    return 0


def _cmd_dem(args: argparse.Namespace) -> int:
    if args.tile_size is not None:
        return _cmd_tiled_dem(args)
    from .rasters import MAX_PIXELS, check_pixels, grid_spec

    max_pixels = args.max_pixels if args.max_pixels is not None else MAX_PIXELS
    # validated now, before the (slow) build
    if args.bounds:
        spec = grid_spec(tuple(args.bounds), args.resolution, tuple(args.shape) if args.shape else None)
        check_pixels(spec.shape, max_pixels, "--max-pixels")
    elif args.shape:
        check_pixels(tuple(args.shape), max_pixels, "--max-pixels")
    surface = _surface(args)
    spec = surface.to_geotiff(
        args.output,
        resolution=args.resolution,
        shape=tuple(args.shape) if args.shape else None,
        bounds=tuple(args.bounds) if args.bounds else None,
        crs=args.out_crs,
        cog=not args.no_cog,
        progress=_progress(args),
        max_pixels=max_pixels,
    )
    if not args.quiet:
        h, w = spec.shape
        px = f"{spec.transform.a:g} x {-spec.transform.e:g}"
        print(f"breakline: wrote {args.output} ({w} x {h} px of {px})", file=sys.stderr)
    return 0


def _cmd_contours(args: argparse.Namespace) -> int:
    from .contours import write_geojson

    if args.method == "tin" and args.resolution is not None:
        raise ValueError("--resolution applies to --method raster only")
    if args.filled and args.method != "tin":
        raise ValueError("--filled works with --method tin only")
    if args.filled and args.index_every is not None:
        raise ValueError("--index-every applies to lines, not to --filled bands")
    surface = _surface(args)
    fc = surface.contours(
        args.interval,
        base=args.base,
        index_every=args.index_every,
        method=args.method,
        crs=args.out_crs,
        resolution=args.resolution,
        filled=args.filled,
    )
    write_geojson(fc, args.output)
    if not args.quiet:
        what = "bands" if args.filled else "lines"
        print(f"breakline: wrote {args.output} ({len(fc['features'])} {what})", file=sys.stderr)
    return 0


_X_NAMES = ("x", "e", "easting", "lon", "longitude")
_Y_NAMES = ("y", "n", "northing", "lat", "latitude")


def _read_xy(path: str) -> tuple[list[str], list[str], list[float], list[float]]:
    """x and y of a CSV file: (x texts, y texts, x, y); header optional.

    Columns from a header (x/e/easting/lon, y/n/northing/lat; else the
    first two), or the first two without one. The texts are kept so the
    output repeats the input coordinates exactly.
    """
    from .errors import InputError

    name = Path(path).name
    try:
        return _read_xy_rows(path, name)
    except csv.Error as exc:  # a field over csv's limit (128 KiB), a NUL byte, ...
        raise InputError(f"{name}: {exc}") from None


def _read_xy_rows(path: str, name: str) -> tuple[list[str], list[str], list[float], list[float]]:
    from .errors import InputError
    from .io.model import shown

    with open(path, newline="", encoding="utf-8-sig") as f:
        sample = f.read(4096)
        f.seek(0)
        delim = next((d for d in (",", ";", "\t") if d in sample), None)
        rows = csv.reader(f, delimiter=delim) if delim else (line.split() for line in f)
        xs_t: list[str] = []
        ys_t: list[str] = []
        ix, iy, first = 0, 1, True
        for n, row in enumerate(rows, start=1):
            row = [c.strip() for c in row]
            if not row or not any(row) or row[0].startswith("#"):
                continue
            if first:
                first = False
                try:
                    float(row[0]), float(row[1])
                except (ValueError, IndexError):
                    low = [c.lower() for c in row]
                    ix = next((low.index(k) for k in _X_NAMES if k in low), 0)
                    iy = next((low.index(k) for k in _Y_NAMES if k in low), 1)
                    continue
            try:
                xt, yt = row[ix], row[iy]
                float(xt), float(yt)
            except (ValueError, IndexError):
                raise InputError(f"{name}: line {n}: expected numbers x, y, got {shown(row)}") from None
            xs_t.append(xt)
            ys_t.append(yt)
    return xs_t, ys_t, [float(v) for v in xs_t], [float(v) for v in ys_t]


def _cmd_sample(args: argparse.Namespace) -> int:
    import numpy as np

    xs_t, ys_t, xs, ys = _read_xy(args.points)
    surface = _surface(args)
    xy = np.column_stack([np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)]).reshape(-1, 2)
    z = surface.elevations(xy, crs=args.points_crs)
    with open(args.output, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["x", "y", "z"])
        for xt, yt, zv in zip(xs_t, ys_t, z.tolist(), strict=True):
            out.writerow([xt, yt, repr(zv) if math.isfinite(zv) else ""])
    if not args.quiet:
        outside = int(np.isnan(z).sum())
        print(f"breakline: wrote {args.output} ({z.size} points, {outside} outside the surface)", file=sys.stderr)
    return 0


def _cmd_mesh(args: argparse.Namespace) -> int:
    fmt = args.format
    if fmt is None:
        ext = Path(args.output).suffix.lower().lstrip(".")
        fmt = {"xml": "landxml", "json": "geojson"}.get(ext, ext)
        if fmt not in values(MeshFormat):
            raise ValueError(f"cannot tell the mesh format from {args.output!r}; give --format")
    surface = _surface(args)
    surface.mesh(fmt, args.output, offset="auto" if args.offset_auto else None, crs=args.out_crs)
    if not args.quiet:
        print(f"breakline: wrote {args.output} ({fmt}, {surface.triangles.shape[0]} triangles)", file=sys.stderr)
    return 0


def _cmd_preview(args: argparse.Namespace) -> int:
    surface = _surface(args)
    options = {"interval": args.interval} if args.interval is not None else {}
    surface.preview(args.output, size=tuple(args.size), **options)
    if not args.quiet:
        print(f"breakline: wrote {args.output}", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------- parser


def _add_inputs(p: argparse.ArgumentParser) -> None:
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="GeoJSON, CSV/XYZ or LAS/LAZ files, merged")
    p.add_argument(
        "--crs",
        metavar="CRS",
        help="CRS of inputs that carry none (CSV/XYZ; LAS without one; GeoJSON without a 'crs' member, "
        "which is otherwise WGS84 lon/lat), e.g. EPSG:32616",
    )
    p.add_argument(
        "--max-edge-length",
        type=_positive_float,
        metavar="L",
        help="trim hull triangles whose outer edge is longer than L (x, y units)",
    )
    p.add_argument(
        "--engine",
        choices=values(Engine),
        default=Engine.AUTO.value,
        help="CDT engine: auto (default: incremental, switching to chew when the breaklines cross many "
        "Delaunay edges), incremental, or chew (divide and conquer; much faster with many long breaklines "
        "across dense points)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, warnings or summary")


def _add_plugins(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The commands of the installed ``breakline.commands`` entry points (see the module doc).

    A plugin that fails to load still shows as a command, which then
    reports why it is unavailable (exit 2) instead of breaking the others.
    """
    for ep in sorted(entry_points(group=COMMANDS_GROUP), key=lambda e: e.name):
        try:
            register = ep.load()
            register(sub)
        except Exception as exc:  # noqa: BLE001 - a broken or partly installed plugin
            reason = f"{type(exc).__name__}: {exc}"
            broken = sub.add_parser(ep.name, help=f"(unavailable: {reason})", add_help=False)
            broken.add_argument("rest", nargs=argparse.REMAINDER)
            broken.set_defaults(func=_unavailable(ep.name, reason))


def _unavailable(name: str, reason: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        raise OSError(f"the command {name!r} is installed but cannot be loaded ({reason})")

    return run


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="breakline",
        description="Terrain surfaces (TINs) from survey points, breaklines and lakes: "
        "DEMs, contours and spot heights. User errors exit with status 2.",
        epilog="Run 'breakline COMMAND --help' for the options of a command.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("version", help="print the package and core versions")

    dem = sub.add_parser(
        "dem",
        help="write a DEM (float32 Cloud-Optimized GeoTIFF, nodata NaN)",
        description="Sample the surface at pixel centres of a north-up grid and write a float32 "
        "Cloud-Optimized GeoTIFF (nodata NaN outside the surface), window by window.",
    )
    _add_inputs(dem)
    dem.add_argument("-o", "--output", required=True, metavar="DEM.tif", help="output GeoTIFF")
    size = dem.add_mutually_exclusive_group()
    size.add_argument("--resolution", type=_positive_float, metavar="R", help="pixel size (output CRS units)")
    size.add_argument("--shape", type=_positive_int, nargs=2, metavar=("ROWS", "COLS"), help="raster size in pixels")
    dem.add_argument(
        "--bounds",
        type=_finite_float,
        nargs=4,
        metavar=("XMIN", "YMIN", "XMAX", "YMAX"),
        help="area to cover (output CRS); default the surface's box, snapped to the resolution",
    )
    dem.add_argument("--out-crs", metavar="CRS", help="CRS of the raster; default the surface's working CRS")
    dem.add_argument("--no-cog", action="store_true", help="plain tiled GeoTIFF without overviews")
    dem.add_argument(
        "--max-pixels",
        type=_positive_int,
        metavar="N",
        help="refuse a raster of more pixels, before any work (default breakline.rasters.MAX_PIXELS: 400 M)",
    )
    dem.add_argument(
        "--tile-size",
        type=_positive_int,
        metavar="PX",
        help="work tile by tile on Dask, tiles of PX x PX pixels (a multiple of the COG's 512-pixel blocks); "
        "the pixels equal the single-process DEM's",
    )
    dem.add_argument(
        "--scheduler",
        default="local",
        metavar="local|tcp://HOST:PORT",
        help="with --tile-size: a new local cluster (default) or an existing Dask scheduler",
    )
    dem.add_argument("--workers", type=_positive_int, metavar="N", help="with --tile-size: local workers (default 2)")
    dem.add_argument("--memory-limit", metavar="SIZE", help="with --tile-size: memory limit per local worker, e.g. 2GB")
    dem.set_defaults(func=_cmd_dem)

    con = sub.add_parser(
        "contours",
        help="write contour lines (GeoJSON LineStrings) or filled bands (--filled)",
        description="Trace contour lines and write them as GeoJSON LineString features with "
        "properties elevation, index and closed; with --filled, the bands between consecutive "
        "levels as Polygon/MultiPolygon features with properties elevation_min and elevation_max "
        "(elevation_min <= z < elevation_max), exact on the TIN.",
    )
    _add_inputs(con)
    con.add_argument("-o", "--output", required=True, metavar="OUT.geojson", help="output GeoJSON")
    con.add_argument("--interval", type=_positive_float, required=True, metavar="I", help="contour interval (z units)")
    con.add_argument("--base", type=_finite_float, default=0.0, metavar="B", help="level counted from (default 0)")
    con.add_argument(
        "--index-every", type=_positive_int, metavar="K", help="mark every K-th level from the base as index"
    )
    con.add_argument(
        "--method",
        choices=values(ElevationMethod),
        default=ElevationMethod.TIN.value,
        help="tin: exact on the TIN (default); raster: marching squares on a grid",
    )
    con.add_argument("--resolution", type=_positive_float, metavar="R", help="grid pixel size for --method raster")
    con.add_argument(
        "--out-crs",
        metavar="CRS",
        help="CRS of the output (outside RFC 7946, with a 'crs' member); default WGS84 lon/lat per RFC 7946 "
        "(planar without a CRS)",
    )
    con.add_argument(
        "--filled", action="store_true", help="write the filled bands between levels (polygons) instead of lines"
    )
    con.set_defaults(func=_cmd_contours)

    smp = sub.add_parser(
        "sample",
        help="surface heights at points (CSV x,y -> x,y,z)",
        description="Read x, y from a CSV file (header optional; extra columns ignored) and write "
        "x,y,z; z is empty where a point is outside the surface.",
    )
    _add_inputs(smp)
    smp.add_argument("--points", required=True, metavar="PTS.csv", help="CSV of x, y")
    smp.add_argument("-o", "--output", required=True, metavar="OUT.csv", help="output CSV")
    smp.add_argument("--points-crs", metavar="CRS", help="CRS of the points; default the surface's working CRS")
    smp.set_defaults(func=_cmd_sample)

    # mesh and preview: thin front ends of Surface.mesh / Surface.preview
    # (breakline.meshes, breakline.preview); their options live there.
    mesh = sub.add_parser(
        "mesh",
        help="write the TIN as a mesh (PLY, VTP, STL, OBJ, LandXML, GeoJSON)",
        description="Write the TIN's triangles (and, in LandXML, its breaklines) as a mesh file.",
    )
    _add_inputs(mesh)
    mesh.add_argument("-o", "--output", required=True, metavar="OUT", help="output mesh file")
    mesh.add_argument(
        "--format",
        choices=values(MeshFormat),
        help="mesh format; default from the output's extension (.xml: landxml, .json: geojson)",
    )
    mesh.add_argument(
        "--offset-auto",
        action="store_true",
        help="ply/vtp/stl/obj: coordinates relative to a local origin, recorded in the file's header (STL at "
        "UTM magnitudes needs it: float32 would round by more than 1 mm)",
    )
    mesh.add_argument(
        "--out-crs",
        metavar="CRS",
        help="geojson: CRS of the output (outside RFC 7946, with a 'crs' member); default WGS84 lon/lat",
    )
    mesh.set_defaults(func=_cmd_mesh)

    pre = sub.add_parser(
        "preview",
        help="write a PNG picture (shaded relief, contours, breaklines, lakes)",
        description="Render a PNG preview of the surface: shaded relief, contours, breaklines and lakes.",
    )
    _add_inputs(pre)
    pre.add_argument("-o", "--output", required=True, metavar="OUT.png", help="output PNG")
    pre.add_argument(
        "--size", type=_positive_int, nargs=2, default=(1200, 900), metavar=("W", "H"), help="pixels (1200 900)"
    )
    pre.add_argument("--interval", type=_positive_float, metavar="I", help="contour interval; default a nice one")
    pre.set_defaults(func=_cmd_preview)
    _add_plugins(sub)
    return parser


def _user_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean bad input or options, not a bug: one line, exit 2."""
    from .errors import BreaklineError

    errors: tuple[type[BaseException], ...] = (BreaklineError, ValueError, OSError)
    try:
        from pyproj.exceptions import ProjError

        errors += (ProjError,)
    except ImportError:  # pragma: no cover
        pass
    return errors


class _Terminated(Exception):
    """SIGTERM, raised in the main thread so that every ``finally`` (scratch files) runs."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise _Terminated


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "version":
        print(f"breakline {_version()} (core {_core_version()})")
        return 0
    if args.command is None:
        parser.print_help()
        return 0
    if args.command != "serve":  # the server has its own graceful shutdown
        signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return int(args.func(args))
    except ModuleNotFoundError as exc:  # an optional dependency (e.g. pyvista for PLY/VTP/STL)
        print(
            f"{parser.prog}: error: this needs the Python package {exc.name!r}, which is not installed", file=sys.stderr
        )
        return EXIT_USAGE
    except _user_errors() as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"{parser.prog}: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print(f"{parser.prog}: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
