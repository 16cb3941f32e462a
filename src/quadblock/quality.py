"""Element quality of a quad mesh: the measures of the paper's Figs 24-26 (§8).

The definitions are Verdict's (Stimpson, Ernst, Knupp, Pébay & Thompson, *The Verdict Geometric
Quality Library*, Sandia report SAND2007-1751, 2007), the ones ParaView and VTK's
``vtkMeshQuality`` compute, so that numbers can be compared with other tools:

* **scaled Jacobian**: at each corner ``k`` the cross product of the two edges that leave it,
  divided by the product of their lengths; the element's value is the minimum over its four
  corners. 1 for a rectangle, ``sin(angle)`` for a rhombus, <= 0 once a corner is reflex.
  Verdict measures the sign against the element's own mean normal, so a clockwise (inverted)
  quad scores +1 there; in 2D the normal is +z here, so a clockwise quad is negative.
* **minimum angle** (degrees): the smallest of the four corner angles, ``acos`` of the edge
  directions (unsigned, in ``[0, 180]``).
* **aspect ratio** (Verdict's ``quad_aspect_ratio``): ``max(L) * sum(L) / (4 A)`` with ``L`` the
  four edge lengths and ``A = (|e0 x e1| + |e2 x e3|) / 2``; 1 for a square.
* **signed area** by the shoelace formula; an element is *inverted* when it is not positive,
  whatever its other measures say.
* **valence** of an interior node: the number of quads around it; 4 is regular, 3 and 5 are the
  paper's negative and positive singularities (eq. 1).

Where an edge has zero length Verdict treats the quad as a triangle or returns special values
(360° for the minimum angle); here such an element scores a scaled Jacobian of 0 and a minimum
angle of 0°, so that it shows as the worst one instead of hiding behind a large angle. The
aspect ratio is infinite only for an element of zero area.

All functions take ``points (n, 2) float`` and ``quads (m, 4) int`` (counter-clockwise) and are
vectorised over the elements.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: The thresholds the paper counts elements against (§8: "larger than 0.95", "below 0.85").
GOOD_SCALED_JACOBIAN = 0.95
POOR_SCALED_JACOBIAN = 0.85


#: Quads from which the scaled Jacobian and the Winslow functional are computed by the
#: compiled loops of :mod:`quadblock.kernels` instead of numpy. numba's import and first call
#: cost about 0.6 s of CPU in a process (cached code, loaded machine), more than the whole
#: smoothing of a 10^3-quad mesh by numpy (0.3 s), so a small mesh keeps numpy, and the CLI
#: on it does not start numba at all; from some 5,000 quads numpy's passes over memory and
#: per-call overhead cost more (1 ms per Winslow evaluation at 10^3 quads, 15 ms at 2 x 10^4).
COMPILED_FROM = 5_000


def _cross(a, b) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


#: Column orders of an ``(m, 4)`` corner array: corner ``k - 1`` and ``k + 1`` at ``k``
#: (``np.roll`` does the same, at several times the cost on small meshes).
PREVIOUS_CORNER = np.array([3, 0, 1, 2])
NEXT_CORNER = np.array([1, 2, 3, 0])


def edge_vectors(points, quads) -> tuple[np.ndarray, np.ndarray]:
    """The edges ``e[:, k] = p[k + 1] - p[k]`` of each quad, as x and y components.

    Parameters
    ----------
    points : (n, 2) float
    quads : (m, 4) int

    Returns
    -------
    ex, ey : (m, 4) float
        Edge ``k`` runs from corner ``k`` to corner ``k + 1`` (mod 4).
    """
    quads = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    out = []
    for axis in (0, 1):
        # One coordinate gathered at a time, straight from the strided column (no copy of
        # all the points: a caller may pass a few quads of a large mesh).
        p = points[:, axis][quads]
        e = np.empty_like(p)
        np.subtract(p[:, 1:], p[:, :3], out=e[:, :3])
        np.subtract(p[:, 0], p[:, 3], out=e[:, 3])
        out.append(e)
    return out[0], out[1]


def corner_cross(ex: np.ndarray, ey: np.ndarray) -> np.ndarray:
    """The Jacobian ``e[k - 1] x e[k]`` at each corner from :func:`edge_vectors`: ``(m, 4)``.

    The one place the corner Jacobian is written: :func:`corner_jacobians`,
    :func:`scaled_jacobian` and the Winslow functional of
    :mod:`~quadblock.meshing.untangle` all take it from here.
    """
    px, py = ex[:, PREVIOUS_CORNER], ey[:, PREVIOUS_CORNER]
    return px * ey - py * ex


def corner_jacobians(points, quads) -> np.ndarray:
    """The Jacobian at each corner: ``(e[k-1]) x (e[k])``, ``(m, 4)`` float.

    Corner ``k`` sits between the edge arriving from corner ``k - 1`` and the one leaving to
    corner ``k + 1``; a counter-clockwise convex quad has all four positive.
    """
    return corner_cross(*edge_vectors(points, quads))


def _corner_edges(points, quads) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`edge_vectors` ``ex, ey``, their lengths, and at each corner the product of the
    lengths of its two edges (a fresh array: the callers divide by it in place)."""
    ex, ey = edge_vectors(points, quads)
    length = np.hypot(ex, ey)
    product = length[:, PREVIOUS_CORNER]
    product *= length
    return ex, ey, length, product


def scaled_jacobian(points, quads) -> np.ndarray:
    """Minimum over the corners of the corner Jacobian over its two edge lengths.

    Parameters
    ----------
    points : (n, 2) float
    quads : (m, 4) int

    Returns
    -------
    (m,) float
        In ``[-1, 1]``; 1 for a rectangle. 0 where an edge has zero length.

    Examples
    --------
    >>> pts = np.array([[0, 0], [2, 0], [2, 1], [0, 1.0]])
    >>> scaled_jacobian(pts, [[0, 1, 2, 3]]).tolist(), scaled_jacobian(pts, [[0, 3, 2, 1]]).tolist()
    ([1.0], [-1.0])
    """
    if len(quads) >= COMPILED_FROM:
        from quadblock.kernels import as_mesh_arrays, scaled_jacobian_kernel

        return scaled_jacobian_kernel(*as_mesh_arrays(points, quads))
    ex, ey, length, denom = _corner_edges(points, quads)
    jac = corner_cross(ex, ey)
    degenerate = (length <= np.finfo(float).tiny).any(axis=1)
    denom[denom <= 0] = 1.0
    jac /= denom
    value = jac.min(axis=1)
    value[degenerate] = 0.0
    return value


def _corner_cosines(points, quads) -> np.ndarray:
    """``cos`` of the angle at each corner, ``(m, 4)``; 1 (an angle of 0) where an edge is 0."""
    ex, ey, _, denom = _corner_edges(points, quads)
    dot = ex[:, PREVIOUS_CORNER] * ex
    dot += ey[:, PREVIOUS_CORNER] * ey
    degenerate = denom <= 0
    denom[degenerate] = 1.0
    cosine = np.negative(dot, out=dot)
    cosine /= denom
    cosine[degenerate] = 1.0
    return np.clip(cosine, -1.0, 1.0, out=cosine)


def corner_angles(points, quads) -> np.ndarray:
    """The angle (degrees, in ``[0, 180]``) at each corner: ``(m, 4)`` float."""
    return np.degrees(np.arccos(_corner_cosines(points, quads)))


def min_angle(points, quads) -> np.ndarray:
    """The smallest corner angle of each quad, degrees: ``(m,)`` float (90 for a rectangle)."""
    # arccos decreases: the smallest angle is that of the largest cosine, one arccos per quad.
    return np.degrees(np.arccos(_corner_cosines(points, quads).max(axis=1)))


def aspect_ratio(points, quads) -> np.ndarray:
    """Verdict's quad aspect ratio ``max(L) sum(L) / (2 (|e0 x e1| + |e2 x e3|))``.

    Parameters
    ----------
    points : (n, 2) float
    quads : (m, 4) int

    Returns
    -------
    (m,) float
        1 for a square, 2.5 for a 4 x 1 rectangle; infinite for a zero-area element.

    Examples
    --------
    >>> aspect_ratio(np.array([[0, 0], [4, 0], [4, 1], [0, 1.0]]), [[0, 1, 2, 3]]).tolist()
    [2.5]
    """
    ex, ey = edge_vectors(points, quads)
    length = np.hypot(ex, ey)
    denom = np.abs(ex[:, 0] * ey[:, 1] - ey[:, 0] * ex[:, 1])
    denom += np.abs(ex[:, 2] * ey[:, 3] - ey[:, 2] * ex[:, 3])
    numer = 0.5 * length.max(axis=1) * length.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(denom > np.finfo(float).tiny, numer / np.where(denom > 0, denom, 1), np.inf)


def signed_area(points, quads) -> np.ndarray:
    """Shoelace area of each quad, positive when counter-clockwise: ``(m,)`` float."""
    if len(quads) >= COMPILED_FROM:
        from quadblock.kernels import as_mesh_arrays, signed_area_kernel

        return signed_area_kernel(*as_mesh_arrays(points, quads))
    p = np.asarray(points, dtype=float)[np.asarray(quads, dtype=np.int64)]
    return 0.5 * _cross(p, np.roll(p, -1, axis=1)).sum(axis=1)


def node_valence(quads, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Quads around each node, and which nodes are interior.

    A node is on the boundary when it ends an edge that only one quad has.

    Parameters
    ----------
    quads : (m, 4) int
    n_points : int

    Returns
    -------
    valence : (n_points,) int
    interior : (n_points,) bool
    """
    quads = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    valence = np.bincount(quads.ravel(), minlength=n_points)
    if len(quads) >= COMPILED_FROM:
        from quadblock.kernels import boundary_nodes_kernel

        # The sort of all edge keys below took 0.4 s at 10^6 quads; this is one pass.
        on_boundary = boundary_nodes_kernel(np.ascontiguousarray(quads), int(n_points))
        return valence, (valence > 0) & ~on_boundary
    edges = np.stack([quads, np.roll(quads, -1, axis=1)], axis=2).reshape(-1, 2)
    edges = np.sort(edges, axis=1)
    # One integer key per edge: np.unique on rows (axis=0) is some 20 times slower.
    keys, counts = np.unique(edges[:, 0] * np.int64(n_points) + edges[:, 1], return_counts=True)
    single = keys[counts == 1]
    on_boundary = np.zeros(n_points, dtype=bool)
    on_boundary[single // n_points] = True
    on_boundary[single % n_points] = True
    return valence, (valence > 0) & ~on_boundary


@dataclass(frozen=True, eq=False)
class QualityReport:
    """Per-element measures of a mesh and the statistics the paper reports (§8).

    Attributes
    ----------
    scaled_jacobian : (m,) float
    min_angle : (m,) float
        Degrees.
    aspect_ratio : (m,) float
    signed_area : (m,) float
    valence : (n,) int
        Quads around each node.
    interior : (n,) bool
        Nodes not on the boundary (the ones whose valence tells a singularity).
    """

    scaled_jacobian: np.ndarray
    min_angle: np.ndarray
    aspect_ratio: np.ndarray
    signed_area: np.ndarray
    valence: np.ndarray
    interior: np.ndarray

    def __post_init__(self):
        dtypes = (float, float, float, float, np.int64, bool)
        names = ("scaled_jacobian", "min_angle", "aspect_ratio", "signed_area", "valence")
        for name, dtype in zip((*names, "interior"), dtypes, strict=True):
            arr = np.array(getattr(self, name), dtype=dtype)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_elements(self) -> int:
        return len(self.scaled_jacobian)

    @property
    def inverted(self) -> np.ndarray:
        """``(m,) bool``: elements whose signed area is not positive."""
        return self.signed_area <= 0.0

    @property
    def non_convex(self) -> np.ndarray:
        """``(m,) bool``: positive area but a corner Jacobian <= 0 (a reflex or flat corner)."""
        return (self.signed_area > 0.0) & (self.scaled_jacobian <= 0.0)

    @cached_property
    def valence_histogram(self) -> dict[int, int]:
        """Interior nodes per valence, e.g. ``{3: 2, 4: 310, 5: 1}``."""
        values, counts = np.unique(self.valence[self.interior], return_counts=True)
        return {int(v): int(c) for v, c in zip(values, counts, strict=True)}

    def measures(self) -> dict[str, np.ndarray]:
        """The per-element arrays by name (what writers put in cell data)."""
        return {
            "scaled_jacobian": self.scaled_jacobian,
            "min_angle": self.min_angle,
            "aspect_ratio": self.aspect_ratio,
            "signed_area": self.signed_area,
        }

    def summary(self) -> dict:
        """Min/avg/max of each measure, the paper's percentages, inverted count, valences.

        Every value is a plain ``int`` or ``float`` (NaN for an empty mesh), ready for JSON.
        """
        m = self.n_elements

        def stats(name: str, values: np.ndarray) -> dict[str, float]:
            if m == 0:
                return {f"{name}_{k}": float("nan") for k in ("min", "avg", "max")}
            return {
                f"{name}_min": float(values.min()),
                f"{name}_avg": float(values.mean()),
                f"{name}_max": float(values.max()),
            }

        def percent(mask: np.ndarray) -> float:
            return float(100.0 * mask.sum() / m) if m else float("nan")

        sj = self.scaled_jacobian
        return {
            "elements": m,
            **stats("scaled_jacobian", sj),
            "scaled_jacobian_pct_above_0.95": percent(sj > GOOD_SCALED_JACOBIAN),
            "scaled_jacobian_pct_below_0.85": percent(sj < POOR_SCALED_JACOBIAN),
            **stats("min_angle", self.min_angle),
            **stats("aspect_ratio", self.aspect_ratio),
            "inverted": int(self.inverted.sum()),
            "non_convex": int(self.non_convex.sum()),
            "interior_nodes": int(self.interior.sum()),
            "valence": self.valence_histogram,
        }


def quad_quality(points, quads) -> QualityReport:
    """Every measure of the quads ``quads`` ((m, 4) int) over ``points`` ((n, 2) float)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    quads = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    valence, interior = node_valence(quads, len(points))
    if len(quads) >= COMPILED_FROM:
        from quadblock.kernels import as_mesh_arrays, quad_measures_kernel

        # One pass for the four measures: at 10^6 quads the numpy forms took 4 s in all.
        sj, angle, aspect, area = quad_measures_kernel(*as_mesh_arrays(points, quads))
        return QualityReport(sj, angle, aspect, area, valence, interior)
    return QualityReport(
        scaled_jacobian=scaled_jacobian(points, quads),
        min_angle=min_angle(points, quads),
        aspect_ratio=aspect_ratio(points, quads),
        signed_area=signed_area(points, quads),
        valence=valence,
        interior=interior,
    )


def mesh_quality(mesh) -> QualityReport:
    """The :class:`QualityReport` of a :class:`~quadblock.meshing.model.QuadMesh`."""
    return quad_quality(mesh.points, mesh.quads)
