"""The methods' own layouts where they used to fail, so that the fallback is not needed (issue 11).

Each root cause has a generated shape of its kind (tests/generated.py seeds): the first layout
attempt must be valid and feasible, and :func:`quadblock.mesh` must give a valid mesh without
the fallback decomposition.
"""

from __future__ import annotations

import pytest

import quadblock
from generated import check_mesh, shape
from quadblock.layout import LAYOUT_ATTEMPTS, layout_attempt
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularities import locate_singularities

#: Element size = diagonal / DIVISOR, as in tests/test_generated.py and the benchmark.
DIVISOR = 30.0


def _domain(family: str, seed: int):
    (domain,) = domains_from_dict(shape(family, seed))
    return domain


def _first_attempt(domain, method: str):
    size = domain.tolerance.diagonal / DIVISOR
    found = locate_singularities(domain, method=method, size=size)
    return layout_attempt(domain, found.singularities, size, method, LAYOUT_ATTEMPTS[0])


def _assert_meshes_without_fallback(domain, method: str) -> None:
    result = quadblock.mesh(domain, size=domain.tolerance.diagonal / DIVISOR, method=method)
    check_mesh(domain, result)
    assert result.report()["fallback"] is False, result.layout.notes


# Two arms facing each other across a ring round the circle, traced from both ends, missed
# each other's singularity by 0.7-1.8 h and ended as T-junctions beside it: the ring's chord
# did not close (`interval assignment is infeasible`) in every attempt.
NEAR_MISSES = [("plate+circle", 69, "ma"), ("plate+circle", 113, "offset")]


@pytest.mark.parametrize(("family", "seed", "method"), NEAR_MISSES)
def test_near_miss_separatrices_give_a_valid_first_attempt(family, seed, method):
    # It raised AttemptError (a chord that does not close) before the two were joined.
    layout, intervals = _first_attempt(_domain(family, seed), method)
    assert len(layout.blocks) > 0 and int(intervals.min()) >= 1


@pytest.mark.parametrize(("family", "seed", "method"), NEAR_MISSES)
def test_near_miss_shapes_mesh_without_the_fallback(family, seed, method):
    _assert_meshes_without_fallback(_domain(family, seed), method)


# A short hole edge between two concave corners (n = 3 each), 0.003-0.07 h long: the arm of one
# ended on the other's arm at once, a sliver triangle ("the face ... has 3 corners") in every
# attempt. The line is left out of the layout and the corner keeps its elements as the middle
# of a block side.
SHORT_EDGES = [("star+holes", 163, "ma"), ("star+holes", 200, "offset")]


@pytest.mark.parametrize(("family", "seed", "method"), SHORT_EDGES)
def test_three_cornered_face_is_repaired_in_the_first_attempt(family, seed, method):
    layout, intervals = _first_attempt(_domain(family, seed), method)
    assert any("left out" in note for note in layout.notes), layout.notes
    assert int(intervals.min()) >= 1


@pytest.mark.parametrize(("family", "seed", "method"), SHORT_EDGES)
def test_short_edge_shapes_mesh_without_the_fallback(family, seed, method):
    _assert_meshes_without_fallback(_domain(family, seed), method)


# A -1 singularity whose third arm was cut off by a line passing just beside it: the face
# round it had five corners (its 230 deg sector one of them) in every attempt. The face is
# split by a line from that corner along its bisector to the far side.
FIVE_CORNERS = [("star+holes", 217, "offset"), ("star+holes", 133, "offset")]


@pytest.mark.parametrize(("family", "seed", "method"), FIVE_CORNERS)
def test_five_cornered_face_is_split_in_the_first_attempt(family, seed, method):
    layout, intervals = _first_attempt(_domain(family, seed), method)
    assert any("split from a corner" in note for note in layout.notes), layout.notes
    assert int(intervals.min()) >= 1


@pytest.mark.parametrize(("family", "seed", "method"), FIVE_CORNERS)
def test_five_corner_shapes_mesh_without_the_fallback(family, seed, method):
    _assert_meshes_without_fallback(_domain(family, seed), method)
