"""``quadblock.write(path, result)``: one call for every file quadblock writes, as meshio does.

:func:`quadblock.read` (:func:`quadblock.readers.read`) is its other half for geometry.
"""

from __future__ import annotations

import os
from pathlib import Path

from quadblock.errors import InputError
from quadblock.geometry.domain import Domain
from quadblock.meshing.model import QuadMesh
from quadblock.pipeline import MeshedDomain
from quadblock.regions import MeshedRegions


def write(
    path: str | os.PathLike, result, *, file_format: str | None = None, extrusion=None
) -> None:
    """Write ``result`` to ``path`` in the format its extension names; whole or not at all.

    Parameters
    ----------
    path : str or PathLike
        A mesh format (``.vtu``, ``.vtm``, ``.msh``, ``.p3d``/``.xyz``, ``.cgns``, ``.inp``,
        ``...blockMeshDict``), ``.html`` for the report page of a meshed domain, or ``.json``
        for domains.
    result : MeshedDomain, MeshedRegions, QuadMesh, Domain or sequence of Domain
        What :func:`quadblock.mesh` returned, a mesh, or domains. A ``MeshedRegions`` is
        written as its one mesh of every region (not as a ``blockMeshDict``, whose blocks are
        one region's layout).
    file_format : str, optional
        A mesh format name (:data:`quadblock.writers.registry.FORMATS`) to override the
        extension.
    extrusion : Extrusion or Wedge, optional
        Write the mesh extruded into hexahedra, ``Extrusion(thickness, layers)``
        (:mod:`quadblock.meshing.extrude`): ``.vtu``, ``.msh``, ``.cgns``, ``blockMeshDict``
        and OpenFOAM cases; or ``Wedge(angle_deg)``, an axisymmetric OpenFOAM case or
        ``blockMeshDict`` about the x axis.

    Raises
    ------
    InputError
        When ``path`` asks for a file that ``result`` cannot give (a ``blockMeshDict`` of a bare
        mesh, a report of domains), naming both.
    OptionError
        An extension no writer knows.

    Examples
    --------
    >>> import quadblock, tempfile, pathlib
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "square.inp"
    >>> quadblock.write(path, quadblock.mesh(square, size=0.5))
    >>> path.read_text().count("\\n") > 10
    True
    """
    suffix = Path(path).suffix.lower()
    if isinstance(result, Domain) or (
        isinstance(result, list | tuple) and all(isinstance(d, Domain) for d in result)
    ):
        if suffix != ".json":
            raise InputError(f"{path}: domains are written as .json, not {suffix or 'this'}")
        from quadblock.writers.json_format import write_json

        write_json(path, result)
    elif isinstance(result, MeshedDomain | MeshedRegions) and suffix in (".html", ".htm"):
        from quadblock.report_html import write_html_report

        write_html_report(path, result)
    else:
        _write_mesh_of(path, result, file_format=file_format, extrusion=extrusion)


def _write_mesh_of(path, result, *, file_format: str | None, extrusion) -> None:
    """Write the mesh of ``result`` (a :class:`MeshedDomain`, :class:`MeshedRegions` or
    :class:`QuadMesh`) by the writer of its format; InputError for anything else."""
    from quadblock.writers.registry import write_mesh

    if isinstance(result, MeshedDomain):
        write_mesh(
            path,
            result.mesh,
            layout=result.layout,
            quality=result.quality,
            file_format=file_format,
            intervals=result.intervals,  # the run's own counts, not read back off the mesh
            extrusion=extrusion,
        )
    elif isinstance(result, MeshedRegions):
        _write_regions(path, result, file_format, extrusion)
    elif isinstance(result, QuadMesh):
        write_mesh(path, result, file_format=file_format, extrusion=extrusion)
    else:
        raise InputError(
            f"{path}: cannot write a {type(result).__name__} (a MeshedDomain, a "
            "MeshedRegions, a QuadMesh or domains)"
        )


def _write_regions(path, result: MeshedRegions, file_format: str | None, extrusion) -> None:
    """Write the mesh of every region of ``result``; a ``blockMeshDict`` holds one only."""
    from quadblock.writers.registry import format_of, write_mesh

    if (file_format or format_of(path)) == "blockmesh":
        raise InputError(
            f"{path}: a blockMeshDict holds one region's blocks, and the result has "
            f"{len(result.regions)} regions: write one of result.regions"
        )
    mesh, quality = result.mesh, result.quality
    write_mesh(path, mesh, quality=quality, file_format=file_format, extrusion=extrusion)
