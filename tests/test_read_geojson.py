"""GeoJSON and WKT readers: canonical shapes, names, labels and every error path."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from canonical import CANONICAL, DISC, L_SHAPE, SQUARE, assert_same_domain
from quadblock.errors import (
    InvalidGeometryError,
    QuadblockWarning,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.geometry.curves import LineSegment
from quadblock.geometry.domain import Domain, signed_area
from quadblock.readers import read
from quadblock.readers.geojson import read_geojson, read_wkt
from quadblock.readers.json_format import domains_from_dict
from quadblock.tolerance import SMOOTH_ANGLE

SQUARE_RING = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]

# -- helpers ----------------------------------------------------------------------------------


def _ring_points(loop, steps_per_turn: int = 720) -> np.ndarray:
    """A loop as polygon vertices: lines by their ends, curves finely (720 steps a turn)."""
    pieces = []
    for curve in loop.curves:
        if isinstance(curve, LineSegment):
            pieces.append(curve.point(np.array([0.0])))
            continue
        sweep = abs(getattr(curve, "sweep", math.pi))
        count = max(8, math.ceil(steps_per_turn * sweep / (2 * math.pi)))
        pieces.append(curve.point(np.linspace(0.0, 1.0, count + 1)[:-1]))
    return np.concatenate(pieces)


def _closed(points) -> list[list[float]]:
    pts = [list(map(float, p)) for p in points]
    return [*pts, pts[0]]


def _geojson_polygon(domain: Domain) -> dict:
    rings = [_ring_points(domain.outer)] + [_ring_points(h) for h in domain.holes]
    return {"type": "Polygon", "coordinates": [_closed(r) for r in rings]}


def _wkt_polygon(domain: Domain) -> str:
    rings = [_ring_points(domain.outer)] + [_ring_points(h) for h in domain.holes]
    body = ", ".join("(" + ", ".join(f"{x!r} {y!r}" for x, y in _closed(r)) + ")" for r in rings)
    return f"POLYGON ({body})"


def _max_turn(points) -> float:
    """Largest turning angle (radians) at a vertex of a closed polygon."""
    p = np.asarray(points, dtype=float)
    a = np.roll(p, -1, axis=0) - p
    b = np.roll(a, -1, axis=0)
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return float(np.abs(np.arctan2(cross, (a * b).sum(axis=1))).max())


def _write(tmp_path, name: str, data) -> str:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def _feature(geometry, **properties) -> dict:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def _collection(*features) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}


def _polygon(*rings) -> dict:
    return {"type": "Polygon", "coordinates": [list(r) for r in rings]}


def _one_line(exc_info) -> str:
    message = str(exc_info.value)
    assert "\n" not in message
    return message


# -- canonical shapes -------------------------------------------------------------------------


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_canonical_geojson(tmp_path, shape):
    expected = shape.domain()
    path = _write(tmp_path, "shape.geojson", _collection(_feature(_geojson_polygon(expected))))
    (domain,) = read(path)
    assert (domain.chi, domain.n_r, len(domain.corners)) == (shape.chi, shape.n_r, shape.corners)
    assert_same_domain(domain, expected)


@pytest.mark.parametrize("shape", CANONICAL, ids=lambda s: s.name)
def test_canonical_wkt(tmp_path, shape):
    expected = shape.domain()
    (domain,) = read(_write(tmp_path, "shape.wkt", _wkt_polygon(expected)))
    assert (domain.chi, domain.n_r, len(domain.corners)) == (shape.chi, shape.n_r, shape.corners)
    assert_same_domain(domain, expected)


def test_fine_circle_polygon_has_no_corners(tmp_path):
    # 720 vertices turn by 0.5 degree each: under SMOOTH_ANGLE (1 degree), so no corner.
    ring = DISC.domain().outer.curves[0].point(np.linspace(0.0, 1.0, 721)[:-1])
    assert _max_turn(ring) == pytest.approx(math.radians(0.5))
    assert _max_turn(ring) < SMOOTH_ANGLE
    (domain,) = read_geojson(_write(tmp_path, "disc.geojson", _polygon(_closed(ring))))
    assert (domain.chi, domain.n_r, domain.corners) == (1, -4, ())
    assert all(isinstance(c, LineSegment) for c in domain.outer.curves)


def test_coarse_circle_polygon_has_corners(tmp_path):
    # 36 vertices turn by 10 degrees: each one is a corner (170 degrees, n = 2), which does
    # not change N_R but does change the corner count.
    ring = DISC.domain().outer.curves[0].point(np.linspace(0.0, 1.0, 37)[:-1])
    (domain,) = read_geojson(_write(tmp_path, "disc.geojson", _polygon(_closed(ring))))
    assert len(domain.corners) == 36
    assert {c.n for c in domain.corners} == {2}
    assert domain.n_r == -4


# -- structure, names, labels -----------------------------------------------------------------


def test_feature_collection_names_and_labels(tmp_path):
    hole = [[2, 2], [2, 4], [4, 4], [4, 2], [2, 2]]
    data = _collection(
        _feature(_polygon(SQUARE_RING), name="plate"),
        _feature(_polygon([[20, 0], [30, 0], [30, 10], [20, 0]], SQUARE_RING), id=7),
        {**_feature(_polygon([[40, 0], [41, 0], [41, 1], [40, 0]])), "id": "top-level"},
        _feature(_polygon([[50, 0], [51, 0], [51, 1], [50, 0]]), name=""),
        _feature(_polygon([[60, 0], [61, 0], [61, 1], [60, 0]]), id=0),
    )
    data["features"][1]["geometry"]["coordinates"][1] = [[25, 1], [28, 1], [28, 2], [25, 1]]
    data["features"][0]["geometry"]["coordinates"].append(hole)
    plate, seven, top, unnamed, zero = read(_write(tmp_path, "f.geojson", data))
    assert plate.name == "plate"
    assert set(plate.outer.names) == {"plate"} and set(plate.holes[0].names) == {"plate"}
    assert plate.outer.label == "feature 1, outer ring"
    assert plate.holes[0].label == "feature 1, hole 1"
    assert seven.name == "7" and set(seven.outer.names) == {"7"}
    assert seven.holes[0].label == "feature 2, hole 1"
    assert top.name == "top-level"
    assert unnamed.name == "" and set(unnamed.outer.names) == {None}
    assert zero.name == "0" and set(zero.outer.names) == {"0"}


def test_multipolygon_gives_one_domain_per_polygon(tmp_path):
    multi = {
        "type": "MultiPolygon",
        "coordinates": [
            [SQUARE_RING, [[2, 2], [2, 4], [4, 4], [4, 2], [2, 2]]],
            [[[20, 0], [30, 0], [30, 10], [20, 0]]],
            [[[40, 0], [41, 0], [41, 1], [40, 1], [40, 0]]],
        ],
    }
    domains = read(_write(tmp_path, "m.geojson", _feature(multi, name="parts")))
    assert [d.name for d in domains] == ["parts 1", "parts 2", "parts 3"]
    assert [d.chi for d in domains] == [0, 1, 1]
    assert domains[0].holes[0].label == "feature 1, polygon 1, hole 1"
    assert domains[1].outer.label == "feature 1, polygon 2, outer ring"
    # A bare MultiPolygon: no feature prefix, still none dropped.
    bare = read(_write(tmp_path, "b.geojson", multi))
    assert len(bare) == 3 and bare[2].outer.label == "polygon 3, outer ring"


def test_bare_geometry_and_single_feature(tmp_path):
    (bare,) = read(_write(tmp_path, "g.geojson", _polygon(L_SHAPE.data["outer"])))
    assert bare.outer.label == "outer ring" and bare.name == ""
    assert_same_domain(bare, L_SHAPE.domain())
    (one,) = read(_write(tmp_path, "f.geojson", _feature(_polygon(SQUARE_RING), name="sq")))
    assert one.name == "sq" and one.outer.label == "feature 1, outer ring"


def test_geometry_collection_of_polygons(tmp_path):
    collection = {
        "type": "GeometryCollection",
        "geometries": [
            _polygon(SQUARE_RING),
            {"type": "MultiPolygon", "coordinates": [[[[20, 0], [21, 0], [21, 1], [20, 0]]]]},
        ],
    }
    first, second = read(_write(tmp_path, "gc.geojson", collection))
    assert first.outer.label == "geometry 1, outer ring"
    assert second.outer.label == "geometry 2, outer ring"


def test_orientation_is_normalised(tmp_path):
    # A clockwise shell and a counter-clockwise hole (RFC 7946 says the opposite).
    shell = SQUARE_RING[::-1]
    hole = [[2, 2], [4, 2], [4, 4], [2, 4], [2, 2]]
    (domain,) = read(_write(tmp_path, "o.geojson", _polygon(shell, hole)))
    assert signed_area(domain.outer.sample(0.01)) > 0
    assert signed_area(domain.holes[0].sample(0.01)) < 0
    assert domain.area == pytest.approx(96.0)


def test_third_coordinate_is_ignored(tmp_path):
    ring = [[x, y, 5.0] for x, y in SQUARE_RING]
    (domain,) = read(_write(tmp_path, "z.geojson", _polygon(ring)))
    assert domain.area == pytest.approx(100.0)
    (wkt,) = read(_write(tmp_path, "z.wkt", "POLYGON Z ((0 0 1, 1 0 1, 1 1 1, 0 1 1, 0 0 1))"))
    assert_same_domain(wkt, SQUARE.domain())


def test_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.geojson"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(_polygon(SQUARE_RING)).encode())
    (domain,) = read(path)
    assert domain.area == pytest.approx(100.0)


def test_wkt_one_geometry_per_line(tmp_path):
    text = (
        "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))\n\n"
        "MULTIPOLYGON (((5 0, 6 0, 6 1, 5 0)), ((8 0, 9 0, 9 1, 8 0)))\n"
    )
    domains = read_wkt(_write(tmp_path, "lines.wkt", text))
    assert len(domains) == 3
    assert domains[0].outer.label == "line 1, outer ring"
    assert domains[2].outer.label == "line 3, polygon 2, outer ring"


def test_wkt_spread_over_lines(tmp_path):
    text = "POLYGON (\n  (0 0, 4 0, 4 4, 0 4, 0 0),\n  (1 1, 1 2, 2 2, 2 1, 1 1)\n)\n"
    (domain,) = read(_write(tmp_path, "pretty.wkt", text))
    assert domain.chi == 0 and domain.holes[0].label == "hole 1"


def test_wkt_geometry_collection(tmp_path):
    text = "GEOMETRYCOLLECTION (POLYGON ((0 0, 1 0, 1 1, 0 0)), POLYGON ((5 0, 6 0, 6 1, 5 0)))"
    assert len(read(_write(tmp_path, "gc.wkt", text))) == 2


# -- errors -----------------------------------------------------------------------------------


def test_linestring_is_unsupported(tmp_path):
    data = _collection(
        _feature(_polygon(SQUARE_RING)),
        _feature(_polygon(SQUARE_RING)),
        _feature({"type": "LineString", "coordinates": [[0, 0], [1, 1]]}),
    )
    path = _write(tmp_path, "line.geojson", data)
    with pytest.raises(UnsupportedEntityError) as info:
        read(path)
    assert _one_line(info) == (
        f"{path}: feature 3 is a LineString; only Polygon and MultiPolygon bound regions"
    )


@pytest.mark.parametrize(
    ("geometry", "kind"),
    [
        ({"type": "Point", "coordinates": [0, 0]}, "Point"),
        ({"type": "MultiPoint", "coordinates": [[0, 0], [1, 1]]}, "MultiPoint"),
        ({"type": "MultiLineString", "coordinates": [[[0, 0], [1, 1]]]}, "MultiLineString"),
    ],
)
def test_points_and_lines_are_unsupported(tmp_path, geometry, kind):
    path = _write(tmp_path, "p.geojson", geometry)
    with pytest.raises(UnsupportedEntityError) as info:
        read(path)
    assert _one_line(info) == (
        f"{path}: the geometry is a {kind}; only Polygon and MultiPolygon bound regions"
    )


def test_point_in_geometry_collection_and_wkt(tmp_path):
    collection = {
        "type": "GeometryCollection",
        "geometries": [_polygon(SQUARE_RING), {"type": "Point", "coordinates": [0, 0]}],
    }
    with pytest.raises(UnsupportedEntityError, match="geometry 2 is a Point"):
        read(_write(tmp_path, "gc.geojson", _feature(collection)))
    path = _write(tmp_path, "l.wkt", "POLYGON ((0 0, 1 0, 1 1, 0 0))\nLINESTRING (0 0, 1 1)\n")
    with pytest.raises(UnsupportedEntityError) as info:
        read(path)
    assert _one_line(info) == (
        f"{path}: line 2 is a LineString; only Polygon and MultiPolygon bound regions"
    )


def test_feature_without_geometry(tmp_path):
    path = _write(tmp_path, "n.geojson", _collection({"type": "Feature", "geometry": None}))
    with pytest.raises(UnsupportedEntityError, match="feature 1 has no geometry"):
        read(path)


def test_invalid_json(tmp_path):
    path = _write(tmp_path, "bad.geojson", '{"type": "Polygon", "coordinates": [[[0, 0]')
    with pytest.raises(ReadError) as info:
        read(path)
    assert _one_line(info).startswith(f"{path}: not valid JSON (")


def test_binary_file(tmp_path):
    path = tmp_path / "bin.geojson"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(ReadError, match="not a text file"):
        read(path)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ([1, 2, 3], "not GeoJSON (expected an object with a 'type')"),
        ({"coordinates": []}, "not GeoJSON (expected an object with a 'type')"),
        ({"type": "Polygon3"}, "not GeoJSON (unknown type 'Polygon3')"),
        ({"type": "FeatureCollection"}, "the FeatureCollection has no 'features' list"),
        (_collection({"type": "Polygon"}), "feature 1 is not a GeoJSON Feature object"),
    ],
)
def test_not_geojson(tmp_path, data, message):
    path = _write(tmp_path, "x.geojson", data)
    with pytest.raises(ReadError) as info:
        read(path)
    assert _one_line(info) == f"{path}: {message}"


@pytest.mark.parametrize(
    ("coordinates", "reason"),
    [
        ([[[0, 0], [1, 0]]], "A linearring requires at least 4 coordinates"),
        ([[[0, 0], [1]]], "expected lists of [x, y] positions"),
        ([[0, 0]], "expected lists of [x, y] positions"),
    ],
)
def test_malformed_coordinates(tmp_path, coordinates, reason):
    path = _write(tmp_path, "c.geojson", {"type": "Polygon", "coordinates": coordinates})
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    assert _one_line(info) == (f"{path}: the geometry has malformed Polygon coordinates ({reason})")


def test_missing_coordinates(tmp_path):
    path = _write(tmp_path, "c.geojson", _feature({"type": "Polygon"}))
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    assert _one_line(info) == f"{path}: feature 1 (Polygon) has no 'coordinates'"


@pytest.mark.parametrize("text", ["POLYGON ((0 0, 1 0", "garbage", "POLYGON ((0 0, 1 0, 1 1))"])
def test_invalid_wkt(tmp_path, text):
    path = _write(tmp_path, "bad.wkt", text)
    with pytest.raises(ReadError) as info:
        read(path)
    assert _one_line(info).startswith(f"{path}: not valid WKT (")


def test_invalid_wkt_names_the_line(tmp_path):
    path = _write(tmp_path, "bad.wkt", "POLYGON ((0 0, 1 0, 1 1, 0 0))\nPOLYGON ((0 0, 1\n")
    with pytest.raises(ReadError, match=r"not valid WKT at line 2 \("):
        read(path)


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("e.geojson", json.dumps(_collection())),
        ("e.geojson", json.dumps({"type": "GeometryCollection", "geometries": []})),
        ("e.geojson", json.dumps({"type": "Polygon", "coordinates": []})),
        ("e.wkt", "GEOMETRYCOLLECTION EMPTY"),
        ("e.wkt", "POLYGON EMPTY"),
    ],
)
def test_no_polygon(tmp_path, name, text):
    path = _write(tmp_path, name, text)
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    assert _one_line(info) == f"{path}: no polygon found"


def test_self_crossing_ring(tmp_path):
    bowtie = [[0, 0], [2, 2], [2, 0], [0, 2], [0, 0]]
    path = _write(tmp_path, "b.geojson", _collection(_feature(_polygon(bowtie))))
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    assert _one_line(info) == f"{path}: feature 1, outer ring crosses itself near (1, 1)"
    wkt = _write(tmp_path, "b.wkt", "POLYGON ((0 0, 2 2, 2 0, 0 2, 0 0))")
    with pytest.raises(InvalidGeometryError) as info:
        read(wkt)
    assert _one_line(info) == f"{wkt}: outer ring crosses itself near (1, 1)"


def test_hole_outside_shell(tmp_path):
    far = [[20, 20], [21, 20], [21, 21], [20, 20]]
    data = _collection(_feature(_polygon(SQUARE_RING)), _feature(_polygon(SQUARE_RING, far)))
    path = _write(tmp_path, "h.geojson", data)
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    assert _one_line(info) == (
        f"{path}: feature 2, hole 1 lies outside the outer loop near (20, 20)"
    )


def test_overlapping_holes(tmp_path):
    a = [[1, 1], [5, 1], [5, 5], [1, 5], [1, 1]]
    b = [[4, 4], [6, 4], [6, 6], [4, 6], [4, 4]]
    path = _write(tmp_path, "o.geojson", _feature(_polygon(SQUARE_RING, a, b)))
    with pytest.raises(InvalidGeometryError) as info:
        read(path)
    message = _one_line(info)
    assert message.startswith(f"{path}: feature 1, hole 1 crosses feature 1, hole 2 near (")


def test_hole_inside_hole(tmp_path):
    a = [[1, 1], [8, 1], [8, 8], [1, 8], [1, 1]]
    b = [[2, 2], [3, 2], [3, 3], [2, 3], [2, 2]]
    path = _write(tmp_path, "o.geojson", _polygon(SQUARE_RING, a, b))
    with pytest.raises(InvalidGeometryError, match="hole 1 overlaps hole 2"):
        read(path)


# -- property: GeoJSON, WKT and JSON agree ----------------------------------------------------


@st.composite
def star_polygons(draw):
    count = draw(st.integers(min_value=3, max_value=12))
    radii = draw(st.lists(st.floats(0.3, 1.0), min_size=count, max_size=count))
    phase = draw(st.floats(0.0, 2 * math.pi))
    scale = draw(st.sampled_from([1e-3, 1.0, 250.0]))
    return [
        [scale * r * math.cos(phase + 2 * math.pi * i / count),
         scale * r * math.sin(phase + 2 * math.pi * i / count)]
        for i, r in enumerate(radii)
    ]  # fmt: skip


@settings(max_examples=30, deadline=None)
@given(star_polygons())
def test_formats_agree_on_star_polygons(tmp_path_factory, points):
    tmp_path = tmp_path_factory.mktemp("star")
    (expected,) = domains_from_dict({"outer": points})
    (geo,) = read(_write(tmp_path, "s.geojson", _polygon(_closed(points))))
    (wkt,) = read(_write(tmp_path, "s.wkt", _wkt_polygon(expected)))
    assert_same_domain(geo, expected)
    assert_same_domain(wkt, expected)


# -- the files GIS tools write (issue 13.3) ------------------------------------------------------

_PARIS = [
    [2.224122, 48.815621],
    [2.469760, 48.815621],
    [2.469760, 48.902156],
    [2.224122, 48.902156],
    [2.224122, 48.815621],
]


def _feature_collection(ring, name="paris"):
    feature = {
        "type": "Feature",
        "properties": {"name": name},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }
    return {"type": "FeatureCollection", "features": [feature]}


@pytest.mark.parametrize("name", ["city.geo.json", "city.json", "city.geojson"])
def test_geo_json_and_geojson_in_json_are_read_as_geojson(tmp_path, name):
    path = tmp_path / name
    path.write_text(json.dumps(_feature_collection([[0, 0], [3, 0], [3, 2], [0, 2], [0, 0]])))
    (domain,) = read(path)
    assert domain.name == "paris" and domain.area == pytest.approx(6.0)


def test_bare_feature_is_read(tmp_path):
    feature = _feature_collection([[0, 0], [3, 0], [3, 2], [0, 0]])["features"][0]
    path = tmp_path / "one.geo.json"
    path.write_text(json.dumps(feature))
    (domain,) = read(path)
    assert domain.area == pytest.approx(3.0)


def test_longitude_latitude_coordinates_give_one_warning(tmp_path):
    path = tmp_path / "paris.geo.json"
    path.write_text(json.dumps(_feature_collection(_PARIS)))
    with pytest.warns(QuadblockWarning, match="look like longitude and latitude") as caught:
        (domain,) = read(path)
    assert len(caught) == 1
    assert domain.area == pytest.approx(shapely.Polygon(_PARIS).area)


def test_projected_coordinates_give_no_warning(tmp_path, recwarn):
    ring = [
        [652_000.5, 6_862_000.25],
        [653_000, 6_862_000],
        [653_000, 6_863_000],
        [652_000.5, 6_862_000.25],
    ]
    path = tmp_path / "lambert.geojson"
    path.write_text(json.dumps(_feature_collection(ring)))
    read(path)
    assert not [w for w in recwarn if issubclass(w.category, QuadblockWarning)]


def test_drawn_shapes_with_whole_coordinates_give_no_warning(tmp_path, recwarn):
    path = tmp_path / "plate.geojson"
    path.write_text(json.dumps(_feature_collection([[0, 0], [30, 0], [30, 20], [0, 20], [0, 0]])))
    read(path)
    assert not [w for w in recwarn if issubclass(w.category, QuadblockWarning)]
