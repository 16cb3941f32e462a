"""The inward offsets of §6: curves, mitred joins, valid and invalid loops, and chi per GIL."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from canonical import ANNULUS, BEZIER_TANGENT, DISC, L_SHAPE, PLATE_WITH_HOLE, SQUARE, circle
from generated import shape as generated_shape
from quadblock.geometry.curves import BezierCurve, CircularArc, EllipticalArc, LineSegment
from quadblock.offset import biarcs, offset_curve, offset_singularities
from quadblock.offset.curves import ARC, LINE, OffsetLoop, loops_of_domain, raw_offset
from quadblock.offset.loops import OffsetTolerance, resolve, winding_numbers
from quadblock.readers.json_format import domains_from_dict
from quadblock.tolerance import SMOOTH_ANGLE


def domain_of(data):
    (domain,) = domains_from_dict(data)
    return domain


def offset_once(domain, distance):
    """One offset step of the whole domain: the Resolution (or None) and the source loops."""
    tol = OffsetTolerance.of(domain)
    loops = loops_of_domain(domain, tol.sample)
    raws = [raw_offset(lp, distance, tol.merge) for lp in loops]
    return resolve(raws, loops, distance, tol, 1), loops


def continuing(pattern, index):
    """Regions of step ``index`` that were offset again (not last shapes), as polygons."""
    step = pattern.steps[index]
    last = {id(lp) for shape in pattern.last_shapes for lp in shape.loops}
    dev = pattern.domain.tolerance.sample / 4
    out = []
    for comp in step.components:
        if id(step.loops[comp[0]]) in last:
            continue
        rings = [step.loops[j].sample(dev) for j in comp]
        out.append(Polygon(rings[0], rings[1:]))
    return out


def chi_of(geometry) -> int:
    parts = [g for g in shapely.get_parts(geometry) if not g.is_empty and g.area > 1e-12]
    return sum(1 - len(p.interiors) for p in parts)


def assert_steps_match_buffer(pattern, rel_area=2e-3, join_style="mitre"):
    """Each step is the previous one buffered by -d with mitred joins (an independent check).

    ``join_style="round"``: with round joins at the reflex corners (an inward buffer keeps
    the convex corners sharp either way).
    """
    d = pattern.distance
    dev = pattern.domain.tolerance.sample / 4
    for i in range(1, len(pattern.steps)):
        before = continuing(pattern, i - 1)
        expected = shapely.union_all(
            [
                p.buffer(-d, join_style="mitre", mitre_limit=1e6)
                if join_style == "mitre"
                else p.buffer(-d, quad_segs=64, join_style="round")
                for p in before
            ]
        )
        step = pattern.steps[i]
        got = shapely.union_all(
            [
                Polygon(
                    step.loops[comp[0]].sample(dev),
                    [step.loops[j].sample(dev) for j in comp[1:]],
                )
                for comp in step.components
            ]
        )
        assert step.chi == chi_of(expected), f"step {i}"
        # Both sample the arcs: allow the sampling deviation along the whole boundary.
        slack = rel_area * expected.area + 8 * dev * expected.length
        assert got.symmetric_difference(expected).area <= slack, f"step {i}"


# -- curves -------------------------------------------------------------------------------------


def test_a_line_moves_parallel_to_its_left():
    moved = offset_curve(LineSegment([0, 0], [2, 0]), 0.25)
    assert np.allclose(moved.p0, [0, 0.25]) and np.allclose(moved.p1, [2, 0.25])


def test_arcs_stay_concentric_shrinking_towards_the_centre_and_growing_away():
    ccw = CircularArc([1, 1], 2.0, 0.0, math.pi / 2)
    cw = ccw.reversed()
    assert offset_curve(ccw, 0.5).radius == pytest.approx(1.5)
    assert offset_curve(cw, 0.5).radius == pytest.approx(2.5)
    assert np.allclose(offset_curve(ccw, 0.5).center, [1, 1])
    assert offset_curve(ccw, 2.0) is None  # the radius would reach 0: the arc vanishes


@pytest.mark.parametrize(
    "curve",
    [
        BezierCurve([[0, 0], [1, 2], [3, -1], [4, 1]]),
        EllipticalArc([0, 0], [2, 0], 0.5, 0.0, 1.5 * math.pi),
    ],
)
def test_biarcs_follow_the_curve_with_smooth_joins(curve):
    tol = 1e-4
    pieces = biarcs(curve, tol)
    assert {p.kind for p in pieces} <= {"line", "arc"}
    assert np.allclose(pieces[0].start, curve.start) and np.allclose(pieces[-1].end, curve.end)
    assert np.allclose(pieces[0].start_tangent, curve.start_tangent, atol=1e-9)
    assert np.allclose(pieces[-1].end_tangent, curve.end_tangent, atol=1e-9)
    for a, b in itertools.pairwise(pieces):
        assert np.allclose(a.end, b.start, atol=1e-12)
        ta, tb = a.end_tangent, b.start_tangent
        turn = math.atan2(ta[0] * tb[1] - ta[1] * tb[0], ta @ tb)
        assert abs(turn) < SMOOTH_ANGLE / 100
    dense = curve.point(np.linspace(0, 1, 400))
    chain = np.concatenate([p.sample(tol / 10) for p in pieces])
    gap = shapely.LineString(chain).hausdorff_distance(shapely.LineString(dense))
    assert gap < 3 * tol


def test_the_boundary_keeps_arcs_and_turns_beziers_into_biarcs():
    loops = loops_of_domain(BEZIER_TANGENT.domain(), 1e-4)
    (outer,) = loops
    kinds = set(outer.kind.tolist())
    assert kinds == {LINE, ARC}
    # Only the two left corners are corners: every biarc join is smooth (n = 2).
    assert sorted(outer.corner_n.tolist()).count(1) == 2
    assert all(n == 2 for n in outer.corner_n.tolist() if n != 1)
    (disc,) = loops_of_domain(DISC.domain(), 1e-4)
    assert (
        len(disc) == 1 and disc.kind[0] == ARC and abs(disc.sweep[0]) == pytest.approx(2 * math.pi)
    )
    # Every offset curve knows the domain curve it came from.
    assert set(map(tuple, outer.origin.tolist())) == {(0, 0), (0, 1), (0, 2), (0, 3)}


# -- one offset -----------------------------------------------------------------------------------


def test_a_square_offsets_to_the_mitred_square():
    res, _ = offset_once(SQUARE.domain(), 0.1)
    (loop,) = res.loops
    assert np.allclose(
        sorted(map(tuple, loop.start.round(12))), [(0.1, 0.1), (0.1, 0.9), (0.9, 0.1), (0.9, 0.9)]
    )
    assert np.allclose(np.degrees(loop.corner_angle), 90)
    assert not res.invalid


def test_a_concave_corner_is_mitred_and_keeps_its_angle():
    res, _ = offset_once(L_SHAPE.domain(), 0.1)
    (loop,) = res.loops
    concave = loop.start[np.isclose(loop.corner_angle, 1.5 * math.pi)]
    assert np.allclose(concave, [[0.9, 0.9]])
    assert sorted(loop.corner_n.tolist()) == [1, 1, 1, 1, 1, 3]


def test_an_offset_arc_changes_the_angle_of_its_corner():
    # A quarter disc: the arc shrinks, its corners with the straight radii stay at 90 degrees,
    # but offsetting moves the arc's ends along it.
    data = {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [1, 0]]},
                {"type": "arc", "center": [0, 0], "radius": 1.0, "start_deg": 0, "sweep_deg": 90},
                {"type": "line", "points": [[0, 1], [0, 0]]},
            ]
        }
    }
    res, _ = offset_once(domain_of(data), 0.1)
    (loop,) = res.loops
    arc = np.flatnonzero(loop.kind == ARC)
    assert loop.radius[arc] == pytest.approx([0.9])
    angles = np.sort(np.degrees(loop.corner_angle))
    # The right angle between the lines stays; the arc meets the offset lines at
    # 90 - asin(0.1 / 0.9) degrees now (they were 90).
    expected = 90.0 - math.degrees(math.asin(0.1 / 0.9))
    assert angles == pytest.approx([expected, expected, 90.0])


def test_a_collapsing_edge_merges_two_corners():
    # A trapezoid whose short top edge collapses within one offset: a type-2 correspondence.
    data = {"outer": [[0, 0], [4, 0], [2.1, 2.0], [1.9, 2.0]]}
    domain = domain_of(data)
    _found, pattern = offset_singularities(domain, 0.5, step=1.0)
    merges = [c for c in pattern.correspondences if c.kind == "type2" and c.step == 1]
    assert merges and len(merges[0].before) == 2 and len(merges[0].after) == 1
    # Eq. (28): dN = n_{i+1} - sum n_i + 2 (k - 1).
    c = merges[0]
    assert c.delta == int(c.after_n.sum() - c.before_n.sum() + 2 * (len(c.before) - 1))


def test_winding_numbers_of_a_square():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    a, b = sq, np.roll(sq, -1, axis=0)
    w = winding_numbers(np.array([[0.5, 0.5], [2, 0.5], [0.5, 2]]), a, b)
    assert w.tolist() == [1, 0, 0]
    assert winding_numbers(np.array([[0.5, 0.5]]), b, a).tolist() == [-1]


def test_a_region_thinner_than_twice_the_offset_vanishes():
    res, _ = offset_once(domain_of({"outer": [[0, 0], [3, 0], [3, 0.3], [0, 0.3]]}), 0.2)
    assert res is None


def test_concentric_loops_passing_through_each_other_vanish():
    # The annulus offset past half its width: the circles pass each other without touching.
    res, _ = offset_once(ANNULUS.domain(), 0.6)
    assert res is None


@pytest.mark.parametrize("edge_events", [True, False])
def test_a_swallowtail_of_a_hole_is_invalid_although_clockwise(edge_events, monkeypatch):
    # A square hole with a thin notch: a peninsula of the domain 0.05 wide whose tip is a short
    # edge between two right angles. The hole grows and the peninsula goes: its offset turns
    # round into loops that run clockwise like a hole but have winding number -1 (invalid).
    # Without the edge events taken out first the tip itself makes a swallowtail.
    import quadblock.offset.curves as curves

    if not edge_events:
        monkeypatch.setattr(curves, "collapsed_edges", lambda loop, d: np.zeros(len(loop), bool))
    hole = [
        [1, 1],
        [2, 1],
        [2, 2],
        [1.525, 2],
        [1.525, 1.5],
        [1.475, 1.5],
        [1.475, 2],
        [1, 2],
    ]
    data = {"outer": [[0, 0], [3, 0], [3, 3], [0, 3]], "holes": [hole]}
    res, _ = offset_once(domain_of(data), 0.2)
    assert res.chi == 0
    (hole_loop,) = [lp for lp in res.loops if lp.hole]
    assert hole_loop.signed_area == pytest.approx(-(1.4**2))
    assert sorted(n for n in hole_loop.corner_n.tolist() if n != 2) == [3, 3, 3, 3]
    assert res.invalid and not any(v.is_global for v in res.invalid)


# -- global invalid loops: chi per step (the theorem of §6) ------------------------------------


def dumbbell(channel=0.15):
    lo, hi = 0.5 - channel / 2, 0.5 + channel / 2
    return {
        "outer": [
            [0, 0],
            [1, 0],
            [1, lo],
            [1.6, lo],
            [1.6, 0],
            [2.6, 0],
            [2.6, 1],
            [1.6, 1],
            [1.6, hi],
            [1, hi],
            [1, 1],
            [0, 1],
        ]
    }


def chi_jumps(pattern):
    chi = pattern.chi
    return [
        (i, chi[i - 1], chi[i], len(pattern.steps[i].gils))
        for i in range(1, len(chi))
        if chi[i] != chi[i - 1]
    ]


def test_an_outer_loop_that_pinches_makes_one_gil_and_chi_goes_from_1_to_2():
    # Fig. 15b: two squares joined by a channel 0.15 wide; d = 0.05 closes it at step 2.
    found, pattern = offset_singularities(domain_of(dumbbell()), 0.1)
    jumps = chi_jumps(pattern)
    assert jumps[0] == (2, 1, 2, 1)
    assert all(c == 1 for c in pattern.chi[:2])
    (gil,) = pattern.steps[2].gils
    assert len(gil.contacts) == 2
    assert_steps_match_buffer(pattern)
    # Eq. (29) with the +4: four 270-degree corners became two smooth points, dN = 0.
    (t3,) = [c for c in pattern.correspondences if c.kind == "type3"]
    assert sorted(t3.before_n.tolist()) == [3, 3, 3, 3]
    assert t3.delta == 0 and not [s for s in found if s.source == "offset-type3"]


def test_an_outer_loop_meeting_a_hole_makes_one_gil_and_chi_goes_from_0_to_1():
    # Fig. 15c with one contact: a hole close to the right side of a square.
    data = {
        "outer": [[0, 0], [2, 0], [2, 2], [0, 2]],
        "holes": [circle((1.6, 1.0), 0.25, ccw=False)],
    }
    found, pattern = offset_singularities(domain_of(data), 0.1)
    jumps = chi_jumps(pattern)
    assert jumps[0] == (2, 0, 1, 1)
    assert_steps_match_buffer(pattern)
    assert sum(s.index for s in found) == pattern.domain.n_r


def test_a_polygonal_hole_meeting_the_outer_loop_needs_no_singularity():
    hole = [[1.3, 0.8], [1.3, 1.2], [1.85, 1.2], [1.85, 0.8]]
    data = {"outer": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": [hole]}
    _found, pattern = offset_singularities(domain_of(data), 0.1)
    assert chi_jumps(pattern)[0] == (2, 0, 1, 1)
    (t3,) = [c for c in pattern.correspondences if c.kind == "type3"]
    # Two 270-degree corners of the hole (-1 each) into two right angles (+1 each): 0.
    assert sorted(t3.before_n.tolist()) == [3, 3] and sorted(t3.after_n.tolist()) == [1, 1]
    assert t3.delta == 0
    assert_steps_match_buffer(pattern)


def test_a_hole_close_to_two_sides_makes_two_gils_and_chi_goes_from_0_to_2():
    # Fig. 15c: the offset region splits in two.
    _found, pattern = offset_singularities(PLATE_WITH_HOLE.domain(), 0.2)
    jump = chi_jumps(pattern)[0]
    assert jump[1:] == (0, 2, 2)
    assert_steps_match_buffer(pattern)


def test_two_holes_meeting_make_one_gil_and_chi_goes_from_minus_1_to_0():
    # Fig. 15d.
    data = {
        "outer": [[0, 0], [4, 0], [4, 2], [0, 2]],
        "holes": [circle((1.6, 1.0), 0.32, ccw=False), circle((2.4, 1.0), 0.32, ccw=False)],
    }
    _found, pattern = offset_singularities(domain_of(data), 0.1)
    jumps = chi_jumps(pattern)
    assert jumps[0] == (2, -1, 0, 1)
    assert_steps_match_buffer(pattern)


def test_every_step_of_the_canonical_domains_matches_the_buffer():
    for shape in (SQUARE, L_SHAPE, DISC, ANNULUS, PLATE_WITH_HOLE):
        domain = shape.domain()
        _, pattern = offset_singularities(domain, domain.tolerance.diagonal / 20)
        assert_steps_match_buffer(pattern)


def test_offset_loops_remember_where_they_came_from():
    domain = PLATE_WITH_HOLE.domain()
    _, pattern = offset_singularities(domain, 0.2)
    for prev, step in zip(pattern.steps[:-1], pattern.steps[1:], strict=True):
        total = sum(len(lp) for lp in prev.loops)
        for loop in step.loops:
            assert np.all((loop.parent >= 0) & (loop.parent < total))
            assert np.all(loop.origin[:, 0] <= len(domain.holes))
    # Rows of the hole's offsets all come from the hole (loop 1 of the domain).
    circles = [lp for lp in pattern.steps[1].loops if lp.hole]
    assert circles and np.all(circles[0].origin[:, 0] == 1)


def test_offset_loop_curves_round_trip():
    res, _ = offset_once(PLATE_WITH_HOLE.domain(), 0.1)
    for loop in res.loops:
        again = OffsetLoop.from_curves(loop.curves(), loop.origin, loop.hole)
        assert np.allclose(again.start, loop.start) and np.allclose(again.sweep, loop.sweep)
        assert again.signed_area == pytest.approx(loop.signed_area)


# -- regressions: exact ends of sampled runs ---------------------------------------------------

CORPUS = Path(__file__).parent / "corpus"


def corpus_pattern(name: str, index: int, divisor: float):
    """The offset pattern of region ``index`` of a corpus file at h = diagonal / divisor."""
    from quadblock.readers import read

    domain = read(CORPUS / name)[index]
    x0, y0, x1, y1 = domain.bounds
    return domain, offset_singularities(domain, math.hypot(x1 - x0, y1 - y0) / divisor)[1]


def assert_steps_stay_in_the_domain(domain, pattern):
    """No offset region covers a hole of the domain or leaves its bounding box."""
    holes = [Polygon(r) for r in domain.polygon().interiors]
    x0, y0, x1, y1 = domain.bounds
    reach = 2.0 * pattern.distance  # the mitre of a reflex corner pokes out a little
    for step in pattern.steps[1:]:
        for comp in step.components:
            rings = [step.loops[j].sample(1e-3) for j in comp]
            region = Polygon(rings[0], rings[1:]).buffer(0)
            for hole in holes:
                assert region.intersection(hole).area < 1e-4 * hole.area, f"step {step.index}"
            pts = np.concatenate(rings)
            assert np.all(pts >= [x0 - reach, y0 - reach]), f"step {step.index}"
            assert np.all(pts <= [x1 + reach, y1 + reach]), f"step {step.index}"


def test_the_turn_of_an_arc_run_is_the_one_its_sampling_says():
    from quadblock.offset.loops import _arc_turn

    full = 2.0 * math.pi
    # As a rule in [0, 2 pi); a whole turn more for a run that goes round from a point.
    assert _arc_turn(0.3, 0.3) == pytest.approx(0.3)
    assert _arc_turn(0.0, full) == pytest.approx(full)
    assert _arc_turn(full - 0.1, full - 0.1) == pytest.approx(full - 0.1)
    # Ends a hair in the wrong order on a run the sampling saw tiny: backwards, not round.
    assert _arc_turn(-1e-4, 2e-3) == pytest.approx(-1e-4)
    assert _arc_turn(full - 1e-4, 2e-3) == pytest.approx(-1e-4)


@pytest.mark.parametrize(
    "name, index, divisor",
    [("glyph_8.json", 0, 30.0), ("glyph_percent.json", 2, 30.0), ("glyph_ampersand.json", 0, 40.0)],
)
def test_regression_no_offset_loop_goes_round_the_region(name, index, divisor):
    # A tiny arc run just after a smooth join, whose next curve crosses within the sampling
    # error of the join: its exact ends came out in the wrong order, and the run turned by
    # almost a whole turn. Every later offset kept that circle round the hole, and its last
    # shape put four -1 on the hole (glyph '8', the ring of '%'). In the ampersand the run was
    # a side of a lens between nearly tangent arcs, thinner than the sampling resolves.
    domain, pattern = corpus_pattern(name, index, divisor)
    for step in pattern.steps[1:]:
        for loop in step.loops:
            closed = (len(loop) == 1) & loop.is_arc
            assert closed.all() or np.all(np.abs(loop.sweep) < 1.5 * math.pi), f"step {step.index}"
    assert_steps_stay_in_the_domain(domain, pattern)
    assert sum(c.delta for c in pattern.correspondences) == domain.n_r


def test_regression_the_spike_of_a_mitre_out_of_the_region_is_invalid():
    # 'Q' at h = diagonal / 35: the tail's two sides, nearly antiparallel once its end had
    # gone, met 50 units away; the spike ran out of the region through the counter, joined to
    # the valid region at its root, so the piece passed the test of the region before as a
    # whole. Faces are tested one by one now.
    domain, pattern = corpus_pattern("glyph_Q.json", 0, 35.0)
    assert_steps_stay_in_the_domain(domain, pattern)


# -- reflex corners near a full turn, short lines next to arcs ---------------------------------


def notch(angle_deg, depth=2.0):
    """A 4 x 4 square with a V notch from the top: its tip, (2, 4 - depth), is a reflex corner
    of ``angle_deg`` between two lines."""
    dx = depth * math.tan(math.radians(0.5 * (360.0 - angle_deg)))
    return domain_of(
        {"outer": [[0, 0], [4, 0], [4, 4], [2 + dx, 4], [2, 4 - depth], [2 - dx, 4], [0, 4]]}
    )


def test_a_reflex_corner_of_350_degrees_is_mitred_and_its_spike_stays_in_the_domain():
    # Within the mitre limit the paper's mitre is kept (the concave corner "is expanded during
    # the offset", §8): the corner keeps its 350 degrees and n = 4 while its mitre point runs
    # down the bisector 11.5 times as fast as the fronts; the square splits in two where it
    # meets the bottom, and no singularity is needed (as by the medial axis).
    from quadblock.offset.curves import MITRE_LIMIT

    domain = notch(350.0)
    assert 2.0 * math.tan(math.radians(85.0)) < MITRE_LIMIT
    assert sorted(c.n for c in domain.corners) == [1, 1, 1, 1, 1, 1, 4]
    for divisor in (20.0, 40.0, 100.0):
        found, pattern = offset_singularities(domain, domain.tolerance.diagonal / divisor)
        assert sum(s.index for s in found) == domain.n_r == 0 and not found
        (loop,) = pattern.steps[1].loops
        assert loop.rounded is None
        assert np.degrees(loop.corner_angle).max() == pytest.approx(350.0)
        assert 2 in pattern.chi
        assert_steps_stay_in_the_domain(domain, pattern)
        assert_steps_match_buffer(pattern)


def test_past_the_mitre_limit_a_reflex_corner_gets_a_round_join_that_keeps_its_n():
    # 358 degrees: the mitre point would be 57 d away. The offset rounds the corner instead
    # (an arc of radius d about the tip, turning by the corner's turn), and the arc stands for
    # the corner (its n stays 4: eq. 27 gives no type-1 singularity at the tip) step after
    # step while it grows.
    domain = notch(358.0)
    tip = np.array([2.0, 2.0])
    found, pattern = offset_singularities(domain, domain.tolerance.diagonal / 40.0)
    d = pattern.distance
    for step in pattern.steps[1:4]:
        (loop,) = step.loops
        (arc,) = np.flatnonzero(loop.is_rounded)
        assert loop.kind[arc] == ARC and np.allclose(loop.center[arc], tip)
        assert loop.radius[arc] == pytest.approx(step.index * d)
        assert loop.sweep[arc] == pytest.approx(-math.radians(178.0), abs=1e-9)
        # Its joins are smooth; the corner is carried at the first.
        assert np.degrees(loop.corner_angle[[arc, (arc + 1) % len(loop)]]) == pytest.approx(
            [180.0, 180.0], abs=1e-6
        )
        assert math.degrees(loop.carried_angle[arc]) == pytest.approx(358.0, abs=1e-6)
        assert sorted(loop.corner_n.tolist()) == [1, 1, 1, 1, 1, 1, 2, 4]
    assert not [c for c in pattern.correspondences if c.step <= 3 and c.delta != 0]
    assert sum(s.index for s in found) == domain.n_r
    assert_steps_stay_in_the_domain(domain, pattern)
    assert_steps_match_buffer(pattern, join_style="round")


def test_a_short_line_next_to_a_smooth_arc_takes_part_in_the_edge_events():
    # A sharp tip (4.5 degrees) between a long line and a short line that an arc continues
    # smoothly: the short line's end at the tip runs along the bisector, 25 times as fast as
    # the front, and the short line collapses within a step. Left in, it was trimmed back past
    # its start to the mitre point with the long line and ran out of the domain, below it,
    # nearly tangent to the offset arc: the two made a thin loop of the valid orientation that
    # no crossing cut off (the NACA 4415 channel's offsets grew out of the channel that way).
    from quadblock.offset.curves import collapsed_edges

    heading = math.pi - math.radians(4.5)
    p1 = np.array([10.0, 0.0]) + 0.03 * unit(heading)
    centre = p1 + 5.0 * unit(heading - math.pi / 2)
    start = math.degrees(math.atan2(*(p1 - centre)[::-1]))
    end = centre + 5.0 * unit(math.radians(start - 60.0))
    data = {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [10, 0]]},
                {"type": "line", "points": [[10, 0], p1.tolist()]},
                {
                    "type": "arc",
                    "center": centre.tolist(),
                    "radius": 5.0,
                    "start_deg": start,
                    "sweep_deg": -60.0,
                },
                {"type": "line", "points": [end.tolist(), [0, end[1]]]},
                {"type": "line", "points": [[0, end[1]], [0, 0]]},
            ]
        }
    }
    domain = domain_of(data)
    (loop,) = loops_of_domain(domain, domain.tolerance.sample)
    assert loop.kind.tolist() == [LINE, LINE, ARC, LINE, LINE]
    assert collapsed_edges(loop, 0.02).tolist() == [False, True, False, False, False]
    raw = raw_offset(loop, 0.02, domain.tolerance.merge)
    assert raw.proper and np.all(raw.start[:, 1] > 0.0)
    for divisor in (20.0, 100.0):
        found, pattern = offset_singularities(domain, domain.tolerance.diagonal / divisor)
        assert sum(s.index for s in found) == domain.n_r
        assert_steps_stay_in_the_domain(domain, pattern)


def unit(angle):
    return np.array([math.cos(angle), math.sin(angle)])


@pytest.mark.parametrize("divisor", [40.0, 100.0])
def test_regression_the_naca_4415_channel_offsets_stay_in_the_channel(divisor):
    # At h = diagonal / 100 the offsets never finished ("still offsetting after 209 steps"):
    # the mitre spike of the 340-degree trailing edge crossed the channel to the walls, which
    # left a 4.5-degree tip between the lower wall's front and the airfoil's, where the
    # trailing edge's short line, next to the biarcs of the lower surface, was trimmed back
    # past its start out of the region; the region then grew out of the channel.
    domain, pattern = corpus_pattern("naca4415_channel_bezier.json", 0, divisor)
    assert_steps_stay_in_the_domain(domain, pattern)
    assert sum(c.delta for c in pattern.correspondences) == domain.n_r


def test_the_two_crossings_of_a_thin_lens_go_to_the_corners_that_turn_their_way():
    # Two circles that cross in a lens thinner than the sampling: the sampled corners of both
    # crossings can lie nearer one exact crossing. Of the two, the corner turning the way
    # the sampled one turns is the right one (two supports cross the opposite ways round).
    from types import SimpleNamespace

    from quadblock.offset.curves import cross2, rot90
    from quadblock.offset.loops import _refine

    rows = SimpleNamespace(
        kind=np.array([ARC, ARC]),
        start=np.zeros((2, 2)),
        direction=np.zeros((2, 2)),
        center=np.array([[0.0, 0.0], [0.0, 1.999]]),
        rho=np.array([1.0, 1.0]),
        sweep=np.array([-1.0, 1.0]),
    )
    y = 1.999 / 2.0
    left, right = np.array([[-math.sqrt(1.0 - y * y), y], [math.sqrt(1.0 - y * y), y]])

    def turn_at(c):
        tp, tq = (np.sign(rows.sweep[j]) * rot90(c - rows.center[j]) for j in (0, 1))
        return math.copysign(1.0, float(cross2(tp, tq)))

    assert turn_at(left) == -turn_at(right)
    guess = 0.8 * right + 0.2 * left  # nearer the right crossing
    assert np.allclose(_refine(rows, 0, 1, guess, 1.0), right)  # no turn known: the nearest
    for turn in (1.0, -1.0):
        want = left if turn_at(left) == turn else right
        assert np.allclose(_refine(rows, 0, 1, guess, 1.0, turn), want)


def test_regression_a_line_trimmed_past_its_ends_next_to_an_arc_is_dropped():
    # arc-star+holes 68: a line between a 27 deg convex corner (to a line) and a concave join
    # to an arc shrinks to nothing within one step, which collapsed_edges (lines between
    # lines) does not follow. Its offset came out reversed without crossing a neighbour, so
    # no invalid loop cut it off; offset to the wrong side ever after, it made the region
    # grow out of the domain until "still offsetting after 69 steps".
    (domain,) = domains_from_dict(generated_shape("arc-star+holes", 68))
    pattern = offset_singularities(domain, domain.tolerance.diagonal / 30)[1]
    for step in pattern.steps[1:]:
        for loop in step.loops:
            line = ~loop.is_arc
            advance = np.einsum("ij,ij->i", loop.end - loop.start, loop.start_tangent)
            assert np.all(advance[line] > -1e-9), f"step {step.index}: a reversed line"
    assert_steps_stay_in_the_domain(domain, pattern)
    assert sum(c.delta for c in pattern.correspondences) == domain.n_r
