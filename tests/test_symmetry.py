"""Symmetric inputs must give symmetric meshes (issue: good blocks, symmetry).

For each mirror-symmetric canonical or example domain and each method, the mesh's node set
mirrored about the symmetry axis must be the node set again, within 1e-3 of the diagonal
(smoothing moves nodes by round-off-sized amounts differently on the two sides).

The shapes whose layouts are not symmetric today are in :data:`ASYMMETRIC`, edited by hand
with the error measured: they must stay listed only while they are asymmetric (a fixed one
fails here until it is taken out), so that the list shows what is left to do.
"""

from __future__ import annotations

import math
import warnings
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import quadblock
from canonical import (
    ANNULUS,
    DISC,
    HEXAGON,
    L_SHAPE,
    PENTAGON,
    PLATE_WITH_HOLE,
    SQUARE,
    THIN_TRIANGLE,
    TRIANGLE,
)
from quadblock.errors import QuadblockWarning
from quadblock.readers.json_format import domains_from_dict
from quadblock.writers.json_format import domains_to_dict

EXAMPLES = Path(__file__).parent.parent / "examples"
#: Largest distance, over the nodes, from a mirrored node to the nearest node (/ diagonal).
TOLERANCE = 1e-3


def _plate(*holes: dict) -> dict:
    return {"outer": [[0, 0], [4, 0], [4, 2], [0, 2]], "holes": list(holes)}


#: The issue's two mirror-symmetric plates whose layouts were not symmetric: a diamond hole
#: (a square turned 45 deg) and two equal holes side by side.
DIAMOND_HOLE_PLATE = _plate([[2, 0.5], [1.5, 1], [2, 1.5], [2.5, 1]])
TWO_HOLES_PLATE = _plate(
    {"curves": [{"type": "circle", "center": [1.2, 1.0], "radius": 0.4, "ccw": False}]},
    {"curves": [{"type": "circle", "center": [2.8, 1.0], "radius": 0.4, "ccw": False}]},
)


def _from_dict(data: dict):
    (domain,) = domains_from_dict(data)
    return domain


def _example(name: str):
    def read():
        with warnings.catch_warnings():
            # The SVG plate's outlines have a stroke: a warning of the reader, not of this test.
            warnings.simplefilter("ignore", QuadblockWarning)
            return quadblock.read(EXAMPLES / name)[0]

    return read


#: (shape, axis through the bounding-box centre as a direction).
SYMMETRIC = {
    "square": (SQUARE.domain, (0.0, 1.0)),
    "pentagon": (PENTAGON.domain, (0.0, 1.0)),
    "triangle": (TRIANGLE.domain, (0.0, 1.0)),
    "disc": (DISC.domain, (1.0, 0.0)),
    "l_shape": (L_SHAPE.domain, (1.0, 1.0)),
    "thin_triangle": (THIN_TRIANGLE.domain, (1.0, 0.0)),
    "plate_with_hole": (PLATE_WITH_HOLE.domain, (0.0, 1.0)),
    "hexagon": (HEXAGON.domain, (0.0, 1.0)),
    "annulus": (ANNULUS.domain, (1.0, 0.0)),
    "fig27_plate": (_example("fig27_plate_with_hole.json"), (0.0, 1.0)),
    "diamond_hole_plate": (lambda: _from_dict(DIAMOND_HOLE_PLATE), (0.0, 1.0)),
    "two_holes_plate": (lambda: _from_dict(TWO_HOLES_PLATE), (0.0, 1.0)),
}
#: (shape, method) whose meshes are not mirror-symmetric today, with the error measured at
#: 0ca7b2e (h = diagonal / 40). Edited by hand.
ASYMMETRIC: dict[tuple[str, str], str] = {}


def mirror_error(points: np.ndarray, centre: np.ndarray, axis) -> float:
    """Largest distance from a node mirrored about the axis to the nearest node."""
    d = np.asarray(axis, float) / np.hypot(*axis)
    p = points - centre
    mirrored = 2 * np.outer(p @ d, d) - p + centre
    return float(cKDTree(points).query(mirrored)[0].max())


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize("name", sorted(SYMMETRIC))
def test_symmetric_input_gives_a_symmetric_mesh(name, method):
    make, axis = SYMMETRIC[name]
    domain = make()
    x0, y0, x1, y1 = domain.bounds
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    result = quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 40)
    error = mirror_error(result.points, centre, axis) / domain.tolerance.diagonal
    if (name, method) in ASYMMETRIC:
        assert error > TOLERANCE, f"{name} by {method} is symmetric now: take it out of ASYMMETRIC"
    else:
        assert error <= TOLERANCE, f"{name} by {method}: mirror error {error:.3g} of the diagonal"


#: Every mirror-symmetric example (``quadblock.read`` of ``examples/``) and the issue's two
#: plates, with the axes (through the bounding-box centre) each is symmetric about.
MIRRORED = {
    "fig27_plate": (_example("fig27_plate_with_hole.json"), ("vertical", "horizontal")),
    "plate_with_hole_svg": (_example("plate_with_hole.svg"), ("vertical", "horizontal")),
    "naca0012_channel": (_example("naca0012_channel.json"), ("horizontal",)),
    "naca0012_dat": (_example("naca0012.dat"), ("horizontal",)),
    "diamond_hole_plate": (lambda: _from_dict(DIAMOND_HOLE_PLATE), ("vertical", "horizontal")),
    "two_holes_plate": (lambda: _from_dict(TWO_HOLES_PLATE), ("vertical", "horizontal")),
}
_CHAOS = "the smoothing, on the same layout"
#: (shape, axis, method) whose mirrored input does not give the mirrored mesh, with what was
#: measured at 2a49f4f (h = diagonal / 40). Edited by hand, as ASYMMETRIC. Where the layouts
#: agree, the interior optimisation's 60 L-BFGS iterations tell the two apart: it is chaotic
#: (on the disc, 1e-10 of the diagonal at its start moved its result by 1.8e-3), so nodes
#: differ by a few hundredths of h and the minimum scaled Jacobian, at one quad, by up to 0.04.
MIRROR_ASYMMETRIC = {
    ("diamond_hole_plate", "vertical", "ma"): f"min SJ 0.848 / 0.858, nodes 0.020 h: {_CHAOS}",
    ("diamond_hole_plate", "horizontal", "ma"): f"min SJ 0.848 / 0.857, nodes 0.024 h: {_CHAOS}",
    ("diamond_hole_plate", "vertical", "offset"): (
        f"min SJ 0.852 / 0.845, nodes 0.027 h: {_CHAOS}"
    ),
    ("diamond_hole_plate", "horizontal", "offset"): (
        "nodes 0.80 h: the centroid of the corners of each type-3 +1 (step 12, by the "
        "diamond's left and right corners) is on the mirror line y = 1 but outside the step's "
        "ring, and of the ring's two nearest points, mirror images, rounding takes y = 1.0234"
    ),
}
#: Mirrored nodes of the one mesh within this fraction of h of the other mesh's nodes.
NODE_TOLERANCE = 0.04
#: Equal quality: the minimum scaled Jacobians and the shares above 0.95 within half a
#: percent. Nodes a few hundredths of h apart change a quad's scaled Jacobian by up to about
#: 0.01, and the quads that near 0.95 fall either side of it (the Fig. 27 plate: 0.27 %).
MIN_SJ_TOLERANCE = 5e-3
SHARE_TOLERANCE = 5e-3


def _mirror_point(p, axis: str, centre) -> list[float]:
    x, y = p
    return [2 * centre[0] - x, y] if axis == "vertical" else [x, 2 * centre[1] - y]


def _mirror_curve(curve: dict, axis: str, centre) -> dict:
    """A curve of the JSON schema reflected in the axis (the reader orients the loops)."""
    out = dict(curve)
    if "points" in curve:
        out["points"] = [_mirror_point(p, axis, centre) for p in curve["points"]]
    if "center" in curve:
        out["center"] = _mirror_point(curve["center"], axis, centre)
    for key in ("start_deg", "end_deg"):
        if key in curve:
            a = curve[key]
            out[key] = 180.0 - a if axis == "vertical" else -a
    if "sweep_deg" in curve:
        out["sweep_deg"] = -curve["sweep_deg"]
    if "ccw" in curve:
        out["ccw"] = not curve["ccw"]
    known = {"type", "name", "points", "center", "radius", "start_deg", "end_deg", "ccw"}
    known |= {"sweep_deg", "degree", "knots", "weights"}
    assert set(curve) <= known, f"no mirror for {curve['type']}: {sorted(set(curve) - known)}"
    return out


def mirrored(domain, axis: str):
    """``domain`` reflected in the ``"vertical"`` or ``"horizontal"`` line through its centre."""
    data = domains_to_dict([domain])
    centre = domain.center.tolist()
    for entry in data["domains"]:
        for key in ("outer", "holes"):
            loops = [entry[key]] if key == "outer" else entry.get(key, [])
            for loop in loops:
                loop["curves"] = [_mirror_curve(c, axis, centre) for c in loop["curves"]]
    return _from_dict(data)


@cache
def _meshed(name: str, axis: str | None, method: str):
    domain = MIRRORED[name][0]()
    if axis is not None:
        domain = mirrored(domain, axis)
    return domain, quadblock.mesh(domain, method=method, size=domain.tolerance.diagonal / 40)


def _blocks(result) -> np.ndarray:
    """``(area, centroid x, centroid y, perimeter)`` of every block, from its mesh's quads."""
    p = result.points[result.quads]
    x, y = p[..., 0], p[..., 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum(axis=1)
    cx, cy = ((x + xn) * cross).sum(axis=1) / 6, ((y + yn) * cross).sum(axis=1) / 6
    ids = result.block_ids
    total = np.bincount(ids, area)
    # A block's sides: the edges of its quads that no other quad of it shares.
    quads = result.quads
    edges = np.sort(np.stack([quads, np.roll(quads, -1, axis=1)], axis=2), axis=2).reshape(-1, 2)
    owner = np.repeat(ids, 4)
    _, inverse, count = np.unique(
        np.column_stack([owner, edges]), axis=0, return_inverse=True, return_counts=True
    )
    side = count[inverse.ravel()] == 1
    length = np.hypot(*(result.points[edges[:, 0]] - result.points[edges[:, 1]]).T)
    perimeter = np.bincount(owner[side], length[side], minlength=len(total))
    return np.column_stack(
        [total, np.bincount(ids, cx) / total, np.bincount(ids, cy) / total, perimeter]
    )


def _share(result) -> float:
    return float(np.mean(result.quality.scaled_jacobian > 0.95))


MIRROR_CASES = [(name, axis) for name, (_, axes) in MIRRORED.items() for axis in axes]


@pytest.mark.parametrize("method", ["ma", "offset"])
@pytest.mark.parametrize(("name", "axis"), MIRROR_CASES)
def test_mirrored_input_gives_the_mirrored_mesh(name, axis, method):
    domain, result = _meshed(name, None, method)
    _, image = _meshed(name, axis, method)
    h = domain.tolerance.diagonal / 40
    centre = domain.center
    blocks, image_blocks = _blocks(result), _blocks(image)
    blocks[:, 1:3] = [_mirror_point(c, axis, centre) for c in blocks[:, 1:3]]
    gap, match = cKDTree(image_blocks[:, 1:3]).query(blocks[:, 1:3])
    # Same area up to sides moved by the nodes' tolerance.
    area_error = float((np.abs(blocks[:, 0] - image_blocks[match, 0]) / (blocks[:, 3] * h)).max())
    points = np.array([_mirror_point(p, axis, centre) for p in result.points])
    node_error = float(cKDTree(image.points).query(points)[0].max()) / h
    mirror = (
        len(blocks) == len(image_blocks)
        and len(set(match.tolist())) == len(blocks)
        and float(gap.max()) <= NODE_TOLERANCE * h
        and area_error <= NODE_TOLERANCE
        and len(points) == len(image.points)
        and node_error <= NODE_TOLERANCE
        and abs(_share(result) - _share(image)) <= SHARE_TOLERANCE
        and math.isclose(
            result.quality.scaled_jacobian.min(),
            image.quality.scaled_jacobian.min(),
            abs_tol=MIN_SJ_TOLERANCE,
        )
    )
    what = (
        f"{name} in the {axis} axis by {method}: {len(blocks)} / {len(image_blocks)} blocks, "
        f"block areas off by {area_error:.2g} h x perimeter, nodes by {node_error:.3g} h, "
        f"share above 0.95 {_share(result):.4f} / {_share(image):.4f}, min SJ "
        f"{result.quality.scaled_jacobian.min():.4f} / {image.quality.scaled_jacobian.min():.4f}"
    )
    if (name, axis, method) in MIRROR_ASYMMETRIC:
        assert not mirror, f"{what}: it is mirrored now, take it out of MIRROR_ASYMMETRIC"
    else:
        assert mirror, what
