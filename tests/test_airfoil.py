"""Airfoil ``.dat`` files (Selig, Lednicer) fitted by a B-spline, in a far field, meshed.

The files are written here from the NACA 4-digit formulas (the closed-trailing-edge variant,
whose last coefficient is -0.1036, and the classic one, -0.1015, with a blunt trailing edge),
so the true section is known between the points.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

import quadblock
from quadblock.cli.main import main
from quadblock.errors import InvalidGeometryError, OptionError, ReadError
from quadblock.geometry.curves import BSplineCurve, LineSegment
from quadblock.readers.airfoil import (
    BOX_PATCHES,
    CIRCLE_PATCH,
    FarField,
    PlacedAirfoil,
    Placement,
    airfoil_domain,
    read_section,
)


def naca4(code: str, *, blunt: bool, n: int = 4000) -> tuple[np.ndarray, np.ndarray]:
    """Upper and lower sides of a NACA 4-digit section, leading edge to trailing edge,
    ``n + 1`` points each in cosine spacing: ``(n + 1, 2)`` float each."""
    m, p, t = int(code[0]) / 100, int(code[1]) / 10, int(code[2:]) / 100
    x = 0.5 * (1 - np.cos(np.linspace(0, math.pi, n + 1)))
    last = -0.1015 if blunt else -0.1036
    yt = 5 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 + last * x**4)
    if m == 0:
        yc, slope = np.zeros_like(x), np.zeros_like(x)
    else:
        front = x < p
        yc = np.where(
            front, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * x - x**2)
        )
        slope = np.where(front, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
    theta = np.arctan(slope)
    upper = np.column_stack([x - yt * np.sin(theta), yc + yt * np.cos(theta)])
    lower = np.column_stack([x + yt * np.sin(theta), yc - yt * np.cos(theta)])
    return upper, lower


def _rows(points) -> str:
    return "".join(f" {x:.6f}  {y:.6f}\n" for x, y in points)


def write_selig(path, code: str, *, blunt: bool, n: int = 60, title: bool = True):
    upper, lower = naca4(code, blunt=blunt, n=n)
    text = (f"NACA {code}\n" if title else "") + _rows(np.concatenate([upper[::-1], lower[1:]]))
    path.write_text(text)
    return path


def write_lednicer(path, code: str, *, blunt: bool, n: int = 60):
    upper, lower = naca4(code, blunt=blunt, n=n)
    text = f"NACA {code}\n{n + 1:.0f}.  {n + 1:.0f}.\n\n{_rows(upper)}\n{_rows(lower)}"
    path.write_text(text)
    return path


def true_outline(code: str, *, blunt: bool) -> Polygon:
    upper, lower = naca4(code, blunt=blunt)
    return Polygon(np.concatenate([upper[::-1], lower[1:]]))


def airfoil_curves(domain):
    (hole,) = domain.holes
    return hole.curves


def dense(curves, count: int = 20000) -> np.ndarray:
    return np.concatenate([c.point(np.linspace(0, 1, count)) for c in curves])


FILES = {
    "selig_sharp_0012": (write_selig, "0012", False),
    "selig_blunt_2412": (write_selig, "2412", True),
    "lednicer_sharp_4415": (write_lednicer, "4415", False),
    "lednicer_blunt_0012": (write_lednicer, "0012", True),
}


@pytest.fixture(params=sorted(FILES))
def dat_file(request, tmp_path):
    writer, code, blunt = FILES[request.param]
    path = writer(tmp_path / f"{request.param}.dat", code, blunt=blunt)
    return path, code, blunt


def test_every_file_point_lies_on_the_fit(dat_file):
    path, code, blunt = dat_file
    (domain,) = quadblock.read(path)
    curve = LineString(dense(airfoil_curves(domain)))
    upper, lower = naca4(code, blunt=blunt, n=60)
    points = np.round(np.concatenate([upper, lower]), 6)
    if not blunt:  # the two trailing-edge points are one
        points = points[np.hypot(*(points - [1, 0]).T) > 1e-9]
    assert shapely.distance(curve, shapely.points(points)).max() < 1e-7


def test_fit_follows_the_formula_between_the_points(dat_file):
    path, code, blunt = dat_file
    (domain,) = quadblock.read(path)
    curve = LineString(dense(airfoil_curves(domain)))
    upper, lower = naca4(code, blunt=blunt, n=400)
    deviation = shapely.distance(curve, shapely.points(np.concatenate([upper, lower]))).max()
    assert deviation < 2e-5  # of the chord, with 61 points a side (measured: 1e-6 to 5e-6)


def test_leading_edge_is_kept_smooth_and_nothing_overshoots_it(dat_file):
    path, code, blunt = dat_file
    (domain,) = quadblock.read(path)
    points = dense(airfoil_curves(domain))
    assert LineString(points).distance(Point(0, 0)) < 1e-7  # through the leading edge
    assert points[:, 0].min() > true_outline(code, blunt=blunt).bounds[0] - 1e-5
    # The leading edge is no corner: only the trailing edge's corners are on the airfoil.
    airfoil_corners = [c for c in domain.corners if c.loop == 1]
    assert all(c.point[0] > 0.99 for c in airfoil_corners)
    (spline,) = [c for c in airfoil_curves(domain) if isinstance(c, BSplineCurve)]
    at_knots = spline.point(spline.knots[4:-4])  # the knots run over [0, 1]
    assert np.hypot(*at_knots.T).min() < 1e-12  # the leading edge is a knot of the fit
    if code == "0012":  # symmetric data, a symmetric fit: a vertical tangent at the nose
        t = np.linspace(0, 1, 200001)
        nose = t[np.argmin(np.hypot(*spline.point(t).T))]
        assert abs(spline.tangent(nose)[0]) < 0.02


def test_area_of_the_fitted_section_is_the_formula_area(dat_file):
    path, code, blunt = dat_file
    (domain,) = quadblock.read(path)
    fitted = Polygon(dense(airfoil_curves(domain)))
    assert fitted.is_valid
    assert fitted.area == pytest.approx(true_outline(code, blunt=blunt).area, rel=5e-6)
    box = shapely.box(-1.5, -1, 2.5, 1)
    assert domain.area == pytest.approx(box.area - fitted.area, rel=1e-6)


def test_sharp_trailing_edge_is_one_closed_spline(tmp_path):
    (domain,) = quadblock.read(write_selig(tmp_path / "s.dat", "2412", blunt=False))
    (spline,) = airfoil_curves(domain)
    assert isinstance(spline, BSplineCurve)
    np.testing.assert_allclose(spline.start, spline.end, atol=0)


def test_blunt_trailing_edge_is_a_line_between_its_ends(tmp_path):
    (domain,) = quadblock.read(write_lednicer(tmp_path / "b.dat", "0012", blunt=True))
    curves = airfoil_curves(domain)
    assert sorted(type(c).__name__ for c in curves) == ["BSplineCurve", "LineSegment"]
    (line,) = [c for c in curves if isinstance(c, LineSegment)]
    assert line.length == pytest.approx(2 * 0.00126, abs=2e-6)
    assert domain.holes[0].names == ("airfoil", "airfoil")


@pytest.mark.parametrize("code", ["0012", "4415"])
def test_lednicer_and_selig_files_give_the_same_points(code, tmp_path):
    selig = read_section(write_selig(tmp_path / "s.dat", code, blunt=True))
    lednicer = read_section(write_lednicer(tmp_path / "l.dat", code, blunt=True))
    assert selig.name == lednicer.name == f"NACA {code}"
    np.testing.assert_array_equal(selig.points, lednicer.points)
    assert lednicer.leading_edge == 60  # where the file's two sides meet


def test_selig_leading_edge_is_the_point_farthest_from_the_trailing_edge(tmp_path):
    # XFOIL's definition; on a cambered section it need not be the formula's (0, 0).
    section = read_section(write_selig(tmp_path / "s.dat", "4415", blunt=False))
    distance = np.hypot(*(section.points - section.trailing_edge).T)
    assert section.leading_edge == int(np.argmax(distance))
    assert section.chord == pytest.approx(distance.max())


def test_selig_file_without_a_title_is_named_after_the_file(tmp_path):
    section = read_section(write_selig(tmp_path / "wing.dat", "0012", blunt=False, title=False))
    assert section.name == "wing"
    assert section.chord == pytest.approx(1.0)


def test_default_far_field_is_a_box_of_4_by_2_chords_with_named_sides(tmp_path):
    (domain,) = quadblock.read(write_selig(tmp_path / "s.dat", "0012", blunt=False))
    outer = domain.outer
    assert outer.names == BOX_PATCHES
    xs, ys = zip(*(c.start for c in outer.curves), strict=True)
    assert (min(xs), max(xs), min(ys), max(ys)) == (-1.5, 2.5, -1.0, 1.0)
    assert domain.holes[0].names == ("airfoil",)


def test_placement_scales_moves_and_pitches_nose_up(tmp_path):
    section = read_section(write_selig(tmp_path / "s.dat", "0012", blunt=False))
    placed = Placement(chord=2.0, at=(3.0, 1.0), angle_deg=10.0, pivot=0.25).transform(section)
    le, te = placed[section.leading_edge], placed[0]
    assert np.hypot(*(te - le)) == pytest.approx(2.0, rel=1e-6)
    assert math.degrees(math.atan2(le[1] - te[1], te[0] - le[0])) == pytest.approx(10.0)
    quarter_chord = le + 0.25 * (te - le)  # the pivot stays where it was put
    np.testing.assert_allclose(quarter_chord, [3.5, 1.0], atol=1e-9)


@pytest.mark.parametrize(
    "text, message",
    [
        ("NACA\n1 0\n0.5 x\n", "line 3: expected two numbers"),
        ("NACA\n61. 61.\n1 0\n0 0\n", r"Lednicer counts 61 \+ 61 but the file holds 2 points"),
        ("NACA\n1 0\n0 0\n1 0.01\n", "each side needs 3 points"),
        ("NACA\n1 nan\n0 0\n1 0\n", "coordinates must be finite"),
    ],
)
def test_bad_files_are_refused_naming_the_line(text, message, tmp_path):
    path = tmp_path / "bad.dat"
    path.write_text(text)
    with pytest.raises((ReadError, InvalidGeometryError), match=message):
        quadblock.read(path)


def test_file_with_a_latin1_title_is_read(tmp_path):
    path = write_selig(tmp_path / "e387.dat", "0012", blunt=False)
    path.write_bytes("Eppler E387 (Re 2·10^5)\n".encode("latin-1") + path.read_bytes()[10:])
    assert read_section(path).name == "Eppler E387 (Re 2·10^5)"


def test_json_inline_points_in_millimetres_are_not_taken_for_lednicer_counts(tmp_path):
    upper, lower = naca4("0012", blunt=True, n=40)
    points = np.concatenate([upper[::-1], lower[1:]]) * (2 / upper[-1, 1])  # chord 1587 mm
    points[[0, -1]] = np.round(points[[0, -1]])  # (1587, 2): as a Lednicer count line would be
    document = {"airfoils": [{"points": points.tolist(), "chord": 1}]}
    (tmp_path / "mm.json").write_text(json.dumps(document))
    (domain,) = quadblock.read(tmp_path / "mm.json")
    assert sum(c.length for c in domain.holes[0].curves) == pytest.approx(2.04, abs=0.02)


def test_far_field_specifications_parse_and_refuse_nonsense():
    assert FarField.parse("box:20x10:5") == FarField("box", 20, 10, 5)
    assert FarField.parse("circle:15") == FarField("circle", radius=15)
    for bad in ("box:3", "circle:-1", "ring:3", "box:4x2:9"):
        with pytest.raises(OptionError):
            FarField.parse(bad)


def test_airfoil_outside_the_far_field_is_refused(tmp_path):
    section = read_section(write_selig(tmp_path / "s.dat", "0012", blunt=False))
    far = PlacedAirfoil(section, Placement(at=(0.0, 5.0)), "flap")
    with pytest.raises(InvalidGeometryError, match="airfoil 'flap' lies outside"):
        airfoil_domain([PlacedAirfoil(section), far])


# -- meshing --------------------------------------------------------------------------------


def _check_mesh(result, domain):
    mesh = result.mesh
    assert mesh.n_quads > 0
    area = result.quality.signed_area
    assert area.min() > 0
    assert area.sum() == pytest.approx(domain.area, rel=5e-3)


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize("blunt", [False, True], ids=["sharp", "blunt"])
def test_airfoil_in_the_default_box_meshes(method, blunt, tmp_path):
    path = write_selig(tmp_path / "s.dat", "2412", blunt=blunt)
    (domain,) = quadblock.read(path)
    result = quadblock.mesh(domain, method=method)
    _check_mesh(result, domain)
    assert "airfoil" in result.mesh.patch_names


@pytest.mark.parametrize("method", ["ma", "offset"])
def test_airfoil_in_a_circle_meshes(method, tmp_path):
    path = write_selig(tmp_path / "s.dat", "0012", blunt=False)
    (domain,) = quadblock.read(path, farfield=FarField("circle", radius=3))
    assert domain.outer.names == (CIRCLE_PATCH,)
    _check_mesh(quadblock.mesh(domain, method=method), domain)


def _flap_document(tmp_path) -> dict:
    write_lednicer(tmp_path / "main.dat", "2412", blunt=False)
    write_selig(tmp_path / "flap.dat", "0012", blunt=False)
    return {
        "name": "main and flap",
        "farfield": {"type": "box", "length": 4, "height": 2, "upstream": 1},
        "airfoils": [
            {"file": "main.dat", "name": "main"},
            {
                "file": "flap.dat",
                "name": "flap",
                "chord": 0.3,
                "at": [1.1, -0.1],
                "angle_deg": 15,
                "pivot": 0,
            },
        ],
    }


@pytest.mark.parametrize("method", ["ma", "offset"])
def test_main_element_with_a_flap_from_json_meshes(method, tmp_path):
    (tmp_path / "wing.json").write_text(json.dumps(_flap_document(tmp_path)))
    (domain,) = quadblock.read(tmp_path / "wing.json")
    assert [h.names[0] for h in domain.holes] == ["main", "flap"]
    result = quadblock.mesh(domain, method=method)
    _check_mesh(result, domain)
    assert {"main", "flap", "inlet", "outlet", "top", "bottom"} <= set(result.mesh.patch_names)


def test_json_airfoil_entry_refuses_unknown_keys_naming_the_airfoil(tmp_path):
    document = _flap_document(tmp_path)
    document["airfoils"][1]["angle"] = 20
    (tmp_path / "wing.json").write_text(json.dumps(document))
    with pytest.raises(InvalidGeometryError, match="airfoil 2: unknown key 'angle'"):
        quadblock.read(tmp_path / "wing.json")


def test_json_airfoil_with_its_own_outer_loop_and_inline_points(tmp_path):
    upper, lower = naca4("0012", blunt=False, n=40)
    document = {
        "outer": [[-1, -1], [3, -1], [3, 1], [-1, 1]],
        "airfoils": [{"points": np.concatenate([upper[::-1], lower[1:]]).tolist(), "angle_deg": 5}],
    }
    (tmp_path / "a.json").write_text(json.dumps(document))
    (domain,) = quadblock.read(tmp_path / "a.json")
    assert domain.outer.curves[0].start.tolist() == [-1, -1]
    te = domain.holes[0].curves[0].start
    assert te[1] == pytest.approx(-0.75 * math.sin(math.radians(5)), abs=1e-9)


# -- the command line -----------------------------------------------------------------------


def test_cli_meshes_a_dat_file_in_a_circle(tmp_path, capsys):
    path = write_selig(tmp_path / "naca0012.dat", "0012", blunt=False)
    out = tmp_path / "mesh.vtu"
    assert main(["mesh", str(path), "--farfield", "circle:3", "-o", str(out)]) == 0
    assert out.is_file()
    assert "naca0012.dat:" in capsys.readouterr().out


def test_cli_refuses_a_bad_far_field_with_exit_2(tmp_path, capsys):
    path = write_selig(tmp_path / "naca0012.dat", "0012", blunt=False)
    assert main(["info", str(path), "--farfield", "box:3"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: far field 'box:3'") and err.count("\n") == 1


def test_bundled_examples_are_a_sharp_selig_and_a_blunt_lednicer_file():
    examples = Path(__file__).resolve().parents[1] / "examples"
    (sharp,) = quadblock.read(examples / "naca0012.dat")
    (blunt,) = quadblock.read(examples / "naca4412.dat")
    assert [type(c).__name__ for c in sharp.holes[0].curves] == ["BSplineCurve"]
    assert len(blunt.holes[0].curves) == 2
    assert read_section(examples / "naca4412.dat").leading_edge == 60
