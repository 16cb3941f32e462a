"""No sliver blocks (issue 12, item 2): sheets under 3 elements across collapsed where the
domain is wider than 6 h (:mod:`quadblock.layout.simplify`, the paper's Fig. 29).

The collapse itself is tested on small hand-made layouts whose result is known; the whole
pipeline on the issue's shapes, whose slivers that remain are listed by hand in
:data:`REMAINING` with the reason.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import quadblock
from canonical import HEXAGON, RECTANGLE_4_1, circle, regular_polygon
from layouts import disc_layout, manual_layout
from quadblock.layout.simplify import (
    CollapseRefused,
    check_collapsed,
    collapsed_sheet,
    sheet,
    simplified_layout,
    slivers,
)
from quadblock.layout.validate import block_polygon
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.pipeline import mesh_layout
from quadblock.readers.json_format import domains_from_dict

EXAMPLES = Path(__file__).parent.parent / "examples"
H = 0.1


def rectangle(points, blocks):
    return manual_layout(RECTANGLE_4_1.domain(), points, blocks)


def two_close_lines():
    """The 4 x 1 rectangle cut by two vertical lines 0.1 apart: a 1-element strip between."""
    points = [(0, 0), (1.95, 0), (2.05, 0), (4, 0), (4, 1), (2.05, 1), (1.95, 1), (0, 1)]
    return rectangle(points, [[0, 1, 6, 7], [1, 2, 5, 6], [2, 3, 4, 5]])


def line_along_the_wall():
    """The 4 x 1 rectangle cut by a line 0.1 above its bottom wall, from wall to wall."""
    points = [(0, 0), (4, 0), (4, 0.1), (4, 1), (0, 1), (0, 0.1)]
    return rectangle(points, [[0, 1, 2, 5], [5, 2, 3, 4]])


def t_junction_strip():
    """Fig. 29: a line ending at a T-junction on x = 2, next to a parallel line at x = 2.1."""
    points = [
        (0, 0),  # 0
        (2, 0),  # 1
        (2.1, 0),  # 2
        (4, 0),  # 3
        (4, 1),  # 4
        (2.1, 1),  # 5
        (2, 1),  # 6
        (0, 1),  # 7
        (0, 0.5),  # 8
        (2, 0.5),  # 9: the T-junction
    ]
    blocks = [[0, 1, 9, 8], [8, 9, 6, 7], [1, 2, 5, 6, 9], [2, 3, 4, 5]]
    return rectangle(points, blocks)


def block_areas(layout):
    def area(p):
        x, y = p[:, 0], p[:, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))

    return sorted(area(block_polygon(layout, b)) for b in range(len(layout.blocks)))


def simplified(layout):
    return simplified_layout(layout, assign_intervals(layout, H), H, assign=assign_intervals)


# -- what a sliver is -------------------------------------------------------------------------


def test_a_strip_one_element_across_a_wide_domain_is_a_sliver():
    layout = two_close_lines()
    (sliver,) = slivers(layout, assign_intervals(layout, H), H)
    assert sliver.block == 1 and sliver.width == 1
    assert sliver.domain_width == pytest.approx(40.0, rel=1e-6)  # across: the 4 long side


def test_a_strip_where_the_domain_is_narrow_is_no_sliver():
    # At h = 0.25 the domain is 4 h high: a strip 0.1 high across it is forced.
    layout = line_along_the_wall()
    assert slivers(layout, assign_intervals(layout, 0.25), 0.25) == ()
    assert len(slivers(layout, assign_intervals(layout, H), H)) == 1


# -- collapsing -------------------------------------------------------------------------------


def test_two_close_lines_merge_into_their_average():
    layout, _ = simplified(two_close_lines())
    assert len(layout.blocks) == 2
    assert block_areas(layout) == pytest.approx([2.0, 2.0], abs=1e-9)
    inner = [e for e in layout.edges if not e.on_boundary]
    assert len(inner) == 1 and np.allclose(inner[0].points[:, 0], 2.0)
    # The two landing points met halfway along the boundary edge between them.
    points = {tuple(np.round(v.point, 9)) for v in layout.vertices if v.kind == "boundary"}
    assert points == {(2.0, 0.0), (2.0, 1.0)}
    assert any("4 blocks" not in n and "3 blocks -> 2" in n for n in layout.notes)


def test_a_line_along_a_wall_goes_onto_the_wall():
    layout, intervals = simplified(line_along_the_wall())
    assert len(layout.blocks) == 1
    assert all(e.on_boundary for e in layout.edges)
    assert sorted(v.kind for v in layout.vertices) == ["corner"] * 4
    assert block_areas(layout) == pytest.approx([4.0], abs=1e-9)
    assert tuple(intervals) == tuple(assign_intervals(layout, H))


def test_a_t_junction_moves_onto_the_line_it_merges_with():
    layout, _ = simplified(t_junction_strip())
    assert len(layout.blocks) == 3
    check_collapsed(layout)
    (junction,) = [v for v in layout.vertices if v.kind == "junction"]
    assert junction.point == pytest.approx((2.05, 0.5))
    assert block_areas(layout) == pytest.approx([1.025, 1.025, 1.95], abs=1e-9)


def test_the_sheet_runs_through_every_block_whose_whole_side_is_a_rung():
    layout = two_close_lines()
    edges, blocks = sheet(layout, 1, 0)
    assert blocks == (1,)
    # The strip's bottom and top edges, nothing else.
    assert len(edges) == 2 and all(layout.edges[e].on_boundary for e in edges)


def test_a_singularity_never_goes_onto_the_boundary():
    # The O-grid's ring blocks: collapsing one across the ring would put the inner square's
    # corners, its four valence-3 nodes, on the circle.
    layout = disc_layout().layout
    ring, wall = next(
        (b, s)
        for b, block in enumerate(layout.blocks)
        for s in range(4)
        if all(layout.edges[r.edge].on_boundary for r in block.sides[s])
    )
    with pytest.raises(CollapseRefused, match="singularity would go onto the boundary"):
        collapsed_sheet(layout, ring, (wall + 1) % 2)


def test_the_end_of_a_named_patch_stays_where_it_is():
    # The bottom wall is two patches meeting at (2, 0), between the two lines' feet.
    def line(a, b, name=None):
        return {"type": "line", "points": [a, b], **({"name": name} if name else {})}

    curves = [
        line([0, 0], [2, 0], "left"),
        line([2, 0], [4, 0], "right"),
        line([4, 0], [4, 1]),
        line([4, 1], [0, 1]),
        line([0, 1], [0, 0]),
    ]
    domain = domain_of({"outer": {"curves": curves}})
    points = [(0, 0), (1.95, 0), (2, 0), (2.05, 0), (4, 0), (4, 1), (2.05, 1), (1.95, 1), (0, 1)]
    blocks = [[0, 1, 7, 8], [1, 2, 3, 6, 7], [3, 4, 5, 6]]
    layout = manual_layout(domain, points, blocks)
    with pytest.raises(CollapseRefused, match="patch's end would move"):
        collapsed_sheet(layout, 1, 0)


def test_a_layout_without_slivers_comes_back_as_it_is():
    layout = rectangle(
        [(0, 0), (2, 0), (4, 0), (4, 1), (2, 1), (0, 1)], [[0, 1, 4, 5], [1, 2, 3, 4]]
    )
    again, _ = simplified(layout)
    assert again is layout


@pytest.mark.parametrize("make", [two_close_lines, line_along_the_wall, t_junction_strip])
def test_the_collapsed_layout_meshes_validly(make):
    layout, intervals = simplified(make())
    # mesh_layout checks the mesh (all-quad, conforming, no inverted element, eq. 1 and 3).
    mesh = mesh_layout(layout, H, intervals=intervals).mesh
    p = mesh.points[mesh.quads]
    x, y = p[..., 0], p[..., 1]
    areas = 0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)
    assert np.all(areas > 0) and areas.sum() == pytest.approx(4.0)


# -- the shapes, end to end -----------------------------------------------------------


def plate(holes) -> dict:
    return {"outer": [[0, 0], [4, 0], [4, 2], [0, 2]], "holes": holes}


def domain_of(data):
    (domain,) = domains_from_dict(data)
    return domain


SHAPES = {
    "bracket": lambda: quadblock.read(EXAMPLES / "bracket.dxf")[0],
    "two_close_holes": lambda: domain_of(
        plate([circle((1.5, 1), 0.4, ccw=False), circle((2.5, 1), 0.4, ccw=False)])
    ),
    "diamond_hole": lambda: domain_of(plate([[[2, 0.5], [2.5, 1], [2, 1.5], [1.5, 1]]])),
    "heptagon": lambda: domain_of({"outer": regular_polygon(7)}),
    "hexagon": HEXAGON.domain,
    "fig10b": lambda: quadblock.read(EXAMPLES / "fig10b_concave_near_vertex.json")[0],
}

#: (shape, method): the slivers (blocks under 3 elements across where the domain is wider
#: than 6 h) that remain at h = diagonal / 40, with the reason. Edited by hand: a count that
#: falls fails the test until it is updated here, so that the list shows what is left.
REMAINING = {
    ("bracket", "ma"): (
        11,
        "the hole rings' singularities lie 1.6 h from the walls: collapsing "
        "the strips between them and the walls would put them on the walls",
    ),
    ("bracket", "offset"): (11, "as by ma"),
    ("two_close_holes", "ma"): (
        12,
        "the ring round each hole ends on the singularities between the holes; collapsing "
        "the outer rings inverts a block, and since the layout and symmetry fixes (17 "
        "December) the layout collapsed to 16 blocks meshes no better, so all 12 stay",
    ),
    ("two_close_holes", "offset"): (
        6,
        "the rings round the holes end on the singularities "
        "between them; collapsing the others leaves a 32 deg angle and meshes worse",
    ),
    ("diamond_hole", "ma"): (
        10,
        "the strips end on the singularities between the diamond's tips and the walls; the "
        "strips by the bottom tip (and by the top one) are mirror twins that share the tip's "
        "square block, so they cannot collapse together, and one alone breaks the symmetry",
    ),
    ("diamond_hole", "offset"): (12, "as by ma"),
    ("heptagon", "ma"): (
        6,
        "merging two singularities' arms leaves a valence-5 node with a "
        "130 deg sector: a worse mesh",
    ),
    ("heptagon", "offset"): (4, "as by ma, for the strips that remain"),
}


@pytest.fixture(scope="module")
def meshed():
    cache = {}

    def get(name, method):
        if (name, method) not in cache:
            domain = SHAPES[name]()
            cache[name, method] = quadblock.mesh(
                domain, method=method, size=domain.tolerance.diagonal / 40
            )
        return cache[name, method]

    return get


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize("name", sorted(SHAPES))
def test_no_slivers_on_the_canonical_shapes(meshed, name, method):
    result = meshed(name, method)
    h = result.layout.domain.tolerance.diagonal / 40
    found = len(slivers(result.layout, result.intervals, h))
    listed, reason = REMAINING.get((name, method), (0, ""))
    assert found <= listed, f"{name} by {method}: {found} slivers, {listed} listed ({reason})"
    assert found == listed, f"{name} by {method}: {found} slivers now, update REMAINING"


def test_the_mesh_decides_whether_a_collapse_is_kept(meshed):
    # By the concave corner near a medial vertex (Fig. 10b) the collapsed layout meshes
    # better; on the heptagon by ma only the collapse without the angle limit removes
    # slivers, and it meshes worse.
    kept = meshed("fig10b", "ma").layout.notes
    assert any(n.startswith("sliver sheets collapsed, they mesh better") for n in kept)
    assert any(n.startswith("sliver sheets collapsed: 7 blocks -> 6") for n in kept)
    refused = meshed("heptagon", "ma").layout.notes
    assert any(n.startswith("sliver sheets kept: [7] blocks") for n in refused)


def test_the_report_measures_the_collapsed_layout(meshed):
    result = meshed("fig10b", "ma")
    measures = result.report()["layout_measures"]
    assert len(measures["block_widths"]) == len(result.layout.blocks) == 6
