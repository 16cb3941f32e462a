"""The offset method's cost does not grow as the element size falls (issue 20): below
``FINEST_SIZE_RELATIVE`` of the diagonal the offsets are stepped as at that size."""

from __future__ import annotations

from pathlib import Path

from quadblock.offset.singularities import FINEST_SIZE_RELATIVE, offset_singularities
from quadblock.readers import read

PLATE = Path(__file__).resolve().parents[1] / "examples" / "fig27_plate_with_hole.json"


def _plate():
    found = read(PLATE)
    return found[0] if isinstance(found, list | tuple) else found


def test_a_finer_size_than_the_floor_takes_no_more_offset_steps():
    plate = _plate()
    floor = FINEST_SIZE_RELATIVE * plate.tolerance.diagonal
    at_floor, pattern_floor = offset_singularities(plate, floor)
    # 10^6 quads of this plate: stepped at 0.5 h it took 439 steps, 3 s of CPU.
    finer, pattern_finer = offset_singularities(plate, floor / 4)
    assert len(pattern_finer.steps) == len(pattern_floor.steps) < 120
    assert [(s.index, s.point) for s in finer] == [(s.index, s.point) for s in at_floor]


def test_sizes_above_the_floor_are_stepped_at_half_the_size():
    plate = _plate()
    size = 20 * FINEST_SIZE_RELATIVE * plate.tolerance.diagonal
    _, pattern = offset_singularities(plate, size)
    assert abs(pattern.distance - 0.5 * size) < 1e-5 * size
