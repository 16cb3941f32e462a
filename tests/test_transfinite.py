"""Transfinite block meshing (paper §7): conforming, on the true curves, area conserved."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from layouts import (
    HAND_LAYOUTS,
    annulus_layout,
    manual_layout,
    rectangle_t_layout,
    square_1_layout,
)
from quadblock.errors import InternalError
from quadblock.geometry.curves import CircularArc
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.pipeline import layout_singularities, mesh_layout
from quadblock.meshing.transfinite import coons_patch, transfinite_mesh, vertex_nodes
from quadblock.meshing.validate import boundary_segment_area, mesh_area, validate_mesh
from quadblock.readers.json_format import domains_from_dict


def tfi(hand, h):
    layout = hand.layout
    counts = assign_intervals(layout, h)
    return counts, transfinite_mesh(layout, counts)


@pytest.fixture(scope="module", params=HAND_LAYOUTS, ids=lambda f: f.__name__)
def hand(request):
    return request.param()


@pytest.mark.parametrize("h", [0.3, 0.1])
def test_every_hand_layout_gives_a_valid_mesh(hand, h):
    _, mesh = tfi(hand, h)
    # The TFI mesh has the layout's singular vertices exactly where the layout put them.
    validate_mesh(mesh, hand.domain, hand.singularities)


def test_interior_irregular_nodes_are_the_singular_vertices(hand):
    _, mesh = tfi(hand, 0.1)
    valence = np.bincount(mesh.quads.ravel(), minlength=mesh.n_points)
    boundary = np.unique(mesh.boundary_edges)
    interior = np.setdiff1d(np.arange(mesh.n_points), boundary)
    irregular = interior[valence[interior] != 4]
    nodes = vertex_nodes(hand.layout)
    expected = {
        int(nodes[v]): vertex.index
        for v, vertex in enumerate(hand.layout.vertices)
        if vertex.kind == "singularity"
    }
    assert {int(v): int(valence[v]) - 4 for v in irregular} == expected
    assert sum(expected.values()) == hand.domain.n_r


def test_area_is_the_domains(hand):
    _, mesh = tfi(hand, 0.05)
    area = hand.domain.area
    assert abs(mesh_area(mesh) - area) <= 1e-3 * area
    # With the thin segments between chords and curves, the area is exact.
    exact = mesh_area(mesh) + boundary_segment_area(mesh, hand.domain)
    assert abs(exact - area) <= 1e-10 * area


def test_nodes_on_arcs_lie_on_the_arcs(hand):
    _, mesh = tfi(hand, 0.1)
    boundary = np.flatnonzero(mesh.node_curve[:, 0] >= 0)
    for v in boundary:
        loop, c = mesh.node_curve[v]
        curve = hand.domain.loops[loop].curves[c]
        if isinstance(curve, CircularArc):
            r = np.hypot(*(mesh.points[v] - curve.center))
            assert abs(r - curve.radius) < 1e-9 * curve.radius


def test_every_boundary_node_knows_its_curve(hand):
    _, mesh = tfi(hand, 0.1)
    on_boundary = np.zeros(mesh.n_points, dtype=bool)
    on_boundary[mesh.boundary_edges.ravel()] = True
    assert np.all((mesh.node_curve[:, 0] >= 0) == on_boundary)
    assert np.all(np.isnan(mesh.node_param[~on_boundary]))
    for v in np.flatnonzero(on_boundary):
        loop, c = mesh.node_curve[v]
        t = mesh.node_param[v]
        assert 0.0 <= t < 1.0
        point = hand.domain.loops[loop].curves[c].point(t)
        assert np.hypot(*(point - mesh.points[v])) < 1e-12 * hand.domain.tolerance.diagonal


def test_shared_edges_share_their_nodes(hand):
    """One node per place: no two nodes coincide, so blocks meet conformingly."""
    _, mesh = tfi(hand, 0.1)
    pairs = cKDTree(mesh.points).query_pairs(1e-9)
    assert not pairs


def test_block_grids_match_the_sides(hand):
    counts, mesh = tfi(hand, 0.1)
    layout = hand.layout
    assert mesh.n_blocks == len(layout.blocks)
    for b, grid in enumerate(mesh.block_nodes):
        ni = sum(counts[r.edge] for r in layout.blocks[b].sides[0])
        nj = sum(counts[r.edge] for r in layout.blocks[b].sides[1])
        assert grid.shape == (nj + 1, ni + 1)
        quads = mesh.quads[mesh.block_ids == b]
        expected = np.stack([grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1]], -1)
        assert np.array_equal(quads, expected.reshape(-1, 4))
        nodes = vertex_nodes(layout)
        corners = [grid[0, 0], grid[0, -1], grid[-1, -1], grid[-1, 0]]
        assert corners == [nodes[v] for v in layout.block_corners(b)]


def test_side_nodes_are_evenly_spaced_along_each_edge():
    _, mesh = tfi(annulus_layout(), 0.1)
    # Each quarter arc of the outer circle: equal angular steps between consecutive nodes.
    outer = mesh.boundary_edges[mesh.node_curve[mesh.boundary_edges[:, 0], 0] == 0]
    angle = np.arctan2(*mesh.points[outer].transpose(2, 0, 1)[::-1])
    steps = np.mod(angle[:, 1] - angle[:, 0], 2 * math.pi)
    assert np.allclose(steps, steps[0], rtol=1e-9)


def test_t_junction_nodes_are_shared():
    hand = rectangle_t_layout()
    _, mesh = tfi(hand, 0.1)
    node = vertex_nodes(hand.layout)[9]  # (3, 0.5): a corner below, mid-side above
    assert np.allclose(mesh.points[node], (3.0, 0.5))
    assert np.count_nonzero(mesh.quads == node) == 4
    validate_mesh(mesh, hand.domain, hand.singularities)


def test_patches_by_loop_and_by_curve_name():
    _, mesh = tfi(annulus_layout(), 0.2)
    assert set(mesh.patch_names) == {"outer", "hole1"}
    names = np.array(mesh.patch_names)[mesh.boundary_patches]
    loops = mesh.node_curve[mesh.boundary_edges[:, 0], 0]
    assert np.all(names == np.where(loops == 0, "outer", "hole1"))

    data = {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [1, 0]], "name": "floor"},
                {"type": "line", "points": [[1, 0], [1, 1]]},
                {"type": "line", "points": [[1, 1], [0, 1]], "name": "lid"},
                {"type": "line", "points": [[0, 1], [0, 0]]},
            ]
        }
    }
    (domain,) = domains_from_dict(data)
    layout = manual_layout(domain, [(0, 0), (1, 0), (1, 1), (0, 1)], [[0, 1, 2, 3]])
    mesh = transfinite_mesh(layout, assign_intervals(layout, 0.25))
    assert set(mesh.patch_names) == {"floor", "outer", "lid"}
    names = np.array(mesh.patch_names)[mesh.boundary_patches]
    mid_y = mesh.points[mesh.boundary_edges].mean(axis=1)[:, 1]
    assert np.all(names[mid_y == 0] == "floor") and np.all(names[mid_y == 1] == "lid")


def test_boundary_edges_have_the_domain_on_their_left(hand):
    _, mesh = tfi(hand, 0.2)
    p = mesh.points[mesh.boundary_edges]
    # Twice the signed area enclosed, loop by loop, from the boundary edges alone.
    loops = mesh.node_curve[mesh.boundary_edges[:, 0], 0]
    cross = p[:, 0, 0] * p[:, 1, 1] - p[:, 1, 0] * p[:, 0, 1]
    for loop in range(len(hand.domain.loops)):
        area = cross[loops == loop].sum() / 2
        assert (area > 0) == (loop == 0)


def test_coons_patch_of_a_parallelogram_is_its_bilinear_map():
    s = np.linspace(0.0, 1.0, 6)
    t = np.linspace(0.0, 1.0, 4)
    a, b, c = np.array([0.0, 0.0]), np.array([2.0, 0.5]), np.array([0.3, 1.0])

    def at(u, v):
        return a + np.multiply.outer(u, b) + np.multiply.outer(v, c)

    grid = coons_patch(at(s, 0 * s), at(0 * t + 1, t), at(s, 0 * s + 1), at(0 * t, t))
    uu, vv = np.meshgrid(s, t)
    assert np.allclose(grid, a + uu[..., None] * b + vv[..., None] * c)


def test_coons_patch_reproduces_curved_unevenly_spaced_sides():
    u = np.array([0.0, 0.1, 0.3, 0.6, 1.0])  # a side split by a T-junction is uneven
    bottom = np.c_[u, 0.1 * np.sin(3 * u)]
    top = np.c_[np.linspace(0, 1, 5), 1 + 0.2 * np.sin(np.linspace(0, 3, 5))]
    left = np.c_[-0.1 * np.sin(np.linspace(0, math.pi, 4)), np.linspace(0, top[0, 1], 4)]
    right = np.c_[np.ones(4), np.linspace(bottom[-1, 1], top[-1, 1], 4)]
    grid = coons_patch(bottom, right, top, left)
    assert grid.shape == (4, 5, 2)
    assert np.allclose(grid[0], bottom) and np.allclose(grid[-1], top)
    assert np.allclose(grid[:, 0], left) and np.allclose(grid[:, -1], right)


def test_wrong_intervals_are_internal_errors():
    layout = square_1_layout().layout
    with pytest.raises(InternalError, match="4 edges"):
        transfinite_mesh(layout, [3, 3, 3])
    with pytest.raises(InternalError, match="block 0: opposite sides have 3 and 4"):
        transfinite_mesh(layout, [3, 3, 4, 3])
    with pytest.raises(InternalError, match="at least 1"):
        transfinite_mesh(layout, [0, 3, 0, 3])


def test_pipeline_returns_mesh_intervals_and_timings(hand):
    result = mesh_layout(hand.layout, 0.2)
    assert result.intervals.tolist() == assign_intervals(hand.layout, 0.2).tolist()
    t = result.timings
    assert min(t.intervals, t.transfinite, t.smoothing, t.validation) >= 0
    assert t.total == pytest.approx(t.intervals + t.transfinite + t.smoothing + t.validation)
    validate_mesh(result.mesh, hand.domain, layout_singularities(hand.layout, result.mesh))
