"""Checks that a quad mesh is what the paper's method promises (Sun et al. 2021, §7).

:func:`validate_mesh` raises :class:`~quadblock.errors.InternalError` with a one-line message
naming the failing check and the place (element or node id and its coordinates) unless:

* **all-quad**: every element has four distinct, valid node ids, and every node is used;
* **orientation**: every quad is counter-clockwise with a positive signed area at each of its
  four corners (a clockwise quad is an error even though its scaled Jacobian, computed with
  absolute values, may look perfect);
* **conforming**: every edge is in one quad (the boundary) or two quads traversing it in
  opposite directions; the boundary edges are the mesh's ``boundary_edges``, every node on
  them is on a domain curve, and they form exactly the domain's loops (one closed cycle per
  loop, the outer one counter-clockwise, holes clockwise);
* **geometry**: every boundary node is on its curve (``node_curve`` / ``node_param``) within
  the domain's merge tolerance;
* **boundary**: every boundary edge's midpoint is on the curve piece between its nodes within
  :meth:`Tolerance.boundary <quadblock.tolerance.Tolerance.boundary>`: the sagitta of an arc
  ``2 h`` long on the curve's tightest radius, so that an arc under one chord fails (the area
  check below counts the segments between chords and curves, so it cannot see that);
* **eq. (3)**: each domain corner is a node with exactly the ``n`` quads its angle asks
  (``Corner.n``: eq. 3, raised to 1 under 45°);
* **eq. (1)**: ``sum over interior nodes of (valence - 4)`` is the domain's ``N_R`` (valence 5
  counts +1, valence 3 counts -1: the paper's sign, the opposite of Gmsh's cross fields);
* **singularities** (when given): the interior irregular nodes are exactly at the given
  positions, each with valence ``4 + index``;
* **area**: the mesh's area plus the thin segments between each boundary edge and its curve
  equals the domain's area within ``1e-3`` relative.

The quad-mesh Euler relation ties the last checks together: with every corner right, the
interior valences must add up to eq. (1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadblock.errors import MeshCheckError, format_point
from quadblock.geometry.domain import Domain, curve_groups
from quadblock.meshing.model import QuadMesh
from quadblock.quality import corner_jacobians, signed_area

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)
#: Chords of a boundary edge's curve piece measured against its midpoint: their own sagitta is
#: 1 / 32^2 of the piece's, far under the tolerance.
_PIECE_SAMPLES = 32
#: Relative tolerance on the mesh's area against the domain's.
AREA_RELATIVE = 1e-3


def _fail(check: str, detail: str) -> MeshCheckError:
    return MeshCheckError(f"mesh check '{check}' failed: {detail}")


def mesh_area(mesh: QuadMesh) -> float:
    """Sum of the signed areas of the quads of ``mesh``."""
    return float(signed_area(mesh.points, mesh.quads).sum())


def _where_quad(mesh: QuadMesh, q: int) -> str:
    return f"quad {q} at {format_point(mesh.points[mesh.quads[q]].mean(axis=0))}"


def _where_node(mesh: QuadMesh, v: int) -> str:
    return f"node {v} at {format_point(mesh.points[v])}"


def _check_all_quad(mesh: QuadMesh) -> None:
    quads, n = mesh.quads, mesh.n_points
    if quads.ndim != 2 or quads.shape[1] != 4:
        raise _fail("all-quad", f"elements have shape {quads.shape}, not (m, 4)")
    if not np.all(np.isfinite(mesh.points)):
        v = int(np.flatnonzero(~np.isfinite(mesh.points).all(axis=1))[0])
        raise _fail("all-quad", f"node {v} has non-finite coordinates")
    if quads.size and (quads.min() < 0 or quads.max() >= n):
        q = int(np.flatnonzero((quads < 0).any(axis=1) | (quads >= n).any(axis=1))[0])
        raise _fail("all-quad", f"quad {q} refers to a node outside 0..{n - 1}")
    s = np.sort(quads, axis=1)
    repeated = (s[:, 1:] == s[:, :-1]).any(axis=1)
    if repeated.any():
        q = int(np.flatnonzero(repeated)[0])
        raise _fail("all-quad", f"{_where_quad(mesh, q)} repeats a node: {quads[q].tolist()}")
    used = np.bincount(quads.ravel(), minlength=n)
    if np.any(used == 0):
        v = int(np.flatnonzero(used == 0)[0])
        raise _fail("all-quad", f"{_where_node(mesh, v)} belongs to no quad")


def _check_orientation(mesh: QuadMesh) -> None:
    cross = corner_jacobians(mesh.points, mesh.quads)
    bad = (cross <= 0.0).any(axis=1)
    if not bad.any():
        return
    q = int(np.flatnonzero(bad)[0])
    area = float(signed_area(mesh.points, mesh.quads[q : q + 1])[0])
    if area <= 0:
        why = f"is clockwise or degenerate (signed area {area:.3g})"
    else:
        k = int(np.argmin(cross[q]))
        why = f"is inverted at its corner {k}, node {mesh.quads[q, k]} (corner area <= 0)"
    raise _fail("orientation", f"{_where_quad(mesh, q)} {why}")


def _edge_keys(mesh: QuadMesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = mesh.quads.ravel()
    b = np.roll(mesh.quads, -1, axis=1).ravel()
    return a, b, np.minimum(a, b) * mesh.n_points + np.maximum(a, b)


def _quads_with_edge(mesh: QuadMesh, u: int, v: int) -> np.ndarray:
    has = (mesh.quads == u).any(axis=1) & (mesh.quads == v).any(axis=1)
    return np.flatnonzero(has)


def _check_conforming(mesh: QuadMesh) -> np.ndarray:
    """Edge counts and directions; returns the directed boundary edges ``(k, 2)``."""
    n = mesh.n_points
    a, b, undirected = _edge_keys(mesh)
    key = np.sort(undirected * 2 + (a > b))
    und = key >> 1
    new = np.concatenate([[True], und[1:] != und[:-1]])
    starts = np.flatnonzero(new)
    size = np.diff(np.append(starts, key.size))
    if np.any(size > 2):
        k = int(starts[np.flatnonzero(size > 2)[0]])
        u, v = divmod(int(und[k]), n)
        qs = _quads_with_edge(mesh, u, v)
        raise _fail(
            "conforming",
            f"the edge between nodes {u} and {v} at {format_point(mesh.points[[u, v]].mean(0))}"
            f" is in {len(qs)} quads ({', '.join(map(str, qs[:4]))})",
        )
    pairs = starts[size == 2]
    same = (key[pairs] & 1) == (key[pairs + 1] & 1)
    if same.any():
        u, v = divmod(int(und[pairs[np.flatnonzero(same)[0]]]), n)
        qs = _quads_with_edge(mesh, u, v)
        raise _fail(
            "conforming",
            f"quads {', '.join(map(str, qs))} overlap: both run through the edge between "
            f"nodes {u} and {v} at {format_point(mesh.points[[u, v]].mean(0))} the same way",
        )
    single = key[starts[size == 1]]
    lo, hi = np.divmod(single >> 1, n)
    flipped = (single & 1).astype(bool)
    boundary = np.stack([np.where(flipped, hi, lo), np.where(flipped, lo, hi)], axis=1)
    on_curve = (
        mesh.node_curve[:, 0] >= 0 if mesh.node_curve is not None else np.zeros(n, dtype=bool)
    )
    off = ~(on_curve[boundary[:, 0]] & on_curve[boundary[:, 1]])
    if off.any():
        u, v = (int(x) for x in boundary[np.flatnonzero(off)[0]])
        (q,) = _quads_with_edge(mesh, u, v)[:1]
        raise _fail(
            "conforming",
            f"the edge between nodes {u} and {v} of {_where_quad(mesh, int(q))} has a quad on "
            "one side only but is not on the domain boundary (duplicate nodes on a shared side?)",
        )
    given = mesh.boundary_edges
    found_keys = np.sort(boundary[:, 0] * n + boundary[:, 1])
    given_keys = np.sort(given[:, 0] * n + given[:, 1]) if len(given) else np.zeros(0, np.int64)
    if found_keys.size != given_keys.size or np.any(found_keys != given_keys):
        missing = np.setdiff1d(found_keys, given_keys)
        extra = np.setdiff1d(given_keys, found_keys)
        if missing.size:
            u, v = divmod(int(missing[0]), n)
            detail = f"the boundary edge from node {u} to {v} is not in boundary_edges"
        else:
            u, v = divmod(int(extra[0]), n)
            detail = f"boundary_edges holds ({u}, {v}), which is not a boundary edge of the quads"
        raise _fail("conforming", f"{detail} (near {format_point(mesh.points[[u, v]].mean(0))})")
    return boundary


def _check_loops(mesh: QuadMesh, domain: Domain, boundary: np.ndarray) -> np.ndarray:
    """One closed cycle of boundary edges per domain loop; returns the boundary node ids."""
    from scipy import sparse
    from scipy.sparse.csgraph import connected_components

    n = mesh.n_points
    out_degree = np.bincount(boundary[:, 0], minlength=n)
    in_degree = np.bincount(boundary[:, 1], minlength=n)
    nodes = np.flatnonzero((out_degree > 0) | (in_degree > 0))
    wrong = nodes[(out_degree[nodes] != 1) | (in_degree[nodes] != 1)]
    if wrong.size:
        v = int(wrong[0])
        raise _fail(
            "conforming",
            f"boundary {_where_node(mesh, v)} starts {out_degree[v]} and ends {in_degree[v]} "
            "boundary edges (the boundary touches itself)",
        )
    graph = sparse.coo_matrix(
        (np.ones(len(boundary)), (boundary[:, 0], boundary[:, 1])), shape=(n, n)
    )
    _, labels = connected_components(graph, directed=True, connection="weak")
    cycle = labels[nodes]
    cycles, first = np.unique(cycle, return_index=True)
    loops = len(domain.loops)
    if cycles.size != loops:
        raise _fail(
            "conforming",
            f"the boundary edges form {cycles.size} closed cycles, the domain has {loops} loops",
        )
    loop_of = mesh.curve_places()[0][nodes, 0]
    ranks = np.searchsorted(cycles, cycle)
    for c in range(cycles.size):
        members = loop_of[ranks == c]
        if np.any(members != members[0]):
            v = int(nodes[ranks == c][np.flatnonzero(members != members[0])[0]])
            raise _fail(
                "conforming", f"boundary cycle through {_where_node(mesh, v)} mixes domain loops"
            )
    seen = loop_of[first]
    if np.unique(seen).size != loops:
        raise _fail("conforming", "two boundary cycles lie on the same domain loop")
    p = mesh.points
    pa, pb = p[boundary[:, 0]], p[boundary[:, 1]]
    twice = pa[:, 0] * pb[:, 1] - pb[:, 0] * pa[:, 1]
    area = np.bincount(np.searchsorted(cycles, labels[boundary[:, 0]]), twice, cycles.size)
    for c in range(cycles.size):
        loop = int(seen[c])
        if (area[c] > 0) != (loop == 0):
            v = int(nodes[first[c]])
            which = "outer loop" if loop == 0 else f"hole {loop}"
            raise _fail(
                "conforming",
                f"the boundary cycle of the {which} through {_where_node(mesh, v)} runs the "
                "wrong way (the domain is not on its left)",
            )
    return nodes


def _check_geometry(mesh: QuadMesh, domain: Domain, nodes: np.ndarray) -> None:
    curve, param = mesh.curve_places()
    claimed = np.flatnonzero(curve[:, 0] >= 0)
    stray = np.setdiff1d(claimed, nodes)
    if stray.size:
        v = int(stray[0])
        raise _fail("geometry", f"{_where_node(mesh, v)} names a curve but is not on the boundary")
    tol = domain.tolerance.merge
    loops = domain.loops
    keys = curve[nodes]
    counts = np.array([len(loop.curves) for loop in loops])
    valid = (keys[:, 0] >= 0) & (keys[:, 0] < len(loops)) & (keys[:, 1] >= 0)
    valid &= keys[:, 1] < counts[np.clip(keys[:, 0], 0, len(loops) - 1)]
    with np.errstate(invalid="ignore"):
        valid &= (param[nodes] >= 0.0) & (param[nodes] <= 1.0)
    if not valid.all():
        v = int(nodes[np.flatnonzero(~valid)[0]])
        raise _fail(
            "geometry",
            f"boundary {_where_node(mesh, v)} has no valid curve and parameter: "
            f"{curve[v].tolist()}, t = {param[v]}",
        )
    for loop, c, at in curve_groups(keys[:, 0], keys[:, 1]):
        sel = nodes[at]
        target = loops[loop].curves[c].point(param[sel])
        dist = np.linalg.norm(mesh.points[sel] - target, axis=1)
        if dist.max() > tol:
            v = int(sel[np.argmax(dist)])
            raise _fail(
                "geometry",
                f"boundary {_where_node(mesh, v)} is {dist.max():.3g} off its curve "
                f"(loop {loop}, curve {c}, t = {param[v]:.6g}); tolerance {tol:.3g}",
            )


def _check_corners(mesh: QuadMesh, domain: Domain, nodes: np.ndarray, valence) -> None:
    from scipy.spatial import cKDTree

    corners = domain.corners
    if not corners:
        return
    tol = domain.tolerance.merge
    # One k-d tree query for all corners: a distance pass over every boundary node per corner
    # is quadratic in the number of segments.
    d, near = cKDTree(mesh.points[nodes]).query(np.array([c.point for c in corners], float))
    for corner, dk, k in zip(corners, d, near, strict=True):
        count = int(valence[nodes[k]]) if dk <= tol else -1
        if count == corner.n:
            continue
        where = f"corner at {format_point(corner.point)} ({corner.angle_deg:.1f}°)"
        if dk > tol:
            raise _fail("eq. (3)", f"the {where} is not a mesh node")
        raised = " (0 under 45°, raised to 1)" if corner.sharp else ""
        raise _fail(
            "eq. (3)",
            f"the {where}, node {nodes[k]}, has {count} elements; eq. (3) asks {corner.n}{raised}",
        )


def _check_net_singularity(mesh: QuadMesh, domain: Domain, interior, valence) -> None:
    excess = valence[interior] - 4
    total = int(excess.sum())
    if total != domain.n_r:
        odd = interior[excess != 0][:4]
        listed = ", ".join(f"{format_point(mesh.points[v])} {int(valence[v]) - 4:+d}" for v in odd)
        raise _fail(
            "eq. (1)",
            f"interior valences sum to {total:+d} (sum of valence - 4) but eq. (1) gives "
            f"N_R = {domain.n_r:+d}; irregular nodes: {listed or 'none'}",
        )


def _singularity_table(singularities) -> np.ndarray:
    rows = []
    for s in singularities:
        if hasattr(s, "point") and hasattr(s, "index"):
            rows.append((float(s.point[0]), float(s.point[1]), float(s.index)))
        else:
            x, y, index = s
            rows.append((float(x), float(y), float(index)))
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def _check_singularities(mesh, domain, singularities, interior, valence) -> None:
    table = _singularity_table(singularities)
    tol = domain.tolerance.merge
    irregular = interior[valence[interior] != 4]
    matched = np.zeros(len(table), dtype=bool)
    for v in irregular:
        d = np.linalg.norm(table[:, :2] - mesh.points[v], axis=1) if len(table) else np.zeros(0)
        k = int(np.argmin(d)) if d.size else -1
        if k < 0 or d[k] > tol:
            raise _fail(
                "singularities",
                f"interior {_where_node(mesh, v)} has valence {valence[v]} but is not at a "
                "singularity of the layout",
            )
        if int(valence[v]) - 4 != int(table[k, 2]):
            raise _fail(
                "singularities",
                f"the singularity at {format_point(table[k, :2])} has index {int(table[k, 2]):+d}"
                f" but node {v} there has valence {valence[v]}",
            )
        matched[k] = True
    if not matched.all():
        k = int(np.flatnonzero(~matched)[0])
        raise _fail(
            "singularities",
            f"no irregular interior node at the singularity {format_point(table[k, :2])} "
            f"(index {int(table[k, 2]):+d})",
        )


def _piece_area(curve, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Half the integral of ``x dy - y dx`` along ``curve`` from ``t0`` to ``t1`` (arrays)."""
    half = 0.5 * (t1 - t0)
    ts = 0.5 * (t1 + t0)[:, None] + half[:, None] * _GL_NODES[None, :]
    p = curve.point(ts.ravel())
    d = curve.derivative(ts.ravel())
    f = (p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0]).reshape(ts.shape)
    return 0.5 * (f * _GL_WEIGHTS).sum(axis=1) * half


def _walk(curves, c: int, t0: float, c_end: int, t_end: float):
    """The ``(curve, t0, t1)`` pieces of a loop from ``(c, t0)`` forwards to ``(c_end, t_end)``."""
    t = t0
    for _ in range(len(curves) + 1):
        last = c == c_end and t_end >= t
        yield c, t, (t_end if last else 1.0)
        if last:
            return
        c, t = (c + 1) % len(curves), 0.0


@dataclass(frozen=True)
class _Pieces:
    """The curve pieces under the boundary edges, in edge order: ``edge``, ``loop``,
    ``curve``, ``t0``, ``t1`` are ``(p,)`` arrays; ``first`` marks each edge's first piece."""

    edge: np.ndarray
    loop: np.ndarray
    curve: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    first: np.ndarray


def _edge_pieces(mesh: QuadMesh, domain: Domain) -> _Pieces:
    """The pieces of :func:`_walk` for every boundary edge: one for an edge within a curve,
    walked in Python only for the edges that pass curve joins."""
    edges = mesh.boundary_edges
    node_curve, node_param = mesh.curve_places()
    loop_a, curve_a = node_curve[edges[:, 0]].T
    curve_b = node_curve[edges[:, 1], 1]
    ta, tb = node_param[edges[:, 0]], node_param[edges[:, 1]]
    simple = (curve_a == curve_b) & (tb >= ta)
    rows = [np.column_stack([np.flatnonzero(simple), curve_a[simple], ta[simple], tb[simple]])]
    for k in np.flatnonzero(~simple):
        curves = domain.loops[int(loop_a[k])].curves
        walked = _walk(curves, int(curve_a[k]), float(ta[k]), int(curve_b[k]), float(tb[k]))
        rows.append(np.array([(k, c, t0, t1) for c, t0, t1 in walked], dtype=float))
    table = np.concatenate(rows)
    table = table[np.argsort(table[:, 0], kind="stable")]
    edge = table[:, 0].astype(np.int64)
    first = np.concatenate([[True], edge[1:] != edge[:-1]])
    return _Pieces(
        edge, loop_a[edge], table[:, 1].astype(np.int64), table[:, 2], table[:, 3], first
    )


def boundary_segment_area(mesh: QuadMesh, domain: Domain) -> float:
    """Area between the boundary edges of ``mesh`` and the true curves (paper §7, §8 area).

    Adding it to :func:`mesh_area` gives the domain's area exactly when the boundary nodes
    are on their curves and the boundary edges follow the loops forwards.
    """
    edges = mesh.boundary_edges
    if not len(edges):
        return 0.0
    pa, pb = mesh.points[edges[:, 0]], mesh.points[edges[:, 1]]
    chords = 0.5 * (pa[:, 0] * pb[:, 1] - pb[:, 0] * pa[:, 1])
    total = -float(chords.sum())
    pieces = _edge_pieces(mesh, domain)
    for loop, c, sel in curve_groups(pieces.loop, pieces.curve):
        curve = domain.loops[loop].curves[c]
        total += float(_piece_area(curve, pieces.t0[sel], pieces.t1[sel]).sum())
    return total


def _distance_to_polylines(q: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """Distance of each point ``q (k, 2)`` to its polyline ``lines (k, m, 2)``: ``(k,)``."""
    a, ab = lines[:, :-1], np.diff(lines, axis=1)
    rel = q[:, None, :] - a
    length2 = np.einsum("kij,kij->ki", ab, ab)
    t = np.clip(np.einsum("kij,kij->ki", rel, ab) / np.where(length2 > 0, length2, 1.0), 0, 1)
    return np.linalg.norm(rel - t[..., None] * ab, axis=2).min(axis=1)


def _join_turn(curves, c: int) -> float:
    """The tangent jump (radians) where curve ``c - 1`` of a loop ends and ``c`` starts."""
    a, b = curves[c - 1].end_tangent, curves[c].start_tangent
    return abs(math.atan2(a[0] * b[1] - a[1] * b[0], float(np.dot(a, b))))


def _midpoint_offsets(mesh: QuadMesh, domain: Domain):
    """How far each boundary edge's midpoint is from the curve piece between its nodes, the
    smallest radius of curvature of that piece's curves, and the tangent jumps at the smooth
    joins it passes: three ``(k,)`` float arrays."""
    edges = mesh.boundary_edges
    mid = 0.5 * (mesh.points[edges[:, 0]] + mesh.points[edges[:, 1]])
    pieces = _edge_pieces(mesh, domain)
    near, small, jump = (np.empty(len(pieces.edge)) for _ in range(3))
    s = np.linspace(0.0, 1.0, _PIECE_SAMPLES + 1)
    # The joins passed: an edge that ends at a join (a corner) does not pass it.
    passes = ~pieces.first & (pieces.t1 > pieces.t0)
    for loop, c, sel in curve_groups(pieces.loop, pieces.curve):
        curves = domain.loops[loop].curves
        t0, t1 = pieces.t0[sel, None], pieces.t1[sel, None]
        line = curves[c].point((t0 + (t1 - t0) * s).ravel()).reshape(len(sel), -1, 2)
        near[sel] = _distance_to_polylines(mid[pieces.edge[sel]], line)
        small[sel] = curves[c].min_radius
        jump[sel] = np.where(passes[sel], _join_turn(curves, c) if passes[sel].any() else 0, 0)
    dist, radius, turn = (
        np.full(len(edges), np.inf),
        np.full(len(edges), np.inf),
        np.zeros(len(edges)),
    )
    np.minimum.at(dist, pieces.edge, near)
    np.minimum.at(radius, pieces.edge, small)
    np.add.at(turn, pieces.edge, jump)
    return dist, radius, turn


def _check_boundary(mesh: QuadMesh, domain: Domain, size: float) -> None:
    edges = mesh.boundary_edges
    if not len(edges):
        return
    dist, radius, turn = _midpoint_offsets(mesh, domain)
    values, inverse = np.unique(np.stack([radius, turn], axis=1), axis=0, return_inverse=True)
    tol = np.array([domain.tolerance.boundary(size, r, a) for r, a in values])[inverse.ravel()]
    bad = np.flatnonzero(dist > tol)
    if bad.size:
        k = int(bad[np.argmax(dist[bad] / tol[bad])])
        u, v = (int(x) for x in edges[k])
        loop, c = (int(x) for x in mesh.curve_places()[0][u])
        raise _fail(
            "boundary",
            f"the boundary edge from node {u} to {v} at "
            f"{format_point(mesh.points[[u, v]].mean(axis=0))} is {dist[k]:.3g} from its curve "
            f"(loop {loop}, curve {c}, radius {radius[k]:.3g}); at h = {size:.3g} the tolerance "
            f"is {tol[k]:.3g}: the curve has too few intervals there",
        )


def _check_area(mesh: QuadMesh, domain: Domain, rel: float) -> None:
    area = mesh_area(mesh) + boundary_segment_area(mesh, domain)
    if not math.isclose(area, domain.area, rel_tol=rel):
        raise _fail(
            "area",
            f"the mesh covers {area:.6g} (with its boundary segments), the domain "
            f"{domain.area:.6g}: relative error {abs(area - domain.area) / domain.area:.2g}",
        )


def validate_mesh(
    mesh: QuadMesh,
    domain: Domain,
    singularities: Sequence | None = None,
    *,
    size: float | None = None,
    area_rel: float = AREA_RELATIVE,
) -> None:
    """Raise :class:`InternalError` unless ``mesh`` is a valid mesh of ``domain``.

    See the module docstring for the checks, in the order they run.

    Parameters
    ----------
    mesh : QuadMesh
        With ``node_curve`` and ``node_param`` set.
    domain : Domain
    singularities : sequence, optional
        The layout's singular vertices: ``(x, y, index)`` triples or objects with ``point`` and
        ``index`` (a :class:`~quadblock.layout.model.LayoutVertex`). The interior irregular
        nodes must be exactly there (within the domain's merge tolerance).
    area_rel : float
        Relative tolerance of the area check.

    Raises
    ------
    InternalError
        ``mesh check '<name>' failed: <what, where>``.
    """
    if mesh.node_curve is None or mesh.node_param is None:
        raise _fail("geometry", "the mesh has no node_curve / node_param")
    _check_all_quad(mesh)
    _check_orientation(mesh)
    boundary = _check_conforming(mesh)
    nodes = _check_loops(mesh, domain, boundary)
    _check_geometry(mesh, domain, nodes)
    h = math.sqrt(domain.area / max(mesh.n_quads, 1)) if size is None else float(size)
    _check_boundary(mesh, domain, h)
    valence = np.bincount(mesh.quads.ravel(), minlength=mesh.n_points)
    _check_corners(mesh, domain, nodes, valence)
    is_boundary = np.zeros(mesh.n_points, dtype=bool)
    is_boundary[nodes] = True
    interior = np.flatnonzero(~is_boundary)
    _check_net_singularity(mesh, domain, interior, valence)
    if singularities is not None:
        _check_singularities(mesh, domain, singularities, interior, valence)
    _check_area(mesh, domain, area_rel)
