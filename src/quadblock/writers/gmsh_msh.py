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

from quadblock.meshing.extrude import end_names
from quadblock.writers import atomic_path, distinct_names, table, type_groups
from quadblock.writers.transaction import write_text

#: Name of the physical surface holding every quad.
SURFACE_GROUP = "domain"
#: Longest physical name, in bytes: gmsh reads names into a fixed buffer of 256 bytes.
NAME_BYTES = 200

_UNSAFE = re.compile(r'["\\\x00-\x1f\x7f]')


def msh_names(names, reserved=(SURFACE_GROUP,), ends=()) -> list[str]:
    """Physical names gmsh and meshio read back unchanged, distinct from each other and from
    ``ends``, the end patches' names of an extruded mesh (reserved, as in every format)."""
    cleaned = []
    for name in names:
        clean = _UNSAFE.sub("_", name).strip() or "patch"
        # Cut to NAME_BYTES less room for a suffix, on a character boundary.
        cleaned.append(clean.encode("utf-8")[: NAME_BYTES - 8].decode("utf-8", "ignore"))
    return distinct_names(cleaned, taken=[*reserved, *ends])


def _bounds(points: np.ndarray) -> str:
    xyz = np.zeros((len(points), 3))
    xyz[:, : points.shape[1]] = points
    lo, hi = (xyz.min(axis=0), xyz.max(axis=0)) if len(xyz) else (np.zeros(3), np.zeros(3))
    return " ".join(repr(float(v)) for v in (*lo, *hi))


def _rows(first_tag: int, conn: np.ndarray) -> str:
    table_ = np.column_stack([np.arange(first_tag, first_tag + len(conn)), conn + 1])
    return table(" ".join(["%d"] * table_.shape[1]) + "\n", table_) if len(conn) else ""


#: Gmsh element type of a cell of dimension 1, 2 and 3 (line, quadrangle, hexahedron).
_ELEMENT_TYPE = {1: 1, 2: 3, 3: 5}


def _msh(points, cells, boundary, *, type_of: dict[int, str]) -> str:
    """A ``.msh`` 4.1 text: one entity of the cells' dimension holding ``cells`` and every
    node, one entity a dimension lower per ``(name, elements)`` of ``boundary``, a physical
    group per boundary entity, one for the domain, and one per name in ``type_of`` (boundary
    entity -> the name of its type's group)."""
    dim = 2 if cells.shape[1] == 4 else 3
    n, m, b = len(points), len(cells), len(boundary)
    groups = list(dict.fromkeys(type_of.values()))
    tag_of = {name: b + 2 + g for g, name in enumerate(groups)}
    out = ["$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", f"$PhysicalNames\n{b + 1 + len(groups)}\n"]
    out += [f'{dim - 1} {k + 1} "{name}"\n' for k, (name, _) in enumerate(boundary)]
    out.append(f'{dim} {b + 1} "{SURFACE_GROUP}"\n')
    out += [f'{dim - 1} {tag_of[name]} "{name}"\n' for name in groups]
    counts = [0, 0, 0, 0]
    counts[dim - 1], counts[dim] = b, 1
    out += ["$EndPhysicalNames\n", "$Entities\n", " ".join(map(str, counts)) + "\n"]
    for k, (_, elements) in enumerate(boundary):
        tags = f"2 {k + 1} {tag_of[type_of[k]]}" if k in type_of else f"1 {k + 1}"
        out.append(f"{k + 1} {_bounds(points[np.unique(elements)])} {tags} 0\n")
    bounding = " ".join(str(k + 1) for k in range(b))
    out.append(f"1 {_bounds(points)} 1 {b + 1} {b} {bounding}\n$EndEntities\n")
    out += ["$Nodes\n", f"1 {n} {min(n, 1)} {n}\n", f"{dim} 1 0 {n}\n"]
    out.append(table("%d\n", np.arange(1, n + 1).reshape(-1, 1)))
    xyz = np.zeros((n, 3))
    xyz[:, : points.shape[1]] = points
    out.append(table("%r %r %r\n", xyz))
    out.append("$EndNodes\n")
    total = m + sum(len(e) for _, e in boundary)
    out += ["$Elements\n", f"{b + 1} {total} {min(total, 1)} {total}\n"]
    out += [f"{dim} 1 {_ELEMENT_TYPE[dim]} {m}\n", _rows(1, cells)]
    next_tag = m + 1
    for k, (_, elements) in enumerate(boundary):
        out += [f"{dim - 1} {k + 1} {_ELEMENT_TYPE[dim - 1]} {len(elements)}\n"]
        out.append(_rows(next_tag, elements))
        next_tag += len(elements)
    out.append("$EndElements\n")
    return "".join(out)


def msh_text(mesh, extrusion=None) -> str:
    """The ``.msh`` file's text (see the module docstring): the quads, or with ``extrusion``
    (:mod:`quadblock.meshing.extrude`) the hexahedra, their boundary quads per patch and the
    ``front`` and ``back`` ends."""
    ends = end_names(extrusion)
    names = [*msh_names(mesh.patch_names, ends=ends), *ends]
    groups = type_groups(mesh, [*names, SURFACE_GROUP])
    type_of = {k: group.name for group in groups for k in group.patches}
    patches = np.asarray(mesh.boundary_patches)
    if extrusion is None:
        edges = np.asarray(mesh.boundary_edges).reshape(-1, 2)
        boundary = [(name, edges[patches == k]) for k, name in enumerate(names)]
        cells = np.asarray(mesh.quads).reshape(-1, 4)
        return _msh(np.asarray(mesh.points, dtype=float), cells, boundary, type_of=type_of)
    from quadblock.meshing.extrude import extruded

    hexes = extruded(mesh, extrusion)
    boundary = [(name, hexes.side_faces[hexes.side_patches == k]) for k, name in enumerate(names)]
    boundary[-2:] = [(names[-2], hexes.front), (names[-1], hexes.back)]
    return _msh(hexes.points, hexes.hexes, boundary, type_of=type_of)


def write_msh(path: str | os.PathLike, mesh, extrusion=None) -> None:
    """Write ``mesh`` as a Gmsh 4.1 ASCII file; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.msh``
    mesh : QuadMesh
    extrusion : Extrusion, optional
        Write the mesh extruded into hexahedra.
    """
    text = msh_text(mesh, extrusion)
    with atomic_path(path) as tmp:
        write_text(tmp, text)
