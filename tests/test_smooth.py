"""Smoothing (paper §7): never a lower minimum scaled Jacobian, never an inverted quad, no
lower share above 0.95 on the paper's shapes, nodes kept on the curves."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadblock
from canonical import CANONICAL
from layouts import (
    HAND_LAYOUTS,
    disc_layout,
    disc_uneven_layout,
    rectangle_t_layout,
    square_off_centre_layout,
)
from paper_shapes import PAPER_SHAPES
from quadblock.errors import OptionError
from quadblock.geometry.curves import CircularArc
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.pipeline import layout_singularities, mesh_layout
from quadblock.meshing.smooth import (
    SMOOTHING_METHODS,
    boundary_targets,
    smoothed,
    uniform_spacing,
)
from quadblock.meshing.transfinite import transfinite_mesh
from quadblock.meshing.validate import validate_mesh
from quadblock.quality import GOOD_SCALED_JACOBIAN, quad_quality
from quadblock.readers.json_format import domains_from_dict

ROUNDING = 1e-12
CORPUS = Path(__file__).parent / "corpus"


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
    assert not quad_quality(after.points, after.quads).inverted.any()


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


def test_a_custom_spacing_places_the_boundary_nodes():
    """The hook for graded sizes: the spacing function decides the arc-length targets."""
    hand = rectangle_t_layout()
    mesh = tfi(hand, 0.1)
    calls = []

    def squeezed(loop, start, end, count):
        calls.append((loop, count))
        return start + (end - start) * np.linspace(0.0, 1.0, count + 1) ** 2

    (even,) = boundary_targets(mesh, hand.domain, uniform_spacing)
    (graded,) = boundary_targets(mesh, hand.domain, squeezed)
    assert calls and all(loop == 0 for loop, _ in calls)
    assert not np.array_equal(graded.nodes, even.nodes) or not np.allclose(
        graded.target, even.target
    )


def _smoothing_keeps_quality(domain, method, h):
    """TFI (the pipeline without smoothing) against its smoothed copy."""
    raw = quadblock.mesh(domain, method=method, size=h, smooth="none").mesh
    after = smoothed(raw, domain)
    validate_mesh(after, domain)
    before, now = quad_quality(raw.points, raw.quads), quad_quality(after.points, after.quads)
    assert now.scaled_jacobian.min() >= before.scaled_jacobian.min() - ROUNDING
    assert not now.inverted.any()
    return before, now


def _share(report) -> float:
    return float(np.mean(report.scaled_jacobian > GOOD_SCALED_JACOBIAN))


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
@pytest.mark.parametrize("method", ["ma", "offset"])
def test_smoothing_never_lowers_the_minimum_on_the_canonical_shapes(shape, method):
    (domain,) = domains_from_dict(shape.data)
    _smoothing_keeps_quality(domain, method, domain.tolerance.diagonal / 20)


@pytest.mark.parametrize("shape", PAPER_SHAPES, ids=lambda s: s.name)
@pytest.mark.parametrize("method", ["ma", "offset"])
def test_smoothing_raises_the_share_above_095_on_the_paper_shapes(shape, method):
    (domain,) = domains_from_dict(shape.data)
    before, now = _smoothing_keeps_quality(domain, method, domain.tolerance.diagonal / 40)
    assert _share(now) >= _share(before)


def _corpus_regions() -> list:
    manifest = json.loads((CORPUS / "manifest.json").read_text())
    return [
        pytest.param(name, region, id=f"{name}#{region}")
        for name in sorted(manifest)
        for region in range(1, len(manifest[name]["loops"]) + 1)
    ]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "region"), _corpus_regions())
def test_smoothing_never_lowers_the_minimum_on_the_corpus(name, region):
    domain = quadblock.read(CORPUS / name)[region - 1]
    # The offset method meshes every region of the corpus; the smoothing is the same for both.
    _smoothing_keeps_quality(domain, "offset", domain.tolerance.diagonal / 30)


def test_moves_that_would_fold_or_lower_quads_are_taken_back(hand):
    """The guarantee does not rest on the optimiser: scrambled interior nodes, put back in
    halves where they lower a quad too far, give a mesh no worse than TFI."""
    from quadblock.meshing.smooth import _no_worse

    rng = np.random.default_rng(5)
    mesh = tfi(hand, 0.1)
    edge = np.linalg.norm(mesh.points[mesh.quads[:, 1]] - mesh.points[mesh.quads[:, 0]], axis=1)
    free = mesh.node_curve[:, 0] < 0
    points = mesh.points.copy()
    points[free] += rng.normal(0.0, 0.6 * edge.mean(), (int(free.sum()), 2))
    scrambled = mesh.with_points(points)
    before_sj = scaled_jacobian(mesh.points, mesh.quads)
    assert scaled_jacobian(points, mesh.quads).min() < 0
    after, after_sj = _no_worse(mesh, scrambled, before_sj)
    assert np.allclose(after_sj, scaled_jacobian(after.points, after.quads))
    assert after_sj.min() >= before_sj.min() - ROUNDING
    assert not quad_quality(after.points, after.quads).inverted.any()
    validate_mesh(after, hand.domain, layout_singularities(hand.layout, after))
