"""Benchmark of the inward-offset method's singularities (issue 6).

Not part of the test suite. Run ``.venv/bin/python bench/bench_offset.py`` from the repository
root; it prints one row per boundary: a polygon of ``n`` segments sampled from a five-lobed
flower ``r = 1 + 0.25 sin(5 t)`` (its convex lobes collapse edge after edge at every step),
the same with noise of 0.004 on the radius (hundreds of real corners, reflex spikes and many
small invalid loops), the flower with a circular hole (five GILs), and a disc of one circle,
each at ``h`` = 1/100 of the domain's bounding-box diagonal. Columns: segments, h, offset
steps, GILs, singularities, their index sum against N_R, and the best of ``--repeat``
wall-clock seconds of :func:`quadblock.offset.offset_singularities`.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

from quadblock.offset import offset_singularities
from quadblock.readers.json_format import domains_from_dict


def flower(n: int, hole: bool = False, seed: int = 1, noise: float = 0.0) -> dict:
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    rng = np.random.default_rng(seed)
    r = 1.0 + 0.25 * np.sin(5.0 * t) + noise * rng.standard_normal(n)
    outer = np.column_stack([r * np.cos(t), r * np.sin(t)]).tolist()
    data = {"outer": outer}
    if hole:
        data["holes"] = [
            {"curves": [{"type": "circle", "center": [0.1, 0.05], "radius": 0.3, "ccw": False}]}
        ]
    return data


CASES = {
    "flower": lambda n: flower(n),
    "noisy flower": lambda n: flower(n, noise=0.004),
    "flower+hole": lambda n: flower(n - 1, hole=True),
    "disc": lambda n: {"outer": {"curves": [{"type": "circle", "center": [0, 0], "radius": 1}]}},
}


def run(n: int, divisor: float, repeat: int, step: float) -> list[dict]:
    rows = []
    for name, make in CASES.items():
        (domain,) = domains_from_dict(make(n))
        h = domain.tolerance.diagonal / divisor
        best = math.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            found, pattern = offset_singularities(domain, h, step=step)
            best = min(best, time.perf_counter() - t0)
        rows.append(
            {
                "case": name,
                "segments": domain.curve_count(),
                "h": h,
                "steps": len(pattern.steps) - 1,
                "gils": len(pattern.gils),
                "singularities": len(found),
                "index sum": sum(s.index for s in found),
                "n_r": domain.n_r,
                "seconds": best,
            }
        )
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, nargs="+", default=[250, 1000, 4000])
    parser.add_argument("--divisor", type=float, default=100.0, help="h = diagonal / divisor")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--step", type=float, default=0.5, help="offset step / h (default 0.5)")
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"# {platform.system()} {platform.release()} {platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, load {load:.2f}, "
        f"step {args.step} h"
    )
    header = "| case | segments | h | steps | GILs | singularities | sum = N_R | seconds |"
    print(header)
    print("|" + "---|" * 8)
    for n in args.segments:
        for row in run(n, args.divisor, args.repeat, args.step):
            ok = "yes" if row["index sum"] == row["n_r"] else "NO"
            print(
                f"| {row['case']} | {row['segments']} | {row['h']:.4f} | {row['steps']} | "
                f"{row['gils']} | {row['singularities']} | {row['index sum']} = {row['n_r']} "
                f"({ok}) | {row['seconds']:.3f} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
