"""Benchmark of the meshing stages (issue 5): intervals, transfinite, smoothing, validation.

Not part of the test suite. Run ``.venv/bin/python bench/bench_mesh.py`` from the repository
root; it prints one row per size of the hand-made plate-with-hole layout (8 blocks, four
valence-5 singularities) with the seconds of each stage and the peak resident memory.
Each size runs in a fresh process so that the peak memory is that size's own.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = (10_000, 100_000, 1_000_000)


def _one(quads: int, iterations: int | None) -> dict:
    sys.path.insert(0, str(ROOT / "tests"))
    from layouts import plate_with_hole_layout
    from quadblock.meshing.pipeline import mesh_layout
    from quadblock.meshing.smooth import DEFAULT_ITERATIONS

    hand = plate_with_hole_layout()
    # Calibrate h on a coarse mesh: quads ~ c / h^2.
    probe = 0.02
    c = mesh_layout(hand.layout, probe).mesh.n_quads * probe**2
    size = math.sqrt(c / quads)
    iters = DEFAULT_ITERATIONS if iterations is None else iterations
    result = mesh_layout(hand.layout, size, iterations=iters)
    t = result.timings
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "target": quads,
        "h": size,
        "quads": result.mesh.n_quads,
        "nodes": result.mesh.n_points,
        "iterations": iters,
        "intervals": t.intervals,
        "transfinite": t.transfinite,
        "smoothing": t.smoothing,
        "validation": t.validation,
        "total": t.total,
        "peak_mib": peak_kib / 1024.0,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quads", type=int, nargs="*", default=list(TARGETS))
    parser.add_argument("--iterations", type=int, default=None, help="smoothing L-BFGS iterations")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(_one(args.one, args.iterations)))
        return 0
    print(f"# {platform.platform()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    header = (
        f"| {'target':>9} | {'quads':>9} | {'nodes':>9} | {'iters':>6} | {'intervals':>9} "
        f"| {'TFI':>6} | {'smooth':>6} | {'validate':>8} | {'total':>6} | {'peak MiB':>8} |"
    )
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|")
    for quads in args.quads:
        cmd = [sys.executable, __file__, "--one", str(quads)]
        if args.iterations is not None:
            cmd += ["--iterations", str(args.iterations)]
        env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
        row = json.loads(subprocess.run(cmd, check=True, capture_output=True, env=env).stdout)
        print(
            f"| {row['target']:>9,} | {row['quads']:>9,} | {row['nodes']:>9,} "
            f"| {row['iterations']:>6} | {row['intervals']:>9.3f} | {row['transfinite']:>6.3f} "
            f"| {row['smoothing']:>6.3f} | {row['validation']:>8.3f} | {row['total']:>6.3f} "
            f"| {row['peak_mib']:>8.0f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
