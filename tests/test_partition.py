"""Partition lines and block layouts from given singularities (paper §5.2, Fig. 11, 12).

These tests give the singularities by hand (where eq. 1 and the paper put them), so that the
partition stage is checked on its own; tests/test_blocks.py runs the whole method.
"""

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from canonical import ANNULUS, DISC, L_SHAPE, PENTAGON, SQUARE, TRIANGLE
from generated import shape as generated_shape
from quadblock.errors import AttemptError
from quadblock.layout import LayoutAttempt, block_layout, layout_attempt
from quadblock.layout.io import layout_to_dict
from quadblock.layout.validate import validate_layout
from quadblock.meshing.intervals import assign_intervals
from quadblock.partition.crossfield import BoundaryIndex, fitted_cross_angle
from quadblock.partition.trace import singularity_arms
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularities import locate_singularities


@dataclass(frozen=True)
class Given:
    point: tuple
    index: int
    radii: tuple


def with_radii(domain, point, index):
    """A singularity at ``point`` whose radii run to its nearest boundary points."""
    boundary = BoundaryIndex.of(domain)
    p = np.asarray(point, float)
    a, b = boundary.segments[:, 0], boundary.segments[:, 1]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(1) / (ab * ab).sum(1), 0, 1)
    feet = a + t[:, None] * ab
    dist = np.linalg.norm(feet - p, axis=1)
    radii = []
    for foot in feet[dist <= dist.min() * 1.0005]:
        v = (foot - p) / np.linalg.norm(foot - p)
        if all(np.dot(v, r) < 0.999 for r in radii):
            radii.append(v)
    return Given(tuple(point), index, tuple(map(tuple, radii)))


def o_grid(domain, radius):
    return [
        with_radii(domain, (radius * math.cos(a), radius * math.sin(a)), -1)
        for a in np.radians([45, 135, 225, 315])
    ]


CASES = {
    "square": (SQUARE, lambda d: [], 1),
    "l_shape": (L_SHAPE, lambda d: [], 3),
    "triangle": (TRIANGLE, lambda d: [with_radii(d, (0, 0), -1)], 3),
    "pentagon": (PENTAGON, lambda d: [with_radii(d, (0, 0), 1)], 5),
    "disc": (DISC, lambda d: o_grid(d, 0.4), 5),
    "annulus": (ANNULUS, lambda d: [], 4),
}


@pytest.mark.parametrize("case", CASES)
def test_valid_layout_from_given_singularities(case):
    shape, make, blocks = CASES[case]
    domain = shape.domain()
    singularities = make(domain)
    layout = block_layout(
        domain, singularities, size=domain.tolerance.diagonal / 20, assign=assign_intervals
    )
    assert len(layout.blocks) == blocks
    validate_layout(layout, singularities)
    data = layout_to_dict(layout)
    assert data["n_blocks"] == blocks
    assert all(len(b["sides"]) == 4 for b in data["blocks"])


@pytest.mark.parametrize("case", ["l_shape", "triangle", "pentagon", "disc"])
def test_block_count_does_not_grow_with_a_finer_size(case):
    shape, make, blocks = CASES[case]
    domain = shape.domain()
    for divisor in (10, 40, 120):
        layout = block_layout(
            domain,
            make(domain),
            size=domain.tolerance.diagonal / divisor,
            assign=assign_intervals,
        )
        assert len(layout.blocks) == blocks


def test_ideal_star_fits_the_medial_radii():
    (domain,) = [TRIANGLE.domain()]
    boundary = BoundaryIndex.of(domain)
    s = with_radii(domain, (0, 0), -1)
    arms = singularity_arms(s.point, -1, s.radii, boundary)
    assert len(arms) == 3
    # The three arms of the triangle's centre run along its three medial radii.
    for arm in arms:
        assert max(float(np.dot(arm, r)) for r in s.radii) == pytest.approx(1.0, abs=1e-9)


def test_concave_corner_cross_fits_its_edges():
    domain = L_SHAPE.domain()
    corner = next(c for c in domain.corners if c.is_concave)
    # The L's edges are perpendicular: the cross is aligned with them (0 mod 90 degrees).
    phi = math.degrees(fitted_cross_angle(domain, corner))
    assert min(phi % 90, 90 - phi % 90) == pytest.approx(0, abs=1e-9)


def test_validation_rejects_a_missing_singularity():
    domain = TRIANGLE.domain()
    singularities = [with_radii(domain, (0, 0), -1)]
    layout = block_layout(domain, singularities, size=0.1, assign=assign_intervals)
    stray = Given((0.3, -0.2), 1, ())
    with pytest.raises(AttemptError, match=r"singularity at \(0.3, -0.2\) is not a block corner"):
        validate_layout(layout, [*singularities, stray])


def test_validation_rejects_a_wrong_singularity_valence():
    domain = TRIANGLE.domain()
    layout = block_layout(
        domain, [with_radii(domain, (0, 0), -1)], size=0.1, assign=assign_intervals
    )
    vertices = list(layout.vertices)
    k = next(i for i, v in enumerate(vertices) if v.kind == "singularity")
    vertices[k] = replace(vertices[k], index=1)
    with pytest.raises(AttemptError, match="has 3 blocks around it"):
        validate_layout(replace(layout, vertices=tuple(vertices)))


def test_validation_rejects_missing_blocks():
    domain = L_SHAPE.domain()
    layout = block_layout(domain, [], size=0.1, assign=assign_intervals)
    with pytest.raises(AttemptError, match="the blocks cover"):
        validate_layout(replace(layout, blocks=layout.blocks[:-1]))


@pytest.mark.parametrize(("seed", "corner"), [(0, 25), (12, 15)])
def test_a_concave_corner_under_225_deg_between_arcs_is_no_reflex_block_corner(seed, corner):
    # arc-star+holes 0: a 224.9 deg corner (n = 2: the middle of a block side) measured
    # 228 deg on the face's chords a little way along its curved sides, past the 225 deg
    # reflex limit: every layout attempt failed and the region went to the fallback.
    (domain,) = domains_from_dict(generated_shape("arc-star+holes", seed))
    assert 220 < domain.corners[corner].angle_deg < 225 and domain.corners[corner].n == 2
    h = domain.tolerance.diagonal / 30
    found = locate_singularities(domain, "ma", h)
    layout, _ = layout_attempt(
        domain, found.singularities, h, "ma", LayoutAttempt(), assign=assign_intervals
    )
    point = np.asarray(domain.corners[corner].point)
    for b in range(len(layout.blocks)):
        corners = np.array([layout.side_points(b, k)[0] for k in range(4)])
        assert np.hypot(*(corners - point).T).min() > domain.tolerance.merge
