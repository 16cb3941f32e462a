"""Layout measures (issue 12): block widths in elements, aspect ratios, angles at T-junctions
and singularities, on hand-made layouts whose figures are known."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import quadblock
from canonical import SQUARE
from layouts import disc_layout, plate_with_hole_layout, rectangle_t_layout, square_1_layout
from quadblock.layout.io import layout_to_dict
from quadblock.layout.measures import layout_measures, vertex_angles
from quadblock.meshing.intervals import assign_intervals


def measures(hand, h):
    return layout_measures(hand.layout, assign_intervals(hand.layout, h))


def test_one_square_block():
    m = measures(square_1_layout(), 0.1)
    assert m.block_widths == (10,)
    assert m.block_aspect_ratios == pytest.approx((1.0,))
    assert m.junctions == () and m.singularities == ()


def test_t_junctions_meet_at_right_angles():
    hand = rectangle_t_layout()
    m = measures(hand, 0.1)
    # Blocks: 2 x 1, 1 x 0.5, 1 x 0.5 and 2 x 0.5 (the top one over two below).
    assert sorted(m.block_aspect_ratios) == pytest.approx([2.0, 2.0, 2.0, 4.0])
    assert m.min_block_width == 5
    assert len(m.junctions) == 2
    for j in m.junctions:
        assert sorted(j.angles_deg) == pytest.approx([90.0, 90.0, 180.0])
        assert j.deviation_deg == pytest.approx(0.0, abs=1e-9)


def test_block_width_counts_elements_not_length():
    hand = rectangle_t_layout()
    assert measures(hand, 0.05).min_block_width == 10
    assert measures(hand, 0.25).min_block_width == 2


def test_o_grid_corners_are_valence_3_singularities_of_90_and_135_degrees():
    m = measures(disc_layout(), 0.1)
    assert len(m.singularities) == 4
    for s in m.singularities:
        assert s.index == -1 and s.ideal_deg == pytest.approx(120.0)
        assert sorted(s.angles_deg) == pytest.approx([90.0, 135.0, 135.0])
        assert s.deviation_deg == pytest.approx(30.0)


def test_a_singularity_on_a_block_side_shares_the_straight_angle():
    """The hand-made plate puts each valence-5 node where a block side goes straight on:
    four edges (90°, 45°, 45°, 180°), the 180° holding two elements of 90°."""
    m = measures(plate_with_hole_layout(), 0.1)
    assert len(m.singularities) == 4
    for s in m.singularities:
        assert sorted(s.angles_deg) == pytest.approx([45.0, 45.0, 90.0, 180.0])
        assert s.ideal_deg == pytest.approx(72.0)
        assert s.deviation_deg == pytest.approx(27.0)


def test_vertex_angles_of_a_corner_of_the_domain():
    hand = square_1_layout()
    (corner,) = [v for v, vx in enumerate(hand.layout.vertices) if np.allclose(vx.point, (0, 0))]
    assert sorted(vertex_angles(hand.layout, corner)) == pytest.approx([90.0, 270.0])


def test_layout_json_has_the_measures_when_given_the_intervals():
    hand = rectangle_t_layout()
    counts = assign_intervals(hand.layout, 0.1)
    data = json.loads(json.dumps(layout_to_dict(hand.layout, counts)))
    assert data["intervals"] == counts.tolist()
    assert data["measures"]["min_block_width"] == 5
    assert data["measures"]["max_block_aspect_ratio"] == pytest.approx(4.0)
    assert data["measures"]["max_junction_deviation_deg"] == pytest.approx(0.0, abs=1e-9)
    assert len(data["measures"]["junctions"]) == 2
    assert "measures" not in layout_to_dict(hand.layout)


def test_the_run_report_has_the_layout_measures():
    result = quadblock.mesh(SQUARE.domain(), size=0.25)
    report = json.loads(json.dumps(result.report()))
    assert report["layout_measures"]["min_block_width"] == 4
    assert report["layout_measures"]["block_aspect_ratios"] == pytest.approx([1.0])
    assert math.isclose(report["layout_measures"]["max_block_aspect_ratio"], 1.0)


def test_blocks_json_has_the_measures(capsys):
    from quadblock.cli.main import main

    example = Path(__file__).parents[1] / "examples" / "fig27_plate_with_hole.json"
    assert main(["blocks", str(example), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["intervals"]) == len(data["edges"])
    measures = data["measures"]
    assert len(measures["block_widths"]) == data["n_blocks"]
    assert measures["min_block_width"] >= 1
    assert len(measures["singularities"]) == 4
