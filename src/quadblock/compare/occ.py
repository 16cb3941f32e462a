"""A Gmsh peer mesh in this process: the domain's true curves through OpenCASCADE, checked
against ours, meshed, and read back as arrays."""

from __future__ import annotations

import math
import time

import numpy as np

from quadblock.compare.records import PEERS, PEERS_HINT, PeerMesh
from quadblock.errors import InternalError, OptionError
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    Curve,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import Domain
from quadblock.gmsh_session import gmsh_model, import_gmsh
from quadblock.quality import signed_area

#: Gmsh options of each peer (on top of :data:`_COMMON_OPTIONS` and the size).
GMSH_OPTIONS: dict[str, dict[str, float]] = {
    "gmsh-paving": {
        "Mesh.Algorithm": 8,
        "Mesh.RecombinationAlgorithm": 1,
        "Mesh.RecombineAll": 1,
    },
    "gmsh-quasi-structured": {"Mesh.Algorithm": 11},
}
_COMMON_OPTIONS: dict[str, float] = {
    "General.Terminal": 0,
    "Mesh.ElementOrder": 1,
    "Mesh.MeshSizeMin": 0.0,
    "Mesh.MeshSizeFromCurvature": 0,
    "Mesh.MeshSizeExtendFromBoundary": 1,
}
#: Largest parameter sweep (radians) of one circular or elliptical arc piece handed to Gmsh.
_ARC_PIECE = math.pi / 2
#: Parameters (fractions of each piece) at which Gmsh's curves are checked against ours.
_CHECK_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)


def import_peer_gmsh():
    """The gmsh module, or :class:`~quadblock.errors.MissingDependencyError` saying what to
    install for the Gmsh rows."""
    return import_gmsh("the Gmsh peers", PEERS_HINT)


def gmsh_mesh(domain: Domain, method: str, size: float) -> PeerMesh:
    """Mesh ``domain`` with Gmsh peer ``method`` (one of :data:`PEERS`) in this process.

    Parameters
    ----------
    domain : Domain
    method : str
    size : float
        ``Mesh.MeshSizeMax``.

    Returns
    -------
    PeerMesh

    Raises
    ------
    MissingDependencyError
        gmsh is not installed.
    InternalError
        A Gmsh curve does not follow the domain's.

    Notes
    -----
    The quasi-structured mesher keeps state between models of one Gmsh session; with a session
    of its own (gmsh not initialised by the caller) the results are reproducible.
    """
    if method not in PEERS:
        raise OptionError(f"unknown peer {method!r} (choose from: {', '.join(PEERS)})")
    gmsh = import_peer_gmsh()
    options = {**_COMMON_OPTIONS, **GMSH_OPTIONS[method], "Mesh.MeshSizeMax": float(size)}
    with gmsh_model(gmsh, options, prefix="quadblock-peer"):
        start = time.perf_counter()
        pieces = occ_geometry(gmsh, domain)
        check_geometry(gmsh, pieces, domain.tolerance.chain)
        gmsh.model.mesh.generate(2)
        points, quads, triangles = _mesh_arrays(gmsh)
        seconds = time.perf_counter() - start
    return PeerMesh(points, quads, triangles, seconds, float(size))


def occ_geometry(gmsh, domain: Domain) -> list[tuple[int, Curve, float, float]]:
    """Build the domain's plane surface from its curves; return ``(tag, curve, t0, t1)`` of
    every Gmsh curve: it follows ``curve`` from parameter ``t0`` to ``t1``."""
    occ = gmsh.model.occ
    pieces = []
    loop_tags = []
    for k, loop in enumerate(domain.loops):
        # Every loop goes in counter-clockwise: with a clockwise hole OpenCASCADE's face gets
        # an inner wire Gmsh 4.15's quasi-structured mesher folds quads over (about half of
        # them inverted); the face's own orientation of its holes is OpenCASCADE's business.
        curves = [(c, 0.0, 1.0) for c in (loop.reversed() if k else loop).curves]
        if len(curves) == 1:
            # A loop of one curve would start and end at one Gmsh point, which Gmsh takes
            # for a periodic curve: give it two halves.
            (curve, _, _) = curves[0]
            curves = [(curve, 0.0, 0.5), (curve, 0.5, 1.0)]
        joins = [occ.addPoint(*curve.point(t0), 0.0) for curve, t0, _ in curves]
        edges = []
        for k, (curve, t0, t1) in enumerate(curves):
            a, b = joins[k], joins[(k + 1) % len(curves)]
            for tag, p0, p1 in _add_curve(occ, curve, t0, t1, a, b):
                edges.append(tag)
                pieces.append((tag, curve, p0, p1))
        loop_tags.append(occ.addCurveLoop(edges))
    occ.addPlaneSurface(loop_tags)
    occ.synchronize()
    return pieces


def _add_curve(occ, curve: Curve, t0: float, t1: float, a: int, b: int):
    """Gmsh curves following ``curve`` from ``t0`` (at point ``a``) to ``t1`` (point ``b``):
    a list of ``(tag, t_start, t_end)``."""
    if isinstance(curve, LineSegment):
        return [(occ.addLine(a, b), t0, t1)]
    if isinstance(curve, CircularArc | EllipticalArc):
        sweep = curve.sweep * (t1 - t0)
        count = max(math.ceil(abs(sweep) / _ARC_PIECE - 1e-9), 1)
        ts = np.linspace(t0, t1, count + 1)
        tags = [a, *(occ.addPoint(*curve.point(t), 0.0) for t in ts[1:-1]), b]
        centre = occ.addPoint(*curve.center, 0.0)
        out = []
        if isinstance(curve, CircularArc) or abs(abs(curve.ratio) - 1.0) < 1e-12:
            for k in range(count):
                out.append((occ.addCircleArc(tags[k], centre, tags[k + 1]), ts[k], ts[k + 1]))
            return out
        longer = curve.major_axis if abs(curve.ratio) <= 1.0 else curve.minor_axis
        major = occ.addPoint(*(curve.center + longer), 0.0)
        for k in range(count):
            tag = occ.addEllipseArc(tags[k], centre, major, tags[k + 1])
            out.append((tag, ts[k], ts[k + 1]))
        return out
    if isinstance(curve, BezierCurve):
        control = curve.piece(t0, t1).control_points
        tags = [a, *(occ.addPoint(*p, 0.0) for p in control[1:-1]), b]
        return [(occ.addBezier(tags), t0, t1)]
    if isinstance(curve, BSplineCurve):
        piece = curve.piece(t0, t1)
        tags = [a, *(occ.addPoint(*p, 0.0) for p in piece.control_points[1:-1]), b]
        weights = np.ones(len(tags)) if piece.weights is None else piece.weights
        unique, multiplicities = np.unique(piece.knots, return_counts=True)
        tag = occ.addBSpline(
            tags,
            degree=curve.degree,
            weights=weights.tolist(),
            knots=unique.tolist(),
            multiplicities=multiplicities.tolist(),
        )
        return [(tag, t0, t1)]
    raise InternalError(f"no Gmsh counterpart for a curve of kind {curve.kind!r}")


def check_geometry(gmsh, pieces, tolerance: float) -> None:
    """Raise unless every Gmsh curve runs along its domain curve (either way round)."""
    fractions = np.array(_CHECK_FRACTIONS)
    for tag, curve, t0, t1 in pieces:
        (lo,), (hi,) = gmsh.model.getParametrizationBounds(1, tag)
        theirs = np.reshape(gmsh.model.getValue(1, tag, list(lo + fractions * (hi - lo))), (-1, 3))
        ours = curve.point(t0 + fractions * (t1 - t0))
        forward = np.abs(theirs[:, :2] - ours).max()
        backward = np.abs(theirs[::-1, :2] - ours).max()
        if min(forward, backward) > tolerance:
            raise InternalError(
                f"Gmsh's curve {tag} is {min(forward, backward):.3g} off the domain's "
                f"{curve.kind} (parameters {t0:g}..{t1:g})"
            )


def _mesh_arrays(gmsh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 2D mesh as ``points (n, 2)``, ``quads (m, 4)``, ``triangles (t, 3)``, only the nodes
    the elements use, turned counter-clockwise as a whole."""
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    node_tags = np.asarray(node_tags, dtype=np.int64)
    xyz = np.asarray(coords, dtype=float).reshape(-1, 3)
    elements = {}
    for kind, width in ((3, 4), (2, 3)):  # Gmsh element types: 3 = quad 4, 2 = triangle 3
        _, nodes = gmsh.model.mesh.getElementsByType(kind)
        elements[width] = np.asarray(nodes, dtype=np.int64).reshape(-1, width)
    used = np.unique(np.concatenate([elements[4].ravel(), elements[3].ravel()]))
    index = np.full(int(node_tags.max(initial=0)) + 1, -1, dtype=np.int64)
    index[node_tags] = np.arange(len(node_tags))
    rows = index[used]
    points = xyz[rows, :2]
    renumber = np.full(index.shape, -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    quads, triangles = renumber[elements[4]], renumber[elements[3]]
    area = signed_area(points, quads).sum() + signed_area(points, triangles).sum()
    if area < 0:  # the surface's normal is -z: turn every element round
        quads, triangles = quads[:, ::-1], triangles[:, ::-1]
    return points, np.ascontiguousarray(quads), np.ascontiguousarray(triangles)
