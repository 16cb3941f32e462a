"""validate_mesh catches what breaks the paper's claims, each with a message that says where."""

from dataclasses import replace

import numpy as np
import pytest

from canonical import SQUARE
from layouts import (
    annulus_layout,
    manual_layout,
    plate_with_hole_layout,
    project_to_boundary,
    square_1_layout,
    square_2x2_layout,
    triangle_layout,
)
from quadblock.errors import MeshCheckError
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.model import QuadMesh
from quadblock.meshing.transfinite import transfinite_mesh
from quadblock.meshing.validate import (
    boundary_segment_area,
    mesh_area,
    validate_mesh,
)
from quadblock.quality import corner_jacobians, signed_area


def tfi(hand, h):
    return transfinite_mesh(hand.layout, assign_intervals(hand.layout, h))


def with_curves(domain, points, quads) -> QuadMesh:
    """A mesh from raw points and quads, boundary found from the quads, curves by projection."""
    points = np.asarray(points, dtype=float)
    quads = np.asarray(quads)
    a, b = quads.ravel(), np.roll(quads, -1, axis=1).ravel()
    directed = set(zip(a.tolist(), b.tolist(), strict=True))
    boundary = [(u, v) for u, v in directed if (v, u) not in directed]
    curve = np.full((len(points), 2), -1)
    param = np.full(len(points), np.nan)
    for v in {u for edge in boundary for u in edge}:
        loop, c, t = project_to_boundary(domain, points[v], 1e-9)
        curve[v], param[v] = (loop, c), t
    return QuadMesh(
        points,
        quads,
        np.zeros(len(quads), int),
        boundary_edges=np.array(boundary),
        boundary_patches=np.zeros(len(boundary), int),
        patch_names=("outer",),
        node_curve=curve,
        node_param=param,
    )


def test_a_valid_mesh_passes():
    hand = plate_with_hole_layout()
    validate_mesh(tfi(hand, 0.2), hand.domain, hand.singularities)


def test_a_flipped_quad_is_caught():
    hand = square_1_layout()
    mesh = tfi(hand, 0.25)
    quads = mesh.quads.copy()
    quads[5] = quads[5, ::-1]
    with pytest.raises(MeshCheckError, match=r"'orientation' failed: quad 5 at \(0\.375, 0\.375\)"):
        validate_mesh(replace(mesh, quads=quads), hand.domain)


def test_a_clockwise_mesh_is_caught_though_its_jacobian_looks_perfect():
    hand = square_1_layout()
    mesh = tfi(hand, 0.25)
    flipped = replace(mesh, quads=mesh.quads[:, ::-1], boundary_edges=mesh.boundary_edges[:, ::-1])
    # |J| / (|e1| |e2|) is 1 at every corner of these squares, but they run clockwise.
    cross = corner_jacobians(flipped.points, flipped.quads)
    assert np.allclose(np.abs(cross), 0.0625)
    with pytest.raises(MeshCheckError, match=r"quad 0 at .* is clockwise"):
        validate_mesh(flipped, hand.domain)


def test_an_inverted_corner_is_caught():
    hand = square_1_layout()
    mesh = tfi(hand, 0.25)
    points = mesh.points.copy()
    node = int(mesh.block_nodes[0][1, 1])  # interior node at (0.25, 0.25)
    points[node] = (0.55, 0.55)  # beyond the opposite corner of its quad at (0.5, 0.5)
    with pytest.raises(MeshCheckError, match=r"'orientation' failed: quad .* is inverted at its"):
        validate_mesh(replace(mesh, points=points), hand.domain)


def test_duplicate_nodes_on_a_shared_side_are_caught():
    """Two blocks that do not share the nodes of their common side: not conforming."""
    hand = square_2x2_layout()
    mesh = tfi(hand, 0.25)
    grid = mesh.block_nodes[1]  # the block [0.5, 1] x [0, 0.5]; its side i = 0 is shared
    shared = grid[1:-1, 0]  # the side's nodes strictly between its ends
    copies = np.arange(mesh.n_points, mesh.n_points + shared.size)
    points = np.vstack([mesh.points, mesh.points[shared]])
    quads = mesh.quads.copy()
    mine = mesh.block_ids == 1
    remap = np.arange(mesh.n_points)
    remap[shared] = copies
    quads[mine] = remap[quads[mine]]
    broken = replace(
        mesh,
        points=points,
        quads=quads,
        node_curve=np.vstack([mesh.node_curve, np.full((shared.size, 2), -1)]),
        node_param=np.concatenate([mesh.node_param, np.full(shared.size, np.nan)]),
    )
    with pytest.raises(
        MeshCheckError,
        match=r"'conforming' failed: .* has a quad on one side only but is not on the domain",
    ):
        validate_mesh(broken, hand.domain)


def test_a_corner_with_the_wrong_number_of_elements_is_caught():
    """Three quads around a valence-3 node at the centre: corner (0, 1) gets two."""
    domain = SQUARE.domain()
    points = [(0, 0), (0.5, 0), (1, 0), (1, 0.5), (1, 1), (0, 1), (0.5, 0.5)]
    quads = [[1, 2, 3, 6], [6, 3, 4, 5], [0, 1, 6, 5]]
    mesh = with_curves(domain, points, quads)
    with pytest.raises(
        MeshCheckError,
        match=r"'eq\. \(3\)' failed: the corner at \(0, 1\) \(90\.0°\), node 5, has 2 elements; "
        r"eq\. \(3\) asks 1",
    ):
        validate_mesh(mesh, domain)


def test_a_node_off_the_boundary_is_caught():
    hand = annulus_layout()
    mesh = tfi(hand, 0.25)
    points = mesh.points.copy()
    node = int(np.flatnonzero(mesh.node_curve[:, 0] == 1)[3])
    points[node] *= 1.001  # off the hole's circle, outwards
    with pytest.raises(MeshCheckError, match=r"'geometry' failed: boundary node .* off its curve"):
        validate_mesh(replace(mesh, points=points), hand.domain)


def test_boundary_edges_must_match_the_quads():
    hand = square_1_layout()
    mesh = tfi(hand, 0.25)
    with pytest.raises(MeshCheckError, match="is not in boundary_edges"):
        validate_mesh(replace(mesh, boundary_edges=mesh.boundary_edges[1:]), hand.domain)


def test_singularities_must_be_where_the_layout_says():
    hand = triangle_layout()
    mesh = tfi(hand, 0.2)
    validate_mesh(mesh, hand.domain, hand.singularities)
    with pytest.raises(MeshCheckError, match="valence 3 but is not at a singularity"):
        validate_mesh(mesh, hand.domain, [])
    ((x, y, _),) = hand.singularities
    with pytest.raises(MeshCheckError, match=r"has index \+1 but node .* has valence 3"):
        validate_mesh(mesh, hand.domain, [(x, y, +1)])
    with pytest.raises(MeshCheckError, match="no irregular interior node at the singularity"):
        validate_mesh(mesh, hand.domain, [(x, y, -1), (0.1, 0.2, 1)])


def test_the_net_singularity_number_must_be_eq_1s():
    """The plate with an O-grid that reaches the long sides: 3 blocks meet at 4 smooth boundary
    points, every corner has its one element, and the four singularities eq. (1) asks (+4)
    are missing from the interior."""
    import math

    from canonical import PLATE_WITH_HOLE

    domain = PLATE_WITH_HOLE.domain()
    d = 0.5 * math.sqrt(0.5)
    hole = [(2 + d, 1 - d), (2 + d, 1 + d), (2 - d, 1 + d), (2 - d, 1 - d)]
    square = [(3, 0), (3, 2), (1, 2), (1, 0)]
    frame = [(4, 0), (4, 2), (0, 2), (0, 0)]
    ogrid = [[k, 4 + k, 4 + (k + 1) % 4, (k + 1) % 4] for k in range(4)]
    blocks = [*ogrid, [4, 8, 9, 5], [7, 6, 10, 11]]
    layout = manual_layout(domain, hole + square + frame, blocks)
    mesh = transfinite_mesh(layout, assign_intervals(layout, 0.2))
    with pytest.raises(
        MeshCheckError,
        match=r"'eq\. \(1\)' failed: interior valences sum to \+0 .* N_R = \+4; irregular "
        "nodes: none",
    ):
        validate_mesh(mesh, domain)


def test_areas():
    hand = plate_with_hole_layout()
    mesh = tfi(hand, 0.1)
    assert signed_area(mesh.points, mesh.quads).min() > 0
    # Chords cut the circle short: the mesh is a little larger than the plate minus the disc.
    assert mesh_area(mesh) > hand.domain.area
    assert mesh_area(mesh) == pytest.approx(hand.domain.area, rel=1e-3)
    segments = boundary_segment_area(mesh, hand.domain)
    assert segments < 0
    assert mesh_area(mesh) + segments == pytest.approx(hand.domain.area, rel=1e-12)


def test_a_mesh_without_curve_data_is_refused():
    hand = square_1_layout()
    mesh = replace(tfi(hand, 0.5), node_curve=None, node_param=None)
    with pytest.raises(MeshCheckError, match="no node_curve"):
        validate_mesh(mesh, hand.domain)
