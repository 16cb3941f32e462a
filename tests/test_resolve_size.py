"""The one size resolution (:func:`quadblock.sizing.resolve_size`) that every stage uses."""

import pytest

from quadblock.errors import OptionError
from quadblock.readers.json_format import domains_from_dict
from quadblock.sizing import resolve_size

(SQUARE,) = domains_from_dict({"outer": [[0, 0], [2, 0], [2, 2], [0, 2]]})


def test_no_size_gives_the_diagonal_over_40():
    assert resolve_size(SQUARE, None) == pytest.approx(SQUARE.tolerance.diagonal / 40)


@pytest.mark.parametrize("size", [0, -1.0, float("nan"), float("inf")])
def test_a_size_that_is_not_a_positive_number_is_refused(size):
    with pytest.raises(OptionError, match="size must be a positive number"):
        resolve_size(SQUARE, size, within_domain=False)


def test_a_size_larger_than_the_domain_is_refused_within_the_domain_only():
    with pytest.raises(OptionError, match="larger than the domain"):
        resolve_size(SQUARE, 3.0)
    assert resolve_size(SQUARE, 3.0, within_domain=False) == 3.0
