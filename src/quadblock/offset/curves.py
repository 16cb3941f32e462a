"""Offset curves of the inward-offset method (paper §6): lines and circular arcs, offset exactly.

Every boundary curve moves inward by the same distance ``d``: a line to the parallel line, a
circular arc to the concentric arc of radius ``r - d`` on the side of its centre and ``r + d``
away from it. Arcs are never flattened, because the angle of a corner bounded by an arc changes
as it is offset and eq. (27) counts exactly those changes.

Curves of the other kinds (elliptical arcs, Béziers, B-splines) are first replaced by
**biarcs** (:func:`biarcs`): chains of circular arcs with tangent-continuous joins, within a
chord deviation. Their joins turn by exactly 0, so they are never corners (n = 2), and their
curvature is kept, as arcs, through every offset.

A loop is a struct of arrays (:class:`OffsetLoop`): one row per curve, each row knowing the
curve of the domain it was offset from (``origin``) and the curve of the previous offset
(``parent``). :func:`raw_offset` moves a whole loop at once and joins neighbours pair-wise
(Choi & Park 1999): they are extended to meet, or trimmed, at their intersection (mitred
joins), which keeps the angle of every corner between straight edges: a concave corner
"is expanded during the offset" (§8, Fig. 23), its mitre point moving along its bisector
``1 / cos(turn / 2)`` times as fast as the fronts (the straight skeleton). Up to a **mitre
limit** (:data:`MITRE_LIMIT`: the two offsets extended by at most 50 d in all to meet, i.e.
a reflex corner up to 355.4 degrees) that is kept, whatever the corner; past it, where the
mitre point runs off towards infinity (two antiparallel lines have none), a reflex corner
gets a **round join**, as offsetting libraries do: the exact offset of a reflex vertex, an
arc of radius ``d`` about it.

The round join's arc carries the turning of the corner (its sweep is the corner's turn, its
two joins are smooth), and the arc stays the corner: a **rounded** row
(:attr:`OffsetLoop.rounded`), whose joins and sweep together stand for one corner of the
angle they turn by (:attr:`OffsetLoop.carried_angle`), step after step as it grows. Eq. (27)
then sees a rounded corner keep its n, as a mitred one does (``dN = 0``), and a rounded
corner cut by an intersection has the angle from the curve before it to the curve after it,
the angle the mitred corner would have had there; only the geometry differs from the mitre.

Why the limit is that high: a round join is the Euclidean offset, whose fronts meet other
fronts tangentially (a pinch with two cusps, n = 0) where the mitre's spike meets them at an
angle, so rounding an ordinary reflex corner trades the straight skeleton's clean events for
pairs of singularities of opposite signs (a 330-degree corner of a glyph 'g', a 350-degree
notch in a square: four where the mitre, and the medial-axis method, need none).

The domain is always on the left of a loop (outer loops counter-clockwise, holes clockwise),
so "inward" is "to the left" for every loop.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadblock.geometry.curves import CircularArc, Curve, LineSegment
from quadblock.geometry.domain import Domain, elements_at_angle
from quadblock.tolerance import SMOOTH_ANGLE

#: Row kinds of an :class:`OffsetLoop`.
LINE, ARC = 0, 1

# Two unit tangents whose cross product is below this are parallel (a smooth join).
_PARALLEL = 1e-9
#: The mitre limit: two offsets are extended (or trimmed) by at most this many offset
#: distances in all to meet at a join, ``2 tan(|turn| / 2)`` for two lines. A reflex corner
#: past it (over 355.4 degrees) gets a round join (:func:`raw_offset`); a join involving an
#: arc whose supports meet farther away is joined otherwise (:class:`RawLoop`).
MITRE_LIMIT = 50.0
_MITRE_REACH = MITRE_LIMIT
# The turn (radians, clockwise) of a reflex corner between lines past the mitre limit.
_ROUND_TURN = 2.0 * math.atan(0.5 * MITRE_LIMIT)


def rot90(v: np.ndarray) -> np.ndarray:
    """``v`` turned by +90 degrees: the left normal of a tangent. ``(..., 2)`` float."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def unit_at(angle) -> np.ndarray:
    """Unit vector(s) at ``angle`` (radians): ``(..., 2)`` float."""
    angle = np.asarray(angle, dtype=float)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def wrap_angle(a):
    """``a`` wrapped into ``[-pi, pi)``."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of ``a x b`` for ``(..., 2)`` arrays."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def interior_angles(incoming: np.ndarray, outgoing: np.ndarray) -> np.ndarray:
    """Interior angles (radians) at joins of unit tangents, the domain lying to the left.

    The vectorised form of :func:`quadblock.geometry.domain.interior_angle`:
    ``theta = pi - turn`` with ``turn`` the signed turning angle.

    Parameters
    ----------
    incoming, outgoing : (m, 2) float
        Unit tangents arriving at and leaving each join.

    Returns
    -------
    theta : (m,) float
        In ``[0, 2 pi]``.
    """
    turn = np.arctan2(cross2(incoming, outgoing), np.einsum("ij,ij->i", incoming, outgoing))
    return math.pi - turn


# -- loops ------------------------------------------------------------------------------------


def _frozen(a, dtype=float) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class OffsetLoop:
    """A closed loop of lines and circular arcs, one row per curve (§6).

    Curve ``k`` runs from ``start[k]`` to ``end[k]``; ``end[k]`` is ``start[k + 1]``,
    cyclically. The join at ``start[k]`` is "corner ``k``" of the loop.

    Attributes
    ----------
    kind : (m,) int
        :data:`LINE` or :data:`ARC`.
    start, end : (m, 2) float
        End points.
    center : (m, 2) float
        Centre of each arc (NaN for lines).
    radius : (m,) float
        Radius of each arc, positive (0 for lines).
    sweep : (m,) float
        Signed sweep of each arc in radians, positive counter-clockwise (0 for lines); a full
        circle is one row with ``|sweep| = 2 pi``.
    origin : (m, 2) int
        ``(loop, curve)`` of the domain curve the row was offset from.
    parent : (m,) int
        Row of the previous offset step it was offset from (in that step's numbering of all
        its curves, :class:`~quadblock.offset.singularities.OffsetStep`); -1 on the boundary.
    hole : bool
        True for a loop that bounds a hole (clockwise).
    direction : (m, 2) float or None
        Unit direction of line rows. An offset line keeps the direction of the line it came
        from, exactly, even when it is short; ``None``: from the end points.
    rounded : (m,) bool or None
        Arc rows that are the round join of a reflex corner (:func:`raw_offset`), or a piece
        or an offset of one: with its joins, one corner (:attr:`carried_angle`). ``None``:
        none.
    """

    kind: np.ndarray
    start: np.ndarray
    end: np.ndarray
    center: np.ndarray
    radius: np.ndarray
    sweep: np.ndarray
    origin: np.ndarray
    parent: np.ndarray
    hole: bool = False
    direction: np.ndarray | None = None
    rounded: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "kind", _frozen(self.kind, np.int8))
        for name in ("start", "end", "center"):
            object.__setattr__(self, name, _frozen(getattr(self, name)).reshape(-1, 2))
        object.__setattr__(self, "radius", _frozen(self.radius))
        object.__setattr__(self, "sweep", _frozen(self.sweep))
        object.__setattr__(self, "origin", _frozen(self.origin, np.int64).reshape(-1, 2))
        object.__setattr__(self, "parent", _frozen(self.parent, np.int64))
        if self.direction is not None:
            object.__setattr__(self, "direction", _frozen(self.direction).reshape(-1, 2))
        if self.rounded is not None:
            rounded = np.asarray(self.rounded, dtype=bool).reshape(-1)
            object.__setattr__(self, "rounded", _frozen(rounded, bool) if rounded.any() else None)

    def __len__(self) -> int:
        return int(self.kind.size)

    @classmethod
    def from_curves(cls, curves, origins, hole: bool = False, parents=None) -> OffsetLoop:
        """A loop of :class:`LineSegment` and :class:`CircularArc` curves.

        Parameters
        ----------
        curves : sequence of LineSegment or CircularArc
        origins : (m, 2) int
            ``(loop, curve)`` of the domain curve of each.
        """
        m = len(curves)
        kind = np.zeros(m, np.int8)
        start, end = np.empty((m, 2)), np.empty((m, 2))
        center = np.full((m, 2), np.nan)
        radius, sweep = np.zeros(m), np.zeros(m)
        for k, c in enumerate(curves):
            start[k], end[k] = c.start, c.end
            if isinstance(c, CircularArc):
                kind[k] = ARC
                center[k], radius[k], sweep[k] = c.center, c.radius, c.sweep
            elif not isinstance(c, LineSegment):
                raise TypeError(f"an offset loop holds lines and circular arcs, not {c.kind}")
        parents = np.full(m, -1) if parents is None else parents
        return cls(kind, start, end, center, radius, sweep, origins, parents, hole)

    @cached_property
    def is_arc(self) -> np.ndarray:
        return self.kind == ARC

    @cached_property
    def start_angle(self) -> np.ndarray:
        """Polar angle of ``start`` about ``center`` for arcs (0 for lines): ``(m,)``."""
        v = self.start - np.where(self.is_arc[:, None], self.center, 0.0)
        return np.where(self.is_arc, np.arctan2(v[:, 1], v[:, 0]), 0.0)

    @cached_property
    def _line_direction(self) -> np.ndarray:
        if self.direction is not None:
            return self.direction
        d = self.end - self.start
        norm = np.hypot(d[:, 0], d[:, 1])
        return d / np.where(norm > 0, norm, 1.0)[:, None]

    @cached_property
    def start_tangent(self) -> np.ndarray:
        """Unit tangent leaving ``start``: ``(m, 2)``."""
        arc = np.sign(self.sweep)[:, None] * rot90(unit_at(self.start_angle))
        return np.where(self.is_arc[:, None], arc, self._line_direction)

    @cached_property
    def end_tangent(self) -> np.ndarray:
        """Unit tangent arriving at ``end``: ``(m, 2)``."""
        arc = np.sign(self.sweep)[:, None] * rot90(unit_at(self.start_angle + self.sweep))
        return np.where(self.is_arc[:, None], arc, self._line_direction)

    @cached_property
    def corner_angle(self) -> np.ndarray:
        """Interior angle (radians) of corner ``k``, the join at ``start[k]``: ``(m,)``."""
        return interior_angles(np.roll(self.end_tangent, 1, axis=0), self.start_tangent)

    @cached_property
    def is_rounded(self) -> np.ndarray:
        """:attr:`rounded` as a ``(m,)`` bool array."""
        if self.rounded is None:
            return np.zeros(len(self), bool)
        return np.asarray(self.rounded, dtype=bool)

    @cached_property
    def carried_angle(self) -> np.ndarray:
        """The interior angle each join stands for (radians): ``(m,)``.

        :attr:`corner_angle`, except round joins (:attr:`rounded`): a run of rounded rows
        and its two end joins are one corner, at the join where the run starts, of
        ``pi - (the turns of those joins and of the rows' sweeps)``; the joins after each
        rounded row stand for no corner (pi). A loop of rounded rows only has no corner.
        """
        angle = self.corner_angle
        rounded = self.is_rounded
        if not rounded.any():
            return angle
        out = angle.copy()
        m = len(self)
        turn = (math.pi - angle).tolist()
        out[np.roll(rounded, 1)] = math.pi
        if rounded.all():
            return out
        for k in np.flatnonzero(rounded & ~np.roll(rounded, 1)).tolist():
            total, j = turn[k], k
            while rounded[j % m]:
                total += float(self.sweep[j % m]) + turn[(j + 1) % m]
                j += 1
            out[k] = math.pi - total
        return out

    @cached_property
    def corner_n(self) -> np.ndarray:
        """Eq. (3) at every join, ``n = round(2 theta / pi)``; smooth joins give 2: ``(m,)``.

        ``theta`` is :attr:`carried_angle`: a rounded corner keeps the n of its angle.
        """
        return np.atleast_1d(elements_at_angle(np.clip(self.carried_angle, 0.0, 2.0 * math.pi)))

    @cached_property
    def lengths(self) -> np.ndarray:
        """Length of every curve: ``(m,)``."""
        chord = np.hypot(*(self.end - self.start).T)
        return np.where(self.is_arc, np.abs(self.sweep) * self.radius, chord)

    @cached_property
    def signed_area(self) -> float:
        """Area enclosed, positive counter-clockwise, exact for arcs (Green's theorem)."""
        x0, y0 = self.start.T
        x1, y1 = self.end.T
        line = 0.5 * (x0 * y1 - x1 * y0)
        a0, a1 = self.start_angle, self.start_angle + self.sweep
        r = self.radius
        cx, cy = np.nan_to_num(self.center).T
        arc = 0.5 * (
            r * r * self.sweep
            + r * (cx * (np.sin(a1) - np.sin(a0)) - cy * (np.cos(a1) - np.cos(a0)))
        )
        return float(np.where(self.is_arc, arc, line).sum())

    def distance(self, point) -> float:
        """Exact distance from ``point`` ``(2,)`` to the loop."""
        p = np.asarray(point, dtype=float)
        d = self.end - self.start
        t = np.clip(
            np.einsum("ij,ij->i", p - self.start, d)
            / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300),
            0.0,
            1.0,
        )
        best = np.hypot(*(p - self.start - t[:, None] * d).T)
        arc = np.flatnonzero(self.is_arc)
        if arc.size:
            v = p - self.center[arc]
            a = np.arctan2(v[:, 1], v[:, 0])
            # Inside the arc's sweep: the radial distance; otherwise an end point.
            along = (np.sign(self.sweep[arc]) * (a - self.start_angle[arc])) % (2 * math.pi)
            inside = along <= np.abs(self.sweep[arc]) + 1e-12
            radial = np.abs(np.hypot(*v.T) - self.radius[arc])
            ends = np.minimum(np.hypot(*(p - self.start[arc]).T), np.hypot(*(p - self.end[arc]).T))
            best[arc] = np.where(inside, radial, ends)
        return float(best.min())

    def curve(self, k: int) -> Curve:
        """Row ``k`` as a :class:`LineSegment` or :class:`CircularArc`."""
        if self.kind[k] == ARC:
            return CircularArc(self.center[k], self.radius[k], self.start_angle[k], self.sweep[k])
        return LineSegment(self.start[k], self.end[k])

    def curves(self) -> tuple[Curve, ...]:
        """Every row as a model curve."""
        return tuple(self.curve(k) for k in range(len(self)))

    def sample(self, max_deviation: float) -> np.ndarray:
        """The loop as a closed polyline, first point not repeated: ``(k, 2)`` float."""
        points, _ = sample_rows(
            self.kind,
            self.start,
            self.center,
            self.radius,
            self.start_angle,
            self.sweep,
            max_deviation,
        )
        return points


def arc_counts(radius: np.ndarray, sweep: np.ndarray, max_deviation: float) -> np.ndarray:
    """Chords needed per arc so that each deviates at most ``max_deviation``: ``(m,)`` int."""
    r = np.maximum(np.abs(radius), 1e-300)
    ratio = np.clip(1.0 - max_deviation / r, -1.0, 1.0)
    step = np.maximum(2.0 * np.arccos(ratio), 1e-3)
    full = np.abs(np.abs(sweep) - 2.0 * math.pi) < 1e-9
    return np.maximum(np.ceil(np.abs(sweep) / step), np.where(full, 8, 1)).astype(np.int64)


def sample_rows(kind, start, center, rho, alpha0, sweep, max_deviation):
    """Sample a loop's rows into a closed polyline (last point not repeated).

    Arcs are ``center + rho * (cos a, sin a)`` for ``a`` from ``alpha0`` over ``sweep``; ``rho``
    may be negative (an inverted arc, :func:`raw_offset`).

    Returns
    -------
    points : (k, 2) float
        Vertices, each row's start point first.
    row : (k,) int
        Row of the segment that starts at each vertex.
    """
    m = len(kind)
    counts = np.ones(m, np.int64)
    is_arc = np.asarray(kind) == ARC
    if is_arc.any():
        counts[is_arc] = arc_counts(rho[is_arc], sweep[is_arc], max_deviation)
        if counts.sum() < 3:
            # A lens of tiny arcs: two points would be no ring.
            counts[is_arc] = np.maximum(counts[is_arc], 2)
    row = np.repeat(np.arange(m), counts)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    local = np.arange(row.size) - offsets[row]
    points = start[row].astype(float, copy=True)
    arc_pts = is_arc[row]
    if arc_pts.any():
        r = row[arc_pts]
        a = alpha0[r] + sweep[r] * (local[arc_pts] / counts[r])
        points[arc_pts] = center[r] + rho[r][:, None] * unit_at(a)
    return points, row


# -- biarcs -----------------------------------------------------------------------------------

#: A piece of a biarc chain.
_Piece = LineSegment | CircularArc


def _arc_from(
    p: np.ndarray, t: np.ndarray, q: np.ndarray, flat: float
) -> LineSegment | CircularArc:
    """The arc leaving ``p`` with unit tangent ``t`` and ending at ``q`` (a line if flat)."""
    chord = q - p
    h = float(cross2(t, chord))
    along = float(t @ chord)
    sweep = 2.0 * math.atan2(h, along)
    length2 = float(chord @ chord)
    if abs(h) < 1e-14 * max(length2, 1e-300) ** 0.5:
        return LineSegment(p, q)
    rho = length2 / (2.0 * h)
    # The sagitta of a nearly straight arc: below the tolerance a line does as well.
    if abs(rho) * (1.0 - math.cos(sweep / 2.0)) < flat:
        return LineSegment(p, q)
    center = p + rho * rot90(t)
    v = p - center
    return CircularArc(center, abs(rho), math.atan2(v[1], v[0]), sweep)


def _biarc(p0, t0, p1, t1, flat: float) -> tuple[_Piece, _Piece] | None:
    """Two tangent-continuous arcs from ``(p0, t0)`` to ``(p1, t1)``, equal tangent lengths."""
    v = p1 - p0
    t = t0 + t1
    vt, tt, vv = float(v @ t), float(t @ t), float(v @ v)
    disc = vt * vt - (tt - 4.0) * vv
    if disc < 0 or vt + math.sqrt(disc) <= 0:
        return None
    dd = vv / (vt + math.sqrt(disc))
    a, b = p0 + dd * t0, p1 - dd * t1
    tm = b - a
    norm = float(np.hypot(*tm))
    if norm <= 0:
        return None
    pm = 0.5 * (a + b)
    return _arc_from(p0, t0, pm, flat), _arc_from(pm, tm / norm, p1, flat)


def _distance_to(curve: _Piece, pts: np.ndarray) -> np.ndarray:
    """Distance from each of ``pts`` to a line segment, or to the circle of an arc."""
    if isinstance(curve, CircularArc):
        return np.abs(np.hypot(*(pts - curve.center).T) - curve.radius)
    d = curve.p1 - curve.p0
    s = np.clip((pts - curve.p0) @ d / max(float(d @ d), 1e-300), 0.0, 1.0)
    return np.hypot(*(pts - (curve.p0 + s[:, None] * d)).T)


def biarcs(curve: Curve, max_deviation: float, max_depth: int = 24) -> tuple[Curve, ...]:
    """``curve`` as a chain of lines and circular arcs within ``max_deviation`` (biarcs).

    Between two points of the curve and their tangents, two circular arcs meet with a common
    tangent (the equal-tangent-length biarc); pieces are bisected in parameter until the curve
    lies within ``max_deviation`` of them. The chain starts and ends with the curve's own end
    tangents, so the corners of the domain keep their angles, and every join inside the
    chain is tangent-continuous (it turns by 0: n = 2 by eq. 3).

    Lines and circular arcs come back unchanged.

    Examples
    --------
    >>> from quadblock.geometry.curves import BezierCurve
    >>> pieces = biarcs(BezierCurve([[0, 0], [1, 1], [2, 0]]), 1e-4)
    >>> {p.kind for p in pieces} <= {"arc", "line"}, bool(np.allclose(pieces[-1].end, [2, 0]))
    (True, True)
    """
    if isinstance(curve, (LineSegment, CircularArc)):
        return (curve,)
    flat = 0.01 * max_deviation
    out: list[Curve] = []
    probes = np.linspace(0.0, 1.0, 9)[1:-1]
    initial = 4 if curve.is_closed else 1
    edges = np.linspace(0.0, 1.0, initial + 1)
    stack = [(edges[i], edges[i + 1], 0) for i in range(initial - 1, -1, -1)]

    def tangent(t: float) -> np.ndarray:
        if t <= 0.0:
            return curve.start_tangent
        if t >= 1.0:
            return curve.end_tangent
        return np.asarray(curve.tangent(t), dtype=float)

    while stack:
        ta, tb, depth = stack.pop()
        p0, p1 = np.asarray(curve.point(ta)), np.asarray(curve.point(tb))
        pair = _biarc(p0, tangent(ta), p1, tangent(tb), flat)
        ok = pair is not None
        if pair is not None:
            pts = np.asarray(curve.point(ta + probes * (tb - ta)))
            dev = np.minimum(_distance_to(pair[0], pts), _distance_to(pair[1], pts))
            turn = max(abs(getattr(c, "sweep", 0.0)) for c in pair)
            ok = float(dev.max()) <= max_deviation and turn <= math.pi / 2
        if ok or depth >= max_depth:
            if pair is None:
                out.append(LineSegment(p0, p1))
            else:
                out.extend(pair)
            continue
        tm = 0.5 * (ta + tb)
        stack.append((tm, tb, depth + 1))
        stack.append((ta, tm, depth + 1))
    return tuple(out)


def loops_of_domain(domain: Domain, max_deviation: float) -> tuple[OffsetLoop, ...]:
    """The domain's loops as :class:`OffsetLoop` rows, curves other than arcs as biarcs.

    Returns
    -------
    loops : tuple of OffsetLoop
        Outer loop first, then the holes, in the domain's orientation.
    """
    loops = []
    for li, loop in enumerate(domain.loops):
        pieces: list[Curve] = []
        origins: list[tuple[int, int]] = []
        for ci, c in enumerate(loop.curves):
            chain = biarcs(c, max_deviation)
            pieces.extend(chain)
            origins.extend([(li, ci)] * len(chain))
        loops.append(OffsetLoop.from_curves(pieces, np.array(origins), hole=li > 0))
    return tuple(loops)


def offset_curve(curve: Curve, distance: float) -> Curve | None:
    """``curve`` moved by ``distance`` to its left (inward for a domain's loop), §6.

    A line moves parallel to itself; an arc stays concentric, with radius ``r - d`` on the side
    of its centre (counter-clockwise arcs) and ``r + d`` away from it (clockwise arcs). An arc
    whose radius would reach 0 or below vanishes: ``None``.

    Examples
    --------
    >>> offset_curve(LineSegment([0, 0], [1, 0]), 0.1).p0.tolist()
    [0.0, 0.1]
    >>> offset_curve(CircularArc([0, 0], 1.0, 0.0, math.pi), 0.25).radius
    0.75
    >>> offset_curve(CircularArc([0, 0], 1.0, 0.0, math.pi), 1.0) is None
    True
    """
    if isinstance(curve, LineSegment):
        d = curve.p1 - curve.p0
        n = rot90(d / float(np.hypot(*d)))
        return LineSegment(curve.p0 + distance * n, curve.p1 + distance * n)
    if isinstance(curve, CircularArc):
        radius = curve.radius - distance * math.copysign(1.0, curve.sweep)
        if radius <= 0:
            return None
        return CircularArc(curve.center, radius, curve.start_angle, curve.sweep)
    raise TypeError(f"offset a {curve.kind} after turning it into biarcs (biarcs())")


# -- intersections of supports ------------------------------------------------------------------


def intersect_supports(kind_a, a, kind_b, b) -> np.ndarray:
    """Intersections of two supports: the line or the circle of a curve.

    A line support is ``(point, unit direction)``, a circle ``(center, radius)``.

    Returns
    -------
    points : (k, 2) float
        0, 1 or 2 points.
    """
    if kind_a == LINE and kind_b == LINE:
        (p, u), (q, v) = a, b
        den = float(cross2(u, v))
        if abs(den) < 1e-14:
            return np.empty((0, 2))
        s = float(cross2(q - p, v)) / den
        return (p + s * u)[None, :]
    if kind_a == ARC and kind_b == LINE:
        return intersect_supports(kind_b, b, kind_a, a)
    if kind_a == LINE:
        (p, u), (c, r) = a, b
        w = p - c
        half_b = float(u @ w)
        disc = half_b * half_b - (float(w @ w) - r * r)
        if disc < -1e-12 * max(r * r, 1e-300):
            return np.empty((0, 2))
        root = math.sqrt(max(disc, 0.0))
        return np.array([p + (-half_b - root) * u, p + (-half_b + root) * u])
    (c1, r1), (c2, r2) = a, b
    delta = c2 - c1
    dist = float(np.hypot(*delta))
    if (
        dist < 1e-14
        or dist > r1 + r2 + 1e-12 * (r1 + r2)
        or dist < abs(r1 - r2) - 1e-12 * (r1 + r2)
    ):
        return np.empty((0, 2))
    along = (dist * dist + r1 * r1 - r2 * r2) / (2.0 * dist)
    h = math.sqrt(max(r1 * r1 - along * along, 0.0))
    e = delta / dist
    base = c1 + along * e
    return np.array([base + h * rot90(e), base - h * rot90(e)])


# -- the raw (untrimmed) offset of a loop ------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RowArrays:
    """Rows of lines and circular arcs as arrays, one entry a row: the columns that the raw
    loops (:class:`RawLoop`) and the rows of a region (:mod:`quadblock.offset.loops`) share.

    Attributes
    ----------
    kind : (m,) int
        :data:`LINE` or :data:`ARC`.
    start, end : (m, 2) float
    center : (m, 2) float
    rho : (m,) float
        Signed radius: points are ``center + rho (cos a, sin a)``.
    alpha0, sweep : (m,) float
        Start parameter angle and signed sweep of arcs.
    """

    kind: np.ndarray
    start: np.ndarray
    end: np.ndarray
    center: np.ndarray
    rho: np.ndarray
    alpha0: np.ndarray
    sweep: np.ndarray


@dataclass(frozen=True, eq=False)
class RawLoop(RowArrays):
    """The pair-wise offset of one loop before it is split and classified (§6, Fig. 14).

    Rows are the curves of the source loop moved by ``d``. Neighbours are joined pair-wise
    (Choi & Park 1999): two lines at the intersection of their offsets (trimmed or extended:
    mitred joins) within the mitre limit (:data:`MITRE_LIMIT`); at a reflex corner past it,
    whatever the curves, a round join: an arc of radius ``d`` about the corner from one
    offset's end to the other's, turning clockwise by the corner's turn (a row marked in
    ``rounded``); a convex corner of two lines past it is joined as one involving an arc;
    at a concave corner involving an arc, the supports are extended to meet (or,
    where they meet far from the mitre point of their tangents, straight extensions along the
    tangents meet instead); at a convex corner involving an arc, the two offsets are left to
    cross each other and a reversed circular arc of radius ``d`` about the corner closes the
    gap, so that the trimming is found where they cross, whatever the sizes. Rows may be
    reversed (trimmed past their ends) and arcs inverted (``rho < 0``, their radius went below
    0): such pieces always end up in invalid loops. Arcs whose radius reaches 0 are dropped.

    Attributes
    ----------
    kind, start, end, center, rho, alpha0, sweep
        The rows (:class:`RowArrays`).
    tangent : (m, 2) float
        Unit direction of line rows (that of the line they were offset from).
    source : (m,) int
        Row of the source loop each row was offset from (or that an inserted row belongs to).
    chain_ptr : (m + 1,) int
    chain : (c,) int
        ``chain[chain_ptr[k]:chain_ptr[k + 1]]``: the corners of the source loop that the
        join at ``start[k]`` comes from (one; several when rows between were dropped; none
        for the other joins of inserted rows).
    proper : bool
        Every row is a source row moved, none reversed, inverted, dropped or inserted.
    hole : bool
    rounded : (m,) bool or None
        The rows that are round joins of a reflex corner, inserted here or offset from
        rounded rows (:attr:`OffsetLoop.rounded`); None: none. The corner's chain is at the
        arc's start join.
    """

    tangent: np.ndarray
    source: np.ndarray
    chain_ptr: np.ndarray
    chain: np.ndarray
    proper: bool
    hole: bool
    rounded: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.kind.size)

    @property
    def is_rounded(self) -> np.ndarray:
        """:attr:`rounded` as a ``(m,)`` bool array."""
        if self.rounded is None:
            return np.zeros(len(self), bool)
        return self.rounded

    def sample(self, max_deviation: float):
        """Closed polyline of the raw loop and the row of each segment (:func:`sample_rows`)."""
        return sample_rows(
            self.kind, self.start, self.center, self.rho, self.alpha0, self.sweep, max_deviation
        )


def _empty_raw(hole: bool) -> RawLoop:
    z2, z = np.empty((0, 2)), np.empty(0)
    zi = np.empty(0, np.int64)
    return RawLoop(
        zi.astype(np.int8), z2, z2, z2, z, z, z, z2, zi, np.zeros(1, np.int64), zi, False, hole
    )


def _chains(idx: np.ndarray, m: int) -> list[np.ndarray]:
    """Source corners consumed by each kept row's start join (rows between were dropped)."""
    if idx.size == m:
        return [np.array([k]) for k in range(m)]
    pieces = []
    for k in range(idx.size):
        prev, cur = int(idx[k - 1]), int(idx[k])
        if cur > prev:
            pieces.append(np.arange(prev + 1, cur + 1))
        else:
            pieces.append(np.concatenate([np.arange(prev + 1, m), np.arange(0, cur + 1)]))
    return pieces


def collapsed_edges(loop: OffsetLoop, distance: float) -> np.ndarray:
    """Straight edges that shrink to nothing within ``distance`` (edge events, §6 Fig. 14).

    With mitred joins the ends of a straight edge move along the bisectors of its corners, so
    its length falls by ``tan(t1 / 2) + tan(t2 / 2)`` per unit of offset, ``t1, t2`` the turns
    at its ends. When it reaches zero the two neighbours meet and their corner turns by
    ``t1 + t2`` (the corners merge: a type-2 correspondence). Events are taken in order, each
    changing its neighbours' rates, as in a straight skeleton. Edges take part whose
    neighbours are straight, or arcs they join smoothly: the offsets of tangent curves stay
    tangent, so that end moves square to the edge (rate 0; a reflex corner past the mitre
    limit is a round join, rate 0 too). A merge that would turn by half a turn or more (the
    loop vanishing) is left to the invalid loops; a loop down to three straight edges with
    one of them going vanishes. Removing them here keeps the
    pair-wise offset free of the swallowtails of many tiny edges, and of the reversed ones: a
    short line next to an arc, left in, is trimmed back past its start to the mitre point of
    its other neighbour; nearly tangent to the arc, the two form a thin loop of the valid
    orientation, outside the region, that no intersection cuts off (the region then grows
    out of the domain, step after step).

    Returns
    -------
    gone : (m,) bool
    """
    m = len(loop)
    gone = np.zeros(m, bool)
    if m <= 3:
        return gone
    events = _EdgeEvents.of(loop)
    for k in range(m):
        events.schedule(k)
    alive = m
    while events.heap:
        t, k, ver = heapq.heappop(events.heap)
        if ver != events.version[k] or gone[k]:
            continue
        if t >= distance:
            break
        if alive <= 3:
            if not all(events.line[j] for j in range(m) if not gone[j]):
                continue
            # A triangle of lines shrinks to its incentre: all its edges go at once.
            gone[:] = True
            break
        if events.merge(k, t):
            gone[k] = True
            alive -= 1
    return gone


@dataclass(eq=False)
class _EdgeEvents:
    """The edge events of :func:`collapsed_edges` as a straight skeleton takes them: per
    edge, whether it is a line, the turn at its start, its length at ``t_ref`` and its rate
    of shrinking, its neighbours, and a version that outdates its queued event."""

    line: list[bool]
    turn: list[float]
    length: list[float]
    prev: list[int]
    nxt: list[int]
    t_ref: list[float]
    rate: list[float]
    version: list[int]
    heap: list[tuple[float, int, int]]

    @classmethod
    def of(cls, loop: OffsetLoop) -> _EdgeEvents:
        m = len(loop)
        direction = loop._line_direction
        length = np.where(loop.is_arc, 0.0, np.einsum("ij,ij->i", loop.end - loop.start, direction))
        return cls(
            (~loop.is_arc).tolist(),
            (math.pi - loop.corner_angle).tolist(),
            length.tolist(),
            [(k - 1) % m for k in range(m)],
            [(k + 1) % m for k in range(m)],
            [0.0] * m,
            [0.0] * m,
            [0] * m,
            [],
        )

    @staticmethod
    def _shrink(t: float) -> float:
        # A round join (past the mitre limit) keeps both lines' lengths.
        return 0.0 if t < -_ROUND_TURN else math.tan(t / 2.0)

    def _moves(self, j: int, other: int) -> bool:
        # The end at join j is known: a corner between lines, or a smooth join to an arc (the
        # offsets of tangent curves stay tangent: the end moves square to the line).
        return self.line[other] or abs(self.turn[j]) < SMOOTH_ANGLE

    def schedule(self, k: int) -> None:
        """Queue the time at which edge ``k`` shrinks to nothing, if it does."""
        self.version[k] += 1
        nxt = self.nxt[k]
        r = self._shrink(self.turn[k]) + self._shrink(self.turn[nxt])
        self.rate[k] = r
        if self.line[k] and self._moves(k, self.prev[k]) and self._moves(nxt, nxt) and r > 0:
            t = self.t_ref[k] + max(self.length[k], 0.0) / r
            heapq.heappush(self.heap, (t, k, self.version[k]))

    def merge(self, k: int, t: float) -> bool:
        """Edge ``k`` gone at ``t``: its neighbours meet (False if they would turn by half a
        turn or more: that is left to the invalid loops)."""
        a, c = self.prev[k], self.nxt[k]
        merged = self.turn[k] + self.turn[c]
        if abs(merged) >= math.pi - 1e-6:
            return False
        for e in (a, c):
            self.length[e] -= (t - self.t_ref[e]) * self.rate[e]
            self.t_ref[e] = t
        self.nxt[a], self.prev[c] = c, a
        self.turn[c] = merged
        self.schedule(a)
        self.schedule(c)
        return True


def _line_row(p, q, tangent, source):
    return (LINE, p, q, (np.nan, np.nan), 0.0, 0.0, 0.0, tangent, source)


def raw_offset(loop: OffsetLoop, distance: float, merge: float) -> RawLoop:
    """Offset every curve of ``loop`` by ``distance`` to the left and join neighbours (§6).

    See :class:`RawLoop` for the joins.

    Parameters
    ----------
    loop : OffsetLoop
    distance : float
        Offset distance ``d > 0``.
    merge : float
        Length under which two points are one and an offset arc has vanished.
    """
    is_arc = loop.is_arc
    rho_all = np.where(is_arc, loop.radius - distance * np.sign(loop.sweep), 0.0)
    keep = (~is_arc | (np.abs(rho_all) > merge)) & ~collapsed_edges(loop, distance)
    # A straight row trimmed past its ends by joins at both ends (one concave, so that
    # collapsed_edges, which follows lines between lines, did not see it go) comes out
    # reversed. Between a line and an arc it need not cross its neighbours, and then no
    # invalid loop cuts it off: kept, it is a row offset to the wrong side ever after, and the
    # region grows out of the domain step after step (arc-star+holes 68). It has shrunk to
    # nothing within the step: dropped, its neighbours are joined as at any vanished row.
    for _ in range(len(loop)):
        raw, reversed_rows = _raw_offset(loop, distance, merge, keep, rho_all)
        if reversed_rows.size == 0:
            return raw
        keep[reversed_rows] = False
    return raw


def _raw_offset(loop: OffsetLoop, distance: float, merge: float, keep, rho_all):
    """``(raw, reversed)``: :func:`raw_offset` of the rows ``keep`` of ``loop``, and the
    (source) straight rows among them that come out reversed between two trimming joins.

    The steps of the pair-wise offset (§6, :class:`RawLoop`): the rows moved and their joins
    classified (:func:`_offset_rows`), the mitred joins of lines, the round joins
    (:func:`_round_joins`) and those involving an arc (:func:`_arc_joins`), the arcs trimmed
    to their joins (:func:`_trim_arcs`) and the rows assembled (:func:`_raw_loop`).
    """
    idx = np.flatnonzero(keep)
    if idx.size == 0:
        return _empty_raw(loop.hole), idx
    r = _offset_rows(loop, distance, merge, keep=keep, rho_all=rho_all)
    start_pt, end_pt = r.joins.copy(), np.roll(r.joins, -1, axis=0)
    inserts: dict[int, tuple[list[tuple], int]] = {}
    _round_joins(r, start_pt, end_pt, inserts, distance=distance)
    _arc_joins(r, start_pt, end_pt, inserts, distance=distance, merge=merge)
    alpha0, sweep = _trim_arcs(r, start_pt, end_pt)
    k_arc = r.kind == ARC
    advance = np.einsum("ij,ij->i", end_pt - start_pt, r.t0)
    line_ok = advance > 0
    arc_ok = (r.rho > 0) & (sweep * r.sweep0 > 0)
    proper = bool(not inserts and np.all(np.where(k_arc, arc_ok, line_ok)))
    # Reversed straight rows whose two joins trim them (no row inserted at either end, no
    # round join), once the loop keeps three rows without them.
    count = idx.size
    trimmed = np.ones(count, bool)
    trimmed[list(inserts)] = False
    trimmed &= np.roll(trimmed, -1)
    reversed_rows = idx[~k_arc & (advance < -merge) & trimmed]
    if count - reversed_rows.size < 3:
        reversed_rows = idx[:0]
    row_arrays = (r.kind, start_pt, end_pt, r.center, r.rho, alpha0, sweep)
    raw = _raw_loop(loop, r, row_arrays, inserts, proper=proper)
    return raw, reversed_rows


@dataclass(frozen=True, eq=False)
class _OffsetRows:
    """The kept rows of a loop moved by ``d``, and the join at the start of each (§6).

    Attributes
    ----------
    idx : (n,) int
        The kept source rows.
    kind, t0, t1, center, rho, sweep0, alpha_old
        The source rows' (``rho`` the offset radius, ``t0``/``t1`` the end tangents).
    ps, pe : (n, 2) float
        The ends of each row moved by ``d``.
    prev : (n,) int
        The previous kept row.
    ta, tb : (n, 2) float
        Tangents arriving at and leaving each join.
    cross, dot, turns : (n,) float
        Of ``ta`` and ``tb``; ``turns`` is the corner's turn.
    corner : (n, 2) float
        The source corner of each join.
    adjacent, meet, rounded, lines : (n,) bool
        The rows either side were neighbours; the offsets' ends meet already; a round join;
        a mitre of two lines.
    joins : (n, 2) float
        The join points known so far (the mitres of lines, the mid-points otherwise).
    full_length : (n,) float
        Length of each offset row before trimming.
    """

    idx: np.ndarray
    kind: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    ps: np.ndarray
    pe: np.ndarray
    center: np.ndarray
    rho: np.ndarray
    sweep0: np.ndarray
    alpha_old: np.ndarray
    prev: np.ndarray
    ta: np.ndarray
    tb: np.ndarray
    cross: np.ndarray
    dot: np.ndarray
    turns: np.ndarray
    corner: np.ndarray
    adjacent: np.ndarray
    meet: np.ndarray
    rounded: np.ndarray
    lines: np.ndarray
    joins: np.ndarray
    full_length: np.ndarray


def _offset_rows(loop: OffsetLoop, distance: float, merge: float, *, keep, rho_all):
    """The kept rows moved by ``distance`` and their joins classified (:class:`_OffsetRows`)."""
    m = len(loop)
    idx = np.flatnonzero(keep)
    count = idx.size
    kind = loop.kind[idx]
    t0, t1 = loop.start_tangent[idx], loop.end_tangent[idx]
    ps = loop.start[idx] + distance * rot90(t0)
    pe = loop.end[idx] + distance * rot90(t1)
    rho = rho_all[idx]
    sweep0 = loop.sweep[idx]
    prev = np.roll(np.arange(count), 1)
    ta, tb = t1[prev], t0
    cross = cross2(ta, tb)
    dot = np.einsum("ij,ij->i", ta, tb)
    adjacent = (idx[prev] + 1) % m == idx
    joins = 0.5 * (pe[prev] + ps)
    meet = np.hypot(*(pe[prev] - ps).T) <= merge
    # Reflex corners past the mitre limit, between rows that were neighbours: round joins.
    # Convex ones past it are joined as those involving an arc are (below): their offsets
    # would meet farther than the limit away, in a spike across the region.
    turns = np.arctan2(cross, dot)
    rounded = ~meet & adjacent & (turns < -_ROUND_TURN)
    lines = (
        ~meet
        & ~rounded
        & (turns <= _ROUND_TURN)
        & (np.abs(cross) > _PARALLEL)
        & (kind[prev] == LINE)
        & (kind == LINE)
    )
    if lines.any():
        s = cross2(ps[lines] - pe[prev][lines], tb[lines]) / cross[lines]
        joins[lines] = pe[prev][lines] + s[:, None] * ta[lines]
    # Length of each offset row before trimming, and how far along it a point is from an end:
    # a join may trim a row (by up to its length) or extend it, not turn it round.
    full_length = np.where(kind == ARC, np.abs(rho * sweep0), np.hypot(*(pe - ps).T))
    return _OffsetRows(
        idx,
        kind,
        t0,
        t1,
        ps,
        pe,
        loop.center[idx],
        rho,
        sweep0,
        loop.start_angle[idx],
        prev,
        ta,
        tb,
        cross,
        dot,
        turns,
        0.5 * (loop.end[idx[prev]] + loop.start[idx]),
        adjacent,
        meet,
        rounded,
        lines,
        joins,
        full_length,
    )


def _along(r: _OffsetRows, row: int, point: np.ndarray, at_end: bool) -> float:
    """Signed distance from ``point`` inward to the row's end (or start), along the row."""
    if r.kind[row] == LINE:
        t = r.t1[row] if at_end else r.t0[row]
        v = (r.pe[row] - point) if at_end else (point - r.ps[row])
        return float(v @ t)
    c = r.center[row]
    u_end = (r.pe[row] if at_end else r.ps[row]) - c
    u_pt = point - c
    turn_ = math.atan2(float(cross2(u_pt, u_end)), float(u_pt @ u_end))
    return float(np.sign(r.sweep0[row]) * (turn_ if at_end else -turn_) * abs(r.rho[row]))


def _round_joins(r: _OffsetRows, start_pt, end_pt, inserts, *, distance: float) -> None:
    """Insert the round joins of reflex corners (``start_pt``, ``end_pt``, ``inserts`` are
    filled in place)."""
    for k in np.flatnonzero(r.rounded).tolist():
        # The exact offset of a reflex vertex: an arc of radius d about it, turning clockwise
        # by the corner's turn (the domain on its left), tangent to both offsets.
        a = r.prev[k]
        turn = math.atan2(r.cross[k], r.dot[k])
        start_pt[k], end_pt[a] = r.ps[k], r.pe[a]
        v = r.pe[a] - r.corner[k]
        row = (ARC, r.pe[a], r.ps[k], r.corner[k], distance, math.atan2(v[1], v[0]), turn)
        inserts[k] = ([(*row, (0.0, 0.0), r.idx[k])], 0)


def _arc_joins(r: _OffsetRows, start_pt, end_pt, inserts, *, distance: float, merge: float):
    """Join the rows at the corners that are neither met, mitred lines nor round (in place):
    at the supports' crossing near the mitre point, or by inserted rows (:class:`RawLoop`)."""
    kind, rho, center, pe, ps = r.kind, r.rho, r.center, r.pe, r.ps
    for k in np.flatnonzero(~r.meet & ~r.lines & ~r.rounded).tolist():
        a = int(r.prev[k])
        turn = math.atan2(r.cross[k], r.dot[k])
        start_pt[k], end_pt[a] = ps[k], pe[a]
        mitre = intersect_supports(LINE, (pe[a], r.ta[k]), LINE, (ps[k], r.tb[k]))
        if len(mitre):
            mp = mitre[0]
            sa = (pe[a], r.ta[k]) if kind[a] == LINE else (center[a], abs(rho[a]))
            sb = (ps[k], r.tb[k]) if kind[k] == LINE else (center[k], abs(rho[k]))
            candidates = intersect_supports(kind[a], sa, kind[k], sb)
            reach = float(np.hypot(*(mp - pe[a])) + np.hypot(*(mp - ps[k])))
            if len(candidates) and reach <= _MITRE_REACH * distance:
                gaps = np.hypot(*(candidates - mp).T)
                j = int(np.argmin(gaps))
                point = candidates[j]
                ta_ = _along(r, a, point, True)
                tb_ = _along(r, k, point, False)
                if (
                    gaps[j] <= 0.25 * reach + merge
                    and -reach <= ta_ <= r.full_length[a] + merge
                    and -reach <= tb_ <= r.full_length[k] + merge
                ):
                    start_pt[k], end_pt[a] = point, point
                    continue
        if turn > 0 and r.adjacent[k]:
            # Convex, and the supports do not meet near the mitre point (a small arc): a
            # reversed round join; the crossing of the two offsets trims them.
            c = r.corner[k]
            v = pe[a] - c
            row = (ARC, pe[a], ps[k], c, distance, math.atan2(v[1], v[0]), turn, (0.0, 0.0))
            inserts[k] = ([(*row, r.idx[k])], 0)
            continue
        if turn < 0 and len(mitre) and reach <= _MITRE_REACH * distance:
            # Concave, supports meeting far away: extend both along their tangents.
            rows = [
                _line_row(pe[a], mp, r.ta[k], r.idx[a]),
                _line_row(mp, ps[k], r.tb[k], r.idx[k]),
            ]
            inserts[k] = (rows, 1)
            continue
        chord = ps[k] - pe[a]
        inserts[k] = ([_line_row(pe[a], ps[k], chord / np.hypot(*chord), r.idx[k])], 0)


def _trim_arcs(r: _OffsetRows, start_pt, end_pt) -> tuple[np.ndarray, np.ndarray]:
    """``(alpha0, sweep)`` of every row, the arcs' trimmed to their joins."""
    alpha_old, sweep0 = r.alpha_old, r.sweep0
    alpha0 = alpha_old.copy()
    sweep = sweep0.copy()
    k_arc = r.kind == ARC
    if k_arc.any():
        rad = r.rho[k_arc][:, None]
        vs = (start_pt[k_arc] - r.center[k_arc]) / rad
        ve = (end_pt[k_arc] - r.center[k_arc]) / rad
        ds = wrap_angle(np.arctan2(vs[:, 1], vs[:, 0]) - alpha_old[k_arc])
        de = wrap_angle(np.arctan2(ve[:, 1], ve[:, 0]) - (alpha_old[k_arc] + sweep0[k_arc]))
        alpha0[k_arc] = alpha_old[k_arc] + ds
        sweep[k_arc] = sweep0[k_arc] + de - ds
    return alpha0, sweep


def _raw_loop(loop: OffsetLoop, r: _OffsetRows, row_arrays, inserts, *, proper: bool) -> RawLoop:
    """The :class:`RawLoop` of the trimmed rows ``row_arrays`` (kind, start, end, center, rho,
    alpha0, sweep) with the ``inserts`` rows before the rows they join."""
    idx = r.idx
    chains = _chains(idx, len(loop))
    k_arc = r.kind == ARC
    tangent = np.where(k_arc[:, None], 0.0, r.t0)
    # Rounded rows stay rounded (an offset of a round join is the round join of the offset).
    carried = loop.is_rounded[idx]
    if not inserts:
        ptr = np.concatenate([[0], np.cumsum([c.size for c in chains])])
        kind, start, end, center, rho, alpha0, sweep = row_arrays
        return RawLoop(
            kind.astype(np.int8),
            start,
            end,
            center,
            rho,
            alpha0,
            sweep,
            tangent,
            idx,
            ptr,
            np.concatenate(chains),
            proper,
            loop.hole,
            carried if carried.any() else None,
        )
    rows, row_chains, round_rows = [], [], []
    empty = np.empty(0, np.int64)
    for k in range(idx.size):
        own = chains[k]
        if k in inserts:
            extra, at = inserts[k]
            for j, row in enumerate(extra):
                rows.append(row)
                row_chains.append(own if j == at else empty)
                round_rows.append(bool(r.rounded[k]))
            own = empty
        rows.append((*(column[k] for column in row_arrays), tangent[k], idx[k]))
        row_chains.append(own)
        round_rows.append(bool(carried[k]))
    cols = list(zip(*rows, strict=True))
    ptr = np.concatenate([[0], np.cumsum([c.size for c in row_chains])])
    return RawLoop(
        np.array(cols[0], np.int8),
        np.array(cols[1], float),
        np.array(cols[2], float),
        np.array(cols[3], float),
        np.array(cols[4], float),
        np.array(cols[5], float),
        np.array(cols[6], float),
        np.array(cols[7], float).reshape(-1, 2),
        np.array(cols[8], np.int64),
        ptr,
        np.concatenate(row_chains),
        False,
        loop.hole,
        np.array(round_rows, bool) if any(round_rows) else None,
    )
