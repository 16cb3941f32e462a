"""Extrusion of the 2D mesh into hexahedra: N layers over a thickness in z (issue 15, part 4).

Solvers that are 3D only (or a 3D run of a 2D section) take the quad mesh extruded: node ``p``
of the 2D mesh at level ``j`` (``z = j * thickness / layers``) is node ``j * n + p``, and quad
``q`` in layer ``l`` is hexahedron ``l * m + q``, its bottom face the quad (counter-clockwise
seen from +z, so the hexahedron is positive in VTK's and Gmsh's node order) and its top face
the same quad one level up. The boundary is the 2D patches swept through the layers, plus the
two ends: ``front`` at z = 0 and ``back`` at z = thickness, each with its normal pointing out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadblock.errors import InputError, OptionError
from quadblock.meshing.model import edge_faces

#: The most layers an extrusion may have: far beyond any real 2D-to-3D extrusion, and a bound
#: on the work (the mesh grows by this factor).
MAX_LAYERS = 100_000


@dataclass(frozen=True)
class Extrusion:
    """``layers`` cells over ``thickness`` in z.

    Raises
    ------
    OptionError
        A thickness that is not a positive number, or a layer count that is not a whole
        number from 1 to :data:`MAX_LAYERS`.
    """

    thickness: float
    layers: int = 1

    def __post_init__(self):
        thickness = self.thickness
        if isinstance(thickness, bool) or not isinstance(thickness, int | float):
            raise OptionError(f"extrude must be a positive number, not {thickness!r}")
        if not (math.isfinite(thickness) and thickness > 0):
            raise OptionError(f"extrude must be a positive number, not {thickness!r}")
        layers = self.layers
        if isinstance(layers, bool) or not isinstance(layers, int | np.integer):
            raise OptionError(f"extrude_layers must be a whole number, not {layers!r}")
        if not 1 <= layers <= MAX_LAYERS:
            raise OptionError(f"extrude_layers must be from 1 to {MAX_LAYERS}, not {layers!r}")
        object.__setattr__(self, "thickness", float(thickness))
        object.__setattr__(self, "layers", int(layers))

    def levels(self) -> np.ndarray:
        """``(layers + 1,)`` z of each level."""
        return np.linspace(0.0, self.thickness, self.layers + 1)


@dataclass(frozen=True, eq=False)
class HexMesh:
    """A quad mesh extruded (module docstring).

    Attributes
    ----------
    points : (n * (layers + 1), 3) float
    hexes : (m * layers, 8) int
        Bottom face counter-clockwise seen from +z, then the top face above it.
    block_ids, layer_ids : (m * layers,) int
        The 2D block, and the layer (0 at the front), of each hexahedron.
    quad_ids : (m * layers,) int
        The 2D quad each hexahedron is swept from.
    side_faces : (k * layers, 4) int
        The boundary patches swept: each face's normal points out of the domain.
    side_patches : (k * layers,) int
        Index into ``patch_names`` of each side face.
    side_cells : (k * layers,) int
        The hexahedron each side face bounds.
    front, back : (m, 4) int
        The end faces at z = 0 and z = thickness, normals out (-z and +z); hexahedra
        ``0..m-1`` and ``(layers - 1) * m ...`` own them.
    patch_names : tuple of str
        The 2D mesh's.
    """

    points: np.ndarray
    hexes: np.ndarray
    block_ids: np.ndarray
    layer_ids: np.ndarray
    quad_ids: np.ndarray
    side_faces: np.ndarray
    side_patches: np.ndarray
    side_cells: np.ndarray
    front: np.ndarray
    back: np.ndarray
    patch_names: tuple[str, ...]
    layers: int

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_cells(self) -> int:
        return len(self.hexes)


def extruded(mesh, extrusion: Extrusion) -> HexMesh:
    """``mesh`` (a :class:`~quadblock.meshing.model.QuadMesh`) swept through ``extrusion``."""
    n, m, layers = mesh.n_points, mesh.n_quads, extrusion.layers
    levels = extrusion.levels()
    xy = np.asarray(mesh.points, dtype=float)
    points = np.column_stack([np.tile(xy, (layers + 1, 1)), np.repeat(levels, n)])
    quads = np.asarray(mesh.quads, dtype=np.int64)
    shift = (np.arange(layers) * n)[:, None, None]
    hexes = np.concatenate([quads[None] + shift, quads[None] + shift + n], axis=2).reshape(-1, 8)
    edges = np.asarray(mesh.boundary_edges, dtype=np.int64).reshape(-1, 2)
    a, b = edges[:, 0][None] + shift[:, :, 0], edges[:, 1][None] + shift[:, :, 0]
    # Edge a -> b has the domain on its left: (a, b, b', a') then has its normal pointing out.
    sides = np.stack([a, b, b + n, a + n], axis=2).reshape(-1, 4)
    cells, _ = edge_faces(mesh)
    layer_of = np.repeat(np.arange(layers), len(edges))
    return HexMesh(
        points=points,
        hexes=hexes,
        block_ids=np.tile(np.asarray(mesh.block_ids, dtype=np.int64), layers),
        layer_ids=np.repeat(np.arange(layers), m),
        quad_ids=np.tile(np.arange(m), layers),
        side_faces=sides,
        side_patches=np.tile(np.asarray(mesh.boundary_patches, dtype=np.int64), layers),
        side_cells=np.tile(cells, layers) + layer_of * m,
        front=quads[:, [0, 3, 2, 1]],
        back=quads + layers * n,
        patch_names=tuple(mesh.patch_names),
        layers=layers,
    )


#: A node is on the axis of a wedge when its radius (y) is at most this share of the mesh's
#: extent: points drawn on the axis come out at round-off from y = 0, and the wedge's two
#: copies of such a node must be one point.
AXIS_RELATIVE = 1e-9


@dataclass(frozen=True)
class Wedge:
    """An axisymmetric wedge: the mesh, drawn in the (x, r) half-plane y >= 0, turned by
    ``angle_deg`` about the x axis, half each way (OpenFOAM's ``wedge`` patches at
    ``-angle/2`` and ``+angle/2``). Nodes on the axis are one point, so the cells along the
    axis are prisms.

    Raises
    ------
    OptionError
        An angle that is not a number in (0, 90) degrees (OpenFOAM asks for a few degrees).
    """

    angle_deg: float

    def __post_init__(self):
        angle = self.angle_deg
        if isinstance(angle, bool) or not isinstance(angle, int | float):
            raise OptionError(f"wedge must be an angle in degrees, not {angle!r}")
        if not (math.isfinite(angle) and 0 < angle < 90):
            raise OptionError(f"wedge must be an angle between 0 and 90 degrees, not {angle!r}")
        object.__setattr__(self, "angle_deg", float(angle))

    def on_axis(self, points: np.ndarray) -> np.ndarray:
        """``(n,) bool``: the 2D points on the axis (radius 0 within round-off).

        Raises
        ------
        InputError
            When a point lies below the axis (y < 0): the wedge turns the half-plane y >= 0.
        """
        points = np.asarray(points, dtype=float)
        extent = float(np.ptp(points, axis=0).max()) if len(points) else 1.0
        tolerance = AXIS_RELATIVE * max(extent, float(np.abs(points).max(initial=0.0)))
        below = np.flatnonzero(points[:, 1] < -tolerance)
        if len(below):
            x, y = points[below[0]]
            raise InputError(
                f"wedge: the mesh must lie on the side y >= 0 of the axis it turns about (the x "
                f"axis), but node {int(below[0])} is at ({x:.6g}, {y:.6g})"
            )
        return points[:, 1] <= tolerance

    def placed(self, points: np.ndarray, side: int) -> np.ndarray:
        """``(n, 3)``: the 2D points turned to the wedge's ``side`` (-1 front, +1 back)."""
        points = np.asarray(points, dtype=float)
        half = math.radians(self.angle_deg) / 2
        y = np.maximum(points[:, 1], 0.0)
        return np.column_stack([points[:, 0], y * math.cos(half), side * y * math.sin(half)])


def z_cells(extrusion) -> int:
    """Cells in z: an extrusion's layers, one for a wedge or the 2D mesh (``None``)."""
    return extrusion.layers if isinstance(extrusion, Extrusion) else 1


def end_names(extrusion) -> tuple[str, ...]:
    """The names of the two ends of an extruded or turned mesh (none for the 2D mesh). Every
    format reserves them, so a patch of the user's with such a name is renamed alike."""
    return () if extrusion is None else ("front", "back")
