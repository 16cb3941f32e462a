"""Benchmark: the quality targets of issue 12 against Gmsh's quasi-structured mesher.

Not part of the test suite; needs gmsh (``pip install 'quadblock[peers]'``). Run
``.venv/bin/python bench/bench_quality.py`` from the repository root. Three sets of domains:

* ``paper``: the paper's examples and the demo plate (``examples/fig*.json``,
  ``examples/plate_with_hole.svg``);
* ``corpus``: every region of every file of ``tests/corpus/`` (real outlines, docs/corpus.md);
* ``generated``: the first ``--generated`` shapes of each family of ``tests/generated.py``.

Each domain goes through :func:`quadblock.compare.compare` with the quasi-structured peer only,
at h = sqrt(area / ``--quads``) (about that many quads): the MA and the offset meshes, and
Gmsh's ``Mesh.MeshSizeMax`` adjusted until its element count is within 2 % of the MA mesh's.
Every mesh is measured by :func:`quadblock.quality.quad_quality`. A row gives, per method, the
share of quads with scaled Jacobian (SJ) above 0.95, the min SJ and the blocks (ours) or the
irregular interior nodes (Gmsh's), and the domain's smallest corner angle. The targets
(issue 12, "How it is checked"):

* paper: at least 95 % above 0.95 by each method, on every example;
* corpus: median share above 0.95 at least Gmsh's on the same domains (those all three
  meshed); median min SJ at least 0.75; no mesh under 0.3 unless a corner under 30° forces
  it (the table names the corner).

``--json`` writes every row (JSON lines) as it comes; ``--summary FILE`` tables such a file
(of a run stopped early, too); ``--only`` takes a subset of the sets, ``--limit`` the first
domains of each, ``--names`` the domains whose names hold one of the strings given. To
measure another tree, put its ``src`` first: ``PYTHONPATH=/tmp/x/src``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import shlex
import signal
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "bench"), str(ROOT / "tests"), str(ROOT / "tests" / "corpus")]

from bench_stages import machine  # noqa: E402

SETS = ("paper", "corpus", "generated")
OURS = ("ma", "offset")
PEER = "gmsh-quasi-structured"
SHARE = "scaled_jacobian_pct_above_0.95"
#: The targets of issue 12.
PAPER_SHARE, MEDIAN_MIN_SJ, FLOOR_SJ, FORCING_CORNER_DEG = 95.0, 0.75, 0.3, 30.0


def tasks(sets, *, limit: int | None, generated: int) -> list[dict]:
    """Every domain of the chosen sets, as picklable recipes (a file and region, or a dict)."""
    out: list[dict] = []
    if "paper" in sets:
        files = [
            *sorted((ROOT / "examples").glob("fig*.json")),
            ROOT / "examples/plate_with_hole.svg",
        ]
        out += [{"set": "paper", "name": f.name, "file": str(f), "region": 1} for f in files][
            :limit
        ]
    if "corpus" in sets:
        manifest = json.loads((ROOT / "tests/corpus/manifest.json").read_text())
        rows = []
        for name in sorted(manifest):
            regions = len(manifest[name]["loops"])
            for k in range(1, regions + 1):
                case = name if regions == 1 else f"{name}#{k}"
                rows.append({"set": "corpus", "name": case, "region": k})
                rows[-1]["file"] = str(ROOT / "tests/corpus" / name)
        out += rows[:limit]
    if "generated" in sets:
        from generated import ARC_FAMILIES, FAMILIES, shapes

        rows = [
            {"set": "generated", "name": f"{family} {seed}", "data": data}
            for family in (*FAMILIES, *ARC_FAMILIES)
            for seed, data in shapes(family, generated)
        ]
        out += rows[:limit]
    return out


def _alarm(signum, frame):
    raise TimeoutError


def _domain(task: dict):
    import quadblock
    from quadblock.readers.json_format import domains_from_dict

    if "data" in task:
        (domain,) = domains_from_dict(task["data"])
        return domain
    return quadblock.read(task["file"])[task["region"] - 1]


def measure(task: dict) -> dict:
    """Compare one domain (in a worker process); never raises."""
    from quadblock.compare import compare

    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(max(1, round(task["timeout"])))
    start = time.perf_counter()
    out = {"set": task["set"], "name": task["name"]}
    try:
        domain = _domain(task)
        corner = min(domain.corners, key=lambda c: c.angle, default=None)
        out["min_corner_deg"] = None if corner is None else round(corner.angle_deg, 2)
        out["min_corner_at"] = None if corner is None else [round(v, 4) for v in corner.point]
        h = math.sqrt(domain.area / task["quads"])
        result = compare(
            domain,
            size=h,
            peers=(PEER,),
            max_tries=task["max_tries"],
            timeout=task["timeout"] / 2,
        )
        out["h"] = h
        for row in result.results:
            out[row.method] = _row(row)
    except TimeoutError:
        out["error"] = f"timed out after {task['timeout']:g} s"
    except Exception as exc:  # an input the pipeline refuses, or a bug: a row that says so
        out["error"] = f"{type(exc).__name__}: {exc}"
    finally:
        signal.alarm(0)
    out["seconds"] = time.perf_counter() - start
    return out


def _row(result) -> dict:
    if not result.ok:
        return {"status": result.status}
    s = result.quality.summary()
    row = {
        "status": "ok",
        "elements": result.elements,
        "share": s[SHARE],
        "min_sj": s["scaled_jacobian_min"],
    }
    if result.meshed is not None:
        layout = result.meshed.layout
        row["blocks"] = len(layout.blocks)
        row["fallback"] = layout.method.endswith("+fallback")
    else:
        valence = result.quality.valence_histogram
        row["irregular"] = int(sum(c for v, c in valence.items() if v != 4))
        row["triangles"] = len(result.triangles)
    return row


def _cell(row: dict | None, key: str, fmt: str) -> str:
    if not row or row.get("status") != "ok":
        return "—" if not row else row["status"].split(":")[0]
    value = row.get(key)
    return "—" if value is None else format(value, fmt)


def per_domain(runs: list[dict]) -> str:
    lines = [
        "| set | domain | min corner | MA % > 0.95 | MA min SJ | MA blocks | offset % > 0.95 "
        "| offset min SJ | offset blocks | Gmsh QS % > 0.95 | Gmsh QS min SJ "
        "| Gmsh QS irregular nodes |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in runs:
        if "error" in r:
            lines.append(f"| {r['set']} | {r['name']} | | {r['error']} |" + " |" * 8)
            continue
        cells = [f"{r['min_corner_deg']:.0f}°" if r.get("min_corner_deg") is not None else "—"]
        for m in OURS:
            row = r.get(m)
            blocks = _cell(row, "blocks", "d")
            if row and row.get("fallback"):
                blocks += " (fallback)"
            cells += [_cell(row, "share", ".1f"), _cell(row, "min_sj", ".3f"), blocks]
        peer = r.get(PEER)
        cells += [_cell(peer, "share", ".1f"), _cell(peer, "min_sj", ".3f")]
        cells.append(_cell(peer, "irregular", "d"))
        lines.append(f"| {r['set']} | {r['name']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _ok(r: dict, method: str) -> bool:
    return r.get(method, {}).get("status") == "ok"


def _median(values) -> float:
    values = list(values)
    return statistics.median(values) if values else float("nan")


def summary(runs: list[dict]) -> str:
    """Medians per set and method, and the targets met or missed (with the domains)."""
    lines = [
        "| set | method | meshed | median % > 0.95 | median min SJ | meshes < 0.3 "
        "| median blocks / irregular nodes |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for name in SETS:
        rows = [r for r in runs if r["set"] == name and "error" not in r]
        for m in (*OURS, PEER):
            ok = [r[m] for r in rows if _ok(r, m)]
            if not rows:
                continue
            key = "irregular" if m == PEER else "blocks"
            below = sum(row["min_sj"] < FLOOR_SJ for row in ok)
            lines.append(
                f"| {name} | {m} | {len(ok)} of {len(rows)} | "
                f"{_median(row['share'] for row in ok):.1f} | "
                f"{_median(row['min_sj'] for row in ok):.3f} | {below} | "
                f"{_median(row[key] for row in ok):g} |"
            )
    return "\n".join([*lines, "", *targets(runs)])


def targets(runs: list[dict]) -> list[str]:
    out: list[str] = []
    paper = [r for r in runs if r["set"] == "paper" and "error" not in r]
    for m in OURS:
        missed = [
            f"{r['name']} {r[m]['share']:.1f} %" if _ok(r, m) else f"{r['name']} {r[m]['status']}"
            for r in paper
            if not _ok(r, m) or r[m]["share"] < PAPER_SHARE
        ]
        if paper:
            out.append(f"- paper, {m}: >= {PAPER_SHARE:g} % on every example: " + _verdict(missed))
    corpus = [r for r in runs if r["set"] == "corpus" and "error" not in r]
    if not corpus:
        return out
    same = [r for r in corpus if all(_ok(r, m) for m in (*OURS, PEER))]
    peer_share = _median(r[PEER]["share"] for r in same)
    for m in OURS:
        share = _median(r[m]["share"] for r in same)
        met = "met" if share >= peer_share else "missed"
        out.append(
            f"- corpus, {m}: median share {share:.1f} % against Gmsh QS {peer_share:.1f} % on "
            f"the same {len(same)} domains: {met}"
        )
        floor = _median(r[m]["min_sj"] for r in corpus if _ok(r, m))
        met = "met" if floor >= MEDIAN_MIN_SJ else "missed"
        out.append(f"- corpus, {m}: median min SJ {floor:.3f} (>= {MEDIAN_MIN_SJ}): {met}")
        low = [r for r in corpus if _ok(r, m) and r[m]["min_sj"] < FLOOR_SJ]
        unforced = [r for r in low if (r.get("min_corner_deg") or 180) >= FORCING_CORNER_DEG]
        forced = [r for r in low if r not in unforced]
        out.append(
            f"- corpus, {m}: no mesh under {FLOOR_SJ} unless a corner under "
            f"{FORCING_CORNER_DEG:g}° forces it: "
            + _verdict([f"{r['name']} {r[m]['min_sj']:.3f}" for r in unforced])
            + "".join(
                f"; forced: {r['name']} {r[m]['min_sj']:.3f} (corner {r['min_corner_deg']:.1f}° "
                f"at {tuple(r['min_corner_at'])})"
                for r in forced
            )
        )
    return out


def _verdict(missed: list[str]) -> str:
    return "met" if not missed else f"missed ({len(missed)}): " + ", ".join(missed)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=SETS, default=list(SETS))
    parser.add_argument("--limit", type=int, help="the first domains of each set only")
    parser.add_argument("--names", nargs="+", help="only the domains whose name holds one of these")
    parser.add_argument("--generated", type=int, default=3, help="shapes per generated family")
    parser.add_argument("--quads", type=float, default=800.0, help="h = sqrt(area / this)")
    parser.add_argument("--max-tries", type=int, default=5, help="Gmsh meshes to match a count")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per domain")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, help="write every row here (JSON lines)")
    parser.add_argument("--summary", type=Path, help="only print the tables of such a file")
    args = parser.parse_args(argv)
    import quadblock

    where = Path(quadblock.__file__).resolve().parent
    git = ["git", "-C", str(where), "describe", "--always", "--dirty"]
    rev = subprocess.run(git, capture_output=True, text=True, check=False).stdout.strip()
    command = shlex.join([".venv/bin/python", "bench/bench_quality.py", *argv])
    print(f"- command: `{command}`\n- date: {datetime.now().astimezone():%Y-%m-%d %H:%M %Z}")
    print(f"- machine: {machine()}\n- quadblock from {where} (git {rev or '-'})", flush=True)
    if args.summary:
        runs = [json.loads(line) for line in args.summary.read_text().splitlines() if line]
        print(f"- {len(runs)} domains read from {args.summary}\n")
    else:
        todo = [
            t | {"quads": args.quads, "timeout": args.timeout, "max_tries": args.max_tries}
            for t in _interleaved(tasks(args.only, limit=args.limit, generated=args.generated))
            if not args.names or any(part in t["name"] for part in args.names)
        ]
        start, runs = time.monotonic(), []
        # Every row is written as it comes, so that a long run stopped early keeps its rows.
        with ProcessPoolExecutor(max_workers=args.workers) as pool, _lines(args.json) as out:
            for run in pool.map(measure, todo):
                runs.append(run)
                out.write(json.dumps(run) + "\n")
                out.flush()
        print(f"- {len(runs)} domains, wall time {time.monotonic() - start:.0f} s\n")
    print(per_domain(runs) + "\n\n" + summary(runs))
    return 0


def _interleaved(todo: list[dict]) -> list[dict]:
    """The sets take turns, so that a run stopped early has measured each of them."""
    by_set = [[t for t in todo if t["set"] == name] for name in SETS]
    turns = itertools.zip_longest(*by_set)
    return [t for turn in turns for t in turn if t is not None]


def _lines(path: Path | None):
    return open(path, "w", encoding="utf-8") if path else open(os.devnull, "w")


if __name__ == "__main__":
    raise SystemExit(main())
