"""The shared integer validation."""

import numpy as np
import pytest

from dirac import shapes
from dirac.checks import check_int


def test_accepts_integers_in_range():
    assert check_int("k", np.int64(3), 1, 3) == 3
    assert type(check_int("k", np.int32(2))) is int


@pytest.mark.parametrize("value, message", [
    (True, r"k must be an integer >= 1, got True"),
    (2.0, r"k must be an integer >= 1, got 2.0"),
    (0, r"k must be an integer >= 1, got 0"),
])
def test_rejects_non_integers_and_small_values(value, message):
    with pytest.raises(ValueError, match=message):
        check_int("k", value)


def test_names_the_range_when_bounded():
    with pytest.raises(ValueError, match=r"k must be an integer in \[1, 5\], got 6"):
        check_int("k", 6, 1, 5)


def test_shapes_reject_a_bool_level():
    # numbers.Integral, used before, let True through as level 1
    with pytest.raises(ValueError, match="level"):
        shapes.icosphere(True)
