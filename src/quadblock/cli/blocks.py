"""Decompose a domain into four-sided blocks (paper §5.2, §6.2).

Prints a summary, or the layout as JSON with --json (schema in docs/layout-format.md); --plot
draws the blocks with their partition lines.
"""

from __future__ import annotations

import argparse

from quadblock.cli.common import add_input_arguments, add_method_arguments, emit_json, read_domains


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    add_method_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the layout as JSON")
    parser.add_argument("--plot", metavar="PNG", help="draw the blocks and partition lines")


def run(args: argparse.Namespace) -> int:
    from quadblock.layout.io import layout_to_dict
    from quadblock.pipeline import decompose

    domains = read_domains(args)
    layouts = [decompose(d, method=args.method, size=args.size) for d in domains]
    if args.plot:
        from quadblock.plotting.layout import plot_layout

        for k, layout in enumerate(layouts):
            path = args.plot if len(layouts) == 1 else _numbered(args.plot, k + 1)
            plot_layout(layout, path, title=args.file.name)
    if args.json:
        data = [layout_to_dict(layout) for layout in layouts]
        emit_json(data[0] if len(data) == 1 else {"regions": len(data), "layouts": data})
    else:
        for k, layout in enumerate(layouts, 1):
            where = f" region {k}:" if len(layouts) > 1 else ""
            kinds = [v.kind for v in layout.vertices]
            print(
                f"{args.file.name}:{where} {len(layout.blocks)} blocks, {len(layout.edges)} sides,"
                f" {kinds.count('singularity')} singularities, N_R = {layout.domain.n_r}"
                f" (method {layout.method})"
            )
            for note in layout.notes:
                print(f"  note: {note}")
    return 0


def _numbered(path: str, k: int) -> str:
    from pathlib import Path

    p = Path(path)
    return str(p.with_name(f"{p.stem}.{k}{p.suffix}"))
