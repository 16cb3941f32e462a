"""Readers for the geometry files engineers have, picked by extension.

Every reader returns ``list[Domain]``, one per disjoint region, through the same validation
(:mod:`quadblock.geometry.build`). Formats:

========================  ==========================================  =====================
extension                 reader                                      library
========================  ==========================================  =====================
``.json``                 the project's own schema (docs/json-format) json
``.svg``                  paths, shapes, groups with transforms       svgelements
``.dxf``                  LINE, ARC, CIRCLE, (LW)POLYLINE, SPLINE ... ezdxf
``.geojson``,              Polygon / MultiPolygon, Feature(Collection) shapely
``.geo.json``, ``.wkt``
``.step``, ``.stp``,      faces or closed wires of a CAD model        gmsh (``[cad]`` extra)
``.iges``, ``.igs``,
``.brep``
``.dat``                  an airfoil (Selig or Lednicer) in a box     scipy
========================  ==========================================  =====================

A ``.json`` file that holds a GeoJSON object (a ``type`` of ``Feature``, ``Polygon``...) is
read as GeoJSON. Readers report what they leave out as :class:`~quadblock.errors.QuadblockWarning`
through :mod:`warnings`.
"""

from __future__ import annotations

import importlib
import os
import warnings
from pathlib import Path

import numpy as np

from quadblock.errors import InputError, OptionError, ReadError
from quadblock.geometry.build import Limits
from quadblock.geometry.domain import Domain

#: extension -> (module, function) of the reader; modules are imported when first used.
READERS: dict[str, tuple[str, str]] = {
    ".json": ("quadblock.readers.json_format", "read_json"),
    ".svg": ("quadblock.readers.svg", "read_svg"),
    ".dxf": ("quadblock.readers.dxf", "read_dxf"),
    ".geojson": ("quadblock.readers.geojson", "read_geojson"),
    ".wkt": ("quadblock.readers.geojson", "read_wkt"),
    ".step": ("quadblock.readers.cad", "read_cad"),
    ".stp": ("quadblock.readers.cad", "read_cad"),
    ".iges": ("quadblock.readers.cad", "read_cad"),
    ".igs": ("quadblock.readers.cad", "read_cad"),
    ".brep": ("quadblock.readers.cad", "read_cad"),
    ".dat": ("quadblock.readers.airfoil", "read_dat"),
}

#: Options that only some readers take: option -> the extensions whose reader takes it.
_FORMAT_OPTIONS = {
    "layers": (".dxf",),
    "snap": (".dxf",),
    "face": (".step", ".stp", ".iges", ".igs", ".brep"),
    "farfield": (".dat",),
}
#: Readers that take no ``limits`` (an airfoil file is one curve of a few hundred points).
_WITHOUT_LIMITS = frozenset({".dat"})


def reader_suffix(path: Path) -> str:
    """The extension that picks the reader: ``.geo.json`` is GeoJSON, not quadblock JSON."""
    name = path.name.lower()
    return ".geojson" if name.endswith(".geo.json") else path.suffix.lower()


def read(
    path: str | os.PathLike,
    *,
    layers: list[str] | None = None,
    snap: float | None = None,
    face: int | None = None,
    farfield=None,
    max_loops: int = Limits.max_loops,
    max_segments: int = Limits.max_segments,
    max_expansion: int = Limits.max_expansion,
    max_depth: int = Limits.max_depth,
) -> list[Domain]:
    """Read every domain in a geometry file, choosing the reader by its extension.

    Parameters
    ----------
    path : str or PathLike
    layers : list of str, optional
        DXF only: read only the entities on these layers.
    snap : float, optional
        DXF only: curve ends closer than ``snap`` times the drawing's diagonal are joined
        (default :data:`quadblock.tolerance.SNAP_RELATIVE`).
    face : int, optional
        CAD only: read only face ``face`` (1-based, in file order) of a solid or shell.
    farfield : quadblock.readers.airfoil.FarField, optional
        The far field round the airfoil of a ``.dat`` file (default: a box of 4 x 2 chords).
    max_loops, max_segments, max_expansion, max_depth : int
        Limits on work (:class:`~quadblock.geometry.build.Limits`): past one, the file is
        refused with an :class:`~quadblock.errors.InputError`.

    Returns
    -------
    list of Domain
        One per disjoint region, none dropped.

    Raises
    ------
    ReadError
        Missing, empty, truncated or unreadable file, or an unknown extension.
    OptionError
        An option for another format (``layers`` for an SVG, a far field for a DXF...).
    InvalidGeometryError, UnsupportedEntityError
        The file is readable but does not describe valid regions.

    Warns
    -----
    QuadblockWarning
        For what a reader left out (DXF entities in no closed loop, strokes) or doubts
        (GeoJSON coordinates that look like longitude and latitude).
    """
    path = Path(path)
    suffix = _checked_suffix(path)
    limits = Limits(max_loops, max_segments, max_expansion, max_depth)
    options = {"layers": layers, "snap": snap, "face": face, "farfield": farfield}
    return _call_reader(path, suffix, _reader_options(path, suffix, options, limits))


def _checked_suffix(path: Path) -> str:
    """The reader's extension of ``path``, once it is known to be a readable file."""
    suffix = reader_suffix(path)
    if suffix not in READERS:
        known = ", ".join(sorted([*READERS, ".geo.json"]))
        raise ReadError(f"{path}: unknown file type '{suffix}' (known: {known})")
    if path.is_dir():
        raise ReadError(f"{path}: is a directory, not a geometry file")
    if not path.is_file():
        raise ReadError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise ReadError(f"{path}: the file is empty")
    return suffix


def _reader_options(path: Path, suffix: str, options: dict, limits: Limits) -> dict:
    """The keyword arguments of the reader: the ``options`` given, checked, and ``limits``."""
    for option, value in options.items():
        if value is not None and suffix not in _FORMAT_OPTIONS[option]:
            kinds = " ".join(_FORMAT_OPTIONS[option][:1])
            raise OptionError(f"{option}= applies to {kinds} files only, not to {path.name}")
    for name in ("max_loops", "max_segments", "max_expansion", "max_depth"):
        if not getattr(limits, name) >= 1:
            raise OptionError(f"{name}={getattr(limits, name)}: must be at least 1")
    snap = options["snap"]
    if snap is not None and not 0 <= snap < 1:
        raise OptionError(f"snap={snap}: must be a fraction of the diagonal in [0, 1)")
    given = {k: v for k, v in options.items() if v is not None}
    if suffix not in _WITHOUT_LIMITS:
        given["limits"] = limits
    return given


def _call_reader(path: Path, suffix: str, given: dict) -> list[Domain]:
    module, function = READERS[suffix]
    try:
        # Numbers such as 1e308 overflow in numpy before a reader refuses them: the refusal
        # is the message, numpy's RuntimeWarnings would only be noise before it.
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            reader = getattr(importlib.import_module(module), function)
            return reader(path, **given)
    except RecursionError as exc:
        raise ReadError(f"{path}: nested too deeply to be read") from exc
    except InputError as exc:
        # Every message names the file first, whichever reader raised it.
        message = str(exc)
        if message.startswith(str(path)):
            raise
        raise type(exc)(f"{path}: {message}") from exc
