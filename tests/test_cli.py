"""The command line behaves like its peers': pipes, default output, help, version, completion,
option errors in one style, the element-count limit, progress on stderr."""

from __future__ import annotations

import argparse
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from canonical import PLATE_WITH_HOLE, SQUARE, circle
from quadblock.cli.main import BROKEN_PIPE, build_parser, main
from quadblock.cli.progress import StageBar
from quadblock.progress import StageEvent

SRC = Path(__file__).resolve().parents[1] / "src"


def _write(path: Path, data: dict) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


@pytest.fixture
def plate(tmp_path) -> Path:
    return _write(tmp_path / "plate.json", PLATE_WITH_HOLE.data)


def test_closed_pipe_ends_quietly(plate):
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    process = subprocess.Popen(
        [sys.executable, "-m", "quadblock", "info", str(plate)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    process.stdout.close()  # the reader is gone before the command writes: `| head -0`
    err = process.stderr.read().decode()
    assert process.wait(timeout=60) == BROKEN_PIPE
    assert err == ""


def test_mesh_without_output_writes_next_to_the_input(plate, capsys):
    assert main(["mesh", str(plate)]) == 0
    written = plate.with_suffix(".vtu")
    assert written.stat().st_size > 0
    assert f"wrote {written}" in capsys.readouterr().out


def test_quiet_mesh_prints_nothing(plate, tmp_path, capsys):
    assert main(["mesh", str(plate), "-q", "-o", str(tmp_path / "m.msh")]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_verbose_mesh_prints_each_stage_time(plate, tmp_path, capsys):
    assert main(["mesh", str(plate), "-v", "-o", str(tmp_path / "m.msh")]) == 0
    err = capsys.readouterr().err
    for name in ("reading", "singularities", "partition", "meshing", "writing", "smoothing"):
        assert name in err


def _subcommands(parser: argparse.ArgumentParser):
    (sub,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices.items()


def test_every_option_has_help_with_its_default():
    missing = []
    for name, command in _subcommands(build_parser()):
        for action in command._actions:
            if not action.option_strings or action.dest == "help":
                continue
            if "default" not in (action.help or ""):
                missing.append(f"{name} {action.option_strings[-1]}")
    assert missing == []


def test_version(capsys):
    import quadblock

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"quadblock {quadblock.__version__}"


@pytest.mark.parametrize("shell", ["bash", "zsh"])
def test_completion_script_knows_the_options(shell, capsys):
    assert main(["completion", shell]) == 0
    script = capsys.readouterr().out
    assert "quadblock" in script and "--max-elements" in script and "--plot-window" in script


@pytest.mark.parametrize(
    ("arguments", "start"),
    [
        (["mesh", "{f}", "--size", "0"], "error: --size must be a positive number"),
        (["mesh", "{f}", "--size", "abc"], "error: --size must be a number, not 'abc'"),
        (["mesh", "{f}", "--smooth", "lapalce"], "error: --smooth must be one of none, laplace"),
        (["blocks", "{f}", "--method", "x"], "error: --method must be one of ma, offset"),
        (["info", "{f}", "--region", "0"], "error: --region must be a region number"),
        (["info", "{f}", "--region", "2"], "error: --region 2: plate.json holds only 1 region"),
        (["mesh", "{f}", "--max-elements", "-5"], "error: --max-elements must be a positive"),
        (["info", "{f}", "--plot-window", "1,2"], "error: --plot-window must be four numbers"),
        (["mesh", "{f}", "-o", "mesh.xyzw"], "error: mesh.xyzw: no mesh writer"),
        (["mesh", "{f}", "--report", "r.txt"], "error: --report r.txt: the name must end in"),
    ],
)
def test_option_errors_come_in_one_style(arguments, start, plate, capsys):
    try:
        status = main([a.format(f=plate) for a in arguments])
    except SystemExit as stop:  # argparse's own checks exit from parse_args
        status = stop.code
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith(start) and err.count("\n") == 1


def test_element_count_past_the_limit_is_refused_before_any_work(plate, tmp_path, capsys):
    out = tmp_path / "m.msh"
    assert main(["mesh", str(plate), "--size", "0.001", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    # area 8 - pi/4 = 7.215 over h^2: 7.2 million quads against the default 5 million
    assert "about 7.21e+06 quads" in err and "--max-elements 5e+06" in err
    assert not out.exists()


def test_a_raised_limit_lets_the_size_through(tmp_path, capsys):
    square = _write(tmp_path / "square.json", SQUARE.data)
    out = tmp_path / "m.msh"
    arguments = ["mesh", str(square), "--size", "0.05", "-o", str(out), "-q"]
    assert main([*arguments, "--max-elements", "100"]) == 2  # 400 quads estimated
    assert main([*arguments, "--max-elements", "1000"]) == 0 and out.exists()


def _events(*stages):
    for name in stages:
        yield StageEvent(name, False, detail="x")
        yield StageEvent(name, True, 0.25, "x")


def test_stage_bar_draws_on_a_terminal_and_goes_away():
    stream = io.StringIO()
    with StageBar(["reading", "meshing"], stream=stream, terminal=True) as bar:
        for event in _events("reading", "meshing"):
            bar(event)
    assert "meshing" in stream.getvalue()


@pytest.mark.parametrize(("quiet", "terminal"), [(True, True), (False, False)])
def test_stage_bar_is_silent_when_quiet_or_not_on_a_terminal(quiet, terminal):
    stream = io.StringIO()
    with StageBar(["reading"], quiet=quiet, stream=stream, terminal=terminal) as bar:
        for event in _events("reading"):
            bar(event)
    assert stream.getvalue() == ""


def test_verbose_stage_bar_prints_times_off_a_terminal():
    stream = io.StringIO()
    with StageBar(["reading"], verbose=True, stream=stream, terminal=False) as bar:
        for event in _events("reading"):
            bar(event)
    assert stream.getvalue().split() == ["reading", "0.250", "s", "(x)"]


def _regions(count: int) -> dict:
    """``count`` discs with a square hole in a row: one region each."""
    domains = []
    for k in range(count):
        x = 3.0 * k
        hole = [[x - 0.3, -0.3], [x - 0.3, 0.3], [x + 0.3, 0.3], [x + 0.3, -0.3]]
        domains.append({"outer": circle((x, 0.0), 1.0), "holes": [hole]})
    return {"domains": domains}


def test_one_picture_per_region_each_of_a_sensible_size(tmp_path):
    from matplotlib.image import imread

    from quadblock.plotting import MAX_PIXELS

    source = _write(tmp_path / "many.json", _regions(4))
    assert main(["info", str(source), "--plot", str(tmp_path / "d.png"), "-q"]) == 0
    pictures = sorted(tmp_path.glob("d.*.png"))
    assert len(pictures) == 4
    for picture in pictures:
        height, width = imread(picture).shape[:2]
        assert max(height, width) <= MAX_PIXELS and width < 3 * height


def _captured_figure(monkeypatch, module):
    figures = []
    monkeypatch.setattr(module, "save_figure", lambda fig, path: figures.append(fig))
    return figures


def test_legend_stands_outside_the_domain(monkeypatch):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from quadblock.plotting import domain as plotting

    figures = _captured_figure(monkeypatch, plotting)
    plotting.plot_domain(PLATE_WITH_HOLE.domain(), "unused.png", title="plate")
    (fig,) = figures
    renderer = FigureCanvasAgg(fig).get_renderer()
    (ax,) = fig.axes
    legend = ax.get_legend().get_window_extent(renderer)
    assert legend.x0 >= ax.get_window_extent(renderer).x1
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sorted(labels) == ["arc", "line"]  # one entry per kind of curve


def test_plot_window_shows_only_the_close_up(monkeypatch):
    from quadblock.pipeline import decompose
    from quadblock.plotting import layout as plotting

    figures = _captured_figure(monkeypatch, plotting)
    layout = decompose(PLATE_WITH_HOLE.domain())
    plotting.plot_layout(layout, "unused.png", window=(1.0, 0.5, 3.0, 1.5))
    (ax,) = figures[0].axes
    assert ax.get_xlim() == (1.0, 3.0) and ax.get_ylim() == (0.5, 1.5)
    assert all(text.get_clip_on() for text in ax.texts)


def test_mesh_blocks_picture_is_the_mesh_not_the_blocks_alone(plate, tmp_path):
    from matplotlib.image import imread

    blocks, mesh_blocks = tmp_path / "blocks.png", tmp_path / "mesh-blocks.png"
    assert main(["blocks", str(plate), "--plot", str(blocks), "-q"]) == 0
    out = str(tmp_path / "m.msh")
    assert main(["mesh", str(plate), "-o", out, "--plot-blocks", str(mesh_blocks), "-q"]) == 0

    def edges(path):
        grey = imread(path)[..., :3].mean(axis=2)
        return float((abs(grey[:, 1:] - grey[:, :-1]) > 0.1).mean())

    # The element edges of the mesh are lines the picture of the blocks has not (measured:
    # 7.1 % of the pixels are on an edge against 2.5 %).
    assert edges(mesh_blocks) > 2.0 * edges(blocks)
