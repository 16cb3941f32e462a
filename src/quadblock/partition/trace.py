"""Partition lines from singularities and concave corners (paper §5.2, §6.2).

Two phases (docs/partition.md tells the whole story):

1. **Trajectories.** From every singularity and every concave corner (n - 1 directions of its
   fitted cross) a streamline of a cross field is traced, all lines together, one midpoint
   step at a time (:func:`_trace_many`): at each step a line keeps the cross direction
   closest to its heading. The field is the smooth one of :mod:`.harmonic`, whose own
   separatrices give a singularity's arms, or the paper's nearest-boundary cross of
   :mod:`.crossfield` ("follow the medial radius or go perpendicular to it", along or across
   the offset curves), whose arms at a singularity are the ideal star fitted to the medial
   radii (Fig. 11). A line stops at the boundary, or at another source it runs into along one
   of that source's arms; each arm takes one arriving line (Fig. 29: two would bound a
   degenerate block), the others are traced again past it.
2. **Motorcycle graph.** All lines grow at the same speed from time 0; a line that reaches a
   point another line passed earlier stops there (a T-junction). Ties go to the lower index.
   Lines that join two sources are there from the start: the others stop on them.

In the nearest-boundary field two singularities whose arms point at each other are joined by a
straight line before any tracing (Fig. 29a/b): traced, such a line may slide off the medial
axis and circle a hole instead (Fig. 27b). The smooth field carries it without that.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadblock.errors import AttemptError, format_point
from quadblock.geometry.domain import Domain
from quadblock.partition.crossfield import (
    BoundaryIndex,
    CrossField,
    closest_cross_direction,
    fitted_cross_angle,
)
from quadblock.tolerance import NEAR_MISS_RELATIVE, NEAR_MISS_SIZES, ORBIT_PASS_TIE

#: Kinds of line end.
SOURCE_SINGULARITY = "singularity"
SOURCE_CORNER = "corner"
#: A cut from a boundary point (``ref`` is the boundary segment id); it ends like a landing.
SOURCE_BOUNDARY = "boundary"
END_BOUNDARY = "boundary"
END_JUNCTION = "junction"


@dataclass(frozen=True)
class Endpoint:
    """Where a partition line starts or ends.

    ``kind`` is ``"singularity"`` or ``"corner"`` (``ref`` indexes the singularity or the
    domain corner), ``"boundary"`` (``ref`` is the boundary segment id of the landing point)
    or ``"junction"`` (``ref`` is the line it ends on, ``at`` the arc length along that line).
    """

    kind: str
    ref: int
    point: tuple[float, float]
    at: float = 0.0


@dataclass(frozen=True, eq=False)
class PartitionLine:
    """A traced partition line: a polyline ``points`` ((k, 2) float) from ``start`` to ``end``."""

    points: np.ndarray
    start: Endpoint
    end: Endpoint

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Source:
    """A point partition lines start from, with the unit directions of its arms."""

    kind: str
    ref: int
    point: tuple[float, float]
    directions: tuple[tuple[float, float], ...]


def _angle(v) -> float:
    return math.atan2(v[1], v[0])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


#: Medial radii closer than this (degrees, chained) are one direction: the feet of a vertex
#: on a sampled curve fan out over its samples.
RADIUS_CLUSTER_DEG = 25.0


def _clustered(radii: list[np.ndarray]) -> list[np.ndarray]:
    """Merge radii whose directions are within :data:`RADIUS_CLUSTER_DEG` (single linkage)."""
    if len(radii) < 2:
        return radii
    angles = sorted(_angle(r) for r in radii)
    gaps = np.diff([*angles, angles[0] + 2 * math.pi])
    limit = math.radians(RADIUS_CLUSTER_DEG)
    if np.all(gaps < limit):
        return radii
    # Start after the widest gap so that no cluster wraps round.
    first = (int(np.argmax(gaps)) + 1) % len(angles)
    order = angles[first:] + [a + 2 * math.pi for a in angles[:first]]
    clusters, current = [], [order[0]]
    for a in order[1:]:
        if a - current[-1] < limit:
            current.append(a)
        else:
            clusters.append(current)
            current = [a]
    clusters.append(current)
    out = []
    for c in clusters:
        v = np.array([np.cos(c).sum(), np.sin(c).sum()])
        out.append(v / np.hypot(*v))
    return out


def _best_spread(angles: np.ndarray, count: int) -> list[float] | None:
    """The ``count`` of ``angles`` whose smallest circular gap is largest (None if too few)."""
    from itertools import combinations

    if len(angles) < count or len(angles) > 12:
        return None
    best, best_gap = None, -1.0
    for subset in combinations(sorted(angles), count):
        gaps = np.diff([*subset, subset[0] + 2 * math.pi])
        if gaps.min() > best_gap:
            best, best_gap = list(subset), float(gaps.min())
    # A spread this uneven is no star: fall back to fitting one.
    return best if best_gap > 0.5 * (2 * math.pi / count) else None


def singularity_arms(
    point, index: int, radii, boundary: BoundaryIndex, radii_reach_boundary: bool = True
) -> list[np.ndarray]:
    """Start directions at a singularity (§5.2, Fig. 11).

    Where the singularity has at least ``4 + index`` distinct medial radii (a medial vertex)
    and ``radii_reach_boundary``, the arms are the radii that spread most evenly: each runs
    straight to its own boundary foot. Otherwise the ideal star of ``4 + index`` equal angles
    is rotated to minimise the largest angle between a medial radius and its nearest arm, and
    each arm is snapped to the nearest candidate direction: a medial radius, its
    perpendicular, or the bisector of two.
    """
    count = 4 + index
    radii = _clustered([np.asarray(r, float) / max(np.hypot(*r), 1e-300) for r in radii])
    if not radii:
        phi = float(boundary.cross_angle([point])[0])
        radii = [np.array([math.cos(phi), math.sin(phi)])]
    # Only medial radii run straight to a boundary foot; the offset method's directions
    # (normals of the previous offset's curves, or spokes round its last shape) do not.
    spread = (
        _best_spread(np.array([_angle(r) for r in radii]), count) if radii_reach_boundary else None
    )
    if spread is not None:
        return [np.array([math.cos(a), math.sin(a)]) for a in spread]
    radius_angles = np.array([_angle(r) for r in radii])
    sector = 2 * math.pi / count
    best, best_rotation = math.inf, 0.0
    for rotation in np.linspace(0, sector, 361, endpoint=False):
        offsets = np.mod(radius_angles - rotation + sector / 2, sector) - sector / 2
        worst = float(np.max(np.abs(offsets)))
        if worst < best - 1e-12:
            best, best_rotation = worst, rotation
    ideal = [best_rotation + k * sector for k in range(count)]
    found: list[float] = []
    for a in radius_angles:
        found.extend([a, a + math.pi / 2, a - math.pi / 2])
    for i in range(len(radius_angles)):
        for j in range(i + 1, len(radius_angles)):
            mid = _angle(radii[i] + radii[j]) if np.hypot(*(radii[i] + radii[j])) > 1e-9 else None
            if mid is not None:
                found.extend([mid, mid + math.pi])
    candidates = np.array(found)
    arms: list[np.ndarray] = []
    taken: list[float] = []
    # Assign each ideal arm its closest free candidate, best matches first.
    pairs = sorted(
        (abs(_wrap(c - a)), k, m) for k, a in enumerate(ideal) for m, c in enumerate(candidates)
    )
    chosen: dict[int, float] = {}
    for gap, k, m in pairs:
        # Snapping further than a sixth of a sector would spoil the star's even split (a -1
        # with arms at 90/180/90 degrees makes a three-cornered block).
        if k in chosen or gap > sector / 6:
            continue
        c = candidates[m]
        if any(abs(_wrap(c - t)) < 1e-6 for t in taken):
            continue
        chosen[k] = c
        taken.append(c)
    for k, a in enumerate(ideal):
        c = chosen.get(k, a)
        arms.append(np.array([math.cos(c), math.sin(c)]))
    return arms


def corner_arms(domain: Domain, corner_index: int) -> list[np.ndarray]:
    """The ``n - 1`` directions of a concave corner's cross that split it into n parts."""
    corner = domain.corners[corner_index]
    loop = domain.loops[corner.loop]
    outgoing = loop.curves[corner.curve].start_tangent
    phi = fitted_cross_angle(domain, corner)
    start = _angle(outgoing)
    arms = []
    for k in range(1, corner.n):
        # Counter-clockwise from the outgoing edge lies the domain (it is on the left).
        ideal = start + k * corner.angle / corner.n
        arms.append(closest_cross_direction(phi, np.array([math.cos(ideal), math.sin(ideal)])))
    return arms


def _segment_hits(p, q, a, b):
    """Parameters (s along p->q, u along a->b) of crossings of p->q with segments a->b."""
    d = q - p
    e = b - a
    denom = d[0] * e[:, 1] - d[1] * e[:, 0]
    w = a - p
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / denom
        u = (w[:, 0] * d[1] - w[:, 1] * d[0]) / denom
    ok = (np.abs(denom) > 1e-300) & (s >= 0) & (s <= 1) & (u >= 0) & (u <= 1)
    return s, u, ok


@dataclass
class _Trajectory:
    source: int
    arm: int
    points: list
    end: Endpoint | None = None
    end_source: int | None = None
    #: The arm of ``end_source`` it arrived along, and how badly it missed that arm.
    end_arm: int | None = None
    offset: float = 0.0

    @property
    def arrival(self) -> tuple[int, int] | None:
        """``(source, arm)`` where the line ended, None when it did not end on an arm."""
        if self.end_source is None or self.end_arm is None:
            return None
        return self.end_source, self.end_arm


def _closest_cross_directions(phi: np.ndarray, headings: np.ndarray) -> np.ndarray:
    """Per row, the direction ``phi + k pi/2`` closest to ``headings`` (unit, ``(k, 2)``)."""
    h = np.arctan2(headings[:, 1], headings[:, 0])
    a = phi + np.round((h - phi) / (math.pi / 2)) * (math.pi / 2)
    return np.column_stack([np.cos(a), np.sin(a)])


@dataclass(frozen=True, eq=False)
class _Tracing:
    """How :func:`_trace_many` traces the lines of :func:`trace_partition_lines`.

    Attributes
    ----------
    boundary : BoundaryIndex
    field : object with ``cross_angle(points)``
        The cross field the lines follow.
    step : float
        The tracing step.
    snap : float
        A line ends at a source it passes this close to, along one of the source's arms...
    snap_radius : (n_sources,) float
        ...or within this source's own radius, where it is larger.
    max_length : float
        A line still running after this length is left unfinished.
    """

    boundary: BoundaryIndex
    field: CrossField
    step: float
    snap: float
    snap_radius: np.ndarray
    max_length: float


def _tracing(
    domain: Domain,
    sources: Sequence[Source],
    size: float,
    *,
    boundary: BoundaryIndex,
    field: CrossField,
    snap_relative: float,
    corner_snap: float,
) -> _Tracing:
    """The :class:`_Tracing` of :func:`trace_partition_lines`' options."""
    diag = domain.tolerance.diagonal
    # The field is resolved to about diag / 250 (harmonic.FIELD_SPACING_MIN): a step much
    # finer than that costs time and gains nothing, however small h is.
    step = max(min(size / 4, diag / 150), diag / 500)
    snap = max(1.5 * step, 0.2 * size)
    # A line passing a source within a fair fraction of that source's distance to the
    # boundary is meant to reach it: the streamlines of two arms never meet exactly.
    snap_radius = snap_relative * boundary.distance([s.point for s in sources])
    # Two concave corners whose arms head for each other are one line: traced, the arms run
    # side by side and bound a sliver no interval count fits (Fig. 29c; the mouth of a 'Q'
    # tail). A line passing such a corner within ``corner_snap`` h, along its arm, ends there.
    snap_radius = np.where(
        [s.kind == SOURCE_CORNER for s in sources],
        np.maximum(snap_radius, corner_snap * size),
        snap_radius,
    )
    return _Tracing(boundary, field, step, snap, snap_radius, 2 * diag)


@dataclass(frozen=True, eq=False)
class _Targets:
    """The sources a line may end at -- every one but boundary cuts -- arms padded to one count.

    Attributes
    ----------
    index : (t,) int
        The source of each target.
    points : (t, 2) float
    arms : (t, m, 2) float
        The arm directions, zero past a target's own count.
    has : (t, m) bool
        Which of ``arms`` the target has.
    reach : (t,) float
        How close a line must pass to end there.
    """

    index: np.ndarray
    points: np.ndarray
    arms: np.ndarray
    has: np.ndarray
    reach: np.ndarray

    @classmethod
    def of(cls, sources: Sequence[Source], tracing: _Tracing) -> _Targets:
        targets = np.array([i for i, o in enumerate(sources) if o.kind != SOURCE_BOUNDARY], int)
        points = np.array([sources[i].point for i in targets], dtype=float).reshape(-1, 2)
        arms = max([len(sources[i].directions) for i in targets], default=0)
        t_arms = np.zeros((len(targets), arms, 2))
        t_has = np.zeros((len(targets), arms), bool)
        for j, i in enumerate(targets):
            d = np.asarray(sources[i].directions, float).reshape(-1, 2)
            t_arms[j, : len(d)], t_has[j, : len(d)] = d, True
        if len(targets):
            reach = np.maximum(tracing.snap, tracing.snap_radius[targets])
        else:
            reach = np.zeros(0)
        return cls(targets, points, t_arms, t_has, reach)

    def blocked(self, keys: Sequence[tuple[int, int]], excluded: dict) -> np.ndarray:
        """``(n_keys, t, m)`` bool: the target arms each line may not end on (its own source's,
        and those ``excluded`` for it)."""
        arms = self.arms.shape[1]
        blocked = np.zeros((len(keys), len(self.index), arms), bool)
        column = {int(i): j for j, i in enumerate(self.index)}
        for row, key in enumerate(keys):
            for k, m in excluded.get(key, ()):
                if k in column and m < arms:
                    blocked[row, column[k], m] = True
            if key[0] in column:
                blocked[row, column[key[0]], :] = True
        return blocked


class _Tracer:
    """The lines of :func:`_trace_many` as they grow: their trajectories, which still run."""

    def __init__(
        self,
        keys: Sequence[tuple[int, int]],
        sources: Sequence[Source],
        tracing: _Tracing,
        excluded: dict,
    ):
        n = len(keys)
        self.sources, self.tracing = sources, tracing
        self.traj = [_Trajectory(k, arm, [np.array(sources[k].point, float)]) for k, arm in keys]
        self.p = np.array([sources[k].point for k, _ in keys], dtype=float).reshape(n, 2)
        self.heading = np.array(
            [sources[k].directions[arm] for k, arm in keys], dtype=float
        ).reshape(n, 2)
        self.targets = _Targets.of(sources, tracing)
        self.blocked = self.targets.blocked(keys, excluded)
        kinds = (SOURCE_CORNER, SOURCE_BOUNDARY)
        self.skip_start = np.array([sources[k].kind in kinds for k, _ in keys])
        self.running = np.ones(n, bool)
        self.travelled = 0.0
        self.direction = self.heading.copy()

    def step(self) -> None:
        """Move every running line one step (the midpoint rule), ending those that arrive."""
        step, field = self.tracing.step, self.tracing.field
        rows = np.flatnonzero(self.running)
        pr = self.p[rows]
        if self.travelled > 0:
            d = _closest_cross_directions(field.cross_angle(pr), self.heading[rows])
            mid = pr + 0.5 * step * d
            self.direction[rows] = _closest_cross_directions(field.cross_angle(mid), d)
        dr = self.direction[rows]
        q = pr + step * dr
        if len(self.targets.index):
            self._arrive(rows, pr, dr)
        self._cross_boundary(rows, pr, q)
        for r in np.flatnonzero(self.running[rows]):
            self.traj[rows[r]].points.append(q[r])
        moved = rows[self.running[rows]]
        self.heading[moved] = self.direction[moved]
        self.p[moved] = q[self.running[rows]]
        self.travelled += step

    def _arrive(self, rows: np.ndarray, pr: np.ndarray, dr: np.ndarray) -> None:
        """End the lines with another source straight ahead, along one of its free arms."""
        tg, step = self.targets, self.tracing.step
        rel = tg.points[None, :, :] - pr[:, None, :]
        along = np.einsum("rtd,rd->rt", rel, dr)
        off = np.abs(rel[..., 0] * dr[:, None, 1] - rel[..., 1] * dr[:, None, 0])
        fits = np.where(tg.has[None], -np.einsum("tmd,rd->rtm", tg.arms, dr), -np.inf)
        best = np.argmax(fits, axis=2)
        fit = np.take_along_axis(fits, best[..., None], axis=2)[..., 0]
        free = ~np.take_along_axis(self.blocked[rows], best[..., None], axis=2)[..., 0]
        hit = (
            (along >= 0)
            & (along <= step + tg.reach[None])
            & (off <= tg.reach[None])
            & (np.hypot(rel[..., 0], rel[..., 1]) <= step + tg.reach[None])
            & (fit > _ARRIVAL_COS)
            & free
        )
        for r in np.flatnonzero(hit.any(axis=1)):
            j = int(np.argmax(hit[r]))
            row, k, m = rows[r], int(tg.index[j]), int(best[r, j])
            o = tg.points[j]
            t = self.traj[row]
            _bend_onto(t.points, o, 3 * tg.reach[j])
            src = self.sources[k]
            t.end = Endpoint(src.kind, src.ref, (float(o[0]), float(o[1])))
            t.end_source, t.end_arm = k, m
            # How badly it misses the arm: sideways (in reaches) and in direction.
            t.offset = off[r, j] / max(tg.reach[j], 1e-300) + 2.0 * (1.0 - fit[r, j])
            self.running[row] = False

    def _cross_boundary(self, rows: np.ndarray, pr: np.ndarray, q: np.ndarray) -> None:
        """End the lines that cross the boundary this step, at their first crossing."""
        boundary = self.tracing.boundary
        segs = boundary.segments
        near = self.running[rows] & (boundary.distance(pr) <= 2 * self.tracing.step)
        if not near.any():
            return
        idx = np.flatnonzero(near)
        which, seg = boundary.meeting(pr[idx], q[idx])
        first: dict[int, tuple[float, int]] = {}
        for w, g in zip(which, seg, strict=True):
            r = idx[w]
            sv, _, ok = _segment_hits(pr[r], q[r], segs[g : g + 1, 0], segs[g : g + 1, 1])
            at_start = self.travelled == 0 and self.skip_start[rows[r]] and sv[0] <= 1e-6
            if not ok[0] or at_start:
                continue
            if r not in first or sv[0] < first[r][0]:
                first[r] = (float(sv[0]), int(g))
        for r, (sv, g) in first.items():
            row = rows[r]
            spot = pr[r] + sv * (q[r] - pr[r])
            self.traj[row].points.append(spot)
            self.traj[row].end = Endpoint(END_BOUNDARY, g, (float(spot[0]), float(spot[1])))
            self.running[row] = False


def _trace_many(
    keys: Sequence[tuple[int, int]],
    sources: Sequence[Source],
    tracing: _Tracing,
    excluded: dict | None = None,
) -> dict[tuple[int, int], _Trajectory]:
    """Trace the arms ``keys`` (``(source, arm)``) together, one step of all at a time.

    Each line starts along its arm (at the source the field is singular), then follows the
    cross direction closest to its heading, by the midpoint rule. It ends at another source
    it runs into along one of that source's arms (not one in ``excluded[key]``), at its first
    crossing of the boundary, or unfinished after ``max_length`` (the motorcycle graph must
    then cut it on another line). The field and the boundary are queried for every running
    line at once, so the cost is a few vectorised calls per step.
    """
    tracer = _Tracer(keys, sources, tracing, excluded or {})
    while tracer.travelled < tracing.max_length and tracer.running.any():
        tracer.step()
    return dict(zip(keys, tracer.traj, strict=True))


def _bend_onto(points: list, target: np.ndarray, span: float) -> None:
    """End the polyline ``points`` at ``target``, shifting its last ``span`` of length.

    The shift grows linearly from 0 to the whole gap, so the line arrives along the way it
    was going (a kink would turn a sector at a singularity into two block corners).
    """
    pts = np.asarray(points, dtype=float)
    gap = target - pts[-1]
    back = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts[::-1], axis=0), axis=1))])
    weight = np.clip(1.0 - back / max(span, 1e-300), 0.0, 1.0)[::-1]
    # The start stays where it is: it is the source of the line.
    weight[0] = 0.0
    shifted = pts + weight[:, None] * gap[None, :]
    points[:] = list(shifted)
    if np.hypot(*(target - shifted[-1])) > 0:
        points.append(np.asarray(target, dtype=float))


#: A line may end at another source only along one of that source's arms, within 50 degrees.
_ARRIVAL_COS = math.cos(math.radians(50))

#: Two singularities whose arms point at each other within this angle are joined directly.
DIRECT_JOIN_DEG = 30.0


def _direct_connections(sources: Sequence[Source], polygon) -> list[tuple[int, int, int, int]]:
    """Arm pairs of two singularities that point at each other: join them by a straight line.

    A line leaving a singularity along the medial axis towards another one follows the axis
    (rule 3 of §5.2); traced as a streamline it may slide off the axis and circle a hole
    instead (the spiral of the paper's Fig. 27b). Joining such pairs directly is the paper's
    own treatment of Fig. 29a/b. Pairs are taken best first; each arm joins at most once.
    """
    limit = math.cos(math.radians(DIRECT_JOIN_DEG))
    pairs = []
    singular = [k for k, s in enumerate(sources) if s.kind == SOURCE_SINGULARITY]
    for x, i in enumerate(singular):
        for j in singular[x + 1 :]:
            a_pt, b_pt = np.asarray(sources[i].point), np.asarray(sources[j].point)
            chord = b_pt - a_pt
            length = float(np.hypot(*chord))
            if length == 0:
                continue
            u = chord / length
            for a, da in enumerate(sources[i].directions):
                for b, db in enumerate(sources[j].directions):
                    fit = min(float(np.dot(da, u)), float(-np.dot(db, u)))
                    if fit > limit:
                        pairs.append((-fit, length, i, a, j, b))
    pairs.sort()
    used, chosen = set(), []
    for _, _, i, a, j, b in pairs:
        if (i, a) in used or (j, b) in used:
            continue
        if not _inside(polygon, [sources[i].point, sources[j].point]):
            continue
        used |= {(i, a), (j, b)}
        chosen.append((i, a, j, b))
    return chosen


def _closest_pass(points: np.ndarray, target: np.ndarray) -> tuple[int, float, np.ndarray]:
    """``(index, distance, heading)`` of the polyline's vertex closest to ``target``."""
    gaps = np.hypot(*(points - target).T)
    # Not the first vertex: that is the line's own source.
    k = int(np.argmin(gaps[1:])) + 1 if len(points) > 1 else 0
    d = points[k] - points[k - 1] if k > 0 else np.zeros(2)
    return k, float(gaps[k]), d / max(float(np.hypot(*d)), 1e-300)


def _blended(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A polyline from ``a[0]`` to ``b[-1]`` that leaves along ``a`` and arrives along ``b``.

    Both are resampled at the same arc-length fractions and mixed with a smoothstep weight
    (0 at the start, 1 at the end, flat at both), so the line keeps each source's arm.
    """

    def at(points, fractions):
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
        s = fractions * cum[-1]
        return np.column_stack([np.interp(s, cum, points[:, 0]), np.interp(s, cum, points[:, 1])])

    t = np.linspace(0.0, 1.0, max(len(a), len(b), 2))
    w = (t * t * (3.0 - 2.0 * t))[:, None]
    return (1.0 - w) * at(a, t) + w * at(b, t)


def _join_near_misses(
    traced: dict, sources: Sequence[Source], polygon, claimed: set, size: float
) -> dict:
    """Join pairs of unfinished lines that each pass the other's singularity along its arm.

    Two arms of two sources that face each other are one separatrix; traced from both ends,
    the two streamlines run side by side and each misses the other's source by a fraction of
    the distance (:data:`~quadblock.tolerance.NEAR_MISS_RELATIVE`, at most
    :data:`~quadblock.tolerance.NEAR_MISS_SIZES` ``size``), ending as T-junctions
    beside it: the strip between them is a sliver and the ring it belongs to has a chord
    that does not close (issue 11). One line, the two blended, replaces them: it leaves the
    first source along its arm and arrives at the second along the other arm, so both
    valences stay. Pairs are taken closest first; arms already claimed are left alone.
    """
    free = [
        key
        for key, t in traced.items()
        # Only singularities: a concave corner's arms run straight along its edges, and two
        # that pass each other's corners bound a block (rectilinear seed 9, blended: min SJ
        # 1.0 -> 0.757).
        if t.end_source is None
        and key not in claimed
        and sources[key[0]].kind == SOURCE_SINGULARITY
    ]
    pairs = []
    for x, ka in enumerate(free):
        for kb in free[x + 1 :]:
            if ka[0] == kb[0]:
                continue
            sa, sb = (np.asarray(sources[k[0]].point, float) for k in (ka, kb))
            separation = float(np.hypot(*(sb - sa)))
            pa, pb = (np.asarray(traced[k].points, float) for k in (ka, kb))
            ia, da, ha = _closest_pass(pa, sb)
            ib, db, hb = _closest_pass(pb, sa)
            arm_a, arm_b = sources[ka[0]].directions[ka[1]], sources[kb[0]].directions[kb[1]]
            # Each must pass the other source and go on: a line that lands on the boundary
            # short of a source was not meant for it (part_bracket.dxf).
            if (
                separation > 0
                and ia < len(pa) - 1
                and ib < len(pb) - 1
                and max(da, db) <= min(NEAR_MISS_RELATIVE * separation, NEAR_MISS_SIZES * size)
                and -float(np.dot(ha, arm_b)) > _ARRIVAL_COS
                and -float(np.dot(hb, arm_a)) > _ARRIVAL_COS
            ):
                pairs.append(((da + db) / separation, ka, kb, ia, ib))
    pairs.sort()
    used = set()
    for _, ka, kb, ia, ib in pairs:
        if ka in used or kb in used:
            continue
        a, b = np.asarray(traced[ka].points, float), np.asarray(traced[kb].points, float)
        line = _blended(a[: ia + 1], b[: ib + 1][::-1])
        line[0], line[-1] = a[0], b[0]
        if not _inside(polygon, line):
            continue
        used |= {ka, kb}
        src = sources[kb[0]]
        t = traced[ka]
        t.points = list(line)
        t.end = Endpoint(src.kind, src.ref, (float(src.point[0]), float(src.point[1])))
        t.end_source, t.end_arm = kb
        del traced[kb]
    return traced


def _first_arrival(points: np.ndarray, source: Source, reach: float) -> tuple[int, int] | None:
    """``(vertex, arm)`` where the polyline first comes within ``reach`` of ``source``
    heading in along one of its arms (the closest vertex of that approach), or None."""
    gaps = np.hypot(*(points - np.asarray(source.point, float)).T)
    near = np.flatnonzero(gaps[1:-1] <= reach) + 1
    if not len(near):
        return None
    # The approach is the run of near vertices that starts at the first one.
    run = near[: int(np.argmax(np.diff(np.append(near, near[-1] + 2)) > 1)) + 1]
    k = int(run[np.argmin(gaps[run])])
    heading = points[k] - points[k - 1]
    heading = heading / max(float(np.hypot(*heading)), 1e-300)
    fits = -np.asarray(source.directions, float).reshape(-1, 2) @ heading
    m = int(np.argmax(fits))
    return (k, m) if fits[m] > _ARRIVAL_COS else None


def _orbit_target(
    points: np.ndarray,
    origin: int,
    sources: Sequence[Source],
    *,
    excluded: set,
    held: set,
    size: float,
) -> tuple[int, int, int] | None:
    """``(vertex, source, arm)`` of the singularity the orbit ``points`` from source
    ``origin`` was meant for, when another line holds that arm (``held``); None when it
    passes none along an arm not ``excluded``, or the arm is free: then its own line runs
    back along the orbit, and the orbit is left to :func:`_join_near_misses` and the
    motorcycle graph, as before the rule (which otherwise acted on about half the
    plate+circle seeds by each method). A concave corner's arm is taken free or held: its
    own line runs straight into the boundary, never back along the orbit, and no near-miss
    join takes a corner (the 'Q' glyph: the orbit of one tail corner passes the other 1.58 h
    off, along the arm that corner sends into the tail; one line across the tail's mouth).

    Of the passes within the near-miss distance, those about as close as the closest
    (:data:`~quadblock.tolerance.ORBIT_PASS_TIE`) are taken in order along the line: the first
    is the one it was meant for, and past it the line only runs on beside the arm it should
    have taken (plate+circle 69 by ma: two passes at 0.29 and 0.29 of the reach; bent onto
    the second, a held arm, the line ran 0.6 h by the first, whose arm stub made a
    3-cornered face; the first's arm is free, so the near-miss join takes the orbit).
    A pass much looser than the closest is the line running by, not arriving
    (part_keyhole_plate.dxf by ma: 0.97 of the reach, 2 h off, before one at 0.49).
    """
    passes = []
    for k, src in enumerate(sources):
        if k == origin or src.kind == SOURCE_BOUNDARY:
            continue
        separation = float(np.hypot(*(np.asarray(src.point, float) - points[0])))
        reach = min(NEAR_MISS_RELATIVE * separation, NEAR_MISS_SIZES * size)
        found = _first_arrival(points, src, reach)
        if found is not None and (k, found[1]) not in excluded:
            miss = float(np.hypot(*(points[found[0]] - src.point))) / reach
            passes.append((found[0], miss, k, found[1]))
    if not passes:
        return None
    closest = min(miss for _, miss, _, _ in passes)
    vertex, _, k, m = min(p for p in passes if p[1] <= ORBIT_PASS_TIE * closest)
    return (vertex, k, m) if (k, m) in held or sources[k].kind == SOURCE_CORNER else None


def _orbit_arrivals(traced: dict, sources: Sequence[Source], excluded: dict, size: float) -> list:
    """End each orbit at the first singularity or concave corner it passes along an arm;
    return the lines to trace again.

    A source's line that reaches neither a source nor the boundary circles a hole (the
    smooth field runs round it). Its arm's separatrix was meant for a singularity it passes
    within the near-miss distance (:data:`~quadblock.tolerance.NEAR_MISS_SIZES` h, at most
    :data:`~quadblock.tolerance.NEAR_MISS_RELATIVE` of the distance), but a line from a
    third source holds that arm; cut where it crosses another line, the orbit ends as a
    T-junction on the hole's radial line beside that singularity, and the ring round the
    hole has a chord that does not close (part_keyhole_plate.dxf by ma). The orbit takes
    the arm: it is bent onto the singularity, the arm's own trajectory is dropped, and the
    line that held the arm is traced again past it.
    """
    retrace = []
    for key, t in list(traced.items()):
        if t.end is not None or sources[key[0]].kind == SOURCE_BOUNDARY:
            continue
        points = np.asarray(t.points, float)
        held = {u.arrival for other, u in traced.items() if other != key}
        found = _orbit_target(points, key[0], sources, excluded=excluded[key], held=held, size=size)
        if found is None:
            continue
        vertex, k, m = found
        target = np.asarray(sources[k].point, float)
        gap = float(np.hypot(*(points[vertex] - target)))
        t.points = list(points[: vertex + 1])
        _bend_onto(t.points, target, 3 * gap)
        t.end = Endpoint(sources[k].kind, sources[k].ref, (float(target[0]), float(target[1])))
        t.end_source, t.end_arm, t.offset = k, m, 0.0
        traced.pop((k, m), None)
        for other, u in traced.items():
            if other != key and (u.end_source, u.end_arm) == (k, m):
                excluded[other].add((k, m))
                retrace.append(other)
    return retrace


def _inside(domain_polygon, points) -> bool:
    from shapely.geometry import LineString

    return domain_polygon.buffer(1e-9 * domain_polygon.length).covers(LineString(points))


def _motorcycle(
    trajectories: list[np.ndarray],
    merge_tol: float,
    near_source: float = 0.0,
    complete: Sequence[bool] = (),
):
    """Cut trajectories where they run into a line that passed there earlier.

    All crossings come from one spatial query over every segment (shapely's STRtree), so
    the cost grows with the number of crossings, not with the square of the segments.

    Returns, per trajectory, its cut length, and for a cut one ``(other, at_other)``.
    """
    import shapely

    cum = [
        np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(t, axis=0), axis=1))])
        for t in trajectories
    ]
    owner = np.concatenate([np.full(len(t) - 1, k) for k, t in enumerate(trajectories)])
    index = np.concatenate([np.arange(len(t) - 1) for t in trajectories])
    start = np.concatenate([t[:-1] for t in trajectories])
    end = np.concatenate([t[1:] for t in trajectories])
    geoms = shapely.linestrings(np.stack([start, end], axis=1))
    left, right = shapely.STRtree(geoms).query(geoms, predicate="intersects")
    keep = owner[left] != owner[right]
    events = []
    for p, q in zip(left[keep], right[keep], strict=True):
        s_, u_, ok = _segment_hits(start[p], end[p], start[q : q + 1], end[q : q + 1])
        if not ok[0]:
            continue
        a, i, b, j = int(owner[p]), int(index[p]), int(owner[q]), int(index[q])
        time_a = cum[a][i] + s_[0] * (cum[a][i + 1] - cum[a][i])
        time_b = cum[b][j] + u_[0] * (cum[b][j + 1] - cum[b][j])
        # Lines leaving one source touch at time 0: not a crash.
        if time_a <= merge_tol and time_b <= merge_tol:
            continue
        if complete and (complete[a] or complete[b]):
            # A line joining two sources is one separatrix of the field, there from the
            # start: the others stop on it (and of two such, the later one in the list).
            time_a, time_b = (0.0 if complete[a] else time_a), (0.0 if complete[b] else time_b)
            if time_a == time_b == 0.0:
                time_a = time_b = merge_tol * 2
        cut_at = cum[a][i] + s_[0] * (cum[a][i + 1] - cum[a][i])
        # Nor does a line arriving at a source crash into one leaving it, close to it.
        hit = start[p] + s_[0] * (end[p] - start[p])
        ta, tb = trajectories[a], trajectories[b]
        if near_source > 0 and (
            (np.hypot(*(hit - ta[-1])) <= near_source and np.hypot(*(tb[0] - ta[-1])) <= merge_tol)
            or (
                np.hypot(*(hit - tb[-1])) <= near_source
                and np.hypot(*(ta[0] - tb[-1])) <= merge_tol
            )
        ):
            continue
        at_b = cum[b][j] + u_[0] * (cum[b][j + 1] - cum[b][j])
        events.append((time_a, a, b, time_b, cut_at, at_b))
    events.sort()
    cut = [c[-1] for c in cum]
    crash: list[tuple[int, float] | None] = [None] * len(trajectories)
    for time_a, a, b, time_b, cut_at, at_b in events:
        if cut_at >= cut[a] - 1e-12 or at_b > cut[b] + 1e-12:
            continue
        if time_b > time_a or (time_b == time_a and b > a):
            continue
        cut[a] = cut_at
        crash[a] = (b, at_b)
    return cut, crash, cum


@dataclass(frozen=True, eq=False)
class _Graph:
    """The motorcycle graph of :func:`_graph`.

    Attributes
    ----------
    kept : list of _Trajectory
        The lines.
    arrays : list of (k, 2) float
        Their points.
    cut : list of float
        The length at which each line stops.
    crash : list of (int, float) or None
        Per line cut on another, ``(other, length along the other)``.
    cum : list of (k,) float
        The arc length at each point of each line.
    """

    kept: list
    arrays: list
    cut: list
    crash: list
    cum: list


def _graph(kept: list, back: dict, merge_tol: float, near_source: float) -> _Graph:
    """The motorcycle graph of ``kept``, no source left an arm short.

    A line from source to source that another such line cuts off (two separatrices that
    cross: the later one stops) no longer reaches its target, whose arm it had taken: the
    target's own trajectory along that arm (``back``, keyed by the line's ``id``; it was
    dropped as the same path backwards) comes back, and the graph is made again with the
    cut line ending where it was cut (star+holes seed 217, an arc-star's -1 singularity left
    with two lines).

    Returns the lines, with those that came back at the end, and :func:`_motorcycle`'s answer
    for them.
    """
    arrays = [np.asarray(t.points, dtype=float) for t in kept]
    complete = [t.end_source is not None for t in kept]
    cut, crash, cum = _motorcycle(arrays, merge_tol, near_source, complete)
    fixed = {
        k: crash[k]
        for k, t in enumerate(kept)
        if complete[k] and crash[k] is not None and id(t) in back
    }
    if not fixed:
        return _Graph(kept, arrays, cut, crash, cum)
    for k in fixed:
        arrays[k] = _truncate(arrays[k], cum[k], cut[k])
    restored = [back[id(kept[k])] for k in fixed]
    kept = [*kept, *restored]
    arrays += [np.asarray(t.points, dtype=float) for t in restored]
    complete += [False] * len(restored)
    cut, crash, cum = _motorcycle(arrays, merge_tol, near_source, complete)
    for k, c in fixed.items():
        crash[k], cut[k] = c, cum[k][-1]
    return _Graph(kept, arrays, cut, crash, cum)


def _truncate(points: np.ndarray, cum: np.ndarray, length: float) -> np.ndarray:
    k = int(np.searchsorted(cum, length, side="right"))
    k = min(max(k, 1), len(points) - 1)
    seg = cum[k] - cum[k - 1]
    f = 0.0 if seg <= 0 else (length - cum[k - 1]) / seg
    end = points[k - 1] + f * (points[k] - points[k - 1])
    return np.vstack([points[:k], end[None, :]])


def trace_partition_lines(
    domain: Domain,
    sources: Sequence[Source],
    size: float,
    boundary: BoundaryIndex | None = None,
    snap_relative: float = 0.0,
    field: CrossField | None = None,
    corner_snap: float = 0.0,
    *,
    join_near_misses: bool = True,
) -> list[PartitionLine]:
    """Trace every arm of every source and cut the lines into a motorcycle graph.

    Parameters
    ----------
    domain : Domain
    sources : sequence of Source
        Singularities and concave corners with their arm directions.
    size : float
        Target element size h; the tracing step is a fraction of it.
    snap_relative : float
        A line also ends at a source it passes within this fraction of that source's
        distance to the boundary (0: only within a fraction of h).
    field : object with ``cross_angle(points)``, optional
        The cross field the lines follow: a :class:`~.harmonic.HarmonicCrossField`, or by
        default the nearest-boundary cross of ``boundary``.
    corner_snap : float
        A line also ends at a concave corner it passes within this many h along one of the
        corner's arms.
    join_near_misses : bool
        Two lines that each pass the other's source are joined into one
        (:func:`_join_near_misses`).

    Returns
    -------
    list of PartitionLine
    """
    boundary = boundary or BoundaryIndex.of(domain)
    field = field or boundary
    tracing = _tracing(
        domain,
        sources,
        size,
        boundary=boundary,
        field=field,
        snap_relative=snap_relative,
        corner_snap=corner_snap,
    )
    polygon = domain.polygon()
    # The nearest-boundary cross jumps across the medial axis, so a line meant to follow the
    # axis to the next singularity must be drawn straight; the smooth field carries it.
    connections = _direct_connections(sources, polygon) if field is boundary else []
    raw = [_direct_trajectory(sources, *c) for c in connections]
    joined = {arm for i, a, j, b in connections for arm in ((i, a), (j, b))}
    traced = _traced_arms(sources, tracing, joined, size=size, polygon=polygon)
    claimed = {t.arrival for t in traced.values() if t.arrival is not None}
    if join_near_misses:
        traced = _join_near_misses(traced, sources, polygon, claimed | joined, size)
    raw.extend(traced.values())
    kept, back = _without_reversed(raw, direct=len(connections))
    graph = _graph(kept, back, 1e-9 * domain.tolerance.diagonal, tracing.snap)
    return [_partition_line(sources, k, graph, tracing.max_length) for k in range(len(graph.kept))]


def _direct_trajectory(sources: Sequence[Source], i: int, a: int, j: int, b: int) -> _Trajectory:
    """The straight line from arm ``a`` of source ``i`` to arm ``b`` of source ``j``."""
    ends = [np.asarray(sources[i].point, float), np.asarray(sources[j].point, float)]
    end = Endpoint(sources[j].kind, sources[j].ref, sources[j].point)
    return _Trajectory(i, a, ends, end, j)


def _traced_arms(
    sources: Sequence[Source], tracing: _Tracing, joined: set, *, size: float, polygon
) -> dict[tuple[int, int], _Trajectory]:
    """The trajectory of every arm not ``joined`` directly, each arm of a source taking at
    most one arriving line: the closest pass keeps it and the others are traced again past it.
    Direct joins hold their arms already; an orbit passing an arm within the near-miss
    distance of ``size`` takes it (:func:`_orbit_arrivals`); of two lines between two sources
    that enclose nothing of the domain ``polygon`` lacks, one is traced again
    (:func:`_empty_digons`)."""
    keys = [
        (k, arm)
        for k, src in enumerate(sources)
        for arm in range(len(src.directions))
        if (k, arm) not in joined
    ]
    traced = _trace_many(keys, sources, tracing)
    excluded = {key: set(joined) for key in traced}
    for _ in range(len(traced)):
        claims: dict[tuple[int, int], list] = {}
        for key, t in traced.items():
            target = t.arrival
            if target is not None:
                # A line and the one traced back along it claim each other's arms: they
                # are one path, and it comes first.
                back = traced.get(target)
                mutual = back is not None and back.arrival == key
                claims.setdefault(target, []).append((not mutual, t.offset, key))
        retrace = _empty_digons(traced, sources, excluded, polygon)
        for arm_key, claimants in claims.items():
            claimants.sort()
            keep = 1 if arm_key not in joined else 0
            for _, _, key in claimants[keep:]:
                excluded[key].add(arm_key)
                if key not in retrace:
                    retrace.append(key)
        # An orbit takes the arm it passes before the claimant settled above gives it up.
        retrace = retrace or _orbit_arrivals(traced, sources, excluded, size)
        if not retrace:
            break
        traced.update(_trace_many(retrace, sources, tracing, excluded))
    return traced


def _empty_digons(traced: dict, sources: Sequence[Source], excluded: dict, polygon) -> list:
    """The lines to trace again, past their target, because another line joins the same
    two sources round nothing; each is excluded from every arm of that target.

    Two lines between two sources bound a face with two corners unless a hole or another
    source lies between them (then the lines go round it, and the faces are made of more).
    A -1 singularity 0.27 h from a hole's 225-degree corner (arc-star+holes 0 by the offsets,
    h = sqrt(area / 800)) sent two of its arms into the corner's two, and every attempt
    failed with a ten-cornered face. The line that misses its arm the least keeps it.
    """
    import shapely

    lines: dict[frozenset, list] = {}
    for key, t in traced.items():
        if t.end_source is not None and t.end_source != key[0]:
            back = traced.get(t.arrival)
            if back is None or back.arrival != key or key < t.arrival:  # one path once
                lines.setdefault(frozenset((key[0], t.end_source)), []).append((t.offset, key))
    retrace = []
    for ends, found in lines.items():
        found.sort()
        best = np.asarray(traced[found[0][1]].points, float)
        others = [np.asarray(s.point, float) for k, s in enumerate(sources) if k not in ends]
        for _, key in found[1:]:
            ring = np.vstack([best, np.asarray(traced[key].points, float)[::-1]])
            digon = shapely.Polygon(ring).buffer(0)  # empty when the two lines coincide
            if not digon.is_empty and (
                not polygon.buffer(1e-9 * polygon.length).covers(digon)  # round a hole
                or (others and shapely.contains_xy(digon, *np.transpose(others)).any())
            ):
                continue
            target = traced[key].end_source
            excluded[key] |= {(target, m) for m in range(len(sources[target].directions))}
            retrace.append(key)
    return retrace


def _without_reversed(raw: list[_Trajectory], *, direct: int):
    """``(kept, back)``: the lines of ``raw`` but those that are another one backwards, and
    for :func:`_graph` the dropped unfinished ones keyed by the ``id`` of the line kept.

    A line that ran into another source consumes the arm it arrived along; the trajectory of
    that arm is the same path backwards and is dropped. The first ``direct`` lines are
    direct joins, which consumed both arms already.
    """
    index_of = {(t.source, t.arm): i for i, t in enumerate(raw)}
    dropped: dict[int, int] = {}
    for i, t in enumerate(raw):
        arrival = t.arrival
        if i in dropped or arrival is None or i < direct:
            continue
        j = index_of.get(arrival)
        if j is not None and j != i:
            dropped[j] = i
    kept = [t for i, t in enumerate(raw) if i not in dropped]
    back = {id(raw[i]): raw[j] for j, i in dropped.items() if raw[j].end_source is None}
    return kept, back


def _partition_line(
    sources: Sequence[Source], k: int, graph: _Graph, max_length: float
) -> PartitionLine:
    """Line ``k`` of the motorcycle ``graph``, cut where it crashed."""
    t = graph.kept[k]
    src = sources[t.source]
    start = Endpoint(src.kind, src.ref, src.point)
    pts = graph.arrays[k]
    end = t.end
    if graph.crash[k] is not None:
        other, at = graph.crash[k]
        pts = _truncate(pts, graph.cum[k], graph.cut[k])
        end = Endpoint(END_JUNCTION, other, (float(pts[-1][0]), float(pts[-1][1])), at)
    elif end is None:
        raise AttemptError(
            f"a partition line from {src.kind} at {format_point(src.point)} reached "
            f"neither the boundary nor another line within {max_length:.4g}"
        )
    return PartitionLine(pts, start, end)
