"""Plain JSON values of numpy data (for the results' ``to_dict()``)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["float_list", "finite_or_none"]


def float_list(a) -> list:
    """An array (any shape) as nested lists of Python floats."""
    return np.asarray(a, dtype=float).tolist()


def finite_or_none(v):
    """``v`` with every non-finite float (inf: a diverging run's tracking, an unstable
    objective; nan) replaced by None, recursively through dicts, lists and tuples: strict
    JSON, where ``null`` means "no finite value"."""
    if isinstance(v, dict):
        return {k: finite_or_none(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [finite_or_none(x) for x in v]
    if isinstance(v, float | np.floating) and not math.isfinite(float(v)):
        return None
    return v
