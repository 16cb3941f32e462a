"""The methods' own layouts where they used to fail, so that the fallback is not needed (issue 11).

Each root cause has a generated shape of its kind (tests/generated.py seeds): the first layout
attempt must be valid and feasible, and :func:`quadblock.mesh` must give a valid mesh without
the fallback decomposition.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import quadblock
from generated import check_mesh, shape
from quadblock.layout import LAYOUT_ATTEMPTS, layout_attempt
from quadblock.meshing.intervals import assign_intervals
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
    return layout_attempt(
        domain, found.singularities, size, method, LAYOUT_ATTEMPTS[0], assign=assign_intervals
    )


def _assert_meshes_without_fallback(domain, method: str) -> None:
    result = quadblock.mesh(domain, size=domain.tolerance.diagonal / DIVISOR, method=method)
    check_mesh(domain, result)
    assert result.report()["fallback"] is False, result.layout.notes


# Each root cause, with the note its repair leaves in the layout (None: the lines are right).
CASES = [
    # Two arms facing each other across a ring round the circle, traced from both ends,
    # missed each other's singularity by 0.7-1.8 h and ended as T-junctions beside it: the
    # ring's chord did not close (`interval assignment is infeasible`) in every attempt.
    # Seed 69 by ma is also an orbit that passes two +1s, 0.29 of the near-miss reach from
    # each: bent onto the second (whose arm another line held), it ran 0.6 h by the first,
    # whose arm was left a stub onto it (a 3-cornered face). It was meant for the first,
    # whose arm is free, and is left to the near-miss join (`_orbit_target`).
    pytest.param("plate+circle", 69, "ma", None, id="near-miss-plate+circle-69-ma"),
    pytest.param("plate+circle", 113, "offset", None, id="near-miss-plate+circle-113-offset"),
    # A short hole edge between two concave corners (n = 3 each), 0.003-0.07 h long: the arm
    # of one ended on the other's arm at once, a sliver triangle ("the face ... has 3
    # corners") in every attempt. The line is left out and the corner keeps its elements as
    # the middle of a block side.
    pytest.param("star+holes", 163, "ma", "left out", id="short-edge-star+holes-163-ma"),
    pytest.param("star+holes", 200, "offset", "left out", id="short-edge-star+holes-200-offset"),
    # A -1 singularity whose third arm a line from a concave corner had taken, and that line
    # cut off on its way by a line crossing it (two separatrices that cross: the later one
    # stops): the face round the singularity had five corners (its 230 deg sector one of
    # them) in every attempt. The singularity's own trajectory along that arm now comes back.
    pytest.param("star+holes", 217, "offset", None, id="cut-off-arm-star+holes-217-offset"),
    pytest.param("star+holes", 133, "offset", None, id="cut-off-arm-star+holes-133-offset"),
    # A hole near a corner of the plate, whose offset fronts meet the outer one below and
    # beside it in one step (a global invalid loop with dN = 3): spread round the group's
    # centroid, the three +1s bunched 0.04 apart in the corner and left a face of 16 corners
    # in every attempt. They now go to the group's three turning corners, about where the
    # medial axis puts them.
    pytest.param("plate+circle", 94, "offset", None, id="type3-corners-plate+circle-94-offset"),
]


@pytest.mark.parametrize(("family", "seed", "method", "note"), CASES)
def test_first_attempt_gives_a_feasible_layout(family, seed, method, note):
    # Each raised AttemptError before its repair.
    layout, intervals = _first_attempt(_domain(family, seed), method)
    assert int(intervals.min()) >= 1
    if note is not None:
        assert any(note in n for n in layout.notes), layout.notes


@pytest.mark.parametrize(("family", "seed", "method", "note"), CASES)
def test_meshes_without_the_fallback(family, seed, method, note):
    _assert_meshes_without_fallback(_domain(family, seed), method)


def test_an_orbit_takes_the_arm_it_passes():
    # part_keyhole_plate.dxf by ma: the east arm of the +1 beside each small hole circled
    # the hole, passing the +1 above it 1 h off along an arm that a line from a third +1
    # held, and ended as a T-junction on that +1's radial line to the hole: the ring's chord
    # did not close ("interval assignment is infeasible: ... blocks 8, 9, 10, 11") in every
    # attempt, and the fallback meshed it.
    (domain,) = quadblock.read(Path(__file__).parent / "corpus" / "part_keyhole_plate.dxf")
    _, intervals = _first_attempt(domain, "ma")
    assert int(intervals.min()) >= 1


def _star(points: int, inner: float):
    angles = np.pi / 2 + np.pi * np.arange(2 * points) / points
    radii = np.where(np.arange(2 * points) % 2 == 0, 1.0, inner)
    (domain,) = domains_from_dict(
        {"outer": np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]).tolist()}
    )
    return domain


def test_a_five_cornered_face_is_split_from_its_widest_corner():
    # The six-point star by ma at the default size: the +/- pair that the result adds in its
    # needle block 10 (9.7 times longer than wide) leaves a face of five corners, which the
    # build splits; the layout with the pair and the split is the mesh kept (min SJ 0.601 and
    # 44 % above 0.95 without the pair, 0.597-0.610 and 69-74 % with it).
    star = _star(6, 0.5)
    result = quadblock.mesh(star, method="ma")
    check_mesh(star, result)
    assert result.report()["fallback"] is False
    assert any("five or more corners split" in n for n in result.layout.notes), result.layout.notes
