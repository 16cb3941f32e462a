"""The records both singularity methods produce: :class:`Singularity` and :class:`SingularitySet`.

This module sits below :mod:`quadblock.medial` and :mod:`quadblock.offset`, which build the
records, and below :mod:`quadblock.singularities`, which runs a method
(:func:`~quadblock.singularities.locate_singularities`); so the methods import their record
without importing the dispatcher that imports them.

Whatever the method, a set obeys **the invariant**: the indices of all singularities add
up to N_R of eq. (1) (``N_R = sum (2 - n_i) - 4 chi``). :meth:`SingularitySet.check` enforces
it.

Sign convention: index +1 is a valence-5 node (positive singularity), -1 a valence-3 node
(negative), as in the paper; Gmsh's cross-field code uses the opposite sign.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from quadblock.errors import AttemptError
from quadblock.geometry.domain import Domain


class Method(StrEnum):
    """A method that locates singularities; each compares equal to its value (``"ma"``...)."""

    #: The medial-axis method of §5.1 (:mod:`quadblock.medial`).
    MA = "ma"
    #: The inward-offset method of §6.1 (:mod:`quadblock.offset`).
    OFFSET = "offset"


#: The methods :func:`quadblock.singularities.locate_singularities` knows, as strings.
METHODS: tuple[str, ...] = tuple(m.value for m in Method)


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
    method : Method
        A plain string of one is taken (``"ma"``, ``"offset"``).
    size : float
        The target element size h the method worked with.
    singularities : tuple of Singularity
    details : object
        The method's intermediate result, for pictures and diagnostics (for ``"ma"`` a
        :class:`quadblock.medial.singularities.MedialSingularities`: axis, tracks, counts).
    """

    domain: Domain
    method: Method
    size: float
    singularities: tuple[Singularity, ...]
    details: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "method", Method(self.method))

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
