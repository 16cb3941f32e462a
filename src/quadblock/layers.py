"""Wall-normal boundary layers on named patches: the option and what the mesh gives.

A :class:`LayerSpec` asks for ``count`` cells across a band along a boundary patch, the first
``first`` thick at the wall, each next one ``ratio`` times the one before: the band is
``thickness = first (ratio^count - 1) / (ratio - 1)`` thick. ``count`` and ``thickness`` are
one fact: either is given, the other follows (a thickness rounds to the nearest count, and the
thickness is then that count's).

The band is a ring or a C of blocks in the layout (:mod:`quadblock.layout.band`); its
wall-normal edges are graded by :func:`geometric_fractions`, and :func:`layer_measures` reads
the first-cell height and the growth ratio back from the mesh.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from quadblock.errors import OptionError
from quadblock.layout.model import BlockLayout
from quadblock.meshing.model import QuadMesh

#: The most layers a band may have: past this the first cell is a small fraction of a
#: round-off of the thickness, and the count no longer says what the user meant.
MAX_COUNT = 1000
_KEYS = ("first", "ratio", "count", "thickness")


@dataclass(frozen=True)
class LayerSpec:
    """Boundary layers on patch ``patch``: ``count`` cells from ``first`` at the wall, each
    ``ratio`` times the one before.

    Build one with :meth:`of` (which checks it and takes a ``thickness`` instead of a
    ``count``) or :meth:`parse` (the command line's ``NAME:first=1e-5,ratio=1.15,count=30``).

    Examples
    --------
    >>> spec = LayerSpec.of("airfoil", first=1e-5, ratio=1.15, count=30)
    >>> round(spec.thickness, 6)
    0.004347
    >>> LayerSpec.of("airfoil", first=1e-5, ratio=1.15, thickness=0.004347).count
    30
    """

    patch: str
    first: float
    ratio: float
    count: int

    @property
    def thickness(self) -> float:
        """The band's thickness: the sum of the ``count`` cells."""
        return _thickness(self.first, self.ratio, self.count)

    @classmethod
    def of(
        cls,
        patch: str,
        *,
        first,
        ratio,
        count=None,
        thickness=None,
    ) -> LayerSpec:
        """The checked spec (module docstring).

        Raises
        ------
        OptionError
            ``layers: 'airfoil': ratio must be a number of at least 1, not 0.9``; first not
            positive; both or neither of count and thickness; a count that is not a whole
            number from 1 to :data:`MAX_COUNT`; a thickness under ``first``.
        """
        where = f"layers: {patch!r}:"
        if not isinstance(patch, str) or not patch:
            raise OptionError(f"layers: a patch name must be a non-empty string, not {patch!r}")
        first = _number(first, f"{where} first must be a positive number, not {first!r}")
        if first <= 0:
            raise OptionError(f"{where} first must be a positive number, not {first:g}")
        ratio = _number(ratio, f"{where} ratio must be a number of at least 1, not {ratio!r}")
        if ratio < 1:
            raise OptionError(f"{where} ratio must be a number of at least 1, not {ratio:g}")
        if (count is None) == (thickness is None):
            raise OptionError(f"{where} give one of count and thickness (they are one fact)")
        if thickness is not None:
            thickness = _number(thickness, f"{where} thickness must be a number, not {thickness!r}")
            if thickness < first:
                raise OptionError(
                    f"{where} thickness {thickness:g} is less than the first cell {first:g}"
                )
            count = _count_for(first, ratio, thickness)
        if isinstance(count, bool) or not _whole(count) or not 1 <= int(count) <= MAX_COUNT:
            raise OptionError(
                f"{where} count must be a whole number from 1 to {MAX_COUNT}, not {count!r}"
            )
        return cls(patch, first, ratio, int(count))

    @classmethod
    def parse(cls, text: str) -> LayerSpec:
        """``NAME:first=F,ratio=R,count=N`` (or ``thickness=T`` for ``count``) as a spec.

        Examples
        --------
        >>> LayerSpec.parse("hole:first=0.001,ratio=1.2,count=5")
        LayerSpec(patch='hole', first=0.001, ratio=1.2, count=5)
        """
        name, sep, rest = text.rpartition(":")
        if not sep or not name:
            raise OptionError(
                f"layers must be NAME:first=F,ratio=R,count=N (or thickness=T), not {text!r}"
            )
        values = {}
        for item in filter(None, re.split(r"\s*,\s*", rest.strip())):
            key, eq, value = item.partition("=")
            if not eq or key.strip() not in _KEYS:
                raise OptionError(
                    f"layers: {name!r}: {item!r} is not one of {', '.join(k + '=' for k in _KEYS)}"
                )
            values[key.strip()] = value.strip()
        if "first" not in values or "ratio" not in values:
            raise OptionError(f"layers: {name!r}: give first= and ratio=, in {text!r}")
        count = values.get("count")
        if count is not None:
            count = int(count) if re.fullmatch(r"\+?\d+", count) else count
        return cls.of(
            name,
            first=values["first"],
            ratio=values["ratio"],
            count=count,
            thickness=values.get("thickness"),
        )


def _number(value, message: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise OptionError(message) from None
    if isinstance(value, bool) or not math.isfinite(number):
        raise OptionError(message)
    return number


def _whole(value) -> bool:
    try:
        return float(value) == int(value)
    except (TypeError, ValueError, OverflowError):
        return False


def _thickness(first: float, ratio: float, count: int) -> float:
    if ratio == 1.0:
        return first * count
    return first * (ratio**count - 1.0) / (ratio - 1.0)


def _count_for(first: float, ratio: float, thickness: float) -> int:
    """The count whose thickness is nearest ``thickness`` (at least 1)."""
    if ratio == 1.0:
        return max(1, round(thickness / first))
    exact = math.log1p(thickness * (ratio - 1.0) / first) / math.log(ratio)
    low = max(1, math.floor(exact))
    return min((low, low + 1), key=lambda n: abs(_thickness(first, ratio, n) - thickness))


def check_layers(layers) -> tuple[LayerSpec, ...]:
    """``layers`` as specs: None, a sequence of :class:`LayerSpec` (or their ``parse`` text),
    or a mapping of patch name to a spec or to a dict of :meth:`LayerSpec.of`'s keywords.

    Raises
    ------
    OptionError
        For a bad spec (:meth:`LayerSpec.of`) or a patch given twice.

    Examples
    --------
    >>> check_layers({"hole": {"first": 0.01, "ratio": 1.2, "count": 4}})[0].count
    4
    """
    if layers is None:
        return ()
    if isinstance(layers, LayerSpec | str):
        layers = [layers]
    if isinstance(layers, Mapping):
        specs = []
        for name, value in layers.items():
            if isinstance(value, LayerSpec):
                specs.append(
                    LayerSpec.of(name, first=value.first, ratio=value.ratio, count=value.count)
                )
            elif isinstance(value, Mapping):
                unknown = [k for k in value if k not in _KEYS]
                if unknown:
                    raise OptionError(
                        f"layers: {name!r}: {unknown[0]!r} is not one of {', '.join(_KEYS)}"
                    )
                specs.append(LayerSpec.of(name, **{k: value.get(k) for k in _KEYS}))
            else:
                raise OptionError(
                    f"layers: {name!r} must map to a LayerSpec or a dict, not {value!r}"
                )
    else:
        try:
            items = list(layers)
        except TypeError:
            raise OptionError(f"layers must be LayerSpecs or a mapping, not {layers!r}") from None
        specs = []
        for item in items:
            if isinstance(item, str):
                item = LayerSpec.parse(item)
            if not isinstance(item, LayerSpec):
                raise OptionError(f"layers must be LayerSpecs or a mapping, not {item!r}")
            specs.append(
                LayerSpec.of(item.patch, first=item.first, ratio=item.ratio, count=item.count)
            )
    seen = set()
    for spec in specs:
        if spec.patch in seen:
            raise OptionError(f"layers: {spec.patch!r} is given twice")
        seen.add(spec.patch)
    return tuple(specs)


def geometric_fractions(length: float, first: float, count: int) -> np.ndarray:
    """Arc-length fractions of ``count + 1`` nodes along an edge of ``length``, from its start:
    the first step exactly ``first`` (when it fits), the others growing by one ratio that makes
    them add up to ``length``.

    Returns
    -------
    fractions : (count + 1,) float
        From 0 to 1. An edge as long as the band's thickness gets the spec's own ratio back; a
        longer one (along a corner's bisector) a slightly larger ratio, so that the first
        cell is ``first`` everywhere.

    Examples
    --------
    >>> f = geometric_fractions(1.0 + 2.0 + 4.0, 1.0, 3)
    >>> (f * 7).round(9).tolist()
    [0.0, 1.0, 3.0, 7.0]
    """
    count = int(count)
    if count * first >= length:  # too thin for the first cell: even
        return np.linspace(0.0, 1.0, count + 1)
    target = length / first
    low, high = 1.0, 2.0
    while _thickness(1.0, high, count) < target:
        high *= 2.0
    for _ in range(200):  # bisection on the ratio: the thickness grows with it
        mid = 0.5 * (low + high)
        if _thickness(1.0, mid, count) < target:
            low = mid
        else:
            high = mid
    ratio = 0.5 * (low + high)
    steps = ratio ** np.arange(count)
    out = np.concatenate([[0.0], np.cumsum(steps)])
    out /= out[-1]
    out[-1] = 1.0
    return out


@dataclass(frozen=True)
class LayerMeasure:
    """The layers of one patch as meshed: first-cell heights and growth ratios along it.

    Attributes
    ----------
    patch : str
    first, ratio : float
        What was asked.
    count : int
    first_min, first_max : float
        The smallest and largest first-cell height along the wall: the height over the wall
        of the next node of each wall node's wall-normal grid line.
    ratio_min, ratio_max : float
        The smallest and largest ratio of consecutive spacings along those grid lines.
    """

    patch: str
    first: float
    ratio: float
    count: int
    first_min: float
    first_max: float
    ratio_min: float
    ratio_max: float

    @property
    def first_deviation(self) -> float:
        """The largest relative deviation of a first cell from the request."""
        return max(abs(self.first_min - self.first), abs(self.first_max - self.first)) / self.first

    @property
    def ratio_deviation(self) -> float:
        """The largest relative deviation of a growth ratio from the request."""
        return max(abs(self.ratio_min - self.ratio), abs(self.ratio_max - self.ratio)) / self.ratio

    def to_dict(self) -> dict:
        return {
            "patch": self.patch,
            "first": self.first,
            "ratio": self.ratio,
            "count": self.count,
            "first_min": self.first_min,
            "first_max": self.first_max,
            "first_deviation": self.first_deviation,
            "ratio_min": self.ratio_min,
            "ratio_max": self.ratio_max,
            "ratio_deviation": self.ratio_deviation,
        }

    def summary(self) -> str:
        """One line for the printed summary."""
        return (
            f"layers on {self.patch}: first cell {self.first_min:.3g}..{self.first_max:.3g} "
            f"({100 * self.first_deviation:.1f} % from {self.first:g}), growth "
            f"{self.ratio_min:.4g}..{self.ratio_max:.4g} ({100 * self.ratio_deviation:.1f} % "
            f"from {self.ratio:g}), {self.count} layers"
        )


def layer_measures(mesh: QuadMesh, layout: BlockLayout) -> tuple[LayerMeasure, ...]:
    """What the mesh gives along every layered wall of ``layout`` (:attr:`BlockLayout.layers`).

    The band's wall blocks have the wall as their side 0 (``j = 0`` of their grid), so their
    grid columns are the wall-normal grid lines: the first-cell height is the height over the
    wall (along its normal at the column's wall node) of row 1, the growth ratios those of
    consecutive heights' steps. A column slanted to the wall (next to a C's end on a
    neighbour at 60°, in an inside corner's block) is measured by height too, as asked.
    """
    out = []
    for band in layout.layers:
        firsts, ratios = [], []
        for b in band.wall_blocks:
            grid = mesh.block_nodes[b]
            steps = _height_steps(mesh.points[grid[: band.count + 1]])
            firsts.append(steps[0])
            if len(steps) > 1:
                ratios.append((steps[1:] / steps[:-1]).ravel())
        first = np.concatenate(firsts) if firsts else np.array([np.nan])
        ratio = np.concatenate(ratios) if ratios else np.array([band.ratio])
        out.append(
            LayerMeasure(
                band.patch,
                band.first,
                band.ratio,
                band.count,
                float(first.min()),
                float(first.max()),
                float(ratio.min()),
                float(ratio.max()),
            )
        )
    return tuple(out)


def _height_steps(rows: np.ndarray) -> np.ndarray:
    """The steps in height over the wall (row 0) of the rows of a band block's grid
    ``(count + 1, ni + 1, 2)``: ``(count, ni + 1)``, positive into the band."""
    tangent = np.gradient(rows[0], axis=0)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    heights = np.einsum("jik,ik->ji", rows - rows[0], normal)
    heights *= np.sign(heights[-1])  # the band on either side of its wall's direction
    return np.diff(heights, axis=0)
