"""A band of wall-normal layers as blocks of the layout (issue 14 part 2; docs/partition.md).

A patch that is a whole loop (an airfoil, a hole) gets a **ring**: its curves are offset into
the domain by the band's thickness (a line to a line, an arc to a concentric arc, any other
curve sampled along its normals and interpolated again, with the wall's own parameter: the
point at ``t`` of an offset curve is the point at ``t`` of its wall moved along the normal).
The domain with the band taken out, :attr:`Band.rest`, has the offset loop for that loop; it
gets its layout by either method, unchanged. :meth:`Band.layout` then puts the band back: every
rest vertex on the offset loop is carried to the wall along the normal, and the band splits
into four-sided blocks that share whole sides with the rest (T-junctions where a band vertex
lands inside a rest side).

Corners. A corner where the fluid angle ``theta`` is over 180° (a trailing edge, the outside
of a square body) gets a fan of ``n - 2`` blocks, ``n`` its eq. (3) class, so that the corner
keeps its class: the rays from the corner turn from one side's normal to the other's in equal
steps, and each fan block is the kite between two rays, the band's thickness out along them,
with a corner of the offset loop between (a 270° corner: one square block; a sharp trailing
edge of ~344°: two). A corner of class 2 (180° to 225°) has no fan: the two sides' blocks
share the bisector, and the offset loop turns at the mitre there. Corners under 180° are not
built (an :class:`~quadblock.errors.OptionError` says so).
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import InternalError, OptionError, QuadblockWarning, format_point
from quadblock.geometry.curves import CircularArc, Curve, LineSegment
from quadblock.geometry.domain import Domain, Loop, elements_at_angle
from quadblock.layers import LayerSpec
from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    SideRef,
    VertexKind,
    WallLayers,
)
from quadblock.patches import loop_patch_name

#: A band may be at most this share of the clearance from its wall to the nearest other wall:
#: past it the rest of the domain between them is thinner than the band itself. A thicker
#: band keeps its first cell and ratio and loses layers (one warning says how many).
MAX_CLEARANCE_SHARE = 0.5
#: A ring has at least this many wall-normal edges: its blocks are then at most a quarter turn
#: of the loop, and none has the same edge on two sides.
MIN_RADIALS = 4
#: Points of a curve offset by interpolation, per sampling of its wall: enough that the fit
#: follows the true offset within a small part of the last layer.
_OFFSET_SAMPLES = 400


def _left_normal(tangent) -> np.ndarray:
    t = np.asarray(tangent, dtype=float)
    t = t / np.linalg.norm(t, axis=-1, keepdims=True)
    return np.stack([-t[..., 1], t[..., 0]], axis=-1)


def offset_wall_curve(curve: Curve, distance: float) -> Curve:
    """``curve`` moved by ``distance`` to its left, with the same parameter (module docstring)."""
    from scipy.interpolate import make_interp_spline

    from quadblock.geometry.curves import BSplineCurve

    if isinstance(curve, LineSegment):
        n = _left_normal(curve.p1 - curve.p0)
        return LineSegment(curve.p0 + distance * n, curve.p1 + distance * n)
    if isinstance(curve, CircularArc):
        radius = curve.radius - distance * math.copysign(1.0, curve.sweep)
        return CircularArc(curve.center, radius, curve.start_angle, curve.sweep)
    t = np.linspace(0.0, 1.0, _OFFSET_SAMPLES + 1)
    t = np.union1d(t, curve.sample_params(1e-3 * distance))
    points = np.asarray(curve.point(t)) + distance * _left_normal(np.asarray(curve.derivative(t)))
    if curve.is_closed:
        points[-1] = points[0]
    spline = make_interp_spline(t, points, k=3)
    return BSplineCurve(3, spline.t, spline.c)


@dataclass(frozen=True)
class _Start:
    """What the start point of an offset-loop curve is to the band.

    ``kind``: "plain" (no vertex of the band), "ray" (a wall-normal edge from the corner at
    the start of wall curve ``wall``) or "mid" (a fan block's outer corner).
    ``side``: the wall curve an offset curve follows, -1 for a fan's segments.
    """

    kind: str
    wall: int
    side: int


@dataclass(frozen=True, eq=False)
class Ring:
    """The band on loop ``loop``: its spec, the rest's loop there and what its curves start at.

    A ring's :attr:`offset` is all offset curves and fans. A C's (``closed`` False) is the
    loop with the band's curves offset, its two neighbours (lines) cut short where the
    offset meets them, and the other curves as they are: ``origin[j]`` is ``(curve, a, b)``
    of the domain's loop for rest curve ``j`` off the band (its parameter ``t`` is
    ``a + t (b - a)`` there), None on the band; ``span`` the band's places on the rest's loop,
    from the start of the first offset curve to the start of the cut-short next neighbour;
    ``ends`` the domain's ``(curve, t0, t1)`` of the band's two end edges, from the wall out.
    """

    spec: LayerSpec
    loop: int
    offset: Loop
    starts: tuple[_Start, ...]
    closed: bool = True
    origin: tuple = ()
    span: tuple[float, float] = (0.0, 0.0)
    ends: tuple = ()
    walls: tuple[int, int] = (0, 0)

    def on_band(self, curve: int) -> bool:
        """Whether curve ``curve`` of the rest's loop is the band's (offset or fan)."""
        return self.closed or self.origin[curve] is None


@dataclass(frozen=True, eq=False)
class Band:
    """The bands of a domain and the domain without them.

    Attributes
    ----------
    domain : Domain
    rest : Domain
        ``domain`` with each banded loop replaced by its offset loop (same loop indices).
    rings : tuple of Ring
    """

    domain: Domain
    rest: Domain
    rings: tuple[Ring, ...]

    def layout(self, rest_layout: BlockLayout) -> BlockLayout:
        """The layout of :attr:`domain`: ``rest_layout`` (of :attr:`rest`) and the bands."""
        return _banded(self, rest_layout)


def banded_domain(domain: Domain, specs) -> Band:
    """The :class:`Band` of ``specs`` (:class:`~quadblock.layers.LayerSpec`) on ``domain``.

    Raises
    ------
    OptionError
        For a patch that is not a whole loop nor a run of curves between two lines at right
        angles to it (a C), a corner under 180° on it, or a band thicker than
        :data:`MAX_CLEARANCE_SHARE` of the clearance to another wall.
    """
    loops = list(domain.loops)
    rings = []
    for spec in specs:
        k, first, last = _patch_run(domain, spec.patch)
        if any(ring.loop == k for ring in rings):
            raise OptionError(f"layers: {spec.patch!r}: two bands on one loop are not built yet")
        spec = _fitted(domain, k, spec, (first, last))
        ring = _ring(domain, k, spec) if first is None else _c_band(domain, k, first, last, spec)
        loops[k] = ring.offset
        rings.append(ring)
    rest = Domain(loops[0], tuple(loops[1:]), domain.name)
    return Band(domain, rest, tuple(rings))


def _patch_run(domain: Domain, patch: str) -> tuple[int, int | None, int | None]:
    """``(loop, first, last)``: the loop of ``patch``, and its first and last curve when it is
    a run of the loop's curves (None, None for the whole loop)."""
    for k, loop in enumerate(domain.loops):
        mine = [loop_patch_name(k, name) == patch for name in loop.names]
        if all(mine):
            return k, None, None
        if not any(mine):
            continue
        m = len(mine)
        starts = [i for i in range(m) if mine[i] and not mine[i - 1]]
        if len(starts) != 1 or starts[0] + sum(mine) > m:
            raise OptionError(
                f"layers: {patch!r} is not one run of curves of {loop.label} that does not "
                "pass its first point: such a band is not built yet"
            )
        return k, starts[0], starts[0] + sum(mine) - 1
    raise OptionError(f"layers: {patch!r} is not a patch of {domain.name or 'the domain'}")


def _fitted(domain: Domain, k: int, spec: LayerSpec, run) -> LayerSpec:
    """``spec``, or with fewer layers when its band is thicker than :data:`MAX_CLEARANCE_SHARE`
    of the wall's clearance (to the other loops and, for a C, to the curves of its loop but its
    own and their neighbours), with a warning saying where and to what.

    Raises
    ------
    OptionError
        When not even one layer fits.
    """
    import shapely

    dev = domain.tolerance.sample
    loop = domain.loops[k]
    if run[0] is None:
        wall = shapely.LinearRing(loop.sample(dev))
        near = set(range(len(loop.curves)))
    else:
        first, last = run
        mine = range(first, last + 1)
        wall = shapely.LineString(np.concatenate([loop.curves[i].sample(dev) for i in mine]))
        near = {*mine, (first - 1) % len(loop.curves), (last + 1) % len(loop.curves)}
    others = [shapely.LinearRing(each.sample(dev)) for j, each in enumerate(domain.loops) if j != k]
    others += [
        shapely.LineString(c.sample(dev)) for i, c in enumerate(loop.curves) if i not in near
    ]
    if not others:
        return spec
    nearest = min(others, key=wall.distance)
    clearance = float(wall.distance(nearest))
    room = MAX_CLEARANCE_SHARE * clearance
    if spec.thickness <= room:
        return spec
    count = spec.count
    while count > 0 and replace(spec, count=count).thickness > room:
        count -= 1
    (x, y), _ = shapely.shortest_line(wall, nearest).coords
    where = f"the clearance {clearance:.4g} to the nearest other wall near {format_point((x, y))}"
    if count == 0:
        raise OptionError(
            f"layers: {spec.patch!r}: {where} leaves no room for a first cell of {spec.first:g} "
            f"(a band at most half the clearance): ask for a smaller first cell"
        )
    fitted = replace(spec, count=count)
    warnings.warn(
        QuadblockWarning(
            f"layers on {spec.patch}: {where} leaves room for {count} of the {spec.count} "
            f"layers asked ({fitted.thickness:.4g} thick, not {spec.thickness:.4g})"
        ),
        stacklevel=2,
    )
    return fitted


def _ring(domain: Domain, k: int, spec: LayerSpec) -> Ring:
    """The offset loop of loop ``k`` with its fans (module docstring)."""
    loop = domain.loops[k]
    curves, starts = _offset_run(domain, k, range(len(loop.curves)), spec, ring=True)
    name = loop_patch_name(k, loop.names[0])
    offset_loop = Loop(tuple(curves), (name,) * len(curves), f"the layers of {loop.label}")
    return Ring(spec, k, offset_loop, tuple(starts))


def _offset_run(domain: Domain, k: int, indices, spec: LayerSpec, *, ring: bool):
    """The offset curves of loop ``k``'s curves ``indices`` with the fans between them (and
    before the first, round a ``ring``), and what each starts at."""
    loop = domain.loops[k]
    thickness = spec.thickness
    corners = {c.curve: c for c in domain.corners if c.loop == k}
    curves: list[Curve] = []
    starts: list[_Start] = []
    m = len(loop.curves)
    for i in indices:
        curve = loop.curves[i]
        corner = corners.get(i)
        previous = loop.curves[(i - 1) % m]
        offset = offset_wall_curve(curve, thickness)
        if not ring and i == indices[0]:
            starts.append(_Start("end", i, i))
        elif corner is not None:
            if corner.angle < math.pi:
                raise OptionError(
                    f"layers: {spec.patch!r} has a corner of {corner.angle_deg:.1f} deg at "
                    f"{format_point(corner.point)}: layers in a corner under 180 deg are not "
                    "built yet"
                )
            fan, fan_starts = _fan(previous, curve, i, corner.angle, thickness)
            curves.extend(fan)
            starts.extend(fan_starts)
            # After a fan, the side starts on its last ray; after a mitre, it is a plain point.
            starts.append(_Start("ray" if _fan_count(corner.angle) else "plain", i, i))
        else:
            gap = np.asarray(offset.start) - np.asarray(offset_wall_curve(previous, thickness).end)
            if float(np.hypot(*gap)) > domain.tolerance.merge:
                # A join smooth within the corner tolerance, not exactly: its offsets miss by
                # the thickness times the kink; a mitre of two short lines closes it.
                fan, fan_starts = _fan(previous, curve, i, _join_angle(previous, curve), thickness)
                curves.extend(fan)
                starts.extend(fan_starts)
            starts.append(_Start("plain", i, i))
        curves.append(offset)
    return curves, starts


#: A C's end is cut along the wall's normal, which runs along its neighbour when the corner
#: between them is a right angle within this (radians).
_RIGHT_ANGLE = math.radians(0.5)


def _c_band(domain: Domain, k: int, first: int, last: int, spec: LayerSpec) -> Ring:
    """The rest's loop ``k`` round a C on its curves ``first`` to ``last`` (:class:`Ring`)."""
    loop = domain.loops[k]
    m = len(loop.curves)
    before, after = (first - 1) % m, (last + 1) % m
    corners = {c.curve: c for c in domain.corners if c.loop == k}
    thickness = spec.thickness
    for i, end in ((before, first), (after, after)):
        corner, line = corners.get(end), loop.curves[i]
        if (
            before == after
            or corner is None
            or abs(corner.angle - 0.5 * math.pi) > _RIGHT_ANGLE
            or not isinstance(line, LineSegment)
            or line.length <= thickness
        ):
            raise OptionError(
                f"layers: {spec.patch!r}: a C of layers is built between two lines longer "
                f"than the band ({thickness:.4g}) at right angles to the patch; "
                f"{line.kind} {i + 1} of {loop.label} at {format_point(line.start)} is not one"
            )
    cut_before = 1.0 - thickness / loop.curves[before].length
    cut_after = thickness / loop.curves[after].length
    run, run_starts = _offset_run(domain, k, range(first, last + 1), spec, ring=False)
    curves, starts, origin = [], [], []
    span = [0.0, 0.0]
    for i in range(m):
        curve = loop.curves[i]
        if first <= i <= last:
            if i == first:
                span[0] = float(len(curves))
                curves += run
                starts += run_starts
                origin += [None] * len(run)
            continue
        a, b = (0.0, cut_before) if i == before else (cut_after, 1.0) if i == after else (0, 1)
        if i == after:
            span[1] = float(len(curves))
        curves.append(curve if (a, b) == (0, 1) else LineSegment(curve.point(a), curve.point(b)))
        starts.append(_Start("end" if i == after else "outside", last + 1, -1))
        origin.append((i, float(a), float(b)))
    names = [loop.names[o[0]] if o is not None else loop.names[first] for o in origin]
    rest_loop = Loop(tuple(curves), tuple(names), loop.label)
    ends = ((before, 1.0, cut_before), (after, 0.0, cut_after))
    return Ring(
        spec,
        k,
        rest_loop,
        tuple(starts),
        False,
        tuple(origin),
        tuple(span),
        ends,
        (first, last + 1),
    )


def _join_angle(previous: Curve, curve: Curve) -> float:
    from quadblock.geometry.domain import interior_angle

    return interior_angle(np.asarray(previous.end_tangent), np.asarray(curve.start_tangent))


def _fan_count(angle: float) -> int:
    """Fan blocks at a corner of fluid angle ``angle`` (> 180°): its eq. (3) class less 2."""
    return max(0, int(elements_at_angle(angle)) - 2)


def _fan(previous: Curve, curve: Curve, wall: int, angle: float, thickness: float):
    """The offset loop's segments round the corner at the start of wall curve ``wall``, and
    what each starts at (module docstring)."""
    corner = np.asarray(curve.start, dtype=float)
    n_a = _left_normal(np.asarray(previous.end_tangent))
    n_b = _left_normal(np.asarray(curve.start_tangent))
    turn = math.atan2(n_a[0] * n_b[1] - n_a[1] * n_b[0], float(n_a @ n_b))
    base = math.atan2(n_a[1], n_a[0])
    f = _fan_count(angle)

    def ray(a: float, r: float) -> np.ndarray:
        return corner + r * np.array([math.cos(a), math.sin(a)])

    p_a, p_b = corner + thickness * n_a, corner + thickness * n_b
    if f == 0:  # a mitre: the bisector is the two sides' common edge
        q = ray(base + 0.5 * turn, thickness / math.cos(0.5 * turn))
        segments = [LineSegment(p_a, q), LineSegment(q, p_b)]
        return segments, [_Start("plain", wall, -1), _Start("ray", wall, -1)]
    step = turn / f
    points, kinds = [], []
    for j in range(f):
        points += [
            ray(base + j * step, thickness),
            ray(base + (j + 0.5) * step, thickness / math.cos(0.5 * step)),
        ]
        kinds += ["ray", "mid"]
    points[0] = p_a
    points.append(p_b)
    segments = [LineSegment(a, b) for a, b in itertools.pairwise(points)]
    return segments, [_Start(kind, wall, -1) for kind in kinds]


# -- the layout of band and rest ------------------------------------------------------------


@dataclass
class _Builder:
    vertices: list
    edges: list

    def vertex(self, point, kind, n: int = 0) -> int:
        self.vertices.append(LayoutVertex((float(point[0]), float(point[1])), kind, 0, n))
        return len(self.vertices) - 1

    def edge(self, edge: LayoutEdge) -> int:
        self.edges.append(edge)
        return len(self.edges) - 1


def _sigma(loop: Loop, curve: int, t: float) -> float:
    """A point's place on ``loop``: curve index plus parameter, the end of a curve being the
    start of the next."""
    if t >= 1.0 - 1e-12:
        return float((curve + 1) % len(loop.curves))
    return curve + max(t, 0.0)


def _spans(loop: Loop, s0: float, s1: float):
    """``(curve, t0, t1)`` of each curve of ``loop`` from place ``s0`` to ``s1`` (forward,
    wrapping)."""
    m = len(loop.curves)
    if s1 <= s0:
        s1 += m
    c = math.floor(s0)
    while c < s1 - 1e-12:
        t0, t1 = max(s0 - c, 0.0), min(s1 - c, 1.0)
        if t1 > t0:
            yield c % m, t0, t1
        c += 1


def _along(loop: Loop, s0: float, s1: float, dev: float) -> np.ndarray:
    """Points along ``loop`` from place ``s0`` to ``s1`` (forward, wrapping): ``(k, 2)``."""
    out = []
    for c, t0, t1 in _spans(loop, s0, s1):
        curve = loop.curves[c]
        params = curve.sample_params(dev) if not isinstance(curve, LineSegment) else np.array([])
        ts = np.concatenate([[t0], params[(params > t0) & (params < t1)], [t1]])
        pts = np.asarray(curve.point(ts)).reshape(-1, 2)
        out.append(pts if not out else pts[1:])
    return np.concatenate(out)


def _pieces(loop_index: int, loop: Loop, s0: float, s1: float) -> tuple[BoundaryPiece, ...]:
    """The curve pieces of ``loop`` from place ``s0`` to ``s1`` (forward, wrapping)."""
    return tuple(BoundaryPiece(loop_index, c, t0, t1) for c, t0, t1 in _spans(loop, s0, s1))


def _on_band(ring: Ring, edge: LayoutEdge) -> bool:
    """Whether a rest edge runs along the band's side of the rest (the offset or a fan)."""
    return (
        bool(edge.boundary)
        and edge.boundary[0].loop == ring.loop
        and ring.on_band(edge.boundary[0].curve)
    )


def _rest_places(ring: Ring, rest: BlockLayout) -> dict[int, float]:
    """Each rest vertex on the ring's offset loop and its place there."""
    places: dict[int, float] = {}
    for edge in rest.edges:
        if not _on_band(ring, edge):
            continue
        first, last = edge.boundary[0], edge.boundary[-1]
        places.setdefault(edge.start, _sigma(ring.offset, first.curve, first.t0))
        places.setdefault(edge.end, _sigma(ring.offset, last.curve, last.t1))
    return places


def _banded(band: Band, rest: BlockLayout) -> BlockLayout:
    """The layout of the band and the rest (module docstring)."""
    domain = band.domain
    dev = domain.tolerance.sample
    build = _Builder(list(rest.vertices), [])
    rings = {ring.loop: ring for ring in band.rings}
    kept = {}
    for e, edge in enumerate(rest.edges):
        ring = rings.get(edge.boundary[0].loop) if edge.boundary else None
        if ring is None:
            kept[e] = build.edge(edge)
        elif not _on_band(ring, edge):  # a C's loop off the band: the domain's curves
            kept[e] = build.edge(replace(edge, boundary=_original(ring, edge.boundary)))
    chains: dict[int, list[SideRef]] = {}
    blocks: list[Block] = []
    layers = []
    for ring in band.rings:
        own, state = _ring_chains(ring, rest, build, dev)
        chains.update(own)
        layers.append(_ring_blocks(ring, state, domain, build, blocks, dev))
    rest_blocks = []
    for block in rest.blocks:
        sides = []
        for side in block.sides:
            chain: list[SideRef] = []
            for ref in side:
                if ref.edge in kept:
                    chain.append(SideRef(kept[ref.edge], ref.forward))
                else:
                    own = chains[ref.edge]
                    chain += (
                        own if ref.forward else [SideRef(r.edge, not r.forward) for r in own[::-1]]
                    )
            sides.append(tuple(chain))
        rest_blocks.append(Block(tuple(sides)))
    first_band = len(rest_blocks)
    shifted = tuple(
        replace(
            w,
            blocks=tuple(b + first_band for b in w.blocks),
            wall_blocks=tuple(b + first_band for b in w.wall_blocks),
        )
        for w in layers
    )
    notes = (
        *rest.notes,
        *(
            f"boundary layers on {w.patch}: {w.count} layers, {len(w.blocks)} blocks"
            for w in shifted
        ),
    )
    return BlockLayout(
        domain,
        tuple(build.vertices),
        tuple(build.edges),
        (*rest_blocks, *blocks),
        rest.method,
        notes,
        shifted,
    )


def _original(ring: Ring, pieces) -> tuple[BoundaryPiece, ...]:
    """Pieces of the rest's loop of a C as pieces of the domain's loop (:attr:`Ring.origin`)."""
    out = []
    for piece in pieces:
        curve, a, b = ring.origin[piece.curve]
        t0, t1 = a + piece.t0 * (b - a), a + piece.t1 * (b - a)
        out.append(BoundaryPiece(piece.loop, curve, t0, t1))
    return tuple(out)


@dataclass
class _RingState:
    """The offset loop's vertices in order: places, layout vertices, and feet of the rays."""

    places: list[float]
    vertices: list[int]
    feet: list[float | None]  # the wall place of a ray's foot, None for no ray
    mids: list[bool]
    edges: list[int]  # edge p runs from vertex p to vertex p + 1


def _ring_chains(ring: Ring, rest: BlockLayout, build: _Builder, dev: float):
    """The offset loop cut at every vertex of band and rest into interior edges; the chain of
    them that stands for each rest edge on the loop."""
    offset = ring.offset
    m = len(offset.curves)
    found = _rest_places(ring, rest)
    entries: dict[float, dict] = {}

    def key(place: float) -> float:
        k = round(place % m, 9)
        return k - m if k >= m else k

    for v, place in found.items():
        entries.setdefault(key(place), {"vertex": v, "place": place % m})
    for j, start in enumerate(ring.starts):
        if start.kind in ("plain", "outside"):
            continue
        entry = entries.setdefault(key(j), {"place": float(j)})
        entry["kind"] = start.kind
        entry["wall"] = start.wall
    if ring.closed:
        _add_radials(ring, entries, key)
    order = sorted(entries, key=lambda k: (k - ring.span[0]) % m)
    state = _RingState([], [], [], [], [])
    for k in order:
        entry = entries[k]
        v = entry.get("vertex")
        if v is None:
            v = build.vertex(
                offset.curves[int(entry["place"]) % m].point(entry["place"] % 1.0), "interior"
            )
        else:
            old = build.vertices[v]
            # A C's ends are on the domain's boundary, on its neighbours.
            kind = VertexKind.BOUNDARY if entry.get("kind") == "end" else VertexKind.INTERIOR
            if old.kind != VertexKind.SINGULARITY:
                build.vertices[v] = replace(old, kind=kind, n=0)
        state.places.append(entry["place"])
        state.vertices.append(v)
        state.mids.append(entry.get("kind") == "mid")
        state.feet.append(_foot_place(ring, entry))
    count = len(order)
    loop_edges = state.edges
    for p in range(count if ring.closed else count - 1):
        q = (p + 1) % count
        pts = _along(offset, state.places[p], state.places[q], dev)
        loop_edges.append(build.edge(LayoutEdge(state.vertices[p], state.vertices[q], pts)))
    position = {v: p for p, v in enumerate(state.vertices)}
    chains = {}
    for e, edge in enumerate(rest.edges):
        if not _on_band(ring, edge):
            continue
        a, b = position[edge.start], position[edge.end]
        piece = edge.boundary[0]
        forward = piece.t1 > piece.t0 if piece.t1 != piece.t0 else True
        if forward:
            span = (b - a) % count or count
            chains[e] = [SideRef(loop_edges[(a + i) % count], True) for i in range(span)]
        else:
            span = (a - b) % count or count
            chains[e] = [SideRef(loop_edges[(a - 1 - i) % count], False) for i in range(span)]
    return chains, state


def _foot_place(ring: Ring, entry: dict) -> float | None:
    """Where on the wall the ray of an offset-loop vertex lands (a wall place), or None."""
    offset = ring.offset
    if entry.get("kind") in ("ray", "end"):
        return float(entry["wall"])
    if entry.get("kind") == "mid":
        return None
    place = entry["place"]
    j = math.floor(place + 1e-12) % len(offset.curves)
    t = place - math.floor(place + 1e-12)
    start = ring.starts[j]
    if start.side < 0:
        return None  # on a fan: the rest's vertex is a T-junction of the fan's side
    if t <= 1e-9 and ring.starts[j].kind != "plain":
        return None
    return start.side + t


def _add_radials(ring: Ring, entries: dict, key) -> None:
    """More rays on the sides where the rays are too far apart (:data:`MIN_RADIALS`)."""
    offset = ring.offset
    lengths = np.array([c.length for c in offset.curves])
    total = float(lengths.sum())
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])

    def arc(place: float) -> float:
        j = math.floor(place) % len(lengths)
        return float(cumulative[j] + (place - math.floor(place)) * lengths[j])

    def place_at(s: float) -> float:
        s = s % total
        j = min(int(np.searchsorted(cumulative, s, side="right") - 1), len(lengths) - 1)
        return j + (s - cumulative[j]) / lengths[j]

    for _ in range(4 * MIN_RADIALS):
        rays = sorted(arc(e["place"]) for e in entries.values() if _foot_place(ring, e) is not None)
        if not rays:
            rays = [0.0] if ring.starts[0].side >= 0 else []
            if not rays:
                return
        gaps = [
            ((rays[(i + 1) % len(rays)] - rays[i]) % total or total, rays[i])
            for i in range(len(rays))
        ]
        width, at = max(gaps)
        if len(rays) >= MIN_RADIALS and width <= total / MIN_RADIALS + 1e-12:
            return
        place = place_at(at + 0.5 * width)
        entry = {"place": place}
        if _foot_place(ring, entry) is None:
            return
        entries.setdefault(key(place), entry)


def _ring_blocks(ring: Ring, state: _RingState, domain: Domain, build: _Builder, blocks, dev):
    """The band's blocks between consecutive rays, their wall and wall-normal edges."""
    loop = domain.loops[ring.loop]
    corners = {c.curve: c for c in domain.corners if c.loop == ring.loop}
    count = len(state.vertices)
    feet_places = sorted({round(f, 12) for f in state.feet if f is not None})
    foot_vertex = {}
    for place in feet_places:
        c = math.floor(place) % len(loop.curves)
        t = place - math.floor(place)
        point = loop.curves[c].point(t)
        corner = corners.get(c) if t == 0.0 else None
        if corner is not None:
            foot_vertex[place] = build.vertex(point, "corner", corner.n)
        else:
            foot_vertex[place] = build.vertex(point, "boundary")
    wall_edge = {}
    patch = ring.spec.patch
    for i, place in enumerate(feet_places if ring.closed else feet_places[:-1]):
        after = feet_places[(i + 1) % len(feet_places)]
        pts = _along(loop, place, after, dev)
        pieces = _pieces(ring.loop, loop, place, after)
        edge = LayoutEdge(foot_vertex[place], foot_vertex[after], pts, pieces, patch)
        wall_edge[place] = build.edge(edge)
    rays = [p for p in range(count) if state.feet[p] is not None]
    radial = {}
    for p in rays:
        foot = foot_vertex[round(state.feet[p], 12)]
        start, end = build.vertices[foot].point, build.vertices[state.vertices[p]].point
        edge = LayoutEdge(foot, state.vertices[p], np.array([start, end]))
        if not ring.closed and p in (0, count - 1):  # a C's end: on the neighbour, outward
            curve, t0, t1 = ring.ends[0 if p == 0 else 1]
            name = loop_patch_name(ring.loop, loop.names[curve])
            edge = replace(edge, boundary=(BoundaryPiece(ring.loop, curve, t0, t1),), patch=name)
        radial[p] = build.edge(edge)
    first_block = len(blocks)
    wall_blocks = []
    for i, a in enumerate(rays if ring.closed else rays[:-1]):
        b = rays[(i + 1) % len(rays)]
        span = (b - a) % count or count
        outer = [SideRef(state.edges[(b - 1 - k) % count], False) for k in range(span)]
        up_b, down_a = SideRef(radial[b], True), SideRef(radial[a], False)
        fa, fb = round(state.feet[a], 12), round(state.feet[b], 12)
        if fa == fb:  # a fan block: its outer side turns at the kite's corner
            mids = [k for k in range(span) if state.mids[(b - k) % count]]
            if len(mids) != 1 or mids[0] == 0:
                at = format_point(build.vertices[foot_vertex[fa]].point)
                raise InternalError(f"the fan of the layers on {patch!r} at {at} did not close")
            cut = mids[0]
            blocks.append(Block(((up_b,), tuple(outer[:cut]), tuple(outer[cut:]), (down_a,))))
        else:
            wall = _wall_chain(feet_places, wall_edge, fa, fb)
            blocks.append(Block((tuple(wall), (up_b,), tuple(outer), (down_a,))))
            wall_blocks.append(len(blocks) - 1)
    spec = ring.spec
    return WallLayers(
        spec.patch,
        spec.first,
        spec.ratio,
        spec.count,
        tuple(radial[p] for p in rays),
        tuple(range(first_block, len(blocks))),
        tuple(wall_blocks),
    )


def _wall_chain(feet_places, wall_edge, fa, fb) -> list[SideRef]:
    i = feet_places.index(fa)
    chain = []
    while True:
        chain.append(SideRef(wall_edge[feet_places[i]], True))
        i = (i + 1) % len(feet_places)
        if feet_places[i] == fb:
            return chain
