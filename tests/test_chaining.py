"""Chaining and validation on whole arrays (issue 13's 100,000-entity DXF): the same loops,
orientation, nesting and first error as curve by curve, on drawings made here."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from quadblock.errors import InvalidGeometryError
from quadblock.geometry.build import domains_from_loops, polygon_loop
from quadblock.geometry.chaining import chain_loops
from quadblock.geometry.curves import CircularArc, LineSegment
from quadblock.geometry.domain import Loop, interior_angle, interior_angles, signed_area


def _polygon(cx: float, cy: float, sides: int, radius: float = 1.0) -> list[tuple]:
    return [
        (
            cx + radius * math.cos(2 * math.pi * k / sides),
            cy + radius * math.sin(2 * math.pi * k / sides),
        )
        for k in range(sides)
    ]


def test_many_makes_the_segments_the_constructor_makes():
    starts, ends = [(0, 0), (1, 2)], [(3, 4), (-1, 0.5)]
    made = LineSegment.many(starts, ends)
    for segment, p0, p1 in zip(made, starts, ends, strict=True):
        one = LineSegment(p0, p1)
        assert segment.p0.tolist() == one.p0.tolist() and segment.p1.tolist() == one.p1.tolist()
        assert segment.length == one.length and not segment.p0.flags.writeable
    with pytest.raises(ValueError, match="2 starts but 1 ends"):
        LineSegment.many(starts, ends[:1])


def test_shuffled_and_reversed_lines_chain_into_the_polygons_they_draw():
    rng = random.Random(3)
    polygons = [_polygon(3 * i, 3 * j, rng.randint(3, 8)) for i in range(6) for j in range(5)]
    pieces = []
    for k, points in enumerate(polygons):
        for m in range(len(points)):
            a, b = points[m], points[(m + 1) % len(points)]
            pieces.append((b, a, k) if rng.random() < 0.5 else (a, b, k))
    rng.shuffle(pieces)
    curves = [LineSegment(a, b) for a, b, _ in pieces]
    chaining = chain_loops(curves, [str(k) for *_, k in pieces], ["s"] * len(pieces), radius=1e-9)
    assert not chaining.left_out and len(chaining.loops) == len(polygons)
    for loop in chaining.loops:
        (polygon,) = set(loop.names)  # a loop holds the sides of one polygon only
        expected = abs(signed_area(polygons[int(polygon)]))
        assert abs(loop.signed_area) == pytest.approx(expected, rel=1e-12)
        ends = np.array([(c.p0, c.p1) for c in loop.curves])
        assert np.array_equal(ends[:, 1], np.roll(ends[:, 0], -1, axis=0))  # joined end to end


def test_a_dangling_line_is_left_out_and_the_message_names_it():
    corners = _polygon(0, 0, 4)
    square = [LineSegment(corners[k - 1], corners[k]) for k in range(4)]
    dangling = LineSegment((1, 0), (3, 0))  # from a corner of the square outwards
    chaining = chain_loops(
        [*square, dangling], [None] * 5, ["side"] * 4 + ["the axis"], radius=1e-9
    )
    assert chaining.left_out == (4,) and len(chaining.loops) == 1
    assert chaining.message.startswith("open chain: the axis ends at (3, 0)")


def test_a_small_gap_between_an_arc_and_a_line_is_bridged_by_moving_the_line():
    arc = CircularArc((0, 0), 1.0, 0.0, math.pi)  # (1, 0) round to (-1, 0)
    line = LineSegment((-1, 1e-7), (1, 0))  # starts 1e-7 off the arc's end
    (loop,) = chain_loops([arc, line], [None, None], ["arc", "line"], radius=1e-6).loops
    assert [c.kind for c in loop.curves] == ["arc", "line"]
    assert np.allclose(loop.curves[1].p0, arc.end, atol=1e-15)


def test_nested_squares_alternate_between_regions_and_holes():
    loops = [
        polygon_loop(_polygon(0, 0, 4, radius=float(r)), f"square {r}") for r in range(12, 0, -1)
    ]
    domains = domains_from_loops(loops)
    assert len(domains) == 6 and all(len(d.holes) == 1 for d in domains)
    for d in domains:
        assert d.outer.signed_area > 0 and d.holes[0].signed_area < 0
        outer, hole = (int(lp.label.split()[1]) for lp in d.loops)
        assert hole == outer - 1
        assert d.area == pytest.approx(2 * outer**2 - 2 * hole**2)


def test_holes_turn_clockwise_with_their_names_reversed():
    outer = polygon_loop([(0, 0), (10, 0), (10, 10), (0, 10)], "outer")
    hole = polygon_loop([(2, 2), (4, 2), (4, 4), (2, 4)], "hole", names=["a", "b", "c", "d"])
    (domain,) = domains_from_loops([outer, hole])
    turned = domain.holes[0]
    assert turned.signed_area == pytest.approx(-4.0)
    assert turned.names == ("d", "c", "b", "a")
    assert [c.p0.tolist() for c in turned.curves] == [[2, 2], [2, 4], [4, 4], [4, 2]]


def test_joins_hold_every_join_and_the_corners_are_the_sharp_ones():
    # A slot: two lines and two half circles, tangent where they meet, and a square hole.
    slot = Loop(
        (
            LineSegment((0, -1), (4, -1)),
            CircularArc((4, 0), 1.0, -math.pi / 2, math.pi),
            LineSegment((4, 1), (0, 1)),
            CircularArc((0, 0), 1.0, math.pi / 2, math.pi),
        )
    )
    hole = polygon_loop([(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)])
    (domain,) = domains_from_loops([slot, hole])
    joins = domain.joins
    assert len(joins.angle) == 8 and joins.corner.tolist() == [False] * 4 + [True] * 4
    assert joins.angle[:4] == pytest.approx([math.pi] * 4)
    assert [domain.corner_at(k) for k in range(4, 8)] == list(domain.corners)
    assert all(c.loop == 1 and c.angle == pytest.approx(1.5 * math.pi) for c in domain.corners)


def test_the_first_loop_in_order_with_a_bad_curve_or_no_curve_is_named():
    good = polygon_loop([(0, 0), (1, 0), (1, 1)], "good")
    huge = polygon_loop([(5, 5), (6, 5), (6, 1e200)], "huge")
    empty = Loop((), (), "empty")
    with pytest.raises(InvalidGeometryError, match=r"^huge, curve 2: coordinates of magnitude"):
        domains_from_loops([good, huge, empty])
    with pytest.raises(InvalidGeometryError, match=r"^empty has no curves"):
        domains_from_loops([good, empty, huge])


def test_a_loop_whose_chain_does_not_close_is_named_among_loops_that_do():
    good = polygon_loop([(0, 0), (1, 0), (1, 1)], "good")
    broken = Loop(
        (LineSegment((5, 5), (6, 5)), LineSegment((6, 5), (6, 6)), LineSegment((6, 6), (5, 5.5))),
        (),
        "broken",
    )
    with pytest.raises(InvalidGeometryError, match=r"^broken does not close: curve 3 ends at"):
        domains_from_loops([good, broken])


def test_interior_angles_are_the_scalar_ones_to_the_bit():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(2, 20_000, 2))
    a /= np.hypot(*a.T)[:, None]
    b /= np.hypot(*b.T)[:, None]
    one_by_one = [interior_angle(x, y) for x, y in zip(a, b, strict=True)]
    assert interior_angles(a, b).tolist() == one_by_one
