"""The project's own JSON format (schema in ``docs/json-format.md``)."""

from __future__ import annotations

from pathlib import Path

from quadblock.errors import InputError, InvalidGeometryError, ReadError, UnsupportedEntityError
from quadblock.geometry.build import Limits, build_domain, polygon_loop
from quadblock.geometry.curves import CURVE_KINDS, curve_from_dict
from quadblock.geometry.domain import Domain, Loop
from quadblock.readers.airfoil import airfoils_entry_domain
from quadblock.readers.documents import document_depth, parsed_json


def _loop(data, label: str) -> Loop:
    if isinstance(data, list):
        data = {"polygon": data}
    if not isinstance(data, dict):
        raise InvalidGeometryError(f"{label}: expected an object with 'curves' or 'polygon'")
    name = _name(data, label)
    if "polygon" in data:
        try:
            loop = polygon_loop(data["polygon"], label)
        except (TypeError, ValueError) as exc:
            raise InvalidGeometryError(f"{label}: 'polygon' must be a list of [x, y]") from exc
        return Loop(loop.curves, (name,) * len(loop.curves), label)
    curves, names = [], []
    items = data.get("curves") or []
    if not isinstance(items, list):
        raise InvalidGeometryError(f"{label}: 'curves' must be a list")
    for i, item in enumerate(items):
        where = f"{label}, curve {i + 1}"
        if not isinstance(item, dict) or item.get("type") not in CURVE_KINDS:
            kind = item.get("type") if isinstance(item, dict) else type(item).__name__
            raise UnsupportedEntityError(
                f"{where}: unknown curve type {kind!r} (known: {', '.join(CURVE_KINDS)})"
            )
        try:
            curves.append(curve_from_dict(item))
        except KeyError as exc:
            raise InvalidGeometryError(f"{where}: bad {item['type']} (no {exc})") from exc
        except (TypeError, ValueError, ArithmeticError) as exc:
            raise InvalidGeometryError(f"{where}: bad {item['type']} ({exc})") from exc
        names.append(_name(item, where) if "name" in item else name)
    if not curves:
        raise InvalidGeometryError(f"{label} has no curves")
    return Loop(tuple(curves), tuple(names), label)


def _name(data: dict, label: str) -> str | None:
    """The ``name`` of an object: a string or absent (null)."""
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise InvalidGeometryError(f"{label}: 'name' must be a string, not {_kind(name)}")
    return name


def _kind(value) -> str:
    return {list: "a list", dict: "an object", bool: "a boolean"}.get(
        type(value), f"the number {value!r}" if isinstance(value, int | float) else repr(value)
    )


def domains_from_dict(data, base: Path = Path(), *, limits: Limits | None = None) -> list[Domain]:
    """Domains from an already parsed JSON document; airfoil files are found from ``base``.

    Parameters
    ----------
    data : dict
        The document (docs/json-format.md).
    base : pathlib.Path
        The folder that airfoil file names are relative to.
    limits : Limits, optional
        Most loops, curves and nesting accepted (default :class:`Limits`).
    """
    limits = limits or Limits()
    limits.check(
        "nesting depth of the JSON document", document_depth(data, limits.max_depth), "max_depth"
    )
    if isinstance(data, dict) and "domains" in data:
        entries = data["domains"]
    elif isinstance(data, dict) and ("outer" in data or "airfoils" in data):
        entries = [data]
    else:
        raise InvalidGeometryError("expected an object with 'outer' or 'domains'")
    if not isinstance(entries, list) or not entries:
        raise InvalidGeometryError("'domains' is empty")
    domains = []
    for k, entry in enumerate(entries):
        prefix = "" if len(entries) == 1 else f"domain {k + 1}, "
        if not isinstance(entry, dict) or not ("outer" in entry or "airfoils" in entry):
            raise InvalidGeometryError(f"{prefix or 'domain: '}missing 'outer'")
        outer = _loop(entry["outer"], f"{prefix}outer loop") if "outer" in entry else None
        given_holes = entry.get("holes", [])
        if not isinstance(given_holes, list):
            raise InvalidGeometryError(
                f"{prefix}'holes' must be a list of loops, not {_kind(given_holes)}"
            )
        holes = [_loop(h, f"{prefix}hole {i + 1}") for i, h in enumerate(given_holes)]
        if "airfoils" in entry:
            domains.append(
                airfoils_entry_domain(entry, base=base, outer=outer, holes=holes, prefix=prefix)
            )
        else:
            name = _name(entry, f"{prefix or 'domain'}".rstrip(", ")) or ""
            domains.append(build_domain(outer, holes, name=name, limits=limits))
    return domains


#: GeoJSON object types: a ``.json`` file holding one of these is read as GeoJSON.
_GEOJSON_TYPES = frozenset(
    {"Feature", "FeatureCollection", "Polygon", "MultiPolygon", "GeometryCollection"}
)


def read_json(path: Path, *, limits: Limits | None = None) -> list[Domain]:
    """Read a quadblock JSON file (or a GeoJSON object saved as ``.json``).

    Parameters
    ----------
    path : pathlib.Path
    limits : Limits, optional
        Most loops, curves and nesting accepted (default :class:`Limits`).

    Raises
    ------
    ReadError
        Not UTF-8 text, not JSON, a number too long to convert, nesting too deep.
    InvalidGeometryError, UnsupportedEntityError
        The document does not describe valid domains.
    """
    try:
        # utf-8-sig: files saved by Windows tools start with a byte-order mark.
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ReadError(f"{path}: not a text file") from exc
    data = parsed_json(path, text)
    if isinstance(data, dict) and data.get("type") in _GEOJSON_TYPES and "outer" not in data:
        from quadblock.readers.geojson import domains_from_geojson

        return domains_from_geojson(path, data, limits=limits)
    try:
        return domains_from_dict(data, base=Path(path).parent, limits=limits)
    except InputError as exc:
        raise type(exc)(f"{path}: {exc}") from exc
