"""The decomposition that cannot fail: a pillowed midpoint subdivision (the last resort).

When no layout attempt of the method gives a valid block layout, the domain is still meshed,
by the midpoint subdivision the paper cites (Li, McKeag & Armstrong 1995/1997): a coarse
triangulation of the domain, each triangle cut into three quads through its centroid and
its edge midpoints. Every quad is a block, meshed by the same interval assignment and
transfinite interpolation as any layout, and checked by the same validation.

Cutting triangles alone cannot honour eq. (3) on the boundary: a boundary node in ``k``
triangles lies in ``k`` quads, and no triangulation gives exactly two at every point of a
smooth hole (the two triangles at each of its nodes would share one apex, inside the hole).
So the boundary is first **pillowed**: a ring of blocks one layer thick, with exactly the
``n`` blocks eq. (3) asks at every boundary node (``n`` for a corner, two elsewhere):

* a node wanting ``n >= 2`` elements sends ``n - 1`` rays into the domain, splitting its
  interior angle evenly; consecutive rays bound a kite-shaped fan block;
* a corner wanting one element is the corner of one square-ish block, whose opposite node is
  shared by the corner's two neighbouring boundary nodes (placed at the ring's thickness).

The ring's inner side is a polygon strictly inside the domain; its nodes are interior nodes of
the mesh, so any triangulation of the inner polygon will do. The inner polygon is
triangulated by Delaunay over its nodes and a lattice of interior points when that conforms
to it, and by shapely's constrained Delaunay triangulation otherwise. The interior nodes of
the subdivision are irregular (centroids valence 3, triangulation vertices valence = their
triangle count); they are the layout's singular vertices, and eq. (1) holds by construction.

The ring thickness starts at ``min(h, ...)`` and is halved until the ring is valid (simple,
properly nested, every block convex at its corners, blocks and inner polygon adding up to
the domain's area), which it becomes once the thickness is small against the domain's
narrowest gap and its curvature.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from quadblock.errors import AttemptError, format_point
from quadblock.geometry.domain import Domain, interior_angle
from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    VertexKind,
)
from quadblock.layout.model import SideRef as Ref

#: The longest boundary piece and coarse-triangle edge, in element sizes h: the blocks stay a
#: few elements across, so the transfinite maps of curved sides do not fold.
PIECE_LENGTH_IN_H = 4.0
#: A boundary piece deviates from its chord by at most this fraction of the ring thickness,
#: so that the curved side of a ring block stays clear of its straight inner side.
SAGITTA_IN_THICKNESS = 0.3
#: A point of a loop counts in another point's clearance when the way round the loop between
#: them is this many times their distance: across a slot deeper than 2.5 times its width, but
#: not across the two arms of a corner sharper than 19 deg (the kite block of a one-element
#: corner fills a sharp tip at any thickness).
CLEARANCE_DETOUR = 6.0
#: A boundary node whose interior angle is further than this from 180 deg sends rays into the
#: domain (it is a corner of ring blocks); a node nearer to straight may lie on the outer side
#: of a ring block, which then spans several boundary pieces: a polyline's vertices every h/8
#: would otherwise each be a ring block, and the inner polygon's triangles as fine (a wavy
#: outline of 1,000 segments made 19,090 blocks).
RAY_TURN = math.radians(30.0)
#: Growth of the spacing from one layer of interior points to the next, off the ring.
GRADING = 1.5
#: Rounds of splitting the ring edges a Delaunay triangulation misses, and of refining it,
#: before the last conforming triangulation is taken (the constrained triangulation of the ring
#: alone when none conformed).
REFINE_ROUNDS = 24
#: A triangle with an angle under this is refined: the quad at that corner has a scaled
#: Jacobian about its sine, 0.42 (Ruppert's refinement terminates for angles up to 20.7 deg;
#: beyond it the rounds are capped, and it mostly converges up to about 30).
REFINE_ANGLE = math.radians(25.0)
#: The refinement stops once it has this many times the points of the first conforming
#: triangulation: beside the ring's own small angles (a thin ring's fans) it can cascade.
#: Twice left 34-117 quads under SJ 0.3 on star+holes 77, 104, 200; four times 8-38.
REFINE_GROWTH = 4.0
#: Triangles with every side shorter than this fraction of the core spacing are not refined.
REFINE_FINEST = 0.02
#: Halvings of the ring thickness tried before giving up (2^-16 of the first thickness).
MAX_HALVINGS = 16
#: Relative tolerance on the ring and inner polygon's total area against the domain's.
AREA_RELATIVE = 1e-3


@dataclass(frozen=True)
class _Node:
    """A boundary node of the ring: on curve ``curve`` of loop ``loop`` at parameter ``t``."""

    loop: int
    curve: int
    t: float
    point: np.ndarray
    n: int
    corner: bool
    incoming: np.ndarray  # unit tangent arriving at the node
    outgoing: np.ndarray  # unit tangent leaving it


def _curve_params(curve, *, thickness: float, piece: float, near_start: float, near_end: float):
    """Parameters of the boundary nodes inside one curve (its start excluded, its end too).

    ``near_start``/``near_end`` (0 or the thickness) put a node at that arc length from a
    one-element corner at that end, with no other node closer to the corner.
    """
    length = curve.length
    ts = np.asarray(curve.sample_params(SAGITTA_IN_THICKNESS * thickness), float)
    s = np.asarray(curve.length_at(ts), float)
    # Pieces no longer than ``piece``: extra nodes evenly by arc length.
    extra = []
    for a, b in itertools.pairwise(s):
        k = math.ceil((b - a) / piece)
        extra.extend(a + (b - a) * np.arange(1, k) / k)
    s = np.sort(np.concatenate([s, extra]))
    # Nodes at least half a thickness apart (and from the ends): a node a hair from its
    # neighbour sends a ray that crosses the neighbour's.
    gap = 0.5 * thickness
    lo = 1.5 * near_start if near_start else gap
    hi = length - (1.5 * near_end if near_end else gap)
    kept: list[float] = []
    for value in s[(s > lo) & (s < hi)].tolist():
        if not kept or value - kept[-1] >= gap:
            kept.append(value)
    inner = np.asarray(kept, float)
    if near_start:
        inner = np.concatenate([[near_start], inner])
    if near_end:
        inner = np.concatenate([inner, [length - near_end]])
    return np.asarray(curve.param_at_length(np.asarray(inner, float)), float).reshape(-1)


@dataclass(frozen=True)
class _Thickness:
    """The ring's thickness along the boundary: ``scale`` times ``min(h, 0.3 clearance)``.

    The clearance of a boundary point is its distance to the rest of the boundary: to other
    loops, and to its own loop where that is not just the stretch it lies on (an arc-length
    gap over :data:`CLEARANCE_DETOUR` times the distance). One narrow gap then thins the ring
    there only, not along the whole boundary.
    """

    points: np.ndarray  # (k, 2) dense boundary samples
    local: np.ndarray  # (k,) min(h, 0.3 clearance) at each
    scale: float = 1.0

    @classmethod
    def of(cls, domain: Domain, size: float) -> _Thickness:
        pts, loop_of, s_of, length_of = [], [], [], []
        for li, loop in enumerate(domain.loops):
            ring = loop.sample(min(domain.tolerance.sample, 0.05 * size))
            ring = np.concatenate([ring, ring[:1]]) if not np.allclose(ring[0], ring[-1]) else ring
            step = np.linalg.norm(np.diff(ring, axis=0), axis=1)
            # Extra samples so that no stretch between two is longer than h / 4.
            runs = [ring[:1]]
            for a, b, d in zip(ring[:-1], ring[1:], step, strict=True):
                k = max(1, math.ceil(4 * d / size))
                runs.append(a + np.outer(np.arange(1, k + 1) / k, b - a))
            dense = np.concatenate(runs)[:-1]
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
            total = s[-1] + float(np.linalg.norm(dense[0] - dense[-1]))
            pts.append(dense)
            loop_of.append(np.full(len(dense), li))
            s_of.append(s)
            length_of.append(np.full(len(dense), total))
        points, loops, arc, length = (np.concatenate(x) for x in (pts, loop_of, s_of, length_of))
        # One sample per h/8 of each loop: a polyline's every vertex (10,000 of them) would
        # make millions of pairs within h / 0.3, and h/4 was the resolution asked above.
        key = loops * (1 << 40) + np.floor(arc / (size / 8)).astype(np.int64)
        keep = np.concatenate([[True], key[1:] != key[:-1]])
        points, loops, arc, length = (x[keep] for x in (points, loops, arc, length))
        return cls(points, _clearance(points, loops, arc, length, size))

    @cached_property
    def _tree(self):
        from scipy.spatial import cKDTree

        return cKDTree(self.points)

    def at(self, point) -> float:
        """The thickness at the boundary point ``point``."""
        k = int(self._tree.query(np.asarray(point, float))[1])
        return self.scale * float(self.local[k])

    def at_points(self, points) -> np.ndarray:
        """``(k,)`` the thickness at each boundary point of ``points`` ``(k, 2)``."""
        return self.scale * self.local[self._tree.query(np.asarray(points, float))[1]]

    def along(self, curve) -> float:
        """The thinnest the ring gets along ``curve``."""
        samples = curve.sample(np.inf if curve.kind == "line" else 1e-2 * curve.length)
        return float(self.at_points(samples).min())

    def halved(self) -> _Thickness:
        return replace(self, scale=0.5 * self.scale)


def _clearance(points, loops, arc, length, size: float) -> np.ndarray:
    """``(k,)`` ``min(h, 0.3 clearance)`` at each boundary sample (:class:`_Thickness`).

    The pairs of samples closer than ``h / 0.3`` come from a k-d tree, a chunk of samples at a
    time (all pairs at once of a 10,000-segment outline would be millions).
    """
    from scipy.spatial import cKDTree

    tree, local = cKDTree(points), np.full(len(points), float(size))
    chunk = 4096
    for start in range(0, len(points), chunk):
        block = cKDTree(points[start : start + chunk])
        pairs = block.sparse_distance_matrix(tree, size / 0.3, output_type="ndarray")
        i, j, dist = start + pairs["i"], pairs["j"], pairs["v"]
        gap = np.abs(arc[i] - arc[j])
        gap = np.minimum(gap, length[i] - gap)
        other = (loops[i] != loops[j]) | (gap > CLEARANCE_DETOUR * dist + 1e-12)
        i, near = i[other], 0.3 * dist[other]
        # The nearest per sample: written largest first, so that the smallest stays.
        order = np.argsort(-near, kind="stable")
        nearest = np.full(len(points), np.inf)
        nearest[i[order]] = near[order]
        local = np.minimum(local, nearest)
    return local


def _boundary_nodes(domain: Domain, *, thickness: _Thickness, piece: float) -> list[list[_Node]]:
    """The ring's boundary nodes of every loop, in loop order (curve starts always included)."""
    corner_n = {(c.loop, c.curve): c.n for c in domain.corners}
    loops = []
    for li, loop in enumerate(domain.loops):
        count = len(loop.curves)
        starts = np.array([curve.start for curve in loop.curves], float)
        at_starts = thickness.at_points(starts).tolist()
        nodes: list[_Node] = []
        for ci, curve in enumerate(loop.curves):
            n_start = corner_n.get((li, ci), 2)
            n_end = corner_n.get((li, (ci + 1) % count), 2)
            at_start, at_end = at_starts[ci], at_starts[(ci + 1) % count]
            arms = (at_start if n_start == 1 else 0.0) + (at_end if n_end == 1 else 0.0)
            if curve.length < 1.75 * arms:
                raise _Thin(f"curve {ci} of {loop.label} is shorter than 3.5 ring thicknesses")
            tangents = (_unit(loop.curves[ci - 1].end_tangent), _unit(curve.start_tangent))
            corner = (li, ci) in corner_n
            nodes.append(_Node(li, ci, 0.0, starts[ci], n_start, corner, *tangents))
            if curve.kind == "line" and curve.length <= piece and not arms:
                continue  # a short segment has no node inside (the common polyline case)
            ts = _curve_params(
                curve,
                thickness=min(at_start, at_end) if curve.kind == "line" else thickness.along(curve),
                piece=piece,
                near_start=at_start if n_start == 1 else 0.0,
                near_end=at_end if n_end == 1 else 0.0,
            )
            for t in ts.tolist():
                tangent = _unit(curve.tangent(t))
                nodes.append(_Node(li, ci, t, curve.point(t), 2, False, tangent, tangent))
        loops.append(nodes)
    return loops


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float).reshape(2)
    return v / max(float(np.hypot(*v)), 1e-300)


class _Thin(Exception):
    """The ring is too thick here: halve it and try again."""


@dataclass
class _Builder:
    """Vertices and edges of the layout under construction, edges found by their end vertices."""

    domain: Domain

    def __post_init__(self):
        self.vertices: list[LayoutVertex] = []
        self.edges: list[LayoutEdge] = []
        self.edge_of: dict[tuple[int, int], int] = {}
        self.next_on_boundary: dict[int, int] = {}  # a boundary vertex -> the next one
        self.blocks: list[Block] = []

    def vertex(self, point, kind: VertexKind | str = VertexKind.INTERIOR, n: int = 0) -> int:
        where = (float(point[0]), float(point[1]))
        self.vertices.append(LayoutVertex(where, VertexKind(kind), 0, n))
        return len(self.vertices) - 1

    def edge(self, a: int, b: int, points=None, boundary=(), patch=None) -> int:
        if points is None:
            points = [self.vertices[a].point, self.vertices[b].point]
        self.edges.append(LayoutEdge(a, b, points, boundary, patch))
        self.edge_of[(a, b)] = len(self.edges) - 1
        if boundary:
            self.next_on_boundary[a] = b
        return len(self.edges) - 1

    def ref(self, a: int, b: int) -> Ref:
        """The edge from vertex ``a`` to vertex ``b``, in that direction."""
        if (a, b) in self.edge_of:
            return Ref(self.edge_of[(a, b)], True)
        return Ref(self.edge_of[(b, a)], False)

    def block(self, *sides) -> None:
        a, b, c, d = (tuple(s) for s in sides)  # a block has four sides
        self.blocks.append(Block((a, b, c, d)))


def _interior_angle(before: np.ndarray, at: np.ndarray, after: np.ndarray) -> tuple[float, float]:
    """Direction (angle) from ``at`` to ``after`` and the interior angle to ``before``.

    The domain lies on the left of ``before -> at -> after``; the interior angle is measured
    counter-clockwise from the direction to ``after`` to the direction to ``before``.
    """
    out = math.atan2(after[1] - at[1], after[0] - at[0])
    back = math.atan2(before[1] - at[1], before[0] - at[0])
    alpha = (back - out) % (2 * math.pi)
    return out, alpha if alpha > 0 else 2 * math.pi


def _frozen(build: _Builder) -> tuple[tuple, tuple, tuple]:
    """The builder's vertices, edges and blocks as the tuples a frozen layout holds."""
    return tuple(build.vertices), tuple(build.edges), tuple(build.blocks)


@dataclass
class _Ring:
    """One loop's ring: boundary vertex ids, inner nodes per boundary node, the inner ring."""

    boundary: list[int]
    rays: list[list[int]]  # per boundary node: ray vertex ids from the forward side back
    fans: list[list[int]]  # per boundary node: the middle vertex of each fan block
    inner: list[int]  # the inner polygon's vertex ids, in the loop's direction


def _ray_nodes(nodes: list[_Node], field: _Thickness, piece: float) -> np.ndarray:
    """``(m,)`` bool: the boundary nodes of one loop that send rays (corners of ring blocks).

    A node must when it wants other than two elements, turns more than :data:`RAY_TURN`, or
    neighbours a one-element corner. Between those, the fewest further nodes are taken, each
    ring block's outer side then at most ``piece`` long and within 0.3 of the ring's
    thickness from its chord (:data:`SAGITTA_IN_THICKNESS`), as a single curved piece is.
    """
    m = len(nodes)
    pts = np.array([nd.point for nd in nodes], float)
    n = np.array([nd.n for nd in nodes])
    angle = np.array([interior_angle(nd.incoming, nd.outgoing) for nd in nodes])
    ray = (n > 2) | (np.abs(angle - math.pi) > RAY_TURN)
    ones = np.flatnonzero(n == 1)
    ray[(ones - 1) % m] = ray[(ones + 1) % m] = True
    ray[ones] = False
    stops = np.flatnonzero(ray | (n == 1))
    if len(stops) == 0:
        ray[0], stops = True, np.array([0])
    thick = field.at_points(pts)
    for a, b in zip(stops, np.roll(stops, -1), strict=True):
        run = np.arange(a, a + ((b - a - 1) % m) + 2) % m  # a, ..., b (b = a: the whole loop)
        for k in _span_ends(pts[run], thick[run], piece):
            ray[run[k]] = True
    if ray.sum() < 4:
        ray[n != 1] = True
    return ray


def _span_ends(pts: np.ndarray, thick: np.ndarray, piece: float) -> list[int]:
    """Indices in ``pts`` (a run of boundary nodes, both ends rays) of the further rays.

    A span fits when its nodes lie within 0.3 thickness of its chord, and where the
    transfinite map puts them: every boundary node is a mesh node, while the nodes of the
    block's straight inner side are spread evenly, so a short piece between long ones would
    skew its quads (their offset along the side is held under 0.3 thickness, the pieces'
    interval counts estimated as their length in h, at least one).
    """
    from itertools import accumulate

    step = np.hypot(*np.diff(pts, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(step)])
    count = np.concatenate([[0.0], np.cumsum(np.maximum(1.0, np.round(step / (piece / 4))))])
    ends: list[int] = []
    cur, last = 0, len(pts) - 1
    while True:
        reach = int(np.searchsorted(arc, arc[cur] + piece, side="right")) - 1
        ks = np.arange(cur + 1, min(max(reach, cur + 1), last) + 1)
        inner = slice(cur + 1, ks[-1] + 1)
        chord, rel = pts[ks] - pts[cur], pts[inner] - pts[cur]
        # off[k, i]: how far node i lies off the chord to node k, times the chord's length.
        off = np.abs(np.outer(chord[:, 0], rel[:, 1]) - np.outer(chord[:, 1], rel[:, 0]))
        off /= np.maximum(np.hypot(*chord.T), 1e-300)[:, None]
        # shift[k, i]: node i's arc length against where the even spread of span k puts it.
        share = (count[inner] - count[cur])[None, :] / (count[ks] - count[cur])[:, None]
        shift = np.abs((arc[inner] - arc[cur])[None, :] - share * (arc[ks] - arc[cur])[:, None])
        worst = np.maximum(off, shift)
        worst[np.triu_indices(len(ks), 0)] = 0.0
        low = np.asarray(list(accumulate(thick[inner].tolist(), min)))
        fits = worst.max(axis=1) <= SAGITTA_IN_THICKNESS * np.minimum(low, thick[cur])
        fits[0] = True
        if ks[-1] == last and fits[-1]:
            return ends
        cur = int(ks[np.flatnonzero(fits)[-1]])
        ends.append(cur)


def _ring(build: _Builder, nodes: list[_Node], field: _Thickness, ray: np.ndarray) -> _Ring:
    """Boundary vertices, ray and fan vertices of one loop (no edges yet); only the nodes
    ``ray`` send rays."""
    m = len(nodes)
    pts = [nd.point for nd in nodes]
    kinds = ["corner" if nd.corner else "boundary" for nd in nodes]
    boundary = [build.vertex(nd.point, kinds[j], nd.n) for j, nd in enumerate(nodes)]
    rays: list[list[int]] = [[] for _ in range(m)]
    fans: list[list[int]] = [[] for _ in range(m)]
    ones = [j for j in range(m) if nodes[j].n == 1]
    shared: dict[int, int] = {}
    for c in ones:
        before, after = pts[(c - 1) % m], pts[(c + 1) % m]
        # A kite: right angles at the two neighbours, so a sharp tip's block stays convex
        # (a parallelogram's angles there approach 180 deg and curved arms push them over).
        out, alpha = _interior_angle(before, pts[c], after)
        arm = 0.5 * (np.linalg.norm(before - pts[c]) + np.linalg.norm(after - pts[c]))
        bisector = out + 0.5 * alpha
        reach = arm / math.cos(0.5 * alpha)
        p = build.vertex(pts[c] + reach * np.array([math.cos(bisector), math.sin(bisector)]))
        shared[(c - 1) % m] = p
        shared[(c + 1) % m] = p
    for j in range(m):
        if nodes[j].n == 1 or not ray[j]:
            continue
        if j in shared:
            if nodes[j].n != 2:
                raise _Thin(f"node {format_point(pts[j])} next to a one-element corner")
            rays[j] = [shared[j]]
            continue
        # Rays split the angle between the true tangents: a ray along the curve's normal
        # cannot cross its neighbour's the way a bisector of two unequal chords can.
        out = math.atan2(nodes[j].outgoing[1], nodes[j].outgoing[0])
        alpha = interior_angle(nodes[j].incoming, nodes[j].outgoing)
        n = nodes[j].n
        thickness = field.at(pts[j])
        step = alpha / n
        for k in range(1, n):
            phi = out + k * step
            rays[j].append(
                build.vertex(pts[j] + thickness * np.array([math.cos(phi), math.sin(phi)]))
            )
        for k in range(1, n - 1):
            phi = out + (k + 0.5) * step
            fan = thickness / max(math.cos(0.5 * step), 0.2)
            fans[j].append(build.vertex(pts[j] + fan * np.array([math.cos(phi), math.sin(phi)])))
    inner: list[int] = []
    for j in range(m):
        # In the loop's direction a node's inner vertices run from its backward ray to its
        # forward ray: r_{n-1}, f_{n-2}, r_{n-2}, ..., f_1, r_1.
        seq = []
        for k in range(len(rays[j]) - 1, -1, -1):
            seq.append(rays[j][k])
            if k > 0:
                seq.append(fans[j][k - 1])
        for v in seq:
            if not inner or inner[-1] != v:
                inner.append(v)
    if len(inner) > 1 and inner[0] == inner[-1]:
        inner.pop()
    return _Ring(boundary, rays, fans, inner)


def _piece(domain: Domain, a: _Node, b: _Node, params: dict):
    """The boundary piece from node ``a`` to the next node ``b`` of its loop, and its points.

    ``params`` holds each curve's sampling parameters, made once per curve (sampling a long
    B-spline adaptively for each of its pieces cost a minute on the NACA 0012 in a box).
    """
    curve = domain.loops[a.loop].curves[a.curve]
    t1 = b.t if (b.curve == a.curve and b.t > a.t) else 1.0
    if curve.kind == "line":
        end = b.point if t1 < 1.0 else curve.end
        return BoundaryPiece(a.loop, a.curve, a.t, t1), np.array([a.point, end], float)
    key = (a.loop, a.curve)
    if key not in params:
        params[key] = np.asarray(curve.sample_params(domain.tolerance.sample), float)
    ts = params[key]
    ts = ts[(ts > a.t) & (ts < t1)]
    points = curve.point(np.concatenate([[a.t], ts, [t1]]))
    # Samples a hair from the ends would give a zero first or last direction.
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    keep = np.concatenate([[True], step > 1e-6 * max(step.sum(), 1e-300)])
    keep[-1] = True
    if not keep[-2] and len(points) > 2:
        keep[-2], keep[-3] = False, True
    return BoundaryPiece(a.loop, a.curve, a.t, t1), points[keep]


def _ring_edges_and_blocks(
    build: _Builder, nodes: list[_Node], ring: _Ring, mid, *, posts: bool = True
) -> None:
    """Boundary pieces, rays and the ring's blocks of one loop (``mid`` splits ring edges).

    The block between two rays is cut further by a ray to each vertex of its inner side (the
    midpoints and the triangulation's splits), from the boundary point as far along the outer
    side: the transfinite map makes every layout vertex a mesh node and spreads the others
    evenly, so on a ring thinner than the pieces, an inner node out of step with the outer
    ones slants the quads between (star+holes 200: 50 quads under SJ 0.3 in a ring 0.008 thick).
    """
    domain = build.domain
    m = len(nodes)
    params: dict = {}
    pieces = [_piece(domain, nodes[j], nodes[(j + 1) % m], params) for j in range(m)]
    lengths = np.array([np.hypot(*np.diff(pts, axis=0).T).sum() for _, pts in pieces])
    b = ring.boundary
    cuts: dict[int, list[tuple[float, int]]] = {}  # piece -> (arc length in it, inner vertex)
    cut_at: dict[int, list[tuple[int, float, int]]] = {}  # span start -> (piece, s, inner)
    for j, k in _spans(nodes, ring):
        back, fwd = ring.rays[k][-1], ring.rays[j][0]
        inner = _chain_vertices(build, mid(back, fwd))[::-1]  # from fwd to back
        cut_at[j] = _posts(build, inner, pieces, lengths, (j, k), b) if posts else []
        for q, at, w in cut_at[j]:
            if at > 0:
                cuts.setdefault(q, []).append((at, w))
            else:
                build.edge(b[q], w)
    outer_of: dict[tuple[int, int], int] = {}  # (piece, inner vertex) -> boundary vertex
    for j in range(m):
        _cut_piece(build, nodes, pieces, j, sorted(cuts.get(j, [])), outer_of, ring, params)
        for r in ring.rays[j]:
            build.edge(b[j], r)
    for j in range(m):
        k = (j + 1) % m
        if nodes[j].n == 1:
            before = (j - 1) % m
            p = ring.rays[k][0]
            build.block(
                _path(build, b[before], b[j]),
                _path(build, b[j], b[k]),
                [build.ref(b[k], p)],
                [build.ref(p, b[before])],
            )
            continue
        rays, fans = ring.rays[j], ring.fans[j]
        for f in range(len(fans)):
            r0, r1, fm = rays[f], rays[f + 1], fans[f]
            build.block([build.ref(b[j], r0)], mid(r0, fm), mid(fm, r1), [build.ref(r1, b[j])])
    for j, k in _spans(nodes, ring):
        back, fwd = ring.rays[k][-1], ring.rays[j][0]
        inner = _chain_vertices(build, mid(back, fwd))[::-1]
        stops = [(b[j], 0)]
        for q, at, w in cut_at[j]:
            stops.append((outer_of[(q, w)] if at > 0 else b[q], inner.index(w)))
        stops.append((b[k], len(inner) - 1))
        for (o0, i0), (o1, i1) in itertools.pairwise(stops):
            side = [build.ref(inner[x + 1], inner[x]) for x in range(i1 - 1, i0 - 1, -1)]
            build.block(
                _path(build, o0, o1), [build.ref(o1, inner[i1])], side, [build.ref(inner[i0], o0)]
            )


def _spans(nodes: list[_Node], ring: _Ring):
    """``(j, k)``: each ray node ``j`` and the next ray node ``k`` when no one-element corner
    lies between (the outer side of one ring block, before :func:`_posts` cuts it)."""
    m = len(nodes)
    for j in range(m):
        if nodes[j].n == 1 or not ring.rays[j]:
            continue
        k = (j + 1) % m
        while not ring.rays[k] and nodes[k].n != 1:
            k = (k + 1) % m
        if nodes[k].n != 1:
            yield j, k


def _chain_vertices(build: _Builder, chain: list[Ref]) -> list[int]:
    """The vertices of a side chain, from its start to its end."""
    first = build.edges[chain[0].edge]
    out = [first.start if chain[0].forward else first.end]
    for ref in chain:
        edge = build.edges[ref.edge]
        out.append(edge.end if ref.forward else edge.start)
    return out


def _posts(build: _Builder, inner: list[int], pieces, lengths, span_ends, b) -> list:
    """``(piece, arc length in it, inner vertex)`` of the rays cutting the span ``j -> k``.

    Each inner vertex but the ends gets the outer point as far along the outer side as it is
    along the inner side; one within 0.3 ring thickness of a boundary node takes that node
    (arc length 0 in the node's piece), one that near an end of the span, or whose ray would
    leave a block corner that is not convex, gets no ray.
    """
    j, k = span_ends
    m = len(pieces)
    pts = np.array([build.vertices[v].point for v in inner], float)
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    span = [(j + i) % m for i in range((k - j) % m or m)]
    outer = np.concatenate([[0.0], np.cumsum(lengths[span])])
    thick = min(
        math.dist(build.vertices[b[j]].point, build.vertices[inner[0]].point),
        math.dist(build.vertices[b[k]].point, build.vertices[inner[-1]].point),
    )
    near = SAGITTA_IN_THICKNESS * thick
    out, last = [], 0.0
    for x in range(1, len(inner) - 1):
        target = along[x] / along[-1] * outer[-1]
        if target - last < near or outer[-1] - target < near:
            continue
        i = int(np.argmin(np.abs(outer - target)))
        if abs(outer[i] - target) < near and 0 < i < len(span):
            post = (span[i], 0.0, inner[x])
        else:
            q = min(int(np.searchsorted(outer, target, side="right")) - 1, len(span) - 1)
            post = (span[q], float(target - outer[q]), inner[x])
        if _post_is_convex(pieces[post[0]][1], post[1], pts[x - 1 : x + 2]):
            out.append(post)
            last = outer[i] if post[1] == 0.0 else target
    return out


def _post_is_convex(points: np.ndarray, at: float, inner: np.ndarray) -> bool:
    """Whether a ray from the point ``at`` along the polyline ``points`` to ``inner[1]``
    leaves the four block corners at its ends convex (``inner``: the inner side's vertices
    before, at and after the ray's end, from the span's start)."""
    step = np.diff(points, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*step.T))])
    seg = min(int(np.searchsorted(s, at, side="right")) - 1, len(step) - 1)
    o = points[seg] + step[seg] * (at - s[seg]) / max(s[seg + 1] - s[seg], 1e-300)
    back = step[seg - 1] if at == 0.0 and seg > 0 else step[seg]
    ray = inner[1] - o

    def left(u, v) -> bool:
        return u[0] * v[1] - u[1] * v[0] > 0.05 * math.hypot(*u) * math.hypot(*v)

    return (
        left(back, ray)
        and left(step[seg], ray)
        and left(ray, inner[0] - inner[1])
        and left(inner[1] - inner[2], -ray)
    )


def _cut_piece(build, nodes, pieces, j: int, cuts, outer_of, ring, params) -> None:
    """The boundary edges of piece ``j`` (node ``j`` to the next), cut at the arc lengths of
    ``cuts`` (new boundary vertices, each with its ray to its inner vertex)."""
    domain = build.domain
    m = len(nodes)
    a = nodes[j]
    curve = domain.loops[a.loop].curves[a.curve]
    piece, points = pieces[j]
    name = domain.loops[piece.loop].names[piece.curve]
    chain = [(a, ring.boundary[j])]
    if cuts:
        s0 = float(curve.length_at(piece.t0))
        step = np.hypot(*np.diff(points, axis=0).T)
        scale = (float(curve.length_at(piece.t1)) - s0) / max(float(step.sum()), 1e-300)
        for at, w in cuts:
            t = float(np.asarray(curve.param_at_length(s0 + at * scale)).reshape(-1)[0])
            point = curve.point(t)
            v = build.vertex(point, "boundary", 2)
            chain.append((replace(a, t=t, point=point, n=2, corner=False), v))
            build.edge(v, w)
            outer_of[(j, w)] = v
    chain.append((nodes[(j + 1) % m], ring.boundary[(j + 1) % m]))
    for (na, va), (nb, vb) in itertools.pairwise(chain):
        bit, pts = _piece(domain, na, nb, params) if cuts else (piece, points)
        build.edge(va, vb, pts, (bit,), name)


def _path(build: _Builder, u: int, v: int) -> list[Ref]:
    """The boundary edges from boundary vertex ``u`` to ``v``, in the loop's direction."""
    out = []
    while u != v:
        nxt = build.next_on_boundary[u]
        out.append(build.ref(u, nxt))
        u = nxt
    return out


def _ring_polygons(build: _Builder, first_block: int) -> list[np.ndarray]:
    """The outline of each ring block made so far, from block ``first_block`` on."""
    out = []
    for block in build.blocks[first_block:]:
        pts = []
        for side in block.sides:
            for ref in side:
                e = build.edges[ref.edge]
                seg = e.points if ref.forward else e.points[::-1]
                pts.append(seg[:-1])
        out.append(np.concatenate(pts))
    return out


def _midpoints(build: _Builder):
    """``mid(u, v)``: the side chain ``u -> M -> v`` through the midpoint of edge ``uv``."""
    made: dict[tuple[int, int], int] = {}

    def mid(u: int, v: int) -> list[Ref]:
        key = (min(u, v), max(u, v))
        if key not in made:
            a, b = (np.asarray(build.vertices[x].point) for x in key)
            made[key] = build.vertex(0.5 * (a + b))
            build.edge(key[0], made[key])
            build.edge(made[key], key[1])
        return [build.ref(u, made[key]), build.ref(made[key], v)]

    return mid


def _near_ring(
    polygon, ring_ids: list[list[int]], ring_pts: np.ndarray, spacing: float
) -> np.ndarray:
    """Points inside ``polygon`` in layers along the ring's inward normals, graded.

    Layer m of a ring node of spacing s lies about ``s (1 + g + ... + g^m)`` in, its points
    ``s g^m`` apart (g = :data:`GRADING`), up to the lattice's ``spacing``: the triangles then
    grow from the ring's size to the core's instead of jumping, which makes slivers whose
    quads are flat. Points too near the boundary or each other are left out.
    """
    import shapely
    from scipy.spatial import cKDTree

    layers = []
    for ids in ring_ids:
        p = ring_pts[ids]
        before, after = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        t = after - before
        t /= np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-300)[:, None]
        normal = np.column_stack([-t[:, 1], t[:, 0]])
        size = 0.5 * (np.hypot(*(p - before).T) + np.hypot(*(after - p).T))
        depth, step = 0.8 * size, size.copy()
        while True:
            live = step < spacing
            if not live.any():
                break
            layers.append((p[live] + depth[live, None] * normal[live], step[live]))
            depth, step = depth + GRADING * step, GRADING * step
    if not layers:
        return np.zeros((0, 2))
    cand = np.concatenate([c for c, _ in layers])
    reach = np.concatenate([r for _, r in layers])
    ok = shapely.contains_xy(polygon, cand[:, 0], cand[:, 1])
    cand, reach = cand[ok], reach[ok]
    if not len(cand):
        return cand
    clear = shapely.distance(polygon.boundary, shapely.points(cand)) >= 0.6 * reach
    cand, reach = cand[clear], reach[clear]
    # Smallest first: near the ring the fine points stay, and a coarse one is kept only
    # where no finer point is within its own spacing.
    order = np.argsort(reach, kind="stable")
    cand, reach = cand[order], reach[order]
    tree, kept = cKDTree(cand), np.zeros(len(cand), bool)
    for k in range(len(cand)):
        near = tree.query_ball_point(cand[k], 0.7 * reach[k])
        if not kept[near].any():
            kept[k] = True
    return cand[kept]


def _lattice(polygon, spacing: float, placed: np.ndarray) -> np.ndarray:
    """Hexagonal lattice points inside ``polygon``, at least 0.6 spacing from its boundary
    and from the ``placed`` points."""
    import shapely

    x0, y0, x1, y1 = polygon.bounds
    rows = []
    for i, y in enumerate(np.arange(y0 + 0.5 * spacing, y1, spacing * math.sqrt(3) / 2)):
        xs = np.arange(x0 + (0.5 + 0.5 * (i % 2)) * spacing, x1, spacing)
        rows.append(np.column_stack([xs, np.full(len(xs), y)]))
    if not rows:
        return np.zeros((0, 2))
    cand = np.concatenate(rows)
    cand = cand[shapely.contains_xy(polygon, cand[:, 0], cand[:, 1])]
    if not len(cand):
        return cand
    far = shapely.distance(polygon.boundary, shapely.points(cand)) >= 0.6 * spacing
    cand = cand[far]
    if len(placed) and len(cand):
        from scipy.spatial import cKDTree

        cand = cand[cKDTree(placed).query(cand)[0] >= 0.6 * spacing]
    return cand


def _signed_areas(pts: np.ndarray, tri: np.ndarray) -> np.ndarray:
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    u, v = b - a, c - a
    return 0.5 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])


def _ccw(pts: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """``tri`` with every triangle counter-clockwise."""
    tri = tri.copy()
    cw = _signed_areas(pts, tri) < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    return tri


def _delaunay(polygon, ring_ids: list[list[int]], ring_pts: np.ndarray, spacing: float):
    """Delaunay of the ring and graded interior points, conforming and refined.

    A ring edge the Delaunay triangulation misses is split at its midpoint (a new ring point,
    on the ring) and the triangulation made again. Once it conforms, a triangle with an angle
    under :data:`REFINE_ANGLE` gets its circumcentre as a new point, or, when that lies outside
    the inner polygon or in a ring edge's diametral circle, that ring edge is split instead
    (Ruppert's refinement): the quads of a triangle's corner are as square as the corner's sine.
    Returns ``(pts, tri, ring_ids, r)`` with the ring's ``r`` points first (the given ones, then
    the splits), or None when it never conforms.
    """
    import shapely
    from scipy.spatial import Delaunay, QhullError

    ring_ids = [list(ids) for ids in ring_ids]
    interior = _near_ring(polygon, ring_ids, ring_pts, spacing)
    interior = np.concatenate([interior, _lattice(polygon, spacing, interior)])
    ring_pts = np.asarray(ring_pts, float)
    found, original, budget = None, len(ring_pts), 0
    for _ in range(REFINE_ROUNDS):
        pts = np.concatenate([ring_pts, interior])
        try:
            tri = Delaunay(pts).simplices
        except (QhullError, ValueError):
            return found
        cen = pts[tri].mean(axis=1)
        tri = _ccw(pts, tri[shapely.contains_xy(polygon, cen[:, 0], cen[:, 1])])
        # A ring edge's midpoint and its ends can make a flat triangle along the ring.
        tri = tri[_signed_areas(pts, tri) > 1e-12 * spacing * spacing]
        ring_edges = _ring_edges(ring_ids)
        have = np.isin(
            _edge_keys(ring_edges), _edge_keys(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2))
        )
        split = {tuple(e) for e in ring_edges[~have].tolist()}
        if not split:
            areas = _signed_areas(pts, tri)
            ok = math.isclose(areas.sum(), polygon.area, rel_tol=1e-9)
            if not ok or areas.min(initial=1.0) <= 1e-9 * spacing * spacing:
                return found
            # The interior points come after every ring point (old and new) in ``pts``.
            found = pts, tri, [list(ids) for ids in ring_ids], len(ring_pts)
            budget = budget or int(REFINE_GROWTH * len(pts))  # the same test on a count
            if len(pts) > budget:
                return found
            centres, split = _refinement(polygon, pts, tri, ring_edges, spacing)
            if not len(centres) and not split:
                return found
            interior = np.concatenate([interior, centres])
        ring_pts, interior = _split_ring(ring_ids, ring_pts, interior, split, spacing)
        _even_splits(ring_ids, ring_pts, original)
    return found


def _even_splits(ring_ids, ring_pts: np.ndarray, original: int) -> None:
    """Spread the split points of each ring edge evenly along it (``ring_pts`` in place).

    Halving gives pieces of 1/2, 1/4, 1/4 of an edge, while the ring block's outer side has its
    nodes evenly spaced: on a ring thinner than the pieces, the cross lines between the two
    would slant (star+holes 77: 284 quads under SJ 0.3 in the ring).
    """
    for ids in ring_ids:
        starts = [k for k, v in enumerate(ids) if v < original]
        for a, b in zip(starts, [*starts[1:], starts[0] + len(ids)], strict=True):
            run = [ids[k % len(ids)] for k in range(a, b + 1)]
            if len(run) > 2:
                f = np.linspace(0.0, 1.0, len(run))[1:-1, None]
                ring_pts[run[1:-1]] = (1 - f) * ring_pts[run[0]] + f * ring_pts[run[-1]]


def _ring_edges(ring_ids) -> np.ndarray:
    """``(k, 2)`` int: every ring edge, its smaller vertex first."""
    pairs = np.concatenate([np.column_stack([ids, np.roll(ids, -1)]) for ids in ring_ids])
    return np.sort(pairs, axis=1)


def _edge_keys(pairs: np.ndarray) -> np.ndarray:
    """One int per undirected edge ``(k, 2)``, for set tests with :func:`numpy.isin`."""
    pairs = np.sort(np.asarray(pairs, np.int64), axis=1)
    return pairs[:, 0] * (1 << 32) + pairs[:, 1]


def _split_ring(ring_ids, ring_pts, interior, split, spacing: float):
    """Split the ring edges ``split`` at their midpoints (``ring_ids`` in place); returns the
    ring points with the new ones appended and the interior points not right by them."""
    added = []
    for ids in ring_ids:
        out = []
        for a, b in itertools.pairwise([*ids, ids[0]]):
            out.append(a)
            if (min(a, b), max(a, b)) in split:
                added.append(0.5 * (ring_pts[a] + ring_pts[b]))
                out.append(len(ring_pts) + len(added) - 1)
        ids[:] = out
    if not added:
        return ring_pts, interior
    new_pts = np.asarray(added)
    if len(interior):
        from scipy.spatial import cKDTree

        # Interior points right by a new ring point would make slivers: drop them.
        interior = interior[cKDTree(new_pts).query(interior)[0] > 0.25 * spacing / 4]
    return np.concatenate([ring_pts, new_pts]), interior


def _refinement(polygon, pts: np.ndarray, tri: np.ndarray, ring_edges, spacing: float):
    """``(centres (k, 2), ring edges to split)`` for the triangles with an angle under
    :data:`REFINE_ANGLE` (one refinement round of :func:`_delaunay`).

    A triangle's small angle between two ring edges is the ring's own and stays; so do
    triangles already finer than :data:`REFINE_FINEST` of ``spacing``, which bounds the rounds
    where the ring itself is that fine.
    """
    import shapely
    from scipy.spatial import cKDTree

    a, b, c = (pts[tri[:, k]] for k in range(3))
    la, lb, lc = np.hypot(*(c - b).T), np.hypot(*(a - c).T), np.hypot(*(b - a).T)
    area2 = 2 * np.abs(_signed_areas(pts, tri))
    # The sine of each angle, opposite sides la, lb, lc: 2 area / (product of the other two).
    sines = area2[:, None] / np.column_stack([lb * lc, la * lc, la * lb])
    # An angle over 90 deg has a large sine but is not the small one: compare cosines too.
    small = np.argmin(np.column_stack([la, lb, lc]), axis=1)
    worst = sines[np.arange(len(tri)), small]
    ring = _edge_keys(ring_edges)
    vertex = tri[np.arange(len(tri)), small]
    others = tri[np.arange(len(tri))[:, None], (small[:, None] + [1, 2]) % 3]
    own = np.isin(_edge_keys(np.column_stack([vertex, others[:, 0]])), ring)
    own &= np.isin(_edge_keys(np.column_stack([vertex, others[:, 1]])), ring)
    fine = np.maximum(np.maximum(la, lb), lc) < REFINE_FINEST * spacing
    bad = np.flatnonzero((worst < math.sin(REFINE_ANGLE)) & ~own & ~fine)
    if not len(bad):
        return np.zeros((0, 2)), set()
    centres, radius = _circumcentres(a[bad], b[bad], c[bad])
    edges = np.asarray(ring_edges, int)
    mids = 0.5 * (pts[edges[:, 0]] + pts[edges[:, 1]])
    halves = 0.5 * np.hypot(*(pts[edges[:, 1]] - pts[edges[:, 0]]).T)
    dist, near = cKDTree(mids).query(centres, k=min(8, len(mids)))
    dist, near = dist.reshape(len(centres), -1), near.reshape(len(centres), -1)
    encroach = dist < halves[near]
    inside = shapely.contains_xy(polygon, centres[:, 0], centres[:, 1])
    hit = encroach.any(axis=1) | ~inside
    first = np.where(encroach.any(axis=1), np.argmax(encroach, axis=1), 0)
    split = {tuple(edges[near[k, first[k]]].tolist()) for k in np.flatnonzero(hit)}
    keep = np.flatnonzero(~hit)
    keep = keep[np.argsort(-radius[keep], kind="stable")]
    chosen: list[int] = []
    if not len(keep):
        return centres[chosen], split
    tree = cKDTree(centres[keep])
    taken = np.zeros(len(centres), bool)
    for k in keep.tolist():
        if taken[k]:
            continue
        chosen.append(k)
        # Centres of neighbouring bad triangles are often close: one of them will do.
        for j in tree.query_ball_point(centres[k], 0.5 * radius[k]):
            taken[keep[j]] = True
    return centres[chosen], split


def _circumcentres(a: np.ndarray, b: np.ndarray, c: np.ndarray):
    """``(centres (k, 2), radii (k,))`` of the triangles ``a, b, c`` (each ``(k, 2)``)."""
    u, v = b - a, c - a
    d = 2 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    uu, vv = (u * u).sum(axis=1), (v * v).sum(axis=1)
    x = (v[:, 1] * uu - u[:, 1] * vv) / d
    y = (u[:, 0] * vv - v[:, 0] * uu) / d
    return a + np.column_stack([x, y]), np.hypot(x, y)


def _relaxed(pts: np.ndarray, tri: np.ndarray, *, fixed: int, sweeps: int = 8):
    """``(pts, tri)`` with the free points (from ``fixed`` on) moved towards the mean of their
    neighbours: the band between the points near the ring and the coarse lattice otherwise
    holds slivers. A sweep is taken only while it raises the smallest sine of a triangle's
    angle, which is the scaled Jacobian of the quad at that corner.
    """
    from scipy import sparse

    n = len(pts)
    rows = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2], tri[:, 1], tri[:, 2], tri[:, 0]])
    cols = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0], tri[:, 0], tri[:, 1], tri[:, 2]])
    adjacency = sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    adjacency.data[:] = 1.0
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    free = np.arange(n) >= fixed
    score = _worst_sine(pts, tri)
    for _ in range(sweeps):
        mean = adjacency @ pts / np.maximum(degree, 1)[:, None]
        moved = pts.copy()
        moved[free] = 0.5 * pts[free] + 0.5 * mean[free]
        better = _worst_sine(moved, tri)
        if _signed_areas(moved, tri).min() <= 0 or better <= score:
            break
        pts, score = moved, better
    return pts, tri


def _worst_sine(pts: np.ndarray, tri: np.ndarray) -> float:
    """The smallest sine of any angle of any triangle (0 for a flat one)."""
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    area2 = 2 * np.abs(_signed_areas(pts, tri))
    ab, bc, ca = (np.hypot(*(q - p).T) for p, q in ((a, b), (b, c), (c, a)))
    # sin(angle at a) = 2 area / (|ab| |ca|), and likewise at b and c.
    sines = area2[:, None] / np.column_stack([ab * ca, ab * bc, bc * ca])
    return float(sines.min()) if len(sines) else 1.0


def _triangles(polygon, ring_ids: list[list[int]], ring_pts: np.ndarray, spacing: float):
    """Triangles of the inner polygon: ``(points (k, 2), triangles (t, 3) CCW, ring_ids, r)``.

    The first ``r`` points are the ring's: the given ones, then any that split a ring edge;
    ``ring_ids`` lists them ring by ring, in order. The others are new interior points.
    Delaunay over the ring and graded interior points when it can be made to conform to the
    ring, else the constrained Delaunay triangulation of the polygon alone.
    """
    import shapely

    found = _delaunay(polygon, ring_ids, ring_pts, spacing)
    if found is not None:
        pts, tri, ring_ids, fixed = found
        return (*_relaxed(pts, tri, fixed=fixed), ring_ids, fixed)
    index = {tuple(p): k for k, p in enumerate(ring_pts.tolist())}
    tri = [
        [index[tuple(c)] for c in np.asarray(g.exterior.coords)[:3].tolist()]
        for g in shapely.constrained_delaunay_triangles(polygon).geoms
    ]
    return ring_pts, _ccw(ring_pts, np.asarray(tri, int).reshape(-1, 3)), ring_ids, len(ring_pts)


def _inner_polygon(build: _Builder, rings: list[_Ring]):
    """The ring's inner polygon, once it is valid; raises :class:`_Thin` where it is not."""
    import shapely
    from shapely.geometry import Polygon

    coords = [[build.vertices[v].point for v in ring.inner] for ring in rings]
    if any(len(c) < 3 for c in coords):
        raise _Thin("an inner ring has fewer than three nodes")
    inner = Polygon(coords[0], coords[1:])
    if not inner.is_valid:
        raise _Thin(f"the inner polygon is not valid: {shapely.is_valid_reason(inner)}")
    return inner


def _check_ring(build: _Builder, inner) -> None:
    """Raise :class:`_Thin` unless every ring block is simple and convex at its corners and
    the ring and ``inner`` add up to the domain."""
    import shapely
    from shapely.geometry import Polygon

    outlines = _ring_polygons(build, 0)
    polys = [Polygon(o) for o in outlines]
    valid = shapely.is_valid(np.asarray(polys, dtype=object))
    if not valid.all():
        k = int(np.flatnonzero(~valid)[0])
        raise _Thin(f"ring block near {format_point(outlines[k].mean(axis=0))} crosses itself")
    corners_ok = [_convex_corners(build, b) for b in range(len(build.blocks))]
    if not all(corners_ok):
        k = corners_ok.index(False)
        raise _Thin(f"ring block near {format_point(outlines[k].mean(axis=0))} is not convex")
    total = inner.area + sum(p.area for p in polys)
    if not math.isclose(total, build.domain.area, rel_tol=AREA_RELATIVE):
        raise _Thin(f"the ring and the inner polygon cover {total:.6g} of {build.domain.area:.6g}")


def _convex_corners(build: _Builder, block: int) -> bool:
    """Whether every corner of ring block ``block`` turns left (a convex corner)."""
    sides = []
    for side in build.blocks[block].sides:
        pts = [
            (build.edges[r.edge].points if r.forward else build.edges[r.edge].points[::-1])
            for r in side
        ]
        sides.append(np.concatenate([pts[0], *(p[1:] for p in pts[1:])]))
    for k in range(4):
        arrive = sides[k - 1][-1] - sides[k - 1][-2]
        leave = sides[k][1] - sides[k][0]
        if arrive[0] * leave[1] - arrive[1] * leave[0] <= 0:
            return False
    return True


def _triangulated(build: _Builder, inner, rings: list[_Ring], spacing: float):
    """Triangulate the inner polygon: ``(pts, tri, vertex ids of pts, ring splits)``.

    ``splits`` maps each ring edge ``(u, v)`` (in the ring's direction) that the triangulation
    split to its vertices ``[u, s1, ..., v]``; the new ring vertices are added to ``build``.
    """
    ids = [v for ring in rings for v in ring.inner]
    ring_pts = np.array([build.vertices[v].point for v in ids], float)
    local, start = [], 0
    for ring in rings:
        local.append(list(range(start, start + len(ring.inner))))
        start += len(ring.inner)
    pts, tri, local, _ = _triangles(inner, local, ring_pts, spacing)
    if len(tri) and _signed_areas(pts, tri).min() <= 1e-12 * spacing * spacing:
        raise _Thin("the inner polygon's triangulation has a flat triangle")
    vid = ids + [build.vertex(p) for p in pts[len(ring_pts) :]]
    splits: dict[tuple[int, int], list[int]] = {}
    for ids_now in local:
        run: list[int] = []
        for k in [*ids_now, ids_now[0]]:
            if k < len(ring_pts):  # an original ring vertex: close the run
                if run:
                    splits[(vid[run[0]], vid[k])] = [vid[x] for x in [*run, k]]
                run = [k]
            else:
                run.append(k)
    splits = {key: chain for key, chain in splits.items() if len(chain) > 2}
    return pts, tri, vid, splits


def _ring_chains(mid, splits):
    """``chain(u, v)``: the side chain along ring edge ``uv`` through every midpoint, split
    where the triangulation split that ring edge."""

    def chain(u: int, v: int) -> list[Ref]:
        if (u, v) in splits:
            path = splits[(u, v)]
        elif (v, u) in splits:
            path = splits[(v, u)][::-1]
        else:
            path = [u, v]
        return [ref for a, b in itertools.pairwise(path) for ref in mid(a, b)]

    return chain


def _subdivide(build: _Builder, pts: np.ndarray, tri: np.ndarray, vid: list[int], mid) -> int:
    """Cut each triangle into three blocks through its centroid and edge midpoints."""
    for t in tri.tolist():
        a, b, c = (vid[x] for x in t)
        g = build.vertex(pts[t].mean(axis=0))
        m_ab, m_bc, m_ca = mid(a, b), mid(b, c), mid(c, a)
        ma, mb, mc = (_middle(build, chain) for chain in (m_ab, m_bc, m_ca))
        for m in (ma, mb, mc):
            build.edge(m, g)
        for m_out, m_in, out_chain, in_chain in (
            (ma, mc, m_ab, m_ca),
            (mb, ma, m_bc, m_ab),
            (mc, mb, m_ca, m_bc),
        ):
            build.block([out_chain[0]], [build.ref(m_out, g)], [build.ref(g, m_in)], [in_chain[1]])
    return len(tri)


def _middle(build: _Builder, chain: list[Ref]) -> int:
    """The midpoint vertex of a chain ``u -> M -> v``."""
    first = build.edges[chain[0].edge]
    return first.end if chain[0].forward else first.start


def _finished(build: _Builder, method: str, notes) -> BlockLayout:
    """The layout, with every irregular interior vertex a singularity of index valence - 4.

    A vertex's valence is its element count: one for each block it is a corner of, two for
    each block whose side runs through it (a ring edge's midpoint is on a ring block's side).
    """
    layout = BlockLayout(build.domain, *_frozen(build))
    valence = np.zeros(len(build.vertices), int)
    for b in range(len(build.blocks)):
        corners = set(layout.block_corners(b))
        for s in range(4):
            for v in layout.side_vertices(b, s)[:-1]:
                valence[v] += 1 if v in corners else 2
    degree = valence
    vertices = [
        LayoutVertex(v.point, VertexKind.SINGULARITY, int(degree[k]) - 4)
        if v.kind == "interior" and degree[k] != 4
        else v
        for k, v in enumerate(build.vertices)
    ]
    _, edges, blocks = _frozen(build)
    return BlockLayout(build.domain, tuple(vertices), edges, blocks, method, tuple(notes))


def fallback_layout(domain: Domain, size: float, *, method: str, reason: str = "") -> BlockLayout:
    """The pillowed midpoint subdivision of ``domain`` (module docstring), validated.

    Parameters
    ----------
    domain : Domain
    size : float
        Target element size h.
    method : str
        The method whose attempts failed; the layout records ``"<method>+fallback"``.
    reason : str
        Why the method's own layouts failed, for the note.

    Raises
    ------
    AttemptError
        When no ring thickness down to 2^-16 h gives a valid ring (a bug to report).
    """
    from quadblock.layout.validate import validate_layout

    thickness, piece = _Thickness.of(domain, float(size)), PIECE_LENGTH_IN_H * float(size)
    why, built = "", None
    for _ in range(MAX_HALVINGS):
        # Rays to the inner sides' vertices (:func:`_posts`) first; where they leave a ring
        # block that is not convex, the same thickness without them, before halving it.
        for posts in (True, False):
            try:
                built = _attempt(domain, thickness, piece, posts=posts)
                break
            except _Thin as exc:
                why = str(exc)
        if built is not None:
            break
        thickness = thickness.halved()
    else:
        raise AttemptError(f"fallback decomposition: no valid boundary ring ({why})")
    build, triangles = built
    thinnest = thickness.scale * float(thickness.local.min())
    note = (
        f"fallback decomposition used: a boundary ring at least {thinnest:.3g} thick and the "
        f"midpoint subdivision of {triangles} triangles ({len(build.blocks)} blocks)"
        + (f", because the {method} layouts failed: {reason}" if reason else "")
    )
    layout = _finished(build, f"{method}+fallback", [note])
    validate_layout(layout)
    return layout


def _attempt(domain: Domain, thickness: _Thickness, piece: float, *, posts: bool):
    """``(builder, triangle count)`` of the ring at ``thickness`` and the subdivision of its
    inner polygon; raises :class:`_Thin` where the ring is not valid."""
    build = _Builder(domain)
    loops = _boundary_nodes(domain, thickness=thickness, piece=piece)
    rings = [_ring(build, nodes, thickness, _ray_nodes(nodes, thickness, piece)) for nodes in loops]
    inner = _inner_polygon(build, rings)
    pts, tri, vid, splits = _triangulated(build, inner, rings, piece)
    mid = _midpoints(build)
    chain = _ring_chains(mid, splits)
    for nodes, ring in zip(loops, rings, strict=True):
        _ring_edges_and_blocks(build, nodes, ring, chain, posts=posts)
    _check_ring(build, inner)
    return build, _subdivide(build, pts, tri, vid, mid)
