"""Corners at the critical angles of eq. (3) get one n, whatever float noise they carry (11.4).

Eq. (3) is undefined at (2M + 1) 45°; quadblock rounds those up, and every angle within
:data:`~quadblock.tolerance.CRITICAL_ANGLE` of one is that critical angle. Symmetric copies of
a corner (a regular octagon's eight 135° corners, a rotated or mirrored part) must all get the
same n, although their computed angles differ in the last bits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import quadblock
from quadblock.geometry.domain import elements_at_angle
from quadblock.readers.json_format import domains_from_dict
from quadblock.tolerance import CRITICAL_ANGLE

#: (critical angle in degrees, the n it rounds up to)
CRITICAL = ((45.0, 1), (135.0, 2), (225.0, 3), (315.0, 4))
ROTATIONS = (0.0, 0.3, 1.0, 2.5, math.pi / 3, 4.0)


def _corner_polygon(theta: float) -> np.ndarray:
    """A polygon whose corner at the origin has the interior angle ``theta`` (radians), its
    first arm along +x, and no other corner near a critical angle."""
    b = 1.3 * np.array([math.cos(theta), math.sin(theta)])
    if theta < math.pi:
        return np.array([[0.0, 0.0], [2.0, 0.0], b])
    box = [[2.0, 0.0], [2.0, 2.0], [-2.3, 2.0], [-2.3, -2.1]]
    if theta > 1.5 * math.pi:
        box.append([1.7, -2.1])
    return np.array([[0.0, 0.0], *box, b])


def _moved(points: np.ndarray, angle: float, mirror: bool) -> list:
    c, s = math.cos(angle), math.sin(angle)
    p = points * [-1.0, 1.0] if mirror else points
    return (p @ np.array([[c, s], [-s, c]]) + [3.7, -1.9]).tolist()


def _origin_corner(outer: list):
    (domain,) = domains_from_dict({"outer": outer})
    first = np.asarray(outer[0])
    return min(domain.corners, key=lambda c: float(np.hypot(*(np.asarray(c.point) - first))))


@pytest.mark.parametrize(("degrees", "n"), CRITICAL)
@pytest.mark.parametrize("offset", [-1e-12, 0.0, 1e-12, -0.5 * CRITICAL_ANGLE])
def test_critical_corner_rounds_up_in_every_copy(degrees, n, offset):
    base = _corner_polygon(math.radians(degrees) + offset)
    counts = {
        _origin_corner(_moved(base, angle, mirror)).n
        for angle in ROTATIONS
        for mirror in (False, True)
    }
    assert counts == {n}


@pytest.mark.parametrize(("degrees", "n"), CRITICAL)
def test_corner_clearly_below_a_critical_angle_rounds_down(degrees, n):
    corner = _origin_corner(_moved(_corner_polygon(math.radians(degrees) - 1e-4), 0.7, False))
    assert corner.n == max(1, n - 1)


def test_raw_eq3_snaps_only_within_the_critical_angle():
    critical = math.radians(135.0)
    assert elements_at_angle(critical - 0.5 * CRITICAL_ANGLE) == 2
    assert elements_at_angle(critical - 2.0 * CRITICAL_ANGLE) == 1
    assert elements_at_angle(critical - 1e-12, snap=0.0) == 1


def _octagon(rotation: float, center=(500.0, 77.0), radius=1e3) -> list:
    a = rotation + 2 * math.pi * np.arange(8) / 8
    return np.stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)], 1).tolist()


def test_rotated_octagons_have_eight_equal_corners():
    """Of 200 rotated regular octagons, 125 had one corner at 134.99999999999997° with n = 1."""
    for k in range(200):
        (domain,) = domains_from_dict({"outer": _octagon(0.0137 * k)})
        assert [c.n for c in domain.corners] == [2] * 8, k
        assert domain.n_r == -4


@pytest.mark.parametrize("method", ["ma", "offset"])
def test_octagon_with_a_noisy_corner_meshes(method):
    """Rotation 198 * 0.0137: the MA method put a singularity outside the domain."""
    (domain,) = domains_from_dict({"outer": _octagon(198 * 0.0137)})
    result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 20)
    assert int((result.quality.valence[result.quality.interior] - 4).sum()) == -4
