"""quadblock: automatic quadrilateral multiblock decomposition of 2D domains.

Implements Sun, Armstrong, Robinson & Papadimitrakis, "Quadrilateral multiblock decomposition
via auxiliary subdivision", J. Comput. Des. Eng. 8(3), 2021.

>>> import quadblock
>>> from quadblock.readers.json_format import domains_from_dict
>>> (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
>>> square.chi, square.n_r, [c.n for c in square.corners]
(1, 0, [1, 1, 1, 1])
>>> result = quadblock.mesh(square, method="ma", size=0.1)
>>> result.quads.shape, result.quality.summary()["inverted"]
((100, 4), 0)
>>> quadblock.mesh(square, size=0)
Traceback (most recent call last):
...
quadblock.errors.OptionError: size must be a positive number, not 0
"""

from quadblock import errors
from quadblock.batching import batch
from quadblock.geometry.build import build_domain, domains_from_loops
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import Corner, Domain, Loop
from quadblock.io import write
from quadblock.layers import LayerSpec
from quadblock.meshing.extrude import Extrusion, Wedge
from quadblock.options import MAX_ELEMENTS
from quadblock.pipeline import MeshedDomain, decompose, mesh
from quadblock.progress import StageEvent
from quadblock.readers import read
from quadblock.regions import MeshedRegions
from quadblock.writers.json_format import write_json

__version__ = "0.1.0"

__all__ = [
    "MAX_ELEMENTS",
    "BSplineCurve",
    "BezierCurve",
    "CircularArc",
    "Corner",
    "Domain",
    "EllipticalArc",
    "Extrusion",
    "LayerSpec",
    "LineSegment",
    "Loop",
    "MeshedDomain",
    "MeshedRegions",
    "StageEvent",
    "Wedge",
    "__version__",
    "batch",
    "build_domain",
    "decompose",
    "domains_from_loops",
    "errors",
    "mesh",
    "read",
    "write",
    "write_json",
]
