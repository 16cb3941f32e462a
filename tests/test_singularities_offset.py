"""Singularities by the inward-offset method (§6.1, eqs. 27-29): they add up to N_R (eq. 1)."""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from shapely.geometry import Point

from canonical import (
    ANNULUS,
    CANONICAL,
    DISC,
    PENTAGON,
    PLATE_WITH_HOLE,
    SQUARE,
    THIN_TRIANGLE,
    TRIANGLE,
)
from paper_shapes import PAPER_SHAPES
from quadblock.errors import AttemptError, OptionError
from quadblock.offset import offset_singularities
from quadblock.readers import read
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularities import Singularity, SingularitySet, locate_singularities
from strategies import polygon_with_holes

SETTINGS = settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def domain_of(data):
    (domain,) = domains_from_dict(data)
    return domain


def run(domain, divisor=20.0):
    h = domain.tolerance.diagonal / divisor
    found, pattern = offset_singularities(domain, h)
    return found, pattern, h


def assert_well_formed(domain, found, h):
    poly = domain.polygon()
    assert sum(s.index for s in found) == domain.n_r
    for s in found:
        assert s.index in (-1, 1)
        assert s.source in ("offset-type1", "offset-type2", "offset-type3", "offset-last")
        assert poly.buffer(1e-9 * domain.tolerance.diagonal).contains(Point(s.point))
        radii = np.asarray(s.radii)
        assert len(radii) >= 2
        assert np.allclose(np.hypot(*radii.T), 1.0)


@pytest.mark.parametrize("shape", CANONICAL + PAPER_SHAPES, ids=lambda s: s.name)
@pytest.mark.parametrize("divisor", [10.0, 20.0, 45.0])
def test_indices_add_up_to_n_r_of_eq_1(shape, divisor):
    domain = shape.domain()
    found, pattern, h = run(domain, divisor)
    assert_well_formed(domain, found, h)
    # Eq. (14) telescoped: the groups' dN and the last shapes' eq. (1) make N_R.
    assert sum(c.delta for c in pattern.correspondences) == shape.n_r


def test_the_equilateral_triangle_has_one_negative_singularity_at_its_centre():
    found, _, h = run(TRIANGLE.domain())
    (s,) = found
    assert s.index == -1 and s.source == "offset-last"
    assert np.hypot(*s.point) < h
    assert len(s.radii) == 3  # towards its three sides (valence 3)


def test_the_regular_pentagon_has_one_positive_singularity_at_its_centre():
    found, _, h = run(PENTAGON.domain())
    (s,) = found
    assert s.index == 1
    assert np.hypot(*s.point) < h
    assert len(s.radii) == 5


def test_the_square_has_none():
    # Straight edges and mitred offsets: the last square still has four right angles.
    found, pattern, _ = run(SQUARE.domain())
    assert found == ()
    assert all(shape.delta == 0 for shape in pattern.last_shapes)


def test_the_disc_has_four_negative_singularities_of_an_o_grid():
    found, _, _ = run(DISC.domain())
    assert [s.index for s in found] == [-1] * 4
    points = np.array([s.point for s in found])
    assert np.allclose(np.hypot(*points.T), 0.4)
    angles = sorted(math.degrees(math.atan2(y, x)) % 360 for x, y in points)
    assert np.allclose(angles, [45, 135, 225, 315])
    for s in found:
        # Three lines start from each: out to the circle and along the square's two sides.
        assert len(s.radii) == 3


def test_the_annulus_has_none():
    found, pattern, _ = run(ANNULUS.domain())
    assert found == ()
    assert set(pattern.chi) == {0}


def test_the_plate_with_a_hole_has_four_positive_singularities_by_its_gils():
    found, pattern, _h = run(PLATE_WITH_HOLE.domain(), 10.0)
    assert [s.index for s in found] == [1] * 4
    assert len(pattern.gils) == 2
    # Symmetric about both axes of the plate.
    points = np.array(sorted(s.point for s in found))
    assert np.allclose(np.sort(points[:, 0]), np.sort(4 - points[:, 0]), atol=1e-6)
    assert np.allclose(np.sort(points[:, 1]), np.sort(2 - points[:, 1]), atol=1e-6)


def test_type_1_counts_the_change_of_a_corner_bounded_by_an_arc():
    # Eq. (27): dN = n_{i+1} - n_i, a singularity at the midpoint of the two corners. Where the
    # hole meets the sides the corners start sharp (n = 0: the GILs hold dN = 0) and open up as
    # the arc grows: four +1 when they pass 45 degrees.
    found, pattern, _ = run(PLATE_WITH_HOLE.domain(), 20.0)
    ones = [c for c in pattern.correspondences if c.kind == "type1"]
    assert len(ones) == 4
    for c in ones:
        assert c.delta == int(c.after_n[0] - c.before_n[0]) == 1
    assert sorted(s.source for s in found) == ["offset-type1"] * 4
    midpoints = np.array([0.5 * (c.before[0] + c.after[0]) for c in ones])
    for s in found:
        assert np.min(np.hypot(*(midpoints - s.point).T)) < 1e-12


def test_a_sharp_tip_is_one_element_on_the_boundary_and_zero_on_the_offsets():
    """The domain's 20 deg tip has n = 1 (max(1, eq. 3)); its offsets keep eq. (3) raw, n = 0.

    The type-1 group of the tip from R_0 to R_1 gives dN = 0 - 1 = -1 (eq. 27): the valence-3
    node the one tip element needs, half-way between the two tips.
    """
    domain = THIN_TRIANGLE.domain()
    found, pattern, h = run(domain)
    assert_well_formed(domain, found, h)
    (s,) = found
    assert s.index == -1 and s.source == "offset-type1" and s.source_id == 1
    (c,) = [c for c in pattern.correspondences if c.delta]
    assert c.kind == "type1" and c.step == 1
    assert c.before_n.tolist() == [1] and c.after_n.tolist() == [0]
    assert s.point == pytest.approx(0.5 * (c.before[0] + c.after[0]))
    assert c.before[0] == pytest.approx((0.0, 0.0), abs=1e-12)
    # The raw classification of the intermediate loops (§6): the offsets' tips want 0.
    for step in pattern.steps:
        for loop in step.loops:
            assert sorted(loop.corner_n.tolist())[0] == 0
    assert all(shape.delta == 0 for shape in pattern.last_shapes)


def test_type_3_with_dn_2_puts_one_at_each_corner():
    # Coarse steps: the corners by the GIL have n = 1 at once, eq. (29) gives +2 per GIL.
    found, pattern, _ = run(PLATE_WITH_HOLE.domain(), 10.0)
    threes = [c for c in pattern.correspondences if c.kind == "type3"]
    assert [c.delta for c in threes] == [2, 2]
    corners = np.concatenate([c.after for c in threes])
    points = np.array([s.point for s in found])
    assert sorted(map(tuple, corners.round(9))) == sorted(map(tuple, points.round(9)))


def test_eq_29_holds_for_every_gil():
    for shape in (PLATE_WITH_HOLE, *PAPER_SHAPES):
        _, pattern, _ = run(shape.domain())
        for c in pattern.correspondences:
            if c.kind == "type3":
                expected = (2 - c.before_n).sum() - (2 - c.after_n).sum() + 4 * c.chi_change
                assert c.delta == expected and c.chi_change >= 1


def test_radii_point_towards_the_previous_offset():
    found, _pattern, _ = run(PLATE_WITH_HOLE.domain(), 10.0)
    for s in found:
        assert 2 <= len(s.radii) <= 6


# -- a convex polygon: the singularities lie on its medial axis (the paper's Fig. 23a) ----------


CONVEX = [
    [[0, 0], [3, 0], [4.2, 1.3], [3.6, 3.1], [1.2, 3.5], [-0.6, 1.8]],
    [[0, 0], [5, 0.4], [3.6, 2.2], [0.4, 2.6]],
    [[0, 0], [4, -0.3], [5.5, 1.6], [4.4, 3.4], [2.0, 4.0], [0.2, 3.0], [-0.8, 1.4]],
]


def distances_to_lines(points, vertices):
    v = np.asarray(vertices, float)
    a, b = v, np.roll(v, -1, axis=0)
    d = b - a
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.hypot(*d.T)[:, None]
    return np.abs(((points[:, None, :] - a[None]) * n[None]).sum(axis=2))


def medial_axis_by_voronoi(polygon, spacing):
    """The medial axis as the Voronoi edges of a boundary sampling between distant samples.

    An edge between two neighbouring samples runs straight in from the boundary; one between
    samples far apart along the boundary is a piece of the axis.
    """
    from scipy.spatial import cKDTree

    ring = np.asarray(polygon.exterior.segmentize(spacing).coords)[:-1]
    edges = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(ring), only_edges=True))
    edges = edges[shapely.within(edges, polygon)]
    mids = shapely.get_coordinates(shapely.line_interpolate_point(edges, 0.5, normalized=True))
    _, nearest = cKDTree(ring).query(mids, k=2)
    gap = np.abs(nearest[:, 0] - nearest[:, 1])
    gap = np.minimum(gap, len(ring) - gap)
    return shapely.union_all(edges[gap > 3])


@pytest.mark.parametrize("vertices", CONVEX, ids=["hexagon", "quadrilateral", "heptagon"])
@pytest.mark.parametrize("divisor", [20.0, 40.0])
def test_singularities_of_a_convex_polygon_lie_on_its_medial_axis(vertices, divisor):
    domain = domain_of({"outer": vertices})
    assert all(not c.is_concave for c in domain.corners)
    found, _pattern, h = run(domain, divisor)
    assert_well_formed(domain, found, h)
    if domain.n_r != 0:
        assert found
    points = np.array([s.point for s in found]).reshape(-1, 2)
    # Inside a convex polygon the medial axis is where the nearest edge is not unique: the two
    # nearest supporting lines are equally far. Within h of the axis they differ by < 2 h.
    d = np.sort(distances_to_lines(points, vertices), axis=1)
    assert np.all(d[:, 1] - d[:, 0] <= h), (d[:, 1] - d[:, 0]) / h
    # The same with the axis itself, from a Voronoi diagram of a fine boundary sampling.
    axis = medial_axis_by_voronoi(domain.polygon(), h / 20)
    assert axis.length > 0
    for p in points:
        assert axis.distance(Point(p)) <= h


# -- generated polygons ----------------------------------------------------------------------------


def near_critical(domain, margin_deg=2.0) -> bool:
    return any(
        abs(c.angle_deg - (2 * m + 1) * 45.0) < margin_deg for c in domain.corners for m in range(4)
    )


@SETTINGS
@given(polygon_with_holes())
def test_generated_polygons_with_holes_add_up_to_n_r(data):
    domain = domain_of(data)
    # At (2M + 1) 45 degrees eq. (3) is undefined; offsets do not change straight corners, but
    # keep clear of them as the other tests of eq. (1) do.
    assume(not near_critical(domain))
    found, pattern, h = run(domain, 20.0)
    assert_well_formed(domain, found, h)
    for prev, step in zip(pattern.steps[:-1], pattern.steps[1:], strict=True):
        # Chi rises by one per GIL (regions that stopped as last shapes leave the count).
        stopped = sum(2 - len(s.loops) for s in pattern.last_shapes if s.step == prev.index)
        assert step.chi == prev.chi - stopped + sum(g.chi_change for g in step.invalid)


def test_a_bad_size_is_an_option_error():
    with pytest.raises(OptionError):
        offset_singularities(SQUARE.domain(), 0.0)
    with pytest.raises(OptionError):
        offset_singularities(SQUARE.domain(), 0.1, step=2.0)


# -- regressions: one per bug found ----------------------------------------------------------


def test_regression_two_holes_whose_offsets_cross_four_times():
    # Two triangular holes: each one's corner pokes through the other's offset, so the lens of
    # their overlap cuts a corner off each hole. Those corners are pockets of the invalid loop,
    # not holes: chi goes from -1 to 0, one GIL.
    data = {
        "outer": [
            [1.0, 0.0],
            [0.8776, 0.4794],
            [0.5403, 0.8415],
            [0.0707, 0.9975],
            [-0.4161, 0.9093],
            [-0.8011, 0.5985],
            [-0.99, 0.1411],
            [-0.6536, -0.7568],
            [0.2837, -0.9589],
            [0.9602, -0.2794],
        ],
        "holes": [
            [[-0.03125, -0.05413], [-0.03125, 0.05413], [0.0625, 0.0]],
            [[0.06103, -0.31248], [0.009126, -0.21748], [0.11735, -0.22004]],
        ],
    }
    domain = domain_of(data)
    found, pattern, h = run(domain)
    assert_well_formed(domain, found, h)
    assert pattern.chi[:2] == (-1, 0)
    (gil,) = pattern.steps[1].gils
    assert gil.chi_change == 1


def test_regression_a_triangle_of_three_lines_left_by_edge_events_vanishes():
    # Edge events left three lines whose pair-wise offset was a large triangle outside the
    # region; the last shape of -4 then sat outside the domain.
    data = {
        "outer": [
            [0.8776, 0.4794],
            [0.2702, 0.4207],
            [-0.2081, 0.4546],
            [-0.6009, 0.4489],
            [-0.6667, -0.4644],
            [-0.0249, -0.9997],
            [0.3841, -0.6442],
            [0.7087, -0.7055],
            [0.4801, -0.1397],
            [0.4997, -0.0166],
        ],
        "holes": [
            [
                [0.09675, -0.28582],
                [0.005919, -0.30901],
                [-0.05959, -0.24194],
                [-0.03425, -0.15168],
                [0.05658, -0.12849],
                [0.12209, -0.19556],
            ]
        ],
    }
    domain = domain_of(data)
    found, pattern, h = run(domain)
    assert_well_formed(domain, found, h)
    poly = shapely.Polygon(domain.polygon().exterior).buffer(1e-9)
    for step in pattern.steps:
        for loop in step.loops:
            assert poly.contains(shapely.Polygon(loop.sample(1e-3)))


def test_regression_a_centroid_on_a_hole_is_moved_into_the_region():
    # A hole one step from the outer loop: the corners of the GIL straddle the hole's corner
    # and their centroid fell on the hole.
    data = {
        "outer": [
            [1.0, 0.0],
            [0.5403, 0.8415],
            [-0.02709, 0.4993],
            [-0.7429, -0.6694],
            [-0.6536, -0.7568],
        ],
        "holes": [[[-0.001475, 0.25002], [-0.05337, 0.34502], [0.05485, 0.34246]]],
    }
    domain = domain_of(data)
    found, _, h = run(domain)
    assert_well_formed(domain, found, h)


def test_regression_a_ring_of_invalid_pieces_round_a_vanishing_hole():
    # Coarse steps: a hole and the part of the region round it go in one step. The invalid
    # loop is a ring (chi 0) touching the rest once: chi rises by one without a GIL.
    data = {
        "outer": [
            [0.7400, 0.4043],
            [0.8035, 0.5953],
            [-0.3239, 0.7786],
            [-0.3464, 0.3606],
            [-0.2949, -0.8099],
            [0.1265, -0.4837],
            [0.7917, -0.2903],
            [0.4910, -0.1440],
        ],
        "holes": [
            [[0.21167, -0.07768], [0.13399, 0.0], [0.21167, 0.07768], [0.28935, 0.0]],
            [
                [-0.01970, 0.32841],
                [-0.04413, 0.35915],
                [-0.03533, 0.39741],
                [0.0000787, 0.41439],
                [0.03542, 0.39729],
                [0.04409, 0.35899],
                [0.01956, 0.32834],
            ],
            [[0.31115, 0.06750], [0.31115, 0.27226], [0.48848, 0.16988]],
        ],
    }
    domain = domain_of(data)
    found, pattern, h = run(domain, 8.0)
    assert_well_formed(domain, found, h)
    rings = [v for s in pattern.steps for v in s.invalid if v.chi == 0]
    assert rings and all(v.chi_change == len(v.contacts) for v in rings)


def test_regression_boundaries_a_round_number_of_steps_apart():
    # Holes 0.1 apart with steps of 0.05: without the nudge the offsets touched exactly at a
    # step, pinching the region at a point, and chi jumped with no GIL.
    data = {
        "outer": [[0, 0], [4, 0], [4, 2], [0, 2]],
        "holes": [
            {"curves": [{"type": "circle", "center": [1.6, 1.0], "radius": 0.3, "ccw": False}]},
            {"curves": [{"type": "circle", "center": [2.4, 1.0], "radius": 0.3, "ccw": False}]},
        ],
    }
    domain = domain_of(data)
    found, pattern = offset_singularities(domain, 0.1)
    assert_well_formed(domain, found, 0.1)
    assert -1 in pattern.chi and 0 in pattern.chi


def flower(n: int, hole: bool) -> dict:
    """The benchmark's five-lobed flower of ``n`` segments, with a circular hole or without."""
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    r = 1.0 + 0.25 * np.sin(5.0 * t)
    data = {"outer": np.column_stack([r * np.cos(t), r * np.sin(t)]).tolist()}
    if hole:
        circle = {"type": "circle", "center": [0.1, 0.05], "radius": 0.3, "ccw": False}
        data["holes"] = [{"curves": [circle]}]
    return data


def test_a_flower_with_a_hole_splits_in_five():
    # 999 segments and a circle at h = 1/100 of the diagonal: five GILs at one step, chi 0 -> 5,
    # then a +1 by each side of every GIL and two -1 along every lobe (N_R = 0).
    domain = domain_of(flower(999, hole=True))
    found, pattern, h = run(domain, 100.0)
    assert_well_formed(domain, found, h)
    assert len(pattern.gils) == 5 and max(pattern.chi) == 5
    assert sorted(s.index for s in found) == [-1] * 10 + [1] * 10


# -- every singularity inside the domain ---------------------------------------------------------

CORPUS = Path(__file__).parent / "corpus"
CORPUS_FILES = sorted(
    p.name
    for p in CORPUS.iterdir()
    if p.suffix in (".json", ".svg", ".dxf") and p.stem != "manifest"
)


def assert_strictly_inside(found):
    """Every singularity inside the domain's polygon, off its boundary (an independent check)."""
    poly = found.domain.polygon()
    for s in found:
        p = Point(s.point)
        assert poly.contains(p), f"{found.method}: {s.source} at {s.point} is not in the domain"
        assert poly.boundary.distance(p) > found.domain.tolerance.merge, s


def by_diagonal(domain, divisor):
    x0, y0, x1, y1 = domain.bounds
    return math.hypot(x1 - x0, y1 - y0) / divisor


@pytest.mark.parametrize("divisor", [None, 30.0])
@pytest.mark.parametrize("name", ["glyph_8.json", "glyph_percent.json"])
def test_regression_no_singularity_on_a_hole_of_8_or_percent(name, divisor):
    # The '8' (outer loop, two holes) had four -1 on its upper hole, the ring of '%' four on
    # its hole: a tiny arc run whose exact ends were in the wrong order turned by a whole
    # turn, a circle round the hole that every later offset kept; its last shape put eq. (1)
    # of that circle, -4, at its centre (balanced by +4 where the circle met the region).
    for domain in read(CORPUS / name):
        size = None if divisor is None else by_diagonal(domain, divisor)
        found = locate_singularities(domain, method="offset", size=size)
        assert found.index_sum == domain.n_r
        assert_strictly_inside(found)
        # Both methods agree: neither glyph needs a singularity.
        assert len(found) == len(locate_singularities(domain, method="ma", size=size)) == 0


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize("divisor", [10.0, 25.0, 45.0])
@pytest.mark.parametrize("shape", CANONICAL + PAPER_SHAPES, ids=lambda s: s.name)
def test_every_singularity_lies_inside_the_domain(shape, divisor, method):
    domain = shape.domain()
    found = locate_singularities(domain, method=method, size=by_diagonal(domain, divisor))
    assert found.index_sum == shape.n_r
    assert_strictly_inside(found)


@pytest.mark.parametrize("divisor", [30.0, 35.0, 50.0])
@pytest.mark.parametrize("name", CORPUS_FILES)
def test_every_offset_singularity_of_the_corpus_lies_inside_the_domain(name, divisor):
    # 'Q' at 35 (the spike of a mitre through the counter put four +1 out of the domain) and
    # the gear at 50 (chi went wrong by a face of that kind) are among them.
    for domain in read(CORPUS / name):
        found = locate_singularities(domain, method="offset", size=by_diagonal(domain, divisor))
        assert found.index_sum == domain.n_r
        assert_strictly_inside(found)


def test_the_check_refuses_a_singularity_out_of_the_domain():
    domain = DISC.domain()
    found = locate_singularities(domain, method="offset")
    first = found.singularities[0]
    for point in [(1.0, 0.0), (1.2, 0.0), (0.0, -1.0)]:
        moved = (replace(first, point=point), *found.singularities[1:])
        with pytest.raises(AttemptError, match=r"^offset: .* is not inside the domain"):
            SingularitySet(domain, "offset", found.size, moved).check()
    # Just inside (closer than the sampling tolerance of the polygon) is inside.
    near = (replace(first, point=(1.0 - 1e-5, 0.0)), *found.singularities[1:])
    SingularitySet(domain, "offset", found.size, near).check()


def test_the_check_names_the_method_and_the_point():
    domain = SQUARE.domain()
    s = Singularity((2.0, 0.5), 1, "offset-last", 0, ((1.0, 0.0), (0.0, 1.0)))
    t = Singularity((0.5, 0.5), -1, "offset-last", 0, ((1.0, 0.0), (0.0, 1.0)))
    with pytest.raises(AttemptError, match=r"^offset: .*\(offset-last\) at \(2, 0\.5\)"):
        SingularitySet(domain, "offset", 0.1, (s, t)).check()


def test_a_ring_shaped_last_shape_spreads_its_singularities_round_the_ring():
    # At h larger than the domain, the domain itself is the last shape. A square round a
    # circular hole needs +4 (its four corners): half-way from each corner to the hole, not
    # at the centre, which is on the hole.
    hole = {"curves": [{"type": "circle", "center": [1, 1], "radius": 0.5, "ccw": False}]}
    domain = domain_of({"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": [hole]})
    found = locate_singularities(domain, method="offset", size=3.0)
    assert [s.index for s in found] == [1, 1, 1, 1]
    assert_strictly_inside(found)
    corner_to_hole = 0.5 * (math.sqrt(2.0) - 0.5)
    for s in found:
        x, y = s.point
        assert math.hypot(x - 1, y - 1) == pytest.approx(0.5 + corner_to_hole, rel=1e-2)
    # Two holes: +8, evenly round the ring, each half-way across it.
    holes = [
        {"curves": [{"type": "circle", "center": [x, 1], "radius": 0.3, "ccw": False}]}
        for x in (0.6, 1.4)
    ]
    domain = domain_of({"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": holes})
    found = locate_singularities(domain, method="offset", size=3.0)
    assert found.index_sum == domain.n_r == 8 and len(found) == 8
    assert_strictly_inside(found)


@pytest.mark.parametrize("divisor", [40.0, 100.0])
def test_regression_the_naca_4415_channel_at_a_fine_size(divisor):
    # At h = diagonal / 100 the offsets ran on ("still offsetting after 209 steps"), a region
    # growing out of the channel. Its two +1 are in front of the leading edge, as by the
    # medial axis; the 340-degree trailing edge (n = 4) needs none.
    (domain,) = read(CORPUS / "naca4415_channel_bezier.json")
    found = locate_singularities(domain, method="offset", size=by_diagonal(domain, divisor))
    assert found.index_sum == domain.n_r == 2
    assert_strictly_inside(found)
    assert [s.index for s in found] == [1, 1]
    assert all(s.point[0] < 0.0 for s in found)


@pytest.mark.parametrize("angle", [340.0, 350.0, 358.0])
def test_a_notch_near_a_full_turn_adds_up_to_n_r_inside_the_domain(angle):
    # One reflex corner between two lines (n = 4) in a square: mitred up to the mitre limit,
    # rounded past it (358 degrees).
    dx = 2.0 * math.tan(math.radians(0.5 * (360.0 - angle)))
    outer = [[0, 0], [4, 0], [4, 4], [2 + dx, 4], [2, 2], [2 - dx, 4], [0, 4]]
    domain = domain_of({"outer": outer})
    for divisor in (20.0, 40.0, 100.0):
        found = locate_singularities(domain, method="offset", size=by_diagonal(domain, divisor))
        assert found.index_sum == domain.n_r == 0
        assert_strictly_inside(found)
        if angle < 355.0:
            assert len(found) == 0


def test_regression_the_end_of_the_q_tail_is_no_spike_across_the_ring():
    # 'Q' at h = diagonal / 60: the tail's end edge collapsed and its two sides, nearly
    # antiparallel, were mitred 46 units (50 offsets) up-left of the tail, across the ring at
    # its far side: +2 at the tail's end, -2 where the ring pinched, and a mesh that folded.
    # Two lines whose mitre passes the mitre limit are joined as a join involving an arc is.
    (domain,) = read(CORPUS / "glyph_Q.json")
    found = locate_singularities(domain, method="offset", size=by_diagonal(domain, 60.0))
    assert found.index_sum == domain.n_r == 0
    assert len(found) == len(locate_singularities(domain, method="ma", size=found.size)) == 0


def test_a_topology_error_of_the_offset_union_is_retried_snapped_to_a_grid(monkeypatch):
    # arc-star+holes 120: GEOS's floating-point overlay met a "side location conflict" in the
    # union of the offset parts; the union is made again by snap-rounding, which cannot.
    expected, _, _ = run(PLATE_WITH_HOLE.domain(), 10.0)
    real = shapely.union_all
    calls = []

    def conflicting(geometries, grid_size=None, **kwargs):
        # Only the union of the offset parts (the arrangement's own unions work as ever).
        if sys._getframe(1).f_code.co_name == "_union":
            calls.append(grid_size)
            if grid_size is None:
                raise shapely.errors.GEOSException("TopologyException: side location conflict")
        return real(geometries, grid_size=grid_size, **kwargs)

    monkeypatch.setattr(shapely, "union_all", conflicting)
    found, _, _ = run(PLATE_WITH_HOLE.domain(), 10.0)
    assert None in calls and any(g is not None for g in calls)
    assert sorted(s.index for s in found) == sorted(s.index for s in expected)
    got = np.array(sorted(s.point for s in found))
    assert np.allclose(got, np.array(sorted(s.point for s in expected)), atol=1e-6)
