"""The corner classification (eq. 3), chi and N_R (eq. 1) on the canonical domains."""

import math

import numpy as np
import pytest

from canonical import BEZIER_TANGENT, CANONICAL, DISC, L_SHAPE, THIN_TRIANGLE
from quadblock.geometry.domain import elements_at_angle, net_singularities
from quadblock.readers.json_format import domains_from_dict


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_worked_values_of_equations_md(shape):
    domain = shape.domain()
    assert domain.chi == shape.chi
    assert domain.n_r == shape.n_r
    assert len(domain.corners) == shape.corners


@pytest.mark.parametrize(
    ("degrees", "n"),
    [
        (10, 0),
        (44, 0),
        (46, 1),
        (90, 1),
        (134, 1),
        (136, 2),
        (180, 2),
        (224, 2),
        (226, 3),
        (270, 3),
        (314, 3),
        (316, 4),
        (360, 4),
    ],
)
def test_vertex_classification_eq3(degrees, n):
    assert elements_at_angle(math.radians(degrees)) == n


def test_eq1_is_the_sum_over_corners():
    assert net_singularities([1, 1, 1, 1], 1) == 0
    assert net_singularities([], 0) == 0
    assert net_singularities([], 1) == -4


def test_l_shape_has_one_concave_corner_with_three_elements():
    concave = [c for c in L_SHAPE.domain().corners if c.is_concave]
    assert len(concave) == 1
    assert concave[0].point == (1.0, 1.0)
    assert concave[0].angle_deg == pytest.approx(270.0)
    assert concave[0].n == 3


def test_thin_triangle_tip_is_the_corner_of_one_element():
    """Eq. (3) gives the 20 deg tip 0 elements; the domain meshes it as 1 (max(1, eq. 3))."""
    domain = THIN_TRIANGLE.domain()
    tip = next(c for c in domain.corners if c.point == (0.0, 0.0))
    assert tip.angle_deg == pytest.approx(20.0)
    assert elements_at_angle(tip.angle) == 0
    assert tip.n == 1 and tip.sharp
    assert [c.sharp for c in domain.corners].count(True) == 1
    assert domain.n_r == net_singularities([1, 1, 1], 1) == -1


@pytest.mark.parametrize("degrees", [1, 10, 30, 44])
def test_corners_under_45_degrees_get_one_element(degrees):
    half = math.radians(degrees / 2)
    (domain,) = domains_from_dict({"outer": [[0, 0], [1, -math.tan(half)], [1, math.tan(half)]]})
    tip = next(c for c in domain.corners if c.point == (0.0, 0.0))
    assert tip.angle_deg == pytest.approx(degrees)
    assert elements_at_angle(tip.angle) == 0
    assert tip.n == 1 and tip.sharp


def test_bezier_tangent_to_a_line_is_not_a_corner():
    domain = BEZIER_TANGENT.domain()
    assert sorted(c.point for c in domain.corners) == [(0.0, 0.0), (0.0, 2.0)]


def test_orientation_is_normalised():
    for shape in CANONICAL:
        domain = shape.domain()
        assert domain.outer.signed_area > 0
        assert all(h.signed_area < 0 for h in domain.holes)
        # Interior angles of a CCW outer loop sum to (k - 2) pi for a polygon.
        if all(c.kind == "line" for c in domain.outer.curves) and not domain.holes:
            k = len(domain.corners)
            total = sum(c.angle for c in domain.corners)
            assert total == pytest.approx((k - 2) * math.pi)


def test_clockwise_input_is_turned_round():
    data = {"outer": [[0, 0], [0, 1], [1, 1], [1, 0]]}
    from quadblock.readers.json_format import domains_from_dict

    (domain,) = domains_from_dict(data)
    assert domain.outer.signed_area == pytest.approx(1.0)
    assert all(c.angle_deg == pytest.approx(90.0) for c in domain.corners)


def test_area_is_exact_on_curves():
    assert DISC.domain().area == pytest.approx(math.pi, rel=1e-12)
    assert BEZIER_TANGENT.domain().area == pytest.approx(5.2, rel=1e-12)


def test_tolerance_scales_with_the_domain():
    from quadblock.readers.json_format import domains_from_dict

    small = domains_from_dict(
        {"outer": (np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * 1e-3).tolist()}
    )
    large = domains_from_dict(
        {"outer": (np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * 1e3).tolist()}
    )
    assert large[0].tolerance.merge / small[0].tolerance.merge == pytest.approx(1e6)
    assert small[0].n_r == large[0].n_r == 0


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_translated_scaled_and_centred_domains_keep_corners_and_area(shape):
    domain = shape.domain()
    for moved, factor in (
        (domain.translated((1e6, -2e5)), 1.0),
        (domain.scaled(1e-6, (3.0, 1.0)), 1e-6),
        (domain.centred(), 1.0),
    ):
        assert [c.n for c in moved.corners] == [c.n for c in domain.corners]
        assert [c.angle for c in moved.corners] == pytest.approx([c.angle for c in domain.corners])
        assert moved.n_r == domain.n_r
        assert moved.area == pytest.approx(factor**2 * domain.area, rel=1e-9)
        assert moved.tolerance.diagonal == pytest.approx(factor * domain.tolerance.diagonal)
    assert np.allclose(domain.centred().center, 0.0, atol=1e-12 * domain.tolerance.diagonal)


def test_area_far_from_the_origin_keeps_its_digits():
    (plate,) = domains_from_dict({"outer": [[0, 0], [4, 0], [4, 2], [0, 2]]})
    assert plate.translated((1e9, 1e9)).area == pytest.approx(8.0, rel=1e-12)
