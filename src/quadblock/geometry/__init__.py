"""The geometry model: curves, loops, corners and domains (paper §3, eqs. 1-3)."""

from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    Curve,
    EllipticalArc,
    LineSegment,
    curve_from_dict,
    elliptical_arc,
)
from quadblock.geometry.domain import (
    Corner,
    Domain,
    Loop,
    elements_at_angle,
    net_singularities,
)

__all__ = [
    "BSplineCurve",
    "BezierCurve",
    "CircularArc",
    "Corner",
    "Curve",
    "Domain",
    "EllipticalArc",
    "LineSegment",
    "Loop",
    "curve_from_dict",
    "elements_at_angle",
    "elliptical_arc",
    "net_singularities",
]
