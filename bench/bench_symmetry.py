"""Mirror-symmetric shapes of tests/test_symmetry.py: quality and mirror error (issue 12 item 4).

Prints a Markdown table: share of quads with scaled Jacobian above 0.95, the minimum scaled
Jacobian and the mirror error of the mesh (largest distance from a mirrored node to the
nearest node, / diagonal) at h = diagonal / 40, for each shape and method.

    PYTHONPATH=src python bench/bench_symmetry.py [SHAPE ...]

The shapes are test_symmetry's SYMMETRIC (default: the ones issue 12 named or that were
asymmetric at 2371445); run it with another tree's ``src`` on PYTHONPATH to measure that tree.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import quadblock
from test_symmetry import SYMMETRIC, mirror_error

DEFAULT = (
    "triangle",
    "hexagon",
    "annulus",
    "disc",
    "thin_triangle",
    "diamond_hole_plate",
    "two_holes_plate",
)


def main(names) -> None:
    print("| shape | method | SJ > 0.95 | min SJ | mirror error / diagonal |")
    print("|---|---|---|---|---|")
    for name in names:
        make, axis = SYMMETRIC[name]
        for method in ("ma", "offset"):
            domain = make()
            result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 40)
            sj = result.quality.scaled_jacobian
            diagonal = domain.tolerance.diagonal
            error = mirror_error(result.points, domain.center, axis) / diagonal
            print(
                f"| {name} | {method} | {100 * np.mean(sj > 0.95):.1f} % | {sj.min():.3f} "
                f"| {error:.2g} |",
                flush=True,
            )


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
