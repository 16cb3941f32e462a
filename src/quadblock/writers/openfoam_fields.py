"""The initial fields and physical properties of the OpenFOAM case: a laminar ``simpleFoam``
set-up whose boundary conditions follow the patch types (:mod:`quadblock.patches`).

:func:`~quadblock.writers.openfoam_case.write_case` writes, besides the mesh and ``system/``:

* ``0/U`` and ``0/p`` (kinematic pressure), with per patch type:

  ============== ======================================= ===========================
  type           U                                       p
  ============== ======================================= ===========================
  wall           ``noSlip``                              ``zeroGradient``
  inlet          ``fixedValue`` the free stream          ``zeroGradient``
  outlet         ``inletOutlet`` (no back-flow)          ``fixedValue`` 0
  symmetryPlane  ``symmetryPlane``                       ``symmetryPlane``
  patch          ``freestreamVelocity`` (a far field)    ``freestreamPressure``
  ============== ======================================= ===========================

  and ``empty`` on ``frontAndBack`` (``symmetryPlane`` on ``front`` and ``back`` when the mesh
  is extruded into several layers);
* ``constant/transportProperties`` (Newtonian, ``nu``) and ``constant/turbulenceProperties``
  (``laminar``), the names OpenFOAM v1912, Debian's, reads.

The free stream is :data:`FREESTREAM` along x; ``nu`` gives the Reynolds number
:data:`REYNOLDS` on the extent of the walls (of the whole mesh when there are none), so that the
first run is a steady laminar flow that converges. Like ``system/``, files already in the case
are kept: they are the user's.
"""

from __future__ import annotations

import numpy as np

from quadblock.patches import PatchType, patch_types_of

#: Free-stream speed along x, m/s.
FREESTREAM = 1.0
#: Reynolds number of the first set-up, on the walls' extent: low enough for a steady laminar
#: flow round a bluff body (a cylinder sheds vortices from about 47).
REYNOLDS = 20.0

_U_BCS = {
    PatchType.WALL: "type noSlip;",
    PatchType.INLET: "type fixedValue; value uniform ({u} 0 0);",
    PatchType.OUTLET: "type inletOutlet; inletValue uniform (0 0 0); value uniform ({u} 0 0);",
    PatchType.SYMMETRY_PLANE: "type symmetryPlane;",
    PatchType.PATCH: "type freestreamVelocity; freestreamValue uniform ({u} 0 0);",
}
_P_BCS = {
    PatchType.WALL: "type zeroGradient;",
    PatchType.INLET: "type zeroGradient;",
    PatchType.OUTLET: "type fixedValue; value uniform 0;",
    PatchType.SYMMETRY_PLANE: "type symmetryPlane;",
    PatchType.PATCH: "type freestreamPressure; freestreamValue uniform 0;",
}


def reference_length(mesh) -> float:
    """The extent of the wall patches' nodes (of every node when there is no wall)."""
    kinds = patch_types_of(mesh)
    walls = [k for k, kind in enumerate(kinds) if kind is PatchType.WALL]
    edges = np.asarray(mesh.boundary_edges)[np.isin(mesh.boundary_patches, walls)]
    points = np.asarray(mesh.points)[np.unique(edges)] if len(edges) else np.asarray(mesh.points)
    extent = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
    return extent if extent > 0 else 1.0


def field_files(mesh, foam_names, *, ends, header) -> dict[str, str]:
    """``{relative path: text}`` of ``0/U``, ``0/p`` and the two ``constant/`` dictionaries.

    ``foam_names`` are the mesh's patch names as the polyMesh writes them, ``ends`` the
    ``(name, type)`` of its end patches (``empty`` or ``symmetryPlane``); ``header(cls, obj,
    location)`` makes the FoamFile header.
    """
    kinds = patch_types_of(mesh)
    u = f"{FREESTREAM:g}"
    nu = FREESTREAM * reference_length(mesh) / REYNOLDS

    def field(obj: str, cls: str, dimensions: str, internal: str, bcs: dict) -> str:
        lines = [f"dimensions      {dimensions};", f"internalField   uniform {internal};", ""]
        lines += ["boundaryField", "{"]
        for name, kind in zip(foam_names, kinds, strict=True):
            lines.append(f"    {name} {{ {bcs[kind].format(u=u)} }}")
        lines += [f"    {name} {{ type {kind}; }}" for name, kind in ends]
        lines += ["}", ""]
        return header(cls, obj, "0") + "\n".join(lines)

    transport = f"transportModel  Newtonian;\nnu              [0 2 -1 0 0 0 0] {nu:.6g};\n"
    return {
        "0/U": field("U", "volVectorField", "[0 1 -1 0 0 0 0]", f"({u} 0 0)", _U_BCS),
        "0/p": field("p", "volScalarField", "[0 2 -2 0 0 0 0]", "0", _P_BCS),
        "constant/transportProperties": header("dictionary", "transportProperties", "constant")
        + transport,
        "constant/turbulenceProperties": header("dictionary", "turbulenceProperties", "constant")
        + "simulationType  laminar;\n",
    }
