"""From a block layout to a smoothed, validated quad mesh (paper §7), with stage timings.

intervals (integer program) -> transfinite blocks (Winslow-untangled where they fold) ->
smoothing (boundary evened out, interior optimised: :mod:`~quadblock.meshing.smooth`) ->
validation
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from quadblock.layout.model import BlockLayout
from quadblock.meshing.intervals import (
    assign_intervals,
    field_minimum,
    field_targets,
    layer_counts,
)
from quadblock.meshing.model import QuadMesh
from quadblock.meshing.smooth import (
    DEFAULT_ITERATIONS,
    GRADED_SIZE_KEPT,
    check_method,
    field_spacing,
    smoothed,
    uniform_spacing,
)
from quadblock.meshing.transfinite import transfinite_mesh, vertex_nodes
from quadblock.meshing.untangle import untangled
from quadblock.meshing.validate import validate_mesh
from quadblock.progress import ProgressCallback, stage
from quadblock.sizing import SizeField


@dataclass(frozen=True)
class MeshTimings:
    """Wall-clock seconds spent in each stage of :func:`mesh_layout`."""

    intervals: float
    transfinite: float
    smoothing: float
    validation: float

    @property
    def total(self) -> float:
        return self.intervals + self.transfinite + self.smoothing + self.validation


@dataclass(frozen=True, eq=False)
class MeshResult:
    """What :func:`mesh_layout` returns.

    Attributes
    ----------
    mesh : QuadMesh
    intervals : (n_edges,) int
        The interval count of each layout edge.
    timings : MeshTimings
    """

    mesh: QuadMesh
    intervals: np.ndarray
    timings: MeshTimings


def layout_singularities(layout: BlockLayout, mesh: QuadMesh) -> list[tuple[float, float, int]]:
    """``(x, y, index)`` of the layout's singular vertices at their nodes' place in ``mesh``.

    ``mesh`` must come from :func:`transfinite_mesh` of ``layout`` (smoothed or not: smoothing
    keeps node ids).
    """
    nodes = vertex_nodes(layout)
    out = []
    for v, vertex in enumerate(layout.vertices):
        if vertex.kind == "singularity" and nodes[v] >= 0:
            x, y = mesh.points[nodes[v]]
            out.append((float(x), float(y), int(vertex.index)))
    return out


def _band_nodes(layout: BlockLayout, mesh: QuadMesh) -> np.ndarray | None:
    """The nodes of the bands of boundary layers, which the smoothing keeps: ``(n,)`` bool."""
    if not layout.layers:
        return None
    held = np.zeros(mesh.n_points, dtype=bool)
    for band in layout.layers:
        for b in band.blocks:
            held[mesh.block_nodes[b]] = True
    return held


def mesh_layout(
    layout: BlockLayout,
    size: float,
    smooth: str = "laplace",
    *,
    iterations: int = DEFAULT_ITERATIONS,
    validate: bool = True,
    intervals=None,
    progress: ProgressCallback | None = None,
    field: SizeField | None = None,
) -> MeshResult:
    """Mesh ``layout`` with elements of size about ``size`` (paper §7).

    Parameters
    ----------
    layout : BlockLayout
    size : float
        Target element size ``h``.
    smooth : {"none", "laplace"}
        Smoothing method (:data:`~quadblock.meshing.smooth.SMOOTHING_METHODS`).
    iterations : int
        L-BFGS iterations of the smoothing's interior optimisation.
    validate : bool
        Run :func:`~quadblock.meshing.validate.validate_mesh` on the result (with the layout's
        singular vertices); its time is 0 when skipped.
    intervals : (n_edges,) int, optional
        The interval counts when they are known already (:func:`quadblock.layout.block_layouts`
        assigns them to prove a layout feasible); otherwise they are assigned here.
    progress : callable, optional
        Told when the "smoothing" stage starts and ends (:mod:`quadblock.progress`).
    field : SizeField, optional
        Sizes over the domain (:mod:`quadblock.sizing`): the interval targets are its
        integrals along the edges, the edges are graded by it, and the smoothing spreads the
        boundary nodes by it. Default (or a uniform field): ``size`` everywhere.

    Returns
    -------
    MeshResult
        The mesh, the interval counts and the seconds per stage.

    Raises
    ------
    OptionError
        For a bad ``size`` or ``smooth``.
    InternalError
        When the layout admits no interval assignment, or the mesh fails validation.
    """
    check_method(smooth)
    t0 = time.perf_counter()
    # The field when it grades the mesh, else None.
    graded = field if field is not None and not field.uniform else None
    counts = _interval_counts(layout, size, graded=graded, intervals=intervals)
    t1 = time.perf_counter()
    # A block whose transfinite interpolation folds gets the Winslow grid of its sides instead:
    # the smoothing never lowers the worst quad, so it would not unfold it. Part of the
    # transfinite stage (the block meshes); folded blocks are rare, the check is one pass.
    mesh = untangled(transfinite_mesh(layout, counts, field=graded))
    t2 = time.perf_counter()
    with stage(progress, "smoothing", f"{mesh.n_quads} quads"):
        mesh = _smoothed(mesh, layout, graded=graded, smooth=smooth, iterations=iterations)
    t3 = time.perf_counter()
    if validate:
        validate_mesh(mesh, layout.domain, layout_singularities(layout, mesh), size=size)
    t4 = time.perf_counter()
    return MeshResult(mesh, counts, MeshTimings(t1 - t0, t2 - t1, t3 - t2, t4 - t3))


def _interval_counts(
    layout: BlockLayout, size: float, *, graded: SizeField | None, intervals
) -> np.ndarray:
    """The interval counts of :func:`mesh_layout`: ``intervals`` when they fit, else assigned
    anew, to the ``graded`` field where there is one: ``(n_edges,) int``."""
    if graded is not None:
        # Counts proved for a uniform size do not fit the field; the equalities are the same.
        targets = field_targets(layout, graded)
        fewest = field_minimum(layout, graded, targets)
        exact = layer_counts(layout) if layout.layers else None
        return assign_intervals(layout, size, targets=targets, fewest=fewest, exact=exact)
    if layout.layers:  # the counts across the bands are fixed: the rest's do not fit them
        return assign_intervals(layout, size, exact=layer_counts(layout))
    return assign_intervals(layout, size) if intervals is None else intervals


def _smoothed(
    mesh: QuadMesh,
    layout: BlockLayout,
    *,
    graded: SizeField | None,
    smooth: str,
    iterations: int,
) -> QuadMesh:
    """The smoothing of :func:`mesh_layout`: it spreads the boundary by the ``graded`` field
    and keeps each quad's size near the graded patch's; the bands of layers are kept."""
    spacing = field_spacing(layout.domain, graded) if graded is not None else uniform_spacing
    kept = GRADED_SIZE_KEPT if graded is not None else None
    return smoothed(
        mesh,
        layout.domain,
        iterations=iterations,
        method=smooth,
        spacing=spacing,
        size_kept=kept,
        held=_band_nodes(layout, mesh),
    )
