"""Untangling of folded transfinite blocks by Winslow smoothing (paper §7, before smoothing).

A Coons patch is exact on its four sides but knows nothing of the domain between them: in a
strongly curved block (an S-shaped band meshed as one block, say), the sides' node
distributions shift against each other, the straight blends of the patch cut across the
concave side and quads fold. The smart Laplacian of :mod:`~quadblock.meshing.smooth` never
lowers the worst quad, so it cannot repair them. Structured-grid generators repair them with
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
and gradient are numpy expressions over the block's ``(j, i)`` grid; the minimiser is scipy's
L-BFGS-B.

Only blocks with an inverted or degenerate quad are touched, only their interior nodes move
(the sides, which neighbouring blocks share, stay), and a block that is still folded when its
budget is spent keeps its transfinite interior (validation then reports the fold).
"""

from __future__ import annotations

import numpy as np

from quadblock.meshing.model import QuadMesh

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


def grid_corner_cross(grid: np.ndarray) -> np.ndarray:
    """The corner Jacobians of the quads of a structured block.

    Parameters
    ----------
    grid : (nj + 1, ni + 1, 2) float
        Node ``[j, i]`` of the block; its quads are ``[j, i], [j, i+1], [j+1, i+1], [j+1, i]``.

    Returns
    -------
    cross : (4, nj, ni) float
        At corner ``k`` of each quad, ``(p[k+1] - p[k]) x (p[k-1] - p[k])``, as
        :func:`~quadblock.meshing.validate.corner_cross` computes it: positive everywhere on a
        block with no inverted or degenerate quad.

    Examples
    --------
    >>> g = np.stack(np.meshgrid([0.0, 1.0], [0.0, 2.0]), axis=-1)
    >>> grid_corner_cross(g)[:, 0, 0].tolist()
    [2.0, 2.0, 2.0, 2.0]
    """
    return _corner_cross(grid[..., 0], grid[..., 1])


def _sides(x: np.ndarray, y: np.ndarray):
    """The quads' edge vectors of a block: ``(hx, hy)`` along ``i``, ``(vx, vy)`` along ``j``.

    Quad ``[j, i]`` has ``h[j, i]`` at the bottom, ``h[j + 1, i]`` at the top, ``v[j, i]`` on
    the left and ``v[j, i + 1]`` on the right, and its corner Jacobians are the cross products
    ``bottom x left, bottom x right, top x right, top x left`` (corners 0 to 3). Each edge is
    one subtraction, the same as in
    :func:`~quadblock.meshing.validate.corner_cross`, so the signs agree exactly with it.
    """
    return np.diff(x, axis=1), np.diff(y, axis=1), np.diff(x, axis=0), np.diff(y, axis=0)


#: ``(rows of h, columns of v)`` of corners 0 to 3 (see :func:`_sides`).
_PAIRS = (
    (slice(None, -1), slice(None, -1)),
    (slice(None, -1), slice(1, None)),
    (slice(1, None), slice(1, None)),
    (slice(1, None), slice(None, -1)),
)


def _corner_cross(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:func:`grid_corner_cross` of the grid whose coordinates are ``x, y`` ((nj+1, ni+1))."""
    hx, hy, vx, vy = _sides(x, y)
    out = np.empty((4, x.shape[0] - 1, x.shape[1] - 1))
    for k, (rows, cols) in enumerate(_PAIRS):
        out[k] = hx[rows] * vy[:, cols] - hy[rows] * vx[:, cols]
    return out


def _is_folded(x: np.ndarray, y: np.ndarray) -> bool:
    """Whether a corner Jacobian of the block ``x, y`` is ``<= 0`` (:func:`_corner_cross`)."""
    hx, hy, vx, vy = _sides(x, y)
    # Into two buffers, one corner at a time: this runs on every block of every mesh.
    cross = np.empty((x.shape[0] - 1, x.shape[1] - 1))
    other = np.empty_like(cross)
    for rows, cols in _PAIRS:
        np.multiply(hx[rows], vy[:, cols], out=cross)
        cross -= np.multiply(hy[rows], vx[:, cols], out=other)
        if cross.min() <= 0.0:
            return True
    return False


def folded_blocks(mesh: QuadMesh) -> np.ndarray:
    """The blocks of ``mesh`` that have a quad with a corner Jacobian ``<= 0``.

    The test of :func:`~quadblock.meshing.validate.validate_mesh`'s orientation check, block by
    block on the structured grids (slices, no gathering of the quads' corners).

    Returns
    -------
    blocks : (k,) int
        Sorted block ids; none for a mesh without ``block_nodes``.
    """
    x, y = mesh.points[:, 0], mesh.points[:, 1]
    folded = [
        b
        for b, nodes in enumerate(mesh.block_nodes)
        if min(nodes.shape) > 1 and _is_folded(x[nodes], y[nodes])
    ]
    return np.array(folded, dtype=np.int64)


def _place(z: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
    """Write ``z`` (the interior ``x`` then ``y``, row by row) into the interior of ``x, y``."""
    inner = (x.shape[0] - 2, x.shape[1] - 2)
    half = z.size // 2
    x[1:-1, 1:-1] = z[:half].reshape(inner)
    y[1:-1, 1:-1] = z[half:].reshape(inner)


def _winslow(z: np.ndarray, x: np.ndarray, y: np.ndarray, delta: float) -> tuple[float, np.ndarray]:
    """The regularised Winslow functional of a block and its gradient in the interior nodes.

    ``x, y`` ((nj + 1, ni + 1) float) hold the fixed sides; their interior is overwritten with
    ``z``, the interior ``x`` then ``y`` row by row. ``delta`` regularises the corner Jacobians.
    At each corner the two edges are a bottom or top edge ``h`` and a left or right edge ``v``
    of the quad (:func:`_sides`), up to sign, so the corner's term is
    ``(|h|^2 + |v|^2) / r(h x v)`` and the gradient is taken in the edges, then in the nodes.
    """
    _place(z, x, y)
    hx, hy, vx, vy = _sides(x, y)
    ghx, ghy, gvx, gvy = (np.zeros_like(a) for a in (hx, hy, vx, vy))
    delta2 = delta * delta
    value = 0.0
    for rows, cols in _PAIRS:
        ax, ay, bx, by = hx[rows], hy[rows], vx[:, cols], vy[:, cols]
        jac = ax * by - ay * bx
        root = np.sqrt(jac * jac + 4.0 * delta2)
        # r(J) = (J + root) / 2 > 0 for every J, and dr/dJ = r / root; for J < 0 it is
        # computed as 2 delta^2 / (root - J), which does not cancel to 0.
        r = 0.5 * (jac + root)
        neg = jac < 0
        r[neg] = 2.0 * delta2 / (root[neg] - jac[neg])
        two_over_r = 2.0 / r
        num = ax * ax + ay * ay + bx * bx + by * by
        value += float(np.sum(num * (0.5 * two_over_r)))
        w = num / (r * root)
        # d/da of num / r(J) is 2 a / r - w dJ/da, with dJ/da = (by, -bx), dJ/db = (-ay, ax).
        ghx[rows] += two_over_r * ax - w * by
        ghy[rows] += two_over_r * ay + w * bx
        gvx[:, cols] += two_over_r * bx + w * ay
        gvy[:, cols] += two_over_r * by - w * ax
    # An edge is its end node minus its start node.
    gx, gy = np.zeros_like(x), np.zeros_like(y)
    for g, gh, gv in ((gx, ghx, gvx), (gy, ghy, gvy)):
        g[:, 1:] += gh
        g[:, :-1] -= gh
        g[1:, :] += gv
        g[:-1, :] -= gv
    return value, np.concatenate([gx[1:-1, 1:-1].ravel(), gy[1:-1, 1:-1].ravel()])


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
    rounds : int
        Minimisations of the regularised functional at most, each with the ``delta`` of the
        worst corner before it; each stops as soon as no corner is inverted.
    iterations : int
        L-BFGS iterations per round at most, and of the last (barrier) round.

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
    # Work in units where the median corner Jacobian is 1: delta, eps and L-BFGS's tolerances
    # are then the same for a font glyph and a part in metres.
    centre = grid.reshape(-1, 2).mean(axis=0)
    scale = float(np.sqrt(np.median(np.abs(grid_corner_cross(grid)))))
    if not np.isfinite(scale) or scale <= 0:
        return None
    x = (grid[..., 0] - centre[0]) / scale
    y = (grid[..., 1] - centre[1]) / scale
    z = np.concatenate([x[1:-1, 1:-1].ravel(), y[1:-1, 1:-1].ravel()])

    def worst(z: np.ndarray) -> float:
        _place(z, x, y)
        return float(_corner_cross(x, y).min())

    def run(z: np.ndarray, delta: float, stop_when_untangled: bool) -> np.ndarray:
        from scipy.optimize import minimize
        from threadpoolctl import threadpool_limits

        best = [z]

        def fun(z):
            value, gradient = _winslow(z, x, y, delta)
            # The barrier's inverted side: a value L-BFGS-B's line search backs off from.
            return (value, gradient) if np.isfinite(value) else (1e300, np.zeros_like(z))

        def callback(intermediate_result):
            best[0] = intermediate_result.x
            if stop_when_untangled and worst(best[0]) > 0:
                raise StopIteration

        # One BLAS thread: L-BFGS-B's many tiny BLAS calls are several times slower threaded.
        with threadpool_limits(limits=1, user_api="blas"):
            result = minimize(
                fun,
                z,
                jac=True,
                method="L-BFGS-B",
                callback=callback,
                options={"maxiter": iterations},
            )
        return result.x if np.isfinite(fun(result.x)[0]) else best[0]

    for _ in range(rounds):
        low = worst(z)
        if low > 0:
            break
        z = run(z, float(np.sqrt(_EPS * (_EPS - low))), True)
    if worst(z) <= 0:
        return None
    # Untangled: the barrier round settles it towards the Winslow grid and cannot fold it.
    polished = run(z, _BARRIER, False)
    if worst(polished) > 0:
        z = polished
    _place(z, x, y)
    out = np.stack([x * scale + centre[0], y * scale + centre[1]], axis=-1)
    # The sides exactly as they were (the round trip through the units may round them).
    out[0], out[-1], out[:, 0], out[:, -1] = grid[0], grid[-1], grid[:, 0], grid[:, -1]
    return out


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
