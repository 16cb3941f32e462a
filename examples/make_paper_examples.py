"""Write the paper's example shapes next to this script, in the project's JSON format.

The paper's own drawings are not available as data; these shapes are built to show the same
things as its figures (Sun, Armstrong, Robinson & Papadimitrakis 2021):

* ``fig8_convex_arc.json``: a convex quadrilateral with unequal angles and one bulging circular
  side. Its tracks are of types 1 and 2 only (no concave corner); the curved side makes the
  medial angle vary along the axis, so type-1 tracks hold singularities too (Fig. 8).
  Three corners want one element and the obtuse one where the arc starts wants two (eq. 3):
  N_R = 3 - 4 = -1.
* ``fig10a_notch.json``: a rectangle with an asymmetric V notch; the notch's tip is a concave
  corner (about 313°, n = 3) whose altered radii make a type-3 track (Fig. 10a).
* ``fig10b_concave_near_vertex.json``: a concave corner (about 221°, n = 2) next to a medial
  vertex: a type-4 track (Fig. 10b).
* ``fig27_plate_with_hole.json``: the symmetric plate with a central circular hole of Fig. 27
  (a 3 x 2 plate, hole of radius 0.5): four positive singularities around the hole, two of
  them joined along the medial edges.
* ``naca0012_channel.json``: a NACA 0012 airfoil (the 4-digit thickness formula with the
  closed trailing edge, coefficient -0.1036) as one cubic B-spline interpolating 199
  cosine-spaced points, in a rectangular channel of 3 x 1.5 chords. The trailing edge is a
  corner of about 343.5° seen from the fluid (n = 4), the leading edge is smooth.

The mechanical part with holes and fillets is ``bracket.dxf`` (``make_bracket_dxf.py``).

Run ``python examples/make_paper_examples.py`` from anywhere to regenerate the files; it prints
each shape's chi, N_R and corner count.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from quadblock.readers.json_format import domains_from_dict
from quadblock.writers.json_format import write_json

HERE = Path(__file__).resolve().parent


def arc_closed_polygon(points: list[list[float]], bulge_deg: float) -> dict:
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
            "name": "arc",
        }
    )
    return {"outer": {"name": "wall", "curves": curves}}


def naca4_half_thickness(x, thickness: float = 0.12):
    """Half-thickness of a symmetric NACA 4-digit section with a closed trailing edge."""
    x = np.asarray(x, dtype=float)
    return (
        5
        * thickness
        * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    )


def naca0012_bspline(points_per_side: int = 100, chord: float = 1.0) -> dict:
    """The NACA 0012 as one cubic B-spline (JSON curve), trailing edge round the leading edge
    and back, interpolating cosine-spaced points of the formula (chord-length parameters)."""
    from scipy.interpolate import make_interp_spline

    beta = np.linspace(0.0, math.pi, points_per_side)
    x = 0.5 * (1 - np.cos(beta))  # 0 at the leading edge, 1 at the trailing edge
    y = naca4_half_thickness(x)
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
        "name": "airfoil",
    }


def channel(x0: float, x1: float, y0: float, y1: float) -> dict:
    return {
        "curves": [
            {"type": "line", "points": [[x0, y0], [x1, y0]], "name": "bottom"},
            {"type": "line", "points": [[x1, y0], [x1, y1]], "name": "outlet"},
            {"type": "line", "points": [[x1, y1], [x0, y1]], "name": "top"},
            {"type": "line", "points": [[x0, y1], [x0, y0]], "name": "inlet"},
        ]
    }


EXAMPLES: dict[str, dict] = {
    "fig8_convex_arc": arc_closed_polygon([[0, 0], [4, 0.3], [5, 2.4], [2.5, 3.6]], 80.0),
    "fig10a_notch": {"outer": [[0, 0], [6, 0], [6, 3], [3.6, 3], [3.0, 1.4], [2.2, 3], [0, 3]]},
    "fig10b_concave_near_vertex": {
        "outer": [[0, 0], [3.6, 0], [3.6, 1.05], [2.1, 1.65], [1.55, 2.7], [0.45, 3.2], [0, 2.7]]
    },
    "fig27_plate_with_hole": {
        "outer": {"name": "plate", "polygon": [[0, 0], [3, 0], [3, 2], [0, 2]]},
        "holes": [
            {
                "name": "hole",
                "curves": [{"type": "circle", "center": [1.5, 1.0], "radius": 0.5}],
            }
        ],
    },
    "naca0012_channel": {
        "outer": channel(-1.0, 2.0, -0.75, 0.75),
        "holes": [{"curves": [naca0012_bspline()]}],
    },
}


def main() -> None:
    for name, data in EXAMPLES.items():
        (domain,) = domains_from_dict(data)
        domain = type(domain)(domain.outer, domain.holes, name)
        path = HERE / f"{name}.json"
        write_json(path, domain)
        print(
            f"{path.name}: chi = {domain.chi}, N_R = {domain.n_r}, "
            f"{len(domain.corners)} corners ({', '.join(str(c.n) for c in domain.corners)})"
        )


if __name__ == "__main__":
    main()
