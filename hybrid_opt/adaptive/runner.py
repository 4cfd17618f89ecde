"""Scenario runs: the digital loop on a stiffness profile, gains chosen period by period.

A scenario is a run of the sampled loop (:mod:`hybrid_opt.adaptive.step`: 1 kHz
ZOH, sensor delay, seeded noise) on an environment whose stiffness changes along ``x`` or
in time (:mod:`hybrid_opt.adaptive.profile`), with an online estimator
(:mod:`hybrid_opt.adaptive.estimator`) fed, at every control sample, the measurements the
controller used (delayed, noisy).  The run proceeds period by period (``delta``): at the
start of each period a *policy* gets the largest estimate ``k_hat`` of the last period
(a period with any contact counts as a contact period: on a stiff wall the link bounces
for less than a period, and the estimate at the period's last sample is then 0) and
returns the gains of the period, ``(n, K_switch, K_pa)``, held for the whole period (the
hybrid law (2.13): impedance for ``(1 - n) delta``, the reset (3.94) ``xdot_d = K_switch
X_i(t_s) + K_pa F(t_s)`` at the switch, admittance for ``n delta``).  A fixed policy is
the thesis's hybrid at a fixed ``n``; :class:`hybrid_opt.adaptive.schedule.GainSelector` is
the scheduled one (duck-typed here: anything with ``update(k_hat)`` returning an object
with ``n``, ``k_switch``, ``k_pa``).  Impedance and admittance alone are the policies'
limits ``n = 0`` and ``n = 1`` without reset.  The estimator runs in every run (for the
fixed controllers it only watches), so the detection time is reported for each.

Metrics (:func:`scenario_metrics`), against the desired impedance (2.2), (5.4), (6.12)
run on the same profile (:func:`~hybrid_opt.adaptive.step.scenario_ideal_step`):

``rms``
    RMS of ``x - x_ideal`` over the run (``inf`` for a diverged run).
``peak_force`` / ``peak_force_ideal``
    Largest ``|F_ext|`` within :data:`IMPACT_WINDOW` s after the first contact.
``steady_error``
    Mean of ``x - x_ideal`` over the last :data:`STEADY_FRACTION` of the run.
``detect_time``
    From the first true contact (``F_ext != 0``) to the estimator's contact flag (s;
    NaN if never detected).
``stable``
    Not diverged, ``|x - x_ideal|`` never above :data:`BOUND` times the travel
    ``|x_0 - x_init|``, and the RMS of ``x - x_ideal`` over the last :data:`STEADY_FRACTION`
    of the run not above :data:`GROWTH` times that of the preceding one (and above
    :data:`FLOOR` of the travel) - an oscillation that grows.
``converge_periods``
    Periods from the start of the first contact segment (constant true ``k_e``, at least
    two periods long) until ``|k_hat / k_e - 1| <`` :data:`CONVERGED` for good within it
    (NaN: never).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

import casadi as ca
import numpy as np

from hybrid_opt.adaptive import step as sstep
from hybrid_opt.adaptive.estimator import RLSEstimator, rls_step_function
from hybrid_opt.adaptive.profile import Profile
from hybrid_opt.digital.laws import model_laws
from hybrid_opt.digital.steps import rest_newton
from hybrid_opt.simulate.options import SimulationInputError, whole
from hybrid_opt.simulate.schedule import DIVERGENCE_FACTOR
from symbolic.numeric import resolve

__all__ = ["PeriodGains", "FixedGains", "ScenarioRun", "scenario_run", "scenario_metrics",
           "scenario_params", "IMPACT_WINDOW", "STEADY_FRACTION", "CONVERGED"]

#: window after the first contact for the impact peak force (s)
IMPACT_WINDOW = 0.1
#: fraction of the run at its end for the steady error and the growth test
STEADY_FRACTION = 0.1
#: late RMS growth factor counted as an unstable (growing) oscillation
GROWTH = 2.0
#: late RMS below this fraction of the travel never counts as growth
FLOOR = 0.05
#: largest ``|x - x_ideal|``, in travels, of a run counted as stable
BOUND = 0.5
#: relative estimate error counted as converged
CONVERGED = 0.2
#: integrator substeps per sample (dp5)
SUBSTEPS = 4


class PeriodGains(NamedTuple):
    """The gains of one period: admittance fraction, reset gain on X_i at the switch, K_pa."""

    n: float
    k_switch: np.ndarray
    k_pa: float | None = None
    cell: int | None = None


@dataclass
class FixedGains:
    """A policy that holds one set of gains (the thesis's hybrid at a fixed ``n``)."""

    n: float
    k_switch: tuple = ()
    k_pa: float | None = None

    def update(self, k_hat: float) -> PeriodGains:
        """The same gains every period: ``n``, ``k_switch`` and ``k_pa`` of this table row,
        whatever the stiffness estimate ``k_hat`` (N/m, ignored).
        """
        del k_hat
        return PeriodGains(self.n, np.asarray(self.k_switch, dtype=float), self.k_pa)


@dataclass
class ScenarioRun:
    """One controller on one scenario (module doc); arrays per output sample."""

    label: str
    controller: str
    t: np.ndarray
    x: np.ndarray
    x_ideal: np.ndarray
    force: np.ndarray
    k_hat: np.ndarray
    k_true: np.ndarray
    contact: np.ndarray
    n: np.ndarray
    cell: np.ndarray
    delta: float
    diverged_at: float | None = None
    metrics: dict = field(default_factory=dict)


def scenario_params(model: str, preset: str | None = None, overrides: dict | None = None,
                    *, m_hat: float | None = None, x0: float = 1.0,
                    gravity_compensation: bool = True) -> np.ndarray:
    """The parameter vector ``p`` of the model's laws (:mod:`hybrid_opt.digital.laws`).

    Parameters
    ----------
    model : str
        A model with digital laws.
    preset : str, optional
        Parameter preset.
    overrides : dict, optional
        Parameter overrides (names the laws do not have are dropped).
    m_hat : float, optional
        The controller's mass estimate.
    x0 : float
        The commanded position, where the laws have one and neither preset nor overrides
        set it.
    gravity_compensation : bool
        Whether the controller's gravity term equals the plant's (else zero).
    """
    laws = model_laws(model)
    names = {p.name for p in laws.spec.params}
    over = {k: v for k, v in dict(overrides or {}).items() if k in names}
    if m_hat is not None:
        over["m_hat"] = float(m_hat)
    if laws.x0_name in names and laws.x0_name not in over:
        over[laws.x0_name] = x0
    values = resolve(laws.spec, preset, over)
    extra = {laws.x0_name: values.get(laws.x0_name, x0)}
    if laws.gravity is not None:
        plant_g, ctrl_g = laws.gravity
        extra[ctrl_g] = values[plant_g] if gravity_compensation else 0.0
    return np.array([float(values[nm]) if nm in values else float(extra[nm])
                     for nm in laws.param_names])


@lru_cache(maxsize=32)
def _period_kernel(model: str, dt: float, steps: int, delay: int) -> ca.Function:
    return sstep.scenario_step(model, dt, SUBSTEPS, "dp5", delay).mapaccum("scenario_period", steps)


@lru_cache(maxsize=8)
def _rls_fold(regressor: str, steps: int) -> ca.Function:
    """:func:`hybrid_opt.adaptive.estimator.rls_step_function` over one period (``mapaccum``)."""
    return rls_step_function(regressor).mapaccum("rls_period", steps)


@lru_cache(maxsize=32)
def _ideal_kernel(model: str, dt: float, steps: int) -> ca.Function:
    return sstep.scenario_ideal_step(model, dt, SUBSTEPS, "dp5").mapaccum("scenario_ideal", steps)


def _ideal(model: str, p: np.ndarray, s: np.ndarray, scale: np.ndarray, x_init: float,
           dt: float) -> np.ndarray:
    steps = scale.size - 1
    Xs, _ = _ideal_kernel(model, dt, steps)(np.array([x_init, 0.0]), scale[:-1][None, :], p, s)
    return np.concatenate([[x_init], np.asarray(Xs)[0]])


def scenario_run(model: str, profile: Profile, policy, estimator, *, controller: str,
                 label: str | None = None, delta: float = 0.05, duration: float = 1.0,
                 dt: float = 0.001, delay: float = 0.0, noise: float = 0.0,
                 noise_states: float = 0.0, seed: int = 0, x_init: float = 0.0,
                 surface: float = 0.5, p: np.ndarray | None = None) -> ScenarioRun:
    """Run one controller on a scenario (module doc).

    Parameters
    ----------
    model : str
        A 1-DOF model with a free reset input (``rigid-1dof-pd``, ``flexible-1dof-pd``,
        ``lwr-joint``) or any 1-DOF model for impedance / admittance.
    profile : Profile
        The environment.
    policy : object
        ``update(k_hat) -> PeriodGains``-like, called at the start of every period
        (``"hybrid"`` only).
    estimator : RLSEstimator or KalmanEstimator or None
        Reset, then fed every control sample (an RLS by its CasADi step,
        :func:`hybrid_opt.adaptive.estimator.rls_step_function`, folded over each period; the
        Kalman filter sample by sample); None: no estimate (``k_hat`` 0, no contact flag;
        for fixed policies, e.g. the sampled-loop scores of :mod:`hybrid_opt.adaptive.tune`).
    controller : {"impedance", "admittance", "hybrid"}
    label : str, optional
        The run's name in tables and figures (default ``controller``).
    delta, duration, dt : float
        Period, run length and the control sample (= output step) (s); ``delta`` and
        ``duration`` whole numbers of ``dt``, ``duration`` a whole number of periods.
    delay, noise, noise_states, seed
        Sensor delay (s, whole samples); standard deviations of the force and of the
        position / velocity noise; the noise seed.
    x_init, surface : float
        Initial position (at rest); the surface of a ``t`` profile.
    p : numpy.ndarray, optional
        Parameter vector (:func:`scenario_params`; default: the model's defaults).
    """
    if controller not in ("impedance", "admittance", "hybrid"):
        raise SimulationInputError(f"unknown scenario controller {controller!r}; choose "
                                   "impedance, admittance or hybrid")
    laws = model_laws(model)
    nz, nw, ni = laws.nz, laws.nw, laws.ni
    if controller == "hybrid" and laws.n_free == 0:
        raise SimulationInputError(f"{model} has no free reset input; the scheduled and "
                                   "fixed-gain hybrid scenarios need one (rigid-1dof-pd, "
                                   "flexible-1dof-pd, lwr-joint)")
    P = whole(delta, dt, "delta", "dt")
    periods = whole(duration, delta, "duration", "delta")
    d = whole(delay, dt, "delay", "dt")
    for name, v in (("noise", noise), ("noise_states", noise_states)):
        if not (math.isfinite(v) and v >= 0):
            raise SimulationInputError(f"{name} must be a finite number >= 0, got {v!r}")
    p = scenario_params(model) if p is None else np.asarray(p, dtype=float)
    steps = P * periods
    t = np.arange(steps + 1) * dt
    s = sstep.env_table(profile, surface)
    scale = sstep.profile_force_scale(profile, t)
    x_ideal = _ideal(model, p, s, scale, x_init, dt)
    nm = nz + 1
    rng = np.random.default_rng(seed)
    e = rng.standard_normal((nm, steps))
    e[:nz] *= noise_states
    e[nz] *= noise
    z0 = np.zeros(nz)
    z0[:nz // 2] = x_init
    if nz > 2:  # at rest: the other positions hold the link (static balance, F = 0)
        z0[1:nz // 2] = np.array(rest_newton(model)(x_init, p)).ravel()
    meas0 = np.concatenate([z0, [0.0]])
    X = np.concatenate([z0, [x_init, 0.0], [0.0, 0.0], np.tile(meas0, d)])
    kern = _period_kernel(model, dt, P, d)
    nc = sstep.n_control(ni, nz)
    xs, fs = np.full(steps + 1, np.nan), np.full(steps + 1, np.nan)
    kh, cf = np.zeros(steps + 1), np.zeros(steps + 1)
    ns, cells = np.full(steps + 1, np.nan), np.full(steps + 1, -1.0)
    xs[0], fs[0] = x_init, 0.0
    if estimator is not None:
        estimator.reset()
    k_now = 0.0
    half = nz // 2
    bound = DIVERGENCE_FACTOR * max(1.0, abs(x_init), abs(surface), 1.0)
    diverged = None
    for j in range(periods):
        lo = j * P
        C = np.zeros((nc, P))
        C[2] = 1.0
        C[4 + ni] = scale[lo:lo + P]
        C[5 + ni:] = e[:, lo:lo + P]
        if controller == "admittance":
            C[0] = 1.0
            n_j, cell = 1.0, None
        elif controller == "impedance":
            n_j, cell = 0.0, None
        else:
            g = policy.update(k_now)
            n_j = float(g.n)
            cell = getattr(g, "cell", None)
            n_adm = int(round(n_j * P))
            phase = np.arange(P)
            C[0] = phase >= P - n_adm
            if n_adm > 0:
                C[1, P - n_adm] = 1.0
            ksw = np.asarray(g.k_switch, dtype=float).ravel()
            if ksw.size:
                if ksw.size != ni:
                    raise SimulationInputError(f"k_switch must have {ni} entries for {model},"
                                               f" got {ksw.size}")
                C[4:4 + ni] = ksw[:, None]
            C[3] = 0.0 if getattr(g, "k_pa", None) is None else float(g.k_pa)
        Xs, Ys = kern(X, C, p, s)
        Xs, Ys = np.asarray(Xs), np.asarray(Ys)
        xs[lo + 1:lo + P + 1] = Xs[0]
        fs[lo:lo + P] = Ys[1]
        ns[lo:lo + P] = n_j
        cells[lo:lo + P] = -1 if cell is None else cell
        samples = Ys[[2, 2 + half, 2 + nz]]
        if estimator is None:
            pass
        elif isinstance(estimator, RLSEstimator):  # the CasADi step folded over the period
            S, out = _rls_fold(estimator.regressor, P)(estimator.state, samples,
                                                        estimator.params)
            estimator.state = np.asarray(S)[:, -1].copy()
            out = np.asarray(out)
            kh[lo + 1:lo + P + 1], cf[lo + 1:lo + P + 1] = out[0], out[2]
        else:
            for i in range(P):
                est = estimator.update(*(float(v) for v in samples[:, i]))
                kh[lo + i + 1], cf[lo + i + 1] = est.k_e, float(est.contact)
        # the lookup of the next period: the largest estimate of this one (a period with
        # any contact is a contact period: bounces shorter than a period keep the contact
        # cell instead of the free-space one found between them)
        k_now = float(np.max(kh[lo + 1:lo + P + 1]))
        X = Xs[:, -1]
        bad = ~np.isfinite(Xs[:nz + nw]) | (np.abs(Xs[:nz + nw]) > bound)
        if bad.any():
            col = int(np.nonzero(bad.any(axis=0))[0][0])
            diverged = float(t[lo + col + 1])
            xs[lo + col + 1:] = np.nan
            break
    fs[-1] = fs[-2]
    ns[-1], cells[-1] = ns[-2], cells[-2]
    k_true = _true_stiffness(profile, t, xs, surface)
    run = ScenarioRun(label=label or controller, controller=controller, t=t, x=xs,
                      x_ideal=x_ideal, force=fs, k_hat=kh, k_true=k_true, contact=cf, n=ns,
                      cell=cells, delta=float(delta), diverged_at=diverged)
    run.metrics = scenario_metrics(run, x_init=x_init, x0=float(p[list(
        laws.param_names).index(laws.x0_name)]))
    return run


def _true_stiffness(profile: Profile, t: np.ndarray, x: np.ndarray, surface: float
                    ) -> np.ndarray:
    xx = np.where(np.isfinite(x), x, -np.inf)
    if profile.kind == "x":
        return np.asarray(profile.stiffness(xx), dtype=float)
    return np.where(xx > surface, np.asarray(profile.stiffness(t), dtype=float), 0.0)


def _converge(run: ScenarioRun) -> float:
    """Periods from the start of the first contact segment lasting at least two periods
    until ``|k_hat/k - 1| < CONVERGED`` for good within it (module doc; NaN: never)."""
    k = run.k_true
    dt = float(run.t[1] - run.t[0])
    need = 2 * int(round(run.delta / dt))
    edges = np.flatnonzero(np.diff(np.concatenate([[0.0], k, [0.0]])) != 0)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if k[a] <= 0 or b - a < need:
            continue
        kk = run.k_hat[a:b]
        bad = np.flatnonzero(~(np.abs(kk / k[a] - 1.0) < CONVERGED))
        if bad.size and bad[-1] == kk.size - 1:
            return math.nan
        return float((0 if not bad.size else bad[-1] + 1) * dt / run.delta)
    return math.nan


def scenario_metrics(run: ScenarioRun, *, x_init: float, x0: float) -> dict:
    """The metrics of the module doc.

    Parameters
    ----------
    run : ScenarioRun
        The run.
    x_init : float
        Start position (m).
    x0 : float
        Commanded position (m); the travel ``|x0 - x_init|`` scales the bounds.
    """
    t, x, xi, f = run.t, run.x, run.x_ideal, run.force
    dt = float(t[1] - t[0])
    out: dict[str, float | bool] = {}
    err = x - xi
    ok = run.diverged_at is None and bool(np.all(np.isfinite(err)))
    out["rms"] = float(np.sqrt(np.mean(err ** 2))) if ok else math.inf
    contact = np.nonzero(np.abs(np.nan_to_num(f)) > 0)[0]
    first = int(contact[0]) if contact.size else None
    if first is not None:
        w = slice(first, first + int(round(IMPACT_WINDOW / dt)) + 1)
        out["peak_force"] = float(np.nanmax(np.abs(f[w]))) if ok else math.inf
        detected = np.nonzero(run.contact[first:] > 0.5)[0]
        out["detect_time"] = float(detected[0] * dt) if detected.size else math.nan
        out["converge_periods"] = _converge(run) if ok else math.nan
    else:
        out["peak_force"] = 0.0
        out["detect_time"] = math.nan
        out["converge_periods"] = math.nan
    m = max(2, int(round(STEADY_FRACTION * (t.size - 1))))
    if ok:
        late, before = err[-m:], err[-2 * m:-m]
        out["steady_error"] = float(np.mean(late))
        r_late = float(np.sqrt(np.mean(late ** 2)))
        r_before = float(np.sqrt(np.mean(before ** 2)))
        travel = max(abs(x0 - x_init), 1e-12)
        out["stable"] = bool(np.max(np.abs(err)) <= BOUND * travel) and not (
            r_late > GROWTH * r_before and r_late > FLOOR * travel)
    else:
        out["steady_error"] = math.inf
        out["stable"] = False
    return out
