"""Every mesh format is written, then read back by an independent reader (paper §8: export).

The meshes are the hand-made ones of ``writer_meshes``; each read-back checks node and element
counts, coordinates, connectivity where the format keeps it, and the boundary patch names.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadblock.errors import InputError, MissingDependencyError, OptionError
from quadblock.quality import mesh_quality
from quadblock.writers.registry import FORMATS, format_of, write_mesh
from writer_meshes import (
    curved_t_junction_case,
    rectangle_2x1_case,
    t_junction_case,
    writer_case,  # noqa: F401 (the fixture `case`)
)


def _patch_nodes(mesh, k: int) -> set[int]:
    return set(np.unique(mesh.boundary_edges[mesh.boundary_patches == k]).tolist())


# -- VTK ---------------------------------------------------------------------------------------


def test_vtu_read_back_by_vtk(case, tmp_path):
    pytest.importorskip("vtkmodules")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonDataModel import VTK_QUAD
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    mesh = case.mesh
    path = tmp_path / "mesh.vtu"
    write_mesh(path, mesh)
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == mesh.n_points
    assert grid.GetNumberOfCells() == mesh.n_quads
    assert {grid.GetCellType(k) for k in range(grid.GetNumberOfCells())} == {VTK_QUAD}
    xyz = vtk_to_numpy(grid.GetPoints().GetData())
    np.testing.assert_allclose(xyz[:, :2], mesh.points, atol=1e-12)
    assert np.all(xyz[:, 2] == 0)
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, 4)
    np.testing.assert_array_equal(conn, mesh.quads)
    cd = grid.GetCellData()
    np.testing.assert_array_equal(vtk_to_numpy(cd.GetArray("block_id")), mesh.block_ids)
    report = mesh_quality(mesh)
    for name, values in report.measures().items():
        np.testing.assert_allclose(vtk_to_numpy(cd.GetArray(name)), values, rtol=1e-12)
    field = grid.GetFieldData()
    for k, name in enumerate(mesh.patch_names):
        assert vtk_to_numpy(field.GetArray(f"patch:{name}")).tolist() == [k]
    edges = vtk_to_numpy(field.GetArray("boundary_edges")).reshape(-1, 2)
    np.testing.assert_array_equal(edges, mesh.boundary_edges)
    patches = vtk_to_numpy(field.GetArray("boundary_patches"))
    np.testing.assert_array_equal(patches, mesh.boundary_patches)


def test_vtu_read_back_by_meshio(case, tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = case.mesh
    path = tmp_path / "mesh.vtu"
    write_mesh(path, mesh)
    got = meshio.read(path)
    np.testing.assert_allclose(got.points[:, :2], mesh.points, atol=1e-12)
    (block,) = got.cells
    assert block.type == "quad"
    np.testing.assert_array_equal(block.data, mesh.quads)
    np.testing.assert_array_equal(got.cell_data["block_id"][0], mesh.block_ids)
    np.testing.assert_array_equal(got.field_data["boundary_patches"], mesh.boundary_patches)
    np.testing.assert_array_equal(
        got.field_data["boundary_edges"].reshape(-1, 2), mesh.boundary_edges
    )
    names = {key[len("patch:") :]: int(v[0]) for key, v in got.field_data.items() if ":" in key}
    assert names == {name: k for k, name in enumerate(mesh.patch_names)}


def test_vtm_patch_pieces_read_back_by_meshio(tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = curved_t_junction_case().mesh
    write_mesh(tmp_path / "mesh.vtm", mesh)
    for k in range(len(mesh.patch_names)):
        got = meshio.read(tmp_path / "mesh" / f"mesh_{mesh.n_blocks + k}.vtu")
        (lines,) = got.cells
        assert lines.type == "line"
        assert len(lines.data) == int((mesh.boundary_patches == k).sum())
        edges = mesh.boundary_edges[mesh.boundary_patches == k]
        np.testing.assert_allclose(got.points[lines.data][..., :2], mesh.points[edges], atol=1e-12)


def test_vtu_names_that_xml_cannot_hold_are_replaced(tmp_path):
    from dataclasses import replace

    pytest.importorskip("vtkmodules")
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    mesh = rectangle_2x1_case().mesh
    odd = ('say "hi" <&>', "two\nlines", "bell\x07", "Düse")
    renamed = replace(mesh, patch_names=odd)
    path = tmp_path / "mesh.vtu"
    write_mesh(path, renamed)
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    field = reader.GetOutput().GetFieldData()
    got = {field.GetArrayName(k) for k in range(field.GetNumberOfArrays())}
    assert got >= {'patch:say "hi" <&>', "patch:two\nlines", "patch:bell_", "patch:Düse"}


def test_vtm_read_back_by_vtk(case, tmp_path):
    pytest.importorskip("vtkmodules")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet
    from vtkmodules.vtkIOXML import vtkXMLMultiBlockDataReader, vtkXMLStructuredGridReader

    mesh = case.mesh
    path = tmp_path / "mesh.vtm"
    write_mesh(path, mesh)
    pieces = sorted(p.name for p in (tmp_path / "mesh").iterdir())
    assert len([p for p in pieces if p.endswith(".vts")]) == mesh.n_blocks
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh", "mesh.vtm"]

    reader = vtkXMLMultiBlockDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    root = reader.GetOutput()
    name = vtkCompositeDataSet.NAME()
    blocks, patches = root.GetBlock(0), root.GetBlock(1)
    assert root.GetMetaData(0).Get(name) == "blocks"
    assert blocks.GetNumberOfBlocks() == mesh.n_blocks
    report = mesh_quality(mesh)
    for b, nodes in enumerate(mesh.block_nodes):
        sg = blocks.GetBlock(b)
        dims = [0, 0, 0]
        sg.GetDimensions(dims)
        assert dims == [nodes.shape[1], nodes.shape[0], 1]
        xyz = vtk_to_numpy(sg.GetPoints().GetData())
        np.testing.assert_allclose(xyz[:, :2], mesh.points[nodes.ravel()], atol=1e-12)
        sj = vtk_to_numpy(sg.GetCellData().GetArray("scaled_jacobian"))
        np.testing.assert_allclose(
            np.sort(sj), np.sort(report.scaled_jacobian[mesh.block_ids == b])
        )
    got = [patches.GetMetaData(k).Get(name) for k in range(patches.GetNumberOfBlocks())]
    assert tuple(got) == mesh.patch_names
    for k in range(patches.GetNumberOfBlocks()):
        lines = patches.GetBlock(k)
        assert lines.GetNumberOfCells() == int((mesh.boundary_patches == k).sum())

    # Each .vts piece also stands alone.
    piece = vtkXMLStructuredGridReader()
    piece.SetFileName(str(tmp_path / "mesh" / next(p for p in pieces if p.endswith(".vts"))))
    piece.Update()
    assert piece.GetOutput().GetNumberOfPoints() == mesh.block_nodes[0].size


def test_vtm_rewrite_replaces_the_folder(tmp_path):
    pytest.importorskip("vtkmodules")
    path = tmp_path / "mesh.vtm"
    write_mesh(path, curved_t_junction_case().mesh)
    write_mesh(path, rectangle_2x1_case().mesh)
    assert len(list((tmp_path / "mesh").glob("*.vts"))) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh", "mesh.vtm"]


# -- Gmsh --------------------------------------------------------------------------------------


def test_msh_read_back_by_gmsh(case, tmp_path):
    gmsh = pytest.importorskip("gmsh")
    mesh = case.mesh
    path = tmp_path / "mesh.msh"
    write_mesh(path, mesh)
    assert path.read_text().startswith("$MeshFormat\n4.1 0 8\n")
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        tags, coords, _ = gmsh.model.mesh.getNodes()
        order = np.argsort(tags)
        xyz = coords.reshape(-1, 3)[order]
        np.testing.assert_array_equal(tags[order], np.arange(1, mesh.n_points + 1))
        np.testing.assert_allclose(xyz[:, :2], mesh.points, atol=1e-12)
        quad_tags, quad_nodes = gmsh.model.mesh.getElementsByType(3)
        assert len(quad_tags) == mesh.n_quads
        np.testing.assert_array_equal(quad_nodes.reshape(-1, 4) - 1, mesh.quads)
        groups = {
            gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups()
        }
        assert set(groups) == {*mesh.patch_names, "domain"}
        assert groups["domain"][0] == 2
        for k, name in enumerate(mesh.patch_names):
            dim, tag = groups[name]
            assert dim == 1
            lines = []
            for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                _, _, nodes = gmsh.model.mesh.getElements(1, entity)
                lines.extend(np.concatenate(nodes).reshape(-1, 2) - 1)
            np.testing.assert_array_equal(
                np.array(lines), mesh.boundary_edges[mesh.boundary_patches == k]
            )
    finally:
        gmsh.finalize()


def test_msh_read_back_by_meshio(case, tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = case.mesh
    path = tmp_path / "mesh.msh"
    write_mesh(path, mesh)
    got = meshio.read(path)
    np.testing.assert_allclose(got.points[:, :2], mesh.points, atol=1e-12)
    quads = [c.data for c in got.cells if c.type == "quad"]
    np.testing.assert_array_equal(np.concatenate(quads), mesh.quads)
    assert set(got.field_data) == {*mesh.patch_names, "domain"}
    lines = np.concatenate([c.data for c in got.cells if c.type == "line"])
    np.testing.assert_array_equal(
        lines, mesh.boundary_edges[np.argsort(mesh.boundary_patches, kind="stable")]
    )


ODD_NAMES = ('say "hi"', "two\nlines", "back\\slash", "domain", "Düse")


def test_msh_names_with_quotes_and_newlines_read_back(tmp_path):
    from dataclasses import replace

    from quadblock.writers.gmsh_msh import msh_names

    written = msh_names(ODD_NAMES)
    assert written == ["say _hi_", "two_lines", "back_slash", "domain_2", "Düse"]
    mesh = rectangle_2x1_case().mesh
    patches = np.arange(len(mesh.boundary_edges)) % len(ODD_NAMES)
    mesh = replace(mesh, boundary_patches=patches, patch_names=ODD_NAMES)
    path = tmp_path / "mesh.msh"
    write_mesh(path, mesh)
    meshio = pytest.importorskip("meshio")
    assert set(meshio.read(path).field_data) == {*written, "domain"}
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        got = {gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()}
    finally:
        gmsh.finalize()
    assert got == {*written, "domain"}


# -- Plot3D ------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".p3d", ".xyz"])
def test_plot3d_read_back_by_vtk(case, tmp_path, suffix):
    pytest.importorskip("vtkmodules")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader

    mesh = case.mesh
    path = tmp_path / f"grid{suffix}"
    write_mesh(path, mesh)
    reader = vtkMultiBlockPLOT3DReader()
    reader.SetXYZFileName(str(path))
    reader.AutoDetectFormatOff()
    reader.BinaryFileOff()
    reader.MultiGridOn()
    reader.TwoDimensionalGeometryOn()
    reader.HasByteCountOff()
    reader.IBlankingOff()
    reader.Update()
    out = reader.GetOutput()
    assert out.GetNumberOfBlocks() == mesh.n_blocks
    for b, nodes in enumerate(mesh.block_nodes):
        sg = out.GetBlock(b)
        dims = [0, 0, 0]
        sg.GetDimensions(dims)
        assert dims == [nodes.shape[1], nodes.shape[0], 1]
        xyz = vtk_to_numpy(sg.GetPoints().GetData())
        # The reader keeps single precision.
        np.testing.assert_allclose(xyz[:, :2], mesh.points[nodes.ravel()], atol=1e-6)

    doc = json.loads((tmp_path / f"grid{suffix}.patches.json").read_text())
    assert doc["format"] == "quadblock-plot3d-patches"
    assert doc["blocks"] == [[g.shape[1], g.shape[0]] for g in mesh.block_nodes]
    assert {p["name"] for p in doc["patches"]} == set(mesh.patch_names)
    for k, name in enumerate(mesh.patch_names):
        nodes = set()
        for p in (p for p in doc["patches"] if p["name"] == name):
            (i0, i1), (j0, j1) = p["range"]
            grid = mesh.block_nodes[p["block"] - 1]
            nodes.update(grid[j0 - 1 : j1, i0 - 1 : i1].ravel().tolist())
        assert nodes == _patch_nodes(mesh, k)


# -- CGNS --------------------------------------------------------------------------------------


def _load_cgns(path):
    cgns_map = pytest.importorskip("CGNS.MAP")
    tree, _, _ = cgns_map.load(str(path))
    return tree


def _children(node, label):
    return [c for c in node[2] if c[3] == label]


def _text(node) -> str:
    return node[1].tobytes().decode("ascii").strip()


def _child(node, name):
    (found,) = [c for c in node[2] if c[0] == name]
    return found


def _range_nodes(grid, window) -> np.ndarray:
    """Node indices of a 1-based ``[[i0, i1], [j0, j1]]`` window, in its own order."""
    (i0, i1), (j0, j1) = np.asarray(window)
    i = np.arange(i0, i1 + (1 if i1 >= i0 else -1), 1 if i1 >= i0 else -1) - 1
    j = np.arange(j0, j1 + (1 if j1 >= j0 else -1), 1 if j1 >= j0 else -1) - 1
    return grid[np.ix_(j, i)]


def test_cgns_read_back_by_pycgns(case, tmp_path):
    mesh = case.mesh
    path = tmp_path / "mesh.cgns"
    write_mesh(path, mesh)
    tree = _load_cgns(path)
    (base,) = _children(tree, "CGNSBase_t")
    assert base[1].tolist() == [2, 2]
    zones = _children(base, "Zone_t")
    assert [z[0] for z in zones] == [f"block_{b + 1}" for b in range(mesh.n_blocks)]
    families = {f[0] for f in _children(base, "Family_t")}
    assert families == set(mesh.patch_names)
    by_name = {z[0]: b for b, z in enumerate(zones)}
    patch_nodes: dict[str, set[int]] = {name: set() for name in mesh.patch_names}
    for b, zone in enumerate(zones):
        grid = mesh.block_nodes[b]
        nj, ni = grid.shape[0] - 1, grid.shape[1] - 1
        assert zone[1].tolist() == [[ni + 1, ni, 0], [nj + 1, nj, 0]]
        coords = _child(zone, "GridCoordinates")
        x, y = _child(coords, "CoordinateX")[1], _child(coords, "CoordinateY")[1]
        assert x.shape == (ni + 1, nj + 1)
        np.testing.assert_allclose(x, mesh.points[grid.T][..., 0], atol=1e-12)
        np.testing.assert_allclose(y, mesh.points[grid.T][..., 1], atol=1e-12)
        for zbc in _children(zone, "ZoneBC_t"):
            for bc in _children(zbc, "BC_t"):
                assert _text(bc) == "FamilySpecified"
                family = _text(_child(bc, "FamilyName"))
                window = _child(bc, "PointRange")[1]
                nodes = _range_nodes(grid, window)
                assert 1 in nodes.shape  # on one face
                patch_nodes[family].update(nodes.ravel().tolist())
        for zgc in _children(zone, "ZoneGridConnectivity_t"):
            for gc in _children(zgc, "GridConnectivity1to1_t"):
                donor = by_name[_text(gc)]
                mine = _range_nodes(grid, _child(gc, "PointRange")[1]).ravel()
                theirs = _range_nodes(
                    mesh.block_nodes[donor], _child(gc, "PointRangeDonor")[1]
                ).ravel()
                # 1-to-1: the same mesh nodes, in the same order.
                np.testing.assert_array_equal(mine, theirs)
                assert len(_child(gc, "Transform")[1]) == 2
    for k, name in enumerate(mesh.patch_names):
        assert patch_nodes[name] == _patch_nodes(mesh, k)


def test_cgns_names_are_made_valid(tmp_path):
    from dataclasses import replace

    from quadblock.writers.cgns import cgns_names

    long = "a very long patch name that CGNS cannot hold"
    assert cgns_names(["in/out", long, long, "", "Düse", "入口"]) == [
        "in_out",
        long[:28],
        long[:26] + "_2",
        "patch",
        "Duse",
        "patch_2",
    ]
    mesh = rectangle_2x1_case().mesh
    renamed = replace(mesh, patch_names=("in/out", long, "Düse", "block_1"))
    path = tmp_path / "mesh.cgns"
    write_mesh(path, renamed)
    (base,) = _children(_load_cgns(path), "CGNSBase_t")
    families = {f[0] for f in _children(base, "Family_t")}
    assert families == set(cgns_names(renamed.patch_names, n_blocks=mesh.n_blocks))
    assert "block_1" not in families  # the zone's name: the family would be lost
    assert len(families) == 4


def test_foam_names_are_made_valid():
    from quadblock.writers.openfoam import foam_names

    assert foam_names(["inlet", "2nd wall", "frontAndBack", "inlet"]) == [
        "inlet",
        "patch_2nd_wall",
        "frontAndBack_2",
        "inlet_2",
    ]


def _pycgns_check(tree) -> tuple[bool, list]:
    import importlib.util  # noqa: F401  (pyCGNS 6.3 uses importlib.util without importing it)

    simplecheck = pytest.importorskip("CGNS.VAL.simplecheck")
    return simplecheck.compliant(tree)


def test_cgns_passes_pycgns_checker(case, tmp_path):
    path = tmp_path / "mesh.cgns"
    write_mesh(path, case.mesh)
    ok, failures = _pycgns_check(_load_cgns(path))
    assert ok, failures


def test_cgns_passes_cgnscheck(case, tmp_path):
    cgnscheck = shutil.which("cgnscheck")
    if cgnscheck is None:
        pytest.skip("cgnscheck (Debian package cgns-convert) is not installed")
    path = tmp_path / "mesh.cgns"
    write_mesh(path, case.mesh)
    run = subprocess.run([cgnscheck, "-v", str(path)], capture_output=True, text=True, check=False)
    output = run.stdout + run.stderr
    assert run.returncode == 0, output
    assert "checking complete" in output
    assert not re.search(r"^ERROR", output, re.MULTILINE), output
    assert output.count("checking 1to1 connectivity") == sum(
        1 for line in output.splitlines() if line.strip().startswith("Transform=")
    )


# -- Abaqus ------------------------------------------------------------------------------------


def test_inp_read_back_by_meshio(case, tmp_path):
    meshio = pytest.importorskip("meshio")
    from quadblock.writers.abaqus import abaqus_names

    mesh = case.mesh
    path = tmp_path / "mesh.inp"
    write_mesh(path, mesh)
    got = meshio.read(path)
    np.testing.assert_allclose(got.points[:, :2], mesh.points, atol=1e-12)
    (block,) = got.cells
    assert block.type == "quad"
    np.testing.assert_array_equal(block.data, mesh.quads)
    names = abaqus_names(mesh.patch_names, n_blocks=mesh.n_blocks)
    for k, name in enumerate(names):
        assert set(got.point_sets[name].tolist()) == _patch_nodes(mesh, k)
    for b in range(mesh.n_blocks):
        (cells,) = got.cell_sets[f"BLOCK_{b + 1}"]
        np.testing.assert_array_equal(np.sort(cells), np.flatnonzero(mesh.block_ids == b))


def test_inp_runs_in_calculix_with_its_sets_and_surfaces(tmp_path):
    """Uniaxial tension of the 2 x 1 plate: a pressure on the ``outlet`` surface, ``inlet``
    held in x and one corner in y. Bilinear elements give the exact linear field, so the
    outlet moves sigma L / E: wrong sets or wrong face numbers would not."""
    ccx = shutil.which("ccx")
    if ccx is None:
        pytest.skip("CalculiX (ccx, Debian package calculix-ccx) is not installed")
    mesh = rectangle_2x1_case().mesh
    write_mesh(tmp_path / "job.inp", mesh)
    corner = int(np.flatnonzero(np.all(mesh.points == 0.0, axis=1))[0]) + 1
    e, sigma, length = 1000.0, 1.0, 2.0
    analysis = f"""*NSET, NSET=CORNER
{corner}
*MATERIAL, NAME=M
*ELASTIC
{e}, 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=M
1.
*STEP
*STATIC
*BOUNDARY
inlet, 1, 1
CORNER, 2, 2
*DSLOAD
outlet, P, {-sigma}
*NODE PRINT, NSET=outlet
U
*END STEP
"""
    with open(tmp_path / "job.inp", "a") as f:
        f.write(analysis)
    run = subprocess.run(
        [ccx, "-i", "job"], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stdout[-2000:]
    assert "*ERROR" not in run.stdout, run.stdout[-2000:]
    rows = [
        [float(v) for v in line.split()]
        for line in (tmp_path / "job.dat").read_text().splitlines()
        if re.fullmatch(r"\s*\d+(\s+\S+){3}\s*", line)
    ]
    u1 = np.array([r[1] for r in rows])
    assert len(u1) == len(_patch_nodes(mesh, mesh.patch_names.index("outlet")))
    np.testing.assert_allclose(u1, sigma * length / e, rtol=1e-6)


def test_inp_surfaces_name_the_faces_on_each_patch(tmp_path):
    mesh = curved_t_junction_case().mesh
    path = tmp_path / "mesh.inp"
    write_mesh(path, mesh)
    text = path.read_text()
    assert "*ELEMENT, TYPE=CPS4, ELSET=EALL" in text
    sets: dict[str, list[int]] = {}
    current = None
    for line in text.splitlines():
        m = re.match(r"\*ELSET, ELSET=(\w+)", line)
        if m:
            current = m.group(1)
            sets[current] = []
        elif line.startswith("*"):
            current = None
        elif current and not line.startswith("**"):
            sets[current] += [int(v) for v in line.split(",")]
    for k, name in enumerate(mesh.patch_names):
        surface = re.search(rf"\*SURFACE, TYPE=ELEMENT, NAME={name}\n((?:[^*].*\n)+)", text)
        assert surface, name
        faces = set()
        for line in surface.group(1).splitlines():
            elset, face = (s.strip() for s in line.split(","))
            f = int(face[1:])
            for element in sets[elset]:
                q = mesh.quads[element - 1]
                faces.add(tuple(sorted((q[f - 1], q[f % 4]))))
        expected = {tuple(sorted(e)) for e in mesh.boundary_edges[mesh.boundary_patches == k]}
        assert faces == expected


def test_abaqus_names_are_valid_and_distinct():
    from quadblock.writers.abaqus import abaqus_names

    assert abaqus_names(["inlet", "Inlet", "2nd wall", "a-b", ""]) == [
        "inlet",
        "Inlet_2",
        "P_2nd_wall",
        "a_b",
        "PATCH",
    ]


def test_abaqus_names_keep_clear_of_the_files_own_sets(tmp_path):
    from dataclasses import replace

    meshio = pytest.importorskip("meshio")
    mesh = replace(rectangle_2x1_case().mesh, patch_names=("nall", "Eall", "block_2", "x"))
    path = tmp_path / "mesh.inp"
    write_mesh(path, mesh)
    nsets = re.findall(r"NSET=(\w+)", path.read_text())
    elsets = re.findall(r"ELSET=(\w+)", path.read_text())
    for names in (nsets, elsets):
        assert len({n.upper() for n in names}) == len(names)  # Abaqus ignores case
    got = meshio.read(path)
    assert {"nall_2", "Eall_2", "block_2_2", "x"} <= set(got.point_sets)


# -- blockMeshDict (without OpenFOAM; tests/test_openfoam.py runs blockMesh) --------------------


def test_blockmeshdict_splits_the_block_with_a_t_junction(tmp_path):
    from quadblock.quality import signed_area
    from quadblock.writers.openfoam import foam_blocks, intervals_from_mesh

    case = t_junction_case(n=2)
    fb = foam_blocks(case.layout, case.intervals)
    assert len(fb.hexes) == 4  # the lower block is cut under the T-junction
    assert sum(ni * nj for _, (ni, nj), _ in fb.hexes) == case.mesh.n_quads
    areas = signed_area(fb.points, np.array([ids for ids, _, _ in fb.hexes]))
    assert (areas > 0).all()
    assert areas.sum() == pytest.approx(4.0)
    assert intervals_from_mesh(case.layout, case.mesh) == list(case.intervals)

    path = tmp_path / "system" / "blockMeshDict"
    write_mesh(path, case.mesh, layout=case.layout)
    text = path.read_text()
    assert text.count("hex (") == 4
    assert "type empty;" in text
    for name in case.mesh.patch_names:
        assert re.search(rf"^    {name}\n    {{\n        type patch;", text, re.MULTILINE)


def test_blockmeshdict_curved_edges_are_arcs_and_polylines():
    from quadblock.writers.openfoam import blockmeshdict_text

    case = curved_t_junction_case(n=2)
    text = blockmeshdict_text(case.layout, case.intervals, thickness=0.1)
    # 2 outer arcs, the inner arc cut in 2 under the T-junction, and the 2 partition edges on
    # r = 1.5 as polyLines; each at z = 0 and z = 0.1.
    assert len(re.findall(r"^    arc ", text, re.MULTILINE)) == 2 * 4
    assert len(re.findall(r"^    polyLine ", text, re.MULTILINE)) == 2 * 2
    # Every arc mid-point is on its circle.
    for x, y in re.findall(r"^    arc \d+ \d+ \((\S+) (\S+) 0\)", text, re.MULTILINE):
        assert np.hypot(float(x), float(y)) in (pytest.approx(1.0), pytest.approx(2.0))


def test_blockmeshdict_rejects_intervals_that_do_not_match():
    from quadblock.writers.openfoam import blockmeshdict_text

    case = rectangle_2x1_case()
    bad = list(case.intervals)
    bad[2] += 1  # the right side of block 1 no longer matches the shared side
    with pytest.raises(InputError, match="block 1"):
        blockmeshdict_text(case.layout, bad)
    with pytest.raises(InputError, match="edge 0"):
        blockmeshdict_text(case.layout, [0, *case.intervals[1:]])
    with pytest.raises(InputError, match="thickness"):
        blockmeshdict_text(case.layout, case.intervals, thickness=-1)


# -- the registry ------------------------------------------------------------------------------


def test_format_is_chosen_by_extension_or_name():
    assert format_of("a/b/blockMeshDict") == "blockmesh"
    assert format_of("m.VTU") == "vtu"
    assert {format_of(f"m{e}") for fmt, ends in FORMATS.items() for e in ends if e[0] == "."} == (
        set(FORMATS) - {"blockmesh"}
    )
    with pytest.raises(OptionError, match=r"\.vtu.*\.inp"):
        format_of("mesh.stl")


def test_write_mesh_rejects_unknown_format_and_missing_layout(tmp_path):
    mesh = rectangle_2x1_case().mesh
    with pytest.raises(OptionError, match="known: vtu"):
        write_mesh(tmp_path / "m.vtu", mesh, file_format="stl")
    with pytest.raises(InputError, match="layout"):
        write_mesh(tmp_path / "blockMeshDict", mesh)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["m.vtm", "m.p3d", "m.cgns"])
def test_structured_formats_need_block_nodes(name, tmp_path):
    from dataclasses import replace

    mesh = replace(rectangle_2x1_case().mesh, block_nodes=())
    with pytest.raises(InputError, match="block_nodes"):
        write_mesh(tmp_path / name, mesh)
    assert not any(tmp_path.iterdir())


def test_file_format_overrides_the_extension(tmp_path):
    path = tmp_path / "mesh.txt"
    write_mesh(path, rectangle_2x1_case().mesh, file_format="abaqus")
    assert path.read_text().startswith("*HEADING")


@pytest.mark.parametrize(
    ("module", "path"),
    [("CGNS.MAP", "m.cgns")],
)
def test_missing_dependency_names_what_to_install(module, path, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'quadblock\[cgns\]'"):
        write_mesh(tmp_path / path, rectangle_2x1_case().mesh)
    assert not any(tmp_path.iterdir())


# -- nothing half written ----------------------------------------------------------------------


def _fail_after(monkeypatch, target, attribute):
    """Make ``target.attribute`` do its work, then raise: a failure in the middle of a write."""
    real = getattr(target, attribute)

    def broken(*args, **kwargs):
        real(*args, **kwargs)
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(target, attribute, broken)


def _half_write_text(monkeypatch):
    """``os.write`` writes half of what it is given, then the disk is full."""
    import errno
    import os

    real = os.write

    def broken(fd, data):
        real(fd, bytes(data[: len(data) // 2]))
        raise OSError(errno.ENOSPC, "No space left on device (simulated)")

    monkeypatch.setattr(os, "write", broken)


def _inject(fmt, monkeypatch):
    if fmt == "cgns":
        cgns_map = pytest.importorskip("CGNS.MAP")
        _fail_after(monkeypatch, cgns_map, "save")
    else:
        _half_write_text(monkeypatch)


WRITE_TARGETS = {
    "vtu": "mesh.vtu",
    "vtm": "mesh.vtm",
    "gmsh": "mesh.msh",
    "plot3d": "mesh.p3d",
    "cgns": "mesh.cgns",
    "abaqus": "mesh.inp",
    "blockmesh": "blockMeshDict",
}


@pytest.mark.parametrize("fmt", sorted(WRITE_TARGETS))
def test_failed_write_leaves_no_file(fmt, tmp_path, monkeypatch):
    case = curved_t_junction_case()
    _inject(fmt, monkeypatch)
    with pytest.raises(OSError, match="simulated"):
        write_mesh(tmp_path / WRITE_TARGETS[fmt], case.mesh, layout=case.layout)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fmt", sorted(WRITE_TARGETS))
def test_failed_write_keeps_the_previous_file(fmt, tmp_path, monkeypatch):
    case = curved_t_junction_case()
    path = tmp_path / WRITE_TARGETS[fmt]
    write_mesh(path, case.mesh, layout=case.layout)
    before = {p.relative_to(tmp_path): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    _inject(fmt, monkeypatch)
    with pytest.raises(OSError, match="simulated"):
        write_mesh(path, rectangle_2x1_case().mesh, layout=rectangle_2x1_case().layout)
    after = {p.relative_to(tmp_path): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert after == before


@pytest.mark.parametrize("fmt", sorted(WRITE_TARGETS))
def test_inconsistent_mesh_is_refused_before_anything_is_written(fmt, tmp_path):
    from dataclasses import replace

    case = rectangle_2x1_case()
    broken = replace(case.mesh, patch_names=case.mesh.patch_names[:1])
    with pytest.raises(InputError, match=r"patch 1, but there are 1 patch name$"):
        write_mesh(tmp_path / WRITE_TARGETS[fmt], broken, layout=case.layout)
    outside = replace(case.mesh, quads=np.where(case.mesh.quads == 5, 999, case.mesh.quads))
    with pytest.raises(InputError, match=r"quad \d+ names node 999"):
        write_mesh(tmp_path / WRITE_TARGETS[fmt], outside, layout=case.layout)
    assert list(tmp_path.iterdir()) == []


# -- any patch names, in every format -----------------------------------------------------------

_ANY_NAME = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)


def _msh_names_read(path) -> set[str]:
    meshio = pytest.importorskip("meshio")
    return set(meshio.read(path).field_data) - {"domain"}


def _vtu_names_read(path) -> set[str]:
    meshio = pytest.importorskip("meshio")
    keys = meshio.read(path).field_data
    return {k[len("patch:") :] for k in keys if k.startswith("patch:")}


def _inp_names_read(path) -> set[str]:
    meshio = pytest.importorskip("meshio")
    return set(meshio.read(path).point_sets)


def _cgns_names_read(path) -> set[str]:
    (base,) = _children(_load_cgns(path), "CGNSBase_t")
    return {f[0] for f in _children(base, "Family_t")}


NAME_READERS = {
    "gmsh": ("m.msh", _msh_names_read),
    "vtu": ("m.vtu", _vtu_names_read),
    "abaqus": ("m.inp", _inp_names_read),
    "cgns": ("m.cgns", _cgns_names_read),
}


@pytest.mark.parametrize("fmt", sorted(NAME_READERS))
@settings(
    max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(names=st.lists(_ANY_NAME, min_size=4, max_size=4))
def test_any_patch_names_read_back_as_the_names_written(fmt, names, tmp_path_factory):
    """Whatever the input calls its patches, each format's reader finds the names
    ``written_names`` says, all distinct, one per patch."""
    from dataclasses import replace

    from quadblock.writers.registry import written_names

    mesh = replace(rectangle_2x1_case().mesh, patch_names=tuple(names))
    name, read_names = NAME_READERS[fmt]
    path = tmp_path_factory.mktemp(fmt) / name
    write_mesh(path, mesh)
    written = written_names(fmt, mesh)
    distinct = {w.upper() for w in written} if fmt == "abaqus" else set(written)
    assert len(distinct) == len(written)  # Abaqus ignores case
    assert read_names(path) >= set(written)
