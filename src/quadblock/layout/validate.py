"""Checks every block layout passes before anything is meshed or written (paper §5.2, eq. 1).

* every block has four sides that chain corner to corner;
* the blocks cover the domain without overlap (their areas add up to the domain's);
* the Euler relation of the planar subdivision: V - E + F = chi;
* every singularity is a vertex with 4 + index elements around it (its valence in the mesh);
* every domain corner gets the n elements eq. (3) asks: a block that has the corner as one of
  its four corners gives it one element, a block whose side passes through it gives two.
"""

from __future__ import annotations

import numpy as np

from quadblock.errors import AttemptError, format_point
from quadblock.layout.model import BlockLayout

#: Relative tolerance on the blocks' total area against the domain's.
AREA_RELATIVE = 2e-3


def _shoelace(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def block_polygon(layout: BlockLayout, block: int) -> np.ndarray:
    """The closed outline of a block, counter-clockwise: ``(k, 2)`` float."""
    return np.concatenate([layout.side_points(block, s)[:-1] for s in range(4)])


def validate_layout(layout: BlockLayout, singularities=()) -> None:
    """Raise :class:`InternalError` unless ``layout`` is a valid multiblock decomposition."""
    domain = layout.domain
    total = 0.0
    for b in range(len(layout.blocks)):
        for s in range(4):
            end = layout.side_vertices(b, s)[-1]
            start = layout.side_vertices(b, (s + 1) % 4)[0]
            if end != start:
                raise AttemptError(f"block layout: block {b} has sides that do not chain")
        outline = block_polygon(layout, b)
        area = _shoelace(outline)
        if area <= 0:
            raise AttemptError(
                f"block layout: block {b} near {format_point(outline.mean(axis=0))} is inverted"
            )
        total += area
    if abs(total - domain.area) > AREA_RELATIVE * domain.area:
        raise AttemptError(
            f"block layout: the blocks cover {total:.6g} of the domain's area {domain.area:.6g}"
        )
    v, e, f = len(layout.vertices), len(layout.edges), len(layout.blocks)
    if v - e + f != domain.chi:
        raise AttemptError(f"block layout: V - E + F = {v - e + f}, but chi = {domain.chi}")
    # Elements at a vertex: one per block it is a corner of, two per block whose side runs
    # through it -- its valence in the mesh (a partition's singularity is a corner of all its
    # blocks; a fallback ring vertex can lie on a ring block's side).
    elements = np.zeros(v, int)
    for b in range(len(layout.blocks)):
        corners = set(layout.block_corners(b))
        for s in range(4):
            for node in layout.side_vertices(b, s)[:-1]:
                elements[node] += 1 if node in corners else 2
    for k, vertex in enumerate(layout.vertices):
        if vertex.kind == "singularity" and elements[k] != 4 + vertex.index:
            raise AttemptError(
                f"block layout: the singularity at {format_point(vertex.point)} of index "
                f"{vertex.index:+d} has {elements[k]} blocks around it (needs {4 + vertex.index})"
            )
        if vertex.kind == "corner" and elements[k] != vertex.n:
            raise AttemptError(
                f"block layout: the corner at {format_point(vertex.point)} gets {elements[k]} "
                f"elements, eq. (3) asks {vertex.n}"
            )
    placed = {tuple(np.round(v.point, 9)) for v in layout.vertices if v.kind == "singularity"}
    for s in singularities:
        if tuple(np.round(s.point, 9)) not in placed:
            raise AttemptError(
                f"block layout: the singularity at {format_point(s.point)} is not a block corner"
            )
