"""Every tolerance quadblock uses, in one place, relative to the domain's size.

A font glyph is 100 units wide, a machined part may be 0.01 m: absolute tolerances would be
wrong for one of them. :class:`Tolerance` scales every length by the diagonal of the domain's
bounding box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Two points closer than this fraction of the diagonal are the same point (chaining, duplicates).
MERGE_RELATIVE = 1e-7
#: A polyline that stands in for a curve deviates from it by at most this fraction of the diagonal.
SAMPLE_RELATIVE = 2e-4
#: End points of loose entities (DXF, SVG subpaths) this far apart still chain into one loop.
CHAIN_RELATIVE = 1e-6
#: Default snap of a DXF drawing: curve ends this far apart are joined (the gap bridged).
#: CAD exports leave gaps of 1e-5..1e-4 of the part's size where an arc's computed end misses
#: the next line's end; a real gap of the design is far larger than this.
SNAP_RELATIVE = 1e-4
#: Two curves meeting with tangents closer than this (radians) join smoothly: not a corner.
SMOOTH_ANGLE = math.radians(1.0)
#: A corner angle this close (radians) to a critical angle (2M + 1) 45° of eq. (3) is that
#: critical angle, which rounds up. It is the angle the merge distance subtends across the
#: whole diagonal (MERGE_RELATIVE): directions that differ by less cannot be told apart even
#: on a curve as long as the domain, whose ends are known to within the merge distance only;
#: shorter curves know their directions less well still. Float noise in the coordinates (a
#: regular octagon's eight 135° corners came out 134.99999999999997 and 135.00000000000003:
#: one got n = 1, its twins n = 2) is far below it. It matches the medial axis's snap of
#: critical medial angles (:data:`quadblock.medial.tracks.CRITICAL_SNAP`), so that a corner
#: and its axis end always agree on which side of 135° they are.
CRITICAL_ANGLE = MERGE_RELATIVE
#: Medial edges shorter than this fraction of the diagonal are contracted into one vertex.
MEDIAL_CONTRACT_RELATIVE = 1e-6
#: Snap-rounding grid of the offset arrangement (inward-offset method, §6).
OFFSET_GRID_RELATIVE = 1e-9
#: A valid offset loop's vertex this close to an invalid region touches it.
OFFSET_CONTACT_RELATIVE = 1e-8
#: Valid offset pieces whose mean width (2 area / perimeter) is below this are slivers.
OFFSET_SLIVER_RELATIVE = 1e-6
#: An airfoil's trailing-edge ends closer than this fraction of its chord are one sharp edge: a
#: file of 5 or 6 decimals rounds a closed edge to a gap of about 1e-5, while a blunt one is
#: wider than 1e-3 of the chord (the NACA 4-digit formula's: 0.021 of the thickness, 0.0025).
AIRFOIL_TE_GAP_RELATIVE = 1e-4
#: A domain whose bounding-box centre is farther than this many diagonals from the origin is
#: meshed centred on it (:mod:`quadblock.frame`). Coordinates as large as the domain cost the
#: products the pipeline forms (areas, stiffnesses) a bit or two; every further factor 2 of
#: offset costs one more (at (3e5, 3e5) a 4-unit plate lost 16 bits, and its harmonic field
#: was singular). Nearer domains are meshed where they are, exactly as before.
FRAME_OFFSET_RELATIVE = 1.0
#: Interval assignment gives every boundary edge of a loop with a curved piece intervals of at
#: most this many h of arc length (a lower bound on its count): its chords then follow its
#: curves within :func:`arc_sagitta` of that length, and the smoothing, which evens the
#: boundary spacing out between corners, cannot make a stretch coarser than its coarsest edge.
BOUNDARY_SPACING = 1.5
#: The mesh check lets a boundary edge's midpoint lie as far from its curve as the sagitta of
#: an arc this many h long on the curve's tightest radius: (2 / 1.5)^2 = 1.8 times what the
#: interval assignment guarantees, a margin for the smoothing's partial moves along the curve
#: and for a spline's tightest radius, which is estimated from samples. An arc under one chord
#: of a few h fails it (issue 19: a 5 h arc meshed as one edge lost 2.8 % of the area).
BOUNDARY_CHECK_SPACING = 2.0


def arc_sagitta(length: float, radius: float) -> float:
    """How far a curve piece of arc length ``length`` can lie from its chord when its radius of
    curvature is at least ``radius``: the sagitta ``r (1 - cos(length / 2 r))`` of the circular
    arc of that length (Schur's comparison theorem), and ``length / 2`` (every point of the
    piece is that close to an end) when the arc would pass a half circle.

    Examples
    --------
    >>> round(arc_sagitta(2.0, 1.0), 6), arc_sagitta(4.0, 1.0), arc_sagitta(1.0, math.inf)
    (0.459698, 2.0, 0.0)
    """
    if not math.isfinite(radius):
        return 0.0
    if length >= math.pi * radius:
        return 0.5 * length
    return radius * (1.0 - math.cos(0.5 * length / radius))


#: A scaled Jacobian (dimensionless, at most 1) this little below another is equal to it: the
#: rounding of its cross products. A 120-degree corner of a regular hexagon came out
#: 0.8660254037844377 after smoothing against 0.866025403784438 before, on one side of the
#: mirror only; the smoothing took that quad's moves back there and not on the other side.
SCALED_JACOBIAN_ROUNDING = 1e-12
#: Two partition lines that each pass the other's source, along its arm, within this fraction
#: of the distance between the two sources and within :data:`NEAR_MISS_SIZES` element sizes
#: are one separatrix traced twice, and are joined into one line from source to source
#: (:func:`quadblock.partition.trace.trace_partition_lines`). Streamlines of the two arms never
#: meet exactly: on the plate+circle seeds of issue 11 they missed by 0.12-0.41 of the distance
#: (0.7-1.8 h), each ending as a T-junction beside the other's source, and the strip between
#: them made a ring chord that does not close. Lines meant to run apart pass a source by at
#: least half the distance to it.
NEAR_MISS_RELATIVE = 0.5
#: ... and by at most this many h: lines that far apart bound blocks of their own (star+holes
#: seed 6: two lines 3.7 h apart across a face 8.7 wide are two sides of its blocks, not one).
NEAR_MISS_SIZES = 2.0
#: An orbit round a hole that passes several singularities within the near-miss distance is
#: meant for the first one passed about as closely as the closest: within this factor of its
#: miss (:func:`quadblock.partition.trace._orbit_target`). Two passes of one separatrix are
#: alike (plate+circle 69 by ma: 0.292 and 0.287 of the reach, the first the right one); a
#: line running by a singularity misses it twice as widely or more (part_keyhole_plate.dxf by
#: ma: 0.97 and 0.88 against 0.49 and 0.54).
ORBIT_PASS_TIE = 1.5


#: Two loops closer than this fraction of the diagonal touch (tangent holes, a hole tangent
#: to the outer loop): the gap is measured on loops sampled within the merge distance, and a
#: region between touching loops has no quad mesh, so it is refused as input.
TOUCH_RELATIVE = 1e-6
#: A corner whose interior angle is within this (radians) of 0 or 360 deg is a cusp (two
#: curves tangent back to back): no element fits a zero angle, so it is refused as input.
#: Sharp tips of a fraction of a degree are meshed (the corner of one element).
CUSP_ANGLE = math.radians(0.01)
#: Two curves meeting at a corner this close (radians) to 0 or 360 deg, one of them curved, are
#: checked for crossing each other on a sampling within the merge distance: a curve that
#: crosses the other near the corner leaves a lens about ``r theta^2 / 2`` wide (r its radius),
#: which the loops' sampling within the sample tolerance misses when it is thinner than that
#: (arc-star+holes 106: a line 1 deg off an arc's tangent cuts the arc again 0.22 away, a lens
#: 0.001 wide on a domain 22 across). Past 30 deg the lens is wider than the sample tolerance
#: unless the radius is under 1e-3 of the diagonal.
NEAR_CUSP_ANGLE = math.radians(30.0)


@dataclass(frozen=True)
class Tolerance:
    """Lengths and angles that decide equality, scaled to a domain of diagonal ``diagonal``.

    Parameters
    ----------
    diagonal : float
        Length of the diagonal of the domain's bounding box.
    """

    diagonal: float

    @property
    def merge(self) -> float:
        """Distance under which two points are one."""
        return MERGE_RELATIVE * self.diagonal

    @property
    def chain(self) -> float:
        """Distance under which two curve ends are joined into one chain."""
        return CHAIN_RELATIVE * self.diagonal

    @property
    def snap(self) -> float:
        """Default distance under which a drawing's curve ends are snapped together."""
        return SNAP_RELATIVE * self.diagonal

    @property
    def sample(self) -> float:
        """Largest distance between a curve and the polyline that samples it."""
        return SAMPLE_RELATIVE * self.diagonal

    def boundary(self, size: float, radius: float, turn: float = 0.0) -> float:
        """How far a boundary edge's midpoint may lie from its curve, in a mesh of size ``size``
        on curves whose radius of curvature is at least ``radius`` and whose tangent jumps by
        ``turn`` radians in all at the smooth joins in between (see
        :data:`BOUNDARY_CHECK_SPACING`); at least the merge distance (a straight curve).

        A join that turns by ``turn`` lies at most ``length turn / 4`` from the chord of a
        piece ``length`` long through it (two sides ``a + b = length`` at an angle
        ``pi - turn``: ``a b sin(turn) / length``).
        """
        length = BOUNDARY_CHECK_SPACING * size
        return max(self.merge, arc_sagitta(length, radius) + 0.25 * length * turn)

    @property
    def smooth_angle(self) -> float:
        """Largest tangent jump (radians) at a smooth join."""
        return SMOOTH_ANGLE

    @property
    def critical_angle(self) -> float:
        """How close (radians) a corner angle counts as critical in eq. (3)."""
        return CRITICAL_ANGLE

    @classmethod
    def for_points(cls, points) -> Tolerance:
        """The tolerance of a domain whose points are ``points`` ((n, 2) float)."""
        import numpy as np

        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        diagonal = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
        return cls(diagonal if diagonal > 0 else 1.0)
