"""Results of the robust designs (:mod:`hybrid_opt.design.robust`) and their JSON form."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = ["RobustRange", "RobustMinimax", "to_json"]


@dataclass(frozen=True)
class RobustRange:
    """Result of :func:`robust_range` (widest stable ``k_e`` interval ``[0, k_max]``).

    ``k_max_nlp`` is the largest level the NLP made stable with the margin; ``k_max`` the
    end of the design's first stable interval (first ``rho >= 1``, bisected, at least
    ``k_max_nlp``), verified on a grid 10x finer than ``points`` (cut back to the last stable
    fine point if needed, ``shrunk``); ``rho``/``rho_fine`` are ``rho(A)`` at the optimum on
    ``k_e`` (``points`` values) and the 10x finer ``k_e_fine`` of ``[0, k_max]``.
    ``baseline``: the thesis design (Moore-Penrose gain scheduled on ``k_e`` at
    ``baseline_n``; ``k_max_fixed``: that gain fixed at ``k_nominal[0]``; for models without
    a reset input the open map at ``baseline_n``).  ``widening = k_max / baseline k_max``.
    """

    model: str
    objective: str
    delta: float
    n: float
    K_h: list | None
    k_max_nlp: float
    k_max: float
    shrunk: bool
    verified: bool
    at_cap: bool
    k_e: list
    rho: list
    k_e_fine: list
    rho_fine: list
    tracking_nominal: float | None
    tracking_bound: float | None
    baseline: dict
    widening: float
    widening_fixed: float | None
    solver: dict
    settings: dict
    params: dict
    starts: list = field(default_factory=list)


@dataclass(frozen=True)
class RobustMinimax:
    """Result of :func:`robust_minimax` (worst-case tracking over ``[k_lo, k_hi]``).

    ``worst`` is the NLP's ``t``; ``worst_fine`` the maximum of ``J`` on the 10x finer grid;
    ``baseline`` holds ``J`` and ``rho`` of the thesis's scheduled Moore-Penrose gain and of
    the best fixed Moore-Penrose gain on both grids.  ``improvement = baseline worst_fine /
    worst_fine`` (against the scheduled gain).
    """

    model: str
    objective: str
    delta: float
    n: float
    K_h: list
    worst: float
    worst_fine: float
    verified: bool
    k_e: list
    tracking: list
    rho: list
    k_e_fine: list
    tracking_fine: list
    rho_fine: list
    baseline: dict
    improvement: float
    improvement_fixed: float
    solver: dict
    settings: dict
    params: dict
    starts: list = field(default_factory=list)


def to_json(r: RobustRange | RobustMinimax) -> dict:
    """JSON document (plain floats, lists, dicts) of a robust result."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if isinstance(v, np.floating | np.integer):
            return float(v)
        if isinstance(v, float) and not np.isfinite(v):
            return None
        return v

    return {"method": "robust", **clean(asdict(r))}
