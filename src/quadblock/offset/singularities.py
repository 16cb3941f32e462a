"""Singularities of the inward-offset method (paper §6.1, eqs. 14-16 and 27-29).

The boundary is offset inward step after step (:mod:`quadblock.offset.curves`,
:mod:`quadblock.offset.loops`). Between two consecutive offsets ``R_i`` and ``R_i+1`` every
corner of either belongs to exactly one group of corresponding corners, and each group ``c``
holds ``dN_c`` singularities (eq. 16):

    dN_c = sum_{corners of R_i in c} (2 - n) - sum_{corners of R_i+1 in c} (2 - n) + 4 dchi_c

* **type 1** (eq. 27), one corner of ``R_i`` gives one corner of ``R_i+1`` (the parents of its
  two curves were neighbours): ``dN = n_i+1 - n_i``, placed at the midpoint of the two;
* **type 2** (eq. 28), ``k`` corners merge into one (the curves between them vanished, in a
  local invalid loop or because arcs shrank to nothing):
  ``dN = n_i+1 - sum n_i,j + 2 (k - 1)``, at the centroid of all of them;
* **type 3** (eq. 29), the corners of ``R_i+1`` on one global invalid loop (GIL) with the
  corners of ``R_i`` that went into it: ``dN = sum_i (2 - n) - sum_i+1 (2 - n) + 4``, the GIL
  raising chi by one. ``|dN| = 1``: at the centroid of the corners; ``|dN| = 2``: one at each
  corner of ``R_i+1``; more, and as many corners of the group that turn (``n != 2``, of
  ``R_i`` and ``R_i+1``): one at each of those (a hole near a corner of the domain, whose
  fronts meet the outer one on both sides of it at once).

The n of a join is eq. (3) raw (:attr:`OffsetLoop.corner_n`: 0 under 45°, which is how a
sharp corner's singularity is found), except on ``R_0``, the domain's own boundary, whose
corners take the domain's ``n = max(1, eq. 3)`` (:attr:`~quadblock.geometry.domain.Corner.n`):
a tip under 45° is the corner of one element, and its ``R_0 -> R_1`` type-1 group gives the
-1 that one element needs (``dN = 0 - 1``), next to the tip. A reflex corner past the mitre
limit is rounded (:mod:`quadblock.offset.curves`): its arc and the joins at its ends are one
corner, of the angle they turn by (:attr:`OffsetLoop.carried_angle`), counted at its first
join, so that it keeps its n as a mitred corner does; an arc cut by an invalid loop takes
the corner with it into that loop's group (:func:`_rounded_cut`).

Every corner is a join of two curves, smooth joins included (n = 2 adds nothing), so the groups
cover all corners and the sum over groups is eq. (14): ``N(R_i) - N(R_i+1)``. Offsetting stops
for a region whose bounding box (the smallest rotated rectangle) is narrower than ``h``, or
that vanishes in the next step; eq. (1) of that **last shape** gives the singularities at its
centre (§6.1); a last shape with holes has its centre on a hole, and its singularities go round
it, half-way across. The telescoped sum is therefore N_R of the domain, which is checked.

Every singularity lies in the auxiliary region it is counted in: the ring between ``R_i`` and
``R_i+1`` of its step (a centroid of corners round a hole, or deep in ``R_i+1``, is moved to the
nearest point of the ring), or its last shape.

Signs: +1 is a valence-5 node, -1 a valence-3 node. Every singularity has index +-1: a group
with ``|dN| >= 2`` places ``|dN|`` of them.

The offset step is ``step * h`` with ``step = 0.5`` by default: a corner event (an edge that
collapses, a region that splits) is then located within half an element.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from quadblock.errors import AttemptError, OptionError
from quadblock.geometry.domain import Domain
from quadblock.offset.curves import (
    LINE,
    OffsetLoop,
    loops_of_domain,
    raw_offset,
    rot90,
    unit_at,
)
from quadblock.offset.loops import (
    InvalidLoop,
    OffsetTolerance,
    check_chi,
    resolve,
)
from quadblock.singularity_model import Singularity
from quadblock.sizing import resolve_size

#: The offset step as a fraction of the target element size h.
DEFAULT_STEP = 0.5
#: Steps are longer than ``step * h`` by this fraction, so that boundaries a round number of
#: steps apart (a hole 0.1 from a side, steps of 0.05) never meet exactly at a step: a tangency
#: would pinch the region at a point, neither split nor whole.
STEP_NUDGE = 1e-6
#: Radius of the circle the singularities of a round last shape with dN <= -2 are spread on, in
#: units of the distance from its centre to the domain's boundary (0.4: an O-grid's inner
#: square for a disc, the medial-axis method's convention).
O_GRID_RADIUS = 0.4
#: The finest size the offsets are stepped at, as a fraction of the domain's diagonal. The
#: singularities belong to the block layout, not to the element size: the partition lines are
#: traced at no finer than diagonal / 500 either (``partition/trace.py``). Stepped at 0.5 h, a
#: 10^6-quad mesh of the Fig. 27 plate took 439 offset steps (4-5 s of CPU, against 14 steps
#: at 10^3 quads); at diagonal / 300 the default sizes (about diagonal / 30) are untouched.
FINEST_SIZE_RELATIVE = 1.0 / 300.0
#: Candidate directions closer than this (radians) are one.
_SAME_DIRECTION = math.radians(20.0)

SOURCES = {
    "type1": "offset-type1",
    "type2": "offset-type2",
    "type3": "offset-type3",
    "last": "offset-last",
}


@dataclass(frozen=True, eq=False)
class OffsetStep:
    """One offset ``R_i`` of the boundary: its loops, regions and the invalid loops removed.

    Attributes
    ----------
    index : int
        ``i``; 0 is the boundary itself.
    offset : float
        Distance from the boundary, ``i d``.
    loops : tuple of OffsetLoop
        The valid loops. Their rows are numbered in this order (``row_offsets``); the
        ``parent`` of a row refers to that numbering in step ``i - 1``.
    components : tuple of tuple of int
        Loops of each connected region, its outer loop first.
    invalid : tuple of InvalidLoop
        Invalid loops removed when this step was made from the previous one.
    """

    index: int
    offset: float
    loops: tuple[OffsetLoop, ...]
    components: tuple[tuple[int, ...], ...]
    invalid: tuple[InvalidLoop, ...] = ()

    @property
    def chi(self) -> int:
        """Euler characteristic of ``R_i``: regions minus holes."""
        return sum(2 - len(c) for c in self.components)

    @property
    def gils(self) -> tuple[InvalidLoop, ...]:
        """The global invalid loops of this step."""
        return tuple(v for v in self.invalid if v.is_global)

    @property
    def row_offsets(self) -> np.ndarray:
        """Number of the first row of each loop: ``(loops + 1,)`` int."""
        return np.cumsum([0] + [len(lp) for lp in self.loops])


@dataclass(frozen=True, eq=False)
class Correspondence:
    """A group of corresponding corners of ``R_i`` and ``R_i+1`` and its eq. (27)-(29) count.

    Attributes
    ----------
    step : int
        ``i + 1`` (for ``"last"``: the step of the last shape).
    kind : str
        ``"type1"``, ``"type2"``, ``"type3"`` or ``"last"``.
    before, after : (k, 2) and (l, 2) float
        The corners of ``R_i`` and of ``R_i+1``.
    before_n, after_n : (k,) and (l,) int
        Their n (eq. 3).
    chi_change : int
        The group's share of the change of chi (1 for a GIL; for a last shape, minus its chi).
    delta : int
        ``dN``: the sum of the indices of the singularities it holds.
    """

    step: int
    kind: str
    before: np.ndarray
    before_n: np.ndarray
    after: np.ndarray
    after_n: np.ndarray
    chi_change: int
    delta: int


@dataclass(frozen=True, eq=False)
class LastShape:
    """A region too small to offset again (or that would vanish): eq. (1) at its centre.

    Attributes
    ----------
    step : int
    loops : tuple of OffsetLoop
        Outer loop first.
    center : (float, float)
    chi : int
    delta : int
        Eq. (1) of the shape, ``sum (2 - n) - 4 chi``.
    """

    step: int
    loops: tuple[OffsetLoop, ...]
    center: tuple[float, float]
    chi: int
    delta: int


@dataclass(frozen=True, eq=False)
class OffsetPattern:
    """The successive inward offsets of a domain and what was found between them (§6).

    Attributes
    ----------
    domain : Domain
    size : float
        The target element size h.
    distance : float
        The offset step ``d``.
    steps : tuple of OffsetStep
        ``R_0`` (the boundary, other curves as biarcs), ``R_1``, ...
    correspondences : tuple of Correspondence
        Every group of types 2 and 3, and every group of type 1 with ``dN != 0``, then the last
        shapes.
    last_shapes : tuple of LastShape
    """

    domain: Domain
    size: float
    distance: float
    steps: tuple[OffsetStep, ...]
    correspondences: tuple[Correspondence, ...]
    last_shapes: tuple[LastShape, ...]

    @property
    def chi(self) -> tuple[int, ...]:
        """Euler characteristic of every step."""
        return tuple(s.chi for s in self.steps)

    @property
    def gils(self) -> tuple[InvalidLoop, ...]:
        """All global invalid loops, in step order."""
        return tuple(g for s in self.steps for g in s.gils)


# -- placing ------------------------------------------------------------------------------------


def _joins_n(loops: Sequence[OffsetLoop], boundary: bool) -> np.ndarray:
    """n at every join of ``loops``: eq. (3), or the domain's ``max(1, eq. 3)`` on ``R_0``.

    ``boundary`` says the loops are ``R_0``, the domain's own boundary (its biarc joins are
    smooth, n = 2, and its corners keep their angles), where a corner under 45° is meshed as
    one element (:attr:`~quadblock.geometry.domain.Corner.n`); intermediate offsets keep the
    raw eq. (3), 0 under 45° (§6).
    """
    n = np.concatenate([lp.corner_n for lp in loops])
    return np.maximum(n, 1) if boundary else n


@dataclass(frozen=True, eq=False)
class _Rows:
    """The rows of several loops, concatenated, with what placing singularities needs."""

    kind: np.ndarray
    start: np.ndarray
    tangent: np.ndarray
    center: np.ndarray
    radius: np.ndarray
    mid_angle: np.ndarray
    sweep: np.ndarray
    n: np.ndarray
    prev: np.ndarray
    parent: np.ndarray

    @classmethod
    def of(cls, loops: Sequence[OffsetLoop], boundary: bool = False) -> _Rows:
        """The rows of ``loops``; ``boundary``: they are ``R_0`` (:func:`_joins_n`)."""
        sizes = [len(lp) for lp in loops]
        base = np.cumsum([0, *sizes])
        prev = np.concatenate(
            [b + (np.arange(m) - 1) % max(m, 1) for b, m in zip(base[:-1], sizes, strict=True)]
        )

        def cat(name):
            return np.concatenate([getattr(lp, name) for lp in loops])

        return cls(
            cat("kind"),
            cat("start"),
            cat("start_tangent"),
            cat("center"),
            cat("radius"),
            np.concatenate([lp.start_angle + 0.5 * lp.sweep for lp in loops]),
            cat("sweep"),
            _joins_n(loops, boundary),
            prev,
            cat("parent"),
        )

    def toward(self, rows, point: np.ndarray) -> list[np.ndarray]:
        """Unit vectors from ``point`` perpendicular to each row, towards it (§6.2)."""
        out = []
        for k in rows:
            if self.kind[k] == LINE:
                t = self.tangent[k]
                foot = self.start[k] + float((point - self.start[k]) @ t) * t
                fallback = -rot90(t)
            else:
                v = point - self.center[k]
                norm = float(np.hypot(*v))
                inward = -np.sign(self.sweep[k]) * unit_at(self.mid_angle[k])
                fallback = -inward
                foot = self.center[k] + self.radius[k] * v / norm if norm > 0 else point
            v = foot - point
            norm = float(np.hypot(*v))
            out.append(v / norm if norm > 1e-12 else fallback)
        return out


def _distinct(directions: Sequence[np.ndarray]) -> tuple[tuple[float, float], ...]:
    """Directions with near-duplicates merged, at least two (the opposite of a lone one)."""
    kept: list[np.ndarray] = []
    for d in directions:
        if all(float(d @ k) < math.cos(_SAME_DIRECTION) for k in kept):
            kept.append(np.asarray(d, dtype=float))
    if len(kept) == 1:
        kept.append(-kept[0])
    kept.sort(key=lambda v: math.atan2(v[1], v[0]))
    return tuple((float(v[0]), float(v[1])) for v in kept)


def _spread(center: np.ndarray, count: int, radius: float, angle0: float) -> np.ndarray:
    """``count`` points on a circle about ``center``: ``(count, 2)`` float."""
    a = angle0 + 2.0 * math.pi * np.arange(count) / count
    return center + radius * unit_at(a)


# -- one step of one region ------------------------------------------------------------------------


@dataclass
class _Group:
    kind: str
    before: list[int]
    after: list[int]
    chi_change: int = 0


def _correspond(region, raws, res, step: int, distance: float, make):
    """Groups of corresponding corners of one region and its offset (§6.1, eqs. 27-29).

    Every join of ``region`` (``R_i``) and every corner of ``res`` (``R_i+1``) goes to exactly
    one group: a corner that is the offset of a join of the raw loops goes with the joins that
    join came from (one: type 1; several merged: type 2, :func:`_join_groups`); a corner where
    the raw loops cross goes with the invalid loop it touches, and so do the joins lying on that
    invalid loop (local: type 2, global: type 3, :func:`_invalid_groups`); the joins left go
    with the nearest corner or invalid loop (:func:`_attach_loose`).

    Returns
    -------
    correspondences : list of Correspondence
        Types 2 and 3, and type 1 with ``dN != 0``.
    singularities : list
    """
    before = _Rows.of(region, boundary=step == 1)
    after = _Rows.of(res.loops)
    chains = _JoinChains.of(region, raws)
    v_raw = np.concatenate(res.vertex_raw)
    v_inv = np.concatenate(res.vertex_invalid)
    # A rounded corner cut by an invalid loop goes with it, whole.
    moved = _rounded_cut(res.loops, v_raw, v_inv)
    joins = _join_groups(chains, v_raw, moved, n_before=before.n, n_after=after.n)
    groups = joins.groups
    by_invalid, loose_vertices = _invalid_groups(res, chains, v_raw, v_inv, moved)
    groups.extend(g for _, g in loose_vertices)
    used = np.zeros(chains.ptr.size - 1, bool)
    used[joins.used] = True
    loose = []
    for qq in np.flatnonzero(~used).tolist():
        j = int(res.join_invalid[qq])
        chain = chains.of_join(qq)
        if j >= 0:
            by_invalid[j].before.extend(chain)
        elif chain:
            loose.append((qq, chain))
    if loose:
        vertex_owner: dict[int, _Group | int] = {v: g for v, g in loose_vertices}
        for g in [*groups, *by_invalid.values()]:
            for v in g.after:
                vertex_owner.setdefault(v, g)
        # Type-1 corners with dN = 0 have no group yet: remember their one join.
        for b, v in joins.quiet:
            vertex_owner.setdefault(v, b)
        starts = np.concatenate([r.start for r in raws])[[qq for qq, _ in loose]]
        _attach_loose(loose, starts, vertex_owner, by_invalid, groups=groups, after=after, res=res)
    corrs, found = [], []
    keep_inside = _Inside(region, distance, res.loops, res.components)
    for g in groups + list(by_invalid.values()):
        corr, sing = _evaluate(g, before, after, step, distance, make, keep_inside)
        if corr.kind != "type1" or corr.delta != 0:
            corrs.append(corr)
        found.extend(sing)
    return corrs, found


@dataclass(frozen=True, eq=False)
class _JoinChains:
    """The source corners of every raw join, over all the raw loops of a region.

    ``ids[ptr[q]:ptr[q + 1]]`` are the corners of ``R_i`` that raw join ``q`` comes from.
    """

    ptr: np.ndarray
    ids: np.ndarray

    @classmethod
    def of(cls, region, raws) -> _JoinChains:
        ptr, ids = [0], []
        src_base = np.cumsum([0] + [len(lp) for lp in region])
        for i, raw in enumerate(raws):
            ptr.extend((raw.chain_ptr[1:] + ptr[-1]).tolist())
            ids.append(raw.chain + src_base[i])
        return cls(np.asarray(ptr), np.concatenate(ids) if ids else np.empty(0, np.int64))

    def of_join(self, q: int) -> list[int]:
        return self.ids[self.ptr[q] : self.ptr[q + 1]].tolist()


@dataclass(frozen=True, eq=False)
class _JoinGroups:
    """The groups of corners that are the offset of a raw join (type 1 and merged joins).

    ``used`` are the raw joins at a corner; ``quiet`` the ``(join, corner)`` pairs of type 1
    (one join, one corner), those with ``dN = 0`` among them having no group.
    """

    groups: list[_Group]
    used: np.ndarray
    quiet: list[tuple[int, int]]


def _join_groups(chains: _JoinChains, v_raw, moved, *, n_before, n_after) -> _JoinGroups:
    """Type 1 in bulk: one join to one corner, dN = n_i+1 - n_i (eq. 27); several joins to
    one corner make a group of their own."""
    ptr, ids = chains.ptr, chains.ids
    a_idx = np.flatnonzero(v_raw >= 0)
    q_all = v_raw[a_idx]
    held = np.isin(a_idx, list(moved))
    a_idx, q = a_idx[~held], q_all[~held]
    count = ptr[q + 1] - ptr[q]
    single = count == 1
    b_single = ids[ptr[q[single]]]
    delta = n_after[a_idx[single]] - n_before[b_single]
    groups = [
        _Group("type1", [int(b)], [int(v)])
        for b, v, dn in zip(b_single, a_idx[single], delta, strict=True)
        if dn != 0
    ]
    groups.extend(
        _Group("", ids[ptr[qq] : ptr[qq + 1]].tolist(), [int(v)])
        for qq, v in zip(q[~single], a_idx[~single], strict=True)
    )
    quiet = list(zip(b_single.tolist(), a_idx[single].tolist(), strict=True))
    return _JoinGroups(groups, q_all, quiet)


def _invalid_groups(res, chains: _JoinChains, v_raw, v_inv, moved):
    """One group per invalid loop, with the corners that touch it, and a group of its own for
    each corner at neither a join nor an invalid loop.

    Returns
    -------
    by_invalid : dict of int to _Group
    loose_vertices : list of (int, _Group)
    """
    by_invalid = {
        j: _Group("type3" if inv.is_global or inv.chi_change else "", [], [], inv.chi_change)
        for j, inv in enumerate(res.invalid)
    }
    loose_vertices = []
    for v, j in moved.items():
        by_invalid[j].after.append(v)
        if v_raw[v] >= 0:
            by_invalid[j].before.extend(chains.of_join(int(v_raw[v])))
    for v in np.flatnonzero((v_raw < 0) & (v_inv >= 0)):
        if int(v) not in moved:
            by_invalid[int(v_inv[v])].after.append(int(v))
    for v in np.flatnonzero((v_raw < 0) & (v_inv < 0)):
        if int(v) in moved:
            continue
        loose_vertices.append((int(v), _Group("", [], [int(v)])))
    return by_invalid, loose_vertices


def _attach_loose(loose, starts, vertex_owner, by_invalid, *, groups, after, res) -> None:
    """Joins on no invalid loop and at no corner (an edge that shrank to a point exactly at
    this step) go with the nearest corner or invalid loop (``groups`` and ``vertex_owner``
    are updated in place)."""
    owners: list[tuple[int, _Group | int]] = []
    points = []
    for v, owner in vertex_owner.items():
        points.append(after.start[v])
        owners.append((v, owner))
    for j, inv in enumerate(res.invalid):
        for ring in inv.rings:
            points.extend(ring)
            owners.extend([(-1, by_invalid[j])] * len(ring))
    at = np.asarray(points)
    nearest = [int(np.argmin(np.hypot(*(at - p).T))) for p in starts]
    for (_, chain), k in zip(loose, nearest, strict=True):
        v, g = owners[k]
        if not isinstance(g, _Group):
            # A type-1 corner that takes more joins is a type-2 group after all.
            g = _Group("", [g], [v])
            groups.append(g)
            vertex_owner[v] = g
            owners[k] = (v, g)
        elif g.kind == "type1":
            g.kind = ""
        g.before.extend(chain)


def _rounded_cut(loops: Sequence[OffsetLoop], v_raw, v_inv) -> dict[int, int]:
    """Rounded corners of ``R_i+1`` cut by an invalid loop: ``{corner: invalid loop}``.

    A rounded corner (:attr:`OffsetLoop.carried_angle`) is its run of rounded rows and the
    joins at both ends; its n is counted at the join where the run starts. When a join
    further along the run is a crossing on an invalid loop (the arc cut by it), the corner
    changed there: it goes with that invalid loop, not as a type 1 of its first join, as
    the mitred corner it stands for would have gone into the invalid loop whole. Corners are
    numbered over all ``loops``; ``v_raw``, ``v_inv`` are those of the Resolution.
    """
    out: dict[int, int] = {}
    base = 0
    for lp in loops:
        m = len(lp)
        rounded = lp.is_rounded
        if rounded.any() and not rounded.all():
            for k in np.flatnonzero(rounded & ~np.roll(rounded, 1)).tolist():
                j = k
                while rounded[j % m]:
                    a = base + (j + 1) % m
                    if v_raw[a] < 0 and v_inv[a] >= 0:
                        out[base + k] = int(v_inv[a])
                        break
                    j += 1
        base += m
    return out


class _Inside:
    """Moves a point into the auxiliary region it belongs to (built when first needed).

    The region is the one before the offset, ``R_i`` (the ``region`` loops), less the one
    after, ``R_i+1`` (``after``, with its ``components``), when given: the ring of the step,
    where eqs. (27)-(29) count the singularities. The midpoint or centroid of the corners of
    a group lies there as long as the step is small against the shape; corners around a hole
    (a GIL that closes round it, a hole's corner met within one step) can put it on the hole,
    or deep into ``R_i+1``. A point is kept when it lies in ``R_i`` (off its boundary) and not
    deeper than ``d / 2`` into ``R_i+1`` (the corners of ``R_i+1`` themselves, where eq. (29)
    puts two, are kept); otherwise it goes to the nearest point of that ring, at least
    ``d / 4`` inside ``R_i``. The points a group of several singularities is spread to around
    its (moved) centroid need only lie in ``R_i``.
    """

    def __init__(self, region, distance: float, after=None, components=None):
        self.region, self.distance = region, distance
        self.after, self.components = after, components
        # Shapely geometries, built on the first call (shapely has no type information).
        self.polygon: Any = None
        self.deep: Any = None

    def _build(self) -> None:
        from shapely.geometry import Polygon

        d, dev = self.distance, 1e-3 * self.distance
        rings = [lp.sample(dev) for lp in self.region]
        self.polygon = Polygon(rings[0], rings[1:])
        self.holes = [Polygon(r).exterior for r in rings[1:]]
        shrunk = self.polygon.buffer(-0.25 * d)
        self.shrunk = shrunk if not shrunk.is_empty else self.polygon
        self.target = self.shrunk
        self.deep = None
        if self.after:
            parts = []
            for comp in self.components or (tuple(range(len(self.after))),):
                inner = [self.after[j].sample(dev) for j in comp]
                parts.append(Polygon(inner[0], inner[1:]))
            deep = _union(parts, 1e-3 * dev).buffer(-0.5 * d)
            if not deep.is_empty:
                self.deep = deep
                ring = self.target.difference(deep)
                if not ring.is_empty:
                    self.target = ring

    def __call__(self, point: np.ndarray, ring: bool = True) -> np.ndarray:
        """``point``, or the nearest point of the ring (``ring``) or of ``R_i``."""
        from shapely.geometry import Point
        from shapely.ops import nearest_points

        if self.polygon is None:
            self._build()
        p = Point(point)
        margin = 1e-3 * self.distance
        deep = self.deep if ring else None
        if (
            self.polygon.contains(p)
            and self.polygon.exterior.distance(p) > margin
            and all(h.distance(p) > margin for h in self.holes)
            and (deep is None or not deep.contains(p))
        ):
            return point
        q = nearest_points(self.target if ring else self.shrunk, p)[0]
        return np.array([q.x, q.y])


def _union(parts, grid: float):
    """The union of the polygons ``parts``, robustly.

    Offset loops can cross themselves a little: the parts are made valid first. GEOS's
    floating-point overlay can still meet a topology conflict (arc-star+holes 120: "side
    location conflict"); the union is then made again snapped to a ``grid`` far below the
    sampling (snap-rounding, which does not fail that way). What still fails is an attempt
    that did not work.
    """
    import shapely

    valid = shapely.make_valid(parts)
    try:
        return shapely.union_all(valid)
    except shapely.errors.GEOSException:
        pass
    try:
        snapped = shapely.make_valid(shapely.set_precision(valid, grid))
        return shapely.union_all(snapped, grid_size=grid)
    except shapely.errors.GEOSException as exc:
        raise AttemptError(f"offset: the offset region could not be formed ({exc})") from exc


def _evaluate(group, before: _Rows, after: _Rows, step: int, distance: float, make, inside):
    """Eqs. (27)-(29) for one group, and the singularities it holds (§6.1)."""
    b = np.array(sorted(set(group.before)), dtype=np.int64)
    v = np.array(group.after, dtype=np.int64)
    bpts, bn = before.start[b].reshape(-1, 2), before.n[b]
    apts, an = after.start[v].reshape(-1, 2), after.n[v]
    delta = int((2 - bn).sum() - (2 - an).sum() + 4 * group.chi_change)
    kind = group.kind or ("type1" if len(bn) <= 1 and len(an) == 1 else "type2")
    corr = Correspondence(step, kind, bpts, bn, apts, an, group.chi_change, delta)
    if delta == 0:
        return corr, []
    # The curves bounding the corners before the offset (§6.2): both curves at each join of
    # R_i, and the curves of R_i the curves at each corner of R_i+1 came from.
    bounding = set(b.tolist()) | set(before.prev[b].tolist())
    bounding |= set(after.parent[v].tolist()) | set(after.parent[after.prev[v]].tolist())
    rows = sorted(bounding)
    if kind == "type1" and len(bpts) == 1 and len(apts) == 1:
        where = 0.5 * (bpts[0] + apts[0])
    else:
        where = np.vstack([bpts, apts]).mean(axis=0)
    count, sign = abs(delta), int(np.sign(delta))
    if count == 1:
        places = [inside(where)]
    elif kind == "type3" and len(apts) == count:
        places = [inside(p) for p in apts]
    elif kind == "type3" and int((bn != 2).sum() + (an != 2).sum()) == count:
        # As many as the group's corners that turn (n != 2), before and after: one at each.
        # Spread round their centroid, they bunched where the corners were far apart
        # (plate+circle 94: a hole near a corner, whose fronts meet below and beside it at
        # once; three +1s 0.04 apart in a 16-cornered face, where the corners are 3 h apart).
        places = [inside(p) for p in np.vstack([bpts[bn != 2], apts[an != 2]])]
    else:
        # Several about one place: the place in the ring, the spread in R_i.
        spread = _spread(inside(where), count, 0.5 * distance, math.pi / 4)
        places = [inside(p, ring=False) for p in spread]
    return corr, [
        make(p, sign, SOURCES[kind], step, _distinct(before.toward(rows, p))) for p in places
    ]


def _polygon(region: Sequence[OffsetLoop], tol: OffsetTolerance):
    from shapely.geometry import Polygon

    rings = [lp.sample(tol.sample) for lp in region]
    return Polygon(rings[0], rings[1:])


def _too_small(region: Sequence[OffsetLoop], size: float, tol: OffsetTolerance) -> bool:
    """The paper's stop (§6.1): the bounding box (smallest rotated rectangle) narrower than h."""
    import shapely

    box = shapely.oriented_envelope(shapely.multipoints(region[0].sample(tol.sample)))
    xy = shapely.get_coordinates(box)
    if len(xy) < 4:
        return True
    sides = np.hypot(*np.diff(xy[:3], axis=0).T)
    return float(sides.min()) < size


def _last_shape(region, step, size, boundary_loops, tol, make):
    """Eq. (1) of a last shape and its singularities at its centre (§6.1).

    One at the centre (its centroid, or the centre of its largest inscribed circle when the
    centroid is out of it); more spread: on an O-grid's inner square for a round shape, along
    the long axis of an elongated one, round the ring of one with holes (:func:`_around_ring`).
    """
    import shapely

    chi = 2 - len(region)
    n = _joins_n(region, boundary=step == 0)
    delta = int((2 - n).sum() - 4 * chi)
    poly = _polygon(region, tol)
    centre = poly.centroid
    if not poly.contains(centre):
        centre = shapely.maximum_inscribed_circle(poly, tol.sample).centroid
    c = np.array([centre.x, centre.y])
    shape = LastShape(step, tuple(region), (float(c[0]), float(c[1])), chi, delta)
    if delta == 0:
        return shape, []
    flat = _Rows.of(region, boundary=step == 0)
    count, sign = abs(delta), int(np.sign(delta))
    if count == 1:
        return shape, [
            make(c, sign, SOURCES["last"], step, _distinct(flat.toward(range(len(flat.n)), c)))
        ]
    box = shapely.get_coordinates(shapely.oriented_envelope(poly))[:3]
    sides = np.diff(box, axis=0)
    lengths = np.hypot(*sides.T)
    axis = sides[int(np.argmax(lengths))] / max(float(lengths.max()), 1e-300)
    round_shape = chi == 1 and delta < 0 and lengths.max() <= 1.2 * lengths.min()
    if chi <= 0:
        # A ring (or more holes): its centre is on a hole. Round it instead.
        places = _around_ring(region, poly, n, count, sign)
        inside = _Inside(region, 0.1 * _mean_width(poly))
        places = np.array([inside(p) for p in places])
    elif round_shape:
        # A round last shape: the corners of an O-grid's inner square (for -4), at 0.4 of the
        # distance to the boundary, as the medial-axis method places them in a disc.
        rho = min(lp.distance(c) for lp in boundary_loops)
        places = _spread(c, count, O_GRID_RADIUS * rho, math.pi / 4)
    else:
        # Otherwise along its long axis, over its length (at least h / 2).
        along = (np.arange(count) + 0.5) / count - 0.5
        places = c + max(float(lengths.max()), 0.5 * size) * along[:, None] * axis
        inside = _Inside(region, 0.1 * float(lengths.min()))
        places = np.array([inside(p) for p in places])
        round_shape = False
    found = []
    for j, p in enumerate(places):
        near = [places[(j + 1) % count] - p, places[j - 1] - p]
        dirs = [v / float(np.hypot(*v)) for v in near if float(np.hypot(*v)) > 0]
        if round_shape:
            # The O-grid's spokes: out to the boundary, and along the square's sides.
            dirs.insert(0, (p - c) / max(float(np.hypot(*(p - c))), 1e-300))
        else:
            dirs = flat.toward(range(len(flat.n)), p) + dirs
        found.append(make(p, sign, SOURCES["last"], step, _distinct(dirs)))
    return shape, found


def _mean_width(poly) -> float:
    """``2 area / perimeter`` of a polygon: the width of a ring or a strip."""
    return 2.0 * float(poly.area) / max(float(poly.length), 1e-300)


def _around_ring(region, poly, n: np.ndarray, count: int, sign: int) -> np.ndarray:
    """Places for ``count`` singularities of sign ``sign`` in a last shape with holes.

    Eq. (1) at the centre of the shape, as for a disc (§6.1), has no centre to go to: the
    ring's is on its hole. The singularities are spread round the ring instead, each
    half-way across it: at the corners that call for them when there are exactly ``count``
    of those (``2 - n`` of the sign of the count: a square ring round a round hole, whose
    four corners each want a valence-5 node), otherwise evenly along its outer loop.

    Returns
    -------
    places : (count, 2) float
    """
    import shapely

    loops = np.repeat(np.arange(len(region)), [len(lp) for lp in region])
    corners = np.concatenate([lp.start for lp in region])
    wanted = np.flatnonzero(np.sign(2 - n) == sign)
    if wanted.size == count:
        starts, owners = corners[wanted], loops[wanted]
    else:
        outer = poly.exterior
        at = shapely.line_interpolate_point(
            outer, (np.arange(count) + 0.5) / count, normalized=True
        )
        starts, owners = shapely.get_coordinates(at), np.zeros(count, np.int64)
    rings = [poly.exterior, *poly.interiors]
    places = []
    for p, k in zip(starts, owners, strict=True):
        others = shapely.union_all([r for j, r in enumerate(rings) if j != k])
        q = shapely.get_coordinates(shapely.shortest_line(shapely.Point(p), others))[-1]
        places.append(0.5 * (p + q))
    return np.array(places).reshape(-1, 2)


def _singularity(point, index, source, source_id, radii) -> Singularity:
    return Singularity(
        (float(point[0]), float(point[1])), int(index), source, int(source_id), radii
    )


def offset_singularities(
    domain: Domain, size: float, *, step: float = DEFAULT_STEP
) -> tuple[tuple, OffsetPattern]:
    """The singularities of ``domain`` by the inward-offset method (§6, §6.1).

    Parameters
    ----------
    domain : Domain
    size : float
        Target element size h; the offsets are stepped as for a size of at least
        :data:`FINEST_SIZE_RELATIVE` of the diagonal (the layout does not depend on finer h).
    step : float, optional
        Offset step as a fraction of h (default 0.5): every step offsets by ``step * size``.

    Returns
    -------
    singularities : tuple of quadblock.singularity_model.Singularity
        Sources ``"offset-type1"``, ``"offset-type2"``, ``"offset-type3"`` (``source_id``: the
        step ``i + 1`` whose offset revealed them) and ``"offset-last"`` (``source_id``: the
        step of the last shape); ``radii`` are unit vectors perpendicular to the bounding
        curves of the previous offset, towards them (§6.2).
    pattern : OffsetPattern
        The offsets of every step, their GILs and chi.

    Raises
    ------
    OptionError
        A size or step that is not a positive number (step at most 1).
    InternalError
        If chi after a step is not what the GILs predict, or the indices do not add up to
        N_R of eq. (1) (a bug).

    Examples
    --------
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (triangle,) = domains_from_dict({"outer": [[0, 0], [2, 0], [1, 1.7320508]]})
    >>> found, pattern = offset_singularities(triangle, 0.1)
    >>> [(s.index, s.source) for s in found], pattern.chi[:2]
    ([(-1, 'offset-last')], (1, 1))
    """
    size = resolve_size(domain, size, within_domain=False)
    if not (0 < step <= 1):
        raise OptionError(f"step must be in (0, 1] (a fraction of h), got {step}")
    size = max(size, FINEST_SIZE_RELATIVE * domain.tolerance.diagonal)

    tol = OffsetTolerance.of(domain)
    distance = step * size * (1.0 + STEP_NUDGE)
    loops0 = loops_of_domain(domain, tol.sample)
    n0 = _joins_n(loops0, boundary=True)
    if int((2 - n0).sum()) - 4 * domain.chi != domain.n_r:
        raise AttemptError(
            f"offset: the biarc boundary of {domain.name or 'the domain'} changed eq. (1)"
        )
    steps = [OffsetStep(0, 0.0, loops0, (tuple(range(len(loops0))),))]
    regions: list[list[OffsetLoop]] = [list(loops0)]
    bases = [0]
    walk = _Walk(loops0, size, distance, tol)
    limit = math.ceil(domain.tolerance.diagonal / distance) + 8
    i = 0
    while regions:
        if i > limit:
            raise AttemptError(f"offset: still offsetting after {i} steps of {distance:g}")
        new_regions, invalid = _offset_regions(walk, regions, bases, i)
        if new_regions:
            offset_step, bases = _step_of(new_regions, invalid, i + 1, distance)
            steps.append(offset_step)
        regions = new_regions
        i += 1
    total = sum(s.index for s in walk.found)
    if total != domain.n_r:
        raise AttemptError(
            f"offset: the singularities of {domain.name or 'the domain'} sum to {total}, "
            f"but eq. (1) gives N_R = {domain.n_r}"
        )
    pattern = OffsetPattern(
        domain, size, distance, tuple(steps), tuple(walk.corrs), tuple(walk.lasts)
    )
    return tuple(walk.found), pattern


@dataclass(frozen=True, eq=False)
class _Walk:
    """What the offset steps share, and what they find (the lists grow step by step)."""

    loops0: tuple[OffsetLoop, ...]
    size: float
    distance: float
    tol: OffsetTolerance
    found: list = field(default_factory=list)
    corrs: list[Correspondence] = field(default_factory=list)
    lasts: list[LastShape] = field(default_factory=list)


def _offset_regions(walk: _Walk, regions, bases, i: int):
    """Offset every region of ``R_i`` once (§6.1): ``(regions of R_i+1, invalid loops)``.

    A region that vanishes gives its last shape; the others their correspondences.
    """
    distance, tol = walk.distance, walk.tol
    new_regions: list[list[OffsetLoop]] = []
    invalid: list[InvalidLoop] = []
    for region, base in zip(regions, bases, strict=True):
        res = None
        if not _too_small(region, walk.size, tol):
            raws = [raw_offset(lp, distance, tol.merge) for lp in region]
            res = resolve(raws, region, distance, tol, i + 1)
        if res is None:
            shape, sing = _last_shape(region, i, walk.size, walk.loops0, tol, _singularity)
            walk.lasts.append(shape)
            walk.corrs.append(
                Correspondence(
                    i,
                    "last",
                    np.concatenate([lp.start for lp in region]),
                    _joins_n(region, boundary=i == 0),
                    np.empty((0, 2)),
                    np.empty(0, np.int64),
                    -shape.chi,
                    shape.delta,
                )
            )
            walk.found.extend(sing)
            continue
        check_chi(2 - len(region), res, region[0].start[0], i + 1)
        step_corrs, sing = _correspond(region, raws, res, i + 1, distance, _singularity)
        walk.corrs.extend(step_corrs)
        walk.found.extend(sing)
        invalid.extend(res.invalid)
        loops = [replace(lp, parent=lp.parent + base) for lp in res.loops]
        new_regions.extend([loops[j] for j in comp] for comp in res.components)
    return new_regions, invalid


def _step_of(new_regions, invalid, index: int, distance: float):
    """``(OffsetStep, bases)``: the step ``R_index`` of ``new_regions``, and the first row of
    each region in its numbering."""
    all_loops: list[OffsetLoop] = []
    comps = []
    for region in new_regions:
        comps.append(tuple(range(len(all_loops), len(all_loops) + len(region))))
        all_loops.extend(region)
    offset_step = OffsetStep(
        index, index * distance, tuple(all_loops), tuple(comps), tuple(invalid)
    )
    bases = list(np.cumsum([0] + [sum(len(lp) for lp in r) for r in new_regions])[:-1])
    return offset_step, bases
