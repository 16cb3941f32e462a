"""SVG as a renderer fills it (issue 13) and with strict numbers (issue 19).

Areas of files that read are checked against an independent flattening: shapely's own
buffers and boolean operations, or matplotlib's nonzero point-in-path test on a grid.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from quadblock.errors import InputError, InvalidGeometryError, QuadblockWarning
from quadblock.readers import read


def _svg(tmp_path: Path, body: str, attributes: str = "", name: str = "fill.svg") -> Path:
    path = tmp_path / name
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" {attributes}>{body}</svg>')
    return path


def _area(path: Path, **options) -> float:
    return sum(d.area for d in read(path, **options))


def _circle(cx: float, r: float) -> str:
    return f"M {cx - r} 0 a {r} {r} 0 1 0 {2 * r} 0 a {r} {r} 0 1 0 {-2 * r} 0 Z"


# -- implicit closes ----------------------------------------------------------------------------


@pytest.mark.parametrize("gap", [1e-3, 0.4])
def test_subpath_that_misses_its_start_is_closed_by_a_straight_segment(tmp_path, gap):
    path = _svg(tmp_path, f'<path d="M 0 0 L 20 0 L 20 20 L 0 20 L 0 {gap}"/>')
    expected = shapely.Polygon([(0, 0), (20, 0), (20, 20), (0, 20), (0, gap)]).area
    assert _area(path) == pytest.approx(expected, rel=1e-3)


def test_open_filled_path_without_z_is_closed(tmp_path):
    path = _svg(tmp_path, '<path d="M 0 0 L 4 0 L 4 3"/>')
    (domain,) = read(path)
    assert domain.area == pytest.approx(6.0)
    assert len(domain.outer.curves) == 3


def test_open_curve_is_closed_by_a_line_and_keeps_its_bezier(tmp_path):
    path = _svg(tmp_path, '<path d="M 0 0 C 0 10 10 10 10 0"/>')
    (domain,) = read(path)
    assert sorted(c.kind for c in domain.outer.curves) == ["bezier", "line"]
    # Between the cubic and its chord: the area of a fine flattening (exactly 60).
    t = np.linspace(0, 1, 4001)
    b = np.stack([30 * t**2 * (1 - t) + 10 * t**3, 30 * t * (1 - t)], 1)
    assert domain.area == pytest.approx(shapely.Polygon(b).area, rel=1e-3)


# -- fill rules ---------------------------------------------------------------------------------


def test_same_direction_square_inside_a_square_is_no_hole_under_nonzero(tmp_path):
    d = "M 0 0 H 4 V 4 H 0 Z M 1 1 H 3 V 3 H 1 Z"
    (domain,) = read(_svg(tmp_path, f'<path d="{d}"/>'))
    assert not domain.holes and domain.area == pytest.approx(16.0)


def test_same_direction_square_inside_a_square_is_a_hole_under_evenodd(tmp_path):
    d = "M 0 0 H 4 V 4 H 0 Z M 1 1 H 3 V 3 H 1 Z"
    (domain,) = read(_svg(tmp_path, f'<path fill-rule="evenodd" d="{d}"/>'))
    assert len(domain.holes) == 1 and domain.area == pytest.approx(12.0)


def test_opposite_direction_square_is_a_hole_under_nonzero(tmp_path):
    d = "M 0 0 H 4 V 4 H 0 Z M 1 1 V 3 H 3 V 1 Z"
    (domain,) = read(_svg(tmp_path, f'<path d="{d}"/>'))
    assert len(domain.holes) == 1 and domain.area == pytest.approx(12.0)


def test_fill_rule_is_inherited_through_groups_and_css(tmp_path):
    d = "M 0 0 H 4 V 4 H 0 Z M 1 1 H 3 V 3 H 1 Z"
    group = _svg(tmp_path, f'<g fill-rule="evenodd"><path d="{d}"/></g>', name="g.svg")
    css = _svg(
        tmp_path,
        f'<style>.eo {{ fill-rule: evenodd }}</style><path class="eo" d="{d}"/>',
        name="c.svg",
    )
    assert _area(group) == pytest.approx(12.0)
    assert _area(css) == pytest.approx(12.0)


def _pentagram(radius: float = 10.0) -> list[tuple[float, float]]:
    return [
        (
            radius * math.cos(math.pi / 2 + k * 4 * math.pi / 5),
            radius * math.sin(math.pi / 2 + k * 4 * math.pi / 5),
        )
        for k in range(5)
    ]


def _star_outline(radius: float = 10.0):
    """The pentagram's nonzero region as a simple 10-gon: tips and inner pentagon."""
    inner = radius * math.cos(2 * math.pi / 5) / math.cos(math.pi / 5)
    return shapely.Polygon(
        [
            ((radius, inner)[k % 2] * math.cos(math.pi / 2 + k * math.pi / 5),
             (radius, inner)[k % 2] * math.sin(math.pi / 2 + k * math.pi / 5))
            for k in range(10)
        ]
    )  # fmt: skip


def _evenodd_area_on_a_grid(points, n: int = 1200) -> float:
    """matplotlib's point-in-path test (even-odd) on a grid: an independent estimate."""
    from matplotlib.path import Path as MplPath

    pts = np.asarray(points)
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    xs = np.linspace(x0, x1, n)
    ys = np.linspace(y0, y1, n)
    grid = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    inside = MplPath(np.vstack([pts, pts[:1]]), closed=True).contains_points(grid)
    return inside.mean() * (x1 - x0) * (y1 - y0)


def test_self_crossing_star_under_nonzero_is_the_whole_star(tmp_path):
    points = _pentagram()
    d = "M " + " L ".join(f"{x:.9f} {y:.9f}" for x, y in points) + " Z"
    (domain,) = read(_svg(tmp_path, f'<path d="{d}"/>'))
    assert not domain.holes
    assert len(domain.outer.curves) == 10
    assert domain.area == pytest.approx(_star_outline().area, rel=1e-6)
    # The even-odd region lacks the inner pentagon: the two rules really differ here.
    assert _evenodd_area_on_a_grid(points) < 0.75 * domain.area


@pytest.mark.parametrize("rule", ["nonzero", "evenodd"])
def test_bow_tie_paints_two_triangles_read_as_two_domains(tmp_path, rule):
    # The two triangles meet at the crossing (1, -1): each is a region of its own. Under
    # evenodd every crossing pinches so; under nonzero only opposite windings.
    path = _svg(tmp_path, f'<polygon fill-rule="{rule}" points="0,0 2,2 2,0 0,2"/>')
    domains = read(path)
    assert [d.area for d in domains] == pytest.approx([1.0, 1.0])
    assert all(len(d.outer.curves) == 3 and not d.holes for d in domains)
    tips = {(round(c.point[0], 9), round(c.point[1], 9)) for d in domains for c in d.corners}
    assert (1.0, -1.0) in tips


def test_overlapping_circles_under_nonzero_are_their_union_with_exact_arcs(tmp_path):
    path = _svg(tmp_path, f'<path d="{_circle(0, 5)} {_circle(3, 5)}"/>')
    (domain,) = read(path)
    assert [c.kind for c in domain.outer.curves] == ["arc"] * 4
    union = (
        shapely.Point(0, 0)
        .buffer(5, quad_segs=2048)
        .union(shapely.Point(3, 0).buffer(5, quad_segs=2048))
    )
    assert domain.area == pytest.approx(union.area, rel=1e-5)
    # The pieces meet exactly at the circles' crossings (1.5, +-sqrt(25 - 2.25)).
    corners = sorted((round(c.point[0], 9), round(abs(c.point[1]), 9)) for c in domain.corners)
    assert corners == [(1.5, round(math.sqrt(22.75), 9))] * 2


def test_overlapping_cubic_and_square_keep_their_bezier_pieces(tmp_path):
    d = "M 0 0 C 0 8 8 8 8 0 Z M 2 -2 V 7 H 6 V -2 Z"  # both counter-clockwise on screen
    (domain,) = read(_svg(tmp_path, f'<path d="{d}"/>'))
    kinds = [c.kind for c in domain.outer.curves]
    assert kinds.count("bezier") == 2  # the cubic split at the square's two sides
    t = np.linspace(0, 1, 4001)
    cubic = np.stack([24 * t**2 * (1 - t) + 8 * t**3, 24 * t * (1 - t)], 1)
    expected = shapely.Polygon(cubic).union(shapely.box(2, -2, 6, 7)).area  # in SVG axes
    assert domain.area == pytest.approx(expected, rel=1e-3)


def test_evenodd_crossing_circles_are_two_crescents_with_exact_arcs(tmp_path):
    # The lens where the circles overlap is unpainted: the crescents meet at its two tips.
    path = _svg(tmp_path, f'<path fill-rule="evenodd" d="{_circle(0, 5)} {_circle(3, 5)}"/>')
    domains = read(path)
    assert len(domains) == 2
    assert all({c.kind for c in d.outer.curves} == {"arc"} and not d.holes for d in domains)
    a, b = (shapely.Point(x, 0).buffer(5, quad_segs=2048) for x in (0, 3))
    assert sum(d.area for d in domains) == pytest.approx(a.symmetric_difference(b).area, rel=1e-5)


def test_strokes_are_ignored_with_a_note(tmp_path):
    path = _svg(tmp_path, '<rect width="4" height="2" stroke="black" stroke-width="0.5"/>')
    with pytest.warns(QuadblockWarning, match=r"1 element\(s\) have a stroke"):
        assert _area(path) == pytest.approx(8.0)


# -- units and <use> ----------------------------------------------------------------------------


def test_em_sized_root_like_bootstrap_icons(tmp_path):
    body = '<path d="M 0 0 H 10 V 10 H 0 Z"/>'
    path = _svg(tmp_path, body, 'width="1em" height="1em" viewBox="0 0 16 16"')
    assert _area(path) == pytest.approx(100.0)


@pytest.mark.parametrize(
    ("width", "expected"),
    [("2em", 32.0), ("2ex", 16.0), ("12px", 12.0), ("25.4mm", 96.0), ("50%", 50.0), ("1in", 96.0)],
)
def test_css_lengths_are_user_units(tmp_path, width, expected):
    path = _svg(tmp_path, f'<rect width="{width}" height="1"/>', 'viewBox="0 0 100 100"')
    assert _area(path) == pytest.approx(expected)


def test_em_follows_the_font_size_in_force(tmp_path):
    path = _svg(tmp_path, '<g font-size="10px"><rect width="3em" height="1"/></g>')
    assert _area(path) == pytest.approx(30.0)


def test_use_and_symbol_place_copies(tmp_path):
    body = (
        '<defs><symbol id="s"><rect width="2" height="1"/></symbol></defs>'
        '<use href="#s" x="0"/><use href="#s" x="10"/><use href="#s" x="20" y="5"/>'
    )
    domains = read(_svg(tmp_path, body))
    assert len(domains) == 3 and sum(d.area for d in domains) == pytest.approx(6.0)


def test_use_fan_out_past_the_limit_is_refused_before_the_work(tmp_path):
    body = '<defs><rect id="l0" width="1" height="1"/>'
    for k in range(1, 13):
        body += f'<g id="l{k}">' + "".join(f'<use href="#l{k - 1}"/>' for _ in range(4)) + "</g>"
    body += '</defs><use href="#l12"/>'
    with pytest.raises(InputError, match="max_expansion="):
        read(_svg(tmp_path, body))


def test_recursive_use_is_refused_in_one_line(tmp_path):
    body = '<g id="a"><use href="#b"/></g><g id="b"><use href="#a"/></g>'
    with pytest.raises(
        InvalidGeometryError, match=r"refers to itself \(#(a|b) -> #(a|b) -> #(a|b)\)"
    ):
        read(_svg(tmp_path, body))


def test_nesting_past_the_depth_limit_is_refused(tmp_path):
    body = "<g>" * 2000 + '<rect width="1" height="1"/>' + "</g>" * 2000
    with pytest.raises(InputError, match="max_depth="):
        read(_svg(tmp_path, body))


# -- strict numbers (issue 19.3) ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ('<polygon points="0,0 NaN,0 1,1 0,1"/>', r"<polygon> 1, attribute points: 'NaN' is not"),
        ('<polygon points="0,0 inf,0 1,1 0,1"/>', r"<polygon> 1, attribute points: 'inf' is not"),
        (
            '<polygon points="0,0 1,0 1,1 0"/>',
            r"attribute points: an odd number of coordinates \(7\)",
        ),
        (
            '<g transform="scale(nan)"><rect width="1" height="1"/></g>',
            r"<g> 1, attribute transform",
        ),
        (
            '<rect transform="matrix(1 2 2 4 0 0)" width="1" height="1"/>',
            r"matrix\(1 2 2 4 0 0\) is singular",
        ),
        ('<rect transform="skewX(90)" width="1" height="1"/>', r"skewX\(90\) is singular"),
        ('<rect x="0" width="-1" height="1"/>', r"<rect> 1, attribute width: negative width -1"),
        ('<circle r="-2"/>', r"<circle> 1, attribute r: negative r -2"),
        (
            '<path id="p" d="M 0 0 L 1 0 L 1 1 Z X 3"/>',
            r"path 'p', attribute d: unexpected 'X' after 'Z'",
        ),
        ('<path d="M 0 0 L 1 0 1"/>', r"attribute d: 'L' needs 2 numbers, found the end"),
        ('<path d="M 0 0 A 1 1 0 2 0 1 1 Z"/>', r"the arc flag 1 of 'A' must be 0 or 1"),
        ('<path d="L 0 0 1 1 0 1"/>', r"the path starts with 'L', not M"),
        ('<path d="M 0 0 L 1e999 0 L 1 1 Z"/>', r"1e999 is beyond the range of numbers"),
        ('<rect width="1e" height="1"/>', r"attribute width: '1e' is not a length"),
    ],
)
def test_numeric_garbage_is_an_input_error_naming_element_and_attribute(tmp_path, body, message):
    with pytest.raises(InvalidGeometryError, match=message) as info:
        read(_svg(tmp_path, body))
    assert "\n" not in str(info.value)


def test_compact_arc_flags_are_read(tmp_path):
    # "a1 1 0 00 2 0": flags written without separators, as minifiers do.
    path = _svg(tmp_path, '<path d="M0 0a1 1 0 00 2 0a1 1 0 00-2 0z"/>')
    assert _area(path) == pytest.approx(math.pi, rel=1e-9)


def test_bspline_cut_by_a_crossing_keeps_exact_bspline_pieces():
    # No SVG command draws a B-spline; the fill resolution is generic over curves, and a
    # B-spline cut by a crossing must come back as B-spline pieces (knot insertion), not as
    # the flattened polyline between the crossings.
    from quadblock.geometry.curves import BSplineCurve, LineSegment
    from quadblock.geometry.domain import Loop
    from quadblock.readers.svg_fill import painted_loops
    from quadblock.tolerance import Tolerance

    # Both clockwise, so that under nonzero their overlap is painted and the region is the union.
    arch = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [0, 6], [4, 9], [8, 6], [8, 0]])
    loops = [
        Loop((arch, LineSegment((8, 0), (0, 0))), ("arch", "base")),
        Loop(
            tuple(
                LineSegment(a, b)
                for a, b in [
                    ((2, -2), (2, 9)),
                    ((2, 9), (6, 9)),
                    ((6, 9), (6, -2)),
                    ((6, -2), (2, -2)),
                ]
            ),
            ("box",) * 4,
        ),
    ]
    (loop,) = painted_loops(loops, "nonzero", Tolerance(12.0), "path")
    kinds = [c.kind for c in loop.curves]
    assert kinds.count("bspline") == 2 and kinds.count("line") == 8  # arch split at x=2, x=6
    samples = arch.point(np.linspace(0, 1, 8001))
    expected = shapely.Polygon(samples).union(shapely.box(2, -2, 6, 9)).area
    assert abs(loop.signed_area) == pytest.approx(expected, rel=1e-3)
