"""Parsing and checks of documents that the JSON and GeoJSON readers share."""

from __future__ import annotations

import json

from quadblock.errors import ReadError


def document_depth(data, limit: int) -> int:
    """Nesting depth of a parsed document, counted without recursion, stopping past ``limit``."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, list | dict):
            deepest = max(deepest, level)
            if deepest > limit:
                break
            stack.extend(
                (v, level + 1) for v in (item.values() if isinstance(item, dict) else item)
            )
    return deepest


def parsed_json(path, text: str):
    """``text`` (of the file ``path``) parsed as JSON; ReadError naming the file and why not."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReadError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from exc
    except RecursionError as exc:
        raise ReadError(f"{path}: not readable JSON (nested too deeply)") from exc
    except ValueError as exc:
        # Python refuses to convert integers of more than 4,300 digits (CVE-2020-10735).
        raise ReadError(f"{path}: not readable JSON ({' '.join(str(exc).split()[:8])})") from exc
