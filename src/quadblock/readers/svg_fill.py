"""The region a filled SVG element paints: every subpath closed, the fill rule applied.

SVG 2 §13.4: a fill closes every open subpath with a straight line to its start, and paints
the points whose winding number is non-zero (``nonzero``, the default) or odd (``evenodd``).
This module turns one element's subpaths into the simple loops that bound that painted set:

* subpaths that are simple and do not cross each other keep their curves as they are; a
  subpath is a boundary when the winding number differs in paint between its two sides
  (under ``nonzero``, a square inside a square of the same direction is no hole);
* subpaths that cross themselves or each other are flattened (within the sampling
  tolerance), noded and polygonised with shapely, each face kept when the rule paints it, and
  the faces merged. On the loops that result, every original curve that survives whole (all
  its samples, in order, on one loop) is put back exactly: a Bézier stays a Bézier, an arc an
  arc. A curve cut by a crossing becomes its exact pieces between the crossing points (a
  Bézier or B-spline split by :meth:`~quadblock.geometry.curves.BezierCurve.piece`), not a
  flattened polyline.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    Curve,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import Loop
from quadblock.tolerance import Tolerance

FILL_RULES = ("nonzero", "evenodd")


def closed_as_rendered(curves: list[Curve], snap: float) -> list[Curve]:
    """The subpath closed as a fill closes it: a straight line from its end to its start.

    A gap under ``snap`` (an exporter's rounding) moves the last line's end instead, so that
    no tiny segment with two corners is made.
    """
    gap = float(np.hypot(*(curves[0].start - curves[-1].end)))
    if gap == 0:
        return curves
    if gap <= snap and isinstance(curves[-1], LineSegment) and len(curves) > 1:
        return [*curves[:-1], LineSegment(curves[-1].p0, curves[0].start)]
    return [*curves, LineSegment(curves[-1].end, curves[0].start)]


@dataclass(frozen=True)
class _Samples:
    """The flattened subpaths: points ``(n, 2)``, and for each its curve and sample index."""

    rings: list[np.ndarray]
    owner: np.ndarray  # (n,) int: the curve (index into ``curves``) of each point
    index: np.ndarray  # (n,) int: the point's index among its curve's samples
    params: list[np.ndarray]  # each curve's sample parameters, 0 to 1
    curves: list[Curve]
    names: list[str | None]


def _flatten(loops: Sequence[Loop], tol: Tolerance) -> tuple[_Samples, np.ndarray]:
    """The subpaths sampled, and every curve's samples (both ends) as one ``(n, 2)`` array."""
    rings, owner, index, params, curves, names, points = [], [], [], [], [], [], []
    for loop in loops:
        ring = []
        for curve, name in zip(loop.curves, loop.names, strict=True):
            t = curve.sample_params(tol.sample)
            pts = curve.point(t)
            owner.extend([len(curves)] * len(pts))
            index.extend(range(len(pts)))
            curves.append(curve)
            names.append(name)
            params.append(t)
            points.append(pts)
            ring.append(pts[:-1])
        rings.append(np.concatenate(ring))
    samples = _Samples(
        rings, np.asarray(owner, dtype=int), np.asarray(index, dtype=int), params, curves, names
    )
    return samples, np.concatenate(points)


def winding_numbers(points: np.ndarray, rings: Sequence[np.ndarray]) -> np.ndarray:
    """Winding number of each point ``(m, 2)`` about the closed ``rings`` (each ``(n, 2)``)."""
    total = np.zeros(len(points), dtype=int)
    x, y = points[:, 0][:, None], points[:, 1][:, None]
    for ring in rings:
        a, b = ring, np.roll(ring, -1, axis=0)
        cross = (b[:, 0] - a[:, 0]) * (y - a[:, 1]) - (x - a[:, 0]) * (b[:, 1] - a[:, 1])
        up = (a[:, 1] <= y) & (b[:, 1] > y) & (cross > 0)
        down = (a[:, 1] > y) & (b[:, 1] <= y) & (cross < 0)
        total += up.sum(axis=1) - down.sum(axis=1)
    return total


def _painted(winding: np.ndarray, rule: str) -> np.ndarray:
    return winding != 0 if rule == "nonzero" else (winding % 2) == 1


def painted_loops(loops: Sequence[Loop], rule: str, tol: Tolerance, label: str) -> list[Loop]:
    """The simple loops bounding what ``loops`` (one element's closed subpaths) paint.

    Parameters
    ----------
    loops : sequence of Loop
        The element's subpaths, each closed.
    rule : {"nonzero", "evenodd"}
    tol : Tolerance
        The drawing's tolerance (its sampling distance flattens crossing subpaths).
    label : str
        How messages name the element; loops are labelled after it.
    """
    import shapely

    samples, points = _flatten(loops, tol)
    rings = samples.rings
    lines = [shapely.LinearRing(r) if len(r) >= 3 else None for r in rings]
    if all(line is not None and line.is_simple for line in lines) and not _any_touch(lines):
        return _nested_boundaries(loops, rings, rule)
    return _resolved(samples, points, rule, tol, label)


def _any_touch(lines) -> bool:
    import shapely

    if len(lines) < 2:
        return False
    tree = shapely.STRtree(lines)
    a, b = tree.query(lines, predicate="intersects")
    return bool(np.any(a != b))


def _nested_boundaries(loops: Sequence[Loop], rings, rule: str) -> list[Loop]:
    """Of simple, disjoint subpaths, those with paint on one side only."""
    if len(loops) == 1:
        return list(loops)
    probes = []
    for ring in rings:
        # A point just inside the ring: off the midpoint of its longest edge, to the left of a
        # counter-clockwise ring (the inside), scaled to the edge.
        edges = np.roll(ring, -1, axis=0) - ring
        k = int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))
        mid = ring[k] + 0.5 * edges[k]
        normal = np.array([-edges[k, 1], edges[k, 0]]) * 1e-6
        probes.append((mid + normal, mid - normal))
    left = winding_numbers(np.array([p for p, _ in probes]), rings)
    right = winding_numbers(np.array([q for _, q in probes]), rings)
    keep = _painted(left, rule) != _painted(right, rule)
    return [loop for loop, k in zip(loops, keep, strict=True) if k]


def _resolved(samples: _Samples, points: np.ndarray, rule: str, tol: Tolerance, label: str):
    """Node the flattened subpaths, keep the painted faces, and put whole curves back."""
    import shapely

    closed = [np.vstack([r, r[:1]]) for r in samples.rings if len(r) >= 2]
    noded = shapely.union_all([shapely.LineString(r) for r in closed])
    faces = [f for f in shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))]
    if not faces:
        return []
    probes = np.array([f.point_on_surface().coords[0] for f in faces])
    keep = _painted(winding_numbers(probes, samples.rings), rule)
    region = shapely.union_all([f for f, k in zip(faces, keep, strict=True) if k])
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    loops = []
    for polygon in shapely.get_parts(region):
        if polygon.geom_type != "Polygon" or polygon.is_empty:
            continue
        for ring in (polygon.exterior, *polygon.interiors):
            coords = np.asarray(ring.coords)[:-1]
            curves, names = _restored(coords, samples, tree, points, tol)
            loops.append(Loop(tuple(curves), tuple(names), f"{label} piece {len(loops) + 1}"))
    return loops


def _memberships(coords: np.ndarray, samples: _Samples, tree, points, tol: Tolerance):
    """For each ring vertex, ``{curve: parameter}`` of the curves it lies on, and its point.

    A vertex that is a sample lies on its curve at the sample's parameter. A vertex made by
    the noding (a crossing) lies on two sampled chords; Newton's method on the two curves
    moves it onto their exact intersection, so that the pieces on both sides meet exactly.
    """
    memberships, exact = [], []
    for x in coords:
        near = tree.query_ball_point(x, tol.merge)
        if near:
            member = {
                int(samples.owner[j]): float(samples.params[samples.owner[j]][samples.index[j]])
                for j in near
            }
            memberships.append(member)
            exact.append(points[near[0]])
            continue
        chords = _chords_through(x, samples, tol)
        refined = _intersection(samples, chords[:2]) if len(chords) >= 2 else None
        if refined is None:
            memberships.append({})
            exact.append(x)
        else:
            member, point = refined
            memberships.append(member)
            exact.append(point)
    return memberships, np.asarray(exact)


def _chords_through(x: np.ndarray, samples: _Samples, tol: Tolerance) -> list[tuple[int, float]]:
    """``(curve, parameter)`` of every sampled chord within the merge distance of ``x``."""
    found = []
    for c, t in enumerate(samples.params):
        pts = samples.curves[c].point(t)
        a, b = pts[:-1], pts[1:]
        d = b - a
        length2 = np.einsum("ij,ij->i", d, d)
        u = np.clip(np.einsum("ij,ij->i", x - a, d) / np.where(length2 > 0, length2, 1.0), 0, 1)
        gap = np.hypot(*(a + u[:, None] * d - x).T)
        k = int(np.argmin(gap))
        if gap[k] <= tol.merge * 10:
            found.append((c, float(t[k] + u[k] * (t[k + 1] - t[k]))))
    return found


def _intersection(samples: _Samples, chords):
    """Newton's method for ``A(s) = B(t)`` from the chords' parameters; None if it fails."""
    (ca, s), (cb, t) = chords
    a, b = samples.curves[ca], samples.curves[cb]
    for _ in range(20):
        f = a.point(s) - b.point(t)
        jac = np.column_stack([a.derivative(s), -b.derivative(t)])
        try:
            ds, dt = np.linalg.solve(jac, -f)
        except np.linalg.LinAlgError:
            return None
        s, t = s + ds, t + dt
        if abs(ds) + abs(dt) < 1e-14:
            break
    if not (0.0 <= s <= 1.0 and 0.0 <= t <= 1.0):
        return None
    point = a.point(s)
    if float(np.hypot(*(point - b.point(t)))) > 1e-9 * (1.0 + float(np.abs(point).max())):
        return None
    return {ca: float(s), cb: float(t)}, point


def _piece(curve: Curve, p: float, q: float) -> Curve:
    """The part of ``curve`` from parameter ``p`` to ``q`` (reversed when ``q < p``), exactly:
    a line, arc, Bézier or B-spline stays one of its kind (:meth:`BezierCurve.piece`,
    :meth:`BSplineCurve.piece`)."""
    if (p, q) == (0.0, 1.0):
        return curve
    if (p, q) == (1.0, 0.0):
        return curve.reversed()
    if isinstance(curve, LineSegment):
        return LineSegment(curve.point(p), curve.point(q))
    if isinstance(curve, CircularArc):
        return CircularArc(
            curve.center, curve.radius, curve.start_angle + p * curve.sweep, (q - p) * curve.sweep
        )
    if isinstance(curve, EllipticalArc):
        return EllipticalArc(
            curve.center,
            curve.major_axis,
            curve.ratio,
            curve.start_param + p * curve.sweep,
            (q - p) * curve.sweep,
        )
    if isinstance(curve, BezierCurve | BSplineCurve):
        piece = curve.piece(min(p, q), max(p, q))
        return piece if p < q else piece.reversed()
    raise TypeError(f"no exact piece of a {type(curve).__name__}")


def _adjacent(samples: _Samples, c: int, p: float, q: float) -> bool:
    """True when no sample of curve ``c`` lies strictly between parameters ``p`` and ``q``."""
    lo, hi = min(p, q), max(p, q)
    t = samples.params[c]
    return lo != hi and not np.any((t > lo + 1e-15) & (t < hi - 1e-15))


def _restored(coords: np.ndarray, samples: _Samples, tree, points, tol: Tolerance):
    """Curves along a ring of the painted region: the original curves' pieces, exactly.

    Consecutive vertices on the same curve with no sample of it between them make one run;
    a run becomes the piece of the curve between its end parameters. An edge between
    vertices that share no curve (where Newton's method did not converge) stays a segment.
    """
    member, exact = _memberships(coords, samples, tree, points, tol)
    m = len(coords)
    # Start where a run must break: a vertex that is a curve end or a crossing.
    start = next(
        (k for k in range(m) if len(member[k]) != 1 or set(member[k].values()) & {0.0, 1.0}), 0
    )
    order = [(start + k) % m for k in range(m)] + [start]
    curves: list[Curve] = []
    names: list[str | None] = []
    k = 0
    while k < m:
        here = order[k]
        run = None
        for c, p in member[here].items():
            j = k
            while (
                j < m
                and c in member[order[j + 1]]
                and _adjacent(samples, c, member[order[j]][c], member[order[j + 1]][c])
            ):
                j += 1
            if j > k and (run is None or j > run[1]):
                run = (c, j, p, member[order[j]][c])
        if run is not None:
            c, j, p, q = run
            curves.append(_piece(samples.curves[c], p, q))
            names.append(samples.names[c])
            k = j
            continue
        curves.append(LineSegment(exact[here], exact[order[k + 1]]))
        near = member[here] or member[order[k + 1]]
        names.append(samples.names[next(iter(near))] if near else None)
        k += 1
    return curves, names
