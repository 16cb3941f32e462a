"""Adapted Laplacian smoothing (paper §7), in its "smart" form that never folds an element.

The mapped blocks of a layout have evenly spaced sides, but opposite sides of a block can have
very different lengths, so the spacing jumps along a geometric curve where it passes from one
block to the next. The paper adjusts "the mesh on the boundaries ... to have an even
distribution along the geometry edge" and then applies "a traditional Laplacian smoothing".
Here:

1. **Boundary targets.** The boundary nodes of each loop are taken in order; the nodes that
   stay put are the domain's corners and any node sitting exactly on a join of two curves.
   Between two such nodes the others get targets spaced evenly by arc length along the true
   curves (a loop with no fixed node, such as a circle, keeps its mean position). A boundary
   node only ever moves along its curve, to an arc-length position between where it is and
   its target, so it stays on the geometry and keeps its order.
2. **Sweeps.** Each sweep proposes, for every interior node, the average of its edge
   neighbours (sparse matrix-vector products with the adjacency built once), and for every
   boundary node its target. An interior node's move is accepted only if the worst scaled
   Jacobian of the quads around it does not drop below its value before the move; otherwise
   the move is halved, three times, then dropped (the "smart" Laplacian, Freitag 1997). A
   boundary node's move to its target is accepted while its quads stay at least as good as
   the worst quad of the mesh before smoothing (so that the boundary can even out, as §7
   asks, with the interior following in the next sweeps); otherwise it is halved or dropped
   alike. Nodes move one independent class at a time (no two nodes of a class share a quad:
   a Gauss-Seidel sweep by colour), so that each test sees exactly the quads its node
   changes. Every quad a move touches ends at least as good as the worst quad around that
   node was (or, at the boundary, as the worst of the mesh), so the mesh's minimum scaled
   Jacobian never decreases, and no quad becomes inverted.

Topology never changes: singularities and corners keep their valence.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np
from scipy import sparse

from quadblock.errors import InputError, OptionError
from quadblock.geometry.domain import Domain
from quadblock.meshing.model import QuadMesh

SMOOTHING_METHODS = ("none", "laplace")
DEFAULT_ITERATIONS = 10
#: A move is halved this many times before it is given up.
_HALVINGS = 3
_END_PARAM = 1e-12


def worst_corner_jacobian(x: np.ndarray, y: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """The scaled Jacobian of each quad: the minimum over its corners of ``sin`` of the angle.

    Parameters
    ----------
    x, y : (n,) float
        Node coordinates.
    quads : (m, 4) int
        Counter-clockwise quads.

    Returns
    -------
    sj : (m,) float
        In ``[-1, 1]``; at most 0 for a quad with an inverted or degenerate corner.

    Examples
    --------
    >>> sq = np.array([[0, 1, 2, 3]])
    >>> float(worst_corner_jacobian(np.array([0, 1, 1, 0.]), np.array([0, 0, 1, 1.]), sq)[0])
    1.0
    """
    return corner_jacobian_min(x, y, *(quads[:, k] for k in range(4)))


def corner_jacobian_min(x, y, i0, i1, i2, i3) -> np.ndarray:
    """:func:`worst_corner_jacobian` of the quads whose corners are ``(i0, i1, i2, i3)``.

    Parameters
    ----------
    x, y : (n,) float
    i0, i1, i2, i3 : (m,) int
        The four corner nodes of each quad, counter-clockwise.

    Returns
    -------
    sj : (m,) float
    """
    # Few temporaries on purpose: fresh large arrays cost page faults, and this runs per sweep.
    ex = [x[i] for i in (i0, i1, i2, i3)]
    ey = [y[i] for i in (i0, i1, i2, i3)]
    # Edge k runs from corner k to corner k + 1; computed in place, last one first.
    for e in (ex, ey):
        last = np.subtract(e[0], e[3])
        for k in (3, 2, 1):
            e[k] -= e[k - 1]
        e[0], e[1], e[2], e[3] = e[1], e[2], e[3], last
    length = np.empty_like(ex[0])
    for k in range(4):
        np.hypot(ex[k], ey[k], out=length)
        np.maximum(length, 1e-300, out=length)
        ex[k] /= length
        ey[k] /= length
    # At corner k: previous edge (k - 1) x next edge (k), both unit.
    worst = np.multiply(ex[3], ey[0])
    worst -= np.multiply(ey[3], ex[0], out=length)
    corner = np.empty_like(worst)
    for k in range(1, 4):
        np.multiply(ex[k - 1], ey[k], out=corner)
        corner -= np.multiply(ey[k - 1], ex[k], out=length)
        np.minimum(worst, corner, out=worst)
    return worst


@dataclass(frozen=True, eq=False)
class _Incidence:
    """Node-to-quad incidence in CSR form: quads of node ``v`` are ``quads[ptr[v]:ptr[v+1]]``."""

    ptr: np.ndarray
    quads: np.ndarray
    flat: np.ndarray  # the matching indices into ``quads.ravel()``

    @classmethod
    def of(cls, quads: np.ndarray, n: int) -> _Incidence:
        nodes = quads.ravel()
        order = np.argsort(nodes, kind="stable")
        ptr = np.concatenate([[0], np.cumsum(np.bincount(nodes, minlength=n))])
        return cls(ptr, order // 4, order)

    def rows(self, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Quads of ``nodes`` concatenated, and the start of each node's run in them."""
        idx, offsets = _runs(self.ptr[nodes], self.ptr[nodes + 1] - self.ptr[nodes])
        return self.quads[idx], offsets


def _runs(starts: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``starts[k] .. starts[k] + lengths[k] - 1`` concatenated, and each run's offset."""
    offsets = np.zeros(len(lengths), dtype=np.int64)
    np.cumsum(lengths[:-1], out=offsets[1:])
    idx = np.repeat(starts - offsets, lengths) + np.arange(int(lengths.sum()))
    return idx, offsets


def adjacency(
    quads: np.ndarray, n: int, incidence: _Incidence | None = None, rows=None
) -> sparse.csr_matrix:
    """Edge adjacency of the mesh nodes, counted once per quad: ``(n, n)`` sparse.

    Entry ``(u, v)`` is the number of quads in which ``v`` follows or precedes ``u``: 2 for an
    edge between two quads, 1 on the boundary. Row sums are then twice the valence at interior
    nodes, and ``A @ x / A.sum(1)`` is the centroid of the edge neighbours there; no duplicate
    removal is needed, and the matrix is assembled straight in CSR form.

    Parameters
    ----------
    quads : (m, 4) int
    n : int
        Number of nodes.
    incidence : _Incidence, optional
        The node-to-quad incidence, if already built.
    rows : (k,) int, optional
        Only these rows (node ids), in this order: a ``(k, n)`` matrix.
    """
    incidence = incidence or _Incidence.of(quads, n)
    rows = np.arange(n) if rows is None else np.asarray(rows, dtype=np.int64)
    starts = incidence.ptr[rows]
    idx, offsets = _runs(starts, incidence.ptr[rows + 1] - starts)
    prv, nxt = _neighbours_in_quads(quads, incidence.flat[idx])
    return _rows_matrix(prv, nxt, offsets, n)


def _neighbours_in_quads(quads: np.ndarray, flat: np.ndarray, corners=None):
    """For corners ``flat`` (indices into ``quads.ravel()``), the nodes before and after.

    ``corners``, if given, are the four corner columns of the quads ``flat // 4``.
    """
    corner = (flat & 3).astype(np.int8)
    if corners is None:
        corners = [quads.ravel()[flat - corner + k] for k in range(4)]
    c0, c1, c2, c3 = corners
    return np.choose(corner, (c3, c0, c1, c2)), np.choose(corner, (c1, c2, c3, c0))


def _rows_matrix(prv, nxt, offsets, n: int) -> sparse.csr_matrix:
    """CSR rows whose entries are ``prv`` and ``nxt`` of each run (runs start at ``offsets``)."""
    indices = np.empty(2 * prv.size, dtype=np.int32 if n < 2**31 else np.int64)
    indices[0::2] = prv
    indices[1::2] = nxt
    indptr = (2 * np.append(offsets, prv.size)).astype(indices.dtype)
    data = np.ones(indices.size)
    return sparse.csr_matrix((data, indices, indptr), shape=(len(offsets), n))


def independent_classes(mesh: QuadMesh, incidence: _Incidence | None = None) -> list[np.ndarray]:
    """The nodes split into classes, no two nodes of a class in the same quad.

    Nodes inside a block take the parity ``(i % 2, j % 2)`` of their place in the block's
    structured grid (four classes); nodes on block sides, which several grids share, are
    coloured greedily (a general mesh without ``block_nodes`` is coloured greedily throughout).

    Returns
    -------
    classes : list of (k,) int arrays
        Disjoint, covering every node.
    """
    n = mesh.n_points
    incidence = incidence or _Incidence.of(mesh.quads, n)
    colour = np.full(n, -1, dtype=np.int64)
    for grid in mesh.block_nodes:
        rows, cols = grid.shape
        if rows > 2 and cols > 2:
            jj, ii = np.indices((rows - 2, cols - 2))
            colour[grid[1:-1, 1:-1]] = ((ii + 1) % 2) + 2 * ((jj + 1) % 2)
    colour = _greedy(mesh.quads, incidence, colour, np.flatnonzero(colour < 0))
    per_quad = np.sort(colour[mesh.quads], axis=1)
    if np.any(per_quad[:, 1:] == per_quad[:, :-1]):  # block_nodes do not describe the quads
        colour = _greedy(mesh.quads, incidence, np.full(n, -1, dtype=np.int64), np.arange(n))
    return [np.flatnonzero(colour == c) for c in range(int(colour.max()) + 1)]


def _greedy(quads, incidence: _Incidence, colour: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """``colour`` with ``nodes`` given, one by one, the least colour no quad-neighbour has."""
    if nodes.size == 0:
        return colour
    runs, offsets = incidence.rows(nodes)
    neighbours = quads[runs].ravel().tolist()
    bounds = (np.append(offsets, len(runs)) * 4).tolist()
    paint = colour.tolist()
    for k, v in enumerate(nodes.tolist()):
        used = {paint[u] for u in neighbours[bounds[k] : bounds[k + 1]]}
        c = 0
        while c in used:
            c += 1
        paint[v] = c
    return np.asarray(paint, dtype=np.int64)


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


def boundary_targets(mesh: QuadMesh, domain: Domain) -> list[_LoopTrack]:
    """Even arc-length targets for the boundary nodes of every loop (paper §7).

    Corners and nodes exactly at a join of two curves stay; between two of them the nodes are
    spread evenly by arc length. A loop without a fixed node keeps its mean position.
    """
    edges = mesh.boundary_edges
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
        loop = int(mesh.node_curve[nodes[0], 0])
        curve = mesh.node_curve[nodes, 1]
        t = mesh.node_param[nodes]
        count = len(domain.loops[loop].curves)
        fixed = (t == 0.0) & (
            (count > 1) | np.array([(loop, int(c)) in corner_curves for c in curve])
        )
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
                target[i:j] = np.linspace(ends[i], ends[j], j - i + 1)[:-1]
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
) -> QuadMesh:
    """A copy of ``mesh`` after the adapted Laplacian smoothing of paper §7.

    Parameters
    ----------
    mesh : QuadMesh
        With ``node_curve`` and ``node_param`` (as :func:`transfinite_mesh` makes it).
    domain : Domain
        The domain whose curves the boundary nodes lie on.
    iterations : int
        Number of sweeps; they stop early when no node moves any more.
    method : {"none", "laplace"}
        ``"none"`` returns an unchanged copy.

    Returns
    -------
    QuadMesh
        Same topology; moved points; ``node_curve`` / ``node_param`` of the boundary nodes
        updated. Its minimum scaled Jacobian is at least that of ``mesh``.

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
    smoother = _Smoother(mesh, domain)
    for _ in range(iterations):
        if not smoother.sweep():
            break
    return replace(
        mesh,
        points=np.stack([smoother.x, smoother.y], axis=1),
        node_curve=smoother.curve,
        node_param=smoother.param,
    )


@dataclass(frozen=True, eq=False)
class _Class:
    """One class of :func:`independent_classes` with what a sweep needs of it."""

    nodes: np.ndarray  # (k,) node ids
    inner: np.ndarray  # positions in ``nodes`` of the interior nodes
    adj: sparse.csr_matrix  # their rows of the adjacency
    degree: np.ndarray
    track: np.ndarray  # positions in ``nodes`` of the moving boundary nodes
    track_row: np.ndarray  # their rows in the boundary track arrays
    runs: np.ndarray  # the quads of each node, concatenated (no quad twice: independence)
    starts: np.ndarray  # (k,) start of each node's run
    lengths: np.ndarray  # (k,) length of each node's run
    corners: tuple  # the four corner-node columns of the quads of ``runs``


class _Smoother:
    """Working state of :func:`smoothed`: the fixed structures and the current positions.

    Internal and mutable on purpose (one sweep after another updates it); nothing outside this
    module sees it. Nodes move one independent class at a time (Gauss-Seidel by colour): no
    two nodes of a class share a quad, so each node's acceptance test sees only its own move.
    """

    def __init__(self, mesh: QuadMesh, domain: Domain):
        self.domain = domain
        self.quads = mesh.quads
        n = mesh.n_points
        self.x, self.y = mesh.points[:, 0].copy(), mesh.points[:, 1].copy()
        self.curve, self.param = mesh.node_curve.copy(), mesh.node_param.copy()
        on_boundary = self.curve[:, 0] >= 0
        incidence = _Incidence.of(self.quads, n)
        tracks = boundary_targets(mesh, domain)
        track_nodes = np.concatenate([t.nodes for t in tracks] + [np.zeros(0, np.int64)])
        self.s_now = np.concatenate([t.start for t in tracks] + [np.zeros(0)])
        self.s_goal = np.concatenate([t.target for t in tracks] + [np.zeros(0)])
        self.track_loop = np.repeat([t.loop for t in tracks], [t.nodes.size for t in tracks])
        row_of = np.full(n, -1, dtype=np.int64)
        row_of[track_nodes] = np.arange(track_nodes.size)
        columns = [np.ascontiguousarray(self.quads[:, k], dtype=np.int32) for k in range(4)]
        self.classes = []
        for nodes in independent_classes(mesh, incidence):
            inner = np.flatnonzero(~on_boundary[nodes])
            track = np.flatnonzero(row_of[nodes] >= 0)
            starts = incidence.ptr[nodes]
            lengths = incidence.ptr[nodes + 1] - starts
            idx, offsets = _runs(starts, lengths)
            runs = incidence.quads[idx]
            corners = tuple(c[runs] for c in columns)
            inner_idx, inner_offsets = _runs(offsets[inner], lengths[inner])
            prv, nxt = _neighbours_in_quads(
                self.quads, incidence.flat[idx[inner_idx]], [c[inner_idx] for c in corners]
            )
            self.classes.append(
                _Class(
                    nodes,
                    inner,
                    _rows_matrix(prv, nxt, inner_offsets, n),
                    2.0 * lengths[inner],
                    track,
                    row_of[nodes[track]],
                    runs,
                    offsets,
                    lengths,
                    corners,
                )
            )
        self.quality = worst_corner_jacobian(self.x, self.y, self.quads)
        edge = mesh.points[self.quads[:, 1]] - mesh.points[self.quads[:, 0]]
        self.still = 1e-6 * float(np.median(np.hypot(edge[:, 0], edge[:, 1])))
        self.floor = float(self.quality.min())

    def sweep(self) -> bool:
        """One smart Laplacian sweep over all classes; False when no node moved."""
        moved = False
        for cls in self.classes:
            moved |= self._move(cls)
        return moved

    def _move(self, cls: _Class) -> bool:
        x, y, nodes = self.x, self.y, cls.nodes
        # Proposals: interior nodes to the centroid of their edge neighbours, boundary nodes
        # along their curve to their even arc-length target.
        px, py = x[nodes], y[nodes]
        tx, ty = px.copy(), py.copy()
        tx[cls.inner] = cls.adj @ x / cls.degree
        ty[cls.inner] = cls.adj @ y / cls.degree
        ds = self.s_goal[cls.track_row] - self.s_now[cls.track_row]
        step = np.hypot(tx - px, ty - py)
        step[cls.track] = np.abs(ds)
        lam = (step > self.still).astype(float)
        active = np.flatnonzero(lam)
        if active.size == 0:
            return False
        saved_curve, saved_param = self.curve[nodes[cls.track]], self.param[nodes[cls.track]]
        track_pos = np.full(nodes.size, -1, dtype=np.int64)
        track_pos[cls.track] = np.arange(cls.track.size)

        def place(which: np.ndarray) -> None:
            v = nodes[which]
            x[v] = px[which] + lam[which] * (tx[which] - px[which])
            y[v] = py[which] + lam[which] * (ty[which] - py[which])
            k = track_pos[which]
            k = k[k >= 0]
            rows = cls.track_row[k]
            for loop in np.unique(self.track_loop[rows]):
                sel = k[self.track_loop[rows] == loop]
                s = self.s_now[cls.track_row[sel]] + lam[cls.track[sel]] * ds[sel]
                which_curve, t, pts = _curve_at(self.domain, int(loop), s)
                u = nodes[cls.track[sel]]
                x[u], y[u] = pts[:, 0], pts[:, 1]
                self.curve[u, 1], self.param[u] = which_curve, t

        # Only the quads of the active nodes change; each is in exactly one node's run.
        idx, offsets = _runs(cls.starts[active], cls.lengths[active])
        touched = cls.runs[idx]
        before = self.quality[touched]
        worst_before = np.minimum.reduceat(before, offsets)
        if self.floor > 0:
            # Boundary nodes only have to keep their quads above the mesh's starting minimum.
            along = track_pos[active] >= 0
            worst_before[along] = np.minimum(worst_before[along], self.floor)
        place(active)
        after = corner_jacobian_min(x, y, *(c[idx] for c in cls.corners))
        bad = np.flatnonzero(np.minimum.reduceat(after, offsets) < worst_before)
        for _ in range(_HALVINGS):
            if bad.size == 0:
                break
            lam[active[bad]] *= 0.5
            place(active[bad])
            sub, sub_offsets = _runs(offsets[bad], cls.lengths[active[bad]])
            after[sub] = corner_jacobian_min(x, y, *(c[idx[sub]] for c in cls.corners))
            bad = bad[np.minimum.reduceat(after[sub], sub_offsets) < worst_before[bad]]
        if bad.size:  # give up these moves: back to where they were
            lost = active[bad]
            lam[lost] = 0.0
            v = nodes[lost]
            x[v], y[v] = px[lost], py[lost]
            k = track_pos[lost]
            k = k[k >= 0]
            self.curve[nodes[cls.track[k]]] = saved_curve[k]
            self.param[nodes[cls.track[k]]] = saved_param[k]
            sub, _ = _runs(offsets[bad], cls.lengths[lost])
            after[sub] = before[sub]
        self.quality[touched] = after
        self.s_now[cls.track_row] += lam[cls.track] * ds
        return bool(np.any(lam > 0))
