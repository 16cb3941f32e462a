"""A band of boundary layers thinned where its wall comes close to another (issue 14).

A circular hole of radius 0.5 in a square of half-width 0.56: the clearance is 0.06 at the
middle of each side, half of it 0.03, less than the band's 0.033. The band keeps its 8 layers
and its first cell everywhere and is thinner there only (its ratio smaller), with one warning
saying where and how much.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

from quadblock.errors import QuadblockWarning
from quadblock.layers import LayerSpec, layer_measures
from quadblock.meshing.pipeline import layout_singularities
from quadblock.meshing.validate import validate_mesh
from quadblock.pipeline import mesh
from quadblock.readers.json_format import domains_from_dict

SPEC = {"first": 0.002, "ratio": 1.2, "count": 8}
HALF_WIDTH, RADIUS, SIZE = 0.56, 0.5, 0.05


def _tight_hole():
    outer = [[-HALF_WIDTH, -HALF_WIDTH], [HALF_WIDTH, -HALF_WIDTH], [HALF_WIDTH, HALF_WIDTH]]
    outer.append([-HALF_WIDTH, HALF_WIDTH])
    circle = {"type": "circle", "center": [0, 0], "radius": RADIUS}
    (domain,) = domains_from_dict({"outer": outer, "holes": [{"curves": [circle]}]})
    return domain


@pytest.fixture(scope="module")
def thinned():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", QuadblockWarning)
        result = mesh(_tight_hole(), method="ma", size=SIZE, layers={"hole1": SPEC})
    return result, [str(w.message) for w in caught if issubclass(w.category, QuadblockWarning)]


def test_a_thinned_band_keeps_its_count_and_first_cell(thinned):
    result, _ = thinned
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.count == SPEC["count"]
    assert measure.first_deviation < 0.05, measure.summary()


def test_it_is_thinner_where_the_walls_are_close_and_as_asked_elsewhere(thinned):
    result, _ = thinned
    (band,) = result.layout.layers
    thickness = LayerSpec.of("hole1", **SPEC).thickness
    rays = [result.layout.edges[e] for e in band.normal_edges]
    angle = {e: math.atan2(*e.points[0][::-1]) for e in rays}
    # The rays at the middle of a side (angle 0, 90°, ...) and between (45°, ...).
    on_sides = [e.length for e in rays if abs(math.sin(2 * angle[e])) < 0.05]
    between = [e.length for e in rays if abs(math.sin(2 * angle[e])) > 0.95]
    assert on_sides and between
    half_clearance = 0.5 * (HALF_WIDTH - RADIUS)
    assert max(on_sides) < 1.01 * half_clearance
    assert np.allclose(between, thickness, rtol=1e-6)


def test_its_ratio_is_smaller_where_it_is_thinner_and_as_asked_elsewhere(thinned):
    result, _ = thinned
    (measure,) = layer_measures(result.mesh, result.layout)
    assert measure.ratio_max == pytest.approx(SPEC["ratio"], rel=1e-4)
    assert 1.0 < measure.ratio_min < SPEC["ratio"]


def test_one_warning_says_where_and_how_much(thinned):
    _, messages = thinned
    (message,) = set(messages)
    assert re.fullmatch(
        r"layers on hole1: the clearance 0\.06 to the nearest other wall near \([^)]+\) leaves "
        r"room for a band 0\.03 thick there, not 0\.033: its 8 layers grow by 1\.17\d there, "
        r"not 1\.2 \(the first cell kept\)",
        message,
    ), message


def test_no_inverted_element_and_the_mesh_check_passes(thinned):
    result, _ = thinned
    assert result.quality.summary()["inverted"] == 0
    validate_mesh(
        result.mesh, result.domain, layout_singularities(result.layout, result.mesh), size=SIZE
    )
