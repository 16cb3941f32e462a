"""Adapted Laplacian smoothing (paper §7): better or equal quality, nodes kept on the curves."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from layouts import HAND_LAYOUTS, disc_layout, disc_uneven_layout, square_off_centre_layout
from quadblock.errors import OptionError
from quadblock.geometry.curves import CircularArc
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.pipeline import layout_singularities, mesh_layout
from quadblock.meshing.smooth import (
    SMOOTHING_METHODS,
    adjacency,
    boundary_targets,
    independent_classes,
    smoothed,
    worst_corner_jacobian,
)
from quadblock.meshing.transfinite import transfinite_mesh
from quadblock.meshing.validate import validate_mesh

ROUNDING = 1e-12


def scaled_jacobian(points, quads):
    """Per quad, the minimum over its corners of J / (|e1| |e2|) (an independent version)."""
    p = points[quads]
    e_next = np.roll(p, -1, axis=1) - p
    e_prev = np.roll(p, 1, axis=1) - p
    jac = e_next[..., 0] * e_prev[..., 1] - e_next[..., 1] * e_prev[..., 0]
    norm = np.linalg.norm(e_next, axis=2) * np.linalg.norm(e_prev, axis=2)
    return (jac / norm).min(axis=1)


def tfi(hand, h):
    return transfinite_mesh(hand.layout, assign_intervals(hand.layout, h))


@pytest.fixture(scope="module", params=HAND_LAYOUTS, ids=lambda f: f.__name__)
def hand(request):
    return request.param()


@pytest.mark.parametrize("h", [0.3, 0.1])
def test_smoothing_never_lowers_the_minimum_scaled_jacobian(hand, h):
    mesh = tfi(hand, h)
    after = smoothed(mesh, hand.domain, iterations=20)
    before_sj = scaled_jacobian(mesh.points, mesh.quads)
    after_sj = scaled_jacobian(after.points, after.quads)
    # "Never lower", up to the rounding of the two ways of computing it (a 120° angle at a
    # valence-3 node that stays 120° may come out one ulp apart).
    assert after_sj.min() >= before_sj.min() - ROUNDING
    assert after_sj.min() > 0


@pytest.mark.parametrize("h", [0.3, 0.1])
def test_smoothed_mesh_is_valid_with_the_same_topology(hand, h):
    mesh = tfi(hand, h)
    after = smoothed(mesh, hand.domain)
    assert np.array_equal(after.quads, mesh.quads)
    assert all(
        np.array_equal(a, b) for a, b in zip(after.block_nodes, mesh.block_nodes, strict=True)
    )
    assert np.array_equal(after.boundary_edges, mesh.boundary_edges)
    validate_mesh(after, hand.domain, layout_singularities(hand.layout, after))


def test_boundary_nodes_stay_on_their_curves(hand):
    mesh = tfi(hand, 0.1)
    after = smoothed(mesh, hand.domain, iterations=20)
    nodes = np.flatnonzero(after.node_curve[:, 0] >= 0)
    assert np.array_equal(nodes, np.flatnonzero(mesh.node_curve[:, 0] >= 0))
    scale = hand.domain.tolerance.diagonal
    for v in nodes:
        loop, c = after.node_curve[v]
        curve = hand.domain.loops[loop].curves[c]
        assert np.hypot(*(curve.point(after.node_param[v]) - after.points[v])) < 1e-12 * scale
        if isinstance(curve, CircularArc):
            r = np.hypot(*(after.points[v] - curve.center))
            assert abs(r - curve.radius) < 1e-9 * curve.radius


def test_corners_do_not_move(hand):
    mesh = tfi(hand, 0.1)
    after = smoothed(mesh, hand.domain)
    for corner in hand.domain.corners:
        v = int(np.argmin(np.linalg.norm(mesh.points - corner.point, axis=1)))
        assert np.array_equal(after.points[v], mesh.points[v])


def test_none_is_the_transfinite_mesh(hand):
    mesh = tfi(hand, 0.2)
    same = smoothed(mesh, hand.domain, method="none")
    assert same is not mesh
    assert np.array_equal(same.points, mesh.points)
    result = mesh_layout(hand.layout, 0.2, smooth="none")
    assert np.array_equal(result.mesh.points, mesh.points)


def test_o_grid_corners_improve():
    """The TFI O-grid has 45° corners at the inner square; smoothing opens them."""
    hand = disc_layout()
    mesh = tfi(hand, 0.1)
    after = smoothed(mesh, hand.domain)
    assert scaled_jacobian(mesh.points, mesh.quads).min() == pytest.approx(math.sqrt(0.5))
    assert scaled_jacobian(after.points, after.quads).min() > 0.8


def test_boundary_nodes_are_evened_out_along_the_curve():
    """§7: opposite arcs of 80° and 90° share a count; afterwards the spacing is even."""
    hand = disc_uneven_layout()
    mesh = tfi(hand, 0.1)
    (track,) = boundary_targets(mesh, hand.domain)
    assert np.abs(track.target - track.start).max() > 0.5 * 0.1
    after = smoothed(mesh, hand.domain, iterations=30)
    (track,) = boundary_targets(after, hand.domain)
    assert track.nodes.size == 0  # every node is at its even position
    cycle = after.boundary_edges
    steps = np.linalg.norm(after.points[cycle[:, 1]] - after.points[cycle[:, 0]], axis=1)
    assert steps.max() - steps.min() < 1e-9

    # The nodes keep their order around the circle and their number.
    def angles(m):
        order = [int(cycle[0, 0])]
        following = dict(cycle.tolist())
        while len(order) < len(cycle):
            order.append(following[order[-1]])
        a = np.unwrap(np.arctan2(m.points[order, 1], m.points[order, 0]))
        return a

    a = angles(after)
    assert np.all(np.diff(a) > 0) and a[-1] - a[0] < 2 * math.pi
    assert np.all(np.diff(angles(mesh)) > 0)


def test_a_grid_of_perfect_rectangles_is_left_alone():
    """Evening the boundary out would skew perfect quads: the smart rule keeps them."""
    hand = square_off_centre_layout()
    mesh = tfi(hand, 0.1)
    after = smoothed(mesh, hand.domain)
    assert np.array_equal(after.points, mesh.points)


def test_independent_classes_share_no_quad(hand):
    mesh = tfi(hand, 0.1)
    classes = independent_classes(mesh)
    colour = np.full(mesh.n_points, -1)
    for c, nodes in enumerate(classes):
        assert np.all(colour[nodes] == -1)
        colour[nodes] = c
    assert np.all(colour >= 0)
    per_quad = np.sort(colour[mesh.quads], axis=1)
    assert np.all(per_quad[:, 1:] != per_quad[:, :-1])


def test_adjacency_counts_each_edge_once_per_quad():
    hand = disc_layout()
    mesh = tfi(hand, 0.2)
    a = adjacency(mesh.quads, mesh.n_points)
    assert (a != a.T).nnz == 0
    valence = np.bincount(mesh.quads.ravel(), minlength=mesh.n_points)
    interior = mesh.node_curve[:, 0] < 0
    assert np.array_equal(np.asarray(a.sum(axis=1)).ravel()[interior], 2 * valence[interior])


def test_worst_corner_jacobian_matches_the_independent_one(hand):
    mesh = tfi(hand, 0.2)
    ours = worst_corner_jacobian(mesh.points[:, 0], mesh.points[:, 1], mesh.quads)
    assert np.allclose(ours, scaled_jacobian(mesh.points, mesh.quads), atol=1e-14)


def test_unknown_method_lists_the_choices():
    hand = disc_layout()
    mesh = tfi(hand, 0.3)
    with pytest.raises(OptionError, match="valid choices: none, laplace"):
        smoothed(mesh, hand.domain, method="winslow")
    with pytest.raises(OptionError, match="valid choices"):
        mesh_layout(hand.layout, 0.3, smooth="Laplace")
    with pytest.raises(OptionError, match="non-negative integer"):
        smoothed(mesh, hand.domain, iterations=-1)
    assert SMOOTHING_METHODS == ("none", "laplace")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(HAND_LAYOUTS), st.floats(0.06, 0.6))
def test_any_size_gives_a_valid_mesh_no_worse_than_tfi(make, h):
    hand = make()
    result = mesh_layout(hand.layout, h)  # validates
    raw = mesh_layout(hand.layout, h, smooth="none")
    after = scaled_jacobian(result.mesh.points, result.mesh.quads).min()
    assert after >= scaled_jacobian(raw.mesh.points, raw.mesh.quads).min() - ROUNDING
