"""Sweeps that go on past an infeasible point (issue 14 item 6).

A design sweep (the gain grids, the ``gamma(n)`` sweep, Monte Carlo, the robust starts, the
certificate map) reports a point where the design or its evaluation fails as a row
``{..., "feasible": false, "reason": ..., "spectral_radius_best": ...}`` (the best spectral
radius reached there, ``None`` if none was) and goes on; only a sweep in which no point
succeeded is an error (:func:`require_feasible`).
"""

from __future__ import annotations

import math

import numpy as np

from hybrid_opt.design.context import DesignError
from symbolic.errors import HybridOptError

__all__ = ["POINT_FAILURES", "guarded", "infeasible_row", "require_feasible", "finite_or_none",
           "describe"]

#: what makes one point of a sweep infeasible (not a bad input: inputs are checked before)
POINT_FAILURES = (HybridOptError, np.linalg.LinAlgError, FloatingPointError)


def finite_or_none(value) -> float | None:
    """``float(value)``, or ``None`` for a missing or non-finite value (JSON ``null``)."""
    if value is None:
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def infeasible_row(reason: str, best_rho=None, **where) -> dict:
    """The row of an infeasible point: ``where`` (e.g. ``n``, ``k_e``), ``feasible`` false,
    the ``reason`` and ``spectral_radius_best`` (the best ``rho`` reached, or ``None``).

    Parameters
    ----------
    reason : str
        Why the point has no design.
    best_rho : float, optional
        The best spectral radius reached.
    **where
        The point's coordinates (``n``, ``k_e``, ...).
    """
    return {**where, "feasible": False, "reason": str(reason),
            "spectral_radius_best": finite_or_none(best_rho)}


def guarded(func, *args) -> tuple:
    """Worker wrapper: ``(func(*args), None, None)``, or ``(None, reason, best_rho)`` when the
    point fails with one of :data:`POINT_FAILURES` (``best_rho``: the exception's
    ``best_rho`` attribute if it has one, else ``None``; picklable: a module-level
    function).

    Parameters
    ----------
    func : callable
        A module-level (picklable) point task.
    *args
        Its arguments.
    """
    try:
        return func(*args), None, None
    except POINT_FAILURES as exc:
        return None, str(exc) or type(exc).__name__, getattr(exc, "best_rho", None)


def require_feasible(reasons, what: str) -> None:
    """Raise :class:`~hybrid_opt.design.context.DesignError` if every entry of ``reasons``
    (``None`` for a point that succeeded) is a failure: ``no <what> (<first reason>)``, or
    the reason alone for a sweep of one point.

    Parameters
    ----------
    reasons : sequence of str or None
        One per point: None where the point succeeded.
    what : str
        What the design makes (``"gain"``, ``"certificate"``), for the message.
    """
    reasons = list(reasons)
    if reasons and all(r is not None for r in reasons):
        raise DesignError(reasons[0] if len(reasons) == 1 else
                          f"no {what} ({reasons[0]})")


def describe(row: dict) -> str:
    """One line of text for an infeasible row: ``infeasible: reason (best rho x)``."""
    best = row.get("spectral_radius_best")
    tail = "" if best is None else f" (best rho {best:.6g})"
    return f"infeasible: {row['reason']}{tail}"
