"""Time every mesh writer on a 1000 x 1000 grid of quads (10^6 quads, 1,002,001 nodes).

Each format is written through :func:`quadblock.writers.registry.write_mesh` (the output
transaction included: temporary file, fsync, checks, rename) with the quality computed
beforehand, into a temporary folder; the size is that of every file the format writes.

    .venv/bin/python bench/bench_writers.py                  # every format
    .venv/bin/python bench/bench_writers.py m.vtu m.msh      # some
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from quadblock.meshing.model import QuadMesh
from quadblock.quality import mesh_quality
from quadblock.writers.registry import write_mesh

NAMES = ("m.vtu", "m.vtm", "m.msh", "m.inp", "m.p3d", "m.cgns")


def grid_mesh(n: int) -> QuadMesh:
    """An ``n`` x ``n`` grid of quads on the 2 x 1 rectangle, one block, one patch."""
    x, y = np.meshgrid(np.linspace(0, 2, n + 1), np.linspace(0, 1, n + 1))
    grid = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    quads = np.column_stack(
        [grid[:-1, :-1].ravel(), grid[:-1, 1:].ravel(), grid[1:, 1:].ravel(), grid[1:, :-1].ravel()]
    )
    ring = np.concatenate([grid[0, :], grid[1:, -1], grid[-1, -2::-1], grid[-2:0:-1, 0]])
    edges = np.column_stack([ring, np.roll(ring, -1)])
    return QuadMesh(
        points=np.column_stack([x.ravel(), y.ravel()]),
        quads=quads,
        block_ids=np.zeros(len(quads), dtype=int),
        block_nodes=(grid,),
        boundary_edges=edges,
        boundary_patches=np.zeros(len(edges), dtype=int),
        patch_names=("wall",),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=NAMES, help="file names to write")
    parser.add_argument("--n", type=int, default=1000, help="quads along each side")
    args = parser.parse_args()
    mesh = grid_mesh(args.n)
    quality = mesh_quality(mesh)
    print(f"{mesh.n_quads} quads, {mesh.n_points} nodes")
    for name in args.names:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / name
            start = time.perf_counter()
            write_mesh(path, mesh, quality=quality)
            seconds = time.perf_counter() - start
            size = sum(p.stat().st_size for p in Path(tmp).rglob("*") if p.is_file())
            print(f"{name}: {seconds:.2f} s, {size / 2**20:.1f} MiB")


if __name__ == "__main__":
    main()
