"""Settings of one robust-design start (:class:`RobustSettings`) and their validation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hybrid_opt.design.context import DesignError
from hybrid_opt.models.inputs import validate_inputs

__all__ = ["RobustSettings", "check_common", "check_bounds"]


@dataclass(frozen=True)
class RobustSettings:
    """Everything a worker needs to run one robust NLP start, except the start itself.

    Built (and validated) by :func:`hybrid_opt.design.robust.robust_range` and
    :func:`hybrid_opt.design.robust.robust_minimax` from their arguments (see there); the
    start values ``n_start`` (and ``delta_start``) are passed next to it, one task each.
    ``ke_cap``, ``track_tol``, ``k_nominal`` and ``baseline_n`` are used by the range
    design, ``ke_range`` by the minimax design.
    """

    model: object  # a model id or a resolved hybrid_opt.models.loop.Loop
    preset: str | None
    params: dict
    desired: str | None
    periods: int
    delta: float
    n_bounds: tuple[float, float] | None
    delta_bounds: tuple[float, float] | None
    points: int
    margin: float
    ipopt: dict | None = None
    ke_cap: float | None = None
    track_tol: float | None = None
    k_nominal: tuple = field(default=(0.0,))
    baseline_n: float | None = None
    ke_range: tuple[float, float] | None = None


def check_common(delta, n, margin, points, periods) -> np.ndarray:
    """Check the inputs every robust design shares; the ``n`` values as a flat array.

    Parameters
    ----------
    delta : float
        Period (s), a scalar.
    n : float or array_like
        Admittance fraction(s), not empty, each in [0, 1].
    margin : float
        Stability margin, ``rho <= 1 - margin``, in [0, 1).
    points : int
        Design-grid size, 3 to 400.
    periods : int
        Periods of the tracking objective, >= 1.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    DesignError
        The first input out of range, named.
    """
    ns = np.atleast_1d(np.asarray(n, dtype=float)).reshape(-1)
    if ns.size == 0:
        raise DesignError("n must not be empty")
    validate_inputs(delta=delta, n=ns)
    if np.ndim(delta) != 0:
        raise DesignError("delta must be a scalar")
    if not (0.0 <= margin < 1.0):
        raise DesignError(f"margin must lie in [0, 1), got {margin!r}")
    if not (isinstance(points, int | np.integer) and 3 <= points <= 400):
        raise DesignError(f"points must be an integer in [3, 400], got {points!r}")
    if not (isinstance(periods, int | np.integer) and periods >= 1):
        raise DesignError(f"periods must be an integer >= 1, got {periods!r}")
    return ns


def check_bounds(b, name: str, lo: float, hi: float) -> tuple[float, float] | None:
    """Check an optional bound pair ``(lo, hi)`` inside ``[lo_limit, hi_limit]``.

    Parameters
    ----------
    b : pair of float or None
        The bounds given (None: the variable is fixed).
    name : str
        Option name for the error message (``n_bounds``, ``delta_bounds``).
    lo, hi : float
        The admissible range: ``lo <= b[0] < b[1] <= hi``.

    Returns
    -------
    tuple of float or None

    Raises
    ------
    DesignError
        ``b`` is not a pair of numbers or leaves the range.
    """
    if b is None:
        return None
    try:
        a, c = (float(v) for v in b)
    except (TypeError, ValueError):
        raise DesignError(f"{name} must be a pair (lo, hi), got {b!r}") from None
    if not (lo <= a < c <= hi):
        raise DesignError(f"{name} must satisfy {lo:g} <= lo < hi <= {hi:g}, got {b!r}")
    return a, c


