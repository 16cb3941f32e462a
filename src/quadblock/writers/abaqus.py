"""Abaqus input files (``.inp``): CPS4 plane-stress quads with node, element and surface sets.

What is written::

    *HEADING
    *NODE, NSET=NALL                  node k is mesh node k - 1, "k, x, y"
    *ELEMENT, TYPE=CPS4, ELSET=EALL   element k is quad k - 1, nodes counter-clockwise
    *ELSET, ELSET=BLOCK_<b>           the quads of each layout block
    *NSET, NSET=<patch>               the nodes of each boundary patch
    *ELSET, ELSET=<patch>_S<f>        the quads with face f (1: nodes 1-2, ... 4: nodes 4-1)
    *SURFACE, TYPE=ELEMENT, NAME=<patch>   on the patch
    <patch>_S<f>, S<f>
    the same three for each patch type but ``patch`` (WALL, INLET, ...: quadblock.patches),
    over every patch of that type

Abaqus names start with a letter, hold letters, digits and underscores, and are not
case-sensitive; a patch name that does not fit, or that is one of the file's own sets
(``NALL``, ``EALL``, ``BLOCK_<b>``) in any case, is changed (``inlet-1`` to ``inlet_1``,
``2nd`` to ``P_2nd``, a clash gets a number) and a comment line ``** patch 'inlet-1' is set
INLET_1`` records the change. Meshio's writer is not used: it writes no element-face surfaces.
"""

from __future__ import annotations

import os
import re

import numpy as np

from quadblock.meshing.model import edge_faces
from quadblock.writers import atomic_path, distinct_names, table, type_groups
from quadblock.writers.transaction import write_text

ELEMENT_TYPE = "CPS4"
_PER_LINE = 16  # Abaqus reads at most 16 entries on a data line of a set
#: Longest set name: Abaqus reads 80 characters, and "_S<f>" is added for the face sets.
LONGEST = 77


def abaqus_names(names, n_blocks: int = 0) -> list[str]:
    """Valid, distinct (case-insensitively) Abaqus set names for ``names``.

    ``NALL``, ``EALL`` and ``BLOCK_1 .. BLOCK_<n_blocks>`` are the file's own sets, so they
    are taken whatever their case.

    Examples
    --------
    >>> abaqus_names(["nall", "inlet-1", "2nd", "Inlet_1"])
    ['nall_2', 'inlet_1', 'P_2nd', 'Inlet_1_2']
    """
    cleaned = []
    for name in names:
        clean = re.sub(r"[^A-Za-z0-9_]", "_", name) or "PATCH"
        # 80 characters at most, with room for the "_S<f>" of the element sets.
        cleaned.append((clean if clean[0].isalpha() else "P_" + clean)[:LONGEST])
    taken = ["NALL", "EALL", *(f"BLOCK_{b + 1}" for b in range(n_blocks))]
    return distinct_names(cleaned, taken=taken, fold=str.upper, limit=LONGEST)


def patch_set_names(mesh) -> list[str]:
    """The set names of ``mesh``'s patches (the block sets ``BLOCK_<b>`` are taken)."""
    block_ids = np.asarray(mesh.block_ids)
    n_blocks = int(block_ids.max()) + 1 if len(block_ids) else 0
    return abaqus_names(mesh.patch_names, n_blocks=n_blocks)


def _rows(ids) -> list[str]:
    ids = [str(int(i)) for i in ids]
    return [", ".join(ids[k : k + _PER_LINE]) for k in range(0, len(ids), _PER_LINE)]


def abaqus_text(mesh, heading: str = "quadblock mesh") -> str:
    """The ``.inp`` text of ``mesh`` (see the module docstring)."""
    lines = ["*HEADING", heading, f"** {mesh.n_points} nodes, {mesh.n_quads} {ELEMENT_TYPE}"]
    lines.append("*NODE, NSET=NALL")
    nodes = np.column_stack([np.arange(1, mesh.n_points + 1), mesh.points])
    lines += table("%d, %.17g, %.17g\n", nodes).splitlines()
    lines.append(f"*ELEMENT, TYPE={ELEMENT_TYPE}, ELSET=EALL")
    quads = np.column_stack([np.arange(1, mesh.n_quads + 1), np.asarray(mesh.quads) + 1])
    lines += table("%d, %d, %d, %d, %d\n", quads).splitlines()
    block_ids = np.asarray(mesh.block_ids)
    for b in np.unique(block_ids):
        lines.append(f"*ELSET, ELSET=BLOCK_{int(b) + 1}")
        lines += _rows(np.flatnonzero(block_ids == b) + 1)
    names = patch_set_names(mesh)
    element, face = edge_faces(mesh)
    edges = np.asarray(mesh.boundary_edges)
    patches = np.asarray(mesh.boundary_patches)
    for k, (name, set_name) in enumerate(zip(mesh.patch_names, names, strict=True)):
        if name != set_name:
            shown = name.encode("ascii", "backslashreplace").decode("ascii")
            lines.append(f"** patch {shown!r} is set {set_name}")
        lines += _boundary_sets(set_name, patches == k, edges=edges, element=element, face=face)
    block_sets = [f"BLOCK_{int(b) + 1}" for b in np.unique(block_ids)]
    for group in type_groups(mesh, [*names, "NALL", "EALL", *block_sets], fold=str.upper):
        lines.append(f"** the {group.type} patches")
        on = np.isin(patches, group.patches)
        lines += _boundary_sets(group.name, on, edges=edges, element=element, face=face)
    return "\n".join(lines) + "\n"


def _boundary_sets(set_name: str, on: np.ndarray, *, edges, element, face) -> list[str]:
    """The node set, the element sets per face and the surface of the boundary edges ``on``."""
    lines = [f"*NSET, NSET={set_name}", *_rows(np.unique(edges[on]) + 1)]
    surface = []
    for f in range(1, 5):
        elements = np.unique(element[on & (face == f)]) + 1
        if len(elements):
            lines.append(f"*ELSET, ELSET={set_name}_S{f}")
            lines += _rows(elements)
            surface.append(f"{set_name}_S{f}, S{f}")
    return [*lines, f"*SURFACE, TYPE=ELEMENT, NAME={set_name}", *surface]


def write_abaqus(path: str | os.PathLike, mesh) -> None:
    """Write ``mesh`` as an Abaqus ``.inp`` file; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.inp``
    mesh : QuadMesh
    """
    text = abaqus_text(mesh)
    with atomic_path(path) as tmp:
        write_text(tmp, text, encoding="ascii")
