"""The quad mesh every writer and the quality code read.

Array convention: ``points (n, 2) float64``, ``quads (m, 4) int64`` counter-clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadblock.errors import InternalError


def _frozen(a, dtype) -> np.ndarray:
    """``a`` as a read-only array of ``dtype``: itself when it is one already, over memory no
    writable array shares (a mesh's own arrays passed to ``replace``), else a frozen copy.

    Copying every array of every mesh made (``with_points`` after each smoothing step, say)
    cost 0.26 s and a copy of the quads at 10^6 quads.
    """
    if isinstance(a, np.ndarray) and a.dtype == dtype and _read_only(a):
        return a
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


def _read_only(a: np.ndarray) -> bool:
    """Whether neither ``a`` nor any array it is a view of can be written."""
    view: object = a
    while isinstance(view, np.ndarray):
        if view.flags.writeable:
            return False
        view = view.base
    return view is None


@dataclass(frozen=True, eq=False)
class QuadMesh:
    """A conforming, block-structured all-quad mesh.

    Attributes
    ----------
    points : (n, 2) float
    quads : (m, 4) int
        Node indices of each quad, counter-clockwise.
    block_ids : (m,) int
        The layout block each quad belongs to.
    block_nodes : tuple of (nj + 1, ni + 1) int arrays
        For each block, the global node index at structured position ``[j, i]``; quads of the
        block are ``[j, i], [j, i+1], [j+1, i+1], [j+1, i]``. Writers of structured formats
        (Plot3D, CGNS, VTK .vts) read this.
    boundary_edges : (k, 2) int
        Node pairs of the boundary edges, oriented with the domain on their left.
    boundary_patches : (k,) int
        Index into ``patch_names`` of each boundary edge.
    patch_names : tuple of str
        Boundary patch names (a loop, or the curves the input names alike).
    patch_types : tuple of str
        The :class:`~quadblock.patches.PatchType` of each patch (``"wall"``, ``"inlet"``, ...);
        empty: each by convention (:func:`quadblock.patches.patch_types_of` gives them).
    node_curve : (n, 2) int
        For each node, ``(loop, curve)`` of the domain curve it lies on, ``(-1, -1)`` for an
        interior node; a node at a join of two curves names the curve that starts there.
    node_param : (n,) float
        Parameter ``t`` on that curve of each boundary node (NaN for interior nodes).
    """

    points: np.ndarray
    quads: np.ndarray
    block_ids: np.ndarray
    block_nodes: tuple[np.ndarray, ...] = ()
    boundary_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int))
    boundary_patches: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    patch_names: tuple[str, ...] = ()
    patch_types: tuple[str, ...] = ()
    node_curve: np.ndarray | None = None
    node_param: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "points", _frozen(self.points, np.float64).reshape(-1, 2))
        object.__setattr__(self, "quads", _frozen(self.quads, np.int64).reshape(-1, 4))
        object.__setattr__(self, "block_ids", _frozen(self.block_ids, np.int64))
        object.__setattr__(
            self, "block_nodes", tuple(_frozen(b, np.int64) for b in self.block_nodes)
        )
        object.__setattr__(
            self, "boundary_edges", _frozen(self.boundary_edges, np.int64).reshape(-1, 2)
        )
        object.__setattr__(self, "boundary_patches", _frozen(self.boundary_patches, np.int64))
        object.__setattr__(self, "patch_names", tuple(self.patch_names))
        object.__setattr__(self, "patch_types", tuple(str(t) for t in self.patch_types))
        if self.patch_types and len(self.patch_types) != len(self.patch_names):
            raise ValueError(
                f"{len(self.patch_types)} patch types for {len(self.patch_names)} patches"
            )
        if self.node_curve is not None:
            object.__setattr__(
                self, "node_curve", _frozen(self.node_curve, np.int64).reshape(-1, 2)
            )
        if self.node_param is not None:
            object.__setattr__(self, "node_param", _frozen(self.node_param, np.float64))

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_quads(self) -> int:
        return len(self.quads)

    @property
    def n_blocks(self) -> int:
        return len(self.block_nodes)

    def curve_places(self) -> tuple[np.ndarray, np.ndarray]:
        """``(node_curve, node_param)``: where each boundary node is on the domain's curves.

        Raises
        ------
        ValueError
            The mesh does not carry them (a mesh made without its domain).
        """
        if self.node_curve is None or self.node_param is None:
            raise ValueError("the mesh has no node_curve / node_param")
        return self.node_curve, self.node_param

    def with_points(self, points) -> QuadMesh:
        """A copy with moved nodes (smoothing returns these)."""
        from dataclasses import replace

        return replace(self, points=points)


def edge_faces(mesh) -> tuple[np.ndarray, np.ndarray]:
    """The element and face (1..4) of each boundary edge.

    A boundary edge ``a -> b`` has the domain on its left, so it is the counter-clockwise
    edge ``quad[k] -> quad[k + 1]`` of exactly one quad: face ``k + 1`` of that element.

    Returns
    -------
    element : (k,) int
        0-based quad index.
    face : (k,) int
        1..4.
    """
    n = max(mesh.n_points, 1)
    q = np.asarray(mesh.quads)
    keys = (q * n + np.roll(q, -1, axis=1)).ravel()
    order = np.argsort(keys)
    edges = np.asarray(mesh.boundary_edges)
    wanted = edges[:, 0] * n + edges[:, 1]
    at = np.clip(np.searchsorted(keys[order], wanted), 0, max(len(keys) - 1, 0))
    if len(wanted) and not (keys[order][at] == wanted).all():
        raise InternalError("a boundary edge is not a counter-clockwise edge of any quad")
    flat = order[at]
    return flat // 4, flat % 4 + 1
