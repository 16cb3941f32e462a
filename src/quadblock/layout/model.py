"""Data model of a block layout, shared by both methods and everything after them.

A :class:`BlockLayout` is the planar subdivision of a domain by its boundary and the partition
lines. Its vertices are boundary corners, singularities, the points where partition lines land
on the boundary or on each other (T-junctions), and any point where a block has a corner. Its
edges are polylines between two vertices; an edge on the boundary knows the curve pieces it
follows, so that mesh nodes can be put on the true curves. Every block has exactly four sides
in counter-clockwise order; a side is a chain of one or more edges (more than one where
T-junctions of neighbouring blocks split it).

Conventions
-----------
* Side ``k`` of a block runs from the block's corner ``k`` to corner ``k + 1`` (counter-
  clockwise). Sides 0 and 2 are opposite, and so are 1 and 3: in the structured mesh of the
  block, side 0 is ``j = 0`` (``i`` increasing), side 1 is ``i = ni``, side 2 is ``j = nj``
  (traversed with ``i`` decreasing), side 3 is ``i = 0`` (``j`` decreasing).
* Singularity indices follow the paper: +1 valence 5, -1 valence 3.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from quadblock.geometry.domain import Domain


def _frozen_points(points) -> np.ndarray:
    arr = np.array(points, dtype=float).reshape(-1, 2)
    arr.setflags(write=False)
    return arr


class VertexKind(StrEnum):
    """What a layout vertex is; each compares equal to its value (``"corner"``...)."""

    #: A corner of the domain; ``n`` its element count by eq. (3).
    CORNER = "corner"
    #: A singularity; ``index`` +1 or -1.
    SINGULARITY = "singularity"
    #: A partition line meets a smooth boundary point.
    BOUNDARY = "boundary"
    #: A partition line ends on another one: a T-junction, or a crossing.
    JUNCTION = "junction"
    #: Any other block corner inside the domain.
    INTERIOR = "interior"


@dataclass(frozen=True)
class LayoutVertex:
    """A vertex of the layout.

    ``kind`` is a :class:`VertexKind` (a plain string of one is taken: ``"corner"``,
    ``"singularity"``, ``"boundary"``, ``"junction"`` or ``"interior"``).
    """

    point: tuple[float, float]
    kind: VertexKind
    index: int = 0
    n: int = 0

    def __post_init__(self):
        object.__setattr__(self, "kind", VertexKind(self.kind))


@dataclass(frozen=True)
class BoundaryPiece:
    """The part ``[t0, t1]`` of curve ``curve`` of loop ``loop`` (``t1 < t0`` runs backwards)."""

    loop: int
    curve: int
    t0: float
    t1: float


@dataclass(frozen=True, eq=False)
class LayoutEdge:
    """An edge of the layout, from vertex ``start`` to vertex ``end``.

    Attributes
    ----------
    points : (k, 2) float
        Polyline from the start vertex to the end vertex, both included.
    boundary : tuple of BoundaryPiece
        Empty for a partition line; for an edge on the domain boundary, the curve pieces it
        follows, in order from ``start`` to ``end``.
    patch : str or None
        The boundary patch name of a boundary edge.
    """

    start: int
    end: int
    points: np.ndarray
    boundary: tuple[BoundaryPiece, ...] = ()
    patch: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "points", _frozen_points(self.points))
        object.__setattr__(self, "boundary", tuple(self.boundary))

    @property
    def on_boundary(self) -> bool:
        return bool(self.boundary)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())


@dataclass(frozen=True)
class SideRef:
    """One edge of a block side: edge ``edge`` traversed forwards (``forward``) or backwards."""

    edge: int
    forward: bool = True


@dataclass(frozen=True)
class Block:
    """A four-sided block: ``sides[k]`` is the chain of edges from corner k to corner k + 1."""

    sides: tuple[tuple[SideRef, ...], tuple[SideRef, ...], tuple[SideRef, ...], tuple[SideRef, ...]]

    def __post_init__(self):
        sides = tuple(tuple(s) for s in self.sides)
        if len(sides) != 4 or any(not s for s in sides):
            raise ValueError("a block has exactly four non-empty sides")
        object.__setattr__(self, "sides", sides)


@dataclass(frozen=True)
class WallLayers:
    """The band of wall-normal layers on one patch, as its layout holds it.

    Attributes
    ----------
    patch : str
        The wall's patch.
    first, ratio : float
        The first cell at the wall and the growth ratio asked (:class:`quadblock.layers.
        LayerSpec`).
    count : int
        The cells across the band: every edge of :attr:`normal_edges` has exactly this many.
    normal_edges : tuple of int
        The band's wall-normal edges, each from the wall (its start) outward; their nodes are
        graded from the wall, the first step ``first``.
    blocks : tuple of int
        Every block of the band; the smoothing does not move their nodes.
    wall_blocks : tuple of int
        The band's blocks along the wall (not the fans of its corners): side 0 on the wall,
        so that their grid columns are the wall-normal grid lines.
    normal_firsts : tuple of float
        The first step along each of :attr:`normal_edges` (empty: ``first`` on every one). An
        edge slanted to its wall (a C's end along its neighbour, a ray at an inside corner)
        is longer than the band's height there, and its first step is longer in proportion,
        so that its nodes are at the layers' wall-normal heights.
    """

    patch: str
    first: float
    ratio: float
    count: int
    normal_edges: tuple[int, ...]
    blocks: tuple[int, ...]
    wall_blocks: tuple[int, ...]
    normal_firsts: tuple[float, ...] = ()


@dataclass(frozen=True, eq=False)
class BlockLayout:
    """The multiblock decomposition of ``domain``.

    Attributes
    ----------
    domain : Domain
    vertices : tuple of LayoutVertex
    edges : tuple of LayoutEdge
    blocks : tuple of Block
    method : str
        ``"ma"``, ``"offset"``, or ``"manual"`` for a layout made by hand.
    notes : tuple of str
        What the construction had to do on this domain (merged degenerate blocks, ...).
    layers : tuple of WallLayers
        The bands of boundary layers in the layout (:mod:`quadblock.layout.band`); none for
        a layout without them.
    """

    domain: Domain
    vertices: tuple[LayoutVertex, ...]
    edges: tuple[LayoutEdge, ...]
    blocks: tuple[Block, ...]
    method: str = "manual"
    notes: tuple[str, ...] = field(default=())
    layers: tuple[WallLayers, ...] = field(default=())

    def __post_init__(self):
        for name in ("vertices", "edges", "blocks", "notes", "layers"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    def side_vertices(self, block: int, side: int) -> list[int]:
        """Vertex indices along side ``side`` of block ``block``, from its first corner."""
        chain = self.blocks[block].sides[side]
        out: list[int] = []
        for ref in chain:
            e = self.edges[ref.edge]
            a, b = (e.start, e.end) if ref.forward else (e.end, e.start)
            if not out:
                out.append(a)
            out.append(b)
        return out

    def block_corners(self, block: int) -> list[int]:
        """The four corner vertices of a block, counter-clockwise."""
        return [self.side_vertices(block, k)[0] for k in range(4)]

    def side_points(self, block: int, side: int) -> np.ndarray:
        """The polyline of a block side, from its first corner: ``(k, 2)`` float."""
        pieces: list[np.ndarray] = []
        for ref in self.blocks[block].sides[side]:
            pts = self.edges[ref.edge].points
            pts = pts if ref.forward else pts[::-1]
            pieces.append(pts if not pieces else pts[1:])
        return np.concatenate(pieces)
