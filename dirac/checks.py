"""Validation of scalar arguments, shared by the modules: a clear ValueError
before any numerics run."""

import numpy as np

__all__ = ["check_int"]


def check_int(name, value, minimum=1, maximum=None):
    """``int(value)`` if value is an integer (not a bool) in [minimum, maximum]
    (no upper bound if maximum is None); otherwise a ValueError naming it."""
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer))
            or value < minimum or (maximum is not None and value > maximum)):
        bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise ValueError(f"{name} must be an integer {bound}, got {value!r}")
    return int(value)
