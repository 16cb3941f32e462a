"""Loops, corners and domains; the corner classification (eq. 3) and eq. (1).

The domain's own corners are classified with ``n = max(1, eq. 3)``: a corner under 45 deg,
which eq. (3) gives 0 elements, is meshed as the corner of one element, because a boundary
node of a conforming quad mesh lies in at least one quad. Eq. (1) then uses that n (a thin
triangle has N_R = -1). :func:`elements_at_angle` stays the raw eq. (3), 0 under 45 deg, as the
offset method needs for its intermediate loops (§6). See docs/corner-classification.md.

A :class:`Domain` is one outer loop and any number of holes. Loops are closed chains of
:mod:`~quadblock.geometry.curves`; orientation is normalised when a domain is built
(:mod:`quadblock.geometry.build`): the outer loop runs counter-clockwise and holes clockwise,
so the domain is always on the left of its boundary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from quadblock.geometry.curves import Curve, LineSegment
from quadblock.tolerance import CRITICAL_ANGLE, Tolerance


def elements_at_angle(theta, *, snap: float = CRITICAL_ANGLE):
    """Eq. (3): the number of elements wanted at a corner of interior angle ``theta`` (radians).

    ``n = round(2 theta / pi)``: 0 on (0, 45°), 1 on (45°, 135°), 2 on (135°, 225°), 3 on
    (225°, 315°), 4 on (315°, 360°]. At the critical angles (2M + 1) 45° the classification is
    undefined; half-way values round up here, and so does every angle within ``snap`` radians
    of one (:data:`~quadblock.tolerance.CRITICAL_ANGLE`): float noise must not split corners
    that are copies of each other (135° - 3e-14 is 135°).

    This is the raw eq. (3), 0 under 45°, as the offset method counts the corners of its
    intermediate loops. The domain's own corners (:attr:`Domain.corners`) take
    ``max(1, elements_at_angle(theta))``: a boundary node of a conforming quad mesh lies in at
    least one quad, so a sharp tip is the corner of one element.

    Examples
    --------
    >>> elements_at_angle(math.pi / 2), elements_at_angle(3 * math.pi / 2)
    (1, 3)
    >>> elements_at_angle(math.radians(135) - 1e-12), elements_at_angle(math.radians(134.9))
    (2, 1)
    """
    x = 2.0 * np.asarray(theta, dtype=float) / math.pi + 0.5
    # Measured in the units of x (quarter turns), the snap is 2 snap / pi.
    n = np.clip(np.floor(x + 2.0 * snap / math.pi), 0, 4)
    return int(n) if n.ndim == 0 else n.astype(int)


def net_singularities(element_counts: Sequence[int], chi: int) -> int:
    """Eq. (1): ``N_R = sum_i (2 - n_i) - 4 chi``, the net number of singularities.

    A positive singularity (valence 5) counts +1, a negative one (valence 3) -1.

    Examples
    --------
    >>> net_singularities([1, 1, 1], chi=1)  # equilateral triangle
    -1
    """
    return int(sum(2 - int(n) for n in element_counts) - 4 * chi)


def signed_area(points) -> float:
    """Shoelace area of a closed polyline ``points`` ((m, 2) float); positive when CCW.

    Taken about the first point: far from the origin ``x y`` products lose the digits of the
    area (a 4 x 2 plate at (1e9, 1e9) came out with zero area).

    Examples
    --------
    >>> signed_area([[1e9, 1e9], [1e9 + 4, 1e9], [1e9 + 4, 1e9 + 2], [1e9, 1e9 + 2]])
    8.0
    """
    p = np.asarray(points, dtype=float)
    p = p - p[0] if len(p) else p
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@dataclass(frozen=True, eq=False)
class Loop:
    """A closed chain of curves, each with an optional patch name.

    Parameters
    ----------
    curves : tuple of Curve
        Consecutive curves; ``curves[i].end`` is ``curves[i + 1].start``, cyclically.
    names : tuple of (str or None)
        One patch name per curve (DXF layer, SVG id, JSON name); ``None`` when unnamed.
    label : str
        How messages name the loop (``"loop 2"``, ``"path 'hole-a'"``).
    """

    curves: tuple[Curve, ...]
    names: tuple[str | None, ...] = ()
    label: str = "loop"

    def __post_init__(self):
        object.__setattr__(self, "curves", tuple(self.curves))
        names = tuple(self.names) if self.names else (None,) * len(self.curves)
        if len(names) != len(self.curves):
            raise ValueError("a loop needs one name (or None) per curve")
        object.__setattr__(self, "names", names)

    def __len__(self) -> int:
        return len(self.curves)

    def sample(self, max_deviation: float) -> np.ndarray:
        """The loop as a closed polyline, first point not repeated: ``(m, 2)`` float."""
        if all(isinstance(c, LineSegment) for c in self.curves):
            # A polygon is its vertices (what sampling each line gives, without its overhead).
            return np.array([c.p0 for c in self.curves if isinstance(c, LineSegment)])
        pieces = [c.sample(max_deviation)[:-1] for c in self.curves]
        return np.concatenate(pieces, axis=0)

    def reversed(self) -> Loop:
        """The same loop traversed the other way."""
        return Loop(
            tuple(c.reversed() for c in reversed(self.curves)),
            tuple(reversed(self.names)),
            self.label,
        )

    def relabelled(self, label: str) -> Loop:
        return Loop(self.curves, self.names, label)

    @property
    def length(self) -> float:
        return float(sum(c.length for c in self.curves))

    @property
    def signed_area(self) -> float:
        """Area enclosed, positive when counter-clockwise, from the true curves."""
        origin = self.curves[0].start
        # A straight side's integral is its chord's cross product, exactly: one array pass
        # over the lines instead of a quadrature per side (10,000 sides: 3.6 s).
        lines = [c for c in self.curves if isinstance(c, LineSegment)]
        other = sum(c.area_about(origin) for c in self.curves if not isinstance(c, LineSegment))
        if not lines:
            return float(other)
        a = np.array([c.p0 for c in lines]) - origin
        b = np.array([c.p1 for c in lines]) - origin
        return float(other + 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum())

    def translated(self, shift) -> Loop:
        """The loop moved by ``shift`` ((2,) float)."""
        return Loop(tuple(c.translated(shift) for c in self.curves), self.names, self.label)

    def scaled(self, factor: float, center=(0.0, 0.0)) -> Loop:
        """The loop scaled by ``factor > 0`` about ``center``."""
        curves = tuple(c.scaled(factor, center) for c in self.curves)
        return Loop(curves, self.names, self.label)


@dataclass(frozen=True)
class Corner:
    """A join of two curves that is not tangent-continuous (eq. 3).

    ``loop`` is 0 for the outer loop and ``k`` for hole ``k``; the corner is at the start of
    curve ``curve`` of that loop (the end of curve ``curve - 1``). ``angle`` is the interior
    angle in radians, measured inside the domain, and ``n`` the elements it gets:
    ``max(1, elements_at_angle(angle))``. A corner under 45° (:attr:`sharp`), which eq. (3)
    gives 0 elements, gets 1, because no boundary node of a conforming quad mesh lies in 0
    quads; eq. (1) uses this n.
    """

    loop: int
    curve: int
    point: tuple[float, float]
    angle: float
    n: int

    @property
    def angle_deg(self) -> float:
        return math.degrees(self.angle)

    @property
    def sharp(self) -> bool:
        """True under 45°, where the raw eq. (3) gives 0 elements and ``n`` is raised to 1."""
        return elements_at_angle(self.angle) == 0

    @property
    def is_concave(self) -> bool:
        """True when the interior angle exceeds 180° (n >= 3 or a reflex 2-element corner)."""
        return self.angle > math.pi


def interior_angle(incoming: np.ndarray, outgoing: np.ndarray) -> float:
    """Interior angle between unit tangents at a join, the domain lying to the left.

    ``theta = pi - turn`` with ``turn`` the signed turning angle (left turns positive), so a
    convex corner of a CCW outer loop is below pi and a concave one above.
    """
    turn = math.atan2(
        incoming[0] * outgoing[1] - incoming[1] * outgoing[0], float(np.dot(incoming, outgoing))
    )
    return math.pi - turn


def interior_angles(incoming: np.ndarray, outgoing: np.ndarray) -> np.ndarray:
    """:func:`interior_angle` of each row of ``incoming`` and ``outgoing`` ((m, 2) float),
    to the bit: the same products, and ``math.atan2``; the dot products by ``np.matmul`` of
    rows and columns, which rounds as ``np.dot`` does (``a0 b0 + a1 b1`` in two ufuncs does
    not: a quarter of 200,000 random pairs differ in the last bit)."""
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    dot = np.matmul(incoming[:, None, :], outgoing[:, :, None])[:, 0, 0]
    turn = [math.atan2(y, x) for y, x in zip(cross.tolist(), dot.tolist(), strict=True)]
    return math.pi - np.array(turn, dtype=float)


def _tangents(curves: Sequence[Curve]) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangents leaving the start and arriving at the end of each curve: ``(m, 2)`` each.

    A line's, for all lines at once, as :attr:`LineSegment.start_tangent` computes it.
    """
    starts = np.empty((len(curves), 2))
    ends = np.empty((len(curves), 2))
    lines = [(i, c) for i, c in enumerate(curves) if isinstance(c, LineSegment)]
    if lines:
        index = [i for i, _ in lines]
        d = np.array([c.p1 for _, c in lines]) - np.array([c.p0 for _, c in lines])
        length = np.hypot(d[:, 0], d[:, 1])
        d = np.where(length[:, None] > 0, d / np.where(length > 0, length, 1.0)[:, None], d)
        starts[index] = ends[index] = d
    for i, curve in enumerate(curves):
        if not isinstance(curve, LineSegment):
            starts[i], ends[i] = curve.start_tangent, curve.end_tangent
    return starts, ends


@dataclass(frozen=True, eq=False)
class Joins:
    """Every join of two consecutive curves of a domain's loops: ``(m,)`` arrays, one entry
    per curve, at the curve's start (as :class:`Corner` says where a corner is).

    Attributes
    ----------
    loop, curve : (m,) int
    angle : (m,) float
        Interior angle, radians.
    n : (m,) int
        ``max(1, eq. 3)``.
    corner : (m,) bool
        The join is a corner: not tangent-continuous.
    """

    loop: np.ndarray
    curve: np.ndarray
    angle: np.ndarray
    n: np.ndarray
    corner: np.ndarray


@dataclass(frozen=True, eq=False)
class Domain:
    """A planar region: an outer loop (CCW) and holes (CW). Build it with ``build_domain``.

    Attributes
    ----------
    chi : int
        Euler characteristic, ``1 - len(holes)``.
    corners : tuple of Corner
        Every non-smooth join, outer loop first, with ``n = max(1, eq. 3)``.
    joins : Joins
        Every join, corner or not, as arrays (what a check of 100,000 joins reads).
    n_r : int
        Net number of singularities, eq. (1), over those n.
    """

    outer: Loop
    holes: tuple[Loop, ...] = ()
    name: str = ""
    _tolerance: Tolerance | None = field(default=None, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "holes", tuple(self.holes))

    @property
    def loops(self) -> tuple[Loop, ...]:
        return (self.outer, *self.holes)

    @cached_property
    def tolerance(self) -> Tolerance:
        if self._tolerance is not None:
            return self._tolerance
        pts = np.concatenate([c.sample(np.inf) for c in self.outer.curves])
        coarse = Tolerance.for_points(pts)
        return Tolerance.for_points(self.outer.sample(coarse.sample))

    @property
    def chi(self) -> int:
        """Euler characteristic of the region: ``1 - holes``."""
        return 1 - len(self.holes)

    @cached_property
    def joins(self) -> Joins:
        """Every join of two consecutive curves, as arrays (the corners are some of them)."""
        loops = self.loops
        curves = [c for loop in loops for c in loop.curves]
        sizes = np.array([len(loop.curves) for loop in loops])
        first = np.cumsum(sizes) - sizes
        loop_of = np.repeat(np.arange(len(loops)), sizes)
        position = np.arange(len(curves)) - first[loop_of]
        # Curve i's join is with the curve before it in its loop, cyclically.
        previous = first[loop_of] + (position - 1) % sizes[loop_of]
        # Tangents and eq. (3) for all joins at once: a drawing of 25,000 loops has 100,000
        # joins, and per-join cached tangents and numpy calls took seconds.
        starts, ends = _tangents(curves)
        theta = interior_angles(ends[previous], starts)
        # max(1, eq. 3): a sharp tip is the corner of one element (see Corner).
        n = np.maximum(1, elements_at_angle(theta, snap=self.tolerance.critical_angle))
        corner = np.abs(theta - math.pi) > self.tolerance.smooth_angle
        return Joins(loop_of, position, theta, np.asarray(n, dtype=int), corner)

    @cached_property
    def corners(self) -> tuple[Corner, ...]:
        return tuple(self.corner_at(int(i)) for i in np.flatnonzero(self.joins.corner))

    def corner_at(self, join: int) -> Corner:
        """The :class:`Corner` of join ``join`` (an index into :attr:`joins`)."""
        joins = self.joins
        loop, curve = int(joins.loop[join]), int(joins.curve[join])
        p = self.loops[loop].curves[curve].start
        return Corner(
            loop, curve, (float(p[0]), float(p[1])), float(joins.angle[join]), int(joins.n[join])
        )

    @property
    def n_r(self) -> int:
        """Eq. (1): net number of singularities."""
        return net_singularities([c.n for c in self.corners], self.chi)

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the sampled outer loop."""
        pts = self.outer.sample(self.tolerance.sample)
        (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
        return float(x0), float(y0), float(x1), float(y1)

    def polygon(self, max_deviation: float | None = None):
        """The domain as a shapely Polygon of sampled loops."""
        from shapely.geometry import Polygon

        dev = self.tolerance.sample if max_deviation is None else max_deviation
        return Polygon(self.outer.sample(dev), [h.sample(dev) for h in self.holes])

    @cached_property
    def area(self) -> float:
        """Exact area, by Green's theorem on the true curves (holes are clockwise)."""
        return float(sum(loop.signed_area for loop in self.loops))

    @property
    def center(self) -> np.ndarray:
        """The centre of :attr:`bounds`: ``(2,)`` float."""
        x0, y0, x1, y1 = self.bounds
        return np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1)])

    def translated(self, shift) -> Domain:
        """The same domain moved by ``shift`` ((2,) float): same curves' parameters, corners,
        tolerance; every point moved."""
        return Domain(
            self.outer.translated(shift),
            tuple(h.translated(shift) for h in self.holes),
            self.name,
            self.tolerance,
        )

    def scaled(self, factor: float, center=(0.0, 0.0)) -> Domain:
        """The same domain scaled by ``factor > 0`` about ``center``; its tolerance scales."""
        return Domain(
            self.outer.scaled(factor, center),
            tuple(h.scaled(factor, center) for h in self.holes),
            self.name,
            Tolerance(self.tolerance.diagonal * float(factor)),
        )

    def centred(self) -> Domain:
        """The domain moved so that the centre of its bounding box is the origin.

        The pipeline meshes a domain drawn far from the origin (site or map coordinates) in
        this frame (:mod:`quadblock.frame`): there, coordinates are as large as the domain, not
        as large as its distance from the origin, and no digit is lost to the offset.
        """
        return self.translated(-self.center)

    def curve_count(self) -> int:
        return sum(len(loop) for loop in self.loops)


def curve_groups(loops: np.ndarray, curves: np.ndarray):
    """The ``(loop, curve, indices)`` of each distinct pair in ``loops``, ``curves`` (``(k,)``
    int arrays), by one sort: a mask over all ``k`` per pair would be quadratic in the
    number of curves (a 10,000-segment outline)."""
    if not loops.size:
        return
    key = loops.astype(np.int64) * (int(curves.max()) + 1) + curves
    if key.size <= 64:
        # The few nodes of most layout edges: a dict is several times cheaper than a sort.
        groups: dict[int, list[int]] = {}
        for i, k in enumerate(key.tolist()):
            groups.setdefault(k, []).append(i)
        for members in groups.values():
            yield int(loops[members[0]]), int(curves[members[0]]), np.array(members)
        return
    order = np.argsort(key, kind="stable")
    cuts = np.flatnonzero(np.diff(key[order])) + 1
    for sel in np.split(order, cuts):
        yield int(loops[sel[0]]), int(curves[sel[0]]), sel
