"""Multipart surface uploads: a points file (CSV/XYZ) and optional GeoJSON become one FeatureCollection.

The FeatureCollection is what the store keeps as the surface's source, so
a surface uploaded as multipart is rebuilt from its source like any other.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import orjson
from fastapi import Request
from fastapi.concurrency import run_in_threadpool
from starlette.datastructures import UploadFile

from breakline import io as inputs
from breakline.errors import InputError

from .errors import Problem
from .http import parse_json

__all__ = ["FORM_FIELDS", "multipart_source"]

FORM_FIELDS = ("points", "geojson", "columns", "delimiter")
_DELIMITERS = {",": ",", ";": ";", "tab": "\t", "\t": "\t", "whitespace": None, " ": None}


def _form_problem(detail: str) -> Problem:
    return Problem(422, "invalid-input", detail, title="Invalid input")


#: the longest file name (in UTF-8 bytes) most file systems store
_MAX_NAME_BYTES = 255


def _file_name(given: str) -> str:
    """The points file's name, its last path component; 422 if it cannot name a file.

    The name labels the surface and its error messages, and the upload is
    written under it to be read: ``..``, NUL and other control characters,
    and names over 255 bytes are refused here, not by the file system.
    """
    name = Path(given).name if given else "points.csv"
    if (
        name in ("", ".", "..")
        or any(ord(c) < 32 or ord(c) == 127 for c in name)
        or len(name.encode("utf-8", "surrogatepass")) > _MAX_NAME_BYTES
    ):
        raise _form_problem(
            f"form.points: the file name {name[:60]!r} cannot name a file (empty, '.', '..', a control "
            f"character, or over {_MAX_NAME_BYTES} bytes)"
        )
    return name


def _feature_collection(
    points: bytes, points_name: str, geojson: bytes | None, columns: str | None, delimiter: str | None, tmp_dir: Path
) -> bytes:
    """One GeoJSON FeatureCollection (the stored source) from an uploaded points file + optional GeoJSON.

    The points file is read by :func:`breakline.io.read_points_text`
    (its errors name the line and the column); its points become one
    ``survey`` MultiPoint feature appended after the GeoJSON's features (so
    their indexes in error messages stay those of the uploaded file).
    """
    fc: dict[str, Any] = {"type": "FeatureCollection", "features": []}
    if geojson is not None:
        obj = parse_json(geojson, "form.geojson")
        if (
            not isinstance(obj, dict)
            or obj.get("type") != "FeatureCollection"
            or not isinstance(obj.get("features"), list)
        ):
            raise _form_problem("form.geojson: expected a GeoJSON FeatureCollection with a features array")
        fc = {**obj, "features": list(obj["features"])}
    name = _file_name(points_name)
    fc.setdefault("name", Path(name).stem)
    Path(tmp_dir).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=tmp_dir, prefix="upload-") as tmp:
        path = Path(tmp) / name
        path.write_bytes(points)
        try:
            read = inputs.read_points_text(path, columns=columns or None, delimiter=delimiter)
        except InputError as exc:  # names the line and the column
            raise _form_problem(f"form.points: {exc}") from None
    xyz = read.points.xyz
    if xyz.shape[0]:
        fc["features"].append(
            {
                "type": "Feature",
                "properties": {"role": "survey", "source": name},
                "geometry": {"type": "MultiPoint", "coordinates": xyz},
            }
        )
    return orjson.dumps(fc, option=orjson.OPT_SERIALIZE_NUMPY)


async def multipart_source(request: Request, tmp_dir: Path) -> bytes:
    """The stored source of a multipart ``POST /v1/surfaces`` (see :func:`_feature_collection`)."""
    try:
        form = await request.form(max_files=2, max_fields=8)
    except Problem:
        raise
    except Exception as exc:  # noqa: BLE001 - malformed multipart (python-multipart's or starlette's error)
        detail = getattr(exc, "detail", None) or str(exc) or type(exc).__name__
        raise Problem(400, "invalid-multipart", f"request body: {detail}", title="Invalid multipart body") from None
    try:
        unknown = sorted(set(form.keys()) - set(FORM_FIELDS))
        if unknown:
            raise _form_problem(f"form.{unknown[0]}: unknown part; expected {', '.join(FORM_FIELDS)}")

        async def data(key: str) -> tuple[bytes, str] | None:
            values = form.getlist(key)
            if len(values) > 1:
                raise _form_problem(f"form.{key}: given {len(values)} times")
            if not values:
                return None
            v = values[0]
            if isinstance(v, UploadFile):
                return await v.read(), v.filename or ""
            return v.encode(), ""

        pts = await data("points")
        if pts is None:
            raise _form_problem("form.points: required (a CSV or XYZ text file of survey points)")
        gj = await data("geojson")
        texts = {}
        for key in ("columns", "delimiter"):
            got = await data(key)
            texts[key] = got[0].decode("utf-8", "replace").strip() if got is not None else None
    finally:
        await form.close()
    delimiter = texts["delimiter"]
    if delimiter is not None:
        if delimiter.lower() not in _DELIMITERS:
            raise _form_problem(f"form.delimiter: {delimiter!r} is not one of ',', ';', 'tab', 'whitespace'")
        delimiter = _DELIMITERS[delimiter.lower()]
    return await run_in_threadpool(
        _feature_collection, pts[0], pts[1], gj[0] if gj else None, texts["columns"], delimiter, tmp_dir
    )
