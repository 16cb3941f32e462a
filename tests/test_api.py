"""The library speaks Python: errors name parameters, options are checked before any work,
progress is told to a callback, and quadblock.read / quadblock.write sit at the top level."""

from __future__ import annotations

import json

import pytest

import quadblock
from canonical import PLATE_WITH_HOLE, SQUARE
from quadblock.errors import InputError, OptionError
from quadblock.progress import STAGES


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"size": 0}, "size must be a positive number, not 0"),
        ({"size": "big"}, "size must be a positive number, not 'big'"),
        ({"method": "medial"}, "method must be one of auto, ma, offset, not 'medial'"),
        ({"smooth": "lapalce"}, "smooth must be one of none, laplace, not 'lapalce'"),
        ({"max_elements": -1}, "max_elements must be a positive number, not -1"),
    ],
)
def test_argument_errors_name_the_parameter_not_the_flag(options, message):
    with pytest.raises(OptionError) as error:
        quadblock.mesh(SQUARE.domain(), **options)
    assert str(error.value) == message and "--" not in str(error.value)


@pytest.mark.parametrize("options", [{"smooth": "lapalce"}, {"max_elements": 10}])
def test_options_are_checked_before_any_work(options, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("the singularities were located before the options were checked")

    monkeypatch.setattr("quadblock.singularities.locate_singularities", no_work)
    with pytest.raises(OptionError):
        quadblock.mesh(SQUARE.domain(), size=0.05, **options)


def test_options_are_checked_before_the_file_is_read(tmp_path):
    missing = tmp_path / "missing.json"
    with pytest.raises(OptionError, match="smooth"):
        quadblock.mesh(missing, smooth="x")


def test_region_out_of_range_names_the_parameter(tmp_path):
    path = tmp_path / "square.json"
    path.write_text(json.dumps(SQUARE.data), encoding="utf-8")
    with pytest.raises(OptionError, match=r"^region must be from 1 to 1 .*, not 2$"):
        quadblock.mesh(path, region=2)


def test_max_elements_refuses_with_the_estimate():
    # the unit square at h = 0.01: 10,000 quads estimated
    with pytest.raises(OptionError, match=r"about 1e\+04 quads .* more than max_elements 5000"):
        quadblock.mesh(SQUARE.domain(), size=0.01, max_elements=5000)


def test_max_elements_none_is_no_limit():
    assert quadblock.mesh(SQUARE.domain(), size=0.25, max_elements=None).quads.shape == (16, 4)


def test_progress_is_told_each_stage_in_order():
    events = []
    quadblock.mesh(PLATE_WITH_HOLE.domain(), method="ma", progress=events.append)
    starts = [e.stage for e in events if not e.finished]
    ends = [e for e in events if e.finished]
    assert starts == ["singularities", "partition", "meshing", "smoothing", "quality"]
    # smoothing is a stage inside meshing: it ends first
    order = ["singularities", "partition", "smoothing", "meshing", "quality"]
    assert [e.stage for e in ends] == order and all(e.seconds >= 0 for e in ends)
    assert set(starts) <= set(STAGES)


def test_method_auto_tells_the_stages_of_both_methods():
    events = []
    quadblock.mesh(PLATE_WITH_HOLE.domain(), progress=events.append)
    starts = [e.stage for e in events if not e.finished]
    assert starts.count("singularities") == 2 and starts.count("smoothing") == 2


def test_progress_of_a_file_starts_with_reading(tmp_path):
    path = tmp_path / "square.json"
    path.write_text(json.dumps(SQUARE.data), encoding="utf-8")
    events = []
    quadblock.mesh(path, size=0.25, progress=events.append)
    assert events[0].stage == "reading" and events[0].detail == str(path)


def test_decompose_tells_progress_and_checks_its_options():
    events = []
    quadblock.decompose(SQUARE.domain(), progress=events.append)
    assert [e.stage for e in events if e.finished] == ["singularities", "partition"]
    with pytest.raises(OptionError, match=r"^method must be one of"):
        quadblock.decompose(SQUARE.domain(), method="x")


def test_top_level_write_and_read(tmp_path):
    import meshio

    result = quadblock.mesh(SQUARE.domain(), size=0.25)
    quadblock.write(tmp_path / "square.msh", result)
    assert len(meshio.read(tmp_path / "square.msh").cells_dict["quad"]) == 16
    quadblock.write(tmp_path / "square.json", result.domain)
    (again,) = quadblock.read(tmp_path / "square.json")
    assert again.area == pytest.approx(1.0)


def test_write_refuses_what_the_result_cannot_give(tmp_path):
    with pytest.raises(InputError, match=r"domains are written as \.json"):
        quadblock.write(tmp_path / "square.vtu", SQUARE.domain())
    assert not (tmp_path / "square.vtu").exists()
