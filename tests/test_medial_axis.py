"""The medial axis (paper §5): its graph, its circles, its feet, on the canonical shapes."""

import math

import numpy as np
import pytest
import shapely

from canonical import (
    ANNULUS,
    CANONICAL,
    DISC,
    L_SHAPE,
    PENTAGON,
    PLATE_WITH_HOLE,
    RECTANGLE_4_1,
    SQUARE,
    TRIANGLE,
)
from paper_shapes import NACA0012_IN_BOX, PAPER_SHAPES
from quadblock.medial.axis import _inside, medial_axis, sample_boundary
from quadblock.readers.json_format import domains_from_dict

ALL_SHAPES = CANONICAL + PAPER_SHAPES


@pytest.fixture(scope="module", params=ALL_SHAPES, ids=lambda s: s.name)
def shape_axis(request):
    shape = request.param
    domain = shape.domain()
    return shape, domain, medial_axis(domain)


def _edge_samples(axis, per_edge=21):
    edges = np.repeat(np.arange(axis.edge_count), per_edge)
    s = np.concatenate([np.linspace(0, L, per_edge) for L in axis.edge_length])
    return axis.edge_points(edges, s)


def test_axis_stays_inside_the_domain(shape_axis):
    _, domain, axis = shape_axis
    region = domain.polygon().buffer(10 * domain.tolerance.merge)
    pts = np.concatenate([axis.points, axis.vertex_points])
    assert shapely.contains_xy(region, pts[:, 0], pts[:, 1]).all()


def test_points_of_the_axis_are_centres_of_maximal_circles(shape_axis):
    """Both feet are at the radius, and nothing of the boundary is nearer."""
    _, domain, axis = shape_axis
    if axis.is_point:
        pytest.skip("a point axis has no edge")
    d = _edge_samples(axis)
    tol = 2 * domain.tolerance.sample
    left = np.hypot(*(d["feet"][:, 0] - d["points"]).T)
    right = np.hypot(*(d["feet"][:, 1] - d["points"]).T)
    assert np.abs(left - right).max() <= tol
    boundary = domain.polygon().boundary
    nearest = np.asarray(boundary.distance(shapely.points(d["points"])))
    assert np.abs(nearest - d["radius"]).max() <= tol
    assert np.all((d["medial_angle"] >= 0) & (d["medial_angle"] <= math.pi + 1e-12))


def test_feet_map_back_to_their_curves(shape_axis):
    _, domain, axis = shape_axis
    if axis.is_point:
        pytest.skip("a point axis has no edge")
    d = _edge_samples(axis, per_edge=5)
    tol = domain.tolerance.merge
    for side in (0, 1):
        loops, curves, t, feet = axis.boundary.curve_location(d["sites"][:, side], d["points"])
        assert feet == pytest.approx(d["feet"][:, side], abs=tol)
        for loop, c, tt, foot, p in zip(loops, curves, t, feet, d["points"], strict=True):
            curve = domain.loops[loop].curves[c]
            assert curve.point(float(tt)) == pytest.approx(foot, abs=tol)
            # The true nearest point: the radius is normal to the curve (or ends at a corner).
            radius = foot - p
            tangent = curve.tangent(float(tt))
            normal_error = abs(float(np.dot(radius, tangent))) / max(np.hypot(*radius), 1e-300)
            assert normal_error < 1e-6 or tt in (0.0, 1.0) or np.hypot(*radius) < tol


def test_every_convex_corner_ends_a_medial_edge(shape_axis):
    _, domain, axis = shape_axis
    convex = {i for i, c in enumerate(domain.corners) if not c.is_concave}
    ends = {int(c) for c in axis.vertex_corner if c >= 0}
    assert ends == convex
    for v in np.flatnonzero(axis.vertex_corner >= 0):
        assert axis.vertex_degree[v] == 1
        assert axis.vertex_radius[v] < domain.tolerance.merge


def test_one_cycle_per_hole(shape_axis):
    _, domain, axis = shape_axis
    if axis.is_point:
        assert not domain.holes
        return
    vertexless = int(np.sum(axis.edge_vertices[:, 0] < 0))
    cycles = axis.edge_count - axis.vertex_count + 1 if axis.vertex_count else vertexless
    assert cycles == len(domain.holes)


def test_vertex_ends_are_listed_counter_clockwise(shape_axis):
    _, _, axis = shape_axis
    for v in range(axis.vertex_count):
        ends = axis.vertex_ends(v)
        if len(ends) < 3:
            continue
        centre = axis.vertex_points[v]
        angles = []
        for e, side in ends:
            line = axis.polyline(e)
            far = line[min(3, len(line) - 1)] if side == 0 else line[max(-4, -len(line))]
            angles.append(math.atan2(*(far - centre)[::-1]))
        turns = np.mod(np.diff([*angles, angles[0]]), 2 * math.pi)
        assert turns.sum() == pytest.approx(2 * math.pi)


def test_square_axis_is_a_cross_of_diagonals():
    axis = medial_axis(SQUARE.domain())
    branch = np.flatnonzero(axis.vertex_degree == 4)
    assert branch.size == 1 and axis.vertex_count == 5
    assert axis.vertex_points[branch[0]] == pytest.approx([0.5, 0.5])
    assert axis.vertex_radius[branch[0]] == pytest.approx(0.5)
    assert axis.length == pytest.approx(2 * math.sqrt(2))


def test_rectangle_axis_has_two_branch_points_joined_by_the_mid_line():
    axis = medial_axis(RECTANGLE_4_1.domain())
    branch = np.flatnonzero(axis.vertex_degree == 3)
    assert sorted(map(tuple, np.round(axis.vertex_points[branch], 9))) == [(0.5, 0.5), (3.5, 0.5)]
    assert axis.length == pytest.approx(3 + 2 * math.sqrt(2))


@pytest.mark.parametrize("shape, degree", [(TRIANGLE, 3), (PENTAGON, 5)], ids=["3", "5"])
def test_regular_polygon_axis_meets_at_the_centre(shape, degree):
    axis = medial_axis(shape.domain())
    branch = np.flatnonzero(axis.vertex_degree == degree)
    assert branch.size == 1
    assert axis.vertex_points[branch[0]] == pytest.approx([0, 0], abs=1e-8)
    assert len(axis.vertex_point(int(branch[0])).radii) == degree


def test_annulus_axis_is_one_closed_edge_without_vertex():
    domain = ANNULUS.domain()
    axis = medial_axis(domain)
    assert axis.vertex_count == 0 and axis.edge_count == 1
    assert tuple(axis.edge_vertices[0]) == (-1, -1)
    assert axis.length == pytest.approx(2 * math.pi * 1.5, rel=1e-3)
    d = _edge_samples(axis)
    assert d["radius"] == pytest.approx(0.5, abs=2 * domain.tolerance.sample)
    assert d["medial_angle"] == pytest.approx(math.pi, abs=1e-3)


def test_disc_axis_degenerates_to_its_centre_with_radii_all_round():
    domain = DISC.domain()
    axis = medial_axis(domain)
    assert axis.is_point and axis.vertex_count == 1
    centre = axis.vertex_point(0)
    assert centre.point == pytest.approx([0, 0], abs=1e-6)
    assert centre.radius == pytest.approx(1.0, abs=2 * domain.tolerance.sample)
    angles = np.sort(np.arctan2(centre.radii[:, 1], centre.radii[:, 0]))
    gaps = np.diff([*angles, angles[0] + 2 * math.pi])
    assert len(angles) >= 24 and gaps.max() < math.radians(25)


def test_l_shape_axis_follows_the_parabolas_of_the_concave_corner():
    """Equidistant from the corner (1, 1) and the side y = 0: y = ((x - 1)^2 + 1) / 2."""
    domain = L_SHAPE.domain()
    axis = medial_axis(domain)
    branch = np.flatnonzero(axis.vertex_degree == 3)
    assert len(branch) == 3
    p = 2 - math.sqrt(2)
    assert any(np.allclose(axis.vertex_points[v], [p, p], atol=1e-8) for v in branch)
    on_arm = (
        (axis.points[:, 0] > p + 1e-6)
        & (axis.points[:, 0] < 1 - 1e-6)
        & (axis.points[:, 1] < axis.points[:, 0])
    )
    x, y = axis.points[on_arm].T
    assert on_arm.sum() >= 3
    assert y == pytest.approx(((x - 1) ** 2 + 1) / 2, abs=domain.tolerance.sample)


def test_plate_with_hole_axis_is_a_loop_with_four_branches():
    axis = medial_axis(PLATE_WITH_HOLE.domain())
    assert sorted(axis.vertex_degree.tolist()) == [1, 1, 1, 1, 3, 3, 3, 3]


def test_sampled_boundary_keeps_corners_and_curve_parameters():
    domain = NACA0012_IN_BOX.domain()
    b = sample_boundary(domain)
    assert sorted(int(c) for c in b.corner if c >= 0) == list(range(len(domain.corners)))
    for k in np.flatnonzero(b.corner >= 0):
        c = domain.corners[b.corner[k]]
        assert b.points[k] == pytest.approx(c.point)
    curve = domain.loops[1].curves[0]
    hole = slice(b.loop_offsets[1], b.loop_offsets[2])
    assert np.allclose(curve.point(b.t0[hole]), b.points[hole])
    assert b.loop_length[1] == pytest.approx(curve.length, rel=1e-4)


def test_regression_reflex_vertices_are_judged_after_rounding_to_integers():
    """Broke at 100,000 segments: a nearly straight vertex that bulges out in floating point
    turned the other way once rounded for Boost, its cell was kept and the axis fell apart.

    Here the side of the hole runs from x = 5 + 0.6 u down to x = 5 - 0.4 u (u = one integer
    unit) and its middle vertex at 5 + 0.14 u is outside the chord in floating point but
    inside it after rounding (0.6 -> 1, -0.4 -> 0, 0.14 -> 0).
    """
    unit = 2.0**-26  # the scale factor of a domain 8 across is 2^26
    hole = [[3, 5], [5 + 0.6 * unit, 5], [5 + 0.14 * unit, 4], [5 - 0.4 * unit, 3], [3, 3]]
    (domain,) = domains_from_dict({"outer": [[0, 0], [8, 0], [8, 8], [0, 8]], "holes": [hole]})
    b = sample_boundary(domain)
    v = int(np.flatnonzero(np.all(np.isclose(b.points, [5, 4]), axis=1))[0])
    a, c = b.points[v] - b.points[b.prev[v]], b.points[b.next[v]] - b.points[v]
    assert a[0] * c[1] - a[1] * c[0] < 0  # reflex in floating point
    q = np.rint((b.points - b.points.min(axis=0)) * 2.0**26)
    both_points = np.array([b.size + v])
    assert not _inside(b, q, both_points, both_points, q[[v]] + [10.0, 0.0])[0]
    axis = medial_axis(domain)
    assert axis.edge_count - axis.vertex_count + 1 == 1
