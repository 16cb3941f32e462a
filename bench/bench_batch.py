"""Benchmark: ``quadblock batch`` on Dask against the same cases one after another (issue 18).

Run with ``.venv/bin/python bench/bench_batch.py`` (``--cases 500 --workers 2`` by default;
``--quick`` for 40 cases). Not part of the test suite. The cases are a parameter study: a
4 x 2 plate whose hole moves and changes radius (seeded), meshed by the MA method at h = 0.25
(about 200 quads, a few tenths of a second each) into ``.vtu`` and a report.

Both runs are in this one process, side by side: first every case by
:func:`quadblock.batching.run_case` in a loop (the serial time, after one warm-up case), then all
of them by :func:`quadblock.batching.run_cases` on a local cluster of ``--workers`` processes
(the cluster's start is timed apart). Columns: cases, the serial wall time, the cluster's
start, the batch's wall time, the speed-up (serial / batch), the cases' own time (the sum of
the rows' seconds) in each run, and the per-case overhead of the scheduler:
``(workers x batch - the batch's cases' own time) / cases``, the time each case costs a worker
beyond its own work.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from quadblock.batching import Case, open_client, run_case, run_cases


def plates(folder: Path, count: int, seed: int = 0) -> list[Case]:
    """``count`` plates with a hole of random centre and radius, as JSON files in ``folder``."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(count):
        r = rng.uniform(0.2, 0.6)
        cx, cy = rng.uniform(0.8, 3.2), rng.uniform(r + 0.2, 1.8 - r)
        hole = {"curves": [{"type": "circle", "center": [cx, cy], "radius": r, "ccw": True}]}
        path = folder / f"plate{k:04d}.json"
        path.write_text(json.dumps({"outer": [[0, 0], [4, 0], [4, 2], [0, 2]], "holes": [hole]}))
        cases.append(Case(path.stem, path, method="ma", size=0.25))
    return cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=500)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="40 cases")
    args = parser.parse_args()
    count = 40 if args.quick else args.cases
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases = plates(folder, count)
        run_case(cases[0], outdir=folder / "warm", formats=("vtu",))  # the imports
        t0 = time.perf_counter()
        serial = [run_case(c, outdir=folder / "serial", formats=("vtu",)) for c in cases]
        t_serial = time.perf_counter() - t0
        t1 = time.perf_counter()
        with open_client(workers=args.workers) as client:
            t_start = time.perf_counter() - t1
            t2 = time.perf_counter()
            rows = run_cases(cases, client=client, outdir=folder / "batch", formats=("vtu",))
            t_batch = time.perf_counter() - t2
    failed = sum(r.status != "ok" for r in serial) + sum(r.status != "ok" for r in rows)
    # On a machine shared with other work the cases themselves run slower in one run than in
    # the other; the workers' own time of each case (its row's seconds) takes that out.
    in_cases = sum(r.seconds for r in rows)
    overhead = (args.workers * t_batch - in_cases) / count
    print(f"# {platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    print(
        "| cases | serial | cluster start | batch | speed-up | the cases' own time, serial "
        "/ batch | overhead / case | failed |"
    )
    print("|---|---|---|---|---|---|---|---|")
    print(
        f"| {count} | {t_serial:.1f} s | {t_start:.1f} s | {t_batch:.1f} s "
        f"({args.workers} workers) | {t_serial / t_batch:.2f}x | "
        f"{sum(r.seconds for r in serial):.1f} s / {in_cases:.1f} s | {1000 * overhead:.0f} ms "
        f"| {failed} |"
    )


if __name__ == "__main__":
    main()
