"""Curves: evaluation by parameter and arc length, tangents, reversal, sampling, JSON form."""

import math

import numpy as np
import pytest

from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    EllipticalArc,
    LineSegment,
    curve_from_dict,
    elliptical_arc,
)

CURVES = {
    "line": LineSegment((0, 0), (3, 4)),
    "arc": CircularArc((1, 1), 2.0, 0.3, 2.0),
    "clockwise_arc": CircularArc((0, 0), 1.5, 1.0, -2.5),
    "circle": CircularArc((0, 0), 1.0, 0.0, 2 * math.pi),
    "ellipse_arc": EllipticalArc((0, 0), (2.0, 1.0), 0.4, 0.2, 2.5),
    "quadratic": BezierCurve([(0, 0), (1, 2), (2, 0)]),
    "cubic": BezierCurve([(0, 0), (1, 2), (3, -1), (4, 1)]),
    "bspline": BSplineCurve(
        3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [(0, 0), (1, 2), (2, 2), (3, 0), (4, 1)]
    ),
    "rational": BSplineCurve(
        2, [0, 0, 0, 1, 1, 1], [(1, 0), (1, 1), (0, 1)], [1, math.sqrt(0.5), 1]
    ),
}


def polyline_length(curve, count=20001):
    pts = curve.point(np.linspace(0, 1, count))
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


@pytest.mark.parametrize("name", CURVES)
def test_length_matches_a_fine_polyline(name):
    curve = CURVES[name]
    assert curve.length == pytest.approx(polyline_length(curve), rel=1e-6)


@pytest.mark.parametrize("name", CURVES)
def test_arc_length_parameter_round_trip(name):
    curve = CURVES[name]
    s = np.linspace(0, curve.length, 17)
    t = curve.param_at_length(s)
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(curve.length_at(t), s, atol=1e-9 * curve.length)


@pytest.mark.parametrize("name", CURVES)
def test_tangent_is_the_unit_derivative(name):
    curve = CURVES[name]
    t = np.linspace(0.05, 0.95, 7)
    h = 1e-6
    numeric = (curve.point(t + h) - curve.point(t - h)) / (2 * h)
    numeric /= np.linalg.norm(numeric, axis=1, keepdims=True)
    np.testing.assert_allclose(curve.tangent(t), numeric, atol=1e-6)


@pytest.mark.parametrize("name", CURVES)
def test_reversed_runs_backwards(name):
    curve = CURVES[name]
    back = curve.reversed()
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(back.point(t), curve.point(1 - t), atol=1e-12)
    assert back.length == pytest.approx(curve.length)
    np.testing.assert_allclose(back.start_tangent, -curve.end_tangent, atol=1e-9)


@pytest.mark.parametrize("name", CURVES)
def test_sampling_stays_within_the_deviation(name):
    curve = CURVES[name]
    dev = 1e-3
    params = curve.sample_params(dev)
    assert params[0] == 0 and params[-1] == 1
    # Distance of a dense set of curve points from the chord of their interval.
    fine = np.linspace(0, 1, 4001)
    interval = np.clip(np.searchsorted(params, fine, side="right") - 1, 0, len(params) - 2)
    a, b = curve.point(params[interval]), curve.point(params[interval + 1])
    chord, rel = b - a, curve.point(fine) - a
    distance = np.abs(chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]) / np.linalg.norm(
        chord, axis=1
    )
    assert distance.max() <= 1.1 * dev


@pytest.mark.parametrize("name", CURVES)
def test_json_round_trip(name):
    curve = CURVES[name]
    again = curve_from_dict(curve.to_dict())
    t = np.linspace(0, 1, 9)
    np.testing.assert_allclose(again.point(t), curve.point(t), atol=1e-12)
    assert again.kind == curve.kind


def test_arc_points_are_on_the_circle():
    arc = CURVES["arc"]
    pts = arc.point(np.linspace(0, 1, 50))
    np.testing.assert_allclose(np.linalg.norm(pts - arc.center, axis=1), arc.radius)
    assert arc.length == pytest.approx(2.0 * 2.0)


def test_rational_quadratic_is_a_quarter_circle():
    quarter = CURVES["rational"]
    pts = quarter.point(np.linspace(0, 1, 33))
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 1.0, atol=1e-12)
    assert quarter.length == pytest.approx(math.pi / 2, rel=1e-9)


def test_an_ellipse_with_equal_axes_is_a_circle():
    curve = elliptical_arc((1, 2), (0, 3), 1.0, 0.5, 1.0)
    assert isinstance(curve, CircularArc)
    reference = EllipticalArc((1, 2), (0, 3), 1.0, 0.5, 1.0)
    t = np.linspace(0, 1, 9)
    np.testing.assert_allclose(curve.point(t), reference.point(t), atol=1e-12)
    mirrored = elliptical_arc((0, 0), (1, 0), -1.0, 0.25, 1.0)
    np.testing.assert_allclose(
        mirrored.point(t), EllipticalArc((0, 0), (1, 0), -1.0, 0.25, 1.0).point(t), atol=1e-12
    )


def test_bezier_with_a_repeated_end_point_still_has_an_end_tangent():
    curve = BezierCurve([(0, 0), (0, 0), (1, 1), (2, 1)])
    np.testing.assert_allclose(curve.start_tangent, np.array([1, 1]) / math.sqrt(2), atol=1e-4)


@pytest.mark.parametrize("name", CURVES)
def test_area_integral_of_a_closed_chain(name):
    curve = CURVES[name]
    if curve.is_closed:
        assert curve.area_integral == pytest.approx(math.pi)
        return
    # Close the curve with a chord: Green's theorem against a fine shoelace polygon.
    chord = LineSegment(curve.end, curve.start)
    pts = curve.point(np.linspace(0, 1, 20001))
    x, y = pts[:, 0], pts[:, 1]
    shoelace = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    assert curve.area_integral + chord.area_integral == pytest.approx(shoelace, abs=1e-6)


def test_a_bspline_piece_is_clamped_and_the_same_curve():
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 1, (7, 2))
    weights = rng.uniform(0.5, 2.0, 7)
    knots = np.arange(11.0)  # unclamped, uniform: the curve runs over [3, 7]
    curve = BSplineCurve(3, knots, pts, weights)
    for lo, hi in ((3.0, 7.0), (3.0, 5.0), (4.5, 7.0)):
        piece = curve.piece((lo - 3.0) / 4.0, (hi - 3.0) / 4.0)
        k, p = piece.knots, piece.control_points
        assert (k[:4] == lo).all() and (k[-4:] == hi).all()  # clamped
        t = np.linspace(0, 1, 33)
        u = (lo + t * (hi - lo) - 3.0) / 4.0
        np.testing.assert_allclose(piece.point(t), curve.point(u), atol=1e-12)
        np.testing.assert_allclose(p[[0, -1]], curve.point(np.array([u[0], u[-1]])), atol=1e-12)


def test_a_bezier_piece_is_the_same_curve():
    ctrl = np.array([[0, 0], [1, 2], [3, 2.5], [4, 0.0]])
    curve = BezierCurve(ctrl)
    piece = curve.piece(0.2, 0.7)
    t = np.linspace(0, 1, 17)
    np.testing.assert_allclose(piece.point(t), curve.point(0.2 + 0.5 * t), atol=1e-12)


def _bisected_one_at_a_time(curve, max_deviation, initial):
    # The sampling's rule applied to one interval at a time, depth first: the reference.
    params = np.linspace(0.0, 1.0, initial + 1)
    out, stack = [0.0], [(params[i], params[i + 1]) for i in range(initial - 1, -1, -1)]
    while stack:
        a, b = stack.pop()
        pa, pb = curve.point(a), curve.point(b)
        rel = curve.point(np.array([0.25, 0.5, 0.75]) * (b - a) + a) - pa
        chord = pb - pa
        length = float(np.hypot(*chord))
        if length > 0:
            dev = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / length
        else:
            dev = np.linalg.norm(rel, axis=1)
        if dev.max() > max_deviation and b - a > 1e-9:
            stack += [(0.5 * (a + b), b), (a, 0.5 * (a + b))]
        else:
            out.append(b)
    return np.array(out)


@pytest.mark.parametrize("deviation", [1e-2, 1e-5])
def test_adaptive_sampling_is_the_bisection_of_one_interval_at_a_time(deviation):
    from pathlib import Path

    import quadblock
    from quadblock.geometry.curves import _adaptive_params

    example = Path(__file__).resolve().parents[1] / "examples" / "naca0012_channel.json"
    (domain,) = quadblock.read(example)
    airfoil = domain.loops[1].curves[0]  # a closed B-spline
    bezier = BezierCurve(np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 0.0]]))
    for curve in (airfoil, bezier):
        expected = _bisected_one_at_a_time(curve, deviation, 8)
        assert np.array_equal(_adaptive_params(curve, deviation, initial=8), expected)
