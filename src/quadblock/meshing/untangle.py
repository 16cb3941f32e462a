"""Untangling of folded transfinite blocks by Winslow smoothing (paper §7, before smoothing).

A Coons patch is exact on its four sides but knows nothing of the domain between them: in a
strongly curved block (an S-shaped band meshed as one block, say), the sides' node
distributions shift against each other, the straight blends of the patch cut across the
concave side and quads fold. The smoothing of :mod:`~quadblock.meshing.smooth` never
lowers the worst quad, so it does not repair them. Structured-grid generators repair them with
elliptic grid generation: the block's interior is the solution of the Winslow equations
(Winslow 1967; Thompson, Warsi & Mastin, *Numerical Grid Generation*, 1985, ch. 6)

    alpha x_xixi - 2 beta x_xieta + gamma x_etaeta = 0,
    alpha = |x_eta|^2,  beta = x_xi . x_eta,  gamma = |x_xi|^2,

in computational coordinates ``(xi, eta) = (i, j)``, with the boundary nodes fixed. They are
the Euler-Lagrange equations of the smoothness functional ``int (alpha + gamma) / J``
(Brackbill & Saltzman 1982), whose discrete form on the corners of the quads (Knupp,
*Winslow smoothing on two-dimensional unstructured meshes*, 1999) is

    F = sum over quads, corners k of (|a_k|^2 + |b_k|^2) / J_k,

``a_k, b_k`` the two edges out of corner ``k`` and ``J_k = a_k x b_k`` its corner Jacobian.
Here ``F`` is minimised over the block's interior nodes rather than the finite-difference
equations iterated point by point: started on a fold, the point iteration can converge to a
grid that is still folded (on glyph_S it settles with a worst scaled Jacobian of -0.11), and
``F`` itself is infinite across ``J = 0``. With the Jacobian regularised as
``r(J) = (J + sqrt(J^2 + 4 delta^2)) / 2`` (Escobar et al., *Simultaneous untangling and
smoothing of tetrahedral meshes*, 2003) it is finite everywhere and its minimum pushes every
corner to the positive side. ``delta`` follows the worst corner, round after round, until the
block is untangled; then a last round with a vanishing ``delta`` (``r(J) = J`` where ``J > 0``,
a barrier at ``J = 0``) moves it towards the Winslow grid without folding it again. Functional
and gradient are numpy expressions over the quads' corners (:func:`winslow`, the corner
Jacobians of :mod:`quadblock.quality`), a compiled loop on a large mesh
(:func:`quadblock.kernels.winslow_kernel`); the minimiser is scipy's L-BFGS-B
(:func:`minimised_winslow`). The smoothing of :mod:`~quadblock.meshing.smooth` minimises the
same functional over the whole mesh.

Only blocks with an inverted or degenerate quad are touched, only their interior nodes move
(the sides, which neighbouring blocks share, stay), and a block that is still folded when its
budget is spent keeps its transfinite interior (validation then reports the fold).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadblock.meshing.model import QuadMesh
from quadblock.quality import (
    COMPILED_FROM,
    NEXT_CORNER,
    PREVIOUS_CORNER,
    corner_cross,
    corner_jacobians,
    edge_vectors,
    scaled_jacobian,
)

#: Rounds of minimisation per folded block, each with its own ``delta``.
DEFAULT_ROUNDS = 10
#: L-BFGS iterations per round.
DEFAULT_ITERATIONS = 200
#: ``delta = sqrt(eps (eps - J_min))`` while the worst corner Jacobian ``J_min`` (in units of
#: the block's median quad area) is below ``eps`` (Escobar et al. 2003).
_EPS = 0.1
#: ``delta`` of the last round, on an untangled block: ``r(J) = J`` to a relative 1e-16 at the
#: block's median Jacobian, and a barrier at ``J = 0``.
_BARRIER = 1e-8


def grid_quads(shape: tuple[int, int]) -> np.ndarray:
    """The quads of a structured ``(nj + 1, ni + 1)`` grid of nodes numbered row by row.

    Returns
    -------
    quads : (nj * ni, 4) int
        Quad ``[j, i]`` is ``[j, i], [j, i+1], [j+1, i+1], [j+1, i]``, counter-clockwise when
        ``i`` runs along x and ``j`` along y.
    """
    ids = np.arange(shape[0] * shape[1]).reshape(shape)
    corners = (ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1])
    return np.stack(corners, axis=-1).reshape(-1, 4)


def grid_corner_cross(grid: np.ndarray) -> np.ndarray:
    """The corner Jacobians of the quads of a structured block.

    Parameters
    ----------
    grid : (nj + 1, ni + 1, 2) float
        Node ``[j, i]`` of the block; its quads are ``[j, i], [j, i+1], [j+1, i+1], [j+1, i]``.

    Returns
    -------
    cross : (4, nj, ni) float
        At corner ``k`` of each quad, :func:`quadblock.quality.corner_jacobians`: positive
        everywhere on a block with no inverted or degenerate quad.

    Examples
    --------
    >>> g = np.stack(np.meshgrid([0.0, 1.0], [0.0, 2.0]), axis=-1)
    >>> grid_corner_cross(g)[:, 0, 0].tolist()
    [2.0, 2.0, 2.0, 2.0]
    """
    nj, ni = grid.shape[0] - 1, grid.shape[1] - 1
    cross = corner_jacobians(grid.reshape(-1, 2), grid_quads(grid.shape[:2]))
    return cross.T.reshape(4, nj, ni)


def folded_blocks(mesh: QuadMesh) -> np.ndarray:
    """The blocks of ``mesh`` that have a quad with a corner Jacobian ``<= 0``.

    The test of :func:`~quadblock.meshing.validate.validate_mesh`'s orientation check: a quad
    whose scaled Jacobian is not positive.

    Returns
    -------
    blocks : (k,) int
        Sorted block ids; none for a mesh without ``block_nodes``.
    """
    if not mesh.block_nodes:
        return np.zeros(0, dtype=np.int64)
    bad = scaled_jacobian(mesh.points, mesh.quads) <= 0.0
    return np.unique(mesh.block_ids[bad]).astype(np.int64)


def winslow(
    points: np.ndarray, quads: np.ndarray, delta: float, orthogonality: float = 0.0
) -> tuple[float, np.ndarray]:
    """The regularised discrete Winslow functional of a quad mesh and its gradient.

    ``F = sum over quads, corners k of (|e[k-1]|^2 + |e[k]|^2) / r(J_k)`` with ``J_k`` the
    corner Jacobian (:func:`quadblock.quality.corner_cross`) and
    ``r(J) = (J + sqrt(J^2 + 4 delta^2)) / 2``. Each term is the condition number of the
    corner's Jacobian matrix, 2 for a square corner, whatever the element's size. With
    ``orthogonality = mu`` the functional also has ``mu (e[k-1] . e[k])^2 / r(J_k)^2``, the
    ``cot^2`` of the corner's angle: it asks for right angles alone, not for equal sides.

    Parameters
    ----------
    points : (n, 2) float
    quads : (m, 4) int
    delta : float
        Regularisation, in the units of ``J`` (a small value is a barrier at ``J = 0``).
    orthogonality : float
        Weight of the ``cot^2`` terms.

    Returns
    -------
    value : float
    gradient : (n, 2) float
        ``dF / dpoints``.
    """
    value, gradient, _ = _winslow_terms(points, quads, delta, orthogonality)
    return value, gradient


def _winslow_terms(points, quads, delta: float, orthogonality: float):
    """:func:`winslow`'s value and gradient, and the smallest corner Jacobian it met.

    From :data:`~quadblock.quality.COMPILED_FROM` quads on, one compiled loop over them
    (:func:`quadblock.kernels.winslow_kernel`): the numpy form below took 15 ms per
    evaluation of the 20,000-quad region that the smoothing of a 10^6-quad mesh moves.
    """
    if len(quads) >= COMPILED_FROM:
        from quadblock.kernels import as_mesh_arrays, winslow_kernel

        points, quads = as_mesh_arrays(points, quads)
        return winslow_kernel(points, quads, float(delta), float(orthogonality))
    value, gradient, jac = _winslow_numpy(points, quads, delta, orthogonality)
    return value, gradient, float(jac.min()) if jac.size else np.inf


def _winslow_numpy(points, quads, delta: float, orthogonality: float):
    """:func:`winslow`'s value and gradient, and the corner Jacobians ``(m, 4)`` it used."""
    ex, ey = edge_vectors(points, quads)
    jac = corner_cross(ex, ey)
    delta2 = delta * delta
    root = np.sqrt(jac * jac + 4.0 * delta2)
    # r(J) > 0 for every J and dr/dJ = r / root; for J < 0 it is computed as
    # 2 delta^2 / (root - J), which does not cancel to 0.
    r = 0.5 * (jac + root)
    neg = jac < 0
    r[neg] = 2.0 * delta2 / (root[neg] - jac[neg])
    length2 = ex * ex + ey * ey
    num = length2 + length2[:, PREVIOUS_CORNER]
    two_over_r = 2.0 / r
    value = float(np.sum(num * (0.5 * two_over_r)))
    w = num / (r * root)
    # Corner k joins the previous edge p = e[k-1] and the current one c = e[k]:
    # J = p x c, dJ/dc = (-p_y, p_x), dJ/dp = (c_y, -c_x), and d(num / r) = 2 e / r - w dJ.
    px, py = ex[:, PREVIOUS_CORNER], ey[:, PREVIOUS_CORNER]
    cx, cy = two_over_r * ex + w * py, two_over_r * ey - w * px
    qx, qy = two_over_r * px - w * ey, two_over_r * py + w * ex
    if orthogonality:
        # mu (p . c)^2 / r^2, cot^2 of the corner's angle: the angle alone, not the aspect.
        dot = px * ex + py * ey
        value += orthogonality * float(np.sum((dot / r) ** 2))
        u = 2.0 * orthogonality * dot / (r * r)
        v = u * dot / root
        cx += u * px + v * py
        cy += u * py - v * px
        qx += u * ex - v * ey
        qy += u * ey + v * ex
    gx = cx + qx[:, NEXT_CORNER]
    gy = cy + qy[:, NEXT_CORNER]
    # Edge k is node k + 1 minus node k.
    n = len(points)
    flat = np.asarray(quads, dtype=np.int64).ravel()
    gradient = np.empty((n, 2))
    for axis, g in enumerate((gx, gy)):
        per_node = g[:, PREVIOUS_CORNER] - g
        gradient[:, axis] = np.bincount(flat, weights=per_node.ravel(), minlength=n)
    return value, gradient, jac


@dataclass(frozen=True)
class WinslowSettings:
    """What :func:`minimised_winslow` minimises and how hard it tries.

    Attributes
    ----------
    rounds : int
        Minimisations of the regularised functional at most while a corner is inverted, each
        with the ``delta`` of the worst corner before it.
    iterations : int
        L-BFGS iterations per round at most, and of the last (barrier) round.
    orthogonality : float
        Weight ``mu`` of the corners' ``cot^2`` added to the functional (:func:`winslow`):
        0 is Winslow's functional alone.
    """

    rounds: int = DEFAULT_ROUNDS
    iterations: int = DEFAULT_ITERATIONS
    orthogonality: float = 0.0


def minimised_winslow(
    points: np.ndarray,
    quads: np.ndarray,
    free: np.ndarray,
    budget: WinslowSettings,
) -> np.ndarray | None:
    """``points`` with the ``free`` nodes moved to lower the Winslow functional (:func:`winslow`).

    While a corner is inverted, rounds of the regularised functional untangle the mesh; once
    none is, a round with a vanishing ``delta`` (a barrier at ``J = 0``) moves it towards the
    Winslow mesh without folding it again.

    Parameters
    ----------
    points : (n, 2) float
    quads : (m, 4) int
    free : (n,) bool
        The nodes that may move; the others stay exactly where they are.
    budget : WinslowSettings

    Returns
    -------
    points : (n, 2) float or None
        Every corner Jacobian positive; None when the rounds end with a fold still there (or
        no node is free).
    """
    points = np.asarray(points, dtype=float)
    free = np.asarray(free, dtype=bool)
    if not free.any():
        return None
    # Work in units where the median corner Jacobian is 1: delta, eps and L-BFGS's tolerances
    # are then the same for a font glyph and a part in metres.
    centre = points.mean(axis=0)
    scale = float(np.sqrt(np.median(np.abs(corner_jacobians(points, quads)))))
    if not np.isfinite(scale) or scale <= 0:
        return None
    problem = _FreeNodes((points - centre) / scale, quads, free, budget)
    z = problem.work[free].ravel()
    for _ in range(budget.rounds):
        low = problem.worst(z)
        if low > 0:
            break
        z = problem.minimised(z, float(np.sqrt(_EPS * (_EPS - low))), stop_when_untangled=True)
    if problem.worst(z) <= 0:
        return None
    # Untangled: the barrier round settles it towards the Winslow mesh and cannot fold it.
    polished = problem.minimised(z, _BARRIER, stop_when_untangled=False)
    if problem.worst(polished) > 0:
        z = polished
    problem.work[free] = z.reshape(-1, 2)
    out = problem.work * scale + centre
    # The fixed nodes exactly as they were (the round trip through the units may round them).
    out[~free] = points[~free]
    return out


class _FreeNodes:
    """The Winslow functional of a mesh as a function of its free nodes' coordinates ``z``.

    ``work`` (n, 2) holds the mesh in working units; each evaluation writes ``z`` into it.
    """

    def __init__(
        self, work: np.ndarray, quads: np.ndarray, free: np.ndarray, budget: WinslowSettings
    ):
        self.work, self.quads, self.free, self.budget = work, quads, free, budget
        # The worst corner of the last point evaluated: L-BFGS-B's new iterate is that point
        # as a rule, and its stop test then costs no second pass over the corners.
        self._last_point: np.ndarray | None = None
        self._last_worst = 0.0

    def worst(self, z: np.ndarray) -> float:
        """The smallest corner Jacobian with the free nodes at ``z``."""
        self.work[self.free] = z.reshape(-1, 2)
        return float(corner_jacobians(self.work, self.quads).min())

    def _value(self, z: np.ndarray, delta: float):
        self.work[self.free] = z.reshape(-1, 2)
        orthogonality = self.budget.orthogonality
        value, gradient, worst = _winslow_terms(self.work, self.quads, delta, orthogonality)
        self._last_point, self._last_worst = z.copy(), worst
        if not np.isfinite(value):
            # The barrier's inverted side: a value L-BFGS-B's line search backs off from.
            return 1e300, np.zeros_like(z)
        return value, gradient[self.free].ravel()

    def minimised(self, z: np.ndarray, delta: float, *, stop_when_untangled: bool) -> np.ndarray:
        """One round of L-BFGS-B from ``z`` on the functional regularised by ``delta``."""
        from scipy.optimize import minimize
        from threadpoolctl import threadpool_limits

        best = [z]
        self._last_point, self._last_worst = None, 0.0

        def callback(intermediate_result):
            best[0] = x = intermediate_result.x
            if not stop_when_untangled:
                return
            seen = self._last_point
            cached = seen is not None and np.array_equal(x, seen)
            if (self._last_worst if cached else self.worst(x)) > 0:
                raise StopIteration

        def fun(z):
            return self._value(z, delta)

        # One BLAS thread: L-BFGS-B's many tiny BLAS calls are several times slower threaded.
        with threadpool_limits(limits=1, user_api="blas"):
            result = minimize(
                fun,
                z,
                jac=True,
                method="L-BFGS-B",
                callback=callback,
                options={"maxiter": self.budget.iterations},
            )
        return result.x if fun(result.x)[0] < 1e300 else best[0]


def untangle_grid(
    grid: np.ndarray,
    rounds: int = DEFAULT_ROUNDS,
    iterations: int = DEFAULT_ITERATIONS,
) -> np.ndarray | None:
    """The Winslow grid of a folded structured block, its sides fixed.

    Parameters
    ----------
    grid : (nj + 1, ni + 1, 2) float
        The block's nodes ``[j, i]`` (its transfinite interpolation, say).
    rounds, iterations : int
        The :class:`WinslowSettings`.

    Returns
    -------
    grid : (nj + 1, ni + 1, 2) float or None
        The sides of ``grid`` unchanged and an interior in which every corner Jacobian is
        positive; None when the rounds end with a fold still there (or the block has no
        interior node to move).
    """
    grid = np.asarray(grid, dtype=float)
    if grid.shape[0] < 3 or grid.shape[1] < 3:
        return None
    free = np.zeros(grid.shape[:2], dtype=bool)
    free[1:-1, 1:-1] = True
    out = minimised_winslow(
        grid.reshape(-1, 2),
        grid_quads(grid.shape[:2]),
        free.ravel(),
        WinslowSettings(rounds, iterations),
    )
    return None if out is None else out.reshape(grid.shape)


def untangled(
    mesh: QuadMesh,
    rounds: int = DEFAULT_ROUNDS,
    iterations: int = DEFAULT_ITERATIONS,
) -> QuadMesh:
    """``mesh`` with the interior of every folded block replaced by its Winslow grid.

    Parameters
    ----------
    mesh : QuadMesh
        With ``block_nodes`` (as :func:`~quadblock.meshing.transfinite.transfinite_mesh`
        makes it).
    rounds, iterations : int
        The budget of :func:`untangle_grid` per block.

    Returns
    -------
    QuadMesh
        ``mesh`` itself when no block is folded; else a copy in which only interior nodes of
        folded blocks moved. A block that :func:`untangle_grid` cannot untangle keeps its
        nodes.
    """
    folded = folded_blocks(mesh)
    if folded.size == 0 or not mesh.block_nodes:
        return mesh
    points = mesh.points.copy()
    moved = False
    for b in folded:
        nodes = mesh.block_nodes[b]
        grid = untangle_grid(points[nodes], rounds, iterations)
        if grid is not None:
            points[nodes[1:-1, 1:-1]] = grid[1:-1, 1:-1]
            moved = True
    return mesh.with_points(points) if moved else mesh
