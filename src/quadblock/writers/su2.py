"""SU2's native mesh format (``.su2``): the quads, the nodes, one marker per boundary patch.

The file follows the rules of SU2's mesh reader (``CSU2ASCIIMeshReaderFVM``):

* ``NDIME= 2``;
* ``NELEM= m``, then one line per element: the VTK type (9, a quad), its nodes
  counter-clockwise, and the element's index;
* ``NPOIN= n``, then one line per node: ``x y`` and the node's index;
* ``NMARK= p``, then per marker ``MARKER_TAG= name``, ``MARKER_ELEMS= k`` and ``k`` lines of
  boundary elements: the VTK type (3, a line) and its two nodes.

Indices are 0-based. A marker tag is the patch name with blanks and ``=`` replaced by ``_``
(SU2 splits the line there), made distinct; patches with no edge get no marker. meshio's su2
writer is not used: it writes one marker per cell block, not per patch.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence

import numpy as np

from quadblock.writers import atomic_path, distinct_names

VTK_LINE = 3
VTK_QUAD = 9


def marker_tags(names: Sequence[str]) -> list[str]:
    """Marker tags SU2 can read back as one word each, distinct, in the order of ``names``.

    Examples
    --------
    >>> marker_tags(["far field", "wall", "wall=2", "far_field"])
    ['far_field', 'wall', 'wall_2', 'far_field_2']
    """
    return distinct_names(re.sub(r"[\s=%]+", "_", name.strip()) or "boundary" for name in names)


def _rows(array: np.ndarray, fmt: str) -> str:
    """``array`` ((k, c)) as text, one row a line, each row ending with its index."""
    table = np.column_stack([array, np.arange(len(array))])
    return "".join(fmt % tuple(row) + "\n" for row in table.tolist())


def su2_text(mesh) -> str:
    """The text of the ``.su2`` file of ``mesh`` (module docstring)."""
    quads = np.asarray(mesh.quads, dtype=np.int64)
    parts = [
        "% Written by quadblock: a 2D block-structured all-quad mesh\n",
        "NDIME= 2\n",
        f"NELEM= {len(quads)}\n",
        _rows(np.column_stack([np.full(len(quads), VTK_QUAD), quads]), "%d %d %d %d %d %d"),
        f"NPOIN= {mesh.n_points}\n",
    ]
    points = np.asarray(mesh.points, dtype=float)
    parts.append(_rows(points, "%.17g %.17g %d"))
    used = [k for k in range(len(mesh.patch_names)) if (mesh.boundary_patches == k).any()]
    tags = marker_tags([mesh.patch_names[k] for k in used])
    parts.append(f"NMARK= {len(used)}\n")
    for k, tag in zip(used, tags, strict=True):
        edges = np.asarray(mesh.boundary_edges[mesh.boundary_patches == k], dtype=np.int64)
        parts += [f"MARKER_TAG= {tag}\n", f"MARKER_ELEMS= {len(edges)}\n"]
        parts.append("".join(f"{VTK_LINE} {a} {b}\n" for a, b in edges.tolist()))
    return "".join(parts)


def write_su2(path: str | os.PathLike, mesh) -> None:
    """Write ``mesh`` as an SU2 mesh file; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.su2``
    mesh : QuadMesh
    """
    text = su2_text(mesh)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
