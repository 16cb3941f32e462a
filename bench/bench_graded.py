"""Benchmark of graded meshing (issue 14): end to end, uniform against graded, per size.

Not part of the test suite. Run ``.venv/bin/python bench/bench_graded.py`` from the repository
root: the paper's plate with a hole (``examples/fig27_plate_with_hole.json``), meshed by the
medial-axis method end to end (``quadblock.mesh``) at a global size chosen for about N quads,
once uniform and once with the hole at a fifth of that size (growth 1.2); one row each, with
the stage seconds, the CPU seconds (``time.process_time``: the figure to compare on a loaded
machine) and the load average. Each run is its own process, so that its peak memory is its own.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "fig27_plate_with_hole.json"
TARGETS = (10_000, 100_000, 1_000_000)


def _one(quads: int, graded: bool) -> dict:
    import quadblock

    # Calibrate on a coarse run: quads ~ c / h^2 (a graded run's count grows more slowly, by
    # its band along the hole: the probe is fine enough for that to be small).
    probe = 0.03
    sizes = (lambda h: {"hole": h / 5}) if graded else (lambda h: None)
    coarse = quadblock.mesh(EXAMPLE, method="ma", size=probe, sizes=sizes(probe))
    size = probe * math.sqrt(coarse.mesh.n_quads / quads)
    t0, c0 = time.perf_counter(), time.process_time()
    result = quadblock.mesh(EXAMPLE, method="ma", size=size, sizes=sizes(size), max_elements=None)
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {
        "graded": graded,
        "size": size,
        "quads": int(result.mesh.n_quads),
        "seconds": round(total, 2),
        "cpu_seconds": round(cpu, 2),
        "load": round(os.getloadavg()[0], 1),
        "stages": {k: round(v, 2) for k, v in result.seconds.items()},
        "sj_min": round(result.quality.summary()["scaled_jacobian_min"], 3),
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--one", nargs=2, metavar=("QUADS", "GRADED"))
    parser.add_argument("--targets", type=int, nargs="*", default=TARGETS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(_one(int(args.one[0]), args.one[1] == "1")))
        return
    for quads in args.targets:
        for graded in (0, 1):
            out = subprocess.run(
                [sys.executable, __file__, "--one", str(quads), str(graded)],
                capture_output=True,
                text=True,
                check=True,
            )
            print(out.stdout.strip(), flush=True)


if __name__ == "__main__":
    main()
