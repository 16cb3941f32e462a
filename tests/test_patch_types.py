"""Patch types (issue 15, part 2): holes are walls by convention, ``--patch-type`` sets any
patch's type, and every writer that can say what a boundary is carries it."""

from __future__ import annotations

import json
import re
from pathlib import Path

import meshio
import numpy as np
import pytest

import quadblock
from openfoam_tools import foam_environment, foam_patches, rebuilt_by_blockmesh, run_foam
from quadblock.cli.main import main
from quadblock.errors import OptionError
from quadblock.patches import PatchType, conventional_type, patch_types_of
from quadblock.readers.json_format import domains_from_dict
from quadblock.writers.openfoam import blockmeshdict_text
from quadblock.writers.openfoam_case import polymesh

#: A plate with a square hole, nothing named: patches ``outer`` and ``hole1``.
PLATE = {
    "outer": [[0, 0], [4, 0], [4, 2], [0, 2]],
    "holes": [[[1.5, 0.5], [2.5, 0.5], [2.5, 1.5], [1.5, 1.5]]],
}


def _channel() -> dict:
    """A channel whose sides are named as a CFD user names them, round a named cylinder."""
    return {
        "outer": {
            "curves": [
                {"type": "line", "points": [[0, 0], [6, 0]], "name": "bottom"},
                {"type": "line", "points": [[6, 0], [6, 2]], "name": "outlet"},
                {"type": "line", "points": [[6, 2], [0, 2]], "name": "top"},
                {"type": "line", "points": [[0, 2], [0, 0]], "name": "inlet"},
            ]
        },
        "holes": [
            {"name": "cylinder", "curves": [{"type": "circle", "center": [2, 1], "radius": 0.4}]}
        ],
    }


def _mesh(data, **options):
    (domain,) = domains_from_dict(data)
    return quadblock.mesh(domain, method="ma", size=0.4, **options)


@pytest.fixture(scope="module")
def channel():
    return _mesh(_channel(), patch_types={"top": "symmetryPlane", "bottom": "symmetryPlane"})


def test_holes_are_walls_and_the_outer_loop_a_patch_by_convention():
    result = _mesh(PLATE)
    assert result.report()["patch_types"] == {"outer": "patch", "hole1": "wall"}


@pytest.mark.parametrize(
    ("name", "on_hole", "kind"),
    [
        ("inlet", False, PatchType.INLET),
        ("Inflow_left", False, PatchType.INLET),
        ("outlet2", False, PatchType.OUTLET),
        ("wall_top", False, PatchType.WALL),
        ("symmetry", False, PatchType.SYMMETRY_PLANE),
        ("sym_top", False, PatchType.SYMMETRY_PLANE),
        ("Sym", False, PatchType.SYMMETRY_PLANE),
        ("symbol_cutout", True, PatchType.WALL),  # a word that starts with sym is not one
        ("farfield", False, PatchType.PATCH),
        ("cylinder", True, PatchType.WALL),
        ("inlet_jet", True, PatchType.INLET),  # the name says more than being a hole
    ],
)
def test_conventional_type_follows_the_name_then_the_loop(name, on_hole, kind):
    assert conventional_type(name, on_hole=on_hole) is kind


def test_given_types_override_the_convention_and_reach_the_report(channel):
    assert channel.report()["patch_types"] == {
        "bottom": "symmetryPlane",
        "outlet": "outlet",
        "top": "symmetryPlane",
        "inlet": "inlet",
        "cylinder": "wall",
    }
    assert patch_types_of(channel.mesh) == tuple(
        PatchType(channel.report()["patch_types"][n]) for n in channel.mesh.patch_names
    )


def test_an_unknown_patch_or_type_is_refused_naming_it_before_any_work(monkeypatch):
    import quadblock.pipeline as pipeline

    def never(*args, **kwargs):
        raise AssertionError("the method ran")

    monkeypatch.setattr(pipeline, "_attempts", never)
    with pytest.raises(OptionError, match=r"no patch 'hole2' \(its patches: outer, hole1\)"):
        _mesh(PLATE, patch_types={"hole2": "wall"})
    with pytest.raises(OptionError, match=r"patch_types\['hole1'\] must be one of wall, .*'walls'"):
        _mesh(PLATE, patch_types={"hole1": "walls"})
    with pytest.raises(OptionError, match="must be a mapping"):
        _mesh(PLATE, patch_types=["hole1"])


def test_blockmeshdict_and_polymesh_carry_the_openfoam_types(channel):
    text = blockmeshdict_text(channel.layout, channel.intervals, patch_types=None)
    entries = dict(re.findall(r"^    (\w+)\n    \{\n        type (\w+);", text, re.MULTILINE))
    # Without the mesh's types the blockMeshDict takes them by convention.
    assert entries == {
        "bottom": "patch",
        "outlet": "patch",
        "top": "patch",
        "inlet": "patch",
        "cylinder": "wall",
        "frontAndBack": "empty",
    }
    assert "inGroups (inlet);" in text and "inGroups (outlet);" in text
    patches = {p.name: (p.type, p.groups) for p in polymesh(channel.mesh, 0.1).patches}
    assert patches == {
        "bottom": ("symmetryPlane", ()),
        "outlet": ("patch", ("outlet",)),
        "top": ("symmetryPlane", ()),
        "inlet": ("patch", ("inlet",)),
        "cylinder": ("wall", ("wall",)),
        "frontAndBack": ("empty", ("empty",)),
    }


def test_blockmeshdict_patches_are_named_as_the_mesh_names_them():
    # An unnamed domain: the blockMeshDict once put outer and hole into one patch "boundary".
    result = _mesh(PLATE)
    text = blockmeshdict_text(result.layout, result.intervals, patch_types={"hole1": "wall"})
    assert re.search(r"^    outer\n    \{\n        type patch;", text, re.MULTILINE)
    assert re.search(r"^    hole1\n    \{\n        type wall;", text, re.MULTILINE)
    assert "boundary\n    {" not in text


def test_msh_has_a_physical_group_per_type_that_gmsh_and_meshio_read(channel, tmp_path):
    path = tmp_path / "channel.msh"
    quadblock.write(path, channel.mesh)
    read = meshio.read(path)
    lines = {name: sum(len(c) for c in cells) for name, cells in read.cell_sets.items()}
    symmetry = lines["symmetryPlane"]
    assert symmetry == lines["top"] + lines["bottom"] > 0
    # One patch of its type's own name is that group already: no second "inlet" group.
    assert "inlet_2" not in lines and lines["inlet"] > 0
    assert lines["wall"] == lines["cylinder"] > 0
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize(["-v", "0"])
    try:
        gmsh.open(str(path))
        names = {gmsh.model.getPhysicalName(*g) for g in gmsh.model.getPhysicalGroups()}
    finally:
        gmsh.finalize()
    assert {"symmetryPlane", "wall", "inlet", "outlet", "cylinder", "domain"} <= names


def test_abaqus_has_node_and_surface_sets_per_type(channel, tmp_path):
    path = tmp_path / "channel.inp"
    quadblock.write(path, channel.mesh)
    text = path.read_text()

    def node_set(name):
        body = re.search(rf"^\*NSET, NSET={name}\n((?:[\d, ]+\n)+)", text, re.MULTILINE)
        return {int(v) for v in re.findall(r"\d+", body.group(1))}

    assert node_set("symmetryPlane") == node_set("top") | node_set("bottom")
    assert node_set("wall") == node_set("cylinder")
    assert "*SURFACE, TYPE=ELEMENT, NAME=wall" in text


def test_cgns_families_have_the_bc_of_their_type(channel, tmp_path):
    pytest.importorskip("CGNS")
    import CGNS.MAP
    import CGNS.PAT.cgnsutils as utils

    path = tmp_path / "channel.cgns"
    quadblock.write(path, channel.mesh)
    tree, _, _ = CGNS.MAP.load(str(path))
    found = {
        where.split("/")[2]: utils.getNodeByPath(tree, where)[1].tobytes().decode()
        for where in utils.getAllNodesByTypeSet(tree, ["FamilyBC_t"])
    }
    assert found == {
        "bottom": "BCSymmetryPlane",
        "outlet": "BCOutflow",
        "top": "BCSymmetryPlane",
        "inlet": "BCInflow",
        "cylinder": "BCWall",
    }


def test_types_of_several_regions_by_name_or_by_region(tmp_path):
    shift = np.array([10.0, 0.0])
    right = {
        "outer": np.add(PLATE["outer"], shift).tolist(),
        "holes": [np.add(PLATE["holes"][0], shift).tolist()],
    }
    domains = domains_from_dict({"domains": [PLATE, right]})
    result = quadblock.mesh(
        domains, method="ma", size=0.4, patch_types={"outer": "inlet", "region2_hole1": "outlet"}
    )
    assert result.report()["patch_types"] == {
        "region1_outer": "inlet",
        "region1_hole1": "wall",
        "region2_outer": "inlet",
        "region2_hole1": "outlet",
    }


def test_cli_patch_type_reaches_the_case_and_a_bad_one_writes_nothing(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE))
    case = tmp_path / "case" / "case.foam"
    args = ["mesh", str(source), "--method", "ma", "--size", "0.4", "-q", "-o", str(case)]
    assert main([*args, "--patch-type", "outer=outlet"]) == 0
    boundary = (case.parent / "constant/polyMesh/boundary").read_text()
    assert re.search(r"hole1\s*\{\s*type\s+wall;", boundary)
    assert re.search(r"outer\s*\{\s*type\s+patch;\s*inGroups\s+List<word> 1\(outlet\);", boundary)
    other = tmp_path / "other.vtu"
    for bad in ("outer=out", "nosuch=wall", "outer"):
        capsys.readouterr()
        try:
            code = main(["mesh", str(source), "-q", "-o", str(other), "--patch-type", bad])
        except SystemExit as exc:  # argparse's own errors
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and err.startswith("error: ")
        assert not other.exists()


@pytest.mark.slow
def test_blockmesh_and_checkmesh_take_the_typed_patches(channel, tmp_path):
    env = foam_environment()
    direct = tmp_path / "direct"
    quadblock.write(direct / "case.foam", channel)
    rebuilt, _ = rebuilt_by_blockmesh(direct, env)
    for case in (direct, rebuilt):
        report = run_foam("checkMesh", case, env)
        assert "Mesh OK." in report
    boundary = "constant/polyMesh/boundary"
    # blockMesh gets the types from the blockMeshDict, written with the mesh's own.
    assert foam_patches(rebuilt / boundary) == foam_patches(direct / boundary)
    assert foam_patches(direct / boundary)["cylinder"][0] == "wall"
    assert foam_patches(direct / boundary)["top"][0] == "symmetryPlane"


def test_case_fields_follow_the_patch_types_and_the_users_are_kept(channel, tmp_path):
    case = tmp_path / "case"
    quadblock.write(case / "case.foam", channel)
    u = (case / "0" / "U").read_text()
    p = (case / "0" / "p").read_text()
    assert re.search(r"cylinder \{ type noSlip; \}", u)
    assert re.search(r"inlet \{ type fixedValue; value uniform \(1 0 0\); \}", u)
    assert re.search(r"outlet \{ type fixedValue; value uniform 0; \}", p)
    assert re.search(r"top \{ type symmetryPlane; \}", u + p)
    assert re.search(r"frontAndBack \{ type empty; \}", u)
    # nu gives Re 20 on the cylinder's diameter (0.8) at the free stream of 1.
    nu = re.search(
        r"nu\s+\[0 2 -1 0 0 0 0\] ([\d.e-]+);", (case / "constant/transportProperties").read_text()
    )
    assert float(nu.group(1)) == pytest.approx(0.8 / 20, rel=0.02)
    (case / "0" / "U").write_text("mine")
    quadblock.write(case / "case.foam", channel)
    assert (case / "0" / "U").read_text() == "mine"


@pytest.mark.slow
def test_simplefoam_runs_on_the_graded_airfoil_case_as_written(tmp_path):
    env = foam_environment()
    example = Path(__file__).parent.parent / "examples" / "naca0012.dat"
    case = tmp_path / "naca0012"
    # The graded case of issue 15: cells of 0.01 chord at the airfoil, growing by 1.15.
    grading = ["--size", "0.08", "--size-on", "airfoil=0.01", "--growth", "1.15"]
    assert main(["mesh", str(example), *grading, "-q", "-o", str(case / "case.foam")]) == 0
    control = case / "system" / "controlDict"
    control.write_text(re.sub(r"endTime\s+\d+;", "endTime 20;", control.read_text()))
    log = run_foam("simpleFoam", case, env)
    assert "FOAM FATAL" not in log and re.search(r"^Time = 20$", log, re.MULTILINE)
    assert log.rstrip().endswith("End") and log.count("Solving for Ux") == 20
    first, last = (float(x) for x in re.findall(r"Ux, Initial residual = ([\d.e-]+)", log)[::19])
    assert last < first  # the flow converges


def test_vtu_vtm_and_plot3d_carry_the_patch_types(channel, tmp_path):
    from quadblock.writers.vtk import PATCH_TYPE_CODES

    quadblock.write(tmp_path / "c.vtu", channel.mesh)
    read = meshio.read(tmp_path / "c.vtu")
    codes = np.asarray(read.field_data["patch_types"]).ravel()
    assert [str(PATCH_TYPE_CODES[c]) for c in codes] == [
        channel.report()["patch_types"][n] for n in channel.mesh.patch_names
    ]
    quadblock.write(tmp_path / "c.vtm", channel.mesh)
    for k, name in enumerate(channel.mesh.patch_names):
        piece = meshio.read(tmp_path / "c" / f"c_{channel.mesh.n_blocks + k}.vtu")
        code = int(np.asarray(piece.field_data["patch_type"]).ravel()[0])
        assert str(PATCH_TYPE_CODES[code]) == channel.report()["patch_types"][name]
    quadblock.write(tmp_path / "c.p3d", channel.mesh)
    document = json.loads((tmp_path / "c.p3d.patches.json").read_text())
    assert document["patch_types"] == channel.report()["patch_types"]
