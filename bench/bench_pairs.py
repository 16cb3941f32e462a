"""Benchmark: singularities chosen by the result, a +/- pair added where a block is distorted.

Not part of the test suite. Run ``.venv/bin/python bench/bench_pairs.py`` from the repository
root. Issue 12's cases for the paper's Fig. 31 remark, each by both methods at the default
size (diagonal / 40): the 'B' and 'G' of DejaVu Sans (``tests/corpus/make_corpus.py``), the
regular octagon and a six-point star (radii 1 and 0.5). Per case and method: the blocks, the
share of elements above scaled Jacobian 0.95 and the minimum, the largest block aspect ratio
(:class:`quadblock.layout.measures.LayoutMeasures`), how many singularities were located and
how many irregular interior nodes the mesh has, whether a pair was added, and the seconds.
To measure another tree, put its ``src`` first: ``PYTHONPATH=/tmp/x/src``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "corpus")]

from make_corpus import glyph_domains  # noqa: E402

import quadblock  # noqa: E402
from canonical import regular_polygon  # noqa: E402
from quadblock.layout.measures import layout_measures  # noqa: E402
from quadblock.readers.json_format import domains_from_dict  # noqa: E402


def star(points: int = 6, inner: float = 0.5) -> dict:
    """A star polygon of ``points`` tips on the unit circle, its notches at ``inner``."""
    corners = []
    for i in range(2 * points):
        r = 1.0 if i % 2 == 0 else inner
        a = math.pi / 2 + math.pi * i / points
        corners.append([r * math.cos(a), r * math.sin(a)])
    return {"outer": corners}


CASES = {
    "glyph B": lambda: glyph_domains("B")[0],
    "glyph G": lambda: glyph_domains("G")[0],
    "octagon": lambda: {"outer": regular_polygon(8)},
    "six-point star": star,
}


def row(name: str, method: str) -> str:
    (domain,) = domains_from_dict(CASES[name]())
    t0 = time.perf_counter()
    result = quadblock.mesh(domain, method=method)
    seconds = time.perf_counter() - t0
    q = result.quality.summary()
    measures = layout_measures(result.layout, result.intervals)
    added = any("a +/- pair is added" in note for note in result.layout.notes)
    fallback = result.layout.method.endswith("+fallback")
    return (
        f"| {name} | {method} | {len(result.layout.blocks)}{' (fallback)' if fallback else ''} "
        f"| {q['scaled_jacobian_pct_above_0.95']:.1f} % | {q['scaled_jacobian_min']:.3f} "
        f"| {measures.max_block_aspect_ratio:.1f} | {len(result.singularities)} "
        f"| {len(result.singular_nodes())} | {'yes' if added else '-'} | {seconds:.1f} |"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="ma,offset", help="comma-separated")
    args = parser.parse_args(argv)
    print(f"quadblock from {Path(quadblock.__file__).parent}")
    print()
    print(
        "| case | method | blocks | SJ > 0.95 | SJ min | max aspect ratio | located "
        "| mesh singular nodes | pair added | s |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---|---:|")
    for name in CASES:
        for method in args.methods.split(","):
            print(row(name, method), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
