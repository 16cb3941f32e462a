"""Min scaled Jacobian >= 0.3 unless a corner sharper than 30 deg forces less (issue 11).

Each case is a generated shape (tests/generated.py seeds) whose mesh was under 0.3 with no
corner under 30 deg in a robustness run (docs/benchmarks.md, "Robustness over generated
domains, with the fallback"): the methods' own layouts, and the fallback's thinnest ring.
"""

from __future__ import annotations

import pytest

import quadblock
from generated import check_mesh, shape
from quadblock.layout import fallback_attempt
from quadblock.meshing.intervals import assign_intervals
from quadblock.meshing.pipeline import mesh_layout
from quadblock.quality import scaled_jacobian
from quadblock.readers.json_format import domains_from_dict

#: Element size = diagonal / DIVISOR, as in the robustness benchmark.
DIVISOR = 30.0
#: The issue's floor, and the corner angle under which it may not hold.
MIN_SJ = 0.3
SHARP_DEG = 30.0


def _domain(family: str, seed: int):
    (domain,) = domains_from_dict(shape(family, seed))
    return domain


def _sharpest_deg(domain) -> float:
    return min((c.angle_deg for c in domain.corners), default=180.0)


# Each with its min SJ in the run at 8df5fb9 (the methods' own layouts, no fallback).
CASES = [
    # 0.010: the worst quad a quarter of h from its 217 deg concave corner (sharpest 33.2 deg).
    pytest.param("star", 197, "ma", id="star-197-ma"),
    pytest.param("star+holes", 115, "ma", id="star+holes-115-ma"),  # 0.137
    pytest.param("star+holes", 165, "ma", id="star+holes-165-ma"),  # 0.041
    pytest.param("star+holes", 170, "ma", id="star+holes-170-ma"),  # 0.025
    pytest.param("star+holes", 92, "offset", id="star+holes-92-offset"),  # 0.150
    pytest.param("star+holes", 209, "offset", id="star+holes-209-offset"),  # 0.027
]


@pytest.mark.parametrize(("family", "seed", "method"), CASES)
def test_own_layout_meshes_at_least_0_3(family, seed, method):
    domain = _domain(family, seed)
    assert _sharpest_deg(domain) >= SHARP_DEG
    result = quadblock.mesh(domain, size=domain.tolerance.diagonal / DIVISOR, method=method)
    check_mesh(domain, result)
    assert result.report()["fallback"] is False
    assert result.quality.summary()["scaled_jacobian_min"] >= MIN_SJ


def test_the_fallback_on_the_thinnest_ring_meshes_at_least_0_3():
    # star+holes 39: two holes 6.6e-05 apart, the one seed that needs the fallback by both
    # methods. Its ring was halved down to 0.000189 thick and 449 of its 1,146 quads were
    # under 0.3 (min 1.7e-05) before the ring's local thickness.
    domain = _domain("star+holes", 39)
    assert _sharpest_deg(domain) >= SHARP_DEG
    size = domain.tolerance.diagonal / DIVISOR
    layout, intervals = fallback_attempt(
        domain, size, method="ma", reason="test", assign=assign_intervals
    )
    mesh = mesh_layout(layout, size, intervals=intervals).mesh
    assert float(scaled_jacobian(mesh.points, mesh.quads).min()) >= MIN_SJ
