"""CGNS files (HDF5): one structured zone per block, 1-to-1 interfaces, named boundaries.

The tree follows the SIDS:

* ``CGNSBase_t`` ``Base`` with cell and physical dimension 2;
* a ``Family_t`` per boundary patch, so that the patch name survives any renaming of the BC
  nodes, with a ``FamilyBC`` of its type (:mod:`quadblock.patches`): ``BCWall``,
  ``BCInflow``, ``BCOutflow``, ``BCSymmetryPlane``, and ``UserDefined`` for a plain patch;
* a ``Zone_t`` ``block_<k>`` (``Structured``) per layout block, from
  :attr:`QuadMesh.block_nodes`: coordinates ``CoordinateX``/``CoordinateY`` of shape
  ``(ni, nj)`` (Fortran order, ``i`` fastest); ``ZoneGridConnectivity`` with a
  ``GridConnectivity1to1_t`` for every stretch of a block face shared with another zone
  (``PointRange``, ``PointRangeDonor`` and ``Transform``); ``ZoneBC`` with a ``BC_t`` per
  stretch of a face on one patch, named after the patch (``name``, ``name.2``, ... when a zone
  has several), ``BCType`` ``FamilySpecified`` and ``FamilyName`` the patch.

Patch names are made valid CGNS names (:func:`cgns_names`): ASCII (accents dropped, other
characters ``_``), no ``/``, at most 28 characters, distinct from each other and from the zone
names ``block_<k>`` and the base's, which share the base's namespace with the families.

The file says ``CGNSLibraryVersion`` 3.4: nothing newer is used, every CGNS library since 3.4
reads it, and pyCGNS's own checker refuses later versions. The written file is read back
before it replaces the target, and the disk's free room is checked first (HDF5 crashes the
process when the disk fills up under it).

Vertex index ranges are 1-based. Needs pyCGNS (``pip install 'quadblock[cgns]'``).
"""

from __future__ import annotations

import errno
import os
import re
import unicodedata

import numpy as np

from quadblock.errors import MissingDependencyError
from quadblock.meshing.extrude import end_names
from quadblock.patches import PatchType, patch_types_of
from quadblock.writers import atomic_path, distinct_names
from quadblock.writers.structured import face_range, face_runs

BASE_NAME = "Base"
#: The CGNS keyword (``CGNS.PAT.cgnskeywords``) of each patch type's ``FamilyBC``.
CGNS_BC_TYPES = {
    PatchType.WALL: "BCWall_s",
    PatchType.INLET: "BCInflow_s",
    PatchType.OUTLET: "BCOutflow_s",
    PatchType.SYMMETRY_PLANE: "BCSymmetryPlane_s",
    PatchType.PATCH: "UserDefined_s",
}

# The index axis (0 = i, 1 = j) normal to each face, and which way is out of the zone.
_NORMAL = {"imin": (0, -1), "imax": (0, 1), "jmin": (1, -1), "jmax": (1, 1)}


def pycgns():
    """pyCGNS's modules ``(CGNS.MAP, cgnslib, cgnskeywords)``, or what to install."""
    try:
        import CGNS.MAP as cgns_map
        import CGNS.PAT.cgnskeywords as keywords
        import CGNS.PAT.cgnslib as cgnslib
    except ImportError as exc:
        raise MissingDependencyError(
            "writing .cgns files needs pyCGNS: pip install 'quadblock[cgns]'"
        ) from exc
    return cgns_map, cgnslib, keywords


#: Longest CGNS node name.
NAME_LENGTH = 32


def cgns_names(names, n_blocks: int = 0, ends=()) -> list[str]:
    """Valid, distinct CGNS node names for the patch names ``names``.

    A CGNS name is ASCII, has at most 32 characters and no ``/``; room is left for the ``.2``
    that tells apart several BC nodes of one patch in one zone. Families sit beside the zones
    ``block_1 .. block_<n_blocks>`` and the base node, so those names are taken, and so are
    ``ends``, the end families of an extruded mesh.

    Examples
    --------
    >>> cgns_names(["wall", "Düse", "block_1", "a/b"], n_blocks=2)
    ['wall', 'Duse', 'block_1_2', 'a_b']
    """
    cleaned = []
    for name in names:
        ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
        clean = re.sub(r"[^\x20-\x7e]|/", "_", ascii_name).strip()
        cleaned.append("patch" if clean in ("", ".", "..") else clean[: NAME_LENGTH - 4])
    taken = [BASE_NAME, *(zone_name(b) for b in range(n_blocks)), *ends]
    return distinct_names(cleaned, taken=taken, limit=NAME_LENGTH - 4)


def zone_name(block: int) -> str:
    """The name of the zone of block ``block`` (0-based): ``block_1``, ``block_2``, ..."""
    return f"block_{block + 1}"


def _transform(run) -> list[int]:
    """The CGNS ``Transform`` of an interface: donor axis (1 = i, 2 = j, signed) per axis.

    Along the face, our free index maps onto the donor face's free index, forwards or not.
    Across it, leaving our zone is entering the donor's, so our outward direction is the
    donor's inward one.
    """
    ours_normal, ours_out = _NORMAL[run.face]
    donor_normal, donor_out = _NORMAL[run.donor_face]
    along_sign = 1 if run.donor_last > run.donor_first else -1
    transform = [0, 0]
    transform[1 - ours_normal] = along_sign * (1 - donor_normal + 1)
    transform[ours_normal] = (ours_out * -donor_out) * (donor_normal + 1)
    return transform


def cgns_tree(mesh, extrusion=None):
    """The CGNS/Python tree of ``mesh`` (see the module docstring); with ``extrusion``
    (:mod:`quadblock.meshing.extrude`), 3D zones of ``layers`` cells in k, and the families
    ``front`` (k = 1) and ``back`` (k = layers + 1) as symmetry planes."""
    _, cgnslib, ck = pycgns()
    dim = 2 if extrusion is None else 3
    tree = cgnslib.newCGNSTree(version=3.4)
    base = cgnslib.newCGNSBase(tree, BASE_NAME, dim, dim)
    ends = end_names(extrusion)
    names = [*cgns_names(mesh.patch_names, n_blocks=len(mesh.block_nodes), ends=ends), *ends]
    kinds = [*patch_types_of(mesh), *(PatchType.SYMMETRY_PLANE for _ in ends)]
    for name, kind in zip(names, kinds, strict=True):
        family = cgnslib.newFamily(base, name)
        cgnslib.newFamilyBC(family, getattr(ck, CGNS_BC_TYPES[kind]))
    runs = face_runs(mesh)
    levels = None if extrusion is None else extrusion.levels()
    for b, grid in enumerate(mesh.block_nodes):
        zone = _zone(cgnslib, ck, base, mesh, b, levels)
        mine = [r for r in runs if r.block == b]
        _connections(cgnslib, zone, mesh, b, [r for r in mine if not r.is_boundary], levels)
        boundary = [r for r in mine if r.is_boundary]
        windows = [(names[r.patch], face_range(grid, r.face, r.first, r.last)) for r in boundary]
        windows = [(patch, _swept(window, levels)) for patch, window in windows]
        if levels is not None:
            nj, ni = grid.shape[0] - 1, grid.shape[1] - 1
            k = len(levels)
            windows += [(names[-2], np.array([[1, ni + 1], [1, nj + 1], [1, 1]]))]
            windows += [(names[-1], np.array([[1, ni + 1], [1, nj + 1], [k, k]]))]
        if windows:
            zbc = cgnslib.newZoneBC(zone)
            used: dict[str, int] = {}
            for patch, window in windows:
                name = _unique(patch, used)
                cgnslib.newBC(zbc, name, window.tolist(), btype=ck.FamilySpecified_s, family=patch)
    return tree


def _swept(window: np.ndarray, levels) -> np.ndarray:
    """A 2D node range ``[[i0, i1], [j0, j1]]`` through every level in k, when extruded."""
    if levels is None:
        return window
    return np.vstack([window, [[1, len(levels)]]])


def _zone(cgnslib, ck, base, mesh, b: int, levels):
    """Block ``b`` as a structured zone with its coordinates (swept through ``levels``)."""
    grid = mesh.block_nodes[b]
    nj, ni = grid.shape[0] - 1, grid.shape[1] - 1
    rows = [[ni + 1, ni, 0], [nj + 1, nj, 0]]
    if levels is not None:
        rows.append([len(levels), len(levels) - 1, 0])
    zone = cgnslib.newZone(base, zone_name(b), np.array(rows, np.int32, order="F"), ck.Structured_s)
    xy = mesh.points[grid.T]  # [i, j]
    if levels is None:
        coordinates = [xy[..., 0], xy[..., 1]]
    else:
        shape = (*xy.shape[:2], len(levels))
        coordinates = [np.broadcast_to(xy[..., a, None], shape) for a in (0, 1)]
        coordinates.append(np.broadcast_to(levels, shape))
    axes = (ck.CoordinateX_s, ck.CoordinateY_s, ck.CoordinateZ_s)[: len(coordinates)]
    for name, values in zip(axes, coordinates, strict=True):
        cgnslib.newCoordinates(zone, name, np.asfortranarray(values))
    return zone


def _connections(cgnslib, zone, mesh, b: int, connections, levels) -> None:
    """The 1-to-1 interfaces of block ``b`` with its neighbours."""
    if not connections:
        return
    grid = mesh.block_nodes[b]
    zgc = cgnslib.newZoneGridConnectivity(zone)
    used: dict[str, int] = {}
    for run in connections:
        lo, hi = sorted((run.donor_first, run.donor_last))
        donor_window = face_range(mesh.block_nodes[run.donor], run.donor_face, lo, hi)
        if run.donor_first > run.donor_last:
            donor_window = donor_window[:, ::-1]
        name = _unique(
            f"{zone_name(b)}_{run.face}_to_{zone_name(run.donor)}_{run.donor_face}", used
        )
        transform = _transform(run) + ([] if levels is None else [3])  # k runs alike in both
        cgnslib.newGridConnectivity1to1(
            zgc,
            name,
            zone_name(run.donor),
            _swept(face_range(grid, run.face, run.first, run.last), levels),
            _swept(donor_window, levels),
            transform,
        )


def _unique(name: str, used: dict[str, int]) -> str:
    count = used.get(name, 0) + 1
    used[name] = count
    return name if count == 1 else f"{name}.{count}"


#: Bytes an HDF5 file spends on each CGNS node besides its data (group, attributes, name),
#: a generous bound: pyCGNS 6.3 spent about 1.8 KiB a node on a 12-block plate mesh.
NODE_OVERHEAD = 4096


def _tree_bytes(node) -> int:
    """An upper estimate of the size of the file holding the tree ``node``."""
    data = node[1].nbytes if isinstance(node[1], np.ndarray) else 0
    return NODE_OVERHEAD + data + sum(_tree_bytes(child) for child in node[2])


def _check_space(folder: str | os.PathLike, needed: int) -> None:
    """Refuse to start a write the disk has no room for.

    HDF5 crashes the process (a segmentation fault) when the disk fills up under it, so the
    room is checked first; the estimate errs on the large side.
    """
    stats = os.statvfs(folder)
    free = stats.f_bavail * stats.f_frsize
    if free < needed:
        raise OSError(
            errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({free} bytes free, {needed} needed)"
        )


def _read_back(zones: int):
    """A check that a written file loads and holds ``zones`` zones."""

    def check(path) -> None:
        cgns_map, _, _ = pycgns()
        try:
            tree, _, _ = cgns_map.load(str(path))
        except Exception as exc:  # pyCGNS raises its own kinds for a broken file
            raise OSError(errno.EIO, f"the file does not read back ({exc})") from exc
        (base,) = [c for c in tree[2] if c[3] == "CGNSBase_t"]
        if len([c for c in base[2] if c[3] == "Zone_t"]) != zones:
            raise OSError(errno.EIO, "the file read back has another number of zones")

    return check


def write_cgns(path: str | os.PathLike, mesh, extrusion=None) -> None:
    """Write ``mesh`` as a structured multi-zone CGNS/HDF5 file, whole or not at all.

    The file is read back before it replaces ``path``.

    Parameters
    ----------
    path : path ending in ``.cgns``
    mesh : QuadMesh
        With ``block_nodes``.
    extrusion : Extrusion, optional
        Write 3D zones, the mesh extruded (:func:`cgns_tree`).
    """
    cgns_map, _, _ = pycgns()
    tree = cgns_tree(mesh, extrusion)
    with atomic_path(path, check=_read_back(mesh.n_blocks)) as tmp:
        _check_space(tmp.parent, _tree_bytes(tree))
        try:
            cgns_map.save(str(tmp), tree)
        except Exception as exc:  # pyCGNS's CHLoneException, which names the temporary file
            reason = exc.args[-1] if exc.args else type(exc).__name__
            reason = str(reason).replace(str(tmp), str(path))
            raise OSError(errno.EIO, f"pyCGNS: {reason}") from exc
