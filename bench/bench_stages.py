"""Benchmark: the cost of each pipeline stage as the work grows (issue 7).

Not part of the test suite. Run ``.venv/bin/python bench/bench_stages.py`` from the repository
root (``--quick`` stops at 10^4 segments and 10^5 elements). It prints three tables and draws
``docs/images/bench_stages.png`` (log-log):

1. **singularities stage** against boundary segments, 10^2 to 10^5:
   :func:`quadblock.singularities.locate_singularities` on a star-shaped outline with a little
   radial noise (every vertex a corner), by each method, at the default size h;
2. **meshing stages** against elements, 10^3 to 10^6: :func:`quadblock.pipeline.mesh` on the
   symmetric plate with a hole (``examples/fig27_plate_with_hole.json``) at a shrinking size
   h, calibrated on a coarse run (quads ~ c / h^2); the columns are the ``seconds`` of each
   stage of the result;
3. **writing** the 10^6-quad mesh as ``.vtu`` (:func:`quadblock.writers.registry.write_mesh`,
   the quality computed by the pipeline passed in); target at most 3 s.

Each measurement runs in a fresh process (so that its peak resident memory is its own and a
slow one can be stopped by ``--timeout``); imports and a warm-up on a unit square are outside
the timing.

``--profile N`` prints instead the CPU-time profile (cProfile with ``time.process_time``: the
machine may be shared) of one :func:`quadblock.pipeline.mesh` of the plate at about ``N``
quads (``--method``, default ``auto``): the CPU seconds of each stage, summed over the
methods ``auto`` meshes by, then the functions that cost most by their own time. Its warm-up
also meshes a 10^4-quad plate, which loads the compiled kernels (:mod:`quadblock.kernels`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLATE = ROOT / "examples" / "fig27_plate_with_hole.json"
SEGMENTS = (100, 1_000, 10_000, 100_000)
ELEMENTS = (1_000, 10_000, 100_000, 1_000_000)
STAGES = (
    "singularities",
    "partition",
    "intervals",
    "transfinite",
    "smoothing",
    "validation",
    "quality",
)


def star(segments: int, seed: int = 1) -> dict:
    """A star-shaped polygon of ``segments`` sides with a little radial noise."""
    import numpy as np

    rng = np.random.default_rng(seed)
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    # Noise at most a third of the vertex spacing: every vertex stays a corner, but no spike
    # sharper than 45 deg (a sawtooth is no outline, and each such tip needs a singularity).
    r = 1 + 0.3 * np.sin(7 * a) + min(0.02, 2 * np.pi / segments / 3) * rng.random(segments)
    return {"outer": np.c_[r * np.cos(a), r * np.sin(a)].tolist()}


def _warm_up() -> None:
    from quadblock.pipeline import mesh
    from quadblock.readers.json_format import domains_from_dict

    (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
    for method in ("ma", "offset"):
        try:
            mesh(square, method=method, size=0.25)
        except Exception:
            pass


def _peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one_singularities(segments: int, method: str) -> dict:
    from quadblock.readers.json_format import domains_from_dict
    from quadblock.singularities import locate_singularities

    (domain,) = domains_from_dict(star(segments))
    corners = len(domain.corners)  # the model's cached classification, outside the timing
    _warm_up()
    start = time.perf_counter()
    try:
        found = locate_singularities(domain, method=method)
    except Exception as exc:
        return {"status": f"failed: {type(exc).__name__}: {exc}"}
    seconds = time.perf_counter() - start
    return {
        "status": "ok",
        "segments": segments,
        "corners": corners,
        "seconds": seconds,
        "found": len(found),
        "n_r": domain.n_r,
        "peak_mib": _peak_mib(),
    }


def one_mesh(elements: int, write: bool) -> dict:
    from quadblock.pipeline import mesh
    from quadblock.readers import read

    (domain,) = read(PLATE)
    _warm_up()
    probe = domain.tolerance.diagonal / 20
    c = mesh(domain, size=probe).mesh.n_quads * probe**2
    size = math.sqrt(c / elements)
    start = time.perf_counter()
    result = mesh(domain, size=size)
    total = time.perf_counter() - start
    row = {
        "status": "ok",
        "target": elements,
        "size": size,
        "quads": int(result.mesh.n_quads),
        "nodes": int(result.mesh.n_points),
        "seconds": dict(result.seconds),
        "total": total,
        "peak_mib": _peak_mib(),
    }
    if write:
        from quadblock.writers.registry import write_mesh

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "plate.vtu"
            start = time.perf_counter()
            write_mesh(path, result.mesh, quality=result.quality)
            row["vtu_seconds"] = time.perf_counter() - start
            row["vtu_mib"] = path.stat().st_size / 2**20
    return row


#: Stage -> (file, function) whose cumulative CPU time in the profile is the stage's.
PROFILED = {
    "singularities": ("singularities.py", "locate_singularities"),
    "partition + layout": ("layout/__init__.py", "layout_attempt"),
    "intervals": ("intervals.py", "assign_intervals"),
    "transfinite": ("transfinite.py", "transfinite_mesh"),
    "fold check": ("untangle.py", "untangled"),
    "smoothing": ("smooth.py", "smoothed"),
    "validation": ("validate.py", "validate_mesh"),
    "quality": ("quality.py", "mesh_quality"),
}


def profile(elements: int, method: str, top: int = 25) -> None:
    """Print the CPU profile of one mesh of the plate at about ``elements`` quads."""
    import cProfile
    import io
    import pstats

    from quadblock.pipeline import mesh
    from quadblock.readers import read

    (domain,) = read(PLATE)
    _warm_up()
    mesh(domain, size=domain.tolerance.diagonal / 140, method=method)
    probe = domain.tolerance.diagonal / 20
    size = math.sqrt(mesh(domain, size=probe).mesh.n_quads * probe**2 / elements)
    profiler = cProfile.Profile(time.process_time)
    load = os.getloadavg()[0]
    start = time.process_time()
    profiler.enable()
    result = mesh(domain, size=size, method=method)
    profiler.disable()
    cpu = time.process_time() - start
    stats = pstats.Stats(profiler)
    print(f"# {machine()}\n\n{result.mesh.n_quads:,} quads, h = {size:.5g}, method {method}: ")
    print(f"{cpu:.3f} s CPU under the profiler (load average {load:.1f} at the start)\n")
    print("| " + " | ".join(PROFILED) + " |\n|" + "---|" * len(PROFILED))
    cells = []
    for where, function in PROFILED.values():
        found = [v[3] for k, v in stats.stats.items() if k[0].endswith(where) and k[2] == function]
        cells.append(f"{sum(found):.3f}")
    print("| " + " | ".join(cells) + " |\n")
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(top)
    print(text.getvalue().replace(str(ROOT) + "/", ""))


def _child(args: list[str], timeout: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    try:
        done = subprocess.run(
            [sys.executable, __file__, *args],
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return {"status": f"timed out after {timeout:g} s"}
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        return {"status": f"failed: {lines[-1] if lines else done.returncode}"}
    return json.loads(done.stdout)


def machine() -> str:
    """The machine in one line (quadblock imported here, not when this module is)."""
    from quadblock.compare.machine import machine_line

    return machine_line()


def plot(singular: dict, meshing: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(13.5, 4.8))
    for method, rows in singular.items():
        ok = [r for r in rows if r["status"] == "ok"]
        if ok:
            left.loglog([r["segments"] for r in ok], [r["seconds"] for r in ok], "o-", label=method)
    xs = [r["segments"] for rows in singular.values() for r in rows if r["status"] == "ok"]
    if xs:
        _slope_guide(left, min(xs), max(xs), singular)
    left.set_xlabel("boundary segments")
    left.set_ylabel("seconds")
    left.set_title("singularities stage (star outline)")
    left.legend(fontsize=8)
    ok = [r for r in meshing if r["status"] == "ok"]
    quads = [r["quads"] for r in ok]
    for stage in STAGES:
        right.loglog(quads, [max(r["seconds"][stage], 1e-5) for r in ok], "o-", label=stage)
    right.loglog(quads, [r["total"] for r in ok], "k^-", label="total (quadblock.mesh)")
    if any("vtu_seconds" in r for r in ok):
        (w,) = [r for r in ok if "vtu_seconds" in r]
        right.loglog([w["quads"]], [w["vtu_seconds"]], "ks", ms=8, label="write .vtu")
    if quads:
        q0, q1 = min(quads), max(quads)
        t1 = max(r["total"] for r in ok)
        right.loglog([q0, q1], [t1 * q0 / q1, t1], "k:", lw=0.8, label="O(n)")
    right.set_xlabel("elements (quads)")
    right.set_title("meshing stages (plate with a hole)")
    right.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _slope_guide(ax, x0: float, x1: float, singular: dict) -> None:
    ys = [r["seconds"] for rows in singular.values() for r in rows if r["status"] == "ok"]
    y1 = max(ys)
    ax.loglog([x0, x1], [y1 * (x0 * math.log2(x0)) / (x1 * math.log2(x1)), y1], "k:", lw=0.8)
    ax.text(x1, y1, " n log n", fontsize=7, va="bottom")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="up to 10^4 segments, 10^5 quads")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per measurement")
    parser.add_argument("--plot", type=Path, default=ROOT / "docs" / "images" / "bench_stages.png")
    parser.add_argument("--one-singularities", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--one-mesh", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--profile", type=int, metavar="N", help="CPU profile at about N quads")
    parser.add_argument("--method", default="auto", help="the method of --profile")
    args = parser.parse_args(argv)
    if args.profile:
        profile(args.profile, args.method)
        return 0
    if args.one_singularities:
        n, method = args.one_singularities
        print(json.dumps(one_singularities(int(n), method)))
        return 0
    if args.one_mesh:
        n, write = args.one_mesh
        print(json.dumps(one_mesh(int(n), write == "write")))
        return 0

    segments = SEGMENTS[:-1] if args.quick else SEGMENTS
    elements = ELEMENTS[:-1] if args.quick else ELEMENTS
    print(f"# {machine()}")
    print("\n## singularities stage (locate_singularities, star outline, default h)\n")
    print("| method | segments | corners | seconds | us / (n log2 n) | found | N_R | peak MiB |")
    print("|--------|----------|---------|---------|-----------------|-------|-----|----------|")
    singular = {}
    for method in ("ma", "offset"):
        rows = singular[method] = []
        for n in segments:
            row = _child(["--one-singularities", str(n), method], args.timeout)
            rows.append(row)
            if row["status"] != "ok":
                print(f"| {method} | {n:,} | | {row['status']} | | | | |")
                continue
            per = row["seconds"] / (n * math.log2(n)) * 1e6
            print(
                f"| {method} | {n:,} | {row['corners']:,} | {row['seconds']:.3f} | {per:.2f} "
                f"| {row['found']} | {row['n_r']} | {row['peak_mib']:.0f} |"
            )
    print("\n## meshing stages (quadblock.mesh, plate with a hole), seconds\n")
    print(
        "| target | quads | "
        + " | ".join(STAGES)
        + " | total | peak MiB |\n|"
        + "---|" * (len(STAGES) + 4)
    )
    meshing = []
    for n in elements:
        row = _child(["--one-mesh", str(n), "write" if n == max(elements) else "no"], args.timeout)
        meshing.append(row)
        if row["status"] != "ok":
            print(f"| {n:,} | {row['status']} |")
            continue
        cells = " | ".join(f"{row['seconds'][s]:.3f}" for s in STAGES)
        print(
            f"| {n:,} | {row['quads']:,} | {cells} | {row['total']:.3f} | {row['peak_mib']:.0f} |"
        )
    written = [r for r in meshing if "vtu_seconds" in r]
    if written:
        (w,) = written
        print(
            f"\n## writing .vtu\n\n{w['quads']:,} quads, {w['nodes']:,} nodes: "
            f"{w['vtu_seconds']:.2f} s, {w['vtu_mib']:.0f} MiB (target: at most 3 s)"
        )
    plot(singular, meshing, args.plot)
    print(f"\nwrote {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
