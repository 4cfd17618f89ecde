"""The step schedule of a run (mode, resets, sensor updates per output step) and the
divergence check, shared by the 1-DOF and N-DOF simulators."""

from __future__ import annotations

import numpy as np

from hybrid_opt.digital.laws import ModelLaws
from hybrid_opt.simulate.options import (
    Options,
    SimulationDivergedError,
    SimulationInputError,
    whole,
)

__all__ = ["DIVERGENCE_FACTOR", "MAX_OUTPUT_BYTES", "output_bytes", "step_grid",
           "switch_schedule", "check_divergence", "divergence_time", "growth_divergence",
           "GROWTH_FACTOR", "GROWTH_PERIODS"]

#: ``|state|`` beyond this multiple of the problem's length scale counts as divergence
DIVERGENCE_FACTOR = 1e6


#: largest estimated size of a run's arrays (schedules, states, outputs) before refusing
MAX_OUTPUT_BYTES = 2 * 1024**3


def output_bytes(steps: int, nz: int) -> int:
    """Estimated bytes of a run's arrays: ``8 (24 + 6 nz)`` per step (float64 schedules,
    states, controls and outputs; measured 275 B/step for ``rigid-1dof-pd``, nz = 2).

    Parameters
    ----------
    steps : int
        Output steps of the run.
    nz : int
        Plant coordinates.
    """
    return 8 * (24 + 6 * int(nz)) * (int(steps) + 1)


def _size(b: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if b < 1000 or unit == "PB":
            return f"{b:.3g} {unit}"
        b /= 1000
    return f"{b:.3g} PB"


def step_grid(o: Options, laws: ModelLaws) -> dict:
    """Step counts and schedules; every inconsistency is a one-line error (a run whose
    arrays would exceed :data:`MAX_OUTPUT_BYTES` too, before anything is allocated).

    Parameters
    ----------
    o : Options
        The run's options.
    laws : ModelLaws
        The model's digital laws.
    """
    steps = whole(o.duration, o.dt, "duration", "dt")
    need = output_bytes(steps, 8 if laws is None else laws.nz)
    if need > MAX_OUTPUT_BYTES:
        raise SimulationInputError(
            f"duration {o.duration:g} s at dt {o.dt:g} s is {steps:.3g} steps: the run would "
            f"need about {_size(need)} of memory (limit {_size(MAX_OUTPUT_BYTES)}); shorten "
            f"--duration or coarsen --dt (at most {MAX_OUTPUT_BYTES // (need // (steps + 1)):.3g} "
            "steps)")
    sample = 1 if o.continuous else whole(o.sample_time, o.dt, "sample_time", "dt")
    ts = o.dt * sample
    delay = 0 if o.continuous else whole(o.delay, ts, "delay", "sample_time")
    idx = np.arange(steps)
    update = (idx % sample == 0)
    j = idx // sample
    mode = np.zeros(steps)
    reset = np.zeros(steps)
    if o.controller == "admittance":
        mode[:] = 1
    elif o.controller == "hybrid":
        step_name = "dt" if o.continuous else "sample_time"
        period = whole(o.delta, ts, "delta", step_name)
        n_adm = whole(o.n * o.delta, ts, "n*delta", step_name)
        n_imp = period - n_adm
        phase = j % period
        mode = (phase >= n_imp).astype(float)
        if n_adm > 0:
            reset = ((phase == n_imp) & update).astype(float)
    return {"steps": steps, "sample": sample, "delay": delay, "update": update.astype(float),
            "mode": mode, "reset": reset}


def check_divergence(t: np.ndarray, states: np.ndarray, scale: float) -> int | None:
    """Index of the first output sample with a state not finite or beyond
    :data:`DIVERGENCE_FACTOR` ``* scale`` (None if none).

    Parameters
    ----------
    t : numpy.ndarray
        Output times.
    states : numpy.ndarray
        States per output time (rows).
    scale : float
        The problem's length scale (m or rad).
    """
    bad = ~np.isfinite(states) | (np.abs(states) > DIVERGENCE_FACTOR * scale)
    rows = np.nonzero(bad.any(axis=0))[0]
    return int(rows[0]) if rows.size else None


#: a per-period increment this many times the first period's counts as unbounded growth
GROWTH_FACTOR = 100.0
#: ... when it has also grown in this many consecutive periods
GROWTH_PERIODS = 4


def growth_divergence(states: np.ndarray, period: int) -> int | None:
    """Index of the first output sample of a run whose motion grows without bound (None if
    none): the per-period peak increment ``max_t |x(t) - x(t - delta)|`` over a period of
    ``period`` output steps (zero on a periodic orbit, the periodic part of the motion)
    has grown in :data:`GROWTH_PERIODS` consecutive periods and is
    :data:`GROWTH_FACTOR` times that of the first period: a loop with ``rho > 1`` (the
    lifted map of :mod:`hybrid_opt.digital.arms`) gets there after ``log(100) / log(rho)``
    periods, one whose state stays below the absolute bound of :func:`check_divergence`
    included. ``states`` is ``(signals, samples)``.

    Parameters
    ----------
    states : numpy.ndarray
        The run's outputs, ``(signals, samples)``.
    period : int
        The switching period ``delta`` in output steps (>= 1; fewer than
        ``GROWTH_PERIODS + 2`` periods of samples: None).
    """
    X = np.asarray(states, dtype=float)
    if period < 1 or X.shape[1] < (GROWTH_PERIODS + 2) * period:
        return None
    d = np.abs(X[:, period:] - X[:, :-period]).max(axis=0)
    k = d.size // period
    inc = d[:k * period].reshape(k, period).max(axis=1)
    first = inc[0]
    if not first > 0:
        first = np.finfo(float).tiny
    for j in range(GROWTH_PERIODS, k):
        window = inc[j - GROWTH_PERIODS:j + 1]
        if inc[j] > GROWTH_FACTOR * first and np.all(np.diff(window) > 0):
            return int((j + 1) * period)
    return None


def switch_schedule(grid: dict, steps: int):
    """``(mode, prev, switch, res_mode)`` of a run's schedule (:func:`step_grid`): the mode per
    step, the mode before it, where a switch (or a reset at n = 1) happens, and the mode
    per output time (the last one repeated).

    Parameters
    ----------
    grid : dict
        The run's step grid (:func:`step_grid`).
    steps : int
        Number of steps.
    """
    mode = grid["mode"]
    prev = np.concatenate([[mode[0]], mode[:-1]])
    switch = ((mode != prev) | (grid["reset"] > 0)) & (np.arange(steps) > 0)
    return mode, prev, switch, np.append(mode, mode[-1])


def divergence_time(o: Options, label: str, t: np.ndarray, div: int | None,
                    scale: float) -> float | None:
    """Time of the first divergent sample ``div`` (None if none); raises the plain-message
    :class:`SimulationDivergedError` unless ``o.on_diverge == "truncate"``.

    Parameters
    ----------
    o : Options
        The run's options (``on_diverge``).
    label : str
        The run's name, for the message.
    t : numpy.ndarray
        Output times.
    div : int or None
        Index of the first divergent sample (:func:`check_divergence`).
    scale : float
        The problem's length scale, for the message.
    """
    if div is None:
        return None
    when = float(t[div])
    if o.on_diverge == "raise":
        raise SimulationDivergedError(
            f"{o.controller} run of {label} diverged at t = {when:.6g} s "
            f"(state beyond {DIVERGENCE_FACTOR * scale:g} or not finite)")
    return when
