"""GeoJSON and WKT: polygons from GIS tools, through shapely.

Only polygons bound regions: every ``Polygon`` (and every part of a ``MultiPolygon``, and
the polygons in a ``GeometryCollection``) becomes one domain, its shell the outer loop and its
interior rings the holes. Both formats have straight segments only, so every curve is a
:class:`~quadblock.geometry.curves.LineSegment`; a circle arrives as a fine polygon (with
vertices turning by less than :data:`quadblock.tolerance.SMOOTH_ANGLE` it has no corners).

Coordinates are taken as plane ``(x, y)``; a third coordinate (elevation) is ignored, and
geographic coordinates are not projected.

GeoJSON names: a Feature's ``properties.name`` (else ``properties.id``, else the Feature's
``id``) is the patch name of all its curves and the name of its domain (with `` 2``, `` 3``
... for the parts of a MultiPolygon). Loops are labelled for messages as
``"feature 2, outer ring"``, ``"feature 2, polygon 3, hole 1"``.

WKT: one geometry in the file, or one per line (loops then say ``"line 4, outer ring"``).
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from quadblock.errors import (
    InvalidGeometryError,
    QuadblockWarning,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.geometry.build import Limits, build_domain, polygon_loop
from quadblock.geometry.domain import Domain, Loop
from quadblock.readers.documents import document_depth, parsed_json

_GEOMETRY_TYPES = (
    "Point",
    "MultiPoint",
    "LineString",
    "MultiLineString",
    "Polygon",
    "MultiPolygon",
    "GeometryCollection",
)


def read_geojson(path: str | os.PathLike, *, limits: Limits | None = None) -> list[Domain]:
    """Read the polygons of a GeoJSON file (FeatureCollection, Feature or bare Geometry).

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    list of Domain
        One per polygon, in file order; none is dropped.

    Raises
    ------
    ReadError
        Not a text file, not valid JSON, or not a GeoJSON object.
    UnsupportedEntityError
        A Point or LineString (or a Feature without geometry): they bound no region.
    InvalidGeometryError
        No polygon at all, malformed coordinates, or a polygon that is not a valid region
        (a self-crossing ring, a hole outside its shell, overlapping holes).
    """
    path = Path(path)
    data = parsed_json(path, _text(path))
    return domains_from_geojson(path, data, limits=limits)


def domains_from_geojson(path: Path, data, *, limits: Limits | None = None) -> list[Domain]:
    """The domains of an already parsed GeoJSON object read from ``path``.

    Warns
    -----
    QuadblockWarning
        When the coordinates look like longitude and latitude (see :func:`_geographic`).
    """
    if not isinstance(data, dict) or not isinstance(data.get("type"), str):
        raise ReadError(f"{path}: not GeoJSON (expected an object with a 'type')")
    limits = limits or Limits()
    depth = document_depth(data, limits.max_depth)
    limits.check(f"{path}: nesting depth of the GeoJSON document", depth, "max_depth")
    domains = _domains(path, _geojson_items(path, data), limits)
    if _geographic(data, domains):
        warnings.warn(
            f"{path}: the coordinates look like longitude and latitude (all within"
            " +-180, +-90 with fractional degrees); they are meshed as plane x, y"
            " without projection: project the file (to UTM, say) for true lengths",
            QuadblockWarning,
            stacklevel=2,
        )
    return domains


def _geographic(data: dict, domains: list[Domain]) -> bool:
    """True when the domains look like WGS 84 longitude/latitude, the RFC 7946 default.

    Drawn shapes (a unit square, a plate of 0..100) have few decimals; surveyed outlines
    carry fractions of a degree to 5 or more decimals. A ``crs`` member naming another
    system (the 2008 GeoJSON form) says the file is projected.
    """
    crs = json.dumps(data.get("crs", "")).upper()
    if crs and crs != '""' and "4326" not in crs and "CRS84" not in crs:
        return False
    x0, y0, x1, y1 = (
        min(d.bounds[0] for d in domains),
        min(d.bounds[1] for d in domains),
        max(d.bounds[2] for d in domains),
        max(d.bounds[3] for d in domains),
    )
    if not (-180 <= x0 and x1 <= 180 and -90 <= y0 and y1 <= 90):
        return False
    ends = np.array([c.start for d in domains for lp in d.loops for c in lp.curves])
    return bool(np.any(np.abs(ends * 1e4 - np.round(ends * 1e4)) > 1e-6))


def read_wkt(path: str | os.PathLike, *, limits: Limits | None = None) -> list[Domain]:
    """Read the polygons of a WKT file: one geometry, or one geometry per line.

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    list of Domain
        One per polygon, in file order; none is dropped.

    Raises
    ------
    ReadError
        Not a text file or not valid WKT.
    UnsupportedEntityError
        A POINT or LINESTRING: they bound no region.
    InvalidGeometryError
        No polygon at all, or a polygon that is not a valid region.
    """
    import shapely.wkt
    from shapely.errors import ShapelyError

    path = Path(path)
    text = _text(path)
    lines = [(n, line.strip()) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
    # Several lines that each start with a keyword are one geometry per line; otherwise the
    # file is one geometry, possibly spread over lines.
    if len(lines) > 1 and all(line[0].isalpha() for _, line in lines):
        chunks = [(f"line {n}", line) for n, line in lines]
    else:
        chunks = [("", text)]
    items = []
    for where, chunk in chunks:
        try:
            geometry = shapely.wkt.loads(chunk)
        except (ShapelyError, ValueError, TypeError) as exc:
            at = f" at {where}" if where else ""
            raise ReadError(f"{path}: not valid WKT{at} ({_one_line(exc)})") from exc
        items.append((where, None, geometry))
    return _domains(path, iter(items), limits)


# -- shared -----------------------------------------------------------------------------------


def _text(path: Path) -> str:
    try:
        # utf-8-sig: files saved by Windows tools start with a byte-order mark.
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ReadError(f"{path}: not a text file") from exc
    except OSError as exc:
        raise ReadError(f"{path}: cannot be read ({exc.strerror})") from exc


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _join(*parts: str) -> str:
    return ", ".join(p for p in parts if p)


def _geojson_items(path: Path, data: dict) -> Iterator[tuple[str, str | None, object]]:
    """``(where, name, shapely geometry)`` for each Feature or bare Geometry of the file."""
    kind = data["type"]
    if kind == "FeatureCollection":
        features = data.get("features")
        if not isinstance(features, list):
            raise ReadError(f"{path}: the FeatureCollection has no 'features' list")
        for k, feature in enumerate(features, 1):
            if not isinstance(feature, dict) or feature.get("type") != "Feature":
                raise ReadError(f"{path}: feature {k} is not a GeoJSON Feature object")
            yield _feature(path, feature, f"feature {k}")
    elif kind == "Feature":
        yield _feature(path, data, "feature 1")
    elif kind in _GEOMETRY_TYPES:
        yield "", None, _shape(path, data, "")
    else:
        raise ReadError(f"{path}: not GeoJSON (unknown type {kind!r})")


def _feature(path: Path, feature: dict, where: str) -> tuple[str, str | None, object]:
    properties = feature.get("properties")
    properties = properties if isinstance(properties, dict) else {}
    candidates = (properties.get("name"), properties.get("id"), feature.get("id"))
    # An id of 0 is a name; None and "" are not.
    name = next((v for v in candidates if v is not None and v != ""), None)
    geometry = feature.get("geometry")
    if geometry is None:
        raise UnsupportedEntityError(
            f"{path}: {where} has no geometry; only Polygon and MultiPolygon bound regions"
        )
    return where, None if name is None else str(name), _shape(path, geometry, where)


def _shape(path: Path, geometry, where: str):
    from shapely.errors import GeometryTypeError, ShapelyError
    from shapely.geometry import shape

    subject = where or "the geometry"
    if not isinstance(geometry, dict):
        raise ReadError(f"{path}: {subject} is not a GeoJSON geometry object")
    kind = geometry.get("type")
    try:
        return shape(geometry)
    except GeometryTypeError as exc:
        raise UnsupportedEntityError(
            f"{path}: {subject} is a {kind!r}; only Polygon and MultiPolygon bound regions"
        ) from exc
    except KeyError as exc:
        raise InvalidGeometryError(f"{path}: {subject} ({kind}) has no {exc}") from exc
    except (ShapelyError, TypeError, ValueError, IndexError) as exc:
        # shapely's own messages are clear ("A linearring requires at least 4 coordinates.");
        # numpy's about ragged or non-numeric nesting are not.
        reason = _one_line(exc)
        if isinstance(exc, TypeError | IndexError) or "inhomogeneous" in reason:
            reason = "expected lists of [x, y] positions"
        raise InvalidGeometryError(
            f"{path}: {subject} has malformed {kind} coordinates ({reason.rstrip('.')})"
        ) from exc


def _polygons(path: Path, geometry, where: str) -> Iterator[tuple[str, object]]:
    """``(where, Polygon)`` for every non-empty polygon in a shapely geometry."""
    kind = geometry.geom_type
    if kind == "Polygon":
        if not geometry.is_empty:
            yield where, geometry
    elif kind in ("MultiPolygon", "GeometryCollection"):
        parts = list(geometry.geoms)
        word = "polygon" if kind == "MultiPolygon" else "geometry"
        for k, part in enumerate(parts, 1):
            yield from _polygons(path, part, _join(where, f"{word} {k}" if len(parts) > 1 else ""))
    else:
        raise UnsupportedEntityError(
            f"{path}: {where or 'the geometry'} is a {kind}; only Polygon and MultiPolygon"
            " bound regions"
        )


def _ring(ring) -> np.ndarray:
    # A third coordinate (elevation) does not change the plane region.
    return np.asarray(ring.coords, dtype=float)[:, :2]


def _domains(
    path: Path, items: Iterator[tuple[str, str | None, object]], limits: Limits | None
) -> list[Domain]:
    domains = []
    limits = limits or Limits()
    loops = 0
    for where, name, geometry in items:
        polygons = list(_polygons(path, geometry, where))
        loops += sum(1 + len(polygon.interiors) for _, polygon in polygons)
        limits.check(f"{path}: rings", loops, "max_loops")
        for k, (label, polygon) in enumerate(polygons, 1):
            outer_loop = _named(
                polygon_loop(_ring(polygon.exterior), _join(label, "outer ring")), name
            )
            hole_loops = [
                _named(polygon_loop(_ring(ring), _join(label, f"hole {i}")), name)
                for i, ring in enumerate(polygon.interiors, 1)
            ]
            domain_name = (name or "") if len(polygons) == 1 or not name else f"{name} {k}"
            try:
                domains.append(
                    build_domain(outer_loop, hole_loops, name=domain_name, limits=limits)
                )
            except InvalidGeometryError as exc:
                raise InvalidGeometryError(f"{path}: {exc}") from exc
    if not domains:
        raise InvalidGeometryError(f"{path}: no polygon found")
    return domains


def _named(loop: Loop, name: str | None) -> Loop:
    """The loop with ``name`` as the patch name of every curve (unchanged for None)."""
    if name is None:
        return loop
    return Loop(loop.curves, (name,) * len(loop.curves), loop.label)
