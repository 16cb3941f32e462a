"""The options of :func:`quadblock.mesh` and :func:`quadblock.decompose`, checked before any work.

Every message names the Python parameter (``size must be a positive number, not 0``); the
command line turns the names into its flags (:func:`quadblock.cli.common.flagged`).
"""

from __future__ import annotations

import math
import operator

import numpy as np

from quadblock.errors import OptionError
from quadblock.geometry.domain import Domain
from quadblock.layers import check_layers
from quadblock.sizing import DEFAULT_GROWTH, SizeField, check_sizes

#: The default of ``max_elements``: past a few million quads a run takes minutes and its files
#: hundreds of MB (the 4 x 2 plate at h = 0.001: 8.6 million quads, a 527 MB .vtu, 5 minutes).
MAX_ELEMENTS = 5_000_000


def check_options(
    *,
    method: str = "ma",
    size: float | None = None,
    smooth: str = "laplace",
    max_elements: int | None = MAX_ELEMENTS,
    region: int | None = None,
    sizes=None,
    growth: float = DEFAULT_GROWTH,
    layers=None,
) -> None:
    """Refuse a bad option before any work, naming the parameter.

    Raises
    ------
    OptionError
        ``method must be one of auto, ma, offset, not 'x'``, ``size must be a positive number, not
        0``, ``growth must be a number greater than 1, not 0.9`` (:func:`quadblock.sizing.
        check_sizes`; the patch names of ``sizes`` are checked once the domain is read), ...

    Examples
    --------
    >>> check_options(smooth="lapalce")
    Traceback (most recent call last):
    ...
    quadblock.errors.OptionError: smooth must be one of none, laplace, not 'lapalce'
    """
    from quadblock.meshing.smooth import SMOOTHING_METHODS
    from quadblock.singularities import METHODS

    for name, value, choices in (
        ("method", method, ("auto", *METHODS)),
        ("smooth", smooth, SMOOTHING_METHODS),
    ):
        if value not in choices:
            raise OptionError(f"{name} must be one of {', '.join(choices)}, not {value!r}")
    for name, given in (("size", size), ("max_elements", max_elements)):
        if given is None:
            continue
        try:
            number = float(given)
        except (TypeError, ValueError):
            number = math.nan
        if isinstance(given, bool) or not math.isfinite(number) or number <= 0:
            raise OptionError(f"{name} must be a positive number, not {given!r}")
    check_sizes(sizes, growth)
    check_layers(layers)  # the patch names are checked once the domain is read
    try:
        if region is None or operator.index(region) >= 1:
            return
    except TypeError:
        pass
    raise OptionError(f"region must be a whole number from 1, not {region!r}")


#: Points of the grid on which :func:`estimated_elements` averages ``1 / h²`` under a size
#: field, about.
_ESTIMATE_POINTS = 40_000


def estimated_elements(domain: Domain, size: float, field: SizeField | None = None) -> float:
    """About how many quads of size ``size`` fill ``domain``: its area / size².

    Quads along curved boundaries come out a little smaller than h, so the mesh has somewhat
    more (the 4 x 2 plate with a hole at h = 0.001: 7.2 million estimated, 8.6 million made).
    Under a graded size ``field`` it is the area times the mean of ``1 / h²`` over a grid of
    points in the domain.
    """
    if field is None or field.uniform:
        return float(domain.area) / float(size) ** 2
    import shapely

    x0, y0, x1, y1 = domain.bounds
    step = math.sqrt((x1 - x0) * (y1 - y0) / _ESTIMATE_POINTS)
    gx, gy = np.meshgrid(np.arange(x0, x1, step) + step / 2, np.arange(y0, y1, step) + step / 2)
    inside = shapely.contains_xy(domain.polygon(), gx.ravel(), gy.ravel())
    points = np.column_stack([gx.ravel()[inside], gy.ravel()[inside]])
    if len(points) == 0:
        return float(domain.area) / float(size) ** 2
    return float(domain.area) * float(np.mean(field.at(points) ** -2.0))


def check_element_count(
    domain: Domain, size: float, max_elements: int | None, field: SizeField | None = None
) -> None:
    """Refuse, before any work, a size that would make more than ``max_elements`` quads."""
    if max_elements is None:
        return
    estimate = estimated_elements(domain, size, field)
    if estimate > max_elements:
        how = (
            f"area {domain.area:.4g} / size²"
            if field is None or field.uniform
            else "with the sizes on patches"
        )
        raise OptionError(
            f"size {size:.4g} would make about {estimate:.3g} quads ({how}), more than "
            f"max_elements {max_elements:g}: raise max_elements or the size"
        )


def check_region(region: int, count: int) -> None:
    """Refuse a region number past the ``count`` regions a file holds."""
    if region > count:
        held = f"{count} region" + ("s" if count != 1 else "")
        raise OptionError(f"region must be from 1 to {count} (the file holds {held}), not {region}")
