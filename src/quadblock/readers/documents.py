"""Checks of parsed documents that the JSON and GeoJSON readers share."""

from __future__ import annotations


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
