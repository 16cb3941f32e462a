"""Build the block layout: the planar subdivision of the domain by its partition lines.

The boundary loops are split at the domain's corners, where partition lines land, and where
the patch name changes; the partition lines are split where other lines end on them
(T-junctions). The result is stored as a half-edge structure whose bounded faces are the
blocks. A face's corners are the vertices where its boundary turns by more than 45° (eq. 3
applied to the face's own angle: one element there); T-junctions and points on a smooth curve
turn by nearly 0 and are not corners. Every face must have exactly four corners.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import AttemptError, format_point
from quadblock.geometry.domain import Domain, elements_at_angle, interior_angle
from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    SideRef,
    VertexKind,
)
from quadblock.partition.crossfield import BoundaryIndex
from quadblock.partition.trace import (
    END_BOUNDARY,
    END_JUNCTION,
    SOURCE_CORNER,
    SOURCE_SINGULARITY,
    Endpoint,
    PartitionLine,
)

#: A face vertex turning by more than this is a block corner (degrees).
MIN_CORNER_TURN_DEG = 20.0
#: A fifth vertex turning by more than this means the face has five corners (degrees).
MAX_SIDE_TURN_DEG = 60.0
#: A face may bend backwards by at most this at a vertex (degrees).
MAX_REFLEX_TURN_DEG = 45.0
#: At a domain corner of n = 2 (under 225°) a face measured up to this much further past that
#: limit is taken at the limit: the chords it is measured on bend off curved sides (degrees).
CORNER_CHORD_SLACK_DEG = 15.0
#: A face of five or more corners is split from a corner this wide or wider (degrees): each
#: part then keeps a corner of at least half of it.
MIN_SPLIT_ANGLE_DEG = 150.0
#: Faces repaired (a line left out or added) before the attempt is given up.
MAX_REPAIRS = 8


@dataclass
class _BoundaryStop:
    loop: int
    curve: int
    t: float
    vertex: int


def _project_on_curve(curve, t0: float, point: np.ndarray) -> tuple[float, np.ndarray]:
    """Newton iterations for the parameter of ``point`` on ``curve`` starting from ``t0``."""
    t = float(t0)
    for _ in range(8):
        c = curve.point(t)
        d = curve.derivative(t)
        denom = float(np.dot(d, d))
        if denom <= 0:
            break
        t = min(max(t - float(np.dot(c - point, d)) / denom, 0.0), 1.0)
    return t, curve.point(t)


class _Vertices:
    def __init__(self, merge: float):
        self.items: list[LayoutVertex] = []
        self.merge = merge

    def add(self, point, kind: str, index: int = 0, n: int = 0) -> int:
        p = np.asarray(point, float)
        for k, v in enumerate(self.items):
            if math.hypot(v.point[0] - p[0], v.point[1] - p[1]) <= self.merge:
                return k
        self.items.append(LayoutVertex((float(p[0]), float(p[1])), VertexKind(kind), index, n))
        return len(self.items) - 1


def _boundary_edges(domain, stops: list[_BoundaryStop], vertices, sample_dev):
    """Split every loop at its stops into edges following the true curves."""
    edges = []
    for li, loop in enumerate(domain.loops):
        mine = sorted((s for s in stops if s.loop == li), key=lambda s: (s.curve, s.t))
        if not mine:
            raise AttemptError(
                f"block layout: {loop.label} has no vertex; nothing cuts the region around it"
            )
        count = len(loop.curves)
        for k, a in enumerate(mine):
            b = mine[(k + 1) % len(mine)]
            pieces: list[BoundaryPiece] = []
            c, t = a.curve, a.t
            # Walk forward along the loop from a to b, curve by curve.
            for _ in range(count + 1):
                if c == b.curve and (b.t > t or (b.t == t and pieces)):
                    if b.t > t:
                        pieces.append(BoundaryPiece(li, c, t, b.t))
                    break
                if t < 1.0:
                    pieces.append(BoundaryPiece(li, c, t, 1.0))
                c, t = (c + 1) % count, 0.0
                if len(mine) == 1 and c == b.curve and t >= b.t and pieces:
                    if b.t > 0:
                        pieces.append(BoundaryPiece(li, c, 0.0, b.t))
                    break
            pts: list[np.ndarray] = []
            for piece in pieces:
                curve = loop.curves[piece.curve]
                ts = curve.sample_params(sample_dev)
                ts = ts[(ts > piece.t0) & (ts < piece.t1)]
                seg = curve.point(np.concatenate([[piece.t0], ts, [piece.t1]]))
                pts.append(seg if not pts else seg[1:])
            points = np.concatenate(pts)
            names = {loop.names[p.curve] for p in pieces}
            patch = next(iter(names)) if len(names) == 1 else None
            edges.append(LayoutEdge(a.vertex, b.vertex, points, tuple(pieces), patch))
    return edges


def _departure(points: np.ndarray) -> float:
    """Angle of the direction in which a polyline leaves its first point."""
    span = np.linalg.norm(points[1:] - points[0], axis=1)
    total = span[-1] if len(span) else 0.0
    # Look a little way along the line, so that a tiny first segment does not decide.
    k = int(np.searchsorted(span, 0.05 * total)) if total > 0 else 0
    k = min(max(k, 0), len(points) - 2)
    d = points[k + 1] - points[0]
    return math.atan2(d[1], d[0])


def build_layout(
    domain: Domain,
    lines: Sequence[PartitionLine],
    singularity_index: Sequence[int],
    method: str,
    boundary: BoundaryIndex | None = None,
    notes: Sequence[str] = (),
) -> BlockLayout:
    """The block layout of ``domain`` cut by ``lines``, its three-cornered faces repaired.

    A face with three corners, two of them concave domain corners a short boundary edge apart
    whose arms converge, is a sliver triangle: the arm of one ends on the other's (a T-junction)
    before the two can run apart. Such a line is left out (:func:`_repairable`): the triangle
    joins the face beyond it, and its corner, whose angle there then asks two elements, keeps
    the n elements of eq. (3) as the middle of a block side.

    Parameters
    ----------
    domain : Domain
    lines : sequence of PartitionLine
    singularity_index : sequence of int
        Index (+1 / -1) of each singularity a line may start or end at.
    method : str
        Recorded in the layout (``"ma"`` or ``"offset"``).

    Raises
    ------
    AttemptError
        When a face does not have four corners and no line can be left out to repair it; the
        message says where.
    """
    boundary = boundary or BoundaryIndex.of(domain)
    left_out: set[int] = set()
    added: list[PartitionLine] = []
    for _ in range(MAX_REPAIRS):
        every = [*lines, *added]
        try:
            layout = _build(domain, every, singularity_index, method, boundary, left_out)
        except _FaceError as exc:
            error = exc
            line = _repairable(exc, every, left_out)
            if line is not None:
                left_out.add(line)
                continue
            split = _splitting_line(exc, every, left_out, domain=domain, boundary=boundary)
            if split is None:
                raise
            added.append(split)
            continue
        if left_out:
            note = f"{len(left_out)} line(s) ending beside a short edge's corners left out"
            notes = (*notes, note)
        if added:
            notes = (*notes, f"{len(added)} face(s) of five or more corners split from a corner")
        return replace(layout, notes=tuple(notes))
    raise error


class _FaceError(AttemptError):
    """A face without four corners: ``corners`` of them, bounded by pieces of ``lines``."""

    def __init__(self, message: str, corners: int):
        super().__init__(message)
        self.corners = corners
        #: The partition lines of the face's edges, and what its vertices are (domain
        #: corners, lines' T-junction ends), filled in by :func:`_faces_to_blocks`.
        self.lines: frozenset = frozenset()
        self.tips: frozenset = frozenset()
        #: ``(vertex, point, interior angle, bisector)`` of the face's vertices, widest first.
        self.openings: list = []
        self.vertex_tips: dict = {}


def _repairable(exc: _FaceError, lines: Sequence[PartitionLine], left_out: set) -> int | None:
    """The line to leave out of a three-cornered face, or None.

    It bounds the face, starts at a domain corner of the face and ends on another line at a
    vertex of the face, and no line ends on it (leaving it out then changes nothing else).
    """
    if exc.corners != 3:
        return None
    ended_on = {line.end.ref for line in lines if line.end.kind == END_JUNCTION}
    for k in sorted(exc.lines):
        line = lines[k]
        if (
            k not in left_out
            and k not in ended_on
            and line.start.kind == SOURCE_CORNER
            and line.end.kind == END_JUNCTION
            and ("corner", line.start.ref) in exc.tips
            and ("junction", k) in exc.tips
        ):
            return k
    return None


def _splitting_line(exc: _FaceError, lines, left_out, *, domain, boundary) -> PartitionLine | None:
    """A straight line that splits a face of five or more corners, or None.

    It leaves the face's widest corner (:data:`MIN_SPLIT_ANGLE_DEG` or more) along the
    bisector of its angle and ends where it first meets another line or the boundary: the
    corner on the far side of a five-cornered face, so that both parts have four. Only a
    singularity or a domain corner can send it (a T-junction or a landing has its count);
    validation then checks that the vertex wanted the element it gains (a singularity short
    of one arm, as when a line meant for it was cut off on its way).
    """
    if exc.corners < 5:
        return None
    for vertex, point, interior, bisector in exc.openings:
        if interior < math.radians(MIN_SPLIT_ANGLE_DEG):
            return None
        start = _source_end(exc.vertex_tips.get(vertex, ()), point)
        if start is None:
            continue
        end = _ray_end(point, bisector, lines, left_out, domain=domain, boundary=boundary)
        if end is not None:
            return PartitionLine(np.array([point, end.point], dtype=float), start, end)
    return None


def _source_end(tips, point) -> Endpoint | None:
    for kind, ref in sorted(tips):
        if kind in (SOURCE_SINGULARITY, SOURCE_CORNER):
            return Endpoint(kind, ref, (float(point[0]), float(point[1])))
    return None


def _ray_end(point, direction, lines, left_out, *, domain, boundary) -> Endpoint | None:
    """Where the ray from ``point`` along ``direction`` first meets a line or the boundary."""
    import shapely
    from shapely.geometry import LineString, Point

    origin = np.asarray(point, dtype=float)
    ray = LineString([origin, origin + 2 * domain.tolerance.diagonal * np.asarray(direction)])
    near = 1e-6 * domain.tolerance.diagonal
    best = None
    targets = [(k, LineString(line.points)) for k, line in enumerate(lines) if k not in left_out]
    for k, target in [*targets, (None, domain.polygon().boundary)]:
        for hit in shapely.get_coordinates(target.intersection(ray)):
            gap = float(np.hypot(*(hit - origin)))
            if gap > near and (best is None or gap < best[0]):
                best = (gap, k, hit, target)
    if best is None:
        return None
    _, k, hit, target = best
    spot = (float(hit[0]), float(hit[1]))
    if k is not None:
        return Endpoint(END_JUNCTION, k, spot, float(target.project(Point(hit))))
    a, b = boundary.segments[:, 0], boundary.segments[:, 1]
    ab = b - a
    f = np.clip(((hit - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-300), 0.0, 1.0)
    segment = int(np.argmin(np.hypot(*(a + f[:, None] * ab - hit).T)))
    return Endpoint(END_BOUNDARY, segment, spot)


def _build(domain, lines, singularity_index, method, boundary, left_out) -> BlockLayout:
    """The layout of ``lines`` less those in ``left_out``; :class:`_FaceError` on a bad face."""
    made = _LayoutBuilder(
        domain, lines, singularity_index=singularity_index, boundary=boundary, left_out=left_out
    )
    made.add_boundary_stops()
    made.add_line_ends()
    edges, edge_line = made.line_edges()
    outline = _boundary_edges(domain, made.stops, made.vertices, domain.tolerance.sample)
    edges = outline + edges
    edge_line = [-1] * len(outline) + edge_line
    vertices = made.vertices.items
    blocks = _faces_to_blocks(domain, vertices, edges, (edge_line, made.tips))
    return BlockLayout(domain, tuple(vertices), tuple(edges), tuple(blocks), method, ())


class _LayoutBuilder:
    """The vertices and edges of the layout of :func:`_build`, made step by step.

    The order of the steps numbers the vertices: the domain's corners and patch changes, the
    ends of the lines kept, then their junctions.

    Attributes
    ----------
    vertices : _Vertices
    stops : list of _BoundaryStop
        Where the loops are cut into boundary edges.
    starts, ends : dict of int to int
        The vertex at each end of each line kept, by line.
    splits : dict of int to list of (float, int)
        Per line, the arc lengths where other lines end on it, and their vertices.
    tips : dict of int to set
        What each vertex is to the repair of a face (build_layout): a corner, a line's end.
    """

    def __init__(self, domain, lines, *, singularity_index, boundary, left_out) -> None:
        self.domain = domain
        self.lines = lines
        self.singularity_index = singularity_index
        self.boundary = boundary
        self.kept = [k for k in range(len(lines)) if k not in left_out]
        self.vertices = _Vertices(10 * domain.tolerance.chain)
        self.stops: list[_BoundaryStop] = []
        self.corner_vertex: dict[int, int] = {}
        self.line_points: list[np.ndarray] = []
        self.starts: dict[int, int] = {}
        self.ends: dict[int, int] = {}
        self.splits: dict[int, list[tuple[float, int]]] = {k: [] for k in range(len(lines))}
        self.tips: dict[int, set] = {}

    def add_boundary_stops(self) -> None:
        """A vertex at every corner of the domain, and where the patch changes along a loop
        (that splits it too)."""
        domain, vertices = self.domain, self.vertices
        for ci, c in enumerate(domain.corners):
            v = vertices.add(c.point, "corner", n=c.n)
            self.corner_vertex[ci] = v
            self.stops.append(_BoundaryStop(c.loop, c.curve, 0.0, v))
        for li, loop in enumerate(domain.loops):
            for k in range(len(loop.curves)):
                if len(loop.curves) > 1 and loop.names[k] != loop.names[k - 1]:
                    v = vertices.add(loop.curves[k].start, "boundary", n=2)
                    if not any(s.vertex == v for s in self.stops):
                        self.stops.append(_BoundaryStop(li, k, 0.0, v))

    def endpoint_vertex(self, end, line_id: int, at_start: bool) -> int | None:
        """The vertex of ``end`` of line ``line_id``; None for a junction (resolved later)."""
        vertices = self.vertices
        if end.kind == SOURCE_SINGULARITY:
            return vertices.add(end.point, "singularity", index=self.singularity_index[end.ref])
        if end.kind == SOURCE_CORNER:
            return self.corner_vertex[end.ref]
        if end.kind == END_BOUNDARY:
            boundary, domain = self.boundary, self.domain
            li, ci = boundary.curve_of[end.ref]
            t0, t1 = boundary.params[end.ref]
            a, b = boundary.segments[end.ref]
            ab = b - a
            f = float(
                np.clip(np.dot(np.asarray(end.point) - a, ab) / max(np.dot(ab, ab), 1e-300), 0, 1)
            )
            curve = domain.loops[li].curves[ci]
            t, on_curve = _project_on_curve(curve, t0 + f * (t1 - t0), np.asarray(end.point))
            # The line ends exactly on the true curve.
            pts = self.line_points[line_id]
            pts[0 if at_start else -1] = on_curve
            if t >= 1.0 - 1e-12:
                ci, t = (ci + 1) % len(domain.loops[li].curves), 0.0
            v = vertices.add(on_curve, "boundary", n=2)
            if not any(s.vertex == v for s in self.stops):
                self.stops.append(_BoundaryStop(int(li), int(ci), float(t), v))
            return v
        return None  # a junction: resolved below

    def add_line_ends(self) -> None:
        """The vertices at the ends of the lines kept; then the junctions, where a line
        ending on another splits that other line."""
        lines, kept = self.lines, self.kept
        self.line_points = [np.array(line.points, dtype=float) for line in lines]
        for k in kept:
            start = self.endpoint_vertex(lines[k].start, k, True)
            end = self.endpoint_vertex(lines[k].end, k, False)
            if start is not None:
                self.starts[k] = start
            if end is not None:
                self.ends[k] = end
        tips = self.tips
        tips.update({v: {("corner", ci)} for ci, v in self.corner_vertex.items()})
        for k in kept:
            for tip, at in ((lines[k].start, self.starts.get(k)), (lines[k].end, self.ends.get(k))):
                if tip.kind == SOURCE_SINGULARITY and at is not None:
                    tips.setdefault(at, set()).add(("singularity", tip.ref))
            if lines[k].end.kind == END_JUNCTION:
                v = self.vertices.add(self.line_points[k][-1], "junction", n=2)
                self.ends[k] = v
                self.splits[lines[k].end.ref].append((lines[k].end.at, v))
                tips.setdefault(v, set()).add(("junction", k))

    def line_edges(self) -> tuple[list[LayoutEdge], list[int]]:
        """The edges of the lines kept, cut at their junctions, and the line of each."""
        edges: list[LayoutEdge] = []
        edge_line: list[int] = []
        items = self.vertices.items
        for k in self.kept:
            pts = self.line_points[k]
            cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
            cuts = sorted(self.splits[k])
            previous_vertex, previous_at = self.starts[k], 0.0
            for at, v in [*cuts, (cum[-1], self.ends[k])]:
                piece = _polyline_between(pts, cum, previous_at, at)
                if previous_vertex != v and len(piece) >= 2:
                    piece[0] = items[previous_vertex].point
                    piece[-1] = items[v].point
                    edges.append(LayoutEdge(previous_vertex, v, piece))
                    edge_line.append(k)
                previous_vertex, previous_at = v, at
        return edges, edge_line


def _polyline_between(points, cum, a: float, b: float) -> np.ndarray:
    inner = points[(cum > a) & (cum < b)]
    pa = np.array([np.interp(a, cum, points[:, 0]), np.interp(a, cum, points[:, 1])])
    pb = np.array([np.interp(b, cum, points[:, 0]), np.interp(b, cum, points[:, 1])])
    return np.vstack([pa, inner, pb])


def _faces_to_blocks(domain: Domain, vertices, edges, origins=None) -> list[Block]:
    """Trace the faces of the half-edge structure and cut each into its four sides.

    ``origins`` is ``(edge_line, tips)``: the partition line of each edge (-1 on the boundary)
    and what each vertex is (see :func:`_build`), for the message of a face without four
    corners (:class:`_FaceError`).
    """
    count = len(edges)
    # Half-edge 2e runs along edge e, 2e + 1 against it.
    tail = np.empty(2 * count, int)
    head = np.empty(2 * count, int)
    angle = np.empty(2 * count)
    for e, edge in enumerate(edges):
        tail[2 * e], head[2 * e] = edge.start, edge.end
        tail[2 * e + 1], head[2 * e + 1] = edge.end, edge.start
        angle[2 * e] = _departure(edge.points)
        angle[2 * e + 1] = _departure(edge.points[::-1])
    around: dict[int, list[int]] = {}
    for h in range(2 * count):
        around.setdefault(int(tail[h]), []).append(h)
    for v in around:
        around[v].sort(key=lambda h: angle[h])
    nxt = np.empty(2 * count, int)
    for h in range(2 * count):
        twin = h ^ 1
        ring = around[int(head[h])]
        # The next half-edge of the face on h's left is the one just clockwise of twin(h).
        nxt[h] = ring[(ring.index(twin) - 1) % len(ring)]
    exterior = {2 * e + 1 for e, edge in enumerate(edges) if edge.on_boundary}
    seen = np.zeros(2 * count, bool)
    blocks = []
    for h0 in range(2 * count):
        if seen[h0] or h0 in exterior:
            continue
        cycle = []
        h = h0
        while not seen[h]:
            seen[h] = True
            cycle.append(h)
            h = int(nxt[h])
        if any(x in exterior for x in cycle):
            raise AttemptError("block layout: a face runs outside the domain (crossing lines)")
        try:
            blocks.append(_block_of_cycle(domain, vertices, edges, cycle, tail, angle))
        except _FaceError as exc:
            if origins is None:
                raise
            edge_line, tips = origins
            exc.lines = frozenset(edge_line[h >> 1] for h in cycle) - {-1}
            exc.tips = frozenset().union(*(tips.get(int(tail[h]), ()) for h in cycle))
            exc.vertex_tips = {int(tail[h]): tips.get(int(tail[h]), set()) for h in cycle}
            raise
    return blocks


def _arrival(edges, h: int) -> np.ndarray:
    e = edges[h >> 1]
    pts = e.points if h % 2 == 0 else e.points[::-1]
    back = _departure(pts[::-1])
    return -np.array([math.cos(back), math.sin(back)])


def _block_of_cycle(domain, vertices, edges, cycle, tail, angle) -> Block:
    pts = np.concatenate(
        [(edges[h >> 1].points if h % 2 == 0 else edges[h >> 1].points[::-1])[:-1] for h in cycle]
    )
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    where = format_point(pts.mean(axis=0))
    if area <= 0:
        raise AttemptError(
            f"block layout: the region near {where} is not simply connected (a hole is not cut)"
        )
    # The face's four corners are where its boundary turns most (about 90° each; the outer
    # blocks of an O-grid turn 45° at a singularity); T-junctions and smooth points turn ~0.
    turns = []
    for k, h in enumerate(cycle):
        incoming = _arrival(edges, cycle[k - 1])
        outgoing = np.array([math.cos(angle[h]), math.sin(angle[h])])
        turns.append(math.pi - interior_angle(incoming, outgoing))
    turning = np.array(turns)
    raw = turning.copy()
    # At a domain corner eq. (3) decides: a face angle wanting two elements there is the
    # middle of a block side, never a block corner (the corner node then has two quads).
    # Nor is it past the reflex limit where eq. (3) gave the corner n = 2 (its angle is
    # under 225°): the face's chords a little way along curved sides bend away from their
    # tangents, by a few degrees (a 224.9° corner between arcs measured 228°).
    reflex_limit = -math.radians(MAX_REFLEX_TURN_DEG)
    for k, h in enumerate(cycle):
        vertex = vertices[int(tail[h])]
        if vertex.kind == "corner" and elements_at_angle(math.pi - turning[k]) >= 2:
            turning[k] = min(turning[k], 0.0)
        slack = reflex_limit - math.radians(CORNER_CHORD_SLACK_DEG)
        if vertex.kind == "corner" and vertex.n == 2 and turning[k] >= slack:
            turning[k] = max(turning[k], reflex_limit)
    # At a singularity every sector between two of its lines is one block corner, however
    # the lines bend near it (the 120 deg sectors of a valence-3 node turn only 60 deg).
    for k, h in enumerate(cycle):
        if vertices[int(tail[h])].kind == "singularity":
            turning[k] = max(turning[k], math.pi / 2)
    order = np.argsort(-turning, kind="stable")
    worst = int(np.argmin(turning))
    if turning[worst] < -math.radians(MAX_REFLEX_TURN_DEG):
        raise AttemptError(
            f"block layout: the face near {where} has a reflex angle of "
            f"{180 - math.degrees(turning[worst]):.1f} deg at "
            f"{format_point(vertices[int(tail[cycle[worst]])].point)}"
        )
    strong = int(np.sum(turning > math.radians(MIN_CORNER_TURN_DEG)))
    if (
        len(cycle) < 4
        or strong < 4
        or (len(cycle) > 4 and turning[order[4]] > math.radians(MAX_SIDE_TURN_DEG))
    ):
        count = max(strong, int(np.sum(turning > math.radians(MAX_SIDE_TURN_DEG))))
        exc = _FaceError(
            f"block layout: the face near {where} has {count} corners (a block needs 4)", count
        )
        # Its widest corners first, each with the bisector of its angle (into the face).
        for k in np.argsort(raw, kind="stable"):
            h = cycle[int(k)]
            a = angle[h] + 0.5 * (math.pi - raw[k])
            bisector = (math.cos(a), math.sin(a))
            vertex = int(tail[h])
            exc.openings.append((vertex, vertices[vertex].point, float(math.pi - raw[k]), bisector))
        raise exc
    corners = sorted(int(k) for k in order[:4])
    sides = []
    for s in range(4):
        a, b = corners[s], corners[(s + 1) % 4]
        span = [cycle[(a + i) % len(cycle)] for i in range((b - a) % len(cycle))]
        sides.append(tuple(SideRef(h >> 1, h % 2 == 0) for h in span))
    return Block((sides[0], sides[1], sides[2], sides[3]))
