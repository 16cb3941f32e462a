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

#: Two loops closer than this fraction of the diagonal touch (tangent holes, a hole tangent
#: to the outer loop): the gap is measured on loops sampled within the merge distance, and a
#: region between touching loops has no quad mesh, so it is refused as input.
TOUCH_RELATIVE = 1e-6
#: A corner whose interior angle is within this (radians) of 0 or 360 deg is a cusp (two
#: curves tangent back to back): no element fits a zero angle, so it is refused as input.
#: Sharp tips of a fraction of a degree are meshed (the corner of one element).
CUSP_ANGLE = math.radians(0.01)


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

    @property
    def smooth_angle(self) -> float:
        """Largest tangent jump (radians) at a smooth join."""
        return SMOOTH_ANGLE

    @classmethod
    def for_points(cls, points) -> Tolerance:
        """The tolerance of a domain whose points are ``points`` ((n, 2) float)."""
        import numpy as np

        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        diagonal = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
        return cls(diagonal if diagonal > 0 else 1.0)
