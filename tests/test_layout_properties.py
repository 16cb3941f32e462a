"""Property tests of the whole method over generated domains (hypothesis).

Two claims, each able to fail:

* rectilinear polygons (unions of axis-aligned rectangles, with any rectangular holes the union
  leaves) always get a valid layout and a valid mesh;
* every generated polygon with holes that is valid input (the reader accepts it) gets a valid
  mesh, by the methods' layouts or by the fallback decomposition: never an error, never
  another exception, never a mesh that breaks the invariants.
"""

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from quadblock.errors import InputError
from quadblock.pipeline import mesh
from quadblock.readers.json_format import domains_from_dict
from strategies import polygon_with_holes

SETTINGS = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


@st.composite
def rectilinear_polygon(draw):
    from shapely.geometry import box
    from shapely.ops import unary_union

    rectangles = []
    for _ in range(draw(st.integers(1, 5))):
        x0, y0 = draw(st.integers(0, 8)), draw(st.integers(0, 8))
        w, h = draw(st.integers(2, 6)), draw(st.integers(2, 6))
        rectangles.append(box(x0, y0, x0 + w, y0 + h))
    union = unary_union(rectangles)
    assume(union.geom_type == "Polygon")
    union = union.simplify(0)
    return {
        "outer": [list(c) for c in union.exterior.coords[:-1]],
        "holes": [[list(c) for c in ring.coords[:-1]] for ring in union.interiors],
    }


def assert_valid(result):
    q = result.quality
    assert q.inverted.sum() == 0
    assert int((q.valence[q.interior] - 4).sum()) == result.domain.n_r
    x, y = result.points[result.quads, 0], result.points[result.quads, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y)
    assert abs(area - result.domain.area) <= 1e-3 * result.domain.area


@SETTINGS
@given(rectilinear_polygon())
def test_rectilinear_polygons_always_mesh(data):
    (domain,) = domains_from_dict(data)
    assert_valid(mesh(domain, size=0.25))


@SETTINGS
@given(polygon_with_holes(max_holes=2), st.sampled_from(["ma", "offset"]))
def test_every_valid_polygon_with_holes_gets_a_valid_mesh(data, method):
    try:
        (domain,) = domains_from_dict(data)
    except InputError:
        assume(False)  # the generator made touching or crossing loops: not valid input
    assert_valid(mesh(domain, method=method))
