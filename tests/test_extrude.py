"""Extrusion into hexahedra (issue 15, part 4): N layers over a thickness, in .vtu, .msh,
blockMeshDict and OpenFOAM cases, each read back by its real consumer."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import meshio
import numpy as np
import pytest

import quadblock
from openfoam_tools import foam_environment, foam_patches, rebuilt_by_blockmesh, run_foam
from quadblock.cli.main import main
from quadblock.errors import OptionError
from quadblock.meshing.extrude import Extrusion, Wedge, extruded
from quadblock.readers.json_format import domains_from_dict
from quadblock.writers.openfoam import blockmeshdict_text
from quadblock.writers.openfoam_case import polymesh, wedge_polymesh

PLATE = {
    "outer": [[0, 0], [4, 0], [4, 2], [0, 2]],
    "holes": [{"curves": [{"type": "circle", "center": [2, 1], "radius": 0.5}]}],
}
EXTRUSION = Extrusion(0.3, 3)


@pytest.fixture(scope="module")
def plate():
    (domain,) = domains_from_dict(PLATE)
    return quadblock.mesh(domain, method="ma", size=0.4)


def _hex_volumes(points, hexes):
    """The Jacobian determinant at each corner of each hexahedron (VTK/Gmsh node order)."""
    p = points[hexes]
    bottom, top = p[:, :4], p[:, 4:]
    dets = []
    for k in range(4):
        e1 = bottom[:, (k + 1) % 4] - bottom[:, k]
        e2 = bottom[:, (k - 1) % 4] - bottom[:, k]
        e3 = top[:, k] - bottom[:, k]
        dets.append(np.einsum("ij,ij->i", np.cross(e1, e2), e3))
    return np.array(dets)


def _area(points, faces):
    p = points[faces]
    return 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])


def test_extruded_hexahedra_are_positive_and_their_boundary_is_closed_and_outward(plate):
    hexes = extruded(plate.mesh, EXTRUSION)
    m = plate.mesh.n_quads
    assert hexes.n_cells == 3 * m and hexes.n_points == 4 * plate.mesh.n_points
    assert np.allclose(np.unique(hexes.points[:, 2]), [0, 0.1, 0.2, 0.3])
    assert (_hex_volumes(hexes.points, hexes.hexes) > 0).all()
    boundary = np.vstack([hexes.side_faces, hexes.front, hexes.back])
    area = _area(hexes.points, boundary)
    assert np.abs(area.sum(axis=0)).max() < 1e-9  # a closed surface
    owners = np.concatenate([hexes.side_cells, np.arange(m), np.arange(m) + 2 * m])
    centres = hexes.points[hexes.hexes].mean(axis=1)
    out = hexes.points[boundary].mean(axis=1) - centres[owners]
    assert (np.einsum("ij,ij->i", area, out) > 0).all()
    # The side faces' area is the boundary's length times the thickness.
    sides = np.linalg.norm(_area(hexes.points, hexes.side_faces), axis=1).sum()
    edges = plate.mesh.points[plate.mesh.boundary_edges]
    length = np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1).sum()
    assert sides == pytest.approx(length * 0.3)


@pytest.mark.parametrize(
    ("thickness", "layers", "message"),
    [
        (0.0, 1, "extrude must be a positive number"),
        (float("nan"), 1, "extrude must be a positive number"),
        (1.0, 0, "extrude_layers must be from 1"),
        (1.0, 2.5, "extrude_layers must be a whole number"),
    ],
)
def test_a_bad_extrusion_is_an_option_error(thickness, layers, message):
    with pytest.raises(OptionError, match=message):
        Extrusion(thickness, layers)


def test_vtu_of_hexahedra_reads_in_meshio_and_vtk(plate, tmp_path):
    path = tmp_path / "plate.vtu"
    quadblock.write(path, plate, extrusion=EXTRUSION)
    read = meshio.read(path)
    assert [c.type for c in read.cells] == ["hexahedron"]
    assert len(read.cells[0].data) == 3 * plate.mesh.n_quads
    assert sorted(set(read.cell_data["layer"][0])) == [0, 1, 2]
    vtk = pytest.importorskip("vtk")
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfCells() == 3 * plate.mesh.n_quads and grid.GetCellType(0) == 12


def test_msh_of_hexahedra_has_the_patches_the_ends_and_the_volume(plate, tmp_path):
    path = tmp_path / "plate.msh"
    quadblock.write(path, plate, extrusion=EXTRUSION)
    read = meshio.read(path)
    cells = {}
    for block in read.cells:
        cells[block.type] = cells.get(block.type, 0) + len(block.data)
    k = len(plate.mesh.boundary_edges)
    assert cells == {"hexahedron": 3 * plate.mesh.n_quads, "quad": 3 * k + 2 * plate.mesh.n_quads}
    assert {"outer", "hole1", "front", "back", "domain", "wall"} <= set(read.field_data)
    assert read.field_data["domain"][1] == 3 and read.field_data["front"][1] == 2
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize(["-v", "0"])
    try:
        gmsh.open(str(path))
        types, tags, _ = gmsh.model.mesh.getElements(3)
    finally:
        gmsh.finalize()
    assert list(types) == [5] and len(tags[0]) == 3 * plate.mesh.n_quads


def test_polymesh_of_layers_is_upper_triangular_closed_and_outward(plate):
    mesh = plate.mesh
    pm = polymesh(mesh, 0.3, extrusion=EXTRUSION)
    n_internal = len(pm.neighbour)
    owner, neighbour = pm.owner[:n_internal], pm.neighbour
    assert (owner < neighbour).all()
    assert (np.lexsort((neighbour, owner)) == np.arange(n_internal)).all()
    area = _area(pm.points, pm.faces)
    closure = np.zeros((3 * mesh.n_quads, 3))
    np.add.at(closure, pm.owner, area)
    np.subtract.at(closure, neighbour, area[:n_internal])
    assert np.abs(closure).max() < 1e-12
    assert [(p.name, p.type) for p in pm.patches] == [
        ("outer", "patch"),
        ("hole1", "wall"),
        ("front", "symmetryPlane"),
        ("back", "symmetryPlane"),
    ]
    # Internal faces: the 2D ones in each layer, and one per quad between layers.
    internal_2d = (4 * mesh.n_quads - len(mesh.boundary_edges)) // 2
    assert n_internal == 3 * internal_2d + 2 * mesh.n_quads


def test_blockmeshdict_has_the_layers_and_an_end_patch_at_each_end(plate):
    text = blockmeshdict_text(plate.layout, plate.intervals, extrusion=EXTRUSION)
    assert {c for _, _, c in re.findall(r"\((\d+) (\d+) (\d+)\) \w+Grading", text)} == {"3"}
    assert re.search(r"^    front\n    \{\n        type symmetryPlane;", text, re.MULTILINE)
    assert "frontAndBack" not in text
    flat = blockmeshdict_text(plate.layout, plate.intervals, 0.3)
    assert "frontAndBack" in flat and "front\n" not in flat
    assert {c for _, _, c in re.findall(r"\((\d+) (\d+) (\d+)\) \w+Grading", flat)} == {"1"}


def test_cli_extrudes_and_refuses_a_2d_only_format_before_any_work(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE))
    vtu, su2 = tmp_path / "plate.vtu", tmp_path / "plate.su2"
    base = ["mesh", str(source), "--method", "ma", "--size", "0.4", "-q"]
    assert main([*base, "--extrude", "0.3", "--extrude-layers", "2", "-o", str(vtu)]) == 0
    assert meshio.read(vtu).cells[0].type == "hexahedron"
    capsys.readouterr()
    assert main([*base, "--extrude", "0.3", "-o", str(su2), "-o", str(tmp_path / "b.vtu")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not su2" in err
    assert not su2.exists() and not (tmp_path / "b.vtu").exists()
    assert main([*base, "--extrude-layers", "2", "-o", str(tmp_path / "c.vtu")]) == 2
    assert "needs --extrude" in capsys.readouterr().err


@pytest.mark.slow
def test_checkmesh_passes_the_extruded_case_and_blockmesh_rebuilds_it(plate, tmp_path):
    env = foam_environment()
    direct = tmp_path / "direct"
    quadblock.write(direct / "case.foam", plate, extrusion=EXTRUSION)
    rebuilt, _ = rebuilt_by_blockmesh(direct, env)
    for case in (direct, rebuilt):
        report = run_foam("checkMesh", case, env)
        assert "Mesh OK." in report
        cells = int(re.search(r"^\s*cells:\s+(\d+)", report, re.MULTILINE).group(1))
        assert cells == 3 * plate.mesh.n_quads
    boundary = "constant/polyMesh/boundary"
    assert foam_patches(rebuilt / boundary) == foam_patches(direct / boundary)


def test_cgns_of_3d_zones_passes_cgnscheck_and_has_the_ends(plate, tmp_path):
    pytest.importorskip("CGNS")
    import CGNS.MAP
    import CGNS.PAT.cgnsutils as utils

    path = tmp_path / "plate.cgns"
    quadblock.write(path, plate, extrusion=EXTRUSION)
    tree, _, _ = CGNS.MAP.load(str(path))
    zones = utils.getAllNodesByTypeSet(tree, ["Zone_t"])
    assert len(zones) == plate.mesh.n_blocks
    sizes = [utils.getNodeByPath(tree, z)[1] for z in zones]
    assert all(s.shape == (3, 3) and s[2, 0] == 4 and s[2, 1] == 3 for s in sizes)
    families = {
        where.split("/")[2]: utils.getNodeByPath(tree, where)[1].tobytes().decode()
        for where in utils.getAllNodesByTypeSet(tree, ["FamilyBC_t"])
    }
    assert families == {
        "outer": "UserDefined",
        "hole1": "BCWall",
        "front": "BCSymmetryPlane",
        "back": "BCSymmetryPlane",
    }
    cells = sum(int(s[0, 1] * s[1, 1] * s[2, 1]) for s in sizes)
    assert cells == 3 * plate.mesh.n_quads
    cgnscheck = shutil.which("cgnscheck")
    if cgnscheck is None:
        pytest.skip("cgnscheck (Debian package cgns-convert) is not installed")
    run = subprocess.run([cgnscheck, "-v", str(path)], capture_output=True, text=True, check=False)
    output = run.stdout + run.stderr
    assert run.returncode == 0 and "checking complete" in output, output
    assert not re.search(r"^ERROR", output, re.MULTILINE), output


# -- the axisymmetric wedge ------------------------------------------------------------------

#: A nozzle in the (x, r) half-plane: its bottom side is the axis.
NOZZLE = {
    "outer": {
        "curves": [
            {"type": "line", "points": [[0, 0], [6, 0]], "name": "axis"},
            {"type": "line", "points": [[6, 0], [6, 0.8]], "name": "outlet"},
            {"type": "line", "points": [[6, 0.8], [3, 0.5]], "name": "wall"},
            {"type": "line", "points": [[3, 0.5], [0, 1]], "name": "wall"},
            {"type": "line", "points": [[0, 1], [0, 0]], "name": "inlet"},
        ]
    }
}


@pytest.fixture(scope="module")
def nozzle():
    (domain,) = domains_from_dict(NOZZLE)
    return quadblock.mesh(domain, method="ma", size=0.25)


@pytest.mark.parametrize("angle", [0, -5, 90, float("inf"), "5"])
def test_a_bad_wedge_angle_is_an_option_error(angle):
    with pytest.raises(OptionError, match="wedge must be"):
        Wedge(angle)


def test_wedge_polymesh_has_prisms_on_the_axis_and_is_closed(nozzle):
    mesh = nozzle.mesh
    pm = wedge_polymesh(mesh, Wedge(5))
    on_axis = np.abs(mesh.points[:, 1]) < 1e-12
    assert len(pm.points) == 2 * mesh.n_points - on_axis.sum()  # one point each on the axis
    n_internal = len(pm.neighbour)
    assert (pm.owner[:n_internal] < pm.neighbour).all()
    assert (np.lexsort((pm.neighbour, pm.owner[:n_internal])) == np.arange(n_internal)).all()
    # Area vectors of polygons (triangles padded with -1) close every cell.
    closure = np.zeros((mesh.n_quads, 3))
    for k, face in enumerate(pm.faces):
        p = pm.points[face[face >= 0]]
        area = 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)
        closure[pm.owner[k]] += area
        if k < n_internal:
            closure[pm.neighbour[k]] -= area
    assert np.abs(closure).max() < 1e-12
    # A cell with a side on the axis is a prism: its two sides that meet the axis are
    # triangles (so is any cell with a corner there).
    triangle = (pm.faces < 0).any(axis=1)
    per_cell = np.bincount(pm.owner[triangle], minlength=mesh.n_quads)
    per_cell += np.bincount(pm.neighbour[triangle[:n_internal]], minlength=mesh.n_quads)
    touching = on_axis[mesh.quads].any(axis=1)
    assert (on_axis[mesh.quads].sum(axis=1) == 2).any()
    assert (per_cell[touching] == 2).all() and (per_cell[~touching] == 0).all()
    kinds = {p.name: (p.type, p.count) for p in pm.patches}
    assert kinds["front"] == ("wedge", mesh.n_quads) and kinds["back"] == kinds["front"]
    assert kinds["axis"] == ("patch", 0)  # its faces have no area
    # The wedge patches lie at -2.5 and +2.5 degrees about the x axis.
    front = next(p for p in pm.patches if p.name == "front")
    ids = pm.faces[front.start : front.start + front.count]
    y, z = pm.points[ids[ids >= 0], 1], pm.points[ids[ids >= 0], 2]
    assert np.allclose(np.degrees(np.arctan2(z[y > 0], y[y > 0])), -2.5)


def test_wedge_blockmeshdict_collapses_the_axis_vertices(nozzle):
    text = blockmeshdict_text(nozzle.layout, nozzle.intervals, extrusion=Wedge(5))
    hexes = re.findall(r"hex \(([\d ]+)\)", text)
    collapsed = [ids for ids in hexes if len(set(ids.split())) < 8]
    assert collapsed and all(len(set(ids.split())) == 6 for ids in collapsed)  # prisms
    assert re.search(r"^    front\n    \{\n        type wedge;", text, re.MULTILINE)
    assert re.search(r"^    back\n    \{\n        type wedge;", text, re.MULTILINE)


def test_cli_wedge_is_refused_below_the_axis_and_outside_openfoam(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE))  # 0 <= y <= 2: on the right side
    below = tmp_path / "below.json"
    below.write_text(json.dumps({"outer": [[0, -1], [4, -1], [4, 2], [0, 2]]}))
    case = tmp_path / "case" / "case.foam"
    base = ["--method", "ma", "--size", "0.4", "-q", "--wedge", "5"]
    assert main(["mesh", str(source), *base, "-o", str(case)]) == 0
    assert "wedge" in (case.parent / "constant/polyMesh/boundary").read_text()
    for args, message in (
        (["mesh", str(below), *base, "-o", str(tmp_path / "b" / "b.foam")], "y >= 0"),
        (["mesh", str(source), *base, "-o", str(tmp_path / "w.vtu")], "not vtu"),
        (["mesh", str(source), *base, "--extrude", "1", "-o", str(tmp_path / "c/c.foam")], "one"),
    ):
        capsys.readouterr()
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "b").exists() and not (tmp_path / "w.vtu").exists()


@pytest.mark.slow
def test_checkmesh_passes_the_wedge_and_blockmesh_rebuilds_it_and_simplefoam_runs(nozzle, tmp_path):
    env = foam_environment()
    direct = tmp_path / "direct"
    quadblock.write(direct / "case.foam", nozzle, extrusion=Wedge(5))
    rebuilt, log = rebuilt_by_blockmesh(direct, env)
    assert "Warning" not in log
    for case in (direct, rebuilt):
        report = run_foam("checkMesh", case, env)
        assert "Mesh OK." in report and re.search(r"prisms:\s+[1-9]", report)
    boundary = "constant/polyMesh/boundary"
    assert foam_patches(rebuilt / boundary) == foam_patches(direct / boundary)
    control = direct / "system" / "controlDict"
    control.write_text(re.sub(r"endTime\s+\d+;", "endTime 10;", control.read_text()))
    assert run_foam("simpleFoam", direct, env).rstrip().endswith("End")


def test_one_layer_extruded_is_3d_in_every_format_not_openfoams_2d_case(plate):
    pm = polymesh(plate.mesh, 0.1, extrusion=Extrusion(0.3))
    assert [(p.name, p.type) for p in pm.patches][-2:] == [
        ("front", "symmetryPlane"),
        ("back", "symmetryPlane"),
    ]
    assert polymesh(plate.mesh, 0.1).patches[-1].type == "empty"  # the 2D case


def test_a_users_patch_named_front_is_renamed_alike_in_every_format(tmp_path, capsys):
    source = tmp_path / "sq.json"
    square = {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [2, 0]]},
                {"type": "line", "points": [[2, 0], [2, 1]]},
                {"type": "line", "points": [[2, 1], [0, 1]], "name": "front"},
                {"type": "line", "points": [[0, 1], [0, 0]]},
            ]
        }
    }
    source.write_text(json.dumps(square))
    outs = [tmp_path / "c" / "case.foam", tmp_path / "m.msh", tmp_path / "m.cgns"]
    argv = ["mesh", str(source), "--size", "0.5", "--extrude", "0.2", "-q"]
    argv += [a for out in outs for a in ("-o", str(out))] + ["--report", str(tmp_path / "r.json")]
    assert main(argv) == 0
    report = json.loads((tmp_path / "r.json").read_text())
    renamed = {out: entry["patch_names"]["front"] for out, entry in report["outputs"].items()}
    assert set(renamed.values()) == {"front_2"}, renamed
    boundary = (outs[0].parent / "constant/polyMesh/boundary").read_text()
    assert "front_2" in boundary
    assert "front_2" in meshio.read(outs[1]).field_data


def test_wedge_takes_no_extrude_layers(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE))
    argv = ["mesh", str(source), "-q", "--wedge", "5", "--extrude-layers", "4"]
    assert main([*argv, "-o", str(tmp_path / "w" / "case.foam")]) == 2
    assert "--extrude-layers goes with --extrude" in capsys.readouterr().err
    assert not (tmp_path / "w").exists()
