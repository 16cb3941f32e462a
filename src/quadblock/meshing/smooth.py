"""Smoothing (paper §7): boundary nodes evened out along the curves, interior optimised.

The mapped blocks of a layout have evenly spaced sides, but opposite sides of a block can have
very different lengths, so the spacing jumps along a geometric curve where it passes from one
block to the next. The paper adjusts "the mesh on the boundaries ... to have an even
distribution along the geometry edge" and then smooths the interior. Here:

1. **Boundary.** The boundary nodes of each loop are taken in order; the nodes that stay put
   are the domain's corners and any node sitting exactly on a join of two curves. Between two
   such nodes the others go to positions spread by arc length along the true curves by a
   :data:`Spacing`: evenly (:func:`uniform_spacing`), or by the size field under sizes
   (:func:`field_spacing`), so that the smoothing keeps the grading.
   A loop with no fixed node, such as a circle, keeps its mean position. Every block whose
   side nodes moved gets its transfinite interpolation again from its new sides, so that the
   interior follows (:func:`~quadblock.meshing.transfinite.coons_patch`).
2. **Optimisation.** The nodes off the boundary (inside blocks, on partition lines, the
   singularities) move to lower the Winslow functional with right angles weighted
   (:func:`~quadblock.meshing.untangle.winslow` with ``orthogonality`` =
   :data:`ORTHOGONALITY`, the kernel the untangling uses) by L-BFGS-B, with a barrier at a
   zero corner Jacobian: no element folds on the way. Winslow's functional alone (the sum of
   the corners' condition numbers) also evens out the sides of the elements and, against
   fixed sides, trades right angles for it: from the evened boundary it left the median
   share of scaled Jacobians above 0.95 of the 113 example and corpus meshes of
   ``bench/bench_smooth.py`` at 74.5 % (TFI: 75.9 %); with the ``cot^2`` weight 64 and the
   choice below it is 93.4 %. Only the region round the poor quads moves in a large mesh
   (:data:`_ACTIVE_QUADS`).
3. **Guarantee.** A quad whose scaled Jacobian ended below both its own value before
   smoothing and the mesh's minimum before smoothing (0 if that is negative) has the moves
   of its nodes halved, then taken back, until no such quad is left (at worst the input mesh
   itself); on a graded mesh, so does a quad whose size changed by more than
   :data:`GRADED_SIZE_KEPT`. The mesh's minimum scaled Jacobian therefore never decreases and
   no element that was not inverted becomes so; the scaled Jacobian is the quality report's
   (:func:`quadblock.quality.scaled_jacobian`).
4. **Choice.** Both starts are optimised, the transfinite mesh as it is and the one with the
   evened boundary, and the better of them and of the input is kept: the most quads above
   0.95, then the higher minimum; the evened one on a tie. A mesh of more than
   :data:`_ACTIVE_QUADS` quads keeps its transfinite boundary: only its worst regions move,
   which cannot follow a boundary that moved everywhere. The evened boundary with the
   interior re-mapped but not optimised lowers that share (median 70.7 % on the same
   meshes); once optimised it is kept on 20 of the 113.

Topology never changes: singularities and corners keep their valence.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import InputError, OptionError
from quadblock.geometry.domain import Domain
from quadblock.meshing.model import QuadMesh
from quadblock.meshing.transfinite import coons_patch
from quadblock.meshing.untangle import WinslowSettings, minimised_winslow
from quadblock.quality import COMPILED_FROM, GOOD_SCALED_JACOBIAN, scaled_jacobian, signed_area
from quadblock.sizing import SizeField
from quadblock.tolerance import SCALED_JACOBIAN_ROUNDING

SMOOTHING_METHODS = ("none", "laplace")
#: L-BFGS iterations of the interior optimisation.
DEFAULT_ITERATIONS = 60
_END_PARAM = 1e-12
#: Weight of the corners' cot^2 in the optimised functional (see the module's docstring).
ORTHOGONALITY = 64.0
#: Quads in the region the optimisation moves, at most (about: it grows by rings).
_ACTIVE_QUADS = 20_000
#: A graded mesh's quads may change their size by at most this factor in the smoothing: the
#: Winslow optimisation evens sizes out, and made the quads along the fig. 27 plate's hole,
#: sized 0.04, 24 % larger; the moves past it are taken back (:func:`_no_worse`).
GRADED_SIZE_KEPT = 1.1
#: A move that makes a quad too poor is halved this many times, then taken back.
_HALVINGS = 3

#: Arc-length positions of the nodes between two fixed boundary nodes:
#: ``spacing(loop, start, end, count)`` gives ``count + 1`` positions from ``start`` to
#: ``end`` (both included, increasing) on loop ``loop``.
Spacing = Callable[[int, float, float, int], np.ndarray]


def uniform_spacing(loop: int, start: float, end: float, count: int) -> np.ndarray:
    """Even arc-length positions (§7): the :data:`Spacing` used until sizes grade it.

    Examples
    --------
    >>> uniform_spacing(0, 1.0, 2.0, 4).tolist()
    [1.0, 1.25, 1.5, 1.75, 2.0]
    """
    return np.linspace(start, end, count + 1)


def field_spacing(domain: Domain, field: SizeField) -> Spacing:
    """The :data:`Spacing` that spreads boundary nodes by a size field, as the edges were.

    The nodes between two fixed ones go where ``integral ds / h`` along the loop's true
    curves reaches equal steps (:meth:`~quadblock.sizing.SizeField.fractions`), so that the
    smoothing keeps the grading on the boundary instead of evening it out.
    """
    if field.uniform:
        return uniform_spacing

    def spacing(loop: int, start: float, end: float, count: int) -> np.ndarray:
        points = _curve_at(domain, loop, np.linspace(start, end, field.samples(end - start)))[2]
        return start + field.fractions(points, count) * (end - start)

    return spacing


@dataclass(frozen=True, eq=False)
class _LoopTrack:
    """The boundary nodes of one loop that move, with their arc-length positions."""

    loop: int
    nodes: np.ndarray
    start: np.ndarray
    target: np.ndarray


def _arc_position(domain: Domain, loop: int, curve: np.ndarray, t: np.ndarray) -> np.ndarray:
    curves = domain.loops[loop].curves
    offsets = np.concatenate([[0.0], np.cumsum([c.length for c in curves])])
    s = offsets[curve].astype(float)
    for c in np.unique(curve):
        sel = curve == c
        s[sel] += np.atleast_1d(curves[c].length_at(t[sel]))
    return s


def _curve_at(domain: Domain, loop: int, s: np.ndarray):
    """Curve ids, parameters and points at arc-length positions ``s`` ((k,) float) of a loop."""
    curves = domain.loops[loop].curves
    lengths = np.array([c.length for c in curves])
    offsets = np.concatenate([[0.0], np.cumsum(lengths)])
    s = np.mod(s, offsets[-1])
    which = np.clip(np.searchsorted(offsets, s, side="right") - 1, 0, len(curves) - 1)
    t = np.empty(s.size)
    for c in np.unique(which):
        sel = which == c
        t[sel] = np.clip(np.atleast_1d(curves[c].param_at_length(s[sel] - offsets[c])), 0, 1)
    at_end = t >= 1.0 - _END_PARAM
    which[at_end] = (which[at_end] + 1) % len(curves)
    t[at_end] = 0.0
    t[t <= _END_PARAM] = 0.0
    pts = np.empty((s.size, 2))
    for c in np.unique(which):
        sel = which == c
        pts[sel] = curves[c].point(t[sel])
    return which, t, pts


def boundary_targets(
    mesh: QuadMesh,
    domain: Domain,
    spacing: Spacing = uniform_spacing,
    held: np.ndarray | None = None,
) -> list[_LoopTrack]:
    """Arc-length targets for the boundary nodes of every loop (paper §7).

    Corners, nodes exactly at a join of two curves and the ``held`` nodes ((n,) bool: a band
    of boundary layers) stay; between two of them the nodes are spread by ``spacing`` (evenly
    by default). A loop without a fixed node keeps its mean position (evenly spaced).

    Returns
    -------
    tracks : list of _LoopTrack
        Per boundary cycle, the nodes that move, their arc-length position now and their
        target (unwrapped: increasing along the loop from its first fixed node).
    """
    edges = mesh.boundary_edges
    node_curve, node_param = mesh.curve_places()
    following = np.full(mesh.n_points, -1, dtype=np.int64)
    following[edges[:, 0]] = edges[:, 1]
    corner_curves = {(c.loop, c.curve) for c in domain.corners}
    tracks = []
    done = np.zeros(mesh.n_points, dtype=bool)
    for start in edges[:, 0]:
        if done[start]:
            continue
        cycle = [int(start)]
        done[start] = True
        v = int(following[start])
        while v != start:
            if v < 0 or done[v]:
                raise InputError(
                    f"the boundary edges of the mesh do not close up near node {cycle[-1]}"
                )
            cycle.append(v)
            done[v] = True
            v = int(following[v])
        nodes = np.array(cycle, dtype=np.int64)
        loop = int(node_curve[nodes[0], 0])
        curve = node_curve[nodes, 1]
        t = node_param[nodes]
        count = len(domain.loops[loop].curves)
        fixed = (t == 0.0) & (
            (count > 1) | np.array([(loop, int(c)) in corner_curves for c in curve])
        )
        if held is not None:
            fixed |= held[nodes]
        total = domain.loops[loop].length
        s = _arc_position(domain, loop, curve, t)
        if fixed.any():
            shift = int(np.flatnonzero(fixed)[0])
            nodes, s, fixed = np.roll(nodes, -shift), np.roll(s, -shift), np.roll(fixed, -shift)
        steps = np.mod(np.diff(s), total)
        unwrapped = s[0] + np.concatenate([[0.0], np.cumsum(steps)])
        target = np.empty_like(unwrapped)
        k = nodes.size
        if fixed.any():
            anchors = np.append(np.flatnonzero(fixed), k)
            ends = np.append(unwrapped, unwrapped[0] + total)
            for i, j in itertools.pairwise(anchors):
                target[i:j] = spacing(loop, ends[i], ends[j], j - i)[:-1]
        else:
            even = np.arange(k) * (total / k)
            target = even + np.mean(unwrapped - even)
        moving = ~fixed & (np.abs(target - unwrapped) > 1e-14 * total)
        tracks.append(_LoopTrack(loop, nodes[moving], unwrapped[moving], target[moving]))
    return tracks


def check_method(method: str) -> str:
    """``method`` if it is one of :data:`SMOOTHING_METHODS`, else an :class:`OptionError`."""
    if method not in SMOOTHING_METHODS:
        raise OptionError(
            f"unknown smoothing method {method!r}; valid choices: {', '.join(SMOOTHING_METHODS)}"
        )
    return method


def smoothed(
    mesh: QuadMesh,
    domain: Domain,
    iterations: int = DEFAULT_ITERATIONS,
    method: str = "laplace",
    *,
    spacing: Spacing = uniform_spacing,
    size_kept: float | None = None,
    held: np.ndarray | None = None,
) -> QuadMesh:
    """A copy of ``mesh`` after the smoothing of paper §7 (see the module's docstring).

    Parameters
    ----------
    mesh : QuadMesh
        With ``node_curve`` and ``node_param`` (as :func:`transfinite_mesh` makes it).
    domain : Domain
        The domain whose curves the boundary nodes lie on.
    iterations : int
        L-BFGS iterations of the interior optimisation at most (0: none, the boundary is not
        evened out either).
    method : {"none", "laplace"}
        ``"none"`` returns an unchanged copy; ``"laplace"`` is the §7 smoothing (the name the
        CLI has always had; the interior is optimised on the Winslow functional).
    spacing : Spacing
        Where boundary nodes go between fixed ones (:func:`uniform_spacing`).
    size_kept : float, optional
        The factor by which a quad's size (the square root of its area) may change at most
        (:data:`GRADED_SIZE_KEPT` for a graded mesh): moves past it are taken back as those
        that make a quad too poor are, so that the interior optimisation, which evens sizes
        out, keeps the grading. Default: no limit.
    held : (n,) bool, optional
        Nodes that do not move (a band of boundary layers: its first cell is kept exactly).

    Returns
    -------
    QuadMesh
        Same topology; moved points; ``node_curve`` / ``node_param`` of the boundary nodes
        updated. Its minimum scaled Jacobian is at least that of ``mesh``, and no quad that was
        not inverted is.

    Raises
    ------
    OptionError
        For an unknown ``method`` (the message lists the valid ones) or a negative
        ``iterations``.
    InputError
        When the mesh does not say which curve its boundary nodes lie on.
    """
    check_method(method)
    if not isinstance(iterations, int | np.integer) or iterations < 0:
        raise OptionError(f"iterations must be a non-negative integer, not {iterations!r}")
    if method == "none" or iterations == 0 or mesh.n_quads == 0:
        return replace(mesh)
    if mesh.node_curve is None or mesh.node_param is None:
        raise InputError("smoothing needs the mesh's node_curve and node_param")
    budget = WinslowSettings(iterations=int(iterations), orthogonality=ORTHOGONALITY)
    sj = scaled_jacobian(mesh.points, mesh.quads)
    best = (mesh, sj)
    # The evened boundary needs the whole interior to follow it: it is tried only on a mesh
    # whose whole interior the optimisation moves (see _optimised).
    whole = mesh.n_quads <= _ACTIVE_QUADS
    evened = _evened_boundary(mesh, domain, spacing, held) if whole else mesh
    # The evened start first: on a tie (same share above 0.95, same minimum) it is kept.
    starts = (mesh,) if evened is mesh else (evened, mesh)
    for start in starts:
        start_sj = sj if start is mesh else scaled_jacobian(start.points, start.quads)
        candidate = _optimised(start, budget, start_sj, held)
        candidate, after = _no_worse(mesh, candidate, sj, size_kept=size_kept)
        if _better(after, best[1]):
            best = (candidate, after)
    return replace(best[0]) if best[0] is mesh else best[0]


def _better(sj: np.ndarray, than: np.ndarray) -> bool:
    """Whether scaled Jacobians ``sj`` beat ``than``: more above 0.95, then a higher minimum."""
    share, other = int(np.sum(sj > GOOD_SCALED_JACOBIAN)), int(np.sum(than > GOOD_SCALED_JACOBIAN))
    return share > other or (share == other and float(sj.min()) > float(than.min()))


def _optimised(
    mesh: QuadMesh, budget: WinslowSettings, sj: np.ndarray, held: np.ndarray | None = None
) -> QuadMesh:
    """``mesh`` with the interior nodes near its poor quads moved by :func:`minimised_winslow`.

    ``sj`` ((m,) float) are the scaled Jacobians of ``mesh``. The region that moves grows
    from the quads of scaled Jacobian at most 0.95 (the poorest :data:`_ACTIVE_QUADS` / 4 of
    them at most), a ring of quads at a time, while it has fewer than :data:`_ACTIVE_QUADS`
    quads: the whole interior of a mesh of that size, the worst regions of a larger one, so
    that the cost stays bounded where the mapped blocks are good already.
    """
    quads = mesh.quads
    poor = np.flatnonzero(sj <= GOOD_SCALED_JACOBIAN)
    if poor.size == 0:
        return mesh
    seeds = _ACTIVE_QUADS // 4
    if poor.size > seeds:
        poor = poor[np.argpartition(sj[poor], seeds)[:seeds]]
    near = np.zeros(mesh.n_points, dtype=bool)
    near[quads[poor]] = True
    free = _grown_region(quads, near, _ACTIVE_QUADS) & (mesh.curve_places()[0][:, 0] < 0)
    if held is not None:
        free &= ~held
    if not free.any():
        return mesh
    sub = quads[free[quads].any(axis=1)]
    nodes, local = np.unique(sub, return_inverse=True)
    moved = minimised_winslow(mesh.points[nodes], local.reshape(-1, 4), free[nodes], budget)
    if moved is None:
        return mesh
    points = mesh.points.copy()
    points[nodes] = moved
    return mesh.with_points(points)


def _grown_region(quads: np.ndarray, near: np.ndarray, limit: int) -> np.ndarray:
    """The nodes ``near`` ((n,) bool) grown by rings: the nodes of the quads that touch them,
    again, while those quads are fewer than ``limit`` (and still grow).

    On a large mesh by :func:`quadblock.kernels.grown_region_kernel`, which visits only each
    ring's new quads: the passes over all quads here, one per ring, took 1-2 s at 10^6 quads.
    """
    near = near.copy()
    if len(quads) >= COMPILED_FROM:
        from quadblock.kernels import grown_region_kernel

        grown_region_kernel(np.ascontiguousarray(quads, dtype=np.int64), near, int(limit))
        return near
    active = near[quads].any(axis=1)
    count = int(active.sum())
    while count < min(limit, len(quads)):
        near[quads[active]] = True
        active = near[quads].any(axis=1)
        grown = int(active.sum())
        if grown == count:
            break
        count = grown
    return near


def _evened_boundary(
    mesh: QuadMesh, domain: Domain, spacing: Spacing, held: np.ndarray | None = None
) -> QuadMesh:
    """``mesh`` with its boundary nodes at their targets and the blocks they touch re-mapped;
    the ``held`` nodes ((n,) bool) stay."""
    points = mesh.points.copy()
    curve, param = (a.copy() for a in mesh.curve_places())
    moved = np.zeros(mesh.n_points, dtype=bool)
    for track in boundary_targets(mesh, domain, spacing, held):
        if track.nodes.size == 0:
            continue
        which, t, pts = _curve_at(domain, track.loop, track.target)
        points[track.nodes], curve[track.nodes, 1], param[track.nodes] = pts, which, t
        moved[track.nodes] = True
    if not moved.any():
        return mesh
    for grid in mesh.block_nodes:
        sides = np.concatenate([grid[0], grid[-1], grid[:, 0], grid[:, -1]])
        if min(grid.shape) < 3 or not moved[sides].any():
            continue
        patch = coons_patch(
            points[grid[0]], points[grid[:, -1]], points[grid[-1]], points[grid[:, 0]]
        )
        points[grid[1:-1, 1:-1]] = patch[1:-1, 1:-1]
    return replace(mesh, points=points, node_curve=curve, node_param=param)


def _no_worse(
    before: QuadMesh, after: QuadMesh, sj_before: np.ndarray, *, size_kept: float | None = None
) -> tuple[QuadMesh, np.ndarray]:
    """``after`` with the moves that made a quad too poor taken back, in halves.

    A quad is too poor when its scaled Jacobian is below both its own value in ``before`` and
    the minimum of ``before`` (or 0) by more than round-off, or, with ``size_kept``, when its
    area changed by more than ``size_kept²`` either way. Its interior nodes go half of the way
    back to where ``before`` has them, then half of that, and after :data:`_HALVINGS` halvings
    all the way; its boundary nodes go back at once (a move along a curve is not a straight
    line). Moving nodes back changes the quads around them, so the test runs again on those
    until none is too poor; every round shortens a move, so this ends, at worst with
    ``before`` itself.

    Returns
    -------
    mesh : QuadMesh
    sj : (m,) float
        Its scaled Jacobians.
    """
    # Below the floor by round-off only is not too poor: which of two mirror-image quads at
    # the floor falls below it is decided by rounding (SCALED_JACOBIAN_ROUNDING).
    floor = np.minimum(sj_before, max(float(sj_before.min()), 0.0)) - SCALED_JACOBIAN_ROUNDING
    start, move = before.points, after.points - before.points
    curve, param = (a.copy() for a in after.curve_places())
    curve_before, param_before = before.curve_places()
    on_boundary = curve_before[:, 0] >= 0
    share = np.ones(before.n_points)
    points = after.points.copy()
    sj = sj_before.copy()
    # Only quads with a moved node can change; the rounds below look at those only.
    changed = np.flatnonzero((move != 0).any(axis=1)[before.quads].any(axis=1))
    quads = before.quads[changed]
    check = np.arange(changed.size)
    area_before = signed_area(before.points, quads) if size_kept is not None else None
    while check.size:
        sj[changed[check]] = scaled_jacobian(points, quads[check])
        too_poor = sj[changed[check]] < floor[changed[check]]
        if area_before is not None and size_kept is not None:
            ratio = signed_area(points, quads[check]) / area_before[check]
            # (a quad inverted before has no size to keep: the scaled Jacobian rules it)
            too_poor |= (area_before[check] > 0) & (
                (ratio > size_kept**2) | (ratio < size_kept**-2)
            )
        poor = check[too_poor]
        if poor.size == 0:
            break
        nodes = np.unique(quads[poor])
        nodes = nodes[share[nodes] > 0]
        share[nodes] = np.where(
            on_boundary[nodes] | (share[nodes] <= 0.5**_HALVINGS), 0.0, 0.5 * share[nodes]
        )
        points[nodes] = start[nodes] + share[nodes, None] * move[nodes]
        back = nodes[share[nodes] == 0]
        points[back] = start[back]
        curve[back], param[back] = curve_before[back], param_before[back]
        touched = np.zeros(before.n_points, dtype=bool)
        touched[nodes] = True
        check = np.flatnonzero(touched[quads].any(axis=1))
    return replace(after, points=points, node_curve=curve, node_param=param), sj
