"""The block layout: a planar subdivision of the domain into four-sided blocks (paper §5.2)."""

from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    SideRef,
)

__all__ = [
    "Block",
    "BlockLayout",
    "BoundaryPiece",
    "LayoutEdge",
    "LayoutVertex",
    "SideRef",
    "block_layout",
    "block_layouts",
    "fallback_attempt",
]


def block_layout(domain, singularities, size: float, method: str = "ma") -> BlockLayout:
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

    Raises
    ------
    InternalError
        When not even the fallback decomposition is valid (a bug).
    """
    for layout, _ in block_layouts(domain, singularities, size, method):
        return layout
    raise AssertionError("block_layouts ends with an error, never empty")  # pragma: no cover


def block_layouts(domain, singularities, size: float, method: str = "ma", *, fallback: bool = True):
    """Every valid layout of :data:`LAYOUT_ATTEMPTS`, in turn (a generator).

    Yields ``(layout, intervals)``: the interval counts are the assignment that proved the
    layout feasible, for the mesh to use. :func:`quadblock.mesh` takes the next one when the
    mesh of a layout fails (a block whose transfinite map folds beyond repair). Each layout's
    notes say which attempt it is and why the first one failed.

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
    from quadblock.layout.build import build_layout
    from quadblock.layout.validate import validate_layout
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.partition import partition_lines
    from quadblock.partition.crossfield import BoundaryIndex

    boundary = BoundaryIndex.of(domain)
    first_error = None
    for attempt, (field, trace_size, cancel_within, snap, corner_snap) in enumerate(
        LAYOUT_ATTEMPTS
    ):
        try:
            lines, used, notes = partition_lines(
                domain,
                singularities,
                size * trace_size,
                boundary,
                cancel_within,
                snap,
                field,
                corner_snap,
            )
            if attempt:
                notes.append(
                    f"layout attempt {attempt + 1}: {field} cross field, tracing step "
                    f"x{trace_size}, +/- pairs cancelled within {cancel_within} radius, "
                    f"snapping within {snap} radius and {corner_snap} h of concave corners "
                    f"(the first attempt failed: {first_error})"
                )
            layout = build_layout(domain, lines, [s.index for s in used], method, boundary, notes)
            validate_layout(layout, used)
            # A layout whose sides admit no interval assignment (a chord that closes with a
            # twist) is no block decomposition either: try the next choices.
            intervals = assign_intervals(layout, size)
        except AttemptError as exc:
            first_error = first_error or str(exc)
            continue
        first_error = first_error or "its layout did not mesh"
        yield layout, intervals
    if not fallback:
        raise AttemptError(first_error)
    yield fallback_attempt(domain, size, method=method, reason=first_error)


def fallback_attempt(domain, size: float, *, method: str, reason: str):
    """``(layout, intervals)`` of :func:`~quadblock.layout.fallback.fallback_layout`.

    The decomposition that cannot fail: when it does, that is a bug.

    Raises
    ------
    InternalError
        When the fallback layout is not valid or admits no interval assignment.
    """
    from quadblock.errors import AttemptError, InternalError
    from quadblock.layout.fallback import fallback_layout
    from quadblock.meshing.intervals import assign_intervals

    try:
        layout = fallback_layout(domain, size, method=method, reason=reason)
        return layout, assign_intervals(layout, size)
    except AttemptError as exc:
        raise InternalError(f"the fallback decomposition failed: {exc}") from exc


#: (cross field, tracing size factor, +/- cancellation radius, snapping radius, snapping to
#: concave corners in h) tried in turn until a layout is valid: a failed layout depends most
#: on how the streamlines run, on which close +/- pairs cancel, and on whether a line passing
#: near a singularity or a corner ends there. The smooth field
#: (:mod:`quadblock.partition.harmonic`) comes first; the nearest-boundary cross is the last
#: resort (it gave the first layouts, on fewer domains).
LAYOUT_ATTEMPTS = (
    ("harmonic", 1.0, 0.75, 0.0, 0.0),
    ("harmonic", 1.0, 0.75, 0.4, 0.0),
    ("harmonic", 1.0, 0.75, 0.0, 1.5),
    ("harmonic", 0.5, 0.75, 0.0, 0.0),
    ("harmonic", 1.0, 1.5, 0.0, 0.0),
    ("harmonic", 1.0, 0.0, 0.0, 0.0),
    ("harmonic", 0.5, 0.75, 0.4, 0.0),
    ("nearest", 1.0, 0.75, 0.0, 0.0),
    ("nearest", 1.0, 0.75, 0.4, 0.0),
    ("nearest", 0.5, 0.75, 0.0, 0.0),
)
