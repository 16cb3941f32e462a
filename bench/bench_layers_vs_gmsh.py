"""Benchmark: boundary layers by quadblock against Gmsh's BoundaryLayer field (issue 14).

Not part of the test suite. Run ``PYTHONPATH=src .venv/bin/python
bench/bench_layers_vs_gmsh.py`` from the repository root. The NACA 0012 in a channel
(``examples/naca0012_channel.json``, chord 1) gets wall layers on its ``airfoil`` patch,
first cell ``--first`` (1e-5), ratio ``--ratio`` (1.15), ``--count`` (30) layers, from both
meshers in this one run:

* **quadblock**: ``quadblock.mesh(domain, layers={"airfoil": LayerSpec(...)})``, the band of
  layer blocks in the layout (docs/partition.md, "Boundary layers in the layout");
* **Gmsh**: the same curves through OpenCASCADE (``quadblock.compare.occ``), a
  ``BoundaryLayer`` field (``Size`` = first, ``Ratio``, ``Thickness`` of the same count,
  ``Quads`` = 1, a fan of ``Mesh.BoundaryLayerFanElements`` at the trailing edge) and
  Frontal-Delaunay for quads with Blossom recombination, its ``Mesh.MeshSizeMax`` adjusted (secant
  steps on log count) until its element count is within ``--match`` (5 %) of quadblock's.

Both meshes are measured by the same code, which knows nothing of either mesher's structure:
from every wall node that is not a corner (the wall turns by under 30° there), the mesh edge
most nearly along the wall normal is followed inwards, then at each node the edge most nearly
straight on, for ``count`` steps; the first step is the first-cell height and the ratios of
consecutive steps the growth. Columns: wall time and CPU time (``time.process_time``, the
figure to compare under load) of the whole ``quadblock.mesh`` after a warm-up (its default
``method="auto"`` meshes by both methods and keeps the better) and of Gmsh's geometry, field
and ``generate(2)``, elements (and Gmsh's triangles), min SJ,
the first-cell height (min / max over the wall, against the request), the growth ratio (min /
max over the first ``count - 1`` steps) and the wall nodes measured.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_stages import machine  # noqa: E402

import quadblock  # noqa: E402
from quadblock.quality import quad_quality  # noqa: E402

EXAMPLE = ROOT / "examples" / "naca0012_channel.json"
PATCH = "airfoil"
#: A wall node is a corner (not measured) where the wall turns by more than this.
CORNER_TURN = math.radians(30.0)


@dataclass(frozen=True)
class WallLayers:
    """What :func:`wall_layers` measures along one wall."""

    first_min: float
    first_max: float
    growth_min: float
    growth_max: float
    nodes: int


@dataclass(frozen=True)
class Row:
    mesher: str
    seconds: float
    cpu: float
    quads: int
    triangles: int
    min_sj: float
    layers: WallLayers


def _neighbours(quads: np.ndarray, n_points: int) -> list[np.ndarray]:
    edges = np.concatenate([quads[:, [k, (k + 1) % 4]] for k in range(4)])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    both = np.concatenate([edges, edges[:, ::-1]])
    order = np.argsort(both[:, 0], kind="stable")
    starts = np.searchsorted(both[order, 0], np.arange(n_points + 1))
    targets = both[order, 1]
    return [targets[starts[k] : starts[k + 1]] for k in range(n_points)]


def _wall_chain(points: np.ndarray, quads: np.ndarray, wall: np.ndarray) -> list[int]:
    """The wall's nodes in order round the closed wall (boundary edges between wall nodes)."""
    edges = np.concatenate([quads[:, [k, (k + 1) % 4]] for k in range(4)])
    key = np.sort(edges, axis=1)
    _, index, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    boundary = edges[index[counts == 1]]
    on_wall = wall[boundary[:, 0]] & wall[boundary[:, 1]]
    following = dict(boundary[on_wall].tolist())
    start = next(iter(following))
    chain = [start]
    while following[chain[-1]] != start:
        chain.append(following[chain[-1]])
    return chain


def wall_layers(points, quads, wall: np.ndarray, count: int) -> WallLayers:
    """Follow the mesh lines leaving the wall (the nodes where ``wall`` is True) inwards."""
    neighbours = _neighbours(quads, len(points))
    chain = _wall_chain(points, quads, wall)
    firsts, growths = [], []
    for k, node in enumerate(chain):
        before, after = points[chain[k - 1]], points[chain[(k + 1) % len(chain)]]
        t1, t2 = points[node] - before, after - points[node]
        turn = abs(math.atan2(t1[0] * t2[1] - t1[1] * t2[0], float(t1 @ t2)))
        if turn > CORNER_TURN:
            continue
        tangent = (after - before) / np.linalg.norm(after - before)
        direction = np.array([-tangent[1], tangent[0]])  # the domain is to the left of the wall
        steps, here = [], node
        for _ in range(count):
            candidates = [n for n in neighbours[here] if not wall[n]]
            if not candidates:
                break
            vectors = points[candidates] - points[here]
            lengths = np.linalg.norm(vectors, axis=1)
            best = int(np.argmax(vectors @ direction / lengths))
            steps.append(float(lengths[best]))
            direction = vectors[best] / lengths[best]
            here = candidates[best]
        if len(steps) == count:
            firsts.append(steps[0])
            growths.extend(np.array(steps[1:]) / np.array(steps[:-1]))
    return WallLayers(
        min(firsts), max(firsts), float(min(growths)), float(max(growths)), len(firsts)
    )


def _on_airfoil(domain, points: np.ndarray) -> np.ndarray:
    import shapely

    # Sampled within 1e-9 of the curve, so a node on it is within about that of the ring,
    # and a first layer node (1e-5 off) is far from it.
    ring = shapely.LinearRing(domain.loops[1].sample(1e-9))
    return shapely.distance(shapely.points(points), ring) < 1e-7


def ours(domain, first: float, ratio: float, count: int, size: float, wall: float) -> Row:
    options = dict(
        size=size,
        sizes={PATCH: wall},
        layers=[quadblock.LayerSpec.of(PATCH, first=first, ratio=ratio, count=count)],
    )
    quadblock.mesh(domain, **options)  # the imports and caches of a first run
    start, cpu = time.perf_counter(), time.process_time()
    result = quadblock.mesh(domain, **options)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    points, quads = result.points, result.quads
    on_wall = _on_airfoil(domain, points)
    quality = quad_quality(points, quads)
    return Row(
        "quadblock",
        seconds,
        cpu,
        len(quads),
        0,
        float(quality.scaled_jacobian.min()),
        wall_layers(points, quads, on_wall, count),
    )


def _gmsh_once(domain, first, ratio, count, size_max, fan, wall):
    from quadblock.compare.occ import _mesh_arrays, import_peer_gmsh, occ_geometry
    from quadblock.gmsh_session import gmsh_model

    gmsh = import_peer_gmsh()
    options = {
        "General.Terminal": 0,
        "Mesh.Algorithm": 8,
        "Mesh.RecombinationAlgorithm": 1,
        "Mesh.RecombineAll": 1,
        "Mesh.MeshSizeMin": 0.0,
        "Mesh.MeshSizeMax": size_max,
        "Mesh.BoundaryLayerFanElements": fan,
    }
    with gmsh_model(gmsh, options, prefix="quadblock-bench-layers"):
        start, cpu = time.perf_counter(), time.process_time()
        pieces = occ_geometry(gmsh, domain)
        airfoil = [tag for tag, *_ in pieces[len(domain.loops[0].curves) :]]
        ends = gmsh.model.getBoundary([(1, tag) for tag in airfoil], combined=False)
        gmsh.model.mesh.setSize([(0, abs(p)) for _, p in ends], wall)  # the wall's spacing
        field = gmsh.model.mesh.field
        f = field.add("BoundaryLayer")
        field.setNumbers(f, "CurvesList", airfoil)
        field.setNumber(f, "Size", first)
        field.setNumber(f, "Ratio", ratio)
        field.setNumber(f, "Thickness", first * (ratio**count - 1) / (ratio - 1))
        field.setNumber(f, "Quads", 1)
        # The trailing edge: where the airfoil's one curve starts (occ_geometry halves it).
        (_, te), _ = gmsh.model.getBoundary([(1, airfoil[0])], oriented=True)
        field.setNumbers(f, "FanPointsList", [abs(te)])
        field.setAsBoundaryLayer(f)
        gmsh.model.mesh.generate(2)
        points, quads, triangles = _mesh_arrays(gmsh)
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    return points, quads, triangles, seconds, cpu


def _gmsh_child(first, ratio, count, size_max, fan, wall):
    """:func:`_gmsh_once` on the example, in a child process (Gmsh 4.15 crashes on some sizes
    with a boundary layer field and a fan: a segmentation fault, seen at 0.1 / 0.01)."""
    return _gmsh_once(_example(), first, ratio, count, size_max, fan, wall)


def gmsh_row(domain, first, ratio, count, target: int, *, match: float, fan: int, wall) -> Row:
    """Gmsh's mesh with its far size adjusted to ``target`` elements (within ``match``) by
    :func:`quadblock.compare.matching.match_count`; a try that crashes Gmsh is made again at
    a size 3 % smaller (at most three times), and counted."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    from quadblock.compare.matching import match_count
    from quadblock.compare.records import PeerMesh

    context = multiprocessing.get_context("spawn")
    crashes = []
    cpus = {}  # a try's wall seconds (match_count keeps them): its CPU seconds

    def run(_domain, _method, size, _timeout) -> PeerMesh:
        for _ in range(3):
            with ProcessPoolExecutor(1, mp_context=context) as pool:
                try:
                    mesh = pool.submit(_gmsh_child, first, ratio, count, size, fan, wall)
                    points, quads, triangles, seconds, cpu = mesh.result()
                    peer = PeerMesh(points, quads, triangles, seconds, float(size))
                    cpus[seconds] = cpu
                    return peer
                except BrokenProcessPool:
                    crashes.append(size)
                    size *= 0.97
        raise RuntimeError(f"Gmsh crashed three times from far size {size / 0.97**3:.4g}")

    # FD + Blossom ("gmsh-paving") starts at Mesh.MeshSizeMax = h: 0.1, the far size.
    found = match_count(domain, "gmsh-paving", 0.1, target, tolerance=match, max_tries=12, run=run)
    on_wall = _on_airfoil(domain, found.points)
    return Row(
        "gmsh BoundaryLayer + FD/Blossom"
        + (f" ({len(crashes)} tries crashed Gmsh)" if crashes else ""),
        found.seconds,
        cpus[found.seconds],
        len(found.quads),
        len(found.triangles),
        float(found.quality.scaled_jacobian.min()),
        wall_layers(found.points, found.quads, on_wall, count),
    )


def _example():
    domain = quadblock.read(EXAMPLE)
    return domain[0] if isinstance(domain, list) else domain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", type=float, default=1e-5)
    parser.add_argument("--ratio", type=float, default=1.15)
    parser.add_argument("--count", type=int, default=30)
    parser.add_argument("--match", type=float, default=0.05, help="element counts within this")
    parser.add_argument("--fan", type=int, default=5, help="Gmsh's fan elements at the TE")
    parser.add_argument("--size", type=float, default=0.1, help="the size away from the wall")
    parser.add_argument("--wall", type=float, default=0.01, help="the size along the airfoil")
    args = parser.parse_args()
    domain = _example()
    rows = [ours(domain, args.first, args.ratio, args.count, args.size, args.wall)]
    rows.append(
        gmsh_row(
            domain,
            args.first,
            args.ratio,
            args.count,
            rows[0].quads,
            match=args.match,
            fan=args.fan,
            wall=args.wall,
        )
    )
    print(f"# {machine()}")
    print(
        f"# first {args.first:g}, ratio {args.ratio:g}, {args.count} layers on '{PATCH}'; "
        f"h {args.size:g}, {args.wall:g} along the airfoil"
    )
    print(
        "| mesher | wall s | CPU s | quads (+ triangles) | min SJ | first cell min / max "
        "(request) | growth min / max | wall nodes |"
    )
    print("|---|---:|---:|---:|---:|---|---|---:|")
    for r in rows:
        w = r.layers
        print(
            f"| {r.mesher} | {r.seconds:.3f} | {r.cpu:.3f} | {r.quads:,}"
            + (f" (+ {r.triangles:,})" if r.triangles else "")
            + f" | {r.min_sj:.3f} | {w.first_min:.3g} / {w.first_max:.3g} ({args.first:g}) "
            f"| {w.growth_min:.3f} / {w.growth_max:.3f} | {w.nodes} |"
        )
    print(
        f"\ntime ratio quadblock / Gmsh: {rows[0].seconds / rows[1].seconds:.2f} wall, "
        f"{rows[0].cpu / rows[1].cpu:.2f} CPU"
    )


if __name__ == "__main__":
    main()
