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


def tolerance_of_curves(curves: Sequence[Curve]) -> Tolerance:
    """The tolerance of a drawing's curves: a line's ends, 9 samples of any other curve."""
    ends: list[np.ndarray] = []
    samples: list[np.ndarray] = []
    for curve in curves:
        if isinstance(curve, LineSegment):
            ends.extend((curve.p0, curve.p1))
        else:
            samples.append(curve.point(_T9))
    return Tolerance.for_points(np.concatenate([np.reshape(ends, (-1, 2)), *samples]))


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
        if math.isfinite(x0 + y0 + x1 + y1) and largest <= _HUGE:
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
    if values.max() > _HUGE:
        raise InvalidGeometryError(f"{where}: coordinates of magnitude {values.max():.3g}")


#: Coordinates beyond this overflow when squared in a length or an area (sqrt of float max).
_HUGE = 1e150


def _sentence(exc: Exception) -> str:
    return " ".join(str(exc).split()).rstrip(".") or type(exc).__name__


def _check_finite(loop: Loop) -> None:
    if not loop.curves:
        raise InvalidGeometryError(f"{loop.label} has no curves")
    for i, curve in enumerate(loop.curves):
        check_curve(curve, f"{loop.label}, curve {i + 1}")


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


_WHERE = re.compile(r"\[\s*([-+0-9.eE]+)\s+([-+0-9.eE]+)\s*\]")


def _where(reason: str, fallback) -> str:
    match = _WHERE.search(reason)
    if match:
        return format_point((float(match.group(1)), float(match.group(2))))
    return format_point(fallback)


def _ring(loop: Loop, tol: Tolerance) -> np.ndarray:
    with np.errstate(all="ignore"):
        return loop.sample(tol.sample)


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


def _oriented(loop: Loop, area: float, ccw: bool) -> Loop:
    return loop if (area > 0) == ccw else loop.reversed()


def _prepare(loops: Sequence[Loop], limits: Limits | None) -> tuple[list[Loop], _Rings, Tolerance]:
    if not loops:
        raise InvalidGeometryError("no closed loop found")
    limits = limits or Limits()
    limits.check("closed loops", len(loops), "max_loops")
    limits.check("curves", sum(len(loop.curves) for loop in loops), "max_segments")
    for loop in loops:
        _check_finite(loop)
    tol = tolerance_of(loops)
    if not math.isfinite(tol.diagonal) or tol.diagonal <= 0:
        raise InvalidGeometryError("the geometry has zero size")
    cleaned = [_cleaned(loop, tol) for loop in loops]
    rings = _Rings.of(cleaned, [_ring(loop, tol) for loop in cleaned])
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
    domain = Domain(
        _oriented(loops[0], rings.areas[0], ccw=True),
        tuple(_oriented(h, a, ccw=False) for h, a in zip(loops[1:], rings.areas[1:], strict=True)),
        name=name,
        _tolerance=tol,
    )
    check_meshable(domain)
    return domain


def _parents(polys) -> list[int | None]:
    """For each polygon, the smallest other polygon that contains it (None at the top).

    The rings do not cross, so containment is a nesting tree; an STRtree gives the candidate
    containers instead of testing all pairs.
    """
    import shapely

    tree = shapely.STRtree(polys)
    inner, outer = tree.query(polys, predicate="within")
    areas = shapely.area(polys)
    parents: list[int | None] = [None] * len(polys)
    for i, j in zip(inner.tolist(), outer.tolist(), strict=True):
        if i != j and (parents[i] is None or areas[j] < areas[parents[i]]):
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
    parents = _parents(polys)
    depth: list[int] = []
    for i in range(len(loops)):
        d, p = 0, parents[i]
        while p is not None:
            d, p = d + 1, parents[p]
        depth.append(d)
    areas = shapely.area(polys)
    outers = sorted((i for i in range(len(loops)) if depth[i] % 2 == 0), key=lambda i: -areas[i])
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        if p is not None:
            children.setdefault(p, []).append(j)
    domains = []
    for k, i in enumerate(outers):
        label = name if len(outers) == 1 else f"{name or 'region'} {k + 1}"
        domains.append(
            Domain(
                _oriented(loops[i], rings.areas[i], ccw=True),
                tuple(_oriented(loops[j], rings.areas[j], ccw=False) for j in children.get(i, [])),
                name=label,
                _tolerance=tol,
            )
        )
    for domain in domains:
        check_meshable(domain)
    return domains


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


@dataclass(frozen=True)
class Chaining:
    """Loose curves joined end to end: the loops they close and the curves left over.

    Attributes
    ----------
    loops : list of Loop
        Closed chains, each labelled ``"loop k"``; small gaps are bridged.
    left_out : tuple of int
        Indices of the curves that belong to no closed loop (a dangling construction line,
        an open chain), in input order.
    message : str
        For ``left_out``: the first free end, the nearest other end and the gap between them.
    """

    loops: list[Loop]
    left_out: tuple[int, ...]
    message: str = ""


def chain_loops(
    curves: Sequence[Curve],
    names: Sequence[str | None],
    sources: Sequence[str],
    *,
    radius: float,
) -> Chaining:
    """Join curves whose ends are within ``radius`` into closed loops, keeping what is left.

    Ends within ``radius`` of each other are one node. Curves with a free end (a node no other
    curve reaches) are pruned repeatedly, so that a construction line touching an outline
    cannot pull the chain off it; what remains is walked into loops. Gaps larger than the
    merge distance are bridged (:func:`_bridged`).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(curves)
    ends = np.array([endpoints(c) for c in curves], dtype=float).reshape(-1, 2)
    tree = cKDTree(ends)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(2 * n, 2 * n))
    _, node = connected_components(graph, directed=False)
    start_node, end_node = node[0::2], node[1::2]
    alone = [i for i in range(n) if start_node[i] == end_node[i]]
    graph_curves = [i for i in range(n) if start_node[i] != end_node[i]]
    at_node: dict[int, set[int]] = {}
    for i in graph_curves:
        at_node.setdefault(int(start_node[i]), set()).add(i)
        at_node.setdefault(int(end_node[i]), set()).add(i)
    free_ends = [(i, k) for i in graph_curves for k in (0, 1) if len(at_node[node[2 * i + k]]) == 1]
    pruned = _prune(graph_curves, at_node, start_node, end_node)
    loops = [[(i, False)] for i in alone]
    stuck: list[int] = []
    used = set(pruned)
    for i in graph_curves:
        if i in used:
            continue
        chain = _walk(i, at_node, start_node, end_node, used)
        if chain is None:
            stuck.append(i)
        else:
            loops.append(chain)
    result: list[Loop] = []
    for chain in sorted(loops, key=lambda ch: ch[0][0]):
        oriented = [curves[i].reversed() if flip else curves[i] for i, flip in chain]
        loop_curves, loop_names = _bridged(oriented, [names[i] for i, _ in chain], radius)
        result.append(Loop(loop_curves, loop_names, f"loop {len(result) + 1}"))
    left_out = tuple(sorted({*pruned, *stuck}))
    message = _open_message(sources, free_ends, ends, node, radius) if left_out else ""
    return Chaining(result, left_out, message)


def _prune(graph_curves, at_node, start_node, end_node) -> set[int]:
    """Remove, repeatedly, every curve with an end no other curve reaches."""
    pruned: set[int] = set()
    queue = [
        i for i in graph_curves if min(len(at_node[start_node[i]]), len(at_node[end_node[i]])) == 1
    ]
    while queue:
        i = queue.pop()
        if i in pruned:
            continue
        pruned.add(i)
        for nd in (int(start_node[i]), int(end_node[i])):
            at_node[nd].discard(i)
            if len(at_node[nd]) == 1:
                queue.extend(at_node[nd])
    return pruned


def _walk(first, at_node, start_node, end_node, used) -> list[tuple[int, bool]] | None:
    """Follow unused curves from ``first`` until the chain is back at its start node."""
    used.add(first)
    chain = [(first, False)]
    origin, tip = int(start_node[first]), int(end_node[first])
    while tip != origin:
        following = next((j for j in sorted(at_node[tip]) if j not in used), None)
        if following is None:
            return None
        used.add(following)
        flip = int(end_node[following]) == tip
        chain.append((following, flip))
        tip = int(start_node[following] if flip else end_node[following])
    return chain


def _bridged(curves: list[Curve], names: list, radius: float):
    """The chain with the gaps between consecutive curves closed.

    A line's end is moved onto its neighbour's (no new corner); between two curves a short
    line is inserted, as a renderer would draw it.
    """
    out_c: list[Curve] = []
    out_n: list = []
    count = len(curves)
    curves = list(curves)
    for k in range(count):
        nxt = (k + 1) % count
        end, start = endpoints(curves[k])[1], endpoints(curves[nxt])[0]
        out_c.append(curves[k])
        out_n.append(names[k])
        if count == 1 or (end[0] == start[0] and end[1] == start[1]):
            continue
        here, there = curves[k], curves[nxt]
        if isinstance(here, LineSegment) and k + 1 < count:
            out_c[-1] = LineSegment(here.p0, start)
        elif isinstance(there, LineSegment) and nxt != 0:
            curves[nxt] = LineSegment(end, there.p1)
        elif isinstance(curves[nxt], LineSegment) and isinstance(out_c[0], LineSegment):
            out_c[0] = LineSegment(end, out_c[0].p1)
        elif math.hypot(start[0] - end[0], start[1] - end[1]) > 1e-9 * radius:
            out_c.append(LineSegment(end, start))
            out_n.append(names[k])
    return tuple(out_c), tuple(out_n)


def _open_message(sources, free_ends, ends, node, radius) -> str:
    """Name the first free end, the nearest other free end and the gap between them."""
    if not free_ends:
        return "curves that cross or branch close no loop"
    # A chain is followed forward, so its loose end is where the message starts.
    i, k = next(((j, m) for j, m in free_ends if m == 1), free_ends[0])
    point = ends[2 * i + k]
    where = "ends" if k == 1 else "starts"
    text = f"open chain: {sources[i]} {where} at {format_point(point)} and nothing continues it"
    others = [2 * j + m for j, m in free_ends if node[2 * j + m] != node[2 * i + k]]
    if others:
        gaps = np.hypot(*(ends[others] - point).T)
        best = others[int(np.argmin(gaps))]
        text += (
            f"; the nearest free end is {format_point(ends[best])} of {sources[best // 2]},"
            f" {float(gaps.min()):.3g} away (curve ends closer than {radius:.3g} are joined)"
        )
    return text


def chain_curves(
    curves: Sequence[Curve],
    names: Sequence[str | None],
    sources: Sequence[str],
    tolerance: Tolerance | None = None,
    *,
    radius: float | None = None,
) -> list[Loop]:
    """Join loose curves end to end into closed loops (DXF entities, SVG subpaths).

    Curves are reversed where needed. A curve that is closed by itself (a circle) is a loop.

    Parameters
    ----------
    curves : sequence of Curve
    names : sequence of (str or None)
        The patch name of each curve.
    sources : sequence of str
        How messages name each curve (``"LINE #2A on layer 'wall'"``).
    tolerance : Tolerance, optional
        The drawing's tolerance (default: from the curves' extent).
    radius : float, optional
        Ends closer than this are joined (default: the tolerance's chain distance).

    Raises
    ------
    InvalidGeometryError
        When a chain does not close, naming the loose end, the nearest other end and the gap.
    """
    if not curves:
        return []
    tol = tolerance or Tolerance.for_points(
        np.concatenate([c.point(np.linspace(0, 1, 5)) for c in curves])
    )
    keep = [i for i, c in enumerate(curves) if length_of(c) > tol.merge]
    result = chain_loops(
        [curves[i] for i in keep],
        [names[i] for i in keep],
        [sources[i] for i in keep],
        radius=radius if radius is not None else max(tol.chain, tol.merge),
    )
    if result.left_out:
        raise InvalidGeometryError(result.message)
    return result.loops


def _check_corner_crossings(domain: Domain) -> None:
    """Refuse two curves that meet at a near-cusp corner and cross each other beside it, in a
    lens too thin for the sampled simplicity check (:data:`NEAR_CUSP_ANGLE`)."""
    import shapely

    tol, loops = domain.tolerance, domain.loops
    for corner in domain.corners:
        theta = min(corner.angle, 2 * math.pi - corner.angle)
        if theta >= NEAR_CUSP_ANGLE or len(loops[corner.loop].curves) < 2:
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
    import shapely.ops

    tol = domain.tolerance
    for corner in domain.corners:
        if min(corner.angle, 2 * math.pi - corner.angle) < CUSP_ANGLE:
            label = domain.loops[corner.loop].label
            raise InvalidGeometryError(
                f"{label} has a {corner.angle_deg:.0f}° cusp near {format_point(corner.point)}: "
                "no quad mesh fits a zero angle (round the tip or cut it off)"
            )
    _check_corner_crossings(domain)
    loops = domain.loops
    rings = [loop.sample(tol.sample) for loop in loops]
    index = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    coarse = shapely.linearrings(np.concatenate(rings), indices=index)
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
