"""Benchmark: no wrong mesh on generated domains with arcs (issue 19.2).

Not part of the test suite. Run ``.venv/bin/python bench/bench_wrong_meshes.py`` from the
repository root. It meshes the first ``--count`` shapes of each arc family of
``tests/generated.py`` (``arc-star``: a random star polygon whose edges bulge in or out as
circular arcs of radius at least a tenth of the diagonal; ``arc-star+holes``: the same with
its one to three convex holes, their edges bulging too) by both methods at h = diagonal /
``--size-fraction``, and judges every mesh with :func:`generated.fidelity`, which uses nothing
of quadblock: shapely's area of the union of the quads against the exact area of the lines
and arcs, and the two-sided distance between the mesh's boundary edges and the exact curves.

A run is **valid** when quadblock returns a mesh that the judge accepts, **wrong** when it
returns one that is off by more than 0.5 % of the area or of the diagonal (the data loss of
issue 19: exit 0 and a wrong mesh), **failed** when quadblock raises a
:class:`~quadblock.errors.QuadblockError` (among them its own mesh check refusing a mesh) or
runs out of time. The target is 0 wrong. ``--json`` writes every run (JSON lines), and
``--summary FILE`` tables such a file (of a run stopped early, too). To measure another tree,
put its ``src`` first: ``PYTHONPATH=/tmp/x/src``.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "bench"), str(ROOT / "tests"), str(ROOT / "tests" / "corpus")]

from bench_robustness import kind  # noqa: E402
from bench_stages import machine  # noqa: E402

from generated import ARC_FAMILIES, fidelity, shapes  # noqa: E402

METHODS = ("ma", "offset")


def _alarm(signum, frame):
    raise TimeoutError


def judge(task: dict) -> dict:
    """Mesh one shape and judge it (in a worker process); never raises."""
    from quadblock.errors import QuadblockError
    from quadblock.pipeline import mesh
    from quadblock.readers.json_format import domains_from_dict

    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(max(1, round(task["timeout"])))
    start = time.perf_counter()
    out = {k: task[k] for k in ("family", "seed", "method")}
    try:
        (domain,) = domains_from_dict(task["data"])
        result = mesh(
            domain, method=task["method"], size=domain.tolerance.diagonal / task["fraction"]
        )
        found = fidelity(task["data"], result.points, result.quads)
        out.update(
            outcome="wrong" if found.wrong else "valid",
            area=float(found.area),
            boundary=float(found.boundary),
            quads=int(result.mesh.n_quads),
        )
    except TimeoutError:
        out.update(outcome="failed", error=f"timed out after {task['timeout']:g} s")
    except QuadblockError as exc:
        out.update(outcome="failed", error=str(exc))
    except Exception as exc:  # a bug: counted as failed, listed
        out.update(outcome="failed", error=f"{type(exc).__name__}: {exc}", crash=True)
    finally:
        signal.alarm(0)
    out["seconds"] = time.perf_counter() - start
    return out


def table(runs: list[dict]) -> str:
    lines = [
        "| family | method | runs | valid | wrong | failed | worst area | worst boundary "
        "| top failures |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for family in ARC_FAMILIES:
        for method in METHODS:
            rows = [r for r in runs if r["family"] == family and r["method"] == method]
            if not rows:
                continue
            count = Counter(r["outcome"] for r in rows)
            meshed = [r for r in rows if r["outcome"] != "failed"]
            area = max((r["area"] for r in meshed), default=float("nan"))
            boundary = max((r["boundary"] for r in meshed), default=float("nan"))
            kinds = Counter(kind(r["error"]) for r in rows if r["outcome"] == "failed")
            top = "; ".join(f"{c}× {k}" for k, c in kinds.most_common(2))
            lines.append(
                f"| {family} | {method} | {len(rows)} | {count['valid']} | {count['wrong']} "
                f"| {count['failed']} | {100 * area:.2f} % | {100 * boundary:.2f} % | {top} |"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=500, help="shapes per family")
    parser.add_argument("--start", type=int, default=0, help="skip this many shapes of each")
    parser.add_argument("--size-fraction", type=float, default=30.0, help="h = diagonal / this")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds per run")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, help="write every run here (JSON lines)")
    parser.add_argument("--summary", type=Path, help="only print the table of such a file")
    args = parser.parse_args(argv)
    import quadblock

    where = Path(quadblock.__file__).resolve().parent
    git = ["git", "-C", str(where), "describe", "--always", "--dirty"]
    rev = subprocess.run(git, capture_output=True, text=True, check=False).stdout.strip()
    command = shlex.join([".venv/bin/python", "bench/bench_wrong_meshes.py", *argv])
    print(f"- command: `{command}`\n- date: {datetime.now().astimezone():%Y-%m-%d %H:%M %Z}")
    print(f"- machine: {machine()}\n- quadblock from {where} (git {rev or '-'})", flush=True)
    if args.summary:
        runs = [json.loads(line) for line in args.summary.read_text().splitlines() if line]
        print(f"- {len(runs)} runs read from {args.summary}\n")
        print(table(runs))
        return 0
    per_family = [shapes(f, args.count)[args.start :] for f in ARC_FAMILIES]
    # The families take turns, so that a run stopped early has measured both alike.
    tasks = [
        {"family": f, "seed": s, "method": m, "data": d}
        | {"fraction": args.size_fraction, "timeout": args.timeout}
        for row in zip(*per_family, strict=True)
        for f, (s, d) in zip(ARC_FAMILIES, row, strict=True)
        for m in METHODS
    ]
    start = time.monotonic()
    runs = []
    # Every run is written as it comes (one JSON object a line), so a long run stopped early
    # keeps what it measured.
    with ProcessPoolExecutor(max_workers=args.workers) as pool, _lines(args.json) as out:
        for run in pool.map(judge, tasks, chunksize=4):
            runs.append(run)
            out.write(json.dumps(run) + "\n")
            out.flush()
    domains = len({(t["family"], t["seed"]) for t in tasks})
    print(
        f"- {domains} domains, {len(runs)} runs at h = diagonal / {args.size_fraction:g}, "
        f"wall time {time.monotonic() - start:.0f} s\n"
    )
    print(table(runs))
    for r in runs:
        if r["outcome"] == "wrong" or r.get("crash"):
            print(
                f"- {r['family']} {r['seed']} {r['method']}: {r['outcome']} {r.get('error', '')}"
                f" area {r.get('area', 0):.2%} boundary {r.get('boundary', 0):.2%}"
            )
    return 0


def _lines(path: Path | None):
    return open(path, "w", encoding="utf-8") if path else open(os.devnull, "w")


if __name__ == "__main__":
    raise SystemExit(main())
