"""Benchmark: ``quadblock mesh`` (MA method) against Gmsh's quasi-structured mesher (issue 7).

Not part of the test suite; needs gmsh (``pip install 'quadblock[peers]'``). Run
``.venv/bin/python bench/bench_vs_gmsh.py`` from the repository root (``--quick``: the smaller
count only). For each bundled example and each target count it runs
:func:`quadblock.compare.compare` with the quasi-structured peer only, so that both meshes are
made in one run, on one machine, at one element count (Gmsh's ``Mesh.MeshSizeMax`` adjusted
until its count is within 2% of the MA mesh's, or the row says how far off it stayed), and
prints the wall times and their ratio:

* ``quadblock``: the whole of :func:`quadblock.pipeline.mesh` (singularities, partition,
  intervals, transfinite, smoothing, validation, quality), after an untimed warm-up;
* ``gmsh``: geometry from the true curves, ``generate(2)`` and reading the mesh back, for the
  mesh that is compared (the count-matching tries are in ``gmsh all tries``), in a child
  process whose start and imports are not counted.

``ratio`` is gmsh / quadblock: above 1, quadblock is faster.
"""

from __future__ import annotations

import argparse
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: example -> two element sizes (about 600-1,900 and 1,600-3,900 quads) at which the MA mesh is
#: made (the bracket and the airfoil fail in the layout stage at some sizes, see the docs).
CASES = {
    "fig8_convex_arc.json": (0.1541, 0.077),
    "fig10b_concave_near_vertex.json": (0.1204, 0.06),
    "fig27_plate_with_hole.json": (0.09, 0.045),
    "naca0012_channel.json": (0.07, 0.035),
    "bracket.dxf": (2.0, 1.5),
}


def machine() -> str:
    from quadblock.compare.machine import machine_line

    return machine_line()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the smaller count only")
    args = parser.parse_args(argv)

    import gmsh

    from quadblock.compare import compare

    print(f"# {machine()}, gmsh {gmsh.__version__}")
    print(
        "\n| example | h | quads (quadblock) | quads (gmsh) | quadblock s | gmsh s "
        "| gmsh all tries s | tries | ratio gmsh/quadblock | note |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, sizes in CASES.items():
        for size in sizes[:1] if args.quick else sizes:
            result = compare(ROOT / "examples" / name, size=size, peers=("gmsh-quasi-structured",))
            ma, qqs = result.result("ma"), result.result("gmsh-quasi-structured")
            if not ma.ok or not qqs.ok:
                why = ma.status if not ma.ok else qqs.status
                print(f"| {name} | {size:g} | | | | | | | | {why} |")
                continue
            notes = "; ".join(n for n in qqs.notes if "off after" in n)
            print(
                f"| {name} | {size:g} | {ma.elements:,} | {qqs.elements:,} "
                f"| {ma.seconds:.3f} | {qqs.seconds:.3f} | {qqs.seconds_total:.2f} "
                f"| {qqs.tries} | {qqs.seconds / ma.seconds:.2f} | {notes} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
