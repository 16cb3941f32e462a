"""Bands of wall-normal boundary layers on named patches (issue 14 part 2).

A ring of blocks round a circular hole and round an airfoil (sharp and blunt trailing edges):
the first cell and the growth ratio as asked along the whole wall, the mesh check passed, the
options checked before any work, and blockMesh rebuilding the layered points.
"""

from __future__ import annotations

import json
import math
import os
import re

import numpy as np
import pytest

from quadblock import LayerSpec
from quadblock.cli.main import main
from quadblock.errors import OptionError
from quadblock.layers import check_layers, geometric_fractions, layer_measures
from quadblock.meshing.validate import validate_mesh
from quadblock.pipeline import decompose, mesh
from quadblock.readers import read
from quadblock.readers.json_format import domains_from_dict

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")
CHANNEL = os.path.join(EXAMPLES, "naca0012_channel.json")
FIRST, RATIO, COUNT = 1e-4, 1.2, 8
AIRFOIL_LAYERS = {"airfoil": {"first": FIRST, "ratio": RATIO, "count": COUNT}}


_CIRCLE_HOLE = {
    "outer": [[-2, -2], [2, -2], [2, 2], [-2, 2]],
    "holes": [{"curves": [{"type": "circle", "center": [0, 0], "radius": 0.5}]}],
}


def _circle_hole():
    (domain,) = domains_from_dict(_CIRCLE_HOLE)
    return domain


def _naca_points(*, blunt: bool, n: int = 61) -> np.ndarray:
    """NACA 0012 in Selig order; the 4-digit formula's own open trailing edge when blunt."""
    beta = np.linspace(0.0, math.pi, n)
    x = 0.5 * (1 - np.cos(beta))
    last = -0.1015 if blunt else -0.1036
    y = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 + last * x**4)
    upper = np.column_stack([x, y])[::-1]
    lower = np.column_stack([x, -y])[1:]
    return np.concatenate([upper, lower])


@pytest.fixture(scope="module")
def ring():
    layers = {"hole1": {"first": 0.002, "ratio": 1.2, "count": 8}}
    return mesh(_circle_hole(), method="ma", size=0.4, layers=layers)


@pytest.fixture(scope="module")
def c_wall():
    (domain,) = read(CHANNEL)
    layers = {"bottom": {"first": 1e-3, "ratio": 1.2, "count": 8}}
    return mesh(domain, method="ma", size=0.3, sizes={"airfoil": 0.1}, layers=layers)


@pytest.fixture(scope="module")
def sharp():
    (domain,) = read(CHANNEL)
    return mesh(domain, method="ma", size=0.3, sizes={"airfoil": 0.05}, layers=AIRFOIL_LAYERS)


@pytest.fixture(scope="module")
def blunt(tmp_path_factory):
    path = tmp_path_factory.mktemp("blunt") / "naca0012_blunt.dat"
    rows = "\n".join(f"{x:.6f} {y:.6f}" for x, y in _naca_points(blunt=True))
    path.write_text("NACA 0012 blunt\n" + rows + "\n")
    (domain,) = read(path)
    return mesh(domain, method="ma", size=0.4, sizes={"airfoil": 0.05}, layers=AIRFOIL_LAYERS)


CASES = ("ring", "sharp", "blunt", "c_wall")


@pytest.mark.parametrize("case", CASES)
def test_first_cell_height_within_5_percent_along_the_whole_wall(case, request):
    result = request.getfixturevalue(case)
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.first_deviation < 0.05, measure.summary()


@pytest.mark.parametrize("case", CASES)
def test_growth_ratio_within_5_percent(case, request):
    result = request.getfixturevalue(case)
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.ratio_deviation < 0.05, measure.summary()


@pytest.mark.parametrize("case", CASES)
def test_no_inverted_element_and_the_mesh_check_passes(case, request):
    result = request.getfixturevalue(case)
    from quadblock.meshing.pipeline import layout_singularities

    assert result.quality.summary()["inverted"] == 0
    singular = layout_singularities(result.layout, result.mesh)
    validate_mesh(result.mesh, result.domain, singular, size=0.3)


def test_every_wall_node_is_on_a_layered_block(sharp):
    # The band covers the whole wall: every boundary edge of the airfoil is a band block's.
    m = sharp.mesh
    on_wall = m.boundary_edges[m.boundary_patches == m.patch_names.index("airfoil")]
    banded = np.zeros(m.n_points, dtype=bool)
    for band in sharp.layout.layers:
        for b in band.wall_blocks:
            banded[m.block_nodes[b][0]] = True
    assert banded[on_wall].all()


def test_a_sharp_trailing_edge_gets_two_fan_blocks(sharp):
    (band,) = sharp.layout.layers
    assert len(band.blocks) - len(band.wall_blocks) == 2


def test_a_blunt_trailing_edge_gets_one_fan_block_per_corner(blunt):
    (band,) = blunt.layout.layers
    corners = [c for c in blunt.domain.corners if c.loop == 1]
    assert [c.n for c in corners] == [3, 3]
    assert len(band.blocks) - len(band.wall_blocks) == 2


def test_a_c_on_a_channel_wall_ends_on_its_neighbours(c_wall):
    (band,) = c_wall.layout.layers
    assert band.blocks == band.wall_blocks
    ends = [c_wall.layout.edges[e] for e in band.normal_edges if c_wall.layout.edges[e].boundary]
    assert sorted(edge.patch for edge in ends) == ["inlet", "outlet"]
    # the end edges run up the inlet and the outlet, the band's thickness long
    spec = LayerSpec.of("bottom", first=1e-3, ratio=1.2, count=8)
    assert [edge.length for edge in ends] == pytest.approx([spec.thickness] * 2)


def test_a_ring_on_a_circle_hole_has_no_fan(ring):
    (band,) = ring.layout.layers
    assert band.blocks == band.wall_blocks and len(band.blocks) >= 4


def test_the_wall_normal_counts_are_the_layers(ring):
    (band,) = ring.layout.layers
    assert {int(ring.intervals[e]) for e in band.normal_edges} == {band.count}


def test_the_report_gives_the_layers_and_flags_their_zones(ring):
    report = ring.report()
    (layers,) = report["layers"]
    assert layers["patch"] == "hole1" and layers["first_deviation"] < 0.05
    (band,) = ring.layout.layers
    flagged = {z["block"] for z in report["aspect_ratio_per_zone"] if z.get("layers")}
    assert flagged == set(band.blocks)
    json.dumps(report)


def test_decompose_puts_the_band_round_the_rest():
    layers = [LayerSpec.of("hole1", first=0.002, ratio=1.2, count=8)]
    layout = decompose(_circle_hole(), "ma", 0.4, layers=layers)
    (band,) = layout.layers
    assert len(layout.blocks) > len(band.blocks)


def test_count_and_thickness_are_one_fact():
    spec = LayerSpec.of("w", first=1e-5, ratio=1.15, count=30)
    assert LayerSpec.of("w", first=1e-5, ratio=1.15, thickness=spec.thickness) == spec
    assert spec.thickness == pytest.approx(1e-5 * (1.15**30 - 1) / 0.15)


def test_geometric_fractions_keep_the_first_cell_on_a_longer_edge():
    f = geometric_fractions(2.0, 0.01, 20) * 2.0
    steps = np.diff(f)
    assert steps[0] == pytest.approx(0.01) and np.allclose(
        steps[1:] / steps[:-1], steps[1] / steps[0]
    )


@pytest.mark.parametrize(
    "layers, words",
    [
        ({"w": {"first": 0, "ratio": 1.2, "count": 3}}, "first must be a positive number"),
        ({"w": {"first": 1e-3, "ratio": 0.9, "count": 3}}, "ratio must be a number of at least 1"),
        ({"w": {"first": 1e-3, "ratio": 1.2}}, "one of count and thickness"),
        ({"w": {"first": 1e-3, "ratio": 1.2, "count": 3, "thickness": 1}}, "one of count"),
        ({"w": {"first": 1e-3, "ratio": 1.2, "count": 2.5}}, "count must be a whole number"),
        (["w:first=1e-3,ratio=1.2,layers=3"], "is not one of"),
    ],
)
def test_a_bad_spec_is_refused_naming_it(layers, words):
    with pytest.raises(OptionError, match=words):
        check_layers(layers)


def test_an_unknown_patch_is_refused_before_any_work():
    with pytest.raises(OptionError, match="'wing' is not a patch"):
        mesh(_circle_hole(), layers={"wing": {"first": 1e-3, "ratio": 1.2, "count": 3}})


def test_a_c_on_a_curve_at_90_deg_to_it_is_refused_naming_it():
    # A half disc: its floor meets the arc at 90 deg, where a C's end would run along a curve.
    (half_disc,) = domains_from_dict(
        {
            "outer": {
                "curves": [
                    {"type": "line", "points": [[-1, 0], [1, 0]], "name": "floor"},
                    {
                        "type": "arc",
                        "center": [0, 0],
                        "radius": 1,
                        "start_deg": 0,
                        "sweep_deg": 180,
                        "name": "dome",
                    },
                ]
            }
        }
    )
    with pytest.raises(OptionError, match=r"ends on lines at 30 to 135 deg .*arc 2 .*90\.0 deg"):
        mesh(half_disc, layers={"floor": {"first": 1e-3, "ratio": 1.2, "count": 3}})


def test_a_band_with_no_room_for_one_layer_is_refused_naming_the_clearance():
    # The circle is 1.5 from the square: a first cell of 1 leaves no room.
    with pytest.raises(OptionError, match=r"clearance 1\.5 to the nearest other wall near"):
        mesh(_circle_hole(), layers={"hole1": {"first": 1.0, "ratio": 1.0, "count": 2}})


def test_a_band_whose_count_of_first_cells_does_not_fit_loses_layers_with_a_warning():
    from quadblock.errors import QuadblockWarning
    from quadblock.layout.band import banded_domain

    # Four first cells of 0.2 do not fit in half the clearance of 1.5 (so no thinning keeps
    # them): 0.2 + 0.4 holds two of the four layers.
    spec = LayerSpec.of("hole1", first=0.2, ratio=2.0, count=4)
    with pytest.warns(QuadblockWarning, match=r"room for 2 of the 4 layers asked \(0\.6 thick"):
        (ring,) = banded_domain(_circle_hole(), [spec]).rings
    assert ring.spec.count == 2


def test_cli_prints_the_warning_of_a_band_that_lost_layers(tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(_CIRCLE_HOLE))
    out = tmp_path / "out.vtu"
    args = ["mesh", str(source), "--method", "ma", "--size", "0.5", "-o", str(out), "-q"]
    code = main([*args, "--layers", "hole1:first=0.2,ratio=2,count=4"])
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert code == 0 and re.fullmatch(
        r"warning: layers on hole1: the clearance 1\.5 to the nearest other wall near \(0\.5, "
        r"[^)]+\) leaves room for 2 of the 4 layers asked \(0\.6 thick, not 3\)",
        line,
    ), line


@pytest.mark.parametrize(
    "value",
    [
        "hole1:first=-1,ratio=1.2,count=3",
        "hole1:first=1e-3,ratio=1.2",
        "wing:first=1e-3,ratio=1.2,count=3",
        "hole1first=1e-3",
    ],
)
def test_cli_bad_layers_are_exit_2_one_line_and_no_file(value, tmp_path, capsys):
    source = tmp_path / "plate.json"
    source.write_text(json.dumps(_CIRCLE_HOLE))
    out = tmp_path / "out.vtu"
    code = main(["mesh", str(source), "--layers", value, "-o", str(out), "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--layers" in err[0], err
    assert not out.exists()


def rebuilt_distances(result, tmp_path) -> np.ndarray:
    """How far each node of ``result``'s mesh is from the nearest point of the mesh that
    blockMesh rebuilds from its blockMeshDict: ``(n_points,)``."""
    from scipy.spatial import cKDTree

    from openfoam_tools import foam_environment, rebuilt_by_blockmesh
    from quadblock.writers.registry import write_mesh
    from test_openfoam import _points

    env = foam_environment()
    direct = tmp_path / "direct"
    write_mesh(direct / "case.foam", result.mesh, layout=result.layout, intervals=result.intervals)
    rebuilt, _ = rebuilt_by_blockmesh(direct, env)
    points = _points(rebuilt / "constant" / "polyMesh" / "points")
    bottom = points[np.isclose(points[:, 2], 0.0)][:, :2]
    assert len(bottom) == result.mesh.n_points
    return cKDTree(bottom).query(result.mesh.points)[0]


def rebuilt_band_edges(result, tmp_path) -> np.ndarray:
    """:func:`rebuilt_distances`, checking that blockMesh grades every band block's edges as
    the mesh does (within a hundredth of the first cell)."""
    distance = rebuilt_distances(result, tmp_path)
    for band in result.layout.layers:
        for b in band.blocks:
            grid = result.mesh.block_nodes[b]
            sides = np.concatenate([grid[0], grid[-1], grid[:, 0], grid[:, -1]])
            assert np.max(distance[sides]) < 0.01 * band.first, b
    return distance


@pytest.mark.slow
def test_blockmesh_rebuilds_the_layered_points(tmp_path):
    layers = {"hole1": {"first": 0.002, "ratio": 1.2, "count": 8}}
    result = mesh(_circle_hole(), method="ma", size=0.4, layers=layers, smooth="none")
    distance = rebuilt_distances(result, tmp_path)
    (band,) = result.layout.layers
    # On the band's block edges blockMesh grades as the mesh does: within a hundredth of the
    # first cell. Inside a curved block it blends its own way, not along straight columns:
    # within 15 % of the wall-normal cell there (as the graded blocks of test_sizing).
    for b in band.blocks:
        grid = result.mesh.block_nodes[b]
        sides = np.concatenate([grid[0], grid[-1], grid[:, 0], grid[:, -1]])
        assert np.max(distance[sides]) < 0.01 * band.first
        points = result.mesh.points[grid]
        step = np.linalg.norm(np.diff(points, axis=0), axis=2)[:-1, 1:-1]
        assert np.max(distance[grid[1:-1, 1:-1]] / step) < 0.15


def test_the_layers_are_checked_and_the_band_built_once_per_mesh_call(monkeypatch):
    import quadblock.options
    import quadblock.pipeline

    calls = {"check": 0, "band": 0}

    def counted(name, module, key):
        inner = getattr(module, name)

        def wrapper(*args, **kwargs):
            calls[key] += bool(args and args[0] is not None) if key == "check" else 1
            return inner(*args, **kwargs)

        monkeypatch.setattr(module, name, wrapper)

    counted("check_layers", quadblock.pipeline, "check")
    counted("check_layers", quadblock.options, "check")
    counted("banded_domain", quadblock.pipeline, "band")
    layers = {"hole1": {"first": 0.002, "ratio": 1.2, "count": 8}}
    mesh(_circle_hole(), method="auto", size=0.5, layers=layers)  # both methods
    assert calls == {"check": 1, "band": 1}


def test_a_thin_ring_on_a_circle_keeps_its_first_cell_and_ratio():
    # 3 layers, 0.0036 thick: the offset's edges sampled at the domain's tolerance (0.0017)
    # sagged by half the band, and the first cells came out 33 % thin.
    layers = {"hole1": {"first": 1e-3, "ratio": 1.2, "count": 3}}
    result = mesh(_circle_hole(), method="ma", size=0.25, layers=layers)
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.first_deviation < 0.05 and measure.ratio_deviation < 0.05, measure.summary()


def test_a_fallback_made_again_finer_keeps_the_layers(monkeypatch):
    # The fallback of a layered domain whose mesh fails at h is made again at the finer sizes
    # of FALLBACK_FINER; that remake once laid out the whole domain without the band, and the
    # mesh came out with no layers and no warning.
    import quadblock.meshing.pipeline as meshing
    from quadblock.errors import AttemptError
    from quadblock.layout.band import banded_domain
    from quadblock.layout.fallback import fallback_layout
    from quadblock.pipeline import _mesh_attempt
    from quadblock.sizing import SizeField

    spec = LayerSpec("hole1", first=0.01, ratio=1.2, count=4)
    band = banded_domain(_circle_hole(), [spec])
    layout = band.layout(fallback_layout(band.rest, 0.4, method="ma"))
    real, calls = meshing.mesh_layout, []

    def failing_at_h(lay, size, **kw):
        calls.append(size)
        if size == 0.4:  # smoothed and unsmoothed at h: the fold that sends it finer
            raise AttemptError("a block folds")
        return real(lay, size, **kw)

    monkeypatch.setattr(meshing, "mesh_layout", failing_at_h)
    field = SizeField.of(band.domain, 0.4, None, 1.2)
    again, result = _mesh_attempt(layout, field, smooth="laplace", intervals=None, band=band)
    assert calls[:2] == [0.4, 0.4] and calls[2] < 0.4
    assert again.layers and "made again" in again.notes[-1]
    (measure,) = layer_measures(result.mesh, again)
    assert measure.count == 4
    assert 0.95 * 0.01 < measure.first_min <= measure.first_max < 1.05 * 0.01
