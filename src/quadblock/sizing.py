"""The element size over a domain: a global size, sizes on named patches, a growth limit.

A :class:`SizeField` spreads each patch's size into the domain at a bounded rate (the
gradient-limited field of Borouchaki, Hecht & Frey, *Mesh gradation control*, 1998, in its
distance form):

    h(x) = min(h, min over patches p of (h_p + (g - 1) d_p(x)))

with ``h`` the global size, ``h_p`` the size asked on patch ``p``, ``d_p(x)`` the distance from
``x`` to that patch and ``g`` the growth limit. Two neighbouring elements a size ``h(x)``
apart then differ in size by a factor of at most about ``g``. The distance is read from a k-d
tree of each patch's points, sampled at a quarter of its size along its curves, so that a
query costs ``O(log n)``.

Along a layout edge, the mesh follows the field by equidistribution: an edge of arc length
``L`` gets ``n ~ integral of ds / h(s)`` intervals, and its node ``k`` sits where that integral
reaches ``k / n`` of its total (:meth:`SizeField.fractions`). Where the field grows linearly
from a patch this is the geometric distribution of ratio ``exp(g - 1) ~ g``
(``ds / dk = h_p + (g - 1) s`` has geometric steps); where it is capped it is even. The
interval assignment may give an edge more or fewer intervals than the integral (opposite
sides of a block share their count); the difference is made up in the middle of the edge, so
that both end spacings stay the field's and the edges beyond them continue without a jump
(the two-sided stretching of Vinokur, *J. Comput. Phys.* 50, 1983, in the field's terms).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from quadblock.errors import OptionError
from quadblock.geometry.domain import Domain
from quadblock.patches import domain_patch_names, loop_patch_name

if TYPE_CHECKING:  # scipy.spatial takes seconds to import: only where a size is given
    from scipy.spatial import cKDTree

#: The default growth limit: the size of neighbouring elements differs by at most 20 %.
DEFAULT_GROWTH = 1.2
#: A patch is sampled every this fraction of its size (the distance is then within an eighth
#: of the size, a 2.5 % error in ``h`` at growth 1.2).
SAMPLES_PER_SIZE = 4
#: Points per polyline along which :meth:`SizeField.fractions` integrates ``1 / h``, at most
#: and at least: the integral is the trapezoid rule on them, smooth in ``h``.
_MOST_SAMPLES = 8192
_FEWEST_SAMPLES = 33
#: An edge given far fewer intervals than its field asks is coarsened in its middle by at
#: most this factor of the density; past it, the ends are coarser than the field too.
_LEAST_SCALE = 0.05


#: The default target element size is the domain's diagonal over this.
DEFAULT_SIZE_DIVISOR = 40.0


def default_size(domain: Domain) -> float:
    """The default target element size h: the bounding-box diagonal / 40."""
    return domain.tolerance.diagonal / DEFAULT_SIZE_DIVISOR


def resolve_size(domain: Domain, size: float | None, *, within_domain: bool = True) -> float:
    """The target element size h: ``size`` checked, or :func:`default_size` when ``None``.

    ``size`` must be a positive number; with ``within_domain`` (the pipeline's check) it must
    also be at most the domain's diagonal. The singularity methods pass ``False``: a size
    larger than the domain is meaningful to them (the offset method's last shape is then the
    domain itself).

    Raises
    ------
    OptionError
        ``size`` is not a positive number, or is larger than the domain.
    """
    if size is None:
        return default_size(domain)
    h = float(size)
    if not math.isfinite(h) or h <= 0:
        raise OptionError(f"size must be a positive number, got {h}")
    if within_domain and h > domain.tolerance.diagonal:
        raise OptionError(
            f"size {h:g} is larger than the domain ({domain.tolerance.diagonal:.4g} across)"
        )
    return h


def check_sizes(sizes, growth) -> None:
    """Refuse bad ``sizes`` (patch name -> positive number) or ``growth`` (a number > 1).

    The names are checked against a domain by :meth:`SizeField.of`, once it is read.

    Examples
    --------
    >>> check_sizes({"hole": 0}, 1.2)
    Traceback (most recent call last):
    ...
    quadblock.errors.OptionError: sizes: the size of 'hole' must be a positive number, not 0
    """
    if sizes is not None:
        if not isinstance(sizes, Mapping):
            raise OptionError(f"sizes must map patch names to sizes, not {sizes!r}")
        for name, value in sizes.items():
            if not isinstance(name, str):
                raise OptionError(f"sizes: a patch name must be a string, not {name!r}")
            if not _positive(value):
                raise OptionError(
                    f"sizes: the size of {name!r} must be a positive number, not {value!r}"
                )
    if isinstance(growth, bool) or not _positive(growth) or float(growth) <= 1.0:
        raise OptionError(f"growth must be a number greater than 1, not {growth!r}")


def _positive(value) -> bool:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return False
    return not isinstance(value, bool) and math.isfinite(number) and number > 0


@dataclass(frozen=True, eq=False)
class PatchSource:
    """One patch's size ``size`` and a k-d tree of points along it."""

    name: str
    size: float
    tree: cKDTree


@dataclass(frozen=True, eq=False)
class SizeField:
    """The target element size over a domain (module docstring).

    Attributes
    ----------
    size : float
        The global size ``h``, the field's cap.
    growth : float
        The growth limit ``g`` > 1.
    sources : tuple of PatchSource
        The patches with a size below ``h``; none: the field is ``h`` everywhere.
    """

    size: float
    growth: float = DEFAULT_GROWTH
    sources: tuple[PatchSource, ...] = ()

    @classmethod
    def of(
        cls, domain: Domain, size: float, sizes: Mapping[str, float] | None = None, growth=None
    ) -> SizeField:
        """The field of ``domain`` with global size ``size`` and ``sizes`` on its patches.

        Raises
        ------
        OptionError
            For a name that is no patch of ``domain`` (the message lists its patches), a size
            that is not a positive number or a growth not above 1.
        """
        growth = DEFAULT_GROWTH if growth is None else growth
        check_sizes(sizes, growth)
        sizes = dict(sizes or {})
        known = domain_patch_names(domain)
        unknown = [name for name in sizes if name not in known]
        if unknown:
            raise OptionError(
                f"sizes: {unknown[0]!r} is not a patch of {domain.name or 'the domain'}; "
                f"its patches are {', '.join(known)}"
            )
        h = float(size)
        sources = []
        for name, value in sizes.items():
            if float(value) < h:
                points = _patch_points(domain, name, float(value) / SAMPLES_PER_SIZE)
                from scipy.spatial import cKDTree

                sources.append(PatchSource(name, float(value), cKDTree(points)))
        return cls(h, float(growth), tuple(sources))

    @property
    def uniform(self) -> bool:
        """Whether the field is the global size everywhere (no patch asks for less)."""
        return not self.sources

    @property
    def smallest(self) -> float:
        """The smallest size anywhere in the field."""
        return min([self.size, *(s.size for s in self.sources)])

    def at(self, points) -> np.ndarray:
        """The size at ``points`` ((k, 2) float): ``(k,)`` float."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        h = np.full(len(points), self.size)
        for source in self.sources:
            # Past this distance the patch's size has grown to the cap: the search stops there
            # (far from a circle, every sample is nearly as near, and an unbounded search
            # visits them all: 0.6 s per 8,192 points near a 42,000-sample hole).
            reach = (self.size - source.size) / (self.growth - 1.0)
            distance, _ = source.tree.query(points, distance_upper_bound=reach)
            np.minimum(h, source.size + (self.growth - 1.0) * distance, out=h)
        return h

    def intervals(self, points) -> float:
        """How many elements of the field's size fit along a polyline: ``integral ds / h``.

        ``points`` ((k, 2) float) is the polyline.
        """
        return _trapezoid(*self._inverse_along(points))

    def fractions(self, points, count: int) -> np.ndarray:
        """Arc-length fractions of ``count + 1`` nodes spread along a polyline by the field.

        Node ``k`` is where ``integral ds / h`` reaches ``k / count`` of the whole
        (equidistribution); a uniform field gives ``k / count``.

        Parameters
        ----------
        points : (k, 2) float
            The polyline, from its start.
        count : int
            Intervals.

        Returns
        -------
        fractions : (count + 1,) float
            Increasing from 0 to 1 exactly.
        """
        even = np.linspace(0.0, 1.0, count + 1)
        if self.uniform:
            return even
        s, inverse = self._inverse_along(points)
        if s[-1] <= 0:
            return even
        # The interval assignment may give an edge more or fewer intervals than the field
        # asks (opposite sides of a block share them). The density 1 / h is then scaled in
        # the middle of the edge only, by 1 + (k - 1) sin²(pi s / L), so that both ends keep
        # the field's spacing and meet the edges beyond them without a jump in size.
        bump = np.sin(np.pi * s / s[-1]) ** 2
        whole, middle = _trapezoid(s, inverse), _trapezoid(s, inverse * bump)
        scale = max(1.0 + (count - whole) / middle, _LEAST_SCALE) if middle > 0 else 1.0
        density = inverse * (1.0 + (scale - 1.0) * bump)
        integral = np.concatenate(
            [[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(s))]
        )
        out = np.interp(even * integral[-1], integral, s) / s[-1]
        out[0], out[-1] = 0.0, 1.0
        return out

    def samples(self, length: float) -> int:
        """How many points resolve the field along a line of ``length``: a few per smallest
        size, within :data:`_FEWEST_SAMPLES` and :data:`_MOST_SAMPLES`."""
        wanted = SAMPLES_PER_SIZE * length / self.smallest if self.sources else 1
        return int(np.clip(math.ceil(wanted) + 1, _FEWEST_SAMPLES, _MOST_SAMPLES))

    def _inverse_along(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Arc length and ``1 / h`` at points resampled along a polyline finely enough."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        cumulative = np.concatenate([[0.0], np.cumsum(steps)])
        length = float(cumulative[-1])
        s = np.linspace(0.0, length, self.samples(length))
        xy = np.column_stack([np.interp(s, cumulative, points[:, a]) for a in range(2)])
        return s, 1.0 / self.at(xy)


def _trapezoid(s: np.ndarray, values: np.ndarray) -> float:
    """The integral of ``values`` ((k,) float) over the positions ``s`` ((k,) float)."""
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(s)))


def _patch_points(domain: Domain, name: str, spacing: float) -> np.ndarray:
    """Points every ``spacing`` or closer along the curves of patch ``name``: ``(k, 2)``."""
    pieces = []
    for k, loop in enumerate(domain.loops):
        for c, curve in enumerate(loop.curves):
            if loop_patch_name(k, loop.names[c]) != name:
                continue
            count = max(2, math.ceil(curve.length / spacing) + 1)
            pieces.append(np.asarray(curve.point_at_length(np.linspace(0, curve.length, count))))
    return np.concatenate(pieces).reshape(-1, 2)
