"""A file of several regions is meshed whole: one mesh of every region, block ids and patches
per region, each region's part a valid mesh of it; ``region=K`` / ``--region K`` picks one.

The file is the corpus's ``%`` glyph: three regions (two rings and a bar). Meshing all of it
takes about 2.5 s by the medial axis (the partition of the two rings), twice that by
``method="auto"``: each run is made once per module, by "ma".
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import quadblock
from canonical import L_SHAPE, SQUARE
from quadblock.cli.main import main
from quadblock.errors import InputError, OptionError
from quadblock.meshing.model import QuadMesh
from quadblock.meshing.pipeline import layout_singularities
from quadblock.meshing.validate import validate_mesh
from quadblock.regions import MeshedRegions, combined_mesh

PERCENT = Path(__file__).parent / "corpus" / "glyph_percent.json"
#: Each region's patches, as its own run names them.
OWN_PATCHES = (("outer", "hole1"), ("outer",), ("outer", "hole1"))


@pytest.fixture(scope="module")
def whole() -> MeshedRegions:
    return quadblock.mesh(PERCENT, method="ma")


@pytest.fixture(scope="module")
def each() -> list:
    """Each region meshed on its own, ``region=K``."""
    return [quadblock.mesh(PERCENT, method="ma", region=k) for k in (1, 2, 3)]


def _part(result: MeshedRegions, k: int) -> QuadMesh:
    """Region ``k``'s part of the combined mesh, renumbered as its own mesh."""
    mesh = result.mesh
    quads = np.flatnonzero(result.region_ids == k)
    nodes = np.unique(mesh.quads[quads])
    patches = [p for p, name in enumerate(mesh.patch_names) if name.startswith(f"region{k}_")]
    edges = np.isin(mesh.boundary_patches, patches)
    loops = mesh.node_curve[nodes, 0]
    first_loop = loops[loops >= 0].min()
    curve = np.where(loops[:, None] >= 0, mesh.node_curve[nodes] - [first_loop, 0], -1)
    first_block = mesh.block_ids[quads].min()
    return QuadMesh(
        points=mesh.points[nodes],
        quads=mesh.quads[quads] - nodes[0],
        block_ids=mesh.block_ids[quads] - first_block,
        block_nodes=[
            g - nodes[0] for g in mesh.block_nodes[first_block : mesh.block_ids[quads].max() + 1]
        ],
        boundary_edges=mesh.boundary_edges[edges] - nodes[0],
        boundary_patches=mesh.boundary_patches[edges] - min(patches),
        patch_names=[mesh.patch_names[p].split("_", 1)[1] for p in patches],
        node_curve=curve,
        node_param=mesh.node_param[nodes],
    )


def test_a_file_of_several_regions_gives_one_mesh_of_them_all(whole, each):
    assert isinstance(whole, MeshedRegions) and len(whole.regions) == 3
    assert whole.mesh.n_quads == sum(r.mesh.n_quads for r in each) > 0
    assert whole.mesh.n_points == sum(r.mesh.n_points for r in each)
    assert whole.mesh.n_blocks == sum(len(r.layout.blocks) for r in each)
    assert np.bincount(whole.region_ids).tolist()[1:] == [r.mesh.n_quads for r in each]


def test_each_region_is_its_own_run_with_the_same_options(whole, each):
    for alone, inside in zip(each, whole.regions, strict=True):
        np.testing.assert_array_equal(alone.mesh.points, inside.mesh.points)
        np.testing.assert_array_equal(alone.mesh.quads, inside.mesh.quads)


def test_block_ids_are_unique_across_regions(whole):
    ids = whole.mesh.block_ids
    per_region = [set(ids[whole.region_ids == k].tolist()) for k in (1, 2, 3)]
    assert sum(map(len, per_region)) == len(set(ids.tolist())) == whole.mesh.n_blocks
    assert set.union(*per_region) == set(range(whole.mesh.n_blocks))
    first = [e["first_block_id"] for e in whole.report()["regions"]]
    assert first == [min(s) for s in per_region]


def test_every_patch_is_named_after_its_region(whole):
    expected = [f"region{k}_{name}" for k, names in enumerate(OWN_PATCHES, 1) for name in names]
    assert list(whole.mesh.patch_names) == expected
    assert list(whole.patches) == expected
    for name, edges in whole.patches.items():
        k = int(name[len("region") : name.index("_")])
        quads_of_nodes = np.isin(whole.mesh.quads, edges).any(axis=1)
        assert len(edges) and set(whole.region_ids[quads_of_nodes].tolist()) == {k}


def test_each_region_part_of_the_mesh_is_a_valid_mesh_of_it(whole):
    for k, region in enumerate(whole.regions, 1):
        part = _part(whole, k)
        np.testing.assert_array_equal(part.quads, region.mesh.quads)
        np.testing.assert_array_equal(part.block_ids, region.mesh.block_ids)
        np.testing.assert_array_equal(part.boundary_edges, region.mesh.boundary_edges)
        np.testing.assert_array_equal(part.node_curve, region.mesh.node_curve)
        validate_mesh(part, region.domain, layout_singularities(region.layout, part))


def test_the_quality_and_report_cover_every_region(whole):
    report = json.loads(json.dumps(whole.report()))  # plain JSON
    assert whole.quality.n_elements == whole.mesh.n_quads == report["quads"]
    assert report["quality"]["inverted"] == 0
    assert [e["region"] for e in report["regions"]] == [1, 2, 3]
    assert [e["quads"] for e in report["regions"]] == [r.mesh.n_quads for r in whole.regions]
    assert report["blocks"] == sum(e["blocks"] for e in report["regions"])
    assert report["n_r"] == sum(r.domain.n_r for r in whole.regions)
    assert report["regions"][1]["patches"] == ["region2_outer"]


def test_one_layout_per_region_is_a_clear_error(whole):
    with pytest.raises(AttributeError, match=r"3 regions has one layout per region.*regions\["):
        whole.layout  # noqa: B018


def test_region_picks_one_region(each):
    second = each[1]
    assert isinstance(second, quadblock.MeshedDomain)
    assert second.mesh.patch_names == ("outer",)


def _no_work(*args, **kwargs):
    raise AssertionError("a region was meshed before the options were checked")


def test_a_region_past_the_file_is_refused_before_any_work(monkeypatch):
    monkeypatch.setattr("quadblock.pipeline._attempts", _no_work)
    with pytest.raises(OptionError, match=r"^region must be from 1 to 3 .*, not 4$"):
        quadblock.mesh(PERCENT, region=4)


def test_every_region_size_is_checked_before_any_region_is_meshed(monkeypatch):
    monkeypatch.setattr("quadblock.pipeline._attempts", _no_work)
    # The square (area 1) passes, the L (area 3) after it does not: 300 quads at h = 0.1.
    with pytest.raises(OptionError, match=r"about 300 quads .* more than max_elements 200"):
        quadblock.mesh([SQUARE.domain(), L_SHAPE.domain()], size=0.1, max_elements=200)


def test_a_file_of_one_region_still_gives_a_meshed_domain(tmp_path):
    path = tmp_path / "square.json"
    path.write_text(json.dumps(SQUARE.data), encoding="utf-8")
    result = quadblock.mesh(path, size=0.25)
    assert type(result) is quadblock.MeshedDomain
    assert result.mesh.patch_names == quadblock.mesh(path, size=0.25, region=1).mesh.patch_names
    assert "region" not in " ".join(result.mesh.patch_names)


def test_combined_mesh_of_one_region_keeps_its_arrays_and_prefixes_its_patches():
    mesh = quadblock.mesh(SQUARE.domain(), size=0.5).mesh
    (alone,) = [combined_mesh([mesh])]
    np.testing.assert_array_equal(alone.quads, mesh.quads)
    assert alone.patch_names == tuple(f"region1_{n}" for n in mesh.patch_names)


@pytest.mark.parametrize("name", ["mesh.vtu", "mesh.msh"])
def test_the_written_mesh_of_every_region_reads_back(whole, tmp_path, name):
    meshio = pytest.importorskip("meshio")
    quadblock.write(tmp_path / name, whole)
    got = meshio.read(tmp_path / name)
    np.testing.assert_allclose(got.points[:, :2], whole.mesh.points, atol=1e-12)
    quads = np.concatenate([c.data for c in got.cells if c.type == "quad"])
    np.testing.assert_array_equal(quads, whole.mesh.quads)
    names = {k[len("patch:") :] if k.startswith("patch:") else k for k in got.field_data}
    assert set(whole.mesh.patch_names) <= names


def test_a_blockmeshdict_of_several_regions_is_refused(whole, tmp_path):
    with pytest.raises(InputError, match=r"blockMeshDict holds one region's blocks.*3 regions"):
        quadblock.write(tmp_path / "system" / "blockMeshDict", whole)
    assert not (tmp_path / "system").exists()


# -- the command line ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """``quadblock mesh glyph_percent.json`` with a mesh, a case, the report and a picture."""
    out = tmp_path_factory.mktemp("percent")
    argv = ["mesh", str(PERCENT), "--method", "ma", "-q", "--report", str(out / "report.json")]
    argv += ["-o", str(out / "mesh.vtu"), "-o", str(out / "case" / "case.foam")]
    argv += ["--plot-blocks", str(out / "blocks.png")]
    assert main(argv) == 0
    return out


def test_the_command_line_meshes_every_region_into_one_output(run, whole):
    meshio = pytest.importorskip("meshio")
    got = meshio.read(run / "mesh.vtu")
    assert len(got.cells[0].data) == whole.mesh.n_quads
    assert len(set(got.cell_data["block_id"][0].tolist())) == whole.mesh.n_blocks
    assert (run / "blocks.png").stat().st_size > 0


def test_the_report_has_one_entry_per_region(run, whole):
    report = json.loads((run / "report.json").read_text(encoding="utf-8"))
    assert [e["quads"] for e in report["regions"]] == [r.mesh.n_quads for r in whole.regions]
    assert report["quads"] == whole.mesh.n_quads
    written = report["outputs"][str(run / "case" / "case.foam")]["patch_names"]
    assert written == {name: name for name in whole.mesh.patch_names}


def test_the_openfoam_case_of_several_regions_has_every_patch_and_no_blockmeshdict(run, whole):
    boundary = (run / "case" / "constant" / "polyMesh" / "boundary").read_text()
    assert all(name in boundary for name in whole.mesh.patch_names)
    assert not (run / "case" / "system" / "blockMeshDict").exists()


def test_region_flag_meshes_only_that_region(tmp_path, each, capsys):
    out = tmp_path / "two.vtu"
    assert main(["mesh", str(PERCENT), "--method", "ma", "--region", "2", "-o", str(out)]) == 0
    assert f"{each[1].mesh.n_quads} quads" in capsys.readouterr().out
    meshio = pytest.importorskip("meshio")
    assert len(meshio.read(out).cells[0].data) == each[1].mesh.n_quads


def test_a_blockmeshdict_of_several_regions_is_refused_before_any_work(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr("quadblock.pipeline._attempts", pytest.fail)
    target = tmp_path / "system" / "blockMeshDict"
    argv = ["mesh", str(PERCENT), "-o", str(tmp_path / "m.vtu"), "-o", str(target)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(target) in err and "--region K" in err
    assert list(tmp_path.iterdir()) == []


def _two_squares(tmp_path) -> Path:
    far = [[x + 3, y] for x, y in SQUARE.data["outer"]]
    source = tmp_path / "two.json"
    source.write_text(json.dumps({"domains": [SQUARE.data, {"outer": far}]}), encoding="utf-8")
    return source


def test_the_summary_names_every_region(tmp_path, capsys):
    source = _two_squares(tmp_path)
    argv = ["mesh", str(source), "--size", "0.25", "-v", "-o", str(tmp_path / "two.vtu")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "32 quads, 50 nodes, 2 blocks, 2 regions" in out
    assert "region 1: 16 quads, 1 block\n" in out and "region 2: 16 quads, 1 block\n" in out


def test_the_html_report_draws_every_region(whole):
    from quadblock.report_html import html_report

    text = html_report(whole, title="percent")
    assert text.count('class="block"') == whole.mesh.n_blocks
    assert text.count("<polygon points=") == whole.mesh.n_quads
    assert f"{whole.mesh.n_blocks} blocks (method ma)" in text


def test_an_earlier_blockmeshdict_in_the_case_is_kept_with_a_warning(tmp_path, capsys):
    earlier = tmp_path / "case" / "system" / "blockMeshDict"
    earlier.parent.mkdir(parents=True)
    earlier.write_text("an earlier run's", encoding="utf-8")
    argv = ["mesh", str(_two_squares(tmp_path)), "--size", "0.5", "-q"]
    assert main([*argv, "-o", str(tmp_path / "case" / "case.foam")]) == 0
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"warning: {earlier} is kept") and "blockMesh" in line
    assert earlier.read_text(encoding="utf-8") == "an earlier run's"
    assert (tmp_path / "case" / "constant" / "polyMesh" / "boundary").is_file()


@pytest.mark.parametrize("name", ["mesh.p3d", "mesh.vtm", "mesh.cgns", "mesh.su2", "mesh.inp"])
def test_every_block_format_takes_the_mesh_of_every_region(whole, tmp_path, name):
    path = tmp_path / name
    quadblock.write(path, whole)
    assert path.stat().st_size > 0
    if name == "mesh.p3d":
        assert path.read_text().split("\n", 1)[0].strip() == str(whole.mesh.n_blocks)
    if name == "mesh.vtm":
        pieces = len(list((tmp_path / "mesh").iterdir()))
        assert pieces == whole.mesh.n_blocks + len(whole.mesh.patch_names)
