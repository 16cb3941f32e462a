"""Runs of the quality benchmark (h = sqrt(area / 800)) whose every layout attempt failed.

``bench/bench_quality.py`` on main 5b242ad met the fallback decomposition (hundreds of
blocks) on these, though each meshed by the other method or at other sizes: failures of the
method at that size (issue 11: root cause first, then a local repair, the fallback last).
Each case is the run as the benchmark makes it, meshed by its own layout now, and its first
layout attempt is a valid, feasible layout.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import quadblock
from generated import check_mesh, shape
from quadblock.layout import LAYOUT_ATTEMPTS, layout_attempt
from quadblock.meshing.intervals import assign_intervals
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularities import locate_singularities

#: The benchmark's size: about this many quads.
QUADS = 800
CORPUS = Path(__file__).parent / "corpus"

# Each root cause, with its run (generated family and seed, or a file; method).
CASES = [
    # A -1 singularity 0.27 h from a hole's 225-degree corner sent two of its arms into that
    # corner's two: two lines between the same two points, round nothing, and the face beside
    # them had ten corners in every attempt. One of the two is traced again past the corner.
    pytest.param("arc-star+holes", 0, "offset", id="digon-arc-star+holes-0-offset"),
    # A 38-degree tip between a convex and a concave arc: its -1 (one element at a sharp
    # corner) was carried away along the tip's medial edge (to the far branch point; a third
    # of the way since 4b7655f), and the +1 a sample from the tip, where the bent axis crosses
    # 135 degrees, stayed 0.35 h from both sides; its five lines made a 3-cornered face in
    # every attempt (the fallback at 5b242ad, a later attempt since 4b7655f). The two counts
    # now cancel on the tip's medial edge.
    pytest.param("arc-star+holes", 2, "ma", id="sharp-tip-arc-star+holes-2-ma"),
    # A corpus file (tests/corpus/, seed None), by both methods.
    # The 'Q' glyph has no singularity (N_R = 0). The arm of the tail's left concave corner
    # along the ring runs round the hole and passes the right corner 1.58 h off, along the arm
    # that corner sends into the tail, and on (an orbit); cut on that corner's other line,
    # it ended as a T-junction beside it and the ring's chord did not close ("the side
    # equalities of blocks 0, 3") in every attempt (corner_snap = 1.5 h missed it by
    # 0.08 h). The orbit takes the corner's arm: one line across the tail's mouth.
    pytest.param("glyph_Q.json", None, "ma", id="corner-orbit-glyph_Q-ma"),
    pytest.param("glyph_Q.json", None, "offset", id="corner-orbit-glyph_Q-offset"),
]


def _domain(family: str, seed: int | None = None):
    if seed is None:
        return quadblock.read(CORPUS / family)[0]
    (domain,) = domains_from_dict(shape(family, seed))
    return domain


def _size(domain) -> float:
    return math.sqrt(domain.area / QUADS)


@pytest.mark.parametrize(("family", "seed", "method"), CASES)
def test_first_attempt_gives_a_feasible_layout(family, seed, method):
    # Each raised AttemptError ("the face ... has 10 / 3 corners") before its fix.
    domain = _domain(family, seed)
    size = _size(domain)
    found = locate_singularities(domain, method=method, size=size)
    _, intervals = layout_attempt(
        domain, found.singularities, size, method, LAYOUT_ATTEMPTS[0], assign=assign_intervals
    )
    assert int(intervals.min()) >= 1


@pytest.mark.parametrize(("family", "seed", "method"), CASES)
def test_meshes_without_the_fallback(family, seed, method):
    domain = _domain(family, seed)
    result = quadblock.mesh(domain, method=method, size=_size(domain))
    check_mesh(domain, result)
    assert result.report()["fallback"] is False, result.layout.notes
