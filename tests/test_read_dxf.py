"""The DXF reader: every entity kind, OCS handling, blocks, layers, bad input, the example."""

from __future__ import annotations

import importlib.util
import math
import random
import re
from pathlib import Path

import ezdxf
import numpy as np
import pytest

from canonical import CANONICAL, assert_same_domain
from quadblock.errors import (
    InvalidGeometryError,
    QuadblockWarning,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.readers import read
from quadblock.readers.json_format import domains_from_dict

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


# -- writing shapes as DXF ----------------------------------------------------------------------


def _new():
    doc = ezdxf.new("R2010")
    return doc, doc.modelspace()


def _save(doc, tmp_path: Path, name: str = "shape.dxf") -> Path:
    path = tmp_path / name
    doc.saveas(path)
    return path


def _polygon_points(loop) -> list | None:
    if isinstance(loop, list):
        return loop
    if isinstance(loop, dict) and "polygon" in loop:
        return loop["polygon"]
    return None


def _add_curve(msp, curve: dict, attribs: dict, flip: bool) -> None:
    """One curve of the JSON schema as the DXF entity an engineer would use for it."""
    kind = curve["type"]
    if kind == "line":
        p0, p1 = curve["points"]
        msp.add_line(*((p1, p0) if flip else (p0, p1)), dxfattribs=attribs)
    elif kind == "circle":
        msp.add_circle(curve["center"], curve["radius"], dxfattribs=attribs)
    elif kind == "arc":
        # An ARC always runs counter-clockwise from its start angle to its end angle.
        start, sweep = curve["start_deg"], curve["sweep_deg"]
        if sweep < 0:
            start, sweep = start + sweep, -sweep
        msp.add_arc(curve["center"], curve["radius"], start, start + sweep, dxfattribs=attribs)
    elif kind == "bezier":
        points = curve["points"][::-1] if flip else curve["points"]
        k = len(points)
        msp.add_open_spline(points, degree=k - 1, knots=[0.0] * k + [1.0] * k, dxfattribs=attribs)
    elif kind == "bspline":
        spline = msp.add_spline(dxfattribs=attribs)
        spline.dxf.degree = curve["degree"]
        spline.control_points = curve["points"]
        spline.knots = curve["knots"]
        if "weights" in curve:
            spline.weights = curve["weights"]
    elif kind == "elliptical_arc":
        start = math.radians(curve.get("start_deg", 0.0))
        sweep = math.radians(curve.get("sweep_deg", 360.0))
        if sweep < 0:
            start, sweep = start + sweep, -sweep
        msp.add_ellipse(
            curve["center"], curve["major_axis"], curve["ratio"], start, start + sweep, attribs
        )
    else:  # pragma: no cover - the canonical shapes use only the kinds above
        raise AssertionError(kind)


def write_canonical(data: dict, path: Path, style: str, seed: int = 0) -> Path:
    """Write a canonical JSON shape as DXF.

    ``style`` is ``"lines"`` (polygons as loose LINEs, every loop's entities shuffled and some
    of them reversed) or ``"lwpolyline"`` (polygons as closed LWPOLYLINEs, curves in order).
    Loop ``k`` is drawn on layer ``loop-k``.
    """
    rng = random.Random(seed)
    doc, msp = _new()
    for k, loop in enumerate([data["outer"], *data.get("holes", [])]):
        attribs = {"layer": f"loop-{k}"}
        points = _polygon_points(loop)
        if points is not None and style == "lwpolyline":
            msp.add_lwpolyline(points, close=True, dxfattribs=attribs)
            continue
        if points is not None:
            curves = [
                {"type": "line", "points": [points[i], points[(i + 1) % len(points)]]}
                for i in range(len(points))
            ]
        else:
            curves = list(loop["curves"])
        if style == "lines":
            rng.shuffle(curves)
        for curve in curves:
            _add_curve(msp, curve, attribs, flip=style == "lines" and rng.random() < 0.5)
    doc.saveas(path)
    return path


def _only(path: Path):
    domains = read(path)
    assert len(domains) == 1
    return domains[0]


def _expected(data: dict):
    (domain,) = domains_from_dict(data)
    return domain


# -- canonical shapes ---------------------------------------------------------------------------


@pytest.mark.parametrize("style", ["lines", "lwpolyline"])
@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_canonical_shapes_read_back(shape, style, tmp_path):
    path = write_canonical(shape.data, tmp_path / f"{shape.name}.dxf", style, seed=7)
    domain = _only(path)
    assert_same_domain(domain, shape.domain())
    assert domain.chi == shape.chi
    assert domain.n_r == shape.n_r
    assert len(domain.corners) == shape.corners
    assert domain.name == shape.name
    # Patch names are layers: every curve of loop k is on layer loop-k (outer loop first).
    assert set(domain.outer.names) == {"loop-0"}
    assert sorted(set(h.names) for h in domain.holes) == [
        {f"loop-{k + 1}"} for k in range(len(domain.holes))
    ]


def test_bezier_is_a_spline_with_its_control_points(tmp_path):
    shape = next(s for s in CANONICAL if s.name == "bezier_tangent_to_line")
    domain = _only(write_canonical(shape.data, tmp_path / "b.dxf", "lwpolyline"))
    (spline,) = [c for c in domain.outer.curves if c.kind == "bspline"]
    assert spline.degree == 3
    assert spline.weights is None
    np.testing.assert_allclose(spline.knots, [0, 0, 0, 0, 1, 1, 1, 1])
    np.testing.assert_allclose(spline.control_points, [[2, 0], [3, 0], [3, 2], [2, 2]])


# -- polylines with bulges ----------------------------------------------------------------------

# A slot 4 long and 2 wide: two lines, two semicircle bulges, smooth all round.
SLOT = [(0, 0, 0), (4, 0, 1), (4, 2, 0), (0, 2, 1)]
SLOT_JSON = {
    "outer": {
        "curves": [
            {"type": "line", "points": [[0, 0], [4, 0]]},
            {"type": "arc", "center": [4, 1], "radius": 1, "start_deg": -90, "sweep_deg": 180},
            {"type": "line", "points": [[4, 2], [0, 2]]},
            {"type": "arc", "center": [0, 1], "radius": 1, "start_deg": 90, "sweep_deg": 180},
        ]
    }
}
# A 4 x 2 plate with a semicircular notch of radius 1 cut into its top edge (a negative bulge).
NOTCH = [(0, 0, 0), (4, 0, 0), (4, 2, 0), (3, 2, -1), (1, 2, 0), (0, 2, 0)]
NOTCH_JSON = {
    "outer": {
        "curves": [
            {"type": "line", "points": [[0, 0], [4, 0]]},
            {"type": "line", "points": [[4, 0], [4, 2]]},
            {"type": "line", "points": [[4, 2], [3, 2]]},
            {"type": "arc", "center": [2, 2], "radius": 1, "start_deg": 0, "sweep_deg": -180},
            {"type": "line", "points": [[1, 2], [0, 2]]},
            {"type": "line", "points": [[0, 2], [0, 0]]},
        ]
    }
}


def test_lwpolyline_slot_with_bulges_is_smooth(tmp_path):
    doc, msp = _new()
    msp.add_lwpolyline(SLOT, format="xyb", close=True, dxfattribs={"layer": "slot"})
    domain = _only(_save(doc, tmp_path))
    assert [c.kind for c in domain.outer.curves] == ["line", "arc", "line", "arc"]
    assert domain.corners == ()
    assert domain.chi == 1
    assert domain.n_r == -4
    assert domain.area == pytest.approx(8 + math.pi, rel=1e-6)
    assert set(domain.outer.names) == {"slot"}
    assert_same_domain(domain, _expected(SLOT_JSON))


@pytest.mark.parametrize("kind", ["lwpolyline", "polyline2d"])
def test_negative_bulge_cuts_a_notch(kind, tmp_path):
    doc, msp = _new()
    if kind == "lwpolyline":
        msp.add_lwpolyline(NOTCH, format="xyb", close=True)
    else:
        msp.add_polyline2d(NOTCH, format="xyb", close=True)
    domain = _only(_save(doc, tmp_path))
    assert domain.area == pytest.approx(8 - math.pi / 2, rel=1e-6)
    assert len(domain.corners) == 6
    assert domain.n_r == 2
    assert_same_domain(domain, _expected(NOTCH_JSON))


def test_polyline2d_slot_with_bulges(tmp_path):
    doc, msp = _new()
    msp.add_polyline2d(SLOT, format="xyb", close=True, dxfattribs={"layer": "slot"})
    domain = _only(_save(doc, tmp_path))
    assert domain.corners == ()
    assert domain.n_r == -4
    assert set(domain.outer.names) == {"slot"}
    assert_same_domain(domain, _expected(SLOT_JSON))


def test_open_polyline_pieces_chain_with_lines(tmp_path):
    # The slot as an open LWPOLYLINE (line and bulge) plus an open 2D POLYLINE: chained.
    doc, msp = _new()
    msp.add_lwpolyline([(0, 0, 0), (4, 0, 1), (4, 2)], format="xyb")
    msp.add_polyline2d([(0, 0, -1), (0, 2, 0), (4, 2)], format="xyb")
    domain = _only(_save(doc, tmp_path))
    assert_same_domain(domain, _expected(SLOT_JSON))


def test_lwpolyline_with_mirrored_ocs(tmp_path):
    # Extrusion (0, 0, -1): OCS x is WCS -x, and the bulges' sense flips with the mirror.
    doc, msp = _new()
    mirrored = [(-x, y, -b) for x, y, b in NOTCH]
    msp.add_lwpolyline(mirrored, format="xyb", close=True, dxfattribs={"extrusion": (0, 0, -1)})
    domain = _only(_save(doc, tmp_path))
    assert_same_domain(domain, _expected(NOTCH_JSON))


def test_flat_3d_polyline_is_lines(tmp_path):
    doc, msp = _new()
    msp.add_polyline3d([(0, 0, 5), (1, 0, 5), (1, 1, 5), (0, 1, 5)], close=True)
    domain = _only(_save(doc, tmp_path))
    assert [c.kind for c in domain.outer.curves] == ["line"] * 4
    assert domain.area == pytest.approx(1.0)


# -- arcs, circles and the OCS ------------------------------------------------------------------

SECTOR_JSON = {
    "outer": {
        "curves": [
            {"type": "line", "points": [[4, 0], [5, 0]]},
            {"type": "line", "points": [[5, 0], [5, 1]]},
            {"type": "arc", "center": [5, 0], "radius": 1, "start_deg": 90, "sweep_deg": 90},
        ]
    }
}


def test_arc_with_negative_extrusion_is_mirrored(tmp_path):
    # In its OCS the arc is centred at (-5, 0) from 0° to 90°; with extrusion (0, 0, -1) the
    # OCS x axis is WCS -x, so in WCS it is centred at (5, 0) and runs from (4, 0) to (5, 1).
    doc, msp = _new()
    msp.add_arc((-5, 0), 1, 0, 90, dxfattribs={"extrusion": (0, 0, -1), "layer": "arc"})
    msp.add_line((5, 1), (5, 0))
    msp.add_line((5, 0), (4, 0))
    domain = _only(_save(doc, tmp_path))
    (arc,) = [c for c in domain.outer.curves if c.kind == "arc"]
    np.testing.assert_allclose(arc.center, [5, 0], atol=1e-12)
    assert domain.area == pytest.approx(math.pi / 4, rel=1e-6)
    assert len(domain.corners) == 3
    assert domain.n_r == -1
    assert_same_domain(domain, _expected(SECTOR_JSON))


def test_circle_with_negative_extrusion_is_mirrored(tmp_path):
    doc, msp = _new()
    msp.add_lwpolyline([(0, -2), (6, -2), (6, 2), (0, 2)], close=True)
    msp.add_circle((-4, 0.5), 1, dxfattribs={"extrusion": (0, 0, -1)})
    domain = _only(_save(doc, tmp_path))
    (hole,) = domain.holes
    (circle,) = hole.curves
    assert circle.is_closed
    np.testing.assert_allclose(circle.center, [4, 0.5], atol=1e-12)
    assert domain.chi == 0
    assert domain.n_r == 4


def test_arcs_make_a_circle(tmp_path):
    doc, msp = _new()
    msp.add_arc((1, 1), 2, 30, 200)
    msp.add_arc((1, 1), 2, 200, 390)
    domain = _only(_save(doc, tmp_path))
    assert domain.corners == ()
    assert domain.n_r == -4
    assert domain.area == pytest.approx(4 * math.pi, rel=1e-6)


# -- ellipses -----------------------------------------------------------------------------------


def test_full_ellipse_is_one_loop(tmp_path):
    doc, msp = _new()
    msp.add_ellipse((1, 2), major_axis=(2, 0), ratio=0.5, dxfattribs={"layer": "rim"})
    domain = _only(_save(doc, tmp_path))
    (curve,) = domain.outer.curves
    assert curve.kind == "elliptical_arc"
    assert curve.is_closed
    assert domain.outer.names == ("rim",)
    assert domain.corners == ()
    assert domain.n_r == -4
    assert domain.area == pytest.approx(math.pi * 2 * 1, rel=1e-6)


def test_full_ellipse_with_ratio_one_is_a_circle(tmp_path):
    doc, msp = _new()
    msp.add_ellipse((0, 0), major_axis=(0, 3), ratio=1.0)
    domain = _only(_save(doc, tmp_path))
    (curve,) = domain.outer.curves
    assert curve.kind == "arc"
    assert curve.is_closed
    assert curve.radius == pytest.approx(3)
    assert domain.n_r == -4


def test_partial_ellipse(tmp_path):
    doc, msp = _new()
    msp.add_ellipse((0, 0), major_axis=(2, 0), ratio=0.5, start_param=0, end_param=math.pi)
    msp.add_line((-2, 0), (2, 0))
    domain = _only(_save(doc, tmp_path))
    assert sorted(c.kind for c in domain.outer.curves) == ["elliptical_arc", "line"]
    assert domain.area == pytest.approx(math.pi * 2 * 1 / 2, rel=1e-6)
    assert len(domain.corners) == 2
    assert domain.n_r == -2


def test_partial_ellipse_with_negative_extrusion(tmp_path):
    # With extrusion (0, 0, -1) the minor axis is Z x major = (0, -1): the quarter from
    # parameter 0 to pi/2 runs from (2, 0) down to (0, -1).
    doc, msp = _new()
    msp.add_ellipse((0, 0), (2, 0, 0), 0.5, 0, math.pi / 2, dxfattribs={"extrusion": (0, 0, -1)})
    msp.add_line((0, -1), (0, 0))
    msp.add_line((0, 0), (2, 0))
    domain = _only(_save(doc, tmp_path))
    assert domain.area == pytest.approx(math.pi * 2 * 1 / 4, rel=1e-6)
    assert domain.bounds == pytest.approx((0, -1, 2, 0), abs=1e-9)
    assert len(domain.corners) == 3
    assert domain.n_r == -1


# -- splines ------------------------------------------------------------------------------------


def test_rational_spline_is_an_exact_quarter_circle(tmp_path):
    doc, msp = _new()
    msp.add_rational_spline(
        [(1, 0), (1, 1), (0, 1)], [1, math.sqrt(0.5), 1], degree=2, knots=[0, 0, 0, 1, 1, 1]
    )
    msp.add_line((0, 1), (0, 0))
    msp.add_line((0, 0), (1, 0))
    domain = _only(_save(doc, tmp_path))
    (spline,) = [c for c in domain.outer.curves if c.kind == "bspline"]
    assert spline.degree == 2
    assert spline.weights is not None
    # Only the weights make the quadratic a circle: a polynomial spline has area 5/6 here.
    assert domain.area == pytest.approx(math.pi / 4, rel=1e-5)
    t = np.linspace(0, 1, 50)
    np.testing.assert_allclose(np.hypot(*spline.point(t).T), 1.0, atol=1e-12)
    sector = {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [1, 0]]},
                {"type": "arc", "center": [0, 0], "radius": 1, "start_deg": 0, "sweep_deg": 90},
                {"type": "line", "points": [[0, 1], [0, 0]]},
            ]
        }
    }
    assert_same_domain(domain, _expected(sector))


def test_spline_from_fit_points_passes_through_them(tmp_path):
    fit = [(0, 0), (1, 0.6), (2, 0.2), (3, 0.5), (4, 0)]
    doc, msp = _new()
    spline = msp.add_spline(fit, dxfattribs={"layer": "top"})
    assert spline.control_point_count() == 0  # only fit points are stored
    msp.add_line((4, 0), (4, -2))
    msp.add_line((4, -2), (0, -2))
    msp.add_line((0, -2), (0, 0))
    domain = _only(_save(doc, tmp_path))
    (curve,) = [c for c in domain.outer.curves if c.kind == "bspline"]
    assert curve.degree == 3
    names = dict(zip((c.kind for c in domain.outer.curves), domain.outer.names, strict=True))
    assert names["bspline"] == "top"
    dense = curve.point(np.linspace(0, 1, 20001))
    for p in fit:
        assert np.min(np.hypot(*(dense - p).T)) < 1e-3
    assert domain.chi == 1
    assert len(domain.corners) == 4


def test_closed_spline_is_a_loop(tmp_path):
    doc, msp = _new()
    # A periodic spline: control points wrapped round, unclamped knots, the CLOSED flag.
    msp.add_spline().set_closed([(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0)], degree=3)
    domain = _only(_save(doc, tmp_path))
    (curve,) = domain.outer.curves
    assert curve.kind == "bspline"
    np.testing.assert_allclose(curve.start, curve.end, atol=1e-9)
    assert domain.corners == ()
    assert domain.n_r == -4


# -- blocks and layers --------------------------------------------------------------------------


def _square_block(doc, name="SQUARE"):
    block = doc.blocks.new(name)
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for i, p in enumerate(corners):
        # Three edges on layer 0 (they take the INSERT's layer), one on its own layer.
        layer = "edge" if i == 0 else "0"
        block.add_line(p, corners[(i + 1) % 4], dxfattribs={"layer": layer})
    return block


def test_insert_of_a_block_with_a_square(tmp_path):
    doc, msp = _new()
    _square_block(doc)
    msp.add_blockref(
        "SQUARE", (10, 5), dxfattribs={"layer": "part", "rotation": 30, "xscale": 2, "yscale": 2}
    )
    domain = _only(_save(doc, tmp_path))
    assert domain.area == pytest.approx(4.0, rel=1e-9)
    assert len(domain.corners) == 4
    assert all(c.n == 1 for c in domain.corners)
    assert domain.n_r == 0
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    expected = sorted(
        (10 + 2 * (c * x - s * y), 5 + 2 * (s * x + c * y))
        for x, y in [(0, 0), (1, 0), (1, 1), (0, 1)]
    )
    got = sorted(corner.point for corner in domain.corners)
    np.testing.assert_allclose(got, expected, atol=1e-9)
    assert sorted(domain.outer.names) == ["edge", "part", "part", "part"]


def test_nested_and_mirrored_inserts(tmp_path):
    doc, msp = _new()
    hole = doc.blocks.new("HOLE")
    hole.add_circle((0, 0), 0.5)
    d_shape = doc.blocks.new("D")
    d_shape.add_line((0, -1), (0, 1))
    d_shape.add_arc((0, 0), 1, -90, 90)
    plate = doc.blocks.new("PLATE")
    plate.add_lwpolyline([(0, 0), (4, 0), (4, 2), (0, 2)], close=True)
    plate.add_blockref("HOLE", (1, 1))
    # Mirrored in x: the ARC comes out of the block with extrusion (0, 0, -1).
    plate.add_blockref("D", (3, 1), dxfattribs={"xscale": -0.5, "yscale": 0.5})
    msp.add_blockref("PLATE", (0, 0), dxfattribs={"layer": "plate"})
    domain = _only(_save(doc, tmp_path))
    assert len(domain.holes) == 2
    assert domain.chi == -1
    expected = _expected(
        {
            "outer": [[0, 0], [4, 0], [4, 2], [0, 2]],
            "holes": [
                {"curves": [{"type": "circle", "center": [1, 1], "radius": 0.5}]},
                {
                    "curves": [
                        {"type": "line", "points": [[3, 0.5], [3, 1.5]]},
                        {
                            "type": "arc",
                            "center": [3, 1],
                            "radius": 0.5,
                            "start_deg": 90,
                            "sweep_deg": 180,
                        },
                    ]
                },
            ],
        }
    )
    assert_same_domain(domain, expected)
    assert {n for loop in domain.loops for n in loop.names} == {"plate"}


def test_minsert_gives_one_domain_per_copy(tmp_path):
    doc, msp = _new()
    _square_block(doc)
    ref = msp.add_blockref("SQUARE", (0, 0))
    ref.grid(size=(1, 3), spacing=(1, 2))
    domains = read(_save(doc, tmp_path))
    assert len(domains) == 3
    assert all(d.area == pytest.approx(1.0) and d.n_r == 0 for d in domains)
    assert sorted(d.bounds[0] for d in domains) == pytest.approx([0, 2, 4])


def test_layers_become_patch_names(tmp_path):
    doc, msp = _new()
    edges = {
        "bottom": ((0, 0), (3, 0)),
        "right": ((3, 0), (3, 1)),
        "top": ((3, 1), (0, 1)),
        "left": ((0, 1), (0, 0)),
    }
    for layer, (p, q) in edges.items():
        msp.add_line(q, p, dxfattribs={"layer": layer})  # every edge drawn backwards
    domain = _only(_save(doc, tmp_path))
    for curve, name in zip(domain.outer.curves, domain.outer.names, strict=True):
        mid = curve.point(0.5)
        p, q = edges[name]
        np.testing.assert_allclose(mid, 0.5 * (np.add(p, q)), atol=1e-12)


def test_annotation_is_ignored(tmp_path):
    doc, msp = _new()
    msp.add_lwpolyline([(0, 0), (1, 0), (1, 1), (0, 1)], close=True)
    msp.add_text("PART 1", dxfattribs={"layer": "notes"})
    msp.add_mtext("made by\\Pme")
    msp.add_point((0.5, 0.5))
    msp.add_linear_dim(base=(0.5, -0.3), p1=(0, 0), p2=(1, 0)).render()
    hatch = msp.add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (1, 0), (1, 1)], is_closed=True)
    msp.add_xline((0, 0), (1, 1))
    domain = _only(_save(doc, tmp_path))
    assert domain.area == pytest.approx(1.0)


def test_several_regions(tmp_path):
    doc, msp = _new()
    msp.add_circle((0, 0), 1)
    msp.add_lwpolyline([(3, 0), (5, 0), (5, 2), (3, 2)], close=True)
    domains = read(_save(doc, tmp_path, "two.dxf"))
    assert len(domains) == 2
    assert domains[0].area > domains[1].area
    assert [d.name for d in domains] == ["two 1", "two 2"]


# -- bad input ----------------------------------------------------------------------------------


def _square_doc():
    doc, msp = _new()
    for i in range(4):
        p = [(0, 0), (1, 0), (1, 1), (0, 1)]
        msp.add_line(p[i], p[(i + 1) % 4], dxfattribs={"layer": "outline"})
    return doc


def _one_line(exc_info) -> str:
    message = str(exc_info.value)
    assert "\n" not in message
    return message


def test_truncated_file_is_a_read_error(tmp_path):
    path = _save(_square_doc(), tmp_path, "cut.dxf")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ReadError) as info:
        read(path)
    message = _one_line(info)
    assert message.startswith(f"{path}: not a readable DXF (")
    assert "truncated" in message


def test_text_file_is_a_read_error(tmp_path):
    path = tmp_path / "notes.dxf"
    path.write_text("this is a letter, not a drawing\n")
    with pytest.raises(ReadError, match="not a readable DXF"):
        read(path)


def test_damaged_structure_is_recovered(tmp_path):
    # A missing ENDSEC after the header: ezdxf.readfile refuses it, recover mode repairs it.
    path = _save(_square_doc(), tmp_path, "damaged.dxf")
    lines = path.read_text().splitlines()
    i = lines.index("ENDSEC")
    path.write_text("\n".join(lines[: i - 1] + lines[i + 1 :]) + "\n")
    with pytest.raises(ezdxf.DXFStructureError):
        ezdxf.readfile(path)
    domain = _only(path)
    assert domain.area == pytest.approx(1.0)


def test_empty_modelspace(tmp_path):
    doc, _ = _new()
    path = _save(doc, tmp_path, "empty.dxf")
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    assert _one_line(info) == f"{path}: no boundary curves found"


def test_only_text_has_no_boundary(tmp_path):
    doc, msp = _new()
    msp.add_text("nothing here")
    with pytest.raises(InvalidGeometryError, match="no boundary curves found"):
        read(_save(doc, tmp_path))


def test_open_chain_names_the_entity(tmp_path):
    doc, msp = _new()
    lines = [
        msp.add_line((0, 0), (1, 0), dxfattribs={"layer": "outline"}),
        msp.add_line((1, 0), (1, 1), dxfattribs={"layer": "outline"}),
        msp.add_line((1, 1), (0, 1), dxfattribs={"layer": "outline"}),
    ]
    path = _save(doc, tmp_path)
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    message = _one_line(info)
    assert message.startswith(f"{path}: ")
    match = re.search(
        r"(LINE #([0-9A-F]+) on layer 'outline') (?:ends|starts) at \(([^)]*)\)", message
    )
    assert match, message
    assert match.group(2) in {line.dxf.handle for line in lines}
    assert "nothing continues it" in message
    # The loose end is one of the two ends of the chain.
    end = tuple(float(v) for v in match.group(3).split(","))
    assert end in {(0.0, 0.0), (0.0, 1.0)}


def test_self_crossing(tmp_path):
    doc, msp = _new()
    msp.add_lwpolyline([(0, 0), (1, 1), (1, 0), (0, 1)], close=True, dxfattribs={"layer": "bow"})
    with pytest.raises(InvalidGeometryError) as info:
        read(_save(doc, tmp_path))
    message = _one_line(info)
    assert "crosses itself" in message
    assert "LWPOLYLINE #" in message


def test_3dface_beside_a_region_is_left_out_with_a_warning(tmp_path):
    doc = _square_doc()
    face = doc.modelspace().add_3dface(
        [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], dxfattribs={"layer": "faces"}
    )
    path = _save(doc, tmp_path)
    with pytest.warns(QuadblockWarning) as caught:
        (domain,) = read(path)
    assert domain.area == pytest.approx(1.0)
    (message,) = [str(w.message) for w in caught]
    assert message.startswith(f"{path}: left out 1 entity that cannot bound a region")
    assert f"3DFACE #{face.dxf.handle} on layer 'faces' cannot be used (" in message


def test_3dface_alone_is_unsupported(tmp_path):
    doc, msp = _new()
    face = msp.add_3dface([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], dxfattribs={"layer": "f"})
    path = _save(doc, tmp_path)
    with pytest.raises(UnsupportedEntityError) as info:
        read(path)
    message = _one_line(info)
    assert message.startswith(
        f"{path}: entity 3DFACE #{face.dxf.handle} on layer 'f' cannot be used ("
    )


def test_non_planar_line_is_left_out(tmp_path):
    doc = _square_doc()
    doc.modelspace().add_line((0, 0, 0), (1, 1, 2))
    with pytest.warns(QuadblockWarning, match=r"LINE #\w+ on layer '0' cannot be used"):
        read(_save(doc, tmp_path))


def test_non_planar_line_alone_is_unsupported(tmp_path):
    doc, msp = _new()
    msp.add_line((0, 0, 0), (1, 1, 2))
    with pytest.raises(UnsupportedEntityError, match=r"LINE #\w+ on layer '0' cannot be used"):
        read(_save(doc, tmp_path))


def test_tilted_arc_is_left_out(tmp_path):
    doc = _square_doc()
    doc.modelspace().add_arc((0, 0), 1, 0, 90, dxfattribs={"extrusion": (1, 0, 0)})
    with pytest.warns(QuadblockWarning, match="not parallel to XY"):
        read(_save(doc, tmp_path))


def test_tilted_circle_alone_is_unsupported(tmp_path):
    doc, msp = _new()
    msp.add_circle((0, 0), 1, dxfattribs={"extrusion": (1, 0, 0)})
    with pytest.raises(UnsupportedEntityError, match="not parallel to XY"):
        read(_save(doc, tmp_path))


def test_solid_in_a_block_is_left_out(tmp_path):
    doc = _square_doc()
    block = doc.blocks.new("FILL")
    block.add_solid([(0, 0), (1, 0), (0, 1)])
    ref = doc.modelspace().add_blockref("FILL", (5, 5), dxfattribs={"layer": "fills"})
    with pytest.warns(QuadblockWarning) as caught:
        read(_save(doc, tmp_path))
    message = str(caught[0].message)
    assert f"SOLID on layer 'fills' in block 'FILL' of INSERT #{ref.dxf.handle}" in message


# -- the bundled example ------------------------------------------------------------------------


def _check_bracket(domain) -> None:
    # Convex 90° corners (n = 1) at (0, 0), (100, 0), (0, 60); the concave 270° corner (n = 3)
    # at (30, 25); the two fillets are tangent and the holes round: no other corner.
    # N_R = (1 + 1 + 1 - 1) - 4 chi = 2 + 4 = 6.
    assert len(domain.holes) == 2
    assert domain.chi == -1
    corners = sorted((c.point, round(c.angle_deg, 6), c.n) for c in domain.corners)
    assert corners == [
        ((0.0, 0.0), 90.0, 1),
        ((0.0, 60.0), 90.0, 1),
        ((30.0, 25.0), 270.0, 3),
        ((100.0, 0.0), 90.0, 1),
    ]
    assert domain.n_r == 6
    assert sorted(c.kind for c in domain.outer.curves).count("arc") == 2
    assert set(domain.outer.names) == {"outline"}
    assert all(set(h.names) == {"holes"} for h in domain.holes)
    x0, y0, x1, y1 = domain.bounds
    assert x1 - x0 <= 100 + 1e-9 and y1 - y0 <= 60 + 1e-9
    fillets = 2 * (1 - math.pi / 4) * 10**2
    holes = 2 * math.pi * 6**2
    assert domain.area == pytest.approx(100 * 25 + 30 * 35 - fillets - holes, rel=1e-5)


def test_bracket_example():
    domains = read(EXAMPLES / "bracket.dxf")
    assert len(domains) == 1
    _check_bracket(domains[0])


def test_bracket_script_matches_the_committed_file(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "make_bracket_dxf", EXAMPLES / "make_bracket_dxf.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.make_bracket(tmp_path / "bracket.dxf")
    (fresh,) = read(tmp_path / "bracket.dxf")
    _check_bracket(fresh)
    assert_same_domain(fresh, read(EXAMPLES / "bracket.dxf")[0])
