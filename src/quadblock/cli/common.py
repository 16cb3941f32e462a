"""Pieces the subcommands share: reading the input, choosing a region, options, messages."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from quadblock.errors import OptionError, QuadblockWarning
from quadblock.geometry.domain import Domain
from quadblock.progress import ProgressCallback, stage

#: Library parameter -> the command-line flag that sets it: a library error names the
#: parameter (``size must be a positive number``), the command line names the flag.
FLAGS = {
    "method": "--method",
    "size": "--size",
    "smooth": "--smooth",
    "region": "--region",
    "max_elements": "--max-elements",
    "sizes": "--size-on",
    "growth": "--growth",
    "layers": "--layer",
    "snap": "--snap",
    "face": "--face",
    "max_loops": "--max-loops",
    "max_segments": "--max-segments",
    "max_expansion": "--max-expansion",
    "max_depth": "--max-depth",
    "scheduler": "--scheduler",
    "workers": "--workers",
    "formats": "--format",
    "timeout": "--timeout",
}


def flagged(message: str) -> str:
    """``message`` of the library with its parameter names turned into the CLI's flags.

    The parameter that starts the message is the one it is about (not a file named like one,
    ``layers.dxf: ...``); a name with an underscore cannot be an ordinary word, so it is
    turned wherever it stands, and so is a keyword given a value (``face=7``).

    >>> flagged("size 0.001 would make 7e+06 quads, more than max_elements 5e+06")
    '--size 0.001 would make 7e+06 quads, more than --max-elements 5e+06'
    >>> flagged("size must be a positive number, not 0")
    '--size must be a positive number, not 0'
    >>> flagged("box.brep: face=7, but the model has 6 face(s)")
    'box.brep: --face 7, but the model has 6 face(s)'
    >>> flagged("snap=-0.5: must be a fraction of the diagonal in [0, 1)")
    '--snap -0.5: must be a fraction of the diagonal in [0, 1)'
    >>> flagged("size.json: no closed loop found")
    'size.json: no closed loop found'
    """
    for name, flag in FLAGS.items():
        message = re.sub(rf"(?<![-\w.]){name}=([^\s,:;()]+)", rf"{flag} \1", message)
    first = re.match(r"(\w+)\b(?!\.)", message)
    if first and first.group(1) in FLAGS:
        message = FLAGS[first.group(1)] + message[first.end() :]
    for name, flag in FLAGS.items():
        if "_" in name:
            message = re.sub(rf"(?<![-\w]){name}\b", flag, message)
    return message


def positive_number(text: str) -> float:
    """argparse type: a finite number > 0 (the message names no flag; argparse adds it)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, not {text!r}")
    return value


def patch_type_item(text: str) -> tuple[str, str]:
    """argparse type: ``NAME=TYPE`` of ``--patch-type`` (the type checked by its enum)."""
    from quadblock.errors import OptionError
    from quadblock.patches import parse_patch_type

    name, sep, kind = text.rpartition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"must be NAME=TYPE, not {text!r}")
    try:
        return name, str(parse_patch_type(kind, name=f"{text}: the type"))
    except OptionError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _from_one(text: str, what: str) -> int:
    """A whole number of 1 or more, or argparse's error naming ``what`` it must be."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be {what} from 1, not {text!r}")
    return value


def region_number(text: str) -> int:
    """argparse type: a region number, 1 or more."""
    return _from_one(text, "a region number")


def whole_number(text: str) -> int:
    """argparse type: a whole number, 1 or more."""
    return _from_one(text, "a whole number")


def add_input_arguments(parser: argparse.ArgumentParser) -> None:
    from quadblock.readers import READERS

    parser.add_argument("file", type=Path, help=f"geometry file ({' '.join(READERS)})")
    parser.add_argument(
        "--region",
        type=region_number,
        default=None,
        metavar="K",
        help="use only region K (1-based) of a file that holds several (default: all)",
    )
    parser.add_argument(
        "--farfield",
        default=None,
        metavar="SPEC",
        help="far field round a .dat airfoil, in chords: box:LxH[:UPSTREAM] or circle:R"
        " (default: box:4x2)",
    )
    add_reader_arguments(parser)


def add_reader_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of the readers (``quadblock.read``'s keywords) and their limits on work."""
    from quadblock.geometry.build import Limits

    group = parser.add_argument_group("reading")
    group.add_argument(
        "--layer",
        action="append",
        dest="layers",
        metavar="NAME",
        help="DXF: read only this layer (repeat for several; default: every layer)",
    )
    group.add_argument(
        "--snap",
        type=float,
        metavar="TOL",
        help="DXF: join curve ends closer than TOL times the diagonal (default 1e-4)",
    )
    group.add_argument(
        "--face",
        type=int,
        metavar="K",
        help="STEP/IGES/BREP: read only planar face K (1-based; default: every face)",
    )
    for name, what in (
        ("max_loops", "closed loops"),
        ("max_segments", "curves"),
        ("max_expansion", "entities made by DXF block references and SVG <use>"),
        ("max_depth", "nesting of blocks, <use>, groups and JSON"),
    ):
        default = getattr(Limits, name)
        group.add_argument(
            "--" + name.replace("_", "-"),
            type=int,
            default=default,
            metavar="N",
            help=f"refuse a file with more than N {what} (default {default:,})",
        )


def read_domains(
    args: argparse.Namespace, progress: ProgressCallback | None = None
) -> list[Domain]:
    """The domains of ``args.file``, or only region ``args.region``."""
    from quadblock.readers import read
    from quadblock.readers.airfoil import FarField

    farfield = None if args.farfield is None else FarField.parse(args.farfield)
    options = ("layers", "snap", "face", "max_loops", "max_segments", "max_expansion", "max_depth")
    with stage(progress, "reading", args.file.name), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        domains = read(args.file, farfield=farfield, **{k: getattr(args, k) for k in options})
    # Only quadblock's own warnings are news to the user; numpy's would be noise.
    args.read_warnings = [
        str(w.message) for w in caught if issubclass(w.category, QuadblockWarning)
    ]
    for message in args.read_warnings:
        print(f"warning: {message}", file=sys.stderr)
    if args.region is None:
        return domains
    if args.region > len(domains):
        held = f"{len(domains)} region" + ("s" if len(domains) != 1 else "")
        raise OptionError(f"--region {args.region}: {args.file.name} holds only {held}")
    return [domains[args.region - 1]]


def emit_json(data) -> None:
    json.dump(data, sys.stdout, indent=2)
    sys.stdout.write("\n")


def emit_region_summaries(args: argparse.Namespace, summaries: list[dict]) -> None:
    """Print the JSON of a file's regions: the first region's keys at the top, and every
    region's under ``domains`` when there are several."""
    data = {"file": str(args.file), "regions": len(summaries), **summaries[0]}
    if len(summaries) > 1:
        data["domains"] = summaries
    emit_json(data)


def emit_regions(
    args: argparse.Namespace, items: Sequence, *, summary: Callable, table: Callable
) -> None:
    """Print each region's item: ``summary(item)`` as JSON with ``--json``
    (:func:`emit_region_summaries`), else ``table(item, title)`` per region."""
    if args.json:
        emit_region_summaries(args, [summary(item) for item in items])
    else:
        for k, item in enumerate(items, 1):
            print(table(item, region_title(args, k, len(items))))


def add_output_arguments(parser: argparse.ArgumentParser, *, json_help: str, drawing: str) -> None:
    """``--json``, ``--plot PNG`` and ``--plot-window``, as ``info``, ``singularities`` and
    ``blocks`` have them; ``drawing`` says what ``--plot`` draws."""
    parser.add_argument("--json", action="store_true", help=f"{json_help} (default: off)")
    parser.add_argument(
        "--plot",
        metavar="PNG",
        help=f"{drawing}; PNG.K.png for region K of several (default: none)",
    )
    add_plot_window_argument(parser)


def region_title(args: argparse.Namespace, k: int, count: int) -> str:
    """The file's name, and which region when it holds several (or ``--region`` chose one)."""
    if args.region is not None:
        return f"{args.file.name}, region {args.region}"
    return args.file.name + (f", region {k} of {count}" if count > 1 else "")


def plot_regions(args: argparse.Namespace, items: Sequence, draw: Callable[..., None]) -> None:
    """``draw(item, path, title=..., window=...)`` for each region's item: to ``--plot``,
    or to ``PNG.K.png`` for region K of several."""
    for k, item in enumerate(items, 1):
        path = args.plot if len(items) == 1 else numbered(args.plot, k)
        draw(item, path, title=region_title(args, k, len(items)), window=args.plot_window)


def add_method_arguments(parser: argparse.ArgumentParser, *, auto: bool = False) -> None:
    """``--method`` (with ``auto``, the default, where both methods can run) and ``--size``."""
    from quadblock.singularities import METHODS

    parser.add_argument(
        "--method",
        choices=("auto", *METHODS) if auto else METHODS,
        default="auto" if auto else "ma",
        help="where the singularities come from: medial axis (ma) or inward offset"
        + (", or auto: both, keeping the better mesh" if auto else "")
        + " (default: %(default)s)",
    )
    parser.add_argument(
        "--size",
        type=float,  # checked by the library, which names the parameter
        default=None,
        metavar="H",
        help="target element size (default: 1/40 of the domain's diagonal)",
    )


def add_plot_window_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--plot-window",
        type=plot_window,
        default=None,
        metavar="X0,Y0,X1,Y1",
        help="draw only this rectangle of the domain, for a close-up; write "
        "--plot-window=X0,... when X0 is negative (default: all of it)",
    )


def plot_window(text: str) -> tuple[float, float, float, float]:
    """argparse type: ``x0,y0,x1,y1`` with x0 < x1 and y0 < y1."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 4 or not all(map(math.isfinite, values)):
        raise argparse.ArgumentTypeError(f"must be four numbers x0,y0,x1,y1, not {text!r}")
    x0, y0, x1, y1 = values
    if not (x0 < x1 and y0 < y1):
        raise argparse.ArgumentTypeError(f"must have x0 < x1 and y0 < y1, not {text!r}")
    return values


def numbered(path, k: int) -> str:
    """``path`` with ``.k`` before its extension: the picture of region k."""
    p = Path(path)
    return str(p.with_name(f"{p.stem}.{k}{p.suffix}"))
