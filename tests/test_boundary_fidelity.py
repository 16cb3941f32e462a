"""The mesh check checks the boundary, and interval assignment makes it hold (issue 19.2).

A boundary edge whose midpoint is farther from its curve than the sagitta of a 2 h arc on the
curve's tightest radius fails ``validate_mesh``; :func:`assign_intervals` gives every boundary
edge of a curved loop intervals of at most 1.5 h of arc length, so the check holds by
construction. :func:`generated.fidelity` is the independent judge: shapely's area of the
quads against the exact area, and the distance between the mesh's boundary and the exact
lines and arcs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import quadblock
from generated import ARC_FAMILIES, arc_between, exact_area, fidelity, shape, shapes
from quadblock.errors import MeshCheckError
from quadblock.meshing.intervals import assign_intervals, boundary_minimum
from quadblock.meshing.transfinite import transfinite_mesh
from quadblock.meshing.validate import validate_mesh
from quadblock.readers.json_format import domains_from_dict
from quadblock.tolerance import BOUNDARY_SPACING, Tolerance, arc_sagitta

#: A 4 x 1 plate whose top bulges up as an arc of sagitta 0.5 (radius 4.25, length 4.16).
BULGED = {
    "outer": {
        "curves": [
            {"type": "line", "points": [[0, 0], [4, 0]]},
            {"type": "line", "points": [[4, 0], [4, 1]]},
            arc_between([4, 1], [0, 1], 4 * math.atan(0.25)),
            {"type": "line", "points": [[0, 1], [0, 0]]},
        ]
    }
}
H = 0.5


def _domain(data):
    (domain,) = domains_from_dict(data)
    return domain


def _one_quad():
    """The bulged plate as one quad: the arc under a single chord."""
    layout = quadblock.decompose(_domain(BULGED), size=H)
    assert len(layout.blocks) == 1
    return layout, transfinite_mesh(layout, np.ones(len(layout.edges), dtype=int))


def test_bulged_plate_is_the_shape_it_says():
    domain = _domain(BULGED)
    arc = domain.outer.curves[2] if domain.outer.curves[2].kind == "arc" else None
    assert arc is not None and math.isclose(arc.radius, 4.25)
    assert math.isclose(exact_area(BULGED), domain.area, rel_tol=1e-12)


def test_arc_under_one_chord_fails_the_boundary_check():
    layout, mesh = _one_quad()
    with pytest.raises(MeshCheckError, match=r"mesh check 'boundary' failed: .* 0\.5 from its"):
        validate_mesh(mesh, layout.domain, size=H)


def test_independent_check_sees_the_arc_under_one_chord():
    _, mesh = _one_quad()
    found = fidelity(BULGED, mesh.points, mesh.quads)
    assert found.wrong
    assert math.isclose(found.area, 1 - 4 / exact_area(BULGED), rel_tol=1e-6)


def test_boundary_tolerance_is_the_sagitta_of_a_2h_arc():
    tol = Tolerance(4.0)
    assert tol.boundary(H, 4.25) == pytest.approx(4.25 * (1 - math.cos(H / 4.25)))
    assert tol.boundary(H, math.inf) == tol.merge
    # A smooth join that turns by 1 degree lets a 2 h chord pass h / 2 * turn off it.
    assert tol.boundary(H, math.inf, math.radians(1)) == pytest.approx(0.25 * math.radians(1))


def test_sagitta_past_a_half_circle_is_half_the_length():
    assert arc_sagitta(4.0, 1.0) == 2.0
    assert arc_sagitta(2.0, 1.0) == pytest.approx(1 - math.cos(1.0))


def test_curved_loop_gets_at_most_one_and_a_half_h_per_interval():
    layout = quadblock.decompose(_domain(BULGED), size=H)
    least = boundary_minimum(layout, H)
    counts = assign_intervals(layout, H)
    domain = layout.domain
    for e, edge in enumerate(layout.edges):
        curve = domain.loops[0].curves[edge.boundary[0].curve]
        assert least[e] == math.ceil(curve.length / (BOUNDARY_SPACING * H) - 1e-9)
        assert counts[e] >= least[e]


def test_straight_loops_keep_their_counts():
    (square,) = domains_from_dict({"outer": [[0, 0], [4, 0], [4, 1], [0, 1]]})
    layout = quadblock.decompose(square, size=2.0)
    assert boundary_minimum(layout, 2.0).tolist() == [1] * len(layout.edges)


def test_bulged_plate_meshes_within_the_tolerance():
    result = quadblock.mesh(_domain(BULGED), size=H)
    assert not fidelity(BULGED, result.points, result.quads).wrong


#: Arc-family meshes that were wrong: a 5.4 h arc under one chord (arc-star 8 by offset: 2.2 %
#: of the area missing, the boundary 3.7 % of the diagonal off), gaps of 1.3-1.5 % of the
#: diagonal under arcs (arc-star 2 and arc-star+holes 2 by ma, arc-star 3 by offset).
WERE_WRONG = [("arc-star", 8, "offset"), ("arc-star", 2, "ma"), ("arc-star+holes", 2, "ma")]
WERE_WRONG += [("arc-star", 3, "offset")]
#: And some that mesh by both methods (the others of the first seeds fail in the layout: issue
#: 11's business).
MESHING = [(f, s, m) for f, s in [("arc-star", 5), ("arc-star+holes", 1)] for m in ("ma", "offset")]


@pytest.mark.parametrize(("family", "seed", "method"), WERE_WRONG + MESHING, ids=lambda v: str(v))
def test_arc_family_mesh_is_within_half_a_percent(family, seed, method):
    data = shape(family, seed)
    domain = _domain(data)
    result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 30)
    found = fidelity(data, result.points, result.quads)
    assert not found.wrong, found


def test_arc_families_are_valid_and_bulge():
    for family in ARC_FAMILIES:
        for _, data in shapes(family, 8):
            domain = _domain(data)
            assert domain.polygon().is_valid
            assert math.isclose(exact_area(data), domain.area, rel_tol=1e-9)
            kinds = [c.kind for loop in domain.loops for c in loop.curves]
            assert "arc" in kinds
            if family.endswith("+holes"):
                assert domain.holes
