"""Benchmark: medial axis, tracks and singularities (paper §5.1) on boundaries of many segments.

Run with ``.venv/bin/python bench/bench_medial.py`` (add ``--quick`` for 1,000 and 10,000
only). Not part of the test suite. Two families of polygons, built once per size outside the
timing, whose model corner classification (``Domain.corners``, a cached property of the
geometry model) is also computed outside it and shown in its own column:

* ``wavy``: a wavy outline with three wavy holes (90 % of the segments on the outline),
  most vertices are corners;
* ``star``: a star-shaped polygon with a little radial noise.

Columns: segments, corners, the medial axis (pyvoronoi included), the tracks, the counts and
placement of the singularities, their total, and the total divided by ``n log2 n`` (constant
for n log n growth), plus N_R and what the singularities add up to.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from quadblock.compare.machine import machine_line as machine
from quadblock.medial.axis import medial_axis
from quadblock.medial.singularities import medial_singularities
from quadblock.medial.tracks import build_tracks
from quadblock.readers.json_format import domains_from_dict


def wavy(segments: int, holes: int = 3, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    per_hole = segments // 10 if holes else 0
    n = segments - holes * per_hole
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    # Noise at most a third of the vertex spacing: every vertex stays a corner, but no spike
    # sharper than 45 deg (a sawtooth is no outline, and each such tip needs a singularity).
    noise = min(0.004, 2 * np.pi / n / 3)
    r = 1 + 0.25 * np.sin(9 * a) + 0.08 * np.sin(37 * a + 1) + noise * rng.standard_normal(n)
    outer = np.c_[r * np.cos(a), r * np.sin(a)]
    inner = []
    for k in range(holes):
        b = np.linspace(0, 2 * np.pi, per_hole, endpoint=False)[::-1]
        centre = 0.35 * np.array(
            [math.cos(2 * math.pi * k / holes), math.sin(2 * math.pi * k / holes)]
        )
        rad = 0.12 * (1 + 0.1 * np.sin(5 * b))
        inner.append((centre + np.c_[rad * np.cos(b), rad * np.sin(b)]).tolist())
    return {"outer": outer.tolist(), "holes": inner}


def star(segments: int, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    # As in wavy: noise at most a third of the vertex spacing, no spike under 45 deg.
    r = 1 + 0.3 * np.sin(7 * a) + min(0.02, 2 * np.pi / segments / 3) * rng.random(segments)
    return {"outer": np.c_[r * np.cos(a), r * np.sin(a)].tolist()}


def measure(data: dict, repeat: int) -> dict:
    (domain,) = domains_from_dict(data)
    t = time.perf_counter()
    corners = len(domain.corners)  # the geometry model's own work, cached on the domain
    t_corners = time.perf_counter() - t
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        axis = medial_axis(domain)
        t1 = time.perf_counter()
        tracks = build_tracks(axis)
        t2 = time.perf_counter()
        found = medial_singularities(tracks)
        t3 = time.perf_counter()
        times = (t1 - t0, t2 - t1, t3 - t2, t3 - t0)
        if best is None or times[-1] < best[-1]:
            best = times
    return {
        "segments": domain.curve_count(),
        "corners": corners,
        "t_corners": t_corners,
        "axis": best[0],
        "tracks": best[1],
        "singularities": best[2],
        "total": best[3],
        "n_r": domain.n_r,
        "sum": found.index_sum,
        "count": len(found.singularities),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1,000 and 10,000 segments only")
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = parser.parse_args()
    sizes = (1_000, 10_000) if args.quick else (1_000, 10_000, 100_000)
    print(machine())
    header = (
        f"{'shape':6s} {'segments':>9s} {'corners':>8s} {'(model)':>8s} {'axis':>7s} "
        f"{'tracks':>7s} {'sing.':>7s} {'total':>7s} {'us/nlogn':>8s} {'N_R':>5s} "
        f"{'sum':>5s} {'#sing':>6s}"
    )
    print(header)
    print("-" * len(header))
    for name, make in (("wavy", wavy), ("star", star)):
        for n in sizes:
            r = measure(make(n), repeat=1 if n >= 100_000 else args.repeat)
            per = r["total"] / (r["segments"] * math.log2(r["segments"])) * 1e6
            print(
                f"{name:6s} {r['segments']:9d} {r['corners']:8d} {r['t_corners']:7.3f}s "
                f"{r['axis']:6.3f}s {r['tracks']:6.3f}s {r['singularities']:6.3f}s "
                f"{r['total']:6.3f}s {per:8.3f} {r['n_r']:5d} {r['sum']:5d} {r['count']:6d}"
            )


if __name__ == "__main__":
    main()
