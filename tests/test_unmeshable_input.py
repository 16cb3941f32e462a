"""Geometry that bounds a region but that no quad mesh can fill is refused while reading.

Touching loops (tangent holes, a hole tangent to the outer loop) and 0° cusps are input
errors: exit 2 and one line naming the loops or the corner and the place, before any work
(issue: errors that mean what they say). Near misses stay valid input.
"""

from __future__ import annotations

import json
import math

import pytest

import quadblock
from quadblock import CircularArc, LineSegment, Loop, build_domain
from quadblock.cli.main import main
from quadblock.errors import InvalidGeometryError


def _plate_with_circles(c1, c2, r=0.5):
    return {
        "outer": [[0, 0], [4, 0], [4, 2], [0, 2]],
        "holes": [{"curves": [{"type": "circle", "center": c, "radius": r}]} for c in (c1, c2)],
    }


def test_tangent_holes_are_refused(tmp_path, capsys):
    path = tmp_path / "tangent.json"
    path.write_text(json.dumps(_plate_with_circles([1, 1], [2, 1])), encoding="utf-8")
    with pytest.raises(InvalidGeometryError, match=r"hole 1 touches hole 2 near \(1\.5, 1\)"):
        quadblock.read(path)
    assert main(["mesh", str(path), "-o", str(tmp_path / "m.vtu")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "touches" in err
    assert not (tmp_path / "m.vtu").exists()


def test_a_hole_tangent_to_the_outer_loop_is_refused():
    outer = Loop(
        (
            LineSegment((0, 0), (4, 0)),
            LineSegment((4, 0), (4, 2)),
            LineSegment((4, 2), (0, 2)),
            LineSegment((0, 2), (0, 0)),
        )
    )
    hole = Loop((CircularArc((1, 0.5), 0.5, 0.0, -2 * math.pi),), label="hole 1")
    with pytest.raises(InvalidGeometryError, match="touches"):
        build_domain(outer, [hole])


def test_holes_a_little_apart_are_valid(tmp_path):
    path = tmp_path / "near.json"
    path.write_text(json.dumps(_plate_with_circles([1, 1], [2.02, 1])), encoding="utf-8")
    (domain,) = quadblock.read(path)
    assert len(domain.holes) == 2


def test_a_zero_degree_cusp_is_refused():
    upper = CircularArc((0, 1), 1.0, math.pi, math.pi / 2)
    lower = CircularArc((0, -1), 1.0, math.pi / 2, math.pi / 2)
    side = LineSegment((-1, -1), (-1, 1))
    with pytest.raises(InvalidGeometryError, match="cusp"):
        build_domain(Loop((upper, lower, side)))


def test_a_sharp_tip_of_a_degree_is_valid():
    tip = math.radians(1.0)
    points = [[0, 0], [4, -4 * math.tan(tip / 2)], [4, 4 * math.tan(tip / 2)]]
    (domain,) = quadblock.readers.json_format.domains_from_dict({"outer": points})
    assert min(c.angle_deg for c in domain.corners) == pytest.approx(1.0)
