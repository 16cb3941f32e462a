"""The outputs of ``quadblock mesh``: all checked before any work, all written or none.

:func:`plan_outputs` checks every output option before meshing starts (the extension is one a
writer knows, the optional package it needs is installed, its folder can be made or written,
it is not an input, no path is given twice). :func:`write_outputs` writes them in one
:func:`~quadblock.writers.transaction.transaction`: the files appear together when every one
of them is whole, and a failure (a full disk, Ctrl-C, SIGTERM) leaves none behind.
"""

from __future__ import annotations

import argparse
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

from quadblock.errors import OptionError

#: The options that draw pictures, and the attribute of ``args`` each sets.
PICTURES = {"--plot": "plot", "--plot-blocks": "plot_blocks", "--histograms": "histograms"}


@dataclass(frozen=True)
class OutputPlan:
    """Every file a run will write, checked.

    Attributes
    ----------
    meshes : tuple of (Path, str)
        Each ``-o`` path and its format.
    report : Path or None
    pictures : tuple of (str, Path)
        ``(attribute, path)`` of each picture option given.
    """

    meshes: tuple[tuple[Path, str], ...]
    report: Path | None
    pictures: tuple[tuple[str, Path], ...]


def _picture_suffixes() -> set[str]:
    from matplotlib.backend_bases import FigureCanvasBase

    return {f".{ext}" for ext in FigureCanvasBase.get_supported_filetypes()}


def plan_outputs(args: argparse.Namespace) -> OutputPlan:
    """Check every output option of ``args``; nothing is written.

    Raises
    ------
    OptionError
        An extension no writer knows.
    MissingDependencyError
        A format whose optional package is not installed (the message names the extra).
    OutputError
        A path that is an input, is given twice, or cannot be written.
    """
    from quadblock.writers.registry import files_of, format_of, require
    from quadblock.writers.transaction import check_targets

    meshes = []
    for out in args.output:
        fmt = format_of(out)
        require(fmt)
        meshes.append((Path(out), fmt))
    pictures = []
    suffixes = None
    for flag, attribute in PICTURES.items():
        path = getattr(args, attribute, None)
        if path is None:
            continue
        suffixes = suffixes or _picture_suffixes()
        if Path(path).suffix.lower() not in suffixes:
            raise OptionError(
                f"{flag} {path}: no picture format for this file name "
                f"(known: {', '.join(sorted(suffixes))})"
            )
        pictures.append((attribute, Path(path)))
    report = Path(args.report) if args.report else None
    files, folders = [], []
    for path, _ in meshes:
        written = files_of(path)
        files.append(written[0])
        for extra in written[1:]:
            (folders if extra.suffix == "" else files).append(extra)
    files += [p for _, p in pictures] + ([report] if report else [])
    check_targets(files, folders, inputs=[args.file])
    return OutputPlan(tuple(meshes), report, tuple(pictures))


def name_mapping(plan: OutputPlan, mesh, layout) -> dict[str, dict]:
    """For the report: each mesh output's format and the name each patch got in it."""
    from quadblock.writers.registry import written_names

    out = {}
    for path, fmt in plan.meshes:
        names = written_names(fmt, mesh, layout)
        out[str(path)] = {
            "format": fmt,
            "patch_names": dict(zip(mesh.patch_names, names, strict=True)),
        }
    return out


def write_outputs(plan: OutputPlan, result, *, title: str = "") -> list[str]:
    """Write every output of ``plan`` for ``result``; all appear or none does.

    Returns
    -------
    list of str
        One line per warning raised while writing (numpy's, matplotlib's), for the CLI to
        show as ``warning:`` lines instead of Python's raw warning output.
    """
    from quadblock.writers.registry import write_mesh
    from quadblock.writers.transaction import transaction, write_text

    with warnings.catch_warnings(record=True) as caught, transaction(handle_sigterm=True):
        warnings.simplefilter("always")
        for path, fmt in plan.meshes:
            write_mesh(
                path,
                result.mesh,
                layout=result.layout,
                quality=result.quality,
                file_format=fmt,
                intervals=result.intervals,
            )
        if plan.report is not None:
            from quadblock.writers import atomic_path

            report = {**result.report(), "outputs": name_mapping(plan, result.mesh, result.layout)}
            with atomic_path(plan.report) as tmp:
                write_text(tmp, json.dumps(report, indent=2) + "\n")
        for attribute, path in plan.pictures:
            _draw(attribute, path, result, title)
    return list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))


def _draw(attribute: str, path: Path, result, title: str) -> None:
    if attribute == "plot":
        from quadblock.plotting.mesh import plot_mesh

        plot_mesh(result, path, title=title)
    elif attribute == "plot_blocks":
        from quadblock.plotting.layout import plot_layout

        plot_layout(result.layout, path, title=title)
    else:
        from quadblock.plotting.quality import histograms

        histograms(result.quality, path)
