"""OpenFOAM ``blockMeshDict``: the block layout as a one-cell-thick 2D case for blockMesh.

blockMesh meshes the blocks itself, so what is written is the layout, not the quad mesh: the
vertices of every block at ``z = 0`` and ``z = thickness``, one ``hex`` per block with its cell
counts, the curved block edges, and the boundary patches. The front and back planes are one
``empty`` patch, ``frontAndBack``; every other boundary face is in the patch its layout edge
names (``boundary`` when it names none).

Conventions
-----------
* A block's corners are counter-clockwise seen from +z, so ``hex (c0 c1 c2 c3 c0' c1' c2'
  c3')`` with primes at ``z = thickness`` is right-handed: blockMesh's ``x1`` runs along block
  side 0 (``i``), ``x2`` along side 3 reversed (``j``), ``x3`` along +z.
* Curved edges: ``arc`` through the mid-point of a piece of a circular arc; ``polyLine``
  through points of the true curve, or of the edge's polyline, otherwise; no entry for a
  straight edge. blockMesh spreads nodes by length along all three, as :func:`edge_point`
  does.
* Grading: the spacing of the mesh's nodes along every layout edge is read off the mesh
  (:func:`fractions_from_mesh`: graded by sizes, or evened by the smoothing) and written as
  each block's ``edgeGrading``, multi-grading sections of geometric runs of cells
  (:func:`grading_text`), so that blockMesh puts the mesh's nodes on every block edge; a
  block whose edges are even is ``simpleGrading (1 1 1)``. Inside a block blockMesh blends
  the edges its own way, which is the mesh's transfinite patch for even edges (within 1e-5
  of a cell) but not for graded ones (within 10 % of a cell on the fig. 27 plate, the hole
  at a fifth of h).
* Boundary faces are listed outward (``a b b' a'`` for a side ``a -> b`` with the domain on its
  left).

T-junctions
-----------
blockMesh joins blocks only through whole faces with the same four vertices. Where a block side
is a chain of several layout edges (a T-junction on it), the block is split along the grid line
through each intermediate vertex, and the cut is carried across the block to its opposite side,
where it may split the neighbouring block in turn; this repeats until every block's side
vertices match its neighbours' (a fix-point over the layout's chords, which always ends because
cuts are only added at interval positions). The result is conforming, so blockMesh's default
topological merge works: ``mergeType points`` (geometric merging) is not needed, and nothing
depends on a merge tolerance. The cell count and every node on a layout edge are unchanged by
the splitting.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from quadblock.errors import InputError, InternalError
from quadblock.meshing.extrude import Extrusion, Wedge, end_names, z_cells
from quadblock.meshing.transfinite import boundary_params, coons_patch
from quadblock.patches import edge_patch_name, foam_patch_type, layout_patch_types
from quadblock.writers import atomic_path, distinct_names
from quadblock.writers.transaction import write_text

EMPTY_PATCH = "frontAndBack"

_HEADER = """\
/*--------------------------------*- C++ -*----------------------------------*\\
  Written by quadblock: a block-structured 2D mesh, one cell thick in z.
\\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      blockMeshDict;
}
"""


def foam_names(names: Sequence[str], reserved: Sequence[str] = (EMPTY_PATCH,)) -> list[str]:
    """Valid, distinct OpenFOAM patch names (letters, digits, ``_``; starting with a letter)."""
    cleaned = []
    for name in names:
        clean = re.sub(r"[^A-Za-z0-9_]", "_", name) or "patch"
        cleaned.append(clean if clean[0].isalpha() else "patch_" + clean)
    return distinct_names(cleaned, taken=reserved)


def end_patches(extrusion=None) -> tuple[tuple[str, str], ...]:
    """``(name, type)`` of the end patches: one ``empty`` patch for the 2D case (``None``), a
    ``symmetryPlane`` at each end of an extruded one (:class:`~quadblock.meshing.extrude.
    Extrusion`: a quasi-2D flow that runs as written, whatever its layers), a ``wedge`` at
    each side of an axisymmetric one (:class:`~quadblock.meshing.extrude.Wedge`)."""
    if extrusion is None:
        return ((EMPTY_PATCH, "empty"),)
    kind = "wedge" if isinstance(extrusion, Wedge) else "symmetryPlane"
    return tuple((name, kind) for name in end_names(extrusion))


def foam_patch_names(layout, extrusion=None) -> dict[str, str]:
    """Each boundary patch name of ``layout`` -> its name in the ``blockMeshDict``."""
    names = [edge_patch_name(layout.domain, e) for e in layout.edges if e.on_boundary]
    unique = list(dict.fromkeys(names))
    reserved = [name for name, _ in end_patches(extrusion)]
    return dict(zip(unique, foam_names(unique, reserved=reserved), strict=True))


# -- geometry of layout edges ----------------------------------------------------------------


def _polyline_at(points: np.ndarray, fractions) -> np.ndarray:
    """Points at arc-length fractions of a polyline: ``(k, 2)`` float."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.asarray(fractions, dtype=float) * s[-1]
    return np.column_stack([np.interp(target, s, points[:, k]) for k in range(2)])


def _single_curve(layout, e: int):
    """``(curve, t0, t1)`` when edge ``e`` follows one domain curve, else ``None``."""
    edge = layout.edges[e]
    if len(edge.boundary) != 1:
        return None
    piece = edge.boundary[0]
    return layout.domain.loops[piece.loop].curves[piece.curve], piece.t0, piece.t1


def edge_point(layout, e: int, fractions) -> np.ndarray:
    """Points of layout edge ``e`` at arc-length fractions (0 at its start): ``(k, 2)``.

    A boundary edge is evaluated on the true curves, any other on its polyline.
    """
    fractions = np.atleast_1d(np.asarray(fractions, dtype=float))
    found = _single_curve(layout, e)
    if found is None and layout.edges[e].on_boundary:
        loops, curves, params = boundary_params(layout.domain, layout.edges[e], fractions)
        pts = np.array(
            [
                layout.domain.loops[k].curves[c].point(t)
                for k, c, t in zip(loops, curves, params, strict=True)
            ]
        ).reshape(-1, 2)
    elif found is None:
        pts = _polyline_at(layout.edges[e].points, fractions)
    else:
        curve, t0, t1 = found
        s0, s1 = curve.length_at(t0), curve.length_at(t1)
        pts = np.asarray(curve.point(curve.param_at_length(s0 + fractions * (s1 - s0))))
        pts = pts.reshape(-1, 2)
    edge = layout.edges[e]
    pts = np.array(pts, dtype=float)
    pts[fractions <= 0.0] = layout.vertices[edge.start].point
    pts[fractions >= 1.0] = layout.vertices[edge.end].point
    return pts


def _is_straight(points: np.ndarray, rel: float = 1e-9) -> bool:
    chord = points[-1] - points[0]
    length = float(np.hypot(*chord))
    if length == 0.0:
        return False
    rel_pts = points - points[0]
    dev = np.abs(chord[0] * rel_pts[:, 1] - chord[1] * rel_pts[:, 0]) / length
    return bool(dev.max() <= rel * length)


def _edge_shape(layout, e: int, f0: float, f1: float, cells: int):
    """How blockMesh should draw the part ``[f0, f1]`` of edge ``e`` (fractions, any order).

    Returns ``None`` (straight), ``("arc", mid)`` or ``("polyLine", points)`` with ``points``
    ``(k, 2)`` strictly between the two ends.
    """
    found = _single_curve(layout, e)
    if found is not None and found[0].kind == "line":
        return None
    if found is not None and found[0].kind == "arc":
        return ("arc", edge_point(layout, e, [(f0 + f1) / 2])[0])
    if layout.edges[e].on_boundary:
        count = max(8, 4 * cells)
        inner = edge_point(layout, e, np.linspace(f0, f1, count + 1)[1:-1])
        return ("polyLine", inner)
    pts = layout.edges[e].points
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-300)
    lo, hi = min(f0, f1), max(f0, f1)
    inner = pts[(s > lo + 1e-12) & (s < hi - 1e-12)]
    if f0 > f1:
        inner = inner[::-1]
    ends = edge_point(layout, e, [f0, f1])
    if _is_straight(np.concatenate([ends[:1], inner, ends[1:]])):
        return None
    return ("polyLine", inner)


# -- the blocks blockMesh gets -----------------------------------------------------------------


@dataclass(frozen=True)
class _Entry:
    """One edge of a block side: ``offset`` intervals from the side's first corner."""

    edge: int
    forward: bool
    offset: int
    count: int


def _check_intervals(layout, intervals) -> list[int]:
    if isinstance(intervals, Mapping):
        intervals = [intervals.get(e) for e in range(len(layout.edges))]
    counts = list(intervals)
    if len(counts) != len(layout.edges):
        raise InputError(
            f"intervals: {len(counts)} counts given for a layout of {len(layout.edges)} edges"
        )
    for e, n in enumerate(counts):
        if n is None or int(n) != n or n < 1:
            raise InputError(f"intervals: edge {e} needs a whole number >= 1, got {n!r}")
    return [int(n) for n in counts]


def _sides(layout, counts: list[int]) -> list[list[list[_Entry]]]:
    out = []
    for b, block in enumerate(layout.blocks):
        sides = []
        for side in block.sides:
            entries, offset = [], 0
            for ref in side:
                entries.append(_Entry(ref.edge, ref.forward, offset, counts[ref.edge]))
                offset += counts[ref.edge]
            sides.append(entries)
        lengths = [sum(x.count for x in s) for s in sides]
        if lengths[0] != lengths[2] or lengths[1] != lengths[3]:
            raise InputError(
                f"intervals: block {b} has {lengths[0]} and {lengths[2]} intervals on sides 0 "
                f"and 2, {lengths[1]} and {lengths[3]} on sides 1 and 3; opposite sides must match"
            )
        out.append(sides)
    return out


def _locate(entries: list[_Entry], p: int) -> tuple[int, int, int]:
    """``(edge, local forward position, count)`` of position ``p`` along a side."""
    for x in entries:
        if x.offset <= p <= x.offset + x.count:
            local = p - x.offset
            return x.edge, (local if x.forward else x.count - local), x.count
    raise InternalError(f"position {p} is past the end of a block side")


def _split(layout, sides, counts) -> list[tuple[list[int], list[int]]]:
    """The cut positions of every block: ``(i_cuts, j_cuts)``, ends included, sorted.

    See the module docstring (T-junctions).
    """
    cuts: list[set[int]] = [set() for _ in layout.edges]

    def positions(entries: list[_Entry]) -> set[int]:
        out: set[int] = set()
        for x in entries:
            out.update((x.offset, x.offset + x.count))
            for c in cuts[x.edge]:
                out.add(x.offset + (c if x.forward else x.count - c))
        return out

    def union(b: int, a: int, c: int) -> set[int]:
        length = sum(x.count for x in sides[b][a])
        return positions(sides[b][a]) | {length - p for p in positions(sides[b][c])}

    changed = True
    while changed:
        changed = False
        for b in range(len(layout.blocks)):
            for a, c in ((0, 2), (1, 3)):
                length = sum(x.count for x in sides[b][a])
                for idx in union(b, a, c):
                    for side, p in ((a, idx), (c, length - idx)):
                        e, local, n = _locate(sides[b][side], p)
                        if 0 < local < n and local not in cuts[e]:
                            cuts[e].add(local)
                            changed = True
    return [(sorted(union(b, 0, 2)), sorted(union(b, 1, 3))) for b in range(len(layout.blocks))]


@dataclass
class FoamBlocks:
    """The blockMesh description of a layout: 2D vertices, hexes, curved edges, patches.

    Attributes
    ----------
    points : (v, 2) float
        The vertices at ``z = 0`` (the same again at ``z = thickness``).
    hexes : list of ((4,) int, (ni, nj), layout block)
        Bottom corners counter-clockwise, and the cell counts.
    edges : dict
        ``(a, b) -> ("arc", mid (2,))`` or ``("polyLine", points (k, 2))``, ``a -> b``.
    patches : dict
        Patch name -> list of ``(a, b)`` bottom vertex pairs, the domain on the left of ``a -> b``.
    gradings : list of 4-tuples of (k,) float
        Per hex, the cell lengths along its bottom (``0 -> 1``), right (``1 -> 2``), top
        (``3 -> 2``) and left (``0 -> 3``) sides, for its ``edgeGrading``.
    """

    points: np.ndarray
    hexes: list
    edges: dict
    patches: dict
    gradings: list = field(default_factory=list)


def foam_blocks(layout, intervals, extrusion=None, *, fractions=None) -> FoamBlocks:
    """Split the layout where blockMesh needs it and number its vertices (module docstring).

    Parameters
    ----------
    layout : BlockLayout
    intervals : sequence of int, or mapping edge -> int
        The cell count along each layout edge; opposite block sides must add up alike.
    fractions : sequence of (count + 1,) float, optional
        The arc-length fractions of the nodes along each layout edge (a graded mesh's,
        :func:`fractions_from_mesh`); default: evenly spaced.

    Raises
    ------
    InputError
        When a count is missing or not a positive integer, or opposite sides differ.
    """
    counts = _check_intervals(layout, intervals)
    spread = _check_fractions(counts, fractions)
    nodes = [edge_point(layout, e, f) for e, f in enumerate(spread)]
    sides = _sides(layout, counts)
    cuts = _split(layout, sides, counts)
    grids = [_block_grid(sides[b], nodes) for b in range(len(layout.blocks))]
    made = _FoamBuilder(layout, sides, spread, nodes, grids, foam_patch_names(layout, extrusion))
    for b, (icuts, jcuts) in enumerate(cuts):
        for j0, j1 in itertools.pairwise(jcuts):
            for i0, i1 in itertools.pairwise(icuts):
                made.add_hex(b, (i0, j0, i1, j1), (icuts[-1], jcuts[-1]))
    return FoamBlocks(
        np.array(made.coords).reshape(-1, 2), made.hexes, made.edges, made.patches, made.gradings
    )


class _FoamBuilder:
    """The hexes of :func:`foam_blocks` as they are made, with their vertices numbered.

    A vertex is keyed by what it is -- a layout vertex ``("v", vertex)``, a node inside a
    layout edge ``("e", edge, local)``, or a grid point inside a split block ``("b", block,
    i, j)`` -- so that the hexes on either side of a cut share it.
    """

    def __init__(self, layout, sides, spread, nodes, grids, foam: dict[str, str]):
        self.layout, self.sides, self.spread = layout, sides, spread
        self.nodes, self.grids, self.foam = nodes, grids, foam
        self.keys: dict[tuple, int] = {}
        self.coords: list[np.ndarray] = []
        self.hexes: list = []
        self.gradings: list = []
        self.edges: dict = {}
        self.patches: dict = {foam[n]: [] for n in foam}

    def _vertex(self, key: tuple, point_of) -> int:
        if key not in self.keys:
            self.keys[key] = len(self.coords)
            self.coords.append(np.asarray(point_of(), dtype=float))
        return self.keys[key]

    def _side_key(self, b: int, side: int, p: int) -> tuple:
        e, local, n = _locate(self.sides[b][side], p)
        edge = self.layout.edges[e]
        if local == 0:
            return ("v", edge.start)
        if local == n:
            return ("v", edge.end)
        return ("e", e, local)

    def _key_point(self, key: tuple) -> np.ndarray:
        if key[0] == "v":
            return np.asarray(self.layout.vertices[key[1]].point, dtype=float)
        _, e, local = key
        return self.nodes[e][local]

    def _boundary_key(self, b: int, i: int, j: int, ni: int, nj: int) -> tuple | None:
        if j == 0:
            return self._side_key(b, 0, i)
        if i == ni:
            return self._side_key(b, 1, j)
        if j == nj:
            return self._side_key(b, 2, ni - i)
        if i == 0:
            return self._side_key(b, 3, nj - j)
        return None

    def _grid_vertex(self, b: int, i: int, j: int, size: tuple[int, int]) -> int:
        key = self._boundary_key(b, i, j, *size)
        if key is None:
            return self._vertex(("b", b, i, j), lambda: self.grids[b][j, i])
        return self._vertex(key, lambda: self._key_point(key))

    def add_hex(self, b: int, box: tuple[int, int, int, int], size: tuple[int, int]) -> None:
        """The hex of block ``b`` over grid cells ``box = (i0, j0, i1, j1)`` of ``size``
        ``(ni, nj)``: its vertices, curved edges, boundary faces and grading."""
        i0, j0, i1, j1 = box
        corners = [(i0, j0), (i1, j0), (i1, j1), (i0, j1)]
        ids = [self._grid_vertex(b, i, j, size) for i, j in corners]
        self.hexes.append((ids, (i1 - i0, j1 - j0), b))
        steps = [
            self._hex_side(b, corners[k], corners[(k + 1) % 4], (ids[k], ids[(k + 1) % 4]), size)
            for k in range(4)
        ]
        # blockMesh grades x1 edges 0 -> 1 and 3 -> 2, x2 edges 0 -> 3 and 1 -> 2.
        self.gradings.append((steps[0], steps[1], steps[2][::-1], steps[3][::-1]))

    def _hex_side(self, b: int, first, second, ends: tuple[int, int], size) -> np.ndarray:
        """The cell lengths along one side of a hex, its shape and patch recorded."""
        (ia, ja), (ib, jb) = first, second
        a, c = ends
        new = (a, c) not in self.edges and (c, a) not in self.edges
        on = _on_side(ia, ja, ib, jb, *size)
        if on is None:
            grid = self.grids[b]
            line = np.array([grid[j, i] for i, j in _grid_line(ia, ja, ib, jb)])
            if new and (shape := _interior_shape(line)) is not None:
                self.edges[(a, c)] = shape
            return np.linalg.norm(np.diff(line, axis=0), axis=1)
        side, pa, pb = on
        e, la, lb = _same_edge(self.sides[b][side], pa, pb)
        spread = self.spread[e]
        if new:
            shape = _edge_shape(self.layout, e, spread[la], spread[lb], abs(lb - la))
            if shape is not None:
                self.edges[(a, c)] = shape
        edge = self.layout.edges[e]
        if edge.on_boundary:
            self.patches[self.foam[edge_patch_name(self.layout.domain, edge)]].append((a, c))
        # Along a layout edge blockMesh spreads by arc length, as the fractions are.
        part = np.diff(spread[min(la, lb) : max(la, lb) + 1])
        return part if lb > la else part[::-1]


def _check_fractions(counts: list[int], fractions) -> list[np.ndarray]:
    """Each edge's node fractions: ``fractions`` checked, or even ones when None."""
    if fractions is None:
        return [np.linspace(0.0, 1.0, n + 1) for n in counts]
    out = [np.asarray(f, dtype=float).reshape(-1) for f in fractions]
    if len(out) != len(counts):
        raise InputError(f"fractions: {len(out)} given for a layout of {len(counts)} edges")
    for e, (f, n) in enumerate(zip(out, counts, strict=True)):
        if f.size != n + 1 or f[0] != 0.0 or f[-1] != 1.0 or np.any(np.diff(f) <= 0):
            raise InputError(f"fractions: edge {e} needs {n + 1} increasing fractions from 0 to 1")
    return out


def _block_grid(block_sides: list[list[_Entry]], nodes: list[np.ndarray]) -> np.ndarray:
    """The transfinite grid ``(nj + 1, ni + 1, 2)`` of a block from its edges' nodes.

    The same patch as the mesh's (:func:`~quadblock.meshing.transfinite.coons_patch`), so that
    the cut lines and the vertices inside a split block are where the mesh has its nodes.
    """

    def chain(entries: list[_Entry]) -> np.ndarray:
        parts = [nodes[x.edge] if x.forward else nodes[x.edge][::-1] for x in entries]
        return np.concatenate([parts[0], *(p[1:] for p in parts[1:])])

    bottom, right, top, left = (chain(entries) for entries in block_sides)
    return coons_patch(bottom, right, top[::-1], left[::-1])


def _on_side(ia: int, ja: int, ib: int, jb: int, ni: int, nj: int):
    """``(side, position a, position b)`` when the segment lies on a block side, else None."""
    if ja == jb == 0:
        return 0, ia, ib
    if ia == ib == ni:
        return 1, ja, jb
    if ja == jb == nj:
        return 2, ni - ia, ni - ib
    if ia == ib == 0:
        return 3, nj - ja, nj - jb
    return None


def _same_edge(entries: list[_Entry], pa: int, pb: int) -> tuple[int, int, int]:
    """The layout edge holding side positions ``pa..pb``, and their forward local positions."""
    lo, hi = min(pa, pb), max(pa, pb)
    for x in entries:
        if x.offset <= lo and hi <= x.offset + x.count:

            def local(p: int, x=x) -> int:
                return p - x.offset if x.forward else x.count - (p - x.offset)

            return x.edge, local(pa), local(pb)
    raise InternalError(f"side positions {pa}..{pb} span two layout edges")


def _grid_line(ia: int, ja: int, ib: int, jb: int) -> list[tuple[int, int]]:
    """Integer grid points from ``(ia, ja)`` to ``(ib, jb)`` along one index."""
    if ja == jb:
        step = 1 if ib > ia else -1
        return [(i, ja) for i in range(ia, ib + step, step)]
    step = 1 if jb > ja else -1
    return [(ia, j) for j in range(ja, jb + step, step)]


def _interior_shape(points: np.ndarray):
    """``None`` for a straight cut line, else ``("polyLine", inner points)``."""
    if len(points) < 3 or _is_straight(points):
        return None
    return ("polyLine", points[1:-1])


# -- the file ----------------------------------------------------------------------------------


def _default_thickness(layout, counts: list[int]) -> float:
    """The mean cell size: the layout's edge length over its interval count."""
    total = sum(edge.length for edge in layout.edges)
    return total / max(sum(counts), 1) if total > 0 else 1.0


def _vec(x: float, y: float, z: float) -> str:
    return f"({_num(x)} {_num(y)} {_num(z)})"


def _num(x: float) -> str:
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)


@dataclass(frozen=True)
class _Sides:
    """Where the blockMeshDict puts the layout's two copies: at z = 0 and z = thickness, or
    turned to either side of the x axis for a wedge (:class:`~quadblock.meshing.extrude.Wedge`),
    where a vertex on the axis is one vertex for both."""

    thickness: float
    wedge: Wedge | None = None

    def place(self, xy: np.ndarray, side: int) -> np.ndarray:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.wedge is not None:
            return self.wedge.placed(xy, -1 if side == 0 else 1)
        return np.column_stack([xy, np.full(len(xy), side * self.thickness)])

    def tops(self, points: np.ndarray) -> np.ndarray:
        """The vertex index of each vertex's copy at the back."""
        n = len(points)
        if self.wedge is None:
            return np.arange(n) + n
        return np.where(self.wedge.on_axis(points), np.arange(n), np.arange(n) + n)


#: Cells whose lengths differ by less than this fraction are the same length, and steps whose
#: ratios do: ``simpleGrading (1 1 1)`` or one geometric section, not a section per cell.
GRADING_RELATIVE = 1e-9


def grading_text(steps) -> str:
    """blockMesh's grading of a block edge with cell lengths ``steps`` ((k,) float), in order.

    ``1`` for even cells, an expansion ratio (last / first) for a geometric run, else a
    multi-grading list of sections ``(length fraction, cell fraction, expansion)``, one per
    geometric run of cells, which blockMesh spreads exactly as ``steps`` are.

    Examples
    --------
    >>> grading_text([1.0, 1.0, 1.0])
    '1'
    >>> grading_text([1.0, 2.0, 4.0])
    '4.0'
    >>> grading_text([1.0, 2.0, 2.0])
    '((0.6 0.6666666666666666 2.0) (0.4 0.3333333333333333 1.0))'
    """
    steps = np.asarray(steps, dtype=float)
    ratios = steps[1:] / steps[:-1]
    runs, start = [], 0
    for k in range(1, len(steps)):
        # Cell k joins the run of the cells before it when it grows by the run's ratio.
        if k - start >= 2 and abs(ratios[k - 1] - ratios[k - 2]) > GRADING_RELATIVE * ratios[k - 2]:
            runs.append((start, k))
            start = k
    runs.append((start, len(steps)))
    if len(runs) == 1:
        expansion = steps[-1] / steps[0]
        return "1" if abs(expansion - 1.0) <= GRADING_RELATIVE else repr(float(expansion))
    total, count = float(steps.sum()), len(steps)
    sections = [
        f"({float(steps[a:b].sum()) / total!r} {(b - a) / count!r} "
        f"{float(steps[b - 1] / steps[a])!r})"
        for a, b in runs
    ]
    return "(" + " ".join(sections) + ")"


def _grading(steps: tuple) -> str:
    """``simpleGrading (1 1 1)`` for an even hex, else its ``edgeGrading``."""
    bottom, right, top, left = (grading_text(x) for x in steps)
    if bottom == right == top == left == "1":
        return "simpleGrading (1 1 1)"
    x1, x2 = f"{bottom} {top} {top} {bottom}", f"{left} {right} {right} {left}"
    return f"edgeGrading ({x1} {x2} 1 1 1 1)"


def blockmeshdict_text(
    layout,
    intervals,
    thickness: float | None = None,
    patch_types=None,
    *,
    extrusion=None,
    fractions=None,
) -> str:
    """The text of the ``blockMeshDict`` of ``layout`` (see the module docstring).

    Parameters
    ----------
    layout : BlockLayout
    intervals : sequence of int, or mapping edge -> int
        Cells along each layout edge.
    thickness : float, optional
        Extent in z of the 2D case; the mean cell size when not given (keeps checkMesh's
        aspect ratio sane).
    patch_types : mapping of patch name to type, optional
        As :func:`quadblock.patches.patch_type_table` gives a mesh's; by convention otherwise.
    extrusion : Extrusion or Wedge, optional
        The mesh extruded (its layers in z over its thickness, a ``symmetryPlane`` patch at
        each end), or an axisymmetric wedge about the x axis (one cell, ``wedge`` patches;
        blocks on the axis collapse into prisms); default: the 2D case, one cell thick
        between the ``empty`` ends (:func:`end_patches`).
    fractions : sequence of (count + 1,) float, optional
        Arc-length fractions of the nodes along each layout edge (:func:`fractions_from_mesh`),
        which ``edgeGrading`` carries; default: even cells, ``simpleGrading (1 1 1)``.
    """
    counts = _check_intervals(layout, intervals)
    fb = foam_blocks(layout, counts, extrusion, fractions=fractions)
    if isinstance(extrusion, Extrusion):
        thickness = extrusion.thickness
    dz = _default_thickness(layout, counts) if thickness is None else float(thickness)
    if not (dz > 0 and math.isfinite(dz)):
        raise InputError(f"thickness must be a positive length, got {thickness!r}")
    sides = _Sides(dz, extrusion if isinstance(extrusion, Wedge) else None)
    layers = z_cells(extrusion)
    top = sides.tops(fb.points)
    out = [_HEADER, "scale 1;", "", "vertices", "("]
    for side in (0, 1):
        for k, xyz in enumerate(sides.place(fb.points, side)):
            out.append(f"    {_vec(*xyz)}  // {k + side * len(fb.points)}")
    out += [");", "", "blocks", "("]
    for (ids, (ni, nj), b), steps in zip(fb.hexes, fb.gradings, strict=True):
        corners = " ".join(str(v) for v in (*ids, *top[ids]))
        out.append(f"    hex ({corners}) ({ni} {nj} {layers}) {_grading(steps)}  // block {b}")
    out += [");", "", "edges", "(", *_edge_lines(fb, sides, top), ");", "", "boundary", "("]
    out += _boundary_lines(layout, fb, top, patch_types=patch_types, extrusion=extrusion)
    out += [");", "", "mergePatchPairs", "(", ");", ""]
    return "\n".join(out)


def _edge_lines(fb: FoamBlocks, sides: _Sides, top: np.ndarray) -> list[str]:
    """The curved edges of both copies of the layout."""
    out = []
    for (a, c), (kind, data) in fb.edges.items():
        for side, (p, q) in enumerate(((a, c), (top[a], top[c]))):
            if side == 1 and p == a and q == c:
                continue  # an edge on a wedge's axis is one edge
            if kind == "arc":
                out.append(f"    arc {p} {q} {_vec(*sides.place(data, side)[0])}")
            else:
                pts = " ".join(_vec(*xyz) for xyz in sides.place(data, side))
                out.append(f"    polyLine {p} {q} ({pts})")
    return out


def _boundary_lines(layout, fb: FoamBlocks, top, *, patch_types, extrusion) -> list[str]:
    """The boundary patches: the layout's, then the two ends."""
    out = []
    foam = foam_patch_names(layout, extrusion)
    kinds = {foam[name]: kind for name, kind in layout_patch_types(layout, patch_types).items()}
    for name, faces in fb.patches.items():
        # A face along a wedge's axis has no area: blockMesh collapses it, leaving its patch
        # with no face there, as the polyMesh route writes it.
        if not faces:
            continue
        kind, groups = foam_patch_type(kinds[name])
        out += [f"    {name}", "    {", f"        type {kind};"]
        out += [f"        inGroups ({' '.join(groups)});"] if groups else []
        out += ["        faces", "        ("]
        out += [f"            ({a} {c} {top[c]} {top[a]})" for a, c in faces]
        out += ["        );", "    }"]
    front = [f"            ({c0} {c3} {c2} {c1})" for (c0, c1, c2, c3), _, _ in fb.hexes]
    back = [f"            ({' '.join(str(top[v]) for v in ids)})" for ids, _, _ in fb.hexes]
    ends = end_patches(extrusion)
    if len(ends) == 1:  # one empty patch: each block's front and back together
        faces = [[f for pair in zip(front, back, strict=True) for f in pair]]
    else:
        faces = [front, back]
    for (name, kind), listed in zip(ends, faces, strict=True):
        out += [f"    {name}", "    {", f"        type {kind};", "        faces", "        ("]
        out += [*listed, "        );", "    }"]
    return out


def write_blockmeshdict(
    path: str | os.PathLike,
    layout,
    intervals,
    thickness: float | None = None,
    patch_types=None,
    *,
    extrusion=None,
    fractions=None,
) -> None:
    """Write the ``blockMeshDict`` of ``layout``; the file appears whole or not at all.

    Parameters
    ----------
    path : path whose name ends in ``blockMeshDict``
        Usually ``<case>/system/blockMeshDict``.
    layout : BlockLayout
    intervals : sequence of int, or mapping edge -> int
        Cells along each layout edge (the interval assignment of §7).
    thickness : float, optional
        Extent in z (default: the mean cell size).
    patch_types : mapping of patch name to type, optional
        The mesh's (:func:`quadblock.patches.patch_type_table`); by convention otherwise.
    extrusion : Extrusion or Wedge, optional
        The mesh extruded or turned into a wedge (:func:`blockmeshdict_text`).
    fractions : sequence of (count + 1,) float, optional
        Arc-length fractions of the nodes along each layout edge (default: even).
    """
    text = blockmeshdict_text(
        layout, intervals, thickness, patch_types, extrusion=extrusion, fractions=fractions
    )
    with atomic_path(path) as tmp:
        write_text(tmp, text)


def intervals_from_mesh(layout, mesh) -> list[int]:
    """The cell count along each layout edge, read off a mesh of that layout.

    Block ``b`` of the mesh (``mesh.block_nodes[b]``) is layout block ``b``; along each side,
    the node nearest to each intermediate layout vertex tells where one edge ends.

    Raises
    ------
    InputError
        When the mesh and the layout have different numbers of blocks.
    InternalError
        When an edge is counted twice differently: the mesh was not made of this layout,
        or the reading of the counts went wrong.
    """
    if len(mesh.block_nodes) != len(layout.blocks):
        raise InputError(
            f"the mesh has {len(mesh.block_nodes)} blocks and the layout {len(layout.blocks)}"
        )
    counts: list[int | None] = [None] * len(layout.edges)
    for b, grid in enumerate(mesh.block_nodes):
        side_nodes = (grid[0, :], grid[:, -1], grid[-1, ::-1], grid[::-1, 0])
        for k, nodes in enumerate(side_nodes):
            chain = layout.blocks[b].sides[k]
            verts = layout.side_vertices(b, k)
            pts = mesh.points[nodes]
            where = [0]
            for v in verts[1:-1]:
                d = np.linalg.norm(pts - np.asarray(layout.vertices[v].point), axis=1)
                where.append(int(np.argmin(d)))
            where.append(len(nodes) - 1)
            for ref, lo, hi in zip(chain, where[:-1], where[1:], strict=True):
                n = hi - lo
                if n < 1 or (counts[ref.edge] is not None and counts[ref.edge] != n):
                    # A mesh made of this layout counts each edge once: this is a bug.
                    raise InternalError(
                        f"block {b} side {k}: edge {ref.edge} has {n} intervals in the mesh "
                        f"here and {counts[ref.edge]} elsewhere"
                    )
                counts[ref.edge] = n
    missing = [e for e, n in enumerate(counts) if n is None]
    if missing:
        raise InputError(f"layout edges {missing} are on no block side")
    return [int(n) for n in counts if n is not None]


def fractions_from_mesh(layout, mesh, intervals) -> list[np.ndarray]:
    """The arc-length fractions of the nodes along each layout edge, read off a mesh of it.

    A node on a single curve of the domain is placed by its curve parameter (the arc length
    along the curve, as blockMesh spreads an ``arc``); other edges by the chords between
    their nodes. Fractions within :data:`GRADING_RELATIVE` of even are made even.

    Parameters
    ----------
    layout : BlockLayout
    mesh : QuadMesh
        Made of ``layout`` (its block ``b`` is layout block ``b``).
    intervals : sequence of int
        Cells along each layout edge (:func:`intervals_from_mesh`).

    Returns
    -------
    fractions : list of (count + 1,) float
    """
    counts = _check_intervals(layout, intervals)
    sides = _sides(layout, counts)
    out: list[np.ndarray | None] = [None] * len(layout.edges)
    for b, grid in enumerate(mesh.block_nodes):
        for k, nodes in enumerate((grid[0, :], grid[:, -1], grid[-1, ::-1], grid[::-1, 0])):
            for x in sides[b][k]:
                if out[x.edge] is None:
                    ids = nodes[x.offset : x.offset + x.count + 1]
                    out[x.edge] = _node_fractions(
                        layout, mesh, x.edge, ids if x.forward else ids[::-1]
                    )
    return [
        f if f is not None else np.linspace(0.0, 1.0, n + 1)
        for f, n in zip(out, counts, strict=True)
    ]


def _node_fractions(layout, mesh, e: int, ids: np.ndarray) -> np.ndarray:
    """Fractions along edge ``e`` of the mesh nodes ``ids`` (from its start)."""
    edge = layout.edges[e]
    fractions = _curve_fractions(layout, mesh, edge, ids[1:-1]) if edge.on_boundary else None
    if fractions is None:
        # Where the nodes are along the edge's polyline (or, off it after smoothing, nearest).
        line = shapely.LineString(edge.points)
        fractions = shapely.line_locate_point(line, shapely.points(mesh.points[ids]))
        fractions = np.maximum.accumulate(fractions / line.length)
        fractions[0], fractions[-1] = 0.0, 1.0
    else:
        fractions = np.concatenate([[0.0], fractions, [1.0]])
    if np.any(np.diff(fractions) <= 0):
        # Nodes smoothed off the edge's polyline can project onto it in a tie or backwards
        # (glyph_B by ma: "edge 33 needs 9 increasing fractions"): their chords then.
        steps = np.linalg.norm(np.diff(mesh.points[ids], axis=0), axis=1)
        fractions = np.concatenate([[0.0], np.cumsum(steps)]) / steps.sum()
        fractions[-1] = 1.0
    even = np.linspace(0.0, 1.0, len(ids))
    if np.max(np.abs(fractions - even)) <= GRADING_RELATIVE:
        return even
    return fractions


def _curve_fractions(layout, mesh, edge, inner: np.ndarray) -> np.ndarray | None:
    """Arc-length fractions along a boundary edge of its mesh nodes ``inner`` from their
    curve parameters, or None when a node is on none of the edge's pieces."""
    if mesh.node_param is None or not len(inner):
        return None if mesh.node_param is None else np.zeros(0)
    curves = [layout.domain.loops[p.loop].curves[p.curve] for p in edge.boundary]
    base = [float(c.length_at(p.t0)) for c, p in zip(curves, edge.boundary, strict=True)]
    lengths = [
        abs(float(c.length_at(p.t1)) - b)
        for c, p, b in zip(curves, edge.boundary, base, strict=True)
    ]
    out = np.full(len(inner), np.nan)
    offset = 0.0
    for curve, piece, b, length in zip(curves, edge.boundary, base, lengths, strict=True):
        lo, hi = min(piece.t0, piece.t1), max(piece.t0, piece.t1)
        t = mesh.node_param[inner]
        on = np.all(mesh.node_curve[inner] == (piece.loop, piece.curve), axis=1)
        on &= (t >= lo) & (t <= hi) & np.isnan(out)
        out[on] = offset + np.abs(np.asarray(curve.length_at(t[on])) - b)
        offset += length
    return None if np.isnan(out).any() else out / offset
