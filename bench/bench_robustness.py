"""Benchmark: how often quadblock.mesh succeeds on fixed, seeded families of generated domains.

Not part of the test suite. Run ``.venv/bin/python bench/bench_robustness.py`` from the
repository root (``--count 40`` shapes per family, h = diagonal / ``--size-fraction``). Families,
each seeded so that two runs mesh the same shapes:

* ``star``: ``tests/corpus/make_corpus.py``'s random star-shaped outer loop (5-14 vertices,
  radii 5-10) of seeds 0, 1, ..., its holes dropped;
* ``star+holes``: its outer loop with its 1-3 convex holes (0.8 inside, 1.6 apart), of the
  first seeds that give at least one hole;
* ``plate+circle``: a W x H rectangle (W 2-4, H 1-2), one circular hole (a circle curve) of
  radius 0.1-0.35 H anywhere with 0.1 H clearance;
* ``rectilinear``: the union of 2-5 grid rectangles, when it is one polygon without holes;
* ``rect+holes``: such an outline with 1-2 rectangular holes (0.5 grid, 0.8 inside, 1.6 apart).

Every run has its own time limit in a pool of two worker processes: a hang, a crash of the
process or an exception other than :class:`~quadblock.errors.QuadblockError` is a failure (the
last is a bug, listed under the table). ``--json`` writes every result, for diffing two runs.
To measure another tree, put its ``src`` first: ``PYTHONPATH=/tmp/x/src`` (the header says which).
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import signal
import statistics
import subprocess
import sys
import time
import traceback
from collections import Counter
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "corpus")]

from bench_stages import machine  # noqa: E402

from generated import FAMILIES, shapes  # noqa: E402

METHODS = ("ma", "offset")


class _Alarm(Exception):
    """The worker's own time limit (SIGALRM) ran out."""


def _alarm(signum, frame):
    raise _Alarm


def run_one(data: dict, method: str, fraction: float, timeout: float) -> dict:
    """Mesh one shape (in a worker process); never raises."""
    from quadblock.errors import QuadblockError
    from quadblock.pipeline import mesh
    from quadblock.readers.json_format import domains_from_dict

    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(max(1, round(timeout)))
    start = time.perf_counter()
    out = {"ok": False, "exception": None, "error": None}
    try:
        (domain,) = domains_from_dict(data)
        result = mesh(domain, method=method, size=domain.tolerance.diagonal / fraction)
        out.update(ok=True, quads=int(result.mesh.n_quads), blocks=len(result.layout.blocks))
    except _Alarm:
        out.update(exception="timeout", error=f"timed out after {timeout:g} s")
    except QuadblockError as exc:
        out.update(exception=type(exc).__name__, error=str(exc))
    except Exception as exc:
        where = traceback.extract_tb(exc.__traceback__)[-1]
        out.update(exception=type(exc).__name__, error=str(exc), crash=True)
        out["where"] = f"{Path(where.filename).name}:{where.lineno} in {where.name}"
    finally:
        signal.alarm(0)
    out["seconds"] = time.perf_counter() - start
    return out


def run_all(tasks: list[dict], fraction: float, timeout: float, workers: int = 2) -> None:
    """Fill in each task's result. Past ``timeout`` + 15 s the pool is killed; a task that was
    running when a worker died is rerun alone, and if it kills its worker alone it crashed."""
    todo, suspects = list(tasks), set()
    while todo:
        pool, running, killed = ProcessPoolExecutor(max_workers=workers), {}, False
        try:
            while todo or running:
                while todo:
                    busy = {id(t) for t, _ in running.values()} | {id(todo[0])}
                    if len(running) >= (1 if busy & suspects else workers):
                        break
                    t = todo.pop(0)
                    future = pool.submit(run_one, t["data"], t["method"], fraction, timeout)
                    running[future] = (t, time.monotonic())
                done, _ = wait(running, timeout=1.0, return_when=FIRST_COMPLETED)
                for future in done:
                    running[future][0].update(future.result())  # raises if a worker died
                    del running[future]
                now = time.monotonic()
                for future in [f for f, (_, s) in running.items() if now - s > timeout + 15]:
                    t, _ = running.pop(future)
                    t.update(ok=False, exception="timeout", error="hard limit", seconds=timeout)
                    killed = True
                if killed:
                    for process in list(pool._processes.values()):
                        process.kill()
                    raise BrokenProcessPool
        except BrokenProcessPool:
            for t, _ in running.values():
                if not killed and id(t) in suspects and len(running) == 1:
                    t.update(ok=False, exception="worker died", error="the worker process died")
                    t.update(crash=True, seconds=float("nan"))
                else:
                    suspects.update(() if killed else [id(t)])
                    todo.insert(0, t)
        finally:
            pool.shutdown(wait=False, cancel_futures=True)


def kind(error: str) -> str:
    """The failure's kind: its message's first clause(s), places and measures elided."""
    text = re.sub(r"\(-?[\d.e+-]+, -?[\d.e+-]+\)", "…", error)
    parts = text.split(": ")
    text = ": ".join(parts[:2]) if len(parts[0].split()) <= 3 else parts[0]
    text = re.sub(r"\s*\([^)]*\)", "", text).split(", ")[0]
    text = re.sub(r"\b(blocks?|edge|node|step|after|within) [\d.e+-]+", r"\1 #", text)
    return re.sub(r"-?\d+\.\d+(e[+-]?\d+)?", "#", text).replace("|", "/")


def header(argv: list[str]) -> str:
    import quadblock

    where = Path(quadblock.__file__).resolve().parent
    git = ["git", "-C", str(where), "describe", "--always", "--dirty"]
    rev = subprocess.run(git, capture_output=True, text=True, check=False).stdout.strip()
    return "\n".join(
        [
            "# quadblock robustness on generated domains",
            "",
            f"- command: `{shlex.join(['.venv/bin/python', 'bench/bench_robustness.py', *argv])}`",
            f"- date: {datetime.now().astimezone().isoformat(timespec='seconds')}",
            f"- machine: {machine()}",
            f"- quadblock {quadblock.__version__} from {where} (git {rev or '-'})",
        ]
    )


def table(tasks: list[dict], families: list[str], methods: list[str]) -> str:
    lines = [
        "| family | method | ok/N | ok % | median s | median s (ok) | top failures |",
        "|---|---|---:|---:|---:|---:|---|",
    ]
    for family in families:
        for method in methods:
            rows = [t for t in tasks if t["family"] == family and t["method"] == method]
            ok = [t for t in rows if t["ok"]]
            med = statistics.median(t["seconds"] for t in rows)
            med_ok = f"{statistics.median(t['seconds'] for t in ok):.2f}" if ok else ""
            kinds = Counter(kind(t["error"]) for t in rows if not t["ok"]).most_common(3)
            top = "; ".join(f"{c}× {k}" for k, c in kinds)
            lines.append(
                f"| {family} | {method} | {len(ok)}/{len(rows)} | {100 * len(ok) / len(rows):.0f} %"
                f" | {med:.2f} | {med_ok} | {top} |"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=40, help="shapes per family")
    parser.add_argument("--size-fraction", type=float, default=30.0, help="h = diagonal / this")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per shape and method")
    parser.add_argument("--families", default=",".join(FAMILIES), help="comma-separated")
    parser.add_argument("--methods", default=",".join(METHODS), help="comma-separated")
    parser.add_argument("--json", type=Path, help="write every result here")
    args = parser.parse_args(argv)
    families, methods = args.families.split(","), args.methods.split(",")
    bad = [f for f in families if f not in FAMILIES] + [m for m in methods if m not in METHODS]
    if bad:
        parser.error(f"unknown family or method: {', '.join(bad)}")
    print(header(argv), flush=True)
    start = time.monotonic()
    tasks = [
        {"family": family, "seed": seed, "method": method, "data": data}
        for family in families
        for seed, data in shapes(family, args.count)
        for method in methods
    ]
    run_all(tasks, args.size_fraction, args.timeout)
    wall = time.monotonic() - start
    print(
        f"- h = diagonal / {args.size_fraction:g}, time limit {args.timeout:g} s per run, "
        f"wall time {wall:.0f} s for {len(tasks)} runs\n"
    )
    print(table(tasks, families, methods))
    crashes = [t for t in tasks if t.get("crash")]
    if crashes:
        print("\n## crashes (not a QuadblockError: bugs)\n")
        for t in crashes:
            print(
                f"- {t['family']} seed {t['seed']} {t['method']}: {t['exception']}: "
                f"{t['error']} ({t.get('where', '')})"
            )
    if args.json:
        keep = "family seed method ok exception error seconds quads blocks".split()
        rows = [{k: t.get(k) for k in keep} | {"kind": kind(t["error"] or "")} for t in tasks]
        args.json.write_text(json.dumps(rows, indent=1, ensure_ascii=False) + "\n")
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
