"""The fallback decomposition (quadblock.layout.fallback): it meshes what the methods cannot.

On every canonical and paper shape and on real corpus outlines, the pillowed midpoint
subdivision must give a layout that passes the layout validation and a mesh that passes the
mesh validation (all-quad, conforming, counter-clockwise, eq. 3 at every corner, eq. 1), with
the boundary ring's eq.-3 counts at every corner. When the method fails, the pipeline uses it
and says so in the report and the notes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import quadblock
from canonical import ANNULUS, CANONICAL, PLATE_WITH_HOLE, SQUARE
from generated import shape
from paper_shapes import PAPER_SHAPES
from quadblock.errors import AttemptError, InvalidGeometryError
from quadblock.layout import fallback_attempt
from quadblock.layout.fallback import fallback_layout
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.pipeline import mesh_layout
from quadblock.readers.json_format import domains_from_dict

CORPUS = Path(__file__).parent / "corpus"
REAL = ["glyph_Q.json", "glyph_ampersand.json", "part_gear.dxf", "naca4415_channel_bezier.json"]


def _check(domain, size):
    layout, intervals = fallback_attempt(
        domain, size, method="ma", reason="testing", assign=assign_intervals
    )
    result = mesh_layout(layout, size, intervals=intervals)  # validates the mesh
    assert layout.method == "ma+fallback"
    assert layout.notes[0].startswith("fallback decomposition used")
    valence = np.bincount(result.mesh.quads.ravel(), minlength=result.mesh.n_points)
    for corner in domain.corners:
        node = np.argmin(np.linalg.norm(result.mesh.points - corner.point, axis=1))
        assert valence[node] == corner.n
    return layout, result


@pytest.mark.parametrize("shape", [*CANONICAL, *PAPER_SHAPES], ids=lambda s: s.name)
def test_every_canonical_and_paper_shape(shape):
    domain = shape.domain()
    _check(domain, domain.tolerance.diagonal / 20)


@pytest.mark.parametrize("name", REAL)
def test_real_outlines(name):
    (domain,) = quadblock.read(CORPUS / name)[:1]
    _check(domain, domain.tolerance.diagonal / 30)


def test_every_block_is_four_sided_and_the_blocks_tile_the_domain():
    domain = PLATE_WITH_HOLE.domain()
    layout = fallback_layout(domain, 0.2, method="offset")
    from quadblock.layout.validate import block_polygon

    areas = [abs(_area(block_polygon(layout, b))) for b in range(len(layout.blocks))]
    assert sum(areas) == pytest.approx(domain.area, rel=2e-3)
    assert all(len(block.sides) == 4 for block in layout.blocks)


def _area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def test_a_hole_without_corners_gets_two_elements_at_every_boundary_node():
    """The reason for the ring: a bare midpoint subdivision cannot do this on a circle."""
    domain = ANNULUS.domain()
    _, result = _check(domain, 0.15)
    mesh = result.mesh
    valence = np.bincount(mesh.quads.ravel(), minlength=mesh.n_points)
    assert set(valence[np.unique(mesh.boundary_edges)]) == {2}


def test_the_pipeline_falls_back_when_the_singularities_cannot_be_located(monkeypatch):
    import quadblock.singularities as singularities

    def fails(domain, method, size):
        raise AttemptError("offset: still offsetting after 300 steps")

    monkeypatch.setattr(singularities, "locate_singularities", fails)
    result = quadblock.mesh(SQUARE.domain(), method="offset", size=0.2)
    report = result.report()
    assert report["fallback"] and report["singularities"] == []
    assert "the singularities could not be located: offset: still" in " ".join(report["notes"])
    assert report["mesh_singular_nodes"]  # the fallback's own irregular nodes


def test_the_mesh_singular_nodes_are_reported_beside_the_located_set():
    report = quadblock.mesh(PLATE_WITH_HOLE.domain(), method="ma").report()
    assert report["fallback"] is False
    assert sorted(n["valence"] for n in report["mesh_singular_nodes"]) == [5, 5, 5, 5]


def _slot_with_a_tip(tilt_deg: float) -> dict:
    """A C-shaped plate whose slot ends in a tip between the line y = 2 and an arc leaving the
    tip ``tilt_deg`` off the line's direction (+1: a 359 deg corner, the arc curving away)."""
    tip, radius, sweep = np.array([1.0, 2.0]), 2.0, 60.0
    tilt = np.radians(tilt_deg)
    centre = tip + radius * np.array([-np.sin(tilt), np.cos(tilt)])
    start = -90.0 + tilt_deg
    end = centre + radius * np.array(
        [np.cos(np.radians(start + sweep)), np.sin(np.radians(start + sweep))]
    )
    arc = {"type": "arc", "center": centre.tolist(), "radius": radius}
    arc |= {"start_deg": start, "sweep_deg": sweep}
    lines = [[[-1, 0], [4, 0]], [[4, 0], [4, 2]], [[4, 2], [1, 2]]]
    after = [[end.tolist(), [4, 4]], [[4, 4], [-1, 4]], [[-1, 4], [-1, 0]]]
    curves = [{"type": "line", "points": p} for p in lines]
    curves += [arc] + [{"type": "line", "points": p} for p in after]
    return {"outer": {"curves": curves}}


def test_a_359_degree_tip_between_a_line_and_an_arc_meshes():
    (domain,) = domains_from_dict(_slot_with_a_tip(1.0))
    assert max(c.angle_deg for c in domain.corners) == pytest.approx(359.0)
    _check(domain, domain.tolerance.diagonal / 10)


def test_an_arc_that_cuts_the_line_again_beside_a_tip_is_an_input_error():
    """arc-star+holes 106 ended in InternalError: its line, 1 deg off the arc's tangent, cuts
    the arc again 0.22 from the corner (a lens 0.001 wide that the sampled check missed), so
    no ring round the 359 deg corner was simple. The loop crosses itself: an input error."""
    with pytest.raises(InvalidGeometryError, match=r"outer loop crosses itself near \(1\.07"):
        domains_from_dict(_slot_with_a_tip(-1.0))
    with pytest.raises(InvalidGeometryError, match=r"crosses itself near \(-2\.47\d*, 8\.47"):
        domains_from_dict(shape("arc-star+holes", 106))


def test_the_inner_triangulation_has_no_sliver_beside_a_cluster_of_ring_points():
    """A cluster of ring points on one side of a square made fans of slivers across it (quads
    of SJ 0.02-0.07 on star+holes 77, 104, 163); the refinement keeps every angle over 20 deg."""
    from shapely.geometry import Polygon

    from quadblock.layout.fallback import _triangles, _worst_sine

    cluster = np.column_stack([np.linspace(1.5, 2.5, 21), np.zeros(21)])
    ring = np.concatenate([[[0.0, 0.0]], cluster, [[4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]])
    pts, tri, _, _ = _triangles(Polygon(ring), [list(range(len(ring)))], ring, 2.0)
    assert _worst_sine(pts, tri) > np.sin(np.radians(20))


def test_a_finely_drawn_outline_gets_blocks_by_h_not_by_its_segments():
    """A polyline's vertices every h/8 were each a ring block and each a fan of triangles: a
    1,000-segment wavy outline made 19,090 blocks (18 s). Straight runs now share a block."""
    a = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = 1 + 0.3 * np.sin(7 * a)
    (domain,) = domains_from_dict(
        {"outer": np.column_stack([r * np.cos(a), r * np.sin(a)]).tolist()}
    )
    layout = fallback_layout(domain, 0.1, method="ma")
    assert len(layout.blocks) < 600


def test_a_fallback_that_folds_at_h_is_made_again_finer(monkeypatch):
    # The located singularities fail, and the fallback's blocks fold at h (as arc-star 150's
    # did by offset at diagonal / 30), smoothed or not: it is decomposed again at 0.8 h.
    import quadblock.meshing.pipeline as meshing
    import quadblock.singularities as singularities
    from quadblock.errors import MeshCheckError

    def fails(domain, method, size):
        raise AttemptError("offset: still offsetting after 300 steps")

    real = meshing.mesh_layout
    sizes = []

    def folds_at_the_first_size(layout, size, **options):
        sizes.append(size)
        if size == 0.2:
            raise MeshCheckError("mesh check 'orientation' failed: quad 231 is clockwise")
        return real(layout, size, **options)

    monkeypatch.setattr(singularities, "locate_singularities", fails)
    monkeypatch.setattr(meshing, "mesh_layout", folds_at_the_first_size)
    result = quadblock.mesh(SQUARE.domain(), method="offset", size=0.2)
    report = result.report()
    assert report["fallback"] and sizes == [0.2, 0.2, pytest.approx(0.16)]
    assert "it was made again at h = 0.16" in " ".join(report["notes"])
    assert result.mesh.n_quads > 0


@pytest.mark.slow
def test_arc_star_150_by_offset_meshes():
    # Its own layouts fail and its fallback folded at h = diagonal / 30 (an InternalError in
    # the wrong-mesh check of 17 December, session 5).
    (domain,) = domains_from_dict(shape("arc-star", 150))
    result = quadblock.mesh(domain, method="offset", size=domain.tolerance.diagonal / 30)
    assert result.mesh.n_quads > 0
