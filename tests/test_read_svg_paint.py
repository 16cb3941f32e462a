"""SVG elements painted one over another (issue 13), and regions that meet at points.

A renderer paints each filled element with its own fill on top of what is below: a filled
element over another is no hole, a white one covers what it is drawn over, an unfilled outline
nests by the even-odd rule. Areas are checked against shapely's boolean operations.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import shapely

from quadblock.errors import InvalidGeometryError
from quadblock.readers import read


def _svg(tmp_path: Path, body: str, name: str = "paint.svg") -> Path:
    path = tmp_path / name
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg">{body}</svg>')
    return path


PLATE = '<rect id="plate" width="4" height="2"/>'


# -- paint order --------------------------------------------------------------------------------


def test_filled_element_over_a_filled_one_adds_to_it_not_a_hole(tmp_path):
    (domain,) = read(_svg(tmp_path, PLATE + '<circle cx="2" cy="1" r="0.5"/>'))
    assert not domain.holes and domain.area == pytest.approx(8.0)


@pytest.mark.parametrize("white", ["white", "#fff", "#FFFFFF", "rgb(255,255,255)"])
def test_white_element_over_a_filled_one_is_a_hole(tmp_path, white):
    (domain,) = read(
        _svg(tmp_path, PLATE + f'<circle id="h" cx="2" cy="1" r="0.5" fill="{white}"/>')
    )
    assert domain.holes[0].names == ("h",)
    assert domain.area == pytest.approx(8.0 - shapely.Point(2, 1).buffer(0.5, 4096).area, rel=1e-6)


def test_white_element_under_a_filled_one_is_covered(tmp_path):
    body = '<circle cx="2" cy="-1" r="0.5" fill="white"/>' + PLATE.replace('id="plate"', 'y="-2"')
    (domain,) = read(_svg(tmp_path, body))
    assert not domain.holes and domain.area == pytest.approx(8.0)


@pytest.mark.parametrize("fill", ['fill="none"', 'fill-opacity="0"'])
def test_unpainted_outline_inside_a_filled_element_is_a_hole(tmp_path, fill):
    body = PLATE + f'<circle cx="2" cy="1" r="0.5" {fill} stroke="black" stroke-width="0.01"/>'
    with pytest.warns(UserWarning, match="stroke"):
        (domain,) = read(_svg(tmp_path, body))
    assert len(domain.holes) == 1


def test_overlapping_filled_elements_are_their_union(tmp_path):
    body = '<rect id="a" width="2" height="2"/><rect id="b" x="1" y="1" width="2" height="2"/>'
    (domain,) = read(_svg(tmp_path, body))
    assert domain.area == pytest.approx(7.0) and not domain.holes
    assert len(domain.outer.curves) == 8 and set(domain.outer.names) == {"a", "b"}


def test_white_element_across_an_edge_cuts_a_notch(tmp_path):
    body = PLATE + '<rect fill="white" x="3" y="0.5" width="2" height="1"/>'
    (domain,) = read(_svg(tmp_path, body))
    expected = shapely.box(0, 0, 4, 2).difference(shapely.box(3, 0.5, 5, 1.5)).area
    assert domain.area == pytest.approx(expected) and len(domain.outer.curves) == 8


def test_filled_element_inside_a_white_one_is_an_island(tmp_path):
    body = (
        '<rect width="10" height="10"/><circle cx="5" cy="5" r="4" fill="white"/>'
        '<circle cx="5" cy="5" r="2"/>'
    )
    domains = read(_svg(tmp_path, body))
    assert [len(d.holes) for d in domains] == [1, 0]
    assert domains[1].outer.curves[0].kind == "arc"


def test_overlap_keeps_exact_arcs_and_a_white_cut_keeps_the_circle(tmp_path):
    body = (
        '<circle cx="0" cy="0" r="5"/><circle cx="6" cy="0" r="5"/>'
        '<circle cx="3" cy="0" r="1" fill="white"/>'
    )
    (domain,) = read(_svg(tmp_path, body))
    assert {c.kind for c in domain.outer.curves} == {"arc"} and len(domain.holes) == 1
    a, b, c = (shapely.Point(x, 0).buffer(r, quad_segs=2048) for x, r in ((0, 5), (6, 5), (3, 1)))
    assert domain.area == pytest.approx(a.union(b).difference(c).area, rel=1e-5)


def test_a_drawing_filled_only_in_white_is_painted(tmp_path):
    # A part drawn white on the white page is seen by its stroke: it is still the part.
    body = '<rect width="3" height="1" fill="white" stroke="black" stroke-width="0.01"/>'
    with pytest.warns(UserWarning, match="stroke"):
        (domain,) = read(_svg(tmp_path, body))
    assert domain.area == pytest.approx(3.0)


def test_white_that_covers_everything_leaves_no_shape(tmp_path):
    body = '<rect width="1" height="1"/><rect x="-1" y="-1" width="3" height="3" fill="white"/>'
    with pytest.raises(InvalidGeometryError, match="no closed shape found"):
        read(_svg(tmp_path, body))


# -- regions that meet at a point ---------------------------------------------------------------


@pytest.mark.parametrize(
    "body",
    [
        '<path fill-rule="evenodd" d="M 0 0 H 1 V 1 H 0 Z M 1 1 H 2 V 2 H 1 Z"/>',
        '<rect width="1" height="1"/><rect x="1" y="1" width="1" height="1"/>',
        '<path d="M 0 0 H 1 V 1 H 2 V 2 H 1 V 1 H 0 Z"/>',  # a figure eight
    ],
    ids=["checkerboard", "two-elements", "figure-eight"],
)
def test_squares_meeting_at_a_corner_are_two_domains(tmp_path, body):
    domains = read(_svg(tmp_path, body, "squares.svg"))
    assert [d.area for d in domains] == pytest.approx([1.0, 1.0])
    assert [d.name for d in domains] == ["squares 1", "squares 2"]
    assert all(len(d.corners) == 4 for d in domains)


def test_island_touching_its_hole_at_a_point_is_a_second_domain(tmp_path):
    body = (
        '<rect width="10" height="10"/><rect x="2" y="2" width="6" height="6" fill="white"/>'
        '<polygon points="5,2 6,3 5,4 4,3"/>'
    )
    domains = read(_svg(tmp_path, body))
    assert [d.area for d in domains] == pytest.approx([64.0, 2.0])
    assert [len(d.holes) for d in domains] == [1, 0]


def test_hole_touching_its_outer_loop_is_refused_naming_the_point(tmp_path):
    d = "M 0 0 H 4 V 4 H 0 Z M 0 0 L 2 1 L 1 2 Z"
    path = _svg(tmp_path, f'<path id="p" fill-rule="evenodd" d="{d}"/>')
    with pytest.raises(InvalidGeometryError, match=r"at a point near \(0, 0\): a hole") as info:
        read(path)
    assert "\n" not in str(info.value)


def test_two_holes_touching_at_a_point_are_refused(tmp_path):
    body = (
        PLATE.replace('width="4"', 'width="6"')
        + '<rect fill="white" x="1" y="0.5" width="1" height="1"/>'
        '<rect fill="white" x="2" y="-0.5" width="1" height="1"/>'
    )
    with pytest.raises(InvalidGeometryError, match=r"near \(2, -0.5\): a hole"):
        read(_svg(tmp_path, body))


def test_cli_refuses_a_pinched_region_in_one_line_without_output(tmp_path, capsys):
    from quadblock.cli.main import main

    d = "M 0 0 H 4 V 4 H 0 Z M 0 0 L 2 1 L 1 2 Z"
    path = _svg(tmp_path, f'<path fill-rule="evenodd" d="{d}"/>')
    out = tmp_path / "mesh.vtu"
    assert main(["mesh", str(path), "--size", "0.5", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "meets" in err and "Traceback" not in err
    assert not out.exists()


def test_cli_prints_the_stroke_note_as_one_warning_line(tmp_path, capsys):
    from quadblock.cli.main import main

    body = PLATE + '<circle cx="2" cy="1" r="0.5" fill="white" stroke="black" stroke-width="0.1"/>'
    path = _svg(tmp_path, body)
    assert main(["info", str(path)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"warning: {path}: 1 element(s) have a stroke")
