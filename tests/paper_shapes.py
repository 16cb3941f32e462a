"""Shapes for the medial-axis method's tests, after the paper's examples (§5.1, Figs 8 and 10).

Each is a :class:`canonical.Shape` (JSON data plus the expected chi, N_R and corner count).
The paper's own drawings are not available as data; these shapes are built to show the same
things:

* :data:`FIG8_CONVEX_ARC`: a convex domain with unequal angles and one circular side, whose
  tracks are of types 1 and 2 only and whose singularities lie in both kinds (Fig. 8). With
  straight sides only, the medial angle is constant along every medial edge, so eq. (12) gives
  zero on every type-1 track: the curved side is what makes type-1 singularities;
* :data:`FIG10A_NOTCH`: a rectangle with an asymmetric V notch; the notch's tip is a concave
  corner (313°, n = 3) whose altered radii make a type-3 track with a +1 (Fig. 10a);
* :data:`FIG10B_CONCAVE_NEAR_VERTEX`: a concave corner (221°, n = 2) next to a medial vertex,
  whose type-4 track holds a +1 (Fig. 10b);
* :data:`DOME`: a circular segment, two -1 in type-1 tracks where the medial angle crosses 135°;
* :data:`NACA0012_IN_BOX`: a NACA 0012 airfoil (4-digit thickness formula, closed trailing
  edge) as one cubic B-spline hole in a box. The trailing edge is a corner of about 343.5°
  seen from the domain (n = 4), the leading edge is smooth: N_R = 4 (box) - 2 (TE) - 0 = 2.
"""

from __future__ import annotations

import math

import numpy as np

from canonical import Shape


def _arc_side(points: list[list[float]], bulge_deg: float) -> dict:
    """A CCW polygon whose closing side (last point to first) bulges out as a circular arc."""
    a, b = np.asarray(points[-1], float), np.asarray(points[0], float)
    chord = float(np.linalg.norm(b - a))
    sweep = math.radians(bulge_deg)
    radius = chord / (2 * math.sin(sweep / 2))
    t = (b - a) / chord
    centre = (a + b) / 2 + np.array([-t[1], t[0]]) * radius * math.cos(sweep / 2)
    start = math.degrees(math.atan2(a[1] - centre[1], a[0] - centre[0]))
    curves = [
        {"type": "line", "points": [points[i], points[i + 1]]} for i in range(len(points) - 1)
    ]
    curves.append(
        {
            "type": "arc",
            "center": centre.tolist(),
            "radius": radius,
            "start_deg": start,
            "sweep_deg": bulge_deg,
        }
    )
    return {"outer": {"curves": curves}}


def naca4_thickness(x, thickness: float = 0.12):
    """Half-thickness of a symmetric NACA 4-digit section, closed trailing edge (-0.1036)."""
    x = np.asarray(x, dtype=float)
    return (
        5
        * thickness
        * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    )


def naca0012_bspline(points_per_side: int = 100, chord: float = 1.0) -> dict:
    """The NACA 0012 as one cubic B-spline (JSON curve) from the trailing edge round the
    leading edge and back, interpolating cosine-spaced points (chord-length parameters)."""
    from scipy.interpolate import make_interp_spline

    beta = np.linspace(0.0, math.pi, points_per_side)
    x = 0.5 * (1 - np.cos(beta))  # 0 (leading edge) .. 1 (trailing edge)
    y = naca4_thickness(x)
    upper = np.stack([x[::-1], y[::-1]], axis=1)  # TE -> LE
    lower = np.stack([x[1:], -y[1:]], axis=1)  # LE -> TE
    pts = np.concatenate([upper, lower]) * chord
    pts[0] = pts[-1] = (chord, 0.0)
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    spline = make_interp_spline(u / u[-1], pts, k=3)
    return {
        "type": "bspline",
        "degree": 3,
        "knots": spline.t.tolist(),
        "points": np.asarray(spline.c).tolist(),
    }


FIG8_CONVEX_ARC = Shape(
    "fig8_convex_with_arc",
    _arc_side([[0, 0], [4, 0.3], [5, 2.4], [2.5, 3.6]], 80.0),
    1,
    -1,
    4,
)
FIG10A_NOTCH = Shape(
    "fig10a_notch",
    {"outer": [[0, 0], [6, 0], [6, 3], [3.6, 3], [3.0, 1.4], [2.2, 3], [0, 3]]},
    1,
    1,
    7,
)
FIG10B_CONCAVE_NEAR_VERTEX = Shape(
    "fig10b_concave_near_vertex",
    {"outer": [[0, 0], [3.6, 0], [3.6, 1.05], [2.1, 1.65], [1.55, 2.7], [0.45, 3.2], [0, 2.7]]},
    1,
    0,
    7,
)
DOME = Shape("dome", _arc_side([[0, 0], [4, 0]], 120.0), 1, -2, 2)
NACA0012_IN_BOX = Shape(
    "naca0012_in_box",
    {
        "outer": [[-1.0, -0.75], [2.0, -0.75], [2.0, 0.75], [-1.0, 0.75]],
        "holes": [{"curves": [naca0012_bspline()]}],
    },
    0,
    2,
    5,
)

PAPER_SHAPES = (FIG8_CONVEX_ARC, FIG10A_NOTCH, FIG10B_CONCAVE_NEAR_VERTEX, DOME, NACA0012_IN_BOX)
