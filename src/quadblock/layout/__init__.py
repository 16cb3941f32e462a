"""The block layout: a planar subdivision of the domain into four-sided blocks (paper §5.2)."""

from quadblock.layout.model import (
    Block,
    BlockLayout,
    BoundaryPiece,
    LayoutEdge,
    LayoutVertex,
    SideRef,
)

__all__ = ["Block", "BlockLayout", "BoundaryPiece", "LayoutEdge", "LayoutVertex", "SideRef"]
