"""Singularities by the medial-axis method (§5.1): eqs. (12) and (13) add up to eq. (1)."""

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings

from canonical import (
    ANNULUS,
    CANONICAL,
    DISC,
    HEXAGON,
    L_SHAPE,
    PENTAGON,
    PLATE_WITH_HOLE,
    RECTANGLE_4_1,
    SQUARE,
    THIN_TRIANGLE,
    TRIANGLE,
)
from generated import shape as generated_shape
from paper_shapes import (
    DOME,
    FIG8_CONVEX_ARC,
    FIG10A_NOTCH,
    FIG10B_CONCAVE_NEAR_VERTEX,
    NACA0012_IN_BOX,
    PAPER_SHAPES,
)
from quadblock.errors import AttemptError, OptionError
from quadblock.medial.axis import medial_axis
from quadblock.medial.singularities import medial_singularities, track_indices
from quadblock.medial.tracks import build_tracks
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularities import (
    METHODS,
    Singularity,
    SingularitySet,
    locate_singularities,
)
from strategies import polygon_with_holes

ALL_SHAPES = CANONICAL + PAPER_SHAPES


@pytest.fixture(scope="module", params=ALL_SHAPES, ids=lambda s: s.name)
def found(request):
    return request.param, locate_singularities(request.param.domain())


def _types_with_singularities(result) -> set[int]:
    tracks = result.details.tracks
    return {int(t) for t in tracks.type[result.details.track_index != 0]}


# -- the invariant ---------------------------------------------------------------------------


def test_indices_sum_to_n_r_of_eq_1(found):
    shape, result = found
    assert result.n_r == shape.n_r
    assert result.index_sum == shape.n_r
    assert result.details.index_sum == shape.n_r
    assert all(s.index in (-1, 1) for s in result)


@pytest.mark.parametrize("divisor", [8, 25, 90])
@pytest.mark.parametrize("shape", ALL_SHAPES, ids=lambda s: s.name)
def test_invariant_holds_for_any_element_size(shape, divisor):
    domain = shape.domain()
    result = locate_singularities(domain, size=domain.tolerance.diagonal / divisor)
    assert result.index_sum == shape.n_r


SETTINGS = settings(
    max_examples=60,
    deadline=None,
    # About half the generated polygons have a corner near a critical angle and are skipped.
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def _far_from_critical_angles(domain, margin_deg: float = 2.0) -> bool:
    """Corners within ``margin_deg`` of (2M + 1) 45° have an ambiguous n (eq. 3)."""
    return all(
        min(abs(c.angle_deg - (2 * m + 1) * 45.0) for m in range(4)) > margin_deg
        for c in domain.corners
    )


@SETTINGS
@given(polygon_with_holes(max_holes=1))
def test_property_indices_sum_to_n_r_on_random_polygons_with_holes(data):
    """Star-shaped random polygons, maybe with a small convex hole well inside.

    Polygons with a corner within 2° of a critical angle are skipped (``assume``): eq. (3) is
    undefined there. The method itself does not need that: its sum is N_R by construction.
    """
    (domain,) = domains_from_dict(data)
    assume(_far_from_critical_angles(domain))
    result = locate_singularities(domain)
    assert result.index_sum == domain.n_r
    assert np.sum(track_indices(result.details.tracks)) == domain.n_r


# -- the values the paper gives ----------------------------------------------------------------


@pytest.mark.parametrize("shape", [SQUARE, RECTANGLE_4_1, L_SHAPE, ANNULUS], ids=lambda s: s.name)
def test_shapes_that_need_no_singularity_get_none(shape):
    assert len(locate_singularities(shape.domain())) == 0


def test_thin_triangle_has_one_negative_a_third_of_the_way_to_its_incentre():
    """The 20 deg tip is one element (eq. 3 gives 0): its axis end counts -1, carried inward.

    Eq. (13) at the tip's end: one in-sample at 160 deg (n = 2) and the corner's 2 - 1:
    -4 + (4 - 2) + 1 = -1. It goes a third of the way along the tip's medial edge, not to the
    branch point at its far end (the incentre), where the block from the tip to it was sheared
    throughout (42 % of the elements above scaled Jacobian 0.95 at h = diagonal / 40).
    """
    result = locate_singularities(THIN_TRIANGLE.domain())
    (s,) = result.singularities
    assert s.index == -1 and s.source == "track"
    # The incentre: on the axis of symmetry, at the inradius r = area / semi-perimeter.
    domain = THIN_TRIANGLE.domain()
    r = domain.area / (0.5 * domain.outer.length)
    incentre = r / math.sin(math.radians(10.0))
    assert s.point[0] == pytest.approx(incentre / 3, abs=result.size)
    assert abs(s.point[1]) < 1e-6
    tracks = result.details.tracks
    axis = tracks.axis
    (tip,) = np.flatnonzero(axis.vertex_corner == 0)
    tip_track = tracks.cluster_track[tracks.vertex_cluster[tip]]
    assert track_indices(tracks)[tip_track] == -1  # eq. (13) as counted
    assert result.details.track_index[tip_track] == 0  # carried along the tip's edge


def test_a_lens_carries_each_tip_a_third_of_the_way_along_its_axis():
    """Two 30 deg tips joined by one medial edge (no branch point): -1 at 1/3 and 2/3 of it."""
    half = math.radians(15.0)
    radius = 1.0 / math.sin(half)
    c = radius * math.cos(half)
    a = 90.0 - 15.0
    (domain,) = domains_from_dict(
        {
            "outer": {
                "curves": [
                    {
                        "type": "arc",
                        "center": [0, c],
                        "radius": radius,
                        "start_deg": -180 + a,
                        "sweep_deg": 180 - 2 * a,
                    },
                    {
                        "type": "arc",
                        "center": [0, -c],
                        "radius": radius,
                        "start_deg": a,
                        "sweep_deg": 180 - 2 * a,
                    },
                ]
            }
        }
    )
    assert [round(k.angle_deg, 6) for k in domain.corners] == [30.0, 30.0]
    assert domain.n_r == -2
    result = locate_singularities(domain)
    assert result.index_sum == -2
    assert [s.index for s in result] == [-1, -1]
    xs = sorted(s.point[0] for s in result)
    assert xs == pytest.approx([-1 / 3, 1 / 3], abs=result.size)
    assert all(abs(s.point[1]) < 1e-6 for s in result)


def test_equilateral_triangle_has_one_negative_at_its_centre():
    """Eq. (13) at the centre: three out-samples at 120° (n = 1): 4 (3 - 3 - 1) + 3 = -1."""
    result = locate_singularities(TRIANGLE.domain())
    (s,) = result.singularities
    assert s.index == -1 and s.source == "vertex"
    assert s.point == pytest.approx((0.0, 0.0), abs=1e-8)
    tracks = result.details.tracks
    (t,) = np.flatnonzero(result.details.track_index)
    slots = tracks[int(t)].slots
    assert len(slots) == 3
    assert all(tracks.slot_out[tracks.slot_offsets[t] : tracks.slot_offsets[t + 1]])
    assert tracks.samples.medial_angle[[k for k, _ in slots]] == pytest.approx(
        [2 * math.pi / 3] * 3
    )
    assert len(s.radii) == 3


def test_regular_pentagon_has_one_positive_at_its_centre():
    """Five out-samples at 72° (n = 1): 4 (5 - 5 - 1) + 5 = +1."""
    (s,) = locate_singularities(PENTAGON.domain()).singularities
    assert s.index == 1 and s.point == pytest.approx((0.0, 0.0), abs=1e-8)


def test_regular_hexagon_has_two_positives_spread_along_the_axis():
    result = locate_singularities(HEXAGON.domain())
    assert [s.index for s in result] == [1, 1]
    a, b = (np.asarray(s.point) for s in result)
    assert a == pytest.approx(-b, abs=1e-8)  # on opposite edges, at the same distance
    assert 0 < np.hypot(*a) < result.size


def test_disc_has_four_negatives_like_an_o_grid():
    domain = DISC.domain()
    result = locate_singularities(domain)
    assert [s.index for s in result] == [-1] * 4
    pts = np.array([s.point for s in result])
    assert np.hypot(*pts.T) == pytest.approx(0.4, abs=1e-3)
    angles = np.degrees(np.arctan2(pts[:, 1], pts[:, 0])) % 360
    assert sorted(angles) == pytest.approx([45, 135, 225, 315], abs=1e-3)


def test_an_axis_end_at_a_convex_corner_never_carries_a_singularity(found):
    _, result = found
    tracks = result.details.tracks
    axis = tracks.axis
    for v in np.flatnonzero(axis.vertex_corner >= 0):
        track = tracks.cluster_track[tracks.vertex_cluster[v]]
        assert result.details.track_index[track] == 0


# -- the paper's kinds of example --------------------------------------------------------------


def test_fig8_convex_domain_has_only_type_1_and_2_tracks_with_singularities_in_both():
    result = locate_singularities(FIG8_CONVEX_ARC.domain())
    counts = result.details.tracks.counts()
    assert counts[3] == counts[4] == 0 and counts[1] and counts[2]
    assert _types_with_singularities(result) == {1, 2}


def test_convex_polygon_with_straight_sides_has_no_type_1_singularity():
    """The medial angle is constant along an edge between two straight sides: eq. (12) = 0."""
    (domain,) = domains_from_dict(
        {"outer": [[0, 0], [4, 0], [5.5, 1.2], [5, 3], [2, 3.6], [-0.5, 1.8]]}
    )
    result = locate_singularities(domain)
    assert result.index_sum == domain.n_r
    assert result.details.tracks.counts()[3] == 0
    assert 1 not in _types_with_singularities(result)


def test_fig10a_concave_corner_makes_a_type_3_track_with_a_singularity():
    result = locate_singularities(FIG10A_NOTCH.domain())
    assert result.details.tracks.counts()[3] > 0
    assert 3 in _types_with_singularities(result)


def test_fig10b_concave_corner_next_to_a_vertex_makes_a_type_4_track():
    result = locate_singularities(FIG10B_CONCAVE_NEAR_VERTEX.domain())
    assert result.details.tracks.counts()[4] > 0
    assert 4 in _types_with_singularities(result)


def test_l_shape_vertex_next_to_the_concave_corner_is_a_type_4_track():
    result = locate_singularities(L_SHAPE.domain())
    tracks = result.details.tracks
    assert tracks.counts()[3] > 0 and tracks.counts()[4] == 1
    (t4,) = np.flatnonzero(tracks.type == 4)
    p = 2 - math.sqrt(2)
    assert tracks.axis.vertex_points[tracks.vertex[t4]] == pytest.approx([p, p])


def test_radii_at_a_concave_corner_follow_the_fitted_cross():
    """Fig. 9: on the L-shape every altered radius is parallel to a side of the corner."""
    tracks = locate_singularities(L_SHAPE.domain()).details.tracks
    s = tracks.samples
    altered = s.radii[s.corner >= 0]
    assert altered.size
    assert np.minimum(np.abs(altered[:, 0]), np.abs(altered[:, 1])) == pytest.approx(0, abs=1e-9)


def test_naca0012_airfoil_in_a_box():
    domain = NACA0012_IN_BOX.domain()
    trailing_edge = [c for c in domain.corners if c.loop == 1]
    assert len(trailing_edge) == 1 and trailing_edge[0].n == 4
    result = locate_singularities(domain)
    assert result.index_sum == 2
    assert result.details.tracks.counts()[3] > 0


# -- where they are ------------------------------------------------------------------------------


def test_singularities_lie_on_the_medial_axis_inside_the_domain(found):
    _, result = found
    domain = result.domain
    pts = np.array([s.point for s in result]).reshape(-1, 2)
    if not len(pts):
        return
    region = domain.polygon()
    assert shapely.contains_xy(region, pts[:, 0], pts[:, 1]).all()
    axis = result.details.tracks.axis
    if axis.is_point:  # the disc: an O-grid's inner square round the axis's point
        return
    assert axis.distance(pts).max() <= 10 * domain.tolerance.merge


def test_radii_are_unit_vectors(found):
    _, result = found
    for s in result:
        assert s.radii
        assert np.hypot(*np.asarray(s.radii).T) == pytest.approx(1.0)


def _mirrored(points, axis_value: float, coordinate: int):
    out = np.array(points, dtype=float).reshape(-1, 2)
    out[:, coordinate] = 2 * axis_value - out[:, coordinate]
    return out


def _same_set(a, b, tol):
    """Every point of ``a`` has a point of ``b`` within ``tol``, one to one."""
    if len(a) != len(b):
        return False
    if len(a) == 0:
        return True
    dist = np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1))
    return bool(np.all(dist.min(axis=1) <= tol)) and len(set(dist.argmin(axis=1))) == len(a)


@pytest.mark.parametrize(
    "shape, mirrors",
    [
        (PLATE_WITH_HOLE, [(2.0, 0), (1.0, 1)]),
        (RECTANGLE_4_1, [(2.0, 0), (0.5, 1)]),
        (DOME, [(2.0, 0)]),
    ],
    ids=["plate_with_hole", "rectangle", "dome"],
)
def test_a_symmetric_domain_gives_a_symmetric_set(shape, mirrors):
    result = locate_singularities(shape.domain())
    pts = np.array([s.point for s in result]).reshape(-1, 2)
    index = np.array([s.index for s in result])
    # Curves are sampled within tolerance.sample, and the sampled circle need not be
    # symmetric (an odd number of vertices): the set is symmetric to that tolerance.
    tol = 2 * result.domain.tolerance.sample
    for value, coordinate in mirrors:
        for sign in (-1, 1):
            assert _same_set(
                pts[index == sign], _mirrored(pts[index == sign], value, coordinate), tol
            )
    if shape is PLATE_WITH_HOLE:
        assert len(pts) == 4 and set(index.tolist()) == {1}


# -- the interface -----------------------------------------------------------------------------


def test_methods_are_checked_against_the_known_names():
    domain = SQUARE.domain()
    assert METHODS == ("ma", "offset")
    with pytest.raises(OptionError, match="ma, offset"):
        locate_singularities(domain, method="voronoi")
    offset = locate_singularities(domain, method="offset")
    assert offset.method == "offset" and offset.index_sum == offset.n_r == 0
    with pytest.raises(OptionError):
        locate_singularities(domain, size=-1.0)


def test_check_rejects_a_set_that_breaks_the_invariant():
    domain = TRIANGLE.domain()
    wrong = SingularitySet(domain, "ma", 0.1, (Singularity((0.0, 0.0), 1, "vertex", 0, ()),))
    with pytest.raises(AttemptError, match="N_R = -1"):
        wrong.check()
    right = SingularitySet(domain, "ma", 0.1, (Singularity((0.0, 0.0), -1, "vertex", 0, ()),))
    assert right.check() is right


def test_track_types_follow_the_paper_classification(found):
    _, result = found
    tracks = result.details.tracks
    for t in tracks:
        assert t.has_vertex == (t.type in (2, 4))
        touches = bool(np.any(tracks.samples.corner[[k for k, _ in t.slots]] >= 0))
        assert touches == (t.type in (3, 4))


def test_every_sample_bounds_two_tracks_from_opposite_sides(found):
    """The bookkeeping behind the invariant: each sample is 'out' of one track, 'in' another."""
    _, result = found
    tracks = result.details.tracks
    count = np.bincount(tracks.slot_sample, minlength=len(tracks.samples))
    assert np.all(count == 2)
    tau = np.bincount(tracks.slot_sample, weights=tracks.slot_tau, minlength=len(count))
    assert np.all(tau == 0)


def test_regression_annulus_without_any_corner():
    """Broke once: no corner at all left the cross tables empty."""
    result = medial_singularities(build_tracks(medial_axis(ANNULUS.domain())))
    assert result.index_sum == 0


# -- command line ------------------------------------------------------------------------------


def _write(tmp_path, shape) -> str:
    path = tmp_path / f"{shape.name}.json"
    path.write_text(json.dumps(shape.data))
    return str(path)


def test_cli_json(tmp_path, capsys):
    from quadblock.cli.main import main

    path = _write(tmp_path, PLATE_WITH_HOLE)
    assert main(["singularities", path, "--method", "ma", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_r"] == 4 and data["index_sum"] == 4
    assert len(data["singularities"]) == 4
    first = data["singularities"][0]
    assert {"x", "y", "index", "source", "radii"} <= set(first)
    assert set(data["tracks"]) == {"1", "2", "3", "4"}


def test_cli_table_and_plot(tmp_path, capsys):
    from quadblock.cli.main import main

    path = _write(tmp_path, L_SHAPE)
    png = tmp_path / "l.png"
    assert main(["singularities", path, "--size", "0.1", "--plot", str(png)]) == 0
    assert "N_R = 0" in capsys.readouterr().out
    assert png.stat().st_size > 0


def test_cli_bad_file_exits_with_2(tmp_path, capsys):
    from quadblock.cli.main import main

    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["singularities", str(bad), "--method", "ma", "--json"]) == 2
    assert capsys.readouterr().err.startswith("error:")
    assert main(["singularities", str(tmp_path / "missing.json")]) == 2


def test_branch_points_joined_by_a_very_short_edge_share_one_vertex_track():
    """Edges shorter than a tenth of h get no sample: their vertices are one type-2 track,
    bounded by the samples of the four edges leaving it, counter-clockwise."""
    (domain,) = domains_from_dict({"outer": [[0, 0], [1.04, 0], [1.04, 1], [0, 1]]})
    tracks = build_tracks(medial_axis(domain), size=0.5)
    joined = [t for t in tracks if len(t.vertices) == 2]
    assert len(joined) == 1 and joined[0].type == 2
    (track,) = joined
    pts = tracks.samples.points[[k for k, _ in track.slots]]
    angles = np.arctan2(*(pts - pts.mean(axis=0)).T[::-1])
    turns = np.mod(np.diff([*angles, angles[0]]), 2 * math.pi)
    assert len(pts) == 4 and turns.sum() == pytest.approx(2 * math.pi)
    assert medial_singularities(tracks).index_sum == 0


@pytest.mark.parametrize("length", [0.3, 3.0])
def test_stadium_caps_carry_two_negatives_each(length):
    """A semicircular end: the last sample's radii are opposite (n = 2), eq. (13) gives -2."""
    (domain,) = domains_from_dict(
        {
            "outer": {
                "curves": [
                    {"type": "line", "points": [[0, -1], [length, -1]]},
                    {
                        "type": "arc",
                        "center": [length, 0],
                        "radius": 1,
                        "start_deg": -90,
                        "sweep_deg": 180,
                    },
                    {"type": "line", "points": [[length, 1], [0, 1]]},
                    {
                        "type": "arc",
                        "center": [0, 0],
                        "radius": 1,
                        "start_deg": 90,
                        "sweep_deg": 180,
                    },
                ]
            }
        }
    )
    result = locate_singularities(domain)
    assert [s.index for s in result] == [-1] * 4
    xs = sorted(round(s.point[0], 6) for s in result)
    assert xs[:2] == pytest.approx([0, 0], abs=result.size) and xs[2:] == pytest.approx(
        [length, length], abs=result.size
    )


@pytest.mark.parametrize(
    ("family", "seed", "corner"),
    [("arc-star", 1, 7), ("arc-star", 6, 8), ("arc-star", 32, 4), ("arc-star+holes", 21, 7)],
    ids=["134.6deg", "135.8deg", "45.9deg", "137.1deg-with-holes"],
)
def test_a_count_at_an_axis_end_near_a_critical_angle_is_placed_inside(family, seed, corner):
    # A curved side bends the axis, so that the medial angle at the end's first sample rounds
    # to another n than the corner (arc-star 1: 134.6 deg, n = 1): the axis end's vertex
    # track counts +-1, and its vertex is the corner, on the boundary. It used to be placed
    # there ("not inside the domain") and the region went to the fallback.
    (domain,) = domains_from_dict(generated_shape(family, seed))
    h = domain.tolerance.diagonal / 30
    found = locate_singularities(domain, "ma", h)
    tip = np.asarray(domain.corners[corner].point)
    polygon = domain.polygon(domain.tolerance.sample)
    near = [s for s in found if np.hypot(*(np.asarray(s.point) - tip)) < h]
    assert near, "the corner's count was carried elsewhere"
    for s in near:
        assert polygon.contains(shapely.Point(s.point))
        assert polygon.boundary.distance(shapely.Point(s.point)) > 0.05 * h
