"""Areas of the regions in geometry files, found without quadblock's readers (issue 13: every
file that reads is checked against an independent flattening within 1e-3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely


def dxf_area(path: Path, layers=None) -> float:
    """The drawing's region as ezdxf flattens its entities and shapely builds the area."""
    import ezdxf
    from ezdxf import path as ezpath

    doc = ezdxf.readfile(path)
    lines = []
    for entity in doc.modelspace():
        if layers is not None and entity.dxf.layer not in layers:
            continue
        try:
            if entity.dxftype() == "HATCH":
                paths = list(ezpath.from_hatch(entity))
            else:
                paths = [ezpath.make_path(entity)]
        except TypeError:
            continue
        for p in paths:
            points = [(v.x, v.y) for v in p.flattening(1e-5)]
            if len(points) >= 2:
                lines.append(shapely.LineString(points))
    return shapely.build_area(shapely.union_all(lines, grid_size=1e-9)).area


def svg_evenodd_area(path: Path, samples: int = 4000) -> float:
    """The area that the even-odd rule paints: svgelements samples each subpath of each
    filled shape into a ring, and shapely takes the symmetric difference of all the rings
    (for rings that nest without crossing, as glyphs and plates do, the non-zero rule with
    counter-wound holes paints the same), in the units of the root's viewBox."""
    import svgelements

    document = svgelements.SVG.parse(str(path))
    region = shapely.Polygon()
    for element in document.elements():
        if not isinstance(element, svgelements.Shape) or element.fill in (None, "none"):
            continue
        shape = svgelements.Path(element)
        shape.reify()
        for sub in shape.as_subpaths():
            sub = svgelements.Path(sub)
            if sub.length() == 0:
                continue
            points = np.asarray(sub.npoint(np.linspace(0, 1, samples)), float)
            region = region.symmetric_difference(shapely.Polygon(points).buffer(0))
    # svgelements paints in the viewport's pixels; the file's numbers are the viewBox's.
    box = document.viewbox
    per_pixel = 1.0 if box is None else box.width * box.height / (document.width * document.height)
    return region.area * per_pixel
