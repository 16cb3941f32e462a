"""Boundary curves: line segments, circular and elliptical arcs, Béziers and B-splines.

Every curve is a small frozen dataclass parameterised by ``t`` in ``[0, 1]`` from its start to
its end. Each one evaluates points and derivatives by parameter, maps arc length to parameter
and back, gives unit tangents, samples itself as a polyline within a chord deviation, and
reverses. Curves keep their identity through the whole pipeline: an arc stays an arc, so that
mesh nodes can later be put back on it exactly.

Array convention: a single parameter gives a ``(2,)`` array, an array of ``m`` parameters a
``(m, 2)`` array.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np

# Gauss-Legendre rule used to integrate |C'(t)| on each interval of the length table.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)
_LENGTH_INTERVALS = 64
#: Parameter steps over which a general curve's curvature is estimated (:attr:`Curve.min_radius`).
_CURVATURE_SAMPLES = 512


def _angular_params(sweep: float, radius: float, max_deviation: float, closed: bool):
    """Uniform parameters for an arc of ``sweep`` radians whose tightest radius is ``radius``.

    The chord of an arc of angle ``a`` deviates from it by ``radius (1 - cos(a / 2))``.
    """
    ratio = min(max(1.0 - max_deviation / radius, -1.0), 1.0)
    max_step = max(2.0 * math.acos(ratio), 1e-3)
    count = max(math.ceil(abs(sweep) / max_step), 4 if closed else 1)
    return np.linspace(0.0, 1.0, count + 1)


def _as_point(p) -> np.ndarray:
    arr = np.asarray(p, dtype=float).reshape(2)
    arr.setflags(write=False)
    return arr


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


class Curve:
    """Interface shared by all boundary curves (see the module docstring)."""

    kind: ClassVar[str] = "curve"

    # -- to be provided by each curve ---------------------------------------------------------
    def point(self, t):
        """Point(s) at parameter(s) ``t`` in [0, 1]: ``(2,)`` or ``(m, 2)`` float."""
        raise NotImplementedError

    def derivative(self, t):
        """dC/dt at ``t``: ``(2,)`` or ``(m, 2)`` float."""
        raise NotImplementedError

    def reversed(self) -> Curve:
        """The same curve traversed from its end to its start."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        """The curve in the project's JSON schema (``docs/json-format.md``)."""
        raise NotImplementedError

    def _similar(self, scale: float, shift: np.ndarray) -> Curve:
        """The image of the curve under ``p -> scale * p + shift``, the same parameterisation."""
        raise NotImplementedError

    # -- similarity transforms: the parameter t of every point stays the same ----------------
    def translated(self, shift) -> Curve:
        """The curve moved by ``shift`` ((2,) float).

        Examples
        --------
        >>> LineSegment((0, 0), (1, 0)).translated((2, 3)).end.tolist()
        [3.0, 3.0]
        """
        return self._similar(1.0, _as_point(shift))

    def scaled(self, factor: float, center=(0.0, 0.0)) -> Curve:
        """The curve scaled by ``factor > 0`` about ``center``."""
        factor = float(factor)
        if not factor > 0:
            raise ValueError(f"a scale factor must be positive, not {factor}")
        c = _as_point(center)
        return self._similar(factor, c - factor * c)

    # -- shared -------------------------------------------------------------------------------
    @property
    def start(self) -> np.ndarray:
        return self.point(0.0)

    @property
    def end(self) -> np.ndarray:
        return self.point(1.0)

    @property
    def is_closed(self) -> bool:
        """True for a curve that is a whole loop by itself (a full circle or ellipse)."""
        return False

    @property
    def start_tangent(self) -> np.ndarray:
        """Unit tangent leaving the start (robust to a vanishing end derivative)."""
        return self._end_tangent(0.0, 1e-6)

    @property
    def end_tangent(self) -> np.ndarray:
        """Unit tangent arriving at the end (robust to a vanishing end derivative)."""
        return self._end_tangent(1.0, 1.0 - 1e-6)

    def _end_tangent(self, t_end: float, t_near: float) -> np.ndarray:
        d = np.asarray(self.derivative(t_end), dtype=float)
        norm = float(np.hypot(*d))
        if norm <= 1e-12 * max(self.length, 1e-300):
            # A Bézier with a repeated end control point: the direction is the limit.
            d = np.asarray(self.derivative(t_near), dtype=float)
            norm = float(np.hypot(*d))
        return d / norm if norm > 0 else d

    def tangent(self, t):
        """Unit tangent(s) at ``t``: ``(2,)`` or ``(m, 2)`` float."""
        d = np.asarray(self.derivative(t), dtype=float)
        norm = np.linalg.norm(d, axis=-1, keepdims=True)
        return d / np.where(norm > 0, norm, 1.0)

    @cached_property
    def _length_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Parameters and cumulative arc lengths on a fixed grid, by Gauss-Legendre."""
        edges = np.linspace(0.0, 1.0, _LENGTH_INTERVALS + 1)
        half = 0.5 * (edges[1:] - edges[:-1])
        mid = 0.5 * (edges[1:] + edges[:-1])
        ts = (mid[:, None] + half[:, None] * _GL_NODES[None, :]).ravel()
        speed = np.linalg.norm(self.derivative(ts), axis=1).reshape(-1, _GL_NODES.size)
        pieces = (speed * _GL_WEIGHTS[None, :]).sum(axis=1) * half
        return edges, np.concatenate([[0.0], np.cumsum(pieces)])

    @cached_property
    def area_integral(self) -> float:
        """Half the integral of (x dy - y dx) along the curve: its share of the loop area."""
        return self.area_about((0.0, 0.0))

    def area_about(self, origin) -> float:
        """Half the integral of ``(x - ox) dy - (y - oy) dx`` along the curve.

        Over a closed loop it is the enclosed area whatever ``origin`` is; taken about a point
        near the curves it does not lose the digits that ``x dy`` loses far from the origin (a
        part drawn at (1e9, 1e9)).
        """
        edges = np.linspace(0.0, 1.0, _LENGTH_INTERVALS + 1)
        half = 0.5 * (edges[1:] - edges[:-1])
        mid = 0.5 * (edges[1:] + edges[:-1])
        ts = (mid[:, None] + half[:, None] * _GL_NODES[None, :]).ravel()
        p, d = self.point(ts) - np.asarray(origin, dtype=float), self.derivative(ts)
        integrand = (p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0]).reshape(-1, _GL_NODES.size)
        return 0.5 * float(((integrand * _GL_WEIGHTS).sum(axis=1) * half).sum())

    @cached_property
    def length(self) -> float:
        """Arc length of the curve."""
        return float(self._length_table[1][-1])

    @cached_property
    def min_radius(self) -> float:
        """The smallest radius of curvature along the curve (``inf`` for a straight one).

        Lines, arcs and ellipses know theirs; other curves estimate it from the turning of
        the tangent between :data:`_CURVATURE_SAMPLES` parameters (a local estimate that
        cannot see a feature narrower than the spacing; the boundary check has a margin).
        """
        t = np.linspace(0.0, 1.0, _CURVATURE_SAMPLES + 1)
        d = np.asarray(self.derivative(t), dtype=float)
        angle = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        step = np.diff(self.length_at(t))
        turn = np.abs(np.diff(angle))
        ok = step > 1e-12 * max(self.length, 1e-300)
        curvature = turn[ok] / step[ok]
        peak = float(curvature.max()) if curvature.size else 0.0
        return 1.0 / peak if peak > 0 else math.inf

    def length_at(self, t):
        """Arc length from the start to parameter(s) ``t``."""
        edges, cumulative = self._length_table
        t = np.asarray(t, dtype=float)
        # Refine inside the table interval with a few GL points for accuracy.
        index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, edges.size - 2)
        a = edges[index]
        half = 0.5 * (t - a)
        mid = 0.5 * (t + a)
        nodes = mid[..., None] + half[..., None] * _GL_NODES
        speed = np.linalg.norm(self.derivative(nodes.ravel()), axis=-1).reshape(nodes.shape)
        result = cumulative[index] + (speed * _GL_WEIGHTS).sum(axis=-1) * half
        return float(result) if result.ndim == 0 else result

    def param_at_length(self, s):
        """Parameter(s) at arc length(s) ``s`` from the start (Newton on the length table)."""
        edges, cumulative = self._length_table
        s = np.clip(np.asarray(s, dtype=float), 0.0, cumulative[-1])
        t = np.interp(s, cumulative, edges)
        for _ in range(4):
            speed = np.linalg.norm(np.atleast_2d(self.derivative(np.atleast_1d(t))), axis=1)
            speed = speed.reshape(np.shape(t))
            step = (np.asarray(self.length_at(t)) - s) / np.where(speed > 0, speed, 1.0)
            t = np.clip(t - step, 0.0, 1.0)
        return float(t) if np.ndim(t) == 0 else t

    def point_at_length(self, s):
        """Point(s) at arc length(s) ``s`` from the start."""
        return self.point(self.param_at_length(s))

    def sample_params(self, max_deviation: float) -> np.ndarray:
        """Parameters of a polyline within ``max_deviation`` of the curve, ends included.

        Returns
        -------
        params : (m,) float
            Increasing, from 0 to 1, at least two values.
        """
        return np.array([0.0, 1.0])

    def sample(self, max_deviation: float) -> np.ndarray:
        """A polyline following the curve within ``max_deviation``: ``(m, 2)`` float."""
        return self.point(self.sample_params(max_deviation))


@dataclass(frozen=True, eq=False)
class LineSegment(Curve):
    """A straight segment from ``p0`` to ``p1``."""

    p0: np.ndarray
    p1: np.ndarray
    kind: ClassVar[str] = "line"

    def __post_init__(self):
        object.__setattr__(self, "p0", _as_point(self.p0))
        object.__setattr__(self, "p1", _as_point(self.p1))

    @classmethod
    def many(cls, starts, ends) -> list[LineSegment]:
        """The segments from each row of ``starts`` to the same row of ``ends`` ((m, 2) float).

        The same segments as ``LineSegment(s, e)`` row by row, their ends read-only rows of
        two arrays: one conversion for all instead of two per segment, five times cheaper
        for the 92,000 lines of a large DXF (bench/bench_readers.py).
        """
        p0, p1 = _frozen(starts).reshape(-1, 2), _frozen(ends).reshape(-1, 2)
        if len(p0) != len(p1):
            raise ValueError(f"{len(p0)} starts but {len(p1)} ends")
        segments = []
        new, assign = object.__new__, object.__setattr__
        for a, b in zip(p0, p1, strict=True):
            segment = new(cls)
            assign(segment, "p0", a)
            assign(segment, "p1", b)
            segments.append(segment)
        return segments

    def point(self, t):
        t = np.asarray(t, dtype=float)
        return self.p0 + t[..., None] * (self.p1 - self.p0)

    def derivative(self, t):
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(self.p1 - self.p0, (*t.shape, 2)).copy()

    @cached_property
    def length(self) -> float:
        return float(np.hypot(*(self.p1 - self.p0)))

    @cached_property
    def start_tangent(self) -> np.ndarray:
        # One direction along the whole segment: no derivative to evaluate (a domain of
        # 10,000 square holes classifies its 40,000 corners 5 times faster).
        d = self.p1 - self.p0
        return d / self.length if self.length > 0 else d

    @property
    def end_tangent(self) -> np.ndarray:
        return self.start_tangent

    @property
    def min_radius(self) -> float:
        return math.inf

    def length_at(self, t):
        return np.asarray(t, dtype=float) * self.length

    def param_at_length(self, s):
        s = np.asarray(s, dtype=float)
        return s / self.length if self.length > 0 else np.zeros_like(s)

    def reversed(self) -> LineSegment:
        return LineSegment(self.p1, self.p0)

    def _similar(self, scale: float, shift: np.ndarray) -> LineSegment:
        return LineSegment(scale * self.p0 + shift, scale * self.p1 + shift)

    def to_dict(self) -> dict:
        return {"type": "line", "points": [self.p0.tolist(), self.p1.tolist()]}


@dataclass(frozen=True, eq=False)
class CircularArc(Curve):
    """An arc of a circle; ``sweep`` is signed (positive counter-clockwise), radians.

    A full circle (``|sweep| = 2 pi``) is one curve.
    """

    center: np.ndarray
    radius: float
    start_angle: float
    sweep: float
    kind: ClassVar[str] = "arc"

    def __post_init__(self):
        object.__setattr__(self, "center", _as_point(self.center))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "start_angle", float(self.start_angle))
        object.__setattr__(self, "sweep", float(self.sweep))

    @property
    def is_closed(self) -> bool:
        return abs(abs(self.sweep) - 2 * math.pi) < 1e-12

    def angle(self, t):
        return self.start_angle + np.asarray(t, dtype=float) * self.sweep

    def point(self, t):
        a = self.angle(t)
        return self.center + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def derivative(self, t):
        a = self.angle(t)
        return self.radius * self.sweep * np.stack([-np.sin(a), np.cos(a)], axis=-1)

    @cached_property
    def length(self) -> float:
        return abs(self.sweep) * self.radius

    @property
    def min_radius(self) -> float:
        return self.radius

    def length_at(self, t):
        return np.asarray(t, dtype=float) * self.length

    def param_at_length(self, s):
        return np.asarray(s, dtype=float) / self.length

    def sample_params(self, max_deviation: float) -> np.ndarray:
        return _angular_params(self.sweep, self.radius, max_deviation, self.is_closed)

    def reversed(self) -> CircularArc:
        return CircularArc(self.center, self.radius, self.start_angle + self.sweep, -self.sweep)

    def _similar(self, scale: float, shift: np.ndarray) -> CircularArc:
        return CircularArc(
            scale * self.center + shift, scale * self.radius, self.start_angle, self.sweep
        )

    def to_dict(self) -> dict:
        if self.is_closed:
            return {
                "type": "circle",
                "center": self.center.tolist(),
                "radius": self.radius,
                "start_deg": math.degrees(self.start_angle),
                "ccw": self.sweep > 0,
            }
        return {
            "type": "arc",
            "center": self.center.tolist(),
            "radius": self.radius,
            "start_deg": math.degrees(self.start_angle),
            "sweep_deg": math.degrees(self.sweep),
        }


@dataclass(frozen=True, eq=False)
class EllipticalArc(Curve):
    """An arc of an ellipse: ``center + cos(u) major_axis + sin(u) minor_axis``.

    ``minor_axis = ratio * rot90(major_axis)`` (the DXF convention), ``u`` runs from
    ``start_param`` over the signed ``sweep`` (radians).
    """

    center: np.ndarray
    major_axis: np.ndarray
    ratio: float
    start_param: float
    sweep: float
    kind: ClassVar[str] = "elliptical_arc"

    def __post_init__(self):
        object.__setattr__(self, "center", _as_point(self.center))
        object.__setattr__(self, "major_axis", _as_point(self.major_axis))
        for name in ("ratio", "start_param", "sweep"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def minor_axis(self) -> np.ndarray:
        return self.ratio * np.array([-self.major_axis[1], self.major_axis[0]])

    @property
    def is_closed(self) -> bool:
        return abs(abs(self.sweep) - 2 * math.pi) < 1e-12

    def point(self, t):
        u = self.start_param + np.asarray(t, dtype=float) * self.sweep
        return (
            self.center
            + np.cos(u)[..., None] * self.major_axis
            + np.sin(u)[..., None] * self.minor_axis
        )

    def derivative(self, t):
        u = self.start_param + np.asarray(t, dtype=float) * self.sweep
        return self.sweep * (
            -np.sin(u)[..., None] * self.major_axis + np.cos(u)[..., None] * self.minor_axis
        )

    @property
    def min_radius(self) -> float:
        # At the ends of the major axis a: b^2 / a (and of the minor axis when ratio > 1).
        a = float(np.hypot(*self.major_axis))
        b = abs(self.ratio) * a
        return min(b * b / a, a * a / b)

    def sample_params(self, max_deviation: float) -> np.ndarray:
        # With a step du the chord deviates by speed^2 du^2 / (8 rho): at the major-axis ends
        # speed b and rho = b^2 / a give a du^2 / 8, the worst case: the circle of radius a.
        a = float(np.hypot(*self.major_axis))
        return _angular_params(self.sweep, a, max_deviation, self.is_closed)

    def reversed(self) -> EllipticalArc:
        # Reversing the sweep keeps the same axes: u runs backwards from the end parameter.
        return EllipticalArc(
            self.center, self.major_axis, self.ratio, self.start_param + self.sweep, -self.sweep
        )

    def _similar(self, scale: float, shift: np.ndarray) -> EllipticalArc:
        return EllipticalArc(
            scale * self.center + shift,
            scale * self.major_axis,
            self.ratio,
            self.start_param,
            self.sweep,
        )

    def to_dict(self) -> dict:
        return {
            "type": "elliptical_arc",
            "center": self.center.tolist(),
            "major_axis": self.major_axis.tolist(),
            "ratio": self.ratio,
            "start_deg": math.degrees(self.start_param),
            "sweep_deg": math.degrees(self.sweep),
        }


def _adaptive_params(curve: Curve, max_deviation: float, initial: int = 8) -> np.ndarray:
    """Bisect parameter intervals until each chord is within ``max_deviation`` of the curve.

    An interval is kept when its chord is within ``max_deviation`` of the curve at a quarter,
    half and three quarters of it (or it is shorter than 1e-9), else halved. All the intervals
    of one level are tested in one evaluation of the curve: a B-spline airfoil sampled at 1e-9
    took 169,000 calls of ``point`` one interval at a time (6.4 s of a 9 s boundary-layer run).
    """
    edges = np.linspace(0.0, 1.0, initial + 1)
    a, b = edges[:-1], edges[1:]
    kept = [edges[:1]]
    quarters = np.array([0.25, 0.5, 0.75])
    while a.size:
        pa, pb = curve.point(a), curve.point(b)
        probes = quarters * (b - a)[:, None] + a[:, None]
        rel = curve.point(probes.ravel()).reshape(-1, 3, 2) - pa[:, None, :]
        chord = pb - pa
        chord_len = np.hypot(chord[:, 0], chord[:, 1])
        cross = np.abs(chord[:, None, 0] * rel[..., 1] - chord[:, None, 1] * rel[..., 0])
        along = chord_len > 0
        dev = np.linalg.norm(rel, axis=2)  # from the point itself where the chord is 0
        dev[along] = cross[along] / chord_len[along, None]
        split = (dev.max(axis=1) > max_deviation) & ((b - a) > 1e-9)
        kept.append(b[~split])
        middle = 0.5 * (a[split] + b[split])
        a, b = np.concatenate([a[split], middle]), np.concatenate([middle, b[split]])
    return np.sort(np.concatenate(kept))


@dataclass(frozen=True, eq=False)
class BezierCurve(Curve):
    """A Bézier curve of any degree (3 control points: quadratic, 4: cubic)."""

    control_points: np.ndarray = field()
    kind: ClassVar[str] = "bezier"

    def __post_init__(self):
        pts = _frozen(self.control_points)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ValueError("a Bézier curve needs (k, 2) control points with k >= 2")
        object.__setattr__(self, "control_points", pts)

    @property
    def degree(self) -> int:
        return self.control_points.shape[0] - 1

    @staticmethod
    def _bernstein(degree: int, t: np.ndarray) -> np.ndarray:
        k = np.arange(degree + 1)
        binom = np.array([math.comb(degree, i) for i in k], dtype=float)
        t = t[..., None]
        return binom * t**k * (1.0 - t) ** (degree - k)

    def point(self, t):
        t = np.asarray(t, dtype=float)
        return self._bernstein(self.degree, t) @ self.control_points

    def derivative(self, t):
        t = np.asarray(t, dtype=float)
        diff = self.degree * np.diff(self.control_points, axis=0)
        return self._bernstein(self.degree - 1, t) @ diff

    def sample_params(self, max_deviation: float) -> np.ndarray:
        return _adaptive_params(self, max_deviation)

    def reversed(self) -> BezierCurve:
        return BezierCurve(self.control_points[::-1])

    def _similar(self, scale: float, shift: np.ndarray) -> BezierCurve:
        return BezierCurve(scale * self.control_points + shift)

    def to_dict(self) -> dict:
        return {"type": "bezier", "points": self.control_points.tolist()}

    def piece(self, t0: float, t1: float) -> BezierCurve:
        """The piece ``[t0, t1]`` (``0 <= t0 < t1 <= 1``) as a Bézier curve of the same degree.

        The curve is the B-spline of knots ``0`` and ``1`` of multiplicity ``degree + 1``;
        inserting ``t0`` and ``t1`` ``degree`` times each (as de Casteljau's algorithm does)
        leaves the piece's control points between them.

        Examples
        --------
        >>> BezierCurve([[0, 0], [1, 2], [2, 0]]).piece(0.0, 0.5).control_points.tolist()
        [[0.0, 0.0], [0.5, 1.0], [1.0, 1.0]]
        """
        p = self.degree
        knots = np.r_[np.zeros(p + 1), np.ones(p + 1)]
        _, control, _ = _clamped_piece(p, knots, self.control_points, None, t0, t1)
        return BezierCurve(control)


@dataclass(frozen=True, eq=False)
class BSplineCurve(Curve):
    """A (rational) B-spline: DXF SPLINE, STEP B_SPLINE_CURVE.

    Parameters
    ----------
    degree : int
    knots : (k + degree + 1,) float
        Non-decreasing knot vector; the curve runs over ``[knots[degree], knots[-degree-1]]``.
    control_points : (k, 2) float
    weights : (k,) float or None
        Rational weights; ``None`` for a polynomial spline.
    """

    degree: int
    knots: np.ndarray
    control_points: np.ndarray
    weights: np.ndarray | None = None
    kind: ClassVar[str] = "bspline"

    def __post_init__(self):
        pts = _frozen(self.control_points)
        knots = _frozen(self.knots)
        degree = int(self.degree)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError("B-spline control points must be (k, 2)")
        if knots.size != pts.shape[0] + degree + 1:
            raise ValueError(
                f"B-spline of degree {degree} with {pts.shape[0]} control points needs "
                f"{pts.shape[0] + degree + 1} knots, got {knots.size}"
            )
        object.__setattr__(self, "degree", degree)
        object.__setattr__(self, "control_points", pts)
        object.__setattr__(self, "knots", knots)
        if self.weights is not None:
            w = _frozen(self.weights)
            object.__setattr__(self, "weights", None if np.allclose(w, w[0]) else w)

    @cached_property
    def _spline(self):
        from scipy.interpolate import BSpline

        w = np.ones(len(self.control_points)) if self.weights is None else self.weights
        homogeneous = np.column_stack([self.control_points * w[:, None], w])
        return BSpline(self.knots, homogeneous, self.degree, extrapolate=False)

    @property
    def _domain(self) -> tuple[float, float]:
        return float(self.knots[self.degree]), float(self.knots[-self.degree - 1])

    def _u(self, t):
        a, b = self._domain
        return a + np.clip(np.asarray(t, dtype=float), 0.0, 1.0) * (b - a)

    def point(self, t):
        h = self._spline(self._u(t))
        return h[..., :2] / h[..., 2:3]

    def derivative(self, t):
        u = self._u(t)
        h = self._spline(u)
        dh = self._spline.derivative()(u)
        a, b = self._domain
        w = h[..., 2:3]
        return (dh[..., :2] * w - h[..., :2] * dh[..., 2:3]) / (w * w) * (b - a)

    def sample_params(self, max_deviation: float) -> np.ndarray:
        # Start from the knot spans so that every span is looked at.
        return _adaptive_params(self, max_deviation, initial=max(8, 2 * len(self.control_points)))

    def reversed(self) -> BSplineCurve:
        knots = (self.knots[0] + self.knots[-1]) - self.knots[::-1]
        w = None if self.weights is None else self.weights[::-1]
        return BSplineCurve(self.degree, knots, self.control_points[::-1], w)

    def _similar(self, scale: float, shift: np.ndarray) -> BSplineCurve:
        # A rational spline's weights do not change: it maps its control points.
        return BSplineCurve(
            self.degree, self.knots, scale * self.control_points + shift, self.weights
        )

    def to_dict(self) -> dict:
        d = {
            "type": "bspline",
            "degree": self.degree,
            "knots": self.knots.tolist(),
            "points": self.control_points.tolist(),
        }
        if self.weights is not None:
            d["weights"] = self.weights.tolist()
        return d

    def piece(self, t0: float, t1: float) -> BSplineCurve:
        """The piece ``[t0, t1]`` (``0 <= t0 < t1 <= 1``) as a clamped B-spline.

        Clamped: its first and last knots have multiplicity ``degree + 1``, so its first and
        last control points are its end points, as OpenCASCADE (Gmsh's ``addBSpline``)
        expects of an open curve. Its parameter runs over the piece's knot values.

        Examples
        --------
        >>> unclamped = BSplineCurve(1, [0, 0, 1, 2, 2], [[0, 0], [1, 1], [2, 0]])
        >>> half = unclamped.piece(0.25, 1.0)
        >>> half.knots.tolist(), half.control_points.tolist()
        ([0.5, 0.5, 1.0, 2.0, 2.0], [[0.5, 0.5], [1.0, 1.0], [2.0, 0.0]])
        """
        a, b = self._domain
        knots, control, weights = _clamped_piece(
            self.degree,
            self.knots,
            self.control_points,
            self.weights,
            a + t0 * (b - a),
            a + t1 * (b - a),
        )
        return BSplineCurve(self.degree, knots, control, weights)


def _clamped_piece(degree: int, knots, control_points, weights, lo: float, hi: float):
    """Knots, control points and weights of the piece ``[lo, hi]`` (knot values) of a
    (rational) B-spline, clamped: ``lo`` and ``hi`` inserted until each has multiplicity
    ``degree`` (:meth:`scipy.interpolate.BSpline.insert_knot`, on homogeneous coordinates)."""
    from scipy.interpolate import BSpline

    p = int(degree)
    knots = np.asarray(knots, dtype=float)
    pts = np.asarray(control_points, dtype=float)
    w = np.ones(len(pts)) if weights is None else np.asarray(weights, dtype=float)
    spline = BSpline(knots, np.column_stack([pts * w[:, None], w]), p)
    # A knot a rounding error away from an end would leave a knot interval OpenCASCADE
    # rejects ("knots interval values too close"): take the knot itself.
    lo, hi = (_snap_to_knot(knots, u) for u in (lo, hi))
    for u in (lo, hi):
        have = int(np.count_nonzero(spline.t == u))
        if have < p:
            spline = spline.insert_knot(u, p - have)
    knots, hom = spline.t, spline.c
    first = int(np.searchsorted(knots, lo, side="left")) + int(np.count_nonzero(knots == lo))
    last = int(np.searchsorted(knots, hi, side="right")) - 1 - p
    inner = knots[(knots > lo) & (knots < hi)]
    piece = hom[first - p - 1 : last + 1]
    new_knots = np.concatenate([[lo] * (p + 1), inner, [hi] * (p + 1)])
    return new_knots, piece[:, :2] / piece[:, 2:3], piece[:, 2].copy()


def _snap_to_knot(knots: np.ndarray, u: float) -> float:
    nearest = float(knots[np.argmin(np.abs(knots - u))])
    return nearest if abs(nearest - u) <= 1e-9 * float(knots[-1] - knots[0]) else float(u)


def elliptical_arc(center, major_axis, ratio, start_param, sweep, rel_tol=1e-9) -> Curve:
    """An elliptical arc, or a :class:`CircularArc` when the ellipse is a circle.

    CAD kernels often hand circles back as ellipses with equal axes; a circle that comes back
    as an ellipse is still a circle, so that later stages can treat it exactly.
    """
    ratio = float(ratio)
    major = np.asarray(major_axis, dtype=float)
    if abs(abs(ratio) - 1.0) <= rel_tol:
        radius = float(np.hypot(*major))
        axis_angle = math.atan2(major[1], major[0])
        # With ratio -1 the minor axis flips, which mirrors the parameter direction.
        sign = 1.0 if ratio > 0 else -1.0
        return CircularArc(center, radius, axis_angle + sign * start_param, sign * sweep)
    return EllipticalArc(center, major, ratio, start_param, sweep)


def curve_from_dict(data: dict) -> Curve:
    """Inverse of :meth:`Curve.to_dict` (the project's JSON schema)."""
    kind = data.get("type")
    if kind == "line":
        p0, p1 = data["points"]
        return LineSegment(p0, p1)
    if kind == "arc":
        return CircularArc(
            data["center"],
            data["radius"],
            math.radians(data["start_deg"]),
            math.radians(data["sweep_deg"]),
        )
    if kind == "circle":
        sweep = 2 * math.pi if data.get("ccw", True) else -2 * math.pi
        return CircularArc(
            data["center"], data["radius"], math.radians(data.get("start_deg", 0.0)), sweep
        )
    if kind == "elliptical_arc":
        return elliptical_arc(
            data["center"],
            data["major_axis"],
            data["ratio"],
            math.radians(data.get("start_deg", 0.0)),
            math.radians(data.get("sweep_deg", 360.0)),
        )
    if kind == "bezier":
        return BezierCurve(data["points"])
    if kind == "bspline":
        return BSplineCurve(data["degree"], data["knots"], data["points"], data.get("weights"))
    raise KeyError(kind)


CURVE_KINDS = ("line", "arc", "circle", "elliptical_arc", "bezier", "bspline")
