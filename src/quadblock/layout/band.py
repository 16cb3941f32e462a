"""A band of wall-normal layers as blocks of the layout (issue 14 part 2; docs/partition.md).

A patch that is a whole loop (an airfoil, a hole) gets a **ring**: its curves are offset into
the domain by the band's thickness (a line to a line, an arc to a concentric arc, any other
curve sampled along its normals and interpolated again, with the wall's own parameter: the
point at ``t`` of an offset curve is the point at ``t`` of its wall moved along the normal).
The domain with the band taken out, :attr:`Band.rest`, has the offset loop for that loop; it
gets its layout by either method, unchanged. :meth:`Band.layout` then puts the band back: every
rest vertex on the offset loop is carried to the wall along the normal, and the band splits
into four-sided blocks that share whole sides with the rest (T-junctions where a band vertex
lands inside a rest side). A patch that is a run of a loop's curves gets a **C**, whose two
ends lie on the neighbouring curves, lines at 30° to 135° to it (:data:`C_END_ANGLES`): the end
edge runs along the neighbour, ``thickness / sin(angle)`` long, and the offset vectors of the
run's first and last curves are blended linearly along them from that slant to the normal
(:func:`offset_wall_curve`'s ``start`` and ``end``), so the rays tilt smoothly. Where the
neighbour, of any kind, runs on at 135° to 210° (:data:`C_STEP_ANGLES`: nearly tangent, a
layered arc running on into a line) the C ends with a **step**: its end edge is the wall's
normal at the junction, into the domain, and the rest's loop climbs it (a corner of
``angle - 90°`` at its foot, of 270° at its top); that edge is one wall-normal edge of the
band's count, so a rest layout with a vertex on it gives way to the next.

Corners. A corner where the fluid angle ``theta`` is over 180° (a trailing edge, the outside
of a square body) gets a fan of ``n - 2`` blocks, ``n`` its eq. (3) class, so that the corner
keeps its class: the rays from the corner turn from one side's normal to the other's in equal
steps, and each fan block is the kite between two rays, the band's thickness out along them,
with a corner of the offset loop between (a 270° corner: one square block; a sharp trailing
edge of ~344°: two). A corner of class 2 (180° to 225°) has no fan: the two sides' blocks
share the bisector, and the offset loop turns at the mitre there. Under 180° (an inside
corner, seen from the fluid) the two offsets cross on the bisector, ``thickness / cos(turn /
2)`` out: from 135° (class 2) the two sides' blocks share that bisector (a mitre, the offsets'
vectors blended to it); under 135° (class 1) a **corner block** fills the rhombus between
the two walls and the two offsets, ``thickness / sin(theta)`` along each wall, with two sides
on the walls graded from the corner, so that the layers of both walls merge in it (each of
its grid lines is a layer of one wall) and the corner keeps its one element.

Heights. An edge or grid line slanted to its wall (a C's end along its neighbour, a corner
block's ray, a mitre) is graded by height over the wall, not by length along it: its first
step is ``first`` times its length over the band's height there
(:attr:`~quadblock.layout.model.WallLayers.normal_firsts`), so that its nodes are at the
layers' heights and the growth ratio is the request's on it too.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from quadblock.errors import (
    AttemptError,
    InternalError,
    OptionError,
    QuadblockWarning,
    format_point,
)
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
from quadblock.tolerance import SMOOTH_ANGLE

#: A band may be at most this share of the clearance from its wall to the nearest other wall:
#: past it the rest of the domain between them is thinner than the band itself. A thicker
#: band is thinned there, keeping its count and first cell (:func:`_fitted`).
MAX_CLEARANCE_SHARE = 0.5
#: A ring has at least this many wall-normal edges: its blocks are then at most a quarter turn
#: of the loop, and none has the same edge on two sides.
MIN_RADIALS = 4
#: Points of a curve offset by interpolation, per sampling of its wall: enough that the fit
#: follows the true offset within a small part of the last layer.
_OFFSET_SAMPLES = 400
#: The band's offset edges (interior, their nodes on their polylines) deviate from the
#: offset by at most this share of the band's thickness: sampled at the domain's tolerance
#: a circle's offset sagged by half a band of 3 layers, its first cells 33 % thin.
_OFFSET_SAG = 0.01


def _left_normal(tangent) -> np.ndarray:
    t = np.asarray(tangent, dtype=float)
    t = t / np.linalg.norm(t, axis=-1, keepdims=True)
    return np.stack([-t[..., 1], t[..., 0]], axis=-1)


def offset_wall_curve(
    curve: Curve,
    distance,
    *,
    start=None,
    end=None,
    span: tuple[float, float] = (0.0, 1.0),
) -> Curve:
    """``curve`` moved by ``distance`` to its left, with the same parameter (module docstring).

    Parameters
    ----------
    distance : float or callable
        The offset, or a function of the wall's parameter (a locally thinned band).
    start, end : (2,) float, optional
        The offset vectors at the two ends when they are not ``distance`` along the normal (a
        C's end slanted along its neighbour, a concave corner's mitre): the vector is blended
        from them to the normal's linearly in the parameter, so the rays tilt smoothly.
    span : (float, float)
        The wall's parameters of the offset's two ends (a concave corner block takes the wall
        next to the corner): the offset's ``t`` is the wall's ``span[0] + t (span[1] - span[0])``.
    """
    from scipy.interpolate import make_interp_spline

    from quadblock.geometry.curves import BSplineCurve

    w0, w1 = span
    constant = not callable(distance)
    if isinstance(curve, LineSegment) and constant:
        n = distance * _left_normal(curve.p1 - curve.p0)
        v0 = n if start is None else np.asarray(start, dtype=float)
        v1 = n if end is None else np.asarray(end, dtype=float)
        return LineSegment(curve.point(w0) + v0, curve.point(w1) + v1)
    if isinstance(curve, CircularArc) and constant and start is None and end is None:
        radius = curve.radius - distance * math.copysign(1.0, curve.sweep)
        a0 = curve.start_angle + w0 * curve.sweep
        return CircularArc(curve.center, radius, a0, (w1 - w0) * curve.sweep)
    t = np.linspace(0.0, 1.0, _OFFSET_SAMPLES + 1)
    least = distance if constant else float(np.min(distance(t)))
    params = (curve.sample_params(1e-3 * least) - w0) / (w1 - w0)
    t = np.union1d(t, params[(params > 0.0) & (params < 1.0)])
    w = w0 + t * (w1 - w0)
    d = distance if constant else np.asarray(distance(w))[:, None]
    normals = d * _left_normal(np.asarray(curve.derivative(w)))
    points = np.asarray(curve.point(w)) + normals
    for vector, weight, k in ((start, 1.0 - t, 0), (end, t, -1)):
        if vector is not None:  # the end's own vector, blended away along the curve
            points += weight[:, None] * (np.asarray(vector, dtype=float) - normals[k])
    closed = curve.is_closed and span == (0.0, 1.0)
    if closed:
        points[-1] = points[0]
    # A closed wall without a corner at its seam (a circle thinned locally) gets a periodic
    # offset: an interpolation with free ends leaves a kink there that the rest would see.
    tangents = _left_normal(np.asarray(curve.derivative(np.array([0.0, 1.0]))))
    smooth = closed and float(tangents[0] @ tangents[1]) > math.cos(SMOOTH_ANGLE)
    spline = make_interp_spline(t, points, k=3, bc_type="periodic" if smooth else None)
    return BSplineCurve(3, spline.t, spline.c)


@dataclass(frozen=True)
class _Start:
    """What the start point of an offset-loop curve is to the band.

    ``kind``: "plain" (no vertex of the band), "ray" (a wall-normal edge from the corner at
    the start of wall curve ``wall``), "mid" (a fan block's outer corner), "end" (a C's end,
    on its neighbour) or "kink" (a concave corner block's outer corner, with two rays, to
    the wall places ``feet``).
    ``side``: the wall curve an offset curve follows, -1 for a fan's segments; ``span`` the
    wall's parameters of its two ends (:func:`offset_wall_curve`).
    """

    kind: str
    wall: int
    side: int
    span: tuple[float, float] = (0.0, 1.0)
    feet: tuple[float, ...] = ()


@dataclass(frozen=True)
class _Join:
    """What the band does at the start of a wall curve (module docstring, "Corners").

    ``kind``: "smooth" (the offsets meet), "fan" (a convex corner's fan or mitre of
    segments, :func:`_fan`), "mitre" (a concave corner's: the two offsets meet on the
    bisector, ``vector`` out from the corner) or "kink" (a concave corner block: the
    offsets end ``prev_end`` / ``next_start`` from the walls' parameters ``t_prev`` and
    ``t_next``). ``ray``: whether a wall-normal edge starts at the corner.
    """

    kind: str
    angle: float
    ray: bool = True
    prev_end: np.ndarray | None = None
    next_start: np.ndarray | None = None
    t_prev: float = 1.0
    t_next: float = 0.0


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
    depth: _Depth | None = None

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
        For a patch that is not a whole loop nor a run of curves between two neighbours at
        :data:`C_END_ANGLES` (lines) or :data:`C_STEP_ANGLES` to it (a C), an inside corner
        whose corner block does not fit on its walls, or a band with no room for one layer
        in :data:`MAX_CLEARANCE_SHARE` of the clearance to another wall.
    """
    loops = list(domain.loops)
    rings: list[Ring] = []
    for spec in specs:
        k, first, last = _patch_run(domain, spec.patch)
        if any(ring.loop == k for ring in rings):
            raise OptionError(f"layers: {spec.patch!r}: two bands on one loop are not built yet")
        spec, depth = _fitted(domain, k, spec, (first, last))
        if first is None or last is None:
            ring = _ring(domain, k, spec, depth)
        else:
            ring = _c_band(domain, k, first, last, spec, depth)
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


@dataclass(frozen=True, eq=False)
class _Depth:
    """The band's thickness along its wall: the spec's, or less where the wall comes close to
    another (local thinning, :func:`_fitted`).

    ``profiles`` maps a wall curve to ``(params, depths)`` along it; a curve not in it (every
    curve of a band that fits) has the spec's thickness.
    """

    thickness: float
    profiles: dict = field(default_factory=dict)

    def at(self, curve: int, t):
        """The thickness at parameter ``t`` (a float or an array) of wall curve ``curve``."""
        profile = self.profiles.get(curve)
        if profile is None:
            return self.thickness if np.ndim(t) == 0 else np.full(np.shape(t), self.thickness)
        value = np.interp(t, *profile)
        return float(value) if np.ndim(t) == 0 else value

    def along(self, curve: int):
        """The thickness along wall curve ``curve``: a float, or a function of its parameter."""
        return self.thickness if curve not in self.profiles else (lambda t: self.at(curve, t))


def _fitted(domain: Domain, k: int, spec: LayerSpec, run) -> tuple[LayerSpec, _Depth]:
    """``spec`` and the band's thickness along its wall, thinned where the band is thicker
    than :data:`MAX_CLEARANCE_SHARE` of the wall's clearance (to the other loops and, for a
    C, to the curves of its loop but its own and their neighbours), with a warning saying
    where and how much.

    Where the wall is close to another the band keeps its count and first cell and is made
    thinner, its ratio smaller there; the thickness changes along the wall by at most
    :data:`THINNING_SLOPE` of the distance. Where not even ``count`` cells of the first one
    fit, the whole band loses layers instead.

    Raises
    ------
    OptionError
        When not even one layer fits.
    """
    import shapely

    dev = domain.tolerance.sample
    loop = domain.loops[k]
    m = len(loop.curves)
    mine = range(m) if run[0] is None else range(run[0], run[1] + 1)
    near = set(mine) if run[0] is None else {*mine, (run[0] - 1) % m, (run[1] + 1) % m}
    others = [shapely.LinearRing(each.sample(dev)) for j, each in enumerate(domain.loops) if j != k]
    others += [
        shapely.LineString(c.sample(dev)) for i, c in enumerate(loop.curves) if i not in near
    ]
    if not others:
        return spec, _Depth(spec.thickness)
    union = shapely.union_all(others)
    samples = []  # (curve, params, points) along the wall
    for i in mine:
        curve = loop.curves[i]
        t = np.union1d(np.linspace(0.0, 1.0, _THINNING_SAMPLES + 1), curve.sample_params(dev))
        samples.append((i, t, np.asarray(curve.point(t)).reshape(-1, 2)))
    points = np.concatenate([p for _, _, p in samples])
    clearance = shapely.distance(shapely.points(points), union)
    worst = int(np.argmin(clearance))
    room = MAX_CLEARANCE_SHARE * clearance
    if spec.thickness <= room.min():
        return spec, _Depth(spec.thickness)
    (x, y), _ = shapely.shortest_line(shapely.Point(points[worst]), union).coords
    where = (
        f"the clearance {clearance[worst]:.4g} to the nearest other wall near "
        f"{format_point((x, y))}"
    )
    if spec.count * spec.first * _EVEN_MARGIN <= room.min():
        depth = _thinned(samples, np.minimum(room, spec.thickness), closed=run[0] is None)
        least = float(depth.min())
        ratio = _ratio_for(least, spec.first, spec.count)
        warnings.warn(
            QuadblockWarning(
                f"layers on {spec.patch}: {where} leaves room for a band {least:.4g} thick "
                f"there, not {spec.thickness:.4g}: its {spec.count} layers grow by "
                f"{ratio:.4g} there, not {spec.ratio:g} (the first cell kept)"
            ),
            stacklevel=3,
        )
        profiles, start = {}, 0
        for i, t, _ in samples:
            profiles[i] = (t, depth[start : start + len(t)])
            start += len(t)
        return spec, _Depth(spec.thickness, profiles)
    fitted = _fewer_layers(spec, float(room.min()), where)
    return fitted, _Depth(fitted.thickness)


def _fewer_layers(spec: LayerSpec, room: float, where: str) -> LayerSpec:
    """``spec`` with as many layers as fit in ``room``, with a warning saying so."""
    count = spec.count
    while count > 0 and replace(spec, count=count).thickness > room:
        count -= 1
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
        stacklevel=4,
    )
    return fitted


#: How fast a locally thinned band's thickness may change along its wall (per unit of wall
#: length): its offset then turns by under 15° from the wall's direction, and its rays stay
#: near the normal.
THINNING_SLOPE = 0.25
#: Points per wall curve at which the clearance is measured for the thinning (and the curve's
#: own sampling): the clearance between them changes by at most the wall's chord.
_THINNING_SAMPLES = 64
#: A thinned band keeps its count where this many times ``count`` first cells fit: below it
#: its ratio would be within a few per mille of 1 and the band is better with fewer layers.
_EVEN_MARGIN = 1.05


def _thinned(samples, room: np.ndarray, *, closed: bool) -> np.ndarray:
    """The largest thickness at each wall sample under ``room`` that changes along the wall
    by at most :data:`THINNING_SLOPE` of the distance (round the loop when ``closed``):
    ``min_k room_k + slope |s_j - s_k|``, by running minima forwards and backwards."""
    points = np.concatenate([p for _, _, p in samples])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    n = len(s)
    if closed:  # three turns of the loop, the middle one kept: the cones reach round the seam
        total = s[-1] + float(np.linalg.norm(points[0] - points[-1]))
        s = np.concatenate([s - total, s, s + total])
        room = np.tile(room, 3)
    slope = THINNING_SLOPE
    forward = slope * s + np.minimum.accumulate(room - slope * s)
    backward = -slope * s + np.minimum.accumulate((room + slope * s)[::-1])[::-1]
    depth = np.minimum(forward, backward)
    return depth[n : 2 * n] if closed else depth


def _ratio_for(thickness: float, first: float, count: int) -> float:
    """The growth ratio of ``count`` cells from ``first`` that add up to ``thickness``."""
    from quadblock.layers import geometric_fractions

    f = geometric_fractions(thickness, first, count)
    steps = np.diff(f)
    return float(steps[1] / steps[0]) if count > 1 else 1.0


def _ring(domain: Domain, k: int, spec: LayerSpec, depth: _Depth) -> Ring:
    """The offset loop of loop ``k`` with its fans (module docstring)."""
    loop = domain.loops[k]
    curves, starts = _offset_run(domain, k, range(len(loop.curves)), depth, ring=True)
    name = loop_patch_name(k, loop.names[0])
    offset_loop = Loop(tuple(curves), (name,) * len(curves), f"the layers of {loop.label}")
    return Ring(spec, k, offset_loop, tuple(starts), depth=depth)


def _offset_run(domain: Domain, k: int, indices, depth: _Depth, *, ring: bool, ends=(None, None)):
    """The offset curves of loop ``k``'s curves ``indices`` with the fans between them (and
    before the first, round a ``ring``), and what each starts at; ``ends`` are a C's offset
    vectors at its two ends (along its neighbours)."""
    loop = domain.loops[k]
    m = len(loop.curves)
    indices = list(indices)
    joins = {i: _join(domain, k, i, depth) for pos, i in enumerate(indices) if ring or pos > 0}
    curves: list[Curve] = []
    starts: list[_Start] = []
    for pos, i in enumerate(indices):
        curve = loop.curves[i]
        here = joins.get(i)
        after = joins.get((i + 1) % m) if ring or pos + 1 < len(indices) else None
        start = ends[0] if here is None else here.next_start
        end = ends[1] if after is None else after.prev_end
        span = (0.0 if here is None else here.t_next, 1.0 if after is None else after.t_prev)
        offset = offset_wall_curve(curve, depth.along(i), start=start, end=end, span=span)
        if here is None:
            starts.append(_Start("end", i, i, span))
        elif here.kind == "fan":
            previous = loop.curves[(i - 1) % m]
            fan, fan_starts = _fan(previous, curve, i, here.angle, depth.at(i, 0.0))
            curves.extend(fan)
            starts.extend(fan_starts)
            # After a fan, the side starts on its last ray; after a mitre, it is a plain point.
            fanned = here.ray and _fan_count(here.angle) > 0
            starts.append(_Start("ray" if fanned else "plain", i, i, span))
        elif here.kind == "kink":
            feet = ((i - 1) % m + here.t_prev, i + here.t_next)
            starts.append(_Start("kink", i, i, span, feet))
        else:
            starts.append(_Start("ray" if here.ray else "plain", i, i, span))
        curves.append(offset)
    return curves, starts


def _join(domain: Domain, k: int, i: int, depth: _Depth) -> _Join:
    """The band's :class:`_Join` at the start of curve ``i`` of loop ``k``.

    Raises
    ------
    OptionError
        A concave corner whose corner block (its sides ``thickness / sin(theta)`` along
        the walls) takes more than half of either wall curve.
    """
    loop = domain.loops[k]
    m = len(loop.curves)
    previous, curve = loop.curves[(i - 1) % m], loop.curves[i]
    thickness = depth.at(i, 0.0)
    corner = next((c for c in domain.corners if c.loop == k and c.curve == i), None)
    angle = corner.angle if corner is not None else _join_angle(previous, curve)
    n_a = _left_normal(np.asarray(previous.end_tangent))
    n_b = _left_normal(np.asarray(curve.start_tangent))
    if corner is None:
        gap = offset_wall_curve(curve, thickness).start - offset_wall_curve(previous, thickness).end
        if float(np.hypot(*gap)) <= domain.tolerance.merge:
            return _Join("smooth", angle, ray=False)
        # A join smooth within the corner tolerance, not exactly: its offsets miss by the
        # thickness times the kink; two short lines close it, or the offsets meet.
        if angle >= math.pi:
            return _Join("fan", angle, ray=False)
        v = thickness * (n_a + n_b) / (1.0 + float(n_a @ n_b))
        return _Join("mitre", angle, False, v, v)
    if angle >= math.pi:
        return _Join("fan", angle)
    # Concave: the two offsets cross on the bisector, thickness / cos(half the turn) out.
    v = thickness * (n_a + n_b) / (1.0 + float(n_a @ n_b))
    if corner.n >= 2:  # 135° to 180°: the two sides' blocks share the bisector
        return _Join("mitre", angle, True, v, v)
    # Under 135°: a corner block, the rhombus between the walls and the two offsets, its
    # nodes graded from both walls by height (the layers merge there: each of its grid lines
    # is a layer of one wall); the corner keeps its 1 element.
    d = thickness / math.sin(angle)
    for wall in (previous, curve):
        if d > 0.5 * wall.length:
            raise OptionError(
                f"layers: {loop_patch_name(k, loop.names[i])!r}: the corner of "
                f"{corner.angle_deg:.1f} deg at {format_point(corner.point)} needs {d:.4g} of "
                f"each wall for its corner block, more than half of the {wall.kind} of length "
                f"{wall.length:.4g} there: ask for a thinner band"
            )
    t_prev = float(previous.param_at_length(previous.length - d))
    t_next = float(curve.param_at_length(d))
    q = np.asarray(curve.start, dtype=float) + v
    return _Join(
        "kink",
        angle,
        True,
        q - np.asarray(previous.point(t_prev)),
        q - np.asarray(curve.point(t_next)),
        t_prev,
        t_next,
    )


#: The fluid angles at which a C may end on its neighbour line: its end edge runs along the
#: neighbour, thickness / sin(angle) long, and its end block has the angle's supplement at
#: the offset; under 30° that block is a sliver and the end edge over twice the thickness.
#: The upper end is eq. (3)'s class 1: the end block is the corner's one element.
C_END_ANGLES = (math.radians(30.0), math.radians(135.0))
#: The fluid angles at which a C ends with a step instead, on a neighbour of any kind (nearly
#: tangent, curved: a layered arc running on into a line): its end edge is the wall's normal
#: at the junction, into the domain, and the rest has a corner of ``angle - 90°`` at its foot
#: (45° to 120°: its one element and the band's end block are the corner's class 2) and of
#: 270° at its top.
C_STEP_ANGLES = (math.radians(135.0), math.radians(210.0))


def _c_band(domain: Domain, k: int, first: int, last: int, spec: LayerSpec, depth: _Depth) -> Ring:
    """The rest's loop ``k`` round a C on its curves ``first`` to ``last`` (:class:`Ring`)."""
    loop = domain.loops[k]
    m = len(loop.curves)
    before, after = (first - 1) % m, (last + 1) % m
    ends = (
        _c_end(domain, k, spec, (before, first), depth.at(first, 0.0), alone=before == after),
        _c_end(domain, k, spec, (after, after), depth.at(last, 1.0), alone=before == after),
    )
    indices = range(first, last + 1)
    vectors = tuple(None if end.step else end.vector for end in ends)
    run, run_starts = _offset_run(domain, k, indices, depth, ring=False, ends=vectors)
    if ends[0].step:  # the offset's start is the top of a step, not on the neighbour
        run_starts[0] = replace(run_starts[0], kind="step")
    curves: list[Curve] = []
    starts: list[_Start] = []
    origin: list[tuple[int, float, float] | None] = []
    span = [0.0, 0.0]
    for i in range(m):
        curve = loop.curves[i]
        if first <= i <= last:
            if i == first:
                span[0] = float(len(curves))
                band = [*run]
                band_starts = [*run_starts]
                if ends[0].step:  # up the wall's normal from the junction to the offset
                    band.insert(0, LineSegment(curve.start, run[0].start))
                    band_starts.insert(0, _Start("foot", first, -1))
                if ends[1].step:  # and down again at the other end
                    band.append(LineSegment(run[-1].end, loop.curves[last].end))
                    band_starts.append(_Start("step", last + 1, -1))
                curves += band
                starts += band_starts
                origin += [None] * len(band)
            continue
        a, b = (0.0, ends[0].cut) if i == before else (ends[1].cut, 1.0) if i == after else (0, 1)
        if i == after:
            span[1] = float(len(curves))
        curves.append(curve if (a, b) == (0, 1) else LineSegment(curve.point(a), curve.point(b)))
        kind = ("foot" if ends[1].step else "end") if i == after else "outside"
        starts.append(_Start(kind, last + 1, -1))
        origin.append((i, float(a), float(b)))
    names = [loop.names[o[0]] if o is not None else loop.names[first] for o in origin]
    rest_loop = Loop(tuple(curves), tuple(names), loop.label)
    edges = ((before, 1.0, ends[0].cut), (after, 0.0, ends[1].cut))
    return Ring(
        spec,
        k,
        rest_loop,
        tuple(starts),
        False,
        tuple(origin),
        (span[0], span[1]),
        edges,
        (first, last + 1),
        depth,
    )


@dataclass(frozen=True)
class _End:
    """How a C ends on neighbour curve ``curve``: along it (``vector`` from the wall's end to
    the offset's, the neighbour cut at parameter ``cut``) or, with ``step``, up the wall's
    normal into the domain (the neighbour kept whole, ``cut`` its own end)."""

    curve: int
    step: bool
    vector: np.ndarray | None
    cut: float


def _c_end(domain: Domain, k: int, spec: LayerSpec, where, thickness: float, *, alone) -> _End:
    """The end of a C on neighbour ``i`` of loop ``k``, which meets the C at the start of
    curve ``end`` (``where`` is ``(i, end)``; module docstring); ``alone``: the C's two
    neighbours are one curve.

    Raises
    ------
    OptionError
        A neighbour at none of :data:`C_END_ANGLES` (a line long enough) and
        :data:`C_STEP_ANGLES`, or a C whose two neighbours are one curve.
    """
    i, end = where
    loop = domain.loops[k]
    corner = next((c for c in domain.corners if c.loop == k and c.curve == end), None)
    line = loop.curves[i]
    angle = corner.angle if corner is not None else math.pi
    length = thickness / max(math.sin(angle), 1e-12)
    n = corner.n if corner is not None else 2
    if not alone and n == 1 and C_END_ANGLES[0] <= angle:
        if isinstance(line, LineSegment) and line.length > length:
            before = i != end
            cut = 1.0 - length / line.length if before else length / line.length
            vector = np.asarray(line.point(cut)) - loop.curves[end].start
            return _End(i, False, vector, cut)
    elif not alone and n == 2 and angle <= C_STEP_ANGLES[1]:
        return _End(i, True, None, 1.0 if i != end else 0.0)
    low, high = (round(math.degrees(x)) for x in C_END_ANGLES)
    step_low, step_high = (round(math.degrees(x)) for x in C_STEP_ANGLES)
    raise OptionError(
        f"layers: {spec.patch!r}: a C of layers ends on lines at {low} to {high} deg to the "
        f"patch, longer than its end edge ({length:.4g}), or on curves at {step_low} to "
        f"{step_high} deg (a step); {line.kind} {i + 1} of {loop.label} at "
        f"{format_point(line.start)} is neither (at {math.degrees(angle):.1f} deg)"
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
    out: list[np.ndarray] = []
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
        own, state = _ring_chains(ring, rest, build, min(dev, _OFFSET_SAG * _least(ring)))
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
        rest_blocks.append(Block((sides[0], sides[1], sides[2], sides[3])))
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


def _least(ring: Ring) -> float:
    """The band's least thickness along its wall."""
    depth = ring.depth or _Depth(ring.spec.thickness)
    return min([depth.thickness, *(float(np.min(d)) for _, d in depth.profiles.values())])


def _original(ring: Ring, pieces) -> tuple[BoundaryPiece, ...]:
    """Pieces of the rest's loop of a C as pieces of the domain's loop (:attr:`Ring.origin`)."""
    out: list[BoundaryPiece] = []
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
    feet: list[tuple[float, ...]]  # the wall places of its rays' feet: none, one, or a kink's two
    mids: list[bool]
    edges: list[int]  # edge p runs from vertex p to vertex p + 1 (back, for a step's last)
    feet_vertices: dict[float, int] = field(default_factory=dict)  # a step's foot's vertex
    steps: dict[int, int] = field(default_factory=dict)  # a step's top: its ray, a loop edge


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
        entry["feet"] = start.feet
    if ring.closed:
        _add_radials(ring, entries, key)
    order = sorted(entries, key=lambda k: (k - ring.span[0]) % m)
    state = _RingState([], [], [], [], [])
    for k in order:
        entry = entries[k]
        found_vertex = entry.get("vertex")
        if found_vertex is None:
            v = build.vertex(
                offset.curves[int(entry["place"]) % m].point(entry["place"] % 1.0), "interior"
            )
        else:
            v = int(found_vertex)
            old = build.vertices[v]
            # A C's ends are on the domain's boundary, on its neighbours or at a step's foot.
            on_wall = entry.get("kind") in ("end", "foot")
            kind = VertexKind.BOUNDARY if on_wall else VertexKind.INTERIOR
            if old.kind != VertexKind.SINGULARITY:
                build.vertices[v] = replace(old, kind=kind, n=0)
        if entry.get("kind") == "foot":
            state.feet_vertices[round(float(entry["wall"]), 12)] = v
        state.places.append(entry["place"])
        state.vertices.append(v)
        state.mids.append(entry.get("kind") == "mid")
        state.feet.append(_foot_place(ring, entry))
    count = len(order)
    loop_edges = state.edges
    kinds = [entries[k].get("kind") for k in order]
    ends = _step_ends(ring, state, kinds, last=rest.method.endswith("+fallback"))
    for p in range(count if ring.closed else count - 1):
        q = (p + 1) % count
        pts = _along(offset, state.places[p], state.places[q], dev)
        if q in ends:  # a step's last ray runs from its foot, as every ray does
            edge = LayoutEdge(state.vertices[q], state.vertices[p], pts[::-1])
        else:
            edge = LayoutEdge(state.vertices[p], state.vertices[q], pts)
        loop_edges.append(build.edge(edge))
    state.steps.update({p: loop_edges[min(p, q)] for q, p in ends.items()})
    back = {loop_edges[min(p, q)] for q, p in ends.items() if q > p}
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
            refs = [loop_edges[(a + i) % count] for i in range(span)]
        else:
            span = (a - b) % count or count
            refs = [loop_edges[(a - 1 - i) % count] for i in range(span)]
        chains[e] = [SideRef(r, forward != (r in back)) for r in refs]
    return chains, state


def _step_ends(ring: Ring, state: _RingState, kinds: list, *, last: bool) -> dict[int, int]:
    """A C's step ends: the foot's position on the offset loop to its top's (the ray between
    them is a loop edge: the rest must have no vertex between).

    Raises
    ------
    AttemptError
        A rest vertex on a step: the next layout of the rest is tried.
    OptionError
        The same on the fallback decomposition, the ``last`` layout there is (a band much
        thinner than the size: the rest's methods do not lay out its tiny step).
    """
    ends = {}
    count = len(kinds)
    for foot, top in ((0, 1), (count - 1, count - 2)):
        if ring.closed or kinds[foot] != "foot":
            continue
        if kinds[top] == "step":
            ends[foot] = top
            continue
        curve = ring.offset.curves[int(state.places[foot]) % len(ring.offset.curves)]
        where = (
            f"layers: {ring.spec.patch!r}: the rest of the domain has a vertex on the band's "
            f"step end at {format_point(curve.start)}"
        )
        # The step's ray is one wall-normal edge of the band's count: a rest vertex on it
        # would cut it in two.
        if not last:
            raise AttemptError(where)
        raise OptionError(
            f"{where} in every layout of it (a band {ring.spec.thickness:.4g} thick is too "
            "thin a step for its methods): ask for a thicker band or a smaller size"
        )
    return ends


def _foot_place(ring: Ring, entry: dict) -> tuple[float, ...]:
    """Where on the wall the rays of an offset-loop vertex land (wall places): none, one, or
    a concave corner block's two."""
    offset = ring.offset
    if entry.get("kind") in ("ray", "end", "step"):
        return (float(entry["wall"]),)
    if entry.get("kind") == "kink":
        return tuple(entry["feet"])
    if entry.get("kind") in ("mid", "foot"):
        return ()
    place = entry["place"]
    j = math.floor(place + 1e-12) % len(offset.curves)
    t = place - math.floor(place + 1e-12)
    start = ring.starts[j]
    if start.side < 0:
        return ()  # on a fan: the rest's vertex is a T-junction of the fan's side
    if t <= 1e-9 and ring.starts[j].kind != "plain":
        return ()
    w0, w1 = start.span
    return (start.side + w0 + t * (w1 - w0),)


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
        rays = sorted(arc(e["place"]) for e in entries.values() if _foot_place(ring, e))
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
        if not _foot_place(ring, entry):
            return
        entries.setdefault(key(place), entry)


def _ring_blocks(ring: Ring, state: _RingState, domain: Domain, build: _Builder, blocks, dev):
    """The band's blocks between consecutive rays, their wall and wall-normal edges."""
    loop = domain.loops[ring.loop]
    # A concave corner block's corner is a wall vertex without a ray.
    kinks = {float(start.wall) for start in ring.starts if start.kind == "kink"}
    feet_places = sorted({round(f, 12) for feet in state.feet for f in feet} | kinks)
    foot_vertex = _foot_vertices(ring, state, domain, build, places=feet_places)
    wall_edge, graded_at = _wall_edges(
        ring, loop, build, places=feet_places, kinks=kinks, foot_vertex=foot_vertex, dev=dev
    )
    rays = [(p, round(f, 12)) for p in range(len(state.vertices)) for f in state.feet[p]]
    radial = _radial_edges(ring, state, loop, build, rays=rays, foot_vertex=foot_vertex)
    first_block = len(blocks)
    wall_blocks = _band_blocks(
        ring,
        state,
        build,
        blocks,
        rays=rays,
        radial=radial,
        places=feet_places,
        wall_edge=wall_edge,
        foot_vertex=foot_vertex,
    )
    spec = ring.spec
    normal = [*(radial[r] for r in rays), *(edge for edge, _ in graded_at)]
    heights = [
        *(_height(ring, loop, f) for _, f in rays),
        *(_height(ring, loop, f) for _, f in graded_at),
    ]
    # An edge slanted to its wall is longer than the band's height: its first step too.
    firsts = [spec.first * build.edges[e].length / h for e, h in zip(normal, heights, strict=True)]
    return WallLayers(
        spec.patch,
        spec.first,
        spec.ratio,
        spec.count,
        tuple(normal),
        tuple(range(first_block, len(blocks))),
        tuple(wall_blocks),
        tuple(firsts),
    )


def _foot_vertices(ring: Ring, state: _RingState, domain: Domain, build: _Builder, *, places):
    """The wall vertex at each foot place: new ones, or the rest's at a step's foot."""
    loop = domain.loops[ring.loop]
    corners = {c.curve: c for c in domain.corners if c.loop == ring.loop}
    foot_vertex = {}
    for place in places:
        c = math.floor(place) % len(loop.curves)
        t = place - math.floor(place)
        point = loop.curves[c].point(t)
        corner = corners.get(c) if t == 0.0 else None
        kind, n = ("corner", corner.n) if corner is not None else ("boundary", 0)
        known = state.feet_vertices.get(place)
        if known is None:
            foot_vertex[place] = build.vertex(point, kind, n)
        else:  # a step's foot: the rest's vertex, at the wall's junction with the neighbour
            foot_vertex[place] = known
            build.vertices[known] = replace(build.vertices[known], kind=VertexKind(kind), n=n)
    return foot_vertex


def _wall_edges(ring: Ring, loop, build: _Builder, *, places, kinks, foot_vertex, dev):
    """``(wall edge from each foot place, [(edge, corner place)])``: the second are a corner
    block's wall edges, run from its corner and graded as wall-normal ones."""
    wall_edge: dict[float, SideRef] = {}
    graded_at = []
    patch = ring.spec.patch
    for i, place in enumerate(places if ring.closed else places[:-1]):
        after = places[(i + 1) % len(places)]
        pts = _along(loop, place, after, dev)
        pieces = _pieces(ring.loop, loop, place, after)
        if after in kinks:  # run from the corner, so that its nodes grow from it
            back = tuple(BoundaryPiece(p.loop, p.curve, p.t1, p.t0) for p in pieces[::-1])
            edge = LayoutEdge(foot_vertex[after], foot_vertex[place], pts[::-1], back, patch)
            wall_edge[place] = SideRef(build.edge(edge), False)
            graded_at.append((wall_edge[place].edge, after))
            continue
        edge = LayoutEdge(foot_vertex[place], foot_vertex[after], pts, pieces, patch)
        wall_edge[place] = SideRef(build.edge(edge), True)
        if place in kinks:
            graded_at.append((wall_edge[place].edge, place))
    return wall_edge, graded_at


def _radial_edges(ring: Ring, state: _RingState, loop, build: _Builder, *, rays, foot_vertex):
    """The wall-normal edge of each ray ``(ring vertex, foot place)``; a C's end edges lie on
    its neighbours and carry their patch."""
    count = len(state.vertices)
    radial = {}
    for p, f in rays:
        if p in state.steps:
            radial[p, f] = state.steps[p]
            continue
        foot = foot_vertex[f]
        start, end = build.vertices[foot].point, build.vertices[state.vertices[p]].point
        edge = LayoutEdge(foot, state.vertices[p], np.array([start, end]))
        if not ring.closed and p in (0, count - 1):  # a C's end: on the neighbour, outward
            curve, t0, t1 = ring.ends[0 if p == 0 else 1]
            name = loop_patch_name(ring.loop, loop.names[curve])
            edge = replace(edge, boundary=(BoundaryPiece(ring.loop, curve, t0, t1),), patch=name)
        radial[p, f] = build.edge(edge)
    return radial


def _band_blocks(
    ring: Ring,
    state: _RingState,
    build: _Builder,
    blocks,
    *,
    rays,
    radial,
    places,
    wall_edge,
    foot_vertex,
) -> list[int]:
    """Append the band's blocks between consecutive rays to ``blocks``; return those with a
    side on the wall (a fan block has only a corner there)."""
    count = len(state.vertices)
    wall_blocks = []
    for i, (a, fa) in enumerate(rays if ring.closed else rays[:-1]):
        b, fb = rays[(i + 1) % len(rays)]
        up_b, down_a = SideRef(radial[b, fb], True), SideRef(radial[a, fa], False)
        if a == b:  # a concave corner block: two sides on the walls, from the corner out
            wall = _wall_chain(places, wall_edge, fa, fb)
            blocks.append(Block(((wall[0],), (wall[1],), (up_b,), (down_a,))))
            wall_blocks.append(len(blocks) - 1)
            continue
        span = (b - a) % count or count
        outer = [SideRef(state.edges[(b - 1 - k) % count], False) for k in range(span)]
        if fa == fb:  # a fan block: its outer side turns at the kite's corner
            mids = [k for k in range(span) if state.mids[(b - k) % count]]
            if len(mids) != 1 or mids[0] == 0:
                at = format_point(build.vertices[foot_vertex[fa]].point)
                raise InternalError(
                    f"the fan of the layers on {ring.spec.patch!r} at {at} did not close"
                )
            cut = mids[0]
            blocks.append(Block(((up_b,), tuple(outer[:cut]), tuple(outer[cut:]), (down_a,))))
        else:
            wall = _wall_chain(places, wall_edge, fa, fb)
            blocks.append(Block((tuple(wall), (up_b,), tuple(outer), (down_a,))))
            wall_blocks.append(len(blocks) - 1)
    return wall_blocks


def _height(ring: Ring, loop: Loop, place: float) -> float:
    """The band's thickness at wall place ``place``: the height of its offset there."""
    depth = ring.depth or _Depth(ring.spec.thickness)
    m = len(loop.curves)
    c, t = math.floor(place) % m, place - math.floor(place)
    if t == 0.0 and c not in depth.profiles and (c - 1) % m in depth.profiles:
        return float(depth.at((c - 1) % m, 1.0))  # a C's far end: its last curve's end
    return float(depth.at(c, t))


def _wall_chain(feet_places, wall_edge, fa, fb) -> list[SideRef]:
    i = feet_places.index(fa)
    chain = []
    while True:
        chain.append(wall_edge[feet_places[i]])
        i = (i + 1) % len(feet_places)
        if feet_places[i] == fb:
            return chain
