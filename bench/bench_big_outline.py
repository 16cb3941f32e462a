"""Benchmark: a big wavy outline, 10^3 to 10^4 segments, stage by stage (issues 11 and 20).

Not part of the test suite. Run ``.venv/bin/python bench/bench_big_outline.py`` from the
repository root (``--segments 1000,3000`` for fewer, ``--timeout`` per run). The outline is a
seven-lobed star of ``N`` straight segments with a little seeded radial noise (about half its
vertices turn more than the 1 deg of a corner), meshed at the default size h. Two runs per N,
each in a fresh process (imports and a warm-up on a unit square outside the timing):

* **mesh**: :func:`quadblock.mesh` by the medial-axis method, with the ``seconds`` of each
  stage of its result and whether the fallback was used (whichever layout is used);
* **fallback**: the fallback decomposition forced (:func:`quadblock.layout.fallback_attempt`),
  then :func:`quadblock.meshing.pipeline.mesh_layout` of its layout: its layout, intervals,
  transfinite, smoothing and validation seconds (wall), and the layout's CPU seconds.

Issue 11's target: a 10,000-segment outline decomposes in under 5 s.

``--forced`` instead forces the fallback on the generated seeds that need it
(``tests/generated.py``; docs/benchmarks.md lists them) at h = diagonal / 30, and prints each
mesh's blocks, quads, min scaled Jacobian, quads under 0.3 and share above 0.95.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEGMENTS = (1_000, 3_000, 10_000)
MESH_STAGES = ("singularities", "partition", "intervals", "transfinite", "smoothing", "validation")
FALLBACK_STAGES = ("layout", "intervals", "transfinite", "smoothing", "validation")
FORCED = [("star+holes", s) for s in (39, 77, 104, 125, 163, 192, 200, 210)]
FORCED += [("plate+circle", 94)]


def wavy(segments: int, seed: int = 1) -> dict:
    """A seven-lobed star of ``segments`` sides whose radius has a little seeded noise."""
    import numpy as np

    rng = np.random.default_rng(seed)
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    noise = 0.02 * (2 * np.pi / segments) * rng.standard_normal(segments)
    r = 1 + 0.3 * np.sin(7 * a) + noise
    return {"outer": np.column_stack([r * np.cos(a), r * np.sin(a)]).round(9).tolist()}


def _one(kind: str, segments: int) -> dict:
    """One measurement, in this process."""
    import quadblock
    from quadblock.layout import fallback_attempt
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.meshing.pipeline import mesh_layout
    from quadblock.pipeline import resolve_size
    from quadblock.readers.json_format import domains_from_dict

    quadblock.mesh(domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})[0])
    t0 = time.perf_counter()
    (domain,) = domains_from_dict(wavy(segments))
    out = {"read": time.perf_counter() - t0, "corners": len(domain.corners)}
    size = resolve_size(domain, None)
    if kind == "mesh":
        result = quadblock.mesh(domain, method="ma")
        out |= result.seconds
        out["fallback"] = bool(result.report()["fallback"])
    else:
        t1, c1 = time.perf_counter(), time.process_time()
        layout, intervals = fallback_attempt(
            domain, size, method="ma", reason="bench", assign=assign_intervals
        )
        out["layout"] = time.perf_counter() - t1
        # CPU seconds too: on a shared machine the wall time is mostly the others' load.
        out["layout_cpu"] = time.process_time() - c1
        timings = mesh_layout(layout, size, intervals=intervals).timings
        out |= {k: getattr(timings, k) for k in FALLBACK_STAGES[2:]}
        out["blocks"] = len(layout.blocks)
    out["total"] = time.perf_counter() - t0
    return out


def forced() -> None:
    """The table of ``--forced``: the fallback forced on :data:`FORCED`."""
    sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "corpus")]
    import generated
    from quadblock.layout import fallback_attempt
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.meshing.pipeline import mesh_layout
    from quadblock.quality import scaled_jacobian
    from quadblock.readers.json_format import domains_from_dict

    print("| seed | blocks | quads | min SJ | SJ < 0.3 | SJ > 0.95 |\n|---|---|---|---|---|---|")
    for family, seed in FORCED:
        (domain,) = domains_from_dict(generated.shape(family, seed))
        size = domain.tolerance.diagonal / 30
        layout, intervals = fallback_attempt(
            domain, size, method="ma", reason="bench", assign=assign_intervals
        )
        mesh = mesh_layout(layout, size, intervals=intervals).mesh
        sj = scaled_jacobian(mesh.points, mesh.quads)
        print(
            f"| {family} {seed} | {len(layout.blocks)} | {mesh.n_quads} | {sj.min():.3g} |"
            f" {int((sj < 0.3).sum())} | {100 * (sj > 0.95).mean():.0f} % |",
            flush=True,
        )


def _measured(kind: str, segments: int, timeout: float) -> dict:
    command = [sys.executable, __file__, "--one", kind, str(segments)]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"over {timeout:g} s"}
    if done.returncode:
        return {"error": (done.stderr.strip().splitlines() or ["?"])[-1][:120]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def _row(segments: int, kind: str, m: dict, stages) -> str:
    if "error" in m:
        return f"| {segments:,} | {kind} | {m['error']} |"
    cells = " | ".join(f"{m.get(s, 0.0):.2f}" for s in stages)
    extra = (
        f"fallback: {m['fallback']}"
        if kind == "mesh"
        else f"{m['blocks']} blocks, layout {m['layout_cpu']:.2f} s CPU"
    )
    return (
        f"| {segments:,} | {m['corners']:,} | {m['read']:.2f} | {cells} | {m['total']:.2f}"
        f" | {extra} |"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", default=",".join(map(str, SEGMENTS)))
    parser.add_argument("--kinds", default="fallback,mesh")
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--forced", action="store_true", help="the fallback on FORCED seeds")
    parser.add_argument("--one", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.forced:
        forced()
        return 0
    if args.one:
        print(json.dumps(_one(args.one[0], int(args.one[1]))))
        return 0
    print(f"python {platform.python_version()} on {platform.machine()}, {platform.node()}")
    for kind in args.kinds.split(","):
        stages = MESH_STAGES if kind == "mesh" else FALLBACK_STAGES
        print(f"\n{kind}\n")
        print("| N | corners | read | " + " | ".join(stages) + " | total | |")
        print("|" + "---|" * (len(stages) + 5))
        for segments in map(int, args.segments.split(",")):
            print(_row(segments, kind, _measured(kind, segments, args.timeout), stages), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
