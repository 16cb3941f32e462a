"""Locate the singularities a quad mesh of a domain needs (paper §5.1: medial axis).

Prints N_R (eq. 1), the tracks by type and every singularity (+1: valence 5, -1: valence 3),
or JSON with --json; --plot draws the medial axis, the tracks coloured by type, the medial
radii coloured by the elements of their medial angle, and the singularities.
"""

from __future__ import annotations

import argparse

from quadblock.cli.common import (
    add_input_arguments,
    add_method_arguments,
    add_output_arguments,
    emit_regions,
    plot_regions,
    read_domains,
)
from quadblock.cli.progress import StageBar
from quadblock.progress import stage


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    add_method_arguments(parser)
    add_output_arguments(
        parser,
        json_help="print JSON instead of a table",
        drawing="draw the medial axis and tracks (ma) or the offset pattern (offset), and the "
        "singularities",
    )


def track_counts(found) -> dict[str, int]:
    """Tracks of each type (§5.1) when the method made tracks, else an empty dict."""
    tracks = getattr(found.details, "tracks", None)
    if tracks is None:
        return {}
    return {str(t): c for t, c in tracks.counts().items()}


def singularity_summary(found) -> dict:
    """The JSON description of one :class:`~quadblock.singularities.SingularitySet`."""
    return {
        "name": found.domain.name,
        "method": found.method,
        "size": found.size,
        "n_r": found.n_r,
        "index_sum": found.index_sum,
        "positive": found.positive,
        "negative": found.negative,
        "tracks": track_counts(found),
        "singularities": [
            {
                "x": s.point[0],
                "y": s.point[1],
                "index": s.index,
                "source": s.source,
                "source_id": s.source_id,
                "radii": [list(r) for r in s.radii],
            }
            for s in found.singularities
        ],
    }


def _table(found, title: str) -> str:
    counts = track_counts(found)
    lines = [
        title,
        f"  N_R = {found.n_r}: {found.positive} x (+1, valence 5), "
        f"{found.negative} x (-1, valence 3)   method {found.method}, size {found.size:.4g}",
    ]
    if counts:
        lines.append("  tracks: " + ", ".join(f"type {t}: {c}" for t, c in counts.items()))
    if found.singularities:
        lines.append(f"    {'index':>5s} {'x':>12s} {'y':>12s}  source")
        for s in found.singularities:
            lines.append(
                f"    {s.index:+5d} {s.point[0]:12.6g} {s.point[1]:12.6g}  {s.source} {s.source_id}"
            )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from quadblock.options import check_options
    from quadblock.singularities import locate_singularities

    check_options(method=args.method, size=args.size)
    with StageBar(["reading", "singularities"], quiet=args.quiet, verbose=args.verbose) as bar:
        domains = read_domains(args, bar)
        results = []
        for d in domains:
            with stage(bar, "singularities", d.name or ""):
                results.append(locate_singularities(d, method=args.method, size=args.size))
    if args.plot:
        plot_regions(args, results, _plot)
    emit_regions(args, results, summary=singularity_summary, table=_table)
    return 0


def _plot(found, path, *, title: str, window) -> None:
    """The medial axis and tracks (ma) or the offset pattern (offset) of one region."""
    if found.method == "offset":
        from quadblock.plotting.offset import plot_offset

        plot_offset(found.details, found.singularities, path, title=title, window=window)
    else:
        from quadblock.plotting.medial import plot_medial

        plot_medial(found, path, title=title, window=window)
