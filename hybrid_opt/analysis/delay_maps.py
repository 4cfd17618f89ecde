"""Maps of the digital loop over delay and gain: critical delay over (n, k_e), rho over
(K_p, delay).

Both are built from the lifted one-period map ``Phi`` of :mod:`hybrid_opt.digital.lifted` (its
module doc states the convention: measured ``x, xdot, F_ext`` delayed by ``d`` whole
samples, ZOH of the command and the force reading, reset at the first admittance sample
from the delayed measurements); the loop is stable iff ``rho(Phi) < 1``.

* :func:`critical_delay_map`: per grid point ``(n, k_e)`` the largest delay ``D T_s``
  such that every whole-sample delay ``0, T_s, ..., D T_s`` is stable (the delay margin of
  :func:`hybrid_opt.analysis.margins.margins`), NaN where the loop is unstable without delay, the
  cap where every delay up to the cap is stable.
* :func:`gain_delay_map`: ``rho(Phi)`` at one ``(n, k_e)`` over ``K_p x delay``, with
  ``K_d`` following the model's rule (recomputed from ``K_p`` unless a preset fixes it,
  :func:`hybrid_opt.analysis.margins.gain_columns`).
* :func:`gain_delay_crossings`: per whole-sample delay, the exact ``rho(Phi) = 1``
  crossings in ``K_p`` (log scan, then ``brentq``, as
  :func:`hybrid_opt.analysis.margins.margins` finds its critical gain): the delay is
  discrete, so these are the points of the boundary, not a contour interpolated between
  delay rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.analysis.margins import gain_columns, gain_crossings
from hybrid_opt.digital.lifted import (
    LiftedInputError,
    check_size,
    delay_samples,
    loop_rho,
    period_map,
    sampled_loop,
    sampled_rho_grid,
    schedule,
    step_stack_columns,
    stiffness_arg,
)
from symbolic.presets import get_preset

__all__ = ["DelayMap", "GainDelayMap", "GainCrossings", "critical_delay_map", "gain_delay_map",
           "gain_delay_crossings"]


@dataclass(frozen=True)
class DelayMap:
    """Critical delay (s) on ``n x k_e``; ``n_used`` the whole-sample n per row."""

    n: np.ndarray
    n_used: np.ndarray
    k_e: np.ndarray
    critical_delay: np.ndarray  # NaN: unstable at d = 0
    capped: np.ndarray  # True: stable at every delay up to the cap
    sample_time: float
    max_delay: float
    delta: float


@dataclass(frozen=True)
class GainDelayMap:
    """``rho(Phi)`` on ``K_p x delay`` at one point."""

    k_p: np.ndarray
    delay: np.ndarray  # seconds
    spectral_radius: np.ndarray  # (k_p, delay)
    n_used: float
    k_e: float | None
    sample_time: float
    delta: float


@dataclass(frozen=True)
class GainCrossings:
    """The ``rho(Phi) = 1`` crossings in ``K_p`` at one whole-sample delay.

    ``crossings`` in increasing ``K_p`` (N/m); ``stable_intervals`` the stable pieces of
    ``kp_range``; ``critical_gain`` the first stable -> unstable crossing from the low end
    (None if the low end is unstable or nothing crosses); ``capped``: stable at the top of
    ``kp_range`` (the largest stable gain is at least ``kp_range[1]``).
    """

    delay: float
    crossings: list
    stable_intervals: list
    critical_gain: float | None
    capped: bool
    kp_range: tuple


def critical_delay_map(model, *, delta: float, n, k_e, sample_time: float, max_delay: float,
                       preset: str | None = None, **params) -> DelayMap:
    """Delay margin of the digital loop on the grid ``n x k_e`` (module doc).

    Parameters
    ----------
    model, delta, sample_time, preset, **params
        As for :func:`hybrid_opt.digital.lifted.lifted_map`.
    n, k_e : array_like
        The grid (k_e in N/m).
    max_delay : float
        Cap of the search (s, a whole number of samples).

    Returns
    -------
    DelayMap
    """
    lp = sampled_loop(model, preset, **params)
    cap = delay_samples(max_delay, sample_time)
    ns = np.atleast_1d(np.asarray(n, float)).ravel()
    kes = np.atleast_1d(np.asarray(k_e, float)).ravel()
    stiffness_arg(lp, float(kes[0]))
    check_size(lp.laws, cap, ns.size * kes.size)
    ok_all = np.ones((ns.size, kes.size), bool)
    crit = np.full((ns.size, kes.size), np.nan)
    n_used = None
    for d in range(cap + 1):
        rho, n_used = sampled_rho_grid(lp, delta, ns, kes, sample_time, d)
        ok_all &= rho < 1
        crit[ok_all] = d * sample_time
        if not ok_all.any():
            break
    return DelayMap(n=ns, n_used=n_used, k_e=kes, critical_delay=crit,
                    capped=ok_all.copy(), sample_time=float(sample_time),
                    max_delay=cap * float(sample_time), delta=float(delta))


def gain_delay_map(model, *, delta: float, n: float, k_e: float | None, sample_time: float,
                   k_p, delays, preset: str | None = None, **params) -> GainDelayMap:
    """``rho(Phi)`` over ``K_p x delay`` at one ``(n, k_e)`` (module doc).

    Parameters
    ----------
    model, delta, n, k_e, sample_time, preset, **params
        As for :func:`hybrid_opt.digital.lifted.lifted_map`.
    k_p : array_like
        Position gains (N/m), > 0.
    delays : array_like
        Sensor delays (s), whole numbers of samples.

    Returns
    -------
    GainDelayMap
    """
    lp = sampled_loop(model, preset, **params)
    if "K_p" not in lp.laws.param_names:
        raise LiftedInputError(f"{lp.model} has no K_p")
    kps = np.atleast_1d(np.asarray(k_p, float)).ravel()
    if not (np.all(np.isfinite(kps)) and np.all(kps > 0)):
        raise LiftedInputError("k_p must be > 0 (N/m)")
    ke = stiffness_arg(lp, k_e)
    fixed = set(params) | (set(get_preset(preset).values) if preset is not None else set())
    P = gain_columns(lp, fixed, kps)
    p0, s = lp.at(ke)
    if lp.ke_index is not None:
        P[lp.ke_index] = p0[lp.ke_index]
    S = np.repeat(s[:, None], P.shape[1], axis=1)
    ds = [delay_samples(v, sample_time) for v in np.atleast_1d(np.asarray(delays, float))]
    out = np.empty((kps.size, len(ds)))
    n_used = float(n)
    for j, d in enumerate(ds):
        check_size(lp.laws, d, kps.size)
        sch = schedule(delta, n, sample_time, d * sample_time)
        n_used = sch.n
        out[:, j] = loop_rho(period_map(*step_stack_columns(lp, P, S, sample_time, d), sch),
                             lp.laws, d, sch)
    return GainDelayMap(k_p=kps, delay=np.array(ds, float) * sample_time, spectral_radius=out,
                        n_used=n_used, k_e=ke, sample_time=float(sample_time),
                        delta=float(delta))


def gain_delay_crossings(model, *, delta: float, n: float, k_e: float | None,
                         sample_time: float, delays, kp_range: tuple[float, float],
                         preset: str | None = None, points_per_decade: int = 40,
                         **params) -> list[GainCrossings]:
    """Exact ``rho(Phi) = 1`` crossings in ``K_p`` per delay at one ``(n, k_e)`` (module doc).

    Parameters
    ----------
    model, delta, n, k_e, sample_time, preset, **params
        As for :func:`hybrid_opt.digital.lifted.lifted_map`.
    delays : array_like
        Sensor delays (s), whole numbers of samples.
    kp_range : (float, float)
        ``0 < lo < hi`` (N/m), the range searched.
    points_per_decade : int
        Density of the log scan whose sign changes ``brentq`` refines (>= 10); a pair of
        crossings closer than one scan step can be missed.

    Returns
    -------
    list of GainCrossings
        One per delay, in the order given; ``K_d`` follows ``K_p`` as in
        :func:`gain_delay_map`.
    """
    lp = sampled_loop(model, preset, **params)
    if "K_p" not in lp.laws.param_names:
        raise LiftedInputError(f"{lp.model} has no K_p")
    lo, hi = (float(v) for v in kp_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise LiftedInputError(f"kp_range must be 0 < lo < hi, got {lo:g}:{hi:g}")
    if points_per_decade < 10:
        raise LiftedInputError("points_per_decade must be >= 10")
    ke = stiffness_arg(lp, k_e)
    fixed = set(params) | (set(get_preset(preset).values) if preset is not None else set())
    out = []
    for v in np.atleast_1d(np.asarray(delays, float)):
        d = delay_samples(float(v), sample_time)
        check_size(lp.laws, d)
        sch = schedule(delta, n, sample_time, d * sample_time)
        roots, intervals, critical, _ = gain_crossings(lp, fixed, ke, sch, (lo, hi),
                                                       int(points_per_decade))
        out.append(GainCrossings(delay=d * float(sample_time), crossings=roots,
                                 stable_intervals=intervals, critical_gain=critical,
                                 capped=bool(intervals and intervals[-1][1] >= hi),
                                 kp_range=(lo, hi)))
    return out
