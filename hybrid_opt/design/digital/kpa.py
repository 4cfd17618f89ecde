"""The measured-force gain ``K_pa`` of (6.20) designed on the digital loop's ``Phi``.

The continuous design (:func:`hybrid_opt.design.kpa.optimal_kpa`) picks ``K_pa`` by the
simulated soft/hard tracking objective ``J`` and reports ``rho`` of the bilateral linear
model (:func:`hybrid_opt.design.kpa.linear_rho`, where hard contact is unstable for every
thesis ``K_pa``). On the digital loop the reset ``xdot_d = K_switch X_i(y_(k-d)) + K_pa
F_(k-d)`` is applied at the reset sample to the delayed measurements
(:mod:`hybrid_opt.digital.lifted`, model :data:`hybrid_opt.design.kpa.LINEAR_MODEL` with the
bilateral spring, ``K_switch`` the continuous design's), and the digital ``K_pa`` is the
one that keeps that loop the most stable over the environments::

    K_pa* = argmin over [lo, hi] of  max_env rho(Phi(K_pa; k_e_env)),

found as the continuous design finds its optimum (:func:`hybrid_opt.design.kpa.refine_scan`:
a scan of the bounds, a dense scan of the bracket, bounded Brent). In the same run the
continuous ``K_pa`` is applied to the same loop; the tracking of both is the continuous
design's ``J`` with the sampled, delayed controller (:class:`hybrid_opt.design.kpa.
KpaObjective` at ``sample_time``, ``delay``: the nonlinear ``lwr-joint`` on the unilateral
surface). The objective is stability, not ``J``: unlike ``gamma`` and ``K_h`` the digital
``K_pa`` does not tend to the continuous one as ``T_s -> 0``; it bounds the continuous
choice from below in ``max rho(Phi)`` (the scan contains the continuous value).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from hybrid_opt.design.context import DesignError
from hybrid_opt.design.kpa import (
    DEFAULT_BOUNDS,
    DEFAULT_ENVIRONMENTS,
    LINEAR_MODEL,
    KpaObjective,
    optimal_kpa,
    refine_scan,
)
from hybrid_opt.digital.lifted import sampled_loop, sampled_rho_grid, schedule

__all__ = ["DigitalKpa", "digital_kpa", "phi_rho_kpa", "SCAN_POINTS"]

#: scan of the K_pa bounds on Phi (each point: one lifted map per environment)
SCAN_POINTS = 21


@dataclass(frozen=True)
class DigitalKpa:
    """Result of :func:`digital_kpa`: per design ``k_pa``, ``rho`` (max over the
    environments of ``rho(Phi)``), ``rho_env`` and ``tracking`` (``J`` on the sampled,
    delayed simulation; None if a run diverges)."""

    desired: str
    n: float
    delta: float
    sample_time: float
    delay: float
    preset: str
    environments: dict
    bounds: tuple
    K_switch: list
    digital: dict
    continuous_applied: dict
    solver: dict

    def to_dict(self) -> dict:
        """The result as a JSON-ready dict (``bounds`` as a list)."""
        d = asdict(self)
        d["bounds"] = list(self.bounds)
        return d


def phi_rho_kpa(k_pa: float, *, K_switch, environments: dict, delta: float, n: float,
                sample_time: float, delay: int, preset: str, **params) -> dict:
    """``rho(Phi)`` per environment of :data:`LINEAR_MODEL` with the reset ``K_switch``,
    ``k_pa`` (module doc; ``delay`` in samples).

    Parameters
    ----------
    k_pa : float
        The measured-force reset gain ``K_pa`` (6.20).
    K_switch : array_like
        Reset gain on the measured ``X_i`` at the reset sample.
    environments : dict
        Name -> joint stiffness (Nm/rad) of each contact.
    delta, n : float
        Period (s) and admittance fraction.
    sample_time : float
        ``T_s`` (s).
    delay : int
        Sensor delay in samples.
    preset : str
        Parameter preset (6.5).
    **params
        Parameter overrides.
    """
    lp = sampled_loop(LINEAR_MODEL, preset, k_h=np.ravel(K_switch), k_pa=float(k_pa), **params)
    r = sampled_rho_grid(lp, delta, [n], list(environments.values()), sample_time, delay)[0][0]
    return {k: float(v) for k, v in zip(environments, r, strict=True)}


def digital_kpa(*, desired: str = "passive", gamma: float | None = None, n: float = 1.0,
                delta: float = 0.025, environments: dict | None = None,
                bounds: tuple[float, float] = DEFAULT_BOUNDS, duration: float = 3.0,
                preset: str = "6.5", sample_time: float, delay: float = 0.0,
                scan_points: int = SCAN_POINTS, continuous=None, **params) -> DigitalKpa:
    """``K_pa`` (6.20) minimising ``max_env rho(Phi)`` of the digital loop (module doc).

    Parameters
    ----------
    desired, gamma, n, delta, environments, bounds, duration, preset, **params
        As for :func:`hybrid_opt.design.kpa.optimal_kpa` (``n`` rounded to whole samples).
    sample_time, delay : float
        The digital loop (s; the delay a whole number of samples).
    scan_points : int
        Points of the scan on ``Phi``.
    continuous : hybrid_opt.design.kpa.KpaDesign, optional
        The continuous design if already computed (default: computed here).

    Raises
    ------
    DesignError, hybrid_opt.digital.lifted.LiftedInputError
        Invalid input.
    KpaSolveError
        The continuous design or the refinement fails.
    """
    env = dict(DEFAULT_ENVIRONMENTS if environments is None else environments)
    if not isinstance(scan_points, int) or scan_points < 3:
        raise DesignError("scan_points must be an integer >= 3")
    sch = schedule(delta, n, sample_time, delay)
    cont = continuous or optimal_kpa(desired=desired, gamma=gamma, n=sch.n, delta=delta,
                                     environments=env, bounds=bounds, duration=duration,
                                     preset=preset, **params)
    if not math.isclose(cont.n, sch.n) or cont.environments != {k: float(v)
                                                                for k, v in env.items()}:
        raise DesignError(f"continuous: a K_pa design at n={sch.n:g} with the same "
                          "environments is needed")
    lo, hi = (float(b) for b in cont.bounds)
    kw = dict(K_switch=cont.K_switch, environments=env, delta=delta, n=sch.n,
              sample_time=sch.sample_time, delay=sch.delay, preset=preset, **params)

    def worst(v: float) -> float:
        return max(phi_rho_kpa(v, **kw).values())

    grid = np.unique(np.r_[np.linspace(lo, hi, scan_points), cont.k_pa])
    vals = np.array([worst(float(v)) for v in grid])
    k_opt, r_opt, info, _ = refine_scan(worst, grid, vals, scan_points)
    obj = KpaObjective(n=sch.n, delta=delta, environments=env, K_h=cont.K_switch,
                       duration=duration, preset=preset, overrides=params,
                       sample_time=sch.sample_time, delay=sch.delay * sch.sample_time)
    scale = obj.scale(cont.params)

    def entry(v: float) -> dict:
        J, rms = obj(v, scale)
        rho = phi_rho_kpa(v, **kw)
        return {"k_pa": float(v), "spectral_radius": max(rho.values()), "rho_env": rho,
                "tracking": J if math.isfinite(J) else None,
                "rms_deg": {k: (x if math.isfinite(x) else None) for k, x in rms.items()}}

    return DigitalKpa(desired=cont.desired, n=float(sch.n), delta=float(delta),
                      sample_time=sch.sample_time, delay=sch.delay * sch.sample_time,
                      preset=preset, environments=dict(cont.environments),
                      bounds=(lo, hi), K_switch=list(cont.K_switch), digital=entry(k_opt),
                      continuous_applied={**entry(cont.k_pa),
                                          "tracking_continuous_design": cont.objective,
                                          "rho_linear_continuous": dict(cont.rho_linear)},
                      solver={**info, "objective": "max over environments of rho(Phi)",
                              "best": float(r_opt)})
