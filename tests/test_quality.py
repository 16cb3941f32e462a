"""Quality measures (paper §8, Figs 24-26) against VTK's vtkMeshQuality (Verdict)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadblock.quality import (
    aspect_ratio,
    mesh_quality,
    min_angle,
    quad_quality,
    scaled_jacobian,
    signed_area,
)
from writer_meshes import annulus_case, square_2x2_case

# Counter-clockwise test elements: (name, corners).
ELEMENTS = {
    "square": [[0, 0], [1, 0], [1, 1], [0, 1]],
    "rhombus": [[0, 0], [1, 0], [1.5, math.sqrt(3) / 2], [0.5, math.sqrt(3) / 2]],
    "trapezoid": [[0, 0], [3, 0], [2, 1], [1, 1]],
    "stretched_rectangle": [[0, 0], [10, 0], [10, 0.5], [0, 0.5]],
    "near_degenerate": [[0, 0], [1, 0], [1, 1e-6], [0, 2e-6]],
    "near_triangle": [[0, 0], [1, 0], [1, 1], [0.999, 1.001]],
    "general": [[0.1, 0.2], [1.3, -0.1], [1.6, 1.1], [-0.2, 0.9]],
    "non_convex": [[0, 0], [2, 0], [0.5, 0.5], [0, 2]],
}


def _vtk_measures(corners):
    vtk_quality = pytest.importorskip("vtkmodules.vtkFiltersVerdict")
    from vtkmodules.vtkCommonDataModel import vtkQuad

    quad = vtkQuad()
    for k, (x, y) in enumerate(corners):
        quad.GetPointIds().SetId(k, k)
        quad.GetPoints().SetPoint(k, x, y, 0.0)
    mq = vtk_quality.vtkMeshQuality
    return mq.QuadScaledJacobian(quad), mq.QuadMinAngle(quad), mq.QuadAspectRatio(quad)


@pytest.mark.parametrize("name", sorted(ELEMENTS))
def test_measures_equal_vtk_mesh_quality(name):
    corners = np.array(ELEMENTS[name], dtype=float)
    sj, angle, ar = _vtk_measures(corners)
    quads = [[0, 1, 2, 3]]
    assert scaled_jacobian(corners, quads)[0] == pytest.approx(sj, abs=1e-9)
    assert min_angle(corners, quads)[0] == pytest.approx(angle, abs=1e-9)
    assert aspect_ratio(corners, quads)[0] == pytest.approx(ar, rel=1e-9)


def test_measures_are_vectorised_over_elements():
    points, quads = [], []
    for corners in ELEMENTS.values():
        quads.append(list(range(len(points), len(points) + 4)))
        points.extend(corners)
    report = quad_quality(np.array(points, dtype=float), quads)
    assert report.scaled_jacobian.shape == (len(ELEMENTS),)
    for k, corners in enumerate(ELEMENTS.values()):
        sj, angle, ar = _vtk_measures(corners)
        assert report.scaled_jacobian[k] == pytest.approx(sj, abs=1e-9)
        assert report.min_angle[k] == pytest.approx(angle, abs=1e-9)
        assert report.aspect_ratio[k] == pytest.approx(ar, rel=1e-9)


def test_clockwise_quad_is_inverted_although_vtk_scores_it_perfect():
    corners = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], dtype=float)  # clockwise square
    sj_vtk, _, _ = _vtk_measures(corners)
    assert sj_vtk == pytest.approx(1.0)  # Verdict measures against the quad's own normal
    report = quad_quality(corners, [[0, 1, 2, 3]])
    assert report.signed_area[0] == pytest.approx(-1.0)
    assert report.scaled_jacobian[0] == pytest.approx(-1.0)
    assert report.inverted.tolist() == [True]
    assert report.summary()["inverted"] == 1


def test_non_convex_quad_is_not_inverted_but_counted():
    report = quad_quality(np.array(ELEMENTS["non_convex"], dtype=float), [[0, 1, 2, 3]])
    summary = report.summary()
    assert summary["inverted"] == 0
    assert summary["non_convex"] == 1


def test_collapsed_edge_scores_worst():
    corners = np.array([[0, 0], [1, 0], [1, 1], [1, 1]], dtype=float)
    report = quad_quality(corners, [[0, 1, 2, 3]])
    assert report.scaled_jacobian[0] == 0.0
    assert report.min_angle[0] == 0.0
    flat = quad_quality(np.array([[0, 0], [1, 0], [2, 0], [1, 0]], dtype=float), [[0, 1, 2, 3]])
    assert math.isinf(flat.aspect_ratio[0])
    assert flat.inverted.tolist() == [True]


def test_signed_area_is_the_shoelace_area():
    corners = np.array(ELEMENTS["trapezoid"], dtype=float)
    assert signed_area(corners, [[0, 1, 2, 3]])[0] == pytest.approx(2.0)
    assert signed_area(corners, [[0, 3, 2, 1]])[0] == pytest.approx(-2.0)


def test_mesh_area_is_conserved_and_no_quad_is_inverted():
    case = annulus_case(nr=3, nt=6)
    report = mesh_quality(case.mesh)
    n_sides = 4 * 6  # the polygon through the boundary nodes of each circle
    polygon = 0.5 * n_sides * math.sin(2 * math.pi / n_sides) * (2.0**2 - 1.0**2)
    assert report.signed_area.sum() == pytest.approx(polygon, rel=1e-12)
    assert not report.inverted.any()


def _fan(k: int) -> tuple[np.ndarray, np.ndarray]:
    """A regular k-gon cut into k quads around its centre: the centre has valence k."""
    corners = [(math.cos(2 * math.pi * i / k), math.sin(2 * math.pi * i / k)) for i in range(k)]
    mids = [
        (
            (corners[i][0] + corners[(i + 1) % k][0]) / 2,
            (corners[i][1] + corners[(i + 1) % k][1]) / 2,
        )
        for i in range(k)
    ]
    points = np.array([(0.0, 0.0), *corners, *mids])
    quads = [[0, 1 + k + (i - 1) % k, 1 + i, 1 + k + i] for i in range(k)]
    return points, np.array(quads)


@pytest.mark.parametrize("k", [3, 5, 6])
def test_valence_of_the_centre_of_a_fan(k):
    points, quads = _fan(k)
    report = quad_quality(points, quads)
    assert not report.inverted.any()
    assert report.valence_histogram == {k: 1}
    assert report.summary()["interior_nodes"] == 1


def test_regular_grid_has_only_valence_four():
    case = square_2x2_case(n=3)
    report = mesh_quality(case.mesh)
    assert report.valence_histogram == {4: 25}
    assert report.valence.sum() == 4 * case.mesh.n_quads


def test_summary_statistics_and_paper_thresholds():
    points = np.array(ELEMENTS["square"] + ELEMENTS["rhombus"], dtype=float)
    report = quad_quality(points, [[0, 1, 2, 3], [4, 5, 6, 7]])
    s = report.summary()
    assert s["elements"] == 2
    assert s["scaled_jacobian_min"] == pytest.approx(math.sqrt(3) / 2)
    assert s["scaled_jacobian_max"] == pytest.approx(1.0)
    assert s["scaled_jacobian_avg"] == pytest.approx((1 + math.sqrt(3) / 2) / 2)
    assert s["scaled_jacobian_pct_above_0.95"] == pytest.approx(50.0)
    assert s["scaled_jacobian_pct_below_0.85"] == pytest.approx(0.0)
    assert s["min_angle_min"] == pytest.approx(60.0)
    assert s["min_angle_avg"] == pytest.approx(75.0)
    assert s["aspect_ratio_max"] == pytest.approx(2 / math.sqrt(3))
    assert s["inverted"] == 0


def test_summary_of_an_empty_mesh_is_nan_not_an_error():
    s = quad_quality(np.zeros((0, 2)), np.zeros((0, 4), dtype=int)).summary()
    assert s["elements"] == 0 and math.isnan(s["scaled_jacobian_min"])


def test_histogram_bins_hold_every_element(tmp_path):
    from quadblock.plotting.quality import BINS, histograms, percentages

    report = mesh_quality(annulus_case().mesh)
    for measure, edges in BINS.items():
        assert percentages(getattr(report, measure), edges).sum() == pytest.approx(100.0)
    path = tmp_path / "quality.png"
    histograms({"annulus": report, "grid": mesh_quality(square_2x2_case().mesh)}, path)
    assert path.stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["quality.png"]
