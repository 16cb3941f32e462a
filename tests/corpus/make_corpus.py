"""Write the regression corpus of ``tests/corpus/``: real outlines in every input format.

Four families, each from a real source or a formula anyone can re-derive:

* ``glyph_*``: letters of DejaVu Sans (the font matplotlib ships), read from
  :class:`matplotlib.textpath.TextPath` as the font's own quadratic Béziers and lines, written
  as JSON (``line`` and 3-point ``bezier`` curves, holes by nesting) and a few as SVG
  ``<path d="M ... Q ... Z">``;
* ``naca*``: NACA 4-digit sections from the formula (closed trailing edge), as a chain of
  cubic Béziers or one interpolating cubic B-spline, in a rectangular channel or a C-shaped
  far field (lines and a semicircle);
* ``part_*``: mechanical parts drawn with ezdxf as a draughtsman would (mm): LINE, ARC, CIRCLE,
  LWPOLYLINE with bulges and a SPLINE;
* ``random_*``: seeded random star-shaped polygons with 0-3 convex polygonal holes (JSON).

``manifest.json`` lists every file with its family, source, description and the loops per
region that the file was built with (the test checks the readers against it).

Run from the repository root::

    .venv/bin/python tests/corpus/make_corpus.py            # rewrite the data files
    .venv/bin/python tests/corpus/make_corpus.py --report   # mesh everything by both methods
    .venv/bin/python tests/corpus/make_corpus.py --report --update  # ... and write it into
                         # docs/corpus.md (tests/test_corpus.py's lists are edited by hand)

The data is committed; the tests never run this script.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
#: Digits kept in the written coordinates (the files stay small and diff-able).
DIGITS = 5

MANIFEST: dict[str, dict] = {}


def _register(
    name: str, family: str, source: str, description: str, loops: list[int], areas: list[float]
):
    """Record one file: ``loops`` (outer + holes) and ``areas`` of each region.

    The areas are computed here from the data, independently of quadblock (sampled curves,
    shapely), so that the tests check what the readers make of the files.
    """
    MANIFEST[name] = {
        "family": family,
        "source": source,
        "description": description,
        "loops": loops,
        "areas": [round(a, 6) for a in areas],
    }


def _bernstein(points, t) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    n = len(p) - 1
    t = np.asarray(t, dtype=float)[:, None]
    return sum(math.comb(n, k) * t**k * (1 - t) ** (n - k) * p[k] for k in range(n + 1))


def _sample_json_curve(c: dict, count: int = 200) -> np.ndarray:
    """Points along one JSON curve, its end excluded."""
    t = np.linspace(0.0, 1.0, count, endpoint=False)
    if c["type"] in ("line", "bezier"):
        return _bernstein(c["points"], t if c["type"] == "bezier" else t[:1])
    if c["type"] == "arc":
        a = np.radians(c["start_deg"] + t * c["sweep_deg"])
        return np.asarray(c["center"]) + c["radius"] * np.stack([np.cos(a), np.sin(a)], 1)
    if c["type"] == "bspline":
        from scipy.interpolate import BSpline

        k, knots = c["degree"], np.asarray(c["knots"])
        u = knots[k] + t * (knots[-k - 1] - knots[k])
        return BSpline(knots, np.asarray(c["points"]), k)(u)
    raise ValueError(c["type"])


def _json_loop_area(loop) -> float:
    from shapely.geometry import Polygon

    if isinstance(loop, list):
        return Polygon(loop).area
    pts = np.concatenate([_sample_json_curve(c) for c in loop["curves"]])
    return Polygon(pts).area


def _json_areas(domains: list[dict]) -> list[float]:
    return [
        _json_loop_area(d["outer"]) - sum(_json_loop_area(h) for h in d.get("holes", []))
        for d in domains
    ]


def _r(value) -> list:
    """Coordinates rounded to :data:`DIGITS` decimals, as plain lists."""
    return np.round(np.asarray(value, dtype=float), DIGITS).tolist()


def _write_json(name: str, domains: list[dict]) -> None:
    doc = {"format": "quadblock-domain", "version": 1, "domains": domains}
    (HERE / name).write_text(json.dumps(doc, separators=(",", ":")) + "\n")


# --------------------------------------------------------------------------------------------
# Lettering


FONT = "DejaVu Sans"
#: Font size of the glyphs: capitals come out about 73 units tall.
GLYPH_SIZE = 100.0

MOVETO, LINETO, CURVE3, CURVE4, CLOSEPOLY = 1, 2, 3, 4, 79


def glyph_contours(text: str) -> list[list[tuple[str, np.ndarray]]]:
    """The closed contours of ``text`` in DejaVu Sans: lists of ``("line"|"bezier", points)``.

    Points are rounded to :data:`DIGITS`; zero-length pieces are dropped, a quadratic whose
    control point coincides with an end (or lies on the chord) becomes a line, and a contour
    that does not end where it starts gets a closing line.
    """
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath

    path = TextPath((0, 0), text, size=GLYPH_SIZE, prop=FontProperties(family=FONT))
    verts = np.round(path.vertices.astype(float), DIGITS)
    codes = path.codes
    contours: list[list[tuple[str, np.ndarray]]] = []
    pieces: list[tuple[str, np.ndarray]] = []
    start = current = None
    i = 0
    eps = 10.0**-DIGITS

    def add(kind: str, pts: np.ndarray) -> None:
        nonlocal current
        if kind == "bezier":
            a, c, b = pts
            chord = b - a
            length = float(np.hypot(*chord))
            if length <= eps:
                if np.hypot(*(c - a)) <= eps:
                    return  # a point
            else:
                cross = abs(chord[0] * (c - a)[1] - chord[1] * (c - a)[0]) / length
                if cross <= eps or min(np.hypot(*(c - a)), np.hypot(*(c - b))) <= eps:
                    kind, pts = "line", np.array([a, b])
        if kind == "line" and np.hypot(*(pts[1] - pts[0])) <= eps:
            return
        pieces.append((kind, pts))
        current = pts[-1]

    def close() -> None:
        nonlocal pieces
        if pieces:
            if np.hypot(*(current - start)) > eps:
                add("line", np.array([current, start]))
            first = pieces[0][1]
            # Snap the last end onto the first start exactly.
            kind, last = pieces[-1]
            last = last.copy()
            last[-1] = first[0]
            pieces[-1] = (kind, last)
            contours.append(pieces)
        pieces = []

    while i < len(codes):
        code = codes[i]
        if code == MOVETO:
            close()
            start = current = verts[i]
            i += 1
        elif code == LINETO:
            add("line", np.array([current, verts[i]]))
            i += 1
        elif code == CURVE3:
            add("bezier", np.array([current, verts[i], verts[i + 1]]))
            i += 2
        elif code == CURVE4:
            add("bezier", np.array([current, verts[i], verts[i + 1], verts[i + 2]]))
            i += 3
        elif code == CLOSEPOLY:
            close()
            i += 1
        else:
            raise ValueError(f"unknown path code {code}")
    close()
    return contours


def _contour_polygon(contour):
    from shapely.geometry import Polygon

    pts = []
    for kind, p in contour:
        if kind == "line":
            pts.append(p[0])
        else:
            t = np.linspace(0, 1, 64, endpoint=False)[:, None]
            n = len(p) - 1
            coeff = [math.comb(n, k) * t**k * (1 - t) ** (n - k) for k in range(n + 1)]
            pts.extend(sum(c * q for c, q in zip(coeff, p, strict=True)))
    return Polygon(pts)


def nest(polygons) -> list[tuple[int, list[int]]]:
    """Group loops by the even-odd rule: ``[(outer, [holes...]), ...]`` by index."""
    depth = []
    parent = []
    for i, p in enumerate(polygons):
        containers = [j for j, q in enumerate(polygons) if j != i and q.contains(p)]
        depth.append(len(containers))
        # The direct container is the smallest one.
        parent.append(min(containers, key=lambda j: polygons[j].area) if containers else None)
    regions = []
    for i in range(len(polygons)):
        if depth[i] % 2 == 0:
            holes = [j for j in range(len(polygons)) if parent[j] == i and depth[j] % 2 == 1]
            regions.append((i, holes))
    return regions


def _curve_json(kind: str, pts: np.ndarray) -> dict:
    return {"type": kind, "points": _r(pts)}


def glyph_domains(text: str) -> list[dict]:
    contours = glyph_contours(text)
    polys = [_contour_polygon(c) for c in contours]
    domains = []
    for k, (outer, holes) in enumerate(nest(polys)):
        domains.append(
            {
                "name": f"{text}{k + 1}" if len(nest(polys)) > 1 else text,
                "outer": {"curves": [_curve_json(*piece) for piece in contours[outer]]},
                "holes": [{"curves": [_curve_json(*p) for p in contours[h]]} for h in holes],
            }
        )
    return domains


#: Letters written as JSON: name -> text, what they exercise.
GLYPHS_JSON = {
    "L": "no hole, straight lines only, one concave corner",
    "T": "no hole, straight lines, two concave corners",
    "C": "no hole, Béziers with two blunt ends",
    "S": "no hole, a long curved stroke",
    "O": "one hole, all Béziers",
    "A": "one triangular hole, slanted lines",
    "B": "two holes",
    "e": "one hole, the crossbar's sharp corner",
    "8": "two holes, curves only",
    "g": "one hole, a descender",
    "&": "one hole, concave corners and curves",
    "Q": "one hole, the tail",
    "R": "one hole, the leg",
    "%": "two regions (three holes in all): the file holds several domains",
}
#: Letters written as SVG paths (M/L/Q/Z); the SVG reader nests them.
GLYPHS_SVG = {
    "a": "one hole, curves and a stem",
    "P": "one hole",
    "4": "one triangular hole, straight lines only",
}

_GLYPH_FILE_NAMES = {"&": "ampersand", "%": "percent"}


def _glyph_file(ch: str) -> str:
    if ch in _GLYPH_FILE_NAMES:
        return _GLYPH_FILE_NAMES[ch]
    return f"{ch}_lower" if ch.islower() else ch


def write_glyphs() -> None:
    for ch, what in GLYPHS_JSON.items():
        name = f"glyph_{_glyph_file(ch)}.json"
        domains = glyph_domains(ch)
        _write_json(name, domains)
        _register(
            name,
            "lettering",
            f"DejaVu Sans '{ch}' via matplotlib TextPath, size {GLYPH_SIZE:g}",
            what,
            [1 + len(d["holes"]) for d in domains],
            _json_areas(domains),
        )
    for ch, what in GLYPHS_SVG.items():
        name = f"glyph_{_glyph_file(ch)}.svg"
        contours = glyph_contours(ch)
        paths = []
        for contour in contours:
            d = [f"M {_fmt(contour[0][1][0][0])} {_fmt(-contour[0][1][0][1])}"]
            for kind, p in contour:
                if kind == "line":
                    d.append(f"L {_fmt(p[1][0])} {_fmt(-p[1][1])}")
                else:
                    d.append(f"Q {_fmt(p[1][0])} {_fmt(-p[1][1])} {_fmt(p[2][0])} {_fmt(-p[2][1])}")
            d.append("Z")
            paths.append(" ".join(d))
        # The SVG y axis points down: write -y, the reader turns it back up.
        allpts = np.concatenate([p for c in contours for _, p in c])
        x0, y0 = allpts.min(axis=0) - 2
        x1, y1 = allpts.max(axis=0) + 2
        view = f"{_fmt(x0)} {_fmt(-y1)} {_fmt(x1 - x0)} {_fmt(y1 - y0)}"
        # One path, the contours its subpaths: a renderer paints separate paths one over
        # another, so a counter drawn as a path of its own would be painted, not a hole.
        body = f'  <path id="glyph" fill="black" fill-rule="evenodd" d="{" ".join(paths)}"/>'
        (HERE / name).write_text(
            f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{view}">\n'
            f"  <!-- DejaVu Sans '{ch}' (matplotlib TextPath, size {GLYPH_SIZE:g}) -->\n"
            f"{body}\n</svg>\n"
        )
        polys = [_contour_polygon(c) for c in contours]
        _register(
            name,
            "lettering",
            f"DejaVu Sans '{ch}' via matplotlib TextPath, size {GLYPH_SIZE:g}, as SVG Q paths",
            what,
            [1 + len(h) for _, h in nest(polys)],
            [polys[o].area - sum(polys[h].area for h in hs) for o, hs in nest(polys)],
        )


def _fmt(v: float) -> str:
    return f"{round(float(v), DIGITS):.{DIGITS}f}".rstrip("0").rstrip(".")


# --------------------------------------------------------------------------------------------
# Airfoils


def naca4(code: str):
    """``s -> (x, y)`` of a NACA 4-digit section of unit chord, closed trailing edge.

    ``s`` runs over ``[-pi, pi]``: ``x_c = (1 - cos s) / 2`` along the chord, the upper side
    for ``s > 0``, the lower for ``s < 0``; the point is smooth in ``s`` through the leading
    edge (``sqrt(x_c) = |sin(s/2)|``) and the trailing edge (``s = +-pi``) is a sharp corner.
    """
    m, p, t = int(code[0]) / 100, int(code[1]) / 10, int(code[2:]) / 100

    def point(s):
        s = np.asarray(s, dtype=float)
        xc = 0.5 * (1 - np.cos(s))
        sign = np.where(s >= 0, 1.0, -1.0)
        half = (
            5
            * t
            * (
                0.2969 * np.sin(s / 2)
                + sign * (-0.1260 * xc - 0.3516 * xc**2 + 0.2843 * xc**3 - 0.1036 * xc**4)
            )
        )
        if m == 0:
            yc = np.zeros_like(xc)
            slope = np.zeros_like(xc)
        else:
            front = xc < p
            yc = np.where(
                front,
                m / p**2 * (2 * p * xc - xc**2),
                m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * xc - xc**2),
            )
            slope = np.where(front, 2 * m / p**2 * (p - xc), 2 * m / (1 - p) ** 2 * (p - xc))
        theta = np.arctan(slope)
        return np.stack([xc - half * np.sin(theta), yc + half * np.cos(theta)], axis=-1)

    return point


def _airfoil_params(n: int) -> np.ndarray:
    """``n + 1`` parameters from the trailing edge (s = pi) over the top to s = -pi."""
    return np.linspace(math.pi, -math.pi, n + 1)


def airfoil_beziers(code: str, n: int, transform) -> list[dict]:
    """The section as ``n`` cubic Béziers (Hermite interpolation in ``s``, C1 joins)."""
    f = naca4(code)
    s = _airfoil_params(n)
    eps = 1e-6

    def deriv(si, side):
        # One-sided at the trailing edge; central elsewhere (the curve is C1 in s).
        if abs(abs(si) - math.pi) < 1e-12:
            return (f(si) - f(si - side * eps)) / (side * eps)
        return (f(si + eps) - f(si - eps)) / (2 * eps)

    curves = []
    for a, b in itertools.pairwise(s):
        ds = b - a
        p0, p3 = transform(f(a)), transform(f(b))
        d0 = transform(f(a) + deriv(a, 1) * 1e-3) - p0
        d3 = transform(f(b) + deriv(b, -1) * 1e-3) - p3
        p1 = p0 + d0 / 1e-3 * ds / 3
        p2 = p3 - d3 / 1e-3 * ds / 3
        curves.append({"type": "bezier", "points": _r([p0, p1, p2, p3])})
    curves[-1]["points"][-1] = curves[0]["points"][0]
    return curves


def airfoil_bspline(code: str, n: int, transform) -> dict:
    """The section as one cubic B-spline interpolating ``n + 1`` points (chord-length)."""
    from scipy.interpolate import make_interp_spline

    pts = transform(naca4(code)(_airfoil_params(n)))
    pts[-1] = pts[0]
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    spline = make_interp_spline(u / u[-1], pts, k=3)
    return {
        "type": "bspline",
        "degree": 3,
        "knots": np.round(spline.t, 10).tolist(),
        "points": _r(spline.c),
    }


def _placed(angle_deg: float = 0.0, chord: float = 1.0, at=(0.0, 0.0)):
    """Scale by ``chord``, pitch nose-up by ``angle_deg`` about the quarter chord, move."""
    a = math.radians(-angle_deg)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])

    def transform(p):
        p = np.asarray(p, dtype=float)
        q = (p - [0.25, 0.0]) @ rot.T + [0.25, 0.0]
        return q * chord + np.asarray(at)

    return transform


def _rectangle(x0, y0, x1, y1, names=None) -> dict:
    pts = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    names = names or [None] * 4
    curves = []
    for i in range(4):
        c = {"type": "line", "points": [pts[i], pts[(i + 1) % 4]]}
        if names[i]:
            c["name"] = names[i]
        curves.append(c)
    return {"curves": curves}


def _c_farfield(radius: float, length: float) -> dict:
    """A C-grid far field: semicircle of ``radius`` round the origin, straight to ``length``."""
    return {
        "curves": [
            {"type": "line", "points": [[0, -radius], [length, -radius]], "name": "farfield"},
            {"type": "line", "points": [[length, -radius], [length, radius]], "name": "outlet"},
            {"type": "line", "points": [[length, radius], [0, radius]], "name": "farfield"},
            {
                "type": "arc",
                "center": [0, 0],
                "radius": radius,
                "start_deg": 90,
                "sweep_deg": 180,
                "name": "inlet",
            },
        ]
    }


CHANNEL = ["wall", "outlet", "wall", "inlet"]


def write_airfoils() -> None:
    cases = [
        (
            "naca0012_channel_bezier.json",
            "0012",
            "beziers",
            0.0,
            _rectangle(-1.5, -1.0, 3.0, 1.0, CHANNEL),
            "NACA 0012 at 0°, 40 cubic Béziers, in a 4.5 x 2 channel",
        ),
        (
            "naca2412_channel_bspline.json",
            "2412",
            "bspline",
            4.0,
            _rectangle(-1.5, -1.0, 3.0, 1.0, CHANNEL),
            "NACA 2412 at 4°, one cubic B-spline through 161 points, in a 4.5 x 2 channel",
        ),
        (
            "naca4415_channel_bezier.json",
            "4415",
            "beziers",
            8.0,
            _rectangle(-1.0, -0.8, 2.5, 0.8, CHANNEL),
            "NACA 4415 at 8°, 40 cubic Béziers, in a 3.5 x 1.6 channel",
        ),
        (
            "naca2412_cgrid_bezier.json",
            "2412",
            "beziers",
            2.0,
            _c_farfield(1.5, 3.5),
            "NACA 2412 at 2°, 40 cubic Béziers, in a C-shaped far field (R 1.5, to x = 3.5)",
        ),
    ]
    for name, code, kind, angle, outer, what in cases:
        transform = _placed(angle)
        if kind == "beziers":
            hole = {"name": "airfoil", "curves": airfoil_beziers(code, 40, transform)}
        else:
            hole = {"name": "airfoil", "curves": [airfoil_bspline(code, 160, transform)]}
        domains = [{"name": f"naca{code}", "outer": outer, "holes": [hole]}]
        _write_json(name, domains)
        source = f"NACA {code} 4-digit formula, closed trailing edge"
        _register(name, "airfoil", source, what, [2], _json_areas(domains))


# --------------------------------------------------------------------------------------------
# Mechanical parts (DXF)


def _new_dxf():
    import ezdxf

    # Fixed timestamps and GUIDs: a re-run writes the same bytes.
    ezdxf.options.write_fixed_meta_data_for_testing = True
    doc = ezdxf.new("R2010", setup=True)
    doc.header["$INSUNITS"] = 4  # millimetres
    for layer, color in (("outline", 7), ("holes", 1), ("notes", 3)):
        doc.layers.add(layer, color=color)
    return doc, doc.modelspace()


OUT = {"layer": "outline"}
HOLE = {"layer": "holes"}
#: Bulge of a 90° arc (tan of a quarter of the sweep).
B90 = math.tan(math.radians(90) / 4)


def _polar(r: float, deg: float, c=(0.0, 0.0)) -> tuple[float, float]:
    a = math.radians(deg)
    return (c[0] + r * math.cos(a), c[1] + r * math.sin(a))


def _slot(msp, c, length: float, width: float, angle_deg: float = 0.0) -> None:
    """A straight slot (stadium) as a closed LWPOLYLINE with two bulge-1 ends."""
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    n = np.array([-u[1], u[0]])
    c = np.asarray(c, dtype=float)
    half, r = length / 2 - width / 2, width / 2
    pts = [c - half * u - r * n, c + half * u - r * n, c + half * u + r * n, c - half * u + r * n]
    msp.add_lwpolyline(
        [(*pts[0], 0), (*pts[1], 1.0), (*pts[2], 0), (*pts[3], 1.0)],
        format="xyb",
        close=True,
        dxfattribs=HOLE,
    )


def _rounded_rect(msp, x0, y0, x1, y1, r, attribs) -> None:
    """A rectangle with corner radius ``r`` as a closed LWPOLYLINE with 90° bulges."""
    msp.add_lwpolyline(
        [
            (x0 + r, y0, 0),
            (x1 - r, y0, B90),
            (x1, y0 + r, 0),
            (x1, y1 - r, B90),
            (x1 - r, y1, 0),
            (x0 + r, y1, B90),
            (x0, y1 - r, 0),
            (x0, y0 + r, B90),
        ],
        format="xyb",
        close=True,
        dxfattribs=attribs,
    )


def part_flange(path: Path) -> None:
    """Pipe flange: OD 165, bore 62, six bolt holes of 18 on a pitch circle of 125."""
    doc, msp = _new_dxf()
    msp.add_circle((0, 0), 82.5, dxfattribs=OUT)
    msp.add_circle((0, 0), 31.0, dxfattribs=HOLE)
    for k in range(6):
        msp.add_circle(_polar(62.5, 30 + 60 * k), 9.0, dxfattribs=HOLE)
    msp.add_text("FLANGE OD165 6x18 PCD125", height=5, dxfattribs={"layer": "notes"})
    doc.saveas(path)


def part_bracket(path: Path) -> None:
    """Mounting plate 120 x 80 with R8 corner fillets, two 30 x 10 slots and a 16 bore."""
    doc, msp = _new_dxf()
    w, h, r = 120.0, 80.0, 8.0
    msp.add_line((r, 0), (w - r, 0), dxfattribs=OUT)
    msp.add_arc((w - r, r), r, 270, 0, dxfattribs=OUT)
    msp.add_line((w, r), (w, h - r), dxfattribs=OUT)
    msp.add_arc((w - r, h - r), r, 0, 90, dxfattribs=OUT)
    # A step in the top edge: a notch 40 wide, 15 deep, sharp concave corners.
    msp.add_line((w - r, h), (80, h), dxfattribs=OUT)
    msp.add_line((80, h), (80, h - 15), dxfattribs=OUT)
    msp.add_line((80, h - 15), (40, h - 15), dxfattribs=OUT)
    msp.add_line((40, h - 15), (40, h), dxfattribs=OUT)
    msp.add_line((40, h), (r, h), dxfattribs=OUT)
    msp.add_arc((r, h - r), r, 90, 180, dxfattribs=OUT)
    msp.add_line((0, h - r), (0, r), dxfattribs=OUT)
    msp.add_arc((r, r), r, 180, 270, dxfattribs=OUT)
    _slot(msp, (25, 25), 30, 10)
    _slot(msp, (95, 25), 30, 10)
    msp.add_circle((60, 30), 8.0, dxfattribs=HOLE)
    doc.saveas(path)


def part_gasket(path: Path) -> None:
    """Cover gasket 100 x 60, R10 corners, 60 x 30 R5 window, 4 bolt holes of 8."""
    doc, msp = _new_dxf()

    _rounded_rect(msp, 0, 0, 100, 60, 10, OUT)
    _rounded_rect(msp, 20, 15, 80, 45, 5, HOLE)
    for x, y in ((8, 8), (92, 8), (92, 52), (8, 52)):
        msp.add_circle((x, y), 4.0, dxfattribs=HOLE)
    doc.saveas(path)


def part_gear(path: Path) -> None:
    """Spur gear, module 3, 20 teeth (straight flanks, tip and root arcs), 20 bore + keyway."""
    doc, msp = _new_dxf()
    z, ra, rf = 20, 33.0, 26.25
    pitch = 360.0 / z
    tip_half, root_half = 3.0, 5.5
    for i in range(z):
        c = i * pitch
        msp.add_arc((0, 0), ra, c - tip_half, c + tip_half, dxfattribs=OUT)
        msp.add_line(_polar(ra, c + tip_half), _polar(rf, c + root_half), dxfattribs=OUT)
        msp.add_arc((0, 0), rf, c + root_half, c + pitch - root_half, dxfattribs=OUT)
        msp.add_line(
            _polar(rf, c + pitch - root_half), _polar(ra, c + pitch - tip_half), dxfattribs=OUT
        )
    # Bore 20 with a 6 x 2.8 keyway (DIN 6885 for a 20 shaft).
    r, k, top = 10.0, 3.0, 12.8
    y = math.sqrt(r * r - k * k)
    a = math.degrees(math.atan2(y, k))
    msp.add_line((k, y), (k, top), dxfattribs=HOLE)
    msp.add_line((k, top), (-k, top), dxfattribs=HOLE)
    msp.add_line((-k, top), (-k, y), dxfattribs=HOLE)
    msp.add_arc((0, 0), r, 180 - a, a, dxfattribs=HOLE)
    doc.saveas(path)


def part_keyhole_plate(path: Path) -> None:
    """Wall-hanging plate 100 x 60 (R5 corners) with two keyhole slots and two screw holes."""
    doc, msp = _new_dxf()
    _rounded_rect(msp, 0, 0, 100, 60, 5, OUT)
    big, small, reach = 8.0, 3.0, 15.0
    for x0, y0 in ((25, 22), (75, 22)):
        y = math.sqrt(big * big - small * small)
        a = math.degrees(math.atan2(y, small))
        msp.add_line((x0 + small, y0 + y), (x0 + small, y0 + reach), dxfattribs=HOLE)
        msp.add_arc((x0, y0 + reach), small, 0, 180, dxfattribs=HOLE)
        msp.add_line((x0 - small, y0 + reach), (x0 - small, y0 + y), dxfattribs=HOLE)
        msp.add_arc((x0, y0), big, 180 - a, a, dxfattribs=HOLE)
    for x in (50 - 12, 50 + 12):
        msp.add_circle((x, 45), 2.5, dxfattribs=HOLE)
    doc.saveas(path)


def part_clevis(path: Path) -> None:
    """Clevis link: 20 wide shank with R5 shoulder fillets, R20 eye, pin hole 16, cross hole 6."""
    doc, msp = _new_dxf()
    msp.add_line((0, -10), (45, -10), dxfattribs=OUT)
    msp.add_arc((45, -15), 5, 0, 90, dxfattribs=OUT)
    msp.add_line((50, -15), (50, -20), dxfattribs=OUT)
    msp.add_line((50, -20), (70, -20), dxfattribs=OUT)
    msp.add_arc((70, 0), 20, -90, 90, dxfattribs=OUT)
    msp.add_line((70, 20), (50, 20), dxfattribs=OUT)
    msp.add_line((50, 20), (50, 15), dxfattribs=OUT)
    msp.add_arc((45, 15), 5, 270, 360, dxfattribs=OUT)
    msp.add_line((45, 10), (0, 10), dxfattribs=OUT)
    msp.add_line((0, 10), (0, -10), dxfattribs=OUT)
    msp.add_circle((70, 0), 8.0, dxfattribs=HOLE)
    msp.add_circle((20, 0), 3.0, dxfattribs=HOLE)
    doc.saveas(path)


def part_cam(path: Path) -> None:
    """Disc cam: R25 base circle (ARC) and a nose to R40 (one clamped cubic SPLINE, tangent
    to the base circle at both ends), 16 bore."""
    doc, msp = _new_dxf()
    r0, a = 25.0, 60.0
    p_end = np.array(_polar(r0, a))  # the spline ends here (base arc starts)
    p_start = np.array(_polar(r0, -a))  # the base arc ends here, the spline starts
    t_start = np.array([math.sin(math.radians(a)), math.cos(math.radians(a))])  # CCW tangent
    t_end = np.array([-math.sin(math.radians(a)), math.cos(math.radians(a))])
    d = 8.0
    cps = [
        p_start,
        p_start + d * t_start,
        np.array([36.0, -12.0]),
        np.array([40.0, 0.0]),
        np.array([36.0, 12.0]),
        p_end - d * t_end,
        p_end,
    ]
    msp.add_arc((0, 0), r0, a, -a, dxfattribs=OUT)
    msp.add_open_spline([(*p, 0.0) for p in cps], degree=3, dxfattribs=OUT)
    msp.add_circle((0, 0), 8.0, dxfattribs=HOLE)
    doc.saveas(path)


PARTS = {
    "part_flange.dxf": (part_flange, [8], "CIRCLE only: OD 165, bore 62, 6 x 18 on PCD 125"),
    "part_bracket.dxf": (
        part_bracket,
        [4],
        "LINE + ARC outline 120 x 80 with R8 fillets and a notch; 2 LWPOLYLINE slots; CIRCLE",
    ),
    "part_gasket.dxf": (
        part_gasket,
        [6],
        "LWPOLYLINE with bulges: 100 x 60 R10, 60 x 30 R5 window; 4 CIRCLE bolt holes",
    ),
    "part_gear.dxf": (
        part_gear,
        [2],
        "20 teeth, m = 3 (ARC tips and roots, LINE flanks); bore 20 with keyway",
    ),
    "part_keyhole_plate.dxf": (
        part_keyhole_plate,
        [5],
        "LWPOLYLINE 100 x 60 R5; two keyholes (LINE + ARC); two CIRCLE screw holes",
    ),
    "part_clevis.dxf": (
        part_clevis,
        [3],
        "LINE + ARC link: shank, R5 shoulder fillets, R20 eye; pin hole 16, cross hole 6",
    ),
    "part_cam.dxf": (
        part_cam,
        [2],
        "ARC base circle R25 + one clamped cubic SPLINE nose to R40; CIRCLE bore 16",
    ),
}


def _dxf_area(path: Path) -> float:
    """The part's area from ezdxf's own flattening: outline faces minus hole faces."""
    import ezdxf
    from shapely.geometry import LineString
    from shapely.ops import polygonize, unary_union

    def flat(e):
        if e.dxftype() == "LWPOLYLINE":
            for part in e.virtual_entities():
                yield from flat(part)
        elif e.dxftype() == "LINE":
            yield [(e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y)]
        else:  # ARC, CIRCLE, SPLINE
            yield [(v.x, v.y) for v in e.flattening(0.0005)]

    msp = ezdxf.readfile(path).modelspace()
    area = {}
    for layer in ("outline", "holes"):
        # Endpoints rounded so that the pieces of a loop meet exactly.
        lines = [
            LineString(np.round(pts, 6))
            for e in msp.query(f'*[layer=="{layer}"]')
            for pts in flat(e)
        ]
        area[layer] = sum(p.area for p in polygonize(unary_union(lines)))
    return area["outline"] - area["holes"]


def write_parts() -> None:
    import ezdxf

    for name, (draw, loops, what) in PARTS.items():
        draw(HERE / name)
        source = f"drawn with ezdxf {ezdxf.__version__} (mm)"
        _register(name, "part", source, what, loops, [_dxf_area(HERE / name)])


# --------------------------------------------------------------------------------------------
# Random polygons with holes


RANDOM_COUNT = 20


def random_polygon(seed: int) -> tuple[list, list[list]]:
    """A star-shaped polygon (5-14 vertices, radius 5-10) and 0-3 convex holes inside it."""
    from shapely.geometry import Polygon

    rng = np.random.default_rng(seed)
    k = int(rng.integers(5, 15))
    # Angles with a minimum gap, radii between half and all of 10.
    while True:
        angles = np.sort(rng.uniform(0, 2 * math.pi, k))
        gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * math.pi]]))
        if gaps.min() > 0.25 * 2 * math.pi / k:
            break
    radii = rng.uniform(5.0, 10.0, k)
    outer = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    outer_poly = Polygon(outer)
    holes: list[np.ndarray] = []
    wanted = int(rng.integers(0, 4))
    tries = 0
    margin = 0.8
    while len(holes) < wanted and tries < 200:
        tries += 1
        m = int(rng.integers(3, 8))
        r = rng.uniform(0.8, 2.2)
        c = rng.uniform(-6, 6, 2)
        a = np.sort(rng.uniform(0, 2 * math.pi, m))
        pts = c + r * np.stack([np.cos(a), np.sin(a)], axis=1)
        hole = Polygon(pts).convex_hull
        if len(hole.exterior.coords) - 1 < 3 or hole.area < 0.5:
            continue
        if not outer_poly.buffer(-margin).contains(hole):
            continue
        if any(Polygon(h).distance(hole) < 2 * margin for h in holes):
            continue
        holes.append(np.asarray(hole.exterior.coords)[:-1])
    return _r(outer), [_r(h) for h in holes]


def write_random() -> None:
    for seed in range(RANDOM_COUNT):
        outer, holes = random_polygon(seed)
        name = f"random_{seed:02d}.json"
        _write_json(name, [{"name": f"random{seed:02d}", "outer": outer, "holes": holes}])
        _register(
            name,
            "random",
            f"numpy default_rng({seed}) star-shaped polygon",
            f"{len(outer)}-gon with {len(holes)} convex hole(s)",
            [1 + len(holes)],
            _json_areas([{"outer": outer, "holes": holes}]),
        )


# --------------------------------------------------------------------------------------------


def write_all() -> None:
    for old in HERE.iterdir():
        if old.suffix in {".json", ".svg", ".dxf"}:
            old.unlink()
    write_glyphs()
    write_airfoils()
    write_parts()
    write_random()
    (HERE / "manifest.json").write_text(json.dumps(MANIFEST, indent=1, ensure_ascii=False) + "\n")


def corpus_cases() -> list[tuple[str, int]]:
    """Every ``(file, region)`` of the manifest, region 1-based."""
    manifest = json.loads((HERE / "manifest.json").read_text())
    return [(name, k + 1) for name in sorted(manifest) for k in range(len(manifest[name]["loops"]))]


def case_id(name: str, region: int, regions: int) -> str:
    """``file`` for a one-region file, ``file#k`` otherwise (the test ids)."""
    return name if regions == 1 else f"{name}#{region}"


#: The two methods the corpus is meshed by (``quadblock.mesh(..., method=...)``).
METHODS = ("ma", "offset")


def run_case(domain, divisor: float, method: str = "ma") -> dict:
    """Run the pipeline of ``method`` stage by stage on ``domain``; say which stage failed.

    A :class:`~quadblock.errors.QuadblockError` is a failure (``error``); any other exception
    is a bug and is recorded as a crash (``crash`` is then true) so that the report goes on.
    """
    import time

    from quadblock.errors import QuadblockError
    from quadblock.layout import block_layout
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.pipeline import mesh
    from quadblock.singularities import locate_singularities

    h = domain.tolerance.diagonal / divisor
    out = {"loops": len(domain.loops), "corners": len(domain.corners), "n_r": domain.n_r}
    t0 = time.perf_counter()
    stage = "singularities"
    try:
        found = locate_singularities(domain, method=method, size=h)
        out["singularities"] = len(found)
        stage = "layout"
        layout = block_layout(
            domain, found.singularities, h, method=method, assign=assign_intervals
        )
        out["blocks"] = len(layout.blocks)
        stage = "mesh"
        # The public pipeline again (it repeats the two stages above, which are cheap): what
        # fails now fails in interval assignment, transfinite meshing, smoothing or checks.
        result = mesh(domain, method=method, size=h)
    except QuadblockError as exc:
        out.update(stage=stage, error=f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # a bug: report it and go on with the next case
        out.update(stage=stage, error=f"{type(exc).__name__}: {exc}", crash=True)
    else:
        summary = result.quality.summary()
        out.update(
            quads=len(result.quads),
            min_sj=summary["scaled_jacobian_min"],
            inverted=summary["inverted"],
            fallback=result.report()["fallback"],
            blocks=len(result.layout.blocks),
        )
    out["seconds"] = time.perf_counter() - t0
    return out


def report(divisor: float, update: bool = False) -> None:
    """Mesh every region by both :data:`METHODS`, print the table and the test file's dicts.

    The table has one row per region and method. With ``update``, the table goes into
    docs/corpus.md (between its BEGIN/END marker lines). The lists of tests/test_corpus.py
    (``NEEDS_FALLBACK``, ``SLOW``) are edited by hand, never from a run: this prints what to
    compare them with.
    """
    import quadblock

    manifest = json.loads((HERE / "manifest.json").read_text())
    rows, failures, slow, crashes, fallbacks = [], [], [], [], []
    table = [
        "| shape | method | source | loops | corners | N_R | blocks | quads | min SJ | s "
        "| result |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    print("\n".join(table))
    for name in sorted(manifest):
        domains = quadblock.read(HERE / name)
        for k, domain in enumerate(domains):
            case = case_id(name, k + 1, len(domains))
            for method in METHODS:
                r = run_case(domain, divisor, method)
                rows.append((case, method, r))
                blocks = r.get("blocks", "")
                if "error" in r:
                    msg = r["error"].replace("|", "/")
                    verb = "**crashes**" if r.get("crash") else "**fails**"
                    result = f"{verb} in {r['stage']}: {msg}"
                    if r.get("crash"):
                        crashes.append((case, method, r["error"]))
                    else:
                        failures.append((case, method, f"{r['stage']}: {r['error']}"))
                    quads = sj = ""
                else:
                    result = "**fallback**" if r["fallback"] else "ok"
                    if r["fallback"]:
                        fallbacks.append((case, method))
                    quads, sj = r["quads"], f"{r['min_sj']:.3f}"
                if r["seconds"] > SLOW_SECONDS:
                    slow.append((case, method))
                table.append(
                    f"| {case} | {method} | {manifest[name]['family']} | {r['loops']} "
                    f"| {r['corners']} | {r['n_r']} | {blocks} | {quads} | {sj} "
                    f"| {r['seconds']:.1f} | {result} |"
                )
                print(table[-1], flush=True)
    regions = len(rows) // len(METHODS)
    parts, total = [], 0.0
    for method in METHODS:
        ok = sum(1 for _, m, r in rows if m == method and "error" not in r and not r["fallback"])
        seconds = sum(r["seconds"] for _, m, r in rows if m == method)
        total += seconds
        parts.append(
            f"{ok} of {regions} regions mesh by {method} without the fallback ({seconds:.0f} s)"
        )
    summary = f"{'; '.join(parts)}; {total:.0f} s in all (h = diagonal / {divisor:g})"
    source = known_failures_source(failures, slow)
    listed = ", ".join(f"{c} by {m}" for c, m in fallbacks) or "none"
    # The lists in tests/test_corpus.py are edited by hand: compare them with this.
    print(f"\n{summary}\n\nneeds the fallback: {listed}\nfailures and slow pairs:\n{source}")
    for case, method, error in crashes:
        print(f"BUG: {case} by {method} raised {error}", file=sys.stderr)
    if update:
        root = HERE.parent.parent
        _replace_between(root / "docs" / "corpus.md", "\n".join([*table, "", summary]))


def known_failures_source(failures: list[tuple[str, str, str]], slow: list[tuple[str, str]]) -> str:
    """``KNOWN_FAILURES`` and ``SLOW`` of tests/test_corpus.py as ruff-clean source.

    Both are keyed by ``(case, method)``; ``failures`` holds ``(case, method, reason)``.
    """
    lines = ["KNOWN_FAILURES: dict[tuple[str, str], str] = {"]
    for case, method, reason in failures:
        stage, message = reason.split(": ", 1)
        message = message.split(": ", 1)[1]  # drop the exception's class name
        text = f"{stage}: {message}"
        if len(text) > 90:
            text = text[:87].rsplit(" ", 1)[0] + " ..."
        key = f"({json.dumps(case)}, {json.dumps(method)})"
        entry = f"    {key}: {json.dumps(text, ensure_ascii=False)},"
        if len(entry) <= 100:
            lines.append(entry)
        else:
            lines += [f"    {key}: (", f"        {json.dumps(text, ensure_ascii=False)}", "    ),"]
    lines.append("}")
    if slow:
        lines.append("SLOW: set[tuple[str, str]] = {")
        lines += [f"    ({json.dumps(c)}, {json.dumps(m)})," for c, m in sorted(slow)]
        lines.append("}")
    else:
        lines.append("SLOW: set[tuple[str, str]] = set()")
    return "\n".join(lines)


BEGIN, END = "BEGIN generated by make_corpus.py --report", "END generated"


def _replace_between(path: Path, text: str) -> None:
    """Put ``text`` between the BEGIN and END marker lines of ``path``."""
    lines = path.read_text().splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if BEGIN in line)
    stop = next(i for i, line in enumerate(lines) if END in line and i > start)
    lines[start + 1 : stop] = [text.rstrip("\n") + "\n"]
    path.write_text("".join(lines))


#: A case whose pipeline takes longer than this (seconds) is marked slow in the tests.
SLOW_SECONDS = 3.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report", action="store_true", help="mesh the corpus, print a table")
    parser.add_argument(
        "--divisor", type=float, default=30.0, help="element size = diagonal / this (report)"
    )
    parser.add_argument(
        "--update",
        action="store_true",
        help="with --report: write the table into docs/corpus.md and the known failures into "
        "tests/test_corpus.py",
    )
    args = parser.parse_args(argv)
    if args.report:
        report(args.divisor, update=args.update)
    else:
        if os.environ.get("PYTHONHASHSEED") != "0":
            # ezdxf writes its CLASSES section in set order: fix the hash seed so that a
            # re-run writes the same bytes.
            env = {**os.environ, "PYTHONHASHSEED": "0"}
            os.execve(sys.executable, [sys.executable, __file__, *sys.argv[1:]], env)
        write_all()
        print(f"wrote {len(MANIFEST)} files to {HERE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
