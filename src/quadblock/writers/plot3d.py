"""Plot3D grid files (``.p3d``, ``.xyz``): multi-block, 2D, formatted ASCII.

Layout of the file (the whole-multi-block form that NASA's tools and VTK's
``vtkMultiBlockPLOT3DReader`` read with *MultiGrid* and *TwoDimensionalGeometry* on)::

    nblocks
    ni_1 nj_1
    ...
    ni_nblocks nj_nblocks
    x of block 1 (i fastest), then y of block 1
    x of block 2, then y of block 2
    ...

One block per layout block, from :attr:`QuadMesh.block_nodes`: ``ni`` and ``nj`` count nodes.

Plot3D has no place for names, so the boundary patches (and the block-to-block interfaces)
go in a companion JSON file next to the grid, ``<grid>.patches.json``::

    {"format": "quadblock-plot3d-patches", "version": 1, "grid": "wing.p3d",
     "blocks": [[ni, nj], ...], "patch_types": {"wall": "wall", ...},
     "patches": [{"name": "wall", "block": 1, "face": "jmin", "range": [[1, 9], [1, 1]]}, ...],
     "interfaces": [{"block": 1, "face": "imax", "range": ..., "donor": 2,
                     "donor_face": "imin", "donor_range": ...}, ...]}

Blocks and index ranges are 1-based and inclusive (``[[i0, i1], [j0, j1]]``), as in Plot3D.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from quadblock.patches import patch_type_table
from quadblock.writers import atomic_path, table
from quadblock.writers.structured import face_range, face_runs
from quadblock.writers.transaction import write_text

PATCH_FORMAT = "quadblock-plot3d-patches"
PATCH_FORMAT_VERSION = 1
_PER_LINE = 4


def patch_file(path: str | os.PathLike) -> Path:
    """The companion patch file of the grid file ``path``."""
    path = Path(path)
    return path.with_name(path.name + ".patches.json")


def _values(values: np.ndarray) -> str:
    """Numbers ``_PER_LINE`` to a line, with every digit a float64 has."""
    whole = len(values) - len(values) % _PER_LINE
    text = table(" ".join(["%.17g"] * _PER_LINE) + "\n", values[:whole].reshape(-1, _PER_LINE))
    if whole < len(values):
        text += table(" ".join(["%.17g"] * (len(values) - whole)) + "\n", values[None, whole:])
    return text


def plot3d_text(mesh) -> str:
    """The grid file's text."""
    blocks = mesh.block_nodes
    parts = [f"{len(blocks)}\n"]
    parts += [f"{g.shape[1]} {g.shape[0]}\n" for g in blocks]
    for grid in blocks:
        xy = mesh.points[grid.ravel()]  # row-major [j, i]: i fastest
        parts.append(_values(xy[:, 0]))
        parts.append(_values(xy[:, 1]))
    return "".join(parts)


def patches_document(mesh, grid_name: str = "") -> dict:
    """The companion file's content (see the module docstring)."""
    patches, interfaces = [], []
    for run in face_runs(mesh):
        grid = mesh.block_nodes[run.block]
        entry = {
            "block": run.block + 1,
            "face": run.face,
            "range": face_range(grid, run.face, run.first, run.last).tolist(),
        }
        if run.is_boundary:
            patches.append({"name": mesh.patch_names[run.patch], **entry})
        else:
            donor_grid = mesh.block_nodes[run.donor]
            lo, hi = sorted((run.donor_first, run.donor_last))
            donor_range = face_range(donor_grid, run.donor_face, lo, hi)
            if run.donor_first > run.donor_last:
                donor_range = donor_range[:, ::-1]
            interfaces.append(
                {
                    **entry,
                    "donor": run.donor + 1,
                    "donor_face": run.donor_face,
                    "donor_range": donor_range.tolist(),
                }
            )
    return {
        "format": PATCH_FORMAT,
        "version": PATCH_FORMAT_VERSION,
        "grid": grid_name,
        "blocks": [[int(g.shape[1]), int(g.shape[0])] for g in mesh.block_nodes],
        "patch_names": list(mesh.patch_names),
        "patch_types": patch_type_table(mesh),
        "patches": patches,
        "interfaces": interfaces,
    }


def write_plot3d(path: str | os.PathLike, mesh, patches: bool = True) -> None:
    """Write ``mesh`` as a 2D multi-block formatted Plot3D grid (and its patch file).

    Parameters
    ----------
    path : path ending in ``.p3d`` or ``.xyz``
    mesh : QuadMesh
        With ``block_nodes``.
    patches : bool
        Also write :func:`patch_file` ``(path)``. Both files appear whole or neither does.
    """
    path = Path(path)
    text = plot3d_text(mesh)
    if not patches:
        with atomic_path(path) as tmp:
            write_text(tmp, text, encoding="ascii")
        return
    doc = patches_document(mesh, path.name)
    with atomic_path(path) as tmp_grid, atomic_path(patch_file(path)) as tmp_patches:
        write_text(tmp_grid, text, encoding="ascii")
        write_text(tmp_patches, _dump(doc))


def _dump(doc: dict) -> str:
    """JSON with one list item a line: readable, and diffs line by line."""
    lines = []
    for key, value in doc.items():
        if isinstance(value, list) and value:
            items = ",\n".join(f"  {json.dumps(item)}" for item in value)
            lines.append(f" {json.dumps(key)}: [\n{items}\n ]")
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
