"""SVG drawings: paths, basic shapes and groups with transforms, parsed by svgelements.

The document is first checked and normalised on its raw XML (:mod:`.svg_input`: strict
numbers, CSS lengths in user units, bounded ``<use>`` expansion and nesting). Each filled
element then gives the loops of what its fill paints (:mod:`.svg_fill`): every subpath closed
as a renderer closes it, the ``fill-rule`` (``nonzero`` or ``evenodd``, inherited through groups
and CSS) applied, crossing subpaths resolved into simple loops with the exact curves kept.
Across elements, the region is what a renderer shows (:func:`.svg_fill.composed_loops`):
each filled element is painted over the ones before it in document order, with its own fill.
A filled element drawn over another one adds to the region, it is no hole; an element filled
with white (the page's colour) covers what lies below it, which makes holes and notches; an
element with ``fill="none"`` (or a fill made transparent by ``fill-opacity``) is an outline,
and outlines nest with the painted region by the even-odd rule: a closed outline inside it
is a hole, one inside a hole an island, as CAD exports draw a part and its holes as stroked
outlines. A drawing filled only in white (a white part seen by its stroke) is painted. Stroke
widths are not part of the region (one warning names the stroked elements). Unfilled
outlines must close (by ``Z`` or by ending where they start) or join other open pieces.

Regions that meet at isolated points (the two triangles of a bow tie, squares touching at a
corner, a figure-eight subpath, an island touching the hole it lies in) are separate domains
(:func:`.svg_fill.domains_apart`), meshed into one output like any other several regions of a
file. A hole that meets its own region's outer loop or another of its holes at a point
pinches the region: that is an input error naming the point, as touching loops are
(:func:`~quadblock.geometry.build.check_meshable`).

What is read, and how:

* ``<path>`` with every command (``M L H V C S Q T A Z``, absolute and relative); each subpath
  is one outline, closed by a straight line when filled.
* ``<rect>`` (rounded corners become arcs), ``<circle>`` and ``<ellipse>`` (one closed curve
  each), ``<polygon>``, and ``<polyline>`` when it ends where it starts.
* ``<line>`` elements and other open pieces are joined end to end when they close a loop
  together; a ``<line>`` that touches no other open piece is a decoration and is ignored.
* ``<text>``, ``<image>`` and the content of ``<defs>`` and ``<clipPath>`` are not geometry.

Curves keep their identity: a line is a :class:`~quadblock.geometry.curves.LineSegment`, a
quadratic or cubic Bézier a :class:`~quadblock.geometry.curves.BezierCurve`, an arc a
:class:`~quadblock.geometry.curves.CircularArc` when it is circular after all transforms and an
:class:`~quadblock.geometry.curves.EllipticalArc` otherwise.

Coordinates are the user units of the root ``<svg>`` element, the numbers written in the file:
the scaling of its ``viewBox`` to ``width`` and ``height`` (and any transform on the root
element) is undone. The y axis is turned up, mirrored within the viewBox
(``y -> y_min + y_max - y``; ``-y`` without a viewBox), so that the drawing keeps its look and
its place in mathematical axes. Each curve's patch name is the ``id`` of its element, or
its ``class`` when
it has no id.
"""

from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from xml.etree.ElementTree import ParseError

import numpy as np
from svgelements import (
    SVG,
    Arc,
    Circle,
    Close,
    CubicBezier,
    Ellipse,
    Line,
    Matrix,
    Move,
    QuadraticBezier,
    Shape,
)

from quadblock.errors import InvalidGeometryError, QuadblockWarning, ReadError, format_point
from quadblock.geometry.build import Limits
from quadblock.geometry.chaining import chain_curves
from quadblock.geometry.curves import BezierCurve, Curve, LineSegment, elliptical_arc
from quadblock.geometry.domain import Domain, Loop
from quadblock.readers.svg_fill import (
    FILL_RULES,
    Fill,
    closed_as_rendered,
    composed_loops,
    domains_apart,
    painted_loops,
)
from quadblock.readers.svg_input import prepared_svg
from quadblock.tolerance import Tolerance

_TAU = 2.0 * math.pi


@dataclass(frozen=True)
class _Affine:
    """``p -> linear @ p + offset``: from svgelements' canvas to the reader's math axes."""

    linear: np.ndarray
    offset: np.ndarray

    def point(self, p) -> np.ndarray:
        return self.linear @ np.array([float(p[0]), float(p[1])]) + self.offset

    def vector(self, v) -> np.ndarray:
        return self.linear @ np.asarray(v, dtype=float)


@dataclass
class _Piece:
    """One subpath (or a whole basic shape) of one element, already in math axes."""

    curves: list[Curve]
    name: str | None
    label: str
    tag: str
    closed: bool
    #: The element's paint: None when it has no fill, else its fill rule.
    fill_rule: str | None = None
    #: Index of the element in the document: the subpaths a fill rule combines.
    element: int = 0
    #: The element is filled with white, the page's colour: it covers what lies below.
    erases: bool = False

    @property
    def start(self) -> np.ndarray:
        return self.curves[0].start

    @property
    def end(self) -> np.ndarray:
        return self.curves[-1].end


def _parse(path: Path, limits: Limits) -> SVG:
    source = prepared_svg(path, limits)
    try:
        # on_error="raise": a renderer draws a path up to a bad token, but a silently
        # truncated outline would be meshed as if it were the intended one.
        document = SVG.parse(io.BytesIO(source), reify=True, on_error="raise")
    except OSError as exc:
        raise ReadError(f"{path}: cannot be opened ({exc.strerror or exc})") from exc
    except ParseError as exc:
        raise ReadError(f"{path}: not a readable SVG ({_one_line(exc) or 'bad XML'})") from exc
    except (ValueError, TypeError, IndexError, KeyError, ZeroDivisionError) as exc:
        detail = _one_line(exc)
        reason = f"malformed element data: {detail}" if detail else "malformed element data"
        raise ReadError(f"{path}: not a readable SVG ({reason})") from exc
    if not isinstance(document, SVG):
        tag = getattr(document, "values", {}).get("tag", "?") if document is not None else None
        what = f"the root element is <{tag}>, not <svg>" if tag else "no <svg> element"
        raise ReadError(f"{path}: not a readable SVG ({what})")
    return document


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _to_math(document: SVG, path: Path) -> _Affine:
    """Undo the root's viewBox scaling (and root transform), then turn the y axis up."""
    root = document.values.get("transform", "") or ""
    try:
        viewport = document.viewbox_transform if document.viewbox is not None else ""
        m = Matrix(f"{root} {viewport}".strip())
        # svgelements maps (x, y) to (a x + c y + e, b x + d y + f).
        forward = np.array([[m.a, m.c, m.e], [m.b, m.d, m.f], [0.0, 0.0, 1.0]])
        inverse = np.linalg.inv(forward)
    except (ZeroDivisionError, np.linalg.LinAlgError) as exc:
        # SVG: a viewport of zero size disables rendering of the whole document.
        raise InvalidGeometryError(
            f"{path}: no closed shape found (the root <svg> has a zero-size viewBox,"
            " width, height or transform)"
        ) from exc
    # Mirror within the viewBox (y -> y_min + y_max - y) so that the drawing keeps its place.
    if document.viewbox is not None:
        mirror_at = 2.0 * float(document.viewbox.y) + float(document.viewbox.height)
    else:
        mirror_at = 0.0
    flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, mirror_at], [0.0, 0.0, 1.0]])
    total = flip @ inverse
    return _Affine(total[:2, :2], total[:2, 2])


def _xy(p) -> np.ndarray:
    return np.array([float(p[0]), float(p[1])])


def _ellipse_frame(seg: Arc):
    """Centre, conjugate semi-diameters and parameter sweep of an svgelements arc.

    svgelements keeps ``prx`` and ``pry``, the points at parameter 0 and pi/2, through every
    affine transform, so ``center + cos t (prx - center) + sin t (pry - center)`` stays exact
    under skew as well; its own angles assume perpendicular axes and are not used. It negates
    ``sweep`` at each mirroring transform, which the sign of ``det[P Q]`` undoes.

    Returns ``None`` for a degenerate arc (zero radius, or flattened by a transform).
    """
    if seg.center is None or seg.prx is None or seg.pry is None or not seg.sweep:
        return None
    center = _xy(seg.center)
    p = _xy(seg.prx) - center
    q = _xy(seg.pry) - center
    det = p[0] * q[1] - p[1] * q[0]
    if not abs(det) > 1e-12 * (p @ p + q @ q):
        return None
    return center, p, q, float(seg.sweep) * math.copysign(1.0, det)


def _arc_curve(seg: Arc, to_math: _Affine) -> Curve | None:
    """The arc as a CircularArc or EllipticalArc in math axes (a line when degenerate)."""
    start, end = to_math.point(seg.start), to_math.point(seg.end)
    frame = _ellipse_frame(seg)
    if frame is None:
        # The SVG rule for an arc with a zero radius: a straight line to its end point.
        return None if np.array_equal(start, end) else LineSegment(start, end)
    center, p, q, t_sweep = frame
    center, p, q = to_math.point(center), to_math.vector(p), to_math.vector(q)
    frame_inv = np.linalg.inv(np.column_stack([p, q]))
    cs0, cs1 = frame_inv @ (start - center), frame_inv @ (end - center)
    t0, t1 = math.atan2(cs0[1], cs0[0]), math.atan2(cs1[1], cs1[0])
    # Trust the sweep's turn count and direction, take its exact value from the end point.
    residual = (t1 - t0 - t_sweep + math.pi) % _TAU - math.pi
    return _conjugate_arc(center, p, q, t0, t_sweep + residual)


def _conjugate_arc(center, p, q, t0: float, sweep: float) -> Curve:
    """``center + cos t p + sin t q`` for ``t`` from ``t0`` over ``sweep``, on principal axes.

    ``p`` and ``q`` are conjugate semi-diameters (the images of perpendicular radii under an
    affine map). The parameter shift ``u0`` that makes them perpendicular gives the major axis
    first; :func:`elliptical_arc` returns a CircularArc when both axes are equal.
    """
    u0 = 0.5 * math.atan2(2.0 * (p @ q), p @ p - q @ q)
    major = math.cos(u0) * p + math.sin(u0) * q
    minor = -math.sin(u0) * p + math.cos(u0) * q
    ratio = (major[0] * minor[1] - major[1] * minor[0]) / (major @ major)
    return elliptical_arc(center, major, ratio, t0 - u0, sweep)


def _curve(seg, to_math: _Affine) -> Curve | None:
    if isinstance(seg, Line):
        return LineSegment(to_math.point(seg.start), to_math.point(seg.end))
    if isinstance(seg, QuadraticBezier):
        points = (seg.start, seg.control, seg.end)
        return BezierCurve(np.array([to_math.point(p) for p in points]))
    if isinstance(seg, CubicBezier):
        points = (seg.start, seg.control1, seg.control2, seg.end)
        return BezierCurve(np.array([to_math.point(p) for p in points]))
    if isinstance(seg, Arc):
        return _arc_curve(seg, to_math)
    raise InvalidGeometryError(f"has an unknown path segment {type(seg).__name__}")


def _subpaths(element: Shape, to_math: _Affine) -> list[tuple[list[Curve], bool]]:
    """Split an element's segments into ``(curves, closed_by_z)`` subpaths."""
    found: list[tuple[list[Curve], bool]] = []
    current: list[Curve] = []

    def flush(closed: bool) -> None:
        nonlocal current
        if current:
            found.append((current, closed))
        current = []

    for seg in element.segments(transformed=True):
        if isinstance(seg, Move):
            flush(False)
            continue
        if seg.start is None:
            raise InvalidGeometryError("does not start with a move-to (M)")
        if isinstance(seg, Close):
            start, end = to_math.point(seg.start), to_math.point(seg.end)
            if current and not np.array_equal(start, end):
                current.append(LineSegment(start, end))
            # Drawing after Z without a move-to starts a new subpath at the closed one's start;
            # svgelements gives the next segment that start point.
            flush(True)
            continue
        curve = _curve(seg, to_math)
        if curve is not None:
            current.append(curve)
    flush(False)
    return found


def _full_ellipse(element: Circle | Ellipse, to_math: _Affine) -> list[tuple[list[Curve], bool]]:
    """A <circle> or <ellipse> as one closed curve.

    Built from the element's own centre, radii and transform: svgelements draws these shapes
    as four arcs whose axes it places wrongly under a skew or a general matrix.
    """
    m = element.transform
    linear = to_math.linear @ np.array([[m.a, m.c], [m.b, m.d]], dtype=float)
    placed = _Affine(linear, to_math.linear @ np.array([m.e, m.f], dtype=float) + to_math.offset)
    center = placed.point((element.cx, element.cy))
    p, q = placed.vector((float(element.rx), 0.0)), placed.vector((0.0, float(element.ry)))
    if not abs(p[0] * q[1] - p[1] * q[0]) > 1e-12 * (p @ p + q @ q):
        raise InvalidGeometryError(f"has zero area near {format_point(center)}")
    return [([_conjugate_arc(center, p, q, 0.0, _TAU)], True)]


def _pieces(document: SVG, to_math: _Affine, path: Path) -> list[_Piece]:
    pieces: list[_Piece] = []
    counts: dict[str, int] = {}
    counts_seen: list[str] = []
    stroked: list[str] = []
    for element in document.elements():
        if not isinstance(element, Shape):
            continue  # groups, <text>, <image>, <title>: not boundary geometry
        tag = str(element.values.get("tag") or type(element).__name__.lower())
        counts[tag] = counts.get(tag, 0) + 1
        element_id = element.values.get("id") or None
        css_class = (element.values.get("class") or "").strip() or None
        name = element_id or css_class
        label = f"{tag} '{element_id}'" if element_id else f"<{tag}> {counts[tag]}"
        try:
            if isinstance(element, Circle | Ellipse):
                subpaths = _full_ellipse(element, to_math)
            else:
                subpaths = _subpaths(element, to_math)
        except InvalidGeometryError as exc:
            raise InvalidGeometryError(f"{path}: {label} {exc}") from exc
        except (np.linalg.LinAlgError, ValueError, ZeroDivisionError, OverflowError) as exc:
            raise InvalidGeometryError(f"{path}: {label} has non-finite coordinates") from exc
        rule, erases = _fill_rule(element), _white(element)
        for k, (curves, closed) in enumerate(subpaths):
            where = label if len(subpaths) == 1 else f"{label} subpath {k + 1}"
            for curve in curves:
                if not np.all(np.isfinite(curve.point(np.linspace(0.0, 1.0, 5)))):
                    raise InvalidGeometryError(f"{path}: {where} has non-finite coordinates")
            pieces.append(_Piece(curves, name, where, tag, closed, rule, len(counts_seen), erases))
        counts_seen.append(label)
        if _has_stroke(element):
            stroked.append(label)
    if stroked:
        warnings.warn(
            f"{path}: {len(stroked)} element(s) have a stroke (first {stroked[0]}); a stroke's"
            " width is not part of the region, only the fill and the outlines are read",
            QuadblockWarning,
            stacklevel=3,
        )
    return pieces


def _fill_rule(element: Shape) -> str | None:
    """``"nonzero"`` or ``"evenodd"`` as inherited through groups and CSS; None: no fill
    (``fill="none"``, or a fill made fully transparent by ``fill-opacity``)."""
    fill = element.fill
    if fill is None or fill.value is None or fill.alpha == 0:
        return None
    rule = str(element.values.get("fill-rule") or "nonzero").strip().lower()
    return rule if rule in FILL_RULES else "nonzero"


def _white(element: Shape) -> bool:
    fill = element.fill
    white = fill is not None and fill.value is not None and fill.red == fill.green == fill.blue
    return white and fill.red == 255


def _has_stroke(element: Shape) -> bool:
    stroke = element.stroke
    width = element.stroke_width
    return stroke is not None and stroke.value is not None and bool(width) and float(width) > 0


def _free_pieces(loose: list[_Piece], radius: float) -> list[bool]:
    """For each open piece: True when neither of its ends meets an end of another piece."""
    if not loose:
        return []
    from scipy.spatial import cKDTree

    ends = np.array([[piece.start, piece.end] for piece in loose]).reshape(-1, 2)
    tree = cKDTree(ends)
    free = []
    for i in range(len(loose)):
        hits = tree.query_ball_point(ends[2 * i : 2 * i + 2], radius)
        free.append(all(k // 2 == i for near in hits for k in near))
    return free


def _chained_label(sources: list[str]) -> str:
    unique = list(dict.fromkeys(sources))
    if len(unique) == 1:
        return unique[0]
    if len(unique) <= 3:
        return "loop of " + ", ".join(unique)
    return f"loop of {', '.join(unique[:2])} and {len(unique) - 2} more"


def _filled_loops(pieces: list[_Piece], tol: Tolerance) -> list[Loop]:
    """The loops bounding what the filled elements show, painted one over another in
    document order (svg_fill): each element's own subpaths combine by its fill rule."""
    by_element: dict[int, list[_Piece]] = {}
    for piece in pieces:
        by_element.setdefault(piece.element, []).append(piece)
    # A drawing filled only in white (a part drawn white on white, by its stroke) is painted.
    all_white = all(piece.erases for piece in pieces)
    fills: list[Fill] = []
    for group in by_element.values():
        closed = [
            Loop(
                tuple(curves := closed_as_rendered(piece.curves, tol.snap)),
                (group[0].name,) * len(curves),
                piece.label,
            )
            for piece in group
        ]
        element = group[0].label.removesuffix(" subpath 1")
        painted = painted_loops(closed, group[0].fill_rule, tol, element)
        if not painted and len(by_element) == 1:
            # The one filled element paints nothing: say so rather than "no closed shape".
            raise InvalidGeometryError(f"{element} has zero area (its fill paints nothing)")
        fills.append(Fill(painted, group[0].erases and not all_white, element))
    return composed_loops(fills, tol)


def _loops(pieces: list[_Piece], tol: Tolerance, path: Path) -> list[Loop]:
    radius = max(tol.chain, tol.merge)
    loops: list[Loop] = []
    loose: list[_Piece] = []
    pieces = [p for p in pieces if sum(c.length for c in p.curves) > tol.merge]  # dots: no paint
    filled = [p for p in pieces if p.fill_rule is not None and p.tag != "line"]
    loops.extend(_filled_loops(filled, tol))
    for piece in pieces:
        if piece.fill_rule is not None and piece.tag != "line":
            continue
        if piece.closed or float(np.hypot(*(piece.end - piece.start))) <= radius:
            loops.append(Loop(tuple(piece.curves), (piece.name,) * len(piece.curves), piece.label))
        else:
            loose.append(piece)
    # Open pieces join when their ends meet; a <line> meeting no other piece is a decoration.
    kept: list[_Piece] = []
    for piece, free in zip(loose, _free_pieces(loose, radius), strict=True):
        if free and piece.tag == "line":
            continue
        if free:
            raise InvalidGeometryError(
                f"{path}: {piece.label} is not closed: it starts at {format_point(piece.start)}"
                f" and ends at {format_point(piece.end)}"
            )
        kept.append(piece)
    curves = [c for piece in kept for c in piece.curves]
    owners = [piece for piece in kept for _ in piece.curves]
    # chain_curves carries the names through; an index names each curve's owner piece.
    try:
        chained = chain_curves(
            curves, [str(k) for k in range(len(curves))], [p.label for p in owners], tol
        )
    except InvalidGeometryError as exc:
        raise InvalidGeometryError(f"{path}: {exc}") from exc
    for loop in chained:
        members = [owners[int(k)] for k in loop.names]
        loops.append(
            Loop(
                loop.curves,
                tuple(m.name for m in members),
                _chained_label([m.label for m in members]),
            )
        )
    return loops


def read_svg(path: Path, *, limits: Limits | None = None) -> list[Domain]:
    """Read every region drawn in an SVG file.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    list of Domain
        One per region, largest first: what the filled elements show, painted in document
        order, with the unfilled outlines nested in it by the even-odd rule; regions that
        meet at points are separate domains.

    Raises
    ------
    ReadError
        The file is not well-formed XML, not an SVG document, or has malformed element data.
    InvalidGeometryError
        No closed shape, an outline that is not closed, non-finite coordinates, outlines that
        cross themselves or each other, or a hole that meets its region's outer loop or
        another hole at a point; the message names the element and the place.
    """
    path = Path(path)
    document = _parse(path, limits or Limits())
    pieces = _pieces(document, _to_math(document, path), path)
    if not pieces:
        raise InvalidGeometryError(f"{path}: no closed shape found")
    points = np.concatenate(
        [c.point(np.linspace(0.0, 1.0, 9)) for piece in pieces for c in piece.curves]
    )
    loops = _loops(pieces, Tolerance.for_points(points), path)
    if not loops:
        raise InvalidGeometryError(f"{path}: no closed shape found")
    try:
        return domains_apart(loops, name=path.stem)
    except InvalidGeometryError as exc:
        raise InvalidGeometryError(f"{path}: {exc}") from exc
