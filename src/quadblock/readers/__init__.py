"""Readers for the geometry files engineers have, picked by extension.

Every reader returns ``list[Domain]``, one per disjoint region, through the same validation
(:mod:`quadblock.geometry.build`). Formats:

========================  ==========================================  =====================
extension                 reader                                      library
========================  ==========================================  =====================
``.json``                 the project's own schema (docs/json-format) json
``.svg``                  paths, shapes, groups with transforms       svgelements
``.dxf``                  LINE, ARC, CIRCLE, (LW)POLYLINE, SPLINE ... ezdxf
``.geojson``, ``.wkt``    Polygon / MultiPolygon                      shapely
``.step``, ``.stp``,      faces or closed wires of a CAD model        gmsh (``[cad]`` extra)
``.iges``, ``.igs``
``.dat``                  an airfoil (Selig or Lednicer) in a box     scipy
========================  ==========================================  =====================
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

from quadblock.errors import InputError, OptionError, ReadError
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
    ".dat": ("quadblock.readers.airfoil", "read_dat"),
}


def read(path: str | os.PathLike, *, farfield=None) -> list[Domain]:
    """Read every domain in a geometry file, choosing the reader by its extension.

    Parameters
    ----------
    path : str or PathLike
    farfield : quadblock.readers.airfoil.FarField, optional
        The far field round the airfoil of a ``.dat`` file (default: a box of 4 x 2 chords).

    Returns
    -------
    list of Domain
        One per disjoint region, none dropped.

    Raises
    ------
    ReadError
        Missing, empty, truncated or unreadable file, or an unknown extension.
    OptionError
        A far field for a file that is not an airfoil.
    InvalidGeometryError, UnsupportedEntityError
        The file is readable but does not describe valid regions.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in READERS:
        known = ", ".join(sorted(READERS))
        raise ReadError(f"{path}: unknown file type '{suffix}' (known: {known})")
    if not path.is_file():
        raise ReadError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise ReadError(f"{path}: the file is empty")
    module, function = READERS[suffix]
    options = {}
    if farfield is not None:
        if suffix != ".dat":
            raise OptionError(f"{path}: a far field is for airfoil (.dat) files only")
        options["farfield"] = farfield
    try:
        return getattr(importlib.import_module(module), function)(path, **options)
    except InputError as exc:
        # Every message names the file first, whichever reader raised it.
        message = str(exc)
        if message.startswith(str(path)):
            raise
        raise type(exc)(f"{path}: {message}") from exc
