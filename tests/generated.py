"""Seeded families of generated domains, shared by tests/test_generated.py and
bench/bench_robustness.py (which describes the families).

:func:`shape` gives the JSON domain dict of one ``(family, seed)``, always the same shape;
:func:`shapes` the first ``n`` of a family. :func:`check_mesh` is what the tests assert of
every mesh, on top of the validation :func:`quadblock.mesh` does itself.
"""

from __future__ import annotations

from itertools import count, islice

import numpy as np

from canonical import circle
from corpus.make_corpus import random_polygon

FAMILIES = ("star", "star+holes", "plate+circle", "rectilinear", "rect+holes")
FAMILY_KEY = {name: k for k, name in enumerate(FAMILIES)}  # decorrelates the families' rngs


def _ring(geom) -> list:
    return [[float(x), float(y)] for x, y in geom.exterior.coords[:-1]]


def _rectilinear(rng, holes: int) -> dict:
    from shapely.geometry import box
    from shapely.ops import unary_union

    while True:
        k = int(rng.integers(2, 6))
        x0, y0 = rng.integers(0, 9, (2, k))
        w, h = rng.integers(2, 7, (2, k))
        union = unary_union([box(*c) for c in zip(x0, y0, x0 + w, y0 + h, strict=True)])
        if union.geom_type != "Polygon" or union.interiors:
            continue
        union = union.simplify(0)
        if not holes:
            return {"outer": _ring(union)}
        inner, placed = union.buffer(-0.8, join_style="mitre"), []
        for _ in range(200):
            if len(placed) == holes:
                break
            a = np.round(rng.uniform(0, 14, 2) * 2) / 2
            hole = box(*a, *(a + np.round(rng.uniform(0.5, 3.0, 2) * 2) / 2))
            if inner.contains(hole) and all(hole.distance(p) >= 1.6 for p in placed):
                placed.append(hole)
        if placed:
            return {"outer": _ring(union), "holes": [_ring(p) for p in placed]}


def shape(family: str, seed: int) -> dict:
    """The JSON domain dict of one shape: ``family`` and ``seed`` fix it."""
    if family == "star":
        return {"outer": random_polygon(seed)[0]}
    if family == "star+holes":
        outer, holes = random_polygon(seed)
        return {"outer": outer, "holes": holes}
    rng = np.random.default_rng([FAMILY_KEY[family], seed])
    if family == "plate+circle":
        w, h = rng.uniform(2, 4), rng.uniform(1, 2)
        r = rng.uniform(0.1, 0.35) * h
        c = rng.uniform(r + 0.1 * h, [w - r - 0.1 * h, h - r - 0.1 * h])
        return {"outer": [[0, 0], [w, 0], [w, h], [0, h]], "holes": [circle(c, r, ccw=False)]}
    return _rectilinear(rng, holes=0 if family == "rectilinear" else int(rng.integers(1, 3)))


def shapes(family: str, n: int) -> list[tuple[int, dict]]:
    """The first ``n`` (seed, shape) of ``family``; star+holes skips seeds without a hole."""
    seeds = count() if family == "star+holes" else range(n)
    pairs = ((seed, shape(family, seed)) for seed in seeds)
    return list(islice((p for p in pairs if family != "star+holes" or p[1]["holes"]), n))


def check_mesh(domain, result) -> None:
    """The checks of tests/test_corpus.py::test_mesh: a non-empty all-quad mesh with no
    inverted element, interior valences summing to N_R (eq. 1) and elements in every block."""
    q = result.quality
    assert result.quads.shape[1] == 4 and len(result.quads) > 0
    assert q.summary()["inverted"] == 0
    assert int((q.valence[q.interior] - 4).sum()) == domain.n_r
    assert len(np.unique(result.block_ids)) == len(result.layout.blocks)
