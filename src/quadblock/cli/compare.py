"""Compare the MA and offset methods with Gmsh's quad meshers at one element count (paper §8).

Meshes the domain with the medial-axis method (the reference), the inward-offset method, Gmsh's
Frontal-Delaunay + Blossom recombination (paving-like) and Gmsh's quasi-structured cross-field
mesher; each Gmsh size is adjusted until its element count is within 2% of the MA mesh's.
Every mesh is measured by quadblock's own quality code (the table of the paper's Figs 24-26,
interior irregular nodes, leftover triangles, inverted elements, wall time). Writes
DIR/meshes.png, DIR/histograms.png and DIR/compare.json (DIR defaults to compare-<stem>/) and
prints the table (--json: as JSON). A method that cannot run says so in its row:
"unavailable: ..." (gmsh missing: pip install 'quadblock[peers]') or "failed: ..."; the exit
status is 0 unless the MA mesh, the reference, failed (1).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from quadblock.cli.common import add_input_arguments, emit_json, read_domains
from quadblock.meshing.smooth import SMOOTHING_METHODS

#: Column headers of the text table.
SHORT = {
    "ma": "MA",
    "offset": "offset",
    "gmsh-paving": "Gmsh FD+Blossom",
    "gmsh-quasi-structured": "Gmsh quasi-struct.",
}

#: Lines of the text table: (heading, row key, format).
LINES = (
    ("elements", "elements", "d"),
    ("  vs MA (%)", "elements_vs_ma_pct", "+.1f"),
    ("leftover triangles", "triangles", "d"),
    ("SJ > 0.95 (%)", "scaled_jacobian_pct_above_0.95", ".2f"),
    ("SJ < 0.85 (%)", "scaled_jacobian_pct_below_0.85", ".2f"),
    ("SJ min", "scaled_jacobian_min", ".3f"),
    ("SJ avg", "scaled_jacobian_avg", ".3f"),
    ("min angle min (deg)", "min_angle_min", ".2f"),
    ("min angle avg (deg)", "min_angle_avg", ".2f"),
    ("aspect ratio avg", "aspect_ratio_avg", ".3f"),
    ("aspect ratio max", "aspect_ratio_max", ".3f"),
    ("inverted", "inverted", "d"),
    ("irregular interior nodes", "irregular_nodes", "d"),
    ("valences (interior)", "valence", "valence"),
    ("wall time (s)", "seconds", ".3f"),
    ("  all tries (s)", "seconds_total", ".3f"),
    ("tries", "tries", "d"),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    parser.add_argument(
        "--size",
        type=float,  # checked by the library, which names the parameter
        default=None,
        metavar="H",
        help="target element size of the MA mesh (default: 1/40 of the domain's diagonal)",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="directory of meshes.png, histograms.png, compare.json (default: compare-<stem>/)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print the table as JSON (default: off)"
    )
    parser.add_argument(
        "--smooth",
        choices=SMOOTHING_METHODS,
        default="laplace",
        help="smoothing of quadblock's meshes: adapted Laplacian (§7) or none "
        "(default: %(default)s)",
    )


def run(args: argparse.Namespace) -> int:
    from quadblock.compare import compare
    from quadblock.errors import OptionError
    from quadblock.plotting.compare import plot_histograms, plot_meshes
    from quadblock.writers import atomic_path

    (domain, *others) = read_domains(args)
    if others:
        raise OptionError(
            f"{args.file.name} holds {len(others) + 1} regions: choose one with --region K"
        )
    result = compare(domain, size=args.size, smooth=args.smooth)
    data = {**result.to_dict(), "source": str(args.file), "region": args.region}
    out = args.output if args.output is not None else Path(f"compare-{args.file.stem}")
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "compare.json") as tmp:
        tmp.write_text(json.dumps(_finite(data), indent=2) + "\n", encoding="utf-8")
    plot_meshes(result, out / "meshes.png", title=f"{args.file.name}, h = {result.size:.4g}")
    plot_histograms(result, out / "histograms.png")
    if args.json:
        emit_json(_finite(data))
    else:
        print(format_table(data, args.file.name))
        for name in ("meshes.png", "histograms.png", "compare.json"):
            print(f"  wrote {out / name}")
    for r in result.results:
        if r.status.startswith("failed"):
            print(f"warning: {r.method}: {r.status}", file=sys.stderr)
    # Without the MA mesh there is no reference count: the comparison did not happen.
    return 0 if result.result("ma").ok else 1


def _finite(value):
    """``value`` with NaN and infinities as None, so that the JSON is standard."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _cell(row: dict, key: str, fmt: str) -> str:
    value = row.get(key)
    if row["status"] != "ok":
        return row["status"].split(":", 1)[0] if key == "elements" else ""
    if value is None:
        return "-"
    if fmt == "valence":
        return " ".join(f"{v}:{c}" for v, c in sorted(value.items(), key=lambda kv: int(kv[0])))
    if fmt == "d":
        return f"{int(value):d}"
    return format(float(value), fmt)


def format_table(data: dict, name: str = "") -> str:
    """The comparison ``data`` (``Comparison.to_dict()``) as an aligned text table."""
    rows = data["rows"]
    heading = max(len(line[0]) for line in LINES)
    table = [["", *(SHORT.get(r["method"], r["method"]) for r in rows)]]
    for title, key, fmt in LINES:
        table.append([title, *(_cell(r, key, fmt) for r in rows)])
    widths = [max(heading, len(table[0][0]))] + [
        max(len(line[k]) for line in table) for k in range(1, len(table[0]))
    ]
    machine = data.get("machine", {})
    lines = [
        f"{name or data.get('domain', '')}: h = {data['size']:.4g}; peers' element counts "
        f"matched within {data['count_tolerance_pct']:g}% of the MA mesh's",
        f"  machine: {machine.get('cpu', '?')}, nproc {machine.get('nproc', '?')}, "
        f"gmsh {machine.get('gmsh') or 'not installed'}",
        "",
    ]
    for line in table:
        cells = [line[0].ljust(widths[0])]
        cells += [cell.rjust(width) for cell, width in zip(line[1:], widths[1:], strict=True)]
        lines.append("  ".join(cells).rstrip())
    notes = []
    for r in rows:
        for text in ([] if r["status"] == "ok" else [r["status"]]) + list(r["notes"]):
            notes.append(f"  {SHORT.get(r['method'], r['method'])}: {text}")
    if notes:
        lines += ["", "notes:", *notes]
    return "\n".join(lines)
