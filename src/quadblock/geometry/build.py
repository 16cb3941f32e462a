"""Turn loose curves and loops from a reader into validated domains.

Every reader ends here, so every format gets the same checks and the same messages:
non-finite numbers, chains that do not close, zero-length curves (removed), zero area, loops
that cross themselves or each other, holes outside the outer loop or overlapping each other.
Orientation is normalised (outer counter-clockwise, holes clockwise).

Two entry points:

* :func:`build_domain` for input that says which loop is the outer one (JSON, GeoJSON);
* :func:`domains_from_loops` for input that only gives loops (SVG, DXF, STEP): nesting decides.
  A loop inside an even number of loops bounds a region, one inside an odd number is a hole of
  the loop that directly contains it (the even-odd rule); every region becomes a domain.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadblock.errors import InputError, InvalidGeometryError, format_point
from quadblock.geometry.curves import BezierCurve, CircularArc, Curve, LineSegment
from quadblock.geometry.domain import Domain, Loop
from quadblock.tolerance import (
    CUSP_ANGLE,
    MERGE_RELATIVE,
    NEAR_CUSP_ANGLE,
    TOUCH_RELATIVE,
    Tolerance,
)

#: Largest Bézier degree whose Bernstein coefficients stay finite in float64 (C(1029, 514)
#: overflows); a real drawing uses degree 2 or 3.
MAX_BEZIER_DEGREE = 1000


@dataclass(frozen=True)
class Limits:
    """Most work one read may ask for; past a limit the input is refused with an InputError.

    The defaults are far beyond any real drawing (a detailed floor plan has a few thousand
    loops and a few hundred thousand curves); they bound the time and memory a hostile or
    broken file can take. Each has a keyword of the same name in :func:`quadblock.read`.

    Parameters
    ----------
    max_loops : int
        Closed loops in one file, checked before the pairwise (spatially indexed) checks.
    max_segments : int
        Curves in one file, checked before any of them is sampled.
    max_expansion : int
        Entities produced by block references (DXF INSERT, MINSERT) and SVG ``<use>``.
    max_depth : int
        Nesting of blocks, ``<use>`` references and groups.
    """

    max_loops: int = 100_000
    max_segments: int = 2_000_000
    max_expansion: int = 2_000_000
    max_depth: int = 64

    def check(self, what: str, count: int, limit_name: str) -> None:
        """Refuse ``count`` ``what`` when it exceeds the limit called ``limit_name``."""
        limit = getattr(self, limit_name)
        if count > limit:
            raise InputError(
                f"{what}: {count:,} is more than the limit of {limit:,}"
                f" (raise it with {limit_name}=)"
            )


def tolerance_of(loops: Sequence[Loop]) -> Tolerance:
    """The tolerance for a set of loops, from the bounding box of their control geometry."""
    return tolerance_of_curves([curve for loop in loops for curve in loop.curves])


def tolerance_of_curves(curves: Sequence[Curve], *, points=None) -> Tolerance:
    """The tolerance of a drawing's curves: a line's ends, 9 samples of any other curve,
    and ``points`` ((m, 2) float; a DXF's LINEs' ends, read once) when given."""
    lines = [c for c in curves if isinstance(c, LineSegment)]
    ends = [np.reshape([c.p0 for c in lines], (-1, 2)), np.reshape([c.p1 for c in lines], (-1, 2))]
    samples = [c.point(_T9) for c in curves if not isinstance(c, LineSegment)]
    given = [] if points is None else [np.reshape(points, (-1, 2))]
    return Tolerance.for_points(np.concatenate([*ends, *samples, *given]))


def endpoints(curve: Curve) -> tuple[np.ndarray, np.ndarray]:
    """``(start, end)`` of a curve; a line's without evaluating it (the hot path of a DXF)."""
    if isinstance(curve, LineSegment):
        return curve.p0, curve.p1
    return curve.start, curve.end


def length_of(curve: Curve) -> float:
    """The curve's length; a line's in plain floats (numpy's overhead dominates for one)."""
    if isinstance(curve, LineSegment):
        # Python floats: arithmetic on numpy scalars costs more than the hypot itself.
        (x0, y0), (x1, y1) = curve.p0.tolist(), curve.p1.tolist()
        return math.hypot(x1 - x0, y1 - y0)
    return curve.length


_T5 = np.linspace(0.0, 1.0, 5)
_T9 = np.linspace(0.0, 1.0, 9)


def check_curve(curve: Curve, where: str) -> None:
    """Refuse a curve whose numbers are not a curve: NaN, inf, a radius <= 0, bad knots.

    Raises
    ------
    InvalidGeometryError
        Naming ``where`` (the curve, as a reader names it) and what is wrong.
    """
    if isinstance(curve, CircularArc) and not curve.radius > 0:
        qualifier = "negative" if curve.radius < 0 else "zero"
        raise InvalidGeometryError(f"{where}: {qualifier} radius {curve.radius:g}")
    if isinstance(curve, BezierCurve) and curve.degree > MAX_BEZIER_DEGREE:
        raise InvalidGeometryError(
            f"{where}: a Bézier curve of degree {curve.degree} (at most {MAX_BEZIER_DEGREE})"
        )
    if isinstance(curve, LineSegment):
        (x0, y0), (x1, y1) = curve.p0.tolist(), curve.p1.tolist()
        largest = max(abs(x0), abs(y0), abs(x1), abs(y1))
        if math.isfinite(x0 + y0 + x1 + y1) and largest <= HUGE:
            return  # the common case, without numpy's per-call overhead
    try:
        with np.errstate(all="ignore"):
            values = (curve.p0, curve.p1) if isinstance(curve, LineSegment) else curve.point(_T5)
    except (ValueError, ArithmeticError) as exc:
        raise InvalidGeometryError(f"{where}: {_sentence(exc)}") from exc
    values = np.abs(values)
    if not np.all(np.isfinite(values)):
        raise InvalidGeometryError(f"{where}: non-finite coordinates")
    # Coordinates near the float limit overflow in every area and length computed later.
    if values.max() > HUGE:
        raise InvalidGeometryError(f"{where}: coordinates of magnitude {values.max():.3g}")


#: Coordinates beyond this overflow when squared in a length or an area (sqrt of float max);
#: :func:`check_curve` refuses them.
HUGE = 1e150


def _sentence(exc: Exception) -> str:
    return " ".join(str(exc).split()).rstrip(".") or type(exc).__name__


@dataclass(frozen=True)
class _Flat:
    """Every curve of a list of loops, in order, with the arrays the checks share.

    Attributes
    ----------
    curves : list of Curve
    first, sizes : (loops,) int
        Where each loop's curves begin in ``curves``, and how many it has.
    is_line : (n,) bool
    line_ends : (n, 2, 2) float
        Start and end of each line (NaN for the other curves), read once for all lines.
    """

    curves: list[Curve]
    first: np.ndarray
    sizes: np.ndarray
    is_line: np.ndarray
    line_ends: np.ndarray

    @classmethod
    def of(cls, loops: Sequence[Loop]) -> _Flat:
        curves = [c for loop in loops for c in loop.curves]
        sizes = np.array([len(loop.curves) for loop in loops], dtype=int)
        is_line = np.array([isinstance(c, LineSegment) for c in curves], dtype=bool)
        ends = np.full((len(curves), 2, 2), np.nan)
        lines = np.flatnonzero(is_line)
        if len(lines):
            ends[lines, 0] = [curves[i].p0 for i in lines]  # type: ignore[attr-defined]
            ends[lines, 1] = [curves[i].p1 for i in lines]  # type: ignore[attr-defined]
        return cls(curves, np.cumsum(sizes) - sizes, sizes, is_line, ends)

    def loop_of(self) -> np.ndarray:
        """``(n,)`` int: the loop of each curve."""
        return np.repeat(np.arange(len(self.sizes)), self.sizes)


def _check_finite(loops: Sequence[Loop], flat: _Flat) -> None:
    """Refuse the first loop, in order, with no curves or a curve that is not one
    (:func:`check_curve`); lines are checked as one array, other curves one by one."""
    with np.errstate(invalid="ignore"):
        magnitude = np.abs(flat.line_ends).max(axis=(1, 2))
    fine = flat.is_line & (magnitude <= HUGE)  # False for NaN
    empty = np.flatnonzero(flat.sizes == 0)
    loop_of = flat.loop_of()
    for i in np.flatnonzero(~fine).tolist():
        k = int(loop_of[i])
        if len(empty) and empty[0] < k:
            break
        check_curve(flat.curves[i], f"{loops[k].label}, curve {i - int(flat.first[k]) + 1}")
    if len(empty):
        raise InvalidGeometryError(f"{loops[int(empty[0])].label} has no curves")


def _cleaned(loop: Loop, tol: Tolerance) -> Loop:
    """Drop zero-length curves and check that the chain closes."""
    kept = [
        (c, n) for c, n in zip(loop.curves, loop.names, strict=True) if length_of(c) > tol.merge
    ]
    if not kept:
        raise InvalidGeometryError(f"{loop.label} has zero length")
    curves, names = zip(*kept, strict=True)
    ends = np.array([endpoints(c) for c in curves], dtype=float)
    # The gap from each curve's end to the next one's start, for the whole loop at once.
    gaps = np.hypot(*(np.roll(ends[:, 0], -1, axis=0) - ends[:, 1]).T)
    for i in np.flatnonzero(gaps > tol.chain)[:1].tolist():
        curve, following = curves[i], curves[(i + 1) % len(curves)]
        where = "the first curve" if i + 1 == len(curves) else f"curve {i + 2}"
        raise InvalidGeometryError(
            f"{loop.label} does not close: curve {i + 1} ends at {format_point(curve.end)}"
            f" but {where} starts at {format_point(following.start)}"
        )
    return Loop(curves, names, loop.label)


def _all_cleaned(loops: Sequence[Loop], flat: _Flat, tol: Tolerance) -> list[Loop]:
    """:func:`_cleaned` of every loop, the same loops, the same first error.

    Lengths and closing gaps are measured for all curves at once; only a loop that drops a
    curve or has a gap goes through :func:`_cleaned` (which then raises or rebuilds it).
    """
    curves, first, sizes = flat.curves, flat.first, flat.sizes
    line_ends = flat.line_ends
    lengths = np.hypot(*(line_ends[:, 1] - line_ends[:, 0]).T)
    ends = line_ends.copy()
    for i in np.flatnonzero(~flat.is_line).tolist():
        lengths[i] = curves[i].length
        ends[i] = endpoints(curves[i])
    loop_of = flat.loop_of()
    following = first[loop_of] + (np.arange(len(curves)) - first[loop_of] + 1) % sizes[loop_of]
    gaps = np.hypot(*(ends[following, 0] - ends[:, 1]).T)
    suspect = np.zeros(len(loops), dtype=bool)
    suspect[loop_of[(lengths <= tol.merge) | (gaps > tol.chain) | np.isnan(gaps)]] = True
    flagged = suspect.tolist()
    return [_cleaned(loop, tol) if bad else loop for loop, bad in zip(loops, flagged, strict=True)]


_WHERE = re.compile(r"\[\s*([-+0-9.eE]+)\s+([-+0-9.eE]+)\s*\]")


def _where(reason: str, fallback) -> str:
    match = _WHERE.search(reason)
    if match:
        return format_point((float(match.group(1)), float(match.group(2))))
    return format_point(fallback)


def _ring(loop: Loop, tol: Tolerance) -> np.ndarray:
    with np.errstate(all="ignore"):
        return loop.sample(tol.sample)


def _rings(loops: Sequence[Loop], cleaned: list[Loop], flat: _Flat, tol: Tolerance):
    """:func:`_ring` of each cleaned loop; a polygon's (a loop of lines that cleaning kept
    whole) is a slice of the lines' starts, not a sampling."""
    polygon = np.add.reduceat(flat.is_line.astype(int), flat.first) == flat.sizes
    pieces = np.split(flat.line_ends[:, 0], flat.first[1:])
    return [
        piece if whole and loop is kept else _ring(kept, tol)
        for loop, kept, piece, whole in zip(loops, cleaned, pieces, polygon.tolist(), strict=True)
    ]


@dataclass(frozen=True)
class _Rings:
    """The loops' sampled rings with their shapely rings and polygons, made once.

    Attributes
    ----------
    points : list of (m, 2) float
    lines : (k,) object array of LinearRing
    polygons : (k,) object array of Polygon
    areas : (k,) float
        Signed areas of the rings, positive counter-clockwise.
    """

    points: list[np.ndarray]
    lines: np.ndarray
    polygons: np.ndarray
    areas: np.ndarray

    @classmethod
    def of(cls, loops: Sequence[Loop], rings: list[np.ndarray]) -> _Rings:
        import shapely

        for loop, ring in zip(loops, rings, strict=True):
            if len(ring) < 3:
                raise InvalidGeometryError(
                    f"{loop.label} has zero area near {format_point(ring[0])}"
                )
        flat = np.concatenate(rings)
        index = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
        lines = shapely.linearrings(flat, indices=index)
        polygons = shapely.polygons(lines)
        sign = np.where(shapely.is_ccw(lines), 1.0, -1.0)
        return cls(rings, lines, polygons, sign * shapely.area(polygons))


def _check_simple(loops: Sequence[Loop], rings: _Rings, tol: Tolerance) -> None:
    """Refuse the first loop that crosses itself or has zero area."""
    import shapely

    simple = shapely.is_simple(rings.lines)
    for k in np.flatnonzero(~simple | (np.abs(rings.areas) <= tol.merge * tol.diagonal)):
        loop, ring = loops[int(k)], rings.points[k]
        # A bow tie has zero signed area but is not degenerate: measure the area it covers.
        area = abs(rings.areas[k]) if simple[k] else shapely.make_valid(rings.polygons[k]).area
        if area <= tol.merge * tol.diagonal:
            raise InvalidGeometryError(f"{loop.label} has zero area near {format_point(ring[0])}")
        if not simple[k]:
            reason = shapely.is_valid_reason(rings.polygons[k])
            raise InvalidGeometryError(
                f"{loop.label} crosses itself near {_where(reason, ring[0])}"
            )


def _first_crossing(lines: np.ndarray):
    """``(i, j, point)`` of the first two rings (i < j) that touch or cross, else None.

    Candidate pairs come from an STRtree of the rings' boxes, so that a drawing of 10,000
    holes is checked in about a second rather than in 5e7 pair tests.
    """
    pairs = _touching_pairs(lines)
    if not len(pairs):
        return None
    i, j = (int(v) for v in pairs[0])
    hit = lines[i].intersection(lines[j])
    return i, j, np.asarray(hit.representative_point().coords[0])


def _touching_pairs(geometries) -> np.ndarray:
    """``(k, 2)`` int: the pairs ``i < j`` of geometries that intersect, sorted."""
    import shapely

    if len(geometries) < 2:
        return np.empty((0, 2), dtype=int)
    tree = shapely.STRtree(geometries)
    a, b = tree.query(geometries, predicate="intersects")
    keep = a < b
    pairs = np.column_stack([a[keep], b[keep]])
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _oriented(loops: Sequence[Loop], areas: np.ndarray, ccw: Sequence[bool]) -> list[Loop]:
    """Each loop counter-clockwise where ``ccw``, clockwise elsewhere (``areas`` signed).

    The loops that turn are :meth:`Loop.reversed`; the lines of those that are polygons are
    made in one call, not one by one (25,000 holes of a DXF plate: 1 s).
    """
    turn = [
        k for k, (area, up) in enumerate(zip(areas.tolist(), ccw, strict=True)) if (area > 0) != up
    ]
    polygons = [k for k in turn if all(isinstance(c, LineSegment) for c in loops[k].curves)]
    backward = [c for k in polygons for c in reversed(loops[k].curves)]
    made = iter(
        LineSegment.many(
            [c.p1 for c in backward],  # type: ignore[attr-defined]
            [c.p0 for c in backward],  # type: ignore[attr-defined]
        )
    )
    out = list(loops)
    for k in polygons:
        curves = tuple(next(made) for _ in loops[k].curves)
        out[k] = Loop(curves, tuple(reversed(loops[k].names)), loops[k].label)
    for k in set(turn) - set(polygons):
        out[k] = loops[k].reversed()
    return out


def _prepare(loops: Sequence[Loop], limits: Limits | None) -> tuple[list[Loop], _Rings, Tolerance]:
    if not loops:
        raise InvalidGeometryError("no closed loop found")
    limits = limits or Limits()
    limits.check("closed loops", len(loops), "max_loops")
    limits.check("curves", sum(len(loop.curves) for loop in loops), "max_segments")
    flat = _Flat.of(loops)
    _check_finite(loops, flat)
    # tolerance_of(loops), from the lines' ends read once.
    samples = [flat.curves[i].point(_T9) for i in np.flatnonzero(~flat.is_line).tolist()]
    tol = Tolerance.for_points(
        np.concatenate([flat.line_ends[flat.is_line].reshape(-1, 2), *samples])
    )
    if not math.isfinite(tol.diagonal) or tol.diagonal <= 0:
        raise InvalidGeometryError("the geometry has zero size")
    cleaned = _all_cleaned(loops, flat, tol)
    rings = _Rings.of(cleaned, _rings(loops, cleaned, flat, tol))
    _check_simple(cleaned, rings, tol)
    hit = _first_crossing(rings.lines)
    if hit is not None:
        i, j, point = hit
        raise InvalidGeometryError(
            f"{cleaned[i].label} crosses {cleaned[j].label} near {format_point(point)}"
        )
    return cleaned, rings, tol


def build_domain(
    outer: Loop, holes: Sequence[Loop] = (), name: str = "", *, limits: Limits | None = None
) -> Domain:
    """Validate one outer loop and its holes and return the :class:`Domain`.

    Parameters
    ----------
    outer : Loop
    holes : sequence of Loop
    name : str
    limits : Limits, optional
        Most loops and curves accepted (default :class:`Limits`).

    Raises
    ------
    InvalidGeometryError
        With a one-line message naming the loop and the place.
    """
    import shapely

    loops, rings, tol = _prepare([outer, *holes], limits)
    outer_poly = rings.polygons[0]
    shapely.prepare(outer_poly)
    hole_polys = rings.polygons[1:]
    inside = shapely.contains(outer_poly, hole_polys) if holes else np.array([], dtype=bool)
    for k in np.flatnonzero(~inside)[:1]:
        where = format_point(rings.points[1 + k][0])
        raise InvalidGeometryError(f"{loops[1 + k].label} lies outside the outer loop near {where}")
    # The rings do not cross (checked above), so two holes overlap only when one holds the other.
    pairs = _touching_pairs(hole_polys)
    if len(pairs):
        i, j = (int(v) for v in pairs[0])
        where = hole_polys[i].intersection(hole_polys[j]).representative_point().coords[0]
        raise InvalidGeometryError(
            f"{loops[1 + i].label} overlaps {loops[1 + j].label} near {format_point(where)}"
        )
    oriented = _oriented(loops, rings.areas, [True] + [False] * len(holes))
    domain = Domain(oriented[0], tuple(oriented[1:]), name=name, _tolerance=tol)
    _check_meshable(domain, rings.lines)
    return domain


def _parents(polys, rings: np.ndarray) -> list[int | None]:
    """For each polygon, the smallest other polygon that contains it (None at the top).

    The rings (``rings``, each polygon's) neither cross nor touch (checked before), so
    containment is a nesting tree, and a polygon holds another exactly when it holds one of
    its points: one point-in-polygon test per candidate pair (an STRtree of the points gives
    the pairs), not a polygon-in-polygon test.
    """
    import shapely

    points = shapely.get_point(rings, 0)
    outer, inner = shapely.STRtree(points).query(polys, predicate="contains_properly")
    areas = shapely.area(polys)
    parents: list[int | None] = [None] * len(polys)
    # For each inner polygon the smallest container: the pairs by inner, then by area.
    order = np.lexsort((areas[outer], inner))
    inner, outer = inner[order], outer[order]
    first = np.flatnonzero(np.r_[True, inner[1:] != inner[:-1]]) if len(inner) else inner
    for i, j in zip(inner[first].tolist(), outer[first].tolist(), strict=True):
        parents[i] = j
    return parents


def domains_from_loops(
    loops: Sequence[Loop], name: str = "", *, limits: Limits | None = None
) -> list[Domain]:
    """Group loops into domains by nesting (even-odd rule) and validate each one.

    Parameters
    ----------
    loops : sequence of Loop
    name : str
        The domain's name (with `` 1``, `` 2``... when there are several regions).
    limits : Limits, optional
        Most loops and curves accepted (default :class:`Limits`).

    Returns
    -------
    list of Domain
        One per region, largest first; no region is dropped.
    """
    import shapely

    loops, rings, tol = _prepare(loops, limits)
    polys = rings.polygons
    parents = _parents(polys, rings.lines)
    depth = _depths(parents)
    areas = shapely.area(polys)
    outers = sorted((i for i in range(len(loops)) if depth[i] % 2 == 0), key=lambda i: -areas[i])
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        if p is not None:
            children.setdefault(p, []).append(j)
    # A loop inside an even number of loops is an outer one, the others are holes.
    oriented = _oriented(loops, rings.areas, [d % 2 == 0 for d in depth])
    domains = []
    for k, i in enumerate(outers):
        label = name if len(outers) == 1 else f"{name or 'region'} {k + 1}"
        holes = tuple(oriented[j] for j in children.get(i, []))
        domains.append(Domain(oriented[i], holes, name=label, _tolerance=tol))
    for domain, i in zip(domains, outers, strict=True):
        _check_meshable(domain, rings.lines[[i, *children.get(i, [])]])
    return domains


def _depths(parents: list[int | None]) -> list[int]:
    """How many loops contain each loop, from the nesting tree (each parent's depth once)."""
    depth = [-1] * len(parents)  # -1: not known yet
    for i in range(len(parents)):
        path = []
        p: int | None = i
        while p is not None and depth[p] < 0:
            path.append(p)
            p = parents[p]
        d = -1 if p is None else depth[p]
        for q in reversed(path):
            d += 1
            depth[q] = d
    return depth


def polygon_loop(points, label: str = "loop", names: Sequence[str | None] | None = None) -> Loop:
    """A loop of line segments through ``points`` ((m, 2) float, not repeating the first).

    Repeated consecutive points are removed here (not an error).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    # A repeated first point, to within the merge distance of the loop's own size: np.allclose's
    # default relative tolerance took (3e5, 3e5 + 2) for (3e5, 3e5) and dropped a side.
    size = float(np.hypot(*np.ptp(pts, axis=0))) if len(pts) else 0.0
    if len(pts) > 1 and np.hypot(*(pts[0] - pts[-1])) <= MERGE_RELATIVE * size:
        pts = pts[:-1]
    curves = [LineSegment(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    return Loop(tuple(curves), tuple(names) if names else (), label)


def _sharpness(domain: Domain) -> np.ndarray:
    """``(m,)`` float: how far each join's interior angle is from a zero angle (inf at a
    join that is not a corner)."""
    angle = domain.joins.angle
    return np.where(domain.joins.corner, np.minimum(angle, 2 * math.pi - angle), np.inf)


def _check_corner_crossings(domain: Domain, sharpness: np.ndarray) -> None:
    """Refuse two curves that meet at a near-cusp corner and cross each other beside it, in a
    lens too thin for the sampled simplicity check (:data:`NEAR_CUSP_ANGLE`)."""
    import shapely

    tol, loops = domain.tolerance, domain.loops
    for k in np.flatnonzero(sharpness < NEAR_CUSP_ANGLE).tolist():
        corner = domain.corner_at(k)
        theta = min(corner.angle, 2 * math.pi - corner.angle)
        if len(loops[corner.loop].curves) < 2:
            continue
        curves = loops[corner.loop].curves
        before, after = curves[corner.curve - 1], curves[corner.curve]
        if isinstance(before, LineSegment) and isinstance(after, LineSegment):
            continue  # two segments meet only at their shared end, or overlap (a cusp)
        a, b = (shapely.LineString(c.sample(tol.merge)) for c in (before, after))
        hits = shapely.get_coordinates(a.intersection(b))
        # Within this of a shared end the two samplings may touch although the curves do not.
        near = 4 * tol.merge / math.sin(theta) + tol.merge
        ends = [corner.point] + ([after.end] if len(curves) == 2 else [])
        far = np.all([np.hypot(*(hits - e).T) > near for e in ends], axis=0)
        if far.any():
            label = loops[corner.loop].label
            raise InvalidGeometryError(f"{label} crosses itself near {format_point(hits[far][0])}")


def check_meshable(domain: Domain) -> None:
    """Refuse what the methods cannot mesh although it bounds a region: loops that touch
    (tangent holes, a hole tangent to the outer loop) and 0° cusps.

    Raises
    ------
    InvalidGeometryError
        Naming the loops or the corner and the place.
    """
    import shapely

    rings = [loop.sample(domain.tolerance.sample) for loop in domain.loops]
    index = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    _check_meshable(domain, shapely.linearrings(np.concatenate(rings), indices=index))


def _check_meshable(domain: Domain, coarse: np.ndarray) -> None:
    """:func:`check_meshable` with the loops' rings at the tolerance's sampling (either way
    round: they only find the pairs of loops to measure) made already."""
    import shapely
    import shapely.ops

    tol = domain.tolerance
    sharpness = _sharpness(domain)
    for k in np.flatnonzero(sharpness < CUSP_ANGLE)[:1].tolist():
        corner = domain.corner_at(k)
        label = domain.loops[corner.loop].label
        raise InvalidGeometryError(
            f"{label} has a {corner.angle_deg:.0f}° cusp near {format_point(corner.point)}: "
            "no quad mesh fits a zero angle (round the tip or cut it off)"
        )
    _check_corner_crossings(domain, sharpness)
    loops = domain.loops
    tree = shapely.STRtree(coarse)
    near = 2.5 * tol.sample + tol.merge
    pairs = tree.query(coarse, predicate="dwithin", distance=near)
    for i, j in zip(*pairs, strict=True):
        if i >= j:
            continue
        fine_a, fine_b = (shapely.LinearRing(loops[k].sample(tol.merge)) for k in (i, j))
        gap = shapely.distance(fine_a, fine_b)
        if gap < TOUCH_RELATIVE * tol.diagonal:
            a, _ = shapely.ops.nearest_points(fine_a, fine_b)
            raise InvalidGeometryError(
                f"{loops[i].label} touches {loops[j].label} near {format_point(a.coords[0])}: "
                "a region between touching loops has no quad mesh (move them apart)"
            )
