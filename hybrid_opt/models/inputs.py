"""Validation of the loop's scalar inputs: the period ``delta``, the duty cycle ``n`` (2.13)
and the environment stiffness ``k_e``, shared by every analysis and design."""

from __future__ import annotations

import numpy as np

from symbolic.errors import HybridOptError

__all__ = ["StabilityInputError", "validate_inputs"]


class StabilityInputError(HybridOptError):
    """A duty cycle, period or stiffness outside its valid range."""


def validate_inputs(*, delta=None, n=None, k_e=None) -> None:
    """Check ``n in [0, 1]``, ``delta > 0`` and ``k_e >= 0`` (scalars or arrays).

    Parameters
    ----------
    delta : float or array_like, optional
        Switching period (s); None: not checked.
    n : float or array_like, optional
        Admittance fraction; None: not checked.
    k_e : float or array_like, optional
        Environment stiffness (N/m); None: not checked.

    Raises
    ------
    StabilityInputError
        One-line message naming the valid range.
    """
    checks = (
        ("delta", delta, lambda a: a > 0, "delta must be > 0 (the period in s)"),
        ("n", n, lambda a: (a >= 0) & (a <= 1), "n must lie in [0, 1] (admittance fraction)"),
        ("k_e", k_e, lambda a: a >= 0, "k_e must be >= 0 (environment stiffness in N/m)"),
    )
    for name, value, ok, msg in checks:
        if value is None:
            continue
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise StabilityInputError(f"{name} must be a number, got {value!r}") from None
        if a.size == 0:
            raise StabilityInputError(f"{name} is empty")
        if not np.all(np.isfinite(a)):
            raise StabilityInputError(f"{msg}; got a non-finite value")
        bad = ~ok(a)
        if np.any(bad):
            raise StabilityInputError(f"{msg}; got {float(a[bad].flat[0]):g}")
