"""Sliver blocks removed from a valid layout by collapsing their sheets (paper Fig. 29; issue 12).

A **sliver** is a block under :data:`MIN_WIDTH` elements across where the domain itself is
wider than :data:`WIDE_DOMAIN` h: the strip between two partition lines that leave nearby
singularities or T-junctions almost parallel (Fig. 29a/b), or between a line and the wall it
runs along. A thin block where the domain is thin (a ring between a hole and a near wall) is
forced by the geometry and is left alone.

A sliver is removed by collapsing its **sheet**: the blocks joined through its two short sides
(the rungs), then through the opposite sides of every block whose whole side is a rung, until
the sheet ends on the boundary or on part of a side of a larger block. Every rung shrinks to a
point and every collapsed block's two long sides (its rails) become one line:

* two partition lines become their average (Fig. 29: "a line based on AC and CB"), and a
  T-junction at a rung's end moves onto the singularity or line at its other end;
* a partition line running along a wall goes onto the wall, and the lines that ended on it land
  on the wall instead.

A collapse is refused when it would merge two corners or two singularities, put a singularity
on the boundary, or shrink a block to nothing; it is kept (:func:`simplified_layout`) only when
the layout stays valid (:func:`~quadblock.layout.validate.validate_layout`, every vertex with
the elements its class asks: 2 on a smooth boundary, 4 inside, eq. (3) at corners, 4 + index at
singularities), the interval assignment stays feasible, and there are fewer slivers.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import AttemptError
from quadblock.layout.build import _boundary_edges, _BoundaryStop
from quadblock.layout.measures import layout_measures, vertex_elements
from quadblock.layout.model import (
    Block,
    BlockLayout,
    LayoutEdge,
    LayoutVertex,
    SideRef,
    VertexKind,
)

#: A block fewer elements across than this is a sliver (issue 12: "thinner than 3 elements").
MIN_WIDTH = 3
#: ... where the domain across the block is wider than this many h (issue 12: "wider than 6 h");
#: where it is narrower, the geometry forces thin blocks.
WIDE_DOMAIN = 6.0
#: A collapse may leave the angles at T-junctions and singularities at most this far from a
#: regular mesh's (degrees, :attr:`~quadblock.layout.measures.VertexAngles.deviation_deg`), or
#: no further than they were: merging two singularities' arms can leave a valence-5 node with
#: four lines, one sector holding two elements of 50-65 deg, a worse mesh than the sliver
#: (the heptagon by offset: 13 blocks -> 7, 98 % of the elements above SJ 0.95 -> 50 %; with
#: this limit, 11 blocks and 98 %). The pipeline also tries the collapse without the limit
#: and keeps whichever meshes best.
MAX_ANGLE_DEVIATION_DEG = 30.0
#: At most this many collapses are tried on one layout (each is a validation and an interval
#: assignment, some 10-100 ms): the pass stays a fraction of the meshing on large layouts.
MAX_TRIALS = 100
#: Points along each rail when two rails are averaged into one line.
RAIL_SAMPLES = 65
#: Two sheets of as many blocks whose areas differ by at most this fraction are twins (mirror
#: images, collapsed together): mirrored layouts' blocks agree to round-off (1e-12), and
#: sheets that are not twins differ by far more than this.
TWIN_AREA = 1e-6


class CollapseRefused(AttemptError):
    """A sheet cannot be collapsed: the layout keeps it."""


@dataclass(frozen=True)
class Sliver:
    """A block under :data:`MIN_WIDTH` elements across where the domain is wider than
    :data:`WIDE_DOMAIN` h.

    Attributes
    ----------
    block : int
    width : int
        Elements across.
    rungs : int
        Its short sides are ``rungs`` and ``rungs + 2`` (0 or 1).
    domain_width : float
        The domain's width across the block, through its middle, in h.
    """

    block: int
    width: int
    rungs: int
    domain_width: float


def _side_midpoint(points: np.ndarray) -> np.ndarray:
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    half = 0.5 * s[-1]
    return np.array([np.interp(half, s, points[:, 0]), np.interp(half, s, points[:, 1])])


def domain_width_across(layout: BlockLayout, block: int, rungs: int, polygon=None) -> float:
    """The domain's width across ``block``: the chord of the domain through the middle of the
    block, between the midpoints of its two long sides (``rungs + 1`` and ``rungs + 3``).
    """
    import shapely

    polygon = polygon if polygon is not None else layout.domain.polygon()
    a = _side_midpoint(layout.side_points(block, (rungs + 1) % 4))
    b = _side_midpoint(layout.side_points(block, (rungs + 3) % 4))
    middle, across = (a + b) / 2, b - a
    norm = float(np.hypot(*across))
    if norm == 0.0:
        return 0.0
    reach = 2.0 * layout.domain.tolerance.diagonal * across / norm
    chord = shapely.LineString([middle - reach, middle + reach]).intersection(polygon)
    pieces = [g for g in getattr(chord, "geoms", [chord]) if g.length > 0]
    centre = shapely.Point(middle)
    return min(pieces, key=lambda g: g.distance(centre), default=chord).length


def slivers(layout: BlockLayout, intervals, size: float) -> tuple[Sliver, ...]:
    """The :class:`Sliver` blocks of ``layout`` meshed with ``intervals`` (``(n_edges,)`` int)."""
    counts = np.asarray(intervals, dtype=np.int64).reshape(-1)
    polygon = None
    found = []
    for b, block in enumerate(layout.blocks):
        ni = int(sum(counts[r.edge] for r in block.sides[0]))
        nj = int(sum(counts[r.edge] for r in block.sides[1]))
        width = min(ni, nj)
        if width >= MIN_WIDTH:
            continue
        polygon = polygon if polygon is not None else layout.domain.polygon()
        rungs = 1 if nj <= ni else 0
        across = domain_width_across(layout, b, rungs, polygon) / size
        if across > WIDE_DOMAIN:
            found.append(Sliver(b, width, rungs, across))
    return tuple(found)


def simplified_layout(
    layout: BlockLayout,
    intervals,
    size: float,
    *,
    assign,
    singularities=(),
    max_deviation: float | None = MAX_ANGLE_DEVIATION_DEG,
) -> tuple[BlockLayout, np.ndarray]:
    """``(layout, intervals)`` with the sheets of its slivers collapsed where that helps.

    Each collapse is kept only when the layout stays valid (:func:`check_collapsed`) and
    feasible, has fewer :func:`slivers`, and its angles stay within ``max_deviation`` (or no
    worse). The layout's notes count the blocks before and after; ``layout`` itself comes
    back when nothing was collapsed.

    Parameters
    ----------
    layout : BlockLayout
        A valid layout.
    intervals : (n_edges,) int
        Its interval assignment.
    size : float
        Target element size h.
    assign : callable
        ``assign(layout, size) -> (n_edges,) int``, raising AttemptError when the layout
        admits no interval assignment (:func:`~quadblock.meshing.intervals.assign_intervals`;
        passed in, since the mesh stage lies above this one).
    singularities : sequence of Singularity
        Those :func:`~quadblock.layout.validate.validate_layout` checks.
    max_deviation : float or None
        The angle limit (degrees) of :data:`MAX_ANGLE_DEVIATION_DEG`; None: no limit.
    """
    before = len(layout.blocks)
    current = slivers(layout, intervals, size)
    refused: set[frozenset] = set()
    trials = 0
    while current and trials < MAX_TRIALS:
        for group in twin_sheets(layout, intervals, current):
            key = frozenset(_sheet_key(layout, block, rungs) for block, rungs in group)
            if key in refused:
                continue
            trials += 1
            if trials > MAX_TRIALS:
                break
            try:
                trial = collapsed_sheets(layout, group)
                check_collapsed(trial, singularities)
                counts = assign(trial, size)
            except AttemptError:
                refused.add(key)
                continue
            after = slivers(trial, counts, size)
            if len(after) < len(current) and _angles_kept(
                layout, intervals, trial, counts, max_deviation
            ):
                layout, intervals, current = trial, counts, after
                break
            refused.add(key)
        else:
            break
    if len(layout.blocks) != before:
        note = f"sliver sheets collapsed: {before} blocks -> {len(layout.blocks)}"
        layout = replace(layout, notes=(*layout.notes, note))
    return layout, np.asarray(intervals)


def twin_sheets(layout: BlockLayout, intervals, found) -> list[tuple[tuple[int, int], ...]]:
    """The sheets through the slivers ``found``, in groups of twins to collapse together, the
    groups in an order that does not depend on how the layout numbers its blocks.

    Each sheet is ``(block, rungs)``; a sliver as long as wide gives both of its sheets (which
    one is the rung is a choice that a mirror image makes the other way). Sheets of the same
    number of blocks and the same area (within :data:`TWIN_AREA` of it) are twins: a
    mirror-symmetric layout's mirror images of one sheet. Collapsing them one at a time would
    make the second depend on where the first put its lines, so a group is collapsed at once
    or not at all. The groups go largest sheets first.
    """
    counts = np.asarray(intervals, dtype=np.int64).reshape(-1)
    sheets: dict[frozenset[int], tuple[float, int, tuple[int, int]]] = {}
    for sliver in found:
        block = layout.blocks[sliver.block]
        ni, nj = (int(sum(counts[r.edge] for r in block.sides[s])) for s in (0, 1))
        for rungs in (0, 1) if ni == nj else (sliver.rungs,):
            try:
                edges, members = sheet(layout, sliver.block, rungs)
            except CollapseRefused:
                continue
            area = sum(_block_area(layout, b) for b in members)
            sheets.setdefault(edges, (area, len(members), (sliver.block, rungs)))
    ordered = sorted(sheets.values(), key=lambda x: (-x[1], -x[0]))
    groups: list[list[tuple[float, int, tuple[int, int]]]] = []
    for item in ordered:
        last = groups[-1][-1] if groups else None
        if last and last[1] == item[1] and last[0] - item[0] <= TWIN_AREA * last[0]:
            groups[-1].append(item)
        else:
            groups.append([item])
    return [tuple(item[2] for item in group) for group in groups]


def _block_area(layout: BlockLayout, block: int) -> float:
    from quadblock.geometry.domain import signed_area
    from quadblock.layout.validate import block_polygon

    return abs(signed_area(block_polygon(layout, block)))


def _worst_angle(layout: BlockLayout, intervals) -> float:
    measures = layout_measures(layout, intervals)
    found = [a.deviation_deg for a in (*measures.junctions, *measures.singularities)]
    return max(found, default=0.0)


def _angles_kept(layout, intervals, trial, counts, limit: float | None) -> bool:
    """Are the angles of ``trial`` within ``limit`` degrees, or no worse than ``layout``'s?"""
    if limit is None:
        return True
    limit = max(limit, _worst_angle(layout, intervals))
    return _worst_angle(trial, counts) <= limit


def _sheet_key(layout: BlockLayout, block: int, rungs: int) -> tuple:
    """What identifies a sheet across layouts: its rung edges' midpoints, rounded."""
    digits = 9 - math.floor(math.log10(layout.domain.tolerance.diagonal))
    points = []
    for side in (rungs, rungs + 2):
        for ref in layout.blocks[block].sides[side]:
            pts = layout.edges[ref.edge].points
            points.append(tuple(np.round(pts[len(pts) // 2], digits)))
    return tuple(sorted(points))


def check_collapsed(layout: BlockLayout, singularities=()) -> None:
    """:func:`~quadblock.layout.validate.validate_layout`, and every vertex with the elements
    its class asks: 2 at a point of a smooth boundary curve, 4 inside (a collapse can move a
    line's end anywhere, so this is checked here, not assumed as the layout build may).

    Raises
    ------
    AttemptError
    """
    from quadblock.layout.validate import validate_layout

    validate_layout(layout, singularities)
    elements = vertex_elements(layout)
    wanted = {"boundary": 2, "junction": 4, "interior": 4}
    for k, vertex in enumerate(layout.vertices):
        if vertex.kind in wanted and elements[k] != wanted[vertex.kind]:
            raise CollapseRefused(
                f"a {vertex.kind} vertex gets {elements[k]} elements, not {wanted[vertex.kind]}"
            )


def sheet(layout: BlockLayout, block: int, rungs: int) -> tuple[frozenset[int], tuple[int, ...]]:
    """The rung edges and the blocks of the sheet through ``block``'s sides ``rungs`` and
    ``rungs + 2``: ``(edges, blocks)``.

    Raises
    ------
    CollapseRefused
        When a block would lose two neighbouring sides (it would shrink to a point).
    """
    return _grown_sheet(layout, {(block, rungs)})


def _grown_sheet(layout: BlockLayout, seeds) -> tuple[frozenset[int], tuple[int, ...]]:
    """The rung edges and blocks of the sheets through ``seeds`` (``(block, rungs)`` pairs),
    grown together: a block side made whole by two sheets' rungs is a rung too."""
    edges = {
        ref.edge
        for block, rungs in seeds
        for s in (rungs, rungs + 2)
        for ref in layout.blocks[block].sides[s]
    }
    while True:
        grown = False
        for other in layout.blocks:
            full = [all(r.edge in edges for r in side) for side in other.sides]
            for s in range(4):
                if full[s] and not full[(s + 2) % 4]:
                    edges.update(r.edge for r in other.sides[(s + 2) % 4])
                    grown = True
        if not grown:
            break
    members = []
    for b, other in enumerate(layout.blocks):
        full = [all(r.edge in edges for r in side) for side in other.sides]
        if sum(full) == 4 or (sum(full) >= 2 and not (full[0] == full[2] and full[1] == full[3])):
            raise CollapseRefused(f"block {b} would shrink to a point")
        if any(full):
            members.append(b)
    return frozenset(edges), tuple(members)


def collapsed_sheet(layout: BlockLayout, block: int, rungs: int) -> BlockLayout:
    """``layout`` with the :func:`sheet` through ``block`` collapsed: its rungs shrunk to
    points, its blocks removed and each one's two rails made one line. Not validated.

    Raises
    ------
    CollapseRefused
        When the collapse would merge two corners or two singularities, put a singularity on
        the boundary, or lay a rail on the boundary where it is not one edge chain.
    """
    return collapsed_sheets(layout, [(block, rungs)])


def collapsed_sheets(layout: BlockLayout, seeds) -> BlockLayout:
    """``layout`` with the sheets through ``seeds`` (``(block, rungs)`` pairs) collapsed at
    once, as :func:`collapsed_sheet` collapses one. Not validated.

    Raises
    ------
    CollapseRefused
    """
    return _Collapse(layout, *_grown_sheet(layout, seeds)).result()


@dataclass(frozen=True)
class _Stop:
    """Where a vertex sits on the boundary: parameter ``t`` of curve ``curve`` of ``loop``."""

    loop: int
    curve: int
    t: float


class _Collapse:
    """The steps of :func:`collapsed_sheet` over one layout (a private work object)."""

    def __init__(self, layout: BlockLayout, edges: frozenset[int], members: tuple[int, ...]):
        self.layout = layout
        self.gone = edges
        self.members = set(members)
        self.stops = self._boundary_stops()
        self.position = {v: np.asarray(x.point, float) for v, x in enumerate(layout.vertices)}
        self.kind = {v: (x.kind, x.index, x.n) for v, x in enumerate(layout.vertices)}
        self.root = list(range(len(layout.vertices)))
        #: Old rail edge -> what replaces it, in its own direction (see :func:`_expanded`).
        self.replaced: dict[int, list[tuple]] = {}
        #: The averaged rails' pieces: ``(start, end, points)``, start and end old vertex ids.
        self.new_edges: list[tuple[int, int, np.ndarray]] = []

    # -- vertices -------------------------------------------------------------------------------

    def _boundary_stops(self) -> dict[int, _Stop]:
        stops = {}
        for edge in self.layout.edges:
            if edge.on_boundary:
                first, last = edge.boundary[0], edge.boundary[-1]
                stops[edge.start] = self._normal_stop(first.loop, first.curve, first.t0)
                stops[edge.end] = self._normal_stop(last.loop, last.curve, last.t1)
        return stops

    def _normal_stop(self, loop: int, curve: int, t: float) -> _Stop:
        count = len(self.layout.domain.loops[loop].curves)
        if t >= 1.0 - 1e-12:
            return _Stop(loop, (curve + 1) % count, 0.0)
        return _Stop(loop, curve, float(t))

    def find(self, v: int) -> int:
        while self.root[v] != v:
            self.root[v] = self.root[self.root[v]]
            v = self.root[v]
        return v

    def _merge_groups(self) -> None:
        """Every rung's ends become one vertex, placed by the rule of the module docstring."""
        for e in self.gone:
            edge = self.layout.edges[e]
            a, b = self.find(edge.start), self.find(edge.end)
            if a != b:
                self.root[max(a, b)] = min(a, b)
        groups: dict[int, list[int]] = {}
        for v in range(len(self.root)):
            groups.setdefault(self.find(v), []).append(v)
        for rep, group in groups.items():
            if len(group) > 1:
                self._place(rep, group)

    def _place(self, rep: int, group: list[int]) -> None:
        kinds = {v: self.layout.vertices[v].kind for v in group}
        fixed = [v for v in group if kinds[v] in ("corner", "singularity")]
        on_boundary = [v for v in group if kinds[v] in ("corner", "boundary")]
        where = self.layout.vertices[group[0]].point
        if len(fixed) > 1:
            raise CollapseRefused(f"two corners or singularities would merge near {where}")
        if fixed and kinds[fixed[0]] == "singularity" and on_boundary:
            raise CollapseRefused(f"a singularity would go onto the boundary near {where}")
        patches = [v for v in on_boundary if v not in fixed and self._splits_patches(v)]
        if patches and (fixed or len(on_boundary) > 1):
            # The point where one patch name ends and the next begins stays where it is.
            raise CollapseRefused(f"a patch's end would move near {where}")
        if fixed:
            keep = fixed[0]
        elif len(on_boundary) == 1:
            keep = on_boundary[0]
        elif on_boundary:
            keep = self._boundary_midpoint(on_boundary)
        else:
            self.position[rep] = np.mean([self.position[v] for v in group], axis=0)
            self.kind[rep] = (VertexKind.JUNCTION, 0, 2)
            return
        self.position[rep] = self.position[keep]
        self.kind[rep] = self.kind[keep]
        if keep in self.stops:
            self.stops[rep] = self.stops[keep]

    def _splits_patches(self, v: int) -> bool:
        """Is boundary vertex ``v`` where one patch name of its loop gives way to another?"""
        stop = self.stops.get(v)
        if stop is None or stop.t != 0.0:
            return False
        names = self.layout.domain.loops[stop.loop].names
        return len(names) > 1 and names[stop.curve] != names[stop.curve - 1]

    def _boundary_midpoint(self, vertices: list[int]) -> int:
        """Two landing points of lines on one boundary edge meet halfway along it."""
        rungs = [
            e
            for e in self.gone
            if self.layout.edges[e].on_boundary
            and {self.layout.edges[e].start, self.layout.edges[e].end} == set(vertices)
        ]
        if len(vertices) != 2 or len(rungs) != 1:
            raise CollapseRefused("more than two boundary points would merge")
        edge = self.layout.edges[rungs[0]]
        curves = self.layout.domain.loops[edge.boundary[0].loop].curves
        lengths = [
            abs(float(curves[p.curve].length_at(p.t1)) - float(curves[p.curve].length_at(p.t0)))
            for p in edge.boundary
        ]
        left = 0.5 * sum(lengths)
        for piece, length in zip(edge.boundary, lengths, strict=True):
            if left <= length or piece is edge.boundary[-1]:
                curve = curves[piece.curve]
                sign = 1.0 if piece.t1 >= piece.t0 else -1.0
                t = curve.param_at_length(float(curve.length_at(piece.t0)) + sign * left)
                break
            left -= length
        v = vertices[0]
        self.stops[v] = self._normal_stop(piece.loop, piece.curve, float(t))
        self.position[v] = np.asarray(curve.point(t), float)
        return v

    # -- rails ----------------------------------------------------------------------------------

    def _rails(self, b: int) -> tuple[list[SideRef], list[SideRef]]:
        """The two long sides of collapsed block ``b``, both from the same merged vertex."""
        block = self.layout.blocks[b]
        full = [all(r.edge in self.gone for r in side) for side in block.sides]
        s = 0 if full[1] else 1
        first = list(block.sides[s])
        second = [SideRef(r.edge, not r.forward) for r in reversed(block.sides[s + 2])]
        return first, second

    def _ends(self, ref: SideRef) -> tuple[int, int]:
        edge = self.layout.edges[ref.edge]
        a, b = (edge.start, edge.end) if ref.forward else (edge.end, edge.start)
        return self.find(a), self.find(b)

    def _polyline(self, chain: list[SideRef]) -> np.ndarray:
        pieces: list[np.ndarray] = []
        for ref in chain:
            pts = self.layout.edges[ref.edge].points
            pts = pts if ref.forward else pts[::-1]
            pieces.append(pts if not pieces else pts[1:])
        return np.concatenate(pieces)

    def _merge_rails(self, b: int) -> None:
        """Make the rails of block ``b`` one line (their average, or the wall one lies on)."""
        first, second = self._rails(b)
        on_wall = [all(self.layout.edges[r.edge].on_boundary for r in c) for c in (first, second)]
        mixed = [any(self.layout.edges[r.edge].on_boundary for r in c) for c in (first, second)]
        if mixed != on_wall or all(on_wall):
            raise CollapseRefused(f"block {b}'s rails are not one line and one wall")
        if on_wall[1]:
            first, second = second, first
        if any(on_wall):
            self._onto_wall(first, second)
        else:
            self._averaged(first, second)

    def _onto_wall(self, wall: list[SideRef], line: list[SideRef]) -> None:
        if any(not r.forward for r in wall):
            raise CollapseRefused("a wall rail runs against its loop")
        pieces = [p for r in wall for p in self.layout.edges[r.edge].boundary]
        for ref in line[:-1]:
            v = self._ends(ref)[1]
            kind = self.kind[v][0]
            if kind in ("corner", "singularity", "boundary"):
                raise CollapseRefused(f"a {kind} vertex would go onto the wall")
            stop, point = _project_on_pieces(self.layout.domain, pieces, self.position[v])
            self.stops[v] = self._normal_stop(stop.loop, stop.curve, stop.t)
            self.position[v] = point
            self.kind[v] = (VertexKind.BOUNDARY, 0, 2)
        for ref in line:
            a, c = self._ends(ref)
            self.replaced[ref.edge] = [("wall", a, c, ref.forward)]

    def _averaged(self, first: list[SideRef], second: list[SideRef]) -> None:
        curves = [_resampled(self._polyline(c), RAIL_SAMPLES) for c in (first, second)]
        line = 0.5 * (curves[0] + curves[1])
        fractions = np.linspace(0.0, 1.0, RAIL_SAMPLES)
        start, end = self._ends(first[0])[0], self._ends(first[-1])[1]
        placed = {start: 0.0, end: 1.0}
        for chain in (first, second):
            cum = _cumulative(self._polyline(chain))
            at = 0.0
            for ref in chain[:-1]:
                at += self.layout.edges[ref.edge].length
                v = self._ends(ref)[1]
                placed[v] = at / cum[-1]
        order = sorted(placed, key=lambda v: placed[v])
        # The line's ends go to the merged vertices, the correction spread along it.
        line = line + np.outer(1 - fractions, self.position[start] - line[0])
        line = line + np.outer(fractions, self.position[end] - line[-1])
        for v in order[1:-1]:
            self.position[v] = _along(line, fractions, placed[v])
        ids = []
        for a, c in itertools.pairwise(order):
            inner = line[(fractions > placed[a]) & (fractions < placed[c])]
            points = np.vstack([self.position[a], inner, self.position[c]])
            ids.append((a, c, len(self.new_edges)))
            self.new_edges.append((a, c, points))
        for chain in (first, second):
            for ref in chain:
                a, c = self._ends(ref)
                i, j = order.index(a), order.index(c)
                if i < j:
                    span = [("edge", ids[k][2], True) for k in range(i, j)]
                else:
                    span = [("edge", ids[k][2], False) for k in reversed(range(j, i))]
                self.replaced[ref.edge] = (
                    span if ref.forward else [_flipped(x) for x in reversed(span)]
                )

    # -- the result -----------------------------------------------------------------------------

    def result(self) -> BlockLayout:
        self._merge_groups()
        for b in sorted(self.members):
            self._merge_rails(b)
        return self._assembled()

    def _assembled(self) -> BlockLayout:
        layout = self.layout
        keep = sorted({self.find(v) for v in range(len(layout.vertices))})
        index = {v: k for k, v in enumerate(keep)}
        vertices = []
        for v in keep:
            kind, idx, n = self.kind[v]
            x, y = (float(c) for c in self.position[v])
            vertices.append(LayoutVertex((x, y), kind, idx, n))
        edges: list[LayoutEdge] = []
        mapping: dict[int, list[tuple]] = {}
        for e, edge in enumerate(layout.edges):
            if e in self.gone or e in self.replaced or edge.on_boundary:
                continue
            a, c = self.find(edge.start), self.find(edge.end)
            if a == c:
                raise CollapseRefused("a partition line would shrink to a point")
            points = _moved(edge.points, self.position[a], self.position[c])
            mapping[e] = [("edge", len(edges), True)]
            edges.append(LayoutEdge(index[a], index[c], points))
        offset = len(edges)
        for a, c, points in self.new_edges:
            edges.append(LayoutEdge(index[a], index[c], points))
        for e, items in self.replaced.items():
            mapping[e] = [(x[0], x[1] + offset, x[2]) if x[0] == "edge" else x for x in items]
        for e, edge in enumerate(layout.edges):
            if edge.on_boundary and e not in self.gone:
                mapping[e] = [("wall", self.find(edge.start), self.find(edge.end), True)]
        walls = self._walls(index, edges)
        blocks = []
        for b, block in enumerate(layout.blocks):
            if b in self.members:
                continue
            sides = []
            for side in block.sides:
                refs = []
                for ref in side:
                    if ref.edge in self.gone:
                        continue
                    items = mapping[ref.edge]
                    items = items if ref.forward else [_flipped(x) for x in reversed(items)]
                    for item in items:
                        refs.extend(_expanded(item, walls))
                if not refs:
                    raise CollapseRefused(f"block {b} would lose a side")
                sides.append(tuple(refs))
            blocks.append(Block((sides[0], sides[1], sides[2], sides[3])))
        return BlockLayout(
            layout.domain, tuple(vertices), tuple(edges), tuple(blocks), layout.method, layout.notes
        )

    def _walls(self, index: dict[int, int], edges: list[LayoutEdge]) -> dict:
        """The boundary edges made again between the stops of every loop (appended to
        ``edges``), as the layout build makes them; ``{"walls": {loop: (stop vertices in
        order, edge ids)}, "loop_of": {vertex: loop}}`` for :func:`_expanded`."""
        stops = sorted(
            (stop.loop, stop.curve, stop.t, v)
            for v, stop in self.stops.items()
            if self.find(v) == v
        )
        made = _boundary_edges(
            self.layout.domain,
            [_BoundaryStop(loop, curve, t, index[v]) for loop, curve, t, v in stops],
            None,
            self.layout.domain.tolerance.sample,
        )
        walls: dict[int, tuple[list[int], list[int]]] = {}
        for (loop, _, _, v), edge in zip(stops, made, strict=True):
            order, ids = walls.setdefault(loop, ([], []))
            order.append(v)
            ids.append(len(edges))
            edges.append(edge)
        loop_of = {v: loop for loop, _, _, v in stops}
        return {"walls": walls, "loop_of": loop_of}


def _flipped(item: tuple) -> tuple:
    return (*item[:-1], not item[-1])


def _expanded(item: tuple, walls: dict) -> list[SideRef]:
    """The new side refs of one mapped item: ``("edge", id, forward)``, or ``("wall", u, v,
    forward)``: the boundary path forward along the loop from ``u`` to ``v``, traversed
    forwards or backwards."""
    if item[0] == "edge":
        return [SideRef(item[1], item[2])]
    _, a, c, forward = item
    loop = walls["loop_of"].get(a)
    if loop is None or walls["loop_of"].get(c) != loop:
        raise CollapseRefused("a wall path leaves its loop")
    order, ids = walls["walls"][loop]
    i, j = order.index(a), order.index(c)
    count = (j - i) % len(order) or len(order)
    span = [SideRef(ids[(i + k) % len(order)], True) for k in range(count)]
    return span if forward else [SideRef(r.edge, False) for r in reversed(span)]


def _project_on_pieces(domain, pieces, point: np.ndarray):
    """The nearest point of the curve pieces to ``point``: ``(_Stop, point)``."""
    best: tuple[float, _Stop, np.ndarray] | None = None
    for piece in pieces:
        curve = domain.loops[piece.loop].curves[piece.curve]
        ts = np.linspace(piece.t0, piece.t1, 129)
        d = np.linalg.norm(curve.point(ts) - point, axis=1)
        k = int(np.argmin(d))
        t = float(ts[k])
        lo, hi = sorted((piece.t0, piece.t1))
        for _ in range(8):
            c, dc = curve.point(t), curve.derivative(t)
            denom = float(np.dot(dc, dc))
            if denom <= 0:
                break
            t = min(max(t - float(np.dot(c - point, dc)) / denom, lo), hi)
        dist = float(np.linalg.norm(curve.point(t) - point))
        if best is None or dist < best[0]:
            best = (dist, _Stop(piece.loop, piece.curve, t), np.asarray(curve.point(t), float))
    if best is None:
        raise CollapseRefused("a wall rail without curve pieces")
    return best[1], best[2]


def _cumulative(points: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def _resampled(points: np.ndarray, count: int) -> np.ndarray:
    s = _cumulative(points)
    at = np.linspace(0.0, s[-1], count)
    return np.stack([np.interp(at, s, points[:, 0]), np.interp(at, s, points[:, 1])], axis=1)


def _along(line: np.ndarray, fractions: np.ndarray, f: float) -> np.ndarray:
    return np.array([np.interp(f, fractions, line[:, 0]), np.interp(f, fractions, line[:, 1])])


def _moved(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """``points`` with its ends moved to ``start`` and ``end``, the shift spread by arc length."""
    s = _cumulative(points)
    f = s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, len(points))
    return points + np.outer(1 - f, start - points[0]) + np.outer(f, end - points[-1])
