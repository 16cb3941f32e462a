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

from dataclasses import dataclass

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
    wall node to its node on side 2, graded from the wall by ``first`` in wall-normal height
    (a column slanted to the wall, next to a C's end or an inside corner, is longer than its
    height): ``(nj + 1, ni + 1, 2)``.

    The Coons patch of a curved band bends its columns, and its first cells along a circle
    of a sixth of a turn came out 3 % thinner than asked.
    """
    nj = grid.shape[0] - 1
    wall, top = points[grid[0]], points[grid[nj]]
    tangent = np.gradient(wall, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    rise = top - wall
    heights = np.abs(tangent[:, 0] * rise[:, 1] - tangent[:, 1] * rise[:, 0])
    out = np.empty((nj + 1, grid.shape[1], 2))
    for i in range(grid.shape[1]):
        f = geometric_fractions(float(heights[i]), first, nj)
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
    counts = _checked_counts(layout, intervals)
    sizes = _block_sizes(layout, counts)
    # Nodes of the layout vertices that edges use, numbered first, then those inside the
    # edges, edge by edge, then those inside the blocks, block by block.
    vertex_node = vertex_nodes(layout)
    used = np.flatnonzero(vertex_node >= 0)
    inside = sum((ni - 1) * (nj - 1) for ni, nj in sizes)
    nodes = _Nodes.empty(len(used) + int(np.sum(counts - 1)) + inside)
    for v in used:
        nodes.points[vertex_node[v]] = layout.vertices[v].point
    edge_ids = _edge_nodes(layout, counts, nodes, vertex_node, field=field)
    blocks = _block_grids(layout, sizes, edge_ids, nodes, first_inside=len(nodes.points) - inside)
    edges, patches, names = _boundary_edges(layout, edge_ids)
    return QuadMesh(
        points=nodes.points,
        quads=blocks.quads,
        block_ids=blocks.block_ids,
        block_nodes=blocks.block_nodes,
        boundary_edges=edges,
        boundary_patches=patches,
        patch_names=names,
        node_curve=nodes.curve,
        node_param=nodes.param,
    )


@dataclass(frozen=True, eq=False)
class _Nodes:
    """The mesh's nodes as they are placed: points ``(n, 2)``, ``(loop, curve)`` ``(n, 2)``
    (-1 off the boundary) and curve parameter ``(n,)`` (NaN off the boundary)."""

    points: np.ndarray
    curve: np.ndarray
    param: np.ndarray

    @classmethod
    def empty(cls, n: int) -> _Nodes:
        return cls(np.empty((n, 2)), np.full((n, 2), -1, dtype=np.int64), np.full(n, np.nan))


@dataclass(frozen=True, eq=False)
class _Blocks:
    """The quads ``(m, 4)``, their block ids ``(m,)`` and each block's node grid."""

    quads: np.ndarray
    block_ids: np.ndarray
    block_nodes: tuple[np.ndarray, ...]


def _checked_counts(layout: BlockLayout, intervals) -> np.ndarray:
    """``intervals`` as ``(n_edges,)`` int, or an InternalError when it does not fit."""
    counts = np.asarray(intervals, dtype=np.int64).reshape(-1)
    n_edges = len(layout.edges)
    if counts.size != n_edges:
        raise InternalError(f"{counts.size} interval counts for a layout of {n_edges} edges")
    if n_edges and counts.min() < 1:
        e = int(np.argmin(counts))
        raise InternalError(f"edge {e} has {counts[e]} intervals; every edge needs at least 1")
    return counts


def _block_sizes(layout: BlockLayout, counts: np.ndarray) -> list[tuple[int, int]]:
    """``(ni, nj)`` of every block: its sides' interval sums, checked opposite and joined."""
    sizes = []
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
        sizes.append((sums[0], sums[1]))
    return sizes


def _edge_nodes(
    layout: BlockLayout,
    counts: np.ndarray,
    nodes: _Nodes,
    vertex_node: np.ndarray,
    *,
    field: SizeField | None,
) -> list[np.ndarray]:
    """Place the nodes of every edge, once per edge, into ``nodes``; the node ids of each.

    A boundary edge's nodes lie on its true curves, and so do its end vertices (placed by the
    first boundary edge that reaches them); the wall-normal edges of a band of layers grow
    from the wall by its first cell (by its first step along a slanted one, ``normal_firsts``).
    """
    domain = layout.domain
    normal = {
        e: first
        for band in layout.layers
        for e, first in zip(
            band.normal_edges,
            band.normal_firsts or [band.first] * len(band.normal_edges),
            strict=True,
        )
    }
    graded = field is not None and not field.uniform
    edge_ids: list[np.ndarray] = []
    straight: list[int] = []
    cursor = int(np.count_nonzero(vertex_node >= 0))
    placed = np.zeros(len(nodes.points), dtype=bool)
    for e, edge in enumerate(layout.edges):
        m = int(counts[e])
        ids = np.empty(m + 1, dtype=np.int64)
        ids[0], ids[-1] = vertex_node[edge.start], vertex_node[edge.end]
        ids[1:-1] = np.arange(cursor, cursor + m - 1)
        cursor += m - 1
        fractions = field.fractions(edge.points, m) if graded and field is not None else None
        if e in normal:
            fractions = geometric_fractions(edge.length, normal[e], m)
        edge_ids.append(ids)
        if not edge.on_boundary and fractions is None and len(edge.points) == 2:
            straight.append(e)
        elif not edge.on_boundary:
            nodes.points[ids[1:-1]] = _interior_edge_nodes(edge, m, fractions)[1:-1]
        else:
            _place_boundary_edge(domain, edge, ids, fractions, nodes=nodes, placed=placed)
    if straight:
        inner = np.concatenate([edge_ids[e][1:-1] for e in straight])
        nodes.points[inner] = _straight_edge_nodes(layout, straight, counts)
    return edge_ids


def _place_boundary_edge(domain: Domain, edge: LayoutEdge, ids, fractions, *, nodes, placed):
    """Put the nodes ``ids`` of a boundary edge on its true curves (:func:`boundary_edge_nodes`):
    the inner ones, and its end vertices unless a boundary edge ``placed`` ((n,) bool) them."""
    m = len(ids) - 1
    pts, curve, param = boundary_edge_nodes(domain, edge, m, fractions)
    # Inner nodes, and the end vertices no boundary edge has placed yet.
    take = np.ones(m + 1, dtype=bool)
    take[[0, -1]] = ~placed[ids[[0, -1]]]
    if ids[0] == ids[-1]:  # an edge round a whole loop: its vertex from its start
        take[-1] = False
    nodes.points[ids[take]] = pts[take]
    nodes.curve[ids[take]] = curve[take]
    nodes.param[ids[take]] = param[take]
    placed[ids[[0, -1]]] = True


def _straight_edge_nodes(layout: BlockLayout, straight: list[int], counts: np.ndarray):
    """The inner nodes of the straight interior edges ``straight``, evenly spaced, all at once:
    ``(k, 2)``, in the order of the edges.

    The numbers are :func:`_interior_edge_nodes`' own (``np.interp`` on one segment is
    ``slope * s + start``), without its dozen numpy calls per edge: on the fallback layout of
    a 1,000-segment outline they were a third of the transfinite stage.
    """
    ends = np.array([layout.edges[e].points for e in straight])  # (k, 2, 2)
    length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    m = counts[straight]
    spread = {int(c): np.linspace(0.0, 1.0, int(c) + 1)[1:-1] for c in np.unique(m)}
    fraction = np.concatenate([spread[int(c)] for c in m])
    which = np.repeat(np.arange(len(straight)), m - 1)
    s = fraction * length[which]
    slope = (ends[:, 1] - ends[:, 0]) / length[:, None]
    return slope[which] * s[:, None] + ends[which, 0]


def _side_ids(layout: BlockLayout, edge_ids: list[np.ndarray], b: int, k: int) -> np.ndarray:
    """The node ids along side ``k`` of block ``b``, in the side's direction."""
    chain: list[np.ndarray] = []
    for ref in layout.blocks[b].sides[k]:
        ids = edge_ids[ref.edge] if ref.forward else edge_ids[ref.edge][::-1]
        chain.append(ids if not chain else ids[1:])
    return np.concatenate(chain)


def _block_grids(
    layout: BlockLayout,
    sizes: list[tuple[int, int]],
    edge_ids: list[np.ndarray],
    nodes: _Nodes,
    *,
    first_inside: int,
) -> _Blocks:
    """Each block's grid of node ids, its interior nodes placed in ``nodes`` by its Coons
    patch (numbered row by row from ``first_inside`` on, block by block), and its quads."""
    points = nodes.points
    # A band's blocks along the wall have straight wall-normal grid lines, graded from it.
    wall_first = {b: band.first for band in layout.layers for b in band.wall_blocks}
    n_quads = sum(ni * nj for ni, nj in sizes)
    quads = np.empty((n_quads, 4), dtype=np.int64)
    block_ids = np.empty(n_quads, dtype=np.int64)
    block_nodes = []
    first, cursor = 0, first_inside
    for b, (ni, nj) in enumerate(sizes):
        grid = np.empty((nj + 1, ni + 1), dtype=np.int64)
        grid[0, :] = _side_ids(layout, edge_ids, b, 0)
        grid[:, ni] = _side_ids(layout, edge_ids, b, 1)
        grid[nj, ::-1] = _side_ids(layout, edge_ids, b, 2)
        grid[::-1, 0] = _side_ids(layout, edge_ids, b, 3)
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
    return _Blocks(quads, block_ids, tuple(block_nodes))


def _boundary_edges(
    layout: BlockLayout, edge_ids: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """The boundary edges ``(k, 2)`` in the direction of their block's side (the block, hence
    the domain, on their left), the patch of each ``(k,)`` and the patch names."""
    patch_names: dict[str, int] = {}
    pairs, patches = [], []
    for block in layout.blocks:
        for side in block.sides:
            for ref in side:
                edge = layout.edges[ref.edge]
                if not edge.on_boundary:
                    continue
                patch = patch_names.setdefault(
                    edge_patch_name(layout.domain, edge), len(patch_names)
                )
                ids = edge_ids[ref.edge] if ref.forward else edge_ids[ref.edge][::-1]
                pairs.append(np.stack([ids[:-1], ids[1:]], axis=1))
                patches.append(np.full(len(ids) - 1, patch, dtype=np.int64))
    if not pairs:
        return np.zeros((0, 2), np.int64), np.zeros(0, np.int64), tuple(patch_names)
    return np.concatenate(pairs), np.concatenate(patches), tuple(patch_names)
