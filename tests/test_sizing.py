"""Sizes on patches, the growth limit, graded edges and their export (issue 14, parts 1 and 3)."""

from __future__ import annotations

import os
import re
import subprocess

import numpy as np
import pytest
from scipy.spatial import cKDTree

from quadblock.cli.main import main
from quadblock.errors import OptionError
from quadblock.pipeline import mesh
from quadblock.quality import signed_area
from quadblock.readers import read
from quadblock.sizing import SizeField

PLATE = os.path.join(os.path.dirname(__file__), "..", "examples", "fig27_plate_with_hole.json")
H, HOLE, GROWTH = 0.2, 0.04, 1.2


@pytest.fixture(scope="module")
def plate():
    (domain,) = read(PLATE)
    return domain


@pytest.fixture(scope="module")
def graded(plate):
    return mesh(plate, method="ma", size=H, sizes={"hole": HOLE}, growth=GROWTH)


def _patch_edge_lengths(result, name: str) -> np.ndarray:
    m = result.mesh
    edges = m.boundary_edges[m.boundary_patches == m.patch_names.index(name)]
    return np.linalg.norm(m.points[edges[:, 0]] - m.points[edges[:, 1]], axis=1)


def _neighbour_size_ratios(m) -> np.ndarray:
    """For every pair of quads sharing an edge, the larger sqrt(area) over the smaller."""
    size = np.sqrt(signed_area(m.points, m.quads))
    sides = np.stack([m.quads, np.roll(m.quads, -1, axis=1)], axis=2).reshape(-1, 2)
    sides = np.sort(sides, axis=1)
    owner = np.repeat(np.arange(m.n_quads), 4)
    order = np.lexsort((sides[:, 1], sides[:, 0]))
    sides, owner = sides[order], owner[order]
    shared = np.flatnonzero(np.all(sides[1:] == sides[:-1], axis=1))
    a, b = size[owner[shared]], size[owner[shared + 1]]
    return np.maximum(a, b) / np.minimum(a, b)


def test_the_field_is_the_patch_size_on_the_patch_and_grows_at_the_limit(plate):
    field = SizeField.of(plate, H, {"hole": HOLE}, GROWTH)
    # The hole is the circle of radius 0.5 about (1.5, 1); the plate's corner is far.
    on, off, far = field.at([[1.5, 1.5], [1.5, 1.6], [0.0, 0.0]])
    assert on == pytest.approx(HOLE, rel=0.03)
    assert off == pytest.approx(HOLE + (GROWTH - 1) * 0.1, rel=0.03)
    assert far == H


def test_fractions_in_a_growing_field_are_geometric_at_the_growth_limit(plate):
    field = SizeField.of(plate, 1.0, {"hole": HOLE}, GROWTH)
    # Away from the hole along a radius, the size grows linearly: the steps are geometric, of
    # ratio exp(g - 1) (the continuous field's), 1.22 for g = 1.2, give or take the whole
    # count's rounding, made up in the middle of the line.
    line = np.array([[1.5, 1.5], [1.5, 2.0]])
    count = round(field.intervals(line))
    steps = np.diff(field.fractions(line, count)) * 0.5
    ratios = steps[1:] / steps[:-1]
    assert steps[0] == pytest.approx(HOLE, rel=0.15)
    assert np.all(np.abs(ratios - GROWTH) < 0.1)


def test_sizes_on_a_patch_are_within_20_percent_of_the_request(graded):
    lengths = _patch_edge_lengths(graded, "hole")
    assert np.all(np.abs(lengths / HOLE - 1) < 0.2), (lengths.min(), lengths.max())


def test_neighbouring_elements_keep_to_the_growth_limit(graded):
    ratios = _neighbour_size_ratios(graded.mesh)
    # The chords of the block structure carry the hole's counts out to the plate, which can
    # force a step somewhat past the limit where two chords meet; nearly all pairs keep it.
    assert np.percentile(ratios, 99) <= GROWTH * 1.1
    assert ratios.max() <= 1.6


def test_a_graded_mesh_has_no_inverted_element(graded):
    quality = graded.quality
    assert not quality.inverted.any()
    assert quality.summary()["scaled_jacobian_min"] > 0.5


def test_no_size_below_h_gives_the_mesh_of_today(plate):
    today = mesh(plate, method="ma", size=H)
    same = mesh(plate, method="ma", size=H, sizes={"hole": 2 * H}, growth=1.5)
    assert np.array_equal(today.mesh.points, same.mesh.points)
    assert np.array_equal(today.mesh.quads, same.mesh.quads)


def test_an_unknown_patch_is_refused_naming_the_patches(plate):
    with pytest.raises(OptionError, match=r"'holes' is not a patch .* plate, hole"):
        mesh(plate, method="ma", size=H, sizes={"holes": 0.1})


@pytest.mark.parametrize("growth", [1.0, 0.5, "x", True])
def test_a_growth_not_above_1_is_refused(plate, growth):
    with pytest.raises(OptionError, match="growth must be a number greater than 1"):
        mesh(plate, method="ma", size=H, sizes={"hole": 0.1}, growth=growth)


def test_cli_unknown_size_on_patch_is_exit_2_naming_the_patches(tmp_path, capsys):
    out = tmp_path / "m.vtu"
    code = main(["mesh", PLATE, "--size", "0.2", "--size-on", "holes=0.05", "-o", str(out)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "error: --size-on: 'holes' is not a patch of fig27_plate_with_hole; "
        "the patches are plate, hole"
    ]
    assert not out.exists()


def test_cli_size_on_grades_the_hole(tmp_path, capsys):
    out = tmp_path / "m.vtu"
    args = ["mesh", PLATE, "--method", "ma", "--size", "0.2", "--size-on", "hole=0.04"]
    assert main([*args, "--growth", "1.2", "-o", str(out)]) == 0
    graded = int(re.search(r"(\d+) quads", capsys.readouterr().out).group(1))
    assert graded > 2 * mesh(PLATE, method="ma", size=0.2).mesh.n_quads


def test_blockmeshdict_of_a_graded_mesh_has_edge_grading(graded, tmp_path):
    from quadblock.writers.openfoam import blockmeshdict_text, fractions_from_mesh

    fractions = fractions_from_mesh(graded.layout, graded.mesh, graded.intervals)
    text = blockmeshdict_text(graded.layout, graded.intervals, fractions=fractions)
    assert "edgeGrading" in text
    uniform = mesh(graded.domain, method="ma", size=H, smooth="none")
    text = blockmeshdict_text(uniform.layout, uniform.intervals)
    assert "edgeGrading" not in text


def _blockmesh_points(result, folder) -> np.ndarray:
    """The points blockMesh makes of the result's blockMeshDict, at z = 0: ``(n, 2)``."""
    from openfoam_tools import foam_environment
    from quadblock.writers.registry import write_mesh
    from test_openfoam import _FOAM_HEADER, CASE_FILES, _points

    env = foam_environment()
    system = folder / "system"
    system.mkdir()
    for name, body in CASE_FILES.items():
        (system / name).write_text(_FOAM_HEADER.format(name=name) + body)
    write_mesh(
        system / "blockMeshDict", result.mesh, layout=result.layout, intervals=result.intervals
    )
    run = subprocess.run(
        ["blockMesh", "-case", str(folder)], capture_output=True, text=True, env=env
    )
    assert run.returncode == 0, run.stdout + run.stderr
    points = _points(folder / "constant" / "polyMesh" / "points")
    return points[np.isclose(points[:, 2], 0.0)][:, :2]


@pytest.mark.slow
def test_blockmesh_rebuilds_the_graded_points(plate, tmp_path):
    result = mesh(plate, method="ma", size=H, sizes={"hole": HOLE}, smooth="none")
    bottom = _blockmesh_points(result, tmp_path)
    assert len(bottom) == result.mesh.n_points
    distance, _ = cKDTree(bottom).query(result.mesh.points)
    local = SizeField.of(plate, H, {"hole": HOLE}).at(result.mesh.points)
    # On the layout edges blockMesh spreads the nodes as the mesh does (a polyLine by its
    # chords, the curve by its arc length: 0.14 % of a cell at most); inside the blocks it
    # blends the graded edges its own way, not by the mesh's transfinite patch: 10 % of a cell.
    on_edges = np.unique(
        np.concatenate(
            [np.concatenate([g[0], g[-1], g[:, 0], g[:, -1]]) for g in result.mesh.block_nodes]
        )
    )
    assert np.max(distance[on_edges] / local[on_edges]) < 5e-3
    assert np.max(distance / local) < 0.15


@pytest.mark.slow
def test_blockmesh_rebuilds_the_boundary_of_a_smoothed_graded_mesh(graded, tmp_path):
    # The smoothing moved the boundary nodes along the curves (spread by the field): the
    # blockMeshDict grades every boundary edge as they are now.
    bottom = _blockmesh_points(graded, tmp_path)
    boundary = np.unique(graded.mesh.boundary_edges)
    distance, _ = cKDTree(bottom).query(graded.mesh.points[boundary])
    local = SizeField.of(graded.domain, H, {"hole": HOLE}).at(graded.mesh.points[boundary])
    assert np.max(distance / local) < 5e-3


def test_the_report_gives_the_aspect_ratio_per_zone(graded):
    zones = graded.report()["aspect_ratio_per_zone"]
    assert [z["block"] for z in zones] == list(range(graded.mesh.n_blocks))
    largest = max(z["max"] for z in zones)
    assert largest == pytest.approx(graded.quality.summary()["aspect_ratio_max"])
    assert all(1.0 <= z["mean"] <= z["max"] for z in zones)


def test_smoothing_keeps_the_grading_and_the_worst_element(plate):
    def hole_quads(result):
        m = result.mesh
        hole = m.patch_names.index("hole")
        nodes = np.unique(m.boundary_edges[m.boundary_patches == hole])
        touching = np.isin(m.quads, nodes).any(axis=1)
        return np.sqrt(signed_area(m.points, m.quads[touching])).mean()

    options = {"method": "ma", "size": H, "sizes": {"hole": HOLE}}
    mapped, smoothed = mesh(plate, smooth="none", **options), mesh(plate, **options)
    assert hole_quads(smoothed) == pytest.approx(hole_quads(mapped), rel=0.1)
    assert hole_quads(smoothed) < 1.5 * HOLE
    sj = [r.quality.summary()["scaled_jacobian_min"] for r in (mapped, smoothed)]
    assert sj[1] >= sj[0]


def test_each_region_takes_the_sizes_of_its_own_patches():
    from test_regions import PERCENT

    whole = mesh(PERCENT, method="ma", sizes={"hole1": 0.02})
    bar = mesh(PERCENT, method="ma", region=2)
    assert np.array_equal(whole.regions[1].mesh.points, bar.mesh.points)
    for k in (0, 2):
        ring = whole.regions[k]
        assert _patch_edge_lengths(ring, "hole1").max() < 0.02 * 1.2
    with pytest.raises(OptionError, match="'hole9' is not a patch of any region"):
        mesh(PERCENT, method="ma", sizes={"hole9": 0.02})
    # A region's own patch by its name in the combined mesh: that region's alone.
    first = mesh(PERCENT, method="ma", sizes={"region1_hole1": 0.02})
    assert np.array_equal(first.regions[0].mesh.points, whole.regions[0].mesh.points)
    assert np.array_equal(
        first.regions[2].mesh.points, mesh(PERCENT, method="ma", region=3).mesh.points
    )


def test_the_element_count_is_estimated_with_the_sizes(plate):
    from quadblock.options import estimated_elements

    field = SizeField.of(plate, H, {"hole": HOLE}, GROWTH)
    estimate = estimated_elements(plate, H, field)
    made = mesh(plate, method="ma", size=H, sizes={"hole": HOLE}).mesh.n_quads
    assert estimate > 2 * estimated_elements(plate, H)
    assert made / 2 < estimate < made * 1.5
    with pytest.raises(OptionError, match="with the sizes on patches"):
        mesh(plate, method="ma", size=H, sizes={"hole": 1e-4}, max_elements=10_000)


def test_plot3d_carries_the_graded_points(graded, tmp_path):
    from quadblock.writers.registry import write_mesh

    path = tmp_path / "graded.p3d"
    write_mesh(path, graded.mesh)
    numbers = np.array(path.read_text().split(), dtype=float)
    count = int(numbers[0])
    dims = numbers[1 : 1 + 2 * count].reshape(-1, 2).astype(int)
    values, start = numbers[1 + 2 * count :], 0
    for grid, (ni, nj) in zip(graded.mesh.block_nodes, dims, strict=True):
        xy = values[start : start + 2 * ni * nj].reshape(2, -1).T
        start += 2 * ni * nj
        assert np.array_equal(xy, graded.mesh.points[grid.ravel()])
    assert start == values.size  # every block, nothing else
