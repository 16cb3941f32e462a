"""Partition lines and the block layout they cut (paper §5.2 for the MA method, §6.2 offset).

Both methods meet here: a :class:`~quadblock.singularities.SingularitySet` (positions, indices
and the directions of the medial radii or offset curves at each singularity) goes in, a
validated :class:`~quadblock.layout.BlockLayout` comes out.
"""

from __future__ import annotations

import math

import numpy as np

from quadblock.geometry.domain import Domain
from quadblock.layout.build import build_layout
from quadblock.layout.model import BlockLayout
from quadblock.layout.validate import validate_layout
from quadblock.partition.crossfield import BoundaryIndex
from quadblock.partition.trace import (
    END_BOUNDARY,
    SOURCE_BOUNDARY,
    SOURCE_CORNER,
    SOURCE_SINGULARITY,
    Source,
    corner_arms,
    singularity_arms,
    trace_partition_lines,
)

#: Cuts added from a hole that no partition line reaches (an O-grid around it).
CUTS_PER_FREE_HOLE = 4


def _sources(domain: Domain, singularities, boundary: BoundaryIndex) -> list[Source]:
    sources = []
    for k, s in enumerate(singularities):
        arms = singularity_arms(s.point, s.index, s.radii, boundary)
        sources.append(Source(SOURCE_SINGULARITY, k, tuple(s.point), tuple(map(tuple, arms))))
    for ci, corner in enumerate(domain.corners):
        if corner.n >= 3:
            arms = corner_arms(domain, ci)
            sources.append(Source(SOURCE_CORNER, ci, corner.point, tuple(map(tuple, arms))))
    return sources


def _cuts_for_free_loops(domain: Domain, lines, boundary: BoundaryIndex) -> list[Source]:
    """Cuts from every hole that no line touches and that has no corner (a circle hole).

    Such a loop would leave a face that is not simply connected; four cuts along the inward
    normal at its extreme points make the usual O-grid around it.
    """
    touched = {
        int(boundary.curve_of[line.end.ref][0]) for line in lines if line.end.kind == END_BOUNDARY
    }
    touched |= {c.loop for c in domain.corners}
    cuts = []
    for li in range(1, len(domain.loops)):
        # Only holes: cuts from them reach the outer loop too.
        if li in touched:
            continue
        on_loop = np.flatnonzero(boundary.curve_of[:, 0] == li)
        mids = boundary.segments[on_loop].mean(axis=1)
        centre = mids.mean(axis=0)
        for k in range(CUTS_PER_FREE_HOLE):
            a = 2 * math.pi * k / CUTS_PER_FREE_HOLE
            direction = np.array([math.cos(a), math.sin(a)])
            seg = on_loop[int(np.argmax((mids - centre) @ direction))]
            p0, p1 = boundary.segments[seg]
            tangent = (p1 - p0) / np.hypot(*(p1 - p0))
            inward = np.array([-tangent[1], tangent[0]])  # the domain is on the left
            point = 0.5 * (p0 + p1)
            cuts.append(
                Source(
                    SOURCE_BOUNDARY, int(seg), (float(point[0]), float(point[1])), (tuple(inward),)
                )
            )
    return cuts


def partition(domain: Domain, singularities, size: float, method: str = "ma") -> BlockLayout:
    """Trace the partition lines of ``singularities`` and return the validated layout.

    Parameters
    ----------
    domain : Domain
    singularities : sequence of Singularity
        Each with ``point``, ``index`` (+1 valence 5, -1 valence 3) and ``radii``.
    size : float
        Target element size h (the tracing step is a fraction of it).
    method : str
        Recorded in the layout.
    """
    boundary = BoundaryIndex.of(domain)
    sources = _sources(domain, singularities, boundary)
    lines = trace_partition_lines(domain, sources, size, boundary) if sources else []
    notes = []
    cuts = _cuts_for_free_loops(domain, lines, boundary)
    if cuts:
        notes.append(f"{len(cuts)} cuts added from loops no partition line reached")
        sources = sources + cuts
        lines = trace_partition_lines(domain, sources, size, boundary)
    layout = build_layout(domain, lines, [s.index for s in singularities], method, boundary, notes)
    validate_layout(layout, singularities)
    return layout
