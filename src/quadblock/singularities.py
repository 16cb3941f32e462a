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

The records live in :mod:`quadblock.singularity_model`, below both methods; they are
importable from here too.
"""

from __future__ import annotations

from quadblock.errors import OptionError
from quadblock.geometry.domain import Domain
from quadblock.singularity_model import METHODS, Method, Singularity, SingularitySet
from quadblock.sizing import resolve_size

__all__ = ["METHODS", "Singularity", "SingularitySet", "locate_singularities"]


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
    h = resolve_size(domain, size, within_domain=False)
    if method == "offset":
        from quadblock.offset import offset_singularities

        found, pattern = offset_singularities(domain, h)
        return SingularitySet(domain, Method.OFFSET, h, tuple(found), details=pattern).check()
    from quadblock.medial.axis import medial_axis
    from quadblock.medial.singularities import medial_singularities
    from quadblock.medial.tracks import build_tracks

    result = medial_singularities(build_tracks(medial_axis(domain), h))
    return SingularitySet(domain, Method.MA, h, result.singularities, details=result).check()
