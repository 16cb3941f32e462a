"""Mesh a domain end to end: singularities, blocks, transfinite mesh, smoothing (paper §5-7).

The mesh is validated before anything is written (all-quad, conforming, counter-clockwise, no
inverted element, boundary on the geometry, corners with the n elements of eq. 3, interior
valences summing to eq. 1). The output format follows each -o path's extension: .vtu, .vtm,
.msh, .p3d/.xyz, .cgns, .inp, .su2, a path ending in blockMeshDict, or DIR/NAME.foam for a
whole OpenFOAM case in DIR. A file of several regions gives one mesh of them all (block ids
and patches per region, patch names region2_hole1; a blockMeshDict holds one region only);
--region K meshes region K alone. --size-on NAME=H and --growth G grade the mesh from sizes on
boundary patches (quadblock.sizing). Every output (each -o, --report and the pictures) is checked
before any work and written all together or not at all.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from contextlib import contextmanager

import numpy as np

from quadblock.cli.common import (
    add_input_arguments,
    add_method_arguments,
    add_plot_window_argument,
    patch_type_item,
    positive_number,
    read_domains,
    whole_number,
)
from quadblock.cli.progress import StageBar
from quadblock.cli.report import PICTURES, draw_picture, report_format, write_report
from quadblock.errors import OptionError, QuadblockWarning
from quadblock.meshing.extrude import Extrusion, Wedge
from quadblock.meshing.smooth import SMOOTHING_METHODS
from quadblock.options import MAX_ELEMENTS
from quadblock.progress import STAGES, stage
from quadblock.sizing import DEFAULT_GROWTH


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    add_method_arguments(parser, auto=True)
    parser.add_argument(
        "-o",
        "--output",
        action="append",
        default=[],
        metavar="OUT",
        help="mesh file to write, format by extension (repeat for several formats; "
        "default: FILE's name with .vtu, next to FILE)",
    )
    _add_sizing_arguments(parser)
    _add_mesh_arguments(parser)
    _add_extrusion_arguments(parser)
    parser.add_argument(
        "--max-elements",
        type=positive_number,
        default=MAX_ELEMENTS,
        metavar="N",
        help="refuse, before any work, a size that would make more quads than N "
        "(default: %(default)g)",
    )
    _add_report_arguments(parser)


def _add_sizing_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--size-on",
        action="append",
        type=patch_size,
        default=[],
        metavar="NAME=H",
        help="element size H on boundary patch NAME (as `quadblock info` lists the patches), "
        "spread into the domain by --growth; repeat for several patches (default: none)",
    )
    parser.add_argument(
        "--growth",
        type=float,
        default=DEFAULT_GROWTH,
        metavar="G",
        help="how fast the size grows away from a --size-on patch: neighbouring elements "
        "differ by this factor at most (default: %(default)g)",
    )


def _add_mesh_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--layers",
        action="append",
        dest="boundary_layers",  # ``layers`` is the DXF reader's --layer
        default=[],
        metavar="NAME:first=F,ratio=R,count=N",
        help="a band of wall-normal boundary layers on patch NAME: first cell F at the wall, "
        "each next cell R times thicker, N cells (or thickness=T instead of count); repeat "
        "for several patches (default: none)",
    )
    parser.add_argument(
        "--smooth",
        choices=SMOOTHING_METHODS,
        default="laplace",
        help="adapted Laplacian smoothing of §7, or none (default: %(default)s)",
    )
    parser.add_argument(
        "--patch-type",
        action="append",
        default=[],
        type=patch_type_item,
        metavar="NAME=TYPE",
        help="the type of patch NAME: wall, patch, symmetryPlane, inlet or outlet (repeat for "
        "several; `quadblock info` lists the patches; default: names starting with inlet or "
        "inflow, outlet or outflow, wall, symmetry or the word sym say their type, other "
        "holes are walls, the rest are patches)",
    )


def _add_extrusion_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--extrude",
        type=positive_number,
        metavar="DZ",
        help="write the mesh extruded DZ in z into hexahedra, with front and back patches at the "
        "ends: .vtu, .msh, .cgns, blockMeshDict and OpenFOAM cases (default: the 2D mesh; an "
        "OpenFOAM case is then one cell thick between empty patches)",
    )
    parser.add_argument(
        "--extrude-layers",
        type=whole_number,
        default=1,
        metavar="N",
        help="cells in z of --extrude (default: %(default)s)",
    )
    parser.add_argument(
        "--wedge",
        type=positive_number,
        metavar="DEG",
        help="write an axisymmetric OpenFOAM wedge of DEG degrees about the x axis (the "
        "domain drawn in y >= 0, the axis along y = 0; blockMeshDict and .foam cases only; "
        "default: none)",
    )


def _add_report_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--report",
        metavar="REPORT",
        help="write the run's report: REPORT.json as JSON, REPORT.html as one self-contained "
        "page with the zoomable mesh and blocks (default: none)",
    )
    parser.add_argument(
        "--plot", metavar="PNG", help="draw the mesh coloured by scaled Jacobian (default: none)"
    )
    parser.add_argument(
        "--plot-blocks",
        metavar="PNG",
        help="draw the mesh coloured by block, "
        "the block borders and singular nodes (default: none)",
    )
    parser.add_argument(
        "--histograms", metavar="PNG", help="draw the quality histograms (default: none)"
    )
    add_plot_window_argument(parser)


def patch_size(text: str) -> tuple[str, float]:
    """argparse type of ``--size-on``: ``NAME=H`` with H a positive number."""
    name, sep, value = text.rpartition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"must be NAME=H, not {text!r}")
    try:
        return name, positive_number(value)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{name}: size {exc}") from exc


def _layer_specs(texts: list[str]):
    """The ``--layers`` values as specs, checked before any work (exit 2 naming the value)."""
    from quadblock.layers import check_layers

    with _layers_flagged():
        return check_layers(texts) or None


@contextmanager
def _layers_flagged():
    """The library's ``layers: ...`` errors named by this command's flag, ``--layers``: the
    common flag table gives ``layers`` to the DXF reader's ``--layer``."""
    try:
        yield
    except OptionError as exc:
        text = str(exc)
        if text.startswith("layers"):
            raise OptionError("--layers" + text[len("layers") :]) from None
        raise


def run(args: argparse.Namespace) -> int:
    from quadblock.regions import regions_of

    sizes = dict(args.size_on) or None
    layers = _layer_specs(args.boundary_layers)
    plan, extrusion = _checked_outputs(args, sizes)
    with StageBar(STAGES, quiet=args.quiet, verbose=args.verbose) as bar:
        result, kept, meshed_warnings = _meshed(
            args, bar, sizes=sizes, layers=layers, plan=plan, extrusion=extrusion
        )
        regions = regions_of(result)
        warned = _write_outputs(
            args,
            bar,
            result,
            plan=plan,
            extrusion=extrusion,
            one_region=len(regions) == 1,
            meshed_warnings=meshed_warnings,
        )
    for line in [*meshed_warnings, *kept, *warned]:
        print(f"warning: {line}", file=sys.stderr)
    if args.verbose:
        parts = ("intervals", "transfinite", "smoothing", "validation")
        inside = ", ".join(f"{k} {result.seconds[k]:.3f} s" for k in parts)
        print(f"  meshing: {inside}", file=sys.stderr)
    if not args.quiet:
        _print_summary(args, result, regions)
    return 0


def _checked_outputs(args: argparse.Namespace, sizes: dict | None):
    """The options and every output checked before any work: ``(plan, extrusion)``."""
    from quadblock.cli.outputs import plan_outputs
    from quadblock.options import check_options

    check_options(
        method=args.method, size=args.size, smooth=args.smooth, sizes=sizes, growth=args.growth
    )
    if not args.output:
        # As gmsh does: the mesh goes next to the input, named after it.
        args.output = [str(args.file.with_suffix(".vtu"))]
    if args.report:
        report_format(args.report)
    plan = plan_outputs(args)
    return plan, _extrusion(args, plan)


def _meshed(args: argparse.Namespace, bar: StageBar, *, sizes, layers, plan, extrusion):
    """``(result, kept, meshed)``: the mesh of the input's domains, the warnings of the outputs
    that keep one region of several, and the library's own warnings while meshing."""
    from quadblock.cli.outputs import check_several_regions
    from quadblock.pipeline import mesh

    domains = read_domains(args, bar)
    if isinstance(extrusion, Wedge):  # before any work: the whole domain on one side
        for domain in domains:
            x0, y0, x1, y1 = domain.bounds
            extrusion.on_axis(np.array([[x0, y0], [x1, y1]]))
    kept = []
    if len(domains) > 1:
        kept = check_several_regions(plan, f"{args.file.name} holds {len(domains)} regions")
    with _layers_flagged(), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", QuadblockWarning)
        result = mesh(
            domains,
            method=args.method,
            size=args.size,
            smooth=args.smooth,
            sizes=sizes,
            growth=args.growth,
            max_elements=args.max_elements,
            patch_types=dict(args.patch_type),
            layers=layers,
            progress=bar,
        )
    # The library's own warnings (a band with fewer layers than asked), each once.
    meshed = [str(w.message) for w in caught if issubclass(w.category, QuadblockWarning)]
    return result, kept, list(dict.fromkeys(meshed))


def _write_outputs(
    args: argparse.Namespace,
    bar: StageBar,
    result,
    *,
    plan,
    extrusion,
    one_region: bool,
    meshed_warnings: list[str],
) -> list[str]:
    """Write every output of ``plan``, all or none; the warnings raised while writing."""
    from quadblock.cli.outputs import name_mapping, writing
    from quadblock.writers.registry import write_mesh

    # A blockMeshDict (alone or in a case) is one region's layout: several have none.
    layout, intervals = (result.layout, result.intervals) if one_region else (None, None)
    with stage(bar, "writing", f"{len(args.output)} file(s)"), writing() as warned:
        for out, fmt in plan.meshes:
            write_mesh(
                out,
                result.mesh,
                layout=layout,
                quality=result.quality,
                file_format=fmt,
                intervals=intervals,
                extrusion=extrusion,
            )
        if args.report:
            names = name_mapping(plan, result.mesh, layout, extrusion)
            extra = {"outputs": names, "warnings": [*args.read_warnings, *meshed_warnings]}
            write_report(args.report, result, title=args.file.name, extra=extra)
        for kind in PICTURES:
            if getattr(args, kind):
                draw_picture(
                    kind, getattr(args, kind), result, title=args.file.name, window=args.plot_window
                )
    return warned


def _print_summary(args: argparse.Namespace, result, regions) -> None:
    s = result.quality.summary()
    several = f", {len(regions)} regions" if len(regions) > 1 else ""
    print(
        f"{args.file.name}: {result.mesh.n_quads} quads, {result.mesh.n_points} nodes, "
        f"{result.mesh.n_blocks} blocks{several}, N_R = {sum(r.domain.n_r for r in regions)}, "
        f"valences {s['valence']}"
    )
    print(
        f"  scaled Jacobian min {s['scaled_jacobian_min']:.3f} avg {s['scaled_jacobian_avg']:.3f}"
        f" ({s['scaled_jacobian_pct_above_0.95']:.1f}% > 0.95), min angle "
        f"{s['min_angle_min']:.1f} deg, aspect ratio max {s['aspect_ratio_max']:.2f}"
    )
    for k, part in enumerate(regions, 1):
        if len(regions) > 1:
            blocks = f"{part.mesh.n_blocks} block" + ("s" if part.mesh.n_blocks != 1 else "")
            print(f"  region {k}: {part.mesh.n_quads} quads, {blocks}")
        for measure in part.layer_measures():
            print(f"  {measure.summary()}")
        for note in part.layout.notes:
            print(f"  note: {note}")
    for out in [*args.output, *([args.report] if args.report else [])]:
        print(f"  wrote {out}")


def _extrusion(args: argparse.Namespace, plan):
    """``--extrude`` as an :class:`~quadblock.meshing.extrude.Extrusion`, checked against
    every output before any work (OptionError: exit 2)."""
    from quadblock.errors import OptionError
    from quadblock.writers.registry import check_extrusion

    if args.wedge is not None:
        if args.extrude is not None:
            raise OptionError("--wedge and --extrude are two ways out: give one of them")
        if args.extrude_layers != 1:
            raise OptionError("--extrude-layers goes with --extrude, not --wedge (one cell)")
        extrusion: Extrusion | Wedge = Wedge(args.wedge)
    elif args.extrude is None:
        if args.extrude_layers != 1:
            raise OptionError("--extrude-layers needs --extrude DZ")
        return None
    else:
        extrusion = Extrusion(args.extrude, args.extrude_layers)
    for out, fmt in plan.meshes:
        check_extrusion(fmt, extrusion, out)
    return extrusion
