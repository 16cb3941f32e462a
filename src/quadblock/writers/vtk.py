"""VTK XML files: ``.vtu`` (the whole mesh) and ``.vtm`` (one structured ``.vts`` per block).

Written here, without the vtk package: the XML formats are small and documented ("VTK File
Formats", XML section), and writing them needs only numpy, zlib and base64. Every data array
is ``format="binary"``, zlib-compressed the way ``vtkZLibDataCompressor`` does it (a UInt64
header of block sizes, then the blocks, each base64-encoded on its own), which both VTK and
meshio read.

``.vtu``
    An ``UnstructuredGrid`` of ``VTK_QUAD`` cells (z = 0). Cell data: ``block_id`` and the
    quality measures of :mod:`quadblock.quality` (``scaled_jacobian``, ``min_angle``,
    ``aspect_ratio``, ``signed_area``). The boundary patches are field data:
    ``boundary_edges`` ((k, 2) node indices, 0-based), ``boundary_patches`` ((k,) patch
    index), one array ``patch:<name>`` per patch holding its index, and ``patch_types``, each
    patch's type as its index in :data:`PATCH_TYPE_CODES` (wall, patch, symmetryPlane, inlet,
    outlet). (A ``String`` array
    of names is what VTK itself would write, but meshio cannot read that type.)
``.vtm``
    A ``vtkMultiBlockDataSet`` with two children: ``blocks``, one ``StructuredGrid`` (``.vts``)
    per layout block (from :attr:`QuadMesh.block_nodes`, with the same cell data), and
    ``patches``, one ``UnstructuredGrid`` of ``VTK_LINE`` cells (``.vtu``) per boundary patch,
    each named after its patch. The pieces go in a folder named like the ``.vtm`` file without
    its extension, next to it; file and folder are replaced together.

Names go into XML attributes escaped; characters XML 1.0 cannot hold at all (control
characters other than tab and newline) become ``_`` (:func:`vtk_names`).
"""

from __future__ import annotations

import base64
import os
import re
import zlib
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from quadblock.errors import InternalError
from quadblock.patches import PatchType, patch_types_of
from quadblock.writers import atomic_path, distinct_names
from quadblock.writers.transaction import write_text

VTK_LINE = 3
VTK_QUAD = 9
#: The patch types in the order of the ``patch_types`` field data's codes.
PATCH_TYPE_CODES = tuple(PatchType)
VTK_HEXAHEDRON = 12
#: Uncompressed bytes per zlib block (VTK's own default is 32 KiB; larger blocks compress as
#: well and keep the header short).
BLOCK_SIZE = 1 << 20
#: zlib level 1: the same file size as level 5 to 0.3 % on our meshes, and 2.5 times faster.
COMPRESSION_LEVEL = 1

_TYPES = {
    np.dtype(np.int8): "Int8",
    np.dtype(np.uint8): "UInt8",
    np.dtype(np.int32): "Int32",
    np.dtype(np.int64): "Int64",
    np.dtype(np.float32): "Float32",
    np.dtype(np.float64): "Float64",
}
_HEADER = (
    '<?xml version="1.0"?>\n<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian" '
    'header_type="UInt64" compressor="vtkZLibDataCompressor">\n'
)
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def vtk_names(names) -> list[str]:
    """The patch names as written: characters XML cannot hold become ``_``, clashes numbered.

    Examples
    --------
    >>> vtk_names(["wall", "bell\\x07", "bell\\x08", 'say "hi"'])
    ['wall', 'bell_', 'bell__2', 'say "hi"']
    """
    return distinct_names(_NOT_XML.sub("_", name) for name in names)


def _encoded(values: np.ndarray) -> str:
    """``values`` as zlib blocks with their header, base64: the text of a binary DataArray."""
    raw = np.ascontiguousarray(values).astype(values.dtype.newbyteorder("<"), copy=False)
    data = raw.tobytes()
    blocks = [
        zlib.compress(data[k : k + BLOCK_SIZE], COMPRESSION_LEVEL)
        for k in range(0, len(data), BLOCK_SIZE)
    ]
    last = len(data) - (len(blocks) - 1) * BLOCK_SIZE if blocks else 0
    header = np.array([len(blocks), BLOCK_SIZE, last, *map(len, blocks)], dtype="<u8")
    return base64.b64encode(header.tobytes()).decode() + base64.b64encode(b"".join(blocks)).decode()


def _data_array(name: str | None, values, *, tuples: bool = False) -> str:
    """One ``<DataArray>`` element; ``values`` ``(n,)`` or ``(n, k)``."""
    values = np.asarray(values)
    attrs = [f'type="{_TYPES[values.dtype]}"']
    if name is not None:
        attrs.append(f"Name={quoteattr(name)}")
    if values.ndim == 2:
        attrs.append(f'NumberOfComponents="{values.shape[1]}"')
    if tuples:
        attrs.append(f'NumberOfTuples="{len(values)}"')
    return f'<DataArray {" ".join(attrs)} format="binary">{_encoded(values)}</DataArray>\n'


def _points(xy: np.ndarray) -> str:
    xy = np.asarray(xy, dtype=float)
    xyz = np.zeros((len(xy), 3))
    xyz[:, : xy.shape[1]] = xy  # 2D points at z = 0, or an extruded mesh's own z
    return f"<Points>\n{_data_array(None, xyz)}</Points>\n"


def _cell_data(arrays: dict[str, np.ndarray]) -> str:
    body = "".join(_data_array(name, values) for name, values in arrays.items())
    return f"<CellData>\n{body}</CellData>\n"


def _unstructured(points, cells: np.ndarray, cell_type: int, cell_data, field_data) -> str:
    """The text of a ``.vtu`` file of equal-sized cells ``cells`` ((m, k) int)."""
    m, k = cells.shape
    field = "".join(_data_array(name, v, tuples=True) for name, v in field_data.items())
    parts = [
        _HEADER.format(kind="UnstructuredGrid"),
        "<UnstructuredGrid>\n",
        f"<FieldData>\n{field}</FieldData>\n" if field else "",
        f'<Piece NumberOfPoints="{len(points)}" NumberOfCells="{m}">\n',
        _points(points),
        "<Cells>\n",
        _data_array("connectivity", np.ascontiguousarray(cells, dtype=np.int64).ravel()),
        _data_array("offsets", np.arange(k, (m + 1) * k, k, dtype=np.int64)[:m]),
        _data_array("types", np.full(m, cell_type, dtype=np.uint8)),
        "</Cells>\n",
        _cell_data(cell_data),
        "</Piece>\n</UnstructuredGrid>\n</VTKFile>\n",
    ]
    return "".join(parts)


def _cell_arrays(mesh, quality) -> dict[str, np.ndarray]:
    """``block_id`` and the quality measures, one value per quad."""
    if quality is None:
        from quadblock.quality import mesh_quality

        quality = mesh_quality(mesh)
    measures = {k: np.asarray(v, dtype=np.float64) for k, v in quality.measures().items()}
    return {"block_id": np.asarray(mesh.block_ids, dtype=np.int32), **measures}


def vtu_text(mesh, quality=None) -> str:
    """The ``.vtu`` file's text (see the module docstring)."""
    field = {
        "boundary_edges": np.asarray(mesh.boundary_edges, np.int64).reshape(-1, 2),
        "boundary_patches": np.asarray(mesh.boundary_patches, np.int64),
    }
    for k, name in enumerate(vtk_names(mesh.patch_names)):
        field[f"patch:{name}"] = np.array([k], dtype=np.int64)
    # Each patch's type as its index in PATCH_TYPE_CODES (field data holds numbers only).
    codes = [PATCH_TYPE_CODES.index(kind) for kind in patch_types_of(mesh)]
    field["patch_types"] = np.array(codes, dtype=np.int64)
    cells = np.asarray(mesh.quads).reshape(-1, 4)
    return _unstructured(mesh.points, cells, VTK_QUAD, _cell_arrays(mesh, quality), field)


def hex_vtu_text(mesh, extrusion, quality=None) -> str:
    """The ``.vtu`` text of ``mesh`` extruded (:mod:`quadblock.meshing.extrude`): hexahedra,
    with the 2D cell data of the quad each is swept from, and ``layer`` (0 at the front); the
    field data ``boundary_faces`` ((k, 4) nodes, normals out) and ``boundary_patches`` index
    the patches ``patch:<name>``, ``front`` and ``back`` last."""
    from quadblock.meshing.extrude import end_names, extruded

    hexes = extruded(mesh, extrusion)
    arrays = {k: v[hexes.quad_ids] for k, v in _cell_arrays(mesh, quality).items()}
    arrays["layer"] = hexes.layer_ids.astype(np.int32)
    # The boundary as in 2D, a face a row: the patches swept, then the ends front and back.
    p, m = len(mesh.patch_names), len(hexes.front)
    field = {
        "boundary_faces": np.vstack([hexes.side_faces, hexes.front, hexes.back]),
        "boundary_patches": np.concatenate([hexes.side_patches, np.full(m, p), np.full(m, p + 1)]),
    }
    names = [*vtk_names([*mesh.patch_names, *end_names(extrusion)])]
    field.update({f"patch:{name}": np.array([k]) for k, name in enumerate(names)})
    return _unstructured(hexes.points, hexes.hexes, VTK_HEXAHEDRON, arrays, field)


def write_vtu(path: str | os.PathLike, mesh, quality=None, extrusion=None) -> None:
    """Write ``mesh`` as a VTK XML unstructured grid; the file appears whole or not at all.

    Parameters
    ----------
    path : path ending in ``.vtu``
    mesh : QuadMesh
    quality : QualityReport, optional
        The measures to store as cell data; computed when not given.
    extrusion : Extrusion, optional
        Write the mesh extruded into hexahedra (:func:`hex_vtu_text`) instead.
    """
    text = vtu_text(mesh, quality) if extrusion is None else hex_vtu_text(mesh, extrusion, quality)
    with atomic_path(path) as tmp:
        write_text(tmp, text)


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


def vts_text(mesh, b: int, arrays: dict[str, np.ndarray]) -> str:
    """The ``.vts`` text of block ``b``, with ``arrays`` (one value per quad) as cell data."""
    grid = mesh.block_nodes[b]
    nj, ni = grid.shape[0] - 1, grid.shape[1] - 1
    extent = f"0 {ni} 0 {nj} 0 0"
    cells = _quads_of_cells(mesh, grid)
    return "".join(
        [
            _HEADER.format(kind="StructuredGrid"),
            f'<StructuredGrid WholeExtent="{extent}">\n<Piece Extent="{extent}">\n',
            # VTK's point order is i fastest, which is the row-major order of [j, i].
            _points(mesh.points[grid.ravel()]),
            _cell_data({name: values[cells] for name, values in arrays.items()}),
            "</Piece>\n</StructuredGrid>\n</VTKFile>\n",
        ]
    )


def patch_text(mesh, k: int) -> str:
    """The ``.vtu`` text of the boundary lines of patch ``k`` (its own points), with its type
    as field data ``patch_type`` (its index in :data:`PATCH_TYPE_CODES`)."""
    lines = np.asarray(mesh.boundary_edges)[np.asarray(mesh.boundary_patches) == k]
    used, inverse = np.unique(lines, return_inverse=True)
    code = PATCH_TYPE_CODES.index(patch_types_of(mesh)[k])
    field = {"patch_type": np.array([code], dtype=np.int64)}
    return _unstructured(mesh.points[used], inverse.reshape(-1, 2), VTK_LINE, {}, field)


def vtm_text(stem: str, n_blocks: int, patch_names) -> str:
    """The ``.vtm`` index naming the pieces in the folder ``stem``."""
    lines = [_HEADER.format(kind="vtkMultiBlockDataSet"), "<vtkMultiBlockDataSet>\n"]
    lines.append('<Block index="0" name="blocks">\n')
    for b in range(n_blocks):
        file = quoteattr(f"{stem}/{stem}_{b}.vts")
        lines.append(f'<DataSet index="{b}" name="block_{b + 1}" file={file}/>\n')
    lines.append('</Block>\n<Block index="1" name="patches">\n')
    for k, name in enumerate(vtk_names(patch_names)):
        file = quoteattr(f"{stem}/{stem}_{n_blocks + k}.vtu")
        lines.append(f'<DataSet index="{k}" name={quoteattr(name)} file={file}/>\n')
    lines.append("</Block>\n</vtkMultiBlockDataSet>\n</VTKFile>\n")
    return "".join(lines)


def write_vtm(path: str | os.PathLike, mesh, quality=None) -> None:
    """Write ``mesh`` as a multiblock of structured grids, one per block, and patch lines.

    Parameters
    ----------
    path : path ending in ``.vtm``
        The pieces go in the folder ``path`` without its suffix; file and folder appear
        together or not at all.
    mesh : QuadMesh
        With ``block_nodes``.
    quality : QualityReport, optional
    """
    path = Path(path)
    stem = path.stem
    arrays = _cell_arrays(mesh, quality)
    with atomic_path(path) as tmp, atomic_path(path.with_suffix(""), directory=True) as folder:
        for b in range(mesh.n_blocks):
            write_text(folder / f"{stem}_{b}.vts", vts_text(mesh, b, arrays))
        for k in range(len(mesh.patch_names)):
            write_text(folder / f"{stem}_{mesh.n_blocks + k}.vtu", patch_text(mesh, k))
        write_text(tmp, vtm_text(stem, mesh.n_blocks, mesh.patch_names))
