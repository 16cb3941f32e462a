"""Gmsh ``.msh`` files (format 4.1), written through the gmsh Python API.

The mesh goes into a fresh gmsh model: one discrete surface holding every node and the quads
(element type 3), one discrete curve per boundary patch holding its line elements (type 1), a
physical curve named after each patch and a physical surface named ``domain``. Node tags are
the mesh's node indices plus one; quads are tagged ``1..m`` in mesh order, lines after them.

gmsh keeps global state: a session the caller already opened is left open, with its current
model and the options touched here restored. Needs gmsh (``pip install 'quadblock[cad]'``).
"""

from __future__ import annotations

import itertools
import os

import numpy as np

from quadblock.errors import InputError, MissingDependencyError
from quadblock.writers import atomic_path

#: Name of the physical surface holding every quad.
SURFACE_GROUP = "domain"

_counter = itertools.count()


def _gmsh():
    try:
        import gmsh
    except ImportError as exc:  # pragma: no cover - gmsh is a test dependency
        raise MissingDependencyError(
            "writing .msh files needs gmsh: pip install 'quadblock[cad]'"
        ) from exc
    return gmsh


def write_msh(path: str | os.PathLike, mesh) -> None:
    """Write ``mesh`` as a Gmsh 4.1 ASCII file; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.msh``
    mesh : QuadMesh
    """
    gmsh = _gmsh()
    opened_here = not gmsh.isInitialized()
    if opened_here:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    previous_model = None if opened_here else gmsh.model.getCurrent()
    options = ("General.Terminal", "General.Verbosity", "Mesh.MshFileVersion", "Mesh.Binary")
    saved = {name: gmsh.option.getNumber(name) for name in options}
    model = f"quadblock-export-{os.getpid()}-{next(_counter)}"
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(model)
        _fill_model(gmsh, mesh)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 0)
        with atomic_path(path) as tmp:
            gmsh.write(str(tmp))
    finally:
        if model in gmsh.model.list():
            gmsh.model.setCurrent(model)
            gmsh.model.remove()
        for name, value in saved.items():
            gmsh.option.setNumber(name, value)
        if opened_here:
            gmsh.finalize()
        elif previous_model:
            gmsh.model.setCurrent(previous_model)


def _fill_model(gmsh, mesh) -> None:
    n, m = mesh.n_points, mesh.n_quads
    patches = np.asarray(mesh.boundary_patches)
    if len(patches) and not 0 <= patches.min() <= patches.max() < len(mesh.patch_names):
        # gmsh would drop those edges without a word.
        raise InputError(
            f"mesh: a boundary edge names patch {int(patches.max())}, "
            f"but there are {len(mesh.patch_names)} patch names"
        )
    surface = gmsh.model.addDiscreteEntity(2)
    xyz = np.zeros((n, 3))
    xyz[:, :2] = mesh.points
    gmsh.model.mesh.addNodes(2, surface, np.arange(1, n + 1), xyz.ravel())
    gmsh.model.mesh.addElementsByType(
        surface, 3, np.arange(1, m + 1), (np.asarray(mesh.quads) + 1).ravel()
    )
    next_tag = m + 1
    edges = np.asarray(mesh.boundary_edges)
    for k, name in enumerate(mesh.patch_names):
        lines = edges[patches == k]
        curve = gmsh.model.addDiscreteEntity(1)
        tags = np.arange(next_tag, next_tag + len(lines))
        next_tag += len(lines)
        gmsh.model.mesh.addElementsByType(curve, 1, tags, (lines + 1).ravel())
        gmsh.model.addPhysicalGroup(1, [curve], name=name)
    gmsh.model.addPhysicalGroup(2, [surface], name=SURFACE_GROUP)
