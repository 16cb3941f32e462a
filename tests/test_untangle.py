"""Winslow untangling of folded transfinite blocks: folds go, sides and good blocks stay."""

from pathlib import Path

import numpy as np
import pytest

import quadblock
from layouts import HAND_LAYOUTS, manual_layout
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.model import QuadMesh
from quadblock.meshing.pipeline import mesh_layout
from quadblock.meshing.transfinite import transfinite_mesh
from quadblock.meshing.untangle import (
    WinslowSettings,
    folded_blocks,
    grid_corner_cross,
    grid_quads,
    minimised_winslow,
    untangle_grid,
    untangled,
    winslow,
)
from quadblock.meshing.validate import validate_mesh
from quadblock.quality import corner_jacobians, scaled_jacobian
from quadblock.readers.json_format import domains_from_dict

CORPUS = Path(__file__).parent / "corpus"


def s_band(outer: float, *, foot: bool = False):
    """An S-shaped band: two half annuli of radii 1 and ``outer``, the second one turned over.

    The upper half annulus about the origin runs on into the lower one about
    ``(1 + outer, 0)``, so each long side of the band is the inner arc of one half and the
    outer arc of the other. Meshed as ONE block, the sides' nodes (even by arc length) drift
    apart along the band and the transfinite interpolation folds at the inner arcs. With
    ``foot``, a 1-high rectangle hangs below the band's left end as a second block.

    Returns
    -------
    BlockLayout
    """
    r, c = float(outer), [1.0 + outer, 0.0]
    start = [{"type": "line", "points": [[-r, 0], [-1, 0]]}]
    if foot:
        start = [
            {"type": "line", "points": [[-r, -1], [-1, -1]]},
            {"type": "line", "points": [[-1, -1], [-1, 0]]},
        ]
    curves = [
        *start,
        {"type": "arc", "center": [0, 0], "radius": 1, "start_deg": 180, "sweep_deg": -180},
        {"type": "arc", "center": c, "radius": r, "start_deg": 180, "sweep_deg": 180},
        {"type": "line", "points": [[1 + 2 * r, 0], [2 + r, 0]]},
        {"type": "arc", "center": c, "radius": 1, "start_deg": 0, "sweep_deg": -180},
        {"type": "arc", "center": [0, 0], "radius": r, "start_deg": 0, "sweep_deg": 180},
    ]
    if foot:
        curves.append({"type": "line", "points": [[-r, 0], [-r, -1]]})
    (domain,) = domains_from_dict({"outer": {"curves": curves}})
    points = [(-r, 0), (-1, 0), (1 + 2 * r, 0), (2 + r, 0)]
    blocks = [[0, 1, 2, 3]]
    if foot:
        points += [(-r, -1), (-1, -1)]
        blocks.append([4, 5, 1, 0])
    return manual_layout(domain, points, blocks)


def inverted(mesh: QuadMesh) -> np.ndarray:
    """Quads that the orientation check of validate_mesh rejects."""
    return (corner_jacobians(mesh.points, mesh.quads) <= 0).any(axis=1)


def min_scaled_jacobian(mesh: QuadMesh) -> float:
    p = mesh.points
    return float(scaled_jacobian(p, mesh.quads).min())


#: (outer radius, h): the band's TFI folds in each, and each has 2 or more interior rows.
BANDS = [(1.5, 0.125), (2.0, 0.25), (3.0, 0.5), (3.0, 0.25), (4.0, 0.375)]


@pytest.mark.parametrize(("outer", "h"), BANDS)
def test_s_band_folds_under_tfi_and_untangles(outer, h):
    layout = s_band(outer)
    tfi = transfinite_mesh(layout, assign_intervals(layout, h))
    assert inverted(tfi).any()
    assert folded_blocks(tfi).tolist() == [0]
    fixed = untangled(tfi)
    assert not inverted(fixed).any()
    assert folded_blocks(fixed).size == 0
    # Only interior nodes of the block moved; the boundary stays where it was, on its curves.
    grid = tfi.block_nodes[0]
    sides = np.ones(grid.shape, dtype=bool)
    sides[1:-1, 1:-1] = False
    assert np.array_equal(fixed.points[grid[sides]], tfi.points[grid[sides]])
    assert not np.array_equal(fixed.points[grid[1:-1, 1:-1]], tfi.points[grid[1:-1, 1:-1]])
    assert np.array_equal(fixed.quads, tfi.quads)
    assert np.array_equal(fixed.node_curve, tfi.node_curve)
    assert np.array_equal(fixed.node_param, tfi.node_param, equal_nan=True)
    validate_mesh(fixed, layout.domain)


@pytest.mark.parametrize(("outer", "h"), BANDS)
def test_s_band_meshes_end_to_end(outer, h):
    layout = s_band(outer)
    result = mesh_layout(layout, h)  # validated inside
    assert min_scaled_jacobian(result.mesh) > 0.1


def test_untangle_grid_keeps_the_sides_exactly():
    layout = s_band(3.0)
    tfi = transfinite_mesh(layout, assign_intervals(layout, 0.25))
    grid = tfi.points[tfi.block_nodes[0]]
    assert grid_corner_cross(grid).min() < 0
    out = untangle_grid(grid)
    assert out is not None and out.shape == grid.shape
    assert grid_corner_cross(out).min() > 0
    for side in (np.s_[0], np.s_[-1], np.s_[:, 0], np.s_[:, -1]):
        assert np.array_equal(out[side], grid[side])


@pytest.mark.parametrize(("scale", "shift"), [(1e-3, (0.0, 0.0)), (1e4, (5e6, -2e6))])
def test_untangling_works_in_any_units_and_place(scale, shift):
    layout = s_band(3.0)
    tfi = transfinite_mesh(layout, assign_intervals(layout, 0.25))
    grid = scale * tfi.points[tfi.block_nodes[0]] + shift
    out = untangle_grid(grid)
    assert out is not None
    assert grid_corner_cross(out).min() > 0
    assert np.array_equal(out[0], grid[0]) and np.array_equal(out[:, -1], grid[:, -1])


def test_only_the_folded_block_moves_and_shared_nodes_stay():
    layout = s_band(3.0, foot=True)
    h = 0.25
    tfi = transfinite_mesh(layout, assign_intervals(layout, h))
    assert folded_blocks(tfi).tolist() == [0]
    fixed = untangled(tfi)
    moved = np.flatnonzero((fixed.points != tfi.points).any(axis=1))
    band, foot = tfi.block_nodes
    assert np.isin(moved, band[1:-1, 1:-1]).all()
    # The edge the two blocks share is a side of both: its nodes are where they were.
    shared = np.intersect1d(band, foot)
    assert shared.size == foot.shape[1]
    assert np.array_equal(fixed.points[shared], tfi.points[shared])
    assert np.array_equal(fixed.points[foot], tfi.points[foot])
    result = mesh_layout(layout, h)  # validated inside
    assert min_scaled_jacobian(result.mesh) > 0


@pytest.fixture(scope="module", params=HAND_LAYOUTS, ids=lambda f: f.__name__)
def hand(request):
    return request.param()


@pytest.mark.parametrize("h", [0.3, 0.1])
def test_blocks_that_do_not_fold_keep_their_tfi(hand, h):
    tfi = transfinite_mesh(hand.layout, assign_intervals(hand.layout, h))
    assert folded_blocks(tfi).size == 0
    assert untangled(tfi) is tfi


def test_folded_blocks_agrees_with_the_orientation_check():
    rng = np.random.default_rng(7)
    for _ in range(50):
        nj, ni = rng.integers(1, 6, size=2)
        jj, ii = np.indices((nj + 1, ni + 1), dtype=float)
        grid = np.stack([ii, jj], axis=-1) + rng.normal(0.0, 0.3, (nj + 1, ni + 1, 2))
        ids = np.arange(grid.size // 2).reshape(nj + 1, ni + 1)
        quads = np.stack([ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]], axis=-1).reshape(
            -1, 4
        )
        mesh = QuadMesh(grid.reshape(-1, 2), quads, np.zeros(len(quads)), block_nodes=(ids,))
        cross = corner_jacobians(mesh.points, mesh.quads)
        assert folded_blocks(mesh).size == int((cross <= 0).any())


def test_a_fold_of_the_sides_is_left_as_it_is():
    # The corner quad's angle at the block corner is made of two side edges: reflex here, so
    # no interior node can unfold it; the block keeps its nodes and validation reports it.
    jj, ii = np.indices((5, 5), dtype=float)
    grid = np.stack([ii, jj], axis=-1) / 4.0
    grid[0, 1] = (-0.1, 0.1)
    assert untangle_grid(grid) is None
    ids = np.arange(25).reshape(5, 5)
    quads = np.stack([ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]], -1).reshape(-1, 4)
    mesh = QuadMesh(grid.reshape(-1, 2), quads, np.zeros(16), block_nodes=(ids,))
    assert untangled(mesh) is mesh


def test_a_block_with_no_interior_node_is_left_as_it_is():
    jj, ii = np.indices((4, 2), dtype=float)
    grid = np.stack([ii, jj], axis=-1)
    grid[1, 1] = (-1.0, 1.0)
    assert grid_corner_cross(grid).min() < 0
    assert untangle_grid(grid) is None


def test_glyph_s_meshes():
    (domain,) = quadblock.read(CORPUS / "glyph_S.json")
    h = domain.tolerance.diagonal / 30.0
    result = quadblock.mesh(CORPUS / "glyph_S.json", method="ma", size=h)  # validated inside
    assert len(result.quads) > 0
    assert result.quality.scaled_jacobian.min() > 0.1


@pytest.mark.parametrize(("delta", "orthogonality"), [(1e-3, 0.0), (0.3, 0.0), (1e-3, 64.0)])
def test_winslow_gradient_matches_finite_differences(delta, orthogonality):
    rng = np.random.default_rng(3)
    points = np.stack(np.meshgrid(np.arange(5.0), np.arange(4.0)), -1).reshape(-1, 2)
    points += rng.normal(0.0, 0.15, points.shape)
    quads = grid_quads((4, 5))
    _, gradient = winslow(points, quads, delta, orthogonality)
    step = 1e-6
    numeric = np.empty_like(gradient)
    for k in np.ndindex(points.shape):
        plus, minus = points.copy(), points.copy()
        plus[k] += step
        minus[k] -= step
        numeric[k] = (
            winslow(plus, quads, delta, orthogonality)[0]
            - winslow(minus, quads, delta, orthogonality)[0]
        ) / (2 * step)
    assert np.allclose(gradient, numeric, rtol=1e-6, atol=1e-6 * np.abs(gradient).max())


def test_winslow_of_a_square_grid_is_two_per_corner():
    points = np.stack(np.meshgrid(np.arange(3.0), np.arange(3.0)), -1).reshape(-1, 2)
    value, gradient = winslow(points, grid_quads((3, 3)), 1e-12, 64.0)
    assert value == pytest.approx(2.0 * 4 * 4)
    assert np.abs(gradient[4]).max() < 1e-9  # the middle node is where the minimum has it


def test_minimised_winslow_moves_only_the_free_nodes():
    points = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0)), -1).reshape(-1, 2)
    free = np.zeros(16, dtype=bool)
    free[[5, 6, 9, 10]] = True
    skewed = points.copy()
    skewed[free] += (0.3, 0.2)
    out = minimised_winslow(skewed, grid_quads((4, 4)), free, WinslowSettings())
    assert np.array_equal(out[~free], skewed[~free])
    assert np.allclose(out[free], points[free], atol=1e-4)
