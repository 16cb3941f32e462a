"""A file of several regions meshed as one: every region's mesh in one :class:`QuadMesh`.

:func:`quadblock.mesh` meshes each region of such a file on its own, with the same options
(without ``size``, each region takes its own default, its diagonal / 40, as ``region=K``
would), and returns a :class:`MeshedRegions`: the per-region results and their meshes put
together. In the combined mesh

* the nodes and quads of region 1 come first, then those of region 2, ...;
* block ids run on across the regions (region 2's first block follows region 1's last), so
  they stay unique, and so do the blocks of ``block_nodes``;
* every patch is named after its region, ``region2_hole1`` for the patch ``hole1`` of region
  2, whether or not the name repeats: a patch keeps its name when a region is added, and the
  name is the same in every output format (an underscore is valid in all of them);
* ``node_curve`` numbers the loops over all regions in turn (region 2's outer loop follows
  region 1's last hole).

No node is shared between regions: regions that touch (two domains of a JSON file with a
side in common) are not joined there, each keeps its own nodes and its own patch along it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from quadblock.meshing.model import QuadMesh
from quadblock.patches import patch_type_table, patch_types_of
from quadblock.progress import ProgressCallback, StageEvent
from quadblock.quality import QualityReport, mesh_quality
from quadblock.results import MeshedDomain


def region_patch_name(region: int, name: str) -> str:
    """The name patch ``name`` of region ``region`` (1-based) gets in the combined mesh.

    >>> region_patch_name(2, "hole1")
    'region2_hole1'
    """
    return f"region{region}_{name}"


def combined_mesh(meshes: Sequence[QuadMesh]) -> QuadMesh:
    """The meshes of regions 1, 2, ... as one :class:`QuadMesh` (module docstring).

    Parameters
    ----------
    meshes : sequence of QuadMesh
        One per region, in region order.

    Examples
    --------
    >>> square = QuadMesh(
    ...     [[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 1, 2, 3]], [0],
    ...     block_nodes=[[[0, 1], [3, 2]]], boundary_edges=[[0, 1], [1, 2], [2, 3], [3, 0]],
    ...     boundary_patches=[0, 0, 0, 0], patch_names=["outer"],
    ... )
    >>> both = combined_mesh([square, square.with_points(square.points + 2)])
    >>> both.quads.tolist(), both.block_ids.tolist(), both.patch_names
    ([[0, 1, 2, 3], [4, 5, 6, 7]], [0, 1], ('region1_outer', 'region2_outer'))
    """
    node_offsets = np.cumsum([0] + [m.n_points for m in meshes])
    block_offsets = np.cumsum([0] + [m.n_blocks for m in meshes])
    patch_offsets = np.cumsum([0] + [len(m.patch_names) for m in meshes])
    curves = None
    places = [
        (m.node_curve, m.node_param)
        for m in meshes
        if m.node_curve is not None and m.node_param is not None
    ]
    if len(places) == len(meshes):
        # Each region's loops follow the previous region's; interior nodes stay (-1, -1).
        loop_offsets = np.cumsum([0] + [int(c[:, 0].max(initial=-1)) + 1 for c, _ in places])
        shifted = [
            np.where(c[:, :1] >= 0, c + np.array([off, 0]), c)
            for (c, _), off in zip(places, loop_offsets, strict=False)
        ]
        curves = np.concatenate(shifted), np.concatenate([p for _, p in places])
    return QuadMesh(
        points=np.concatenate([m.points for m in meshes]),
        quads=np.concatenate([m.quads + off for m, off in zip(meshes, node_offsets, strict=False)]),
        block_ids=np.concatenate(
            [m.block_ids + off for m, off in zip(meshes, block_offsets, strict=False)]
        ),
        block_nodes=tuple(
            grid + off
            for m, off in zip(meshes, node_offsets, strict=False)
            for grid in m.block_nodes
        ),
        boundary_edges=np.concatenate(
            [m.boundary_edges + off for m, off in zip(meshes, node_offsets, strict=False)]
        ),
        boundary_patches=np.concatenate(
            [m.boundary_patches + off for m, off in zip(meshes, patch_offsets, strict=False)]
        ),
        patch_names=tuple(
            region_patch_name(k, name) for k, m in enumerate(meshes, 1) for name in m.patch_names
        ),
        # Typed region by region: each region's own loop 0 is its outer boundary.
        patch_types=tuple(str(kind) for m in meshes for kind in patch_types_of(m)),
        node_curve=None if curves is None else curves[0],
        node_param=None if curves is None else curves[1],
    )


def region_progress(
    progress: ProgressCallback | None, region: int, count: int
) -> Callable[[StageEvent], None] | None:
    """``progress`` told which region each stage works on (``region 2/3, 534 quads``)."""
    if progress is None:
        return None
    where = f"region {region}/{count}"

    def tagged(event: StageEvent) -> None:
        progress(replace(event, detail=f"{where}, {event.detail}" if event.detail else where))

    return tagged


@dataclass(frozen=True, eq=False)
class MeshedRegions:
    """The result of meshing every region of a file: what :func:`quadblock.mesh` returns for
    a file of several regions (a file of one region gives a plain ``MeshedDomain``).

    Attributes
    ----------
    regions : tuple of MeshedDomain
        Each region's own result, region 1 first: its domain, layout, mesh and quality.
    mesh : QuadMesh
        All of them in one mesh (:func:`combined_mesh`); every writer takes it.
    quality : QualityReport
        Of the combined mesh.

    There is one layout (and one domain, one singularity set) per region, so ``layout``,
    ``domain``, ``singularities`` and ``intervals`` are those of ``regions[k]``; asking this
    object for them is an ``AttributeError`` that says so.
    """

    regions: tuple[MeshedDomain, ...]
    mesh: QuadMesh
    quality: QualityReport

    @classmethod
    def of(cls, regions: Sequence[MeshedDomain]) -> MeshedRegions:
        """The combined result of the per-region results ``regions`` (region 1 first)."""
        mesh = combined_mesh([r.mesh for r in regions])
        return cls(tuple(regions), mesh, mesh_quality(mesh))

    def with_patch_types(self, patch_types) -> MeshedRegions:
        """The same result with these patch types (:func:`quadblock.patches.with_patch_types`:
        ``hole1`` sets every region's ``hole1``, ``region2_hole1`` region 2's only)."""
        regions = []
        for k, region in enumerate(self.regions, 1):
            own = dict(patch_types)
            prefix = region_patch_name(k, "")
            own.update(
                {n[len(prefix) :]: t for n, t in patch_types.items() if n.startswith(prefix)}
            )
            regions.append(region.with_patch_types(own))
        kinds = tuple(str(kind) for r in regions for kind in patch_types_of(r.mesh))
        mesh = replace(self.mesh, patch_types=kinds)
        return replace(self, regions=tuple(regions), mesh=mesh)

    def __getattr__(self, name: str):
        # Only reached for attributes the class does not have.
        if name in ("layout", "domain", "singularities", "intervals"):
            raise AttributeError(
                f"a mesh of {len(self.regions)} regions has one {name} per region: "
                f"use .regions[k].{name}"
            )
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def points(self) -> np.ndarray:
        return self.mesh.points

    @property
    def quads(self) -> np.ndarray:
        return self.mesh.quads

    @property
    def block_ids(self) -> np.ndarray:
        return self.mesh.block_ids

    @property
    def region_ids(self) -> np.ndarray:
        """``(m,) int``: the region (1-based) of each quad of the combined mesh."""
        counts = [r.mesh.n_quads for r in self.regions]
        return np.repeat(np.arange(1, len(counts) + 1), counts)

    @property
    def patches(self) -> dict:
        """Boundary patch name (``region2_hole1``) -> ``(k, 2)`` int node pairs of its edges."""
        return {
            name: self.mesh.boundary_edges[self.mesh.boundary_patches == k]
            for k, name in enumerate(self.mesh.patch_names)
        }

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x0, y0, x1, y1)`` round every region's domain."""
        boxes = np.array([r.domain.bounds for r in self.regions], dtype=float)
        return (*boxes[:, :2].min(axis=0).tolist(), *boxes[:, 2:].max(axis=0).tolist())

    @property
    def method(self) -> str:
        """The regions' methods, each once (``ma``, or ``ma, ma+fallback``)."""
        return ", ".join(dict.fromkeys(r.layout.method for r in self.regions))

    @property
    def notes(self) -> list[str]:
        """Every region's notes, each after its region (``region 2: corner 1 ...``)."""
        return [f"region {k}: {n}" for k, r in enumerate(self.regions, 1) for n in r.layout.notes]

    @property
    def seconds(self) -> dict:
        """Wall time of each stage, summed over the regions."""
        total: dict[str, float] = {}
        for r in self.regions:
            for stage, t in r.seconds.items():
                total[stage] = total.get(stage, 0.0) + t
        return total

    def singular_nodes(self) -> list[dict]:
        """Every region's irregular interior nodes, each with its ``region`` (1-based)."""
        return [
            {**node, "region": k}
            for k, r in enumerate(self.regions, 1)
            for node in r.singular_nodes()
        ]

    def report(self) -> dict:
        """The run's report: the totals, and each region's own report under ``regions``.

        The totals have the keys of a single region's report (``chi`` and ``n_r`` add up over
        disjoint regions). Each region's entry is its own report with ``region`` (1-based),
        ``first_block_id`` (its blocks are ids ``first_block_id`` to ``first_block_id +
        blocks - 1`` of the combined mesh) and ``patches`` as named in the combined mesh.
        """
        entries = []
        first_block = 0
        for k, r in enumerate(self.regions, 1):
            own = r.report()
            patches = [region_patch_name(k, name) for name in own["patches"]]
            entries.append({"region": k, **own, "first_block_id": first_block, "patches": patches})
            first_block += r.mesh.n_blocks
        return {
            "domain": [r.domain.name for r in self.regions],
            "method": self.method,
            "chi": sum(e["chi"] for e in entries),
            "n_r": sum(e["n_r"] for e in entries),
            "singularities": [
                {**s, "region": e["region"]} for e in entries for s in e["singularities"]
            ],
            "mesh_singular_nodes": self.singular_nodes(),
            "fallback": any(e["fallback"] for e in entries),
            "blocks": int(self.mesh.n_blocks),
            "points": int(self.mesh.n_points),
            "quads": int(self.mesh.n_quads),
            "patches": list(self.mesh.patch_names),
            "patch_types": patch_type_table(self.mesh),
            "quality": self.quality.summary(),
            "aspect_ratio_per_zone": [
                {**zone, "block": zone["block"] + e["first_block_id"], "region": e["region"]}
                for e in entries
                for zone in e["aspect_ratio_per_zone"]
            ],
            "seconds": self.seconds,
            "notes": self.notes,
            "regions": entries,
        }


def regions_of(result) -> tuple[MeshedDomain, ...]:
    """The per-region results of ``result``: its ``regions``, or itself for one region."""
    return result.regions if isinstance(result, MeshedRegions) else (result,)


def bounds_of(result) -> tuple[float, float, float, float]:
    """``(x0, y0, x1, y1)`` round the domain of ``result``, or round all of its regions."""
    return result.bounds if isinstance(result, MeshedRegions) else result.domain.bounds


def method_of(result) -> str:
    """The method the layout of ``result`` (or of each of its regions) came from."""
    return result.method if isinstance(result, MeshedRegions) else result.layout.method
