"""Partition lines from singularities and concave corners (paper §5.2 MA method, §6.2 offset).

Both methods meet here: singularities (positions, indices and the directions of the medial
radii or offset curves at each) go in, partition lines come out; :mod:`quadblock.layout` cuts
the domain along them into blocks.
"""

from __future__ import annotations

import math

import numpy as np

from quadblock.geometry.domain import Domain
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


#: Same-sign singularities closer than this fraction of h are moved apart (see _spread).
SPREAD_BELOW = 0.5
#: ... to this fraction of their distance to the boundary.
SPREAD_TO = 0.35


#: A +1 and a -1 closer than this fraction of their distance to the boundary cancel.
CANCEL_WITHIN = 0.75


def _cancel_pairs(
    singularities, boundary: BoundaryIndex, within: float = CANCEL_WITHIN
) -> tuple[list, int]:
    """Remove pairs of a +1 and a -1 that sit close together, nearest pairs first.

    The paper merges a positive and a negative singularity found in one small auxiliary
    region (§3); near-circular outlines give such pairs in neighbouring tracks too, a fraction
    of the local radius apart. Each pair adds two vertices, and its lines run side by side;
    cancelling it keeps eq. (1) (the indices sum to N_R all the same) and a cleaner layout.
    """
    remaining = list(singularities)
    cancelled = 0
    while True:
        best = None
        for i, a in enumerate(remaining):
            for j in range(i + 1, len(remaining)):
                b = remaining[j]
                if a.index + b.index != 0:
                    continue
                gap = math.dist(a.point, b.point)
                radius = float(boundary.distance([a.point, b.point]).min())
                ratio = gap / max(radius, 1e-300)
                if ratio < within and (best is None or ratio < best[0]):
                    best = (ratio, i, j)
        if best is None:
            return remaining, cancelled
        _, i, j = best
        remaining = [s for k, s in enumerate(remaining) if k not in (i, j)]
        cancelled += 1


def _spread(singularities, size: float, boundary: BoundaryIndex):
    """Move apart same-sign singularities that sit almost on top of each other.

    A track or medial vertex with |N| = 2 gives two singularities at nearly one point; their
    partition lines would run side by side and make sliver blocks (the degenerate blocks of
    Fig. 29b). Moving the two apart along the line joining them, to a fair fraction of their
    distance to the boundary, gives two proper valence-5 (or -3) vertices joined by one side.
    """
    from dataclasses import replace

    moved = list(singularities)
    for i in range(len(moved)):
        for j in range(i + 1, len(moved)):
            a, b = moved[i], moved[j]
            if a.index != b.index:
                continue
            pa, pb = np.asarray(a.point, float), np.asarray(b.point, float)
            gap = float(np.hypot(*(pb - pa)))
            if gap >= SPREAD_BELOW * size:
                continue
            centre = 0.5 * (pa + pb)
            u = (pb - pa) / gap if gap > 0 else np.array([1.0, 0.0])
            half = 0.5 * max(SPREAD_TO * float(boundary.distance([centre])[0]), gap)
            moved[i] = replace(a, point=tuple(map(float, centre - half * u)))
            moved[j] = replace(b, point=tuple(map(float, centre + half * u)))
    return moved


def _sources(domain: Domain, singularities, boundary: BoundaryIndex, field=None) -> list[Source]:
    sources = []
    for k, s in enumerate(singularities):
        if field is not None:
            # The smooth field's own separatrices: a line that left along anything else
            # would turn at once to follow the field.
            arms = field.separatrices(k)
        else:
            feet = not getattr(s, "source", "").startswith("offset")
            arms = singularity_arms(s.point, s.index, s.radii, boundary, radii_reach_boundary=feet)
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
        centre = boundary.segments[on_loop].mean(axis=(0, 1))
        for k in range(CUTS_PER_FREE_HOLE):
            a = 2 * math.pi * k / CUTS_PER_FREE_HOLE
            seg, point, inward = _support(boundary.segments[on_loop], centre, a)
            cuts.append(
                Source(
                    SOURCE_BOUNDARY,
                    int(on_loop[seg]),
                    (float(point[0]), float(point[1])),
                    (tuple(inward),),
                )
            )
    return cuts


def _support(segments: np.ndarray, centre: np.ndarray, angle: float):
    """The point of a closed chain of ``segments`` ((m, 2, 2), in order) farthest along ``angle``.

    That is a vertex, or the midpoint of a segment facing that way: the same point as the
    mirror image's, whatever the sampling (the midpoint of the farthest segment sat half a
    segment off a circle's axis). Returns the segment it is on, the point and the inward
    normal there (at a vertex, the mean of its two segments').
    """
    direction = np.array([math.cos(angle), math.sin(angle)])
    starts = segments[:, 0]
    reach = (starts - centre) @ direction
    top = float(reach.max())
    # Round-off apart is a tie: the segment between two such vertices faces the direction.
    tied = reach >= top - 1e-9 * max(float(np.ptp(reach)), 1e-300)
    k = int(np.argmax(reach))
    tangents = segments[:, 1] - segments[:, 0]
    tangents = tangents / np.hypot(tangents[:, 0], tangents[:, 1])[:, None]
    inwards = np.column_stack([-tangents[:, 1], tangents[:, 0]])  # the domain is on the left
    m = len(segments)
    if tied[(k + 1) % m] or tied[k - 1]:
        seg = k if tied[(k + 1) % m] else (k - 1) % m
        return seg, segments[seg].mean(axis=0), inwards[seg]
    inward = inwards[k] + inwards[k - 1]
    return k, starts[k], inward / np.hypot(*inward)


def partition_lines(
    domain: Domain,
    singularities,
    size: float,
    boundary: BoundaryIndex,
    cancel_within: float = CANCEL_WITHIN,
    snap_relative: float = 0.0,
    field: str = "harmonic",
    corner_snap: float = 0.0,
    *,
    join_near_misses: bool = True,
):
    """Trace the partition lines of ``singularities`` and of the concave corners (§5.2).

    Parameters
    ----------
    domain : Domain
    singularities : sequence of Singularity
        Each with ``point``, ``index`` (+1 valence 5, -1 valence 3) and ``radii``.
    size : float
        Target element size h (the tracing step is a fraction of it).
    boundary : BoundaryIndex
    cancel_within : float
        A +1 and a -1 closer than this fraction of their distance to the boundary cancel.
    snap_relative : float
        Lines end at a source they pass within this fraction of its boundary distance.
    field : str
        ``"harmonic"``: the smooth cross field with exactly these singularities
        (:mod:`.harmonic`); ``"nearest"``: the nearest-boundary cross (:mod:`.crossfield`),
        which jumps across the medial axis.
    corner_snap : float
        Lines end at a concave corner they pass within this many h along its arm (Fig. 29c:
        two corners' arms that would run side by side become one line).
    join_near_misses : bool
        Two lines that each pass the other's source, a separatrix traced from both ends, are
        joined into one (:func:`quadblock.partition.trace.trace_partition_lines`).

    Returns
    -------
    lines : list of PartitionLine
    singularities : list of Singularity
        The ones the lines start from, after cancelling close +/- pairs and spreading
        coincident ones (:func:`_cancel_pairs`, :func:`_spread`).
    notes : list of str
        What had to be done on this domain.
    """
    notes = []
    singularities, cancelled = _cancel_pairs(singularities, boundary, cancel_within)
    if cancelled:
        notes.append(f"{cancelled} pair(s) of a +1 and a -1 singularity close together cancelled")
    singularities = _spread(singularities, size, boundary)
    cross = None
    if field == "harmonic":
        from quadblock.partition.harmonic import HarmonicCrossField

        cross = HarmonicCrossField.of(domain, singularities, size)
    elif field != "nearest":
        raise ValueError(f"unknown cross field {field!r}")
    sources = _sources(domain, singularities, boundary, cross)
    options = {"join_near_misses": join_near_misses}
    lines = (
        trace_partition_lines(
            domain, sources, size, boundary, snap_relative, cross, corner_snap, **options
        )
        if sources
        else []
    )
    cuts = _cuts_for_free_loops(domain, lines, boundary)
    if cuts:
        notes.append(f"{len(cuts)} cuts added from holes no partition line reached")
        sources = sources + cuts
        lines = trace_partition_lines(
            domain, sources, size, boundary, snap_relative, cross, corner_snap, **options
        )
    return lines, singularities, notes
