"""Benchmark: ``quadblock mesh`` (MA method) against Gmsh's quasi-structured mesher (issue 7).

Not part of the test suite; needs gmsh (``pip install 'quadblock[peers]'``). Run
``.venv/bin/python bench/bench_vs_gmsh.py`` from the repository root (``--quick``: the smaller
count only; ``--counts 1000 10000 100000``: instead of the two sizes, the size that gives each
of these MA element counts, calibrated on a probe mesh, quads ~ c / h^2; ``--examples``: a
subset). For each bundled example and each target count it runs
:func:`quadblock.compare.compare` with the quasi-structured peer only, so that both meshes are
made in one run, on one machine, at one element count (Gmsh's ``Mesh.MeshSizeMax`` adjusted
until its count is within 2% of the MA mesh's, or the row says how far off it stayed), and
prints the wall times and their ratio:

* ``quadblock``: the whole of :func:`quadblock.pipeline.mesh` (singularities, partition,
  intervals, transfinite, smoothing, validation, quality), after an untimed warm-up (here also
  a 10^4-quad square, which loads the compiled kernels of :mod:`quadblock.kernels`: a fresh
  process pays about 0.6 s of CPU for numba on its first large mesh);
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


def _calibrated(path: Path, size: float, count: int) -> float:
    """The size at which the MA mesh of ``path`` has about ``count`` quads (quads ~ c / h^2)."""
    from quadblock.pipeline import mesh
    from quadblock.readers import read

    (domain,) = read(path)[:1]
    quads = mesh(domain, method="ma", size=size).mesh.n_quads
    return size * (quads / count) ** 0.5


def _warm_up_kernels() -> None:
    from quadblock.geometry.build import build_domain, polygon_loop
    from quadblock.pipeline import mesh

    mesh(build_domain(polygon_loop([[0, 0], [1, 0], [1, 1], [0, 1]])), method="ma", size=0.01)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the smaller count only")
    parser.add_argument("--counts", type=int, nargs="*", help="MA element counts to aim at")
    parser.add_argument("--examples", nargs="*", default=list(CASES), help="a subset of CASES")
    parser.add_argument("--max-tries", type=int, default=10, help="Gmsh meshes per row at most")
    args = parser.parse_args(argv)

    import gmsh

    from quadblock.compare import compare

    print(f"# {machine()}, gmsh {gmsh.__version__}")
    print(
        "\n| example | h | quads (quadblock) | quads (gmsh) | quadblock s | gmsh s "
        "| gmsh all tries s | tries | ratio gmsh/quadblock | note |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    _warm_up_kernels()
    for name in args.examples:
        sizes = CASES[name]
        path = ROOT / "examples" / name
        if args.counts:
            sizes = tuple(_calibrated(path, sizes[0], n) for n in args.counts)
        for size in sizes[:1] if args.quick else sizes:
            result = compare(
                path, size=size, peers=("gmsh-quasi-structured",), max_tries=args.max_tries
            )
            ma, qqs = result.result("ma"), result.result("gmsh-quasi-structured")
            if not ma.ok or not qqs.ok:
                why = ma.status if not ma.ok else qqs.status
                print(f"| {name} | {size:.4g} | | | | | | | | {why} |", flush=True)
                continue
            notes = "; ".join(n for n in qqs.notes if "off after" in n)
            print(
                f"| {name} | {size:.4g} | {ma.elements:,} | {qqs.elements:,} "
                f"| {ma.seconds:.3f} | {qqs.seconds:.3f} | {qqs.seconds_total:.2f} "
                f"| {qqs.tries} | {qqs.seconds / ma.seconds:.2f} | {notes} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
