"""Compiled loops over the quads of a large mesh: quality measures, Winslow, region growth.

The numpy forms of these (:mod:`quadblock.quality`, :mod:`quadblock.meshing.untangle`,
:mod:`quadblock.meshing.smooth`) write some ten to twenty arrays of ``(m, 4)`` floats per call:
at 10^6 quads those passes over memory cost more than the arithmetic. Here each is one loop
over the quads, compiled by numba, with the corners of each quad in registers. The arithmetic
is the numpy forms' own, expression by expression, so the values agree to round-off (sums are
taken in another order; tests/test_kernels.py checks it).

numba's import and first call cost about 0.6 s of CPU in a process, so the callers take these
kernels only from :data:`quadblock.quality.COMPILED_FROM` quads on and import this module
where they call it: ``import quadblock``, the CLI's start and small meshes never load numba.
The compiled code is cached next to this file (``cache=True``): only a fresh install compiles.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_TINY = float(np.finfo(float).tiny)


def as_mesh_arrays(points, quads) -> tuple[np.ndarray, np.ndarray]:
    """``points`` as ``(n, 2)`` float64 and ``quads`` as ``(m, 4)`` int64, both C-contiguous:
    the one signature the kernels are compiled for (no copy when they are so already)."""
    points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
    quads = np.ascontiguousarray(np.asarray(quads, dtype=np.int64).reshape(-1, 4))
    return points, quads


@njit(cache=True, nogil=True)
def scaled_jacobian_kernel(points: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """:func:`quadblock.quality.scaled_jacobian` of ``quads`` ((m, 4) int64) over ``points``
    ((n, 2) float64): ``(m,)`` float, 0 where an edge has zero length."""
    m = quads.shape[0]
    out = np.empty(m)
    ex = np.empty(4)
    ey = np.empty(4)
    length = np.empty(4)
    for q in range(m):
        degenerate = False
        for k in range(4):
            a, b = quads[q, k], quads[q, (k + 1) % 4]
            ex[k] = points[b, 0] - points[a, 0]
            ey[k] = points[b, 1] - points[a, 1]
            length[k] = np.hypot(ex[k], ey[k])
            if length[k] <= _TINY:
                degenerate = True
        if degenerate:
            out[q] = 0.0
            continue
        worst = np.inf
        for k in range(4):
            p = (k + 3) % 4
            denom = length[p] * length[k]
            if denom <= 0.0:
                denom = 1.0
            value = (ex[p] * ey[k] - ey[p] * ex[k]) / denom
            if value < worst:
                worst = value
        out[q] = worst
    return out


@njit(cache=True, nogil=True)
def winslow_kernel(
    points: np.ndarray, quads: np.ndarray, delta: float, orthogonality: float
) -> tuple[float, np.ndarray, float]:
    """:func:`quadblock.meshing.untangle.winslow`'s value and gradient ((n, 2) float), and the
    smallest corner Jacobian, of ``quads`` ((m, 4) int64) over ``points`` ((n, 2) float64).

    Corner ``k`` joins the previous edge ``p = e[k-1]`` and the current one ``c = e[k]``;
    ``J = p x c``, ``dJ/dc = (-p_y, p_x)``, ``dJ/dp = (c_y, -c_x)``. Edge ``k`` is node
    ``k + 1`` minus node ``k``, so the derivative by an edge goes to its head with a plus
    and to its tail with a minus.
    """
    n = points.shape[0]
    gradient = np.zeros((n, 2))
    ex = np.empty(4)
    ey = np.empty(4)
    delta2 = delta * delta
    value = 0.0
    worst = np.inf
    for q in range(quads.shape[0]):
        for k in range(4):
            a, b = quads[q, k], quads[q, (k + 1) % 4]
            ex[k] = points[b, 0] - points[a, 0]
            ey[k] = points[b, 1] - points[a, 1]
        for k in range(4):
            p = (k + 3) % 4
            px, py, cx, cy = ex[p], ey[p], ex[k], ey[k]
            jac = px * cy - py * cx
            if jac < worst:
                worst = jac
            root = np.sqrt(jac * jac + 4.0 * delta2)
            # r(J) > 0 for every J; for J < 0 it is 2 delta^2 / (root - J), which does not
            # cancel to 0.
            r = 2.0 * delta2 / (root - jac) if jac < 0.0 else 0.5 * (jac + root)
            num = cx * cx + cy * cy + px * px + py * py
            two_over_r = 2.0 / r
            value += num * (0.5 * two_over_r)
            w = num / (r * root)
            gcx = two_over_r * cx + w * py
            gcy = two_over_r * cy - w * px
            gpx = two_over_r * px - w * cy
            gpy = two_over_r * py + w * cx
            if orthogonality != 0.0:
                dot = px * cx + py * cy
                value += orthogonality * (dot / r) ** 2
                u = 2.0 * orthogonality * dot / (r * r)
                v = u * dot / root
                gcx += u * px + v * py
                gcy += u * py - v * px
                gpx += u * cx - v * cy
                gpy += u * cy + v * cx
            # c runs from node k to node k + 1; p from node k - 1 to node k.
            tail, head, before = quads[q, k], quads[q, (k + 1) % 4], quads[q, p]
            gradient[head, 0] += gcx
            gradient[head, 1] += gcy
            gradient[tail, 0] += gpx - gcx
            gradient[tail, 1] += gpy - gcy
            gradient[before, 0] -= gpx
            gradient[before, 1] -= gpy
    return value, gradient, worst


@njit(cache=True, nogil=True)
def quad_measures_kernel(points: np.ndarray, quads: np.ndarray):
    """The per-quad measures of :func:`quadblock.quality.quad_quality` in one pass.

    Returns
    -------
    scaled_jacobian, min_angle, aspect_ratio, signed_area : (m,) float
        As :func:`~quadblock.quality.scaled_jacobian`, :func:`~quadblock.quality.min_angle`
        (degrees), :func:`~quadblock.quality.aspect_ratio` and
        :func:`~quadblock.quality.signed_area` compute them.
    """
    m = quads.shape[0]
    sj, angle, aspect, area = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    ex, ey, length = np.empty(4), np.empty(4), np.empty(4)
    for q in range(m):
        degenerate = False
        twice_area = 0.0
        for k in range(4):
            a, b = quads[q, k], quads[q, (k + 1) % 4]
            ex[k] = points[b, 0] - points[a, 0]
            ey[k] = points[b, 1] - points[a, 1]
            length[k] = np.hypot(ex[k], ey[k])
            degenerate |= length[k] <= _TINY
            twice_area += points[a, 0] * points[b, 1] - points[a, 1] * points[b, 0]
        area[q] = 0.5 * twice_area
        worst, cosine_max = np.inf, -np.inf
        for k in range(4):
            p = (k + 3) % 4
            denom = length[p] * length[k]
            flat = denom <= 0.0
            if flat:
                denom = 1.0
            value = (ex[p] * ey[k] - ey[p] * ex[k]) / denom
            worst = min(worst, value)
            cosine = 1.0 if flat else -(ex[p] * ex[k] + ey[p] * ey[k]) / denom
            cosine_max = max(cosine_max, min(max(cosine, -1.0), 1.0))
        sj[q] = 0.0 if degenerate else worst
        angle[q] = np.degrees(np.arccos(cosine_max))
        cross = abs(ex[0] * ey[1] - ey[0] * ex[1]) + abs(ex[2] * ey[3] - ey[2] * ex[3])
        longest = max(max(length[0], length[1]), max(length[2], length[3]))
        total = length[0] + length[1] + length[2] + length[3]
        aspect[q] = 0.5 * longest * total / cross if cross > _TINY else np.inf
    return sj, angle, aspect, area


@njit(cache=True, nogil=True)
def _node_quads(quads: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The quads around each node, by counting: those of node ``v`` are
    ``around[start[v]:start[v + 1]]``, increasing (a quad that has ``v`` twice, twice)."""
    m = quads.shape[0]
    start = np.zeros(n + 1, dtype=np.int64)
    for q in range(m):
        for k in range(4):
            start[quads[q, k] + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    around = np.empty(4 * m, dtype=np.int64)
    for q in range(m):
        for k in range(4):
            v = quads[q, k]
            around[fill[v]] = q
            fill[v] += 1
    return start, around


@njit(cache=True, nogil=True)
def boundary_nodes_kernel(quads: np.ndarray, n: int) -> np.ndarray:
    """The nodes ((n,) bool) that end an edge only one quad side has, as
    :func:`quadblock.quality.node_valence` finds them: each side ``a - b`` counted among the
    sides of the quads around ``a``, in either direction."""
    start, around = _node_quads(quads, n)
    boundary = np.zeros(n, dtype=np.bool_)
    for q in range(quads.shape[0]):
        for k in range(4):
            a, b = quads[q, k], quads[q, (k + 1) % 4]
            count = 0
            for j in range(start[a], start[a + 1]):
                other = around[j]
                if j > start[a] and around[j - 1] == other:
                    continue  # a quad that has a twice is listed twice
                for i in range(4):
                    u, w = quads[other, i], quads[other, (i + 1) % 4]
                    if (u == a and w == b) or (u == b and w == a):
                        count += 1
            if count == 1:
                boundary[a] = True
                boundary[b] = True
    return boundary


@njit(cache=True, nogil=True)
def grown_region_kernel(quads: np.ndarray, near: np.ndarray, limit: int) -> None:
    """Grow the nodes ``near`` ((n,) bool, in place) by rings of quads while the quads that
    touch them are fewer than ``limit``: the loop of :func:`quadblock.meshing.smooth._optimised`
    (``near |= nodes of the quads touching near``, then the count of those quads again), each
    ring from its new quads and nodes only (a node-to-quads index, made by counting)."""
    m, n = quads.shape[0], near.shape[0]
    start, around = _node_quads(quads, n)
    active = np.zeros(m, dtype=np.bool_)
    ring = np.empty(m, dtype=np.int64)
    size = 0
    for q in range(m):
        if near[quads[q, 0]] or near[quads[q, 1]] or near[quads[q, 2]] or near[quads[q, 3]]:
            active[q] = True
            ring[size] = q
            size += 1
    count = size
    fresh = np.empty(n, dtype=np.int64)
    nxt = np.empty(m, dtype=np.int64)
    while count < min(limit, m):
        added = 0
        for i in range(size):
            for k in range(4):
                v = quads[ring[i], k]
                if not near[v]:
                    near[v] = True
                    fresh[added] = v
                    added += 1
        grown = 0
        for i in range(added):
            v = fresh[i]
            for j in range(start[v], start[v + 1]):
                q = around[j]
                if not active[q]:
                    active[q] = True
                    nxt[grown] = q
                    grown += 1
        if grown == 0:
            break
        ring, nxt = nxt, ring
        size = grown
        count += grown


@njit(cache=True, nogil=True)
def signed_area_kernel(points: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """:func:`quadblock.quality.signed_area` (the shoelace sum, corner by corner): ``(m,)``."""
    m = quads.shape[0]
    area = np.empty(m)
    for q in range(m):
        twice = 0.0
        for k in range(4):
            a, b = quads[q, k], quads[q, (k + 1) % 4]
            twice += points[a, 0] * points[b, 1] - points[a, 1] * points[b, 0]
        area[q] = 0.5 * twice
    return area
