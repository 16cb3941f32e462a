"""Write ``examples/bracket.dxf``: an L-shaped mounting bracket, as a draughtsman draws it.

The outline (layer ``outline``) is LINEs and ARCs: a 100 x 25 base with a 30 x 35 upright at
its left end, the outer top corners of base and upright rounded by R10 fillets (arcs tangent to
both lines), and the sharp concave corner where the upright meets the base. Two bolt holes of
diameter 12 (layer ``holes``) are CIRCLEs.

Corners of the outline: (0, 0), (100, 0) and (0, 60) are convex 90° corners (one element
each, eq. 3), (30, 25) is the concave 270° corner (three elements); the fillets join smoothly
and the round holes have no corners. With two holes chi = -1, so eq. (1) gives
N_R = (1 + 1 + 1 - 1) - 4 (-1) = 6.

Run ``python examples/make_bracket_dxf.py`` to regenerate the file next to this script.
"""

from __future__ import annotations

from pathlib import Path

import ezdxf

FILLET = 10.0
HOLE_RADIUS = 6.0


def make_bracket(path: Path) -> None:
    """Draw the bracket into a new DXF file at ``path``."""
    doc = ezdxf.new("R2010", setup=True)
    doc.header["$INSUNITS"] = 4  # millimetres
    doc.layers.add("outline", color=7)
    doc.layers.add("holes", color=1)
    doc.layers.add("notes", color=3)
    msp = doc.modelspace()
    outline = {"layer": "outline"}

    # Counter-clockwise round the part; each fillet's centre is FILLET inside its corner.
    msp.add_line((0, 0), (100, 0), dxfattribs=outline)
    msp.add_line((100, 0), (100, 25 - FILLET), dxfattribs=outline)
    msp.add_arc((100 - FILLET, 25 - FILLET), FILLET, 0, 90, dxfattribs=outline)
    msp.add_line((100 - FILLET, 25), (30, 25), dxfattribs=outline)
    msp.add_line((30, 25), (30, 60 - FILLET), dxfattribs=outline)
    msp.add_arc((30 - FILLET, 60 - FILLET), FILLET, 0, 90, dxfattribs=outline)
    msp.add_line((30 - FILLET, 60), (0, 60), dxfattribs=outline)
    msp.add_line((0, 60), (0, 0), dxfattribs=outline)

    msp.add_circle((70, 12.5), HOLE_RADIUS, dxfattribs={"layer": "holes"})
    msp.add_circle((15, 45), HOLE_RADIUS, dxfattribs={"layer": "holes"})

    # Annotation an engineer would add; the reader ignores it.
    notes = {"layer": "notes"}
    msp.add_text("BRACKET, 6 mm PLATE", height=3.5, dxfattribs=notes).set_placement((40, 40))
    msp.add_linear_dim(base=(50, -10), p1=(0, 0), p2=(100, 0), dxfattribs=notes).render()
    doc.saveas(path)


if __name__ == "__main__":
    make_bracket(Path(__file__).with_name("bracket.dxf"))
