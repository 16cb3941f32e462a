"""Block meshing by transfinite interpolation (Coons patches), paper §7.

"For each block, the mesh can be generated using a mapping algorithm ... the mesh sizing
along each block edge is selected to be evenly distributed." Nodes are made once per layout
*edge*, evenly by arc length (on the true curve for a boundary edge: an arc's nodes lie on the
arc exactly), or graded by a size field (:mod:`quadblock.sizing`), and shared by the blocks on
both sides, so the mesh is conforming with one global numbering. Each block's interior is then
filled by one vectorised Coons-patch expression of its four sides, which carries the grading
of the sides inside.

The blending parameters of the patch are the sides' normalised arc lengths, intersected
(Thompson, Soni & Weatherill, *Handbook of Grid Generation*, ch. 3): at node ``(i, j)``

    xi  = (sb_i + sl_j (st_i - sb_i)) / (1 - (st_i - sb_i)(sr_j - sl_j))
    eta = (sl_j + sb_i (sr_j - sl_j)) / (1 - (st_i - sb_i)(sr_j - sl_j))

with ``sb, st`` the arc-length fractions of the bottom and top sides at ``i`` and ``sl, sr``
those of the left and right sides at ``j``. With evenly spaced sides this is the classical
``xi = i / ni``; with the uneven spacing of a side split by T-junctions it keeps the interior
lines straight between matching side nodes. The patch reproduces the four sides exactly.
"""

from __future__ import annotations

import numpy as np

from quadblock.errors import InternalError
from quadblock.geometry.domain import Domain, curve_groups
from quadblock.layers import geometric_fractions
from quadblock.layout.model import BlockLayout, LayoutEdge
from quadblock.meshing.model import QuadMesh
from quadblock.patches import edge_patch_name
from quadblock.sizing import SizeField

#: Parameters this close to 1 are the end of the curve: the node names the next curve, t = 0.
_END_PARAM = 1e-12


def _fractions(points: np.ndarray) -> np.ndarray:
    """Normalised cumulative chord length along a polyline ``(k, 2)``: ``(k,)`` in [0, 1]."""
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = steps.sum()
    s = np.concatenate([[0.0], np.cumsum(steps)])
    return s / total if total > 0 else np.linspace(0.0, 1.0, len(points))


def coons_patch(bottom, right, top, left) -> np.ndarray:
    """Transfinite interpolation of a four-sided block from its side nodes.

    Parameters
    ----------
    bottom, top : (ni + 1, 2) float
        Nodes of sides ``j = 0`` and ``j = nj``, both with ``i`` increasing.
    left, right : (nj + 1, 2) float
        Nodes of sides ``i = 0`` and ``i = ni``, both with ``j`` increasing.
        The four sides share their end nodes (the block's corners).

    Returns
    -------
    grid : (nj + 1, ni + 1, 2) float
        Node ``[j, i]`` of the block; the four sides are reproduced exactly.

    Examples
    --------
    >>> s = np.linspace(0, 1, 3)
    >>> b, t = np.c_[s, 0 * s], np.c_[s, 0 * s + 1]
    >>> l, r = np.c_[0 * s, s], np.c_[0 * s + 1, s]
    >>> coons_patch(b, r, t, l)[1, 1].tolist()
    [0.5, 0.5]
    """
    bottom, right, top, left = (np.asarray(a, dtype=float) for a in (bottom, right, top, left))
    sb, st = _fractions(bottom)[None, :], _fractions(top)[None, :]
    sl, sr = _fractions(left)[:, None], _fractions(right)[:, None]
    den = 1.0 - (st - sb) * (sr - sl)
    xi = ((sb + sl * (st - sb)) / den)[..., None]
    eta = ((sl + sb * (sr - sl)) / den)[..., None]
    p00, p10, p11, p01 = bottom[0], bottom[-1], top[-1], top[0]
    return (
        (1.0 - eta) * bottom[None, :, :]
        + eta * top[None, :, :]
        + (1.0 - xi) * left[:, None, :]
        + xi * right[:, None, :]
        - (
            (1.0 - xi) * (1.0 - eta) * p00
            + xi * (1.0 - eta) * p10
            + xi * eta * p11
            + (1.0 - xi) * eta * p01
        )
    )


def boundary_edge_nodes(domain: Domain, edge: LayoutEdge, count: int, fractions=None):
    """``count + 1`` nodes by arc length along the true curves of a boundary edge.

    Parameters
    ----------
    domain : Domain
    edge : LayoutEdge
        An edge with ``boundary`` pieces.
    count : int
        Number of intervals.
    fractions : (count + 1,) float, optional
        Arc-length fractions of the nodes, increasing from 0 to 1 (a size field's,
        :meth:`~quadblock.sizing.SizeField.fractions`); default: evenly spaced.

    Returns
    -------
    points : (count + 1, 2) float
        On the curves, from ``edge.start`` to ``edge.end``.
    curve : (count + 1, 2) int
        ``(loop, curve)`` of each node; a node at a join names the curve that starts there.
    param : (count + 1,) float
        Parameter on that curve.
    """
    pieces = edge.boundary
    loop_ids, curve_ids, params = boundary_params(domain, edge, _spread(fractions, count))
    # The ends are the pieces' own ends, exactly.
    params[0], curve_ids[0] = pieces[0].t0, pieces[0].curve
    params[-1], curve_ids[-1] = pieces[-1].t1, pieces[-1].curve
    loop_ids[0], loop_ids[-1] = pieces[0].loop, pieces[-1].loop
    params = np.clip(params, 0.0, 1.0)
    points = np.empty((count + 1, 2))
    at_end = params >= 1.0 - _END_PARAM
    if at_end.any():
        n_curves = np.array([len(domain.loops[loop].curves) for loop in loop_ids[at_end]])
        curve_ids[at_end] = (curve_ids[at_end] + 1) % n_curves
        params[at_end] = 0.0
    params[params <= _END_PARAM] = 0.0
    for loop, c, sel in curve_groups(loop_ids, curve_ids):
        points[sel] = domain.loops[loop].curves[c].point(params[sel])
    return points, np.stack([loop_ids, curve_ids], axis=1), params


def boundary_params(domain: Domain, edge: LayoutEdge, fractions) -> tuple[np.ndarray, ...]:
    """Where arc-length ``fractions`` ((k,) float in [0, 1]) of a boundary edge fall.

    Returns
    -------
    loop, curve : (k,) int
        The curve of each point (the piece it falls in).
    param : (k,) float
        Its parameter on that curve.
    """
    pieces = edge.boundary
    curves = [domain.loops[p.loop].curves[p.curve] for p in pieces]
    base = np.array([c.length_at(p.t0) for c, p in zip(curves, pieces, strict=True)])
    stop = np.array([c.length_at(p.t1) for c, p in zip(curves, pieces, strict=True)])
    cumulative = np.concatenate([[0.0], np.cumsum(np.abs(stop - base))])
    s = np.asarray(fractions, dtype=float) * cumulative[-1]
    which = np.clip(np.searchsorted(cumulative, s, side="right") - 1, 0, len(pieces) - 1)
    loop_ids = np.empty(s.size, dtype=np.int64)
    curve_ids = np.empty(s.size, dtype=np.int64)
    params = np.empty(s.size)
    # The points grouped by piece with one sort: a mask per piece would be quadratic on an
    # edge along thousands of segments.
    order = np.argsort(which, kind="stable") if len(pieces) > 1 else None
    runs: list[slice] | list[np.ndarray]
    if not s.size:
        runs = []
    elif order is None:
        runs = [slice(None)]
    else:
        runs = np.split(order, np.flatnonzero(np.diff(which[order])) + 1)
    for mask in runs:
        k = int(which[mask][0])
        piece, curve = pieces[k], curves[k]
        local = s[mask] - cumulative[k]
        sign = 1.0 if piece.t1 >= piece.t0 else -1.0
        params[mask] = np.atleast_1d(curve.param_at_length(base[k] + sign * local))
        loop_ids[mask] = piece.loop
        curve_ids[mask] = piece.curve
    return loop_ids, curve_ids, np.clip(params, 0.0, 1.0)


def _spread(fractions, count: int) -> np.ndarray:
    """``fractions`` ((count + 1,) float), or even ones when they are None."""
    if fractions is None:
        return np.linspace(0.0, 1.0, count + 1)
    return np.asarray(fractions, dtype=float)


def _interior_edge_nodes(edge: LayoutEdge, count: int, fractions=None) -> np.ndarray:
    """``count + 1`` nodes by arc length along the polyline of an interior edge (evenly by
    default, else at arc-length ``fractions``)."""
    pts = edge.points
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(steps)])
    s = _spread(fractions, count) * cumulative[-1]
    return np.stack([np.interp(s, cumulative, pts[:, 0]), np.interp(s, cumulative, pts[:, 1])], 1)


def _layer_columns(points: np.ndarray, grid: np.ndarray, first: float) -> np.ndarray:
    """The nodes of a band block whose side 0 is the wall: each column ``i`` straight from its
    wall node to its node on side 2, graded from the wall by ``first``: ``(nj + 1, ni + 1, 2)``.

    The Coons patch of a curved band bends its columns, and its first cells along a circle
    of a sixth of a turn came out 3 % thinner than asked.
    """
    nj = grid.shape[0] - 1
    wall, top = points[grid[0]], points[grid[nj]]
    out = np.empty((nj + 1, grid.shape[1], 2))
    for i in range(grid.shape[1]):
        length = float(np.hypot(*(top[i] - wall[i])))
        f = geometric_fractions(length, first, nj)
        out[:, i] = wall[i] + f[:, None] * (top[i] - wall[i])
    return out


def vertex_nodes(layout: BlockLayout) -> np.ndarray:
    """The mesh node of each layout vertex in :func:`transfinite_mesh`'s numbering.

    Returns
    -------
    nodes : (n_vertices,) int
        ``-1`` for a vertex that no edge uses. Smoothing keeps node ids, so these stay valid.
    """
    used = sorted({v for e in layout.edges for v in (e.start, e.end)})
    nodes = np.full(len(layout.vertices), -1, dtype=np.int64)
    nodes[used] = np.arange(len(used))
    return nodes


def transfinite_mesh(layout: BlockLayout, intervals, *, field: SizeField | None = None) -> QuadMesh:
    """The structured mesh of every block by transfinite interpolation (paper §7).

    Parameters
    ----------
    layout : BlockLayout
    intervals : (n_edges,) int
        Intervals per edge, from :func:`~quadblock.meshing.intervals.assign_intervals`; opposite
        sides of every block must have equal sums.
    field : SizeField, optional
        Spreads the nodes of every edge by the field (graded edges,
        :meth:`~quadblock.sizing.SizeField.fractions`); the patch interpolates the grading
        into the blocks. Default: evenly by arc length.

    Returns
    -------
    QuadMesh
        Conforming (edges share their nodes), with ``block_ids``, ``block_nodes``, boundary
        edges oriented with the domain on their left and their patches, and ``node_curve`` /
        ``node_param`` for every boundary node.

    Raises
    ------
    InternalError
        When ``intervals`` does not fit the layout (wrong length, a count below 1, opposite
        sides that differ) or a block's sides do not join at its corners.
    """
    domain = layout.domain
    counts = np.asarray(intervals, dtype=np.int64).reshape(-1)
    n_edges = len(layout.edges)
    if counts.size != n_edges:
        raise InternalError(f"{counts.size} interval counts for a layout of {n_edges} edges")
    if n_edges and counts.min() < 1:
        e = int(np.argmin(counts))
        raise InternalError(f"edge {e} has {counts[e]} intervals; every edge needs at least 1")

    # Nodes of the layout vertices that edges use, numbered first.
    vertex_node = vertex_nodes(layout)
    used = np.flatnonzero(vertex_node >= 0)
    total_edge_nodes = int(np.sum(counts - 1))
    block_sizes = []
    for b, block in enumerate(layout.blocks):
        sums = [int(sum(counts[r.edge] for r in side)) for side in block.sides]
        if sums[0] != sums[2] or sums[1] != sums[3]:
            raise InternalError(
                f"block {b}: opposite sides have {sums[0]} and {sums[2]}, {sums[1]} and "
                f"{sums[3]} intervals"
            )
        for k in range(4):
            end = layout.side_vertices(b, k)[-1]
            if end != layout.side_vertices(b, (k + 1) % 4)[0]:
                raise InternalError(f"block {b}: side {k} does not end where side {k + 1} starts")
        block_sizes.append((sums[0], sums[1]))
    n_nodes = len(used) + total_edge_nodes + sum((ni - 1) * (nj - 1) for ni, nj in block_sizes)
    points = np.empty((n_nodes, 2))
    node_curve = np.full((n_nodes, 2), -1, dtype=np.int64)
    node_param = np.full(n_nodes, np.nan)
    for v in used:
        points[vertex_node[v]] = layout.vertices[v].point

    # Edge nodes, once per edge; boundary vertices take their place on the true curve.
    edge_ids: list[np.ndarray] = []
    # The wall-normal edges of a band of layers grow from the wall by its first cell.
    normal = {e: band.first for band in layout.layers for e in band.normal_edges}
    cursor = len(used)
    placed = set()
    for e, edge in enumerate(layout.edges):
        m = int(counts[e])
        ids = np.empty(m + 1, dtype=np.int64)
        ids[0], ids[-1] = vertex_node[edge.start], vertex_node[edge.end]
        ids[1:-1] = np.arange(cursor, cursor + m - 1)
        cursor += m - 1
        fractions = None if field is None or field.uniform else field.fractions(edge.points, m)
        if e in normal:
            fractions = geometric_fractions(edge.length, normal[e], m)
        if edge.on_boundary:
            pts, curve, param = boundary_edge_nodes(domain, edge, m, fractions)
            inner = slice(1, -1)
            points[ids[inner]] = pts[inner]
            node_curve[ids[inner]] = curve[inner]
            node_param[ids[inner]] = param[inner]
            for k in (0, -1):
                if ids[k] not in placed:
                    placed.add(int(ids[k]))
                    points[ids[k]], node_curve[ids[k]], node_param[ids[k]] = (
                        pts[k],
                        curve[k],
                        param[k],
                    )
        else:
            points[ids[1:-1]] = _interior_edge_nodes(edge, m, fractions)[1:-1]
        edge_ids.append(ids)

    def side_ids(b: int, k: int) -> np.ndarray:
        chain: list[np.ndarray] = []
        for ref in layout.blocks[b].sides[k]:
            ids = edge_ids[ref.edge] if ref.forward else edge_ids[ref.edge][::-1]
            chain.append(ids if not chain else ids[1:])
        return np.concatenate(chain)

    block_nodes = []
    # A band's blocks along the wall have straight wall-normal grid lines, graded from it.
    wall_first = {b: band.first for band in layout.layers for b in band.wall_blocks}
    n_quads = sum(ni * nj for ni, nj in block_sizes)
    quads = np.empty((n_quads, 4), dtype=np.int64)
    block_ids = np.empty(n_quads, dtype=np.int64)
    first = 0
    for b, (ni, nj) in enumerate(block_sizes):
        grid = np.empty((nj + 1, ni + 1), dtype=np.int64)
        grid[0, :] = side_ids(b, 0)
        grid[:, ni] = side_ids(b, 1)
        grid[nj, ::-1] = side_ids(b, 2)
        grid[::-1, 0] = side_ids(b, 3)
        inside = (ni - 1) * (nj - 1)
        if inside > 0:
            # Interior nodes are numbered row by row, so they fill one slice of ``points``.
            grid[1:nj, 1:ni] = np.arange(cursor, cursor + inside).reshape(nj - 1, ni - 1)
            patch = coons_patch(
                points[grid[0, :]], points[grid[:, ni]], points[grid[nj, :]], points[grid[:, 0]]
            )
            points[cursor : cursor + inside] = patch[1:nj, 1:ni].reshape(-1, 2)
            if b in wall_first:
                points[grid[1:nj, 1:ni]] = _layer_columns(points, grid, wall_first[b])[1:nj, 1:ni]
            cursor += inside
        block_nodes.append(grid)
        rows = slice(first, first + ni * nj)
        for k, corner in enumerate((grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1])):
            quads[rows, k] = corner.ravel()
        block_ids[rows] = b
        first += ni * nj

    # Boundary edges in the direction of the block's side: the block, hence the domain, is on
    # their left.
    patch_names: list[str] = []
    pairs, patches = [], []
    for block in layout.blocks:
        for side in block.sides:
            for ref in side:
                edge = layout.edges[ref.edge]
                if not edge.on_boundary:
                    continue
                name = edge_patch_name(domain, edge)
                if name not in patch_names:
                    patch_names.append(name)
                ids = edge_ids[ref.edge] if ref.forward else edge_ids[ref.edge][::-1]
                pairs.append(np.stack([ids[:-1], ids[1:]], axis=1))
                patches.append(np.full(len(ids) - 1, patch_names.index(name), dtype=np.int64))
    return QuadMesh(
        points=points,
        quads=quads,
        block_ids=block_ids,
        block_nodes=tuple(block_nodes),
        boundary_edges=np.concatenate(pairs) if pairs else np.zeros((0, 2), np.int64),
        boundary_patches=np.concatenate(patches) if patches else np.zeros(0, np.int64),
        patch_names=tuple(patch_names),
        node_curve=node_curve,
        node_param=node_param,
    )
