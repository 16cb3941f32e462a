"""The project's own JSON format (schema in ``docs/json-format.md``)."""

from __future__ import annotations

import json
from pathlib import Path

from quadblock.errors import InvalidGeometryError, ReadError, UnsupportedEntityError
from quadblock.geometry.build import build_domain, polygon_loop
from quadblock.geometry.curves import CURVE_KINDS, curve_from_dict
from quadblock.geometry.domain import Domain, Loop
from quadblock.readers.airfoil import airfoils_entry_domain


def _loop(data, label: str) -> Loop:
    if isinstance(data, list):
        data = {"polygon": data}
    if not isinstance(data, dict):
        raise InvalidGeometryError(f"{label}: expected an object with 'curves' or 'polygon'")
    name = data.get("name")
    if "polygon" in data:
        try:
            loop = polygon_loop(data["polygon"], label)
        except (TypeError, ValueError) as exc:
            raise InvalidGeometryError(f"{label}: 'polygon' must be a list of [x, y]") from exc
        return Loop(loop.curves, (name,) * len(loop.curves), label)
    curves, names = [], []
    for i, item in enumerate(data.get("curves") or []):
        where = f"{label}, curve {i + 1}"
        if not isinstance(item, dict) or item.get("type") not in CURVE_KINDS:
            kind = item.get("type") if isinstance(item, dict) else type(item).__name__
            raise UnsupportedEntityError(
                f"{where}: unknown curve type {kind!r} (known: {', '.join(CURVE_KINDS)})"
            )
        try:
            curves.append(curve_from_dict(item))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidGeometryError(f"{where}: bad {item['type']} ({exc})") from exc
        names.append(item.get("name", name))
    if not curves:
        raise InvalidGeometryError(f"{label} has no curves")
    return Loop(tuple(curves), tuple(names), label)


def domains_from_dict(data, base: Path = Path()) -> list[Domain]:
    """Domains from an already parsed JSON document; airfoil files are found from ``base``."""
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
        holes = [_loop(h, f"{prefix}hole {i + 1}") for i, h in enumerate(entry.get("holes", []))]
        if "airfoils" in entry:
            domains.append(
                airfoils_entry_domain(entry, base=base, outer=outer, holes=holes, prefix=prefix)
            )
        else:
            domains.append(build_domain(outer, holes, name=entry.get("name", "")))
    return domains


def read_json(path: Path) -> list[Domain]:
    """Read a quadblock JSON file."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ReadError(f"{path}: not a text file") from exc
    except json.JSONDecodeError as exc:
        raise ReadError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from exc
    return domains_from_dict(data, base=Path(path).parent)
