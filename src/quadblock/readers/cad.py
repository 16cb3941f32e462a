"""STEP and IGES files through gmsh's OpenCASCADE kernel (the optional ``[cad]`` extra).

What a CAD file gives:

* every **face** (a planar surface) is one domain, its boundary curves chained into loops;
* when the file has no face, its **curves** (closed wires) are chained into loops and grouped
  into domains by nesting, like a DXF drawing;
* a **solid** or a face that is not planar is rejected (:class:`UnsupportedEntityError`).
  IGES has no solids: a box written as IGES arrives as six faces, hence six domains.

Curves that bound no face are ignored when there are faces (construction lines). Faces are
not merged: two faces sharing an edge are two domains. Coordinates are in millimetres unless
``unit`` says otherwise (OpenCASCADE converts to its target unit whatever the file declares).

A face need not lie in the ``z = 0`` plane: any plane is mapped rigidly onto 2D coordinates
(``(x, y)`` for a plane ``z = const``; otherwise in-plane axes built from the global ``x``
axis, see :func:`_plane_frame`).

Curve identity is recovered from points that gmsh evaluates on each edge, because gmsh has no
getter for the definition of an OpenCASCADE curve (centre, radius, poles, knots):

* straight edges become :class:`~quadblock.geometry.curves.LineSegment`;
* gmsh ``Circle`` / ``Ellipse`` edges are fitted as ``centre + cos(u) A + sin(u) B`` in their
  own angle parameter ``u``; an ellipse with equal axes comes back as a circular arc
  (:func:`~quadblock.geometry.curves.elliptical_arc`);
* any other edge (IGES hands circles back as B-splines) is tried, in turn, as a circle, an
  ellipse and a single Bézier span of low degree, each accepted only when every sampled
  point lies on it within the chain tolerance (:data:`quadblock.tolerance.CHAIN_RELATIVE`);
* what is left is approximated by an interpolating cubic B-spline (see :func:`_approximate`).

Names: an entity name from the file (the STEP product name, as gmsh reports it) or a
physical group name becomes the domain name (faces) or patch name (curves).
"""

from __future__ import annotations

import math
import os
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from quadblock.errors import (
    InputError,
    InvalidGeometryError,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.geometry.build import Limits, domains_from_loops
from quadblock.geometry.chaining import chain_curves
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    Curve,
    LineSegment,
    elliptical_arc,
)
from quadblock.geometry.domain import Domain
from quadblock.gmsh_session import gmsh_model, import_gmsh
from quadblock.tolerance import Tolerance

#: Parameter samples used to recognise a curve (the ends included).
_SAMPLES = 65
#: Highest Bézier degree tried when recognising a single-span spline exactly.
_MAX_BEZIER_DEGREE = 9
#: Most interpolation points used to approximate a free-form curve.
_MAX_APPROXIMATION_POINTS = 4097

Projector = Callable[[np.ndarray], np.ndarray]


def read_cad(
    path: str | os.PathLike,
    unit: str = "",
    *,
    face: int | None = None,
    limits: Limits | None = None,
) -> list[Domain]:
    """Read the planar faces (or, without faces, the closed wires) of a STEP, IGES or BREP file.

    Parameters
    ----------
    path : str or PathLike
        A ``.step``, ``.stp``, ``.iges``, ``.igs`` or ``.brep`` (OpenCASCADE) file.
    unit : str, optional
        Length unit the coordinates are converted to, as OpenCASCADE names it (``"M"``,
        ``"MM"``, ``"INCH"``...; gmsh's ``Geometry.OCCTargetUnit``). The default, ``""``,
        leaves OpenCASCADE's behaviour: millimetres, whatever unit the file declares.
    face : int, optional
        Read only this face (1-based, in gmsh's order of the model's faces): the way to take
        one planar face of a solid or a shell.
    limits : Limits, optional
        Most loops and curves accepted (default :class:`Limits`).

    Returns
    -------
    list of Domain
        One per face in file order; from wires, one per region (largest first).

    Raises
    ------
    MissingDependencyError
        gmsh is not installed.
    ReadError
        gmsh cannot read the file, or it holds no shape at all.
    UnsupportedEntityError
        A solid, or a face that is not planar, or wires that do not lie in one plane.
    InvalidGeometryError
        The curves do not bound valid regions (open wires, crossings, ...).
    """
    path = Path(path)
    gmsh = import_gmsh("reading STEP/IGES", "pip install 'quadblock[cad]'")
    _check_signature(path)
    options: dict[str, float | str] = {
        "General.Terminal": 0,
        "Geometry.OCCImportLabels": 1,  # entity names from the file
        "Geometry.OCCTargetUnit": unit,
    }
    with gmsh_model(gmsh, options, prefix="quadblock-read"):
        try:
            with _quiet_stdout():
                gmsh.model.occ.importShapes(str(path))
            gmsh.model.occ.synchronize()
        except Exception as exc:  # gmsh raises a bare Exception carrying its last error
            raise ReadError(
                f"{path}: not a readable STEP/IGES/BREP file ({_one_line(exc)})"
            ) from exc
        return _domains(gmsh, path, face, limits or Limits())


def _check_signature(path: Path) -> None:
    """Refuse a file that does not start like STEP or IGES before OpenCASCADE sees it.

    OpenCASCADE's IGES reader (gmsh 4.15) crashes the whole process on some plain-text
    files, so a file that is not IGES at all must not reach it; the check is cheap and also
    gives a clearer message than the translators' for STEP.
    """
    try:
        with path.open("rb") as handle:
            head = handle.read(4096)
    except OSError as exc:
        raise ReadError(f"{path}: cannot be read ({exc.strerror})") from exc
    if path.suffix.lower() in (".step", ".stp"):
        # A UTF-8 byte-order mark or blank lines may come first.
        if not head.lstrip(b"\xef\xbb\xbf \t\r\n").upper().startswith(b"ISO-10303-21"):
            raise ReadError(f"{path}: not a STEP file (it does not start with 'ISO-10303-21')")
        return
    if path.suffix.lower() == ".brep":
        # OpenCASCADE's text BREP starts with its header, the binary one with its magic.
        if b"CASCADE Topology" not in head[:200] and not head.startswith(b"Open CASCADE"):
            raise ReadError(f"{path}: not an OpenCASCADE BREP file (no 'CASCADE Topology' header)")
        return
    if path.suffix.lower() not in (".iges", ".igs"):
        return
    # IGES is in 80-column records; column 73 of the first one is the section letter of the
    # Start section: 'S', or 'C' for the compressed form.
    first = head.split(b"\n", 1)[0].rstrip(b"\r")
    if len(first) < 73 or first[72:73] not in (b"S", b"C"):
        raise ReadError(f"{path}: not an IGES file (its first line has no 'S' in column 73)")


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence the C-level stdout while OpenCASCADE translates a file.

    OpenCASCADE's STEP/IGES translators print statistics straight to the process's stdout,
    which ``General.Terminal`` does not cover; a library must not print (it would corrupt,
    say, a mesh written to stdout by the command line). The C buffers are flushed before the
    descriptor is put back so that nothing written meanwhile leaks out later. The descriptor
    is the process's: output of other threads during the import is silenced too.
    """
    try:
        fd = sys.__stdout__.fileno() if sys.__stdout__ is not None else 1
        saved = os.dup(fd)
    except (OSError, ValueError):
        yield
        return
    for stream in (sys.stdout, sys.__stdout__):
        if stream is not None:
            stream.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


def _flush_c_stdio() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to flush (not POSIX)
        pass


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


# -- entities to domains ----------------------------------------------------------------------


def _domains(gmsh, path: Path, face: int | None, limits: Limits) -> list[Domain]:
    model = gmsh.model
    volumes = model.getEntities(3)
    faces = [tag for _, tag in model.getEntities(2)]
    if face is not None:
        if not 1 <= face <= len(faces):
            raise InputError(f"{path}: face={face}, but the model has {len(faces)} face(s)")
        faces = [faces[face - 1]]
    elif volumes:
        raise UnsupportedEntityError(
            f"{path}: volume {volumes[0][1]} is a solid; only planar faces or closed wires"
            f" bound regions (choose one of its {len(faces)} faces with face=K)"
        )
    limits.check(f"{path}: faces", len(faces), "max_loops")
    curves = [tag for _, tag in model.getEntities(1)]
    if not faces and not curves:
        if not model.getEntities(0):
            raise ReadError(f"{path}: no shape could be read (not a STEP/IGES file?)")
        raise InvalidGeometryError(f"{path}: no face or curve found, only points")
    try:
        if faces:
            domains = []
            for face in faces:
                name = _entity_name(gmsh, 2, face) or ("" if len(faces) == 1 else f"face {face}")
                domains.extend(_face_domains(gmsh, path, face, name, limits))
            return domains
        limits.check(f"{path}: curves", len(curves), "max_segments")
        return _wire_domains(gmsh, path, curves, limits)
    except InvalidGeometryError as exc:
        raise InvalidGeometryError(f"{path}: {exc}") from exc


def _face_domains(gmsh, path: Path, face: int, name: str, limits: Limits) -> list[Domain]:
    model = gmsh.model
    boundary = [abs(tag) for _, tag in model.getBoundary([(2, face)], combined=False)]
    boundary = list(dict.fromkeys(boundary))  # a seam edge is listed twice
    if not boundary:
        raise InvalidGeometryError(f"face {face} has no boundary curve")
    samples = {tag: _curve_samples(gmsh, tag) for tag in boundary}
    edge_points = np.concatenate([s[1] for s in samples.values()])
    size = _size(edge_points)
    surface = _surface_samples(gmsh, face, edge_points, size.diagonal)
    project = _plane_frame(np.concatenate([edge_points, surface]), size.chain)
    if project is None:
        kind = model.getType(2, face)
        raise UnsupportedEntityError(
            f"{path}: face {face} is not planar (gmsh type '{kind}'); only planar faces"
            " bound regions"
        )
    tol = Tolerance.for_points(project(edge_points))
    loops = _chained(gmsh, boundary, samples, project, tol, where=f"face {face}, ")
    loops = [loop.relabelled(f"face {face}, loop {k + 1}") for k, loop in enumerate(loops)]
    return domains_from_loops(loops, name, limits=limits)


def _wire_domains(gmsh, path: Path, tags: list[int], limits: Limits) -> list[Domain]:
    samples = {tag: _curve_samples(gmsh, tag) for tag in tags}
    points = np.concatenate([s[1] for s in samples.values()])
    project = _plane_frame(points, _size(points).chain)
    if project is None:
        raise UnsupportedEntityError(
            f"{path}: the curves do not lie in one plane; only planar wires bound regions"
        )
    tol = Tolerance.for_points(project(points))
    loops = _chained(gmsh, tags, samples, project, tol, where="")
    return domains_from_loops(loops, limits=limits)


def _chained(gmsh, tags: list[int], samples: dict, project, tol, *, where: str) -> list:
    """The loops of the curves ``tags``, each named from the file and told as ``where``
    (a face's, or nothing for a wire) and its gmsh curve tag and type."""
    curves, names, sources = [], [], []
    for tag in tags:
        curves.append(_curve(gmsh, tag, samples[tag], project, tol))
        names.append(_entity_name(gmsh, 1, tag))
        sources.append(f"{where}curve {tag} ({gmsh.model.getType(1, tag)})")
    return chain_curves(curves, names, sources)


_DEFAULT_NAMES = re.compile(
    r"^(Open CASCADE STEP translator.*|FACE|EDGE|WIRE|SHELL|SOLID|COMPOUND|COMPSOLID)$"
)


def _entity_name(gmsh, dim: int, tag: int) -> str | None:
    """The entity's own name from the file, else its physical group's name, else None.

    gmsh reports STEP/IGES labels as ``Shapes/<assembly>/<part>``; the last part is the name.
    The product name OpenCASCADE writes by default and IGES's bare entity kinds are not names
    anyone gave, so they are ignored.
    """
    label = gmsh.model.getEntityName(dim, tag).strip()
    if label:
        last = label.rstrip("/").rsplit("/", 1)[-1].strip()
        if last and not _DEFAULT_NAMES.match(last):
            return last
    for group in gmsh.model.getPhysicalGroupsForEntity(dim, tag):
        name = gmsh.model.getPhysicalName(dim, int(group))
        if name:
            return name
    return None


# -- planes -----------------------------------------------------------------------------------


def _size(points: np.ndarray) -> Tolerance:
    """The tolerance of a 3D point cloud, from its bounding-box diagonal."""
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    return Tolerance(diagonal if diagonal > 0 else 1.0)


def _plane_frame(points: np.ndarray, tol: float) -> Projector | None:
    """A rigid map of the plane through ``points`` ((m, 3)) onto 2D, or None if not planar.

    A plane ``z = const`` keeps ``(x, y)``. Any other plane uses the unit normal ``n``
    (sign fixed so that its z, else y, else x component is positive), the in-plane axis
    ``e1`` along the projection of the global x axis (y when the plane is normal to x) and
    ``e2 = n x e1``; 2D coordinates are ``(p . e1, p . e2)``.
    """
    z = points[:, 2]
    if float(np.ptp(z)) <= tol:
        return lambda p: np.asarray(p, dtype=float)[..., :2]
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    normal = vt[2]
    if float(np.abs(centred @ normal).max()) > tol:
        return None
    for k in (2, 1, 0):
        if abs(normal[k]) > 1e-12:
            normal = normal * math.copysign(1.0, normal[k])
            break
    axis = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = axis - np.dot(axis, normal) * normal
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    basis = np.column_stack([e1, e2])
    return lambda p: np.asarray(p, dtype=float)[..., :3] @ basis


def _surface_samples(gmsh, face: int, edge_points: np.ndarray, size: float) -> np.ndarray:
    """Points of the face's surface on a parameter grid, near the face, to check planarity.

    The boundary alone could be planar on a curved face (a dome on a circle). Points far
    outside the face (a surface's parameter range can exceed it) are left out: their
    rounding would swamp the tolerance.
    """
    lo, hi = gmsh.model.getParametrizationBounds(2, face)
    u = np.linspace(lo[0], hi[0], 7)
    v = np.linspace(lo[1], hi[1], 7)
    uv = np.column_stack([np.repeat(u, v.size), np.tile(v, u.size)]).ravel()
    pts = np.asarray(gmsh.model.getValue(2, face, uv.tolist()), dtype=float).reshape(-1, 3)
    low, high = edge_points.min(axis=0) - size, edge_points.max(axis=0) + size
    near = np.all(np.isfinite(pts), axis=1) & np.all((pts >= low) & (pts <= high), axis=1)
    return pts[near]


# -- curves -----------------------------------------------------------------------------------


def _curve_samples(gmsh, tag: int) -> tuple[np.ndarray, np.ndarray]:
    """Native parameters ``(m,)`` and 3D points ``(m, 3)`` evenly spaced in parameter."""
    lo, hi = gmsh.model.getParametrizationBounds(1, tag)
    u = np.linspace(float(lo[0]), float(hi[0]), _SAMPLES)
    return u, _evaluate(gmsh, tag, u)


def _evaluate(gmsh, tag: int, u: np.ndarray) -> np.ndarray:
    return np.asarray(gmsh.model.getValue(1, tag, list(map(float, u))), dtype=float).reshape(-1, 3)


def _curve(
    gmsh, tag: int, samples: tuple[np.ndarray, np.ndarray], project: Projector, tol: Tolerance
) -> Curve:
    """The 2D curve of edge ``tag``, recognised exactly where possible (module docstring)."""
    u, pts3 = samples
    pts = project(pts3)
    p0, p1 = pts[0], pts[-1]
    extent = float(np.ptp(pts, axis=0).max())
    if extent <= tol.merge:
        return LineSegment(p0, p1)  # a degenerate edge: zero length, dropped when chaining
    # Recognition tolerance: IGES writes a full circle as a polynomial B-spline off by about
    # 1e-7 of the part, so the merge tolerance is too tight; the chain tolerance moves the
    # boundary by a negligible amount. Relative to a short edge it stays small enough that end
    # tangents (which decide corners) move by well under the smooth angle.
    exact = min(tol.chain, 1e-4 * extent)
    if _is_straight(pts, exact):
        return LineSegment(p0, p1)
    kind = gmsh.model.getType(1, tag)
    if kind in ("Circle", "Ellipse"):
        found = _trig_fit(u, pts, exact)
        if found is not None:
            return found
    for fit in (_circle_fit, _ellipse_fit):
        found = fit(pts, exact)
        if found is not None:
            return found
    found = _bezier_fit(u, pts, exact)
    if found is not None:
        return found
    return _approximate(gmsh, tag, u[0], u[-1], project, tol.chain)


def _is_straight(pts: np.ndarray, tol: float) -> bool:
    chord = pts[-1] - pts[0]
    length = float(np.hypot(*chord))
    if length <= tol:
        return False
    rel = pts - pts[0]
    off = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / length
    along = rel @ chord / length
    return bool(off.max() <= tol and np.all(np.diff(along) > -tol))


def _snap_sweep(sweep: float, closed: bool) -> float:
    """A closed curve's sweep is exactly +-2 pi, so that ``is_closed`` holds."""
    if closed and abs(abs(sweep) - 2 * math.pi) < 1e-6:
        return math.copysign(2 * math.pi, sweep)
    return sweep


def _sweep_of(angles: np.ndarray) -> float | None:
    """Signed sweep of angles sampled along a curve, or None if they do not run one way."""
    unwrapped = np.unwrap(angles)
    steps = np.diff(unwrapped)
    if not (np.all(steps > 0) or np.all(steps < 0)):
        return None
    return float(unwrapped[-1] - unwrapped[0])


def _trig_fit(u: np.ndarray, pts: np.ndarray, tol: float) -> Curve | None:
    """``p(u) = C + cos(u) A + sin(u) B`` by least squares: gmsh's circles and ellipses."""
    basis = np.column_stack([np.ones_like(u), np.cos(u), np.sin(u)])
    coef, *_ = np.linalg.lstsq(basis, pts, rcond=None)
    if float(np.linalg.norm(basis @ coef - pts, axis=1).max()) > tol:
        return None
    center, a, b = coef
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    if la <= tol or lb <= tol or abs(float(np.dot(a, b))) > tol * max(la, lb):
        return None
    sign = 1.0 if a[0] * b[1] - a[1] * b[0] > 0 else -1.0
    ratio = lb / la
    if abs(ratio - 1.0) <= tol / la:
        ratio = 1.0
    closed = float(np.hypot(*(pts[-1] - pts[0]))) <= tol
    sweep = _snap_sweep(float(u[-1] - u[0]), closed)
    return elliptical_arc(center, a, sign * ratio, float(u[0]), sweep)


def _circle_fit(pts: np.ndarray, tol: float) -> CircularArc | None:
    """An arc through ``pts`` when they all lie on one circle (algebraic fit, then checked)."""
    shift = pts.mean(axis=0)
    p = pts - shift
    design = np.column_stack([2 * p, np.ones(len(p))])
    rhs = (p * p).sum(axis=1)
    (cx, cy, c), *_ = np.linalg.lstsq(design, rhs, rcond=None)
    radius_sq = c + cx * cx + cy * cy
    if not radius_sq > 0:
        return None
    radius = math.sqrt(radius_sq)
    center = np.array([cx, cy]) + shift
    rel = pts - center
    if float(np.abs(np.hypot(rel[:, 0], rel[:, 1]) - radius).max()) > tol:
        return None
    sweep = _sweep_of(np.arctan2(rel[:, 1], rel[:, 0]))
    if sweep is None:
        return None
    closed = float(np.hypot(*(pts[-1] - pts[0]))) <= tol
    start = math.atan2(rel[0, 1], rel[0, 0])
    return CircularArc(center, radius, start, _snap_sweep(sweep, closed))


def _ellipse_fit(pts: np.ndarray, tol: float) -> Curve | None:
    """An elliptical arc through ``pts`` when they lie on one ellipse (conic fit, checked)."""
    shift = pts.mean(axis=0)
    scale = float(np.abs(pts - shift).max())
    x, y = ((pts - shift) / scale).T
    design = np.column_stack([x * x, x * y, y * y, x, y, np.ones_like(x)])
    _, _, vt = np.linalg.svd(design)
    a, b, c, d, e, f = vt[-1]
    disc = 4 * a * c - b * b
    if disc <= 1e-12 * max(a * a + c * c, 1e-300):
        return None  # a parabola, hyperbola or line pair
    # Centre where the gradient vanishes; axes from the quadratic form's eigenvectors.
    center = np.linalg.solve(np.array([[2 * a, b], [b, 2 * c]]), [-d, -e])
    value = f + 0.5 * (d * center[0] + e * center[1])
    evals, evecs = np.linalg.eigh(np.array([[a, b / 2], [b / 2, c]]))
    semi_sq = -value / evals
    if not np.all(semi_sq > 0):
        return None
    semi = np.sqrt(semi_sq) * scale
    order = np.argsort(-semi)  # major axis first
    major_dir = evecs[:, order[0]]
    a_len, b_len = float(semi[order[0]]), float(semi[order[1]])
    minor_dir = np.array([-major_dir[1], major_dir[0]])
    center = center * scale + shift
    rel = pts - center
    uu = np.arctan2((rel @ minor_dir) / b_len, (rel @ major_dir) / a_len)
    on = center + np.outer(np.cos(uu), a_len * major_dir) + np.outer(np.sin(uu), b_len * minor_dir)
    if float(np.linalg.norm(on - pts, axis=1).max()) > tol:
        return None
    sweep = _sweep_of(uu)
    if sweep is None:
        return None
    closed = float(np.hypot(*(pts[-1] - pts[0]))) <= tol
    return elliptical_arc(
        center, a_len * major_dir, b_len / a_len, float(uu[0]), _snap_sweep(sweep, closed)
    )


def _bezier_fit(u: np.ndarray, pts: np.ndarray, tol: float) -> BezierCurve | None:
    """A single Bézier span through ``pts`` in the curve's own parameter, lowest degree first.

    A B-spline without interior knots (gmsh's ``addBSpline`` of up to degree + 1 points, a
    STEP ``BEZIER_CURVE``) is exactly one Bézier; its control points come back exactly.
    """
    s = (u - u[0]) / (u[-1] - u[0])
    for degree in range(2, _MAX_BEZIER_DEGREE + 1):
        k = np.arange(degree + 1)
        binom = np.array([math.comb(degree, i) for i in k], dtype=float)
        bern = binom * s[:, None] ** k * (1.0 - s[:, None]) ** (degree - k)
        # The ends are interpolated exactly; the inner control points by least squares.
        inner = bern[:, 1:-1]
        rhs = pts - np.outer(bern[:, 0], pts[0]) - np.outer(bern[:, -1], pts[-1])
        ctrl, *_ = np.linalg.lstsq(inner, rhs, rcond=None)
        control = np.vstack([pts[0], ctrl, pts[-1]])
        if float(np.linalg.norm(bern @ control - pts, axis=1).max()) <= tol:
            return BezierCurve(control)
    return None


def _approximate(gmsh, tag: int, u0: float, u1: float, project: Projector, tol: float):
    """A cubic B-spline interpolating the edge at evenly spaced native parameters.

    gmsh's API gives no access to an OpenCASCADE B-spline's poles, knots or weights, so a
    free-form edge is approximated: interpolation through points gmsh evaluates, with the end
    tangents gmsh gives (so that a join that is smooth in the file stays smooth), doubling
    the points until the mid-points are within ``tol`` (or the cap is reached). The ends are
    exact. A kink inside one edge (a C0 knot) is rounded off by the approximation.
    """
    from scipy.interpolate import make_interp_spline

    derivative = np.asarray(gmsh.model.getDerivative(1, tag, [u0, u1]), dtype=float)
    # Both plane maps are linear (no translation), so they map tangents as well as points.
    d0, d1 = project(derivative.reshape(2, 3))
    count = 32
    while True:
        u = np.linspace(u0, u1, count + 1)
        spline = make_interp_spline(
            u, project(_evaluate(gmsh, tag, u)), k=3, bc_type=([(1, d0)], [(1, d1)])
        )
        mid = 0.5 * (u[:-1] + u[1:])
        error = float(
            np.linalg.norm(spline(mid) - project(_evaluate(gmsh, tag, mid)), axis=1).max()
        )
        if error <= tol or count + 1 >= _MAX_APPROXIMATION_POINTS:
            return BSplineCurve(3, spline.t, spline.c)
        count *= 2
