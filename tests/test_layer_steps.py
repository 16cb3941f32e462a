"""A C of layers ending with a step on a nearly tangent or curved neighbour (issue 14).

Where the layered patch runs on into its neighbour at 135° to 210° (a line nearly tangent to
it, a bend of a duct between two straight legs, a line tangent to a layered arc), the band's
end edge is the wall's normal at the junction, into the domain, and the rest of the domain
has a step there: the first cell and the growth ratio within 5 % of the request, no inverted
element, the mesh check passed, and the junction keeps its two elements.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadblock.errors import OptionError
from quadblock.layers import layer_measures
from quadblock.pipeline import mesh
from quadblock.readers.json_format import domains_from_dict

LAYERS = {"first": 1e-3, "ratio": 1.2, "count": 8}
SIZE = 0.25
_KINK = [3 + 2 * math.cos(math.radians(15.0)), 2 * math.sin(math.radians(15.0))]
RAMP = [
    {"type": "line", "points": [[0, 0], [3, 0]], "name": "bottom"},
    {"type": "line", "points": [[3, 0], _KINK], "name": "ramp"},
    {"type": "line", "points": [_KINK, [5, 2]], "name": "right"},
    {"type": "line", "points": [[5, 2], [0, 2]], "name": "top"},
    {"type": "line", "points": [[0, 2], [0, 0]], "name": "left"},
]
# A duct's bend: the inner wall an arc of radius 1 between two straight legs tangent to it.
DUCT = [
    {"type": "line", "points": [[0, 0], [2, 0]], "name": "floor"},
    {
        "type": "arc",
        "center": [2, 1],
        "radius": 1,
        "start_deg": -90,
        "sweep_deg": 90,
        "name": "inner",
    },
    {"type": "line", "points": [[3, 1], [3, 3]], "name": "riser"},
    {"type": "line", "points": [[3, 3], [4, 3]], "name": "outlet"},
    {"type": "line", "points": [[4, 3], [4, 1]], "name": "outer_leg"},
    {
        "type": "arc",
        "center": [2, 1],
        "radius": 2,
        "start_deg": 0,
        "sweep_deg": -90,
        "name": "outer_bend",
    },
    {"type": "line", "points": [[2, -1], [0, -1]], "name": "ceiling"},
    {"type": "line", "points": [[0, -1], [0, 0]], "name": "inlet"},
]
CASES = {
    # (curves, patch, the junctions where the band ends with a step)
    "line_at_165_deg": (RAMP, "bottom", [[3, 0]]),
    "ramp_between_165_and_107_deg": (RAMP, "ramp", [[3, 0]]),
    "arc_tangent_to_lines": (DUCT, "inner", [[2, 0], [3, 1]]),
    "outer_arc_tangent_to_lines": (DUCT, "outer_bend", [[4, 1], [2, -1]]),
}


def _domain(curves):
    (domain,) = domains_from_dict({"outer": {"curves": curves}})
    return domain


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    curves, patch, steps = CASES[request.param]
    return mesh(_domain(curves), method="ma", size=SIZE, layers={patch: LAYERS}), steps


def test_first_cell_height_and_growth_ratio_within_5_percent(case):
    result, _ = case
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.first_deviation < 0.05, measure.summary()
    assert measure.ratio_deviation < 0.05, measure.summary()


def test_no_inverted_element_and_the_mesh_check_passes(case):
    from test_layer_corners import assert_valid

    result, _ = case
    assert_valid(result, SIZE)


def test_a_step_end_is_an_interior_edge_along_the_walls_normal(case):
    result, steps = case
    (band,) = result.layout.layers
    thickness = LAYERS["first"] * (1.2 ** LAYERS["count"] - 1) / 0.2
    for junction in np.array(steps, dtype=float):
        (edge,) = [
            result.layout.edges[e]
            for e in band.normal_edges
            if np.allclose(result.layout.edges[e].points[0], junction, atol=1e-12)
        ]
        assert not edge.boundary
        assert math.isclose(edge.length, thickness, rel_tol=1e-9)


def test_the_junction_of_a_step_end_keeps_its_two_elements(case):
    result, steps = case
    for junction in np.array(steps, dtype=float):
        node = int(np.argmin(np.linalg.norm(result.mesh.points - junction, axis=1)))
        assert np.count_nonzero((result.mesh.quads == node).any(axis=1)) == 2


def test_a_step_too_thin_for_the_rest_to_lay_out_is_refused_naming_it():
    # 3 layers 0.0036 thick at h = 0.25: every layout of the rest puts a vertex on the step.
    thin = {"first": 1e-3, "ratio": 1.2, "count": 3}
    with pytest.raises(
        OptionError, match=r"'bottom': .* vertex on the band's step end at \(3, 0\)"
    ):
        mesh(_domain(RAMP), method="ma", size=SIZE, layers={"bottom": thin})


@pytest.mark.slow
@pytest.mark.parametrize("name", ["line_at_165_deg", "arc_tangent_to_lines"])
def test_blockmesh_rebuilds_the_band_at_a_step_end(name, tmp_path):
    from test_boundary_layers import rebuilt_band_edges

    curves, patch, _ = CASES[name]
    result = mesh(_domain(curves), method="ma", size=SIZE, layers={patch: LAYERS})
    distance = rebuilt_band_edges(result, tmp_path)  # its step ends among the band's edges
    (band,) = result.layout.layers
    # Inside a curved block blockMesh blends its own way (as test_boundary_layers' ring):
    # within 15 % of the wall-normal cell there.
    for b in band.blocks:
        grid = result.mesh.block_nodes[b]
        step = np.linalg.norm(np.diff(result.mesh.points[grid], axis=0), axis=2)[:-1, 1:-1]
        assert np.max(distance[grid[1:-1, 1:-1]] / step) < 0.15, b
