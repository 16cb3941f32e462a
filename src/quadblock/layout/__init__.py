"""The block layout: a planar subdivision of the domain into four-sided blocks (paper §5.2)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    SideRef,
)

__all__ = [
    "LAYOUT_ATTEMPTS",
    "Block",
    "BlockLayout",
    "BoundaryPiece",
    "IntervalAssignment",
    "LayoutAttempt",
    "LayoutEdge",
    "LayoutVertex",
    "SideRef",
    "block_layout",
    "block_layouts",
    "fallback_attempt",
    "layout_attempt",
]

#: How the edges of a layout get their interval counts, ``(layout, size) -> (n_edges,) int``,
#: raising AttemptError when the side equalities admit none: the proof that a layout is a
#: block decomposition. The meshing's :func:`~quadblock.meshing.intervals.assign_intervals`,
#: passed in by the pipeline above (the layout is below the meshing and does not import it).
IntervalAssignment = Callable[[BlockLayout, float], np.ndarray]


def block_layout(
    domain,
    singularities,
    size: float,
    method: str = "ma",
    *,
    assign: IntervalAssignment,
) -> BlockLayout:
    """The validated block layout of ``domain`` cut by the partition lines of ``singularities``.

    Parameters
    ----------
    domain : Domain
    singularities : sequence of Singularity
        Each with ``point``, ``index`` (+1 valence 5, -1 valence 3) and ``radii``.
    size : float
        Target element size h.
    method : str
        Recorded in the layout (``"ma"``, ``"offset"``).
    assign : IntervalAssignment
        The interval assignment that proves a layout feasible.

    Raises
    ------
    InternalError
        When not even the fallback decomposition is valid (a bug).
    """
    for layout, *_ in block_layouts(domain, singularities, size, method, assign=assign):
        return layout
    raise AssertionError("block_layouts ends with an error, never empty")  # pragma: no cover


def block_layouts(
    domain,
    singularities,
    size: float,
    method: str = "ma",
    *,
    assign: IntervalAssignment,
    fallback: bool = True,
):
    """Every valid layout of :data:`LAYOUT_ATTEMPTS`, in turn (a generator).

    Yields ``(layout, intervals, attempt)``: the interval counts are the assignment (by
    ``assign``, an :data:`IntervalAssignment`) that proved the layout feasible, for the mesh
    to use, and ``attempt`` the :class:`LayoutAttempt` that made it (None for the fallback).
    :func:`quadblock.mesh` takes the next one when the mesh of a layout fails (a block whose
    transfinite map folds beyond repair). Each layout's notes say which attempt it is and why
    the first one failed.

    After the last attempt comes the fallback decomposition
    (:mod:`quadblock.layout.fallback`), unless ``fallback`` is False.

    Raises
    ------
    AttemptError
        With ``fallback=False``, after the last attempt, with the first attempt's error.
    InternalError
        When the fallback decomposition fails (a bug).
    """
    from quadblock.errors import AttemptError
    from quadblock.partition.crossfield import BoundaryIndex

    boundary = BoundaryIndex.of(domain)
    first_error = ""
    for number, attempt in enumerate(LAYOUT_ATTEMPTS, 1):
        try:
            layout, intervals = layout_attempt(
                domain,
                singularities,
                size,
                method,
                attempt,
                assign=assign,
                boundary=boundary,
            )
        except AttemptError as exc:
            first_error = first_error or str(exc)
            continue
        if number > 1:
            note = f"layout attempt {number}: {attempt} (the first attempt failed: {first_error})"
            layout = replace(layout, notes=(*layout.notes, note))
        first_error = first_error or "its layout did not mesh"
        yield layout, intervals, attempt
    if not fallback:
        raise AttemptError(first_error)
    fallback_of = fallback_attempt(domain, size, method=method, reason=first_error, assign=assign)
    yield (*fallback_of, None)


def layout_attempt(
    domain,
    singularities,
    size: float,
    method: str,
    attempt: LayoutAttempt,
    *,
    assign: IntervalAssignment,
    boundary=None,
):
    """``(layout, intervals)`` of one set of tracing choices, validated and feasible.

    ``intervals`` are ``assign(layout, size)``.

    Raises
    ------
    AttemptError
        When these choices give no valid layout (a face without four corners, a chord that
        does not close, ...).
    """
    from quadblock.layout.build import build_layout
    from quadblock.layout.validate import validate_layout
    from quadblock.partition import partition_lines
    from quadblock.partition.crossfield import BoundaryIndex

    boundary = boundary or BoundaryIndex.of(domain)
    lines, used, notes = partition_lines(
        domain,
        singularities,
        size * attempt.trace_size,
        boundary,
        attempt.cancel_within,
        attempt.snap,
        attempt.field,
        attempt.corner_snap,
        join_near_misses=attempt.join_near_misses,
    )
    layout = build_layout(domain, lines, [s.index for s in used], method, boundary, notes)
    validate_layout(layout, used)
    # A layout whose sides admit no interval assignment (a chord that closes with a twist) is
    # no block decomposition either: the caller tries the next choices.
    return layout, assign(layout, size)


def fallback_attempt(domain, size: float, *, method: str, reason: str, assign: IntervalAssignment):
    """``(layout, intervals)`` of :func:`~quadblock.layout.fallback.fallback_layout`, the
    intervals by ``assign``.

    The decomposition that cannot fail: when it does, that is a bug.

    Raises
    ------
    InternalError
        When the fallback layout is not valid or admits no interval assignment.
    """
    from quadblock.errors import AttemptError, InternalError
    from quadblock.layout.fallback import fallback_layout

    try:
        layout = fallback_layout(domain, size, method=method, reason=reason)
        return layout, assign(layout, size)
    except AttemptError as exc:
        raise InternalError(f"the fallback decomposition failed: {exc}") from exc


@dataclass(frozen=True)
class LayoutAttempt:
    """One set of tracing choices of the partition (:func:`quadblock.partition.partition_lines`).

    A failed layout depends most on how the streamlines run, on which close +/- pairs cancel,
    and on whether a line passing near a singularity or a corner ends there.

    Attributes
    ----------
    field : {"harmonic", "nearest"}
        The smooth field (:mod:`quadblock.partition.harmonic`) or the paper's nearest-boundary
        cross (:mod:`quadblock.partition.crossfield`).
    trace_size : float
        Tracing step, in element sizes.
    cancel_within : float
        A +1 and a -1 closer than this fraction of their distance to the boundary cancel.
    snap : float
        A line passing within this fraction of a singularity's radius ends there.
    corner_snap : float
        A line passing within this many h of a concave corner, along its arm, ends there.
    join_near_misses : bool
        Two lines that each pass the other's source (one separatrix traced from both ends)
        are joined into one line (:data:`quadblock.tolerance.NEAR_MISS_RELATIVE`).
    """

    field: str = "harmonic"
    trace_size: float = 1.0
    cancel_within: float = 0.75
    snap: float = 0.0
    corner_snap: float = 0.0
    join_near_misses: bool = True

    def __str__(self) -> str:
        return (
            f"{self.field} cross field, tracing step x{self.trace_size}, +/- pairs cancelled "
            f"within {self.cancel_within} radius, snapping within {self.snap} radius and "
            f"{self.corner_snap} h of concave corners"
            + ("" if self.join_near_misses else ", near misses not joined")
        )


#: The tracing choices tried in turn until a layout is valid. The smooth field comes first;
#: the nearest-boundary cross is the last resort before the fallback decomposition (it gave the
#: first layouts, on fewer domains). The second is the first without joining near misses: a
#: pair of lines that pass each other's sources is one separatrix more often than not (issue
#: 11's plate+circle seeds), but not always (part_bracket.dxf by the offsets).
LAYOUT_ATTEMPTS = (
    LayoutAttempt(),
    LayoutAttempt(join_near_misses=False),
    LayoutAttempt(snap=0.4),
    LayoutAttempt(corner_snap=1.5),
    LayoutAttempt(trace_size=0.5),
    LayoutAttempt(cancel_within=1.5),
    LayoutAttempt(cancel_within=0.0),
    LayoutAttempt(trace_size=0.5, snap=0.4),
    LayoutAttempt(field="nearest"),
    LayoutAttempt(field="nearest", snap=0.4),
    LayoutAttempt(field="nearest", trace_size=0.5),
)
