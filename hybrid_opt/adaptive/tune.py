"""Choose each cell's ``n`` of a gain schedule on the sampled loop it will run in.

:func:`hybrid_opt.adaptive.schedule.design_schedule` picks ``n`` per cell by the worst
tracking ``J`` of the *continuous* one-period maps (the lifted map, with ``sample_time``,
only filters by stability).  On the 1 kHz loop with a sensor delay that ranking is wrong:
``rigid-1dof-pd`` at its defaults, delay 1 ms, picks ``n = 0.4`` in free space (lifted
``rho`` 0.46, ``J`` 3e-10) whose sampled run tracks the desired impedance with an RMS error
of 0.093 against 0.0014 at ``n = 0.2`` (both :func:`hybrid_opt.simulate.simulate` and
:mod:`hybrid_opt.adaptive.runner` give these numbers).  :func:`tune_schedule` re-ranks
``n`` per cell by what the controller sees: a sampled scenario run
(:func:`hybrid_opt.adaptive.runner.scenario_run`) from free space onto a surface of the
cell's stiffness at both cell ends (free space for ``k_e = 0``), with the schedule's delay,
the given noise and the controller's mass estimate exact and off by ``mass_error`` either
way (worst of the three), the gain ``K_switch`` (3.94) the Moore-Penrose design at the
cell's centre (:func:`~hybrid_opt.design.moore_penrose.moore_penrose_gain`, as the schedule).  The
candidates of a cell are its own ``(n, K_switch)`` for every ``n`` of the grid, then every
other cell's (a gain designed at another ``k_e`` may be the one the sampled loop keeps
stable here: with a 1 ms delay only the free-space design survives at 1e4 N/m); the one
with the least worst RMS against the desired impedance wins (an unstable run scores
``inf``; where every candidate has an unstable run, the one with the fewest, then the least
worst RMS of its stable runs).  Impedance control (``n = 0``, no reset) is always a
candidate: on a stiff surface with a delay and a mass error it is often the only stable
law (the thesis's motivation for the hybrid: impedance is robust on stiff contact).
Cost: cells x candidates x 2 runs of :data:`TUNE_DURATION` s (x 3 with a mass error; 4
cells, 5 n: about 30 s without).  The result is not certified (``certified`` and
``dwell_periods`` None): run :func:`hybrid_opt.adaptive.schedule.certify_schedule` on it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hybrid_opt.adaptive.estimator import RLSEstimator
from hybrid_opt.adaptive.profile import parse_profile
from hybrid_opt.adaptive.runner import FixedGains, scenario_params, scenario_run
from hybrid_opt.adaptive.schedule import GainSchedule, ScheduleError
from hybrid_opt.design.moore_penrose import UnboundedGainError, moore_penrose_gain
from hybrid_opt.digital.laws import model_laws

__all__ = ["tune_schedule", "TUNE_DURATION", "SURFACE", "MASS_ERROR"]

#: length of each tuning run (s): free flight, impact at ~0.1 s, settling
TUNE_DURATION = 0.6
#: surface position of the tuning runs (the link starts at 0 and moves to x_0 = 1)
SURFACE = 0.5
#: default relative error of m_hat the tuning runs cover (the thesis's simulations use an
#: 80 % mass estimate, 2.8)
MASS_ERROR = 0.2


def _score(model: str, k: float, n: float, k_switch, p: np.ndarray, *, delta: float,
           dt: float, delay: float, noise: float, seed: int) -> float:
    seg = [{"x_from": SURFACE, "x_to": 100.0, "k_e": float(k)}]
    run = scenario_run(model, parse_profile(seg), FixedGains(n, tuple(k_switch)),
                       RLSEstimator(), controller="hybrid", delta=delta,
                       duration=TUNE_DURATION, dt=dt, delay=delay, noise=noise, seed=seed, p=p)
    m = run.metrics
    return m["rms"] if m["stable"] else math.inf


def tune_schedule(s: GainSchedule, *, dt: float = 0.001, delay: float | None = None,
                  noise: float = 0.0, n_grid=None, seed: int = 0,
                  mass_error: float = MASS_ERROR) -> tuple[GainSchedule, list]:
    """Re-choose each cell's ``n`` (and its gains) on the sampled loop (module doc).

    Parameters
    ----------
    s : GainSchedule
        The schedule (its model, parameters, ``delta``, cells).
    dt, delay, noise, seed
        The sampled loop of the tuning runs (``delay`` default: the schedule's).
    mass_error : float
        Relative error of the controller's mass estimate ``m_hat`` in ``[0, 1)``: each
        candidate is scored by its worst run over ``m_hat = m (1 - e), m, m (1 + e)`` (0:
        the exact ``m_hat`` only).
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
    if isinstance(mass_error, bool) or not isinstance(mass_error, int | float) \
            or not 0 <= mass_error < 1:
        raise ScheduleError(f"mass_error must be a number in [0, 1), got {mass_error!r}")
    p = scenario_params(s.model, None, dict(s.params))
    m = float(p[model_laws(s.model).param_names.index("m")])
    ps = [p] + ([scenario_params(s.model, None, dict(s.params), m_hat=m * (1 + f))
                 for f in (-mass_error, mass_error)] if mass_error else [])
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
        if not candidates[j]:
            raise ScheduleError(f"no n of {list(ns)} gives a bounded gain in the cell "
                                f"[{c.ke_lo:g}, {c.ke_hi:g}]")
        first = candidates[j][0]
        impedance = (0.0, (0.0,) * len(first[1]), (0.0,) * len(first[2]), None)
        pool = candidates[j] + [g for i, row in enumerate(candidates) if i != j for g in row]
        best, scores = None, []
        for n, k_h, K, gamma in [*pool, impedance]:
            runs = [_score(s.model, k, n, K, pm, delta=s.delta, dt=dt, delay=d, noise=noise,
                           seed=seed) for k in (c.ke_lo, c.ke_hi) for pm in ps]
            worst = max(runs)
            # fewest unstable runs first, then the least worst RMS of the stable ones
            rank = (sum(not math.isfinite(r) for r in runs),
                    max((r for r in runs if math.isfinite(r)), default=math.inf))
            scores.append({"n": n, "k_switch": list(K), "rms": worst})
            if best is None or rank < best[0]:
                best = (rank, worst, replace(c, n=n, k_h=k_h, k_switch=K, gamma=gamma,
                                             rho_max=None, rho_max_error=None, tracking=None))
        cells.append(best[2])
        report.append({"ke_lo": c.ke_lo, "ke_hi": c.ke_hi, "n": best[2].n,
                       "rms": best[1], "tried": scores})
    out = replace(s, cells=tuple(cells), certified=None, dwell_periods=None, certificate=None,
                  extra=dict(s.extra) | {"tuned": {"dt": dt, "delay": d, "noise": noise,
                                                   "mass_error": float(mass_error),
                                                   "duration": TUNE_DURATION}})
    return out, report
