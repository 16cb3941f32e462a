"""The SVG document checked and normalised before svgelements turns it into geometry.

svgelements is a renderer's parser: it reads ``NaN`` and ``inf`` as numbers, stops a path at a
stray token, ignores a transform it cannot parse and leaves ``em`` lengths unresolved. A
renderer may draw something regardless; a mesher would mesh another shape. So, on the raw
XML and before svgelements sees it:

* every number of the geometry (``d``, ``points``, lengths, ``transform``, ``viewBox``) must
  follow the SVG number grammar and be finite; a path's commands must have whole groups of
  arguments; ``points`` an even count; a negative width, height or radius, and a singular
  transform, are input errors naming the element and the attribute;
* lengths with CSS units (``px pt pc mm cm in em ex %``) are turned into user units
  (``em`` from the ``font-size`` in force, 16 px by default as in browsers; ``ex`` half of it;
  ``%`` of the nearest viewBox);
* the nesting depth and the number of elements that ``<use>`` references expand to are
  bounded (:class:`~quadblock.geometry.build.Limits`), so that a fan-out of references
  cannot take the memory of the machine;
* elements of foreign namespaces (Inkscape's, Sodipodi's, RDF metadata) are dropped, and
  names are given without namespaces, which svgelements reads the same.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from xml.etree import ElementTree

from quadblock.errors import InvalidGeometryError, ReadError
from quadblock.geometry.build import Limits

_SVG_NS = "http://www.w3.org/2000/svg"
_XLINK_NS = "http://www.w3.org/1999/xlink"
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_LENGTH = re.compile(rf"\s*({_NUMBER.pattern})\s*(px|pt|pc|mm|cm|in|em|ex|%)?\s*$", re.I)
_SEPARATOR = re.compile(r"[\s,]*")
#: User units (CSS px) per absolute unit.
_UNITS = {"px": 1.0, "pt": 4.0 / 3.0, "pc": 16.0, "mm": 96.0 / 25.4, "cm": 96.0 / 2.54, "in": 96.0}
#: Browsers' default font size: 1em = 16 px.
_FONT_SIZE = 16.0
#: Arguments of each path command.
_PATH_ARGS = {"M": 2, "L": 2, "T": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "A": 7, "Z": 0}
#: Length attributes of the geometry, with the axis a percentage refers to.
_LENGTHS = {
    "x": "x", "y": "y", "width": "x", "height": "y", "rx": "x", "ry": "y",
    "cx": "x", "cy": "y", "r": "xy", "x1": "x", "y1": "y", "x2": "x", "y2": "y",
}  # fmt: skip
_GEOMETRY_TAGS = {"svg", "rect", "circle", "ellipse", "line", "use", "symbol", "image"}
_NOT_NEGATIVE = {"width", "height", "r", "rx", "ry"}
_TRANSFORM = re.compile(r"\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)\s*,?", re.I)
_TRANSFORM_ARGS = {
    "matrix": (6,), "translate": (1, 2), "scale": (1, 2), "rotate": (1, 3),
    "skewx": (1,), "skewy": (1,),
}  # fmt: skip


class _Labels:
    """How messages name an element: ``path 'logo'`` or ``<path> 3`` (3rd path of the file)."""

    def __init__(self):
        self.counts: dict[str, int] = {}
        self.names: dict[int, str] = {}

    def add(self, element, tag: str) -> None:
        self.counts[tag] = self.counts.get(tag, 0) + 1
        element_id = element.get("id")
        self.names[id(element)] = (
            f"{tag} '{element_id}'" if element_id else f"<{tag}> {self.counts[tag]}"
        )

    def __call__(self, element) -> str:
        return self.names[id(element)]


def prepared_svg(path: Path, limits: Limits) -> bytes:
    """The document at ``path``, checked and with lengths in user units, as SVG bytes.

    Raises
    ------
    ReadError
        Not well-formed XML, not an SVG document.
    InvalidGeometryError
        A malformed or non-finite number, a negative size, a singular transform; the message
        names the element and the attribute.
    InputError
        Deeper nesting or more ``<use>`` expansion than ``limits`` allow.
    """
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise ReadError(f"{path}: not a readable SVG ({' '.join(str(exc).split())})") from exc
    except OSError as exc:
        raise ReadError(f"{path}: cannot be opened ({exc.strerror or exc})") from exc
    if _local(root.tag) != "svg" or _namespace(root.tag) not in ("", _SVG_NS):
        raise ReadError(f"{path}: not a readable SVG (the root element is <{_local(root.tag)}>)")
    labels = _Labels()
    _strip_namespaces(root, labels, limits, path)
    _check_uses(root, limits, path)
    viewport = _viewport(root)
    _normalise(root, labels, viewport, _FONT_SIZE, path)
    return ElementTree.tostring(root)


def _local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _namespace(tag) -> str:
    return tag[1:].split("}", 1)[0] if isinstance(tag, str) and tag.startswith("{") else ""


def _strip_namespaces(root, labels: _Labels, limits: Limits, path: Path) -> None:
    """Drop foreign elements and attributes, name the rest without namespaces, bound depth."""
    stack = [(root, 1)]
    labels.add(root, "svg")
    while stack:
        element, depth = stack.pop()
        limits.check(f"{path}: nesting depth of the SVG elements", depth, "max_depth")
        element.tag = _local(element.tag)
        for key in list(element.attrib):
            ns = _namespace(key)
            value = element.attrib.pop(key)
            if ns == "" or (ns == _XLINK_NS and _local(key) == "href"):
                element.attrib.setdefault(_local(key), value)
        for child in list(element):
            if not isinstance(child.tag, str) or _namespace(child.tag) not in ("", _SVG_NS):
                element.remove(child)  # comments, processing instructions, foreign elements
                continue
            labels.add(child, _local(child.tag))
            stack.append((child, depth + 1))


def _check_uses(root, limits: Limits, path: Path) -> None:
    """Bound the elements that ``<use>`` references expand to, and their nesting."""
    by_id = {e.get("id"): e for e in root.iter() if e.get("id")}
    sizes: dict[int, int] = {}

    def size(element, chain: tuple[str, ...]) -> int:
        key = id(element)
        if key in sizes:
            return sizes[key]
        limits.check(f"{path}: nesting depth of <use> references", len(chain), "max_depth")
        total = 1
        if element.tag == "use":
            target_id = (element.get("href") or "").strip().removeprefix("#")
            if target_id in chain:
                raise InvalidGeometryError(
                    f"{path}: use of '#{target_id}' refers to itself"
                    f" ({' -> '.join(f'#{c}' for c in (*chain, target_id))})"
                )
            target = by_id.get(target_id)
            if target is not None:
                total += size(target, (*chain, target_id))
        for child in element:
            total += size(child, chain)
            if total > limits.max_expansion:
                break
        sizes[key] = total
        return total

    limits.check(f"{path}: elements with <use> expanded", size(root, ()), "max_expansion")


def _viewport(element) -> tuple[float, float]:
    """Width and height that percentages refer to: the viewBox, else width and height."""
    box = _NUMBER.findall(element.get("viewBox") or "")
    if len(box) == 4 and float(box[2]) > 0 and float(box[3]) > 0:
        return float(box[2]), float(box[3])
    sizes = []
    for key in ("width", "height"):
        match = _LENGTH.match(element.get(key) or "")
        unit = (match.group(2) or "px").lower() if match else "%"
        sizes.append(float(match.group(1)) * _UNITS.get(unit, _FONT_SIZE) if unit != "%" else 100.0)
    return sizes[0], sizes[1]


def _normalise(root, labels: _Labels, viewport, font_size: float, path: Path) -> None:
    """Check the numbers of every element and write its lengths in user units (in place)."""
    stack = [(root, viewport, font_size)]
    while stack:
        element, view, size = stack.pop()
        where = f"{path}: {labels(element)}"
        size = _font_size(element, size, where)
        tag = element.tag
        if tag in _GEOMETRY_TAGS:
            for key, axis in _LENGTHS.items():
                if key in element.attrib:
                    value = _length(element.get(key), axis, view, size, f"{where}, attribute {key}")
                    if key in _NOT_NEGATIVE and value < 0:
                        raise InvalidGeometryError(
                            f"{where}, attribute {key}: negative {key} {value:g}"
                        )
                    element.set(key, repr(value))
        if "transform" in element.attrib:
            _check_transform(element.get("transform"), f"{where}, attribute transform")
        if "viewBox" in element.attrib:
            _check_view_box(element.get("viewBox"), f"{where}, attribute viewBox")
        if tag in ("polygon", "polyline") and "points" in element.attrib:
            _check_points(element.get("points"), f"{where}, attribute points")
        if tag == "path" and "d" in element.attrib:
            check_path_data(element.get("d"), f"{where}, attribute d")
        inner = _viewport(element) if tag in ("svg", "symbol") and element is not root else view
        stack.extend((child, inner, size) for child in element)


def _font_size(element, inherited: float, where: str) -> float:
    text = element.get("font-size")
    if text is None:
        return inherited
    match = _LENGTH.match(text)
    if not match:
        return inherited  # keywords (medium, larger): text only, not geometry
    value, unit = float(match.group(1)), (match.group(2) or "px").lower()
    if unit in ("em", "%"):
        return inherited * (value / 100.0 if unit == "%" else value)
    if unit == "ex":
        return inherited * value / 2.0
    return value * _UNITS[unit]


def _length(text: str, axis: str, view, font_size: float, where: str) -> float:
    """A length attribute in user units."""
    match = _LENGTH.match(text)
    if not match:
        raise InvalidGeometryError(f"{where}: {text.strip()!r} is not a length")
    value = _finite(match.group(1), where)
    unit = (match.group(2) or "px").lower()
    if unit == "%":
        w, h = view
        reference = {"x": w, "y": h}.get(axis, math.hypot(w, h) / math.sqrt(2.0))
        return value / 100.0 * reference
    if unit == "em":
        return value * font_size
    if unit == "ex":
        return value * font_size / 2.0
    return value * _UNITS[unit]


def _finite(token: str, where: str) -> float:
    value = float(token)
    if not math.isfinite(value):
        raise InvalidGeometryError(f"{where}: {token} is beyond the range of numbers")
    return value


def _numbers(text: str, where: str) -> list[float]:
    """Numbers separated by whitespace and commas; anything else is an error."""
    values, pos = [], _SEPARATOR.match(text, 0).end()
    while pos < len(text):
        match = _NUMBER.match(text, pos)
        if not match:
            raise InvalidGeometryError(f"{where}: {_token(text, pos)!r} is not a number")
        values.append(_finite(match.group(), where))
        pos = _SEPARATOR.match(text, match.end()).end()
    return values


def _token(text: str, pos: int) -> str:
    return re.match(r"[^\s,]*", text[pos:]).group() or text[pos]


def _check_points(text: str, where: str) -> None:
    values = _numbers(text, where)
    if len(values) % 2:
        raise InvalidGeometryError(f"{where}: an odd number of coordinates ({len(values)})")


def _check_view_box(text: str, where: str) -> None:
    values = _numbers(text, where)
    if len(values) != 4:
        raise InvalidGeometryError(f"{where}: needs 4 numbers, has {len(values)}")
    if values[2] < 0 or values[3] < 0:
        raise InvalidGeometryError(f"{where}: negative width or height")


def _check_transform(text: str, where: str) -> None:
    """Each transform function with its number of finite arguments and a regular matrix."""
    pos, text = 0, text.strip()
    while pos < len(text):
        match = _TRANSFORM.match(text, pos)
        if not match:
            raise InvalidGeometryError(f"{where}: cannot read {text[pos:].strip()!r}")
        name, args = match.group(1).lower(), _numbers(match.group(2), where)
        if len(args) not in _TRANSFORM_ARGS[name]:
            raise InvalidGeometryError(
                f"{where}: {match.group(1)}() takes {' or '.join(map(str, _TRANSFORM_ARGS[name]))}"
                f" numbers, not {len(args)}"
            )
        if _singular(name, args):
            raise InvalidGeometryError(f"{where}: {match.group().strip()} is singular")
        pos = match.end()


def _singular(name: str, args: list[float]) -> bool:
    """True when the transform flattens the plane (zero determinant, infinite skew)."""
    if name == "matrix":
        a, b, c, d = args[:4]
        return not abs(a * d - b * c) > 1e-12 * max(a * a + b * b, c * c + d * d, 1e-300)
    if name == "scale":
        return args[0] == 0 or args[-1] == 0
    if name in ("skewx", "skewy"):
        return math.isclose(math.cos(math.radians(args[0])), 0.0, abs_tol=1e-12)
    return False


def check_path_data(text: str, where: str) -> None:
    """Refuse path data a renderer would draw only up to an error.

    Commands must come with whole groups of arguments (``C`` six, ``A`` seven with its two
    flags ``0``/``1``...), the first must be a move-to, and every number must be finite.
    """
    pos = _SEPARATOR.match(text, 0).end()
    command = None
    while pos < len(text):
        char = text[pos]
        if char.upper() in _PATH_ARGS:
            if command is None and char not in "Mm":
                raise InvalidGeometryError(f"{where}: the path starts with {char!r}, not M")
            command, pos = char, _SEPARATOR.match(text, pos + 1).end()
            if command.upper() == "Z":
                continue
            pos = _arguments(text, pos, command, where)
        elif command is not None and command.upper() != "Z" and _NUMBER.match(text, pos):
            pos = _arguments(text, pos, command, where)
        else:
            after = f" after {command!r}" if command else ""
            raise InvalidGeometryError(
                f"{where}: unexpected {_token(text, pos)!r}{after} at character {pos + 1}"
            )


def _arguments(text: str, pos: int, command: str, where: str) -> int:
    """Read one group of ``command``'s arguments from ``pos``; return the position after."""
    count = _PATH_ARGS[command.upper()]
    for k in range(count):
        if command.upper() == "A" and k in (3, 4):
            if pos >= len(text) or text[pos] not in "01":
                found = _token(text, pos) if pos < len(text) else "the end"
                raise InvalidGeometryError(
                    f"{where}: the arc flag {k - 2} of {command!r} must be 0 or 1, not {found!r}"
                )
            pos = _SEPARATOR.match(text, pos + 1).end()
            continue
        match = _NUMBER.match(text, pos)
        if not match:
            found = repr(_token(text, pos)) if pos < len(text) else "the end"
            raise InvalidGeometryError(
                f"{where}: {command!r} needs {count} numbers, found {found} at character {pos + 1}"
            )
        _finite(match.group(), where)
        pos = _SEPARATOR.match(text, match.end()).end()
    return pos
