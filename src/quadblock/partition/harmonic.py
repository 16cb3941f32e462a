"""A smooth boundary-aligned cross field with the located singularities and no others.

The partition lines of §5.2 and §6.2 are streamlines of a cross field; a block layout comes
out of the motorcycle graph of those lines only when the field is smooth between the
singularities the method located (the faces are then four-sided by construction, as in the
cross-field methods of Fogg et al. 2015 and Viertel & Osting 2019 that the paper compares
with). The nearest-boundary cross of :mod:`.crossfield` jumps across the medial axis by any
angle; this one does not.

Crosses are angles ``theta`` modulo pi/2. Written as

    theta(x) = sum_i a_i arg(x - s_i) + sum_j b_j arg(x - c_j) + u(x)

with ``a_i = -index_i / 4`` (a valence-5 node turns the cross by -pi/2 round it), ``c_j`` a
point inside hole ``j`` and ``b_j`` the quarter-turns the cross makes along that hole, the
field has exactly the prescribed singularities when ``u`` is harmonic and single-valued. Its
boundary values follow from alignment: the cross is the tangent's, and at a corner of angle
alpha with n elements it turns by ``n pi/2 - alpha`` (no turn at all when alpha = n pi/2).
Around the outer loop these values close up exactly when the indices add up to N_R (eq. 1);
the code checks it. ``u`` is found by P1 finite elements on a Delaunay triangulation of the
domain (scipy), with the shift of each hole's values by whole quarter-turns chosen to make the
field's Dirichlet energy least.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadblock.errors import AttemptError
from quadblock.geometry.domain import Domain

QUARTER = math.pi / 2

#: Triangulation spacing as a fraction of the domain's diagonal (bounds of the FEM grid).
FIELD_SPACING_MIN = 1 / 160
FIELD_SPACING_MAX = 1 / 80


@dataclass(frozen=True)
class _BoundarySamples:
    points: np.ndarray  # (m, 2) per loop, concatenated
    tangent_angle: np.ndarray  # (m,)
    loop: np.ndarray  # (m,) loop index
    quarter_turns: np.ndarray  # (m,) 2 - n at a corner sample, else 0
    loop_slices: tuple[slice, ...]
    corner: np.ndarray  # (m,) bool: a corner sample


def _sample_boundary(domain: Domain, spacing: float) -> _BoundarySamples:
    corners = {(c.loop, c.curve): c for c in domain.corners}
    pts, ang, owner, turn, slices, at_corner = [], [], [], [], [], []
    start = 0
    for li, loop in enumerate(domain.loops):
        count = 0
        for ci, curve in enumerate(loop.curves):
            pieces = max(2, math.ceil(curve.length / spacing))
            s = np.linspace(0.0, curve.length, pieces + 1)[:-1]
            t = curve.param_at_length(s)
            p = np.atleast_2d(curve.point(t))
            d = np.array(np.atleast_2d(curve.tangent(t)), dtype=float)
            # A Bézier with a repeated end control point has no derivative there: its
            # start tangent is the limit.
            d[0] = curve.start_tangent
            pts.append(p)
            ang.append(np.arctan2(d[:, 1], d[:, 0]))
            owner.append(np.full(len(p), li))
            quarter_turns = np.zeros(len(p))
            corner = corners.get((li, ci))
            if corner is not None:
                quarter_turns[0] = 2 - corner.n
            turn.append(quarter_turns)
            at_corner.append((np.arange(len(p)) == 0) & (corner is not None))
            count += len(p)
        slices.append(slice(start, start + count))
        start += count
    return _BoundarySamples(
        np.concatenate(pts),
        np.concatenate(ang),
        np.concatenate(owner),
        np.concatenate(turn),
        tuple(slices),
        np.concatenate(at_corner),
    )


def _hole_centres(domain: Domain) -> np.ndarray:
    """A point inside each hole (its representative point: inside even if not convex)."""
    from shapely.geometry import Polygon

    centres = []
    for hole in domain.holes:
        ring = Polygon(hole.sample(domain.tolerance.sample))
        p = ring.representative_point()
        centres.append((p.x, p.y))
    return np.array(centres, dtype=float).reshape(-1, 2)


def _stiffness(points: np.ndarray, triangles: np.ndarray):
    """P1 stiffness matrix (cotangent weights) and per-triangle gradients of the hat functions."""
    from scipy.sparse import coo_matrix

    p = points[triangles]  # (t, 3, 2)
    e = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    area2 = e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0]
    # grad phi_k = rot90(e_k) / (2 A), e_k the edge opposite vertex k.
    grads = np.stack([-e[..., 1], e[..., 0]], axis=-1) / area2[:, None, None]
    local = np.einsum("tkd,tld->tkl", grads, grads) * (0.5 * area2)[:, None, None]
    rows = np.repeat(triangles, 3, axis=1).ravel()
    cols = np.tile(triangles, (1, 3)).ravel()
    n = len(points)
    return coo_matrix((local.ravel(), (rows, cols)), shape=(n, n)).tocsr(), grads, 0.5 * area2


def _singular_part(points: np.ndarray, centres: np.ndarray, coeff: np.ndarray) -> np.ndarray:
    """``sum_i coeff_i arg(x - c_i)`` at ``points`` (one branch: it jumps by quarter-turns)."""
    if not len(centres):
        return np.zeros(len(points))
    rel = points[:, None, :] - centres[None, :, :]
    return (np.arctan2(rel[..., 1], rel[..., 0]) * coeff[None, :]).sum(axis=1)


def _cross_turns(samples: _BoundarySamples, sl: slice) -> tuple[np.ndarray, float]:
    """The boundary cross's turn from each sample of a loop to the next, and its first shift.

    A corner sample takes the mean of the crosses on its two sides, not the outgoing one's:
    half of the step into it moves to the step out of it, so that a mirror image (which
    swaps the two sides) gets the mirror field. The float is what the loop's first sample,
    when it is a corner, takes off its outgoing side's cross.
    """
    turn = np.angle(
        np.exp(1j * (np.roll(samples.tangent_angle[sl], -1) - samples.tangent_angle[sl]))
    )
    turn -= np.roll(samples.quarter_turns[sl], -1) * QUARTER
    half = np.where(np.roll(samples.corner[sl], -1), 0.5 * turn, 0.0)
    return turn - half + np.roll(half, 1), float(half[-1])


def _boundary_values(samples: _BoundarySamples, sing_points, sing_coeff, holes):
    """The hole windings and the boundary values of ``u``, checked to close up (eq. 1).

    ``u = theta - singular part``, continued along each loop. Along a smooth curve theta
    follows the tangent; at a corner the tangent turns by pi - alpha and the cross by (2 - n)
    quarter-turns less (n pi/2 - alpha). The singular part changes by the angle each boundary
    chord subtends at its centres, exactly, however close a singularity is to the boundary.

    Returns ``centres`` and ``coeff`` of the whole singular part (singularities, then one
    centre per hole) and the value of ``u`` at every boundary sample.
    """

    def steps(sl, centres, coeff):
        p = samples.points[sl]
        q = np.roll(p, -1, axis=0)
        turn = _cross_turns(samples, sl)[0]
        if len(centres):
            a = p[:, None, :] - centres[None, :, :]
            b = q[:, None, :] - centres[None, :, :]
            cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
            dot = (a * b).sum(axis=2)
            turn -= (np.arctan2(cross, dot) * coeff[None, :]).sum(axis=1)
        return turn

    hole_coeff = np.zeros(len(holes))
    for j, sl in enumerate(samples.loop_slices[1:]):
        # Hole loops run clockwise: arg(x - c_j) falls by 2 pi along them.
        hole_coeff[j] = -float(steps(sl, sing_points, sing_coeff).sum()) / (2 * math.pi)
    centres = np.vstack([sing_points, holes])
    coeff = np.concatenate([sing_coeff, hole_coeff])
    values = np.empty(len(samples.points))
    for li, sl in enumerate(samples.loop_slices):
        increments = steps(sl, centres, coeff)
        mismatch = float(increments.sum())
        if abs(mismatch) > 0.05:
            what = "the outer loop" if li == 0 else f"hole {li}"
            raise AttemptError(
                f"cross field: the singularities' indices do not close the field along "
                f"{what} (off by {mismatch / QUARTER:+.2f} quarter-turns)"
            )
        first = sl.start
        start_value = (
            samples.tangent_angle[first]
            - _singular_part(samples.points[first : first + 1], centres, coeff)[0]
            - _cross_turns(samples, sl)[1]
        )
        values[sl] = start_value + np.concatenate([[0.0], np.cumsum(increments[:-1])])
    return centres, coeff, values


def _triangulation(samples: _BoundarySamples, spacing: float):
    """Boundary samples plus a triangular lattice kept clear of the boundary, triangulated.

    A Delaunay triangulation (scipy) of the points, keeping the triangles whose centre is in
    the sampled domain, each counter-clockwise. Returns ``points`` (boundary samples first)
    and ``triangles``.
    """
    import shapely
    from scipy.spatial import Delaunay, cKDTree
    from shapely.geometry import Polygon

    polygon = Polygon(
        samples.points[samples.loop_slices[0]],
        [samples.points[sl] for sl in samples.loop_slices[1:]],
    )
    x0, y0, x1, y1 = polygon.bounds
    row = spacing * math.sqrt(3) / 2
    # Centred on the bounding box, with a lattice point at its centre: a domain mirror-
    # symmetric about either axis through that centre gets a mirror-symmetric lattice (one
    # from the box's corner left the triangle's mesh 0.0058 of the diagonal off its mirror).
    ni = math.ceil((x1 - x0) / (2 * spacing)) + 1
    nj = math.ceil((y1 - y0) / (2 * row))
    gi, gj = np.meshgrid(np.arange(-ni, ni + 1), np.arange(-nj, nj + 1))
    gx = (x0 + x1) / 2 + (gi + (gj % 2) / 2) * spacing
    gy = (y0 + y1) / 2 + gj * row
    lattice = np.column_stack([gx.ravel(), gy.ravel()])
    lattice = lattice[shapely.contains_xy(polygon, lattice[:, 0], lattice[:, 1])]
    gap, _ = cKDTree(samples.points).query(lattice)
    lattice = lattice[gap > 0.6 * spacing]
    points = np.vstack([samples.points, lattice])
    for _ in range(COCIRCULAR_PASSES):
        delaunay = Delaunay(points)
        triangles = delaunay.simplices
        p = points[triangles]
        cent = p.mean(axis=1)
        area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (
            p[:, 1, 1] - p[:, 0, 1]
        ) * (p[:, 2, 0] - p[:, 0, 0])
        keep = shapely.contains_xy(polygon, cent[:, 0], cent[:, 1]) & (
            np.abs(area2) > 1e-8 * spacing**2
        )
        centres = _cocircular_centres(points, triangles, delaunay.neighbors, keep)
        if not len(centres):
            break
        points = np.vstack([points, centres])
    triangles = triangles[keep]
    flip = area2[keep] < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    return points, triangles


#: Rounds of splitting cocircular triangle pairs (:func:`_cocircular_centres`); one does it
#: on every shape measured, the second is a margin for the points the first adds.
COCIRCULAR_PASSES = 3
#: Four points whose incircle determinant is under this fraction of their spread to the
#: fourth power are cocircular (round-off of mirrored coordinates is some 1e-16).
COCIRCULAR = 1e-9


def _cocircular_centres(points, triangles, neighbors, keep) -> np.ndarray:
    """The centroids of the pairs of kept triangles whose four corners lie on one circle.

    Delaunay's choice of diagonal in such a quad (an isosceles trapezoid between two mirrored
    boundary samples on each side, where a thin part of the domain holds no lattice point) is
    arbitrary, so the mirror image of a domain got another triangulation and another field
    (the thin triangle's 20-deg tip: separatrices 2.4 deg off its axis). A point at the
    quad's centroid, which a mirror maps to its own image, takes the choice away.
    ``(k, 2)`` float.
    """
    t, k = np.nonzero(neighbors >= 0)
    other = neighbors[t, k]
    pair = keep[t] & keep[other] & (t < other)
    t, k, other = t[pair], k[pair], other[pair]
    mask = np.ones((len(t), 3), bool)
    mask[np.arange(len(t)), k] = False
    edge = triangles[t][mask].reshape(-1, 2)
    # The shared edge's two corners are in both triangles: what is left is the fourth point.
    opposite = triangles[other].sum(axis=1) - edge.sum(axis=1)
    quad = points[np.column_stack([triangles[t, k], edge, opposite])]  # (q, 4, 2)
    # The incircle determinant, rows (x, y, x^2 + y^2) of three corners about the fourth.
    x, y = (quad[:, :3, i] - quad[:, 3:4, i] for i in (0, 1))
    lift = x * x + y * y
    det = (
        x[:, 0] * (y[:, 1] * lift[:, 2] - y[:, 2] * lift[:, 1])
        - y[:, 0] * (x[:, 1] * lift[:, 2] - x[:, 2] * lift[:, 1])
        + lift[:, 0] * (x[:, 1] * y[:, 2] - x[:, 2] * y[:, 1])
    )
    spread = np.maximum(np.abs(x).max(axis=1), np.abs(y).max(axis=1))
    flat = np.abs(det) <= COCIRCULAR * spread**4
    return quad[flat].mean(axis=1).reshape(-1, 2)


class HarmonicCrossField:
    """The cross field of the module docstring; build it with :meth:`of`.

    ``cross_angle(points)`` gives the cross at points (angles modulo pi/2) and
    ``separatrices(k)`` the directions the partition lines leave singularity ``k`` in.
    """

    def __init__(self, domain, centres, coefficients, points, triangles, nodal):
        from scipy.spatial import cKDTree

        self.domain = domain
        self._centres = centres
        self._coefficients = coefficients
        # Point location by the nearest triangle centres: a handful of candidates holds the
        # point (a Delaunay walk over the hull, holes included, can take milliseconds).
        corners = points[triangles]
        self._origin = corners[:, 0]
        self._inverse = np.linalg.inv(
            np.stack([corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]], axis=2)
        )
        self._triangles = triangles
        self._nodal = nodal
        self._tree = cKDTree(corners.mean(axis=1))

    @classmethod
    def of(
        cls,
        domain: Domain,
        singularities: Sequence,
        size: float,
    ) -> HarmonicCrossField:
        """Solve for the field of ``domain`` with ``singularities`` (``point``, ``index``).

        Raises
        ------
        InternalError
            When the indices do not add up to N_R: no aligned field has those singularities.
        """
        diag = domain.tolerance.diagonal
        spacing = float(np.clip(size / 2, diag * FIELD_SPACING_MIN, diag * FIELD_SPACING_MAX))
        samples = _sample_boundary(domain, spacing / 2)
        holes = _hole_centres(domain)
        sing_points = np.array([s.point for s in singularities], dtype=float).reshape(-1, 2)
        sing_coeff = np.array([-s.index / 4 for s in singularities], dtype=float)
        centres, coeff, boundary_values = _boundary_values(samples, sing_points, sing_coeff, holes)
        points, triangles = _triangulation(samples, spacing)
        stiffness, grads, areas = _stiffness(points, triangles)
        u = _solve_dirichlet(
            stiffness, boundary_values, samples, grads, areas, points, triangles, centres, coeff
        )
        return cls(domain, centres, coeff, points, triangles, u)

    #: Nearest triangle centres tried for each point.
    CANDIDATES = 6

    def _smooth_part(self, points: np.ndarray) -> np.ndarray:
        """``u`` at ``points``: linear on the triangle that holds each point.

        A point outside every triangle (between boundary samples, or just outside the domain)
        takes the value at the nearest point of the nearest candidate triangle.
        """
        _, near = self._tree.query(points, k=min(self.CANDIDATES, len(self._triangles)))
        near = near.reshape(len(points), -1)
        rel = points[:, None, :] - self._origin[near]
        bary = np.einsum("kcij,kcj->kci", self._inverse[near], rel)
        weights = np.concatenate([1.0 - bary.sum(axis=2, keepdims=True), bary], axis=2)
        best = np.argmax(weights.min(axis=2), axis=1)
        rows = np.arange(len(points))
        w = np.clip(weights[rows, best], 0.0, None)
        w /= w.sum(axis=1, keepdims=True)
        return (self._nodal[self._triangles[near[rows, best]]] * w).sum(axis=1)

    def theta(self, points) -> np.ndarray:
        """The field's angle at ``points`` ((k, 2)), not reduced."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return self._smooth_part(pts) + _singular_part(pts, self._centres, self._coefficients)

    def cross_angle(self, points) -> np.ndarray:
        """The cross at ``points`` ((k, 2) float): angles modulo pi/2, ``(k,)``."""
        return np.mod(self.theta(points), QUARTER)

    def separatrices(self, k: int) -> list[np.ndarray]:
        """Unit directions of the ``4 + index`` lines that leave singularity ``k``.

        Near ``s`` the field is ``theta = a arg(x - s) + theta_s``; a ray at angle psi is a
        streamline where ``psi = a psi + theta_s`` modulo pi/2, that is
        ``psi = (theta_s + m pi/2) / (1 - a)``: 5 rays 72 deg apart for a valence-5 node, 3
        at 120 deg for a valence-3 node.
        """
        s = self._centres[k]
        a = self._coefficients[k]
        others = np.ones(len(self._centres), bool)
        others[k] = False
        theta_s = float(
            self._smooth_part(s[None, :])[0]
            + _singular_part(s[None, :], self._centres[others], self._coefficients[others])[0]
        )
        valence = round(4 * (1 - a))
        return [
            np.array([math.cos(psi), math.sin(psi)])
            for psi in (theta_s / (1 - a) + 2 * math.pi * m / valence for m in range(valence))
        ]


def _solve_dirichlet(
    stiffness, boundary_values, samples, grads, areas, points, triangles, centres, coeff
):
    """Harmonic ``u`` with the boundary values, each hole shifted by the best quarter-turns.

    Any whole number of quarter-turns added to a hole's values keeps the field aligned; the
    shifts taken are those of least Dirichlet energy of the whole field ``theta = S + u``
    (the exact quadratic in the shifts, minimised and rounded; with up to 6 holes the
    neighbouring integer points are all tried).
    """
    from scipy.sparse.linalg import factorized

    nb = len(samples.points)
    holes = len(samples.loop_slices) - 1
    n = stiffness.shape[0]
    interior = np.arange(nb, n)
    k_ii = stiffness[interior][:, interior].tocsc()
    k_ib = stiffness[interior][:, :nb]
    solve = factorized(k_ii) if len(interior) else None

    def extend(values):
        full = np.empty(n)
        full[:nb] = values
        if solve is not None:
            full[nb:] = solve(-(k_ib @ values))
        return full

    u0 = extend(boundary_values)
    if not holes:
        return u0
    # The hole shifts: least energy of theta = S + u over whole quarter-turns per hole.
    cent = points[triangles].mean(axis=1)
    rel = cent[:, None, :] - centres[None, :, :]
    r2 = np.maximum((rel**2).sum(axis=2), 1e-300)
    grad_s = (
        np.stack([-rel[..., 1], rel[..., 0]], axis=2) / r2[..., None] * coeff[None, :, None]
    ).sum(axis=1)
    load = np.zeros(n)
    np.add.at(
        load, triangles.ravel(), (np.einsum("td,tkd->tk", grad_s, grads) * areas[:, None]).ravel()
    )
    basis = []
    for j in range(holes):
        values = np.where(samples.loop[:nb] == j + 1, QUARTER, 0.0)
        basis.append(extend(values))
    w = np.array(basis)
    kw = np.array([stiffness @ b for b in w])
    gram = w @ kw.T
    rhs = kw @ u0 + w @ load
    shift = -np.linalg.solve(gram + 1e-12 * np.eye(len(w)) * np.trace(gram), rhs)

    def energy(k):
        u = u0 + k @ w
        return float(u @ (stiffness @ u) + 2 * load @ u)

    candidates = [np.round(shift)]
    if len(w) <= 6:
        from itertools import product

        candidates = [np.floor(shift) + np.array(bits) for bits in product((0, 1), repeat=len(w))]
    best = min(candidates, key=energy)
    return u0 + best @ w
