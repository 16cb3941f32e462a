"""The outputs of ``quadblock mesh``: all checked before any work, all written or none.

:func:`plan_outputs` checks every output option before meshing starts (the extension is one a
writer knows, the optional package it needs is installed, its folder can be made or written,
it is not an input, no path is given twice). Inside :func:`writing`, every file is written in
one :func:`~quadblock.writers.transaction.transaction`: the files appear together when every
one of them is whole, and a failure (a full disk, Ctrl-C, SIGTERM) leaves none behind.
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from quadblock.cli.report import PICTURES
from quadblock.errors import OptionError


@dataclass(frozen=True)
class OutputPlan:
    """Every file a run will write, checked.

    Attributes
    ----------
    meshes : tuple of (Path, str)
        Each ``-o`` path and its format.
    files : tuple of Path
        Every file the run writes (companion files, the report and the pictures included).
    folders : tuple of Path
        Every folder the run replaces whole (the pieces of a ``.vtm``).
    """

    meshes: tuple[tuple[Path, str], ...]
    files: tuple[Path, ...]
    folders: tuple[Path, ...]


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
    from quadblock.writers.registry import files_of, folders_of, format_of, require
    from quadblock.writers.transaction import check_targets

    meshes = []
    for out in args.output:
        fmt = format_of(out)
        require(fmt)
        meshes.append((Path(out), fmt))
    pictures = []
    suffixes = None
    for attribute in PICTURES:
        path = getattr(args, attribute, None)
        if path is None:
            continue
        suffixes = suffixes or _picture_suffixes()
        if Path(path).suffix.lower() not in suffixes:
            flag = "--" + attribute.replace("_", "-")
            raise OptionError(
                f"{flag} {path}: no picture format for this file name "
                f"(known: {', '.join(sorted(suffixes))})"
            )
        pictures.append(Path(path))
    files = [f for path, _ in meshes for f in files_of(path)]
    folders = [f for path, _ in meshes for f in folders_of(path)]
    files += pictures + ([Path(args.report)] if args.report else [])
    check_targets(files, folders, inputs=[args.file])
    return OutputPlan(tuple(meshes), tuple(files), tuple(folders))


def check_several_regions(plan: OutputPlan, holds: str) -> list[str]:
    """Refuse, before any meshing, an output that holds one region only (``holds`` says why).

    A ``blockMeshDict`` is the block layout of one region; the other formats (an OpenFOAM case
    too, then without its ``blockMeshDict``) take the mesh of every region.

    Returns
    -------
    list of str
        A warning for each case folder whose ``system/blockMeshDict`` (an earlier run's, or
        the user's) is kept, though it is not this mesh: ``blockMesh`` would replace it.

    Raises
    ------
    OptionError
        Naming the output and ``--region K``.
    """
    from quadblock.writers.openfoam_case import case_folder

    warnings = []
    for path, fmt in plan.meshes:
        if fmt == "blockmesh":
            raise OptionError(
                f"-o {path}: a blockMeshDict holds one region's blocks, and {holds}: "
                "choose one with --region K"
            )
        stale = case_folder(path) / "system" / "blockMeshDict"
        if fmt == "openfoam" and stale.exists():
            warnings.append(
                f"{stale} is kept from before and is not this mesh of several regions: "
                "running blockMesh would overwrite constant/polyMesh"
            )
    return warnings


def name_mapping(plan: OutputPlan, mesh, layout, extrusion=None) -> dict[str, dict]:
    """For the report: each mesh output's format and the name each patch got in it (its end
    patches' names taken when the mesh is extruded or turned)."""
    from quadblock.writers.registry import written_names

    out = {}
    for path, fmt in plan.meshes:
        names = written_names(fmt, mesh, layout, extrusion)
        out[str(path)] = {
            "format": fmt,
            "patch_names": dict(zip(mesh.patch_names, names, strict=True)),
        }
    return out


@contextmanager
def writing() -> Iterator[list[str]]:
    """Write the run's outputs in the block: all appear when it ends, or none does.

    Yields a list that, once the block is done, holds one line per warning raised while
    writing (numpy's, matplotlib's), for the CLI to show as ``warning:`` lines instead of
    Python's raw warning output. SIGTERM unwinds the block as Ctrl-C does.
    """
    from quadblock.writers.transaction import transaction

    lines: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with transaction(handle_sigterm=True):
            yield lines
    lines += dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught)
