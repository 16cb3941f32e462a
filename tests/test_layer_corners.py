"""Bands of boundary layers at any angle and round inside corners (issue 14, layers14).

A C of layers ending on neighbour lines at 60° and 120° (a parallelogram channel), an
L-shaped channel with layers on all its walls (five inside corners of 90°, one outside corner
of 270°), a backward-facing step with layers on its floor and step, a decagon whose inside
corners of 144° are mitres, and a hexagon (120°) and a triangle (60°) whose inside corners are
rhombi of the two walls' layers: the first cell and the growth ratio within 5 % of the request
along every layered wall (heights over the wall, on slanted grid lines too), no inverted
element, the mesh check passed, and the report has the layers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadblock.layers import layer_measures
from quadblock.meshing.pipeline import layout_singularities
from quadblock.meshing.validate import validate_mesh
from quadblock.pipeline import mesh
from quadblock.readers.json_format import domains_from_dict

LAYERS = {"first": 1e-3, "ratio": 1.2, "count": 8}
SIZE = 0.25


def _polygon(points, names):
    n = len(points)
    curves = [
        {"type": "line", "points": [points[i], points[(i + 1) % n]], "name": names[i]}
        for i in range(n)
    ]
    (domain,) = domains_from_dict({"outer": {"curves": curves}})
    return domain


SLANT = 1.0 / math.tan(math.radians(60.0))
DOMAINS = {
    # The inlet at 60° to the floor, the outlet at 120°.
    "parallelogram": (
        [[0, 0], [4, 0], [4 + SLANT, 1], [SLANT, 1]],
        ["bottom", "outlet", "top", "inlet"],
        "bottom",
    ),
    "l_channel": ([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], ["wall"] * 6, "wall"),
    "step": (
        [[0, 0.5], [1, 0.5], [1, 0], [4, 0], [4, 1], [0, 1]],
        ["bottom", "bottom", "bottom", "outlet", "top", "inlet"],
        "bottom",
    ),
    "decagon": (
        [[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 10, endpoint=False)],
        ["wall"] * 10,
        "wall",
    ),
    "hexagon": (
        [[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 6, endpoint=False)],
        ["wall"] * 6,
        "wall",
    ),
    "triangle": (
        [[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 3, endpoint=False)],
        ["wall"] * 3,
        "wall",
    ),
}


@pytest.fixture(scope="module", params=sorted(DOMAINS))
def case(request):
    points, names, patch = DOMAINS[request.param]
    domain = _polygon(points, names)
    return request.param, mesh(domain, method="ma", size=SIZE, layers={patch: LAYERS})


def test_first_cell_height_within_5_percent_along_the_whole_wall(case):
    _, result = case
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.first_deviation < 0.05, measure.summary()


def test_growth_ratio_within_5_percent(case):
    _, result = case
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.ratio_deviation < 0.05, measure.summary()


def assert_valid(result, size: float) -> None:
    """No inverted element, and the mesh check passes."""
    assert result.quality.summary()["inverted"] == 0
    validate_mesh(
        result.mesh, result.domain, layout_singularities(result.layout, result.mesh), size=size
    )


def test_no_inverted_element_and_the_mesh_check_passes(case):
    _, result = case
    assert_valid(result, SIZE)


def test_the_report_gives_the_layers(case):
    _, result = case
    (layers,) = result.report()["layers"]
    assert layers["count"] == LAYERS["count"] and layers["first_deviation"] < 0.05


def _quads_at(result, point) -> int:
    node = int(np.argmin(np.linalg.norm(result.mesh.points - point, axis=1)))
    return int(np.count_nonzero((result.mesh.quads == node).any(axis=1)))


@pytest.mark.parametrize("corner", [[0, 0], [2, 0], [2, 1], [1, 2], [0, 2]])
def test_an_inside_corner_of_90_deg_keeps_its_one_element(corner):
    points, names, patch = DOMAINS["l_channel"]
    result = mesh(_polygon(points, names), method="ma", size=0.5, layers={patch: LAYERS})
    assert _quads_at(result, np.array(corner, dtype=float)) == 1


def test_an_inside_corner_block_is_graded_from_both_walls():
    # The corner block at (0, 0): its nodes next to the corner are a first cell from each wall.
    points, names, patch = DOMAINS["l_channel"]
    result = mesh(_polygon(points, names), method="ma", size=0.5, layers={patch: LAYERS})
    near = result.mesh.points[np.linalg.norm(result.mesh.points, axis=1) < 2 * LAYERS["first"]]
    off_axis = near[(near[:, 0] > 1e-9) & (near[:, 1] > 1e-9)]
    assert np.allclose(off_axis, [[LAYERS["first"], LAYERS["first"]]], rtol=1e-6)


def test_a_mitre_corner_of_144_deg_keeps_its_two_elements():
    points, names, patch = DOMAINS["decagon"]
    result = mesh(_polygon(points, names), method="ma", size=SIZE, layers={patch: LAYERS})
    assert _quads_at(result, np.array(points[3], dtype=float)) == 2


def test_a_slanted_c_end_lies_along_its_neighbour():
    points, names, patch = DOMAINS["parallelogram"]
    result = mesh(_polygon(points, names), method="ma", size=SIZE, layers={patch: LAYERS})
    (band,) = result.layout.layers
    inlet = np.array([SLANT, 1.0]) / math.hypot(SLANT, 1.0)
    ends = [result.layout.edges[e] for e in band.normal_edges if result.layout.edges[e].boundary]
    assert len(ends) == 2
    start = min(ends, key=lambda e: e.points[0][0])
    direction = (start.points[-1] - start.points[0]) / start.length
    assert np.allclose(direction, inlet, atol=1e-9)
    # A thickness from the floor: the end edge is thickness / sin(60°) long.
    assert math.isclose(start.length * math.sin(math.radians(60.0)), 0.0165, rel_tol=0.01)


def test_the_step_example_meshes_from_the_cli_with_its_layers_in_the_report(tmp_path, capsys):
    import json
    from pathlib import Path

    from quadblock.cli.main import main

    example = Path(__file__).resolve().parents[1] / "examples" / "step_channel.json"
    report = tmp_path / "step.json"
    args = ["mesh", str(example), "--method", "ma", "--size", "0.25", "-q"]
    args += ["--layers", "floor:first=1e-3,ratio=1.2,count=12", "-o", str(tmp_path / "s.vtu")]
    assert main([*args, "--report", str(report)]) == 0
    (layers,) = json.loads(report.read_text())["layers"]
    assert layers["patch"] == "floor" and layers["count"] == 12
    assert layers["first_deviation"] < 0.05 and layers["ratio_deviation"] < 0.05
    assert capsys.readouterr().err == ""


@pytest.mark.slow
@pytest.mark.parametrize("name", ["l_channel", "step", "parallelogram", "triangle"])
def test_blockmesh_rebuilds_the_corner_blocks_and_slanted_ends(name, tmp_path):
    from test_boundary_layers import rebuilt_band_edges

    points, names, patch = DOMAINS[name]
    result = mesh(_polygon(points, names), method="ma", size=0.5, layers={patch: LAYERS})
    distance = rebuilt_band_edges(result, tmp_path)
    (band,) = result.layout.layers
    # blockMesh grades the band's block edges as the mesh does, and fills the straight-sided
    # wall blocks (the corner blocks among them, graded both ways) as the mesh does too; a
    # fan block's interior it blends its own way (a fifth of a first cell off, as before).
    for b in band.wall_blocks:
        grid = result.mesh.block_nodes[b]
        assert np.max(distance[grid]) < 0.01 * LAYERS["first"], b


@pytest.mark.parametrize("name", ["hexagon", "triangle"])
def test_an_inside_corner_block_is_the_rhombus_of_both_walls_layers(name):
    # Next to each corner of angle theta the node inside is a first cell over both walls:
    # first / sin(theta) along their bisector's rhombus diagonal, on a layer of each.
    points, names, patch = DOMAINS[name]
    result = mesh(_polygon(points, names), method="ma", size=SIZE, layers={patch: LAYERS})
    corners = np.array(points, dtype=float)
    n = len(corners)
    for k in range(n):
        u_a = corners[k - 1] - corners[k]
        u_b = corners[(k + 1) % n] - corners[k]
        u_a, u_b = u_a / np.linalg.norm(u_a), u_b / np.linalg.norm(u_b)
        sine = abs(u_a[0] * u_b[1] - u_a[1] * u_b[0])
        node = corners[k] + LAYERS["first"] / sine * (u_a + u_b)
        gap = np.min(np.linalg.norm(result.mesh.points - node, axis=1))
        assert gap < 1e-6 * LAYERS["first"], (k, gap)


SLANTED = {
    # A C of 3 layers, its ends on neighbours at 45° and 90°, and at 60° and 120°.
    "45_deg": [[0, 0], [4, 0], [4, 1], [1, 1]],
    "60_and_120_deg": DOMAINS["parallelogram"][0],
}
FEW = {"first": 1e-3, "ratio": 1.2, "count": 3}


@pytest.fixture(scope="module", params=sorted(SLANTED))
def few_layers(request):
    domain = _polygon(SLANTED[request.param], ["bottom", "outlet", "top", "inlet"])
    return mesh(domain, method="ma", size=SIZE, layers={"bottom": FEW})


def test_few_layers_at_a_slanted_c_end_keep_the_first_cell_and_the_ratio(few_layers):
    (measure,) = layer_measures(few_layers.mesh, few_layers.layout)
    assert measure.first_deviation < 0.05, measure.summary()
    assert measure.ratio_deviation < 0.05, measure.summary()


def test_the_nodes_of_a_slanted_c_end_are_at_the_layers_heights(few_layers):
    # The floor is y = 0: every node of the band is at one of the layers' heights, the ones
    # on the slanted end edges and next to them too.
    heights = FEW["first"] * np.cumsum([1.0, 1.2, 1.44])
    band = {
        int(n)
        for b in few_layers.layout.layers[0].blocks
        for n in few_layers.mesh.block_nodes[b].ravel()
    }
    y = few_layers.mesh.points[sorted(band), 1]
    off = np.min(np.abs(y[:, None] - np.concatenate([[0.0], heights])[None, :]), axis=1)
    assert np.max(off) < 1e-12, np.max(off)
