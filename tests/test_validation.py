"""Bad input: one line naming the problem and where, exit status 2, nothing written."""

import json
import math
import time

import pytest

from quadblock.cli.main import main
from quadblock.errors import (
    InputError,
    InvalidGeometryError,
    OptionError,
    ReadError,
    UnsupportedEntityError,
)
from quadblock.readers import read

SQUARE = [[0, 0], [4, 0], [4, 4], [0, 4]]


def circle(cx, cy, r):
    return {"curves": [{"type": "circle", "center": [cx, cy], "radius": r}]}


BAD_DOMAINS = {
    "self_crossing": (
        {"outer": [[0, 0], [2, 2], [2, 0], [0, 2]]},
        InvalidGeometryError,
        "outer loop crosses itself near (1, 1)",
    ),
    "loops_crossing": (
        {"outer": SQUARE, "holes": [[[3, 1], [5, 1], [5, 2], [3, 2]]]},
        InvalidGeometryError,
        "outer loop crosses hole 1 near",
    ),
    "hole_outside": (
        {"outer": SQUARE, "holes": [circle(10, 10, 1)]},
        InvalidGeometryError,
        "hole 1 lies outside the outer loop near",
    ),
    "holes_overlapping": (
        {"outer": SQUARE, "holes": [circle(2, 2, 1.5), circle(2, 2, 0.5)]},
        InvalidGeometryError,
        "hole 1 overlaps hole 2 near",
    ),
    "holes_crossing": (
        {"outer": SQUARE, "holes": [circle(1.5, 2, 1), circle(2.5, 2, 1)]},
        InvalidGeometryError,
        "hole 1 crosses hole 2 near",
    ),
    "chain_not_closed": (
        {
            "outer": {
                "curves": [
                    {"type": "line", "points": [[0, 0], [1, 0]]},
                    {"type": "line", "points": [[1, 0], [1, 1]]},
                    {"type": "line", "points": [[1, 1], [0, 0.5]]},
                ]
            }
        },
        InvalidGeometryError,
        "outer loop does not close: curve 3 ends at (0, 0.5) but the first curve starts at (0, 0)",
    ),
    "zero_area": (
        {"outer": [[0, 0], [1, 0], [2, 0]]},
        InvalidGeometryError,
        "outer loop has zero area near (0, 0)",
    ),
    "non_finite": (
        {"outer": [[0, 0], [float("nan"), 0], [1, 1]]},
        InvalidGeometryError,
        "outer loop, curve 1: non-finite coordinates",
    ),
    "unknown_curve": (
        {"outer": {"curves": [{"type": "clothoid", "points": [[0, 0], [1, 1]]}]}},
        UnsupportedEntityError,
        "outer loop, curve 1: unknown curve type 'clothoid'",
    ),
    "no_outer": ({"holes": []}, InvalidGeometryError, "expected an object with 'outer'"),
}


@pytest.mark.parametrize("case", BAD_DOMAINS)
def test_bad_domain_is_rejected_with_where(case, tmp_path):
    data, error, message = BAD_DOMAINS[case]
    path = tmp_path / f"{case}.json"
    path.write_text(json.dumps(data))
    with pytest.raises(error) as info:
        read(path)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("case", BAD_DOMAINS)
def test_cli_bad_domain_exit_2_one_line_nothing_written(case, tmp_path, capsys):
    data, _, message = BAD_DOMAINS[case]
    path = tmp_path / f"{case}.json"
    path.write_text(json.dumps(data))
    picture = tmp_path / "picture.png"
    status = main(["info", str(path), "--json", "--plot", str(picture)])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: ")
    assert message in lines[0]
    assert "Traceback" not in captured.err
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


BAD_FILES = {
    "empty.json": (b"", "the file is empty"),
    "truncated.json": (b'{"outer": [[0, 0], [1, 0], [1', "not valid JSON"),
    "binary.json": (bytes(range(256)), "not"),
    "shape.xyz": (b"0 0\n", "unknown file type '.xyz'"),
}


@pytest.mark.parametrize("name", BAD_FILES)
def test_unreadable_files(name, tmp_path, capsys):
    content, message = BAD_FILES[name]
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(ReadError, match=message):
        read(path)
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_missing_file(tmp_path, capsys):
    assert main(["info", str(tmp_path / "nope.json")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_repeated_points_and_zero_length_curves_are_removed(tmp_path):
    path = tmp_path / "repeats.json"
    outer = [[0, 0], [0, 0], [1, 0], [1, 0], [1, 1], [0, 1], [0, 0]]
    path.write_text(json.dumps({"outer": outer}))
    (domain,) = read(path)
    assert len(domain.outer) == 4
    assert len(domain.corners) == 4
    assert domain.n_r == 0


def test_internal_failure_exits_1(tmp_path, capsys, monkeypatch):
    path = tmp_path / "square.json"
    path.write_text(json.dumps({"outer": SQUARE}))

    def broken(args):
        raise RuntimeError("boom")

    import quadblock.cli.info

    monkeypatch.setattr(quadblock.cli.info, "run", broken)
    assert main(["info", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: internal") and "Traceback" not in err


def test_bad_option_exits_2(capsys):
    assert_exit = pytest.raises(SystemExit)
    with assert_exit as info:
        main(["info"])
    assert info.value.code == 2
    assert capsys.readouterr().err.startswith("error: ")


# -- exit 2, one line, for every malformed file (issue 19.6, 19.7) -------------------------------


def _bspline(knots):
    points = [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]
    return {
        "outer": {"curves": [{"type": "bspline", "degree": 2, "knots": knots, "points": points}]}
    }


MALFORMED_FILES = {
    "integer_of_4400_digits": (
        '{"outer": [[0, 0], [1' + "0" * 4400 + ", 0], [1, 1]]}",
        "not readable JSON (Exceeds the limit (4300 digits)",
    ),
    "nesting_2000_deep": ("[" * 2000 + "]" * 2000, "nested too deeply"),
    "holes_a_number": (
        '{"outer": [[0, 0], [1, 0], [1, 1]], "holes": 5}',
        "'holes' must be a list of loops, not the number 5",
    ),
    "name_a_number": (
        '{"outer": [[0, 0], [1, 0], [1, 1]], "name": 5}',
        "'name' must be a string, not the number 5",
    ),
    "name_a_list": (
        '{"outer": [[0, 0], [1, 0], [1, 1]], "name": [1, 2]}',
        "'name' must be a string",
    ),
    "decreasing_knots": (
        json.dumps(_bspline([0, 0, 0, 1, 0.5, 1, 1, 1])),
        "outer loop, curve 1: Knots must be in a non-decreasing order",
    ),
    "bezier_of_2000_points": (
        json.dumps(
            {
                "outer": {
                    "curves": [
                        {"type": "bezier", "points": [[i, i % 2] for i in range(2000)] + [[0, 0]]}
                    ]
                }
            }
        ),
        "a Bézier curve of degree 2000 (at most 1000)",
    ),
    "negative_radius": (
        json.dumps({"outer": {"curves": [{"type": "circle", "center": [0, 0], "radius": -1}]}}),
        "outer loop, curve 1: negative radius -1",
    ),
    "coordinates_of_1e308": (
        '{"outer": [[0, 0], [1e308, 0], [1e308, 1e308], [0, 1]]}',
        "coordinates of magnitude 1e+308",
    ),
    "nan": ('{"outer": [[0, 0], [NaN, 0], [1, 1], [0, 1]]}', "non-finite coordinates"),
    "infinity": ('{"outer": [[0, 0], [Infinity, 0], [1, 1], [0, 1]]}', "non-finite coordinates"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED_FILES))
def test_malformed_json_is_exit_2_with_one_line_and_no_warning_lines(case, tmp_path, capsys):
    text, message = MALFORMED_FILES[case]
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"error: {path}: ") and message in err


def test_geojson_nested_2000_deep_is_exit_2(tmp_path, capsys):
    path = tmp_path / "deep.geojson"
    path.write_text('{"type": "Polygon", "coordinates": ' + "[" * 2000 + "]" * 2000 + "}")
    assert main(["info", str(path)]) == 2
    assert "nested too deeply" in capsys.readouterr().err


def test_directory_given_as_input_says_it_is_a_directory(tmp_path, capsys):
    folder = tmp_path / "shapes.json"
    folder.mkdir()
    assert main(["info", str(folder)]) == 2
    assert capsys.readouterr().err == f"error: {folder}: is a directory, not a geometry file\n"


@pytest.mark.parametrize("suffix", [".json", ".geojson", ".svg", ".wkt"])
def test_utf8_byte_order_mark_is_accepted_in_every_text_format(tmp_path, suffix):
    texts = {
        ".json": '{"outer": [[0, 0], [2, 0], [2, 1], [0, 1]]}',
        ".geojson": json.dumps(
            {"type": "Polygon", "coordinates": [[[0, 0], [2, 0], [2, 1], [0, 1], [0, 0]]]}
        ),
        ".svg": '<svg xmlns="http://www.w3.org/2000/svg"><rect width="2" height="1"/></svg>',
        ".wkt": "POLYGON ((0 0, 2 0, 2 1, 0 1, 0 0))",
    }
    path = tmp_path / f"bom{suffix}"
    path.write_bytes(b"\xef\xbb\xbf" + texts[suffix].encode())
    (domain,) = read(path)
    assert domain.area == pytest.approx(2.0)


# -- limits on work (issue 19.5) -------------------------------------------------------------------


def _grid_of_holes(n: int) -> dict:
    m = int(n**0.5 + 0.999)
    holes = []
    for k in range(n):
        i, j = divmod(k, m)
        holes.append(
            [[i + 0.3, j + 0.3], [i + 0.3, j + 0.7], [i + 0.7, j + 0.7], [i + 0.7, j + 0.3]]
        )
    return {"outer": [[0, 0], [m, 0], [m, m], [0, m]], "holes": holes}


def test_loops_past_the_limit_are_refused_naming_the_keyword(tmp_path):
    path = tmp_path / "holes.json"
    path.write_text(json.dumps(_grid_of_holes(50)))
    with pytest.raises(
        InputError,
        match=r"closed loops: 51 is more than the limit of 20 \(raise it with max_loops=\)",
    ):
        read(path, max_loops=20)
    assert len(read(path)[0].holes) == 50


def test_curves_past_the_limit_are_refused_before_sampling(tmp_path):
    path = tmp_path / "fine.json"
    ring = [[math.cos(t), math.sin(t)] for t in [2 * math.pi * k / 5000 for k in range(5000)]]
    path.write_text(json.dumps({"outer": ring}))
    with pytest.raises(InputError, match="max_segments="):
        read(path, max_segments=1000)


def test_limit_flags_raise_the_limits_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "holes.json"
    path.write_text(json.dumps(_grid_of_holes(30)))
    assert main(["info", str(path), "--max-loops", "10"]) == 2
    assert "(raise it with --max-loops=)" in capsys.readouterr().err
    assert main(["info", str(path), "--max-loops", "100"]) == 0


def test_ten_thousand_holes_validate_in_a_few_seconds():
    from quadblock.readers.json_format import domains_from_dict

    # CPU time, not wall time: the test runs beside others (pytest-xdist) on a shared machine,
    # where 1.3 s of work once took 28 s of wall time.
    start = time.process_time()
    (domain,) = domains_from_dict(_grid_of_holes(10_000))
    elapsed = time.process_time() - start
    assert len(domain.holes) == 10_000
    # About 0.9 s of CPU here (docs/benchmarks.md); all pairs would take minutes.
    assert elapsed < 8.0


def test_overlapping_holes_among_many_are_still_found():
    from quadblock.readers.json_format import domains_from_dict

    data = _grid_of_holes(400)
    data["holes"].append([[5.4, 5.4], [5.4, 5.6], [5.6, 5.6], [5.6, 5.4]])  # inside hole 106
    with pytest.raises(InvalidGeometryError, match=r"hole 106 overlaps hole 401 near"):
        domains_from_dict(data)


def test_read_options_for_another_format_are_refused(tmp_path):
    path = tmp_path / "square.json"
    path.write_text(json.dumps({"outer": SQUARE}))
    with pytest.raises(OptionError, match=r"layers= applies to \.dxf files only"):
        read(path, layers=["wall"])


# -- crashes found by bench/fuzz_readers.py ----------------------------------------------------


def test_empty_outer_polygon_is_an_input_error(tmp_path):
    path = tmp_path / "empty.json"
    path.write_text('{"outer": [], "holes": [], "name": null}')
    with pytest.raises(InvalidGeometryError, match="outer loop has no curves"):
        read(path)


@pytest.mark.parametrize("entity", ["line", "circle"])
def test_dxf_coordinates_past_the_float_range_name_the_entity(tmp_path, entity):
    import ezdxf

    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    if entity == "line":
        msp.add_line((0, 0), (1e300, 0))
        msp.add_line((1e300, 0), (0, 1))
        msp.add_line((0, 1), (0, 0))
    else:
        msp.add_circle((0, 0), 1e300)
    path = tmp_path / "huge.dxf"
    doc.saveas(path)
    with pytest.raises(
        InvalidGeometryError, match=r"entity (LINE|CIRCLE) #\w+ on layer '0': coord"
    ):
        read(path)


def test_dxf_hatch_vertex_past_the_float_range_names_the_hatch(tmp_path):
    import ezdxf

    doc = ezdxf.new("R2010")
    hatch = doc.modelspace().add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (1e300, 0), (0, 1)], is_closed=True)
    path = tmp_path / "huge_hatch.dxf"
    doc.saveas(path)
    with pytest.raises(InvalidGeometryError, match=r"entity HATCH #\w+ on layer '0': coord"):
        read(path)
