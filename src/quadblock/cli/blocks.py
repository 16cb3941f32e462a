"""Decompose a domain into four-sided blocks (paper §5.2, §6.2).

Prints a summary, or the layout as JSON with --json (schema in docs/layout-format.md); --plot
draws the blocks with their partition lines.
"""

from __future__ import annotations

import argparse

from quadblock.cli.common import (
    add_input_arguments,
    add_method_arguments,
    add_output_arguments,
    emit_json,
    plot_regions,
    read_domains,
)
from quadblock.cli.progress import StageBar


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    add_method_arguments(parser)
    add_output_arguments(
        parser, json_help="print the layout as JSON", drawing="draw the blocks and partition lines"
    )


def run(args: argparse.Namespace) -> int:
    from quadblock.layout.io import layout_to_dict
    from quadblock.layout.model import VertexKind
    from quadblock.options import check_options
    from quadblock.pipeline import decompose

    check_options(method=args.method, size=args.size)
    stages = ["reading", "singularities", "partition"]
    with StageBar(stages, quiet=args.quiet, verbose=args.verbose) as bar:
        domains = read_domains(args, bar)
        layouts = [decompose(d, method=args.method, size=args.size, progress=bar) for d in domains]
    if args.plot:
        from quadblock.plotting.layout import plot_layout

        plot_regions(args, layouts, plot_layout)
    if args.json:
        from quadblock.meshing.intervals import assign_intervals
        from quadblock.sizing import resolve_size

        # The interval counts the mesh would have, for the layout's measures.
        data = [
            layout_to_dict(layout, assign_intervals(layout, resolve_size(layout.domain, args.size)))
            for layout in layouts
        ]
        emit_json(data[0] if len(data) == 1 else {"regions": len(data), "layouts": data})
    else:
        for k, layout in enumerate(layouts, 1):
            where = f" region {k}:" if len(layouts) > 1 else ""
            singular = sum(v.kind is VertexKind.SINGULARITY for v in layout.vertices)
            print(
                f"{args.file.name}:{where} {len(layout.blocks)} blocks, {len(layout.edges)} sides,"
                f" {singular} singularities, N_R = {layout.domain.n_r}"
                f" (method {layout.method})"
            )
            for note in layout.notes:
                print(f"  note: {note}")
    return 0
