"""Bad input: one line naming the problem and where, exit status 2, nothing written."""

import json

import pytest

from quadblock.cli.main import main
from quadblock.errors import InvalidGeometryError, ReadError, UnsupportedEntityError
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
