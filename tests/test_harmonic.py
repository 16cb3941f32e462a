"""The smooth cross field the partition lines follow (quadblock.partition.harmonic).

Its three promises: it is aligned with the boundary, it has the prescribed singularities with
their indices (a valence-5 node turns the cross by -1/4 of a turn round it), and it has no
other singularity anywhere.
"""

import math

import numpy as np
import pytest
import shapely

from canonical import ANNULUS, CANONICAL, DISC, PLATE_WITH_HOLE, SQUARE
from quadblock.errors import AttemptError
from quadblock.partition.crossfield import BoundaryIndex
from quadblock.partition.harmonic import HarmonicCrossField
from quadblock.pipeline import resolve_size
from quadblock.singularities import Singularity, locate_singularities

QUARTER = math.pi / 2


def field_of(shape, method="ma"):
    domain = shape.domain()
    size = resolve_size(domain, None)
    found = locate_singularities(domain, method=method, size=size).singularities
    return domain, found, HarmonicCrossField.of(domain, found, size)


def winding(field, centre, radius, samples=720) -> float:
    """Turns the cross makes along a circle, counter-clockwise (a multiple of 1/4)."""
    a = np.linspace(0, 2 * math.pi, samples + 1)
    ring = np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)])
    phi = field.cross_angle(ring)
    steps = np.mod(np.diff(phi) + QUARTER / 2, QUARTER) - QUARTER / 2
    return float(steps.sum() / (2 * math.pi))


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_the_field_is_aligned_with_the_boundary(shape):
    domain, _, field = field_of(shape)
    boundary = BoundaryIndex.of(domain)
    a, b = boundary.segments[:, 0], boundary.segments[:, 1]
    tangent = b - a
    # Just inside the boundary: the field at the curve itself is the data.
    inward = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    inward /= np.linalg.norm(inward, axis=1, keepdims=True)
    probe = 0.5 * (a + b) + 1e-3 * domain.tolerance.diagonal * inward
    off = field.theta(probe) - np.arctan2(tangent[:, 1], tangent[:, 0])
    error = np.degrees(np.abs(np.mod(off + QUARTER / 2, QUARTER) - QUARTER / 2))
    assert np.median(error) < 1.0
    # Corners whose angle is not a multiple of 90 deg turn the cross next to them.
    assert np.percentile(error, 90) < 6.0


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_each_singularity_turns_the_cross_by_minus_its_index_over_four(shape):
    domain, found, field = field_of(shape)
    boundary = BoundaryIndex.of(domain)
    points = [s.point for s in found]
    for s in found:
        gap = min(
            [float(boundary.distance([s.point])[0])]
            + [math.dist(s.point, p) for p in points if p != s.point]
        )
        assert winding(field, s.point, 0.3 * gap) == pytest.approx(-s.index / 4, abs=1e-6)


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_the_field_has_no_other_singularity(shape):
    domain, found, field = field_of(shape)
    polygon = domain.polygon()
    rng = np.random.default_rng(7)
    x0, y0, x1, y1 = domain.bounds
    radius = 0.04 * domain.tolerance.diagonal
    checked = 0
    for centre in rng.uniform((x0, y0), (x1, y1), size=(400, 2)):
        disc = shapely.Point(centre).buffer(radius)
        if not polygon.contains(disc):
            continue
        if any(math.dist(centre, s.point) < 1.5 * radius for s in found):
            continue
        assert winding(field, centre, radius) == pytest.approx(0.0, abs=1e-6), centre
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("shape", [PLATE_WITH_HOLE, ANNULUS, DISC], ids=lambda s: s.name)
def test_separatrices_leave_along_the_field(shape):
    domain, found, field = field_of(shape)
    step = 1e-3 * domain.tolerance.diagonal
    for k, s in enumerate(found):
        arms = field.separatrices(k)
        assert len(arms) == 4 + s.index
        gaps = np.diff(sorted(math.atan2(v[1], v[0]) for v in arms))
        assert gaps == pytest.approx([2 * math.pi / len(arms)] * (len(arms) - 1))
        for v in arms:
            probe = np.asarray(s.point) + step * v
            phi = float(field.cross_angle(probe[None, :])[0])
            off = math.atan2(v[1], v[0]) - phi
            assert abs((off + QUARTER / 2) % QUARTER - QUARTER / 2) < math.radians(2)


def test_indices_that_do_not_add_up_to_n_r_are_refused():
    domain = SQUARE.domain()
    lone = Singularity((0.5, 0.5), 1, "given", 0, ())
    with pytest.raises(AttemptError, match="do not close the field along the outer loop"):
        HarmonicCrossField.of(domain, [lone], 0.1)


def test_a_hole_is_wound_by_its_own_quarter_turns():
    # A circle hole turns the cross once round (+4 quarter-turns), with no singularity.
    domain, found, field = field_of(ANNULUS)
    assert not found
    hole = domain.holes[0].sample(domain.tolerance.sample)
    centre = hole.mean(axis=0)
    outer = domain.outer.sample(domain.tolerance.sample)
    middle = 0.5 * (
        np.linalg.norm(hole - centre, axis=1).mean() + np.linalg.norm(outer - centre, axis=1).mean()
    )
    assert winding(field, centre, middle) == pytest.approx(1.0, abs=1e-6)
