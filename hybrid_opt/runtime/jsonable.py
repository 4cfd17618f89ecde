"""Plain JSON values of numpy data (for the results' ``to_dict()``)."""

from __future__ import annotations

import numpy as np

__all__ = ["float_list"]


def float_list(a) -> list:
    """An array (any shape) as nested lists of Python floats."""
    return np.asarray(a, dtype=float).tolist()
