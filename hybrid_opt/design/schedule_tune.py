"""Choose each cell's ``n`` of a gain schedule on the sampled loop it will run in.

:func:`hybrid_opt.design.schedule.design_schedule` picks ``n`` per cell by the worst
tracking ``J`` of the *continuous* one-period maps (the lifted map, with ``sample_time``,
only filters by stability).  On the 1 kHz loop with a sensor delay that ranking is wrong:
``rigid-1dof-pd`` at its defaults, delay 1 ms, picks ``n = 0.4`` in free space (lifted
``rho`` 0.46, ``J`` 3e-10) whose sampled run tracks the desired impedance with an RMS error
of 0.093 against 0.0014 at ``n = 0.2`` (both :func:`hybrid_opt.simulate.simulate` and
:mod:`hybrid_opt.simulate.scenario` give these numbers).  :func:`tune_schedule` re-ranks
``n`` per cell by what the controller sees: a sampled scenario run
(:func:`hybrid_opt.simulate.scenario.scenario_run`) from free space onto a surface of the
cell's stiffness at both cell ends (free space for ``k_e = 0``), with the schedule's delay
and the given noise, the gain ``K_switch`` (3.94) the Moore-Penrose design at the cell's
centre (:func:`~hybrid_opt.design.moore_penrose.moore_penrose_gain`, as the schedule).  The
candidates of a cell are its own ``(n, K_switch)`` for every ``n`` of the grid, then every
other cell's (a gain designed at another ``k_e`` may be the one the sampled loop keeps
stable here: with a 1 ms delay only the free-space design survives at 1e4 N/m); the one
with the least worst RMS against the desired impedance wins (an unstable run scores
``inf``; where every candidate is unstable the cell keeps its design).  Cost: cells x
candidates x 2 runs of :data:`TUNE_DURATION` s (4 cells, 5 n: about 30 s).  The result is
not certified (``certified`` and ``dwell_periods`` None): run
:func:`hybrid_opt.design.schedule.certify_schedule` on it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hybrid_opt.design.moore_penrose import UnboundedGainError, moore_penrose_gain
from hybrid_opt.design.schedule import GainSchedule, ScheduleError
from hybrid_opt.estimate import RLSEstimator
from hybrid_opt.profile import parse_profile
from hybrid_opt.simulate.scenario import FixedGains, scenario_params, scenario_run

__all__ = ["tune_schedule", "TUNE_DURATION", "SURFACE"]

#: length of each tuning run (s): free flight, impact at ~0.1 s, settling
TUNE_DURATION = 0.6
#: surface position of the tuning runs (the link starts at 0 and moves to x_0 = 1)
SURFACE = 0.5


def _score(model: str, k: float, n: float, k_switch, p: np.ndarray, *, delta: float,
           dt: float, delay: float, noise: float, seed: int) -> float:
    seg = [{"x_from": SURFACE, "x_to": 100.0, "k_e": float(k)}]
    run = scenario_run(model, parse_profile(seg), FixedGains(n, tuple(k_switch)),
                       RLSEstimator(), controller="hybrid", delta=delta,
                       duration=TUNE_DURATION, dt=dt, delay=delay, noise=noise, seed=seed, p=p)
    m = run.metrics
    return m["rms"] if m["stable"] else math.inf


def tune_schedule(s: GainSchedule, *, dt: float = 0.001, delay: float | None = None,
                  noise: float = 0.0, n_grid=None, seed: int = 0) -> tuple[GainSchedule, list]:
    """Re-choose each cell's ``n`` (and its gains) on the sampled loop (module doc).

    Parameters
    ----------
    s : GainSchedule
        The schedule (its model, parameters, ``delta``, cells).
    dt, delay, noise, seed
        The sampled loop of the tuning runs (``delay`` default: the schedule's).
    n_grid : sequence of float, optional
        Admittance fractions tried (default: the schedule's ``n_grid``).

    Returns
    -------
    GainSchedule, list of dict
        The tuned schedule (uncertified) and, per cell, the worst RMS of every ``n`` tried.
    """
    ns = tuple(s.n_grid if n_grid is None else n_grid)
    if not ns or not all(isinstance(v, int | float) and 0 < v <= 1 for v in ns):
        raise ScheduleError(f"n_grid must be numbers in (0, 1], got {list(ns)}")
    d = s.delay if delay is None else float(delay)
    p = scenario_params(s.model, None, dict(s.params))
    P = round(s.delta / dt)
    candidates = []  # (n, K_h, K_switch, gamma) per cell: Moore-Penrose at its centre
    for c in s.cells:
        row = []
        for n_req in ns:
            n = round(n_req * P) / P
            try:
                g = moore_penrose_gain(s.model, delta=s.delta, n=n, k_e=c.ke_design,
                                       desired=s.desired, **s.params)
            except UnboundedGainError:
                continue
            row.append((float(n), tuple(float(v) for v in np.ravel(g.K_h)),
                        tuple(float(v) for v in np.ravel(g.K_switch)), g.gamma))
        candidates.append(row)
    cells, report = [], []
    for j, c in enumerate(s.cells):
        # this cell's designs first, then every other cell's (a gain designed elsewhere may
        # be the one the sampled loop keeps stable here)
        pool = candidates[j] + [g for i, row in enumerate(candidates) if i != j for g in row]
        if not candidates[j]:
            raise ScheduleError(f"no n of {list(ns)} gives a bounded gain in the cell "
                                f"[{c.ke_lo:g}, {c.ke_hi:g}]")
        best, scores = None, []
        for n, k_h, K, gamma in pool:
            worst = max(_score(s.model, k, n, K, p, delta=s.delta, dt=dt, delay=d,
                               noise=noise, seed=seed) for k in (c.ke_lo, c.ke_hi))
            scores.append({"n": n, "k_switch": list(K), "rms": worst})
            if best is None or worst < best[0]:
                best = (worst, replace(c, n=n, k_h=k_h, k_switch=K, gamma=gamma, rho_max=None,
                                       rho_max_error=None, tracking=None))
        if not math.isfinite(best[0]):
            best = (best[0], c)  # nothing stable on the sampled loop: keep the design's
        cells.append(best[1])
        report.append({"ke_lo": c.ke_lo, "ke_hi": c.ke_hi, "n": best[1].n,
                       "rms": best[0], "tried": scores})
    out = replace(s, cells=tuple(cells), certified=None, dwell_periods=None, certificate=None,
                  extra=dict(s.extra) | {"tuned": {"dt": dt, "delay": d, "noise": noise,
                                                   "duration": TUNE_DURATION}})
    return out, report
