"""The compiled loops of quadblock.kernels compute what the numpy forms they replace compute.

Large meshes (from quality.COMPILED_FROM quads) take the kernels, small ones numpy; both must
agree, to round-off, on the same quads, including inverted, flat and degenerate ones.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadblock.kernels import (
    as_mesh_arrays,
    boundary_nodes_kernel,
    grown_region_kernel,
    quad_measures_kernel,
    scaled_jacobian_kernel,
    signed_area_kernel,
    winslow_kernel,
)
from quadblock.meshing.smooth import _grown_region
from quadblock.meshing.untangle import _winslow_numpy, grid_quads
from quadblock.quality import (
    COMPILED_FROM,
    aspect_ratio,
    min_angle,
    node_valence,
    quad_quality,
    scaled_jacobian,
    signed_area,
)


def _jittered_grid(rows: int, cols: int, amount: float, seed: int = 0):
    """A structured grid with its nodes moved at random: some quads fold at ``amount`` ~ 0.6."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0 : rows + 1, 0 : cols + 1].astype(float)
    points = np.c_[x.ravel(), y.ravel()] + amount * rng.uniform(-1, 1, ((rows + 1) * (cols + 1), 2))
    return points, grid_quads((rows + 1, cols + 1))


def _odd_quads(points: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """``quads`` with a clockwise quad, one with a repeated node and one with a flat corner."""
    points[quads[2, 1]] = points[quads[2, 0]] + [1.0, 0.0]
    points[quads[2, 2]] = points[quads[2, 0]] + [2.0, 0.0]  # corner 1 flat, corner 2 reflex
    odd = quads.copy()
    odd[0] = odd[0, ::-1]
    odd[1, 1] = odd[1, 0]
    return odd


@pytest.fixture(scope="module")
def tangled():
    points, quads = _jittered_grid(12, 15, 0.6)
    return points, _odd_quads(points, quads)


def test_scaled_jacobian_kernel_matches_numpy(tangled):
    points, quads = tangled
    assert len(quads) < COMPILED_FROM  # scaled_jacobian is the numpy form here
    got = scaled_jacobian_kernel(*as_mesh_arrays(points, quads))
    np.testing.assert_allclose(got, scaled_jacobian(points, quads), rtol=0, atol=1e-14)
    assert got[1] == 0.0 and got[0] < 0.0


def test_quad_measures_kernel_matches_each_measure(tangled):
    points, quads = tangled
    sj, angle, aspect, area = quad_measures_kernel(*as_mesh_arrays(points, quads))
    np.testing.assert_allclose(sj, scaled_jacobian(points, quads), rtol=0, atol=1e-14)
    np.testing.assert_allclose(angle, min_angle(points, quads), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(aspect, aspect_ratio(points, quads), rtol=1e-12)
    np.testing.assert_allclose(area, signed_area(points, quads), rtol=1e-12, atol=1e-12)


def test_quality_report_of_a_large_mesh_is_the_kernels():
    points, quads = _jittered_grid(80, 80, 0.3, seed=2)
    assert len(quads) >= COMPILED_FROM
    report = quad_quality(points, quads)
    small = [quad_quality(points, quads[k : k + 1000]) for k in range(0, len(quads), 1000)]
    for name in ("scaled_jacobian", "min_angle", "aspect_ratio", "signed_area"):
        whole = np.concatenate([getattr(r, name) for r in small])
        np.testing.assert_allclose(getattr(report, name), whole, rtol=1e-12, atol=1e-12)


def test_signed_area_kernel_is_the_shoelace_sum(tangled):
    points, quads = tangled
    got = signed_area_kernel(*as_mesh_arrays(points, quads))
    np.testing.assert_array_equal(got, signed_area(points, quads))


@pytest.mark.parametrize("delta, orthogonality", [(1e-8, 64.0), (0.3, 0.0), (0.05, 64.0)])
def test_winslow_kernel_matches_numpy(tangled, delta, orthogonality):
    points, quads = tangled
    value, gradient, worst = winslow_kernel(*as_mesh_arrays(points, quads), delta, orthogonality)
    want_value, want_gradient, jac = _winslow_numpy(points, quads, delta, orthogonality)
    assert value == pytest.approx(want_value, rel=1e-12)
    scale = np.abs(want_gradient).max()
    np.testing.assert_allclose(gradient, want_gradient, rtol=0, atol=1e-12 * scale)
    assert worst == jac.min()


def test_boundary_nodes_kernel_matches_the_edge_count(tangled):
    _, quads = tangled
    quads = np.vstack([quads, [[7, 8, 7, 8]], quads[5:6]])  # a side thrice, a quad twice
    n = int(quads.max()) + 3  # and nodes no quad has
    valence, interior = node_valence(quads, n)
    assert len(quads) < COMPILED_FROM  # node_valence counts edge keys by numpy here
    got = boundary_nodes_kernel(quads, n)
    np.testing.assert_array_equal((valence > 0) & ~got, interior)
    assert got.any() and not got.all()


@pytest.mark.parametrize("limit", [1, 30, 400, 10_000])
def test_grown_region_kernel_matches_the_ring_loop(limit):
    points, quads = _jittered_grid(30, 40, 0.0)
    assert len(quads) < COMPILED_FROM  # _grown_region is the numpy loop here
    near = np.zeros(len(points), dtype=bool)
    near[quads[[5, 700]]] = True
    got = near.copy()
    grown_region_kernel(quads, got, limit)
    np.testing.assert_array_equal(got, _grown_region(quads, near, limit))
    assert (got.sum() > near.sum()) == (limit > 1)  # limit 1: the first ring is enough


def test_a_small_mesh_does_not_load_numba():
    """numba's start costs more than a small mesh: below COMPILED_FROM quads it stays unloaded
    (a fresh process: the suite's own has loaded it)."""
    code = (
        "import sys\n"
        "from quadblock.geometry.build import build_domain, polygon_loop\n"
        "from quadblock.pipeline import mesh\n"
        "square = build_domain(polygon_loop([[0, 0], [1, 0], [1, 1], [0, 1]]))\n"
        "assert mesh(square, method='ma', size=0.1).mesh.n_quads < 1000\n"
        "print('numba' in sys.modules)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    assert done.stdout.strip() == "False"
