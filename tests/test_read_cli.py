"""The readers' options and answers on the command line (issue 13): ``--layer`` repeated,
``--snap``, ``--face`` on a BREP, one-line refusals without output, warnings in the report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import ezdxf
import pytest

from quadblock.cli.main import main


def _drawing(tmp_path: Path, name: str = "drawing.dxf") -> Path:
    """Three layers: a 4 x 2 plate on 'a', a 2 x 2 plate on 'b', a circle on 'c' crossing 'a'."""
    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (4, 0), (4, 2), (0, 2)], close=True, dxfattribs={"layer": "a"})
    msp.add_lwpolyline([(10, 0), (12, 0), (12, 2), (10, 2)], close=True, dxfattribs={"layer": "b"})
    msp.add_circle((1, 1), 3, dxfattribs={"layer": "c"})
    path = tmp_path / name
    doc.saveas(path)
    return path


def _gap(tmp_path: Path) -> Path:
    """A 2 x 1 outline of four lines whose last one stops 4e-4 of the diagonal short."""
    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    gap = 4e-4 * math.sqrt(5.0)
    for a, b in [((0, 0), (2, 0)), ((2, 0), (2, 1)), ((2, 1), (0, 1)), ((0, 1), (0, gap))]:
        msp.add_line(a, b)
    path = tmp_path / "gap.dxf"
    doc.saveas(path)
    return path


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err
    return err


def test_layer_repeats_and_reads_the_named_layers_only(tmp_path, capsys):
    path = _drawing(tmp_path)
    assert main(["info", str(path), "--layer", "a", "--layer", "B"]) == 0
    out = capsys.readouterr().out
    assert "region 1 of 2" in out and "area = 8" in out and "area = 4" in out
    assert "[c]" not in out


def test_every_layer_at_once_is_refused_in_one_line_naming_the_crossing(tmp_path, capsys):
    path = _drawing(tmp_path)
    assert main(["info", str(path)]) == 2
    err = _one_error_line(capsys)
    assert f"{path}: LWPOLYLINE" in err and "crosses CIRCLE" in err


def test_a_file_named_like_an_option_keeps_its_name_in_the_error(tmp_path, capsys, monkeypatch):
    # "layers.dxf: ..." is a path, not the library's ``layers`` parameter to name as --layer.
    _drawing(tmp_path, "layers.dxf")
    monkeypatch.chdir(tmp_path)
    assert main(["info", "layers.dxf"]) == 2
    assert _one_error_line(capsys).startswith("error: layers.dxf: LWPOLYLINE")


def test_snap_closes_a_gap_that_the_default_reports_with_the_nearest_end(tmp_path, capsys):
    path = _gap(tmp_path)
    out = tmp_path / "gap.vtu"
    assert main(["mesh", str(path), "--size", "0.25", "-o", str(out)]) == 2
    err = _one_error_line(capsys)
    assert "open chain" in err and "the nearest free end is (0, 0)" in err
    assert not out.exists()
    assert main(["mesh", str(path), "--size", "0.25", "--snap", "1e-3", "-o", str(out)]) == 0
    assert out.exists()


@pytest.mark.cad
def test_face_picks_a_planar_face_of_a_brep_solid(tmp_path, capsys):
    gmsh = pytest.importorskip("gmsh")
    path = tmp_path / "box.brep"
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.addBox(0, 0, 0, 1, 2, 3)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    assert main(["info", str(path)]) == 2
    assert "choose one of its 6 faces" in _one_error_line(capsys)
    areas = []
    for k in range(1, 7):
        assert main(["info", str(path), "--face", str(k)]) == 0
        (line,) = [s for s in capsys.readouterr().out.splitlines() if "area = " in s]
        areas.append(float(line.split("area = ")[1].split()[0]))
    assert sorted(areas) == pytest.approx([2, 2, 3, 3, 6, 6])
    assert main(["info", str(path), "--face", "7"]) == 2
    assert "--face 7, but the model has 6 face(s)" in _one_error_line(capsys)


def test_longitude_latitude_warning_is_one_line_and_in_the_report(tmp_path, capsys):
    # Surveyed: fractions of a degree to five decimals, which drawn shapes do not have.
    ring = [[2.29451, 48.85012], [2.31, 48.85], [2.31, 48.87], [2.29, 48.87], [2.29451, 48.85012]]
    path = tmp_path / "paris.geo.json"
    path.write_text(
        json.dumps({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}})
    )
    report = tmp_path / "report.json"
    out = tmp_path / "paris.vtu"
    assert (
        main(["mesh", str(path), "--size", "0.005", "-o", str(out), "--report", str(report)]) == 0
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"warning: {path}: the coordinates look like")
    (warning,) = json.loads(report.read_text())["warnings"]
    assert "longitude and latitude" in warning
