"""Block layouts made by hand for the canonical domains, until the partition lines land.

:func:`manual_layout` builds a :class:`~quadblock.layout.model.BlockLayout` from vertex
coordinates and blocks given as counter-clockwise cycles of vertex ids. A block's corners are
the vertices where its boundary turns; a vertex where it goes straight on is a T-junction
(another block's corner lies on this block's side). Edges between two boundary vertices that
follow the boundary get the :class:`BoundaryPiece` s of the curves they run along, found by
projecting the vertices onto the domain's curves; every other edge is a straight line.

Each ``*_layout()`` function returns a :class:`HandLayout`: the layout and the singular
vertices a correct mesh of it has (positions and indices, +1 valence 5, -1 valence 3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from canonical import (
    ANNULUS,
    DISC,
    L_SHAPE,
    PLATE_WITH_HOLE,
    RECTANGLE_4_1,
    SQUARE,
    TRIANGLE,
    Shape,
)
from quadblock.geometry.domain import Domain
from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    SideRef,
)

#: A block boundary turning by less than this at a vertex goes straight on: a T-junction.
STRAIGHT_TURN = math.radians(20.0)
_PIECE_SAMPLES = 33


@dataclass(frozen=True, eq=False)
class HandLayout:
    name: str
    shape: Shape
    layout: BlockLayout

    @property
    def domain(self) -> Domain:
        return self.layout.domain

    @property
    def singularities(self) -> list[tuple[float, float, int]]:
        return [
            (v.point[0], v.point[1], v.index)
            for v in self.layout.vertices
            if v.kind == "singularity"
        ]


def project_to_boundary(domain: Domain, point, tol: float):
    """``(loop, curve, t)`` of the boundary point nearest ``point``, or None if farther than tol."""
    from scipy.optimize import minimize_scalar

    p = np.asarray(point, dtype=float)
    best = None
    for li, loop in enumerate(domain.loops):
        for ci, curve in enumerate(loop.curves):
            ts = np.linspace(0.0, 1.0, 257)
            d = np.linalg.norm(curve.point(ts) - p, axis=1)
            k = int(np.argmin(d))
            lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, ts.size - 1)]
            res = minimize_scalar(
                lambda t, c=curve: float(np.sum((c.point(t) - p) ** 2)),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-13},
            )
            t = float(res.x)
            for _ in range(6):  # Gauss-Newton on (C(t) - p) . C'(t) = 0: full precision
                d = curve.derivative(t)
                t = min(max(t - float(np.dot(curve.point(t) - p, d) / np.dot(d, d)), lo), hi)
            dist = float(np.hypot(*(curve.point(t) - p)))
            for end in (0.0, 1.0):
                end_dist = float(np.hypot(*(curve.point(end) - p)))
                if end_dist <= dist + 1e-15:
                    t, dist = end, end_dist
            if best is None or dist < best[3]:
                best = (li, ci, t, dist)
    if best is None or best[3] > tol:
        return None
    li, ci, t, _ = best
    count = len(domain.loops[li].curves)
    if t >= 1.0 - 1e-9:  # a point at a join names the curve that starts there
        ci, t = (ci + 1) % count, 0.0
    elif t <= 1e-9:
        t = 0.0
    return li, ci, t


def _boundary_path(domain: Domain, a, b) -> list[BoundaryPiece]:
    """Pieces from boundary position ``a`` forwards along its loop to ``b`` (same loop)."""
    loop, ca, ta = a
    _, cb, tb = b
    count = len(domain.loops[loop].curves)
    if ca == cb and tb > ta:
        return [BoundaryPiece(loop, ca, ta, tb)]
    pieces = [BoundaryPiece(loop, ca, ta, 1.0)]
    c = (ca + 1) % count
    while c != cb:
        pieces.append(BoundaryPiece(loop, c, 0.0, 1.0))
        c = (c + 1) % count
    if tb > 0.0:
        pieces.append(BoundaryPiece(loop, cb, 0.0, tb))
    return pieces


def _position_on_loop(domain: Domain, pos) -> float:
    """Arc length from the start of the loop to boundary position ``pos``."""
    loop, c, t = pos
    curves = domain.loops[loop].curves
    return float(sum(k.length for k in curves[:c]) + curves[c].length_at(t))


def _is_boundary_edge(domain, positions, a, b) -> bool:
    pa, pb = positions[a], positions[b]
    if pa is None or pb is None or pa[0] != pb[0]:
        return False
    loop = pa[0]
    total = domain.loops[loop].length
    sa, sb = _position_on_loop(domain, pa), _position_on_loop(domain, pb)
    span = (sb - sa) % total or total
    # The path from a to b along the loop must not pass another vertex or a real corner.
    for v, pv in enumerate(positions):
        if v in (a, b) or pv is None or pv[0] != loop:
            continue
        if 0.0 < (_position_on_loop(domain, pv) - sa) % total < span:
            return False
    for corner in domain.corners:
        if corner.loop != loop or corner.n == 2:
            continue
        s = _position_on_loop(domain, (loop, corner.curve, 0.0))
        if 0.0 < (s - sa) % total < span - 1e-12 * total:
            return False
    return True


def _piece_points(domain: Domain, pieces: Sequence[BoundaryPiece]) -> np.ndarray:
    out = []
    for piece in pieces:
        curve = domain.loops[piece.loop].curves[piece.curve]
        pts = curve.point(np.linspace(piece.t0, piece.t1, _PIECE_SAMPLES))
        out.append(pts if not out else pts[1:])
    return np.concatenate(out)


def _turn(u: np.ndarray, v: np.ndarray) -> float:
    return math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))


def manual_layout(
    domain: Domain, points, blocks: Sequence[Sequence[int]], *, tol: float | None = None
) -> BlockLayout:
    """A :class:`BlockLayout` of ``domain`` from vertex coordinates and block cycles.

    Parameters
    ----------
    domain : Domain
    points : (n, 2) float
        Vertex coordinates; vertices on the boundary must lie on it (within ``tol``).
    blocks : sequence of sequences of int
        Each block as a counter-clockwise cycle of vertex ids: its four corners and, between
        them, any T-junction vertices (where the block's boundary goes straight on).
    tol : float, optional
        Distance under which a vertex is on the boundary (default ``1e-9`` of the diagonal).

    Returns
    -------
    BlockLayout
        With ``method="manual"``; vertex kinds and singularity indices are worked out from
        the blocks (an interior vertex with ``k != 4`` quads around it in the mesh is a
        singularity of index ``k - 4``).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    tol = 1e-9 * domain.tolerance.diagonal if tol is None else tol
    positions = [project_to_boundary(domain, p, tol) for p in pts]
    edge_of: dict[tuple[int, int], int] = {}
    edges: list[LayoutEdge] = []

    def edge(a: int, b: int) -> SideRef:
        key = (min(a, b), max(a, b))
        if key not in edge_of:
            if _is_boundary_edge(domain, positions, a, b):
                pieces = _boundary_path(domain, positions[a], positions[b])
                name = domain.loops[pieces[0].loop].names[pieces[0].curve]
                edges.append(
                    LayoutEdge(a, b, _piece_points(domain, pieces), tuple(pieces), patch=name)
                )
            else:
                edges.append(LayoutEdge(a, b, np.array([pts[a], pts[b]])))
            edge_of[key] = len(edges) - 1
        e = edge_of[key]
        return SideRef(e, edges[e].start == a)

    def oriented(ref: SideRef) -> np.ndarray:
        p = edges[ref.edge].points
        return p if ref.forward else p[::-1]

    built = []
    # Quads at each vertex in the mesh: 1 per block having it as a corner, 2 per T-junction.
    quads_at = np.zeros(len(pts), dtype=int)
    t_junction = np.zeros(len(pts), dtype=bool)
    for cycle in blocks:
        cycle = list(cycle)
        refs = [edge(cycle[k], cycle[(k + 1) % len(cycle)]) for k in range(len(cycle))]
        corner = []
        for k in range(len(cycle)):
            incoming, outgoing = oriented(refs[k - 1]), oriented(refs[k])
            u, v = incoming[-1] - incoming[-2], outgoing[1] - outgoing[0]
            corner.append(abs(_turn(u, v)) > STRAIGHT_TURN)
        if sum(corner) != 4:
            raise ValueError(f"block {list(cycle)} has {sum(corner)} corners, not 4")
        first = corner.index(True)
        order = [(first + k) % len(cycle) for k in range(len(cycle))]
        sides: list[list[SideRef]] = []
        for k in order:
            if corner[k]:
                sides.append([])
                quads_at[cycle[k]] += 1
            else:
                quads_at[cycle[k]] += 2
                t_junction[cycle[k]] = True
            sides[-1].append(refs[k])
        built.append(Block(tuple(tuple(s) for s in sides)))

    corner_n = {}
    for c in domain.corners:
        corner_n[(c.loop, c.curve)] = c.n
    vertices = []
    for v, p in enumerate(pts):
        pos = positions[v]
        point = (float(p[0]), float(p[1]))
        if pos is not None:
            n = corner_n.get((pos[0], pos[1])) if pos[2] == 0.0 else None
            if n is not None:
                vertices.append(LayoutVertex(point, "corner", n=n))
            else:
                vertices.append(LayoutVertex(point, "boundary"))
        elif quads_at[v] != 4:
            vertices.append(LayoutVertex(point, "singularity", index=int(quads_at[v] - 4)))
        else:
            vertices.append(LayoutVertex(point, "junction" if t_junction[v] else "interior"))
    return BlockLayout(domain, tuple(vertices), tuple(edges), tuple(built), method="manual")


# -- the hand-made layouts --------------------------------------------------------------------


def square_1_layout() -> HandLayout:
    domain = SQUARE.domain()
    pts = [(0, 0), (1, 0), (1, 1), (0, 1)]
    return HandLayout("square_1", SQUARE, manual_layout(domain, pts, [[0, 1, 2, 3]]))


def square_2x2_layout(centre=(0.5, 0.5), name: str = "square_2x2") -> HandLayout:
    """Four blocks of the unit square meeting at ``centre`` (off-centre: uneven spacing)."""
    domain = SQUARE.domain()
    cx, cy = centre
    pts = [(x, y) for y in (0.0, cy, 1.0) for x in (0.0, cx, 1.0)]
    blocks = [[k, k + 1, k + 4, k + 3] for k in (0, 1, 3, 4)]
    return HandLayout(name, SQUARE, manual_layout(domain, pts, blocks))


def square_off_centre_layout() -> HandLayout:
    """The 2 x 2 square split at (0.37, 0.58): blocks of unequal sides, uneven boundary spacing."""
    return square_2x2_layout((0.37, 0.58), "square_off_centre")


def rectangle_t_layout() -> HandLayout:
    """The 4:1 rectangle: one tall block, then one block on top spanning two below.

    Two T-junctions: (2, 0.5) on the right side of the tall block, (3, 0.5) on the bottom
    side of the top block.
    """
    domain = RECTANGLE_4_1.domain()
    pts = [
        (0, 0),  # 0
        (2, 0),  # 1
        (3, 0),  # 2
        (4, 0),  # 3
        (4, 0.5),  # 4
        (4, 1),  # 5
        (2, 1),  # 6
        (0, 1),  # 7
        (2, 0.5),  # 8
        (3, 0.5),  # 9
    ]
    blocks = [[0, 1, 8, 6, 7], [1, 2, 9, 8], [2, 3, 4, 9], [8, 9, 4, 5, 6]]
    return HandLayout("rectangle_t", RECTANGLE_4_1, manual_layout(domain, pts, blocks))


def l_shape_layout() -> HandLayout:
    domain = L_SHAPE.domain()
    pts = [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2), (0, 1)]
    blocks = [[0, 1, 4, 7], [1, 2, 3, 4], [7, 4, 5, 6]]
    return HandLayout("l_shape", L_SHAPE, manual_layout(domain, pts, blocks))


def disc_layout(
    half: float = 0.45, angles=(-45.0, 45.0, 135.0, 225.0), name: str = "disc"
) -> HandLayout:
    """O-grid of the unit disc: an inner square of half-width ``half`` and four blocks.

    The outer blocks meet the circle at ``angles`` (degrees), one per corner of the square.
    """
    domain = DISC.domain()
    inner = [(half, -half), (half, half), (-half, half), (-half, -half)]
    outer = [(math.cos(math.radians(a)), math.sin(math.radians(a))) for a in angles]
    pts = inner + outer
    blocks = [[0, 1, 2, 3]] + [[k, 4 + k, 4 + (k + 1) % 4, (k + 1) % 4] for k in range(4)]
    return HandLayout(name, DISC, manual_layout(domain, pts, blocks))


def disc_uneven_layout() -> HandLayout:
    """The O-grid with arcs of 90°, 90°, 80° and 100°: opposite arcs get equal counts, so the
    spacing along the circle jumps until the smoothing evens it out."""
    return disc_layout(angles=(-40.0, 50.0, 140.0, 220.0), name="disc_uneven")


def annulus_layout() -> HandLayout:
    """Four blocks between the circles of radius 1 and 2, cut at 45° + k 90°."""
    domain = ANNULUS.domain()
    angles = [math.radians(-45 + 90 * k) for k in range(4)]
    inner = [(math.cos(a), math.sin(a)) for a in angles]
    outer = [(2 * math.cos(a), 2 * math.sin(a)) for a in angles]
    pts = inner + outer
    blocks = [[k, 4 + k, 4 + (k + 1) % 4, (k + 1) % 4] for k in range(4)]
    return HandLayout("annulus", ANNULUS, manual_layout(domain, pts, blocks))


def plate_with_hole_layout(half: float = 0.6) -> HandLayout:
    """The plate [0, 4] x [0, 2] with a hole of radius 0.5 at (2, 1): eight blocks.

    An O-grid of four blocks around the hole, out to the square of half-width ``half``; a
    strip along the whole top and one along the whole bottom; one block at each end. The
    square's corners are T-junctions on the strips' sides with five quads around them: the
    four valence-5 singularities that eq. (1) asks (four 90° corners, chi = 0: N_R = +4).
    """
    domain = PLATE_WITH_HOLE.domain()
    cx, cy, r = 2.0, 1.0, 0.5
    d = r * math.sqrt(0.5)
    hole = [(cx + d, cy - d), (cx + d, cy + d), (cx - d, cy + d), (cx - d, cy - d)]  # 0-3
    square = [
        (cx + half, cy - half),
        (cx + half, cy + half),
        (cx - half, cy + half),
        (cx - half, cy - half),
    ]  # 4-7
    y0, y1 = cy - half, cy + half
    frame = [
        (0, 0),  # 8
        (4, 0),  # 9
        (4, y0),  # 10
        (4, y1),  # 11
        (4, 2),  # 12
        (0, 2),  # 13
        (0, y1),  # 14
        (0, y0),  # 15
    ]
    pts = hole + square + frame
    # O-grid block k: out from the hole, along the square, back to the hole (which runs CW).
    ogrid = [[k, 4 + k, 4 + (k + 1) % 4, (k + 1) % 4] for k in range(4)]
    blocks = [
        *ogrid,
        [8, 9, 10, 4, 7, 15],  # bottom strip; 4 and 7 are T-junctions
        [14, 6, 5, 11, 12, 13],  # top strip; 6 and 5 are T-junctions
        [4, 10, 11, 5],  # right end
        [15, 7, 6, 14],  # left end
    ]
    return HandLayout("plate_with_hole", PLATE_WITH_HOLE, manual_layout(domain, pts, blocks))


def triangle_layout() -> HandLayout:
    """Three blocks meeting at the centre of the equilateral triangle: one valence-3 node."""
    domain = TRIANGLE.domain()
    corners = [tuple(c.point) for c in domain.corners]
    # Order the corners counter-clockwise around the centre.
    centre = np.mean(corners, axis=0)
    corners.sort(key=lambda p: math.atan2(p[1] - centre[1], p[0] - centre[0]))
    mids = [tuple((np.array(corners[k]) + corners[(k + 1) % 3]) / 2) for k in range(3)]
    pts = [*corners, *mids, tuple(centre)]  # corners 0-2, midpoints 3-5, centre 6
    blocks = [[k, 3 + k, 6, 3 + (k - 1) % 3] for k in range(3)]
    return HandLayout("triangle", TRIANGLE, manual_layout(domain, pts, blocks))


HAND_LAYOUTS = (
    square_1_layout,
    square_2x2_layout,
    square_off_centre_layout,
    rectangle_t_layout,
    l_shape_layout,
    disc_layout,
    disc_uneven_layout,
    annulus_layout,
    plate_with_hole_layout,
    triangle_layout,
)


def all_layouts() -> list[HandLayout]:
    return [make() for make in HAND_LAYOUTS]
