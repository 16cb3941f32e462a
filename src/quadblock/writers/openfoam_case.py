"""A runnable OpenFOAM case: ``system/``, the ``blockMeshDict``, and ``constant/polyMesh``.

``write_case("DIR/case.foam", mesh, layout)`` writes, in the case folder ``DIR``:

* ``case.foam``, empty: the file ParaView opens the case by;
* ``system/controlDict``, ``system/fvSchemes``, ``system/fvSolution``: a steady incompressible
  ``simpleFoam`` set-up (SIMPLE, second-order schemes), enough for ``blockMesh`` and
  ``checkMesh`` to run as written. Files already there are kept: they are the user's settings;
* ``0/U``, ``0/p``, ``constant/transportProperties`` and ``constant/turbulenceProperties``: a
  laminar flow whose boundary conditions follow the patch types (:mod:`.openfoam_fields`), so
  that ``simpleFoam`` runs as written too; kept when already there, like ``system/``;
* ``system/blockMeshDict`` (when the layout is given, :mod:`.openfoam`): ``blockMesh`` rebuilds
  the same cells from the blocks;
* ``constant/polyMesh/{points,faces,owner,neighbour,boundary}``, the mesh itself, written
  directly: no ``blockMesh`` run is needed, which matters for large meshes.

The polyMesh is the 2D mesh extruded one cell thick: the nodes at ``z = 0`` (indices
``0..n-1``) and at ``z = thickness`` (``n..2n-1``), one hexahedron per quad (cell ``q`` is quad
``q``). Faces follow OpenFOAM's rules: internal faces first, in upper-triangular order (sorted
by owner, then neighbour), each pointing from its owner (the lower cell index) to its
neighbour; then the boundary faces patch by patch, pointing out of the domain; last the front
and back faces of every cell, one ``empty`` patch ``frontAndBack``. The patch names are those
of the ``blockMeshDict`` (:func:`.openfoam.foam_names`), so both routes give the same case.

A polyMesh of more than :data:`BINARY_CELLS` cells is written in OpenFOAM's binary format
(little-endian, 32-bit labels, 64-bit scalars): 10^6 cells take 244 MB and minutes as text.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadblock.errors import InputError
from quadblock.meshing.extrude import Extrusion, Wedge, z_cells
from quadblock.patches import foam_patch_type, patch_type_table, patch_types_of
from quadblock.writers import atomic_path
from quadblock.writers.openfoam import (
    EMPTY_PATCH,
    end_patches,
    foam_names,
    fractions_from_mesh,
    intervals_from_mesh,
    write_blockmeshdict,
)
from quadblock.writers.openfoam_fields import field_files
from quadblock.writers.transaction import current, transaction

_BANNER = "// Written by quadblock: a block-structured 2D mesh, one cell thick in z.\n"


#: Above this many cells the polyMesh is written in binary (module docstring).
BINARY_CELLS = 100_000
#: How binary files say how their numbers are stored (Debian's OpenFOAM has 32-bit labels).
_ARCH = "LSB;label=32;scalar=64"


def foam_header(cls: str, obj: str, location: str, note: str = "", binary: bool = False) -> str:
    """The ``FoamFile`` dictionary that opens every OpenFOAM file."""
    extra = f'    note        "{note}";\n' if note else ""
    fmt = f'binary;\n    arch        "{_ARCH}";' if binary else "ascii;"
    return (
        f"{_BANNER}FoamFile\n{{\n    version     2.0;\n    format      {fmt}\n"
        f"    class       {cls};\n{extra}"
        f'    location    "{location}";\n    object      {obj};\n}}\n\n'
    )


CONTROL_DICT = """\
application     simpleFoam;
startFrom       latestTime;
startTime       0;
stopAt          endTime;
endTime         2000;
deltaT          1;
writeControl    timeStep;
writeInterval   200;
purgeWrite      0;
writeFormat     ascii;
writePrecision  10;
writeCompression off;
timeFormat      general;
timePrecision   6;
runTimeModifiable true;
"""

FV_SCHEMES = """\
ddtSchemes      { default steadyState; }
gradSchemes     { default Gauss linear; }
divSchemes
{
    default         none;
    div(phi,U)      bounded Gauss linearUpwind grad(U);
    div(phi,k)      bounded Gauss upwind;
    div(phi,omega)  bounded Gauss upwind;
    div(phi,nuTilda) bounded Gauss upwind;
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes   { default corrected; }
wallDist        { method meshWave; }
"""

FV_SOLUTION = """\
solvers
{
    p
    {
        solver          GAMG;
        smoother        GaussSeidel;
        tolerance       1e-7;
        relTol          0.05;
    }
    "(U|k|omega|nuTilda)"
    {
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-8;
        relTol          0.1;
    }
}
SIMPLE
{
    nNonOrthogonalCorrectors 0;
    consistent      yes;
    residualControl { p 1e-5; U 1e-6; "(k|omega|nuTilda)" 1e-6; }
}
relaxationFactors
{
    equations { U 0.9; ".*" 0.9; }
}
"""

#: ``system/`` file name -> its body (after the header).
SYSTEM_FILES = {"controlDict": CONTROL_DICT, "fvSchemes": FV_SCHEMES, "fvSolution": FV_SOLUTION}


@dataclass(frozen=True)
class FoamPatch:
    """One entry of ``constant/polyMesh/boundary``: faces ``start`` to ``start + count``."""

    name: str
    type: str
    start: int
    count: int
    groups: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class PolyMesh:
    """OpenFOAM's face-based description of the extruded mesh (module docstring).

    Attributes
    ----------
    points : (2n, 3) float
    faces : (f, 4) int
        Point indices of each face, counter-clockwise seen from where its normal points; a
        triangle (a wedge's faces along the axis) ends in -1.
    owner : (f,) int
    neighbour : (i,) int
        For the ``i`` internal faces, which come first.
    patches : tuple of FoamPatch
    """

    points: np.ndarray
    faces: np.ndarray
    owner: np.ndarray
    neighbour: np.ndarray
    patches: tuple[FoamPatch, ...]

    @property
    def n_cells(self) -> int:
        return int(self.owner.max()) + 1 if len(self.owner) else 0


def default_thickness(mesh) -> float:
    """The mean length of the quads' edges: cells about as deep as they are wide."""
    points = np.asarray(mesh.points, dtype=float)
    quads = np.asarray(mesh.quads)
    lengths = np.linalg.norm(points[np.roll(quads, -1, axis=1)] - points[quads], axis=2)
    mean = float(lengths.mean()) if lengths.size else 1.0
    return mean if mean > 0 else 1.0


def case_patch_names(mesh, extrusion=None) -> list[str]:
    """The mesh's patch names as the case writes them, the end patches' names reserved."""
    reserved = [name for name, _ in end_patches(extrusion)]
    return foam_names(mesh.patch_names, reserved=reserved)


def _internal_faces(mesh, layers: int):
    """Internal faces of the swept mesh (upper-triangular order), their owners, neighbours,
    and the directed 2D edges that are in one quad only (``a``, ``b``, ``cell``, ``lone``)."""
    n, m = mesh.n_points, mesh.n_quads
    quads = np.asarray(mesh.quads, dtype=np.int64)
    a, b = quads.ravel(), np.roll(quads, -1, axis=1).ravel()  # directed edges, cell on the left
    cell = np.repeat(np.arange(m), 4)
    key = np.minimum(a, b) * n + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    pair = np.flatnonzero(sorted_key[1:] == sorted_key[:-1])
    first, second = order[pair], order[pair + 1]
    # The owner is the lower cell; the face runs along the owner's edge, so it points away.
    swap = cell[first] > cell[second]
    own = np.where(swap, second, first)
    nbr = np.where(swap, first, second)
    face_parts: list[np.ndarray] = []
    owner_parts: list[np.ndarray] = []
    neighbour_parts: list[np.ndarray] = []
    for level in range(layers):
        lo, hi = level * n, (level + 1) * n
        face_parts.append(np.column_stack([a[own] + lo, b[own] + lo, b[own] + hi, a[own] + hi]))
        owner_parts.append(cell[own] + level * m)
        neighbour_parts.append(cell[nbr] + level * m)
        if level + 1 < layers:  # between this layer and the next, normal +z
            face_parts.append(quads + hi)
            owner_parts.append(np.arange(m) + level * m)
            neighbour_parts.append(np.arange(m) + (level + 1) * m)
    faces, owners, neighbours = (
        np.concatenate(x) for x in (face_parts, owner_parts, neighbour_parts)
    )
    by_cells = np.lexsort((neighbours, owners))
    single = np.ones(len(key), bool)
    single[first] = single[second] = False
    lone = np.flatnonzero(single)
    return faces[by_cells], owners[by_cells], neighbours[by_cells], (a, b, cell, lone)


def polymesh(mesh, thickness: float, *, extrusion=None, names=None) -> PolyMesh:
    """The polyMesh of ``mesh`` (module docstring): the 2D case one cell over ``thickness``,
    or, with an :class:`~quadblock.meshing.extrude.Extrusion`, its layers over its thickness
    between a ``symmetryPlane`` patch at each end.

    ``names`` are the patch names to write (default :func:`case_patch_names`).

    Raises
    ------
    InputError
        When an edge in one quad only is not a boundary edge of the mesh.
    """
    n, m = mesh.n_points, mesh.n_quads
    quads = np.asarray(mesh.quads, dtype=np.int64)
    layers = z_cells(extrusion)
    if isinstance(extrusion, Extrusion):
        thickness = extrusion.thickness
    internal, owner0, neighbour, (a, b, cell, lone) = _internal_faces(mesh, layers)
    boundary_key = {(int(p), int(q)): i for i, (p, q) in enumerate(mesh.boundary_edges)}
    patch_of = np.empty(len(lone), np.int64)
    for k, e in enumerate(lone):
        found = boundary_key.get((int(a[e]), int(b[e])))
        if found is None:
            raise InputError(
                f"mesh: the edge {int(a[e])}-{int(b[e])} of quad {int(cell[e])} is in no other"
                " quad and is not a boundary edge"
            )
        patch_of[k] = mesh.boundary_patches[found]
    faces, owner, patches, start = [internal], [owner0], [], len(internal)
    kinds = patch_types_of(mesh)
    for k, name in enumerate(names or case_patch_names(mesh, extrusion)):
        edges = lone[patch_of == k]
        if len(edges) == 0:
            continue
        for level in range(layers):
            lo, hi = level * n, (level + 1) * n
            faces.append(
                np.column_stack([a[edges] + lo, b[edges] + lo, b[edges] + hi, a[edges] + hi])
            )
            owner.append(cell[edges] + level * m)
        kind, groups = foam_patch_type(kinds[k])
        patches.append(FoamPatch(name, kind, start, layers * len(edges), groups))
        start += layers * len(edges)
    if extrusion is None:
        front_back = np.empty((2 * m, 4), np.int64)
        front_back[0::2] = quads[:, [0, 3, 2, 1]]  # z = 0, normal -z
        front_back[1::2] = quads + n  # z = thickness, normal +z
        faces.append(front_back)
        owner.append(np.repeat(np.arange(m), 2))
        patches.append(FoamPatch(EMPTY_PATCH, "empty", start, 2 * m, ("empty",)))
    else:
        front, back = end_patches(extrusion)
        ends = ((front, quads[:, [0, 3, 2, 1]], 0), (back, quads + layers * n, (layers - 1) * m))
        for (name, kind), face, first_cell in ends:  # normals -z at the front, +z at the back
            faces.append(face)
            owner.append(np.arange(m) + first_cell)
            patches.append(FoamPatch(name, kind, start, m))
            start += m
    points = np.asarray(mesh.points, dtype=float)
    levels = np.linspace(0.0, thickness, layers + 1)
    points3 = np.column_stack([np.tile(points, (layers + 1, 1)), np.repeat(levels, n)])
    return PolyMesh(
        points3, np.vstack(faces), np.concatenate(owner), np.asarray(neighbour), tuple(patches)
    )


def wedge_polymesh(mesh, wedge) -> PolyMesh:
    """The polyMesh of ``mesh`` turned about the x axis by ``wedge`` (an
    :class:`~quadblock.meshing.extrude.Wedge`): one cell thick, the ends two ``wedge`` patches,
    and the nodes on the axis one point each, so that the cells there are prisms.

    It is the one-layer polyMesh with its points moved: the axis nodes' two copies merged,
    faces along the axis dropped (they have no area), faces that touch it made triangles.
    """
    n = mesh.n_points
    flat = polymesh(mesh, 1.0, names=case_patch_names(mesh, wedge))
    axis = wedge.on_axis(mesh.points)
    # Point ids: node p in front is p, at the back n + p, or p itself on the axis.
    back = np.where(axis, np.arange(n), np.arange(n) + n)
    faces = np.where(flat.faces >= n, back[flat.faces % n], flat.faces)
    faces = _without_repeats(faces)
    keep = (faces >= 0).sum(axis=1) >= 3
    if not keep[: len(flat.neighbour)].all():
        raise InputError("wedge: an internal edge of the mesh lies on the axis")
    patches, start, pieces = [], len(flat.neighbour), [np.arange(len(flat.neighbour))]
    for patch in flat.patches:
        ids = np.arange(patch.start, patch.start + patch.count)
        if patch.type == "empty":  # the ends: front faces come at even places, back at odd
            ends = end_patches(wedge)  # front at -angle/2, back at +angle/2
            for (name, kind), part in zip(ends, (ids[0::2], ids[1::2]), strict=True):
                patches.append(FoamPatch(name, kind, start, len(part)))
                pieces.append(part)
                start += len(part)
            continue
        ids = ids[keep[ids]]  # a patch all along the axis stays, with no face, as blockMesh has it
        patches.append(FoamPatch(patch.name, patch.type, start, len(ids), patch.groups))
        pieces.append(ids)
        start += len(ids)
    order = np.concatenate(pieces)
    points = np.vstack([wedge.placed(mesh.points, -1), wedge.placed(mesh.points, +1)])
    used = np.zeros(2 * n, bool)
    faces = faces[order]
    used[faces[faces >= 0]] = True
    renumber = np.cumsum(used) - 1
    faces = np.where(faces >= 0, renumber[np.maximum(faces, 0)], -1)
    return PolyMesh(points[used], faces, flat.owner[order], flat.neighbour, tuple(patches))


def _without_repeats(faces: np.ndarray) -> np.ndarray:
    """Each face with a point that repeats its predecessor (cyclically) left out, padded -1."""
    repeat = faces == np.roll(faces, 1, axis=1)
    out = faces.copy()
    for k in np.flatnonzero(repeat.any(axis=1)):  # only the faces that touch the axis
        ids = faces[k][~repeat[k]]
        out[k] = -1
        out[k, : len(ids)] = ids
    return out


def _table(array: np.ndarray, fmt: str) -> str:
    # Formatting Python numbers row by row is several times faster than np.savetxt's.
    rows = array.tolist()
    if array.ndim == 1:
        return "".join(fmt % value + "\n" for value in rows)
    return "".join(fmt % tuple(row) + "\n" for row in rows)


def _list(array: np.ndarray, fmt: str, binary: bool) -> bytes:
    """An OpenFOAM list: its length, then its items in parentheses, as text or raw numbers."""
    if binary:
        dtype = "<f8" if array.dtype.kind == "f" else "<i4"
        raw = np.ascontiguousarray(array, dtype=dtype).tobytes()
        return f"{len(array)}\n(".encode() + raw + b")\n"
    return f"{len(array)}\n(\n{_table(array, fmt)})\n".encode()


def polymesh_files(pm: PolyMesh, binary: bool = False) -> dict[str, bytes]:
    """File name -> contents of the five ``constant/polyMesh`` files.

    In binary the faces are a ``faceCompactList``: the offsets of the faces in one list of
    their points, then that list.
    """
    where = "constant/polyMesh"
    note = (
        f"nPoints:{len(pm.points)}  nCells:{pm.n_cells}  nFaces:{len(pm.faces)}"
        f"  nInternalFaces:{len(pm.neighbour)}"
    )

    def header(cls: str, obj: str, note: str = "") -> bytes:
        return foam_header(cls, obj, where, note, binary).encode()

    boundary = [foam_header("polyBoundaryMesh", "boundary", where), f"{len(pm.patches)}\n(\n"]
    for patch in pm.patches:
        groups = " ".join(patch.groups)
        group = f"\n        inGroups        List<word> {len(patch.groups)}({groups});"
        boundary.append(
            f"    {patch.name}\n    {{\n        type            {patch.type};"
            f"{group if patch.groups else ''}\n"
            f"        nFaces          {patch.count};\n        startFace       {patch.start};\n"
            "    }\n"
        )
    boundary.append(")\n")
    # A wedge's faces along its axis are triangles: rows padded with -1.
    sizes = (pm.faces >= 0).sum(axis=1)
    if binary:
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        faces = header("faceCompactList", "faces") + _list(offsets, "", True) + b"\n"
        faces += _list(pm.faces[pm.faces >= 0], "", True)
    elif (sizes == 4).all():
        faces = header("faceList", "faces") + _list(pm.faces, "4(%d %d %d %d)", False)
    else:
        rows = "".join(
            f"{len(ids)}({' '.join(map(str, ids))})\n"
            for ids in (row[row >= 0].tolist() for row in pm.faces)
        )
        faces = header("faceList", "faces") + f"{len(pm.faces)}\n(\n{rows})\n".encode()
    return {
        "points": header("vectorField", "points") + _list(pm.points, "(%.17g %.17g %.17g)", binary),
        "faces": faces,
        "owner": header("labelList", "owner", note) + _list(pm.owner, "%d", binary),
        "neighbour": header("labelList", "neighbour", note) + _list(pm.neighbour, "%d", binary),
        "boundary": "".join(boundary).encode(),
    }


def case_folder(path: str | os.PathLike) -> Path:
    """The case folder of a ``.foam`` path: the folder the file is in."""
    return Path(path).parent


#: Files of an earlier mesh that OpenFOAM would read with the new one (blockMesh removes them
#: too, with the whole polyMesh folder).
STALE_MESH_FILES = ("cellZones", "faceZones", "pointZones", "sets")


def _remove_stale_zones(polymesh_folder: Path) -> None:
    for name in STALE_MESH_FILES:
        stale = polymesh_folder / name
        if stale.is_dir():
            shutil.rmtree(stale)
        else:
            stale.unlink(missing_ok=True)


def write_case(
    path: str | os.PathLike,
    mesh,
    layout=None,
    thickness: float | None = None,
    binary: bool | None = None,
    *,
    extrusion=None,
) -> None:
    """Write the OpenFOAM case whose ``.foam`` file is ``path`` (module docstring).

    Parameters
    ----------
    path : path ending in ``.foam``
        ``DIR/case.foam``; the case is the folder ``DIR``.
    mesh : QuadMesh
    layout : BlockLayout, optional
        Without it no ``blockMeshDict`` is written (the polyMesh alone is the mesh).
    thickness : float, optional
        Extent in z of the 2D case (default :func:`default_thickness`), the same in both
        routes.
    binary : bool, optional
        Write the polyMesh in binary; by default above :data:`BINARY_CELLS` cells.
    extrusion : Extrusion or Wedge, optional
        The mesh extruded (its layers over its thickness, a ``symmetryPlane`` patch at each
        end, ``front`` and ``back``), or an axisymmetric case about the x axis
        (:func:`wedge_polymesh`, the mesh drawn in y >= 0); default: the 2D case, one cell
        thick between ``empty`` ends.

    Raises
    ------
    InputError
        A thickness that is not a positive length, or a mesh or layout that does not fit.
    """
    # One transaction for the whole case, when the caller has none (the CLI has one): the case
    # appears whole or not at all.
    with transaction() if current() is None else contextlib.nullcontext():
        _write_case_files(path, mesh, layout, thickness, binary, extrusion)


def _write_case_files(path, mesh, layout, thickness, binary, extrusion) -> None:
    """:func:`write_case`'s files, staged in the current transaction."""
    if isinstance(extrusion, Extrusion):
        thickness = extrusion.thickness
    dz = default_thickness(mesh) if thickness is None else float(thickness)
    if not (np.isfinite(dz) and dz > 0):
        raise InputError(f"thickness must be a positive length, got {thickness!r}")
    folder = case_folder(path)
    binary = mesh.n_quads * z_cells(extrusion) > BINARY_CELLS if binary is None else binary
    if isinstance(extrusion, Wedge):
        pm = wedge_polymesh(mesh, extrusion)
    else:
        pm = polymesh(mesh, dz, extrusion=extrusion)
    files = {f"constant/polyMesh/{name}": data for name, data in polymesh_files(pm, binary).items()}
    for name, body in SYSTEM_FILES.items():
        if not (folder / "system" / name).is_file():
            files[f"system/{name}"] = (foam_header("dictionary", name, "system") + body).encode()
    names = case_patch_names(mesh, extrusion)
    fields = field_files(mesh, names, ends=end_patches(extrusion), header=foam_header)
    for relative, text in fields.items():
        if not (folder / relative).is_file():  # the user's fields and properties are kept
            files[relative] = text.encode()
    intervals = None if layout is None else intervals_from_mesh(layout, mesh)
    fractions = None if layout is None else fractions_from_mesh(layout, mesh, intervals)
    for relative, data in files.items():
        with atomic_path(folder / relative) as tmp:
            tmp.write_bytes(data)
    if layout is not None:
        types = patch_type_table(mesh)
        where = folder / "system" / "blockMeshDict"
        write_blockmeshdict(
            where, layout, intervals, dz, types, extrusion=extrusion, fractions=fractions
        )
    with atomic_path(path) as tmp:
        tmp.write_text("", encoding="utf-8")
    # Last, once every file is staged: an old mesh's zones would not fit the new one.
    _remove_stale_zones(folder / "constant" / "polyMesh")
