"""Airfoil sections from Selig and Lednicer ``.dat`` files, and the far field around them.

Both formats are plain text, a title line and then ``x y`` pairs, unit chord:

* **Selig**: the points run from the trailing edge over the upper side to the leading edge and
  back along the lower side to the trailing edge (the title line may be missing);
* **Lednicer**: a line with the point counts of the upper and lower sides (``61. 61.``), then
  each side from the leading edge to the trailing edge.

The points are interpolated by one cubic B-spline in the centripetal parametrisation (the
square root of the chord lengths, which follows the tight leading edge without overshoot). The
leading edge is a data point of the fit, so the curve passes through it, and it is a smooth
point of the curve, not a corner. A trailing edge whose two ends are closer than
:data:`~quadblock.tolerance.AIRFOIL_TE_GAP_RELATIVE` of the chord is sharp: the spline starts
and ends there. A wider gap is a blunt trailing edge: a line segment joins the two ends.

A far field (:class:`FarField`) is a box or a circle measured in chords of the first airfoil.
:func:`read_dat` puts one section in the default far field (:data:`DEFAULT_FARFIELD`);
:func:`airfoil_domain` puts several placed sections (:class:`Placement`) in any far field, for
multi-element configurations; the JSON reader's ``airfoils`` entry calls it
(``docs/json-format.md``).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadblock.errors import InvalidGeometryError, OptionError, ReadError
from quadblock.geometry.build import build_domain
from quadblock.geometry.curves import BSplineCurve, CircularArc, LineSegment
from quadblock.geometry.domain import Domain, Loop
from quadblock.tolerance import AIRFOIL_TE_GAP_RELATIVE, MERGE_RELATIVE

#: Points per side below which a file cannot describe an airfoil.
MIN_POINTS_PER_SIDE = 3
#: Patch names of the box's sides, counter-clockwise from the bottom.
BOX_PATCHES = ("bottom", "outlet", "top", "inlet")
#: Patch name of the circle far field.
CIRCLE_PATCH = "farfield"
#: Patch name of an airfoil that is not named.
AIRFOIL_PATCH = "airfoil"

_SEPARATOR = re.compile(r"[\s,;]+")


@dataclass(frozen=True, eq=False)
class AirfoilSection:
    """The points of an airfoil file, in Selig order.

    Attributes
    ----------
    name : str
        The file's title line (or its stem when it has none).
    points : (n, 2) float
        From one end of the trailing edge round the leading edge to the other end.
    leading_edge : int
        Index of the leading-edge point in ``points``.
    """

    name: str
    points: np.ndarray
    leading_edge: int

    @property
    def trailing_edge(self) -> np.ndarray:
        """The mid-point of the trailing edge: ``(2,)`` float."""
        return 0.5 * (self.points[0] + self.points[-1])

    @property
    def chord(self) -> float:
        """Distance from the leading edge to the trailing edge's mid-point."""
        return float(np.hypot(*(self.trailing_edge - self.points[self.leading_edge])))


def _numbers(line: str) -> list[float] | None:
    """The numbers on a line, or None when it holds anything else."""
    try:
        return [float(v) for v in _SEPARATOR.split(line.strip()) if v]
    except ValueError:
        return None


def _rows(text: str, where: str) -> tuple[str | None, list[tuple[int, list[float]]]]:
    """The title (None if the first line is numeric) and the numeric rows with line numbers."""
    lines = text.splitlines()
    title = None
    rows = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        values = _numbers(line)
        if values is None and title is None and not rows:
            title = line.strip()
            continue
        shown = repr(line.strip()[:40] + ("..." if len(line.strip()) > 40 else ""))
        if values is None or len(values) != 2:
            raise ReadError(f"{where}: line {number}: expected two numbers 'x y', got {shown}")
        if not all(math.isfinite(v) for v in values):
            raise ReadError(f"{where}: line {number}: coordinates must be finite, got {shown}")
        rows.append((number, values))
    return title, rows


def _is_count_row(values: list[float], remaining: int) -> bool:
    """Whether a first data row is Lednicer's ``NU NL`` (integers that add up to the rest)."""
    upper, lower = values
    return upper == int(upper) >= 2 and lower == int(lower) >= 2 and upper + lower == remaining


def _dedup(points: np.ndarray) -> np.ndarray:
    """Drop consecutive repeated points (they would give a zero parameter step)."""
    size = float(np.ptp(points, axis=0).max()) or 1.0
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return points[np.concatenate([[True], step > MERGE_RELATIVE * size])]


def parse_dat(text: str, where: str = "airfoil", default_name: str = "") -> AirfoilSection:
    """The section described by the text of a Selig or Lednicer file.

    Parameters
    ----------
    text : str
    where : str
        How messages name the file.
    default_name : str
        The name when the file has no title line.

    Raises
    ------
    ReadError
        A line that is not two numbers, or Lednicer counts that do not match the points.
    InvalidGeometryError
        Too few points, or points that do not go round a leading edge.

    Examples
    --------
    >>> s = parse_dat("tiny\\n1 0\\n.5 .1\\n.2 .08\\n0 0\\n.2 -.08\\n.5 -.1\\n1 0\\n")
    >>> s.name, s.leading_edge, s.chord
    ('tiny', 3, 1.0)
    """
    title, rows = _rows(text, where)
    if not rows:
        raise ReadError(f"{where}: no coordinates found")
    first = rows[0][1]
    if _is_count_row(first, len(rows) - 1):
        n_upper = int(first[0])
        upper = _dedup(np.array([v for _, v in rows[1 : 1 + n_upper]]))
        lower = _dedup(np.array([v for _, v in rows[1 + n_upper :]]))
        if np.allclose(upper[0], lower[0]):
            lower = lower[1:]
        points = np.concatenate([upper[::-1], lower])
        leading_edge = len(upper) - 1
    else:
        if first[0] == int(first[0]) >= 2 and first[1] == int(first[1]) >= 2:
            raise ReadError(
                f"{where}: line {rows[0][0]}: Lednicer counts {int(first[0])} + {int(first[1])}"
                f" but the file holds {len(rows) - 1} points"
            )
        points, leading_edge = np.array([v for _, v in rows]), None
    return section_from_points(
        points, name=title or default_name, where=where, leading_edge=leading_edge
    )


def section_from_points(
    points, *, name: str, where: str, leading_edge: int | None = None
) -> AirfoilSection:
    """The section through ``points`` ((n, 2) float, Selig order).

    Parameters
    ----------
    leading_edge : int, optional
        Its index in ``points``; by default the point farthest from the trailing edge's
        mid-point (XFOIL's definition).

    Raises
    ------
    InvalidGeometryError
        Fewer than :data:`MIN_POINTS_PER_SIDE` points on a side of the leading edge.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if leading_edge is None and len(points) > 1:
        points = _dedup(points)
        leading_edge = _farthest_from_trailing_edge(points)
    sides = (leading_edge or 0, len(points) - 1 - (leading_edge or 0))
    if min(sides) < MIN_POINTS_PER_SIDE - 1:
        raise InvalidGeometryError(
            f"{where}: {len(points)} points do not run from the trailing edge round the leading"
            f" edge and back (each side needs {MIN_POINTS_PER_SIDE} points; Selig or Lednicer"
            " order)"
        )
    points = points.copy()
    points.setflags(write=False)
    return AirfoilSection(name, points, int(leading_edge))


def _farthest_from_trailing_edge(points: np.ndarray) -> int:
    """The leading edge: the end of the longest chord from the trailing edge's mid-point."""
    return int(np.argmax(np.linalg.norm(points - 0.5 * (points[0] + points[-1]), axis=1)))


def read_section(path: str | os.PathLike) -> AirfoilSection:
    """The section of a ``.dat`` file (Selig or Lednicer), see :func:`parse_dat`."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ReadError(f"{path}: cannot be read ({exc.strerror})") from exc
    if b"\0" in data:
        raise ReadError(f"{path}: not a text file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")  # older files' titles: the numbers are ASCII either way
    return parse_dat(text, str(path), default_name=path.stem)


# -- placing and fitting -----------------------------------------------------------------------


@dataclass(frozen=True)
class Placement:
    """Where an airfoil goes: its chord, its leading edge and its angle of attack.

    The section is scaled about its leading edge to ``chord`` and moved so that its leading
    edge is at ``at`` with the chord along +x as in the file; then it is turned nose up by
    ``angle_deg`` (clockwise, for a flow along +x) about the point ``pivot`` chords behind the
    leading edge (the quarter chord by default).
    """

    chord: float = 1.0
    at: tuple[float, float] = (0.0, 0.0)
    angle_deg: float = 0.0
    pivot: float = 0.25

    def __post_init__(self):
        at = tuple(float(v) for v in self.at)
        object.__setattr__(self, "at", at)
        if not (math.isfinite(self.chord) and self.chord > 0):
            raise InvalidGeometryError(f"chord must be a positive length, got {self.chord!r}")
        if len(at) != 2 or not all(math.isfinite(v) for v in (*at, self.angle_deg, self.pivot)):
            raise InvalidGeometryError("at, angle_deg and pivot must be finite numbers")

    def transform(self, section: AirfoilSection) -> np.ndarray:
        """The section's points where this placement puts them: ``(n, 2)`` float."""
        le = section.points[section.leading_edge]
        scaled = (section.points - le) * (self.chord / section.chord)
        pivot = np.array([self.pivot * self.chord, 0.0])
        a = math.radians(-self.angle_deg)
        rotation = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        return (scaled - pivot) @ rotation.T + pivot + np.asarray(self.at)


def fit_section(points: np.ndarray, *, chord: float) -> list:
    """The curves of an airfoil through ``points`` (module docstring): a B-spline, and a line
    across a blunt trailing edge.

    The spline interpolates every point with not-a-knot end conditions, whose knots are the
    points' parameters but the second and the last but one: with at least
    :data:`MIN_POINTS_PER_SIDE` points a side, the leading edge is a data point and a knot.

    Parameters
    ----------
    points : (n, 2) float
        Selig order.
    chord : float
        The length the trailing-edge gap is measured against.

    Returns
    -------
    list of Curve
        ``[BSplineCurve]`` (sharp trailing edge, start = end) or ``[BSplineCurve, LineSegment]``.
    """
    from scipy.interpolate import make_interp_spline

    pts = np.array(points, dtype=float)
    gap = float(np.hypot(*(pts[-1] - pts[0])))
    sharp = gap <= AIRFOIL_TE_GAP_RELATIVE * chord
    if sharp:
        pts[0] = pts[-1] = 0.5 * (pts[0] + pts[-1])
    steps = np.sqrt(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    u = np.concatenate([[0.0], np.cumsum(steps)])
    spline = make_interp_spline(u / u[-1], pts, k=3)
    curve = BSplineCurve(3, spline.t, spline.c)
    if sharp:
        return [curve]
    return [curve, LineSegment(pts[-1], pts[0])]


def airfoil_loop(
    section: AirfoilSection,
    placement: Placement = Placement(),
    *,
    name: str = AIRFOIL_PATCH,
    label: str | None = None,
) -> Loop:
    """The placed, fitted airfoil as a loop whose curves are all in patch ``name``."""
    curves = fit_section(placement.transform(section), chord=placement.chord)
    return Loop(tuple(curves), (name,) * len(curves), label or f"airfoil '{name}'")


# -- the far field -----------------------------------------------------------------------------


FARFIELD_KINDS = ("box", "circle")


@dataclass(frozen=True)
class FarField:
    """The outer boundary round the airfoils; lengths in chords of the first airfoil.

    Attributes
    ----------
    kind : {"box", "circle"}
    length, height : float
        The box's size along and across the chord.
    upstream : float or None
        Distance from the first airfoil's leading edge to the box's inlet; None centres the
        box on the chord.
    radius : float
        The circle's radius, centred on the first airfoil's mid-chord.
    """

    kind: str = "box"
    length: float = 4.0
    height: float = 2.0
    upstream: float | None = None
    radius: float = 2.0

    def __post_init__(self):
        if self.kind not in FARFIELD_KINDS:
            raise OptionError(
                f"far field {self.kind!r}: unknown kind (known: {', '.join(FARFIELD_KINDS)})"
            )
        for key in ("length", "height", "radius"):
            value = getattr(self, key)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise OptionError(f"far field {key} must be a positive number, got {value!r}")
        if self.upstream is not None and not (
            math.isfinite(self.upstream) and 0 < self.upstream < self.length
        ):
            raise OptionError(
                f"far field upstream must be between 0 and the length {self.length:g},"
                f" got {self.upstream!r}"
            )

    @classmethod
    def parse(cls, spec: str) -> FarField:
        """``box:LxH``, ``box:LxH:U`` (U chords upstream) or ``circle:R``, in chords.

        Examples
        --------
        >>> FarField.parse("box:20x10")
        FarField(kind='box', length=20.0, height=10.0, upstream=None, radius=2.0)
        >>> FarField.parse("circle:15").radius
        15.0
        """
        kind, _, rest = spec.partition(":")
        try:
            if kind == "box":
                size, _, upstream = rest.partition(":")
                length, height = (float(v) for v in size.lower().split("x"))
                return cls("box", length, height, float(upstream) if upstream else None)
            if kind == "circle":
                return cls("circle", radius=float(rest))
        except ValueError:
            pass
        raise OptionError(
            f"far field {spec!r}: expected box:LxH, box:LxH:UPSTREAM or circle:R (in chords)"
        )

    def loop(self, reference: Placement = Placement()) -> Loop:
        """The far field's loop about the airfoil placed by ``reference``."""
        c = reference.chord
        x0, y0 = reference.at
        if self.kind == "circle":
            arc = CircularArc((x0 + 0.5 * c, y0), self.radius * c, 0.0, 2 * math.pi)
            return Loop((arc,), (CIRCLE_PATCH,), "far field")
        upstream = 0.5 * (self.length - 1.0) if self.upstream is None else self.upstream
        left, right = x0 - upstream * c, x0 + (self.length - upstream) * c
        low, high = y0 - 0.5 * self.height * c, y0 + 0.5 * self.height * c
        corners = [(left, low), (right, low), (right, high), (left, high)]
        sides = [LineSegment(corners[k], corners[(k + 1) % 4]) for k in range(4)]
        return Loop(tuple(sides), BOX_PATCHES, "far field")


#: The far field of a bare ``.dat`` file: a box of 4 x 2 chords centred on the chord. Until
#: meshes can be graded the elements are of one size, and this box meshes at the default size
#: (1/40 of its diagonal) with sharp and blunt trailing edges alike; a 20 x 10 box wants
#: about 10^5 elements of chord / 20 and is asked for with ``FarField("box", 20, 10)``.
DEFAULT_FARFIELD = FarField()


@dataclass(frozen=True, eq=False)
class PlacedAirfoil:
    """A section, where it goes, and its patch name."""

    section: AirfoilSection
    placement: Placement = field(default_factory=Placement)
    name: str = AIRFOIL_PATCH


def airfoil_domain(
    airfoils: Sequence[PlacedAirfoil],
    farfield: FarField | Loop = DEFAULT_FARFIELD,
    *,
    holes: Sequence[Loop] = (),
    name: str = "",
) -> Domain:
    """The domain between a far field and one or more airfoils.

    Parameters
    ----------
    airfoils : sequence of PlacedAirfoil
        The first one is the reference of the far field's lengths.
    farfield : FarField or Loop
        A box or a circle in chords, or any outer loop.
    holes : sequence of Loop
        Other holes (a strut, a second body).

    Raises
    ------
    InvalidGeometryError
        No airfoil, airfoils that overlap each other, or one outside the far field.
    """
    if not airfoils:
        raise InvalidGeometryError("no airfoil given")
    loops = [airfoil_loop(a.section, a.placement, name=a.name) for a in airfoils]
    outer = farfield if isinstance(farfield, Loop) else farfield.loop(airfoils[0].placement)
    return build_domain(outer, [*loops, *holes], name=name)


def read_dat(path: str | os.PathLike, *, farfield: FarField = DEFAULT_FARFIELD) -> list[Domain]:
    """One airfoil file in a far field (default :data:`DEFAULT_FARFIELD`), unit chord at the
    origin: one domain whose airfoil patch is ``airfoil``."""
    section = read_section(path)
    return [airfoil_domain([PlacedAirfoil(section)], farfield, name=section.name)]


# -- the JSON entry ----------------------------------------------------------------------------

_AIRFOIL_KEYS = {"file", "points", "name", "chord", "at", "angle_deg", "pivot"}
_FARFIELD_KEYS = {"type", "length", "height", "upstream", "radius"}


def _unknown(data: Mapping, known: set, where: str) -> None:
    extra = sorted(set(data) - known)
    if extra:
        raise InvalidGeometryError(
            f"{where}: unknown key {extra[0]!r} (known: {', '.join(sorted(known))})"
        )


def _placed_from_dict(data, base: Path, where: str, default_name: str) -> PlacedAirfoil:
    if not isinstance(data, Mapping):
        raise InvalidGeometryError(f"{where}: expected an object with 'file' or 'points'")
    _unknown(data, _AIRFOIL_KEYS, where)
    name = data.get("name", default_name)
    if ("file" in data) == ("points" in data):
        raise InvalidGeometryError(f"{where}: give one of 'file' (a .dat file) or 'points'")
    if "file" in data:
        section = read_section(base / data["file"])
    else:
        try:
            points = np.array([[float(x), float(y)] for x, y in data["points"]])
        except (TypeError, ValueError) as exc:
            raise InvalidGeometryError(f"{where}: 'points' must be a list of [x, y]") from exc
        if not np.isfinite(points).all():
            raise InvalidGeometryError(f"{where}: 'points' must be finite numbers")
        section = section_from_points(points, name=str(name), where=where)
    try:
        placement = Placement(
            chord=float(data.get("chord", 1.0)),
            at=tuple(data.get("at", (0.0, 0.0))),
            angle_deg=float(data.get("angle_deg", 0.0)),
            pivot=float(data.get("pivot", 0.25)),
        )
    except (TypeError, ValueError) as exc:
        raise InvalidGeometryError(f"{where}: bad placement ({exc})") from exc
    except InvalidGeometryError as exc:
        raise InvalidGeometryError(f"{where}: {exc}") from exc
    return PlacedAirfoil(section, placement, str(name))


def _farfield_from_dict(data, where: str) -> FarField:
    if not isinstance(data, Mapping):
        raise InvalidGeometryError(f"{where}: expected an object with 'type': box or circle")
    _unknown(data, _FARFIELD_KEYS, where)
    values = {k: data[k] for k in ("length", "height", "upstream", "radius") if k in data}
    try:
        return FarField(data.get("type", "box"), **values)
    except (OptionError, TypeError) as exc:
        raise InvalidGeometryError(f"{where}: {exc}") from exc


def airfoils_entry_domain(entry: Mapping, *, base: Path, outer: Loop | None, holes, prefix: str):
    """The domain of a JSON entry with ``airfoils`` (``docs/json-format.md``).

    Parameters
    ----------
    entry : mapping
        The entry: ``airfoils``, and ``farfield`` unless ``outer`` is given.
    base : Path
        The folder that ``file`` paths are relative to.
    outer : Loop or None
        The entry's own outer loop, which then replaces the far field.
    holes : sequence of Loop
        The entry's other holes.
    prefix : str
        How messages name the entry (``"domain 2, "``).
    """
    items = entry["airfoils"]
    if not isinstance(items, list) or not items:
        raise InvalidGeometryError(f"{prefix}'airfoils' must be a non-empty list")
    if outer is not None and "farfield" in entry:
        raise InvalidGeometryError(f"{prefix}give 'outer' or 'farfield', not both")
    placed = []
    for k, item in enumerate(items):
        default = AIRFOIL_PATCH if len(items) == 1 else f"{AIRFOIL_PATCH}{k + 1}"
        placed.append(_placed_from_dict(item, base, f"{prefix}airfoil {k + 1}", default))
    if outer is None:
        farfield = _farfield_from_dict(entry.get("farfield", {}), f"{prefix}farfield")
    else:
        farfield = outer
    return airfoil_domain(placed, farfield, holes=holes, name=entry.get("name", ""))
