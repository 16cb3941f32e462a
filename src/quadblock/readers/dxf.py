"""DXF drawings, read with ezdxf.

The boundary is read from the entities of modelspace; paper space and layouts are not looked
at. Coordinates are taken as they are (``$INSUNITS`` is not applied), projected on the XY
plane; an entity that does not lie in a plane parallel to XY cannot be used.

======================  =====================================================================
entity                  becomes
======================  =====================================================================
LINE                    :class:`~quadblock.geometry.curves.LineSegment`
ARC, CIRCLE             :class:`~quadblock.geometry.curves.CircularArc` (OCS respected: an
                        extrusion of (0, 0, -1) mirrors the entity)
LWPOLYLINE, POLYLINE    line segments, and a CircularArc for every bulge (2D polylines in
                        their OCS; 3D polylines only when flat)
SPLINE                  :class:`~quadblock.geometry.curves.BSplineCurve` with the entity's
                        degree, knots, control points and weights; a SPLINE given only by fit
                        points gets the control points a CAD program would compute
ELLIPSE                 :func:`~quadblock.geometry.curves.elliptical_arc` (a CircularArc when
                        the axes are equal)
INSERT, MINSERT         the block's entities, placed where the reference puts them,
                        recursively; entities on layer ``0`` take the layer of the reference
======================  =====================================================================

Every curve is named after its entity's layer (the patch name); ``layers=`` reads only some
layers. Closed entities (CIRCLE, closed polylines and splines, full ellipses) are loops by
themselves; all other curves are chained end to end into loops
(:func:`~quadblock.geometry.chaining.chain_loops`), ends closer than ``snap`` times the drawing's
diagonal (:data:`~quadblock.tolerance.SNAP_RELATIVE` by default) joined and the gap bridged.
Loops are then grouped into domains by nesting.

What bounds no region is left out when something else does, with one warning line for the
curves in no closed loop (construction lines, open chains) and one for the entities that
cannot bound a region (faces, meshes, solids, curves out of the XY plane), naming how many and
their layers; a drawing with no closed loop keeps the error, naming the nearest free end and
the gap. HATCH (and MPOLYGON) boundary paths become loops when no other entity closes one (a
hatch usually fills an outline drawn as well). Annotation (text, dimensions, leaders, points,
images, viewports) and infinite construction lines (XLINE, RAY) are ignored. Block references
are expanded up to ``max_expansion`` entities and ``max_depth`` levels; ezdxf's log lines are
kept off stderr.
"""

from __future__ import annotations

import gc
import logging
import math
import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import ezdxf
import numpy as np
from ezdxf import recover
from ezdxf.lldxf.const import DXFError, DXFStructureError
from ezdxf.math import arc_angle_span_deg, bulge_to_arc, ellipse_param_span

from quadblock.errors import (
    InvalidGeometryError,
    QuadblockWarning,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.geometry.build import (
    HUGE,
    Limits,
    check_curve,
    domains_from_loops,
    endpoints,
    tolerance_of_curves,
)
from quadblock.geometry.chaining import Chaining, chain_loops, curve_lengths
from quadblock.geometry.curves import BSplineCurve, CircularArc, Curve, LineSegment, elliptical_arc
from quadblock.geometry.domain import Domain, Loop
from quadblock.tolerance import MERGE_RELATIVE, SNAP_RELATIVE

#: Entities that are not geometry of the part (annotation, fills, construction aids).
IGNORED = frozenset(
    {
        "ACAD_TABLE",
        "ARC_DIMENSION",
        "ATTDEF",
        "ATTRIB",
        "DGNUNDERLAY",
        "DIMENSION",
        "DWFUNDERLAY",
        "IMAGE",
        "LARGE_RADIAL_DIMENSION",
        "LEADER",
        "LIGHT",
        "MLEADER",
        "MTEXT",
        "MULTILEADER",
        "OLE2FRAME",
        "PDFUNDERLAY",
        "POINT",
        "RAY",
        "SHAPE",
        "TEXT",
        "TOLERANCE",
        "VIEWPORT",
        "WIPEOUT",
        "XLINE",
    }
)

#: Why the geometry entities quadblock knows but cannot use are refused.
_REFUSED = {
    "3DFACE": "a 3D face is a surface, not a boundary curve",
    "SOLID": "a filled 2D solid is an area, not a boundary curve; draw its outline",
    "TRACE": "a filled trace is an area, not a boundary curve; draw its outline",
    "MESH": "a mesh is a surface, not a boundary curve",
    "3DSOLID": "ACIS solid data cannot be read",
    "BODY": "ACIS body data cannot be read",
    "REGION": "ACIS region data cannot be read; explode the region into curves",
    "SURFACE": "ACIS surface data cannot be read",
    "EXTRUDEDSURFACE": "ACIS surface data cannot be read",
    "LOFTEDSURFACE": "ACIS surface data cannot be read",
    "REVOLVEDSURFACE": "ACIS surface data cannot be read",
    "SWEPTSURFACE": "ACIS surface data cannot be read",
    "PLANESURFACE": "ACIS surface data cannot be read",
    "HELIX": "a helix is not a planar curve",
    "MLINE": "explode the multiline into lines first",
    "ACAD_PROXY_ENTITY": "a proxy of another application's object; explode it in that program",
}

# Extrusion vectors from transformed blocks carry rounding noise of this order.
_EXTRUSION_TOL = 1e-9
# A 2D or 3D POLYLINE vertex with this flag is a spline frame control point, not on the curve.
_VTX_SPLINE_FRAME_CONTROL_POINT = 16


class _Unusable(Exception):
    """An entity that is geometry but cannot become a boundary curve (the reason why)."""


@dataclass
class _Drawing:
    """What the walk over modelspace collects."""

    #: (curve, layer, source) of the curves to chain; a LINE's curve is None until
    #: :meth:`made_lines` makes all lines at once from ``line_ends``, and its source may be
    #: ``(entity, context)``, described when needed (:class:`_Sources`).
    loose: list[tuple[Curve | None, str, object]] = field(default_factory=list)
    #: (x0, y0, x1, y1) of each LINE, in the order of its slot in ``loose``.
    line_ends: list[tuple[float, float, float, float]] = field(default_factory=list)
    line_slots: list[int] = field(default_factory=list)
    loops: list[Loop] = field(default_factory=list)
    #: (curves of one boundary path, layer, source)
    hatches: list[tuple[list[Curve], str, str]] = field(default_factory=list)
    #: (the error that refuses the entity, its layer)
    unusable: list[tuple[UnsupportedEntityError, str]] = field(default_factory=list)
    layers_seen: set[str] = field(default_factory=set)
    layers_all: set[str] = field(default_factory=set)

    def made_lines(self) -> np.ndarray:
        """Put the LINEs' segments in their slots of ``loose``, made in one call; the
        :func:`~quadblock.geometry.chaining.curve_ends` of ``loose``, the lines' read from
        the numbers they were made of."""
        lines = np.array(self.line_ends, dtype=float).reshape(-1, 2, 2)
        segments = LineSegment.many(lines[:, 0], lines[:, 1])
        for slot, segment in zip(self.line_slots, segments, strict=True):
            _, layer, source = self.loose[slot]
            self.loose[slot] = (segment, layer, source)
        ends = np.empty((len(self.loose), 2, 2))
        ends[self.line_slots] = lines
        others = set(range(len(self.loose))) - set(self.line_slots)
        for i in sorted(others):
            curve = self.loose[i][0]
            assert curve is not None
            ends[i] = endpoints(curve)
        self.line_ends, self.line_slots = [], []
        return ends


def _fmt(values) -> str:
    return "(" + ", ".join(f"{float(v):.4g}" for v in values) + ")"


def _flat(points: np.ndarray) -> bool:
    """True when 3D ``points`` ((m, 3) float) lie in one plane parallel to XY."""
    extent = float(np.linalg.norm(np.ptp(points, axis=0)))
    scale = float(np.abs(points).max(initial=0.0))
    # Relative to the entity itself, plus rounding noise of the absolute coordinates.
    return float(np.ptp(points[:, 2])) <= MERGE_RELATIVE * extent + 1e-12 * scale


def _require_flat(points, what: str) -> np.ndarray:
    pts = np.asarray([tuple(p) for p in points], dtype=float).reshape(-1, 3)
    if len(pts) == 0:
        return pts[:, :2]
    if not np.all(np.isfinite(pts)):
        raise _Unusable(f"non-finite {what}")
    if not _flat(pts):
        z = pts[:, 2]
        raise _Unusable(
            f"its {what} are not in one XY plane: z from {z.min():.4g} to {z.max():.4g}"
        )
    return pts[:, :2]


def _extrusion_sign(entity) -> float:
    """+1 or -1: the sign of the entity's extrusion, which must be along the Z axis.

    Only an extrusion along +Z or -Z keeps an OCS entity in a plane parallel to XY.
    """
    extrusion = entity.dxf.get("extrusion", (0.0, 0.0, 1.0))
    ez = np.asarray(tuple(extrusion), dtype=float)
    norm = float(np.linalg.norm(ez))
    if norm == 0 or not np.isfinite(norm):
        raise _Unusable(f"invalid extrusion {_fmt(ez)}")
    if abs(ez[0]) > _EXTRUSION_TOL * norm or abs(ez[1]) > _EXTRUSION_TOL * norm:
        raise _Unusable(f"its plane (extrusion {_fmt(ez / norm)}) is not parallel to XY")
    return 1.0 if ez[2] > 0 else -1.0


_Z = (0.0, 0.0, 1.0)
_IDENTITY = np.eye(2)
_IDENTITY.setflags(write=False)


def _ocs_matrix(entity) -> np.ndarray:
    """The 2x2 map from the entity's OCS x, y to WCS x, y: the identity or a mirror in x.

    With the extrusion along -Z the arbitrary axis algorithm makes OCS x the WCS -x axis.
    """
    if _extrusion_sign(entity) > 0 and tuple(entity.dxf.get("extrusion", _Z)) == _Z:
        return _IDENTITY  # the usual case, without building the OCS
    ocs = entity.ocs()
    ux, uy = ocs.ux, ocs.uy
    return np.array([[ux.x, uy.x], [ux.y, uy.y]], dtype=float)


def _arc(matrix: np.ndarray, center, radius: float, start: float, sweep: float) -> CircularArc:
    """A circular arc given in OCS (counter-clockwise there when ``sweep > 0``), in WCS."""
    c = matrix @ np.asarray(center, dtype=float)[:2]
    direction = matrix @ np.array([math.cos(start), math.sin(start)])
    # A mirror (determinant -1) turns a counter-clockwise sweep clockwise.
    det = math.copysign(1.0, matrix[0, 0] * matrix[1, 1] - matrix[0, 1] * matrix[1, 0])
    return CircularArc(c, radius, math.atan2(direction[1], direction[0]), det * sweep)


def _line(entity) -> tuple[float, float, float, float]:
    """``(x0, y0, x1, y1)`` of a LINE (its segment is made with all others at the end)."""
    start, end = entity.dxf.start, entity.dxf.end
    if start.z == end.z and math.isfinite(start.x + start.y + end.x + end.y + end.z):
        # The common case (a line in a plane z = const), without numpy's per-call overhead.
        return start.x, start.y, end.x, end.y
    pts = _require_flat([start, end], "end points")
    return float(pts[0, 0]), float(pts[0, 1]), float(pts[1, 0]), float(pts[1, 1])


def _positive_radius(entity) -> float:
    radius = float(entity.dxf.radius)
    if not (math.isfinite(radius) and radius > 0):
        raise _Unusable(f"radius {radius:g}")
    return radius


def _circle(entity) -> tuple[list[Curve], bool]:
    matrix = _ocs_matrix(entity)
    radius = _positive_radius(entity)
    center = entity.dxf.center
    return [_arc(matrix, (center.x, center.y), radius, 0.0, 2 * math.pi)], True


def _arc_entity(entity) -> tuple[list[Curve], bool]:
    matrix = _ocs_matrix(entity)
    radius = _positive_radius(entity)
    start, end = float(entity.dxf.start_angle), float(entity.dxf.end_angle)
    span = arc_angle_span_deg(start, end)
    if span == 0:
        # Equal start and end angles: a degenerate arc of zero length, nothing to bound.
        return [], False
    center = entity.dxf.center
    curve = _arc(matrix, (center.x, center.y), radius, math.radians(start), math.radians(span))
    return [curve], curve.is_closed


def _ellipse(entity) -> tuple[list[Curve], bool]:
    # ELLIPSE is a WCS entity (ezdxf gives it no OCS): the extrusion only orients the minor
    # axis, which is (extrusion x major) scaled by the ratio.
    mirrored = _extrusion_sign(entity) < 0
    center = np.asarray(tuple(entity.dxf.center), dtype=float)[:2]
    major3 = np.asarray(tuple(entity.dxf.major_axis), dtype=float)
    major = major3[:2]
    ratio = float(entity.dxf.ratio)
    if not np.all(np.isfinite(center)):
        raise _Unusable(f"center {_fmt(center)}")
    if not (np.all(np.isfinite(major3)) and np.hypot(*major) > 0):
        raise _Unusable(f"major axis {_fmt(major3)}")
    if abs(major3[2]) > MERGE_RELATIVE * float(np.linalg.norm(major3)):
        raise _Unusable(f"its major axis {_fmt(major3)} is not parallel to XY")
    if not (math.isfinite(ratio) and ratio > 0):
        raise _Unusable(f"axis ratio {ratio:g}")
    start = float(entity.dxf.start_param)
    span = ellipse_param_span(start, float(entity.dxf.end_param))
    if span == 0:
        return [], False
    if mirrored:
        # With extrusion -Z the minor axis is (-Z) x major = -rot90(major): the same points
        # are reached with the parameter negated and the usual minor axis rot90(major).
        curve = elliptical_arc(center, major, ratio, -start, -span)
    else:
        curve = elliptical_arc(center, major, ratio, start, span)
    return [curve], curve.is_closed


def _bulge_curves(matrix: np.ndarray, vertices: list[tuple[float, float, float]], closed: bool):
    """Segments of a 2D polyline given by OCS ``(x, y, bulge)`` vertices, in WCS."""
    curves: list[Curve] = []
    count = len(vertices)
    for i in range(count if closed else count - 1):
        x0, y0, bulge = vertices[i]
        x1, y1, _ = vertices[(i + 1) % count]
        if (x0, y0) == (x1, y1):
            # A repeated vertex: no segment (and bulge_to_arc would divide by zero).
            continue
        if bulge == 0:
            p0 = matrix @ np.array([x0, y0])
            p1 = matrix @ np.array([x1, y1])
            curves.append(LineSegment(p0, p1))
            continue
        center, _, _, radius = bulge_to_arc((x0, y0), (x1, y1), bulge)
        start = math.atan2(y0 - center.y, x0 - center.x)
        # The included angle of a bulge is 4 atan(bulge), positive counter-clockwise.
        curves.append(_arc(matrix, (center.x, center.y), radius, start, 4.0 * math.atan(bulge)))
    return curves


def _lwpolyline(entity) -> tuple[list[Curve], bool]:
    matrix = _ocs_matrix(entity)
    vertices = [(float(x), float(y), float(b)) for x, y, b in entity.get_points("xyb")]
    if not np.all(np.isfinite(np.asarray(vertices, dtype=float))):
        raise _Unusable("non-finite vertices")
    closed = bool(entity.closed)
    curves = _bulge_curves(matrix, vertices, closed)
    return curves, closed and bool(curves)


def _polyline(entity) -> tuple[list[Curve], bool]:
    if entity.is_polygon_mesh or entity.is_poly_face_mesh:
        raise _Unusable("a polygon or polyface mesh is a surface, not a boundary curve")
    closed = bool(entity.is_closed)
    # Frame control points of a spline-fit polyline steer the fit but are not on the curve.
    vertices = [v for v in entity.vertices if not v.dxf.flags & _VTX_SPLINE_FRAME_CONTROL_POINT]
    if entity.is_2d_polyline:
        matrix = _ocs_matrix(entity)
        data = [
            (float(v.dxf.location[0]), float(v.dxf.location[1]), float(v.dxf.get("bulge", 0.0)))
            for v in vertices
        ]
        if not np.all(np.isfinite(np.asarray(data, dtype=float))):
            raise _Unusable("non-finite vertices")
        curves = _bulge_curves(matrix, data, closed)
        return curves, closed and bool(curves)
    pts = _require_flat([v.dxf.location for v in vertices], "vertices")
    count = len(pts)
    curves = [
        LineSegment(pts[i], pts[(i + 1) % count])
        for i in range(count if closed else count - 1)
        if not np.array_equal(pts[i], pts[(i + 1) % count])
    ]
    return curves, closed and bool(curves)


def _spline(entity) -> tuple[list[Curve], bool]:
    if entity.control_point_count() == 0 and entity.fit_point_count() == 0:
        raise _Unusable("it has neither control points nor fit points")
    try:
        # Control points as given, or those a CAD program computes from the fit points.
        tool = entity.construction_tool()
    except (ValueError, ArithmeticError) as exc:
        raise _Unusable(_reason(exc)) from exc
    points = _require_flat(tool.control_points, "control points")
    weights = np.asarray(tool.weights(), dtype=float) if tool.is_rational else None
    if weights is not None and not (np.all(np.isfinite(weights)) and np.all(weights > 0)):
        raise _Unusable("its weights must be positive")
    knots = np.asarray(tool.knots(), dtype=float)
    try:
        curve = BSplineCurve(tool.degree, knots, points, weights)
    except ValueError as exc:
        raise _Unusable(_reason(exc)) from exc
    return [curve], bool(entity.closed)


def _hatch_paths(entity) -> list[list[Curve]]:
    """The boundary paths of a HATCH or MPOLYGON as curves in WCS x, y (one list per path).

    Polyline paths keep their bulges as arcs; edge paths give lines, arcs, elliptical arcs
    and B-splines. ezdxf turns clockwise arc and ellipse edges counter-clockwise on loading,
    so every edge sweeps positively in the entity's OCS; chaining orders them.
    """
    matrix = _ocs_matrix(entity)
    paths = []
    for boundary in entity.paths:
        if hasattr(boundary, "vertices"):
            vertices = [(float(x), float(y), float(b)) for x, y, b in boundary.vertices]
            if not np.all(np.isfinite(np.asarray(vertices, dtype=float))):
                raise _Unusable("non-finite boundary vertices")
            curves = _bulge_curves(matrix, vertices, closed=True)
        else:
            curves = [c for edge in boundary.edges for c in _hatch_edge(edge, matrix)]
        if curves:
            paths.append(curves)
    return paths


def _hatch_edge(edge, matrix: np.ndarray) -> list[Curve]:
    kind = type(edge).__name__
    if kind == "LineEdge":
        p0 = matrix @ np.array([edge.start.x, edge.start.y], dtype=float)
        p1 = matrix @ np.array([edge.end.x, edge.end.y], dtype=float)
        return [] if np.array_equal(p0, p1) else [LineSegment(p0, p1)]
    if kind == "ArcEdge":
        radius = float(edge.radius)
        if not (math.isfinite(radius) and radius > 0):
            raise _Unusable(f"a boundary arc of radius {radius:g}")
        span = arc_angle_span_deg(float(edge.start_angle), float(edge.end_angle))
        if span == 0:
            span = 360.0 if float(edge.start_angle) != float(edge.end_angle) else 0.0
        if span == 0:
            return []
        start = math.radians(float(edge.start_angle))
        center = (edge.center.x, edge.center.y)
        return [_arc(matrix, center, radius, start, math.radians(span))]
    if kind == "EllipseEdge":
        tool = edge.construction_tool()
        center = matrix @ np.array([tool.center.x, tool.center.y], dtype=float)
        major = matrix @ np.array([tool.major_axis.x, tool.major_axis.y], dtype=float)
        start = float(tool.start_param)
        span = ellipse_param_span(start, float(tool.end_param))
        # A mirroring OCS negates the parameter (see _ellipse).
        sign = 1.0 if np.linalg.det(matrix) > 0 else -1.0
        return [elliptical_arc(center, major, float(tool.ratio), sign * start, sign * span)]
    if kind == "SplineEdge":
        return [_spline_edge(edge, matrix)]
    raise _Unusable(f"a boundary edge of kind {kind}")


def _spline_edge(edge, matrix: np.ndarray) -> BSplineCurve:
    from ezdxf.math import BSpline, Vec3, fit_points_to_cad_cv

    try:
        if len(edge.control_points):
            weights = list(edge.weights) if edge.weights else None
            tool = BSpline(
                [Vec3(p) for p in edge.control_points],
                order=int(edge.degree) + 1,
                knots=list(edge.knot_values) or None,
                weights=weights,
            )
        else:
            tool = fit_points_to_cad_cv([Vec3(p) for p in edge.fit_points])
    except (ValueError, ArithmeticError, IndexError) as exc:
        raise _Unusable(f"a boundary spline: {_reason(exc)}") from exc
    points = np.array([tuple(p)[:2] for p in tool.control_points], dtype=float) @ matrix.T
    weights = np.asarray(tool.weights(), dtype=float) if tool.is_rational else None
    try:
        return BSplineCurve(tool.degree, np.asarray(tool.knots(), dtype=float), points, weights)
    except ValueError as exc:
        raise _Unusable(f"a boundary spline: {_reason(exc)}") from exc


_HANDLERS = {
    "ARC": _arc_entity,
    "CIRCLE": _circle,
    "ELLIPSE": _ellipse,
    "LWPOLYLINE": _lwpolyline,
    "POLYLINE": _polyline,
    "SPLINE": _spline,
}


class _Sources(Sequence[str]):
    """How messages name each of ``loose``'s curves: a LINE's ``(entity, context)`` is
    described when it is asked for (a loop's first line, a line left out), not 92,000 times."""

    def __init__(self, loose: list[tuple]):
        self._loose = loose

    def __len__(self) -> int:
        return len(self._loose)

    def __getitem__(self, i):  # type: ignore[override]
        _, layer, source = self._loose[i]
        return source if isinstance(source, str) else _describe(source[0], layer, source[1])


def _describe(entity, layer: str, context: str) -> str:
    """How messages name an entity: ``LINE #2A on layer 'outline'``."""
    handle = entity.dxf.get("handle")
    tag = f" #{handle}" if handle and not context else ""
    return f"{entity.dxftype()}{tag} on layer '{layer}'{context}"


class _Walker:
    """Turns entities into curves and loops, descending into block references.

    Entities that are geometry but cannot bound a region are collected in
    ``drawing.unusable``: :func:`read_dxf` leaves them out when other entities close a
    region, and refuses the file otherwise.
    """

    def __init__(self, path: Path, doc, layers: list[str] | None, limits: Limits):
        self.path = path
        self.doc = doc
        self.layers = None if layers is None else {name.casefold() for name in layers}
        self.limits = limits
        self.drawing = _Drawing()
        self.expanded = 0
        self._block_sizes: dict[str, int] = {}

    def unusable(self, source: str, reason: str) -> UnsupportedEntityError:
        return UnsupportedEntityError(f"{self.path}: entity {source} cannot be used ({reason})")

    def walk(
        self, entities: Iterable, context: str = "", inherited: str | None = None, blocks=()
    ) -> None:
        for entity in entities:
            kind = entity.dxftype()
            if kind in IGNORED:
                continue
            layer = entity.dxf.get("layer", "0")
            if inherited is not None and layer == "0":
                # DXF convention: block content on layer 0 belongs to the reference's layer.
                layer = inherited
            self.drawing.layers_all.add(layer)
            if kind == "INSERT":
                self.insert(entity, layer, _describe(entity, layer, context), context, blocks)
                continue
            if self.layers is not None and layer.casefold() not in self.layers:
                continue
            self.drawing.layers_seen.add(layer)
            if kind == "LINE":
                self.line(entity, layer, context)
                continue
            source = _describe(entity, layer, context)
            if kind in ("HATCH", "MPOLYGON"):
                self.hatch(entity, layer, source)
                continue
            handler = _HANDLERS.get(kind)
            if handler is None:
                reason = _REFUSED.get(kind, f"quadblock does not read {kind} entities")
                self.drawing.unusable.append((self.unusable(source, reason), layer))
                continue
            try:
                curves, closed = handler(entity)
            except _Unusable as exc:
                self.drawing.unusable.append((self.unusable(source, str(exc)), layer))
                continue
            for curve in curves:
                # Numbers past the float range are wrong input, not a drawing to leave out of.
                check_curve(curve, f"{self.path}: entity {source}")
            if closed:
                self.drawing.loops.append(Loop(tuple(curves), (layer,) * len(curves), source))
            else:
                self.drawing.loose.extend((c, layer, source) for c in curves)

    def line(self, entity, layer: str, context: str) -> None:
        """A LINE's ends, kept for :meth:`_Drawing.made_lines` (one call for all lines);
        its description is left to the messages and labels that need it (:class:`_Sources`)."""
        try:
            ends = _line(entity)
        except _Unusable as exc:
            source = _describe(entity, layer, context)
            self.drawing.unusable.append((self.unusable(source, str(exc)), layer))
            return
        if not max(map(abs, ends)) <= HUGE:
            where = f"{self.path}: entity {_describe(entity, layer, context)}"
            check_curve(LineSegment(ends[:2], ends[2:]), where)
        self.drawing.line_slots.append(len(self.drawing.loose))
        self.drawing.line_ends.append(ends)
        # A modelspace entity lives as long as the document; a block's copy is made for this
        # walk, and is described now rather than kept (2,000,000 of them are allowed).
        source = (entity, context) if not context else f"LINE on layer '{layer}'{context}"
        self.drawing.loose.append((None, layer, source))

    def hatch(self, entity, layer: str, source: str) -> None:
        """Each boundary path of a HATCH (or MPOLYGON) as curves to chain into a loop."""
        try:
            paths = _hatch_paths(entity)
        except _Unusable as exc:
            self.drawing.unusable.append((self.unusable(source, str(exc)), layer))
            return
        for k, curves in enumerate(paths):
            where = source if len(paths) == 1 else f"{source}, boundary path {k + 1}"
            for curve in curves:
                check_curve(curve, f"{self.path}: entity {where}")
            self.drawing.hatches.append((curves, layer, where))

    def block_size(self, name: str, visiting: frozenset = frozenset()) -> int:
        """Entities a reference to block ``name`` expands to, nested references included."""
        if name in self._block_sizes:
            return self._block_sizes[name]
        block = self.doc.blocks.get(name)
        if block is None or name in visiting or len(visiting) > self.limits.max_depth:
            return 1  # an undefined or recursive block: the walk reports it
        size = 0
        for sub in block:
            if sub.dxftype() == "INSERT":
                size += max(1, _mcount(sub)) * self.block_size(sub.dxf.name, visiting | {name})
            else:
                size += 1
            if size > self.limits.max_expansion:
                break  # already too many: the exact count does not matter
        self._block_sizes[name] = size
        return size

    def insert(self, entity, layer: str, source: str, context: str, blocks) -> None:
        name = entity.dxf.name
        if name in blocks:
            raise ReadError(
                f"{self.path}: not a readable DXF (block '{name}' contains a reference to itself)"
            )
        self.limits.check(
            f"{self.path}: {source}: nesting depth of block references",
            len(blocks) + 1,
            "max_depth",
        )
        self.expanded += max(1, _mcount(entity)) * self.block_size(name)
        self.limits.check(
            f"{self.path}: {source}: entities made by block references",
            self.expanded,
            "max_expansion",
        )
        if context:
            inner = f" in block '{name}'{context}"
        else:
            inner = f" in block '{name}' of INSERT #{entity.dxf.get('handle', '?')}"
        skipped: list[tuple[object, str]] = []

        def on_skip(sub, reason: str) -> None:
            skipped.append((sub, reason))

        references = entity.multi_insert() if entity.mcount > 1 else (entity,)
        for reference in references:
            try:
                parts = list(reference.virtual_entities(skipped_entity_callback=on_skip))
            except DXFError as exc:  # a reference to a block that is not defined
                raise ReadError(
                    f"{self.path}: not a readable DXF ({source}: {_reason(exc)})"
                ) from exc
            for sub, reason in skipped:
                if sub.dxftype() not in IGNORED:
                    sub_layer = sub.dxf.get("layer", "0")
                    sub_layer = layer if sub_layer == "0" else sub_layer
                    error = self.unusable(
                        _describe(sub, sub_layer, inner),
                        f"its block reference cannot be transformed: {reason}",
                    )
                    self.drawing.unusable.append((error, sub_layer))
            skipped.clear()
            self.walk(parts, inner, layer, (*blocks, name))


def _mcount(entity) -> int:
    """Copies a (M)INSERT places: rows times columns, read without building them."""
    rows = int(entity.dxf.get("row_count", 1) or 1)
    columns = int(entity.dxf.get("column_count", 1) or 1)
    return max(1, rows) * max(1, columns)


def _reason(exc: Exception) -> str:
    """An ezdxf exception as a short clause for a one-line message."""
    text = " ".join(str(exc).split())
    for prefix in ("DXFStructureError:", "DXFError:"):
        if text.startswith(prefix):
            text = text[len(prefix) :].strip()
    if isinstance(exc, OSError) and "is not a DXF file" in text:
        text = "it does not start with DXF group codes"
    return text.rstrip(".") or type(exc).__name__


def _ends_with_eof(path: Path) -> bool:
    """True when the file ends with the EOF marker (ASCII or binary DXF)."""
    with open(path, "rb") as stream:
        stream.seek(0, 2)
        size = stream.tell()
        stream.seek(max(0, size - 64))
        tail = stream.read()
    return tail.rstrip(b"\x00 \t\r\n").endswith(b"EOF")


def _open(path: Path):
    """The ezdxf document, falling back to ezdxf's recover mode for damaged structure."""
    try:
        return ezdxf.readfile(path)
    except DXFStructureError as exc:
        first = exc
    except (OSError, UnicodeError, ValueError, DXFError) as exc:
        raise ReadError(f"{path}: not a readable DXF ({_reason(exc)})") from exc
    # Recover mode would make a truncated file look like a smaller drawing: refuse it.
    if not _ends_with_eof(path):
        raise ReadError(
            f"{path}: not a readable DXF (the file is truncated: no EOF at its end;"
            f" {_reason(first)})"
        ) from first
    try:
        doc, auditor = recover.readfile(path)
    except (OSError, UnicodeError, ValueError, DXFError) as exc:
        raise ReadError(f"{path}: not a readable DXF ({_reason(first)})") from exc
    if auditor.has_errors:
        raise ReadError(
            f"{path}: not a readable DXF ({_reason(first)}; {auditor.errors[0].message})"
        ) from first
    return doc


@contextmanager
def _quiet_ezdxf() -> Iterator[None]:
    """Keep ezdxf's log lines ("Found non-unique entity handle ...") off stderr.

    With no handler configured, Python's last-resort handler would print them before the
    reader's one-line answer; what matters of them reaches the user as an error or warning.
    """
    logger = logging.getLogger("ezdxf")
    disabled = logger.disabled
    logger.disabled = True
    try:
        yield
    finally:
        logger.disabled = disabled


@contextmanager
def _collector_paused() -> Iterator[None]:
    """Pause Python's cyclic garbage collector for the read, as it was before afterwards.

    ezdxf keeps about ten objects per entity alive for the whole read, and the reader makes
    a few per curve: every full collection walks all of them, again and again while they
    are made, and frees nothing (they are in use). Paused, the 94,865-entity plate of
    bench/bench_readers.py reads in less CPU time (figures in docs/benchmarks.md); the
    cycles made meanwhile are collected when it is back on.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _layer_list(layers: Iterable[str]) -> str:
    names = sorted(set(layers))
    shown = ", ".join(f"'{name}'" for name in names[:5])
    return shown + (f" and {len(names) - 5} more" if len(names) > 5 else "")


def _chained(
    drawing: _Drawing, ends: np.ndarray, *, radius: float, merge: float
) -> tuple[list[Loop], Chaining]:
    """Loose curves (``ends``: their ``curve_ends``) chained into loops, each named after
    its first curve; the chaining says what it left out."""
    kept = np.flatnonzero(curve_lengths([c for c, _, _ in drawing.loose], ends) > merge)
    loose = [drawing.loose[i] for i in kept.tolist()]
    if not loose:
        return [], Chaining([], ())
    curves, names, _ = zip(*loose, strict=True)
    sources = _Sources(loose)
    chaining = chain_loops(
        curves,
        names,
        sources,
        radius=radius,
        ends=ends[kept],
        label=lambda first: f"the loop through {sources[first]}",
    )
    loops = chaining.loops
    left = [loose[i] for i in chaining.left_out]
    drawing.loose = left
    return loops, chaining


def _hatch_loops(drawing: _Drawing, radius: float) -> list[Loop]:
    """Loops of the hatch boundaries, for a drawing whose other entities close no loop.

    A hatch usually fills a region whose outline is drawn as well, or only part of it (a
    section, a material); its boundary then adds nothing. Only a drawing that is all
    hatches (exported fills, a HATCH-only plan) is read from them.
    """
    found = []
    for curves, layer, source in drawing.hatches:
        chaining = chain_loops(curves, [layer] * len(curves), [source] * len(curves), radius=radius)
        if chaining.left_out or not chaining.loops:
            error = UnsupportedEntityError(f"entity {source}: its boundary path does not close")
            drawing.unusable.append((error, layer))
        found.extend(lp.relabelled(source) for lp in chaining.loops)
    return found


def _left_out_warnings(path: Path, drawing: _Drawing) -> None:
    if drawing.loose:
        sources = _Sources(drawing.loose)
        count = len({sources[i] for i in range(len(sources))})
        what = "entity that belongs" if count == 1 else "entities that belong"
        warnings.warn(
            f"{path}: left out {count} {what} to no closed loop, on layer(s)"
            f" {_layer_list(n for _, n, _ in drawing.loose)}",
            QuadblockWarning,
            stacklevel=3,
        )
    if drawing.unusable:
        first = str(drawing.unusable[0][0]).removeprefix(f"{path}: ")
        count = len(drawing.unusable)
        warnings.warn(
            f"{path}: left out {count} entit{'y' if count == 1 else 'ies'} that cannot bound a"
            f" region, on layer(s) {_layer_list(n for _, n in drawing.unusable)} ({first})",
            QuadblockWarning,
            stacklevel=3,
        )


def read_dxf(
    path: Path,
    *,
    layers: list[str] | None = None,
    snap: float | None = None,
    limits: Limits | None = None,
) -> list[Domain]:
    """Read the domains a DXF drawing's modelspace bounds.

    Parameters
    ----------
    path : pathlib.Path
    layers : list of str, optional
        Read only entities on these layers (case-insensitive, as DXF layer names are).
    snap : float, optional
        Curve ends closer than ``snap`` times the drawing's diagonal are joined, the gap
        bridged (default :data:`quadblock.tolerance.SNAP_RELATIVE`).
    limits : Limits, optional
        Most loops, curves, block expansion and nesting accepted (default :class:`Limits`).

    Returns
    -------
    list of Domain
        One per region (even-odd nesting of the loops), largest first, named after the file.

    Raises
    ------
    ReadError
        The file is not a DXF file, is truncated or damaged beyond recovery.
    UnsupportedEntityError
        No closed loop, and an entity is geometry that cannot bound a region.
    InvalidGeometryError
        No boundary curves, no chain of curves that closes, crossings, ...

    Warns
    -----
    QuadblockWarning
        When some loops close and entities that close none are left out (one warning for
        curves in no closed loop, one for entities that cannot bound a region).
    """
    path = Path(path)
    with _collector_paused():
        with _quiet_ezdxf():
            doc = _open(path)
        return domains_of(doc, path, layers=layers, snap=snap, limits=limits)


def domains_of(
    doc,
    path: Path,
    *,
    layers: list[str] | None = None,
    snap: float | None = None,
    limits: Limits | None = None,
) -> list[Domain]:
    """:func:`read_dxf`'s own part: the domains of a document ezdxf has read from ``path``
    (which messages name). Apart so that bench/bench_readers.py times it alone."""
    limits = limits or Limits()
    with _quiet_ezdxf():
        walker = _Walker(path, doc, layers, limits)
        walker.walk(doc.modelspace())
    drawing = walker.drawing
    ends = drawing.made_lines()
    if layers is not None and not drawing.layers_seen:
        raise InvalidGeometryError(
            f"{path}: no entity on layer(s) {_layer_list(layers)} (the drawing's entities are"
            f" on {_layer_list(drawing.layers_all) or 'no layer'})"
        )
    is_line = np.array([isinstance(c, LineSegment) for c, _, _ in drawing.loose], dtype=bool)
    others = [
        c for (c, _, _), line in zip(drawing.loose, is_line.tolist(), strict=True) if not line
    ]
    others += [c for lp in drawing.loops for c in lp.curves]
    others += [c for curves, _, _ in drawing.hatches for c in curves]
    count = int(is_line.sum()) + len(others)
    if not count:
        if drawing.unusable:
            raise drawing.unusable[0][0]
        raise InvalidGeometryError(f"{path}: no boundary curves found")
    limits.check(f"{path}: curves", count, "max_segments")
    # One tolerance for the whole drawing, so that chaining is relative to its size.
    tolerance = tolerance_of_curves(others, points=ends[is_line].reshape(-1, 2))
    radius = max(tolerance.diagonal * (SNAP_RELATIVE if snap is None else snap), tolerance.merge)
    try:
        chained, chaining = _chained(drawing, ends, radius=radius, merge=tolerance.merge)
        loops = [*drawing.loops, *chained] or _hatch_loops(drawing, radius)
        if not loops:
            if chaining.left_out:
                raise InvalidGeometryError(chaining.message)
            if drawing.unusable:
                raise drawing.unusable[0][0]
            raise InvalidGeometryError("no closed loop found")
        _left_out_warnings(path, drawing)
        return domains_from_loops(loops, name=path.stem, limits=limits)
    except InvalidGeometryError as exc:
        if str(exc).startswith(str(path)):
            raise
        raise InvalidGeometryError(f"{path}: {exc}") from exc
