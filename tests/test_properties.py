"""Property tests over generated simple polygons with holes (hypothesis)."""

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings

from canonical import assert_same_domain
from quadblock.readers import read
from quadblock.readers.json_format import domains_from_dict
from quadblock.writers.json_format import write_json
from strategies import polygon_with_holes

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def independent_n_r(data) -> int:
    """Eq. (1) from raw vertices, with angles from the law of cosines and a turn sign.

    A corner under 45 deg counts one element (``max(1, eq. 3)``), as the domain's do.
    """
    total = 0
    loops = [data["outer"], *data["holes"]]
    for index, loop in enumerate(loops):
        pts = np.asarray(loop, dtype=float)
        x, y = pts[:, 0], pts[:, 1]
        ccw = (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) > 0
        # The region is on the left of a CCW outer loop and of a CW hole.
        region_on_left = ccw if index == 0 else not ccw
        for i in range(len(pts)):
            a, b, c = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
            u, v = a - b, c - b
            cos = np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v))
            angle = math.acos(max(-1.0, min(1.0, cos)))
            left_turn = (b - a)[0] * (c - b)[1] - (b - a)[1] * (c - b)[0] > 0
            # A left turn with the region on the left is a convex corner.
            interior = angle if left_turn == region_on_left else 2 * math.pi - angle
            assume(min(abs(interior - (2 * m + 1) * math.pi / 4) for m in range(4)) > 1e-6)
            total += 2 - max(1, round(2 * interior / math.pi))
    return total - 4 * (1 - len(data["holes"]))


@SETTINGS
@given(polygon_with_holes())
def test_n_r_of_eq1_matches_an_independent_count(data):
    (domain,) = domains_from_dict(data)
    assert domain.n_r == independent_n_r(data)
    assert domain.chi == 1 - len(data["holes"])


@SETTINGS
@given(polygon_with_holes())
def test_orientation_is_normalised(data):
    (domain,) = domains_from_dict(data)
    assert domain.outer.signed_area > 0
    assert all(h.signed_area < 0 for h in domain.holes)
    assert all(0 < c.angle < 2 * math.pi for c in domain.corners)


@SETTINGS
@given(data=polygon_with_holes())
def test_json_written_reads_back_the_same(data, tmp_path_factory):
    (domain,) = domains_from_dict(data)
    path = tmp_path_factory.mktemp("roundtrip") / "domain.json"
    write_json(path, domain)
    (again,) = read(path)
    assert_same_domain(domain, again)
    for a, b in zip(domain.loops, again.loops, strict=True):
        assert [c.kind for c in a.curves] == [c.kind for c in b.curves]
        for ca, cb in zip(a.curves, b.curves, strict=True):
            np.testing.assert_allclose(ca.point([0, 0.5, 1]), cb.point([0, 0.5, 1]), atol=1e-12)
