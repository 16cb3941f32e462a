"""The inward-offset method (paper §6): successive offsets of the boundary, their invalid loops,
and the singularities that corresponding corners require (§6.1, eqs. 14-16 and 27-29).

* :mod:`quadblock.offset.curves`: lines and circular arcs offset exactly, other curves as
  biarcs, pair-wise mitred joins;
* :mod:`quadblock.offset.loops`: splitting the offset at its intersections, valid, local
  invalid and global invalid loops (GILs), chi by the theorem of §6;
* :mod:`quadblock.offset.singularities`: corner correspondences of types 1-3, the last shape,
  :func:`offset_singularities`.
"""

from quadblock.offset.curves import OffsetLoop, biarcs, offset_curve
from quadblock.offset.loops import InvalidLoop
from quadblock.offset.singularities import (
    Correspondence,
    LastShape,
    OffsetPattern,
    OffsetStep,
    offset_singularities,
)

__all__ = [
    "Correspondence",
    "InvalidLoop",
    "LastShape",
    "OffsetLoop",
    "OffsetPattern",
    "OffsetStep",
    "biarcs",
    "offset_curve",
    "offset_singularities",
]
