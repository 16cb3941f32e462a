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

The default families are ``tests/generated.py``'s ``FAMILIES``; ``--families`` picks some, and
may also name its ``ARC_FAMILIES`` (star polygons with circular-arc edges) where it has them.

Every run has its own time limit in a pool of two worker processes. Per family and method the
table gives the valid meshes (``quadblock.mesh`` returned one and it passes
``generated.check_mesh``), how many of them needed the fallback decomposition, the failures by
class (``attempt``: an :class:`~quadblock.errors.AttemptError` escaped, a bug; ``internal``: an
:class:`~quadblock.errors.InternalError`, a bug; ``input``: an
:class:`~quadblock.errors.InputError`, the generator made an invalid domain; ``check``: the
mesh failed the tests' checks; ``crash``: an exception other than a ``QuadblockError`` or a dead
worker; ``timeout``), the minimum scaled Jacobian over the valid meshes (min, 5th percentile,
median, how many under 0.3 and of those how many have a domain corner under 30 deg) and the
seconds per mesh (median, max). Under the table: the seeds that needed the fallback (with the
reason its note gives), the failures and the meshes under SJ 0.3, each with its first line.
Each family's rows are printed when it is done, so a run cut short still tells.

``--json`` writes every result (after each family), for diffing two runs. To measure another
tree, put its ``src`` first: ``PYTHONPATH=/tmp/x/src`` (the header says which).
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

import generated  # noqa: E402
from generated import FAMILIES, shapes  # noqa: E402

#: Every family ``--families`` may name: the default ones and, where tests/generated.py has
#: them, the families of polygons with circular-arc edges.
KNOWN_FAMILIES = (*FAMILIES, *getattr(generated, "ARC_FAMILIES", ()))

METHODS = ("ma", "offset")


class _Alarm(Exception):
    """The worker's own time limit (SIGALRM) ran out."""


def _alarm(signum, frame):
    raise _Alarm


#: The quality target of issue 11: every mesh at least this min scaled Jacobian, unless a
#: domain corner sharper than ``SHARP_DEG`` forces less.
SJ_TARGET = 0.3
SHARP_DEG = 30.0


def _category(exc: Exception) -> str:
    """What a failure means: an escaped attempt error and an internal error are bugs, an input
    error is a problem of the generator (it made an invalid domain)."""
    from quadblock.errors import AttemptError, InputError, InternalError

    for cls, name in (
        (AttemptError, "attempt"),
        (InternalError, "internal"),
        (InputError, "input"),
    ):
        if isinstance(exc, cls):
            return name
    return "other"


def _corners(domain) -> dict:
    """The domain's sharpest corner and its corners under ``SHARP_DEG`` (1-based, as notes
    number them)."""
    angles = [c.angle_deg for c in domain.corners]
    sharp = [[k, round(a, 2)] for k, a in enumerate(angles, 1) if a < SHARP_DEG]
    return {"min_corner_deg": min(angles, default=None), "sharp_corners": sharp}


def _outcome(domain, result) -> dict:
    """What one mesh gives: its size, whether it used the fallback, its min SJ, its notes."""
    from generated import check_mesh

    notes = list(result.layout.notes)
    out = {
        "ok": True,
        "method_used": result.layout.method,
        "fallback": result.layout.method.endswith("+fallback"),
        "quads": int(result.mesh.n_quads),
        "blocks": len(result.layout.blocks),
        "min_sj": float(result.quality.scaled_jacobian.min()),
        "notes": notes,
    }
    try:
        check_mesh(domain, result)
    except AssertionError as exc:  # the tests' checks, on top of quadblock's own validation
        out.update(ok=False, category="check", exception="check_mesh", error=str(exc) or "failed")
    return out


def run_one(data: dict, method: str, fraction: float, timeout: float) -> dict:
    """Mesh one shape (in a worker process); never raises."""
    from quadblock.errors import QuadblockError
    from quadblock.pipeline import mesh
    from quadblock.readers.json_format import domains_from_dict

    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(max(1, round(timeout)))
    start = time.perf_counter()
    out = {"ok": False, "exception": None, "error": None, "category": None, "fallback": False}
    try:
        (domain,) = domains_from_dict(data)
        out.update(_corners(domain))
        result = mesh(domain, method=method, size=domain.tolerance.diagonal / fraction)
        out.update(_outcome(domain, result))
    except _Alarm:
        out.update(category="timeout", exception="timeout", error=f"timed out after {timeout:g} s")
    except QuadblockError as exc:
        out.update(category=_category(exc), exception=type(exc).__name__, error=str(exc))
    except Exception as exc:
        where = traceback.extract_tb(exc.__traceback__)[-1]
        out.update(category="crash", exception=type(exc).__name__, error=str(exc), crash=True)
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
                    t.update(category="timeout")
                    killed = True
                if killed:
                    for process in list(pool._processes.values()):
                        process.kill()
                    raise BrokenProcessPool
        except BrokenProcessPool:
            for t, _ in running.values():
                if not killed and id(t) in suspects and len(running) == 1:
                    t.update(ok=False, exception="worker died", error="the worker process died")
                    t.update(crash=True, category="crash", seconds=float("nan"))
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


def _percentile(values: list[float], q: float) -> float:
    import numpy as np

    return float(np.percentile(values, q)) if values else float("nan")


#: The failure categories, in the order the table lists them.
CATEGORIES = ("attempt", "internal", "input", "other", "check", "crash", "timeout")


def row(rows: list[dict]) -> dict:
    """The figures of one (family, method) cell, or of a method over every family."""
    ok = [t for t in rows if t["ok"]]
    sj = [t["min_sj"] for t in ok]
    low = [t for t in ok if t["min_sj"] < SJ_TARGET]
    secs = [t["seconds"] for t in rows if t["seconds"] == t["seconds"]]  # NaN: worker died
    return {
        "n": len(rows),
        "valid": len(ok),
        "fallback": sum(bool(t["fallback"]) for t in rows),
        "failures": Counter(t["category"] for t in rows if not t["ok"]),
        "sj_min": min(sj, default=float("nan")),
        "sj_p5": _percentile(sj, 5),
        "sj_median": _percentile(sj, 50),
        "below": len(low),
        "below_sharp": sum(bool(t.get("sharp_corners")) for t in low),
        "s_median": statistics.median(secs) if secs else float("nan"),
        "s_max": max(secs, default=float("nan")),
    }


TABLE_HEAD = [
    "| family | method | valid/N | valid % | fallback | failures | min SJ: min | p5 | median "
    f"| SJ < {SJ_TARGET:g} | of which corner < {SHARP_DEG:g}° | s median | s max |",
    "|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
]


def table_line(family: str, method: str, r: dict) -> str:
    failures = ", ".join(f"{r['failures'][c]} {c}" for c in CATEGORIES if r["failures"][c])
    return (
        f"| {family} | {method} | {r['valid']}/{r['n']} | {100 * r['valid'] / r['n']:.1f} % "
        f"| {r['fallback']} | {failures or '-'} | {r['sj_min']:.3g} | {r['sj_p5']:.3f} "
        f"| {r['sj_median']:.3f} | {r['below']} | {r['below_sharp']} "
        f"| {r['s_median']:.2f} | {r['s_max']:.1f} |"
    )


def table(tasks: list[dict], families: list[str], methods: list[str], *, totals=True) -> str:
    """Per family and method, then (``totals``) per method over every family (``all``)."""
    lines = list(TABLE_HEAD)
    for family in families:
        for method in methods:
            rows = [t for t in tasks if t["family"] == family and t["method"] == method]
            if rows:
                lines.append(table_line(family, method, row(rows)))
    for method in methods if totals else ():
        rows = [t for t in tasks if t["method"] == method]
        if rows:
            lines.append(table_line("**all**", method, row(rows)))
    return "\n".join(lines)


def _first_line(text: str | None) -> str:
    return (text or "").strip().splitlines()[0] if (text or "").strip() else ""


def _fallback_reason(t: dict) -> str:
    """Why the fallback was used: its note's reason (after "failed: "), or the whole note."""
    note = next((n for n in t.get("notes") or () if n.startswith("fallback decomposition")), "")
    return _first_line(note.split("layouts failed: ", 1)[-1])


def _who(t: dict) -> str:
    """``family seed N method``, with the mesh's min SJ where there is a mesh."""
    sj = f" (min SJ {t['min_sj']:.3g})" if t.get("min_sj") is not None else ""
    return f"{t['family']} seed {t['seed']} {t['method']}{sj}"


def listings(tasks: list[dict]) -> str:
    """The seeds that needed the fallback, the failures and the meshes under the SJ target."""
    out = []
    used = [t for t in tasks if t["fallback"]]
    failed = [t for t in tasks if not t["ok"]]
    low = [t for t in tasks if t["ok"] and t["min_sj"] < SJ_TARGET]
    out.append(f"\n## fallback used ({len(used)})\n")
    out += [f"- {_who(t)}: {_fallback_reason(t)}" for t in used]
    out.append(f"\n## failures ({len(failed)})\n")
    out += [
        f"- {_who(t)}: {t['category']} {t['exception']}: {_first_line(t['error'])}"
        + (f" ({t['where']})" if t.get("where") else "")
        for t in failed
    ]
    out.append(f"\n## min SJ under {SJ_TARGET:g} ({len(low)})\n")
    for t in low:
        sharp = ", ".join(f"corner {k} {a:g}°" for k, a in t.get("sharp_corners") or ())
        named = [k for k, _ in t.get("sharp_corners") or () if _names(t, k)]
        out.append(
            f"- {_who(t)}{' fallback' if t['fallback'] else ''}: "
            f"sharpest corner {t['min_corner_deg']:.1f}°"
            + (
                f"; {sharp}, named by a note: {len(named)}"
                if sharp
                else f"; none under {SHARP_DEG:g}°"
            )
        )
    return "\n".join(out)


def _names(t: dict, k: int) -> bool:
    return any(n.startswith(f"corner {k} at ") for n in t.get("notes") or ())


KEEP = (
    "family seed method ok category exception error seconds quads blocks method_used fallback "
    "min_sj min_corner_deg sharp_corners notes where"
).split()


def write_json(path: Path, tasks: list[dict]) -> None:
    rows = [{k: t.get(k) for k in KEEP} | {"kind": kind(t.get("error") or "")} for t in tasks]
    path.write_text(json.dumps(rows, indent=1, ensure_ascii=False) + "\n")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=40, help="shapes per family")
    parser.add_argument("--size-fraction", type=float, default=30.0, help="h = diagonal / this")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per shape and method")
    parser.add_argument("--families", help=f"comma-separated (default: {','.join(FAMILIES)})")
    parser.add_argument("--methods", default=",".join(METHODS), help="comma-separated")
    parser.add_argument("--json", type=Path, help="write every result here (after each family)")
    parser.add_argument("--from-json", type=Path, help="only print the tables of a --json file")
    args = parser.parse_args(argv)
    families, methods = (args.families or ",".join(FAMILIES)).split(","), args.methods.split(",")
    bad = [f for f in families if f not in KNOWN_FAMILIES] + [
        m for m in methods if m not in METHODS
    ]
    if bad:
        parser.error(f"unknown family or method: {', '.join(bad)}")
    if args.from_json:
        done = json.loads(args.from_json.read_text())
        present = list(dict.fromkeys(t["family"] for t in done))  # in the order they ran
        families = [f for f in present if not args.families or f in families]
        done = [t for t in done if t["family"] in families]
        print(table(done, families, methods))
        print(listings(done))
        return 0
    print(header(argv), flush=True)
    start, done = time.monotonic(), []
    # One family at a time, its rows printed when it is done: a run cut short still tells.
    for family in families:
        tasks = [
            {"family": family, "seed": seed, "method": method, "data": data}
            for seed, data in shapes(family, args.count)
            for method in methods
        ]
        run_all(tasks, args.size_fraction, args.timeout)
        done += tasks
        print(f"\n{family} done at {time.monotonic() - start:.0f} s:", flush=True)
        print(table(tasks, [family], methods, totals=False), flush=True)
        if args.json:
            write_json(args.json, done)
    wall = time.monotonic() - start
    print(
        f"\n- h = diagonal / {args.size_fraction:g}, time limit {args.timeout:g} s per run, "
        f"wall time {wall:.0f} s for {len(done)} runs\n"
    )
    print(table(done, families, methods))
    print(listings(done))
    if args.json:
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
