"""Coordinate reference systems: parsing, the working CRS, geodesic measures.

Conventions:

* Every transformation is axis order x, y (easting, northing; or lon, lat),
  whatever the CRS definition says (pyproj ``always_xy=True``).
* z is carried through untouched: no vertical datum transformation.
* Surfaces are never triangulated in degrees. Geographic (lon/lat) input is
  projected to the WGS84 UTM zone of its centroid (:func:`utm_crs_for`).
* Geodesic lengths are metres and areas square metres on the WGS84
  ellipsoid (GeographicLib).

pyproj and geographiclib are imported lazily, on first use.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, TypeAlias, Union

import numpy as np
import numpy.typing as npt

from .errors import InputError, NoCrsError
from .validation import coordinate_array, lonlat_array

if TYPE_CHECKING:
    import pyproj

__all__ = [
    "CrsLike",
    "as_crs",
    "check_surface_crs",
    "geodesic_area",
    "geodesic_length",
    "geojson_crs_member",
    "geojson_output_crs",
    "is_geographic",
    "transform_xy",
    "utm_crs_for",
    "utm_zone",
    "working_crs_for",
]

#: An EPSG code (``32633``), an authority string (``"EPSG:32633"``, an OGC
#: URN), WKT / PROJ text, or a ``pyproj.CRS``.
CrsLike: TypeAlias = Union[int, str, "pyproj.CRS"]

WGS84 = "EPSG:4326"


def as_crs(crs: CrsLike) -> pyproj.CRS:
    """Parse ``crs`` into a ``pyproj.CRS``.

    Raises:
        InputError: the CRS is unknown or unparsable (names it).
    """
    import pyproj

    if isinstance(crs, pyproj.CRS):
        return crs
    if isinstance(crs, bool) or not isinstance(crs, (int, str)):
        raise InputError(f"unknown CRS {crs!r}: give an EPSG code, an 'EPSG:xxxx' string or WKT")
    try:
        return pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError as exc:
        raise InputError(f"unknown CRS {crs!r}: {exc}") from None


def check_surface_crs(crs: pyproj.CRS) -> pyproj.CRS:
    """``crs`` if surface coordinates can be in it: projected, or geographic (then projected to UTM).

    A geocentric CRS has x, y, z in the Earth's centre's frame, not x, y on
    the ground and a height; an engineering (local) CRS transforms to no
    other CRS, so no product could be asked in another one, nor its lon/lat
    given. Planar coordinates of a local grid are input without a CRS.

    Raises:
        InputError: any other kind of CRS (names it and its kind).
    """
    if crs.is_projected or crs.is_geographic:
        return crs
    raise InputError(
        f"crs {crs.name!r}: a surface cannot be built in a {crs.type_name.lower()}; give a projected CRS or a "
        "geographic (lon/lat) one, or no crs for planar coordinates of a local grid"
    )


def is_geographic(crs: pyproj.CRS) -> bool:
    """True for a lon/lat CRS (degrees), which is never triangulated as is."""
    return bool(crs.is_geographic)


def utm_zone(lon: float, lat: float) -> int:
    """The UTM zone number (1..60) of lon, lat, with the grid's two exceptions.

    Plain zones are 6 degrees wide from 180 W. The UTM grid widens two zones
    (NGA, "The Universal Grids and the Transverse Mercator and Polar
    Stereographic Map Projections", NGA.SIG.0012, 2014, section 2; the same
    rule as in DMA TM 8358.2):

    * southwestern Norway, band V (56 N <= lat < 64 N): zone 32 covers
      3 E <= lon < 12 E (zone 31 keeps only 0..3 E);
    * Svalbard, band X (72 N <= lat < 84 N): zones 32, 34 and 36 are not
      used; 31 covers 0..9 E, 33 9..21 E, 35 21..33 E, 37 33..42 E.

    Longitudes are wrapped to [-180, 180); a point on a zone edge belongs to
    the zone east of it.
    """
    lon = ((lon + 180.0) % 360.0) - 180.0
    zone = min(60, int(math.floor((lon + 180.0) / 6.0)) + 1)
    if 56.0 <= lat < 64.0 and 3.0 <= lon < 12.0:
        return 32
    if 72.0 <= lat < 84.0 and 0.0 <= lon < 42.0:
        return 31 if lon < 9.0 else 33 if lon < 21.0 else 35 if lon < 33.0 else 37
    return zone


def utm_crs_for(lon: float, lat: float) -> pyproj.CRS:
    """The WGS84 UTM zone CRS (EPSG 326xx north / 327xx south) containing lon, lat.

    The zone is :func:`utm_zone`'s, so the Norway (32V) and Svalbard
    (31X, 33X, 35X, 37X) exceptions apply. Beyond the UTM latitude limits
    (84 N, 80 S) the nearest zone is still used (no UPS).
    """
    import pyproj

    if not (math.isfinite(lon) and math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise InputError(f"cannot choose a UTM zone for lon/lat ({lon}, {lat})")
    return pyproj.CRS.from_epsg((32600 if lat >= 0.0 else 32700) + utm_zone(lon, lat))


def working_crs_for(crs: pyproj.CRS, xy: npt.ArrayLike) -> pyproj.CRS:
    """The CRS a surface of points ``xy`` (in ``crs``) is triangulated in.

    ``crs`` itself when projected; for a geographic CRS the UTM zone of the
    centroid of the points (their mean lon/lat in WGS84).
    """
    if not is_geographic(crs):
        return crs
    pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] == 0:
        raise InputError("cannot choose a working CRS for lon/lat input without coordinates")
    lonlat = transform_xy(pts, crs, WGS84)
    # Mean of unit vectors for the longitude, so data straddling the antimeridian works.
    lam = np.radians(lonlat[:, 0])
    lon = math.degrees(math.atan2(float(np.sin(lam).mean()), float(np.cos(lam).mean())))
    return utm_crs_for(lon, float(lonlat[:, 1].mean()))


def geojson_output_crs(source: pyproj.CRS | None, crs: CrsLike | None) -> pyproj.CRS | None:
    """The CRS a GeoJSON output of data in ``source`` is written in.

    ``crs`` when given (projected output is outside RFC 7946 and carries the
    GeoJSON 2008 ``crs`` member, :func:`geojson_crs_member`); else WGS84
    lon/lat (RFC 7946) when ``source`` is known; else None: data without a
    CRS cannot be placed on the globe, so it keeps its planar coordinates
    (not RFC 7946 either, and without a ``crs`` member, there being none to
    name).

    Raises:
        NoCrsError: ``crs`` given for data without a CRS.
        InputError: ``crs`` is unknown.
    """
    if crs is None:
        return None if source is None else as_crs(WGS84)
    if source is None:
        raise NoCrsError()
    return as_crs(crs)


def geojson_crs_member(crs: pyproj.CRS | None) -> dict[str, Any] | None:
    """The GeoJSON 2008 ``crs`` member naming ``crs``; None for WGS84 lon/lat (RFC 7946) and for no CRS.

    GDAL and :func:`breakline.io.read_geojson` read the member; without it an
    RFC 7946 reader would take projected coordinates for lon/lat.
    """
    if crs is None or crs.equals(as_crs(WGS84), ignore_axis_order=True):
        return None
    auth = crs.to_authority()
    name = f"urn:ogc:def:crs:{auth[0]}::{auth[1]}" if auth else crs.to_wkt()
    return {"type": "name", "properties": {"name": name}}


def transform_xy(xy: npt.ArrayLike, src: CrsLike, dst: CrsLike) -> npt.NDArray[np.float64]:
    """Transform (m, 2+) coordinates from ``src`` to ``dst`` (x, y order).

    Columns after the second (z) are copied unchanged. Returns a new float64
    array of the same shape.
    """
    import pyproj

    arr = np.array(coordinate_array(xy, "coordinates"), copy=True)
    s, d = as_crs(src), as_crs(dst)
    if s == d or arr.shape[0] == 0:
        return arr
    tr = pyproj.Transformer.from_crs(s, d, always_xy=True)
    x, y = tr.transform(arr[:, 0], arr[:, 1])
    arr[:, 0], arr[:, 1] = x, y
    return arr


def geodesic_length(lonlat_line: npt.ArrayLike) -> float:
    """Length in metres of a polyline of (m, 2) lon, lat degrees on WGS84.

    Each segment is the geodesic between its ends. Fewer than 2 points: 0.
    """
    from geographiclib.geodesic import Geodesic

    pts = lonlat_array(lonlat_line, "line")
    g = Geodesic.WGS84
    total = 0.0
    for (lon1, lat1), (lon2, lat2) in zip(pts[:-1], pts[1:], strict=True):
        total += g.Inverse(lat1, lon1, lat2, lon2, Geodesic.DISTANCE)["s12"]
    return float(total)


def geodesic_area(lonlat_ring: npt.ArrayLike) -> float:
    """Area in square metres enclosed by a ring of (m, 2) lon, lat degrees on WGS84.

    The ring may be open or closed (a repeated first point is ignored); edges
    are geodesics. The result is the absolute area, whatever the orientation.
    Fewer than 3 distinct points: 0.
    """
    from geographiclib.geodesic import Geodesic

    pts = lonlat_array(lonlat_ring, "ring")
    if pts.shape[0] > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if pts.shape[0] < 3:
        return 0.0
    poly = Geodesic.WGS84.Polygon()
    for lon, lat in pts:
        poly.AddPoint(float(lat), float(lon))
    _, _, area = poly.Compute(False, True)
    return float(abs(area))
