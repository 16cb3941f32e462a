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

Across elements, :func:`composed_loops` paints them one over another (a white fill covers what
lies below), and :func:`domains_apart` makes regions that meet at points separate domains.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import InvalidGeometryError, format_point
from quadblock.geometry.build import Limits, domains_from_loops, tolerance_of
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    Curve,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import Domain, Loop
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

    def paints(probes: np.ndarray) -> np.ndarray:
        return _painted(winding_numbers(probes, samples.rings), rule)

    return _resolved(samples, points, paints, tol, label)


def _any_touch(lines) -> bool:
    import shapely

    if len(lines) < 2:
        return False
    tree = shapely.STRtree(lines)
    a, b = tree.query(lines, predicate="intersects")
    return bool(np.any(a != b))


def _side_probes(rings) -> tuple[np.ndarray, np.ndarray]:
    """Two points beside each ring, just left and just right of it: ``(k, 2)`` each.

    Off the midpoint of the ring's longest edge, scaled to the edge; left of a
    counter-clockwise ring is its inside.
    """
    left, right = [], []
    for ring in rings:
        edges = np.roll(ring, -1, axis=0) - ring
        k = int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))
        mid = ring[k] + 0.5 * edges[k]
        normal = np.array([-edges[k, 1], edges[k, 0]]) * 1e-6
        left.append(mid + normal)
        right.append(mid - normal)
    return np.array(left), np.array(right)


def _nested_boundaries(loops: Sequence[Loop], rings, rule: str) -> list[Loop]:
    """Of simple, disjoint subpaths, those with paint on one side only."""
    if len(loops) == 1:
        return list(loops)
    left, right = _side_probes(rings)
    keep = _painted(winding_numbers(left, rings), rule) != _painted(
        winding_numbers(right, rings), rule
    )
    return [loop for loop, k in zip(loops, keep, strict=True) if k]


def _resolved(samples: _Samples, points: np.ndarray, paints, tol: Tolerance, label: str):
    """Node the flattened subpaths, keep the faces ``paints`` (points -> bool) says are
    painted, and put whole curves back."""
    import shapely

    closed = [np.vstack([r, r[:1]]) for r in samples.rings if len(r) >= 2]
    noded = shapely.union_all([shapely.LineString(r) for r in closed])
    faces = [f for f in shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))]
    if not faces:
        return []
    keep = paints(_face_probes(faces)) ^ _painted_around(faces, paints)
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


def _outside_probe(piece, whole) -> np.ndarray | None:
    """A point just beyond an extreme vertex of ``piece`` that no face covers (pieces may
    meet at points: the extreme vertex in one direction may be such a point)."""
    import shapely

    ring = np.asarray(piece.exterior.coords)
    step = 1e-6 * float(np.hypot(*np.ptp(ring, axis=0)))
    for axis, sign in ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)):
        probe = ring[int(np.argmax(sign * ring[:, axis]))].copy()
        probe[axis] += sign * step
        if not shapely.intersects_xy(whole, *probe):
            return probe
    return None


def _painted_around(faces, paints) -> np.ndarray:
    """For each face: whether the paint just outside the faces' connected piece is on.

    Where elements drawn elsewhere paint around the piece (a plate under a white cut), the
    region there goes on past the piece's edge: its unpainted faces are the holes in it.
    """
    import shapely

    whole = shapely.union_all(faces)
    pieces = shapely.get_parts(whole)
    outside = [_outside_probe(piece, whole) for piece in pieces]
    around = np.zeros(len(pieces), dtype=bool)
    found = [k for k, probe in enumerate(outside) if probe is not None]
    if found:
        around[found] = paints(np.array([outside[k] for k in found]))
    inside, piece = shapely.STRtree(pieces).query(faces, predicate="within")
    flip = np.zeros(len(faces), dtype=bool)
    flip[inside] = around[piece]
    return flip


def _face_probes(faces) -> np.ndarray:
    """A point inside each face, just off its boundary: ``(k, 2)``.

    Beside the boundary rather than anywhere inside, because an element that no boundary of
    the face crosses may still lie inside the face (drawn over it or under it); its own loops
    are then judged apart, and the face takes the paint along its edges.
    """
    import shapely

    probes = []
    for face in faces:
        ring = np.asarray(face.exterior.coords)[:-1]
        inside, outside = _side_probes([ring])
        probe = inside[0] if face.exterior.is_ccw else outside[0]
        if not shapely.contains_xy(face, *probe):
            probe = np.asarray(face.point_on_surface().coords[0])  # a sliver thinner than 1e-6
        probes.append(probe)
    return np.array(probes)


@dataclass(frozen=True)
class Fill:
    """One filled element in paint order: the loops of what it paints, and how.

    Attributes
    ----------
    loops : list of Loop
        Simple loops bounding the element's painted set (:func:`painted_loops`); the set is
        what an odd number of them enclose.
    erases : bool
        The element is filled with the page's white: it covers what lies below it.
    label : str
        How messages name the element.
    """

    loops: list[Loop]
    erases: bool
    label: str


def _stack_paint(polygons, element: np.ndarray, erases: np.ndarray):
    """``paints(points) -> bool``: whether the topmost element over each point paints it."""
    import shapely

    tree = shapely.STRtree(polygons)
    count = len(erases)

    def paints(points: np.ndarray) -> np.ndarray:
        at, k = tree.query(shapely.points(points), predicate="within")
        keys, hits = np.unique(at * count + element[k], return_counts=True)
        inside = keys[hits % 2 == 1]  # an odd number of an element's loops: in its region
        top = np.full(len(points), -1)
        np.maximum.at(top, inside // count, inside % count)
        return (top >= 0) & ~erases[np.maximum(top, 0)]

    return paints


def _seamless(loop: Loop) -> Loop:
    """The loop with each closed curve (a ``<circle>``) cut in two halves, so that the seam
    is a curve end like any other when the pieces are put back after noding."""
    curves, names = [], []
    for curve, name in zip(loop.curves, loop.names, strict=True):
        halves = [_piece(curve, 0.0, 0.5), _piece(curve, 0.5, 1.0)] if curve.is_closed else [curve]
        curves.extend(halves)
        names.extend([name] * len(halves))
    return Loop(tuple(curves), tuple(names), loop.label)


def composed_loops(fills: Sequence[Fill], tol: Tolerance) -> list[Loop]:
    """The simple loops bounding what a stack of filled elements shows (SVG's painter's
    model): each element is painted over the ones before it, with its own fill.

    A filled element over another one adds to the region (it is no hole); an erasing one (a
    white fill) removes what it covers. Loops of elements that no other element's loop
    crosses or touches are kept whole when the paint differs on their two sides; the loops
    of elements that cross or touch each other are noded together and the shown faces
    merged (as :func:`painted_loops` does within one element), with exact curves put back.
    """
    import shapely
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    loops = [loop for fill in fills for loop in fill.loops]
    if len(fills) == 1 and not fills[0].erases:
        return loops
    rings = [loop.sample(tol.sample) for loop in loops]
    if not loops or min(len(r) for r in rings) < 3:
        return loops  # a flat loop: the domain check names it
    element = np.repeat(np.arange(len(fills)), [len(fill.loops) for fill in fills])
    erases = np.array([fill.erases for fill in fills])
    index = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    lines = shapely.linearrings(np.concatenate(rings), indices=index)
    paints = _stack_paint(shapely.polygons(lines), element, erases)
    a, b = shapely.STRtree(lines).query(lines, predicate="intersects")
    across = element[a] != element[b]
    graph = coo_matrix(
        (np.ones(int(across.sum())), (element[a[across]], element[b[across]])),
        shape=(len(fills), len(fills)),
    )
    _, group = connected_components(graph, directed=False)
    size = np.bincount(group)
    alone = np.flatnonzero(size[group[element]] == 1)
    kept: list[Loop] = []
    if len(alone):
        left, right = _side_probes([rings[k] for k in alone])
        differ = paints(left) != paints(right)
        kept.extend(loops[int(k)] for k in alone[differ])
    for g in np.flatnonzero(size > 1):
        members = np.flatnonzero(group == g)
        together = [_seamless(loops[k]) for k in np.flatnonzero(np.isin(element, members))]
        samples, points = _flatten(together, tol)
        labels = [fills[m].label for m in members]
        label = " and ".join(labels[:2]) + (
            f" and {len(labels) - 2} more" if len(labels) > 2 else ""
        )
        kept.extend(_resolved(samples, points, paints, tol, f"the paint of {label}"))
    return kept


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


def _point_touches(loops: Sequence[Loop], tol: Tolerance):
    """``(lines, polygons, pairs, points)`` of loops whose rings meet at isolated points
    only; None when no two rings meet, or when some meet otherwise (cross, share a piece)."""
    import shapely

    rings = [loop.sample(tol.sample) for loop in loops]
    if min(len(r) for r in rings) < 3:
        return None
    index = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    lines = shapely.linearrings(np.concatenate(rings), indices=index)
    a, b = shapely.STRtree(lines).query(lines, predicate="intersects")
    pairs = np.column_stack([a[a < b], b[a < b]])
    if not len(pairs):
        return None
    polygons = shapely.polygons(lines)
    meets = shapely.intersection(lines[pairs[:, 0]], lines[pairs[:, 1]])
    at_points = np.isin(shapely.get_type_id(meets), (0, 4))  # Point, MultiPoint
    overlap = shapely.overlaps(polygons[pairs[:, 0]], polygons[pairs[:, 1]])
    if not np.all(at_points & ~overlap):
        return None
    return lines, polygons, pairs, meets


def _region_of(polygons) -> np.ndarray:
    """For each loop, the loop that is the outer one of its region (even-odd nesting)."""
    import shapely

    inner, outer = shapely.STRtree(polygons).query(polygons, predicate="within")
    areas = shapely.area(polygons)
    parent = np.full(len(polygons), -1)
    for i, j in zip(inner.tolist(), outer.tolist(), strict=True):
        if i != j and (parent[i] < 0 or areas[j] < areas[parent[i]]):
            parent[i] = j
    depth = np.zeros(len(polygons), dtype=int)
    for i in range(len(polygons)):
        p = parent[i]
        while p >= 0:
            depth[i], p = depth[i] + 1, parent[p]
    return np.where(depth % 2 == 0, np.arange(len(polygons)), parent)


def domains_apart(
    loops: Sequence[Loop], *, name: str, limits: Limits | None = None
) -> list[Domain]:
    """Domains of ``loops`` nested by the even-odd rule, where regions may meet at points.

    A renderer paints two squares that meet at a corner, or the two triangles of a bow tie,
    though no quad mesh is one region pinched at a point. Regions that meet only at isolated
    points (two squares at a corner, an island touching the hole it lies in) are validated
    apart, as separate domains. A hole that meets its own outer loop, or another hole of the
    same region, at a point pinches the region: refused, naming the point. Loops that cross or
    share a piece are left to :func:`~quadblock.geometry.build.domains_from_loops`, which
    names them.

    Returns
    -------
    list of Domain
        Largest first, named ``name`` (``name 1``, ``name 2``... when there are several).
    """
    tol = tolerance_of(loops) if loops else None
    found = _point_touches(loops, tol) if tol is not None else None
    if found is None:
        return domains_from_loops(loops, name=name, limits=limits)
    _, polygons, pairs, meets = found
    region = _region_of(polygons)
    for (i, j), meet in zip(pairs.tolist(), meets, strict=True):
        if region[i] == region[j]:
            raise InvalidGeometryError(
                f"{loops[i].label} meets {loops[j].label} at a point near"
                f" {format_point(meet.representative_point().coords[0])}: a hole that touches"
                " its outer loop or another hole pinches the region, which has no quad mesh"
                " (move them apart)"
            )
    # Regions that meet go to different calls: a greedy colouring of the touch graph.
    colour: dict[int, int] = {}
    neighbours: dict[int, set[int]] = {}
    for i, j in pairs.tolist():
        neighbours.setdefault(int(region[i]), set()).add(int(region[j]))
        neighbours.setdefault(int(region[j]), set()).add(int(region[i]))
    for r in sorted(set(region.tolist())):
        taken = {colour[n] for n in neighbours.get(r, ()) if n in colour}
        colour[r] = next(c for c in range(len(taken) + 1) if c not in taken)
    domains = []
    for c in sorted(set(colour.values())):
        group = [loop for loop, r in zip(loops, region.tolist(), strict=True) if colour[r] == c]
        domains.extend(domains_from_loops(group, name=name, limits=limits))
    domains.sort(key=lambda d: -d.area)
    names = (
        [name]
        if len(domains) == 1
        else [f"{name or 'region'} {k + 1}" for k in range(len(domains))]
    )
    return [replace(d, name=n, _tolerance=tol) for d, n in zip(domains, names, strict=True)]
