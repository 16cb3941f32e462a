"""The block layout as JSON (schema in ``docs/layout-format.md``), for other tools to read."""

from __future__ import annotations

from quadblock.layout.measures import layout_measures
from quadblock.layout.model import BlockLayout

FORMAT_NAME = "quadblock-layout"
FORMAT_VERSION = 1


def layout_to_dict(layout: BlockLayout, intervals=None) -> dict:
    """The layout as plain JSON-ready data.

    Parameters
    ----------
    layout : BlockLayout
    intervals : (n_edges,) int, optional
        Elements along each edge; when given, the data also has ``"intervals"`` and the
        layout's ``"measures"`` (:func:`~quadblock.layout.measures.layout_measures`).
    """
    data = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "method": layout.method,
        "chi": layout.domain.chi,
        "n_r": layout.domain.n_r,
        "n_blocks": len(layout.blocks),
        "vertices": [
            {"id": k, "x": v.point[0], "y": v.point[1], "kind": v.kind, "index": v.index, "n": v.n}
            for k, v in enumerate(layout.vertices)
        ],
        "edges": [
            {
                "id": k,
                "start": e.start,
                "end": e.end,
                "points": e.points.tolist(),
                "boundary": [
                    {"loop": p.loop, "curve": p.curve, "t0": p.t0, "t1": p.t1} for p in e.boundary
                ],
                "patch": e.patch,
            }
            for k, e in enumerate(layout.edges)
        ],
        "blocks": [
            {
                "id": b,
                "corners": layout.block_corners(b),
                "sides": [
                    [{"edge": ref.edge, "forward": ref.forward} for ref in side]
                    for side in block.sides
                ],
            }
            for b, block in enumerate(layout.blocks)
        ],
        "notes": list(layout.notes),
    }
    if intervals is not None:
        data["intervals"] = [int(c) for c in intervals]
        data["measures"] = layout_measures(layout, intervals).to_dict()
    return data
