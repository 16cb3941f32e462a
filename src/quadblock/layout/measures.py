"""Measures of a block layout that predict its mesh's quality (issue 12).

A layout meshes well when its blocks are several elements across, not much longer than wide,
and meet at the angles a regular mesh has: partition lines that meet a through line at a
T-junction at right angles, and the ``4 + index`` blocks round a singularity sharing the full
turn evenly (72° at a +1, valence 5; 120° at a -1, valence 3). :func:`layout_measures` gives
these numbers for a :class:`~quadblock.layout.model.BlockLayout` and its interval counts:

* **block width** in elements: ``min(ni, nj)`` of each block's structured mesh;
* **block aspect ratio**: the mean length of sides 0 and 2 over that of sides 1 and 3, or its
  inverse, whichever is at least 1;
* **angles** between successive edges round every T-junction (``"junction"`` vertices) and
  every singularity, counter-clockwise from the first, in degrees, summing to 360, and their
  largest departure from a regular mesh's angle there (an angle that holds two elements,
  such as a through line's 180°, is shared between them). An edge's direction at a vertex
  is the chord to its point a tenth of its length away, so that the sampling of a traced
  partition line right at its end does not decide it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadblock.layout.model import BlockLayout, LayoutEdge

#: An edge's direction at its end is taken over this fraction of its length.
DIRECTION_FRACTION = 0.1


@dataclass(frozen=True)
class VertexAngles:
    """The angles between successive edges round one interior vertex of a layout.

    Attributes
    ----------
    vertex : int
        Its index in ``layout.vertices``.
    kind : str
        ``"junction"`` or ``"singularity"``.
    index : int
        The singularity's index (0 for a junction).
    point : tuple of float
    angles_deg : tuple of float
        Counter-clockwise, one per edge at the vertex, summing to 360.
    """

    vertex: int
    kind: str
    index: int
    point: tuple[float, float]
    angles_deg: tuple[float, ...]

    @property
    def ideal_deg(self) -> float:
        """The angle a regular mesh has there: 360 / valence (90 at a T-junction's stem)."""
        return 360.0 / (4 + self.index) if self.kind == "singularity" else 90.0

    @property
    def deviation_deg(self) -> float:
        """The largest departure from :attr:`ideal_deg` of an element's angle there.

        An angle between two edges holds ``k = max(1, round(angle / ideal))`` elements (a
        through line's 180° at a T-junction holds two), each of ``angle / k``.
        """
        if not self.angles_deg:
            return 0.0
        angles = np.asarray(self.angles_deg)
        k = np.maximum(1.0, np.round(angles / self.ideal_deg))
        return float(np.max(np.abs(angles / k - self.ideal_deg)))

    def to_dict(self) -> dict:
        return {
            "vertex": self.vertex,
            "kind": self.kind,
            "index": self.index,
            "x": float(self.point[0]),
            "y": float(self.point[1]),
            "angles_deg": [float(a) for a in self.angles_deg],
            "deviation_deg": self.deviation_deg,
        }


@dataclass(frozen=True)
class LayoutMeasures:
    """What :func:`layout_measures` found on a layout.

    Attributes
    ----------
    block_widths : tuple of int
        ``min(ni, nj)`` of each block, in elements.
    block_aspect_ratios : tuple of float
        Of each block, at least 1.
    junctions, singularities : tuple of VertexAngles
        The angles round each T-junction and each singularity.
    """

    block_widths: tuple[int, ...]
    block_aspect_ratios: tuple[float, ...]
    junctions: tuple[VertexAngles, ...]
    singularities: tuple[VertexAngles, ...]

    @property
    def min_block_width(self) -> int:
        """The thinnest block, in elements (0 for a layout without blocks)."""
        return min(self.block_widths, default=0)

    @property
    def max_block_aspect_ratio(self) -> float:
        return max(self.block_aspect_ratios, default=float("nan"))

    def to_dict(self) -> dict:
        """JSON-ready: the figures per block and per vertex, and the extremes."""

        def worst(angles: tuple[VertexAngles, ...]) -> float | None:
            return max((a.deviation_deg for a in angles), default=None)

        return {
            "min_block_width": self.min_block_width,
            "max_block_aspect_ratio": self.max_block_aspect_ratio,
            "max_junction_deviation_deg": worst(self.junctions),
            "max_singularity_deviation_deg": worst(self.singularities),
            "block_widths": list(self.block_widths),
            "block_aspect_ratios": [float(r) for r in self.block_aspect_ratios],
            "junctions": [a.to_dict() for a in self.junctions],
            "singularities": [a.to_dict() for a in self.singularities],
        }


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _direction(edge: LayoutEdge, from_start: bool) -> float:
    """The angle (radians) of ``edge`` leaving its start (or its end, backwards)."""
    pts = edge.points if from_start else edge.points[::-1]
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    at = DIRECTION_FRACTION * s[-1]
    x, y = np.interp(at, s, pts[:, 0]), np.interp(at, s, pts[:, 1])
    return math.atan2(y - pts[0, 1], x - pts[0, 0])


def vertex_angles(layout: BlockLayout, vertex: int) -> tuple[float, ...]:
    """Angles (degrees) between successive edges round ``vertex``, counter-clockwise.

    Examples
    --------
    A T-junction of the hand-made 4:1 rectangle layout (``tests/layouts.py``) has a through
    line (180°) and a stem at right angles: ``(90.0, 90.0, 180.0)`` in some rotation.
    """
    directions = []
    for edge in layout.edges:
        if edge.start == vertex:
            directions.append(_direction(edge, True))
        if edge.end == vertex:
            directions.append(_direction(edge, False))
    if len(directions) < 2:
        return ()
    a = np.sort(np.mod(directions, 2 * math.pi))
    gaps = np.diff(np.append(a, a[0] + 2 * math.pi))
    return tuple(float(g) for g in np.degrees(gaps))


def vertex_elements(layout: BlockLayout) -> np.ndarray:
    """Elements at each vertex of ``layout``, its valence in the mesh: one per block it is a
    corner of, two per block whose side runs through it.

    Returns
    -------
    elements : (n_vertices,) int
    """
    elements = np.zeros(len(layout.vertices), dtype=np.int64)
    for b in range(len(layout.blocks)):
        corners = set(layout.block_corners(b))
        for s in range(4):
            for vertex in layout.side_vertices(b, s)[:-1]:
                elements[vertex] += 1 if vertex in corners else 2
    return elements


def layout_measures(layout: BlockLayout, intervals) -> LayoutMeasures:
    """The :class:`LayoutMeasures` of ``layout`` meshed with ``intervals`` per edge.

    Parameters
    ----------
    layout : BlockLayout
    intervals : (n_edges,) int
        Elements along each edge (:func:`~quadblock.meshing.intervals.assign_intervals`).

    Returns
    -------
    LayoutMeasures
    """
    counts = np.asarray(intervals, dtype=np.int64).reshape(-1)
    widths, ratios = [], []
    for b, block in enumerate(layout.blocks):
        ni = int(sum(counts[r.edge] for r in block.sides[0]))
        nj = int(sum(counts[r.edge] for r in block.sides[1]))
        widths.append(min(ni, nj))
        lengths = [_length(layout.side_points(b, k)) for k in range(4)]
        along, across = (lengths[0] + lengths[2]) / 2, (lengths[1] + lengths[3]) / 2
        ratio = max(along, across) / min(along, across) if min(along, across) > 0 else math.inf
        ratios.append(float(ratio))
    found: dict[str, list[VertexAngles]] = {"junction": [], "singularity": []}
    for v, vertex in enumerate(layout.vertices):
        if vertex.kind in found:
            angles = vertex_angles(layout, v)
            point = (float(vertex.point[0]), float(vertex.point[1]))
            found[vertex.kind].append(VertexAngles(v, vertex.kind, vertex.index, point, angles))
    return LayoutMeasures(
        tuple(widths), tuple(ratios), tuple(found["junction"]), tuple(found["singularity"])
    )
