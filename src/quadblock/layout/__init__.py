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
    UnsupportedGeometryError
        For a corner under 45 deg (0 elements by eq. 3).
    InternalError
        When no valid layout results; the message says where.
    """
    from quadblock.errors import InternalError, UnsupportedGeometryError, format_point
    from quadblock.layout.build import build_layout
    from quadblock.layout.validate import validate_layout
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.partition import partition_lines
    from quadblock.partition.crossfield import BoundaryIndex

    for corner in domain.corners:
        if corner.n == 0:
            raise UnsupportedGeometryError(
                f"the corner at {format_point(corner.point)} has an interior angle of "
                f"{corner.angle_deg:.1f} deg, under 45 deg: eq. (3) gives it 0 elements, which "
                "no block layout here respects yet (round or cut the tip)"
            )

    boundary = BoundaryIndex.of(domain)
    first_error = None
    for attempt, (trace_size, cancel_within, snap) in enumerate(LAYOUT_ATTEMPTS):
        try:
            lines, used, notes = partition_lines(
                domain, singularities, size * trace_size, boundary, cancel_within, snap
            )
            if attempt:
                notes.append(
                    f"layout attempt {attempt + 1}: tracing step x{trace_size}, +/- pairs "
                    f"cancelled within {cancel_within} radius, snapping within {snap} radius"
                    f" (the first attempt failed: {first_error})"
                )
            layout = build_layout(domain, lines, [s.index for s in used], method, boundary, notes)
            validate_layout(layout, used)
            # A layout whose sides admit no interval assignment (a chord that closes with a
            # twist) is no block decomposition either: try the next choices.
            assign_intervals(layout, size)
            return layout
        except InternalError as exc:
            first_error = first_error or str(exc)
    raise InternalError(first_error)


#: (tracing size factor, +/- cancellation radius, snapping radius) tried in turn until a
#: layout is valid: a failed layout depends most on how the streamlines run, on which close
#: +/- pairs cancel, and on whether a line passing near a singularity ends there.
LAYOUT_ATTEMPTS = (
    (1.0, 0.75, 0.0),
    (1.0, 0.75, 0.4),
    (0.5, 0.75, 0.0),
    (1.0, 1.5, 0.0),
    (1.0, 0.75, 0.7),
    (1.0, 1.5, 0.4),
    (1.0, 1.5, 0.7),
    (0.5, 0.75, 0.7),
    (1.0, 0.0, 0.0),
)
