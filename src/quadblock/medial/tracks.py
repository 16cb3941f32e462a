"""Tracks: the auxiliary subdivision of the domain by medial radii (paper §5.1, Fig. 6).

Sample points are placed along every medial edge, at most ``size`` apart (``size`` is the
target element size h; :func:`quadblock.sizing.default_size` gives diagonal / 40). The two
medial radii of consecutive samples on an edge, together with the boundary between their feet,
bound a *track*; the samples nearest a medial vertex on each of its edges bound the vertex's
track. Each track has a type (§5.1):

====  ===================================  =========================
type  radii touch a concave corner          contains a medial vertex
====  ===================================  =========================
1     no                                   no
2     no                                   yes
3     yes                                  no
4     yes                                  yes
====  ===================================  =========================

A radius whose foot is a concave model corner is replaced by a direction of the cross fitted
to that corner's two sides (Fig. 9): the cross through the corner whose arms deviate least from
the two tangents there; of its arms inside the corner, the one nearest to the true radius, so
that radii on one side of the axis stay nearly parallel. With the altered radii a type-3 track
is counted like a type-1 track and a type-4 like a type-2 (:mod:`quadblock.medial.singularities`).

Medial edges shorter than ``CLUSTER_FRACTION * size`` get no sample: the vertices they join
share one vertex track (a split branch point is one branch point at the scale of the mesh).

Every track is stored as the cyclic list of its *slots* ``(sample, tau)`` counter-clockwise
round the track, ``tau = +1`` when the track lies ahead of the sample along its edge and -1
behind. Going counter-clockwise round a track, one arrives at a sample along the radius on the
left of ``tau`` and leaves along the radius on its right; the boundary *pieces* of the track run
forward along the loops (the domain is on their left) from the right foot of one slot to the
left foot of the next (:meth:`Tracks.pieces`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadblock.geometry.curves import LineSegment
from quadblock.geometry.domain import Domain
from quadblock.medial.axis import (
    MedialAxis,
    cluster_representatives,
    medial_axis,
    vertex_clusters,
)
from quadblock.sizing import resolve_size

#: Medial edges shorter than this fraction of ``size`` lie inside one vertex track.
CLUSTER_FRACTION = 0.1
#: A vertex track made of several vertices spans at most this fraction of ``size``.
CLUSTER_EXTENT = 0.5

TRACK_TYPES = (1, 2, 3, 4)
#: A medial angle this close (radians) to a critical value (2M + 1) 45° counts as critical.
CRITICAL_SNAP = 1e-7


def medial_elements(theta) -> np.ndarray:
    """Eq. (3) for medial angles, with ties going *down*: ``(k,)`` int from ``(k,)`` float.

    Away from the critical angles this is :func:`~quadblock.geometry.domain.elements_at_angle`.
    At a critical medial angle (within :data:`CRITICAL_SNAP`, float noise included) the
    lower count is taken: eq. (3) rounds critical *corners* up, and an axis end at a corner of
    angle ``alpha`` has the medial angle ``pi - alpha``, so that ``n(pi - alpha) + n(alpha) = 2``
    still holds there (an end at a convex corner carries no singularity, even at 135°), and
    samples on an edge of constant critical angle all get the same ``n``.

    Medial angles keep the raw eq. (3); the domain's corners do not: under 45° a corner gets
    ``n = 1``, not 0 (:attr:`~quadblock.geometry.domain.Corner.n`), so ``n(pi - alpha) = 2``
    plus ``n(alpha) = 1`` make 3 and the end at a sharp corner counts -1, the valence-3 node
    its one element needs; :func:`quadblock.medial.singularities.carry_sharp_ends` moves it off
    the boundary.
    """
    x = 2.0 * np.asarray(theta, dtype=float) / math.pi - 0.5 - CRITICAL_SNAP * 2 / math.pi
    return np.clip(np.ceil(x), 0, 4).astype(np.int64)


# ---------------------------------------------------------------------------------------------
# Crosses at concave corners (Fig. 9)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CornerCrosses:
    """The cross fitted at every corner of a domain (used at the concave ones).

    At corner ``c`` with interior angle ``theta`` and ``n`` elements (eq. 3), the directions
    leaving the corner are measured by ``psi`` counter-clockwise from the outgoing side's
    tangent (the domain spans ``0 <= psi <= theta``). The fitted cross has arms at
    ``psi_k = offset + k pi / 2`` with ``offset = (theta - n pi / 2) / 2``, which deviates by
    ``|offset| <= 22.5°`` from both sides (more at a corner under 45°, where n is raised to 1;
    only concave corners use it); arms ``k = 1 .. n - 1`` lie inside the corner.

    Attributes
    ----------
    points : (C, 2) float
    out_angle : (C,) float
        Direction angle of the outgoing side's tangent.
    offset : (C,) float
    n : (C,) int
    concave : (C,) bool
    """

    points: np.ndarray
    out_angle: np.ndarray
    offset: np.ndarray
    n: np.ndarray
    concave: np.ndarray

    @classmethod
    def of(cls, domain: Domain) -> CornerCrosses:
        corners = domain.corners
        points = np.array([c.point for c in corners], dtype=float).reshape(-1, 2)
        out = []
        for c in corners:
            curve = domain.loops[c.loop].curves[c.curve]
            # A straight side's tangent is its chord (cheaper than the generic end tangent).
            t = curve.p1 - curve.p0 if isinstance(curve, LineSegment) else curve.start_tangent
            out.append(math.atan2(float(t[1]), float(t[0])))
        theta = np.array([c.angle for c in corners], dtype=float)
        n = np.array([c.n for c in corners], dtype=np.int64)
        return cls(
            points=points,
            out_angle=np.asarray(out, dtype=float),
            offset=0.5 * (theta - n * (math.pi / 2)),
            n=n,
            concave=theta > math.pi,
        )

    def arm_index(self, corner, towards) -> np.ndarray:
        """(k,) int: the arm of ``corner`` nearest to the direction from it to ``towards``.

        Parameters
        ----------
        corner : (k,) int
        towards : (k, 2) float
        """
        corner = np.asarray(corner, dtype=np.int64)
        d = np.asarray(towards, dtype=float).reshape(-1, 2) - self.points[corner]
        psi = np.mod(np.arctan2(d[:, 1], d[:, 0]) - self.out_angle[corner], 2 * math.pi)
        k = np.rint((psi - self.offset[corner]) / (math.pi / 2)).astype(np.int64)
        return np.clip(k, 1, np.maximum(self.n[corner] - 1, 1))

    def arm_direction(self, corner, k) -> np.ndarray:
        """(k, 2) float: unit direction of arm ``k`` of ``corner``, leaving the corner."""
        corner = np.asarray(corner, dtype=np.int64)
        a = self.out_angle[corner] + self.offset[corner] + np.asarray(k) * (math.pi / 2)
        return np.stack([np.cos(a), np.sin(a)], axis=-1)


def altered_radii(axis: MedialAxis, crosses: CornerCrosses, points, sites, radii):
    """Replace the radii that end at a concave model corner by the fitted cross (Fig. 9).

    Parameters
    ----------
    points : (k, 2) float
        Medial points.
    sites : (k, j) int
        The site of each radius.
    radii : (k, j, 2) float
        Unit radii from the points to their feet.

    Returns
    -------
    radii : (k, j, 2) float
        Altered unit radii (the others unchanged).
    corner : (k, j) int
        The concave corner a radius touches, or -1.
    arm : (k, j) int
        The cross arm it follows, or 0.
    """
    b = axis.boundary
    sites = np.asarray(sites, dtype=np.int64)
    radii = np.array(radii, dtype=float)
    corner = np.full(sites.shape, -1, dtype=np.int64)
    arm = np.zeros(sites.shape, dtype=np.int64)
    point_site = sites >= b.size
    vertex = np.where(point_site, sites - b.size, 0)
    c = np.where(point_site, b.corner[vertex], -1)
    if crosses.concave.size:
        c = np.where(c >= 0, np.where(crosses.concave[np.maximum(c, 0)], c, -1), -1)
    hit = c >= 0
    if hit.any():
        rows, cols = np.nonzero(hit)
        pts = np.asarray(points, dtype=float).reshape(-1, 2)[rows]
        k = crosses.arm_index(c[rows, cols], pts)
        # The radius runs from the medial point towards the corner: against the arm.
        radii[rows, cols] = -crosses.arm_direction(c[rows, cols], k)
        corner[rows, cols] = c[rows, cols]
        arm[rows, cols] = k
    return radii, corner, arm


# ---------------------------------------------------------------------------------------------
# Samples and tracks
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Samples:
    """Sample points on the medial edges, with their two medial radii (left, right).

    Attributes
    ----------
    edge : (k,) int
    s : (k,) float
        Arc length along the edge.
    points, tangent : (k, 2) float
    radius : (k,) float
    sites : (k, 2) int
        Boundary sites touched on the left and the right of the edge.
    feet : (k, 2, 2) float
    foot_s : (k, 2) float
        Arc length of each foot along its loop's polyline.
    foot_loop : (k, 2) int
    raw_radii : (k, 2, 2) float
        Unit medial radii, from the sample to its feet.
    radii : (k, 2, 2) float
        The same with the radii at concave corners altered (Fig. 9).
    corner : (k, 2) int
        Concave corner touched by each radius, or -1.
    arm : (k, 2) int
        The cross arm an altered radius follows, or 0.
    medial_angle : (k,) float
        Angle between the two (altered) radii, in [0, pi].
    n : (k,) int
        Elements of the medial angle, eq. (3) (:func:`medial_elements`).
    forward : (k,) bool
        The bisector vector ``u1 + u2`` points along the edge's direction (§5.1, Fig. 7).
    """

    edge: np.ndarray
    s: np.ndarray
    points: np.ndarray
    tangent: np.ndarray
    radius: np.ndarray
    sites: np.ndarray
    feet: np.ndarray
    foot_s: np.ndarray
    foot_loop: np.ndarray
    raw_radii: np.ndarray
    radii: np.ndarray
    corner: np.ndarray
    arm: np.ndarray
    medial_angle: np.ndarray
    n: np.ndarray
    forward: np.ndarray

    def __len__(self) -> int:
        return int(self.edge.size)


def sample_edges(axis: MedialAxis, crosses: CornerCrosses, edges, s) -> Samples:
    """The :class:`Samples` at arc lengths ``s`` ((k,) float) along ``edges`` ((k,) int)."""
    d = axis.edge_points(edges, s)
    radii, corner, arm = altered_radii(axis, crosses, d["points"], d["sites"], d["radii"])
    cos = np.clip(np.einsum("ij,ij->i", radii[:, 0], radii[:, 1]), -1.0, 1.0)
    angle = np.arccos(cos)
    bisector = radii[:, 0] + radii[:, 1]
    forward = np.einsum("ij,ij->i", bisector, d["tangent"]) >= 0
    loop = axis.boundary.loop[axis.boundary.site_vertex(d["sites"])]
    return Samples(
        edge=np.asarray(edges, dtype=np.int64).reshape(-1),
        s=np.asarray(s, dtype=float).reshape(-1),
        points=d["points"],
        tangent=d["tangent"],
        radius=d["radius"],
        sites=d["sites"],
        feet=d["feet"],
        foot_s=d["foot_s"],
        foot_loop=loop,
        raw_radii=d["radii"],
        radii=radii,
        corner=corner,
        arm=arm,
        medial_angle=angle,
        n=np.atleast_1d(medial_elements(angle)),
        forward=forward,
    )


@dataclass(frozen=True)
class Track:
    """One track (§5.1): see the module docstring.

    Attributes
    ----------
    index : int
    type : int
        1, 2, 3 or 4.
    edge : int
        The medial edge of a track between two samples, else -1.
    vertex : int
        The medial vertex of a vertex track (the one with the largest circle when several
        vertices joined by very short edges share the track), else -1.
    vertices : tuple of int
        Every medial vertex inside the track.
    slots : tuple of (int, int)
        ``(sample, tau)`` counter-clockwise round the track.
    s_range : tuple of float or None
        Arc lengths of the two samples along ``edge`` (the second smaller than the first for
        the track that closes a vertexless loop).
    """

    index: int
    type: int
    edge: int
    vertex: int
    vertices: tuple[int, ...]
    slots: tuple[tuple[int, int], ...]
    s_range: tuple[float, float] | None

    @property
    def has_vertex(self) -> bool:
        return self.vertex >= 0

    @property
    def touches_concave_corner(self) -> bool:
        return self.type in (3, 4)


@dataclass(frozen=True, eq=False)
class Tracks:
    """All tracks of a medial axis (§5.1).

    Attributes
    ----------
    axis : MedialAxis
    size : float
        Target element size h: samples are at most this far apart along an edge.
    crosses : CornerCrosses
    samples : Samples
    edge_sample_offsets : (E + 1,) int
        The samples of edge ``e`` are ``edge_sample_offsets[e]:edge_sample_offsets[e + 1]``,
        by increasing arc length.
    vertex_cluster : (V,) int
        The vertex track (cluster) of each medial vertex.
    cluster_track : (C,) int
        The track of each cluster.
    type : (T,) int
    edge : (T,) int
    vertex : (T,) int
    s_lo, s_hi : (T,) float
        Arc lengths of the two samples of an edge track (NaN for vertex tracks).
    slot_offsets : (T + 1,) int
    slot_sample, slot_tau : (Q,) int
    """

    axis: MedialAxis
    size: float
    crosses: CornerCrosses
    samples: Samples
    edge_sample_offsets: np.ndarray
    vertex_cluster: np.ndarray
    cluster_track: np.ndarray
    type: np.ndarray
    edge: np.ndarray
    vertex: np.ndarray
    s_lo: np.ndarray
    s_hi: np.ndarray
    slot_offsets: np.ndarray
    slot_sample: np.ndarray
    slot_tau: np.ndarray

    def __len__(self) -> int:
        return int(self.type.size)

    def __getitem__(self, index: int) -> Track:
        lo, hi = self.slot_offsets[index], self.slot_offsets[index + 1]
        edge = int(self.edge[index])
        vertex = int(self.vertex[index])
        members = ()
        if vertex >= 0:
            order, bounds = self._members
            c = self.vertex_cluster[vertex]
            members = tuple(sorted(order[bounds[c] : bounds[c + 1]].tolist()))
        return Track(
            index=int(index),
            type=int(self.type[index]),
            edge=edge,
            vertex=vertex,
            vertices=members,
            slots=tuple(
                zip(
                    self.slot_sample[lo:hi].tolist(),
                    self.slot_tau[lo:hi].tolist(),
                    strict=True,
                )
            ),
            s_range=(float(self.s_lo[index]), float(self.s_hi[index])) if edge >= 0 else None,
        )

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @cached_property
    def _members(self) -> tuple[np.ndarray, np.ndarray]:
        """Medial vertices grouped by cluster: ``order[bounds[c]:bounds[c + 1]]``."""
        order = np.argsort(self.vertex_cluster, kind="stable")
        count = self.cluster_track.size
        return order, np.searchsorted(self.vertex_cluster[order], np.arange(count + 1))

    def counts(self) -> dict[int, int]:
        """Number of tracks of each type, ``{1: .., 2: .., 3: .., 4: ..}``."""
        found = np.bincount(self.type, minlength=5)
        return {t: int(found[t]) for t in TRACK_TYPES}

    @cached_property
    def slot_track(self) -> np.ndarray:
        """(Q,) int: the track of each slot."""
        return np.repeat(np.arange(len(self)), np.diff(self.slot_offsets))

    @cached_property
    def slot_out(self) -> np.ndarray:
        """(Q,) bool: the sample's bisector vector points out of the track (S1 of Fig. 7)."""
        forward = self.samples.forward[self.slot_sample]
        return np.where(self.slot_tau > 0, ~forward, forward)

    def pieces(self) -> dict[str, np.ndarray]:
        """The boundary pieces of every track, in counter-clockwise order.

        Returns
        -------
        dict with
            ``track`` (p,) int; ``a_sample``, ``a_side``, ``b_sample``, ``b_side`` (p,) int:
            each piece runs forward along its loop from foot ``a_side`` of sample
            ``a_sample`` to foot ``b_side`` of ``b_sample`` (side 0 left, 1 right of the
            edge). Tracks without samples (the disc) have no piece: they hold whole loops.
        """
        counts = np.diff(self.slot_offsets)
        q = self.slot_sample.size
        idx = np.arange(q)
        start = np.repeat(self.slot_offsets[:-1], counts)
        nxt = np.where(idx + 1 < start + np.repeat(counts, counts), idx + 1, start)
        tau = self.slot_tau
        return {
            "track": self.slot_track,
            "a_sample": self.slot_sample,
            "a_side": np.where(tau > 0, 1, 0),
            "b_sample": self.slot_sample[nxt],
            "b_side": np.where(tau[nxt] > 0, 0, 1),
        }


def build_tracks(axis: MedialAxis, size: float | None = None) -> Tracks:
    """Sample the medial axis and cut it into tracks (§5.1).

    The samples along every edge (:func:`_edge_sample_counts`), the tracks between
    consecutive samples of an edge (:func:`_edge_tracks`) and one track per cluster of
    vertices (:func:`_slots`), each typed (:func:`_track_types`).

    Parameters
    ----------
    axis : MedialAxis
    size : float, optional
        Target element size h; samples are at most ``size`` apart along every edge, and the
        first sample of an edge is at most ``size / 2`` from its vertex. Default:
        :func:`quadblock.sizing.default_size` (diagonal / 40).
    """
    size = resolve_size(axis.domain, size, within_domain=False)
    crosses = CornerCrosses.of(axis.domain)
    clusters = vertex_clusters(axis, CLUSTER_FRACTION * size, max_extent=CLUSTER_EXTENT * size)
    k, vertexless = _edge_sample_counts(axis, clusters, size)
    lengths = axis.edge_length
    edge_of = np.repeat(np.arange(axis.edge_count), k)
    j = np.arange(edge_of.size) - np.repeat(np.cumsum(k) - k, k)
    shift = np.where(vertexless[edge_of], 0.0, 0.5)
    s = (j + shift) * lengths[edge_of] / np.maximum(k[edge_of], 1)
    samples = sample_edges(axis, crosses, edge_of, s)
    offsets = np.concatenate([[0], np.cumsum(k)])
    t_edge, first, second = _edge_tracks(k, vertexless, offsets)
    n_edge_tracks = t_edge.size
    n_clusters = clusters.count
    rep = cluster_representatives(axis, clusters) if n_clusters else np.zeros(0, np.int64)
    slot_sample, slot_tau, slot_offsets = _slots(clusters, offsets, first=first, second=second)
    edge = np.concatenate([t_edge, np.full(n_clusters, -1)]).astype(np.int64)
    vertex = np.concatenate([np.full(n_edge_tracks, -1), rep]).astype(np.int64)
    s_lo = np.concatenate([samples.s[first], np.full(n_clusters, np.nan)])
    s_hi = np.concatenate([samples.s[second], np.full(n_clusters, np.nan)])
    cluster_track = n_edge_tracks + np.arange(n_clusters)
    return Tracks(
        axis=axis,
        size=size,
        crosses=crosses,
        samples=samples,
        edge_sample_offsets=offsets.astype(np.int64),
        vertex_cluster=np.asarray(clusters.label, dtype=np.int64),
        cluster_track=cluster_track.astype(np.int64),
        type=_track_types(samples, slot_sample, slot_offsets, vertex),
        edge=edge,
        vertex=vertex,
        s_lo=s_lo,
        s_hi=s_hi,
        slot_offsets=slot_offsets,
        slot_sample=slot_sample,
        slot_tau=slot_tau,
    )


def _edge_sample_counts(axis: MedialAxis, clusters, size: float):
    """``(k, vertexless)``: the number of samples on every edge (0 inside a cluster), and the
    closed edges without a vertex."""
    ev = axis.edge_vertices
    vertexless = ev[:, 0] < 0
    cl = np.full(ev.shape, -1, dtype=np.int64)
    cl[~vertexless] = clusters.label[ev[~vertexless]]
    closed = vertexless | (cl[:, 0] == cl[:, 1])
    # An even count: no sample at an edge's midpoint. On an edge symmetric about its middle
    # the medial angle there is often exactly critical, and a sample on it gave its count
    # to the track on one side or the other by rounding (the diamond-hole plate's +1 went
    # half a track off its mirror line).
    k = 2 * np.maximum(np.ceil(axis.edge_length / (2 * size)).astype(np.int64), 1)
    k = np.where(closed & ~vertexless, np.maximum(k, 2), k)
    k = np.where(vertexless, np.maximum(k, 3), k)
    return np.where(clusters.tree, 0, k), vertexless


def _edge_tracks(k: np.ndarray, vertexless: np.ndarray, offsets: np.ndarray):
    """``(edge, first, second)`` of the tracks between consecutive samples of an edge (a
    closed edge without a vertex closes round, from its last sample to its first)."""
    between = np.maximum(k - 1, 0) + np.where(vertexless, 1, 0)
    t_edge = np.repeat(np.arange(k.size), between)
    jj = np.arange(t_edge.size) - np.repeat(np.cumsum(between) - between, between)
    first = offsets[t_edge] + jj
    second = np.where(jj + 1 < k[t_edge], first + 1, offsets[t_edge])
    return t_edge, first, second


def _slots(clusters, offsets: np.ndarray, *, first: np.ndarray, second: np.ndarray):
    """``(slot_sample, slot_tau, slot_offsets)`` of the edge tracks, then the vertex tracks.

    A vertex track's slots are the sample nearest the vertex on each edge leaving its
    cluster; the track lies behind a sample at an edge's start (tau = -1) and ahead of one
    at its end (tau = +1).
    """
    ce, cs = clusters.end_edge, clusters.end_side
    v_slots_sample = np.where(cs == 0, offsets[ce], offsets[ce + 1] - 1)
    v_slots_tau = np.where(cs == 0, -1, 1)
    v_counts = np.diff(clusters.end_offsets)
    n_edge_tracks = first.size
    slot_sample = np.concatenate(
        [np.stack([first, second], axis=1).reshape(-1), np.asarray(v_slots_sample, np.int64)]
    ).astype(np.int64)
    slot_tau = np.concatenate(
        [np.tile([1, -1], n_edge_tracks), np.asarray(v_slots_tau, np.int64)]
    ).astype(np.int64)
    counts = np.concatenate([np.full(n_edge_tracks, 2), np.asarray(v_counts, np.int64)])
    slot_offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return slot_sample, slot_tau, slot_offsets


def _track_types(samples, slot_sample, slot_offsets, vertex: np.ndarray) -> np.ndarray:
    """The type of every track (module docstring): a vertex in it, a radius to a concave
    corner among its slots."""
    touches = np.any(samples.corner >= 0, axis=1)[slot_sample]
    concave = np.zeros(vertex.size, dtype=bool)
    has_slots = np.diff(slot_offsets) > 0
    if slot_sample.size:
        reduced = np.maximum.reduceat(touches.astype(np.int64), slot_offsets[:-1][has_slots])
        concave[has_slots] = reduced > 0
    has_vertex = vertex >= 0
    return 1 + has_vertex.astype(np.int64) + 2 * concave.astype(np.int64)


def tracks_of(domain: Domain, size: float | None = None) -> Tracks:
    """The medial axis of ``domain`` and its tracks for target element size ``size``."""
    return build_tracks(medial_axis(domain), size)
