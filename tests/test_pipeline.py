"""The whole method on the canonical domains: singularities -> blocks -> validated mesh.

The paper's claims, checked on every domain: the layout is valid, the mesh is all-quad and
conforming with its interior irregular nodes exactly at the layout's singularities (eq. 1), the
area is the domain's, and nodes on arcs lie on the arcs.
"""

import json

import numpy as np
import pytest

from canonical import CANONICAL, DISC, PLATE_WITH_HOLE, THIN_TRIANGLE
from quadblock.cli.main import main
from quadblock.pipeline import decompose, mesh

MESHABLE = list(CANONICAL)
#: (method, shape) pairs whose layout still fails: named regressions, strict so that they are
#: noticed when they start to pass.
KNOWN_FAILURES: dict[tuple[str, str], str] = {}
CASES = [
    pytest.param(
        (method, shape),
        id=f"{method}-{shape.name}",
        marks=[pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[method, shape.name])]
        if (method, shape.name) in KNOWN_FAILURES
        else [],
    )
    for method in ("ma", "offset")
    for shape in MESHABLE
]


@pytest.fixture(scope="module", params=CASES)
def meshed(request):
    method, shape = request.param
    return mesh(shape.domain(), method=method)


def test_mesh_is_valid_and_matches_eq1(meshed):
    q = meshed.quality
    assert meshed.quads.shape[1] == 4
    assert q.inverted.sum() == 0
    irregular = q.interior & (q.valence != 4)
    assert int((q.valence[q.interior] - 4).sum()) == meshed.domain.n_r
    singular = {
        (round(v.point[0], 6), round(v.point[1], 6))
        for v in meshed.layout.vertices
        if v.kind == "singularity"
    }
    assert int(irregular.sum()) == len(singular)


def test_mesh_area_is_the_domain_area(meshed):
    x, y = meshed.points[meshed.quads, 0], meshed.points[meshed.quads, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y)
    assert area == pytest.approx(meshed.domain.area, rel=1e-3)


def test_boundary_nodes_on_arcs_are_on_the_arcs(meshed):
    mesh_ = meshed.mesh
    on = np.flatnonzero(mesh_.node_curve[:, 0] >= 0)
    for node in on:
        loop, curve = mesh_.node_curve[node]
        c = meshed.domain.loops[loop].curves[curve]
        if c.kind == "arc":
            r = np.hypot(*(mesh_.points[node] - c.center))
            assert r == pytest.approx(c.radius, rel=1e-9)


def test_report_has_the_figures(meshed):
    report = meshed.report()
    assert report["method"] in ("ma", "offset")
    assert report["n_r"] == meshed.domain.n_r
    assert report["quads"] == len(meshed.quads)
    assert report["blocks"] == len(meshed.layout.blocks)
    assert set(report["seconds"]) >= {"singularities", "partition", "transfinite", "smoothing"}
    assert sum(s["index"] for s in report["singularities"]) == meshed.domain.n_r
    json.dumps(report)


@pytest.mark.parametrize("shape", MESHABLE, ids=lambda s: s.name)
def test_block_count_does_not_grow_with_a_finer_size(shape):
    domain = shape.domain()
    counts = {
        len(decompose(domain, size=domain.tolerance.diagonal / divisor).blocks)
        for divisor in (20, 40, 80)
    }
    assert len(counts) == 1


def test_offset_method_gives_the_symmetric_plate_layout_too():
    """Fig. 27d: the offset method finds the plate's four +1 and the same 12 blocks."""
    layout = decompose(PLATE_WITH_HOLE.domain(), method="offset")
    points = np.array([v.point for v in layout.vertices if v.kind == "singularity"])
    assert len(points) == 4 and len(layout.blocks) == 12
    mirrored = points * [-1, 1] + [4, 0]
    gaps = np.linalg.norm(points[:, None, :] - mirrored[None, :, :], axis=2).min(axis=1)
    assert gaps.max() < 5e-3


def test_cli_offset_method(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE_WITH_HOLE.data))
    picture = tmp_path / "offsets.png"
    assert main(["singularities", str(source), "--method", "offset", "--plot", str(picture)]) == 0
    assert picture.stat().st_size > 0
    out = tmp_path / "plate.vtu"
    assert main(["mesh", str(source), "--method", "offset", "-o", str(out)]) == 0
    assert out.stat().st_size > 0 and "12 blocks" in capsys.readouterr().out


def test_symmetric_plate_gives_a_symmetric_layout():
    """The paper's Fig. 27 point: a symmetric domain gives symmetric singularities and blocks."""
    layout = decompose(PLATE_WITH_HOLE.domain())
    points = np.array([v.point for v in layout.vertices if v.kind == "singularity"])
    assert len(points) == 4
    for mirrored in (points * [-1, 1] + [4, 0], points * [1, -1] + [0, 2]):
        gaps = np.linalg.norm(points[:, None, :] - mirrored[None, :, :], axis=2).min(axis=1)
        assert gaps.max() < 5e-3
    assert len(layout.blocks) == 12
    # Each block has a mirror image among the blocks, about both axes, of the same area.
    from quadblock.layout.validate import block_polygon

    centres = np.array([block_polygon(layout, b).mean(axis=0) for b in range(12)])
    areas = np.array([_block_area(layout, b) for b in range(12)])
    for mirror in (np.array([-1, 1]), np.array([1, -1])):
        image = (centres - [2, 1]) * mirror + [2, 1]
        gaps = np.linalg.norm(image[:, None, :] - centres[None, :, :], axis=2)
        twin = gaps.argmin(axis=1)
        assert gaps.min(axis=1).max() < 5e-2
        assert np.allclose(areas[twin], areas, rtol=1e-2)


def _block_area(layout, b):
    from quadblock.layout.validate import block_polygon

    p = block_polygon(layout, b)
    return 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))


def test_disc_is_an_o_grid():
    result = mesh(DISC.domain())
    assert len(result.layout.blocks) == 5
    assert result.quality.valence_histogram.get(3) == 4


@pytest.mark.parametrize("method", ["ma", "offset"])
def test_thin_triangle_meshes_its_tip_as_one_element(method, tmp_path, capsys):
    """A corner under 45 deg: eq. (3) gives 0 elements, the mesh gives it 1 and says so.

    N_R = -1 then (eq. 1 with n = 1, 1, 1): one interior valence-3 node, three blocks.
    """
    source = tmp_path / "thin.json"
    source.write_text(json.dumps(THIN_TRIANGLE.data))
    out, report = tmp_path / "thin.vtu", tmp_path / "thin.report.json"
    args = ["mesh", str(source), "--method", method, "-o", str(out), "--report", str(report)]
    assert main(args) == 0
    assert out.stat().st_size > 0
    printed = capsys.readouterr().out
    note = "corner 1 at (0, 0) is 20.0 deg, under 45 deg: eq. (3) gives 0 elements, meshed as 1"
    assert f"note: {note}" in printed
    data = json.loads(report.read_text())
    assert data["n_r"] == -1 and note in data["notes"]
    assert data["blocks"] == 3 and data["quality"]["inverted"] == 0
    assert [s["index"] for s in data["singularities"]] == [-1]

    result = mesh(THIN_TRIANGLE.domain(), method=method)
    q = result.quality
    assert int(np.sum(q.interior & (q.valence == 3))) == 1
    assert int(np.sum(q.interior & (q.valence != 4))) == 1
    tip = int(np.argmin(np.hypot(*result.points.T)))
    assert np.hypot(*result.points[tip]) < 1e-9
    assert int(np.sum(result.quads == tip)) == 1


def test_cli_mesh_writes_every_format(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE_WITH_HOLE.data))
    outputs = [tmp_path / name for name in ("m.vtu", "m.msh", "m.inp", "m.p3d")]
    args = ["mesh", str(source), "--size", "0.2", "--report", str(tmp_path / "r.json")]
    for out in outputs:
        args += ["-o", str(out)]
    args += ["--plot", str(tmp_path / "mesh.png"), "--histograms", str(tmp_path / "h.png")]
    assert main(args) == 0
    for out in outputs:
        assert out.stat().st_size > 0
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["n_r"] == 4 and report["quality"]["inverted"] == 0
    assert "quads" in capsys.readouterr().out


def test_cli_mesh_bad_extension_writes_nothing(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE_WITH_HOLE.data))
    status = main(
        ["mesh", str(source), "-o", str(tmp_path / "m.vtu"), "-o", str(tmp_path / "m.xyzw")]
    )
    assert status == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plate.json"]


@pytest.mark.parametrize("size", ["0", "-1", "nan", "1e9"])
def test_cli_bad_size(size, tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE_WITH_HOLE.data))
    assert main(["mesh", str(source), "--size", size, "-o", str(tmp_path / "m.vtu")]) == 2
    assert "--size" in capsys.readouterr().err
    assert not (tmp_path / "m.vtu").exists()


def test_a_layout_whose_mesh_fails_gives_way_to_the_next(monkeypatch):
    import quadblock.meshing.pipeline as meshing
    from quadblock.errors import MeshCheckError

    real = meshing.mesh_layout
    calls = []

    def first_one_folds(layout, size, smooth="laplace", **options):
        calls.append(layout)
        if len(calls) == 1:
            raise MeshCheckError("mesh check 'orientation' failed: quad 0 is inverted")
        return real(layout, size, smooth=smooth, **options)

    monkeypatch.setattr(meshing, "mesh_layout", first_one_folds)
    result = mesh(PLATE_WITH_HOLE.domain(), method="ma")
    assert len(calls) == 2 and calls[0] is not calls[1]
    assert result.layout.notes[-1].startswith("the mesh of an earlier layout failed: mesh check")
    assert "layout attempt 2" in " ".join(result.layout.notes)


def test_when_no_layout_meshes_the_fallback_does(monkeypatch):
    import quadblock.meshing.pipeline as meshing
    from quadblock.errors import MeshCheckError

    real = meshing.mesh_layout

    def only_the_fallback_meshes(layout, size, smooth="laplace", **options):
        if not layout.method.endswith("+fallback"):
            raise MeshCheckError("mesh check 'orientation' failed: quad 0 is inverted")
        return real(layout, size, smooth=smooth, **options)

    monkeypatch.setattr(meshing, "mesh_layout", only_the_fallback_meshes)
    result = mesh(PLATE_WITH_HOLE.domain(), method="ma")
    report = result.report()
    assert report["fallback"] is True and report["method"] == "ma+fallback"
    assert any(n.startswith("fallback decomposition used") for n in report["notes"])
    assert report["notes"][-1].startswith("the mesh of an earlier layout failed: mesh check")


def test_a_bug_is_not_retried_away(monkeypatch):
    import quadblock.meshing.pipeline as meshing
    from quadblock.errors import InternalError

    calls = []

    def buggy(layout, size, smooth="laplace", **options):
        calls.append(layout)
        raise InternalError("an invariant broke")

    monkeypatch.setattr(meshing, "mesh_layout", buggy)
    with pytest.raises(InternalError, match=r"^an invariant broke$"):
        mesh(PLATE_WITH_HOLE.domain(), method="ma")
    assert len(calls) == 1


def test_a_fallback_that_does_not_mesh_is_a_bug(monkeypatch):
    import quadblock.meshing.pipeline as meshing
    from quadblock.errors import InternalError, MeshCheckError

    def always_folds(layout, size, smooth="laplace", **options):
        raise MeshCheckError("mesh check 'orientation' failed: fold")

    monkeypatch.setattr(meshing, "mesh_layout", always_folds)
    with pytest.raises(InternalError, match=r"^the fallback decomposition did not mesh: mesh"):
        mesh(PLATE_WITH_HOLE.domain(), method="ma")


def test_python_dash_m_runs_the_command_line(tmp_path):
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "quadblock", "info", str(tmp_path / "missing.json")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == f"error: {tmp_path / 'missing.json'}: no such file"


def test_method_auto_keeps_the_better_mesh_and_says_why():
    result = mesh(PLATE_WITH_HOLE.domain(), size=0.2)  # method="auto" is the default
    choice = result.report()["method_choice"]
    assert choice["asked"] == "auto" and set(choice["candidates"]) == {"ma", "offset"}
    assert result.layout.method == choice["chosen"]
    for name, figures in choice["candidates"].items():
        alone = mesh(PLATE_WITH_HOLE.domain(), method=name, size=0.2).quality.summary()
        assert figures["scaled_jacobian_min"] == pytest.approx(alone["scaled_jacobian_min"])


def test_method_auto_prefers_a_mesh_without_the_fallback(monkeypatch):
    import quadblock.meshing.pipeline as meshing
    from quadblock.errors import MeshCheckError

    real = meshing.mesh_layout

    def ma_folds(layout, size, smooth="laplace", **options):
        if layout.method == "ma":
            raise MeshCheckError("mesh check 'orientation' failed: quad 0 is inverted")
        return real(layout, size, smooth=smooth, **options)

    monkeypatch.setattr(meshing, "mesh_layout", ma_folds)
    result = mesh(PLATE_WITH_HOLE.domain(), size=0.2)
    choice = result.report()["method_choice"]
    assert choice["candidates"]["ma"]["fallback"] is True
    assert choice["chosen"] == "offset" and result.layout.method == "offset"


def test_cancelled_pairs_are_kept_when_that_meshes_better():
    """Fig. 8's located +/- pair: cancelled by the distance rule, kept by the result."""
    from paper_shapes import FIG8_CONVEX_ARC

    result = mesh(FIG8_CONVEX_ARC.domain(), method="ma")
    notes = " | ".join(result.layout.notes)
    assert "the located +/- pairs are kept, they mesh better" in notes
    kinds = [v.kind for v in result.layout.vertices]
    assert kinds.count("singularity") == len(result.singularities.singularities)


def _star(points: int, inner: float) -> dict:
    corners = []
    for i in range(2 * points):
        r = 1.0 if i % 2 == 0 else inner
        a = np.pi / 2 + np.pi * i / points
        corners.append([r * np.cos(a), r * np.sin(a)])
    return {"outer": corners}


def test_a_pair_added_in_the_long_block_of_a_g_glyph_meshes_squarer():
    """The paper's Fig. 31 remark: a +/- pair where a block is strongly distorted, kept by
    the result. The 'G' has no singularity at all; its long curved stroke is one block 16
    times longer than wide, meshed 65 % above SJ 0.95; with the pair, 89 %, and with a second
    pair in the most distorted block after it, 93 %."""
    from corpus.make_corpus import glyph_domains
    from quadblock.readers.json_format import domains_from_dict

    (domain,) = domains_from_dict(glyph_domains("G")[0])
    plain = mesh(domain, method="ma", size=domain.tolerance.diagonal / 40)
    notes = " | ".join(plain.layout.notes)
    assert "a +/- pair is added in block" in notes
    report = plain.report()
    assert report["singularities"] == []  # the located set: N_R = 0, none
    valences = sorted(node["valence"] for node in report["mesh_singular_nodes"])
    # the mesh: the pairs, and nothing else
    assert set(valences) == {3, 5} and valences.count(3) == valences.count(5)
    assert report["quality"]["scaled_jacobian_pct_above_0.95"] > 80.0
    assert report["quality"]["scaled_jacobian_min"] > 0.5


def test_no_pair_is_tried_where_the_mesh_is_square_already():
    from canonical import regular_polygon
    from quadblock.readers.json_format import domains_from_dict

    (octagon,) = domains_from_dict({"outer": regular_polygon(8)})
    result = mesh(octagon, method="ma")
    assert not any("+/- pair" in note for note in result.layout.notes)
    assert len(result.singular_nodes()) == len(result.singularities.singularities) == 4


def test_a_pair_that_meshes_no_better_is_not_kept(monkeypatch):
    # A six-point star: needle blocks many times longer than wide between its concave
    # corners' lines. Since the five-corner split its pair meshes better, so the rank is made
    # to prefer the layout without it: the pair must then be left out, the note saying so.
    import quadblock.pipeline as pipeline
    from quadblock.readers.json_format import domains_from_dict

    real_add, real_rank = pipeline._pair_added_if_better, pipeline._mesh_rank
    seen = {}

    def add(layout, *args, **kwargs):
        seen["without"] = layout
        return real_add(layout, *args, **kwargs)

    def rank(layout, summary):
        return (layout is seen.get("without"), *real_rank(layout, summary))

    monkeypatch.setattr(pipeline, "_pair_added_if_better", add)
    monkeypatch.setattr(pipeline, "_mesh_rank", rank)
    (star,) = domains_from_dict(_star(6, 0.5))
    result = mesh(star, method="ma")
    notes = " | ".join(result.layout.notes)
    assert "without" in seen and "meshes no better" in notes
    assert len(result.singular_nodes()) == len(result.singularities.singularities)
