"""A domain meshes the same wherever it is drawn and at whatever scale (issue 11.5).

The 4 x 2 plate with a hole failed by both methods at (3e5, 3e5) (the harmonic field's matrix
was exactly singular) and could not be read at (1e9, 1e9) (zero area). Translated by 1e6 and
1e9, scaled by 1e-6 and 1e6 and rotated, it must give the same mesh up to the transform: the
same numbers of quads, blocks and singularities, the points within a relative tolerance, in
the user's own coordinates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

import quadblock
from quadblock.errors import format_point
from quadblock.frame import Frame
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import signed_area
from quadblock.readers.json_format import domains_from_dict

#: Points of a translated or scaled mesh agree with the transformed reference to this fraction
#: of the diagonal (the input itself is rounded to 1e-16 of its coordinates: 3e-8 of the plate
#: at 1e9).
POINTS_RELATIVE = 1e-6
#: A rotated mesh's points agree to this fraction of h, its singularities to a fiftieth of it:
#: the harmonic field's triangulation is axis-aligned, so the partition lines move by about its
#: resolution, and the smoothing keeps the better of two candidates (from the transfinite and
#: from the evened boundary), a choice a rotation can flip near a tie. Measured: the nodes by
#: the MA method at most 0.011 h away, by the offset method 0.35 h (0.7 rad); the singularities
#: 0.001 h; the counts, blocks and singularities are the same.
ROTATED_H = 0.5


def _plate(transform) -> dict:
    """The 4 x 2 plate with a hole of radius 0.5, every point through ``transform`` (the
    circle starts at the image of its point at angle 0)."""
    corners = [transform(p) for p in ([0, 0], [4, 0], [4, 2], [0, 2])]
    center, rim = transform([2.0, 1.0]), transform([2.5, 1.0])
    (dx, dy) = np.asarray(rim) - center
    start = math.degrees(math.atan2(dy, dx))
    hole = {
        "curves": [
            {
                "type": "circle",
                "center": center,
                "radius": float(np.hypot(dx, dy)),
                "start_deg": start,
                "ccw": False,
            }
        ]
    }
    return {"outer": corners, "holes": [hole]}


def _similarity(scale=1.0, angle=0.0, shift=(0.0, 0.0)):
    c, s = math.cos(angle), math.sin(angle)

    def transform(p):
        x, y = p
        return [scale * (c * x - s * y) + shift[0], scale * (s * x + c * y) + shift[1]]

    return transform


TRANSFORMS = {
    "translated 1e6": (1.0, 0.0, (1e6, -1e6)),
    "translated 1e9": (1.0, 0.0, (1e9, 1e9)),
    "translated 3e5": (1.0, 0.0, (3e5, 3e5)),
    "scaled 1e-6": (1e-6, 0.0, (0.0, 0.0)),
    "scaled 1e6": (1e6, 0.0, (0.0, 0.0)),
    "rotated": (1.0, 0.7, (0.0, 0.0)),
    "all at once": (1e-3, 2.0, (-5e5, 2e5)),
}
H = 0.2


def _mesh(data, method, size):
    (domain,) = domains_from_dict(data)
    return quadblock.mesh(domain, method=method, size=size)


@pytest.fixture(scope="module", params=["ma", "offset"])
def reference(request):
    return request.param, _mesh(_plate(_similarity()), request.param, H)


@pytest.mark.parametrize("name", TRANSFORMS)
def test_transformed_plate_meshes_the_same(reference, name):
    method, ref = reference
    scale, angle, shift = TRANSFORMS[name]
    transform = _similarity(scale, angle, shift)
    result = _mesh(_plate(transform), method, H * scale)
    assert result.mesh.n_quads == ref.mesh.n_quads
    assert len(result.layout.blocks) == len(ref.layout.blocks)
    indices = sorted(s.index for s in result.singularities.singularities)
    assert indices == sorted(s.index for s in ref.singularities.singularities)
    tol = ROTATED_H * H * scale if angle else POINTS_RELATIVE * result.domain.tolerance.diagonal
    expected = np.array([transform(p) for p in ref.points])
    assert cKDTree(expected).query(result.points)[0].max() <= tol
    moved = np.array([transform(s.point) for s in ref.singularities.singularities])
    found = np.array([s.point for s in result.singularities.singularities])
    assert cKDTree(moved).query(found)[0].max() <= (tol / 50 if angle else tol)


@pytest.mark.parametrize("shift", [3e5, 1e9])
def test_far_plate_keeps_the_users_coordinates(shift):
    data = _plate(_similarity(shift=(shift, shift)))
    (domain,) = domains_from_dict(data)
    result = quadblock.mesh(domain, size=H)
    assert result.domain is domain and result.layout.domain is domain
    assert result.points.min() >= shift - 1e-6 and result.points.max() <= shift + 4 + 1e-6
    # Boundary nodes are on the user's own curves (evaluated there, not shifted back).
    mesh = result.mesh
    for k in np.flatnonzero(mesh.node_curve[:, 0] >= 0):
        loop, c = mesh.node_curve[k]
        on = domain.loops[loop].curves[c].point(mesh.node_param[k])
        assert np.array_equal(on, mesh.points[k])
    vertices = np.array([v.point for v in result.layout.vertices])
    assert vertices.min() >= shift - 1e-6
    area = sum(signed_area(mesh.points[q]) for q in mesh.quads)
    assert area == pytest.approx(8 - math.pi / 4, rel=5e-3)  # chords inside the hole


def test_far_plate_is_read_with_four_sides_and_its_area():
    """polygon_loop took (3e5, 3e5 + 2) for a repeat of (3e5, 3e5) and dropped a side."""
    for shift in (3e5, 1e9):
        (domain,) = domains_from_dict(_plate(_similarity(shift=(shift, shift))))
        assert len(domain.outer.curves) == 4 and len(domain.corners) == 4
        assert domain.area == pytest.approx(8 - math.pi / 4, rel=1e-9)


def test_far_decomposition_is_in_the_users_coordinates():
    (domain,) = domains_from_dict(_plate(_similarity(shift=(1e9, 1e9))))
    layout = quadblock.decompose(domain, size=H)
    points = np.concatenate([e.points for e in layout.edges])
    assert layout.domain is domain
    assert points.min() >= 1e9 - 1e-6 and points.max() <= 1e9 + 4 + 1e-6


def test_messages_name_points_in_the_users_coordinates():
    (domain,) = domains_from_dict(_plate(_similarity(shift=(1e6, 0.0))))
    frame = Frame.of(domain)
    assert not frame.is_identity
    local = frame.local.center
    with frame.active():
        assert format_point(local) == "(1e+06, 1)"
    assert format_point(local) == "(0, 0)"


def test_domain_near_the_origin_is_meshed_where_it_is():
    (domain,) = domains_from_dict(_plate(_similarity()))
    assert Frame.of(domain).is_identity


CURVES = [
    LineSegment((1, 2), (3, -1)),
    CircularArc((1, 1), 2.0, 0.3, 2.0),
    EllipticalArc((0, 1), (2, 1), 0.4, 0.5, 3.0),
    BezierCurve([(0, 0), (1, 2), (3, 2), (4, 0)]),
    BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], [(0, 0), (1, 2), (3, 2), (4, 0)], [1, 2, 1, 1]),
]


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: c.kind)
def test_translated_and_scaled_curves_keep_their_parameters(curve):
    t = np.linspace(0, 1, 7)
    shift = np.array([1e6, -3.0])
    assert np.allclose(curve.translated(shift).point(t), curve.point(t) + shift, atol=1e-9)
    center = np.array([0.5, -2.0])
    scaled = curve.scaled(3.0, center)
    assert np.allclose(scaled.point(t), center + 3.0 * (curve.point(t) - center))
    assert scaled.length == pytest.approx(3.0 * curve.length)
    assert scaled.min_radius == pytest.approx(3.0 * curve.min_radius, rel=1e-6)


def test_curves_refuse_a_scale_that_is_not_positive():
    with pytest.raises(ValueError, match="positive"):
        LineSegment((0, 0), (1, 0)).scaled(-1.0)
