"""Margins of the digital loop: how much delay, gain and sample time it survives.

For one operating point ``(n, k_e)`` of a 1-DOF model at a sample time ``T_s`` and a sensor
delay (:mod:`hybrid_opt.digital.lifted`, stable iff ``rho(Phi) < 1``):

* **critical delay**: the largest delay ``D T_s`` such that every whole-sample delay
  ``0, T_s, ..., D T_s`` is stable (the delay margin), searched up to ``max_delay``
  (default :data:`DELAY_CAP` samples); ``first_unstable_delay`` is the next one.
  None if the loop is unstable without delay; ``delay_capped`` says the cap was reached.
* **critical gain**: every crossing of ``rho = 1`` in ``K_p`` over ``kp_range`` at the
  given delay, found as :func:`hybrid_opt.analysis.stability.boundary` finds crossings in ``k_e``
  (log-spaced scan of ``kp_points_per_decade`` per decade, then ``brentq`` to 1e-12
  relative). ``K_d`` follows the model's rule: its derived default (``K_d = 1.4
  sqrt(K_p m)`` for the rigid models) is recomputed at each ``K_p`` unless a preset or
  ``--set`` fixes it. ``critical_gain`` is the first stable -> unstable crossing going
  up from the low end; ``largest_stable_gain`` the top of the highest stable interval
  (the range end if that is stable); ``gain_interval`` the stable interval holding the
  point's own ``K_p`` (None if it is unstable).
* **max sample time**: among the sample times ``T_s' = delta / P'`` (``P' = 1 .. 2 P``,
  ``P = delta / T_s``) that realise the same whole-sample n (``n P'`` whole) and of which
  the delay is a whole number of samples: if the loop is stable at ``T_s``, the largest
  ``T_s'`` up to which every candidate from ``T_s`` on is stable (the sample-time
  margin); if not, the largest stable ``T_s' < T_s`` (None if none down to ``T_s / 2``).
  ``largest_stable_sample_time`` is the largest stable candidate of all, which can be a
  degenerate one (at ``P' = 2``, ``n = 1/2`` the single admittance sample is the reset
  sample, whose command equals the impedance command).
* ``continuous_spectral_radius`` (``rho(A_dis)`` (2.28) of the idealised loop, at the
  whole-sample n used) beside ``sampled_spectral_radius``.

The arm models (``rigid-ndof-*``, ``flexible-ndof-*``; :mod:`hybrid_opt.digital.arms`)
take the same margins at ``k_e = s E``; their ``K_p`` is a matrix, so the gain search is
over a **scale** ``c`` of it (``K_p -> c K_p``, ``gain_variable = "K_p scale"``,
``kp_range`` and every gain field a range or value of ``c``, the point itself at
``c = 1``). The derived matrices (``K_d``, ``D_theta``, ``M_hat``) follow their rule at each
``c`` unless given; the loop is rebuilt per ``c`` (about 0.1 s), so the default scan is
:data:`ARM_KP_SCALE_RANGE` at :data:`ARM_POINTS_PER_DECADE` per decade. At N = 1 the arm's
margins equal its 1-DOF model's (the critical gain ``c K_p``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
import scipy.optimize

from hybrid_opt.analysis.stability import spectral_radius, stable_intervals
from hybrid_opt.digital.arm_laws import LINEARISED_PARAMS
from hybrid_opt.digital.arms import ArmLoop, arm_loop, arm_rho_grid
from hybrid_opt.digital.lifted import (
    LiftedInputError,
    SampledLoop,
    check_size,
    delay_samples,
    loop_rho,
    period_map,
    sampled_loop,
    schedule,
    step_stack_columns,
    stiffness_arg,
)
from hybrid_opt.models.ndof.resolve import parameter_spec
from symbolic.presets import get_preset

__all__ = ["margins", "Margins", "gain_columns", "gain_crossings", "DELAY_CAP", "KP_RANGE",
           "ARM_KP_SCALE_RANGE", "ARM_POINTS_PER_DECADE"]

#: default cap of the critical-delay search, in samples
DELAY_CAP = 20
#: default K_p range of the critical-gain search (N/m)
KP_RANGE = (1.0, 1e8)
#: default range of the arms' K_p scale c (K_p -> c K_p)
ARM_KP_SCALE_RANGE = (1e-2, 1e2)
#: default density of the arms' K_p-scale scan (points per decade)
ARM_POINTS_PER_DECADE = 10


@dataclass
class Margins:
    """The margins of one point (module doc); ``as_dict`` gives the CLI's JSON point."""

    n: float
    k_e: float | None
    n_requested: float
    sampled_spectral_radius: float
    continuous_spectral_radius: float
    critical_delay: float | None
    first_unstable_delay: float | None
    delay_cap: float
    delay_capped: bool
    critical_gain: float | None
    largest_stable_gain: float | None
    gain_crossings: list[float] = field(default_factory=list)
    gain_stable_intervals: list[list[float]] = field(default_factory=list)
    kp_range: list[float] = field(default_factory=list)
    k_d_rule: str = "derived"
    k_p: float | None = None
    gain_interval: list[float] | None = None
    max_sample_time: float | None = None
    largest_stable_sample_time: float | None = None
    sample_time_candidates: int = 0
    gain_variable: str = "K_p"
    dof: int | None = None

    def as_dict(self) -> dict:
        """The margins as a plain dict (the CLI's JSON point; None where none exists)."""
        return asdict(self)


def _rho_cols(lp: SampledLoop, P: np.ndarray, k_e: float | None, sch) -> np.ndarray:
    """rho(Phi) at parameter columns ``P`` of one loop, one schedule, batched."""
    _, s = lp.at(k_e)
    p0, _ = lp.at(k_e)
    if lp.ke_index is not None:
        P = P.copy()
        P[lp.ke_index] = p0[lp.ke_index]
    S = np.repeat(s[:, None], P.shape[1], axis=1)
    mats = step_stack_columns(lp, P, S, sch.sample_time, sch.delay)
    return loop_rho(period_map(*mats, sch), lp.laws, sch.delay, sch)


def _rho(lp: SampledLoop | ArmLoop, k_e: float | None, sch) -> float:
    if isinstance(lp, ArmLoop):
        return float(arm_rho_grid(lp, [sch], np.array([float(k_e)]), sch.sample_time,
                                  sch.delay)[0, 0])
    return float(_rho_cols(lp, lp.p[:, None], k_e, sch)[0])


def arm_scaled(lp: ArmLoop, fixed: set[str], c: float, k_h=None) -> ArmLoop:
    """The arm loop ``lp`` with ``K_p -> c K_p``, its derived matrices not in ``fixed``
    (``K_d``, ``D_theta``, ``M_hat``) recomputed by their rule."""
    derived = {p.name for p in parameter_spec(lp.model, lp.dof).params
               if p.derived is not None} - set(fixed)
    vals = {k: v for k, v in lp.values.items() if k not in derived and k != "k_e"}
    vals["K_p"] = float(c) * np.asarray(lp.values["K_p"], dtype=float)
    return arm_loop(lp.model, dof=lp.dof, ke_shape=lp.pieces.E, k_h=k_h, **vals)


def _critical_delay(lp: SampledLoop, delta, n, k_e, ts, cap: int) -> tuple[int | None, int | None]:
    for d in range(cap + 1):
        check_size(lp.laws, d)
        sch = schedule(delta, n, ts, d * ts)
        if not _rho(lp, k_e, sch) < 1:
            return (d - 1 if d else None), d
    return cap, None


def gain_columns(lp: SampledLoop, fixed: set[str], kps) -> np.ndarray:
    """Parameter columns of ``lp`` at each ``K_p`` of ``kps``, the derived defaults not in
    ``fixed`` (``K_d = 1.4 sqrt(K_p m)`` ...) recomputed by their rule.

    Parameters
    ----------
    lp : SampledLoop
        The loop (:func:`hybrid_opt.digital.lifted.sampled_loop`); its ``p`` gives the other
        parameters.
    fixed : set of str
        Parameters set explicitly (by a preset or an override): not recomputed.
    kps : array_like
        Position gains ``K_p`` (N/m), one column each.
    """
    spec = lp.laws.spec
    derived = [p for p in spec.params if p.derived is not None and p.name not in fixed
               and not p.is_matrix]
    idx = {nm: i for i, nm in enumerate(lp.laws.param_names)}
    kps = np.atleast_1d(np.asarray(kps, dtype=float))
    P = np.repeat(lp.p[:, None], kps.size, axis=1)
    for j, k in enumerate(kps):
        v = {nm: float(lp.p[i]) for nm, i in idx.items()} | {"K_p": float(k)}
        for _ in range(2):  # a rule may use another derived value
            for prm in derived:
                v[prm.name] = float(prm.derived(v))
        P[idx["K_p"], j] = k
        for prm in derived:
            P[idx[prm.name], j] = v[prm.name]
    return P


def _gain_rho(lp, fixed: set[str], k_e, sch, k_h):
    """``kps -> rho(Phi)`` at each gain: ``K_p`` (1-DOF, batched) or the arms' scale."""
    if isinstance(lp, ArmLoop):
        return lambda cs: np.array([_rho(arm_scaled(lp, fixed, c, k_h), k_e, sch)
                                    for c in np.atleast_1d(cs)])
    return lambda kps: _rho_cols(lp, gain_columns(lp, fixed, kps), k_e, sch)


def gain_crossings(lp, fixed: set[str], k_e, sch, kp_range, per_decade: int,
                   k_h=None) -> tuple[list[float], list[list[float]], float | None,
                                      float | None]:
    """Every crossing of ``rho(Phi) = 1`` in ``K_p`` over ``kp_range`` (module doc); for the
    arms in the scale ``c`` of ``K_p -> c K_p``.

    Parameters
    ----------
    lp : SampledLoop
        The loop (:func:`hybrid_opt.digital.lifted.sampled_loop`).
    fixed : set of str
        Parameters a preset or the caller fixes; the other derived ones (``K_d``) follow
        ``K_p`` by their rule (:func:`gain_columns`).
    k_e : float or None
        Environment stiffness (N/m), as :func:`hybrid_opt.digital.lifted.stiffness_arg`
        returns it.
    sch : hybrid_opt.digital.lifted.Schedule
        Sample time, whole-sample n and delay.
    kp_range : (float, float)
        ``0 < lo < hi`` (N/m).
    per_decade : int
        Points per decade of the log-spaced scan whose sign changes are refined by
        ``brentq`` (to 1e-12 relative).
    k_h : array_like, optional
        Reset gain of the arms' free reference input (kept at each scaled gain).

    Returns
    -------
    tuple
        ``(crossings, stable_intervals, critical, largest)``: the roots in increasing
        order, the stable intervals of ``kp_range``, the first stable -> unstable crossing
        from the low end (None if the low end is unstable or nothing crosses) and the top
        of the highest stable interval (``hi`` if that end is stable).
    """
    lo, hi = kp_range
    grid = np.geomspace(lo, hi, max(16, int(math.ceil(per_decade * math.log10(hi / lo)))))
    rho_at = _gain_rho(lp, fixed, k_e, sch, k_h)
    g = rho_at(grid) - 1.0

    def f(k: float) -> float:
        return float(rho_at([k])[0]) - 1.0

    roots = []
    for j in range(grid.size - 1):
        if (g[j] < 0) != (g[j + 1] < 0):
            roots.append(float(scipy.optimize.brentq(f, grid[j], grid[j + 1],
                                                     xtol=grid[j] * 1e-14, rtol=1e-12,
                                                     maxiter=200)))
    intervals, critical = stable_intervals(roots, lo, hi, bool(g[0] < 0))
    largest = intervals[-1][1] if intervals else None
    return roots, intervals, critical, largest


def _sample_time_candidates(delta, n_used, delay, P_max: int):
    """Schedules of ``T_s' = delta / P'``, ``P' = 1 .. P_max``, that realise ``n_used``
    with a whole-sample delay, by ``P'``."""
    out = {}
    for Pc in range(1, P_max + 1):
        try:
            sch = schedule(delta, n_used, delta / Pc, delay)
        except LiftedInputError:  # the delay is not a whole number of these samples
            continue
        if abs(sch.n - n_used) <= 1e-12:  # this T_s realises the same n
            out[Pc] = sch
    return out


def _max_sample_time(lp: SampledLoop, delta, n, k_e, ts, delay: float, stable_here: bool):
    """(margin T_s, largest stable T_s of all, number of T_s checked) (module doc)."""
    ref = schedule(delta, n, ts, delay)
    cands = _sample_time_candidates(delta, ref.n, delay, 2 * ref.samples)
    rho = {}

    def stable(P: int) -> bool:
        if P not in rho:
            check_size(lp.laws, cands[P].delay)
            rho[P] = _rho(lp, k_e, cands[P])
        return rho[P] < 1

    margin = None
    if stable_here:  # walk to larger T_s while stable
        margin = ref.sample_time
        for P in sorted((q for q in cands if q < ref.samples), reverse=True):
            if not stable(P):
                break
            margin = cands[P].sample_time
    else:  # walk to smaller T_s until stable
        for P in sorted(q for q in cands if q > ref.samples):
            if stable(P):
                margin = cands[P].sample_time
                break
    anywhere = next((cands[P].sample_time for P in sorted(cands) if stable(P)), None)
    return margin, anywhere, len(rho)


def _continuous_rho(lp, model, delta, n, k_e, preset, params) -> float:
    """``rho(A_dis)`` of the idealised loop; an arm's from its resolved matrices (the
    linearisation's ``M``, ``G``, ``M_hat``, ``G_hat`` of ``rigid-ndof-nonlinear`` are
    not the continuous model's: its computed torque cancels them)."""
    if not isinstance(lp, ArmLoop):
        return float(spectral_radius(model, delta=delta, n=n, k_e=k_e, preset=preset,
                                     **params))
    vals = {k: v for k, v in lp.values.items() if k != "k_e"}
    if lp.model == "rigid-ndof-nonlinear":
        vals = {k: v for k, v in vals.items() if k not in LINEARISED_PARAMS}
    return float(spectral_radius(lp.model, delta=delta, n=n, k_e=k_e, dof=lp.dof,
                                 ke_shape=lp.pieces.E, **vals))


def margins(model, *, delta: float, n: float, k_e: float | None, sample_time: float,
            delay: float = 0.0, preset: str | None = None, max_delay: float | None = None,
            kp_range: tuple[float, float] | None = None,
            kp_points_per_decade: int | None = None, k_h=None, k_pa: float = 0.0,
            **params) -> Margins:
    """Critical delay, critical gain and largest sample time of the digital loop at one
    point, with the continuous and sampled spectral radii (module doc).

    Parameters
    ----------
    model, delta, n, k_e, sample_time, delay, preset, k_h, k_pa, **params
        As for :func:`hybrid_opt.digital.lifted.lifted_map`; the arm models take the
        keywords of :func:`hybrid_opt.digital.arms.arm_loop` (``dof``, ``ke_shape``,
        ``robot``, ``urdf``, ``q``, ``ee``, ``ke_cartesian``, ``arm``, ``m_hat``) and
        ``k_e`` is the scale ``s`` of ``k_e = s E``.
    max_delay : float, optional
        Cap of the critical-delay search (s, whole samples); default
        :data:`DELAY_CAP` samples.
    kp_range : (float, float), optional
        ``K_p`` range of the critical-gain search, ``0 < lo < hi`` (default
        :data:`KP_RANGE`); for the arms a range of the scale ``c`` of ``K_p`` (default
        :data:`ARM_KP_SCALE_RANGE`).
    kp_points_per_decade : int, optional
        Density of its log-spaced scan (>= 10; default 100, the arms
        :data:`ARM_POINTS_PER_DECADE`).

    Returns
    -------
    Margins
    """
    sch = schedule(delta, n, sample_time, delay)
    lp = sampled_loop(model, preset, k_h=k_h, k_pa=k_pa, **params)
    arm = isinstance(lp, ArmLoop)
    ke = stiffness_arg(lp, k_e)
    check_size(lp.laws, sch.delay)
    cap = DELAY_CAP if max_delay is None else delay_samples(max_delay, sch.sample_time)
    if kp_range is None:
        kp_range = ARM_KP_SCALE_RANGE if arm else KP_RANGE
    if kp_points_per_decade is None:
        kp_points_per_decade = ARM_POINTS_PER_DECADE if arm else 100
    lo, hi = (float(v) for v in kp_range)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise LiftedInputError(f"kp_range must be 0 < lo < hi, got {lo:g}:{hi:g}")
    if kp_points_per_decade < 10:
        raise LiftedInputError("kp_points_per_decade must be >= 10")
    if not arm and "K_p" not in [p.name for p in lp.laws.spec.params]:
        raise LiftedInputError(f"{lp.model} has no K_p")
    rho_s = _rho(lp, ke, sch)
    rho_c = _continuous_rho(lp, model, delta, sch.n, ke, preset, params)
    d_crit, d_bad = _critical_delay(lp, delta, sch.n, ke, sch.sample_time, cap)
    fixed = set(params) | (set(get_preset(preset).values) if preset is not None else set())
    roots, intervals, critical, largest = gain_crossings(
        lp, fixed, ke, sch, (lo, hi), int(kp_points_per_decade), k_h)
    kp0 = 1.0 if arm else float(lp.values["K_p"])
    ts_max, ts_any, checked = _max_sample_time(lp, delta, n, ke, sch.sample_time, delay,
                                               rho_s < 1)
    ts = sch.sample_time
    return Margins(
        n=sch.n, k_e=ke, n_requested=float(n), sampled_spectral_radius=rho_s,
        continuous_spectral_radius=rho_c,
        critical_delay=None if d_crit is None else d_crit * ts,
        first_unstable_delay=None if d_bad is None else d_bad * ts,
        delay_cap=cap * ts, delay_capped=d_bad is None,
        critical_gain=critical, largest_stable_gain=largest, gain_crossings=roots,
        gain_stable_intervals=intervals, kp_range=[lo, hi],
        k_d_rule="fixed" if "K_d" in fixed else "derived", k_p=kp0,
        gain_interval=next((iv for iv in intervals if iv[0] <= kp0 <= iv[1]), None),
        max_sample_time=ts_max, largest_stable_sample_time=ts_any,
        sample_time_candidates=checked, gain_variable="K_p scale" if arm else "K_p",
        dof=lp.dof if arm else None)
