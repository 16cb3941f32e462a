"""The boundary-aligned cross field the partition lines follow (paper §5.2, DESIGN-NOTES).

At a point ``p`` the medial radius runs from ``p`` to its nearest boundary point; that
direction and its perpendicular form a cross aligned with the boundary. The medial axis is
where the nearest point jumps, so the cross field is discontinuous exactly there. Near a
concave corner the nearest point is the corner itself; there the cross fitted to the corner's
two edges (Fig. 9) replaces the radius.

Crosses are stored as one angle ``phi`` modulo pi/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from quadblock.geometry.domain import Corner, Domain


class CrossField(Protocol):
    """A cross field the partition lines follow: the nearest-boundary cross
    (:class:`BoundaryIndex`) or the smooth one (:class:`~.harmonic.HarmonicCrossField`)."""

    def cross_angle(self, points) -> np.ndarray:
        """The cross at ``points`` ((k, 2) float): angles modulo pi/2, ``(k,)``."""
        ...


def fitted_cross_angle(domain: Domain, corner: Corner) -> float:
    """Angle (mod pi/2) of the cross that best fits the two edges at ``corner`` (Fig. 9).

    The fourfold representation ``4 phi`` averages the directions of both edges, so a
    270° corner gets the cross of its (perpendicular) edges and other angles a compromise.
    """
    loop = domain.loops[corner.loop]
    outgoing = loop.curves[corner.curve].start_tangent
    incoming = loop.curves[corner.curve - 1].end_tangent
    a = math.atan2(outgoing[1], outgoing[0])
    b = math.atan2(incoming[1], incoming[0])
    return math.atan2(math.sin(4 * a) + math.sin(4 * b), math.cos(4 * a) + math.cos(4 * b)) / 4


@dataclass(frozen=True, eq=False)
class BoundaryIndex:
    """The domain boundary as fine segments with a spatial index, for nearest-point queries.

    Attributes
    ----------
    segments : (m, 2, 2) float
        Start and end of every boundary segment, loops in order, along each loop.
    curve_of : (m, 2) int
        ``(loop, curve)`` of each segment.
    params : (m, 2) float
        Curve parameter at each segment end.
    """

    domain: Domain
    segments: np.ndarray
    curve_of: np.ndarray
    params: np.ndarray
    concave_points: np.ndarray
    concave_angles: np.ndarray
    #: The segments' shapely STRtree (shapely has no type information).
    _tree: Any = field(init=False, repr=False, compare=False)

    @classmethod
    def of(cls, domain: Domain, max_deviation: float | None = None) -> BoundaryIndex:
        dev = domain.tolerance.sample if max_deviation is None else max_deviation
        segs, owners, params = [], [], []
        for li, loop in enumerate(domain.loops):
            for ci, curve in enumerate(loop.curves):
                t = curve.sample_params(dev)
                pts = curve.point(t)
                segs.append(np.stack([pts[:-1], pts[1:]], axis=1))
                owners.append(np.tile([li, ci], (len(t) - 1, 1)))
                params.append(np.stack([t[:-1], t[1:]], axis=1))
        concave = [c for c in domain.corners if c.is_concave]
        return cls(
            domain,
            np.concatenate(segs),
            np.concatenate(owners),
            np.concatenate(params),
            np.array([c.point for c in concave], dtype=float).reshape(-1, 2),
            np.array([fitted_cross_angle(domain, c) for c in concave], dtype=float),
        )

    def __post_init__(self):
        from shapely import STRtree, linestrings

        object.__setattr__(self, "_tree", STRtree(linestrings(self.segments)))

    def nearest(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Nearest boundary points and their segment ids: ``(k, 2)`` float, ``(k,)`` int."""
        import shapely

        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        _, seg = self._tree.query_nearest(shapely.points(pts), all_matches=False)
        a, b = self.segments[seg, 0], self.segments[seg, 1]
        ab = b - a
        denom = np.maximum((ab * ab).sum(axis=1), 1e-300)
        s = np.clip(((pts - a) * ab).sum(axis=1) / denom, 0.0, 1.0)
        return a + s[:, None] * ab, seg

    def meeting(self, starts, ends) -> tuple[np.ndarray, np.ndarray]:
        """Pairs ``(move, segment)`` where a move ``starts[k] -> ends[k]`` meets a segment.

        Candidates from the spatial index (the exact crossing is the caller's to compute).
        """
        import shapely

        moves = shapely.linestrings(np.stack([starts, ends], axis=1))
        return self._tree.query(moves, predicate="intersects")

    def cross_angle(self, points) -> np.ndarray:
        """The cross field at ``points`` ((k, 2) float): angles modulo pi/2, ``(k,)``."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        q, seg = self.nearest(pts)
        radius = pts - q
        dist = np.hypot(radius[:, 0], radius[:, 1])
        tangent = self.segments[seg, 1] - self.segments[seg, 0]
        # On the boundary itself the radius vanishes: the segment gives the cross.
        phi = np.where(
            dist > 1e-9 * self.domain.tolerance.diagonal,
            np.arctan2(radius[:, 1], radius[:, 0]),
            np.arctan2(tangent[:, 1], tangent[:, 0]),
        )
        if len(self.concave_points):
            gap = np.linalg.norm(q[:, None, :] - self.concave_points[None, :, :], axis=2)
            k = gap.argmin(axis=1)
            at_corner = gap[np.arange(len(pts)), k] <= self.domain.tolerance.merge * 10
            phi = np.where(at_corner, self.concave_angles[k], phi)
        return np.mod(phi, math.pi / 2)

    def distance(self, points) -> np.ndarray:
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        q, _ = self.nearest(pts)
        return np.hypot(*(pts - q).T)


def closest_cross_direction(phi: float, heading: np.ndarray) -> np.ndarray:
    """The one of the four directions ``phi + k pi/2`` closest to ``heading`` (unit)."""
    h = math.atan2(heading[1], heading[0])
    k = round((h - phi) / (math.pi / 2))
    a = phi + k * math.pi / 2
    return np.array([math.cos(a), math.sin(a)])
