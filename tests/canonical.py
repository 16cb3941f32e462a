"""The canonical domains every stage is tested on, with the values the paper gives.

Each entry is a :class:`Shape`: a name, the domain in the project's JSON schema (so that every
reader's tests can write the same shape in its own format), and the expected Euler
characteristic, net singularity number N_R (eq. 1) and corner count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quadblock.geometry.domain import Domain
from quadblock.readers.json_format import domains_from_dict


@dataclass(frozen=True)
class Shape:
    name: str
    data: dict
    chi: int
    n_r: int
    corners: int

    def domain(self) -> Domain:
        (domain,) = domains_from_dict(self.data)
        return domain


def regular_polygon(k: int, radius: float = 1.0, center=(0.0, 0.0)) -> list[list[float]]:
    return [
        [
            center[0] + radius * math.cos(2 * math.pi * i / k + math.pi / 2),
            center[1] + radius * math.sin(2 * math.pi * i / k + math.pi / 2),
        ]
        for i in range(k)
    ]


def circle(center, radius, ccw=True) -> dict:
    return {"curves": [{"type": "circle", "center": list(center), "radius": radius, "ccw": ccw}]}


def _thin_triangle() -> list[list[float]]:
    # Tip of 20 degrees at the origin, two 80-degree base corners, base at x = 4.
    half = math.radians(10.0)
    return [[0.0, 0.0], [4.0, -4.0 * math.tan(half)], [4.0, 4.0 * math.tan(half)]]


SQUARE = Shape("square", {"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]}, 1, 0, 4)
RECTANGLE_4_1 = Shape("rectangle_4_1", {"outer": [[0, 0], [4, 0], [4, 1], [0, 1]]}, 1, 0, 4)
TRIANGLE = Shape("equilateral_triangle", {"outer": regular_polygon(3)}, 1, -1, 3)
PENTAGON = Shape("regular_pentagon", {"outer": regular_polygon(5)}, 1, 1, 5)
HEXAGON = Shape("regular_hexagon", {"outer": regular_polygon(6)}, 1, 2, 6)
DISC = Shape("disc", {"outer": circle((0, 0), 1.0)}, 1, -4, 0)
ANNULUS = Shape(
    "annulus", {"outer": circle((0, 0), 2.0), "holes": [circle((0, 0), 1.0, ccw=False)]}, 0, 0, 0
)
L_SHAPE = Shape("l_shape", {"outer": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}, 1, 0, 6)
# The 20-degree tip is the corner of one element (eq. 3 gives 0, raised to 1): N_R = -1.
THIN_TRIANGLE = Shape("thin_triangle_20deg", {"outer": _thin_triangle()}, 1, -1, 3)
PLATE_WITH_HOLE = Shape(
    "plate_with_hole",
    {"outer": [[0, 0], [4, 0], [4, 2], [0, 2]], "holes": [circle((2, 1), 0.5)]},
    0,
    4,
    4,
)
# A cubic Bézier leaves the bottom line tangentially and meets the top line tangentially:
# neither join is a corner, only the two left corners count: N_R = 2 - 4 = -2.
BEZIER_TANGENT = Shape(
    "bezier_tangent_to_line",
    {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [2, 0]]},
                {"type": "bezier", "points": [[2, 0], [3, 0], [3, 2], [2, 2]]},
                {"type": "line", "points": [[2, 2], [0, 2]]},
                {"type": "line", "points": [[0, 2], [0, 0]]},
            ]
        }
    },
    1,
    -2,
    2,
)

CANONICAL = (
    SQUARE,
    RECTANGLE_4_1,
    TRIANGLE,
    PENTAGON,
    HEXAGON,
    DISC,
    ANNULUS,
    L_SHAPE,
    THIN_TRIANGLE,
    PLATE_WITH_HOLE,
    BEZIER_TANGENT,
)


def corner_signature(domain: Domain, digits: int = 6) -> list[tuple[float, float, float, int]]:
    """Corners as sorted ``(x, y, angle_deg, n)``, rounded, to compare readings of one shape."""
    return sorted(
        (round(c.point[0], digits), round(c.point[1], digits), round(c.angle_deg, 3), c.n)
        for c in domain.corners
    )


def assert_same_domain(a: Domain, b: Domain, rel: float = 1e-6) -> None:
    """Two readings of one shape: same chi, N_R, corners, area and hole count."""
    import numpy as np

    scale = a.tolerance.diagonal
    assert a.chi == b.chi
    assert a.n_r == b.n_r
    assert len(a.holes) == len(b.holes)
    ca, cb = corner_signature(a), corner_signature(b)
    assert len(ca) == len(cb)
    for (xa, ya, ta, na), (xb, yb, tb, nb) in zip(ca, cb, strict=True):
        assert na == nb
        assert abs(ta - tb) < 1e-3
        assert np.hypot(xa - xb, ya - yb) <= rel * scale * 10
    assert abs(a.area - b.area) <= 1e-3 * abs(a.area)
