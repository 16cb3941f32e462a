"""Interval assignment (paper §7): opposite sides match, counts follow length / h."""

import numpy as np
import pytest

from canonical import SQUARE
from layouts import HAND_LAYOUTS, rectangle_t_layout, square_1_layout
from quadblock.errors import AttemptError, OptionError
from quadblock.layout.model import Block, BlockLayout, LayoutEdge, LayoutVertex, SideRef
from quadblock.meshing.intervals import assign_intervals, infeasible_blocks, side_balance_matrix


def side_count(layout, counts, block, side):
    return int(sum(counts[r.edge] for r in layout.blocks[block].sides[side]))


def chords(layout):
    """Edges linked by the opposite-side equalities of blocks whose sides are single edges."""
    parent = list(range(len(layout.edges)))

    def find(e):
        while parent[e] != e:
            parent[e] = parent[parent[e]]
            e = parent[e]
        return e

    for block in layout.blocks:
        for a, b in ((0, 2), (1, 3)):
            if len(block.sides[a]) == 1 and len(block.sides[b]) == 1:
                parent[find(block.sides[a][0].edge)] = find(block.sides[b][0].edge)
    groups = {}
    for e in range(len(layout.edges)):
        groups.setdefault(find(e), []).append(e)
    return list(groups.values())


@pytest.mark.parametrize("make", HAND_LAYOUTS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("h", [0.3, 0.1, 0.05])
def test_opposite_sides_of_every_block_match(make, h):
    layout = make().layout
    counts = assign_intervals(layout, h)
    assert counts.dtype.kind == "i" and counts.shape == (len(layout.edges),)
    assert counts.min() >= 1
    for b in range(len(layout.blocks)):
        assert side_count(layout, counts, b, 0) == side_count(layout, counts, b, 2)
        assert side_count(layout, counts, b, 1) == side_count(layout, counts, b, 3)


@pytest.mark.parametrize("make", HAND_LAYOUTS, ids=lambda f: f.__name__)
def test_counts_stay_within_the_targets_of_their_chord(make):
    """An edge linked to others can only compromise between their length / h."""
    h = 0.1
    layout = make().layout
    counts = assign_intervals(layout, h)
    targets = np.array([e.length for e in layout.edges]) / h
    for chord in chords(layout):
        if len(chord) == 1:
            assert abs(counts[chord[0]] - targets[chord[0]]) <= 0.5 + 1e-9
        else:
            lo, hi = targets[chord].min(), targets[chord].max()
            assert np.floor(lo) <= counts[chord].min() and counts[chord].max() <= np.ceil(hi)


def test_a_free_layout_rounds_length_over_h():
    layout = square_1_layout().layout
    assert assign_intervals(layout, 0.1).tolist() == [10, 10, 10, 10]
    assert assign_intervals(layout, 0.3).tolist() == [3, 3, 3, 3]


def test_the_longer_edge_of_a_chord_weighs_more():
    """Objective sum L_e |x_e - L_e / h|: on the annulus the outer arcs (twice as long) win."""
    from layouts import annulus_layout

    layout = annulus_layout().layout
    counts = assign_intervals(layout, 0.1)
    outer = [e for e, edge in enumerate(layout.edges) if edge.on_boundary and edge.length > 2]
    expected = round(layout.edges[outer[0]].length / 0.1)
    assert all(counts[e] == expected for e in outer)


def test_t_junction_side_counts_the_sum_of_its_pieces():
    hand = rectangle_t_layout()
    layout = hand.layout
    counts = assign_intervals(layout, 0.1)
    tall = layout.blocks[0]
    right = tall.sides[1]
    assert len(right) == 2  # (2, 0) -> (2, 0.5) -> (2, 1)
    assert [counts[r.edge] for r in right] == [5, 5]
    assert side_count(layout, counts, 0, 3) == 10
    top = layout.blocks[3]
    assert len(top.sides[0]) == 2  # (2, 0.5) -> (3, 0.5) -> (4, 0.5)
    assert side_count(layout, counts, 3, 0) == side_count(layout, counts, 3, 2) == 20


def test_t_junction_with_coarse_size_still_balances():
    layout = rectangle_t_layout().layout
    counts = assign_intervals(layout, 0.3)
    # The tall block's left side (length 1) equals its split right side (two halves).
    assert side_count(layout, counts, 0, 3) == sum(
        counts[r.edge] for r in layout.blocks[0].sides[1]
    )


def _edge(a, b, length=1.0):
    return LayoutEdge(a, b, np.array([[0.0, 0.0], [length, 0.0]]))


def twisted_layout() -> BlockLayout:
    """Topology only: block 0 has side 0 = e0 and side 2 = e1 + e2; block 1 forces e1 = e0.

    So x0 = x1 + x2 and x1 = x0: x2 = 0, which no count >= 1 satisfies. Block 2 is an
    unrelated, feasible block.
    """
    vertices = [LayoutVertex((float(k), 0.0), "interior") for k in range(16)]
    edges = [_edge(2 * k, 2 * k + 1) for k in range(12)]
    fwd = SideRef
    blocks = [
        Block(((fwd(0),), (fwd(3),), (fwd(1), fwd(2)), (fwd(4),))),
        Block(((fwd(1),), (fwd(5),), (fwd(0),), (fwd(6),))),
        Block(((fwd(7),), (fwd(8),), (fwd(9),), (fwd(10),))),
    ]
    return BlockLayout(SQUARE.domain(), vertices, edges, blocks)


def test_infeasible_chord_raises_naming_its_blocks():
    layout = twisted_layout()
    assert infeasible_blocks(layout) == [0, 1]
    with pytest.raises(AttemptError, match=r"infeasible: .*blocks 0, 1 \("):
        assign_intervals(layout, 0.5)


def test_feasible_layout_has_no_infeasible_blocks():
    assert infeasible_blocks(rectangle_t_layout().layout) == []


def test_balance_matrix_rows_are_block_sides():
    layout = rectangle_t_layout().layout
    a = side_balance_matrix(layout).toarray()
    assert a.shape == (2 * len(layout.blocks), len(layout.edges))
    # Side 1 of the tall block and side 0 of the top block are chains of two edges.
    assert a.sum(axis=1).tolist() == [0, 1, 0, 0, 0, 0, 1, 0]


@pytest.mark.parametrize("size", [0, -1.0, float("nan"), float("inf"), "big"])
def test_bad_size_is_an_option_error(size):
    with pytest.raises(OptionError, match="size must be a positive number"):
        assign_intervals(square_1_layout().layout, size)


def test_what_the_solver_prints_in_c_reaches_no_output(monkeypatch, capfd):
    # HiGHS prints a debugging line with C's printf on some programs, whatever its options.
    import ctypes

    import scipy.optimize

    solve = scipy.optimize.milp
    libc = ctypes.CDLL(None)

    def noisy(*args, **kwargs):
        libc.printf(b"HighsMipSolverData::transformNewIntegerFeasibleSolution tmpSolver.run();\n")
        return solve(*args, **kwargs)

    monkeypatch.setattr(scipy.optimize, "milp", noisy)
    print("before", flush=True)
    counts = assign_intervals(square_1_layout().layout, 0.25)
    print("after", flush=True)
    assert counts.tolist() == [4, 4, 4, 4]
    assert capfd.readouterr().out == "before\nafter\n"
