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

import numpy as np

from quadblock.errors import InvalidGeometryError, format_point
from quadblock.geometry.curves import Curve, LineSegment
from quadblock.geometry.domain import Domain, Loop, signed_area
from quadblock.tolerance import Tolerance


def tolerance_of(loops: Sequence[Loop]) -> Tolerance:
    """The tolerance for a set of loops, from the bounding box of their control geometry."""
    pts = []
    for loop in loops:
        for curve in loop.curves:
            pts.append(curve.point(np.linspace(0.0, 1.0, 9)))
    return Tolerance.for_points(np.concatenate(pts))


def _check_finite(loop: Loop) -> None:
    for i, curve in enumerate(loop.curves):
        values = curve.point(np.linspace(0.0, 1.0, 5))
        if not np.all(np.isfinite(values)):
            raise InvalidGeometryError(f"{loop.label}, curve {i + 1}: non-finite coordinates")


def _cleaned(loop: Loop, tol: Tolerance) -> Loop:
    """Drop zero-length curves and check that the chain closes."""
    kept = [(c, n) for c, n in zip(loop.curves, loop.names, strict=True) if c.length > tol.merge]
    if not kept:
        raise InvalidGeometryError(f"{loop.label} has zero length")
    curves, names = zip(*kept, strict=True)
    for i, curve in enumerate(curves):
        following = curves[(i + 1) % len(curves)]
        gap = float(np.hypot(*(following.start - curve.end)))
        if gap > tol.chain:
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
    return loop.sample(tol.sample)


def _check_simple(loop: Loop, ring: np.ndarray, tol: Tolerance) -> None:
    import shapely
    from shapely.geometry import LinearRing, Polygon

    if len(ring) < 3:
        raise InvalidGeometryError(f"{loop.label} has zero area near {format_point(ring[0])}")
    simple = LinearRing(ring).is_simple
    # A bow tie has zero signed area but is not degenerate: measure the area it really covers.
    area = abs(signed_area(ring)) if simple else shapely.make_valid(Polygon(ring)).area
    if area <= tol.merge * tol.diagonal:
        raise InvalidGeometryError(f"{loop.label} has zero area near {format_point(ring[0])}")
    if not simple:
        reason = shapely.is_valid_reason(Polygon(ring))
        raise InvalidGeometryError(f"{loop.label} crosses itself near {_where(reason, ring[0])}")


def _crossing_point(ring_a, ring_b):
    from shapely.geometry import LinearRing

    hit = LinearRing(ring_a).intersection(LinearRing(ring_b))
    if hit.is_empty:
        return None
    return np.asarray(hit.representative_point().coords[0])


def _oriented(loop: Loop, ring: np.ndarray, ccw: bool) -> Loop:
    return loop if (signed_area(ring) > 0) == ccw else loop.reversed()


def _prepare(loops: Sequence[Loop]) -> tuple[list[Loop], list[np.ndarray], Tolerance]:
    if not loops:
        raise InvalidGeometryError("no closed loop found")
    for loop in loops:
        _check_finite(loop)
    tol = tolerance_of(loops)
    if not math.isfinite(tol.diagonal) or tol.diagonal <= 0:
        raise InvalidGeometryError("the geometry has zero size")
    cleaned = [_cleaned(loop, tol) for loop in loops]
    rings = [_ring(loop, tol) for loop in cleaned]
    for loop, ring in zip(cleaned, rings, strict=True):
        _check_simple(loop, ring, tol)
    for i in range(len(cleaned)):
        for j in range(i + 1, len(cleaned)):
            hit = _crossing_point(rings[i], rings[j])
            if hit is not None:
                raise InvalidGeometryError(
                    f"{cleaned[i].label} crosses {cleaned[j].label} near {format_point(hit)}"
                )
    return cleaned, rings, tol


def build_domain(outer: Loop, holes: Sequence[Loop] = (), name: str = "") -> Domain:
    """Validate one outer loop and its holes and return the :class:`Domain`.

    Raises
    ------
    InvalidGeometryError
        With a one-line message naming the loop and the place.
    """
    loops, rings, tol = _prepare([outer, *holes])
    from shapely.geometry import Polygon

    outer_poly = Polygon(rings[0])
    hole_polys = [Polygon(r) for r in rings[1:]]
    for hole, ring, poly in zip(loops[1:], rings[1:], hole_polys, strict=True):
        if not outer_poly.contains(poly):
            raise InvalidGeometryError(
                f"{hole.label} lies outside the outer loop near {format_point(ring[0])}"
            )
    for i, a in enumerate(hole_polys):
        for j in range(i + 1, len(hole_polys)):
            if a.intersects(hole_polys[j]):
                raise InvalidGeometryError(
                    f"{loops[1 + i].label} overlaps {loops[1 + j].label} near "
                    f"{format_point(a.intersection(hole_polys[j]).representative_point().coords[0])}"
                )
    return Domain(
        _oriented(loops[0], rings[0], ccw=True),
        tuple(_oriented(h, r, ccw=False) for h, r in zip(loops[1:], rings[1:], strict=True)),
        name=name,
        _tolerance=tol,
    )


def domains_from_loops(loops: Sequence[Loop], name: str = "") -> list[Domain]:
    """Group loops into domains by nesting (even-odd rule) and validate each one.

    Returns
    -------
    list of Domain
        One per region, largest first; no region is dropped.
    """
    from shapely.geometry import Polygon

    loops, rings, tol = _prepare(loops)
    polys = [Polygon(r) for r in rings]
    parents: list[int | None] = []
    for i, poly in enumerate(polys):
        containers = [j for j, other in enumerate(polys) if j != i and other.contains(poly)]
        # The direct parent is the smallest loop that contains this one.
        parents.append(min(containers, key=lambda j: polys[j].area) if containers else None)
    depth = []
    for i in range(len(loops)):
        d, p = 0, parents[i]
        while p is not None:
            d, p = d + 1, parents[p]
        depth.append(d)
    outers = sorted(
        (i for i in range(len(loops)) if depth[i] % 2 == 0), key=lambda i: -polys[i].area
    )
    domains = []
    for k, i in enumerate(outers):
        holes = [j for j in range(len(loops)) if parents[j] == i]
        label = name if len(outers) == 1 else f"{name or 'region'} {k + 1}"
        domains.append(
            Domain(
                _oriented(loops[i], rings[i], ccw=True),
                tuple(_oriented(loops[j], rings[j], ccw=False) for j in holes),
                name=label,
                _tolerance=tol,
            )
        )
    return domains


def polygon_loop(points, label: str = "loop", names: Sequence[str | None] | None = None) -> Loop:
    """A loop of line segments through ``points`` ((m, 2) float, not repeating the first).

    Repeated consecutive points are removed here (not an error).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    curves = [LineSegment(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    return Loop(tuple(curves), tuple(names) if names else (), label)


def chain_curves(
    curves: Sequence[Curve],
    names: Sequence[str | None],
    sources: Sequence[str],
    tolerance: Tolerance | None = None,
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

    Raises
    ------
    InvalidGeometryError
        When a chain does not close, naming the loose end and the curve it belongs to.
    """
    if not curves:
        return []
    tol = tolerance or Tolerance.for_points(
        np.concatenate([c.point(np.linspace(0, 1, 5)) for c in curves])
    )
    radius = max(tol.chain, tol.merge)
    remaining = {i for i, c in enumerate(curves) if c.length > tol.merge}
    from scipy.spatial import cKDTree

    ends = np.array([[c.start, c.end] for c in curves]).reshape(-1, 2)  # 2i: start, 2i+1: end
    tree = cKDTree(ends)
    loops: list[Loop] = []

    def pop_next(point, exclude):
        for k in sorted(tree.query_ball_point(point, radius)):
            idx = k // 2
            if idx in remaining and idx != exclude:
                return idx, k % 2 == 1
        return None

    for i in range(len(curves)):
        if i not in remaining:
            continue
        remaining.discard(i)
        chain = [(curves[i], names[i])]
        first = curves[i].start
        tip = curves[i].end
        loose_source = sources[i]
        if float(np.hypot(*(tip - first))) > radius:
            while True:
                found = pop_next(tip, None)
                if found is None:
                    raise InvalidGeometryError(
                        f"open chain: {loose_source} ends at {format_point(tip)} and nothing"
                        " continues it"
                    )
                idx, at_end = found
                remaining.discard(idx)
                curve = curves[idx].reversed() if at_end else curves[idx]
                chain.append((curve, names[idx]))
                tip, loose_source = curve.end, sources[idx]
                if float(np.hypot(*(tip - first))) <= radius:
                    break
        loops.append(
            Loop(
                tuple(c for c, _ in chain),
                tuple(n for _, n in chain),
                f"loop {len(loops) + 1}",
            )
        )
    return loops
