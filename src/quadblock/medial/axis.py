"""The medial axis of a domain, from the exact Voronoi diagram of its boundary (paper §5).

The MA is "the locus of the centres of all maximal inscribed circles" (§5): a graph of medial
vertices (branch points and ends, degree != 2) joined by medial edges. It is computed here from
the Voronoi diagram of the boundary *segments* (Boost.Polygon through pyvoronoi), which is exact
for polygons and includes the parabolic arcs that a concave corner makes with the sides facing
it:

1. every loop is sampled into a polyline (:func:`sample_boundary`; straight curves are one
   segment, curved ones are sampled within the domain's ``tolerance.sample``) and each segment
   remembers its loop, curve and parameter range, so that the feet of the radii map back to the
   model's curves;
2. coordinates are translated to the bounding-box minimum and scaled to integers by a power of
   two close to ``1e9 / diagonal`` (a power of two keeps mirror-symmetric input symmetric after
   rounding);
3. only the *primary* Voronoi edges inside the domain are kept: secondary edges (between a
   segment and its own end points) and edges outside the outer loop or inside holes are
   dropped; parabolic edges are discretised (pyvoronoi's ``DiscretizeCurvedEdge``) where their
   chord would leave the parabola by more than the sampling tolerance;
4. branches that only come from sampling are pruned: a leaf edge that ends at a boundary vertex
   that is not a model corner (a convex polyline vertex of a sampled curve), and an interior leaf
   whose maximal circles hug the boundary between their two feet within a few sampling
   tolerances (the "fan" of bisectors that a sampled convex arc makes, see
   :data:`SPURIOUS_BULGE`); edges that end at a model corner are never pruned;
5. the kept Voronoi edges are chained into medial edges between medial vertices; edges shorter
   than :data:`CONTRACT_RELATIVE` of the diagonal (numerical splits of one vertex, such as the
   centre of a regular polygon) are contracted.

An annulus's MA is one closed medial edge with no vertex; a disc's MA degenerates to a single
medial vertex whose feet go all round the circle.

The cyclic order of the edges around a medial vertex is taken from the Voronoi diagram's own
combinatorics (``rot_next = twin(prev)``), never from angles, so tangent or near-coincident
edges cannot be mis-ordered.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadblock.errors import AttemptError, InternalError
from quadblock.geometry.curves import LineSegment
from quadblock.geometry.domain import Domain
from quadblock.tolerance import MEDIAL_CONTRACT_RELATIVE as CONTRACT_RELATIVE

#: Integer coordinates span about this many units across the domain (Boost takes int32).
SCALE_TARGET = 1e9
#: An interior leaf whose circles stay within this many ``tolerance.sample`` of the boundary
#: between their feet only comes from sampling a curve: it is pruned (step 4 of the module doc).
SPURIOUS_BULGE = 4.0
#: Boundary vertices probed along the boundary between two feet for that test.
PATH_PROBES = 16
#: A parabolic edge is discretised where its chord strays from it by more than this many
#: ``tolerance.sample``.
PARABOLA_DEVIATION = 0.5
#: Newton steps that move a foot from the sampled polyline onto its curve.
NEWTON_STEPS = 4


@dataclass(frozen=True, eq=False)
class BoundaryPolyline:
    """The domain's loops as one closed polyline each, with where every vertex came from.

    Vertex ``k`` starts segment ``k`` (from ``points[k]`` to ``points[next[k]]``). Voronoi
    *sites* are numbered ``k`` for segment ``k`` and ``size + k`` for the point ``points[k]``.

    Attributes
    ----------
    points : (m, 2) float
        Polyline vertices, loop after loop (outer loop first), each loop in its own direction
        (the domain on the left).
    loop, curve : (m,) int
        Loop index and curve index (within the loop) of segment ``k``.
    t0, t1 : (m,) float
        Curve parameters at the start and end of segment ``k``.
    next, prev : (m,) int
        Neighbouring vertices along the loop.
    corner : (m,) int
        Index into ``domain.corners`` of a model corner at vertex ``k``, or -1.
    s : (m,) float
        Arc length along the polyline of its loop from the loop's first vertex.
    loop_offsets : (L + 1,) int
        Loop ``l`` holds vertices ``loop_offsets[l]:loop_offsets[l + 1]``.
    loop_length : (L,) float
        Length of each loop's polyline.
    """

    domain: Domain
    points: np.ndarray
    loop: np.ndarray
    curve: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    next: np.ndarray
    prev: np.ndarray
    corner: np.ndarray
    s: np.ndarray
    loop_offsets: np.ndarray
    loop_length: np.ndarray

    @property
    def size(self) -> int:
        return int(self.points.shape[0])

    @cached_property
    def segment_length(self) -> np.ndarray:
        """(m,) float: length of segment ``k``."""
        return np.hypot(*(self.points[self.next] - self.points).T)

    def is_point_site(self, sites) -> np.ndarray:
        return np.asarray(sites) >= self.size

    def site_vertex(self, sites) -> np.ndarray:
        """(k,) int: the vertex of a point site, the start vertex of a segment site."""
        sites = np.asarray(sites)
        return np.where(sites >= self.size, sites - self.size, sites)

    def project(self, sites, points):
        """Feet of ``points`` on ``sites``: the nearest point of each site.

        Parameters
        ----------
        sites : (k,) int
        points : (k, 2) float

        Returns
        -------
        feet : (k, 2) float
        distance : (k,) float
        s : (k,) float
            Arc length of each foot along its loop's polyline.
        """
        sites = np.asarray(sites, dtype=np.int64)
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        vertex = self.site_vertex(sites)
        a = self.points[vertex]
        d = self.points[self.next[vertex]] - a
        lam = _foot_parameters(points, a, d, sites < self.size)
        feet = a + lam[:, None] * d
        distance = np.hypot(*(points - feet).T)
        s = self.s[vertex] + lam * self.segment_length[vertex]
        return feet, distance, s

    @cached_property
    def _curved(self) -> np.ndarray:
        """(m,) bool: segment ``k`` samples a curve that is not a straight line."""
        flags = np.zeros(self.size, dtype=bool)
        for li, loop in enumerate(self.domain.loops):
            lo, hi = self.loop_offsets[li], self.loop_offsets[li + 1]
            straight = np.array([isinstance(c, LineSegment) for c in loop.curves])
            flags[lo:hi] = ~straight[self.curve[lo:hi]]
        return flags

    def curve_location(
        self, sites, points
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Feet of ``points`` on the model's curves near ``sites``: the true nearest points.

        The foot on the polyline gives the curve and a first parameter (interpolated in the
        sampled segment); :data:`NEWTON_STEPS` Newton steps of the projection onto the curve
        refine it, one vectorised call per curve. Feet at a model corner stay at the corner.

        Parameters
        ----------
        sites : (k,) int
        points : (k, 2) float

        Returns
        -------
        loop, curve : (k,) int
        t : (k,) float
            Curve parameter of each foot.
        feet : (k, 2) float
            The feet on the curves.
        """
        sites = np.asarray(sites, dtype=np.int64).reshape(-1)
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        feet, _, _ = self.project(sites, points)
        vertex = self.site_vertex(sites)
        a = self.points[vertex]
        d = self.points[self.next[vertex]] - a
        lam = _foot_parameters(feet, a, d, sites < self.size)
        t = self.t0[vertex] + lam * (self.t1[vertex] - self.t0[vertex])
        loops = self.loop[vertex]
        curves = self.curve[vertex]
        at_corner = (sites >= self.size) & (self.corner[vertex] >= 0)
        refine = self._curved[vertex] & ~at_corner
        if sites.size and refine.any():
            keys = loops[refine] * (1 << 32) + curves[refine]
            chosen = np.flatnonzero(refine)
            for key in np.unique(keys):
                idx = chosen[keys == key]
                curve = self.domain.loops[int(key >> 32)].curves[int(key & 0xFFFFFFFF)]
                tk = t[idx]
                target = points[idx]
                for _ in range(NEWTON_STEPS):
                    # Newton on f(t) = (C(t) - P) . C'(t), with C'' by central differences.
                    p = np.asarray(curve.point(tk)).reshape(-1, 2)
                    dp = np.asarray(curve.derivative(tk)).reshape(-1, 2)
                    hi = np.minimum(tk + 1e-6, 1.0)
                    lo = np.maximum(tk - 1e-6, 0.0)
                    ddp = (
                        np.asarray(curve.derivative(hi)).reshape(-1, 2)
                        - np.asarray(curve.derivative(lo)).reshape(-1, 2)
                    ) / np.maximum(hi - lo, 1e-300)[:, None]
                    f = np.einsum("ij,ij->i", p - target, dp)
                    df = np.einsum("ij,ij->i", dp, dp) + np.einsum("ij,ij->i", p - target, ddp)
                    gauss = np.einsum("ij,ij->i", dp, dp)
                    df = np.where(df > 0.1 * gauss, df, gauss)
                    tk = np.clip(tk - f / np.where(df > 0, df, 1.0), 0.0, 1.0)
                t[idx] = tk
                feet[idx] = np.asarray(curve.point(tk)).reshape(-1, 2)
        return loops, curves, t, feet


def _foot_parameters(points, a, d, segment) -> np.ndarray:
    """(k,) float: where the foot of each of ``points`` lies on the segment ``a + lam d``,
    ``lam`` in [0, 1]; 0 where ``segment`` is False (a point site: its vertex ``a``)."""
    length2 = np.einsum("ij,ij->i", d, d)
    lam = np.einsum("ij,ij->i", points - a, d) / np.where(length2 > 0, length2, 1.0)
    return np.where(segment, np.clip(lam, 0.0, 1.0), 0.0)


def sample_boundary(domain: Domain) -> BoundaryPolyline:
    """Sample every loop of ``domain`` into a polyline (step 1 of the module docstring).

    Straight curves give one segment; other curves are sampled with ``Curve.sample_params``
    within ``domain.tolerance.sample``. A model corner is always a polyline vertex.
    """
    deviation = domain.tolerance.sample
    corner_at = {(c.loop, c.curve): i for i, c in enumerate(domain.corners)}
    points, loops, curves, t0s, t1s, corners = [], [], [], [], [], []
    offsets = [0]
    for li, loop in enumerate(domain.loops):
        count = 0
        sides = [c for c in loop.curves if isinstance(c, LineSegment)]
        if len(sides) == len(loop.curves):
            # A polygon: one segment per side, parameters 0 .. 1.
            k = len(loop.curves)
            points.append(np.array([c.p0 for c in sides], dtype=np.float64).reshape(-1, 2))
            loops.append(np.full(k, li))
            curves.append(np.arange(k))
            t0s.append(np.zeros(k))
            t1s.append(np.ones(k))
            mark = np.full(k, -1)
            for (cl, ci), index in corner_at.items():
                if cl == li:
                    mark[ci] = index
            corners.append(mark)
            offsets.append(offsets[-1] + k)
            continue
        for ci, curve in enumerate(loop.curves):
            if isinstance(curve, LineSegment):
                params = np.array([0.0, 1.0])
                pts = curve.p0[None, :]
            else:
                params = np.asarray(curve.sample_params(deviation), dtype=float)
                pts = np.asarray(curve.point(params[:-1]), dtype=float).reshape(-1, 2)
            k = params.size - 1
            points.append(pts)
            loops.append(np.full(k, li))
            curves.append(np.full(k, ci))
            t0s.append(params[:-1])
            t1s.append(params[1:])
            mark = np.full(k, -1)
            mark[0] = corner_at.get((li, ci), -1)
            corners.append(mark)
            count += k
        offsets.append(offsets[-1] + count)
    pts = np.concatenate(points)
    loop_offsets = np.asarray(offsets)
    idx = np.arange(pts.shape[0])
    start = np.repeat(loop_offsets[:-1], np.diff(loop_offsets))
    end = np.repeat(loop_offsets[1:], np.diff(loop_offsets))
    nxt = np.where(idx + 1 < end, idx + 1, start)
    prv = np.where(idx - 1 >= start, idx - 1, end - 1)
    seg = np.hypot(*(pts[nxt] - pts).T)
    cum = np.cumsum(seg) - seg
    s = cum - cum[start]
    loop_length = np.add.reduceat(seg, loop_offsets[:-1]) if pts.shape[0] else np.zeros(0)
    return BoundaryPolyline(
        domain=domain,
        points=pts,
        loop=np.concatenate(loops),
        curve=np.concatenate(curves),
        t0=np.concatenate(t0s),
        t1=np.concatenate(t1s),
        next=nxt,
        prev=prv,
        corner=np.concatenate(corners),
        s=s,
        loop_offsets=loop_offsets,
        loop_length=loop_length,
    )


@dataclass(frozen=True)
class MedialPoint:
    """A point of the medial axis with its maximal circle (§5).

    Attributes
    ----------
    point : (2,) float
    radius : float
        Radius of the maximal inscribed circle.
    sites : (k,) int
        Boundary sites (see :class:`BoundaryPolyline`) the circle touches.
    feet : (k, 2) float
        Touching points on the boundary, counter-clockwise around the point.
    radii : (k, 2) float
        Unit medial radii, from the point to each foot.
    """

    point: np.ndarray
    radius: float
    sites: np.ndarray
    feet: np.ndarray
    radii: np.ndarray

    @property
    def medial_angle(self) -> float:
        """Angle between the two medial radii, in (0, pi] (§5); for a medial vertex the
        smallest angle between two consecutive radii."""
        angles = self.medial_angles
        return float(angles.min()) if angles.size else math.pi

    @property
    def medial_angles(self) -> np.ndarray:
        """(k,) float: unsigned angles between consecutive radii (one value for two radii)."""
        r = self.radii
        if r.shape[0] < 2:
            return np.zeros(0)
        if r.shape[0] == 2:
            return np.array([_unsigned_angle(r[0], r[1])])
        return np.array([_unsigned_angle(r[i], r[(i + 1) % len(r)]) for i in range(len(r))])


def _unsigned_angle(a, b) -> float:
    return float(math.atan2(abs(a[0] * b[1] - a[1] * b[0]), float(np.dot(a, b))))


@dataclass(frozen=True, eq=False)
class MedialAxis:
    """The medial axis as a graph (see the module docstring).

    Attributes
    ----------
    domain : Domain
    boundary : BoundaryPolyline
        The sampled boundary whose Voronoi diagram this is.
    vertex_points : (V, 2) float
        Medial vertices: branch points (degree >= 3) and ends (degree 1; on the boundary at a
        convex corner, or inside at a curvature maximum). A disc's axis is one vertex of
        degree 0.
    vertex_radius : (V,) float
    vertex_corner : (V,) int
        Index into ``domain.corners`` of an end that sits on a convex corner, else -1.
    vertex_end_offsets : (V + 1,) int
    vertex_end_edge, vertex_end_side : (K,) int
        The edge ends at each vertex in counter-clockwise order: edge ``vertex_end_edge[i]``
        starts (side 0) or ends (side 1) at the vertex.
    edge_vertices : (E, 2) int
        Start and end vertex of each medial edge; ``(-1, -1)`` for a closed edge without
        vertex (the axis of an annulus).
    edge_offsets : (E + 1,) int
        Edge ``e`` is the polyline ``points[edge_offsets[e]:edge_offsets[e + 1]]``.
    points : (P, 2) float
    radius : (P,) float
    arclength : (P,) float
        Arc length from the start of its edge.
    left_site, right_site : (P,) int
        Sites on the left and right of the piece from point ``p`` to ``p + 1`` of its edge
        (seen along the edge); -1 on the last point of an edge.
    """

    domain: Domain
    boundary: BoundaryPolyline
    vertex_points: np.ndarray
    vertex_radius: np.ndarray
    vertex_corner: np.ndarray
    vertex_end_offsets: np.ndarray
    vertex_end_edge: np.ndarray
    vertex_end_side: np.ndarray
    edge_vertices: np.ndarray
    edge_offsets: np.ndarray
    points: np.ndarray
    radius: np.ndarray
    arclength: np.ndarray
    left_site: np.ndarray
    right_site: np.ndarray

    # -- graph --------------------------------------------------------------------------------
    @property
    def vertex_count(self) -> int:
        return int(self.vertex_points.shape[0])

    @property
    def edge_count(self) -> int:
        return int(self.edge_vertices.shape[0])

    @cached_property
    def vertex_degree(self) -> np.ndarray:
        """(V,) int."""
        return np.diff(self.vertex_end_offsets)

    @cached_property
    def edge_length(self) -> np.ndarray:
        """(E,) float."""
        if self.edge_count == 0:
            return np.zeros(0)
        return self.arclength[self.edge_offsets[1:] - 1].copy()

    @property
    def is_point(self) -> bool:
        """True when the axis degenerates to one vertex (a disc)."""
        return self.edge_count == 0

    def polyline(self, edge: int) -> np.ndarray:
        """(k, 2) float: the points of medial edge ``edge``, from its start to its end."""
        return self.points[self.edge_offsets[edge] : self.edge_offsets[edge + 1]]

    def vertex_ends(self, vertex: int) -> list[tuple[int, int]]:
        """``(edge, side)`` of the edges at ``vertex``, counter-clockwise."""
        lo, hi = self.vertex_end_offsets[vertex], self.vertex_end_offsets[vertex + 1]
        return list(
            zip(
                self.vertex_end_edge[lo:hi].tolist(),
                self.vertex_end_side[lo:hi].tolist(),
                strict=True,
            )
        )

    @property
    def length(self) -> float:
        return float(self.edge_length.sum())

    # -- points of edges ----------------------------------------------------------------------
    @cached_property
    def _key(self) -> tuple[np.ndarray, np.ndarray]:
        """A global increasing arc-length key over all points (edges one unit apart)."""
        lengths = self.edge_length
        base = np.concatenate([[0.0], np.cumsum(lengths + 1.0)])[:-1]
        per_point = np.repeat(base, np.diff(self.edge_offsets))
        return base, per_point + self.arclength

    def locate(self, edges, s):
        """Points at arc lengths ``s`` along ``edges``, with their two sites.

        Parameters
        ----------
        edges : (k,) int
        s : (k,) float
            Arc length from each edge's start (clipped to the edge).

        Returns
        -------
        points : (k, 2) float
        piece : (k,) int
            Index of the polyline point that starts the piece holding each point.
        tangent : (k, 2) float
            Unit direction of the edge there.
        """
        edges = np.asarray(edges, dtype=np.int64).reshape(-1)
        s = np.clip(np.asarray(s, dtype=float).reshape(-1), 0.0, self.edge_length[edges])
        base, key = self._key
        piece = np.searchsorted(key, base[edges] + s, side="right") - 1
        piece = np.clip(piece, self.edge_offsets[edges], self.edge_offsets[edges + 1] - 2)
        a, b = self.points[piece], self.points[piece + 1]
        span = self.arclength[piece + 1] - self.arclength[piece]
        frac = np.where(span > 0, (s - self.arclength[piece]) / np.where(span > 0, span, 1), 0)
        points = a + np.clip(frac, 0.0, 1.0)[:, None] * (b - a)
        d = b - a
        norm = np.hypot(*d.T)
        tangent = d / np.where(norm > 0, norm, 1.0)[:, None]
        return points, piece, tangent

    def edge_points(self, edges, s) -> dict[str, np.ndarray]:
        """Medial points at arc lengths ``s`` along ``edges``, vectorised.

        Returns
        -------
        dict with
            ``points`` (k, 2), ``tangent`` (k, 2), ``sites`` (k, 2) [left, right],
            ``feet`` (k, 2, 2) on the model's curves, ``radii`` (k, 2, 2) unit vectors to
            them, ``radius`` (k,), ``foot_s`` (k, 2) arc length of the feet along their
            loop's polyline (which orders them along the loop),
            ``medial_angle`` (k,) in [0, pi].
        """
        points, piece, tangent = self.locate(edges, s)
        sites = np.stack([self.left_site[piece], self.right_site[piece]], axis=1)
        foot_s = np.empty((points.shape[0], 2))
        # The radii point at the true feet on the curves, not at the sampled polyline; the
        # polyline's arc length still orders the feet along their loop.
        true_feet = np.empty((points.shape[0], 2, 2))
        for side in (0, 1):
            foot_s[:, side] = self.boundary.project(sites[:, side], points)[2]
            true_feet[:, side] = self.boundary.curve_location(sites[:, side], points)[3]
        vec = true_feet - points[:, None, :]
        norm = np.hypot(vec[..., 0], vec[..., 1])
        radii = vec / np.where(norm > 0, norm, 1.0)[..., None]
        cos = np.clip(np.einsum("ij,ij->i", radii[:, 0], radii[:, 1]), -1.0, 1.0)
        return {
            "points": points,
            "tangent": tangent,
            "sites": sites,
            "feet": true_feet,
            "radii": radii,
            "radius": norm.mean(axis=1),
            "foot_s": foot_s,
            "medial_angle": np.arccos(cos),
        }

    def edge_point(self, edge: int, s: float) -> MedialPoint:
        """The medial point at arc length ``s`` along ``edge`` (its two radii: left, right)."""
        d = self.edge_points([edge], [s])
        return MedialPoint(
            d["points"][0], float(d["radius"][0]), d["sites"][0], d["feet"][0], d["radii"][0]
        )

    # -- vertices -----------------------------------------------------------------------------
    def end_sites(self, edge: int, side: int) -> tuple[int, int]:
        """Sites ``(left, right)`` of edge ``edge`` seen leaving its end ``side``."""
        if side == 0:
            p = self.edge_offsets[edge]
            return int(self.left_site[p]), int(self.right_site[p])
        p = self.edge_offsets[edge + 1] - 2
        return int(self.right_site[p]), int(self.left_site[p])

    def vertex_point(self, vertex: int, spacing: float = math.radians(10.0)) -> MedialPoint:
        """The medial vertex ``vertex`` with all its feet, counter-clockwise.

        Between two consecutive edges the circle touches one site, or, where sampling branches
        were pruned (the cap of a curved end, the disc), a whole piece of boundary: that piece
        is represented by feet about ``spacing`` radians apart.
        """
        centre = self.vertex_points[vertex]
        radius = float(self.vertex_radius[vertex])
        ends = self.vertex_ends(vertex)
        b = self.boundary
        sites: list[int] = []
        if not ends:
            # The degenerate axis of a disc: the circle touches the whole outer loop.
            lo, hi = b.loop_offsets[0], b.loop_offsets[1]
            sites = list(range(lo, hi))
        for i, (edge, side) in enumerate(ends):
            start_site = self.end_sites(edge, side)[0]
            nxt_edge, nxt_side = ends[(i + 1) % len(ends)]
            stop_site = self.end_sites(nxt_edge, nxt_side)[1]
            sites.append(start_site)
            if stop_site != start_site:
                sites.extend(self._sites_between(start_site, stop_site, centre, radius))
                sites.append(stop_site)
        sites_arr = np.asarray(sites, dtype=np.int64)
        if sites_arr.size == 0:
            return MedialPoint(centre, radius, sites_arr, np.zeros((0, 2)), np.zeros((0, 2)))
        feet = b.curve_location(sites_arr, np.repeat(centre[None], sites_arr.size, axis=0))[3]
        vec = feet - centre
        angle = np.arctan2(vec[:, 1], vec[:, 0])
        # Keep one foot per direction, spaced by at least ``spacing``, in CCW order.
        order = np.argsort(angle, kind="stable")
        chosen, last = [], None
        for k in order:
            if last is None or angle[k] - last >= spacing:
                chosen.append(k)
                last = angle[k]
        if len(chosen) > 1 and angle[chosen[0]] + 2 * math.pi - angle[chosen[-1]] < spacing:
            chosen.pop()
        keep = np.asarray(chosen)
        norm = np.hypot(*vec[keep].T)
        radii = vec[keep] / np.where(norm > 0, norm, 1.0)[:, None]
        return MedialPoint(centre, radius, sites_arr[keep], feet[keep], radii)

    def _sites_between(self, first: int, last: int, centre, radius: float) -> list[int]:
        """Point sites of the boundary vertices strictly between two feet (forward), that lie
        on the maximal circle within the pruning tolerance."""
        b = self.boundary
        m = b.size
        v0 = int(b.next[b.site_vertex([first])[0]])
        vl = int(b.site_vertex([last])[0])
        if last >= m:
            vl = int(b.prev[vl])
        loop = int(b.loop[v0])
        if int(b.loop[vl]) != loop:
            return []
        lo, hi = int(b.loop_offsets[loop]), int(b.loop_offsets[loop + 1])
        count = (vl - v0) % (hi - lo) + 1
        idx = lo + (v0 - lo + np.arange(count)) % (hi - lo)
        dist = np.hypot(*(b.points[idx] - centre).T)
        slack = SPURIOUS_BULGE * self.domain.tolerance.sample
        return (m + idx[dist <= radius + slack]).tolist()

    # -- queries --------------------------------------------------------------------------
    def distance(self, points) -> np.ndarray:
        """(k,) float: distance from each of ``points`` ((k, 2) float) to the axis."""
        from shapely import points as make_points
        from shapely.geometry import LineString, MultiLineString, MultiPoint

        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.is_point:
            geom = MultiPoint(self.vertex_points)
        else:
            geom = MultiLineString([LineString(self.polyline(e)) for e in range(self.edge_count)])
        return np.asarray(geom.distance(make_points(pts)), dtype=float)


# ---------------------------------------------------------------------------------------------
# Construction
# ---------------------------------------------------------------------------------------------


def medial_axis(domain: Domain) -> MedialAxis:
    """The medial axis of ``domain`` (see the module docstring for the steps; paper §5).

    Raises
    ------
    InternalError
        If the Voronoi diagram does not give a connected axis with one cycle per hole.
    """
    boundary = sample_boundary(domain)
    pts = boundary.points
    origin = pts.min(axis=0)
    span = float(np.hypot(*(pts.max(axis=0) - origin)))
    factor = 2.0 ** math.floor(math.log2(SCALE_TARGET / span))
    q = np.rint((pts - origin) * factor)
    if np.any(np.all(q == q[boundary.next], axis=1)):
        raise AttemptError("medial axis: two boundary vertices round to one integer point")
    pv, voronoi = _voronoi(q, boundary)
    start, end, vertices = voronoi.start, voronoi.end, voronoi.vertices
    site_of_cell = _sites_of_cells(voronoi.cell_info, boundary)
    h = np.arange(0, start.size, 2)
    ok = (voronoi.primary[h] == 1) & (start[h] >= 0) & (end[h] >= 0)
    h = h[ok]
    left = site_of_cell[voronoi.cell[h]]
    right = site_of_cell[voronoi.cell[h + 1]]
    mid = 0.5 * (vertices[start[h]] + vertices[end[h]])
    inside = _inside(boundary, q, left, right, mid)
    h, left, right = h[inside], left[inside], right[inside]
    va, vb = start[h], end[h]

    # -- discretise parabolic edges whose chord strays from the parabola ------------------
    tol_int = PARABOLA_DEVIATION * domain.tolerance.sample * factor
    interior = _discretised_parabolas(
        pv, q, boundary, h, left, right, voronoi.linear, vertices[va], vertices[vb], tol_int
    )

    # -- pruning ----------------------------------------------------------------------------
    radius_v = np.zeros(vertices.shape[0])
    for ends_, site in ((va, left), (vb, left)):
        _, d, _ = _project_int(boundary, q, site, vertices[ends_])
        radius_v[ends_] = d
    spur_start, spur_end = _spurious(domain, boundary, q, factor, left, right, vertices, va, vb)
    on_boundary = _boundary_vertex(boundary, q, left, vertices, va, vb, radius_v)
    keep = _prune(va, vb, spur_start, spur_end, on_boundary, boundary.corner)

    if not keep.any():
        return _point_axis(domain, boundary, vertices, va, vb, radius_v, origin, factor)

    kept = _KeptEdges(
        h[keep],
        left[keep],
        right[keep],
        va[keep],
        vb[keep],
        [interior[i] for i in np.flatnonzero(keep)],
    )
    diagram = _Diagram(vertices, radius_v, on_boundary, voronoi.rot_ccw, start, origin, factor)
    axis = _assemble(domain, boundary, diagram, kept)
    _check_topology(axis)
    return axis


@dataclass(frozen=True, eq=False)
class _Voronoi:
    """Boost's Voronoi diagram of the boundary segments as arrays, by half-edge.

    Attributes
    ----------
    start, end : (H,) int
        Vertices of every half-edge (-1 at infinity); half-edge ``i``'s twin is ``i ^ 1``.
    primary, linear : (H,) int
        Boost's flags (1 or 0).
    vertices : (V, 2) float
        In the integer coordinates of the diagram.
    cell : (H,) int
        The cell of every half-edge.
    cell_info : (C, 2) int
        Site and source category of every cell.
    rot_ccw : (H,) int
        The next half-edge counter-clockwise round the start vertex of each (-1 if none).
    """

    start: np.ndarray
    end: np.ndarray
    primary: np.ndarray
    linear: np.ndarray
    vertices: np.ndarray
    cell: np.ndarray
    cell_info: np.ndarray
    rot_ccw: np.ndarray


def _voronoi(q: np.ndarray, boundary: BoundaryPolyline):
    """pyvoronoi's diagram of the segments of ``q`` (integer points), and its arrays."""
    import pyvoronoi

    pv = pyvoronoi.Pyvoronoi(1)
    add = pv.AddSegment
    for a, b in zip(q.tolist(), q[boundary.next].tolist(), strict=True):
        add([a, b])
    pv.Construct()

    # Boost stores the two halves of an edge next to each other (twin = i ^ 1): reading the
    # even halves only halves the Python objects pyvoronoi builds.
    half = pv.CountEdges()
    get_edge = pv.GetEdge
    pairs = np.array(
        [
            (e.start, e.end, e.is_primary, e.is_linear)
            for e in (get_edge(i) for i in range(0, half, 2))
        ],
        dtype=np.int64,
    ).reshape(-1, 4)
    for probe in {0, half // 2 & ~1, half - 2}:
        if probe >= 0 and get_edge(probe).twin != probe + 1:
            raise InternalError("medial axis: unexpected Voronoi edge numbering")
    start = np.empty(half, dtype=np.int64)
    end = np.empty(half, dtype=np.int64)
    start[0::2], end[0::2] = pairs[:, 0], pairs[:, 1]
    start[1::2], end[1::2] = pairs[:, 1], pairs[:, 0]
    vertices = np.array([(v.X, v.Y) for v in pv.GetVertices()], dtype=float).reshape(-1, 2)
    cells = pv.GetCells()
    cell_info = np.array([(c.site, c.source_category) for c in cells], dtype=np.int64).reshape(
        -1, 2
    )
    cell, rot_ccw = _cell_rotation(cells, half)
    voronoi = _Voronoi(
        start,
        end,
        np.repeat(pairs[:, 2], 2),
        np.repeat(pairs[:, 3], 2),
        vertices,
        cell,
        cell_info,
        rot_ccw,
    )
    return pv, voronoi


def _cell_rotation(cells, half: int) -> tuple[np.ndarray, np.ndarray]:
    """The cell of every half-edge, and the next half-edge counter-clockwise round its start."""
    lengths = np.fromiter((len(c.edges) for c in cells), dtype=np.int64, count=len(cells))
    flat = np.fromiter(
        itertools.chain.from_iterable(c.edges for c in cells), dtype=np.int64, count=lengths.sum()
    )
    # The cell of every half-edge, and prev within its cell (listed counter-clockwise).
    cell = np.full(half, -1, dtype=np.int64)
    cell[flat] = np.repeat(np.arange(len(cells)), lengths)
    group_start = np.repeat(np.cumsum(lengths) - lengths, lengths)
    pos = np.arange(flat.size)
    prev_pos = np.where(pos == group_start, pos + np.repeat(lengths, lengths) - 1, pos - 1)
    prev_half = np.full(half, -1, dtype=np.int64)
    prev_half[flat] = flat[prev_pos]
    twin = np.arange(half) ^ 1
    # rot_ccw(h): the next half-edge counter-clockwise around the start vertex of h.
    return cell, np.where(prev_half >= 0, twin[np.maximum(prev_half, 0)], -1)


def _sites_of_cells(cell_info: np.ndarray, boundary: BoundaryPolyline) -> np.ndarray:
    """Site id of every Voronoi cell (pyvoronoi's categories: 1 start point, 2 end point,
    3 and 4 the segment itself)."""
    site, category = cell_info[:, 0], cell_info[:, 1]
    m = boundary.size
    out = np.where(
        category == 1,
        m + site,
        np.where(category == 2, m + boundary.next[np.clip(site, 0, m - 1)], site),
    )
    if np.any((category != 1) & (category != 2) & (category != 3) & (category != 4)):
        raise InternalError("medial axis: a Voronoi cell comes from an unexpected site")
    return out


def _project_int(boundary: BoundaryPolyline, q: np.ndarray, sites, points):
    """:meth:`BoundaryPolyline.project` in the integer coordinates ``q``."""
    m = boundary.size
    sites = np.asarray(sites, dtype=np.int64)
    vertex = np.where(sites >= m, sites - m, sites)
    a = q[vertex]
    d = q[boundary.next[vertex]] - a
    lam = _foot_parameters(points, a, d, sites < m)
    feet = a + lam[:, None] * d
    return feet, np.hypot(*(points - feet).T), lam


def _inside(boundary, q, left, right, mid) -> np.ndarray:
    """Voronoi edges inside the domain (step 3).

    Points of a segment's cell on the segment's left are inside (the domain is on the left of
    every loop); a point site's cell is inside exactly when its vertex is reflex, judged on
    the integer coordinates of the diagram.
    """
    m = boundary.size

    def left_of(site, at):
        a = q[site]
        d = q[boundary.next[site]] - a
        w = mid[at] - a
        return d[:, 0] * w[:, 1] - d[:, 1] * w[:, 0] > 0

    result = np.zeros(left.size, dtype=bool)
    seg_left = left < m
    result[seg_left] = left_of(left[seg_left], seg_left)
    rest = ~seg_left
    seg_right = rest & (right < m)
    result[seg_right] = left_of(right[seg_right], seg_right)
    points = rest & ~seg_right
    # Reflex in the integer coordinates Boost saw (exact in int64): rounding can turn a
    # nearly straight vertex the other way than the float polyline does.
    qi = q.astype(np.int64)
    v = left[points] - m
    a = qi[v] - qi[boundary.prev[v]]
    b = qi[boundary.next[v]] - qi[v]
    result[points] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] < 0
    return result


def _discretised_parabolas(pv, q, boundary, h, left, right, linear, p_start, p_end, tol_int):
    """Interior points (integer coordinates, (j, 2) float) of each kept edge, from start to end.

    A parabolic edge keeps its chord when the chord stays within ``tol_int`` of the parabola
    (its sagitta, ``(u1 - u0)^2 / (8 p)`` with ``p`` the focus-directrix distance, says so);
    otherwise pyvoronoi's ``DiscretizeCurvedEdge`` samples it.
    """
    m = boundary.size
    empty = np.zeros((0, 2))
    interior = [empty] * h.size
    curved = np.flatnonzero(linear[h] == 0)
    if curved.size == 0:
        return interior
    hl, lf, rt = h[curved], left[curved], right[curved]
    focus_site = np.where(lf >= m, lf, rt)
    line_site = np.where(lf >= m, rt, lf)
    focus = q[focus_site - m]
    a = q[np.clip(line_site, 0, m - 1)]
    d = q[boundary.next[np.clip(line_site, 0, m - 1)]] - a
    dl = np.hypot(*d.T)
    unit = d / np.where(dl > 0, dl, 1.0)[:, None]
    p = np.abs(unit[:, 0] * (focus - a)[:, 1] - unit[:, 1] * (focus - a)[:, 0])
    u0 = np.einsum("ij,ij->i", p_start[curved] - a, unit)
    u1 = np.einsum("ij,ij->i", p_end[curved] - a, unit)
    sagitta = (u1 - u0) ** 2 / (8.0 * np.maximum(p, 1e-300))
    valid = (line_site < m) & (focus_site >= m)
    for k in np.flatnonzero(valid & (sagitta > tol_int)):
        spacing = max(math.sqrt(8.0 * max(float(p[k]), 1.0) * tol_int), 1.0)
        try:
            pts = np.asarray(list(pv.DiscretizeCurvedEdge(int(hl[k]), spacing)), dtype=float)
        except Exception:  # pyvoronoi raises plain exceptions on parabolas it cannot solve
            pts = _parabola_points(focus[k], a[k], unit[k], u0[k], u1[k], p[k], spacing)
        if pts.ndim == 2 and pts.shape[0] > 2:
            interior[curved[k]] = pts[1:-1]
    return interior


def _parabola_points(focus, a, unit, u0, u1, p, spacing) -> np.ndarray:
    """Points of the parabola of ``focus`` and the line ``a + u unit``, ``u`` from u0 to u1."""
    normal = np.array([-unit[1], unit[0]])
    side = 1.0 if float(np.dot(focus - a, normal)) >= 0 else -1.0
    uf = float(np.dot(focus - a, unit))
    count = max(math.ceil(abs(u1 - u0) / spacing), 1)
    u = np.linspace(u0, u1, count + 1)
    w = ((u - uf) ** 2 + p * p) / (2.0 * p)
    return a + u[:, None] * unit + side * w[:, None] * normal


def _spurious(domain, boundary, q, factor, left, right, vertices, va, vb):
    """Whether each kept edge is a sampling artefact when it is a leaf at its start / end.

    Seen from the leaf, the boundary between the two feet (forward along the loop, from the
    left foot to the right foot when the edge is oriented away from the leaf) wraps round
    the leaf; if every probed boundary vertex there lies within ``SPURIOUS_BULGE`` sampling
    tolerances of the maximal circle, at both ends of the edge, the edge only resolves the
    polyline of a smooth curve. Feet on different loops, or with a model corner between them,
    are never spurious.
    """
    thr = SPURIOUS_BULGE * domain.tolerance.sample * factor
    m = boundary.size
    flags = []
    for first, last in ((left, right), (right, left)):
        v0 = boundary.next[boundary.site_vertex(first)]
        vl = boundary.site_vertex(last)
        vl = np.where(last >= m, boundary.prev[vl], vl)
        loop = boundary.loop[v0]
        same = (loop == boundary.loop[vl]) & (boundary.loop[boundary.site_vertex(first)] == loop)
        lo = boundary.loop_offsets[loop]
        n = boundary.loop_offsets[loop + 1] - lo
        count = (vl - v0) % n + 1
        # Model corners on the path (feet at a corner included) make the edge real.
        is_corner = (boundary.corner >= 0).astype(np.int64)
        prefix = np.concatenate([[0], np.cumsum(is_corner)])
        a_local = v0 - lo
        b_local = a_local + count  # exclusive, may wrap once
        wrap = b_local > n
        corners = np.where(
            wrap,
            (prefix[lo + n] - prefix[lo + a_local]) + (prefix[lo + b_local - n] - prefix[lo]),
            prefix[lo + np.minimum(b_local, n)] - prefix[lo + a_local],
        )
        foot_corner = ((first >= m) & (boundary.corner[boundary.site_vertex(first)] >= 0)) | (
            (last >= m) & (boundary.corner[boundary.site_vertex(last)] >= 0)
        )
        candidate = same & (corners == 0) & ~foot_corner
        # Distances only for the candidates (most edges of a polygon with corners are not).
        cand = np.flatnonzero(candidate)
        steps = np.linspace(0.0, 1.0, PATH_PROBES)[None, :] * (count[cand] - 1)[:, None]
        local = (a_local[cand, None] + np.rint(steps).astype(np.int64)) % n[cand, None]
        probes = q[lo[cand, None] + local]
        worst = np.zeros(cand.size)
        for ends_ in (va, vb):
            p = vertices[ends_[cand]]
            _, r, _ = _project_int(boundary, q, first[cand], p)
            d = np.hypot(probes[..., 0] - p[:, None, 0], probes[..., 1] - p[:, None, 1])
            worst = np.maximum(worst, d.max(axis=1) - r)
        flag = np.zeros(left.size, dtype=bool)
        flag[cand] = worst < thr
        flags.append(flag)
    return flags[0], flags[1]


def _boundary_vertex(boundary, q, left, vertices, va, vb, radius_v) -> np.ndarray:
    """(N,) int: the boundary vertex at each Voronoi vertex of zero radius, else -1."""
    out = np.full(vertices.shape[0], -1, dtype=np.int64)
    m = boundary.size
    for ends_ in (va, vb):
        zero = radius_v[ends_] < 0.5
        if not zero.any():
            continue
        site = left[zero]
        v = boundary.site_vertex(site)
        cand = np.stack([v, np.where(site < m, boundary.next[v], v)], axis=1)
        p = vertices[ends_[zero]]
        d = np.hypot(q[cand][..., 0] - p[:, None, 0], q[cand][..., 1] - p[:, None, 1])
        out[ends_[zero]] = cand[np.arange(cand.shape[0]), np.argmin(d, axis=1)]
    return out


def _prune(va, vb, spur_start, spur_end, on_boundary, corner) -> np.ndarray:
    """Remove sampling branches leaf by leaf (step 4); returns the kept-edge mask."""
    count = va.size
    n_vertices = int(max(va.max(initial=-1), vb.max(initial=-1))) + 1
    ends_ = np.concatenate([va, vb])
    order = np.argsort(ends_, kind="stable")
    offsets = np.concatenate([[0], np.cumsum(np.bincount(ends_, minlength=n_vertices))])
    incident = (order % count).tolist()
    degree = np.diff(offsets).tolist()
    offsets = offsets.tolist()
    alive = [True] * count
    va_l, vb_l = va.tolist(), vb.tolist()
    spur_s, spur_e = spur_start.tolist(), spur_end.tolist()
    bnd = on_boundary.tolist()
    corner_l = corner.tolist()
    stack = [v for v in range(n_vertices) if degree[v] == 1]
    while stack:
        v = stack.pop()
        if degree[v] != 1:
            continue
        e = -1
        for k in range(offsets[v], offsets[v + 1]):
            if alive[incident[k]]:
                e = incident[k]
                break
        if e < 0:
            continue
        if bnd[v] >= 0:
            remove = corner_l[bnd[v]] < 0
        else:
            remove = spur_s[e] if va_l[e] == v else spur_e[e]
        if not remove:
            continue
        alive[e] = False
        other = vb_l[e] if va_l[e] == v else va_l[e]
        degree[v] -= 1
        degree[other] -= 1
        if degree[other] == 1:
            stack.append(other)
    return np.asarray(alive, dtype=bool)


def _point_axis(domain, boundary, vertices, va, vb, radius_v, origin, factor) -> MedialAxis:
    """The axis of a disc-like domain: the kept vertex with the largest circle."""
    candidates = np.unique(np.concatenate([va, vb]))
    best = candidates[np.argmax(radius_v[candidates])]
    point = vertices[best] / factor + origin
    return MedialAxis(
        domain=domain,
        boundary=boundary,
        vertex_points=point[None, :],
        vertex_radius=np.array([radius_v[best] / factor]),
        vertex_corner=np.array([-1]),
        vertex_end_offsets=np.array([0, 0]),
        vertex_end_edge=np.zeros(0, dtype=np.int64),
        vertex_end_side=np.zeros(0, dtype=np.int64),
        edge_vertices=np.zeros((0, 2), dtype=np.int64),
        edge_offsets=np.array([0]),
        points=np.zeros((0, 2)),
        radius=np.zeros(0),
        arclength=np.zeros(0),
        left_site=np.zeros(0, dtype=np.int64),
        right_site=np.zeros(0, dtype=np.int64),
    )


def _list_rank(pred: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roots and depths of the chains of a predecessor array, by pointer jumping.

    Parameters
    ----------
    pred : (n,) int
        The predecessor of each element, -1 at the first element of a chain.

    Returns
    -------
    root : (n,) int
        First element of each element's chain.
    depth : (n,) int
        Steps from the root.
    on_cycle : (n,) bool
        Elements on a cycle (no root); their ``root`` and ``depth`` are meaningless.
    """
    n = pred.size
    root = np.where(pred >= 0, pred, np.arange(n))
    depth = (pred >= 0).astype(np.int64)
    for _ in range(max(int(n).bit_length(), 1) + 1):
        depth = depth + depth[root]
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    on_cycle = pred[root] >= 0
    return root, depth, on_cycle


def _rotation_rank(rot: np.ndarray, members: np.ndarray) -> np.ndarray:
    """(n,) int: the position of every half-edge of ``members`` in its vertex's rotation.

    ``rot`` is a permutation whose cycles are the rotations round the vertices; positions
    count from the smallest half-edge of each cycle.
    """
    # The smallest element of each cycle, by doubling along the cycle.
    low = np.arange(rot.size)
    step = rot.copy()
    for _ in range(max(int(rot.size).bit_length(), 1) + 1):
        low_next = np.minimum(low, low[step])
        step_next = step[step]
        if np.array_equal(low_next, low):
            break
        low, step = low_next, step_next
    # Rank from that element: predecessors along the cycle, cut at the smallest.
    pred = np.full(rot.size, -1, dtype=np.int64)
    pred[rot[members]] = members
    pred[low == np.arange(rot.size)] = -1
    _, depth, _ = _list_rank(pred)
    return depth


@dataclass(frozen=True, eq=False)
class _KeptEdges:
    """The Voronoi edges kept for the axis, one row per edge (integer coordinates).

    Attributes
    ----------
    h : (k,) int
        The even half-edge of each edge in the diagram.
    left, right : (k,) int
        Sites on the left and right of the half-edge ``h``.
    va, vb : (k,) int
        Its start and end vertex in the diagram.
    interior : list of (j, 2) float
        Points inside each edge, from ``va`` to ``vb`` (a discretised parabola).
    """

    h: np.ndarray
    left: np.ndarray
    right: np.ndarray
    va: np.ndarray
    vb: np.ndarray
    interior: list[np.ndarray]


@dataclass(frozen=True, eq=False)
class _Diagram:
    """What the axis takes from the Voronoi diagram besides its kept edges.

    Attributes
    ----------
    vertices : (V, 2) float
        Integer coordinates; ``vertices / factor + origin`` are the domain's.
    radius : (V,) float
        Distance of each vertex to the boundary (integer coordinates).
    on_boundary : (V,) int
        Boundary vertex each diagram vertex lies on, or -1.
    rot_ccw, start : (H,) int
        See :class:`_Voronoi`.
    origin : (2,) float
    factor : float
    """

    vertices: np.ndarray
    radius: np.ndarray
    on_boundary: np.ndarray
    rot_ccw: np.ndarray
    start: np.ndarray
    origin: np.ndarray
    factor: float


def _assemble(
    domain: Domain, boundary: BoundaryPolyline, diagram: _Diagram, kept: _KeptEdges
) -> MedialAxis:
    """Chain the kept Voronoi edges into medial edges and order them round each vertex (§5).

    Everything is array work: the successor of a half-edge through a vertex of degree 2,
    chains by pointer jumping (:func:`_chains`), one of the two directions of each chain
    kept, and the counter-clockwise order round each medial vertex from the rank of each
    half-edge in the Voronoi diagram's rotation (:func:`_vertex_rotation`); the points of
    each chain (:func:`_chain_points`).
    """
    half = _half_edges(kept, diagram.vertices.shape[0])
    chains = _chains(half)
    rotation = _vertex_rotation(half, chains, kept=kept, diagram=diagram)
    points = _chain_points(chains, kept, diagram)
    pts = points.points / diagram.factor + diagram.origin
    seg = np.hypot(*np.diff(pts, axis=0).T)
    seg = np.concatenate([[0.0], seg])
    starts = points.offsets[:-1]
    seg[starts] = 0.0
    cum = np.cumsum(seg)
    arclength = cum - np.repeat(cum[starts], points.counts)
    lsite = points.left_site
    _, rad, _ = boundary.project(np.where(lsite >= 0, lsite, np.roll(lsite, 1)), pts)

    medial_vertices = chains.medial_vertices
    vertex_points = diagram.vertices[medial_vertices] / diagram.factor + diagram.origin
    vertex_radius = diagram.radius[medial_vertices] / diagram.factor
    corner_of = np.full(medial_vertices.size, -1, dtype=np.int64)
    bnd = diagram.on_boundary[medial_vertices]
    corner_of[bnd >= 0] = boundary.corner[bnd[bnd >= 0]]
    axis = MedialAxis(
        domain=domain,
        boundary=boundary,
        vertex_points=vertex_points.reshape(-1, 2),
        vertex_radius=vertex_radius,
        vertex_corner=corner_of,
        vertex_end_offsets=rotation.offsets.astype(np.int64),
        vertex_end_edge=rotation.edge.astype(np.int64),
        vertex_end_side=rotation.side.astype(np.int64),
        edge_vertices=chains.ends,
        edge_offsets=points.offsets,
        points=pts,
        radius=rad,
        arclength=arclength,
        left_site=lsite,
        right_site=points.right_site,
    )
    return contracted(axis, CONTRACT_RELATIVE * domain.tolerance.diagonal)


@dataclass(frozen=True, eq=False)
class _HalfEdges:
    """The kept edges' half-edges: half-edge ``j`` runs along edge ``j // 2``, from ``va`` to
    ``vb`` when ``j`` is even and back when odd; its twin is ``j ^ 1``.

    Attributes
    ----------
    edge : (2k,) int
    forward : (2k,) bool
    start, end : (2k,) int
        Diagram vertices.
    twin : (2k,) int
    medial : (V,) bool
        Diagram vertices of degree other than 2 (and not 0): the medial vertices.
    """

    edge: np.ndarray
    forward: np.ndarray
    start: np.ndarray
    end: np.ndarray
    twin: np.ndarray
    medial: np.ndarray


def _half_edges(kept: _KeptEdges, n_vertices: int) -> _HalfEdges:
    """The half-edges of the kept edges, and which diagram vertices are medial vertices."""
    j = np.arange(2 * kept.h.size)
    k_of = j // 2
    forward = j % 2 == 0
    hs = np.where(forward, kept.va[k_of], kept.vb[k_of])
    he = np.where(forward, kept.vb[k_of], kept.va[k_of])
    degree = np.bincount(hs, minlength=n_vertices)
    medial = (degree != 2) & (degree > 0)
    return _HalfEdges(k_of, forward, hs, he, j ^ 1, medial)


@dataclass(frozen=True, eq=False)
class _Chains:
    """Half-edges chained through vertices of degree 2 into the medial edges.

    Attributes
    ----------
    seq : (n,) int
        The half-edges of every chain in order, chain after chain.
    lengths : (e,) int
        Half-edges per chain; the closed chains without a medial vertex come last.
    ends : (e, 2) int
        The medial vertices each chain joins (-1 for a closed chain).
    chain_of_head : (2k,) int
        The chain whose first half-edge this is, or -1.
    root : (2k,) int
        The first half-edge of the chain of each half-edge.
    tails : (t,) int
        Last half-edges of the chains from medial vertices, in both directions.
    medial_vertices : (M,) int
        Diagram vertex of each medial vertex.
    vid : (V,) int
        Medial vertex of each diagram vertex, or -1.
    """

    seq: np.ndarray
    lengths: np.ndarray
    ends: np.ndarray
    chain_of_head: np.ndarray
    root: np.ndarray
    tails: np.ndarray
    medial_vertices: np.ndarray
    vid: np.ndarray


def _chains(half: _HalfEdges) -> _Chains:
    """The medial edges as chains of half-edges, by pointer jumping (:func:`_list_rank`)."""
    hs, he, twin, medial = half.start, half.end, half.twin, half.medial
    n = hs.size
    # Successor through degree-2 vertices: arriving by j at w, leave by the other half-edge.
    order = np.argsort(hs, kind="stable")
    first_at = np.searchsorted(hs[order], np.arange(medial.size))
    succ = np.full(n, -1, dtype=np.int64)
    two = ~medial[he]
    w = he[two]
    o1 = order[first_at[w]]
    o2 = order[first_at[w] + 1]
    succ[two] = np.where(o1 == twin[two], o2, o1)
    pred = np.full(n, -1, dtype=np.int64)
    pred[succ[succ >= 0]] = np.flatnonzero(succ >= 0)
    root, depth, on_cycle = _list_rank(pred)

    # Chains from medial vertices: keep the direction whose head is smaller than the other's.
    tails = np.flatnonzero((succ < 0) & ~on_cycle)
    head_of_tail = root[tails]
    keep_chain = head_of_tail < twin[tails]
    kept_heads = head_of_tail[keep_chain]
    kept_tails = tails[keep_chain]
    n_chains = kept_heads.size
    chain_of_head = np.full(n, -1, dtype=np.int64)
    order_heads = np.argsort(kept_heads)
    kept_heads, kept_tails = kept_heads[order_heads], kept_tails[order_heads]
    chain_of_head[kept_heads] = np.arange(n_chains)

    members = np.flatnonzero(~on_cycle & (chain_of_head[root] >= 0))
    chain_of = chain_of_head[root[members]]
    seq = members[np.lexsort((depth[members], chain_of))]
    chain_lengths = np.bincount(chain_of_head[root[seq]], minlength=n_chains)
    cycles = _cycles(succ, on_cycle & half.forward)
    medial_vertices = np.flatnonzero(medial)
    vid = np.full(medial.size, -1, dtype=np.int64)
    vid[medial_vertices] = np.arange(medial_vertices.size)
    chain_ends = np.stack([hs[kept_heads], he[kept_tails]], axis=1)
    ends = np.concatenate(
        [
            vid[chain_ends].reshape(-1, 2),
            np.full((len(cycles), 2), -1, dtype=np.int64).reshape(-1, 2),
        ]
    )
    return _Chains(
        np.concatenate([seq, *cycles]),
        np.concatenate([chain_lengths, [len(c) for c in cycles]]).astype(np.int64),
        ends,
        chain_of_head,
        root,
        tails,
        medial_vertices,
        vid,
    )


def _cycles(succ: np.ndarray, forward_on_cycle: np.ndarray) -> list[np.ndarray]:
    """Closed chains without a medial vertex (an annulus): each cycle once, from one half-edge."""
    seen = np.zeros(succ.size, dtype=bool)
    cycles = []
    for start_j in np.flatnonzero(forward_on_cycle).tolist():
        if seen[start_j] or seen[start_j ^ 1]:
            continue
        loop = [start_j]
        seen[start_j] = True
        nxt = int(succ[start_j])
        while nxt != start_j:
            loop.append(nxt)
            seen[nxt] = True
            nxt = int(succ[nxt])
        for x in loop:
            seen[x ^ 1] = True
        cycles.append(np.asarray(loop, dtype=np.int64))
    return cycles


@dataclass(frozen=True, eq=False)
class _Rotation:
    """The edge ends round every medial vertex, counter-clockwise (MedialAxis' vertex_end_*)."""

    offsets: np.ndarray
    edge: np.ndarray
    side: np.ndarray


def _vertex_rotation(
    half: _HalfEdges, chains: _Chains, *, kept: _KeptEdges, diagram: _Diagram
) -> _Rotation:
    """Counter-clockwise ends at every medial vertex, from the rotation of the diagram."""
    medial, forward, twin = half.medial, half.forward, half.twin
    heads_all = np.flatnonzero(medial[half.start])
    voronoi_half = np.where(forward, kept.h[half.edge], kept.h[half.edge] + 1)
    voronoi_start, rot_ccw = diagram.start, diagram.rot_ccw
    at_medial = np.flatnonzero((voronoi_start >= 0) & medial[np.maximum(voronoi_start, 0)])
    rot = np.arange(rot_ccw.size)
    rot[at_medial] = rot_ccw[at_medial]
    rank = _rotation_rank(rot, at_medial)
    end_vertex = chains.vid[half.start[heads_all]]
    end_rank = rank[voronoi_half[heads_all]]
    # Each head is side 0 of its chain, or side 1 of the kept reverse chain.
    chain_of_head = chains.chain_of_head
    own = chain_of_head[heads_all]
    tail_of = np.full(twin.size, -1, dtype=np.int64)
    tail_of[chains.root[chains.tails]] = chains.tails
    reverse_head = twin[tail_of[heads_all]]
    end_edge = np.where(own >= 0, own, chain_of_head[np.maximum(reverse_head, 0)])
    end_side = np.where(own >= 0, 0, 1)
    order_ends = np.lexsort((end_rank, end_vertex))
    end_vertex, end_edge, end_side = (
        end_vertex[order_ends],
        end_edge[order_ends],
        end_side[order_ends],
    )
    ends_off = np.searchsorted(end_vertex, np.arange(chains.medial_vertices.size + 1))
    if np.any(end_edge < 0):
        raise InternalError("medial axis: an edge end without its medial edge")
    return _Rotation(ends_off, end_edge, end_side)


@dataclass(frozen=True, eq=False)
class _ChainPoints:
    """The points of every chain with the sites on either side (integer coordinates).

    ``points[offsets[e]:offsets[e + 1]]`` are chain ``e``'s, ``counts`` of them.
    """

    points: np.ndarray
    left_site: np.ndarray
    right_site: np.ndarray
    offsets: np.ndarray
    counts: np.ndarray


def _chain_points(chains: _Chains, kept: _KeptEdges, diagram: _Diagram) -> _ChainPoints:
    """The start vertex of each chain, then for each half-edge its interior points and end."""
    seq, lengths, interior = chains.seq, chains.lengths, kept.interior
    va, vb, vertices = kept.va, kept.vb, diagram.vertices
    seq_pair = seq // 2
    seq_dir = seq % 2
    seq_chain = np.repeat(np.arange(lengths.size), lengths)
    n_int = np.array([interior[k].shape[0] for k in range(kept.h.size)], dtype=np.int64)
    per = 1 + n_int[seq_pair]
    chain_first = np.concatenate([[0], np.cumsum(lengths)])[:-1]
    chain_points = np.bincount(seq_chain, weights=per, minlength=lengths.size).astype(np.int64) + 1
    offsets = np.concatenate([[0], np.cumsum(chain_points)])
    total = int(offsets[-1])
    pts = np.empty((total, 2))
    lsite = np.full(total, -1, dtype=np.int64)
    rsite = np.full(total, -1, dtype=np.int64)
    seq_pos = (
        offsets[seq_chain]
        + 1
        + (np.cumsum(per) - per)
        - np.repeat((np.cumsum(per) - per)[chain_first], lengths)
    )
    first_half = seq_dir[chain_first]
    first_pair = seq_pair[chain_first]
    pts[offsets[:-1]] = vertices[np.where(first_half == 0, va[first_pair], vb[first_pair])]
    end_vertex = np.where(seq_dir == 0, vb[seq_pair], va[seq_pair])
    pts[seq_pos + per - 1] = vertices[end_vertex]
    l_seq = np.where(seq_dir == 0, kept.left[seq_pair], kept.right[seq_pair])
    r_seq = np.where(seq_dir == 0, kept.right[seq_pair], kept.left[seq_pair])
    for j in np.flatnonzero(n_int[seq_pair] > 0):
        inner = interior[seq_pair[j]]
        if seq_dir[j] == 1:
            inner = inner[::-1]
        pts[seq_pos[j] : seq_pos[j] + inner.shape[0]] = inner
    # The sites of a piece are those of the half-edge it belongs to.
    piece_owner = np.repeat(np.arange(seq_pair.size), per)
    piece_index = np.repeat(seq_pos - 1, per) + _ranges(per)
    lsite[piece_index] = l_seq[piece_owner]
    rsite[piece_index] = r_seq[piece_owner]
    return _ChainPoints(pts, lsite, rsite, offsets, chain_points)


def _ranges(counts: np.ndarray) -> np.ndarray:
    """``concatenate([arange(c) for c in counts])`` without the Python loop."""
    counts = np.asarray(counts, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    starts = np.cumsum(counts) - counts
    return np.arange(total) - np.repeat(starts, counts)


# ---------------------------------------------------------------------------------------------
# Clusters of vertices joined by short edges
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Clusters:
    """Medial vertices grouped by very short edges (see :func:`vertex_clusters`).

    Attributes
    ----------
    label : (V,) int
        Cluster of each vertex, 0..C-1.
    tree : (E,) bool
        Edges inside a cluster.
    end_offsets : (C + 1,) int
    end_edge, end_side : (K,) int
        The edge ends leaving each cluster, counter-clockwise round it.
    """

    label: np.ndarray
    tree: np.ndarray
    end_offsets: np.ndarray
    end_edge: np.ndarray
    end_side: np.ndarray

    @property
    def count(self) -> int:
        return int(self.end_offsets.size - 1)

    def ends(self, cluster: int) -> list[tuple[int, int]]:
        lo, hi = self.end_offsets[cluster], self.end_offsets[cluster + 1]
        return list(zip(self.end_edge[lo:hi].tolist(), self.end_side[lo:hi].tolist(), strict=True))


def vertex_clusters(axis: MedialAxis, max_length: float, max_extent: float = math.inf):
    """Group medial vertices joined by edges shorter than ``max_length`` (a forest).

    Edges are taken shortest first and only join two different groups (so a cycle is never
    closed) whose union stays within ``max_extent`` across. The ends leaving a group are
    ordered by walking round its tree of short edges.

    Returns
    -------
    Clusters
    """
    n = axis.vertex_count
    lengths = axis.edge_length
    short = np.flatnonzero(lengths < max_length)
    short = short[np.argsort(lengths[short], kind="stable")]
    tree = np.zeros(axis.edge_count, dtype=bool)
    parent = list(range(n))
    lo = axis.vertex_points.copy()
    hi = axis.vertex_points.copy()

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for e in short.tolist():
        a, b = axis.edge_vertices[e]
        if a < 0 or a == b:
            continue
        ra, rb = find(int(a)), find(int(b))
        if ra == rb:
            continue
        new_lo = np.minimum(lo[ra], lo[rb])
        new_hi = np.maximum(hi[ra], hi[rb])
        if float(np.hypot(*(new_hi - new_lo))) > max_extent:
            continue
        parent[rb] = ra
        lo[ra], hi[ra] = new_lo, new_hi
        tree[e] = True
    if not tree.any():
        return Clusters(
            np.arange(n),
            tree,
            axis.vertex_end_offsets,
            axis.vertex_end_edge,
            axis.vertex_end_side,
        )
    roots = np.array([find(v) for v in range(n)], dtype=np.int64)
    _, label = np.unique(roots, return_inverse=True)
    count = int(label.max()) + 1
    members_of = np.argsort(label, kind="stable")
    bounds = np.searchsorted(label[members_of], np.arange(count + 1))
    out_edge: list[int] = []
    out_side: list[int] = []
    offsets = [0]
    for c in range(count):
        members = members_of[bounds[c] : bounds[c + 1]].tolist()
        if len(members) == 1:
            v = members[0]
            a, b = axis.vertex_end_offsets[v], axis.vertex_end_offsets[v + 1]
            out_edge.extend(axis.vertex_end_edge[a:b].tolist())
            out_side.extend(axis.vertex_end_side[a:b].tolist())
        else:
            for e, side in _tour(axis, members, tree):
                out_edge.append(e)
                out_side.append(side)
        offsets.append(len(out_edge))
    return Clusters(
        label.astype(np.int64),
        tree,
        np.asarray(offsets, dtype=np.int64),
        np.asarray(out_edge, dtype=np.int64),
        np.asarray(out_side, dtype=np.int64),
    )


def _tour(axis: MedialAxis, members: list[int], tree: np.ndarray) -> list[tuple[int, int]]:
    """The non-tree ends round a group of vertices joined by tree edges, counter-clockwise.

    Arriving at a vertex along a tree edge, the walk goes on with the end that follows that
    edge counter-clockwise there, as when walking round the outside of the tree.
    """
    lists = {v: axis.vertex_ends(v) for v in members}
    position = {item: (v, i) for v, lst in lists.items() for i, item in enumerate(lst)}
    start = None
    for v in members:
        for i, (e, _) in enumerate(lists[v]):
            if not tree[e]:
                start = (v, i)
                break
        if start is not None:
            break
    if start is None:
        return []
    u, i = start
    out = []
    for _ in range(4 * sum(len(x) for x in lists.values()) + 4):
        e, side = lists[u][i]
        if tree[e]:
            u, i = position[(e, 1 - side)]
        else:
            out.append((e, side))
        i = (i + 1) % len(lists[u])
        if (u, i) == start:
            break
    return out


def cluster_representatives(axis: MedialAxis, clusters: Clusters) -> np.ndarray:
    """(C,) int: the member of each cluster with the largest circle."""
    order = np.lexsort((-axis.vertex_radius, clusters.label))
    first = np.searchsorted(clusters.label[order], np.arange(clusters.count))
    return order[first]


def contracted(axis: MedialAxis, max_length: float) -> MedialAxis:
    """``axis`` with the edges shorter than ``max_length`` contracted (numerical splits)."""
    if axis.edge_count == 0:
        return axis
    clusters = vertex_clusters(axis, max_length)
    label, tree = clusters.label, clusters.tree
    if not tree.any():
        return axis
    keep = np.flatnonzero(~tree)
    new_of_old = -np.ones(axis.edge_count, dtype=np.int64)
    new_of_old[keep] = np.arange(keep.size)
    rep = cluster_representatives(axis, clusters)
    sizes = np.diff(axis.edge_offsets)[keep]
    point_sel = np.repeat(axis.edge_offsets[keep], sizes) + _ranges(sizes)
    edge_vertices = axis.edge_vertices[keep].copy()
    has = edge_vertices[:, 0] >= 0
    edge_vertices[has] = label[edge_vertices[has]]
    return MedialAxis(
        domain=axis.domain,
        boundary=axis.boundary,
        vertex_points=axis.vertex_points[rep],
        vertex_radius=axis.vertex_radius[rep],
        vertex_corner=axis.vertex_corner[rep],
        vertex_end_offsets=clusters.end_offsets,
        vertex_end_edge=new_of_old[clusters.end_edge],
        vertex_end_side=clusters.end_side,
        edge_vertices=edge_vertices,
        edge_offsets=np.concatenate([[0], np.cumsum(sizes)]),
        points=axis.points[point_sel],
        radius=axis.radius[point_sel],
        arclength=axis.arclength[point_sel],
        left_site=axis.left_site[point_sel],
        right_site=axis.right_site[point_sel],
    )


def _check_topology(axis: MedialAxis) -> None:
    """The axis is connected and has one independent cycle per hole (it is a retract)."""
    n, e = axis.vertex_count, axis.edge_count
    holes = len(axis.domain.holes)
    loops = int(np.sum(axis.edge_vertices[:, 0] < 0))
    # Edges without a vertex are cycles by themselves: count each as a vertex and an edge.
    cycles = (e - loops) - n + 1 + loops if n else loops
    if n == 0 and loops != 1:
        raise InternalError(f"medial axis: {loops} closed edges and no vertex")
    if n:
        parent = list(range(n))

        def find(x):
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        for a, b in axis.edge_vertices:
            if a >= 0:
                parent[find(int(a))] = find(int(b))
        components = len({find(v) for v in range(n)})
        if components != 1 or loops:
            raise InternalError(
                f"medial axis: {components} pieces and {loops} free loops (expected one piece)"
            )
    if cycles != holes:
        raise InternalError(f"medial axis: {cycles} cycles for {holes} holes")
