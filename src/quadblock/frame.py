"""Meshing a domain drawn far from the origin in a frame of its own (issue 11.5).

Site plans and maps put a 4 m part at (3e5, 3e5) or (1e9, 1e9). Every product of two such
coordinates (a shoelace area, a finite-element stiffness, an integer Voronoi input) then loses
the digits that the part's own size needs: the harmonic field's matrix came out exactly
singular at (3e5, 3e5), the outer loop of zero area at (1e9, 1e9). The pipeline therefore runs
on the domain moved so that its bounding box is centred on the origin
(:meth:`Domain.centred <quadblock.geometry.domain.Domain.centred>`), and what it makes is moved
back: the mesh's boundary nodes are put on the user's own curves again (same curve, same
parameter), its interior nodes and the layout and the singularities are shifted. Lengths do not
change (a translation), so sizes, tolerances and the numbers in messages stay the user's; the
points that messages name are shifted back too (:data:`quadblock.errors.MESSAGE_SHIFT`).

A domain whose centre is within :data:`~quadblock.tolerance.FRAME_OFFSET_RELATIVE` diagonals
of the origin is meshed where it is, exactly as before.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from quadblock.errors import MESSAGE_SHIFT
from quadblock.geometry.domain import Domain
from quadblock.layout.model import BlockLayout
from quadblock.meshing.model import QuadMesh
from quadblock.singularities import SingularitySet
from quadblock.tolerance import FRAME_OFFSET_RELATIVE


@dataclass(frozen=True, eq=False)
class Frame:
    """A user's domain and the same domain where the pipeline meshes it.

    Attributes
    ----------
    domain : Domain
        The domain as the user gave it.
    local : Domain
        ``domain`` translated by ``-shift``: centred on the origin, or ``domain`` itself.
    shift : (2,) float
        What to add to a point of ``local`` to get the user's point.
    """

    domain: Domain
    local: Domain
    shift: np.ndarray

    @classmethod
    def of(cls, domain: Domain) -> Frame:
        """The frame in which to mesh ``domain``: centred when it lies far from the origin."""
        center = domain.center
        if float(np.hypot(*center)) <= FRAME_OFFSET_RELATIVE * domain.tolerance.diagonal:
            return cls(domain, domain, np.zeros(2))
        return cls(domain, domain.centred(), center)

    @property
    def is_identity(self) -> bool:
        return self.local is self.domain

    @contextmanager
    def active(self) -> Iterator[Frame]:
        """While it is active, messages name points in the user's coordinates."""
        token = MESSAGE_SHIFT.set((float(self.shift[0]), float(self.shift[1])))
        try:
            yield self
        finally:
            MESSAGE_SHIFT.reset(token)

    def points(self, points) -> np.ndarray:
        """Points of the local frame in the user's coordinates: ``(n, 2)`` float."""
        return np.asarray(points, dtype=float).reshape(-1, 2) + self.shift

    def _point(self, point) -> tuple[float, float]:
        x, y = self.points(point)[0]
        return float(x), float(y)

    def mesh(self, mesh: QuadMesh) -> QuadMesh:
        """``mesh`` of :attr:`local` as a mesh of :attr:`domain`.

        Boundary nodes are evaluated on the user's curves at their parameters (the curves of a
        translated domain keep their parameterisation), so they lie on them exactly.
        """
        points = self.points(mesh.points)
        if mesh.node_curve is not None and mesh.node_param is not None:
            keys = mesh.node_curve
            for loop, c in np.unique(keys[keys[:, 0] >= 0], axis=0):
                sel = (keys[:, 0] == loop) & (keys[:, 1] == c)
                curve = self.domain.loops[int(loop)].curves[int(c)]
                points[sel] = curve.point(mesh.node_param[sel])
        return mesh.with_points(points)

    def layout(self, layout: BlockLayout) -> BlockLayout:
        """``layout`` of :attr:`local` as a layout of :attr:`domain`."""
        vertices = tuple(replace(v, point=self._point(v.point)) for v in layout.vertices)
        edges = tuple(replace(e, points=self.points(e.points)) for e in layout.edges)
        return replace(layout, domain=self.domain, vertices=vertices, edges=edges)

    def singularities(self, found: SingularitySet) -> SingularitySet:
        """``found`` on :attr:`local` as singularities of :attr:`domain`.

        Their ``details`` (the medial axis, the offsets) stay in the local frame and are
        dropped: only :func:`quadblock.singularities.locate_singularities` gives them.
        """
        moved = tuple(replace(s, point=self._point(s.point)) for s in found.singularities)
        return replace(found, domain=self.domain, singularities=moved, details=None)

    def meshed(self, result):
        """A :class:`~quadblock.pipeline.MeshedDomain` of :attr:`local` as one of
        :attr:`domain` (quality, intervals and timings do not move)."""
        return replace(
            result,
            domain=self.domain,
            singularities=self.singularities(result.singularities),
            layout=self.layout(result.layout),
            mesh=self.mesh(result.mesh),
        )
