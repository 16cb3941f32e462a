"""Symmetric inputs must give symmetric meshes (issue: good blocks, symmetry).

For each mirror-symmetric canonical or example domain and each method, the mesh's node set
mirrored about the symmetry axis must be the node set again, within 1e-3 of the diagonal
(smoothing moves nodes by round-off-sized amounts differently on the two sides).

The shapes whose layouts are not symmetric today are in :data:`ASYMMETRIC`, edited by hand
with the error measured: they must stay listed only while they are asymmetric (a fixed one
fails here until it is taken out), so that the list shows what is left to do.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import quadblock
from canonical import (
    ANNULUS,
    DISC,
    HEXAGON,
    L_SHAPE,
    PENTAGON,
    PLATE_WITH_HOLE,
    SQUARE,
    THIN_TRIANGLE,
    TRIANGLE,
)

EXAMPLES = Path(__file__).parent.parent / "examples"
#: Largest distance, over the nodes, from a mirrored node to the nearest node (/ diagonal).
TOLERANCE = 1e-3

#: (shape, axis through the bounding-box centre as a direction).
SYMMETRIC = {
    "square": (SQUARE.domain, (0.0, 1.0)),
    "pentagon": (PENTAGON.domain, (0.0, 1.0)),
    "triangle": (TRIANGLE.domain, (0.0, 1.0)),
    "disc": (DISC.domain, (1.0, 0.0)),
    "l_shape": (L_SHAPE.domain, (1.0, 1.0)),
    "thin_triangle": (THIN_TRIANGLE.domain, (1.0, 0.0)),
    "plate_with_hole": (PLATE_WITH_HOLE.domain, (0.0, 1.0)),
    "hexagon": (HEXAGON.domain, (0.0, 1.0)),
    "annulus": (ANNULUS.domain, (1.0, 0.0)),
    "fig27_plate": (lambda: quadblock.read(EXAMPLES / "fig27_plate_with_hole.json")[0], (0.0, 1.0)),
}
#: (shape, method) whose meshes are not mirror-symmetric today, with the error measured at
#: 209f0c4 (h = diagonal / 40). Edited by hand.
ASYMMETRIC = {
    ("disc", "ma"): "0.0085: as by offset (0.0009 at 209f0c4, by luck)",
    ("disc", "offset"): (
        "0.0081: layout and unsmoothed mesh symmetric within 2e-14; the interior optimisation "
        "(60 L-BFGS iterations) is chaotic: 1e-10 of the diagonal at its start moves its result "
        "by 1.8e-3, and the quads taken back then differ on the two sides"
    ),
    ("thin_triangle", "offset"): "0.012: the valence-3 node off the axis",
}


def mirror_error(points: np.ndarray, centre: np.ndarray, axis) -> float:
    """Largest distance from a node mirrored about the axis to the nearest node."""
    d = np.asarray(axis, float) / np.hypot(*axis)
    p = points - centre
    mirrored = 2 * np.outer(p @ d, d) - p + centre
    return float(cKDTree(points).query(mirrored)[0].max())


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize("name", sorted(SYMMETRIC))
def test_symmetric_input_gives_a_symmetric_mesh(name, method):
    make, axis = SYMMETRIC[name]
    domain = make()
    x0, y0, x1, y1 = domain.bounds
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 40)
    error = mirror_error(result.points, centre, axis) / domain.tolerance.diagonal
    if (name, method) in ASYMMETRIC:
        assert error > TOLERANCE, f"{name} by {method} is symmetric now: take it out of ASYMMETRIC"
    else:
        assert error <= TOLERANCE, f"{name} by {method}: mirror error {error:.3g} of the diagonal"
