"""What one run of the pipeline made: :class:`MeshedDomain`, below the pipeline and the
multi-region result (:mod:`quadblock.regions`) so that both import it one way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadblock.geometry.domain import Domain
from quadblock.layout.model import BlockLayout
from quadblock.meshing.model import QuadMesh
from quadblock.patches import patch_type_table, with_patch_types
from quadblock.quality import QualityReport
from quadblock.singularity_model import SingularitySet


@dataclass(frozen=True, eq=False)
class MeshedDomain:
    """Everything one run of the pipeline made, immutable.

    Attributes
    ----------
    domain : Domain
    singularities : SingularitySet
    layout : BlockLayout
    mesh : QuadMesh
        ``points (n, 2)``, ``quads (m, 4)`` counter-clockwise, ``block_ids (m,)``, boundary
        patches; validated before it is returned.
    intervals : (n_edges,) int
        Elements along each layout edge.
    quality : QualityReport
    seconds : dict of str -> float
        Wall time of each stage.
    """

    domain: Domain
    singularities: SingularitySet
    layout: BlockLayout
    mesh: QuadMesh
    intervals: np.ndarray
    quality: QualityReport
    seconds: dict[str, float]
    method_choice: dict | None = None

    @property
    def points(self):
        return self.mesh.points

    @property
    def quads(self):
        return self.mesh.quads

    @property
    def block_ids(self):
        return self.mesh.block_ids

    @property
    def patches(self) -> dict:
        """Boundary patch name -> ``(k, 2)`` int node pairs of its edges."""
        return {
            name: self.mesh.boundary_edges[self.mesh.boundary_patches == k]
            for k, name in enumerate(self.mesh.patch_names)
        }

    def singular_nodes(self) -> list[dict]:
        """The mesh's irregular interior nodes: ``x``, ``y`` and ``valence`` (not 4).

        These are what the mesh has, beside the located set (``singularities``) that the
        layout started from: cancelled pairs and the fallback's nodes differ between them.
        """
        mesh = self.mesh
        valence = np.bincount(mesh.quads.ravel(), minlength=mesh.n_points)
        interior = np.ones(mesh.n_points, bool)
        interior[np.unique(mesh.boundary_edges)] = False
        nodes = np.flatnonzero(interior & (valence != 4))
        return [
            {
                "x": float(mesh.points[v, 0]),
                "y": float(mesh.points[v, 1]),
                "valence": int(valence[v]),
            }
            for v in nodes
        ]

    def with_patch_types(self, patch_types) -> MeshedDomain:
        """The same result with these patch types (:func:`quadblock.patches.with_patch_types`)."""
        from dataclasses import replace

        return replace(self, mesh=with_patch_types(self.mesh, patch_types))

    def layer_measures(self) -> tuple:
        """The first-cell heights and growth ratios along every layered wall
        (:func:`quadblock.layers.layer_measures`); empty without layers."""
        from quadblock.layers import layer_measures

        return layer_measures(self.mesh, self.layout)

    def zone_aspect_ratios(self) -> list[dict]:
        """Per block (a zone of the structured formats): its quads' largest and mean aspect
        ratio (Verdict's), so that a graded zone's stretched cells are read as its design;
        a block of a band of boundary layers says so (``"layers": true``): its cells are
        stretched on purpose.
        """
        import numpy as np

        banded = {b for band in self.layout.layers for b in band.blocks}

        blocks, ratio = self.mesh.block_ids, self.quality.aspect_ratio
        count = np.bincount(blocks, minlength=self.mesh.n_blocks)
        total = np.bincount(blocks, weights=ratio, minlength=self.mesh.n_blocks)
        largest = np.full(self.mesh.n_blocks, np.nan)
        np.fmax.at(largest, blocks, ratio)
        return [
            {
                "block": b,
                "max": float(largest[b]),
                "mean": float(total[b] / count[b]),
                **({"layers": True} if b in banded else {}),
            }
            for b in range(self.mesh.n_blocks)
            if count[b]
        ]

    def report(self) -> dict:
        """The run's report: counts, quality summary, N_R, singularities, blocks, the aspect
        ratio per zone, seconds."""
        from quadblock.layout.measures import layout_measures

        return {
            "domain": self.domain.name,
            "method": self.layout.method,
            "chi": self.domain.chi,
            "n_r": self.domain.n_r,
            "singularities": [
                {"x": s.point[0], "y": s.point[1], "index": s.index, "source": s.source}
                for s in self.singularities.singularities
            ],
            "mesh_singular_nodes": self.singular_nodes(),
            "fallback": self.layout.method.endswith("+fallback"),
            "blocks": len(self.layout.blocks),
            "layout_measures": layout_measures(self.layout, self.intervals).to_dict(),
            "points": int(self.mesh.n_points),
            "quads": int(self.mesh.n_quads),
            "patches": list(self.mesh.patch_names),
            "patch_types": patch_type_table(self.mesh),
            "quality": self.quality.summary(),
            "aspect_ratio_per_zone": self.zone_aspect_ratios(),
            **(
                {"layers": [m.to_dict() for m in self.layer_measures()]}
                if self.layout.layers
                else {}
            ),
            "seconds": dict(self.seconds),
            "notes": list(self.layout.notes),
            **({"method_choice": self.method_choice} if self.method_choice else {}),
        }
