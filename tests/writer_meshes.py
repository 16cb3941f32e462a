"""Small block layouts and their meshes, made by hand, for the quality, writer and OpenFOAM tests.

The mesh generator (``quadblock.mesh``) is not used here on purpose: the writers are tested on
meshes whose every node is known. :func:`mesh_from_layout` fills each block by transfinite
interpolation from nodes spread uniformly (by arc length) on the layout edges, which is also how
OpenFOAM's blockMesh spreads them, so that both meshes of a layout have the same nodes on the
block sides.

Each ``*_case()`` returns a :class:`Case`: the layout, the interval count of each layout edge,
and the mesh.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pytest

from quadblock.layout.model import Block, BlockLayout, BoundaryPiece, LayoutEdge, LayoutVertex
from quadblock.layout.model import SideRef as S
from quadblock.meshing.model import QuadMesh
from quadblock.readers.json_format import domains_from_dict


@dataclass(frozen=True, eq=False)
class Case:
    name: str
    layout: BlockLayout
    intervals: tuple[int, ...]
    mesh: QuadMesh


def _line(a, b, name):
    return {"type": "line", "points": [list(a), list(b)], "name": name}


def _arc(center, radius, start_deg, sweep_deg, name):
    return {
        "type": "arc",
        "center": list(center),
        "radius": radius,
        "start_deg": start_deg,
        "sweep_deg": sweep_deg,
        "name": name,
    }


def _layout(domain_data, vertices, edges, blocks) -> BlockLayout:
    """A layout from compact specs.

    ``vertices``: ``(x, y)`` points. ``edges``: ``(start, end)`` for a straight partition line,
    ``(start, end, points)`` for a curved one, ``(start, end, (loop, curve, t0, t1))`` for a
    piece of a domain curve (its patch is the curve's name). ``blocks``: four sides, each a
    list of signed edge numbers (``~e`` for edge ``e`` traversed backwards).
    """
    (domain,) = domains_from_dict(domain_data)
    verts = tuple(LayoutVertex(tuple(map(float, p)), "interior") for p in vertices)
    out = []
    for spec in edges:
        a, b = spec[:2]
        extra = spec[2] if len(spec) > 2 else None
        if extra is None:
            out.append(LayoutEdge(a, b, [verts[a].point, verts[b].point]))
        elif isinstance(extra, tuple) and len(extra) == 4:
            loop, curve, t0, t1 = extra
            c = domain.loops[loop].curves[curve]
            pts = c.point(np.linspace(t0, t1, 17))
            pts[0], pts[-1] = verts[a].point, verts[b].point
            out.append(
                LayoutEdge(
                    a,
                    b,
                    pts,
                    (BoundaryPiece(loop, curve, t0, t1),),
                    patch=domain.loops[loop].names[curve],
                )
            )
        else:
            out.append(LayoutEdge(a, b, extra))
    blks = tuple(
        Block(tuple(tuple(S(~e, False) if e < 0 else S(e) for e in side) for side in sides))
        for sides in blocks
    )
    return BlockLayout(domain, verts, tuple(out), blks)


def _polyline_nodes(points: np.ndarray, n: int) -> np.ndarray:
    """``n + 1`` nodes spread uniformly by arc length along a polyline: ``(n + 1, 2)``."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(target, s, points[:, k]) for k in range(2)])


def edge_nodes(layout: BlockLayout, e: int, n: int) -> np.ndarray:
    """Nodes of layout edge ``e`` cut into ``n`` equal lengths, start to end: ``(n + 1, 2)``."""
    edge = layout.edges[e]
    if len(edge.boundary) == 1:
        piece = edge.boundary[0]
        curve = layout.domain.loops[piece.loop].curves[piece.curve]
        s0, s1 = curve.length_at(piece.t0), curve.length_at(piece.t1)
        pts = np.asarray(curve.point(curve.param_at_length(np.linspace(s0, s1, n + 1))))
    else:
        pts = _polyline_nodes(edge.points, n)
    pts = pts.copy()
    pts[0] = layout.vertices[edge.start].point
    pts[-1] = layout.vertices[edge.end].point
    return pts


def mesh_from_layout(layout: BlockLayout, intervals) -> QuadMesh:
    """A conforming mesh of ``layout``: transfinite interpolation in each block.

    Nodes on the layout edges are shared by construction (no geometric merging).
    """
    points = [np.asarray(v.point, dtype=float) for v in layout.vertices]
    edge_ids = []
    for e, edge in enumerate(layout.edges):
        pts = edge_nodes(layout, e, intervals[e])
        ids = [edge.start]
        for p in pts[1:-1]:
            ids.append(len(points))
            points.append(p)
        ids.append(edge.end)
        edge_ids.append(np.array(ids))
    patch_names: list[str] = []
    quads, block_ids, block_nodes, bedges, bpatches = [], [], [], [], []
    for b, block in enumerate(layout.blocks):
        sides = []
        for k in range(4):
            ids = []
            for ref in block.sides[k]:
                chain = edge_ids[ref.edge] if ref.forward else edge_ids[ref.edge][::-1]
                ids.extend(chain if not ids else chain[1:])
                edge = layout.edges[ref.edge]
                if edge.on_boundary:
                    name = edge.patch or "boundary"
                    if name not in patch_names:
                        patch_names.append(name)
                    bedges.extend(itertools.pairwise(chain))
                    bpatches.extend([patch_names.index(name)] * (len(chain) - 1))
            sides.append(np.array(ids))
        ni, nj = len(sides[0]) - 1, len(sides[1]) - 1
        if len(sides[2]) - 1 != ni or len(sides[3]) - 1 != nj:
            raise ValueError(f"block {b}: opposite sides have different interval counts")
        grid = np.full((nj + 1, ni + 1), -1, dtype=np.int64)
        grid[0, :] = sides[0]
        grid[:, ni] = sides[1]
        grid[nj, :] = sides[2][::-1]
        grid[:, 0] = sides[3][::-1]
        pts = np.array(points)
        bottom, top = pts[grid[0]], pts[grid[nj]]
        left, right = pts[grid[:, 0]], pts[grid[:, ni]]
        s = np.linspace(0, 1, ni + 1)[None, :, None]
        t = np.linspace(0, 1, nj + 1)[:, None, None]
        tfi = (
            (1 - t) * bottom[None]
            + t * top[None]
            + (1 - s) * left[:, None]
            + s * right[:, None]
            - (1 - s) * (1 - t) * bottom[0]
            - s * (1 - t) * bottom[-1]
            - (1 - s) * t * top[0]
            - s * t * top[-1]
        )
        for j in range(1, nj):
            for i in range(1, ni):
                grid[j, i] = len(points)
                points.append(tfi[j, i])
        q = np.stack([grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1]], axis=-1).reshape(
            -1, 4
        )
        quads.append(q)
        block_ids.append(np.full(len(q), b))
        block_nodes.append(grid)
    return QuadMesh(
        points=np.array(points),
        quads=np.concatenate(quads),
        block_ids=np.concatenate(block_ids),
        block_nodes=tuple(block_nodes),
        boundary_edges=np.array(bedges, dtype=np.int64).reshape(-1, 2),
        boundary_patches=np.array(bpatches, dtype=np.int64),
        patch_names=tuple(patch_names),
    )


def _case(name, layout, intervals) -> Case:
    return Case(name, layout, tuple(intervals), mesh_from_layout(layout, intervals))


def rectangle_2x1_case(nx: int = 4, ny: int = 3) -> Case:
    """A 2 x 1 rectangle in two square blocks sharing the side ``x = 1``."""
    domain = {
        "outer": {
            "curves": [
                _line((0, 0), (2, 0), "bottom"),
                _line((2, 0), (2, 1), "outlet"),
                _line((2, 1), (0, 1), "top"),
                _line((0, 1), (0, 0), "inlet"),
            ]
        }
    }
    vertices = [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]
    edges = [
        (0, 1, (0, 0, 0.0, 0.5)),
        (1, 2, (0, 0, 0.5, 1.0)),
        (2, 3, (0, 1, 0.0, 1.0)),
        (3, 4, (0, 2, 0.0, 0.5)),
        (4, 5, (0, 2, 0.5, 1.0)),
        (5, 0, (0, 3, 0.0, 1.0)),
        (1, 4),
    ]
    blocks = [([0], [6], [4], [5]), ([1], [2], [3], [~6])]
    return _case("rectangle_2x1", _layout(domain, vertices, edges, blocks), [nx, nx, ny] * 2 + [ny])


def square_2x2_case(n: int = 3) -> Case:
    """The unit square in 2 x 2 blocks; one interior vertex of valence 4."""
    domain = {
        "outer": {
            "curves": [
                _line((0, 0), (1, 0), "south"),
                _line((1, 0), (1, 1), "east"),
                _line((1, 1), (0, 1), "north"),
                _line((0, 1), (0, 0), "west"),
            ]
        }
    }
    # 0 1 2 on y = 0, 3 4 5 on y = 0.5, 6 7 8 on y = 1.
    vertices = [(0.5 * (k % 3), 0.5 * (k // 3)) for k in range(9)]
    h = (0, 0, 0.0, 0.5), (0, 0, 0.5, 1.0)
    edges = [
        (0, 1, h[0]),  # 0
        (1, 2, h[1]),  # 1
        (2, 5, (0, 1, 0.0, 0.5)),  # 2
        (5, 8, (0, 1, 0.5, 1.0)),  # 3
        (8, 7, (0, 2, 0.0, 0.5)),  # 4
        (7, 6, (0, 2, 0.5, 1.0)),  # 5
        (6, 3, (0, 3, 0.0, 0.5)),  # 6
        (3, 0, (0, 3, 0.5, 1.0)),  # 7
        (1, 4),  # 8
        (4, 7),  # 9
        (3, 4),  # 10
        (4, 5),  # 11
    ]
    blocks = [
        ([0], [8], [~10], [7]),
        ([1], [2], [~11], [~8]),
        ([11], [3], [4], [~9]),
        ([10], [9], [5], [6]),
    ]
    return _case("square_2x2", _layout(domain, vertices, edges, blocks), [n] * 12)


def _quarter_annulus_domain(r0=1.0, r1=2.0) -> dict:
    return {
        "outer": {
            "curves": [
                _line((r0, 0), (r1, 0), "bottom"),
                _arc((0, 0), r1, 0.0, 90.0, "outer"),
                _line((0, r1), (0, r0), "left"),
                _arc((0, 0), r0, 90.0, -90.0, "inner"),
            ]
        }
    }


def _polar(r, deg):
    a = math.radians(deg)
    return (r * math.cos(a), r * math.sin(a))


def quarter_annulus_case(nr: int = 3, nt: int = 4) -> Case:
    """A quarter annulus ``1 < r < 2``, ``0 < theta < 90°`` in two blocks split at 45°."""
    vertices = [_polar(1, 0), _polar(2, 0), _polar(2, 45), _polar(2, 90), _polar(1, 90)]
    vertices.append(_polar(1, 45))
    edges = [
        (0, 1, (0, 0, 0.0, 1.0)),
        (1, 2, (0, 1, 0.0, 0.5)),
        (2, 3, (0, 1, 0.5, 1.0)),
        (3, 4, (0, 2, 0.0, 1.0)),
        (4, 5, (0, 3, 0.0, 0.5)),
        (5, 0, (0, 3, 0.5, 1.0)),
        (5, 2),
    ]
    blocks = [([0], [1], [~6], [5]), ([6], [2], [3], [4])]
    layout = _layout(_quarter_annulus_domain(), vertices, edges, blocks)
    return _case("quarter_annulus", layout, [nr, nt, nt, nr, nt, nt, nr])


def t_junction_case(n: int = 2) -> Case:
    """A 2 x 2 square: one wide block below, two above; ``(1, 1)`` is a T-junction.

    The top side of the lower block is two layout edges: blockMesh needs that block split.
    """
    domain = {
        "outer": {
            "curves": [
                _line((0, 0), (2, 0), "bottom"),
                _line((2, 0), (2, 2), "right"),
                _line((2, 2), (0, 2), "top"),
                _line((0, 2), (0, 0), "left"),
            ]
        }
    }
    vertices = [(0, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1), (1, 1)]
    edges = [
        (0, 1, (0, 0, 0.0, 1.0)),  # 0
        (1, 2, (0, 1, 0.0, 0.5)),  # 1
        (2, 3, (0, 1, 0.5, 1.0)),  # 2
        (3, 4, (0, 2, 0.0, 0.5)),  # 3
        (4, 5, (0, 2, 0.5, 1.0)),  # 4
        (5, 6, (0, 3, 0.0, 0.5)),  # 5
        (6, 0, (0, 3, 0.5, 1.0)),  # 6
        (2, 7),  # 7
        (7, 6),  # 8
        (7, 4),  # 9
    ]
    blocks = [([0], [1], [7, 8], [6]), ([~8], [9], [4], [5]), ([~7], [2], [3], [~9])]
    layout = _layout(domain, vertices, edges, blocks)
    return _case("t_junction", layout, [2 * n, n, n, n, n, n, n, n, n, n])


def curved_t_junction_case(n: int = 2) -> Case:
    """The quarter annulus as one inner ring block and two outer blocks split at 45°.

    The ring block's outer side is two curved partition edges (``r = 1.5``); splitting it for
    blockMesh cuts the inner arc too.
    """
    rm = 1.5
    vertices = [_polar(1, 0), _polar(rm, 0), _polar(2, 0), _polar(2, 45), _polar(2, 90)]
    vertices += [_polar(rm, 90), _polar(1, 90), _polar(rm, 45)]
    arc_a = [_polar(rm, d) for d in np.linspace(0, 45, 9)]
    arc_b = [_polar(rm, d) for d in np.linspace(45, 90, 9)]
    edges = [
        (0, 1, (0, 0, 0.0, 0.5)),  # 0
        (1, 2, (0, 0, 0.5, 1.0)),  # 1
        (2, 3, (0, 1, 0.0, 0.5)),  # 2
        (3, 4, (0, 1, 0.5, 1.0)),  # 3
        (4, 5, (0, 2, 0.0, 0.5)),  # 4
        (5, 6, (0, 2, 0.5, 1.0)),  # 5
        (6, 0, (0, 3, 0.0, 1.0)),  # 6 the whole inner arc
        (1, 7, arc_a),  # 7
        (7, 5, arc_b),  # 8
        (7, 3),  # 9
    ]
    blocks = [([0], [7, 8], [5], [6]), ([1], [2], [~9], [~7]), ([9], [3], [4], [~8])]
    layout = _layout(_quarter_annulus_domain(), vertices, edges, blocks)
    return _case("curved_t_junction", layout, [n, n, 2 * n, 2 * n, n, n, 4 * n, 2 * n, 2 * n, n])


def annulus_case(nr: int = 2, nt: int = 3) -> Case:
    """The full annulus ``1 < r < 2`` in four blocks; the blocks close around the hole."""
    domain = {
        "outer": {"curves": [_arc((0, 0), 2.0, 0.0, 360.0, "outer")]},
        "holes": [{"curves": [_arc((0, 0), 1.0, 0.0, -360.0, "hole")]}],
    }
    vertices = [_polar(1, 90 * k) for k in range(4)] + [_polar(2, 90 * k) for k in range(4)]
    edges = [(k, 4 + k) for k in range(4)]  # 0-3 radial lines
    edges += [(4 + k, 4 + (k + 1) % 4, (0, 0, k / 4, (k + 1) / 4)) for k in range(4)]  # 4-7
    # The hole runs clockwise from angle 0: its quarter k runs from -90 k to -90 (k + 1).
    edges += [((-k) % 4, (-k - 1) % 4, (1, 0, k / 4, (k + 1) / 4)) for k in range(4)]  # 8-11
    blocks = []
    for k in range(4):
        hole_edge = 8 + (-k - 1) % 4  # runs from vertex k + 1 to vertex k
        blocks.append(([k], [4 + k], [~((k + 1) % 4)], [hole_edge]))
    layout = _layout(domain, vertices, edges, blocks)
    return _case("annulus", layout, [nr] * 4 + [nt] * 8)


ALL_CASES = (
    rectangle_2x1_case,
    square_2x2_case,
    quarter_annulus_case,
    t_junction_case,
    curved_t_junction_case,
    annulus_case,
)


#: The cases every writer is read back on: straight sides, arcs, and a T-junction on an arc.
WRITER_CASES = {
    "rectangle_2x1": rectangle_2x1_case,
    "quarter_annulus": quarter_annulus_case,
    "curved_t_junction": curved_t_junction_case,
}


@pytest.fixture(params=sorted(WRITER_CASES), name="case")
def writer_case(request) -> Case:
    """The fixture ``case``: each of :data:`WRITER_CASES` (import it into a test module)."""
    return WRITER_CASES[request.param]()
