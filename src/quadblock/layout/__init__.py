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
    InternalError
        When no valid layout results; the message says where.
    """
    from quadblock.layout.build import build_layout
    from quadblock.layout.validate import validate_layout
    from quadblock.partition import partition_lines
    from quadblock.partition.crossfield import BoundaryIndex

    boundary = BoundaryIndex.of(domain)
    lines, used, notes = partition_lines(domain, singularities, size, boundary)
    layout = build_layout(domain, lines, [s.index for s in used], method, boundary, notes)
    validate_layout(layout, used)
    return layout
