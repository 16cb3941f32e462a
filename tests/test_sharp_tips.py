"""A sharp tip's -1 near the tip, not at the far branch point (issue 12, poor placement).

A corner under 45° is meshed as one element; the -1 this needs is carried along the tip's
medial edge a third of the way (:func:`quadblock.medial.singularities.carry_sharp_ends`). At
the branch point at the edge's far end (the thin triangle's incentre) the block between the
tip and the -1 was one patch with the tip's 20° at a corner, sheared throughout: 42 % of the
elements above scaled Jacobian 0.95 by ma, against 96 % by offset, whose -1 is near the tip.
"""

from __future__ import annotations

import pytest

import quadblock
from canonical import THIN_TRIANGLE


@pytest.mark.parametrize("method", ["ma", "offset"])
def test_the_thin_triangle_meshes_its_wedge_square(method):
    domain = THIN_TRIANGLE.domain()
    result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 40)
    assert result.quality.summary()["scaled_jacobian_pct_above_0.95"] > 90.0
    (node,) = result.singular_nodes()
    assert node["valence"] == 3 and node["x"] < 0.5 * domain.bounds[2]
