"""Interval assignment: how many mesh intervals each layout edge gets (paper §7).

The paper meshes every block by mapping, with "the mesh sizing along each block edge ...
evenly distributed". A structured block needs equal counts on opposite sides, and the counts
of one edge are shared by the two blocks on either side of it, so the counts are linked along
the chords (sheets) of the layout. That is a small integer program (Mitchell, "High fidelity
interval assignment", 1997):

    minimise    sum_e w_e |x_e - L_e / h|          (w_e = L_e / h: weighted by length)
    subject to  sum_{side 0} x = sum_{side 2} x,  sum_{side 1} x = sum_{side 3} x  per block
                x_e >= m_e integer

with the absolute values linearised by one slack variable per edge (``s_e >= +-(x_e - t_e)``).
A side that T-junctions split into several edges counts the sum of its pieces. The lower
bound ``m_e`` is 1, and on the boundary of a loop with a curved piece the fewest intervals of
at most :data:`~quadblock.tolerance.BOUNDARY_SPACING` h of arc length each
(:func:`boundary_minimum`): without it the side equalities could leave a 5 h arc under one
chord, which the mesh check's boundary test refuses (issue 19). HiGHS
(:func:`scipy.optimize.milp`) solves layouts of thousands of edges in milliseconds.

The equalities are homogeneous, so the integer program is feasible exactly when its linear
relaxation with ``x >= 1`` is (a rational solution scales to an integer one above any
``m``). An infeasible
layout is therefore diagnosed with linear programs: a deletion filter over the blocks finds an
irreducible set of blocks -- the chord that forces an edge to zero intervals -- and the error
names them.
"""

from __future__ import annotations

import ctypes
import math
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy import sparse
from scipy.optimize import Bounds, LinearConstraint

from quadblock.errors import AttemptError, InternalError, OptionError
from quadblock.layout.model import BlockLayout
from quadblock.patches import edge_patch_name
from quadblock.sizing import SizeField
from quadblock.tolerance import BOUNDARY_SPACING


def _check_size(size: float) -> float:
    try:
        h = float(size)
    except (TypeError, ValueError) as exc:
        raise OptionError(f"size must be a positive number, not {size!r}") from exc
    if not math.isfinite(h) or h <= 0:
        raise OptionError(f"size must be a positive number, not {size!r}")
    return h


def side_balance_matrix(layout: BlockLayout) -> sparse.csr_matrix:
    """The equality constraints of the interval program: ``A x = 0``.

    Row ``2 b`` is side 0 minus side 2 of block ``b``, row ``2 b + 1`` side 1 minus side 3; an
    edge of a side chain counts once per appearance.

    Returns
    -------
    A : (2 * n_blocks, n_edges) sparse int
    """
    rows, cols, vals = [], [], []
    for b, block in enumerate(layout.blocks):
        for pair in range(2):
            row = 2 * b + pair
            for sign, side in ((1, pair), (-1, pair + 2)):
                for ref in block.sides[side]:
                    rows.append(row)
                    cols.append(ref.edge)
                    vals.append(sign)
    shape = (2 * len(layout.blocks), len(layout.edges))
    # Duplicates are summed: an edge on both opposite sides cancels, as it should.
    return sparse.coo_matrix((vals, (rows, cols)), shape=shape, dtype=float).tocsr()


def _lp_feasible(a_eq: sparse.csr_matrix) -> bool:
    """Is ``{x >= 1 : A x = 0}`` non-empty? (the relaxation; equivalent, see module doc)."""
    from scipy.optimize import linprog

    n = a_eq.shape[1]
    res = linprog(
        np.zeros(n),
        A_eq=a_eq,
        b_eq=np.zeros(a_eq.shape[0]),
        bounds=[(1, None)] * n,
        method="highs",
    )
    return res.status != 2


def _block_rows(blocks) -> np.ndarray:
    blocks = np.asarray(sorted(blocks), dtype=int)
    return np.concatenate([2 * blocks, 2 * blocks + 1]) if blocks.size else blocks


def infeasible_blocks(layout: BlockLayout) -> list[int]:
    """An irreducible set of blocks whose side equalities admit no counts ``>= 1``.

    Empty when the layout is feasible. The blocks are first grouped into connected sets (two
    blocks sharing an edge constrain each other), then a deletion filter drops every block
    whose constraints are not needed for the infeasibility: what remains is the chord (or the
    few chords) that cannot close.

    Returns
    -------
    blocks : list of int
        Block indices, increasing.
    """
    a = side_balance_matrix(layout)
    n_blocks = len(layout.blocks)
    if n_blocks == 0 or _lp_feasible(a):
        return []
    # Blocks are connected through the edges they share.
    incidence = sparse.csr_matrix(
        (np.ones(a.nnz), a.indices, a.indptr), shape=a.shape
    )  # rows x edges, pattern only
    block_of_row = np.arange(a.shape[0]) // 2
    to_block = sparse.csr_matrix(
        (np.ones(a.shape[0]), (block_of_row, np.arange(a.shape[0]))), shape=(n_blocks, a.shape[0])
    )
    block_edges = (to_block @ incidence).tocsr()
    block_edges.data[:] = 1.0
    adjacency = block_edges @ block_edges.T
    _, labels = sparse.csgraph.connected_components(adjacency, directed=False)
    candidates: list[int] | None = None
    for label in np.unique(labels):
        members = np.flatnonzero(labels == label)
        if not _lp_feasible(a[_block_rows(members)]):
            candidates = [int(m) for m in members]
            break
    if candidates is None:  # only the whole layout together is infeasible (cannot happen)
        candidates = list(range(n_blocks))
    kept = list(candidates)
    for b in candidates:
        trial = [k for k in kept if k != b]
        if trial and not _lp_feasible(a[_block_rows(trial)]):
            kept = trial
    return sorted(int(k) for k in kept)


def boundary_minimum(layout: BlockLayout, size: float) -> np.ndarray:
    """The fewest intervals each edge of ``layout`` may have: ``(n_edges,)`` int, at least 1.

    A boundary edge of a loop that has a curved piece needs ``ceil(L / (1.5 h))`` for its arc
    length ``L`` (:data:`~quadblock.tolerance.BOUNDARY_SPACING`), so that its chords, evenly
    spaced by arc length, follow the curve within the sagitta of a 1.5 h arc. The straight
    edges of such a loop are held to it as well: the smoothing evens the spacing out along
    the loop between corners, across smooth joins of lines and arcs. Other edges need 1.
    """
    h = _check_size(size)
    loops = layout.domain.loops
    curved = [any(c.kind != "line" for c in loop.curves) for loop in loops]
    least = np.ones(len(layout.edges), dtype=np.int64)
    for e, edge in enumerate(layout.edges):
        if not edge.boundary or not curved[edge.boundary[0].loop]:
            continue
        length = 0.0
        for piece in edge.boundary:
            curve = loops[piece.loop].curves[piece.curve]
            length += abs(float(curve.length_at(piece.t1)) - float(curve.length_at(piece.t0)))
        # The small allowance keeps an exact multiple of 1.5 h from rounding up.
        least[e] = max(1, math.ceil(length / (BOUNDARY_SPACING * h) - 1e-9))
    return least


def field_targets(layout: BlockLayout, field: SizeField) -> np.ndarray:
    """Each edge's target count under a size field: ``integral ds / h(s)`` along it, ``(n_edges,)``.

    A uniform field gives ``length / h``, the targets :func:`assign_intervals` takes by default.
    """
    return np.array([field.intervals(edge.points) for edge in layout.edges], dtype=float)


def field_minimum(layout: BlockLayout, field: SizeField, targets: np.ndarray) -> np.ndarray:
    """The fewest intervals of each edge under a size field: ``(n_edges,)`` int, at least 1.

    An edge on a patch that asks for a size gets at least its target, rounded up: a size asked
    for is kept even where the chord of the edge runs through coarser parts (the weighted
    deviations alone let the coarse edges outvote it: the fig. 27 plate's hole at h = 0.2
    came out 50 % coarser than the 0.04 asked). Fewer intervals would be made up in the
    middle of the edge (its ends keep the field's size), 30 % coarser there at 15 % fewer.
    Other edges need 1.
    """
    sized = {source.name for source in field.sources}
    least = np.ones(len(layout.edges), dtype=np.int64)
    for e, edge in enumerate(layout.edges):
        if edge.on_boundary and edge_patch_name(layout.domain, edge) in sized:
            least[e] = max(1, math.ceil(targets[e] - 1e-9))
    return least


def layer_counts(layout: BlockLayout) -> np.ndarray:
    """The fixed count of each edge across a band of layers, 0 elsewhere: ``(n_edges,)`` int.

    Every wall-normal edge of a band (:attr:`~quadblock.layout.model.BlockLayout.layers`) has
    its band's count of layers exactly: the side equalities carry it through the band's chord.
    """
    exact = np.zeros(len(layout.edges), dtype=np.int64)
    for band in layout.layers:
        exact[list(band.normal_edges)] = band.count
    return exact


def assign_intervals(
    layout: BlockLayout,
    size: float,
    *,
    targets: np.ndarray | None = None,
    fewest: np.ndarray | None = None,
    exact: np.ndarray | None = None,
) -> np.ndarray:
    """Integer interval counts for the edges of ``layout`` (paper §7; Mitchell 1997).

    Opposite sides of every block get equal counts (a side split by T-junctions counts the
    sum of its edges), and each count is as close as possible to its target, ``length / size``
    by default, the deviations weighted by the target (by length, for a uniform size).

    Parameters
    ----------
    layout : BlockLayout
    size : float
        Target element size ``h`` (the global one under a size field: it sets the fewest
        intervals of curved boundary edges, :func:`boundary_minimum`).
    targets : (n_edges,) float, optional
        The count each edge should have, from a size field (:func:`field_targets`).
    fewest : (n_edges,) int, optional
        Lower bounds on the counts beside :func:`boundary_minimum` (:func:`field_minimum`).
    exact : (n_edges,) int, optional
        Counts that are fixed where positive (the layers across a band of boundary layers,
        :func:`layer_counts`); 0 leaves an edge free.

    Returns
    -------
    intervals : (n_edges,) int
        At least :func:`boundary_minimum` per edge.

    Raises
    ------
    OptionError
        When ``size`` is not a positive number.
    InternalError
        When no counts satisfy the side equalities; the message names the blocks of the chord
        that makes the problem infeasible.
    """
    h = _check_size(size)
    n = len(layout.edges)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if targets is None:
        targets = np.array([e.length for e in layout.edges], dtype=float) / h
    targets = np.asarray(targets, dtype=float).reshape(-1)
    if targets.size != n:
        raise InternalError(f"{targets.size} interval targets for a layout of {n} edges")
    program = _interval_program(layout, targets, h=h, fewest=fewest, exact=exact)
    return program.solved(layout)


@dataclass(frozen=True)
class _IntervalProgram:
    """The integer program of :func:`assign_intervals` for HiGHS (:func:`scipy.optimize.milp`).

    The variables are ``z = [x, s]``: the counts, then one slack per edge.

    Attributes
    ----------
    cost : (2 n,) float
    constraints : list of LinearConstraint
    integrality : (2 n,) float
        1 for the counts, 0 for the slacks.
    bounds : Bounds
    a_eq : (n_eq, n) sparse
        The side equalities (:func:`side_balance_matrix`).
    least : (n,) int
        The lower bound of each count.
    """

    cost: np.ndarray
    constraints: list
    integrality: np.ndarray
    bounds: Bounds
    a_eq: sparse.csr_matrix
    least: np.ndarray

    def solved(self, layout: BlockLayout) -> np.ndarray:
        """The counts ``(n,) int`` of the optimum; AttemptError when there is none (the
        message names the blocks of the chord that does not close)."""
        from scipy.optimize import milp

        with _c_stdout_silenced():
            res = milp(
                self.cost,
                constraints=self.constraints,
                integrality=self.integrality,
                bounds=self.bounds,
            )
        if res.status == 2 or res.x is None:
            blocks = infeasible_blocks(layout)
            if blocks:
                names = ", ".join(str(b) for b in blocks)
                raise AttemptError(
                    f"interval assignment is infeasible: the side equalities of blocks {names} "
                    "(a chord that does not close) force some edge to 0 intervals"
                )
            raise AttemptError(f"interval assignment failed: {res.message}")
        n = len(self.least)
        counts = np.rint(res.x[:n]).astype(np.int64)
        residual = self.a_eq @ counts if self.a_eq.shape[0] else np.zeros(0)
        if np.any(counts < self.least) or np.any(residual != 0):
            raise InternalError("interval assignment returned counts that break a side equality")
        return counts


def _interval_program(
    layout: BlockLayout,
    targets: np.ndarray,
    *,
    h: float,
    fewest: np.ndarray | None,
    exact: np.ndarray | None,
) -> _IntervalProgram:
    """The program of :func:`assign_intervals` for ``targets`` ``(n,) float``, with the
    absolute deviations linearised by the slacks."""
    n = len(layout.edges)
    target = np.maximum(targets, 1.0)
    weight = np.maximum(targets, 1e-9)
    a_eq = side_balance_matrix(layout)
    eye = sparse.identity(n, format="csr")
    # s_e - x_e >= -t_e and s_e + x_e >= t_e make s_e >= |x_e - t_e|.
    slack_rows = sparse.vstack([sparse.hstack([-eye, eye]), sparse.hstack([eye, eye])]).tocsr()
    constraints = [
        LinearConstraint(slack_rows, np.concatenate([-target, target]), np.inf),
    ]
    if a_eq.shape[0]:
        constraints.append(
            LinearConstraint(sparse.hstack([a_eq, sparse.csr_matrix((a_eq.shape[0], n))]), 0, 0)
        )
    cost = np.concatenate([np.zeros(n), weight])
    integrality = np.concatenate([np.ones(n), np.zeros(n)])
    least = boundary_minimum(layout, h)
    if fewest is not None:
        least = np.maximum(least, np.asarray(fewest, dtype=np.int64))
    most = np.full(n, np.inf)
    if exact is not None:
        exact = np.asarray(exact, dtype=np.int64)
        least = np.where(exact > 0, exact, least)
        most = np.where(exact > 0, exact, most)
    bounds = Bounds(
        np.concatenate([least, np.zeros(n)]), np.concatenate([most, np.full(n, np.inf)])
    )
    return _IntervalProgram(cost, constraints, integrality, bounds, a_eq, least)


@cache
def _libc() -> ctypes.CDLL:
    """The C library of this process (for ``fflush``), opened once."""
    return ctypes.CDLL(None)


@contextmanager
def _c_stdout_silenced() -> Iterator[None]:
    """File descriptor 1 on the null device while the block runs, C's buffer flushed first.

    HiGHS (scipy's ``milp``) prints ``HighsMipSolverData::transformNewIntegerFeasibleSolution
    tmpSolver.run();`` with C's ``printf`` on some programs whatever its output options (a known
    HiGHS bug, jump-dev/HiGHS.jl#312; 10 times in the 2,000 meshes of the wrong-mesh check).
    It must reach neither a terminal nor a mesh written to standard output.
    """
    libc = _libc()
    sys.stdout.flush()
    libc.fflush(None)
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        libc.fflush(None)  # what HiGHS printed goes to the null device, not after the restore
        os.dup2(saved, 1)
        os.close(saved)
