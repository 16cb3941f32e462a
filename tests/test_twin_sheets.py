"""Twin sliver sheets collapse together (layout/simplify.py; issue 12 item 4, symmetry).

A mirror-symmetric layout's slivers come in mirror images; collapsing them one at a time, in
block order, left the diamond-hole plate's layout asymmetric (20 blocks -> 16). Sheets of as
many blocks and the same area are collapsed at once or not at all, whatever the blocks'
numbering.
"""

from __future__ import annotations

import numpy as np
import pytest

from canonical import RECTANGLE_4_1
from layouts import manual_layout
from quadblock.layout.simplify import simplified_layout, slivers, twin_sheets
from quadblock.meshing.intervals import assign_intervals

H = 0.1


def strips(order):
    """The 4 x 1 rectangle cut into wide | thin | wide | thin | wide by vertical lines (the
    thin strips 0.1 wide, mirror images about x = 2), the blocks listed in ``order``."""
    xs = [0, 1.2, 1.3, 2.7, 2.8, 4]
    points = [(x, 0) for x in xs] + [(x, 1) for x in reversed(xs)]
    top = {x: len(points) - 1 - k for k, x in enumerate(xs)}
    blocks = [[k, k + 1, top[xs[k + 1]], top[xs[k]]] for k in range(len(xs) - 1)]
    return manual_layout(RECTANGLE_4_1.domain(), points, [blocks[b] for b in order])


def test_mirror_image_slivers_are_one_group_of_twins():
    layout = strips(range(5))
    intervals = assign_intervals(layout, H)
    found = slivers(layout, intervals, H)
    assert sorted(s.block for s in found) == [1, 3]
    (group,) = twin_sheets(layout, intervals, found)
    assert sorted(block for block, _ in group) == [1, 3]


@pytest.mark.parametrize("order", [range(5), [3, 0, 4, 1, 2]])
def test_twin_slivers_collapse_together_whatever_the_block_order(order):
    layout = strips(order)
    collapsed, _ = simplified_layout(
        layout, assign_intervals(layout, H), H, assign=assign_intervals
    )
    assert len(collapsed.blocks) == 3
    inner = sorted(float(np.mean(e.points[:, 0])) for e in collapsed.edges if not e.on_boundary)
    assert inner == pytest.approx([1.25, 2.75], abs=1e-9)
