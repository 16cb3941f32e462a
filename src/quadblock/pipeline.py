"""The whole pipeline as plain functions: domain -> singularities -> blocks -> mesh.

Each stage is its own module; this one only chains them, so that the CLI and the Python API
run exactly the same code.
"""

from __future__ import annotations

import math

from quadblock.errors import OptionError
from quadblock.geometry.domain import Domain
from quadblock.layout.model import BlockLayout

#: The default target element size is the domain's diagonal over this.
DEFAULT_SIZE_DIVISOR = 40.0


def resolve_size(domain: Domain, size: float | None) -> float:
    """The target element size h: ``size`` checked, or the default from the domain's size."""
    if size is None:
        return domain.tolerance.diagonal / DEFAULT_SIZE_DIVISOR
    size = float(size)
    if not math.isfinite(size) or size <= 0:
        raise OptionError(f"--size must be a positive number, got {size}")
    if size > domain.tolerance.diagonal:
        raise OptionError(
            f"--size {size:g} is larger than the domain ({domain.tolerance.diagonal:.4g} across)"
        )
    return size


def decompose(domain: Domain, method: str = "ma", size: float | None = None) -> BlockLayout:
    """The validated multiblock decomposition of ``domain`` by ``method`` ("ma" or "offset").

    Examples
    --------
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (l_shape,) = domains_from_dict({"outer": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]})
    >>> len(decompose(l_shape).blocks)
    3
    """
    from quadblock.partition import partition
    from quadblock.singularities import locate_singularities

    h = resolve_size(domain, size)
    found = locate_singularities(domain, method=method, size=h)
    return partition(domain, found.singularities, h, method=method)
