"""Faces of the structured blocks of a mesh, cut where their neighbour or patch changes.

The structured formats (CGNS, Plot3D's patch file, VTK's .vtm) describe each block face by
index ranges: this part of ``i = 1`` touches block 3, that part is patch ``wall``. This module
finds those ranges from :attr:`QuadMesh.block_nodes` alone, so that it works whatever the
layout was (T-junctions make a block side touch several neighbours).

Index convention: the face names ``imin``, ``imax``, ``jmin``, ``jmax`` of a block whose node
grid is ``block_nodes[b][j, i]``; positions along a face run with the free index increasing;
ranges are 1-based and inclusive, as in CGNS and Plot3D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadblock.errors import InternalError

FACES = ("imin", "imax", "jmin", "jmax")


def face_nodes(grid: np.ndarray, face: str) -> np.ndarray:
    """Node indices along ``face`` of the node grid ``grid`` ((nj + 1, ni + 1) int)."""
    if face == "imin":
        return grid[:, 0]
    if face == "imax":
        return grid[:, -1]
    if face == "jmin":
        return grid[0, :]
    return grid[-1, :]


def face_index(grid: np.ndarray, face: str, position: int) -> tuple[int, int]:
    """1-based ``(i, j)`` of node ``position`` (0-based) along ``face``."""
    nj, ni = grid.shape[0] - 1, grid.shape[1] - 1
    if face == "imin":
        return 1, position + 1
    if face == "imax":
        return ni + 1, position + 1
    if face == "jmin":
        return position + 1, 1
    return position + 1, nj + 1


def face_range(grid: np.ndarray, face: str, first: int, last: int) -> np.ndarray:
    """The 1-based range ``[[i0, i1], [j0, j1]]`` of nodes ``first..last`` along ``face``."""
    a, b = face_index(grid, face, first), face_index(grid, face, last)
    return np.array([[a[0], b[0]], [a[1], b[1]]], dtype=np.int64)


@dataclass(frozen=True)
class FaceRun:
    """A stretch of a block face with one neighbour or one patch.

    ``first`` and ``last`` are node positions (0-based) along ``face``: the run covers the edges
    between them. ``patch`` is the patch index for a boundary run, ``-1`` otherwise; a run
    between blocks names its donor block ``donor``, face ``donor_face`` and the donor positions
    of its first and last nodes (``donor_first > donor_last`` when the donor runs the other way).
    """

    block: int
    face: str
    first: int
    last: int
    patch: int = -1
    donor: int = -1
    donor_face: str = ""
    donor_first: int = -1
    donor_last: int = -1

    @property
    def is_boundary(self) -> bool:
        return self.patch >= 0


def face_runs(mesh) -> list[FaceRun]:
    """Every block face cut into runs of one patch or one (donor block, donor face).

    Parameters
    ----------
    mesh : QuadMesh
        With ``block_nodes`` and boundary edges with patches.

    Returns
    -------
    list of FaceRun
        Ordered by block, then face (``FACES`` order), then position.

    Raises
    ------
    InternalError
        When a block face edge is neither on the boundary nor shared with another block face.
    """
    edges = _FaceEdges.of(mesh)
    if edges is None:
        return []
    runs: list[FaceRun] = []
    for b, grid in enumerate(mesh.block_nodes):
        for face in FACES:
            runs.extend(_group(b, face, edges.labels(mesh, b, face, face_nodes(grid, face))))
    return runs


@dataclass(frozen=True)
class _FaceEdges:
    """Every edge on a block face and on the boundary, sorted by key, to look edges up.

    An edge's key is ``min * n + max`` of its two nodes (``n`` nodes in the mesh).

    Attributes
    ----------
    n : int
    keys : (k,) int
        The keys of the block-face edges, sorted.
    where : (k, 3) int
        Where each of them is: (block, face, position along the face).
    boundary_keys : (m,) int
        The keys of the boundary edges, sorted.
    boundary_order : (m,) int
        The boundary edge of each of them.
    """

    n: int
    keys: np.ndarray
    where: np.ndarray
    boundary_keys: np.ndarray
    boundary_order: np.ndarray

    @classmethod
    def of(cls, mesh) -> _FaceEdges | None:
        """The edges of ``mesh``; None when it has no block."""
        n = max(mesh.n_points, 1)
        loc_block, loc_face, loc_pos, loc_key = [], [], [], []
        for b, grid in enumerate(mesh.block_nodes):
            for f, face in enumerate(FACES):
                nodes = face_nodes(grid, face)
                loc_key.append(_edge_key(nodes[:-1], nodes[1:], n))
                loc_block.append(np.full(len(nodes) - 1, b))
                loc_face.append(np.full(len(nodes) - 1, f))
                loc_pos.append(np.arange(len(nodes) - 1))
        if not loc_key:
            return None
        keys = np.concatenate(loc_key)
        where = np.column_stack([np.concatenate(v) for v in (loc_block, loc_face, loc_pos)])
        order = np.argsort(keys, kind="stable")
        bkeys = _edge_key(mesh.boundary_edges[:, 0], mesh.boundary_edges[:, 1], n)
        border = np.argsort(bkeys)
        return cls(n, keys[order], where[order], bkeys[border], border)

    def labels(self, mesh, b: int, face: str, nodes: np.ndarray) -> list[tuple]:
        """The patch of each edge along ``face`` of block ``b`` (its ``nodes``), or the other
        place that has it: ``("patch", k)`` or ``("block", ob, of, op, step)``."""
        bsorted = self.boundary_keys
        edge_keys = _edge_key(nodes[:-1], nodes[1:], self.n)
        at = np.searchsorted(bsorted, edge_keys)
        at = np.minimum(at, max(len(bsorted) - 1, 0))
        is_boundary = (bsorted[at] == edge_keys) if len(bsorted) else np.zeros(0, bool)
        labels: list[tuple] = []
        for p, k in enumerate(edge_keys):
            if len(bsorted) and is_boundary[p]:
                labels.append(("patch", int(mesh.boundary_patches[self.boundary_order[at[p]]])))
                continue
            lo, hi = np.searchsorted(self.keys, [k, k + 1])
            others = [
                tuple(int(v) for v in self.where[m])
                for m in range(lo, hi)
                if tuple(self.where[m]) != (b, FACES.index(face), p)
            ]
            if len(others) != 1:
                raise InternalError(
                    f"block {b} face {face} edge {p}: neither boundary nor shared once"
                )
            ob, of, op = others[0]
            # Same direction if the donor face's node ``op`` is our node ``p``.
            donor_nodes = face_nodes(mesh.block_nodes[ob], FACES[of])
            forward = donor_nodes[op] == nodes[p]
            labels.append(("block", ob, of, op if forward else op + 1, 1 if forward else -1))
        return labels


def _edge_key(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """The key of the edges from nodes ``a`` to ``b``, the same either way round."""
    return np.minimum(a, b) * n + np.maximum(a, b)


def _group(block: int, face: str, labels: list) -> list[FaceRun]:
    out: list[FaceRun] = []
    start = 0
    for p in range(1, len(labels) + 1):
        if p < len(labels):
            prev, cur = labels[p - 1], labels[p]
            if prev[0] == cur[0] == "patch" and prev[1] == cur[1]:
                continue
            if (
                prev[0] == cur[0] == "block"
                and prev[1:3] == cur[1:3]
                and prev[4] == cur[4]
                and cur[3] == prev[3] + prev[4]
            ):
                continue
        first = labels[start]
        if first[0] == "patch":
            out.append(FaceRun(block, face, start, p, patch=first[1]))
        else:
            _, ob, of, op, step = first
            out.append(
                FaceRun(block, face, start, p, -1, ob, FACES[of], op, op + step * (p - start))
            )
        start = p
    return out
