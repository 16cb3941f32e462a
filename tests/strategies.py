"""Hypothesis strategies: simple polygons with holes, as JSON domain dicts."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st


@st.composite
def star_polygon(draw, min_vertices=3, max_vertices=14, radius=(0.5, 1.0)):
    """A star-shaped simple polygon around the origin: (k, 2) list of lists."""
    k = draw(st.integers(min_vertices, max_vertices))
    angles = sorted(
        draw(
            st.lists(
                st.floats(0, 2 * math.pi, exclude_max=True), min_size=k, max_size=k, unique=True
            )
        )
    )
    gaps = np.diff([*angles, angles[0] + 2 * math.pi])
    assume(gaps.min() > 0.05 and gaps.max() < math.pi * 0.9)
    radii = draw(st.lists(st.floats(*radius), min_size=k, max_size=k))
    return [[r * math.cos(a), r * math.sin(a)] for r, a in zip(radii, angles, strict=True)]


@st.composite
def polygon_with_holes(draw, max_holes=3):
    """A JSON domain dict: a star-shaped outer loop and small convex holes well inside.

    Loops come in random orientations, so that readers must normalise them.
    """
    from shapely.geometry import Polygon

    outer = draw(star_polygon())
    if draw(st.booleans()):
        outer = outer[::-1]
    shell = Polygon(outer)
    holes = []
    for _ in range(draw(st.integers(0, max_holes))):
        sides = draw(st.integers(3, 8))
        size = draw(st.floats(0.03, 0.12))
        cx, cy = draw(st.floats(-0.4, 0.4)), draw(st.floats(-0.4, 0.4))
        turn = draw(st.floats(0, 2 * math.pi))
        hole = [
            [
                cx + size * math.cos(turn + 2 * math.pi * i / sides),
                cy + size * math.sin(turn + 2 * math.pi * i / sides),
            ]
            for i in range(sides)
        ]
        poly = Polygon(hole)
        if not shell.buffer(-0.02).contains(poly):
            continue
        if any(Polygon(h).buffer(0.02).intersects(poly) for h in holes):
            continue
        holes.append(hole if draw(st.booleans()) else hole[::-1])
    return {"outer": outer, "holes": holes}
