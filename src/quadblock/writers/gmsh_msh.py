"""Gmsh ``.msh`` files (format 4.1, ASCII), written here without the gmsh package.

The file holds one discrete surface (tag 1) with every node and the quads (element type 3),
one discrete curve per boundary patch (tag ``k + 1``) with its line elements (type 1), a
physical curve named after each patch (physical tag ``k + 1``), a physical surface named
``domain`` (the next tag), and a physical curve per patch type other than ``patch`` (``wall``,
``inlet``, ...: :mod:`quadblock.patches`) that holds the curves of the patches of that type.
Node tags are the mesh's node indices plus one; quads are tagged
``1..m`` in mesh order, lines after them. Gmsh and meshio both read it (tests/test_writers.py).

Names: gmsh reads a physical name up to the next double quote, newline or carriage return and
meshio splits the line like a shell would, so quotes, backslashes and control characters
become ``_``; names are at most :data:`NAME_BYTES` bytes of UTF-8 and distinct (with
``domain`` reserved) — :func:`msh_names`.
"""

from __future__ import annotations

import os
import re

import numpy as np

from quadblock.writers import atomic_path, distinct_names, table, type_groups
from quadblock.writers.transaction import write_text

#: Name of the physical surface holding every quad.
SURFACE_GROUP = "domain"
#: Longest physical name, in bytes: gmsh reads names into a fixed buffer of 256 bytes.
NAME_BYTES = 200

_UNSAFE = re.compile(r'["\\\x00-\x1f\x7f]')


def msh_names(names, reserved=(SURFACE_GROUP,)) -> list[str]:
    """Physical names gmsh and meshio read back unchanged, distinct from each other."""
    cleaned = []
    for name in names:
        clean = _UNSAFE.sub("_", name).strip() or "patch"
        # Cut to NAME_BYTES less room for a suffix, on a character boundary.
        cleaned.append(clean.encode("utf-8")[: NAME_BYTES - 8].decode("utf-8", "ignore"))
    return distinct_names(cleaned, taken=reserved)


def _bounds(xy: np.ndarray) -> str:
    lo, hi = (xy.min(axis=0), xy.max(axis=0)) if len(xy) else (np.zeros(2), np.zeros(2))
    return f"{float(lo[0])!r} {float(lo[1])!r} 0 {float(hi[0])!r} {float(hi[1])!r} 0"


def _rows(first_tag: int, conn: np.ndarray) -> str:
    table_ = np.column_stack([np.arange(first_tag, first_tag + len(conn)), conn + 1])
    return table(" ".join(["%d"] * table_.shape[1]) + "\n", table_) if len(conn) else ""


def msh_text(mesh) -> str:
    """The ``.msh`` file's text (see the module docstring)."""
    n, m = mesh.n_points, mesh.n_quads
    names = msh_names(mesh.patch_names)
    groups = type_groups(mesh, [*names, SURFACE_GROUP])
    edges = np.asarray(mesh.boundary_edges).reshape(-1, 2)
    patches = np.asarray(mesh.boundary_patches)
    points = np.asarray(mesh.points, dtype=float)
    count = len(names) + 1 + len(groups)
    out = ["$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", "$PhysicalNames\n", f"{count}\n"]
    out += [f'1 {k + 1} "{name}"\n' for k, name in enumerate(names)]
    out.append(f'2 {len(names) + 1} "{SURFACE_GROUP}"\n')
    # A physical curve per patch type as well (wall, inlet, ...): the patch's curve carries both.
    type_tag = {}
    for g, group in enumerate(groups, len(names) + 2):
        out.append(f'1 {g} "{group.name}"\n')
        type_tag.update({k: g for k in group.patches})
    out += ["$EndPhysicalNames\n", "$Entities\n", f"0 {len(names)} 1 0\n"]
    for k in range(len(names)):
        used = np.unique(edges[patches == k])
        tags = f"2 {k + 1} {type_tag[k]}" if k in type_tag else f"1 {k + 1}"
        out.append(f"{k + 1} {_bounds(points[used])} {tags} 0\n")
    curves = " ".join(str(k + 1) for k in range(len(names)))
    out.append(f"1 {_bounds(points)} 1 {len(names) + 1} {len(names)} {curves}\n$EndEntities\n")
    out += ["$Nodes\n", f"1 {n} {min(n, 1)} {n}\n", f"2 1 0 {n}\n"]
    out.append(table("%d\n", np.arange(1, n + 1).reshape(-1, 1)))
    out.append(table("%r %r 0\n", points))
    out.append("$EndNodes\n")
    total = m + len(edges)
    out += ["$Elements\n", f"{len(names) + 1} {total} {min(total, 1)} {total}\n"]
    out += [f"2 1 3 {m}\n", _rows(1, np.asarray(mesh.quads).reshape(-1, 4))]
    next_tag = m + 1
    for k in range(len(names)):
        lines = edges[patches == k]
        out += [f"1 {k + 1} 1 {len(lines)}\n", _rows(next_tag, lines)]
        next_tag += len(lines)
    out.append("$EndElements\n")
    return "".join(out)


def write_msh(path: str | os.PathLike, mesh) -> None:
    """Write ``mesh`` as a Gmsh 4.1 ASCII file; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.msh``
    mesh : QuadMesh
    """
    text = msh_text(mesh)
    with atomic_path(path) as tmp:
        write_text(tmp, text)
