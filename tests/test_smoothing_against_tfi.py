"""The pipeline's smoothing never lowers the minimum scaled Jacobian of its transfinite mesh
(issue 12, "Tests must fail if ... smoothing never lowering min SJ").

``tests/test_smooth.py`` checks :func:`quadblock.meshing.smooth.smoothed` called by itself;
these go through the pipeline both ways, so that what ``quadblock.mesh`` hands the smoothing
(the spacing, the sizes kept, the held nodes, the iterations) is covered too: the mesh
``quadblock.mesh`` returns against the same layout and interval counts meshed by
:func:`quadblock.meshing.pipeline.mesh_layout` with ``smooth="none"``.
"""

from __future__ import annotations

import pytest

import quadblock
from canonical import CANONICAL
from quadblock.meshing.pipeline import mesh_layout
from quadblock.quality import quad_quality
from quadblock.readers.json_format import domains_from_dict

#: Below the transfinite minimum by this much is round-off, not a lower minimum: the floor of
#: the smoothing's take-back (SCALED_JACOBIAN_ROUNDING) is of this order.
ROUNDING = 1e-12


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_the_smoothed_mesh_is_no_worse_than_its_transfinite_mesh(shape, method):
    (domain,) = domains_from_dict(shape.data)
    h = domain.tolerance.diagonal / 20
    smoothed = quadblock.mesh(domain, method=method, size=h)
    tfi = mesh_layout(smoothed.layout, h, smooth="none", intervals=smoothed.intervals).mesh
    before = quad_quality(tfi.points, tfi.quads).scaled_jacobian.min()
    after = smoothed.quality.scaled_jacobian.min()
    assert after >= before - ROUNDING, f"{shape.name} by {method}: min SJ {before} -> {after}"
    assert not smoothed.quality.inverted.any()
