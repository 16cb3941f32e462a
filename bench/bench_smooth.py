"""Benchmark: transfinite blocks (TFI) against the smoothed mesh (issue 12, paper §7).

Not part of the test suite. Run ``.venv/bin/python bench/bench_smooth.py`` from the repository
root. For every example in ``examples/`` (h = diagonal / 40) and every region of
``tests/corpus/`` (h = diagonal / 30), by each method, it meshes without smoothing
(``quadblock.mesh(..., smooth="none")``: TFI, Winslow-untangled where a block folds), smooths
that mesh (:func:`quadblock.meshing.smooth.smoothed`) and prints, as a markdown table, the
share of elements with scaled Jacobian above 0.95 and the minimum scaled Jacobian of both,
then the medians.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cases() -> list[tuple[Path, float]]:
    """``(file, divisor of the diagonal)`` of every example and corpus file."""
    examples = sorted(
        p for p in (ROOT / "examples").iterdir() if p.suffix in {".json", ".svg", ".dxf"}
    )
    manifest = json.loads((ROOT / "tests" / "corpus" / "manifest.json").read_text())
    return [(p, 40.0) for p in examples] + [
        (ROOT / "tests" / "corpus" / n, 30.0) for n in sorted(manifest)
    ]


def main(argv=None) -> int:
    import numpy as np

    import quadblock
    from quadblock.errors import QuadblockError
    from quadblock.meshing.smooth import smoothed
    from quadblock.quality import GOOD_SCALED_JACOBIAN, scaled_jacobian

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", nargs="*", default=["ma", "offset"])
    args = parser.parse_args(argv)
    print(
        "| case | method | quads | TFI SJ > 0.95 | smoothed SJ > 0.95 | TFI SJ min "
        "| smoothed SJ min | smoothing s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    for path, divisor in cases():
        for region, domain in enumerate(quadblock.read(path), 1):
            name = path.name if region == 1 else f"{path.name}#{region}"
            for method in args.methods:
                h = domain.tolerance.diagonal / divisor
                try:
                    raw = quadblock.mesh(domain, method=method, size=h, smooth="none").mesh
                except QuadblockError as exc:
                    print(f"| {name} | {method} | failed: {type(exc).__name__} | | | | | |")
                    continue
                t = time.perf_counter()
                after = smoothed(raw, domain)
                seconds = time.perf_counter() - t
                before_sj = scaled_jacobian(raw.points, raw.quads)
                after_sj = scaled_jacobian(after.points, after.quads)
                row = (
                    100 * float(np.mean(before_sj > GOOD_SCALED_JACOBIAN)),
                    100 * float(np.mean(after_sj > GOOD_SCALED_JACOBIAN)),
                    float(before_sj.min()),
                    float(after_sj.min()),
                )
                rows.append(row)
                print(
                    f"| {name} | {method} | {raw.n_quads} | {row[0]:.1f} % | {row[1]:.1f} % "
                    f"| {row[2]:.3f} | {row[3]:.3f} | {seconds:.3f} |",
                    flush=True,
                )
    med = [statistics.median(r[k] for r in rows) for k in range(4)]
    print(
        f"| **median of {len(rows)}** | | | {med[0]:.1f} % | {med[1]:.1f} % | {med[2]:.3f} "
        f"| {med[3]:.3f} | |"
    )
    lower_share = sum(r[1] < r[0] for r in rows)
    lower_min = sum(r[3] < r[2] - 1e-12 for r in rows)
    print(
        f"\nsmoothed below TFI: share above 0.95 in {lower_share}, min SJ in {lower_min} "
        f"of {len(rows)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
