"""Fuzz the readers for a fixed time: every input must read or raise an InputError.

Run: ``PYTHONPATH=src python bench/fuzz_readers.py [--seconds 60] [--format svg]``.

hypothesis generates documents from small grammars of each format (valid structure with
hostile numbers and tokens: NaN, inf, 1e308, huge integers, odd counts, stray letters, deep
nesting, negative sizes, BOMs), writes each to a file and calls :func:`quadblock.read`.
Anything but a list of domains or an :class:`~quadblock.errors.InputError` (or a
QuadblockWarning) is a crash: it is printed with the input, and becomes a test in
tests/test_read_*.py. A run prints how many inputs it tried and how many crashed.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
import traceback
import warnings
from pathlib import Path

from hypothesis import strategies as st

from quadblock.errors import InputError
from quadblock.readers import read

NUMBERS = st.one_of(
    st.integers(-5, 5).map(str),
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda v: f"{v:.6g}"),
    st.sampled_from(
        ["NaN", "nan", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e999", "1e", ".", "-",
         "+.5e-3", "0x10", "1_0", "9" * 50, "", "  ", "1,2"]
    ),
)  # fmt: skip
COMMANDS = st.sampled_from([*"MmLlHhVvCcSsQqTtAaZzX", "", " ", ","])


@st.composite
def svg_documents(draw) -> str:
    d = " ".join(
        draw(COMMANDS) + " " + " ".join(draw(st.lists(NUMBERS, max_size=7)))
        for _ in range(draw(st.integers(1, 8)))
    )
    points = " ".join(draw(st.lists(NUMBERS, min_size=0, max_size=9)))
    transform = draw(
        st.sampled_from(["", "scale({})", "matrix({0} 0 0 {0} 0 0)", "rotate({})", "skewX({})"])
    ).format(draw(NUMBERS))
    size = draw(NUMBERS)
    unit = draw(st.sampled_from(["", "px", "em", "ex", "%", "mm", "in", "pt", "q"]))
    depth = draw(st.integers(0, 3)) * draw(st.sampled_from([1, 10, 200]))
    body = (
        f'<path fill-rule="{draw(st.sampled_from(["nonzero", "evenodd", "x"]))}" d="{d}"/>'
        f'<polygon points="{points}" transform="{transform}"/>'
        f'<rect id="r" width="{size}{unit}" height="{draw(NUMBERS)}" rx="{draw(NUMBERS)}"/>'
        f'<circle r="{draw(NUMBERS)}" cx="{draw(NUMBERS)}"/>'
        + draw(st.sampled_from(["", '<use href="#r"/>', '<use href="#g"/>']))
    )
    body = '<g id="g">' * depth + body + "</g>" * depth
    root = draw(st.sampled_from(["", 'viewBox="0 0 {0} {0}"', 'width="{0}em"'])).format(size)
    return f'<svg xmlns="http://www.w3.org/2000/svg" {root}>{body}</svg>'


JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=3)),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=3), children, max_size=3)
    ),
    max_leaves=12,
)


@st.composite
def json_documents(draw) -> str:
    point = st.lists(
        st.one_of(st.floats(), st.integers(), st.text(max_size=2)), min_size=0, max_size=3
    )
    outer = draw(st.one_of(st.lists(point, max_size=6), JSON_VALUES))
    curve = st.fixed_dictionaries(
        {
            "type": st.sampled_from(
                ["line", "arc", "circle", "bezier", "bspline", "elliptical_arc", "x"]
            ),
            "points": st.lists(point, max_size=5),
            "center": point,
            "radius": st.one_of(st.floats(), st.integers()),
            "degree": st.integers(-1, 4),
            "knots": st.lists(st.floats(), max_size=8),
        }
    )
    document = {
        "outer": draw(
            st.one_of(
                st.just(outer), st.fixed_dictionaries({"curves": st.lists(curve, max_size=3)})
            )
        ),
        "holes": draw(st.one_of(st.lists(st.lists(point, max_size=4), max_size=3), JSON_VALUES)),
        "name": draw(JSON_VALUES),
    }
    text = json.dumps(document, allow_nan=True)
    if draw(st.booleans()):
        text = "[" * draw(st.integers(0, 3000)) + text
    return text


@st.composite
def geojson_documents(draw) -> str:
    ring = st.lists(
        st.lists(st.one_of(st.floats(), st.integers(-200, 200)), max_size=3), max_size=6
    )
    kind = draw(
        st.sampled_from(
            ["Polygon", "MultiPolygon", "LineString", "Point", "GeometryCollection", "Nope"]
        )
    )
    coordinates = draw(st.one_of(st.lists(ring, max_size=3), JSON_VALUES))
    geometry = {"type": kind, "coordinates": coordinates}
    feature = {"type": "Feature", "properties": draw(JSON_VALUES), "geometry": geometry}
    return json.dumps(
        draw(
            st.sampled_from(
                [geometry, feature, {"type": "FeatureCollection", "features": [feature]}]
            )
        )
    )


@st.composite
def dxf_documents(draw) -> bytes:
    import io

    import ezdxf

    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    value = st.one_of(st.floats(-10, 10), st.sampled_from([0.0, 1e-9, 1e300]))
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.sampled_from(["line", "circle", "arc", "poly", "insert", "hatch"]))
        if kind == "line":
            msp.add_line((draw(value), draw(value), draw(value)), (draw(value), draw(value)))
        elif kind == "circle":
            msp.add_circle(
                (draw(value), draw(value)),
                draw(value),
                dxfattribs={"extrusion": (0, 0, draw(st.sampled_from([1, -1])))},
            )
        elif kind == "arc":
            msp.add_arc((draw(value), draw(value)), draw(value), draw(value) * 36, draw(value) * 36)
        elif kind == "poly":
            pts = [
                (draw(value), draw(value), 0, 0, draw(value))
                for _ in range(draw(st.integers(0, 5)))
            ]
            msp.add_lwpolyline(pts, format="xyseb", close=draw(st.booleans()))
        elif kind == "insert":
            name = f"B{len(doc.blocks)}"
            block = doc.blocks.new(name)
            block.add_circle((0, 0), 1)
            msp.add_blockref(name, (draw(value), draw(value))).grid(
                size=(draw(st.integers(1, 3)), 2), spacing=(3, 3)
            )
        else:
            hatch = msp.add_hatch()
            hatch.paths.add_polyline_path(
                [(draw(value), draw(value)) for _ in range(3)], is_closed=True
            )
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode()


FORMATS = {
    "svg": svg_documents(),
    "json": json_documents(),
    "geojson": geojson_documents(),
    "dxf": dxf_documents(),
}


def fuzz(fmt: str, seconds: float, folder: Path) -> tuple[int, list[str]]:
    """Try inputs of one format for ``seconds``; return the count and the crashes.

    Inputs are drawn one at a time with ``example()``: a search that shrinks is not wanted
    here (a crash is printed whole and made a test by hand), and a time budget is.
    """
    tried, crashes = 0, []
    deadline = time.monotonic() + seconds
    strategy = st.tuples(FORMATS[fmt], st.booleans())
    path = folder / f"fuzz.{fmt}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # NonInteractiveExampleWarning, QuadblockWarning
        while time.monotonic() < deadline:
            document, bom = strategy.example()
            data = document if isinstance(document, bytes) else document.encode("utf-8")
            path.write_bytes((b"\xef\xbb\xbf" if bom and fmt != "dxf" else b"") + data)
            tried += 1
            try:
                read(path)
            except InputError as exc:
                if "\n" in str(exc):
                    crashes.append(f"a message of several lines: {exc!r}\n  input: {data[:300]!r}")
            except Exception as exc:  # a crash: the reader did not know this input is bad
                where = traceback.format_exc(limit=-3)
                crashes.append(f"{type(exc).__name__}: {exc}\n  input: {data[:300]!r}\n{where}")
    return tried, crashes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="budget per format")
    parser.add_argument("--format", choices=sorted(FORMATS), action="append")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for fmt in args.format or sorted(FORMATS):
            tried, crashes = fuzz(fmt, args.seconds, Path(folder))
            # One report per kind of crash (its first line), with the first input that made it.
            kinds = {crash.split("\n", 1)[0]: crash for crash in reversed(crashes)}
            print(f"{fmt}: {tried} inputs in {args.seconds:g} s, {len(crashes)} crashes")
            for crash in kinds.values():
                print("  " + crash.replace("\n", "\n  "))


if __name__ == "__main__":
    main()
