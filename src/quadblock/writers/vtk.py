"""VTK XML files: ``.vtu`` (the whole mesh) and ``.vtm`` (one structured ``.vts`` per block).

``.vtu``
    A ``vtkUnstructuredGrid`` of ``VTK_QUAD`` cells (z = 0). Cell data: ``block_id`` and the
    quality measures of :mod:`quadblock.quality` (``scaled_jacobian``, ``min_angle``,
    ``aspect_ratio``, ``signed_area``). The boundary patches are field data:
    ``patch_names`` (strings), ``boundary_edges`` ((k, 2) node indices, 0-based) and
    ``boundary_patches`` ((k,) index into ``patch_names``).
``.vtm``
    A ``vtkMultiBlockDataSet`` with two children: ``blocks``, one ``vtkStructuredGrid`` per
    layout block (from :attr:`QuadMesh.block_nodes`, with the same cell data), and ``patches``,
    one ``vtkPolyData`` of lines per boundary patch, each named after its patch. VTK writes the
    pieces in a folder named like the ``.vtm`` file without its extension, next to it.

Both need the ``vtk`` package (``pip install 'quadblock[vtk]'``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from quadblock.errors import InternalError, MissingDependencyError
from quadblock.writers import atomic_path


def _vtk():
    """The VTK classes used here, imported on first use."""
    try:
        from vtkmodules.util import numpy_support
        from vtkmodules.vtkCommonCore import vtkPoints, vtkStringArray
        from vtkmodules.vtkCommonDataModel import (
            VTK_QUAD,
            vtkCellArray,
            vtkCompositeDataSet,
            vtkMultiBlockDataSet,
            vtkPolyData,
            vtkStructuredGrid,
            vtkUnstructuredGrid,
        )
        from vtkmodules.vtkIOXML import (
            vtkXMLMultiBlockDataWriter,
            vtkXMLUnstructuredGridWriter,
        )
    except ImportError as exc:
        raise MissingDependencyError(
            "writing VTK files needs the vtk package: pip install 'quadblock[vtk]'"
        ) from exc
    return {
        "numpy_support": numpy_support,
        "vtkPoints": vtkPoints,
        "vtkStringArray": vtkStringArray,
        "VTK_QUAD": VTK_QUAD,
        "vtkCellArray": vtkCellArray,
        "vtkCompositeDataSet": vtkCompositeDataSet,
        "vtkMultiBlockDataSet": vtkMultiBlockDataSet,
        "vtkPolyData": vtkPolyData,
        "vtkStructuredGrid": vtkStructuredGrid,
        "vtkUnstructuredGrid": vtkUnstructuredGrid,
        "vtkXMLMultiBlockDataWriter": vtkXMLMultiBlockDataWriter,
        "vtkXMLUnstructuredGridWriter": vtkXMLUnstructuredGridWriter,
    }


def _points(v, xy: np.ndarray):
    """``vtkPoints`` of ``xy`` ((n, 2) float) at z = 0."""
    xyz = np.zeros((len(xy), 3))
    xyz[:, :2] = xy
    pts = v["vtkPoints"]()
    pts.SetData(v["numpy_support"].numpy_to_vtk(xyz, deep=True))
    return pts


def _array(v, name: str, values: np.ndarray):
    arr = v["numpy_support"].numpy_to_vtk(np.ascontiguousarray(values), deep=True)
    arr.SetName(name)
    return arr


def _cell_arrays(mesh, quality) -> dict[str, np.ndarray]:
    """``block_id`` and the quality measures, one value per quad."""
    if quality is None:
        from quadblock.quality import mesh_quality

        quality = mesh_quality(mesh)
    return {"block_id": np.asarray(mesh.block_ids, dtype=np.int32), **quality.measures()}


def _cells(v, conn: np.ndarray):
    """A ``vtkCellArray`` of equal-sized cells from ``conn`` ((m, k) int)."""
    cells = v["vtkCellArray"]()
    k = conn.shape[1] if conn.ndim == 2 else 0
    offsets = np.arange(0, (len(conn) + 1) * k, max(k, 1), dtype=np.int64)[: len(conn) + 1]
    cells.SetData(
        v["numpy_support"].numpy_to_vtkIdTypeArray(offsets, deep=True),
        v["numpy_support"].numpy_to_vtkIdTypeArray(
            np.ascontiguousarray(conn, dtype=np.int64).ravel(), deep=True
        ),
    )
    return cells


def unstructured_grid(mesh, quality=None):
    """The mesh as a ``vtkUnstructuredGrid`` (see the module docstring)."""
    v = _vtk()
    grid = v["vtkUnstructuredGrid"]()
    grid.SetPoints(_points(v, mesh.points))
    grid.SetCells(v["VTK_QUAD"], _cells(v, mesh.quads))
    for name, values in _cell_arrays(mesh, quality).items():
        grid.GetCellData().AddArray(_array(v, name, values))
    names = v["vtkStringArray"]()
    names.SetName("patch_names")
    for patch in mesh.patch_names:
        names.InsertNextValue(patch)
    field = grid.GetFieldData()
    field.AddArray(names)
    field.AddArray(_array(v, "boundary_edges", np.asarray(mesh.boundary_edges, np.int64)))
    field.AddArray(_array(v, "boundary_patches", np.asarray(mesh.boundary_patches, np.int64)))
    return grid


def write_vtu(path: str | os.PathLike, mesh, quality=None) -> None:
    """Write ``mesh`` as a VTK XML unstructured grid; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.vtu``
    mesh : QuadMesh
    quality : QualityReport, optional
        The measures to store as cell data; computed when not given.
    """
    v = _vtk()
    grid = unstructured_grid(mesh, quality)
    with atomic_path(path) as tmp:
        writer = v["vtkXMLUnstructuredGridWriter"]()
        writer.SetFileName(str(tmp))
        writer.SetInputData(grid)
        _run(writer, tmp)


def _run(writer, target) -> None:
    # zlib at level 1: the same file size as VTK's default level 5 to 0.3 % on our meshes,
    # and 2.5 times faster (1.3 s against 3.4 s for 10^6 quads); any VTK reader reads it.
    writer.SetCompressionLevel(1)
    if writer.Write() != 1:
        raise OSError(f"VTK could not write {target}")


def _quads_of_cells(mesh, grid: np.ndarray) -> np.ndarray:
    """Quad index of each cell of a block node grid, cells ``i`` fastest: ``(nj * ni,)`` int.

    A structured cell ``[j, i]`` is the quad that has the directed edge
    ``grid[j, i] -> grid[j, i + 1]``: in a counter-clockwise conforming mesh only one does.
    """
    n = max(mesh.n_points, 1)
    q = mesh.quads
    keys = (q * n + np.roll(q, -1, axis=1)).ravel()
    owner = np.repeat(np.arange(len(q)), 4)
    order = np.argsort(keys)
    wanted = (grid[:-1, :-1] * n + grid[:-1, 1:]).ravel()
    at = np.clip(np.searchsorted(keys[order], wanted), 0, max(len(keys) - 1, 0))
    found = keys[order][at] == wanted
    if not found.all():
        raise InternalError("a block cell has no counter-clockwise quad in the mesh")
    return owner[order][at]


def structured_grids(mesh, quality=None) -> list:
    """One ``vtkStructuredGrid`` per block, with the cell data of its quads."""
    v = _vtk()
    arrays = _cell_arrays(mesh, quality)
    out = []
    for grid_nodes in mesh.block_nodes:
        nj, ni = grid_nodes.shape[0] - 1, grid_nodes.shape[1] - 1
        sg = v["vtkStructuredGrid"]()
        sg.SetDimensions(ni + 1, nj + 1, 1)
        # VTK's point order is i fastest, which is the row-major order of [j, i].
        sg.SetPoints(_points(v, mesh.points[grid_nodes.ravel()]))
        cells = _quads_of_cells(mesh, grid_nodes)
        for name, values in arrays.items():
            sg.GetCellData().AddArray(_array(v, name, np.asarray(values)[cells]))
        out.append(sg)
    return out


def patch_polydata(mesh) -> list[tuple[str, object]]:
    """``(name, vtkPolyData)`` of the boundary lines of each patch (points of the whole mesh)."""
    v = _vtk()
    out = []
    for k, name in enumerate(mesh.patch_names):
        lines = np.asarray(mesh.boundary_edges)[np.asarray(mesh.boundary_patches) == k]
        used, inverse = np.unique(lines, return_inverse=True)
        poly = v["vtkPolyData"]()
        poly.SetPoints(_points(v, mesh.points[used]))
        poly.SetLines(_cells(v, inverse.reshape(-1, 2)))
        out.append((name, poly))
    return out


def multiblock(mesh, quality=None):
    """The ``vtkMultiBlockDataSet`` written to ``.vtm`` (see the module docstring)."""
    v = _vtk()
    name_key = v["vtkCompositeDataSet"].NAME()
    blocks = v["vtkMultiBlockDataSet"]()
    for b, sg in enumerate(structured_grids(mesh, quality)):
        blocks.SetBlock(b, sg)
        blocks.GetMetaData(b).Set(name_key, f"block_{b + 1}")
    patches = v["vtkMultiBlockDataSet"]()
    for k, (name, poly) in enumerate(patch_polydata(mesh)):
        patches.SetBlock(k, poly)
        patches.GetMetaData(k).Set(name_key, name)
    root = v["vtkMultiBlockDataSet"]()
    root.SetBlock(0, blocks)
    root.GetMetaData(0).Set(name_key, "blocks")
    root.SetBlock(1, patches)
    root.GetMetaData(1).Set(name_key, "patches")
    return root


@contextmanager
def _atomic_file_and_folder(path: Path):
    """Yield a temporary ``.vtm`` path in a scratch folder; move it and its folder into place.

    VTK writes ``name.vtm`` and a folder ``name/`` of pieces that the ``.vtm`` names by relative
    path. Both are written in a scratch folder next to ``path``; only when VTK succeeded is an
    old ``name/`` moved away, the new one moved in, then the ``.vtm`` renamed over the old one.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        yield scratch / path.name
        folder, new_folder = path.with_suffix(""), scratch / path.stem
        old = None
        if folder.exists():
            old = scratch / ".old"
            os.replace(folder, old)
        if new_folder.exists():
            os.replace(new_folder, folder)
        os.replace(scratch / path.name, path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def write_vtm(path: str | os.PathLike, mesh, quality=None) -> None:
    """Write ``mesh`` as a multiblock of structured grids, one per block, and patch lines.

    Parameters
    ----------
    path : path ending in ``.vtm``
        The pieces go in the folder ``path`` without its suffix.
    mesh : QuadMesh
        With ``block_nodes``.
    quality : QualityReport, optional
    """
    v = _vtk()
    root = multiblock(mesh, quality)
    with _atomic_file_and_folder(Path(path)) as tmp:
        writer = v["vtkXMLMultiBlockDataWriter"]()
        writer.SetFileName(str(tmp))
        writer.SetInputData(root)
        _run(writer, tmp)
