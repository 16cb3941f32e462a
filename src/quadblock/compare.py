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

import itertools
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadblock.errors import (
    InputError,
    InternalError,
    MissingDependencyError,
    OptionError,
    QuadblockError,
)
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    Curve,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import Domain
from quadblock.quality import GOOD_SCALED_JACOBIAN, POOR_SCALED_JACOBIAN, quad_quality

#: The rows of a comparison, in table order.
METHODS = ("ma", "offset", "gmsh-paving", "gmsh-quasi-structured")
#: The Gmsh rows.
PEERS = ("gmsh-paving", "gmsh-quasi-structured")
#: How each row is named in tables and pictures.
LABELS = {
    "ma": "MA (this work)",
    "offset": "offset (this work)",
    "gmsh-paving": "Gmsh Frontal-Delaunay + Blossom",
    "gmsh-quasi-structured": "Gmsh quasi-structured",
}
#: A peer's element count may differ from the MA mesh's by this fraction.
COUNT_TOLERANCE = 0.02
#: Most meshes made per peer to match the element count.
MAX_TRIES = 10
#: Seconds one Gmsh mesh may take before its row fails.
GMSH_TIMEOUT = 600.0
#: What to install for the Gmsh rows.
PEERS_HINT = "pip install 'quadblock[peers]'"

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
#: First Mesh.MeshSizeMax tried, as a multiple of h. The quasi-structured mesher makes quads
#: about half the size it is given (about four times as many as Frontal-Delaunay + Blossom).
_FIRST_SIZE = {"gmsh-paving": 1.0, "gmsh-quasi-structured": 2.0}
#: Relative difference under which two sizes are the same (the count-matching search stops).
_SIZE_RESOLUTION = 5e-3
#: Largest parameter sweep (radians) of one circular or elliptical arc piece handed to Gmsh.
_ARC_PIECE = math.pi / 2
#: Parameters (fractions of each piece) at which Gmsh's curves are checked against ours.
_CHECK_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)


# -- results ----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PeerMesh:
    """One mesh made by Gmsh, as plain arrays.

    Attributes
    ----------
    points : (n, 2) float
    quads : (m, 4) int
        Counter-clockwise (the whole mesh is turned so; a single clockwise quad stays so).
    triangles : (t, 3) int
        Triangles the recombination left.
    seconds : float
        Geometry, ``generate(2)`` and reading the mesh back.
    size : float
        The ``Mesh.MeshSizeMax`` it was made with.
    """

    points: np.ndarray
    quads: np.ndarray
    triangles: np.ndarray
    seconds: float
    size: float

    def __post_init__(self):
        for name, dtype, width in (
            ("points", np.float64, 2),
            ("quads", np.int64, 4),
            ("triangles", np.int64, 3),
        ):
            arr = np.array(getattr(self, name), dtype=dtype).reshape(-1, width)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def elements(self) -> int:
        return len(self.quads) + len(self.triangles)


@dataclass(frozen=True, eq=False)
class MethodResult:
    """One row of a comparison: a mesher's mesh, its quality, its time, or why there is none.

    Attributes
    ----------
    method : str
        One of :data:`METHODS`.
    status : str
        ``"ok"``, ``"unavailable: <reason>"`` or ``"failed: <reason>"``.
    points : (n, 2) float
    quads : (m, 4) int
    triangles : (t, 3) int
        Empty unless a peer left triangles.
    quality : QualityReport or None
        ``quad_quality(points, quads)``; None when there is no mesh.
    seconds : float or None
        Wall time of the mesh reported.
    seconds_total : float or None
        Wall time of every try (the same as ``seconds`` for ours).
    size : float or None
        The size it was meshed with: h for ours, ``Mesh.MeshSizeMax`` for Gmsh.
    tries : int
        Meshes made (1 for ours).
    notes : tuple of str
    meshed : MeshedDomain or None
        Our pipeline's whole result (block layout and all), for pictures.
    """

    method: str
    status: str
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    quads: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.int64))
    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.int64))
    quality: object = None
    seconds: float | None = None
    seconds_total: float | None = None
    size: float | None = None
    tries: int = 0
    notes: tuple[str, ...] = ()
    meshed: object = field(default=None, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def label(self) -> str:
        return LABELS.get(self.method, self.method)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def elements(self) -> int:
        """Quads plus triangles."""
        return len(self.quads) + len(self.triangles)

    def row(self, reference: int | None = None) -> dict:
        """The row of the table as plain JSON values (None where there is no mesh).

        Parameters
        ----------
        reference : int, optional
            The MA mesh's element count, for ``elements_vs_ma_pct``.
        """
        row = {
            "method": self.method,
            "label": self.label,
            "status": self.status,
            "elements": None,
            "quads": None,
            "triangles": None,
            "nodes": None,
            "elements_vs_ma_pct": None,
        }
        measures = dict.fromkeys(_MEASURES)
        if self.ok:
            s = self.quality.summary()
            row.update(
                elements=self.elements,
                quads=len(self.quads),
                triangles=len(self.triangles),
                nodes=len(self.points),
            )
            if reference:
                row["elements_vs_ma_pct"] = 100.0 * (self.elements - reference) / reference
            measures = {key: s[key] for key in _MEASURES if key in s}
            valence = self.quality.valence_histogram
            measures["irregular_nodes"] = int(sum(c for v, c in valence.items() if v != 4))
            measures["valence"] = {str(v): c for v, c in valence.items()}
        row.update(measures)
        row.update(
            seconds=self.seconds,
            seconds_total=self.seconds_total,
            size=self.size,
            tries=self.tries,
            notes=list(self.notes),
        )
        return row


#: The measures of the paper's Figs 24-26 in a row, in order (keys of QualityReport.summary).
_MEASURES = (
    f"scaled_jacobian_pct_above_{GOOD_SCALED_JACOBIAN}",
    f"scaled_jacobian_pct_below_{POOR_SCALED_JACOBIAN}",
    "scaled_jacobian_min",
    "scaled_jacobian_avg",
    "min_angle_min",
    "min_angle_avg",
    "aspect_ratio_avg",
    "aspect_ratio_max",
    "inverted",
    "irregular_nodes",
    "valence",
)


@dataclass(frozen=True, eq=False)
class Comparison:
    """The rows of one comparison, in :data:`METHODS` order.

    Attributes
    ----------
    domain : Domain
    size : float
        The target element size h of our methods.
    results : tuple of MethodResult
    machine : dict
        Where it ran (:func:`machine_info`).
    source : str
        The file the domain came from, if any.
    """

    domain: Domain
    size: float
    results: tuple[MethodResult, ...]
    machine: dict
    source: str = ""

    def result(self, method: str) -> MethodResult:
        """The row of ``method``."""
        for r in self.results:
            if r.method == method:
                return r
        raise KeyError(method)

    @property
    def reference(self) -> int | None:
        """The MA mesh's element count, or None when it failed."""
        ma = self.result("ma")
        return ma.elements if ma.ok else None

    def table(self) -> list[dict]:
        """One :meth:`MethodResult.row` per method."""
        return [r.row(self.reference) for r in self.results]

    def to_dict(self) -> dict:
        """Everything ``compare.json`` holds."""
        return {
            "domain": self.domain.name,
            "source": self.source,
            "size": self.size,
            "count_tolerance_pct": 100.0 * COUNT_TOLERANCE,
            "machine": dict(self.machine),
            "rows": self.table(),
        }


# -- the comparison ---------------------------------------------------------------------------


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
    from quadblock.pipeline import resolve_size

    unknown = [p for p in peers if p not in PEERS]
    if unknown:
        raise OptionError(f"unknown peer {unknown[0]!r} (choose from: {', '.join(PEERS)})")
    if smooth not in ("none", "laplace"):
        raise OptionError(f"unknown smoothing {smooth!r} (choose from: none, laplace)")
    if not 0 < tolerance < 1 or max_tries < 1:
        raise OptionError("the count tolerance must be in (0, 1) and max_tries at least 1")
    domain, name = _domain_of(source, region)
    h = resolve_size(domain, size)
    _warm_up(smooth)
    results = [_ours(domain, "ma", h, smooth), _ours(domain, "offset", h, smooth)]
    target = results[0].elements if results[0].ok else None
    version = None
    try:
        gmsh = _import_gmsh()
    except MissingDependencyError:
        results += [MethodResult(p, f"unavailable: {PEERS_HINT}") for p in peers]
    else:
        version = gmsh.__version__
        for peer in peers:
            results.append(_peer(domain, peer, h, target, tolerance, max_tries, timeout))
    machine = machine_info()
    machine["gmsh"] = version
    return Comparison(domain, h, tuple(results), machine, name)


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
        return MethodResult(method, f"failed: {_one_line(exc)}")
    seconds = time.perf_counter() - start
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


def _peer(
    domain: Domain,
    method: str,
    h: float,
    target: int | None,
    tolerance: float,
    max_tries: int,
    timeout: float,
) -> MethodResult:
    """A Gmsh row, its size adjusted until its element count is within ``tolerance``."""
    size = _FIRST_SIZE[method] * h
    tries: list[PeerMesh] = []
    try:
        while True:
            tries.append(run_gmsh(domain, method, size, timeout))
            if target is None or len(tries) >= max_tries:
                break
            if abs(tries[-1].elements - target) <= tolerance * target:
                break
            size = _next_size(tries, target)
            if size is None:
                break
    except GmshError as exc:
        if not tries:
            return MethodResult(method, f"failed: {exc}")
        failure = f"try {len(tries) + 1} failed ({exc}); the best earlier try is kept"
    else:
        failure = None
    if target is None:
        best = tries[-1]
    else:
        best = min(tries, key=lambda t: abs(t.elements - target))
    notes = [f"Mesh.MeshSizeMax = {best.size:.4g} (try {tries.index(best) + 1} of {len(tries)})"]
    if target is None:
        notes.append("no MA mesh to match: meshed once at Mesh.MeshSizeMax = h")
    else:
        off = (best.elements - target) / target
        if abs(off) > tolerance:
            notes.append(f"count {100 * off:+.1f}% off after {len(tries)} tries")
            bracket = _bracket(tries, target)
            if bracket:
                notes.append(bracket)
    if len(best.triangles):
        notes.append(f"{len(best.triangles)} triangles left: measures are of the quads only")
    if failure:
        notes.append(failure)
    return MethodResult(
        method,
        "ok",
        points=best.points,
        quads=best.quads,
        triangles=best.triangles,
        quality=quad_quality(best.points, best.quads),
        seconds=best.seconds,
        seconds_total=float(sum(t.seconds for t in tries)),
        size=best.size,
        tries=len(tries),
        notes=tuple(notes),
    )


def _scattered(tries: Sequence[PeerMesh]) -> bool:
    """True when a larger size gave clearly more elements: the count does not follow the size
    (Gmsh's quasi-structured mesher), so a bracket says little."""
    ordered = sorted(tries, key=lambda t: t.size)
    return any(b.elements > 1.05 * a.elements for a, b in itertools.pairwise(ordered))


def _explore(tries: Sequence[PeerMesh], target: int) -> float:
    """A size near the trend ``count = c / size**2`` through every try, spread over
    [0.8, 1.25] times it by a golden-ratio sequence: a search where the count scatters."""
    c = float(np.median([t.elements * t.size**2 for t in tries if t.elements > 0]))
    spread = math.log(1.25)
    phase = (len(tries) * 0.6180339887498949) % 1.0
    return math.sqrt(c / target) * math.exp(spread * (2.0 * phase - 1.0))


def _bracket(tries: Sequence[PeerMesh], target: int) -> str:
    """The two nearest sizes tried on either side of the target's count, in words ("" if the
    tries are all on one side)."""
    fine = [t for t in tries if t.elements > target]
    coarse = [t for t in tries if t.elements < target]
    if not fine or not coarse:
        return ""
    lo = max(fine, key=lambda t: t.size)
    hi = min(coarse, key=lambda t: t.size)
    return (
        f"Mesh.MeshSizeMax {lo.size:.5g} gave {lo.elements} elements, "
        f"{hi.size:.5g} gave {hi.elements}"
    )


def _next_size(tries: Sequence[PeerMesh], target: int) -> float | None:
    """The next ``Mesh.MeshSizeMax`` to try, or None when no size can do better.

    A secant step on log count against log size through the two tries nearest the target
    (the count falls about as ``size ** -2``: that slope is used while there is one try, or
    when two tries do not give a falling slope); once the target is bracketed by a size that
    gives too many elements and a larger one that gives too few, a step out of the bracket is
    replaced by a geometric bisection. Gmsh's counts jump where a curve gains a segment (and
    the quasi-structured mesher's scatter around the trend), so the bisection also serves as a
    search. None when the bracket has shrunk to nothing: the count jumps over the target.
    """
    usable = [t for t in tries if t.elements > 0]
    if not usable:
        return tries[-1].size * 2.0
    # Nearest count first; among equal counts the size nearest the target's side (the
    # largest of those with too many elements, the smallest of those with too few).
    ranked = sorted(
        usable,
        key=lambda t: (
            abs(math.log(t.elements / target)),
            -t.size if t.elements > target else t.size,
        ),
    )
    best = ranked[0]
    slope = -2.0
    other = next((t for t in ranked[1:] if t.size != best.size), None)
    if other is not None and other.elements != best.elements:
        measured = math.log(best.elements / other.elements) / math.log(best.size / other.size)
        if -8.0 < measured < -0.25:
            slope = measured
    guess = best.size * (target / best.elements) ** (1.0 / slope)
    too_fine = [t.size for t in tries if t.elements > target]
    too_coarse = [t.size for t in tries if t.elements < target]
    if too_fine and too_coarse:
        lo, hi = max(too_fine), min(too_coarse)
        if lo < hi:
            if hi / lo < 1.0 + _SIZE_RESOLUTION:
                return _explore(tries, target) if _scattered(tries) else None
            if not lo < guess < hi:
                guess = math.sqrt(lo * hi)
    while any(abs(guess / t.size - 1.0) < 0.1 * _SIZE_RESOLUTION for t in tries):
        # The step repeats a size (a flat count): move by the resolution, the right way.
        guess *= (1.0 + _SIZE_RESOLUTION) ** (1 if best.elements > target else -1)
    return guess


# -- Gmsh in a child process ------------------------------------------------------------------


class GmshError(QuadblockError):
    """A Gmsh run that gave no mesh: Gmsh failed, crashed or timed out (the message says
    which; :func:`compare` puts it in the row)."""


def _import_gmsh():
    try:
        import gmsh
    except ImportError as exc:
        raise MissingDependencyError(f"the Gmsh peers need gmsh: {PEERS_HINT}") from exc
    return gmsh


def _domain_data(domain: Domain) -> dict:
    return {
        "outer": {"curves": [c.to_dict() for c in domain.outer.curves]},
        "holes": [{"curves": [c.to_dict() for c in h.curves]} for h in domain.holes],
    }


def run_gmsh(domain: Domain, method: str, size: float, timeout: float = GMSH_TIMEOUT) -> PeerMesh:
    """One Gmsh mesh of ``domain`` by peer ``method`` at ``Mesh.MeshSizeMax = size``, made in a
    child process with a fresh Gmsh session (see the module docstring for why).

    Parameters
    ----------
    domain : Domain
    method : str
        One of :data:`PEERS`.
    size : float
        ``Mesh.MeshSizeMax``.
    timeout : float
        Seconds the child may take.

    Returns
    -------
    PeerMesh

    Raises
    ------
    MissingDependencyError
        gmsh is not installed.
    GmshError
        Gmsh failed, crashed or timed out; the message says which.
    """
    if method not in PEERS:
        raise OptionError(f"unknown peer {method!r} (choose from: {', '.join(PEERS)})")
    _import_gmsh()
    package_root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryDirectory(prefix="quadblock-gmsh-") as tmp:
        out = Path(tmp) / "mesh.npz"
        request = {"domain": _domain_data(domain), "method": method, "size": size, "out": str(out)}
        try:
            done = subprocess.run(
                [sys.executable, "-c", "from quadblock.compare import _child; _child()"],
                input=json.dumps(request),
                capture_output=True,
                text=True,
                env=env,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired as exc:
            raise GmshError(f"gmsh took more than {timeout:g} s") from exc
        if done.returncode < 0:
            raise GmshError(f"gmsh crashed (signal {-done.returncode})")
        if done.returncode != 0 or not out.exists():
            lines = done.stderr.strip().splitlines()
            raise GmshError(lines[-1] if lines else f"exit status {done.returncode}")
        with np.load(out) as data:
            return PeerMesh(
                data["points"],
                data["quads"],
                data["triangles"],
                float(data["seconds"]),
                size,
            )


def _child() -> None:
    """Entry point of the child process of :func:`run_gmsh`: request on stdin, arrays out."""
    from quadblock.readers.json_format import domains_from_dict

    request = json.loads(sys.stdin.read())
    try:
        (domain,) = domains_from_dict(request["domain"])
        peer = gmsh_mesh(domain, request["method"], float(request["size"]))
    except Exception as exc:
        sys.stderr.write(f"gmsh: {_one_line(exc)}\n")
        sys.exit(3)
    np.savez(
        request["out"],
        points=peer.points,
        quads=peer.quads,
        triangles=peer.triangles,
        seconds=peer.seconds,
    )


# -- Gmsh in this process ---------------------------------------------------------------------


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
    gmsh = _import_gmsh()
    options = {**_COMMON_OPTIONS, **GMSH_OPTIONS[method], "Mesh.MeshSizeMax": float(size)}
    with _gmsh_session(gmsh, options):
        start = time.perf_counter()
        pieces = _occ_geometry(gmsh, domain)
        _check_geometry(gmsh, pieces, domain.tolerance.chain)
        gmsh.model.mesh.generate(2)
        points, quads, triangles = _mesh_arrays(gmsh)
        seconds = time.perf_counter() - start
    return PeerMesh(points, quads, triangles, seconds, float(size))


@contextmanager
def _gmsh_session(gmsh, options: dict[str, float]):
    """A fresh model with ``options``; a session of its own unless the caller runs one.

    ``interruptible=False``: otherwise gmsh replaces Python's SIGINT handler (and gmsh 4.15
    does not put it back); ``readConfigFiles=False``: a user's gmshrc must not change the mesh.
    """
    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        previous = None
    else:
        previous = gmsh.model.getCurrent()
    saved = {key: gmsh.option.getNumber(key) for key in options}
    for key, value in options.items():
        gmsh.option.setNumber(key, value)
    name = f"quadblock-peer-{os.getpid()}-{time.monotonic_ns()}"
    gmsh.model.add(name)
    try:
        yield
    finally:
        if owner:
            gmsh.finalize()
        else:
            gmsh.model.setCurrent(name)
            gmsh.model.remove()
            if previous:
                gmsh.model.setCurrent(previous)
            for key, value in saved.items():
                gmsh.option.setNumber(key, value)


def _occ_geometry(gmsh, domain: Domain) -> list[tuple[int, Curve, float, float]]:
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
        control = bezier_segment(curve.control_points, t0, t1)
        tags = [a, *(occ.addPoint(*p, 0.0) for p in control[1:-1]), b]
        return [(occ.addBezier(tags), t0, t1)]
    if isinstance(curve, BSplineCurve):
        start, end = curve.knots[curve.degree], curve.knots[-curve.degree - 1]
        lo, hi = start + t0 * (end - start), start + t1 * (end - start)
        knots, control, weights = clamped_bspline(
            curve.degree, curve.knots, curve.control_points, curve.weights, lo, hi
        )
        tags = [a, *(occ.addPoint(*p, 0.0) for p in control[1:-1]), b]
        unique, multiplicities = np.unique(knots, return_counts=True)
        tag = occ.addBSpline(
            tags,
            degree=curve.degree,
            weights=weights.tolist(),
            knots=unique.tolist(),
            multiplicities=multiplicities.tolist(),
        )
        return [(tag, t0, t1)]
    raise InternalError(f"no Gmsh counterpart for a curve of kind {curve.kind!r}")


def _check_geometry(gmsh, pieces, tolerance: float) -> None:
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
    area = _polygon_areas(points, quads).sum() + _polygon_areas(points, triangles).sum()
    if area < 0:  # the surface's normal is -z: turn every element round
        quads, triangles = quads[:, ::-1], triangles[:, ::-1]
    return points, np.ascontiguousarray(quads), np.ascontiguousarray(triangles)


def _polygon_areas(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    p = points[cells]
    q = np.roll(p, -1, axis=1)
    return 0.5 * (p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]).sum(axis=1)


# -- exact curve pieces for Gmsh --------------------------------------------------------------


def bezier_segment(control_points, t0: float, t1: float) -> np.ndarray:
    """Control points of the piece ``[t0, t1]`` of a Bézier curve (de Casteljau, twice).

    Parameters
    ----------
    control_points : (k, 2) float
    t0, t1 : float
        ``0 <= t0 < t1 <= 1``.

    Returns
    -------
    (k, 2) float

    Examples
    --------
    >>> bezier_segment([[0, 0], [1, 2], [2, 0]], 0.0, 0.5).tolist()
    [[0.0, 0.0], [0.5, 1.0], [1.0, 1.0]]
    """
    pts = np.asarray(control_points, dtype=float)
    if t1 < 1.0:
        pts = _de_casteljau(pts, t1)[0]
        t0 = t0 / t1
    if t0 > 0.0:
        pts = _de_casteljau(pts, t0)[1]
    return pts


def _de_casteljau(pts: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The control points of ``[0, t]`` and ``[t, 1]``."""
    left, right = [pts[0]], [pts[-1]]
    level = pts
    while len(level) > 1:
        level = (1.0 - t) * level[:-1] + t * level[1:]
        left.append(level[0])
        right.append(level[-1])
    return np.array(left), np.array(right[::-1])


def clamped_bspline(degree: int, knots, control_points, weights, lo: float, hi: float):
    """The piece ``[lo, hi]`` of a (rational) B-spline as a clamped B-spline.

    Knots are inserted (Boehm's algorithm, on homogeneous coordinates) at ``lo`` and ``hi``
    until each has multiplicity ``degree``; the piece's first and last control points are then
    its end points, as Gmsh's ``addBSpline`` (and OpenCASCADE) expect.

    Parameters
    ----------
    degree : int
    knots : (k + degree + 1,) float
    control_points : (k, 2) float
    weights : (k,) float or None
    lo, hi : float
        Knot values, ``knots[degree] <= lo < hi <= knots[-degree - 1]``.

    Returns
    -------
    knots : (j + degree + 1,) float
        ``degree + 1`` copies of ``lo`` first and of ``hi`` last.
    control_points : (j, 2) float
    weights : (j,) float

    Examples
    --------
    >>> knots, pts, w = clamped_bspline(1, [0, 0, 1, 2, 2], [[0, 0], [1, 1], [2, 0]], None,
    ...                                 0.5, 2.0)
    >>> knots.tolist(), pts.tolist(), w.tolist()
    ([0.5, 0.5, 1.0, 2.0, 2.0], [[0.5, 0.5], [1.0, 1.0], [2.0, 0.0]], [1.0, 1.0, 1.0])
    """
    p = int(degree)
    knots = np.asarray(knots, dtype=float)
    pts = np.asarray(control_points, dtype=float)
    w = np.ones(len(pts)) if weights is None else np.asarray(weights, dtype=float)
    hom = np.column_stack([pts * w[:, None], w])
    # A knot a rounding error away from an end would leave a knot interval OpenCASCADE
    # rejects ("knots interval values too close"): take the knot itself.
    lo, hi = (_snap_to_knot(knots, u) for u in (lo, hi))
    for u in (lo, hi):
        while np.count_nonzero(knots == u) < p:
            knots, hom = _insert_knot(knots, hom, p, u)
    s = int(np.searchsorted(knots, lo, side="left"))
    first = s + int(np.count_nonzero(knots == lo)) - p - 1
    e = int(np.searchsorted(knots, hi, side="right")) - 1
    last = e - p
    inner = knots[(knots > lo) & (knots < hi)]
    new_knots = np.concatenate([[lo] * (p + 1), inner, [hi] * (p + 1)])
    piece = hom[first : last + 1]
    return new_knots, piece[:, :2] / piece[:, 2:3], piece[:, 2].copy()


def _snap_to_knot(knots: np.ndarray, u: float) -> float:
    nearest = float(knots[np.argmin(np.abs(knots - u))])
    return nearest if abs(nearest - u) <= 1e-9 * float(knots[-1] - knots[0]) else float(u)


def _insert_knot(knots: np.ndarray, hom: np.ndarray, p: int, u: float):
    """Insert ``u`` once (Boehm): the new knots and homogeneous control points."""
    k = int(np.searchsorted(knots, u, side="right")) - 1
    if k >= len(hom):  # u is the last knot value: insert into the last non-empty span
        k = int(np.searchsorted(knots, u, side="left")) - 1
    new = [hom[i] for i in range(k - p + 1)]
    for i in range(k - p + 1, k + 1):
        span = knots[i + p] - knots[i]
        alpha = (u - knots[i]) / span if span > 0 else 0.0
        new.append(alpha * hom[i] + (1.0 - alpha) * hom[i - 1])
    new.extend(hom[k:])
    return np.insert(knots, k + 1, u), np.array(new)


# -- where it ran -----------------------------------------------------------------------------


def machine_info() -> dict:
    """The machine, for timings: processors, CPU model, system, Python and numpy versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        nproc = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        nproc = os.cpu_count()
    try:
        load = round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        load = None
    return {
        "nproc": nproc,
        "cpu": cpu,
        "system": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "load_average": load,
    }


def _one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    text = lines[0] if lines else ""
    if isinstance(exc, QuadblockError) or not text:
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}"
