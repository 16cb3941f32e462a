"""The SVG reader: every canonical shape, every path command, shapes, transforms, bad files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from svgelements import Matrix

from canonical import CANONICAL, PLATE_WITH_HOLE, assert_same_domain
from quadblock.errors import InvalidGeometryError, ReadError
from quadblock.geometry.curves import BezierCurve, CircularArc, EllipticalArc, LineSegment
from quadblock.readers import read

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "plate_with_hole.svg"


# -- writing SVG ------------------------------------------------------------------------------
def svg_document(body: str, attributes: str = "") -> str:
    return f'<svg xmlns="http://www.w3.org/2000/svg" {attributes}>\n{body}\n</svg>\n'


def write_svg(tmp_path: Path, body: str, attributes: str = "", name: str = "shape.svg") -> Path:
    path = tmp_path / name
    path.write_text(svg_document(body, attributes), encoding="utf-8")
    return path


def _xy(p) -> str:
    # SVG's y axis points down and the reader turns it up: write -y to read back y.
    return f"{float(p[0]):.17g},{-float(p[1]):.17g}"


def _ellipse_point(center, major, ratio, u):
    minor = ratio * np.array([-major[1], major[0]])
    return np.asarray(center) + math.cos(u) * np.asarray(major) + math.sin(u) * minor


def _arc_commands(center, major, ratio, start, sweep) -> list[str]:
    """``A`` commands for an elliptical arc (``ratio`` 1: a circle) from parameter ``start``."""
    major = np.asarray(major, dtype=float)
    rx, ry = float(np.hypot(*major)), abs(ratio) * float(np.hypot(*major))
    rotation = -math.degrees(math.atan2(major[1], major[0]))
    # Counter-clockwise in math axes is the negative angle direction once y is negated.
    flag = 0 if sweep * ratio > 0 else 1
    pieces = 2 if abs(sweep) > math.pi else 1  # one A command cannot draw a whole ellipse
    out = []
    for k in range(1, pieces + 1):
        end = _ellipse_point(center, major, ratio, start + sweep * k / pieces)
        large = 1 if abs(sweep) / pieces > math.pi else 0
        out.append(f"A {rx:.17g},{ry:.17g} {rotation:.17g} {large} {flag} {_xy(end)}")
    return out


def _curve_start(curve: dict):
    kind = curve["type"]
    if kind in ("line", "bezier"):
        return curve["points"][0]
    if kind in ("arc", "circle"):
        a = math.radians(curve.get("start_deg", 0.0))
        return np.asarray(curve["center"]) + curve["radius"] * np.array([math.cos(a), math.sin(a)])
    return _ellipse_point(
        curve["center"], curve["major_axis"], curve["ratio"], math.radians(curve["start_deg"])
    )


def _curve_commands(curve: dict) -> list[str]:
    kind = curve["type"]
    if kind == "line":
        return [f"L {_xy(curve['points'][1])}"]
    if kind == "bezier":
        letter = {3: "Q", 4: "C"}[len(curve["points"])]
        return [f"{letter} " + " ".join(_xy(p) for p in curve["points"][1:])]
    if kind == "arc":
        r = curve["radius"]
        start, sweep = math.radians(curve["start_deg"]), math.radians(curve["sweep_deg"])
        return _arc_commands(curve["center"], [r, 0.0], 1.0, start, sweep)
    if kind == "circle":
        sweep = 2 * math.pi if curve.get("ccw", True) else -2 * math.pi
        start = math.radians(curve.get("start_deg", 0.0))
        return _arc_commands(curve["center"], [curve["radius"], 0.0], 1.0, start, sweep)
    if kind == "elliptical_arc":
        start, sweep = math.radians(curve["start_deg"]), math.radians(curve["sweep_deg"])
        return _arc_commands(curve["center"], curve["major_axis"], curve["ratio"], start, sweep)
    raise NotImplementedError(kind)


def _loop_points(loop):
    if isinstance(loop, list):
        return loop
    if "polygon" in loop:
        return loop["polygon"]
    return None


def loop_path_data(loop) -> str:
    """A loop of the JSON schema as one closed subpath."""
    points = _loop_points(loop)
    if points is not None:
        return "M " + " L ".join(_xy(p) for p in points) + " Z"
    curves = loop["curves"]
    commands = [f"M {_xy(_curve_start(curves[0]))}"]
    for curve in curves:
        commands.extend(_curve_commands(curve))
    return " ".join([*commands, "Z"])


def loop_element(loop, element_id: str, fill: str = "") -> str:
    """A loop as the SVG element a person would draw: <polygon>, <circle> or <path>."""
    points = _loop_points(loop)
    paint = f' fill="{fill}"' if fill else ""
    if points is not None:
        return f'<polygon id="{element_id}"{paint} points="{" ".join(_xy(p) for p in points)}"/>'
    curves = loop["curves"]
    if len(curves) == 1 and curves[0]["type"] == "circle":
        (cx, cy), r = curves[0]["center"], curves[0]["radius"]
        return f'<circle id="{element_id}"{paint} cx="{cx:.17g}" cy="{-cy:.17g}" r="{r:.17g}"/>'
    return f'<path id="{element_id}"{paint} d="{loop_path_data(loop)}"/>'


def shape_to_svg(data: dict, style: str = "elements") -> str:
    """A canonical shape's JSON dict as SVG text: one element per loop (the holes painted
    white over the outer one, as a renderer shows holes), or one evenodd path."""
    loops = [data["outer"], *data.get("holes", [])]
    if style == "elements":
        body = "\n".join(
            loop_element(loop, f"loop{k}", "#fff" if k else "") for k, loop in enumerate(loops)
        )
    else:
        d = " ".join(loop_path_data(loop) for loop in loops)
        body = f'<path id="shape" fill-rule="evenodd" d="{d}"/>'
    return svg_document(body)


def read_one(path: Path):
    domains = read(path)
    assert len(domains) == 1
    return domains[0]


def read_body(tmp_path: Path, body: str, attributes: str = ""):
    return read_one(write_svg(tmp_path, body, attributes))


# -- canonical shapes -------------------------------------------------------------------------
@pytest.mark.parametrize("style", ["elements", "one_path"])
@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_canonical_shapes_read_back(tmp_path, shape, style):
    path = tmp_path / f"{shape.name}.svg"
    path.write_text(shape_to_svg(shape.data, style), encoding="utf-8")
    domain = read_one(path)
    assert_same_domain(domain, shape.domain())
    assert domain.chi == shape.chi
    assert domain.n_r == shape.n_r
    assert len(domain.corners) == shape.corners


def test_canonical_circles_stay_one_circular_arc(tmp_path):
    path = tmp_path / "annulus.svg"
    annulus = next(s for s in CANONICAL if s.name == "annulus")
    path.write_text(shape_to_svg(annulus.data), encoding="utf-8")
    domain = read_one(path)
    for loop in domain.loops:
        (curve,) = loop.curves
        assert isinstance(curve, CircularArc) and curve.is_closed


# -- path commands ----------------------------------------------------------------------------
def _bezier(domain, degree):
    found = [c for c in domain.outer.curves if isinstance(c, BezierCurve) and c.degree == degree]
    return found


def _same_points(curve: BezierCurve, svg_points) -> bool:
    wanted = np.array([[x, -y] for x, y in svg_points], dtype=float)
    return np.allclose(curve.control_points, wanted) or np.allclose(
        curve.control_points, wanted[::-1]
    )


def _check_lines(domain):
    assert all(isinstance(c, LineSegment) for c in domain.outer.curves)
    assert len(domain.outer.curves) == 4
    assert domain.area == pytest.approx(2.0)
    assert domain.bounds == pytest.approx((1.0, -2.0, 3.0, -1.0))
    assert len(domain.corners) == 4


def _check_cubic(domain):
    (curve,) = _bezier(domain, 3)
    assert _same_points(curve, [(2, 0), (3, 0), (3, 2), (2, 2)])
    assert domain.n_r == -2 and len(domain.corners) == 2


def _check_smooth_cubic(domain):
    first, second = sorted(_bezier(domain, 3), key=lambda c: c.control_points[:, 0].min())
    assert _same_points(first, [(0, 0), (1, -1), (2, -1), (3, 0)])
    # S reflects the previous second control point (2, -1) about (3, 0).
    assert _same_points(second, [(3, 0), (4, 1), (5, 1), (6, 0)])


def _check_quadratic(domain):
    first, second = sorted(_bezier(domain, 2), key=lambda c: c.control_points[:, 0].min())
    assert _same_points(first, [(0, 0), (1, -1), (2, 0)])
    # T reflects the previous control point (1, -1) about (2, 0).
    assert _same_points(second, [(2, 0), (3, 1), (4, 0)])


def _check_circular_arc(domain):
    (arc,) = [c for c in domain.outer.curves if c.kind == "arc"]
    assert isinstance(arc, CircularArc)
    assert arc.center == pytest.approx([2.0, -1.0])
    assert arc.radius == pytest.approx(1.0)
    assert abs(arc.sweep) == pytest.approx(math.pi)
    assert domain.area == pytest.approx(4.0 + math.pi / 2, rel=1e-4)
    # The arc leaves and meets the lines tangentially: only the two left corners remain.
    assert len(domain.corners) == 2 and domain.n_r == -2


def _check_elliptical_arc(domain):
    (arc,) = [c for c in domain.outer.curves if c.kind == "elliptical_arc"]
    assert isinstance(arc, EllipticalArc)
    assert float(np.hypot(*arc.major_axis)) == pytest.approx(2.0)
    assert abs(arc.ratio) == pytest.approx(0.5)
    # The major axis is rotated by 30 degrees in SVG, -30 degrees once y is turned up.
    angle = math.degrees(math.atan2(arc.major_axis[1], arc.major_axis[0])) % 180.0
    assert angle == pytest.approx(150.0)
    ends = {tuple(np.round(p, 9)) for p in (arc.start, arc.end)}
    assert ends == {(0.0, 0.0), (3.0, -1.0)}


PATH_COMMANDS = {
    "L": (
        "M 1 1 L 3 1 L 3 2 L 1 2 Z",
        "m 1 1 l 2 0 l 0 1 l -2 0 z",
        _check_lines,
    ),
    "H V": ("M 1 1 H 3 V 2 H 1 Z", "m 1 1 h 2 v 1 h -2 z", _check_lines),
    "C": (
        "M 0 0 L 2 0 C 3 0 3 2 2 2 L 0 2 Z",
        "m 0 0 l 2 0 c 1 0 1 2 0 2 l -2 0 z",
        _check_cubic,
    ),
    "S": (
        "M 0 0 C 1 -1 2 -1 3 0 S 5 1 6 0 L 6 3 L 0 3 Z",
        "m 0 0 c 1 -1 2 -1 3 0 s 2 1 3 0 l 0 3 l -6 0 z",
        _check_smooth_cubic,
    ),
    "Q T": (
        "M 0 0 Q 1 -1 2 0 T 4 0 L 4 3 L 0 3 Z",
        "m 0 0 q 1 -1 2 0 t 2 0 l 0 3 l -4 0 z",
        _check_quadratic,
    ),
    "A circular": (
        "M 0 0 L 2 0 A 1 1 0 0 1 2 2 L 0 2 Z",
        "m 0 0 l 2 0 a 1 1 0 0 1 0 2 l -2 0 z",
        _check_circular_arc,
    ),
    "A elliptical": (
        "M 0 0 A 2 1 30 1 0 3 1 Z",
        "m 0 0 a 2 1 30 1 0 3 1 z",
        _check_elliptical_arc,
    ),
}


@pytest.mark.parametrize("command", list(PATH_COMMANDS))
def test_path_commands_absolute_and_relative(tmp_path, command):
    absolute, relative, check = PATH_COMMANDS[command]
    a = read_body(tmp_path, f'<path id="p" d="{absolute}"/>')
    r = read_body(tmp_path, f'<path id="p" d="{relative}"/>')
    check(a)
    check(r)
    assert [c.kind for c in a.outer.curves] == [c.kind for c in r.outer.curves]
    for ca, cr in zip(a.outer.curves, r.outer.curves, strict=True):
        t = np.linspace(0.0, 1.0, 7)
        assert np.allclose(ca.point(t), cr.point(t), atol=1e-12)


def test_implicit_repeated_coordinates_and_commas(tmp_path):
    # "L" followed by several pairs, and no separator after a command letter.
    domain = read_body(tmp_path, '<path d="M1,1L3,1 3,2 1,2z"/>')
    _check_lines(domain)


def test_z_adds_the_closing_line_only_when_needed(tmp_path):
    closed_by_z = read_body(tmp_path, '<path d="M 0 0 H 2 V 1 Z"/>')
    assert len(closed_by_z.outer.curves) == 3
    already_back = read_body(tmp_path, '<path d="M 0 0 H 2 V 1 L 0 0 Z"/>')
    assert len(already_back.outer.curves) == 3


def test_path_ending_at_its_start_without_z_is_closed(tmp_path):
    domain = read_body(tmp_path, '<path d="M 0 0 H 2 V 1 H 0 V 0"/>')
    assert len(domain.outer.curves) == 4 and len(domain.corners) == 4


def test_drawing_after_z_starts_a_new_subpath(tmp_path):
    # After "z" the current point is the subpath start (0, 0): the second square starts there
    # and sits inside the first, so it is a hole.
    d = "M 0 0 h 4 v 4 h -4 z m 1 1 h 2 v 2 h -2 z"
    domain = read_body(tmp_path, f'<path fill-rule="evenodd" d="{d}"/>')
    assert len(domain.holes) == 1
    assert domain.area == pytest.approx(12.0)


# -- basic shapes -----------------------------------------------------------------------------
def test_rect_without_rounding(tmp_path):
    domain = read_body(tmp_path, '<rect id="r" x="1" y="2" width="4" height="2"/>')
    assert domain.bounds == pytest.approx((1.0, -4.0, 5.0, -2.0))
    assert len(domain.corners) == 4 and domain.n_r == 0


def test_rounded_rect_corners_become_arcs(tmp_path):
    domain = read_body(tmp_path, '<rect x="0" y="0" width="4" height="2" rx="0.5"/>')
    kinds = [c.kind for c in domain.outer.curves]
    assert kinds.count("line") == 4 and kinds.count("arc") == 4
    for arc in (c for c in domain.outer.curves if isinstance(c, CircularArc)):
        assert arc.radius == pytest.approx(0.5)
        assert abs(arc.sweep) == pytest.approx(math.pi / 2)
    # Every join is tangent: no corner, N_R = -4 chi = -4.
    assert len(domain.corners) == 0
    assert domain.n_r == -4
    assert domain.area == pytest.approx(8.0 - (4.0 - math.pi) * 0.25, rel=1e-4)


def test_fully_rounded_rect_is_a_stadium(tmp_path):
    # rx = height / 2: the short sides have zero length and are dropped.
    domain = read_body(tmp_path, '<rect width="4" height="2" rx="1"/>')
    kinds = sorted(c.kind for c in domain.outer.curves)
    assert kinds == ["arc"] * 4 + ["line"] * 2
    assert len(domain.corners) == 0 and domain.n_r == -4
    assert domain.area == pytest.approx(8.0 - (4.0 - math.pi), rel=1e-4)


def test_rect_with_unequal_radii_has_elliptical_corners(tmp_path):
    domain = read_body(tmp_path, '<rect width="4" height="2" rx="1" ry="0.5"/>')
    kinds = [c.kind for c in domain.outer.curves]
    assert kinds.count("elliptical_arc") == 4
    assert len(domain.corners) == 0 and domain.n_r == -4
    assert domain.area == pytest.approx(8.0 - (4.0 - math.pi) * 0.5, rel=1e-4)


def test_circle_is_one_closed_circular_arc(tmp_path):
    domain = read_body(tmp_path, '<circle id="c" cx="1" cy="2" r="3"/>')
    (curve,) = domain.outer.curves
    assert isinstance(curve, CircularArc)
    assert curve.kind == "arc" and curve.is_closed
    assert curve.center == pytest.approx([1.0, -2.0])
    assert curve.radius == pytest.approx(3.0)
    assert domain.n_r == -4 and len(domain.corners) == 0


def test_ellipse_is_one_closed_elliptical_arc(tmp_path):
    domain = read_body(tmp_path, '<ellipse cx="1" cy="2" rx="3" ry="1"/>')
    (curve,) = domain.outer.curves
    assert isinstance(curve, EllipticalArc)
    assert curve.kind == "elliptical_arc" and curve.is_closed
    assert curve.center == pytest.approx([1.0, -2.0])
    assert float(np.hypot(*curve.major_axis)) == pytest.approx(3.0)
    assert abs(curve.ratio) == pytest.approx(1.0 / 3.0)
    assert domain.area == pytest.approx(3.0 * math.pi, rel=1e-4)
    assert domain.n_r == -4


def test_ellipse_with_equal_radii_is_a_circle(tmp_path):
    domain = read_body(tmp_path, '<ellipse cx="0" cy="0" rx="2" ry="2"/>')
    (curve,) = domain.outer.curves
    assert isinstance(curve, CircularArc) and curve.is_closed


def test_polygon(tmp_path):
    domain = read_body(tmp_path, '<polygon points="0,0 2,0 2,1 1,1 1,2 0,2"/>')
    assert len(domain.corners) == 6 and domain.n_r == 0
    assert domain.area == pytest.approx(3.0)


def test_polyline_ending_at_its_start_is_a_loop(tmp_path):
    domain = read_body(tmp_path, '<polyline points="0,0 2,0 2,1 0,1 0,0"/>')
    assert len(domain.outer.curves) == 4 and len(domain.corners) == 4


def test_open_filled_polyline_is_closed_as_a_renderer_fills_it(tmp_path):
    (domain,) = read(write_svg(tmp_path, '<polyline id="edge" points="0,0 2,0 2,1 0,1"/>'))
    assert domain.area == pytest.approx(2.0)


def test_open_unfilled_polyline_is_an_error_naming_it(tmp_path):
    path = write_svg(tmp_path, '<polyline id="edge" fill="none" points="0,0 2,0 2,1 0,1"/>')
    with pytest.raises(InvalidGeometryError, match=r"polyline 'edge' is not closed") as info:
        read(path)
    assert "(0, -1)" in str(info.value)


def test_lines_that_close_a_loop_together(tmp_path):
    body = "\n".join(
        [
            '<line x1="0" y1="0" x2="2" y2="0"/>',
            '<line x1="2" y1="1" x2="2" y2="0"/>',  # drawn backwards: it is reversed
            '<line x1="2" y1="1" x2="0" y2="1"/>',
            '<line x1="0" y1="1" x2="0" y2="0"/>',
            '<line x1="5" y1="5" x2="6" y2="7"/>',  # a lone stroke: a decoration, ignored
        ]
    )
    domain = read_body(tmp_path, body)
    assert len(domain.outer.curves) == 4
    assert domain.area == pytest.approx(2.0)
    assert "<line>" in domain.outer.label


def test_lines_that_stay_open_are_an_error(tmp_path):
    body = "\n".join(
        [
            '<line x1="0" y1="0" x2="2" y2="0"/>',
            '<line x1="2" y1="0" x2="2" y2="1"/>',
            '<line x1="2" y1="1" x2="0" y2="1"/>',
        ]
    )
    with pytest.raises(InvalidGeometryError, match=r"open chain.*ends at \("):
        read(write_svg(tmp_path, body))


def test_text_image_and_defs_are_ignored(tmp_path):
    body = "\n".join(
        [
            "<title>a drawing</title>",
            '<defs><rect id="template" width="9" height="9"/></defs>',
            '<text x="0" y="0">label</text>',
            '<image href="x.png" width="9" height="9"/>',
            '<rect width="1" height="1"/>',
        ]
    )
    domain = read_body(tmp_path, body)
    assert domain.area == pytest.approx(1.0)


# -- transforms and units ---------------------------------------------------------------------
def test_nested_group_transforms(tmp_path):
    body = (
        '<g transform="translate(10,5)"><g transform="scale(2)"><g transform="rotate(90)">'
        '<rect width="1" height="0.5"/></g></g></g>'
    )
    domain = read_body(tmp_path, body)
    # SVG (x, y) -> rotate (-y, x) -> scale 2 -> translate (10, 5) -> turn y up.
    corners = sorted(tuple(np.round(c.point, 9)) for c in domain.corners)
    assert corners == [(9.0, -7.0), (9.0, -5.0), (10.0, -7.0), (10.0, -5.0)]


def test_transforms_on_group_and_element_compose(tmp_path):
    body = '<g transform="translate(1,1)"><circle transform="scale(3)" cx="1" cy="0" r="1"/></g>'
    (curve,) = read_body(tmp_path, body).outer.curves
    assert isinstance(curve, CircularArc)
    assert curve.center == pytest.approx([4.0, -1.0])
    assert curve.radius == pytest.approx(3.0)


def test_rotated_and_uniformly_scaled_circle_stays_circular(tmp_path):
    body = '<circle transform="rotate(33) scale(2)" cx="1" cy="1" r="1"/>'
    (curve,) = read_body(tmp_path, body).outer.curves
    assert isinstance(curve, CircularArc) and curve.radius == pytest.approx(2.0)


def test_non_uniformly_scaled_circle_is_an_ellipse(tmp_path):
    domain = read_body(tmp_path, '<circle transform="scale(3,1)" cx="0" cy="0" r="1"/>')
    (curve,) = domain.outer.curves
    assert isinstance(curve, EllipticalArc) and curve.is_closed
    assert float(np.hypot(*curve.major_axis)) == pytest.approx(3.0)
    assert domain.area == pytest.approx(3.0 * math.pi, rel=1e-4)


def test_skewed_circle_is_the_right_ellipse(tmp_path):
    domain = read_body(tmp_path, '<circle transform="skewX(30)" cx="0" cy="0" r="1"/>')
    (curve,) = domain.outer.curves
    assert isinstance(curve, EllipticalArc)
    # A shear keeps areas.
    assert domain.area == pytest.approx(math.pi, rel=1e-4)
    t = np.linspace(0.0, 1.0, 4001)
    points = curve.point(t)
    # SVG's bottom (0, 1) shears to (tan 30, 1): the lowest point once y is turned up.
    assert points[:, 1].min() == pytest.approx(-1.0)
    bottom = np.array([math.tan(math.radians(30)), -1.0])
    assert np.hypot(*(points - bottom).T).min() < 1e-3
    # Every sampled point maps back onto the unit circle through the inverse shear.
    x = points[:, 0] + math.tan(math.radians(30)) * points[:, 1]
    assert np.hypot(x, points[:, 1]) == pytest.approx(np.ones(t.size))


ROUND_TRANSFORMS = [
    "rotate(180)",
    "scale(-1,1)",
    "scale(-2,-3)",
    "rotate(30) scale(3,1)",
    "scale(3,1) rotate(30)",
    "skewY(20) translate(4,1)",
    "matrix(1,2,3,4,5,6)",
]


def _on_transformed_ellipse(points, transform: str, cx, cy, rx, ry) -> np.ndarray:
    """Residual of math-axes ``points`` against an ellipse drawn under an SVG transform."""
    m = Matrix(transform)
    forward = np.array([[m.a, m.c, m.e], [m.b, m.d, m.f], [0.0, 0.0, 1.0]])
    svg_points = np.column_stack([points[:, 0], -points[:, 1], np.ones(len(points))])
    local = (np.linalg.inv(forward) @ svg_points.T).T
    return ((local[:, 0] - cx) / rx) ** 2 + ((local[:, 1] - cy) / ry) ** 2 - 1.0


@pytest.mark.parametrize("transform", ROUND_TRANSFORMS)
@pytest.mark.parametrize("drawn_as", ["ellipse", "path"])
def test_ellipses_under_any_transform_land_on_the_right_curve(tmp_path, transform, drawn_as):
    cx, cy, rx, ry = 1.0, 2.0, 2.0, 1.0
    if drawn_as == "ellipse":
        body = f'<ellipse transform="{transform}" cx="{cx}" cy="{cy}" rx="{rx}" ry="{ry}"/>'
    else:
        d = f"M {cx + rx} {cy} A {rx} {ry} 0 0 1 {cx - rx} {cy} A {rx} {ry} 0 0 1 {cx + rx} {cy} Z"
        body = f'<path transform="{transform}" d="{d}"/>'
    domain = read_body(tmp_path, body)
    points = domain.outer.sample(1e-4)
    assert np.abs(_on_transformed_ellipse(points, transform, cx, cy, rx, ry)).max() < 1e-9
    m = Matrix(transform)
    assert domain.area == pytest.approx(math.pi * rx * ry * abs(m.a * m.d - m.b * m.c), rel=1e-4)
    assert len(domain.corners) == 0
    if drawn_as == "ellipse":
        (curve,) = domain.outer.curves
        assert curve.is_closed


def test_rotated_rounded_rect_keeps_its_arcs(tmp_path):
    body = '<rect transform="rotate(30) translate(1,1)" width="4" height="2" rx="0.5"/>'
    domain = read_body(tmp_path, body)
    arcs = [c for c in domain.outer.curves if isinstance(c, CircularArc)]
    assert len(arcs) == 4 and all(a.radius == pytest.approx(0.5) for a in arcs)
    assert len(domain.corners) == 0
    assert domain.area == pytest.approx(8.0 - (4.0 - math.pi) * 0.25, rel=1e-4)


def test_mirroring_transform_keeps_arcs_on_their_ends(tmp_path):
    body = '<path transform="scale(-1,1)" d="M 0 0 L 2 0 A 1 1 0 0 1 2 2 L 0 2 Z"/>'
    domain = read_body(tmp_path, body)
    (arc,) = [c for c in domain.outer.curves if isinstance(c, CircularArc)]
    assert arc.center == pytest.approx([-2.0, -1.0])
    assert domain.area == pytest.approx(4.0 + math.pi / 2, rel=1e-4)
    assert len(domain.corners) == 2


def test_coordinates_are_user_units_not_the_rendered_size(tmp_path):
    attributes = 'width="40mm" height="20mm" viewBox="0 0 4 2"'
    domain = read_body(tmp_path, '<rect width="4" height="2"/>', attributes)
    # Mirrored within the viewBox: the drawing keeps its place.
    assert domain.bounds == pytest.approx((0.0, 0.0, 4.0, 2.0))


def test_viewbox_offset_and_aspect_ratio_are_undone(tmp_path):
    attributes = 'width="100" height="300" viewBox="-1 -1 4 2"'
    domain = read_body(tmp_path, '<circle cx="1" cy="0" r="1"/>', attributes)
    (curve,) = domain.outer.curves
    assert curve.center == pytest.approx([1.0, 0.0], abs=1e-12)
    assert curve.radius == pytest.approx(1.0)


def test_root_transform_is_undone_too(tmp_path):
    attributes = 'transform="translate(100,0) scale(3)" viewBox="0 0 4 2" width="8" height="4"'
    domain = read_body(tmp_path, '<rect x="1" width="2" height="2"/>', attributes)
    assert domain.bounds == pytest.approx((1.0, 0.0, 3.0, 2.0))


def test_zero_size_root_draws_nothing(tmp_path):
    with pytest.raises(InvalidGeometryError, match="no closed shape found"):
        read(write_svg(tmp_path, '<rect width="1" height="1"/>', 'viewBox="0 0 0 2"'))


def test_singular_root_transform_names_the_attribute(tmp_path):
    path = write_svg(tmp_path, '<rect width="1" height="1"/>', 'transform="scale(0)"')
    with pytest.raises(InvalidGeometryError, match=r"<svg> 1, attribute transform: scale\(0\) is"):
        read(path)


# -- nesting and names ------------------------------------------------------------------------
def test_evenodd_path_with_two_subpaths_is_a_domain_with_a_hole(tmp_path):
    d = "M 0 0 H 4 V 2 H 0 Z M 1 0.5 H 3 V 1.5 H 1 Z"
    domain = read_body(tmp_path, f'<path id="p" fill-rule="evenodd" d="{d}"/>')
    assert len(domain.holes) == 1 and domain.chi == 0
    assert domain.area == pytest.approx(6.0)
    assert {loop.label for loop in domain.loops} == {"path 'p' subpath 1", "path 'p' subpath 2"}


def test_group_of_rect_and_circle_is_a_plate_with_a_hole(tmp_path):
    body = (
        '<g><rect id="plate" width="4" height="2"/>'
        '<circle id="hole" cx="2" cy="1" r="0.5" fill="white"/></g>'
    )
    domain = read_body(tmp_path, body)
    assert domain.chi == 0 and domain.n_r == 4 and len(domain.corners) == 4
    assert set(domain.outer.names) == {"plate"}
    assert domain.holes[0].names == ("hole",)


def test_two_disjoint_shapes_are_two_domains(tmp_path):
    body = '<rect width="1" height="1"/><circle cx="5" cy="0" r="2"/>'
    domains = read(write_svg(tmp_path, body))
    assert len(domains) == 2
    assert [len(d.holes) for d in domains] == [0, 0]
    # Largest first.
    assert domains[0].area == pytest.approx(4 * math.pi, rel=1e-4)
    assert domains[1].area == pytest.approx(1.0)


def test_island_inside_a_hole_is_a_second_domain(tmp_path):
    body = (
        '<rect width="10" height="10"/><rect x="2" y="2" width="6" height="6" fill="#fff"/>'
        '<rect x="4" y="4" width="2" height="2"/>'
    )
    domains = read(write_svg(tmp_path, body))
    assert len(domains) == 2
    assert [len(d.holes) for d in domains] == [1, 0]
    assert domains[0].area == pytest.approx(64.0)
    assert domains[1].area == pytest.approx(4.0)


def test_patch_names_are_id_then_class_then_none(tmp_path):
    body = (
        '<rect id="wall" width="10" height="10"/>'
        '<circle class="inlet" cx="3" cy="3" r="1" fill="#ffffff"/>'
        '<polygon points="6,6 8,6 8,8" fill="none"/>'
    )
    domain = read_body(tmp_path, body)
    assert set(domain.outer.names) == {"wall"}
    names = sorted((hole.names for hole in domain.holes), key=len)
    assert names == [("inlet",), (None, None, None)]
    labels = {hole.label for hole in domain.holes}
    assert labels == {"<circle> 1", "<polygon> 1"}


# -- bad input --------------------------------------------------------------------------------
def test_truncated_file_is_a_read_error(tmp_path):
    path = tmp_path / "cut.svg"
    path.write_text('<svg xmlns="http://www.w3.org/2000/svg"><rect width="1" hei', "utf-8")
    with pytest.raises(ReadError, match=r"cut\.svg: not a readable SVG \(") as info:
        read(path)
    assert "\n" not in str(info.value)


def test_xml_that_is_not_svg_is_a_read_error(tmp_path):
    path = tmp_path / "page.svg"
    path.write_text("<html><body><p>hello</p></body></html>", "utf-8")
    with pytest.raises(ReadError, match=r"not a readable SVG \(the root element is <html>"):
        read(path)


def test_binary_garbage_is_a_read_error(tmp_path):
    path = tmp_path / "noise.svg"
    path.write_bytes(bytes(range(256)))
    with pytest.raises(ReadError, match="not a readable SVG"):
        read(path)


def test_malformed_path_data_names_the_command(tmp_path):
    with pytest.raises(InvalidGeometryError, match=r"<path> 1, attribute d: 'L' needs 2 numbers"):
        read(write_svg(tmp_path, '<path d="M 0 0 L 1 0 L 1"/>'))


def test_empty_svg_has_no_closed_shape(tmp_path):
    path = write_svg(tmp_path, "", name="empty.svg")
    with pytest.raises(InvalidGeometryError, match=r"empty\.svg: no closed shape found"):
        read(path)


def test_svg_with_only_text_and_strokes_has_no_closed_shape(tmp_path):
    body = '<text>hello</text><line x1="0" y1="0" x2="1" y2="1"/>'
    with pytest.raises(InvalidGeometryError, match="no closed shape found"):
        read(write_svg(tmp_path, body))


def test_unfilled_bow_tie_crosses_itself_with_a_location(tmp_path):
    path = write_svg(tmp_path, '<polygon id="bow" fill="none" points="0,0 2,2 2,0 0,2"/>')
    with pytest.raises(InvalidGeometryError, match=r"polygon 'bow' crosses itself near \(1, -1\)"):
        read(path)


def test_unclosed_unfilled_path_names_it_and_its_loose_end(tmp_path):
    path = write_svg(tmp_path, '<path id="edge" fill="none" d="M 0 0 L 2 0 L 2 1"/>')
    with pytest.raises(InvalidGeometryError, match=r"path 'edge' is not closed") as info:
        read(path)
    message = str(info.value)
    assert "starts at (0, 0)" in message and "ends at (2, -1)" in message
    assert "\n" not in message


def test_unclosed_unfilled_subpath_is_named(tmp_path):
    d = "M 0 0 H 4 V 4 H 0 Z M 1 1 H 2 V 2"
    with pytest.raises(InvalidGeometryError, match=r"path 'p' subpath 2 is not closed"):
        read(write_svg(tmp_path, f'<path id="p" fill="none" d="{d}"/>'))


def test_outlines_crossing_each_other_are_named(tmp_path):
    # Unfilled outlines bound regions by nesting; crossing ones bound none.
    body = (
        '<rect id="a" fill="none" width="2" height="2"/>'
        '<rect id="b" fill="none" x="1" y="1" width="2" height="2"/>'
    )
    with pytest.raises(InvalidGeometryError, match=r"rect '[ab]' crosses rect '[ab]' near \("):
        read(write_svg(tmp_path, body))


def test_infinite_coordinates_are_an_error(tmp_path):
    with pytest.raises(InvalidGeometryError, match=r"<polygon> 1, attribute points: 1e400 is"):
        read(write_svg(tmp_path, '<polygon points="0,0 1e400,0 1,1"/>'))


def test_zero_area_shape_is_an_error(tmp_path):
    with pytest.raises(InvalidGeometryError, match="path 'flat' has zero area"):
        read(write_svg(tmp_path, '<path id="flat" d="M 0 0 L 1 0 L 2 0 Z"/>'))


def test_zero_area_two_segment_loop_is_an_error(tmp_path):
    with pytest.raises(InvalidGeometryError, match="path 'flat' has zero area"):
        read(write_svg(tmp_path, '<path id="flat" d="M 0 0 L 2 0 Z"/>'))


# -- the bundled example ----------------------------------------------------------------------
def test_example_plate_with_hole():
    domain = read_one(EXAMPLE)
    assert domain.chi == 0
    assert domain.n_r == 4
    assert len(domain.corners) == 4
    assert domain.bounds == pytest.approx((0.0, 0.0, 4.0, 2.0))
    (hole,) = domain.holes
    (circle,) = hole.curves
    assert isinstance(circle, CircularArc) and circle.is_closed
    assert circle.center == pytest.approx([2.0, 1.0])
    assert circle.radius == pytest.approx(0.5)
    assert domain.area == pytest.approx(8.0 - math.pi / 4, rel=1e-4)


def test_example_is_the_canonical_plate():
    # Mirrored within its viewBox, the example reads where it is drawn.
    assert_same_domain(read_one(EXAMPLE), PLATE_WITH_HOLE.domain())
