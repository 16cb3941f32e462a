"""Describe a domain: its loops, curves, corners (eq. 3), chi and N_R (eq. 1).

Prints a table, or JSON with --json; --plot draws the domain with each corner labelled by n.
"""

from __future__ import annotations

import argparse

from quadblock.cli.common import (
    add_input_arguments,
    add_output_arguments,
    emit_regions,
    plot_regions,
    read_domains,
)
from quadblock.cli.progress import StageBar
from quadblock.geometry.domain import Domain
from quadblock.patches import domain_patch_types


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    add_output_arguments(
        parser,
        json_help="print JSON instead of a table",
        drawing="draw the domain and its corners, one picture per region",
    )


def domain_summary(domain: Domain) -> dict:
    """The JSON description of one domain.

    Keys: ``name``, ``chi``, ``n_r``, ``holes``, ``area``, ``bounds``, ``corners`` (each with
    ``x``, ``y``, ``angle_deg``, ``n``, ``loop``, ``curve``), ``loops`` (their curves) and
    ``patches`` (each patch's type by convention, :mod:`quadblock.patches`).
    """
    loops = []
    for index, loop in enumerate(domain.loops):
        loops.append(
            {
                "index": index,
                "role": "outer" if index == 0 else "hole",
                "label": loop.label,
                "length": loop.length,
                "curves": [
                    {
                        "kind": curve.kind,
                        "name": name,
                        "length": curve.length,
                        "start": curve.start.tolist(),
                        "end": curve.end.tolist(),
                    }
                    for curve, name in zip(loop.curves, loop.names, strict=True)
                ],
            }
        )
    return {
        "name": domain.name,
        "chi": domain.chi,
        "n_r": domain.n_r,
        "holes": len(domain.holes),
        "area": domain.area,
        "bounds": list(domain.bounds),
        "corners": [
            {
                "x": c.point[0],
                "y": c.point[1],
                "angle_deg": c.angle_deg,
                "n": c.n,
                "loop": c.loop,
                "curve": c.curve,
            }
            for c in domain.corners
        ],
        "loops": loops,
        "patches": {name: str(kind) for name, kind in domain_patch_types(domain).items()},
    }


def _table(domain: Domain, title: str) -> str:
    lines = [title, f"  chi = {domain.chi}   N_R = {domain.n_r}   area = {domain.area:.6g}"]
    for index, loop in enumerate(domain.loops):
        role = "outer" if index == 0 else f"hole {index}"
        lines.append(f"  {role} ({loop.label}): {len(loop)} curves, length {loop.length:.6g}")
        for k, (curve, name) in enumerate(zip(loop.curves, loop.names, strict=True), 1):
            x0, y0 = curve.start
            named = f"  [{name}]" if name else ""
            lines.append(
                f"    {k:4d}  {curve.kind:<15s} from ({x0:.6g}, {y0:.6g})  "
                f"length {curve.length:.6g}{named}"
            )
    kinds = domain_patch_types(domain)
    lines.append("  patches: " + ", ".join(f"{name} ({kind})" for name, kind in kinds.items()))
    lines.append(f"  corners: {len(domain.corners)}")
    if domain.corners:
        lines.append(f"    {'loop':>4s} {'x':>12s} {'y':>12s} {'angle':>9s} {'n':>2s}")
        for c in domain.corners:
            lines.append(
                f"    {c.loop:4d} {c.point[0]:12.6g} {c.point[1]:12.6g} {c.angle_deg:9.3f} {c.n:2d}"
            )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    with StageBar(["reading"], quiet=args.quiet, verbose=args.verbose) as bar:
        domains = read_domains(args, bar)
    if args.plot:
        from quadblock.plotting.domain import plot_domain

        plot_regions(args, domains, plot_domain)
    emit_regions(args, domains, summary=domain_summary, table=_table)
    return 0
