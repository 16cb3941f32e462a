"""Where the singularities of a quad mesh must be: the interface both methods meet in.

:func:`locate_singularities` runs one method on a domain:

* ``"ma"``: the medial-axis method of §5.1 (:mod:`quadblock.medial`): tracks cut by medial
  radii along the axis, eqs. (12) and (13) per track;
* ``"offset"``: the inward-offset method of §6.1 (eqs. 14-16, 27-29).

Whatever the method, the result obeys **the invariant**: the indices of all singularities add
up to N_R of eq. (1) (``N_R = sum (2 - n_i) - 4 chi``). :meth:`SingularitySet.check` enforces
it and :func:`locate_singularities` always calls it: a set that breaks it is a bug, never an
output.

Sign convention: index +1 is a valence-5 node (positive singularity), -1 a valence-3 node
(negative), as in the paper; Gmsh's cross-field code uses the opposite sign.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from quadblock.errors import AttemptError, OptionError
from quadblock.geometry.domain import Domain

#: The methods :func:`locate_singularities` knows (checked like an enum).
METHODS = ("ma", "offset")


@dataclass(frozen=True)
class Singularity:
    """One singularity of the quad mesh to be.

    Attributes
    ----------
    point : (float, float)
        Where it is.
    index : int
        +1 (valence 5) or -1 (valence 3).
    source : str
        What located it: ``"track"`` (a track between two samples of a medial edge),
        ``"vertex"`` (a medial vertex's track) for the medial-axis method.
    source_id : int
        The index of that track or medial vertex.
    radii : tuple of (float, float)
        Unit vectors from ``point`` to the feet of its medial radii (at a concave corner, the
        fitted cross's arm); partition lines start from them (§5.2).
    """

    point: tuple[float, float]
    index: int
    source: str
    source_id: int
    radii: tuple[tuple[float, float], ...]


@dataclass(frozen=True, eq=False)
class SingularitySet:
    """The singularities a method located in a domain.

    Attributes
    ----------
    domain : Domain
    method : str
        One of :data:`METHODS`.
    size : float
        The target element size h the method worked with.
    singularities : tuple of Singularity
    details : object
        The method's intermediate result, for pictures and diagnostics (for ``"ma"`` a
        :class:`quadblock.medial.singularities.MedialSingularities`: axis, tracks, counts).
    """

    domain: Domain
    method: str
    size: float
    singularities: tuple[Singularity, ...]
    details: object = field(default=None, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.singularities)

    def __iter__(self):
        return iter(self.singularities)

    @property
    def n_r(self) -> int:
        """Eq. (1) of the domain."""
        return self.domain.n_r

    @property
    def index_sum(self) -> int:
        """The sum of the indices, ``N5 - N3``."""
        return sum(s.index for s in self.singularities)

    @property
    def positive(self) -> int:
        """Number of +1 (valence-5) singularities."""
        return sum(1 for s in self.singularities if s.index > 0)

    @property
    def negative(self) -> int:
        """Number of -1 (valence-3) singularities."""
        return sum(1 for s in self.singularities if s.index < 0)

    def check(self) -> SingularitySet:
        """Raise :class:`~quadblock.errors.InternalError` unless the set is one a mesh can have.

        Every index is +-1, the indices sum to N_R (eq. 1), and every singularity lies
        strictly inside the domain: inside its polygon sampled within the domain's tolerance
        and farther than that tolerance from its boundary (the sampled boundary is within
        that distance of the true one); a point closer than that is decided on a polygon
        sampled within the merge distance, and must lie inside it farther than that distance.
        """
        import numpy as np
        import shapely

        from quadblock.errors import format_point

        bad = [s for s in self.singularities if s.index not in (-1, 1)]
        if bad:
            raise AttemptError(f"{self.method}: a singularity of index {bad[0].index}")
        name = f" of {self.domain.name!r}" if self.domain.name else ""
        if self.index_sum != self.n_r:
            raise AttemptError(
                f"{self.method}: the singularities{name} sum to {self.index_sum}, "
                f"but eq. (1) gives N_R = {self.n_r}"
            )
        if not self.singularities:
            return self
        tol = self.domain.tolerance
        doubt = np.arange(len(self.singularities))
        for deviation in (tol.sample, tol.merge):
            polygon = self.domain.polygon(deviation)
            points = shapely.points([self.singularities[k].point for k in doubt])
            inside = shapely.contains(polygon, points) & (
                shapely.distance(polygon.boundary, points) > deviation
            )
            doubt = doubt[~inside]
            if doubt.size == 0:
                return self
        where = self.singularities[int(doubt[0])]
        raise AttemptError(
            f"{self.method}: a singularity{name} of index {where.index:+d} ({where.source}) "
            f"at {format_point(where.point)} is not inside the domain "
            f"({doubt.size} of {len(self.singularities)} are not)"
        )


def locate_singularities(
    domain: Domain, method: str = "ma", size: float | None = None
) -> SingularitySet:
    """The singularities of ``domain`` by ``method``, checked against eq. (1).

    Parameters
    ----------
    domain : Domain
    method : str
        ``"ma"`` (medial axis, §5.1) or ``"offset"`` (inward offset, §6.1).
    size : float, optional
        Target element size h (default: the domain's diagonal / 40). The medial-axis method
        samples the axis at most ``size`` apart.

    Raises
    ------
    OptionError
        Unknown method, or a size that is not a positive number.
    InternalError
        If the singularities do not add up to N_R (a bug).

    Examples
    --------
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (triangle,) = domains_from_dict({"outer": [[0, 0], [2, 0], [1, 1.7320508]]})
    >>> found = locate_singularities(triangle)
    >>> [s.index for s in found], found.n_r
    ([-1], -1)
    """
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r} (choose from: {', '.join(METHODS)})")
    from quadblock.medial.tracks import resolve_size

    h = resolve_size(domain, size)
    if method == "offset":
        from quadblock.offset import offset_singularities

        found, pattern = offset_singularities(domain, h)
        return SingularitySet(domain, method, h, tuple(found), details=pattern).check()
    from quadblock.medial.axis import medial_axis
    from quadblock.medial.singularities import medial_singularities
    from quadblock.medial.tracks import build_tracks

    result = medial_singularities(build_tracks(medial_axis(domain), h))
    return SingularitySet(domain, method, h, result.singularities, details=result).check()
