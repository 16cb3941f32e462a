"""Singularities located by the medial-axis method (paper §5.1, eqs. 10-13).

Each track is a small region of the domain, so eq. (1) gives its net singularity number. With
``N`` samples on its border, ``x`` of them "out" (the bisector vector ``u1 + u2`` of the
sample's two medial radii points out of the track), the feet of the radii at right angles
(one element each) and the track's angle at a sample equal to the medial angle (an "in" sample)
or to ``2 pi`` minus it (an "out" sample, ``n' = 4 - n`` by eq. 11), eq. (1) reads

    eq. (13)   N_track = 4 (N - x - 1) + sum n_out - sum n_in

and for a track between two samples of one edge (``N = 2``, ``x = 1``)

    eq. (12)   N_track = n_out - n_in.

Equivalently, every sample contributes ``n`` to the track it points out of and ``4 - n`` to the
one it points into, and every track ``-4``. Two terms complete eq. (1) where the track's border
has more corners than the right-angled feet:

* a model corner inside a piece of boundary of the track adds ``2 - n_c`` (the end of the axis
  at a convex corner: there it cancels the medial angle's term, so that "an MA end at a convex
  corner never carries a singularity");
* at a concave corner the radii are the arms of the fitted cross (Fig. 9). Two consecutive radii
  of a track that both end at the corner enclose ``|k_a - k_b|`` right angles, and a radius
  next to a side encloses ``k`` (or ``n_c - k``) right angles with it: each such corner of the
  track adds ``2 - n`` in place of the two right-angled feet that eq. (13) assumed.

The corner term uses the domain's ``n = max(1, eq. 3)``. At a corner under 45° (eq. 3: 0
elements, meshed as 1) the axis end has a medial angle above 135° (n = 2), so its vertex track
counts ``-4 + (4 - 2) + (2 - 1) = -1``: the one element at a sharp tip needs a valence-3 node.
It is not placed at the tip, which is on the boundary, but carried along the tip's medial edge
(:func:`carry_sharp_ends`) to the edge track a third of the way from the tip (not to the branch
point at its far end, a thin triangle's incentre, whose tip block would be sheared throughout).

Summed over all tracks these terms give exactly eq. (1) of the domain: the samples contribute 4
each and the tracks -4 each, which is ``-4 chi`` because the axis is a retract of the domain,
and the corner terms add up to ``sum (2 - n_c)`` round every corner. That is the invariant
:meth:`quadblock.singularity_model.SingularitySet.check` verifies.

Where a track's count is not zero, its singularities are placed (§5.1):

* a track between two samples: at the middle of its piece of axis (``|N| = 2``: at one third
  and two thirds);
* a vertex track: at the medial vertex; ``|N| >= 2`` spreads them along as many of the
  vertex's edges as possible, half-way to the first sample;
* the vertex track of an axis end at a convex corner (its vertex is on the boundary): along its
  edge, between the corner and the first sample (half-way for one). It counts where a curved
  side bends the axis so that the medial angle at that sample rounds to another n than the
  corner's angle (near 45° and 135°): the angle crosses the critical value in between;
* a disc (the axis is one point, eq. 1 gives -4): four -1 singularities where an O-grid puts
  the corners of its inner square, at ``0.4 r`` from the centre at 45, 135, 225 and 315
  degrees. With the square's corners at 0.4 r its side is 0.57 r and the four outer blocks are
  0.6 r thick along the diagonals: blocks of about equal size.

Sign convention: +1 is a valence-5 node, -1 a valence-3 node (``N_R = N5 - N3``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import AttemptError, format_point
from quadblock.medial.tracks import Tracks, altered_radii
from quadblock.singularity_model import Singularity

#: Radius of the inner square's corners of a disc's O-grid, in units of the disc's radius.
O_GRID_RADIUS = 0.4


@dataclass(frozen=True, eq=False)
class MedialSingularities:
    """The medial-axis method's result: tracks, their counts and the singularities.

    Attributes
    ----------
    tracks : Tracks
    track_index : (T,) int
        Net singularity number of each track (eqs. 12, 13 with the corner terms), the count of
        an axis end at a sharp corner carried along its edge (:func:`carry_sharp_ends`).
    singularities : tuple of Singularity
    """

    tracks: Tracks
    track_index: np.ndarray
    singularities: tuple[Singularity, ...]

    @property
    def index_sum(self) -> int:
        return int(self.track_index.sum())


def _corner_sums(tracks: Tracks):
    """Prefix sums of ``2 - n_c`` along each loop, for the corners not touched by a radius.

    Returns
    -------
    base : (L + 1,) float
        Offset of each loop on one global arc-length key (loops one unit apart).
    keys : (c,) float
        Sorted keys of the corners.
    cumulative : (c + 1,) int
        ``cumulative[i]`` is the sum of ``2 - n`` over the first ``i`` corners.
    """
    b = tracks.axis.boundary
    base = np.concatenate([[0.0], np.cumsum(b.loop_length + 1.0)])
    vertex = np.flatnonzero(b.corner >= 0)
    corner = b.corner[vertex]
    touched = np.zeros(tracks.crosses.n.size, dtype=bool)
    touched[tracks.samples.corner[tracks.samples.corner >= 0]] = True
    free = ~touched[corner]
    vertex, corner = vertex[free], corner[free]
    keys = base[b.loop[vertex]] + b.s[vertex]
    order = np.argsort(keys)
    weights = (2 - tracks.crosses.n[corner])[order]
    return base, keys[order], np.concatenate([[0], np.cumsum(weights)]).astype(np.int64)


def track_indices(tracks: Tracks) -> np.ndarray:
    """(T,) int: the net singularity number of every track (eqs. 12, 13; module docstring).

    Raises
    ------
    InternalError
        When two feet that bound one piece of a track lie on different loops.
    """
    samples = tracks.samples
    n_tracks = len(tracks)
    # Samples: n_out for an "out" sample, 4 - n_in for an "in" one; -4 per track.
    n = samples.n[tracks.slot_sample]
    contribution = np.where(tracks.slot_out, n, 4 - n)
    total = -4 + np.bincount(tracks.slot_track, weights=contribution, minlength=n_tracks)

    base, keys, cumulative = _corner_sums(tracks)

    def below(t):
        return cumulative[np.searchsorted(keys, t, side="left")]

    p = tracks.pieces()
    if p["track"].size:
        a, sa_side = p["a_sample"], p["a_side"]
        bb, sb_side = p["b_sample"], p["b_side"]
        loop_a = samples.foot_loop[a, sa_side]
        loop_b = samples.foot_loop[bb, sb_side]
        if np.any(loop_a != loop_b):
            bad = int(np.flatnonzero(loop_a != loop_b)[0])
            where = format_point(samples.points[a[bad]])
            raise AttemptError(f"medial tracks: a track near {where} spans two loops")
        length = tracks.axis.boundary.loop_length[loop_a]
        s_a = samples.foot_s[a, sa_side]
        s_b = samples.foot_s[bb, sb_side]
        ca = samples.corner[a, sa_side]
        cb = samples.corner[bb, sb_side]
        ka = samples.arm[a, sa_side]
        kb = samples.arm[bb, sb_side]
        same_corner = (ca >= 0) & (ca == cb)
        span = np.mod(s_b - s_a, length)
        eps = 1e-9 * length
        span = np.where(same_corner | (span > length - eps), 0.0, span)
        # Model corners on the piece [s_a, s_a + span): each boundary point is on one piece.
        lo = base[loop_a] + s_a
        hi = lo + span
        wraps = s_a + span > length
        inside = np.where(
            wraps,
            below(base[loop_a] + length + 0.5)
            - below(lo)
            + below(hi - length)
            - below(base[loop_a]),
            below(hi) - below(lo),
        )
        inside = np.where(span > 0, inside, 0)
        n_corner = np.append(tracks.crosses.n, 0)  # padded: a domain may have no corner
        pair = np.where(same_corner, -np.abs(ka - kb), 0)
        side_a = np.where(~same_corner & (ca >= 0), 1 - ka, 0)
        side_b = np.where(~same_corner & (cb >= 0), 1 - (n_corner[np.maximum(cb, 0)] - kb), 0)
        total += np.bincount(
            p["track"], weights=inside + pair + side_a + side_b, minlength=n_tracks
        )
    # A track without samples holds whole loops (the axis of a disc): every corner is in it.
    empty = np.flatnonzero(np.diff(tracks.slot_offsets) == 0)
    if empty.size:
        total[empty] += int(cumulative[-1])
    return np.rint(total).astype(np.int64)


def carry_sharp_ends(tracks: Tracks, counts: np.ndarray) -> np.ndarray:
    """``counts`` with the count of every axis end at a sharp corner moved off the boundary.

    A corner under 45° (:attr:`~quadblock.geometry.domain.Corner.sharp`) is meshed as one
    element although eq. (3) gives 0; the -1 this adds lands in the vertex track of the axis end
    at the corner, whose vertex is the corner itself. It goes to the edge track of the end's
    edge nearest a third of the way from the tip, or, when that edge has no track between
    samples, to the track of the branch point at its far end. Not to the branch point when
    there is one: the block between the tip and the -1 is meshed as one patch with the tip's
    angle at a corner, and its elements are sheared all the way to the -1 (the thin triangle by
    ma, the -1 at its incentre: 42 % of the elements above scaled Jacobian 0.95; a third of
    the way from the tip: 94 %, as the offset method's -1 near the tip). The sum is unchanged.

    On its way it meets a count of the other sign near the tip, on the end's edge
    (:func:`_opposite_along`), and the two cancel there.
    """
    axis = tracks.axis
    corners = axis.domain.corners
    counts = np.array(counts, dtype=np.int64)
    for v in np.flatnonzero(axis.vertex_corner >= 0):
        if not corners[int(axis.vertex_corner[v])].sharp:
            continue
        t = int(tracks.cluster_track[tracks.vertex_cluster[v]])
        lo, hi = tracks.slot_offsets[t], tracks.slot_offsets[t + 1]
        if counts[t] == 0 or hi - lo != 1:
            continue
        sample, tau = int(tracks.slot_sample[lo]), int(tracks.slot_tau[lo])
        edge = int(tracks.samples.edge[sample])
        # tau < 0: the end is at the edge's start, the far end at its finish.
        far = int(axis.edge_vertices[edge, 1 if tau < 0 else 0])
        meets = _opposite_along(tracks, counts, edge, from_start=tau < 0, sign=counts[t])
        along = np.flatnonzero(tracks.edge == edge)
        if meets is not None:
            target = meets
        elif along.size:
            length = float(axis.edge_length[edge])
            aim = length / 3 if tau < 0 else 2 * length / 3
            middle = 0.5 * (tracks.s_lo[along] + tracks.s_hi[along])
            target = int(along[np.argmin(np.abs(middle - aim))])
        elif far >= 0 and axis.vertex_degree[far] >= 3:
            target = int(tracks.cluster_track[tracks.vertex_cluster[far]])
        else:
            continue
        if target != t:
            counts[target] += counts[t]
            counts[t] = 0
    return counts


#: A sharp tip's -1 cancels a +1 in this many edge tracks nearest the tip (a sample or two,
#: about 2 h): the bent axis's +1 lay in the first or second on arc-star 4, 10 and arc-star+holes
#: 2, 5, 8 (0.4-0.9 from the tip at h 0.42-0.82), each of which needed the fallback without
#: the cancel at one size or another; a +1 farther on (3.2 h or more: star 7, arc-star 7,
#: star+holes 7) belongs to the far end, and cancelled there it left star 7's mesh worse (min
#: SJ 0.687 -> 0.413).
TIP_TRACKS = 2


def _opposite_along(
    tracks: Tracks, counts: np.ndarray, edge: int, *, from_start: bool, sign: int
) -> int | None:
    """The first of the :data:`TIP_TRACKS` tracks of medial edge ``edge`` nearest the tip (at
    the edge's start when ``from_start``) whose count has the opposite sign of ``sign``, or
    None.

    Curved sides bend the axis of a sharp tip so that the medial angle crosses 135° near it:
    that edge track counts +1 a sample or two from the tip, against the tip's -1 (arc-star+holes
    2, a 38° tip between a convex and a concave arc: the -1 carried to the branch point at the
    far end left the +1 0.35 h from both sides, and its five lines made a 3-cornered face in
    every layout attempt). Together they count 0: the tip's element fits between the arcs.
    A count farther along belongs to the far end's part of the domain, not to the tip.
    """
    along = np.flatnonzero(tracks.edge == edge)
    middle = 0.5 * (tracks.s_lo[along] + tracks.s_hi[along])
    nearest = along[np.argsort(middle if from_start else -middle, kind="stable")]
    for t in nearest[:TIP_TRACKS]:
        if np.sign(counts[t]) == -np.sign(sign):
            return int(t)
    return None


def _radii_at(tracks: Tracks, edge: int, s: float) -> tuple[tuple[float, float], ...]:
    axis = tracks.axis
    d = axis.edge_points([edge], [s])
    radii, _, _ = altered_radii(axis, tracks.crosses, d["points"], d["sites"], d["radii"])
    return tuple((float(x), float(y)) for x, y in radii[0])


def _vertex_radii(tracks: Tracks, vertex: int) -> tuple[tuple[float, float], ...]:
    axis = tracks.axis
    mp = axis.vertex_point(vertex)
    if mp.sites.size == 0:
        return ()
    radii, _, _ = altered_radii(
        axis, tracks.crosses, mp.point[None, :], mp.sites[None, :], mp.radii[None, :, :]
    )
    unique: list[tuple[float, float]] = []
    for x, y in radii[0]:
        if all(math.hypot(x - u, y - v) > 1e-9 for u, v in unique):
            unique.append((float(x), float(y)))
    return tuple(unique)


def _point(p) -> tuple[float, float]:
    return (float(p[0]), float(p[1]))


def _along_edge(tracks: Tracks, slot: tuple[int, int], fraction: float) -> Singularity:
    """A singularity (index left 0) ``fraction`` of the way from a vertex to the first sample
    of its edge ``slot`` (``(sample, tau)``: tau < 0, the vertex is at the edge's start)."""
    sample, tau = slot
    axis = tracks.axis
    e = int(tracks.samples.edge[sample])
    s_sample = float(tracks.samples.s[sample])
    length = float(axis.edge_length[e])
    s = fraction * s_sample if tau < 0 else length - fraction * (length - s_sample)
    point, _, _ = axis.locate([e], [s])
    return Singularity(_point(point[0]), 0, "vertex", -1, _radii_at(tracks, e, s))


def _on_boundary(tracks: Tracks, vertex: int) -> bool:
    """Whether medial vertex ``vertex`` is an axis end on the boundary (a convex corner)."""
    axis = tracks.axis
    merge = axis.domain.tolerance.merge
    return bool(axis.vertex_corner[vertex] >= 0 or axis.vertex_radius[vertex] <= merge)


def _vertex_singularities(tracks: Tracks, t: int, sign: int, many: int) -> list[Singularity]:
    """The ``many`` singularities of index ``sign`` of vertex track ``t`` (module docstring).

    An axis end at a convex corner lies on the boundary, where no singularity may be: a count
    there (the medial angle at its first sample rounds, by eq. 3, to another n than the
    corner's own angle, as happens near 45° and 135° where a curved side bends the axis) is
    spread along the end's edge, between the corner and that sample, where the angle crosses.
    """
    axis = tracks.axis
    vertex = int(tracks.vertex[t])
    centre = axis.vertex_points[vertex]
    lo, hi = tracks.slot_offsets[t], tracks.slot_offsets[t + 1]
    slots = list(
        zip(tracks.slot_sample[lo:hi].tolist(), tracks.slot_tau[lo:hi].tolist(), strict=True)
    )

    def at_centre() -> Singularity:
        return Singularity(_point(centre), sign, "vertex", vertex, _vertex_radii(tracks, vertex))

    def along(slot, fraction: float) -> Singularity:
        return replace(_along_edge(tracks, slot, fraction), index=sign, source_id=vertex)

    if slots and _on_boundary(tracks, vertex):
        return [along(slots[0], (j + 1) / (many + 1)) for j in range(many)]
    if many == 1:
        return [at_centre()]
    if not slots:
        # A disc: the corners of an O-grid's inner square.
        r = O_GRID_RADIUS * float(axis.vertex_radius[vertex])
        found = []
        for j in range(many):
            a = math.pi / 4 + 2 * math.pi * j / many
            direction = (math.cos(a), math.sin(a))
            p = centre + r * np.array(direction)
            found.append(Singularity(_point(p), sign, "vertex", vertex, (direction,)))
        return found
    # Spread along the vertex's edges, half-way to their first samples; with fewer edges than
    # singularities, along the first edge from the vertex on.
    slots = _frame_ordered(axis, tracks, centre, slots, many)
    q = len(slots)
    if q >= many:
        return [along(slots[(j * q) // many], 0.5) for j in range(many)]
    return [at_centre()] + [along(slots[0], 0.5 * j / (many - 1)) for j in range(1, many)]


def _frame_ordered(axis, tracks: Tracks, centre, slots: list, many: int) -> list:
    """A vertex's ``slots`` (sample, tau) in the order its ``many`` singularities take them.

    Every ``q / many``-th slot from the first gets one. The slots go by the angle of their
    sample round the vertex, starting where the taken ones lie closest to the axes of the
    coordinate frame (the least sum of angles to the nearest axis): a rule that commutes with
    the mirrors in those axes, where the axis's own edge order did not (a regular hexagon's
    two +1 went along its 30-degree diagonal, off both of its mirrors in the frame's axes).
    """
    q = len(slots)
    if q < 2 or q < many:
        return slots
    samples = np.array([sample for sample, _ in slots])
    points, _, _ = axis.locate(
        tracks.samples.edge[samples].tolist(), tracks.samples.s[samples].tolist()
    )
    d = np.asarray(points, dtype=float) - centre
    angle = np.arctan2(d[:, 1], d[:, 0])
    order = np.argsort(angle, kind="stable")
    angle = angle[order]
    quarter = math.pi / 2
    off_axes = np.abs(np.mod(angle + quarter / 2, quarter) - quarter / 2)
    taken = [(j * q) // many for j in range(many)]
    cost = [float(off_axes[[(k + r) % q for k in taken]].sum()) for r in range(q)]
    # Equal within round-off is equal: the first such start wins.
    best = min(cost)
    start = next(r for r, c in enumerate(cost) if c <= best + 1e-9)
    return [slots[int(order[(k + start) % q])] for k in range(q)]


def place_singularities(tracks: Tracks, counts: np.ndarray) -> tuple[Singularity, ...]:
    """Singularities of the tracks with a non-zero count (placement: module docstring)."""
    axis = tracks.axis
    found: list[Singularity] = []
    for t in np.flatnonzero(counts != 0):
        count = int(counts[t])
        sign = 1 if count > 0 else -1
        many = abs(count)
        edge = int(tracks.edge[t])
        if edge < 0:
            found.extend(_vertex_singularities(tracks, int(t), sign, many))
            continue
        lo, hi = float(tracks.s_lo[t]), float(tracks.s_hi[t])
        length = float(axis.edge_length[edge])
        if hi < lo:  # the track closing a loop without vertex
            hi += length
        for j in range(many):
            s = (lo + (hi - lo) * (j + 1) / (many + 1)) % max(length, 1e-300)
            point, _, _ = axis.locate([edge], [s])
            found.append(
                Singularity(_point(point[0]), sign, "track", int(t), _radii_at(tracks, edge, s))
            )
    return tuple(found)


def medial_singularities(tracks: Tracks) -> MedialSingularities:
    """Count (eqs. 12, 13) and place the singularities of every track."""
    counts = carry_sharp_ends(tracks, track_indices(tracks))
    return MedialSingularities(tracks, counts, place_singularities(tracks, counts))
