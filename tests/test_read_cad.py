"""STEP / IGES through gmsh: files written here with gmsh's OpenCASCADE kernel, read back.

The tests that need gmsh are marked ``cad`` and skipped when it is not installed; the
missing-dependency message is tested without it.
"""

from __future__ import annotations

import math
import re
import signal
import sys

import numpy as np
import pytest

from canonical import (
    BEZIER_TANGENT,
    DISC,
    L_SHAPE,
    PLATE_WITH_HOLE,
    TRIANGLE,
    assert_same_domain,
)
from quadblock.errors import (
    InputError,
    InvalidGeometryError,
    MissingDependencyError,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.readers import read
from quadblock.readers.cad import read_cad

cad = pytest.mark.cad

# -- writing CAD files with gmsh --------------------------------------------------------------


def _write(tmp_path, name, build, formats=("step", "iges")):
    """Build a model with ``build(gmsh)`` and write it in each format; ``(paths, result)``."""
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        # What a read with unit="M" left in OpenCASCADE (its unit outlives gmsh.finalize)
        # would scale the file written here: the models are in millimetres.
        gmsh.option.setString("Geometry.OCCTargetUnit", "MM")
        gmsh.model.add(name)
        result = build(gmsh)
        gmsh.model.occ.synchronize()
        paths = []
        for ext in formats:
            path = tmp_path / f"{name}.{ext}"
            gmsh.write(str(path))
            paths.append(path)
    finally:
        gmsh.finalize()
    return paths, result


def _plate_with_hole(gmsh):
    occ = gmsh.model.occ
    plate = occ.addRectangle(0, 0, 0, 4, 2)
    hole = occ.addDisk(2, 1, 0, 0.5, 0.5)
    occ.cut([(2, plate)], [(2, hole)])


def _disc(gmsh):
    gmsh.model.occ.addDisk(0, 0, 0, 1, 1)


def _polygon_face(points):
    def build(gmsh):
        occ = gmsh.model.occ
        tags = [occ.addPoint(x, y, 0) for x, y in points]
        lines = [occ.addLine(tags[i], tags[(i + 1) % len(tags)]) for i in range(len(tags))]
        occ.addPlaneSurface([occ.addCurveLoop(lines)])

    return build


def _bspline_tangent(gmsh):
    # BEZIER_TANGENT with the Bézier given as a B-spline through 4 poles (one span).
    occ = gmsh.model.occ
    p = [occ.addPoint(x, y, 0) for x, y in [(0, 0), (2, 0), (3, 0), (3, 2), (2, 2), (0, 2)]]
    curves = [
        occ.addLine(p[0], p[1]),
        occ.addBSpline(p[1:5]),
        occ.addLine(p[4], p[5]),
        occ.addLine(p[5], p[0]),
    ]
    occ.addPlaneSurface([occ.addCurveLoop(curves)])


CANONICAL_CAD = [
    (PLATE_WITH_HOLE, _plate_with_hole),
    (DISC, _disc),
    (L_SHAPE, _polygon_face(L_SHAPE.data["outer"])),
    (TRIANGLE, _polygon_face(TRIANGLE.data["outer"])),
    (BEZIER_TANGENT, _bspline_tangent),
]


def _kinds(loop) -> list[str]:
    return [c.kind for c in loop.curves]


# -- canonical shapes -------------------------------------------------------------------------


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
@pytest.mark.parametrize(("shape", "build"), CANONICAL_CAD, ids=lambda v: getattr(v, "name", ""))
def test_canonical(tmp_path, shape, build, ext):
    (path,), _ = _write(tmp_path, shape.name, build, formats=(ext,))
    (domain,) = read(path)
    assert (domain.chi, domain.n_r, len(domain.corners)) == (shape.chi, shape.n_r, shape.corners)
    assert_same_domain(domain, shape.domain())


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
def test_circles_stay_circles(tmp_path, ext):
    # IGES hands a full circle back as a B-spline; it is recognised as one arc again.
    (disc_path,), _ = _write(tmp_path, "disc", _disc, formats=(ext,))
    (disc,) = read(disc_path)
    assert _kinds(disc.outer) == ["arc"]
    arc = disc.outer.curves[0]
    assert arc.is_closed
    assert arc.radius == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(arc.center, [0.0, 0.0], atol=1e-6)
    (plate_path,), _ = _write(tmp_path, "plate", _plate_with_hole, formats=(ext,))
    (plate,) = read(plate_path)
    assert _kinds(plate.outer) == ["line"] * 4
    assert _kinds(plate.holes[0]) == ["arc"]
    hole = plate.holes[0].curves[0]
    assert hole.is_closed and hole.sweep < 0  # holes run clockwise
    assert hole.radius == pytest.approx(0.5, abs=1e-6)
    np.testing.assert_allclose(hole.center, [2.0, 1.0], atol=1e-6)


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
def test_single_span_bspline_is_an_exact_bezier(tmp_path, ext):
    (path,), _ = _write(tmp_path, "bez", _bspline_tangent, formats=(ext,))
    (domain,) = read(path)
    (bezier,) = [c for c in domain.outer.curves if c.kind == "bezier"]
    points = bezier.control_points if bezier.start[1] < 1 else bezier.control_points[::-1]
    np.testing.assert_allclose(points, [[2, 0], [3, 0], [3, 2], [2, 2]], atol=1e-9)


@cad
@pytest.mark.parametrize("ext", ["stp", "igs"])
def test_short_extensions(tmp_path, ext):
    (path,), _ = _write(tmp_path, "l", _polygon_face(L_SHAPE.data["outer"]), formats=(ext,))
    (domain,) = read(path)
    assert_same_domain(domain, L_SHAPE.domain())


# -- other curves and planes ------------------------------------------------------------------


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
def test_stadium_tangent_arcs(tmp_path, ext):
    def build(gmsh):
        occ = gmsh.model.occ
        body = occ.addRectangle(0, 0, 0, 2, 1)
        ends = [occ.addDisk(0, 0.5, 0, 0.5, 0.5), occ.addDisk(2, 0.5, 0, 0.5, 0.5)]
        occ.fuse([(2, body)], [(2, d) for d in ends])

    (path,), _ = _write(tmp_path, "stadium", build, formats=(ext,))
    (domain,) = read(path)
    # OpenCASCADE may split an end arc at the circle's seam: joins between arcs are smooth.
    kinds = _kinds(domain.outer)
    assert set(kinds) == {"arc", "line"} and kinds.count("line") == 2
    assert domain.corners == ()
    assert domain.n_r == -4
    assert domain.area == pytest.approx(2 + math.pi / 4, rel=1e-6)


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
def test_ellipse(tmp_path, ext):
    def build(gmsh):
        disk = gmsh.model.occ.addDisk(1, 1, 0, 2, 1)
        gmsh.model.occ.rotate([(2, disk)], 1, 1, 0, 0, 0, 1, 0.3)

    (path,), _ = _write(tmp_path, "ellipse", build, formats=(ext,))
    (domain,) = read(path)
    (curve,) = domain.outer.curves
    assert curve.kind == "elliptical_arc" and curve.is_closed
    assert abs(curve.ratio) == pytest.approx(0.5, rel=1e-6)
    assert float(np.hypot(*curve.major_axis)) == pytest.approx(2.0, rel=1e-6)
    assert domain.area == pytest.approx(2 * math.pi, rel=1e-6)
    assert (domain.chi, domain.n_r, domain.corners) == (1, -4, ())


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
def test_free_form_bspline_is_approximated_closely(tmp_path, ext):
    def build(gmsh):
        occ = gmsh.model.occ
        poles = [(4, 0), (4.5, 1), (3.5, 2), (4.5, 3), (3.5, 4), (4, 5), (4.2, 5.5), (4, 6)]
        p = [occ.addPoint(x, y, 0) for x, y in poles]
        origin, top = occ.addPoint(0, 0, 0), occ.addPoint(0, 6, 0)
        spline = occ.addBSpline(p)
        curves = [occ.addLine(origin, p[0]), spline, occ.addLine(p[-1], top)]
        occ.addPlaneSurface([occ.addCurveLoop([*curves, occ.addLine(top, origin)])])
        occ.synchronize()
        lo, hi = gmsh.model.getParametrizationBounds(1, spline)
        u = np.linspace(lo[0], hi[0], 401)
        return np.asarray(gmsh.model.getValue(1, spline, u.tolist())).reshape(-1, 3)[:, :2]

    (path,), reference = _write(tmp_path, "free", build, formats=(ext,))
    (domain,) = read(path)
    (spline,) = [c for c in domain.outer.curves if c.kind == "bspline"]
    from shapely.geometry import LineString, Point

    line = LineString(spline.point(np.linspace(0, 1, 20001)))
    worst = max(line.distance(Point(p)) for p in reference)
    assert worst < 1e-6 * domain.tolerance.diagonal
    assert len(domain.corners) == 4  # the spline meets both lines at an angle
    assert domain.n_r == 0


@cad
def test_face_in_a_tilted_plane(tmp_path):
    def build(gmsh):
        occ = gmsh.model.occ
        plate = occ.addRectangle(0, 0, 0, 4, 2)
        hole = occ.addDisk(2, 1, 0, 0.5, 0.5)
        occ.cut([(2, plate)], [(2, hole)])
        occ.rotate([(2, plate)], 0, 0, 0, 1, 1, 0.5, 1.1)
        occ.translate([(2, plate)], 1, 2, 3)

    paths, _ = _write(tmp_path, "tilted", build)
    for path in paths:
        (domain,) = read(path)
        assert (domain.chi, domain.n_r, len(domain.corners)) == (0, 4, 4)
        assert sorted(round(c.length, 9) for c in domain.outer.curves) == [2, 2, 4, 4]
        assert _kinds(domain.holes[0]) == ["arc"]
        assert domain.holes[0].curves[0].radius == pytest.approx(0.5, abs=1e-6)
        assert domain.area == pytest.approx(8 - math.pi / 4, rel=1e-6)
        assert all(c.angle_deg == pytest.approx(90.0, abs=1e-6) for c in domain.corners)


@cad
def test_plane_z_constant_keeps_xy(tmp_path):
    def build(gmsh):
        gmsh.model.occ.addRectangle(1, 2, 7.5, 4, 2)

    (path,), _ = _write(tmp_path, "raised", build, formats=("step",))
    (domain,) = read(path)
    assert domain.bounds == pytest.approx((1, 2, 5, 4))


@cad
def test_non_planar_face_is_unsupported(tmp_path):
    def build(gmsh):
        occ = gmsh.model.occ
        p = [occ.addPoint(*xyz) for xyz in [(0, 0, 0), (1, 0, 0), (1, 1, 1), (0, 1, 0)]]
        wire = occ.addWire([occ.addLine(p[i], p[(i + 1) % 4]) for i in range(4)])
        occ.addSurfaceFilling(wire)

    (path,), _ = _write(tmp_path, "warped", build, formats=("step",))
    with pytest.raises(UnsupportedEntityError) as info:
        read(path)
    assert str(info.value) == (
        f"{path}: face 1 is not planar (gmsh type 'BSpline surface'); only planar faces"
        " bound regions"
    )


@cad
def test_solid_is_unsupported(tmp_path):
    (path,), _ = _write(
        tmp_path, "box", lambda g: g.model.occ.addBox(0, 0, 0, 1, 1, 1), formats=("step",)
    )
    with pytest.raises(UnsupportedEntityError) as info:
        read(path)
    assert str(info.value) == (
        f"{path}: volume 1 is a solid; only planar faces or closed wires bound regions"
        " (choose one of its 6 faces with face=K)"
    )


@cad
def test_face_of_a_solid_is_read(tmp_path):
    (path,), _ = _write(
        tmp_path, "box", lambda g: g.model.occ.addBox(0, 0, 0, 1, 2, 3), formats=("step",)
    )
    areas = sorted(read(path, face=k)[0].area for k in range(1, 7))
    assert areas == pytest.approx([2, 2, 3, 3, 6, 6])


@cad
def test_face_out_of_range_names_the_face_count(tmp_path):
    (path,), _ = _write(
        tmp_path, "box", lambda g: g.model.occ.addBox(0, 0, 0, 1, 1, 1), formats=("step",)
    )
    with pytest.raises(InputError, match=r"face=7, but the model has 6 face\(s\)"):
        read(path, face=7)


@cad
def test_brep_is_read_like_step(tmp_path):
    import gmsh

    path = tmp_path / "plate.brep"
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.addRectangle(0, 0, 0, 2, 1)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    (domain,) = read(path)
    assert domain.area == pytest.approx(2.0)


def test_brep_without_its_header_is_refused(tmp_path):
    path = tmp_path / "fake.brep"
    path.write_text("not a shape\n")
    with pytest.raises(ReadError, match="not an OpenCASCADE BREP file"):
        read(path)


# -- several faces, wires, names --------------------------------------------------------------


@cad
def test_several_faces_give_several_domains(tmp_path):
    def build(gmsh):
        occ = gmsh.model.occ
        a = occ.addRectangle(0, 0, 0, 1, 1)
        b = occ.addRectangle(1, 0, 0, 1, 1)
        occ.fragment([(2, a)], [(2, b)])  # two faces sharing an edge
        occ.addDisk(5, 0, 0, 1, 1)

    paths, _ = _write(tmp_path, "faces", build)
    for path in paths:
        domains = read(path)
        assert [d.name for d in domains] == ["face 1", "face 2", "face 3"]
        assert [len(d.corners) for d in domains] == [4, 4, 0]
        assert domains[0].outer.label == "face 1, loop 1"


@cad
@pytest.mark.parametrize("ext", ["step", "iges"])
def test_wires_without_faces(tmp_path, ext):
    def build(gmsh):
        occ = gmsh.model.occ
        occ.addCircle(0, 0, 0, 3)
        occ.addCircle(0, 0, 0, 1)
        p = [occ.addPoint(x, y, 0) for x, y in [(10, 0), (12, 0), (12, 2), (10, 2)]]
        for i in range(4):
            occ.addLine(p[i], p[(i + 1) % 4])

    (path,), _ = _write(tmp_path, "wires", build, formats=(ext,))
    annulus, square = read(path)
    assert (annulus.chi, annulus.n_r, len(annulus.corners)) == (0, 0, 0)
    assert _kinds(annulus.outer) == ["arc"] and _kinds(annulus.holes[0]) == ["arc"]
    assert (square.chi, square.n_r, len(square.corners)) == (1, 0, 4)


@cad
def test_open_wire(tmp_path):
    def build(gmsh):
        occ = gmsh.model.occ
        p = [occ.addPoint(x, y, 0) for x, y in [(0, 0), (2, 0), (2, 2)]]
        occ.addLine(p[0], p[1])
        occ.addLine(p[1], p[2])

    (path,), _ = _write(tmp_path, "open", build, formats=("step",))
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    message = str(info.value)
    assert message.startswith(f"{path}: open chain: curve ")
    assert "(Line) ends at (" in message and "\n" not in message


@cad
def test_wires_in_several_planes(tmp_path):
    def build(gmsh):
        occ = gmsh.model.occ
        occ.addCircle(0, 0, 0, 1)
        c = occ.addCircle(0, 0, 0, 1)
        occ.rotate([(1, c)], 0, 0, 0, 1, 0, 0, 1.0)

    (path,), _ = _write(tmp_path, "planes", build, formats=("step",))
    with pytest.raises(UnsupportedEntityError, match="the curves do not lie in one plane"):
        read(path)


@cad
def test_step_product_name_names_the_domain(tmp_path):
    (path,), _ = _write(tmp_path, "named", _disc, formats=("step",))
    text = path.read_text()
    (default,) = read(path)
    assert default.name == ""  # OpenCASCADE's default product name is not a name
    renamed = tmp_path / "renamed.step"
    renamed.write_text(re.sub(r"Open CASCADE STEP translator [0-9.]+ [0-9]+", "bracket", text))
    assert "bracket" in renamed.read_text()
    (domain,) = read(renamed)
    assert domain.name == "bracket"


# -- errors and hygiene -----------------------------------------------------------------------


@cad
@pytest.mark.parametrize(
    ("ext", "reason"),
    [
        ("step", "not a STEP file (it does not start with 'ISO-10303-21')"),
        ("stp", "not a STEP file (it does not start with 'ISO-10303-21')"),
        # This text used to crash OpenCASCADE's IGES reader, and the test process with it.
        ("iges", "not an IGES file (its first line has no 'S' in column 73)"),
        ("igs", "not an IGES file (its first line has no 'S' in column 73)"),
    ],
)
def test_not_a_cad_file(tmp_path, ext, reason):
    pytest.importorskip("gmsh")
    path = tmp_path / f"junk.{ext}"
    path.write_text("hello\nthis is not CAD\n")
    with pytest.raises(ReadError) as info:
        read(path)
    assert str(info.value) == f"{path}: {reason}"


@cad
def test_iges_without_entities(tmp_path):
    pytest.importorskip("gmsh")
    path = tmp_path / "empty.iges"
    path.write_text(" " * 72 + "S0000001\n")
    with pytest.raises(ReadError) as info:
        read(path)
    assert str(info.value) == f"{path}: no shape could be read (not a STEP/IGES file?)"


@cad
def test_truncated_step(tmp_path):
    (path,), _ = _write(tmp_path, "whole", _disc, formats=("step",))
    cut = tmp_path / "cut.step"
    cut.write_text(path.read_text()[:600])
    with pytest.raises(ReadError, match=r"not a readable STEP/IGES/BREP file \(Could not read"):
        read(cut)


@cad
def test_reading_prints_nothing(tmp_path, capfd):
    paths, _ = _write(tmp_path, "quiet", _plate_with_hole)
    capfd.readouterr()
    for path in paths:
        read(path)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


@cad
@pytest.mark.parametrize("model", ["mine", ""])
def test_an_existing_gmsh_session_is_kept(tmp_path, model):
    paths, _ = _write(tmp_path, "plate", _plate_with_hole)
    gmsh = pytest.importorskip("gmsh")
    handler = signal.getsignal(signal.SIGINT)
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        if model:
            gmsh.model.add(model)
        gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
        gmsh.model.occ.synchronize()
        gmsh.option.setString("Geometry.OCCTargetUnit", "CM")
        gmsh.option.setNumber("Geometry.OCCImportLabels", 0)
        models = gmsh.model.list()
        for path in paths:
            (domain,) = read(path)
            assert domain.chi == 0
        assert gmsh.isInitialized()
        assert gmsh.model.getCurrent() == model
        assert gmsh.model.getEntities(3) == [(3, 1)]
        assert gmsh.model.list() == models
        assert gmsh.option.getString("Geometry.OCCTargetUnit") == "CM"
        assert gmsh.option.getNumber("Geometry.OCCImportLabels") == 0
        assert gmsh.option.getNumber("General.Terminal") == 0
    finally:
        gmsh.finalize()
    assert signal.getsignal(signal.SIGINT) is handler


@cad
def test_unit(tmp_path):
    (path,), _ = _write(tmp_path, "mm", _polygon_face(L_SHAPE.data["outer"]), formats=("step",))
    # gmsh writes millimetres; the same numbers declared as metres are read as 1000 mm.
    metres = tmp_path / "m.step"
    metres.write_text(path.read_text().replace("SI_UNIT(.MILLI.,.METRE.)", "SI_UNIT($,.METRE.)"))
    (as_mm,) = read(metres)
    assert as_mm.area == pytest.approx(3e6)
    (as_m,) = read_cad(metres, unit="M")
    assert_same_domain(as_m, L_SHAPE.domain())
    (small,) = read_cad(path, unit="M")
    assert small.area == pytest.approx(3e-6)


@cad
def test_sigint_handler_is_left_alone(tmp_path):
    (path,), _ = _write(tmp_path, "disc", _disc, formats=("step",))
    handler = signal.getsignal(signal.SIGINT)
    read_cad(path)
    assert signal.getsignal(signal.SIGINT) is handler


def test_missing_gmsh(tmp_path, monkeypatch):
    # A None entry in sys.modules makes ``import gmsh`` raise ImportError.
    monkeypatch.setitem(sys.modules, "gmsh", None)
    path = tmp_path / "part.step"
    path.write_text("ISO-10303-21;\n")
    with pytest.raises(MissingDependencyError) as info:
        read(path)
    # An input error (exit 2), so the reader names the file first.
    assert str(info.value) == f"{path}: reading STEP/IGES needs gmsh: pip install 'quadblock[cad]'"
    assert isinstance(info.value, ImportError)
