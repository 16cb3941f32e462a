"""Mesh writers by file format: :func:`write_mesh` picks one from the path.

=============== =================================== ============================================
format          path                                module, optional dependency
=============== =================================== ============================================
``vtu``         ``*.vtu``                           :mod:`.vtk`
``vtm``         ``*.vtm`` (+ folder of ``.vts``)    :mod:`.vtk`
``gmsh``        ``*.msh`` (format 4.1)              :mod:`.gmsh_msh`
``plot3d``      ``*.p3d``, ``*.xyz``                :mod:`.plot3d` (+ ``*.patches.json``)
``cgns``        ``*.cgns``                          :mod:`.cgns`, ``quadblock[cgns]`` (pyCGNS)
``abaqus``      ``*.inp``                           :mod:`.abaqus`
``blockmesh``   a name ending in ``blockMeshDict``  :mod:`.openfoam` (needs the layout)
``openfoam``    ``DIR/*.foam``                      :mod:`.openfoam_case`: the case in ``DIR``
``su2``         ``*.su2``                           :mod:`.su2`
=============== =================================== ============================================

Only CGNS needs a package beyond the core install. Each format changes patch names its own way
to fit its rules (:func:`written_names`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from quadblock.errors import InputError, OptionError
from quadblock.meshing.extrude import Wedge, end_names

#: Format name -> the path endings it is chosen by.
FORMATS: dict[str, tuple[str, ...]] = {
    "vtu": (".vtu",),
    "vtm": (".vtm",),
    "gmsh": (".msh",),
    "plot3d": (".p3d", ".xyz"),
    "cgns": (".cgns",),
    "abaqus": (".inp",),
    "blockmesh": ("blockMeshDict",),
    "openfoam": (".foam",),
    "su2": (".su2",),
}


#: Formats written block by block, from ``QuadMesh.block_nodes``.
STRUCTURED = ("vtm", "plot3d", "cgns")


def require(fmt: str) -> None:
    """Import what format ``fmt`` needs beyond the core install, or say what to install.

    Raises
    ------
    MissingDependencyError
        Naming the extra to install.
    """
    if fmt == "cgns":
        from quadblock.writers.cgns import pycgns

        pycgns()


def files_of(path: str | os.PathLike) -> list[Path]:
    """Every file that writing ``path`` makes or replaces (a Plot3D grid's patch file, ...)."""
    path = Path(path)
    if format_of(path) == "plot3d":
        from quadblock.writers.plot3d import patch_file

        return [path, patch_file(path)]
    return [path]


def folders_of(path: str | os.PathLike) -> list[Path]:
    """Every folder that writing ``path`` replaces whole (a ``.vtm``'s pieces)."""
    path = Path(path)
    return [path.with_suffix("")] if format_of(path) == "vtm" else []


def written_names(fmt: str, mesh, layout=None, extrusion=None) -> list[str]:
    """The name each of ``mesh.patch_names`` gets in a file of format ``fmt`` (extruded or
    turned by ``extrusion``, whose end patches' names are taken).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> mesh = SimpleNamespace(patch_names=("wall", 'say "hi"'), block_ids=[0])
    >>> written_names("gmsh", mesh), written_names("abaqus", mesh)
    (['wall', 'say _hi_'], ['wall', 'say__hi_'])
    """
    names = list(mesh.patch_names)
    if fmt in ("vtu", "vtm"):
        from quadblock.writers.vtk import vtk_names

        return vtk_names(names)
    if fmt == "gmsh":
        from quadblock.writers.gmsh_msh import msh_names

        return msh_names(names, ends=end_names(extrusion))
    if fmt == "cgns":
        from quadblock.writers.cgns import cgns_names

        return cgns_names(names, n_blocks=mesh.n_blocks, ends=end_names(extrusion))
    if fmt == "abaqus":
        from quadblock.writers.abaqus import patch_set_names

        return patch_set_names(mesh)
    if fmt in ("blockmesh", "openfoam"):
        from quadblock.writers.openfoam import end_patches, foam_names, foam_patch_names

        # A case's polyMesh is named by foam_names, as a blockMeshDict without the layout.
        if layout is None or fmt == "openfoam":
            return foam_names(names, reserved=[name for name, _ in end_patches(extrusion)])
        written = foam_patch_names(layout, extrusion)
        return [written.get(name, name) for name in names]
    return names


def format_of(path: str | os.PathLike) -> str:
    """The format name that ``path`` asks for.

    Raises
    ------
    OptionError
        For a path no writer knows, listing the known endings.

    Examples
    --------
    >>> format_of("out/case/system/blockMeshDict"), format_of("wing.XYZ")
    ('blockmesh', 'plot3d')
    """
    name = Path(path).name
    if name.endswith("blockMeshDict"):
        return "blockmesh"
    suffix = Path(name).suffix.lower()
    for fmt, endings in FORMATS.items():
        if suffix in endings:
            return fmt
    known = ", ".join(e for endings in FORMATS.values() for e in endings)
    raise OptionError(f"{path}: no mesh writer for this file name (known: {known})")


def check_mesh(mesh) -> None:
    """Refuse a mesh whose arrays do not fit together, before any file is opened.

    Raises
    ------
    InputError
        Naming the first element, edge or block that points outside the mesh.
    """
    n = mesh.n_points
    if not np.isfinite(mesh.points).all():
        node = int(np.flatnonzero(~np.isfinite(mesh.points).all(axis=1))[0])
        raise InputError(f"mesh: node {node} has a coordinate that is not a finite number")
    for what, array in (("quad", mesh.quads), ("boundary edge", mesh.boundary_edges)):
        outside = (array < 0) | (array >= n)
        if outside.any():
            row = int(np.flatnonzero(outside.any(axis=1))[0])
            node = int(array[row][outside[row]][0])
            raise InputError(f"mesh: {what} {row} names node {node}, but there are {n} nodes")
    if len(mesh.block_ids) != mesh.n_quads:
        raise InputError(f"mesh: {len(mesh.block_ids)} block ids for {mesh.n_quads} quads")
    for b, grid in enumerate(mesh.block_nodes):
        if grid.ndim != 2 or min(grid.shape) < 2 or grid.min() < 0 or grid.max() >= n:
            raise InputError(f"mesh: the node grid of block {b} is not a grid of mesh nodes")
    patches = mesh.boundary_patches
    if len(patches) != len(mesh.boundary_edges):
        raise InputError(
            f"mesh: {len(patches)} patch indices for {len(mesh.boundary_edges)} boundary edges"
        )
    count = len(mesh.patch_names)
    bad = np.flatnonzero((patches < 0) | (patches >= count))
    if len(bad):
        k = int(bad[0])
        raise InputError(
            f"mesh: boundary edge {k} is in patch {int(patches[k])}, "
            f"but there are {count} patch name{'s' if count != 1 else ''}"
        )


#: The formats that write a mesh extruded into hexahedra (``--extrude``).
EXTRUDED = ("vtu", "gmsh", "cgns", "openfoam", "blockmesh")


def check_extrusion(fmt: str, extrusion, path) -> None:
    """Refuse (OptionError) an extruded mesh in a format that writes 2D meshes only, or a
    wedge in anything but OpenFOAM's."""
    if isinstance(extrusion, Wedge) and fmt not in ("openfoam", "blockmesh"):
        raise OptionError(f"{path}: --wedge writes blockMeshDict and OpenFOAM cases, not {fmt}")
    if extrusion is not None and fmt not in EXTRUDED:
        raise OptionError(
            f"{path}: --extrude writes .vtu, .msh, .cgns, blockMeshDict and OpenFOAM cases, "
            f"not {fmt}"
        )


def write_mesh(
    path: str | os.PathLike,
    mesh,
    layout=None,
    quality=None,
    file_format: str | None = None,
    intervals=None,
    extrusion=None,
) -> None:
    """Write ``mesh`` in the format its path names; the file appears whole or not at all.

    Parameters
    ----------
    path : str or PathLike
    mesh : QuadMesh
    layout : BlockLayout, optional
        Needed for ``blockMeshDict`` (blockMesh meshes the layout's blocks itself; the cell
        counts and their grading along each layout edge are read off ``mesh``); an OpenFOAM
        case (``.foam``)
        gets a ``blockMeshDict`` when it is given.
    quality : QualityReport, optional
        Stored as cell data by the VTK formats; computed there when not given.
    file_format : str, optional
        One of :data:`FORMATS`, to override the choice by file name.
    intervals : sequence of int, optional
        Cells along each layout edge, for ``blockMeshDict`` (default: read off ``mesh``).
    extrusion : Extrusion or Wedge, optional
        Write the mesh extruded into hexahedra (:mod:`quadblock.meshing.extrude`): the
        formats of :data:`EXTRUDED` only; or, a ``Wedge``, turned about the x axis into an
        axisymmetric OpenFOAM case or blockMeshDict.

    Raises
    ------
    OptionError
        Unknown file name or format.
    InputError
        A mesh whose arrays do not fit together (:func:`check_mesh`), ``blockMeshDict``
        without a layout, or a layout that does not match the mesh.
    MissingDependencyError
        When the format's optional dependency is not installed (an input error).
    OutputError
        When the file cannot be written (permissions, a folder in the way, a full disk),
        naming ``path``; nothing is left behind.
    """
    fmt = _format(path, file_format)
    require(fmt)
    check_extrusion(fmt, extrusion, path)
    check_mesh(mesh)
    if fmt in STRUCTURED and mesh.n_blocks == 0:
        raise InputError(f"{path}: the {fmt} format writes blocks, and the mesh has no block_nodes")
    if fmt == "blockmesh":
        _write_blockmeshdict(path, mesh, layout, intervals=intervals, extrusion=extrusion)
    else:
        _write_format(fmt, path, mesh, layout=layout, quality=quality, extrusion=extrusion)


def _format(path: str | os.PathLike, file_format: str | None) -> str:
    """``file_format`` checked, or the format ``path`` names when it is None."""
    if file_format is None:
        return format_of(path)
    if file_format in FORMATS:
        return file_format
    raise OptionError(f"unknown mesh format {file_format!r} (known: {', '.join(FORMATS)})")


def _write_format(fmt: str, path, mesh, *, layout, quality, extrusion) -> None:
    """Write ``mesh`` with the writer of ``fmt``, any format but ``blockmesh``."""
    if fmt == "vtu":
        from quadblock.writers.vtk import write_vtu

        write_vtu(path, mesh, quality, extrusion)
    elif fmt == "vtm":
        from quadblock.writers.vtk import write_vtm

        write_vtm(path, mesh, quality)
    elif fmt == "gmsh":
        from quadblock.writers.gmsh_msh import write_msh

        write_msh(path, mesh, extrusion)
    elif fmt == "plot3d":
        from quadblock.writers.plot3d import write_plot3d

        write_plot3d(path, mesh)
    elif fmt == "cgns":
        from quadblock.writers.cgns import write_cgns

        write_cgns(path, mesh, extrusion)
    elif fmt == "abaqus":
        from quadblock.writers.abaqus import write_abaqus

        write_abaqus(path, mesh)
    elif fmt == "su2":
        from quadblock.writers.su2 import write_su2

        write_su2(path, mesh)
    else:
        from quadblock.writers.openfoam_case import write_case

        write_case(path, mesh, layout, extrusion=extrusion)


def _write_blockmeshdict(path, mesh, layout, *, intervals, extrusion) -> None:
    if layout is None:
        raise InputError(f"{path}: a blockMeshDict is written from the block layout; pass it")
    from quadblock.patches import patch_type_table
    from quadblock.writers.openfoam import (
        fractions_from_mesh,
        intervals_from_mesh,
        write_blockmeshdict,
    )

    if intervals is None:
        intervals = intervals_from_mesh(layout, mesh)
    types = patch_type_table(mesh)
    # The mesh's own spacing along every edge (graded, or evened by the smoothing).
    fractions = fractions_from_mesh(layout, mesh, intervals)
    write_blockmeshdict(
        path, layout, intervals, extrusion=extrusion, patch_types=types, fractions=fractions
    )
