"""The layers import one way only (README, "How the code is laid out").

Every ``import`` in ``src/quadblock`` -- at the top of a module or inside a function, since a
lazy import that hides a cycle is still a cycle -- must go from a module to one in a lower
layer or its own. The imports that break the order today are in :data:`KNOWN_UPWARD`, edited
by hand with the reason and what will remove them; a new one fails here, and so does a listed
one that is gone (take it out then).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "quadblock"

#: Layer of each module or package, lowest first. A module not named takes its package's.
LAYERS: dict[str, int] = {
    "errors": 0,
    "tolerance": 0,
    "progress": 0,
    "geometry": 1,
    "kernels": 1,
    "meshing.model": 1,
    "gmsh_session": 1,
    "layout.model": 1,
    "patches": 1,
    "readers": 2,
    "singularity_model": 2,
    "sizing": 2,
    "layers": 2,
    "medial": 3,
    "offset": 3,
    "singularities": 4,
    "partition": 5,
    "layout": 6,
    "quality": 7,
    "meshing": 8,
    "writers": 9,
    "options": 10,
    "results": 9.5,
    "pipeline": 10,
    "frame": 10,
    "regions": 10,
    "compare": 11,
    "io": 12,
    "batching": 12.5,
    "batch_worker": 12.5,
    "report_html": 12,
    "plotting": 12,
    "cli": 13,
    "__init__": 14,
    "__main__": 14,
}

#: (importer, imported) pairs that go up a layer today, with why. Edited by hand.
KNOWN_UPWARD: dict[tuple[str, str], str] = {}


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _layer(name: str) -> int:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        key = ".".join(parts[:k])
        if key in LAYERS:
            return LAYERS[key]
    raise AssertionError(f"{name} has no layer in LAYERS")


def _imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("quadblock"):
                found.add(node.module)
                found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("quadblock"))
    modules = {_module_name(p) for p in SRC.rglob("*.py")}
    return {
        name.removeprefix("quadblock.")
        for name in found
        if name.removeprefix("quadblock.") in modules
    }


def _upward() -> dict[tuple[str, str], tuple[int, int]]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        me = _module_name(path)
        for other in _imports(path):
            if _layer(other) > _layer(me):
                out[(me, other)] = (_layer(me), _layer(other))
    return out


def test_every_module_has_a_layer():
    for path in SRC.rglob("*.py"):
        _layer(_module_name(path))


def test_imports_go_down_the_layers():
    upward = _upward()
    new = sorted(set(upward) - set(KNOWN_UPWARD))
    assert not new, f"imports that go up a layer: {new}"


def test_known_upward_imports_are_still_there():
    gone = sorted(set(KNOWN_UPWARD) - set(_upward()))
    assert not gone, f"no longer imported, take them out of KNOWN_UPWARD: {gone}"
