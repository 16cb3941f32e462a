"""Loose curves joined end to end into closed loops (DXF entities, SVG subpaths, CAD edges).

Ends within ``radius`` of each other are one node: a k-d tree finds the close pairs of ends and
the connected components of those pairs number the nodes. Curves are then edges between nodes.
Curves with a free end (a node no other curve reaches) are pruned, repeatedly, so that a
construction line touching an outline cannot pull the chain off it; what remains is walked into
loops, each taking at every node the lowest-numbered curve it has not used. Gaps larger than
the merge distance are bridged (:func:`_bridged`).

Everything but the walk itself works on whole arrays (the ends, the nodes, the curves at each
node, the joins of every loop), and the lines that a loop reverses are made in one call
(:meth:`~quadblock.geometry.curves.LineSegment.many`): a drawing of 92,000 lines chains in a
few tenths of a second (bench/bench_readers.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from quadblock.errors import InvalidGeometryError, format_point
from quadblock.geometry.build import endpoints, length_of
from quadblock.geometry.curves import Curve, LineSegment
from quadblock.geometry.domain import Loop
from quadblock.tolerance import Tolerance

#: A chain as ``(curve index, reversed)`` pairs in the order the loop runs.
_Chain = list[tuple[int, bool]]


@dataclass(frozen=True)
class Chaining:
    """Loose curves joined end to end: the loops they close and the curves left over.

    Attributes
    ----------
    loops : list of Loop
        Closed chains, each labelled ``"loop k"``; small gaps are bridged.
    left_out : tuple of int
        Indices of the curves that belong to no closed loop (a dangling construction line,
        an open chain), in input order.
    message : str
        For ``left_out``: the first free end, the nearest other end and the gap between them.
    """

    loops: list[Loop]
    left_out: tuple[int, ...]
    message: str = ""


def curve_ends(curves: Sequence[Curve]) -> np.ndarray:
    """``(n, 2, 2)`` float: the start and the end of each curve.

    A line's are its two points, read for all lines at once; other curves are evaluated.
    """
    ends = np.empty((len(curves), 2, 2))
    lines = [i for i, c in enumerate(curves) if isinstance(c, LineSegment)]
    if lines:
        ends[lines, 0] = [curves[i].p0 for i in lines]  # type: ignore[attr-defined]
        ends[lines, 1] = [curves[i].p1 for i in lines]  # type: ignore[attr-defined]
    for i, curve in enumerate(curves):
        if not isinstance(curve, LineSegment):
            ends[i] = endpoints(curve)
    return ends


def curve_lengths(curves: Sequence[Curve], ends: np.ndarray) -> np.ndarray:
    """``(n,)`` float: the length of each curve, a line's from its :func:`curve_ends`."""
    lengths = np.hypot(*(ends[:, 1] - ends[:, 0]).T)
    for i, curve in enumerate(curves):
        if not isinstance(curve, LineSegment):
            lengths[i] = length_of(curve)
    return lengths


@dataclass(frozen=True)
class _Graph:
    """The curves as edges between their end nodes.

    ``incident[offsets[v]:offsets[v + 1]]`` are the curves at node ``v`` in index order;
    a curve whose two ends are one node (a circle) is in no list: it is a loop by itself.
    Python lists, not arrays: the walk reads them one item at a time.
    """

    start: list[int]
    end: list[int]
    incident: list[int]
    offsets: list[int]
    #: (g,) int: the curves in the lists, ascending.
    members: np.ndarray

    @classmethod
    def of(cls, node: np.ndarray) -> _Graph:
        start, end = node[0::2], node[1::2]
        members = np.flatnonzero(start != end)
        at = np.concatenate([start[members], end[members]])
        who = np.concatenate([members, members])
        order = np.lexsort((who, at))
        counts = np.bincount(at, minlength=len(node))
        offsets = np.concatenate([[0], np.cumsum(counts)])
        return cls(start.tolist(), end.tolist(), who[order].tolist(), offsets.tolist(), members)

    def degree(self) -> np.ndarray:
        """``(nodes,)`` int: how many curves reach each node."""
        return np.diff(self.offsets)

    def at(self, node: int) -> list[int]:
        return self.incident[self.offsets[node] : self.offsets[node + 1]]


def _nodes(ends: np.ndarray, radius: float) -> np.ndarray:
    """``(2n,)`` int: the node of each end, ends within ``radius`` (transitively) one node."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    count = len(ends)
    pairs = cKDTree(ends).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    _, node = connected_components(graph, directed=False)
    return node


def chain_loops(
    curves: Sequence[Curve],
    names: Sequence[str | None],
    sources: Sequence[str],
    *,
    radius: float,
    ends: np.ndarray | None = None,
    label: Callable[[int], str] | None = None,
) -> Chaining:
    """Join curves whose ends are within ``radius`` into closed loops, keeping what is left.

    Parameters
    ----------
    curves : sequence of Curve
    names : sequence of (str or None)
        The patch name of each curve.
    sources : sequence of str
        How messages name each curve (``"LINE #2A on layer 'wall'"``).
    radius : float
        Ends closer than this are one node.
    ends : (n, 2, 2) float, optional
        :func:`curve_ends` of ``curves``, when the caller has them already.
    label : callable, optional
        A loop's label from the index of its first curve (never reversed); by default
        ``"loop k"``, ``k`` counting the loops.

    Returns
    -------
    Chaining
        The loops, in the order of their first curves, and the curves left out.
    """
    if not len(curves):
        return Chaining([], ())
    ends = (curve_ends(curves) if ends is None else np.asarray(ends, dtype=float)).reshape(-1, 2)
    node = _nodes(ends, radius)
    graph = _Graph.of(node)
    end_nodes = np.column_stack([node[0::2], node[1::2]])[graph.members]
    free = graph.degree()[end_nodes] == 1
    rows, sides = np.nonzero(free)
    free_ends = list(zip(graph.members[rows].tolist(), sides.tolist(), strict=True))
    pruned = _prune(graph, graph.members[free.any(axis=1)].tolist())
    used = bytearray(len(curves))
    for i in pruned:
        used[i] = 1
    alone = np.flatnonzero(node[0::2] == node[1::2]).tolist()
    chains: list[_Chain] = [[(i, False)] for i in alone]
    stuck: list[int] = []
    for i in graph.members.tolist():
        if used[i]:
            continue
        chain = _walk(i, graph, used)
        if chain is None:
            stuck.append(i)
        else:
            chains.append(chain)
    chains.sort(key=lambda ch: ch[0][0])
    loops = _closed(curves, names, chains, ends=ends, radius=radius, label=label)
    left_out = tuple(sorted({*pruned, *stuck}))
    message = _open_message(sources, free_ends, ends, node, radius) if left_out else ""
    return Chaining(loops, left_out, message)


def _prune(graph: _Graph, queue: list[int]) -> set[int]:
    """Remove, repeatedly, every curve with an end no other curve reaches (from ``queue``,
    the curves with such an end to begin with)."""
    degree = graph.degree().tolist()
    pruned: set[int] = set()
    while queue:
        i = queue.pop()
        if i in pruned:
            continue
        pruned.add(i)
        for nd in (graph.start[i], graph.end[i]):
            degree[nd] -= 1
            if degree[nd] == 1:
                queue.extend(j for j in graph.at(nd) if j not in pruned)
    return pruned


def _walk(first: int, graph: _Graph, used: bytearray) -> _Chain | None:
    """Follow unused curves from ``first`` until the chain is back at its start node."""
    used[first] = 1
    chain = [(first, False)]
    origin, tip = graph.start[first], graph.end[first]
    incident, offsets = graph.incident, graph.offsets
    while tip != origin:
        for following in incident[offsets[tip] : offsets[tip + 1]]:
            if not used[following]:
                break
        else:
            return None
        used[following] = 1
        flip = graph.end[following] == tip
        chain.append((following, flip))
        tip = graph.start[following] if flip else graph.end[following]
    return chain


def _closed(
    curves: Sequence[Curve],
    names,
    chains: list[_Chain],
    *,
    ends: np.ndarray,
    radius: float,
    label: Callable[[int], str] | None,
) -> list[Loop]:
    """The loops of ``chains``, each curve the way its chain runs, the gaps bridged.

    A chain of lines whose joins meet exactly (the common case: a CAD program writes the
    shared point twice) is taken as it is, found for all chains at once.
    """
    flipped = [i for chain in chains for i, flip in chain if flip]
    lines = {i: c for i in flipped if isinstance(c := curves[i], LineSegment)}
    backward = LineSegment.many([c.p1 for c in lines.values()], [c.p0 for c in lines.values()])
    turned: dict[int, Curve] = dict(zip(lines, backward, strict=True))
    turned.update((i, curves[i].reversed()) for i in flipped if i not in turned)
    exact = _exact_joins(chains, ends)
    result: list[Loop] = []
    for chain, meets in zip(chains, exact, strict=True):
        oriented = [turned[i] if flip else curves[i] for i, flip in chain]
        chain_names = [names[i] for i, _ in chain]
        if meets and all(isinstance(c, LineSegment) for c in oriented):
            loop_curves, loop_names = tuple(oriented), tuple(chain_names)
        else:
            loop_curves, loop_names = _bridged(oriented, chain_names, radius)
        text = label(chain[0][0]) if label else f"loop {len(result) + 1}"
        result.append(Loop(loop_curves, loop_names, text))
    return result


def _exact_joins(chains: list[_Chain], ends: np.ndarray) -> list[bool]:
    """For each chain, True when every curve ends exactly where the next one starts."""
    if not chains:
        return []
    sizes = np.array([len(chain) for chain in chains])
    index, flip = np.array([pair for chain in chains for pair in chain], dtype=int).T
    start, end = ends[2 * index + flip], ends[2 * index + 1 - flip]
    first = np.repeat(np.cumsum(sizes) - sizes, sizes)
    position = np.arange(len(index)) - first
    following = first + (position + 1) % np.repeat(sizes, sizes)
    meets = np.all(end == start[following], axis=1)
    missed = np.add.reduceat((~meets).astype(int), np.cumsum(sizes) - sizes)
    return (missed == 0).tolist()


def _bridged(curves: list[Curve], names: list, radius: float):
    """The chain with the gaps between consecutive curves closed.

    A line's end is moved onto its neighbour's (no new corner); between two curves a short
    line is inserted, as a renderer would draw it.
    """
    out_c: list[Curve] = []
    out_n: list = []
    count = len(curves)
    curves = list(curves)
    for k in range(count):
        nxt = (k + 1) % count
        end, start = endpoints(curves[k])[1], endpoints(curves[nxt])[0]
        out_c.append(curves[k])
        out_n.append(names[k])
        if count == 1 or (end[0] == start[0] and end[1] == start[1]):
            continue
        here, there = curves[k], curves[nxt]
        if isinstance(here, LineSegment) and k + 1 < count:
            out_c[-1] = LineSegment(here.p0, start)
        elif isinstance(there, LineSegment) and nxt != 0:
            curves[nxt] = LineSegment(end, there.p1)
        elif isinstance(curves[nxt], LineSegment) and isinstance(out_c[0], LineSegment):
            out_c[0] = LineSegment(end, out_c[0].p1)
        elif math.hypot(start[0] - end[0], start[1] - end[1]) > 1e-9 * radius:
            out_c.append(LineSegment(end, start))
            out_n.append(names[k])
    return tuple(out_c), tuple(out_n)


def _open_message(sources, free_ends, ends, node, radius) -> str:
    """Name the first free end, the nearest other free end and the gap between them."""
    if not free_ends:
        return "curves that cross or branch close no loop"
    # A chain is followed forward, so its loose end is where the message starts.
    i, k = next(((j, m) for j, m in free_ends if m == 1), free_ends[0])
    point = ends[2 * i + k]
    where = "ends" if k == 1 else "starts"
    text = f"open chain: {sources[i]} {where} at {format_point(point)} and nothing continues it"
    others = [2 * j + m for j, m in free_ends if node[2 * j + m] != node[2 * i + k]]
    if others:
        gaps = np.hypot(*(ends[others] - point).T)
        best = others[int(np.argmin(gaps))]
        text += (
            f"; the nearest free end is {format_point(ends[best])} of {sources[best // 2]},"
            f" {float(gaps.min()):.3g} away (curve ends closer than {radius:.3g} are joined)"
        )
    return text


def chain_curves(
    curves: Sequence[Curve],
    names: Sequence[str | None],
    sources: Sequence[str],
    tolerance: Tolerance | None = None,
    *,
    radius: float | None = None,
) -> list[Loop]:
    """Join loose curves end to end into closed loops (DXF entities, SVG subpaths).

    Curves are reversed where needed. A curve that is closed by itself (a circle) is a loop.

    Parameters
    ----------
    curves, names, sources
        As in :func:`chain_loops`.
    tolerance : Tolerance, optional
        The drawing's tolerance (default: from the curves' extent).
    radius : float, optional
        Ends closer than this are joined (default: the tolerance's chain distance).

    Raises
    ------
    InvalidGeometryError
        When a chain does not close, naming the loose end, the nearest other end and the gap.
    """
    if not curves:
        return []
    tol = tolerance or Tolerance.for_points(
        np.concatenate([c.point(np.linspace(0, 1, 5)) for c in curves])
    )
    keep = [i for i, c in enumerate(curves) if length_of(c) > tol.merge]
    result = chain_loops(
        [curves[i] for i in keep],
        [names[i] for i in keep],
        [sources[i] for i in keep],
        radius=radius if radius is not None else max(tol.chain, tol.merge),
    )
    if result.left_out:
        raise InvalidGeometryError(result.message)
    return result.loops
