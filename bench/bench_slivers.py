"""Benchmark: the layouts with and without their sliver sheets collapsed (issue 12, item 2).

Not part of the test suite. Run ``.venv/bin/python bench/bench_slivers.py`` from the repository
root. For the issue's shapes (``tests/test_slivers.py``'s ``SHAPES``: the bracket, two close
holes, a diamond hole, the heptagon, the hexagon), every example in ``examples/`` and every
region of ``tests/corpus/``, at h = diagonal / 40, by each method, it meshes with
``quadblock.mesh`` twice: as it is, and with the collapse step
(``quadblock.pipeline._slivers_collapsed_if_better``) left out. It prints a markdown table of
the blocks, the slivers (:func:`quadblock.layout.simplify.slivers`), the thinnest block in
elements, the share of elements with scaled Jacobian above 0.95 and the minimum scaled
Jacobian, before -> after, then the totals and medians; ``--json FILE`` keeps the rows.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests")]

from test_slivers import SHAPES  # noqa: E402


def cases(only: str | None):
    """``(name, make domain)`` of every shape, example region and corpus region."""
    import quadblock

    found = list(SHAPES.items())
    manifest = json.loads((ROOT / "tests" / "corpus" / "manifest.json").read_text())
    files = sorted(
        p for p in (ROOT / "examples").iterdir() if p.suffix in {".json", ".svg", ".dxf"}
    ) + [ROOT / "tests" / "corpus" / n for n in sorted(manifest)]
    for path in files:
        if path.name == "bracket.dxf":
            continue  # in SHAPES
        for region, domain in enumerate(quadblock.read(path), 1):
            name = path.name if region == 1 else f"{path.name}#{region}"
            found.append((name, lambda d=domain: d))
    return [(n, m) for n, m in found if only is None or only in n]


def figures(domain, method: str, collapse: bool) -> dict:
    import quadblock
    import quadblock.pipeline as pipeline
    from quadblock.layout.measures import layout_measures
    from quadblock.layout.simplify import slivers

    step = pipeline._slivers_collapsed_if_better
    if not collapse:
        pipeline._slivers_collapsed_if_better = lambda layout, result, **_: (layout, result)
    try:
        h = domain.tolerance.diagonal / 40
        result = quadblock.mesh(domain, method=method, size=h)
    finally:
        pipeline._slivers_collapsed_if_better = step
    summary = result.quality.summary()
    return {
        "blocks": len(result.layout.blocks),
        "slivers": len(slivers(result.layout, result.intervals, h)),
        "min_width": layout_measures(result.layout, result.intervals).min_block_width,
        "share": summary["scaled_jacobian_pct_above_0.95"],
        "min_sj": summary["scaled_jacobian_min"],
        "fallback": result.layout.method.endswith("+fallback"),
    }


def _pair(before, after, form: str) -> str:
    a, b = format(before, form), format(after, form)
    return a if a == b else f"{a} -> **{b}**"


def main(argv=None) -> int:
    from quadblock.errors import QuadblockError

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", nargs="*", default=["ma", "offset"])
    parser.add_argument("--only", help="only the cases whose name holds this")
    parser.add_argument("--json", type=Path, help="write the rows here")
    args = parser.parse_args(argv)
    print("| case | method | blocks | slivers | min width | SJ > 0.95 (%) | SJ min |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for name, make in cases(args.only):
        domain = make()
        for method in args.methods:
            try:
                before = figures(domain, method, collapse=False)
                after = figures(domain, method, collapse=True)
            except QuadblockError as exc:
                print(f"| {name} | {method} | failed: {type(exc).__name__}: {exc} | | | | |")
                continue
            rows.append({"case": name, "method": method, "before": before, "after": after})
            cells = " | ".join(
                _pair(before[key], after[key], form)
                for key, form in (
                    ("blocks", "d"),
                    ("slivers", "d"),
                    ("min_width", "d"),
                    ("share", ".1f"),
                    ("min_sj", ".3f"),
                )
            )
            print(f"| {name} | {method} | {cells} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    for key, form in (("blocks", "d"), ("slivers", "d")):
        b, a = (sum(r[w][key] for r in rows) for w in ("before", "after"))
        print(f"\ntotal {key}: {b:{form}} -> {a:{form}}")
    for key in ("share", "min_sj"):
        b, a = (statistics.median(r[w][key] for r in rows) for w in ("before", "after"))
        print(f"median {key}: {b:.3f} -> {a:.3f}")
    changed = [r for r in rows if r["before"]["blocks"] != r["after"]["blocks"]]
    worse = [r for r in rows if r["after"]["min_sj"] < r["before"]["min_sj"] - 1e-9]
    print(f"layouts changed: {len(changed)} of {len(rows)}; min SJ lower: {len(worse)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
