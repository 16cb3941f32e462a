"""A whole OpenFOAM case (``-o DIR/case.foam``): system/, blockMeshDict and a direct polyMesh.

The face rules of the polyMesh are checked here in numpy; with OpenFOAM installed
(:mod:`openfoam_tools`), checkMesh passes the polyMesh as written, blockMesh rebuilds the case
from its blockMeshDict into the same cells and points, and checkMesh passes that too.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import quadblock
from openfoam_tools import foam_environment, foam_patches, rebuilt_by_blockmesh, run_foam
from quadblock.cli.main import main
from quadblock.errors import InputError
from quadblock.writers.openfoam import EMPTY_PATCH
from quadblock.writers.openfoam_case import SYSTEM_FILES, polymesh, write_case
from quadblock.writers.registry import write_mesh
from writer_meshes import ALL_CASES, square_2x2_case

EXAMPLE = Path(__file__).parent.parent / "examples" / "naca0012.dat"

CASES = {make.__name__.removesuffix("_case"): make for make in ALL_CASES}


@pytest.fixture(scope="module")
def foam_env():
    return foam_environment()


@pytest.fixture(scope="module")
def airfoil_result():
    (domain,) = quadblock.read(EXAMPLE)
    return quadblock.mesh(domain, method="ma")


@pytest.fixture(params=[*sorted(CASES), "naca0012"])
def mesh_and_layout(request, airfoil_result):
    if request.param == "naca0012":
        return airfoil_result.mesh, airfoil_result.layout
    case = CASES[request.param]()
    return case.mesh, case.layout


# -- the files, without OpenFOAM ------------------------------------------------------------


def test_case_holds_the_system_dictionaries_the_meshes_and_an_empty_foam_file(
    mesh_and_layout, tmp_path
):
    mesh, layout = mesh_and_layout
    write_mesh(tmp_path / "case" / "wing.foam", mesh, layout=layout)
    case = tmp_path / "case"
    assert (case / "wing.foam").read_text() == ""
    for name in [*SYSTEM_FILES, "blockMeshDict"]:
        text = (case / "system" / name).read_text()
        assert re.search(rf"object\s+{name};", text)
    for name in ("points", "faces", "owner", "neighbour", "boundary"):
        assert (case / "constant" / "polyMesh" / name).is_file()


def test_polymesh_faces_follow_openfoams_ordering_and_orientation(mesh_and_layout):
    mesh, _ = mesh_and_layout
    pm = polymesh(mesh, thickness=0.1)
    n_internal = len(pm.neighbour)
    owner, neighbour = pm.owner[:n_internal], pm.neighbour
    assert (owner < neighbour).all()
    order = np.lexsort((neighbour, owner))
    assert (order == np.arange(n_internal)).all()  # upper-triangular order
    # Face area vectors by the right-hand rule; every cell is closed, every normal leaves its
    # owner (towards the neighbour, or out of the domain).
    p = pm.points[pm.faces]
    area = 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    closure = np.zeros((mesh.n_quads, 3))
    np.add.at(closure, pm.owner, area)
    np.subtract.at(closure, neighbour, area[:n_internal])
    assert np.abs(closure).max() < 1e-12
    centre = pm.points[np.concatenate([mesh.quads, mesh.quads + mesh.n_points], axis=1)].mean(1)
    leaving = np.einsum("ij,ij->i", area, p.mean(axis=1) - centre[pm.owner])
    assert (leaving > 0).all()
    assert pm.n_cells == mesh.n_quads and len(pm.points) == 2 * mesh.n_points
    front_and_back = len(pm.faces) - 2 * mesh.n_quads
    last = pm.patches[-1]
    assert (last.name, last.type, last.start, last.count) == (
        EMPTY_PATCH,
        "empty",
        front_and_back,
        2 * mesh.n_quads,
    )


def test_mesh_whose_boundary_edges_miss_one_is_refused_before_writing(tmp_path):
    mesh = square_2x2_case().mesh
    short = dataclasses.replace(
        mesh, boundary_edges=mesh.boundary_edges[1:], boundary_patches=mesh.boundary_patches[1:]
    )
    with pytest.raises(InputError, match="is in no other quad and is not a boundary edge"):
        write_mesh(tmp_path / "case.foam", short)
    assert list(tmp_path.iterdir()) == []


def test_users_solver_settings_are_kept_and_the_old_mesh_replaced(tmp_path):
    case = square_2x2_case()
    path = tmp_path / "case.foam"
    write_mesh(path, case.mesh, layout=case.layout)
    (tmp_path / "system" / "controlDict").write_text("my settings\n")
    polymesh_folder = tmp_path / "constant" / "polyMesh"
    (polymesh_folder / "points").write_text("stale\n")
    (polymesh_folder / "cellZones").write_text("zones of an earlier mesh\n")
    (polymesh_folder / "sets").mkdir()
    write_mesh(path, case.mesh, layout=case.layout)
    assert (tmp_path / "system" / "controlDict").read_text() == "my settings\n"
    assert "vectorField" in (polymesh_folder / "points").read_text()
    assert sorted(p.name for p in polymesh_folder.iterdir()) == [
        "boundary",
        "faces",
        "neighbour",
        "owner",
        "points",
    ]


def test_case_without_a_layout_has_the_polymesh_and_no_blockmeshdict(tmp_path):
    write_mesh(tmp_path / "case.foam", square_2x2_case().mesh)
    assert (tmp_path / "constant" / "polyMesh" / "faces").is_file()
    assert not (tmp_path / "system" / "blockMeshDict").exists()


def test_cli_refuses_a_case_in_the_vtm_folder_and_writes_nothing(tmp_path, capsys):
    vtm, foam = tmp_path / "wing.vtm", tmp_path / "wing" / "case.foam"
    assert main(["mesh", str(EXAMPLE), "-o", str(vtm), "-o", str(foam)]) == 2
    assert "which an output replaces whole" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# -- OpenFOAM -------------------------------------------------------------------------------


def _check_mesh_ok(case: Path, env) -> dict[str, int]:
    report = run_foam("checkMesh", case, env)
    failed = [line for line in report.splitlines() if "***" in line or "Failed" in line]
    assert not failed, "\n".join(failed)
    assert "Mesh OK." in report
    return {
        what: int(re.search(rf"^\s*{what}:\s+(\d+)", report, re.MULTILINE).group(1))
        for what in ("points", "cells", "faces", "internal faces")
    }


@pytest.mark.slow
def test_checkmesh_passes_the_polymesh_and_blockmesh_rebuilds_the_same_case(
    mesh_and_layout, tmp_path, foam_env
):
    mesh, layout = mesh_and_layout
    direct = tmp_path / "direct"
    write_mesh(direct / "case.foam", mesh, layout=layout)
    counts = _check_mesh_ok(direct, foam_env)
    assert counts["cells"] == mesh.n_quads and counts["points"] == 2 * mesh.n_points

    rebuilt, _ = rebuilt_by_blockmesh(direct, foam_env)
    assert _check_mesh_ok(rebuilt, foam_env) == counts
    boundary = "constant/polyMesh/boundary"
    assert foam_patches(rebuilt / boundary) == foam_patches(direct / boundary)


@pytest.mark.slow
def test_binary_polymesh_passes_checkmesh_with_the_cells_of_the_text_one(
    airfoil_result, tmp_path, foam_env
):
    mesh = airfoil_result.mesh
    counts = {}
    for binary in (False, True):
        folder = tmp_path / ("binary" if binary else "ascii")
        write_case(folder / "case.foam", mesh, binary=binary)
        counts[binary] = _check_mesh_ok(folder, foam_env)
    assert b"format      binary;" in (folder / "constant" / "polyMesh" / "faces").read_bytes()
    assert counts[True] == counts[False]


@pytest.mark.slow
def test_readme_airfoil_workflow_gives_a_case_checkmesh_passes(tmp_path, foam_env, capsys):
    case = tmp_path / "naca0012"
    su2 = tmp_path / "naca0012.su2"
    argv = ["mesh", str(EXAMPLE), "--size", "0.05", "-o", str(case / "case.foam"), "-o", str(su2)]
    assert main(argv) == 0
    assert _check_mesh_ok(case, foam_env)["cells"] > 2000
    assert su2.read_text().count("MARKER_TAG=") == 5
