"""DXF drawings as people make them (issue 13): construction lines, layers, gaps, hatches, OCS.

Every file that reads is checked against an independent flattening: ezdxf's own paths,
flattened and turned into an area by shapely's ``build_area``, within 1e-3.
"""

from __future__ import annotations

from pathlib import Path

import ezdxf
import pytest

from independent_areas import dxf_area
from quadblock.errors import InputError, InvalidGeometryError, QuadblockWarning
from quadblock.readers import read


def _new():
    doc = ezdxf.new("R2010")
    return doc, doc.modelspace()


def _save(doc, tmp_path: Path, name: str = "drawing.dxf") -> Path:
    path = tmp_path / name
    doc.saveas(path)
    return path


def _check_area(path: Path, domains, layers=None) -> None:
    expected = dxf_area(path, layers)
    assert sum(d.area for d in domains) == pytest.approx(expected, rel=1e-3)


def _rectangle(msp, x0, y0, x1, y1, layer="outline"):
    p = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    for i in range(4):
        msp.add_line(p[i], p[(i + 1) % 4], dxfattribs={"layer": layer})


def test_open_construction_lines_beside_an_outline_are_left_out_with_one_warning(tmp_path):
    doc, msp = _new()
    _rectangle(msp, 0, 0, 4, 2)
    msp.add_line((-1, 1), (5, 1), dxfattribs={"layer": "axes"})  # crosses the outline
    msp.add_line((4, 2), (6, 3), dxfattribs={"layer": "axes"})  # touches a corner
    msp.add_line((10, 10), (11, 10), dxfattribs={"layer": "notes"})
    path = _save(doc, tmp_path)
    with pytest.warns(QuadblockWarning) as caught:
        domains = read(path, layers=["outline", "notes"])
    (message,) = [str(w.message) for w in caught]
    assert "left out 1 entity that belongs to no closed loop, on layer(s) 'notes'" in message
    assert sum(d.area for d in domains) == pytest.approx(8.0)
    _check_area(path, domains, layers={"outline"})


def test_dangling_line_at_a_corner_does_not_pull_the_chain_off_the_outline(tmp_path):
    doc, msp = _new()
    _rectangle(msp, 0, 0, 4, 2)
    msp.add_line((4, 2), (6, 3), dxfattribs={"layer": "axes"})
    path = _save(doc, tmp_path)
    with pytest.warns(QuadblockWarning, match=r"left out 1 entity .* on layer\(s\) 'axes'"):
        (domain,) = read(path)
    assert domain.area == pytest.approx(8.0)
    assert set(domain.outer.names) == {"outline"}


def test_layer_picks_one_drawing_of_several(tmp_path):
    doc, msp = _new()
    _rectangle(msp, 0, 0, 4, 2, layer="part_a")
    msp.add_circle((1, 1), 3, dxfattribs={"layer": "part_b"})  # would cross part_a
    path = _save(doc, tmp_path)
    (a,) = read(path, layers=["part_a"])
    assert a.area == pytest.approx(8.0)
    (b,) = read(path, layers=["PART_B"])  # DXF layer names are case-insensitive
    _check_area(path, [b], layers={"part_b"})


def test_unknown_layer_names_the_layers_there_are(tmp_path):
    doc, msp = _new()
    _rectangle(msp, 0, 0, 4, 2, layer="part_a")
    with pytest.raises(InvalidGeometryError, match=r"no entity on layer\(s\) 'wall'.*'part_a'"):
        read(_save(doc, tmp_path), layers=["wall"])


def test_gap_of_4e_4_in_a_drawing_of_ten_is_snapped_by_default(tmp_path):
    doc, msp = _new()
    msp.add_line((0, 0), (10, 0))
    msp.add_line((10, 0), (10, 5))
    msp.add_line((10, 5), (0, 5))
    msp.add_line((0, 5), (0, 4e-4))  # 3.6e-5 of the diagonal
    path = _save(doc, tmp_path)
    (domain,) = read(path)
    # One line's end moved onto the other's: the area changes by the gap's sliver only.
    assert domain.area == pytest.approx(50.0, rel=1e-4)
    assert len(domain.outer.curves) == 4


def test_a_loop_whose_gap_is_bridged_is_named_after_its_first_entity(tmp_path):
    # Bridging moves the first line's start onto the last line's end: the loop was then
    # named "the loop through loop 1", after its own number.
    doc, msp = _new()
    first = msp.add_line((0, 0), (10, 0))
    msp.add_line((10, 0), (10, 5))
    msp.add_line((10, 5), (0, 5))
    msp.add_line((0, 5), (0, 4e-4))
    (domain,) = read(_save(doc, tmp_path))
    assert domain.outer.label == f"the loop through LINE #{first.dxf.handle} on layer '0'"


def test_gap_of_4e_4_needs_snap_and_the_error_gives_the_gap(tmp_path):
    doc, msp = _new()
    diagonal = 5.0**0.5
    gap = 4e-4 * diagonal
    msp.add_line((0, 0), (2, 0))
    msp.add_line((2, 0), (2, 1))
    msp.add_line((2, 1), (0, 1))
    msp.add_line((0, 1), (0, gap))
    path = _save(doc, tmp_path)
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    message = str(info.value)
    assert "open chain" in message and "nearest free end is (0, 0)" in message
    assert f"{gap:.3g} away" in message
    (domain,) = read(path, snap=1e-3)
    assert domain.area == pytest.approx(2.0, rel=1e-3)
    assert len(domain.outer.curves) == 4


def test_hatch_only_boundaries_become_loops(tmp_path):
    doc, msp = _new()
    hatch = msp.add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (4, 0), (4, 3), (0, 3)], is_closed=True)
    edges = hatch.paths.add_edge_path()
    edges.add_line((1, 1), (2, 1))
    edges.add_arc((2, 1.5), 0.5, -90, 90)
    edges.add_line((2, 2), (1, 2))
    edges.add_line((1, 2), (1, 1))
    path = _save(doc, tmp_path)
    (domain,) = read(path)
    assert len(domain.holes) == 1
    assert sorted(c.kind for c in domain.holes[0].curves) == ["arc", "line", "line", "line"]
    assert domain.area == pytest.approx(12.0 - 1.0 - 0.5 * 3.141592653589793 * 0.25)
    _check_area(path, [domain])


def test_hatch_edge_paths_of_ellipses_and_splines_keep_their_curves(tmp_path):
    doc, msp = _new()
    hatch = msp.add_hatch()
    edges = hatch.paths.add_edge_path()
    # A half ellipse over (0, 0)-(4, 0), closed below by a spline through (2, -1).
    edges.add_ellipse((2, 0), major_axis=(2, 0), ratio=0.5, start_angle=0, end_angle=180)
    edges.add_spline(fit_points=[(0, 0), (2, -1), (4, 0)])
    path = _save(doc, tmp_path)
    (domain,) = read(path)
    assert sorted(c.kind for c in domain.outer.curves) == ["bspline", "elliptical_arc"]
    assert not domain.holes and domain.outer.signed_area > 0
    _check_area(path, [domain])


def test_hatch_beside_its_drawn_outline_adds_nothing(tmp_path):
    doc, msp = _new()
    _rectangle(msp, 0, 0, 4, 2)
    hatch = msp.add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (4, 0), (4, 2), (0, 2)], is_closed=True)
    (domain,) = read(_save(doc, tmp_path))
    assert domain.area == pytest.approx(8.0) and not domain.holes


def test_ocs_mirrored_arcs_bound_the_region_they_draw(tmp_path):
    # Extrusion (0, 0, -1): OCS x is WCS -x, arcs run clockwise seen from +Z.
    doc, msp = _new()
    mirrored = {"extrusion": (0, 0, -1)}
    # A slot: two half circles of radius 1 at WCS x = 0 and x = 4 joined by lines.
    msp.add_arc((0, 0), 1, 270, 90, dxfattribs=mirrored)  # WCS: the left half at x = 0
    msp.add_arc((-4, 0), 1, 90, 270, dxfattribs=mirrored)  # WCS: the right half at x = 4
    msp.add_line((0, 1), (4, 1))
    msp.add_line((0, -1), (4, -1))
    path = _save(doc, tmp_path)
    (domain,) = read(path)
    assert domain.bounds == pytest.approx((-1.0, -1.0, 5.0, 1.0))
    assert domain.area == pytest.approx(8.0 + 3.141592653589793)
    _check_area(path, [domain])


def test_entities_at_a_non_zero_elevation_are_taken(tmp_path):
    doc, msp = _new()
    msp.add_lwpolyline([(0, 0), (3, 0), (3, 2), (0, 2)], close=True, dxfattribs={"elevation": 7.5})
    msp.add_circle((1.5, 1), 0.5, dxfattribs={"elevation": 7.5})
    msp.add_line((10, 0, 2), (11, 0, 2))
    msp.add_line((11, 0, 2), (10, 1, 2))
    msp.add_line((10, 1, 2), (10, 0, 2))
    path = _save(doc, tmp_path)
    domains = read(path)
    assert sorted(round(d.area, 6) for d in domains) == [
        0.5,
        round(6 - 0.25 * 3.141592653589793, 6),
    ]
    _check_area(path, domains)


def test_ezdxf_log_lines_do_not_reach_stderr(tmp_path, capfd):
    doc, msp = _new()
    first = msp.add_lwpolyline([(0, 0), (1, 0), (1, 1)], close=True)
    second = msp.add_line((5, 5), (6, 6))
    path = _save(doc, tmp_path)
    # Two entities with one handle: ezdxf logs "Found non-unique entity handle".
    text = path.read_text().replace(f"\n  5\n{second.dxf.handle}\n", f"\n  5\n{first.dxf.handle}\n")
    path.write_text(text)
    capfd.readouterr()
    with pytest.warns(QuadblockWarning, match="left out 1 entity"):
        (domain,) = read(path)
    assert domain.area == pytest.approx(0.5)
    assert capfd.readouterr().err == ""


def test_minsert_past_the_expansion_limit_is_refused_before_the_work(tmp_path):
    doc, msp = _new()
    block = doc.blocks.new("CELL")
    block.add_circle((0, 0), 0.1)
    ref = msp.add_blockref("CELL", (0, 0))
    ref.grid(size=(100_000, 100_000), spacing=(1, 1))
    with pytest.raises(InputError, match=r"more than the limit of .* max_expansion="):
        read(_save(doc, tmp_path))


def test_nested_blocks_past_the_expansion_limit_are_refused(tmp_path):
    doc, msp = _new()
    doc.blocks.new("B0").add_circle((0, 0), 0.1)
    for k in range(1, 31):
        block = doc.blocks.new(f"B{k}")
        block.add_blockref(f"B{k - 1}", (0, 0))
        block.add_blockref(f"B{k - 1}", (1, 0))
    msp.add_blockref("B30", (0, 0))
    with pytest.raises(InputError, match="max_expansion="):
        read(_save(doc, tmp_path))


def test_blocks_nested_past_the_depth_limit_are_refused(tmp_path):
    doc, msp = _new()
    doc.blocks.new("B0").add_circle((0, 0), 1)
    for k in range(1, 10):
        doc.blocks.new(f"B{k}").add_blockref(f"B{k - 1}", (0, 0))
    msp.add_blockref("B9", (0, 0))
    path = _save(doc, tmp_path)
    with pytest.raises(InputError, match="max_depth="):
        read(path, max_depth=5)
    (domain,) = read(path)
    assert domain.area == pytest.approx(3.141592653589793, rel=1e-9)


def test_cli_prints_each_warning_on_one_line_and_the_report_lists_them(tmp_path, capsys):
    import json

    from quadblock.cli.main import main

    doc, msp = _new()
    _rectangle(msp, 0, 0, 2, 1)
    msp.add_line((5, 5), (6, 6), dxfattribs={"layer": "axes"})
    path = _save(doc, tmp_path)
    assert main(["info", str(path)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"warning: {path}: left out 1 entity")
    report = tmp_path / "report.json"
    assert main(["mesh", str(path), "--size", "0.25", "--report", str(report)]) == 0
    (warning,) = json.loads(report.read_text())["warnings"]
    assert warning.startswith(f"{path}: left out 1 entity that belongs to no closed loop")
