"""The paper's methods against Gmsh's quad meshers on one domain, at one element count (§8).

The paper compares four advancing-front approaches on its three examples (Figs 20-22) and
tabulates their element quality (Figs 24-26): the medial-axis (MA) method, the inward-offset
method, paving and a cross-field method, each mesh sized so that its element count is that of
the MA mesh. :func:`compare` makes the same table with what is at hand:

========================  =================================================================
row                       mesher
========================  =================================================================
``ma``                    :func:`quadblock.pipeline.mesh`, ``method="ma"`` (§5): the reference
``offset``                :func:`quadblock.pipeline.mesh`, ``method="offset"`` (§6)
``gmsh-paving``           Gmsh's Frontal-Delaunay for quads (``Mesh.Algorithm = 8``) with
                          Blossom recombination (``Mesh.RecombinationAlgorithm = 1``,
                          ``Mesh.RecombineAll = 1``): the unstructured, paving-like peer
``gmsh-quasi-structured`` Gmsh's quasi-structured quad mesher (``Mesh.Algorithm = 11``), a
                          cross-field method, the counterpart of the paper's Fogg et al.
========================  =================================================================

How the peers are run, so that the comparison is fair and the numbers are ours:

* Gmsh gets the **true curves** of the domain through its OpenCASCADE kernel: a line is
  ``addLine``, a circular arc ``addCircleArc`` (in pieces of at most 90°, so that three points
  name one arc without ambiguity), an elliptical arc ``addEllipseArc`` (pieces likewise), a
  Bézier ``addBezier``, a B-spline ``addBSpline`` with its degree, control points, weights,
  knots and multiplicities (clamped by knot insertion first when it is not). A loop of one
  closed curve goes in as two halves (Gmsh would take one curve from a point to itself for a
  periodic one), and holes go in counter-clockwise: with clockwise hole wires Gmsh 4.15's
  quasi-structured mesher folds about half of its quads over. Before meshing, every Gmsh curve
  is evaluated at a few parameters and checked against the domain's curve; a mismatch fails the
  row instead of comparing against the wrong shape.
* **Element counts are matched** as in the paper: Gmsh's ``Mesh.MeshSizeMax`` is adjusted
  (secant steps on ``log count`` against ``log size``, bisection once the target is
  bracketed; at most :data:`MAX_TRIES` meshes) until the peer's element count (quads plus any
  triangles) is within :data:`COUNT_TOLERANCE` of the MA mesh's. Gmsh's counts jump (a curve
  gains a segment) or, for the quasi-structured mesher, scatter around the trend; where the
  bracket shrinks to nothing the search stops, or samples sizes around the trend when the
  counts scatter. The best try is kept, and a row whose count stays further off says by how
  much and between which two sizes the count passes the target.
* Every mesh is **measured by this package's code**, :func:`quadblock.quality.quad_quality`,
  so the four rows use the same definitions (Verdict's). Triangles Gmsh leaves behind are
  counted and left out of the measures (quads only); interior valences are those of the quads,
  so a node next to a triangle counts as a boundary node.
* **Wall time** of each row is measured in this run: for ours, the whole of
  :func:`quadblock.pipeline.mesh` (singularities, partition, intervals, transfinite,
  smoothing, validation, quality), after an untimed warm-up on a unit square that does the
  pipeline's lazy imports; for Gmsh, building the geometry, ``generate(2)`` and reading the
  mesh back, for the try that is reported (``seconds_total`` adds up every try). Process start
  and imports are in neither.
* Each Gmsh mesh is made in a **child process** with a fresh Gmsh session: in one session the
  quasi-structured mesher's results depend on the models meshed before (and in Gmsh 4.15 it
  may crash the process), and a caller's own Gmsh session is left alone. A crash or a timeout
  fails that row only.

When gmsh is not installed the Gmsh rows are "unavailable: pip install 'quadblock[peers]'".
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from quadblock.compare.machine import machine_info
from quadblock.compare.matching import match_count
from quadblock.compare.occ import GMSH_OPTIONS, gmsh_mesh, import_peer_gmsh
from quadblock.compare.records import (
    COUNT_TOLERANCE,
    GMSH_TIMEOUT,
    LABELS,
    MAX_TRIES,
    METHODS,
    PEERS,
    PEERS_HINT,
    Comparison,
    MethodResult,
    PeerMesh,
)
from quadblock.compare.runner import GmshError, one_line, run_gmsh
from quadblock.errors import InputError, InternalError, MissingDependencyError, OptionError
from quadblock.geometry.domain import Domain
from quadblock.results import MeshedDomain

__all__ = [
    "COUNT_TOLERANCE",
    "GMSH_OPTIONS",
    "GMSH_TIMEOUT",
    "LABELS",
    "MAX_TRIES",
    "METHODS",
    "PEERS",
    "PEERS_HINT",
    "Comparison",
    "GmshError",
    "MethodResult",
    "PeerMesh",
    "compare",
    "gmsh_mesh",
    "machine_info",
    "run_gmsh",
]


def compare(
    source,
    size: float | None = None,
    region: int = 1,
    smooth: str = "laplace",
    peers: Sequence[str] = PEERS,
    tolerance: float = COUNT_TOLERANCE,
    max_tries: int = MAX_TRIES,
    timeout: float = GMSH_TIMEOUT,
) -> Comparison:
    """Mesh one domain by every method at one element count and measure each mesh alike.

    Parameters
    ----------
    source : Domain, or str / PathLike of a geometry file
    size : float, optional
        Target element size h of our methods (default: the domain's diagonal / 40). The MA
        mesh's element count is the one the peers are matched to.
    region : int
        Which region (1-based) of a file that holds several.
    smooth : {"none", "laplace"}
        Smoothing of our meshes (§7).
    peers : sequence of str
        Which Gmsh rows to make (a subset of :data:`PEERS`; the others are left out).
    tolerance : float
        Relative element-count difference a peer may keep.
    max_tries : int
        Most meshes per peer while matching the count.
    timeout : float
        Seconds one Gmsh mesh may take.

    Returns
    -------
    Comparison

    Raises
    ------
    InputError
        A bad file, region, size or option (nothing is meshed).

    Notes
    -----
    A method that fails does not stop the comparison: its row says ``"failed: <reason>"``. When
    the MA mesh fails there is no count to match, and each peer is meshed once at its first
    size (noted in its row).
    """
    from quadblock.sizing import resolve_size

    _check_options(peers, smooth=smooth, tolerance=tolerance, max_tries=max_tries)
    domain, name = _domain_of(source, region)
    h = resolve_size(domain, size)
    _warm_up(smooth)
    results = [_ours(domain, "ma", h, smooth), _ours(domain, "offset", h, smooth)]
    target = results[0].elements if results[0].ok else None
    version = _gmsh_version()
    if version is None:
        results += [MethodResult(p, f"unavailable: {PEERS_HINT}") for p in peers]
    else:
        for peer in peers:
            match = match_count(
                domain, peer, h, target, tolerance=tolerance, max_tries=max_tries, timeout=timeout
            )
            results.append(match)
    machine = machine_info()
    machine["gmsh"] = version
    return Comparison(domain, h, tuple(results), machine, name)


def _check_options(peers: Sequence[str], *, smooth: str, tolerance: float, max_tries: int) -> None:
    unknown = [p for p in peers if p not in PEERS]
    if unknown:
        raise OptionError(f"unknown peer {unknown[0]!r} (choose from: {', '.join(PEERS)})")
    if smooth not in ("none", "laplace"):
        raise OptionError(f"unknown smoothing {smooth!r} (choose from: none, laplace)")
    if not 0 < tolerance < 1 or max_tries < 1:
        raise OptionError("the count tolerance must be in (0, 1) and max_tries at least 1")


def _gmsh_version() -> str | None:
    """The version of gmsh for the peers, None when it is not installed."""
    try:
        return import_peer_gmsh().__version__
    except MissingDependencyError:
        return None


def _domain_of(source, region: int) -> tuple[Domain, str]:
    if isinstance(source, Domain):
        return source, ""
    from quadblock.readers import read

    domains = read(source)
    if not 1 <= region <= len(domains):
        raise OptionError(f"region {region}: the file holds {len(domains)} region(s)")
    return domains[region - 1], str(source)


def _warm_up(smooth: str) -> None:
    """Mesh a unit square once by each of our methods, untimed.

    The pipeline imports its heavy modules (pyvoronoi, scipy's HiGHS) when first used; the
    Gmsh rows do not count their imports either.
    """
    from quadblock.geometry.build import build_domain, polygon_loop
    from quadblock.pipeline import mesh

    square = build_domain(polygon_loop([[0, 0], [1, 0], [1, 1], [0, 1]]))
    for method in ("ma", "offset"):
        try:
            mesh(square, method=method, size=0.25, smooth=smooth)
        except Exception:  # the real run reports what is wrong
            pass


def _ours(domain: Domain, method: str, h: float, smooth: str) -> MethodResult:
    """Our pipeline's row: the mesh, or why there is none."""
    from quadblock.pipeline import mesh

    start = time.perf_counter()
    try:
        result = mesh(domain, method=method, size=h, smooth=smooth)
    except InputError:
        raise
    except Exception as exc:  # a failure of one row is a result, not the end of the table
        return MethodResult(method, f"failed: {one_line(exc)}")
    seconds = time.perf_counter() - start
    if not isinstance(result, MeshedDomain):  # one domain is one region
        raise InternalError(f"{method}: one domain gave {type(result).__name__}")
    notes = [f"{len(result.layout.blocks)} blocks", f"h = {h:.4g}"]
    return MethodResult(
        method,
        "ok",
        points=result.mesh.points,
        quads=result.mesh.quads,
        quality=result.quality,
        seconds=seconds,
        seconds_total=seconds,
        size=h,
        tries=1,
        notes=tuple(notes),
        meshed=result,
    )
