"""Seeded families of generated domains, shared by tests/test_generated.py and
bench/bench_robustness.py (which describes the families).

:func:`shape` gives the JSON domain dict of one ``(family, seed)``, always the same shape;
:func:`shapes` the first ``n`` of a family. :func:`check_mesh` is what the tests assert of
every mesh, on top of the validation :func:`quadblock.mesh` does itself.

:data:`ARC_FAMILIES` are star polygons whose edges bulge in or out as circular arcs, with
holes or not (tests/test_boundary_fidelity.py, bench/bench_wrong_meshes.py), and
:func:`fidelity` judges a mesh of any of these dicts against its exact lines and arcs without
using quadblock (issue 19: a mesh that lost an arc under one chord passed every check).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import count, islice

import numpy as np

from canonical import circle
from corpus.make_corpus import random_polygon

FAMILIES = ("star", "star+holes", "plate+circle", "rectilinear", "rect+holes")
FAMILY_KEY = {name: k for k, name in enumerate(FAMILIES)}  # decorrelates the families' rngs


def _ring(geom) -> list:
    return [[float(x), float(y)] for x, y in geom.exterior.coords[:-1]]


def _rectilinear(rng, holes: int) -> dict:
    from shapely.geometry import box
    from shapely.ops import unary_union

    while True:
        k = int(rng.integers(2, 6))
        x0, y0 = rng.integers(0, 9, (2, k))
        w, h = rng.integers(2, 7, (2, k))
        union = unary_union([box(*c) for c in zip(x0, y0, x0 + w, y0 + h, strict=True)])
        if union.geom_type != "Polygon" or union.interiors:
            continue
        union = union.simplify(0)
        if not holes:
            return {"outer": _ring(union)}
        inner, placed = union.buffer(-0.8, join_style="mitre"), []
        for _ in range(200):
            if len(placed) == holes:
                break
            a = np.round(rng.uniform(0, 14, 2) * 2) / 2
            hole = box(*a, *(a + np.round(rng.uniform(0.5, 3.0, 2) * 2) / 2))
            if inner.contains(hole) and all(hole.distance(p) >= 1.6 for p in placed):
                placed.append(hole)
        if placed:
            return {"outer": _ring(union), "holes": [_ring(p) for p in placed]}


def shape(family: str, seed: int) -> dict:
    """The JSON domain dict of one shape: ``family`` and ``seed`` fix it."""
    if family == "star":
        return {"outer": random_polygon(seed)[0]}
    if family == "star+holes":
        outer, holes = random_polygon(seed)
        return {"outer": outer, "holes": holes}
    if family in ARC_FAMILIES:
        return _arc_shape(seed, with_holes=family == "arc-star+holes")
    rng = np.random.default_rng([FAMILY_KEY[family], seed])
    if family == "plate+circle":
        w, h = rng.uniform(2, 4), rng.uniform(1, 2)
        r = rng.uniform(0.1, 0.35) * h
        c = rng.uniform(r + 0.1 * h, [w - r - 0.1 * h, h - r - 0.1 * h])
        return {"outer": [[0, 0], [w, 0], [w, h], [0, h]], "holes": [circle(c, r, ccw=False)]}
    return _rectilinear(rng, holes=0 if family == "rectilinear" else int(rng.integers(1, 3)))


def shapes(family: str, n: int) -> list[tuple[int, dict]]:
    """The first ``n`` (seed, shape) of ``family``; a family with holes skips seeds without."""
    holed = family.endswith("+holes")
    seeds = count() if holed else range(n)
    pairs = ((seed, shape(family, seed)) for seed in seeds)
    return list(islice((p for p in pairs if not holed or p[1]["holes"]), n))


def check_mesh(domain, result) -> None:
    """The checks of tests/test_corpus.py::test_mesh: a non-empty all-quad mesh with no
    inverted element, interior valences summing to N_R (eq. 1) and elements in every block."""
    q = result.quality
    assert result.quads.shape[1] == 4 and len(result.quads) > 0
    assert q.summary()["inverted"] == 0
    assert int((q.valence[q.interior] - 4).sum()) == domain.n_r
    assert len(np.unique(result.block_ids)) == len(result.layout.blocks)


# -- polygons whose edges partly bulge as circular arcs (issue 19.2) ---------------------------

ARC_FAMILIES = ("arc-star", "arc-star+holes")
FAMILY_KEY.update({name: len(FAMILIES) + k for k, name in enumerate(ARC_FAMILIES)})
#: Diagonal / this is the smallest radius of a bulge: at the benchmarks' h = diagonal / 30 an
#: arc is then at least 3 h in radius, so that a mesh of size h is within 0.5 % of the
#: diagonal of it (the sagitta of a 1.5 h chord on a 3 h radius is 0.3 % of the diagonal).
ARC_RADIUS_DIVISOR = 10.0


def arc_between(p0, p1, sweep: float) -> dict:
    """The JSON ``arc`` from ``p0`` to ``p1`` turning by ``sweep`` radians (signed, CCW > 0).

    It bulges to the right of ``p0 -> p1`` for a positive sweep: out of a counter-clockwise
    loop. The sagitta is ``|p1 - p0| tan(|sweep| / 4) / 2``.
    """
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    chord = p1 - p0
    c = float(np.hypot(*chord))
    radius = c / (2.0 * np.sin(abs(sweep) / 2.0))
    left = np.array([-chord[1], chord[0]]) / c
    center = 0.5 * (p0 + p1) + np.sign(sweep) * radius * np.cos(sweep / 2.0) * left
    start = np.degrees(np.arctan2(*(p0 - center)[::-1]))
    return {
        "type": "arc",
        "center": center.tolist(),
        "radius": float(radius),
        "start_deg": float(start),
        "sweep_deg": float(np.degrees(sweep)),
    }


def _bulged(rng, ring, *, fraction: float, max_sweep: float, min_radius: float, inward: bool):
    """``ring`` (CCW) as curves, each edge an arc with probability ``fraction``."""
    p = np.asarray(ring, dtype=float)
    curves = []
    for a, b in zip(p, np.roll(p, -1, axis=0), strict=True):
        c = float(np.hypot(*(b - a)))
        # The sweep of a radius-min_radius arc on this chord is the largest allowed.
        limit = 2.0 * np.arcsin(min(1.0, c / (2.0 * min_radius)))
        top = min(max_sweep, limit)
        if rng.uniform() < fraction and top > np.radians(10.0):
            sweep = rng.uniform(np.radians(10.0), top)
            sign = -1.0 if inward and rng.uniform() < 0.4 else 1.0
            curves.append(arc_between(a, b, sign * sweep))
        else:
            curves.append({"type": "line", "points": [a.tolist(), b.tolist()]})
    return {"curves": curves}


def _ccw(ring) -> list:
    p = np.asarray(ring, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return ring if np.dot(x, np.roll(y, -1)) > np.dot(np.roll(x, -1), y) else ring[::-1]


def _arc_shape(seed: int, with_holes: bool) -> dict:
    """A star polygon (random_polygon) with bulging arc edges, and its convex holes likewise."""
    from shapely.geometry import Polygon

    family = "arc-star+holes" if with_holes else "arc-star"
    rng = np.random.default_rng([FAMILY_KEY[family], seed])
    outer, holes = random_polygon(seed)
    outer = _ccw(outer)
    diagonal = float(np.hypot(*np.ptp(np.asarray(outer), axis=0)))
    min_radius = diagonal / ARC_RADIUS_DIVISOR
    for _ in range(20):
        loop = _bulged(
            rng, outer, fraction=0.6, max_sweep=np.radians(150), min_radius=min_radius, inward=True
        )
        region = Polygon(sample_loop(loop))
        if region.is_valid and region.buffer(-0.02 * diagonal).geom_type == "Polygon":
            break
    else:
        loop = {"polygon": outer}
        region = Polygon(outer)
    if not with_holes:
        return {"outer": loop}
    inner, placed, loops = region.buffer(-0.8), [], []
    for ring in holes:
        ring = _ccw(ring)
        for hole in (
            _bulged(
                rng,
                ring,
                fraction=0.7,
                max_sweep=np.radians(90),
                min_radius=min_radius,
                inward=False,
            ),
            {"polygon": ring},
        ):
            shape = Polygon(sample_loop(hole))
            if inner.contains(shape) and all(shape.distance(p) >= 1.6 for p in placed):
                placed.append(shape)
                loops.append(hole)
                break
    return {"outer": loop, "holes": loops}


def sample_loop(loop, per_curve: int = 64) -> np.ndarray:
    """A JSON loop (a list of points, ``{"polygon"}`` or ``{"curves"}`` of lines and arcs) as
    ``(m, 2)`` points, ``per_curve`` per curve, from the formulas alone."""
    if isinstance(loop, list):
        return np.asarray(loop, dtype=float)
    if "polygon" in loop:
        return np.asarray(loop["polygon"], dtype=float)
    out = []
    for c in loop["curves"]:
        if c["type"] == "line":
            a, b = np.asarray(c["points"], dtype=float)
            out.append(a + (b - a) * (np.arange(per_curve) / per_curve)[:, None])
            continue
        sweep = np.radians(c.get("sweep_deg", 360.0 if c.get("ccw", True) else -360.0))
        a = np.radians(c.get("start_deg", 0.0)) + sweep * np.arange(per_curve) / per_curve
        out.append(np.asarray(c["center"]) + c["radius"] * np.stack([np.cos(a), np.sin(a)], 1))
    return np.concatenate(out)


# -- an independent check of a mesh against the exact curves (issue 19.2) --------------------
# Nothing of quadblock is used: the areas and distances come from the JSON dict's own lines,
# arcs and circles, the mesh's boundary from its quads, the mesh's area from shapely.

#: A mesh is wrong when its area is off by more than this fraction of the domain's, or its
#: boundary lies farther than this fraction of the diagonal from the true curves (issue 19).
WRONG_RELATIVE = 5e-3


def _curves(loop) -> list[dict]:
    if isinstance(loop, dict) and "curves" in loop:
        return loop["curves"]
    p = sample_loop(loop)
    return [
        {"type": "line", "points": [a.tolist(), b.tolist()]}
        for a, b in zip(p, np.roll(p, -1, 0), strict=True)
    ]


def _arc(c) -> tuple[np.ndarray, float, float, float]:
    sweep = c.get("sweep_deg", 360.0 if c.get("ccw", True) else -360.0)
    return (
        np.asarray(c["center"], float),
        float(c["radius"]),
        np.radians(c.get("start_deg", 0.0)),
        np.radians(sweep),
    )


def _loop_area(loop) -> float:
    """Signed area by Green's theorem on the exact lines and arcs."""
    total = 0.0
    for c in _curves(loop):
        if c["type"] == "line":
            (x0, y0), (x1, y1) = c["points"]
            total += 0.5 * (x0 * y1 - x1 * y0)
            continue
        (cx, cy), r, a0, sweep = _arc(c)
        a1 = a0 + sweep
        total += 0.5 * (
            r * r * sweep + r * (cx * (np.sin(a1) - np.sin(a0)) - cy * (np.cos(a1) - np.cos(a0)))
        )
    return total


def exact_area(data: dict) -> float:
    """The area of a JSON domain of lines, arcs and circles, exactly."""
    return abs(_loop_area(data["outer"])) - sum(abs(_loop_area(h)) for h in data.get("holes", []))


def _distance_to_curve(points: np.ndarray, c: dict) -> np.ndarray:
    if c["type"] == "line":
        a, b = (np.asarray(p, float) for p in c["points"])
        t = np.clip(((points - a) @ (b - a)) / max(float((b - a) @ (b - a)), 1e-300), 0, 1)
        return np.linalg.norm(points - (a + t[:, None] * (b - a)), axis=1)
    center, r, a0, sweep = _arc(c)
    d = points - center
    # Is the direction of the point within the arc's angular range?
    along = np.mod((np.arctan2(d[:, 1], d[:, 0]) - a0) * np.sign(sweep), 2 * np.pi)
    inside = along <= abs(sweep)
    ends = center + r * np.array(
        [[np.cos(a0), np.sin(a0)], [np.cos(a0 + sweep), np.sin(a0 + sweep)]]
    )
    to_ends = np.linalg.norm(points[:, None, :] - ends[None], axis=2).min(axis=1)
    return np.where(inside, np.abs(np.linalg.norm(d, axis=1) - r), to_ends)


@dataclass(frozen=True)
class Fidelity:
    """How far a mesh is from its exact domain, relative: ``area`` to the domain's area,
    ``boundary`` (the two-sided distance between the mesh's boundary and the curves) to the
    diagonal of the bounding box."""

    area: float
    boundary: float

    @property
    def wrong(self) -> bool:
        return self.area > WRONG_RELATIVE or self.boundary > WRONG_RELATIVE


def fidelity(data: dict, points, quads) -> Fidelity:
    """Compare a mesh (``points (n, 2)``, ``quads (m, 4)``) with the exact domain ``data``."""
    import shapely

    points, quads = np.asarray(points, float), np.asarray(quads, int)
    loops = [data["outer"], *data.get("holes", [])]
    curves = [c for loop in loops for c in _curves(loop)]
    dense = np.concatenate([sample_loop({"curves": _curves(loop)}, 256) for loop in loops])
    diagonal = float(np.hypot(*np.ptp(dense, axis=0)))
    cells = shapely.polygons(points[quads])
    area = float(shapely.union_all(cells).area)
    want = exact_area(data)
    # Boundary edges: the edges of exactly one quad.
    edges = np.stack([quads, np.roll(quads, -1, axis=1)], axis=2).reshape(-1, 2)
    key, counts = np.unique(np.sort(edges, axis=1), axis=0, return_counts=True)
    boundary = key[counts == 1]
    t = np.linspace(0.0, 1.0, 9)[:, None, None]
    on_edges = (points[boundary[:, 0]] * (1 - t) + points[boundary[:, 1]] * t).reshape(-1, 2)
    mesh_to_curves = np.min([_distance_to_curve(on_edges, c) for c in curves], axis=0).max()
    lines = shapely.multilinestrings(points[boundary])
    curves_to_mesh = shapely.distance(shapely.points(dense), lines).max()
    return Fidelity(abs(area - want) / want, max(mesh_to_curves, curves_to_mesh) / diagonal)
