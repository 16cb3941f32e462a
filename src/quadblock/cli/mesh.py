"""Mesh a domain end to end: singularities, blocks, transfinite mesh, smoothing (paper §5-7).

The mesh is validated before anything is written (all-quad, conforming, counter-clockwise, no
inverted element, boundary on the geometry, corners with the n elements of eq. 3, interior
valences summing to eq. 1). The output format follows each -o path's extension: .vtu, .vtm,
.msh, .p3d/.xyz, .cgns, .inp, or a path ending in blockMeshDict.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from quadblock.cli.common import add_input_arguments, add_method_arguments, read_domains


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    add_method_arguments(parser)
    parser.add_argument(
        "-o",
        "--output",
        action="append",
        default=[],
        metavar="OUT",
        help="mesh file to write (repeat for several formats)",
    )
    parser.add_argument("--smooth", choices=("none", "laplace"), default="laplace")
    parser.add_argument("--report", metavar="JSON", help="write the run's report as JSON")
    parser.add_argument("--plot", metavar="PNG", help="draw the mesh")
    parser.add_argument("--plot-blocks", metavar="PNG", help="draw the block layout")
    parser.add_argument("--histograms", metavar="PNG", help="draw the quality histograms")


def run(args: argparse.Namespace) -> int:
    from quadblock.pipeline import mesh
    from quadblock.writers import atomic_path
    from quadblock.writers.registry import format_of, write_mesh

    for out in args.output:
        format_of(out)  # an unknown extension is bad input: say so before any work
    (domain, *others) = read_domains(args)
    if others:
        from quadblock.errors import OptionError

        raise OptionError(
            f"{args.file.name} holds {len(others) + 1} regions: choose one with --region K"
        )
    result = mesh(domain, method=args.method, size=args.size, smooth=args.smooth)
    for out in args.output:
        write_mesh(out, result.mesh, layout=result.layout, quality=result.quality)
    if args.report:
        with atomic_path(args.report) as tmp:
            Path(tmp).write_text(json.dumps(result.report(), indent=2) + "\n", encoding="utf-8")
    if args.plot:
        from quadblock.plotting.mesh import plot_mesh

        plot_mesh(result, args.plot, title=args.file.name)
    if args.plot_blocks:
        from quadblock.plotting.layout import plot_layout

        plot_layout(result.layout, args.plot_blocks, title=args.file.name)
    if args.histograms:
        from quadblock.plotting.quality import histograms

        histograms(result.quality, args.histograms)
    s = result.quality.summary()
    print(
        f"{args.file.name}: {result.mesh.n_quads} quads, {result.mesh.n_points} nodes, "
        f"{len(result.layout.blocks)} blocks, N_R = {domain.n_r}, valences {s['valence']}"
    )
    print(
        f"  scaled Jacobian min {s['scaled_jacobian_min']:.3f} avg {s['scaled_jacobian_avg']:.3f}"
        f" ({s['scaled_jacobian_pct_above_0.95']:.1f}% > 0.95), min angle "
        f"{s['min_angle_min']:.1f} deg, aspect ratio max {s['aspect_ratio_max']:.2f}"
    )
    for note in result.layout.notes:
        print(f"  note: {note}")
    for out in args.output:
        print(f"  wrote {out}")
    return 0
