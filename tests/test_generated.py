"""Generated domains (tests/generated.py, the families of bench/bench_robustness.py), end to end.

The first :data:`N` shapes of every family, each meshed by both methods at h = diagonal /
:data:`DIVISOR`: :func:`quadblock.mesh` must return (it validates the mesh itself: all-quad,
conforming, counter-clockwise, the corners' element counts, eq. 1) and the mesh must pass
:func:`generated.check_mesh`, the checks of tests/test_corpus.py::test_mesh.

Every case must mesh. The cases whose method's own layouts all fail, so that the fallback
decomposition meshes them, are in :data:`NEEDS_FALLBACK`, edited by hand with the reason: a
case that needs the fallback and is not listed fails, and so does a listed case that no
longer needs it (take it out of the dict then). Never regenerate the dict from a run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import quadblock
from generated import FAMILIES, check_mesh, shapes
from quadblock.readers.json_format import domains_from_dict

#: Shapes per family: the whole file runs in about a minute on a 2-core machine (120 meshes).
N = 12
#: Element size = diagonal / DIVISOR.
DIVISOR = 30.0
METHODS = ("ma", "offset")

#: Cases (``family-seed-method``) that only the fallback decomposition meshes today, with why
#: the method's own layouts fail. Edited by hand.
NEEDS_FALLBACK: dict[str, str] = {
    # plate+circle-01-offset meshes by its own layout since near-miss separatrices are joined
    # (tests/test_layout_repair.py): it was "interval assignment is infeasible".
}

SHAPES = [(f"{family}-{seed:02d}", data) for family in FAMILIES for seed, data in shapes(family, N)]


def _mesh_params() -> list:
    params = []
    for name, data in SHAPES:
        for method in METHODS:
            case = f"{name}-{method}"
            params.append(pytest.param(data, method, case, id=case))
    return params


def _domain(data: dict):
    (domain,) = domains_from_dict(data)
    return domain


def _corner_elements(ring: list, hole: bool) -> list[int]:
    """max(1, round(2 theta / pi)) at every vertex of a polygonal ring, theta the interior
    angle of the domain there (a hole's vertex: 2 pi minus the hole's own angle)."""
    p = np.asarray(ring, dtype=float)
    x, y = p[:, 0], p[:, 1]
    ccw = np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0
    if ccw == hole:  # the domain on the left: outer loop CCW, holes CW
        p = p[::-1]
    incoming, outgoing = p - np.roll(p, 1, axis=0), np.roll(p, -1, axis=0) - p
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    theta = math.pi - np.arctan2(cross, np.einsum("ij,ij->i", incoming, outgoing))
    return [max(1, round(2 * t / math.pi)) for t in theta]


def _independent_n_r(data: dict) -> int:
    """Eq. (1) from the JSON dict alone: sum(2 - n) over the corners - 4 chi. A loop given as
    curves is a circle here, with no corner."""
    holes = data.get("holes", [])
    n = []
    for ring, hole in [(data["outer"], False)] + [(h, True) for h in holes]:
        if isinstance(ring, dict):
            assert [c["type"] for c in ring["curves"]] == ["circle"]
            continue
        n += _corner_elements(ring, hole)
    return sum(2 - k for k in n) - 4 * (1 - len(holes))


def test_known_failures_name_real_cases():
    cases = {f"{name}-{method}" for name, _ in SHAPES for method in METHODS}
    assert set(NEEDS_FALLBACK) <= cases


def test_families_have_n_shapes():
    assert [name.rsplit("-", 1)[0] for name, _ in SHAPES] == [f for f in FAMILIES for _ in range(N)]
    assert all(data.get("holes") for name, data in SHAPES if "holes" in name)


@pytest.mark.parametrize("data", [pytest.param(d, id=name) for name, d in SHAPES])
def test_valid_input(data):
    """Each generated dict is a valid domain with the N_R that its corners give."""
    domain = _domain(data)
    assert domain.chi == 1 - len(data.get("holes", []))
    assert domain.n_r == _independent_n_r(data)
    assert domain.outer.signed_area > 0
    assert all(h.signed_area < 0 for h in domain.holes)
    assert domain.polygon().is_valid


@pytest.mark.parametrize(("data", "method", "case"), _mesh_params())
def test_mesh(data, method, case):
    domain = _domain(data)
    result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / DIVISOR)
    check_mesh(domain, result)
    notes = " | ".join(result.layout.notes)
    assert result.report()["fallback"] == (case in NEEDS_FALLBACK), notes
