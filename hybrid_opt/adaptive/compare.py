"""Scheduled hybrid control with online stiffness estimation, compared on a scenario.

The closing paragraph of the thesis leaves "adaptive approximation of the external
stiffness" as future work.  This module closes the loop in simulation: the gain schedule
of :mod:`hybrid_opt.adaptive.schedule` (cells over ``k_e``, each with its ``n`` and reset
gain ``K_switch`` (3.94)), looked up once per period at the estimate ``k_hat`` of
:mod:`hybrid_opt.adaptive.estimator` (RLS with forgetting or the Kalman filter, contact detection
with hysteresis) run on the sampled, delayed, noisy measurements
(:mod:`hybrid_opt.adaptive.runner`), against

* ``impedance`` (2.7) and ``admittance`` (2.9) alone,
* ``hybrid n=..`` - the thesis's hybrid (2.13) at a fixed ``n``: every cell's
  ``(n, K_switch)`` held for the whole run (the best of them is "the best fixed n"),
* ``scheduled`` - the cell of ``k_hat`` each period, with the schedule's dwell time
  enforced by :class:`~hybrid_opt.adaptive.schedule.GainSelector` unless ``dwell`` says
  otherwise.

The schedule's cells are designed on the plant of ``schedule.model`` at its stored
parameters; ``lwr-joint`` runs a ``flexible-1dof-pd`` schedule (its gravity-free linear
model, the chapter 5 design used in chapter 6) - the only pairing of two models accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hybrid_opt.adaptive.estimator import (
    ContactDetector,
    EstimatorError,
    KalmanEstimator,
    RLSEstimator,
)
from hybrid_opt.adaptive.profile import Profile
from hybrid_opt.adaptive.runner import FixedGains, ScenarioRun, scenario_params, scenario_run
from hybrid_opt.adaptive.schedule import GainSchedule, GainSelector, ScheduleError
from hybrid_opt.design.context import DesignError

__all__ = ["ScenarioComparison", "compare_scenario", "make_estimator", "schedule_for_model",
           "SCENARIO_MODELS", "ESTIMATORS", "METRICS", "default_profiles", "summary_lines",
           "ScenarioError"]

#: simulated model -> the schedule model it accepts
SCENARIO_MODELS = {"rigid-1dof-pd": "rigid-1dof-pd", "flexible-1dof-pd": "flexible-1dof-pd",
                   "lwr-joint": "flexible-1dof-pd"}
#: default surface of a ``t`` profile (m): the link travels 0 -> x_0 = 1 through it
SURFACE = 0.9
#: online estimators
ESTIMATORS = ("rls", "kalman")
#: smallest default contact threshold (N)
F_ON_MIN = 0.25
#: default RLS forgetting factor
FORGETTING = 0.98
#: metrics of a row, in table order
METRICS = ("rms", "peak_force", "steady_error", "detect_time", "converge_periods", "stable")


class ScenarioError(DesignError):
    """A scenario request that does not fit (model, schedule, estimator)."""


def make_estimator(kind: str = "rls", *, forgetting: float | None = None, noise: float = 0.0,
                   f_on: float | None = None, f_off: float | None = None):
    """The online estimator of a scenario (``"rls"`` or ``"kalman"``).

    Contact thresholds default to ``f_on = max(0.25, 6 sigma)``, ``f_off = f_on / 2`` with
    ``sigma`` the force noise (a noise sample exceeds ``6 sigma`` with probability 2e-9, and
    ``n_on = 2`` in a row are needed; a 1 N contact at 0.05 N noise is detected).
    ``forgetting`` is the RLS's (None: 0.98); the Kalman filter has none and refuses it.

    Parameters
    ----------
    kind : str
        ``"rls"`` (:class:`RLSEstimator`) or ``"kalman"`` (:class:`KalmanEstimator`).
    forgetting : float or None
        The RLS forgetting factor in (0, 1] (None: 0.98); must be None for the Kalman filter.
    noise : float
        Standard deviation of the force-sensor noise (N); sets the default contact thresholds
        and the estimator's assumed force noise (at least 0.1 N for RLS, 1e-3 N for Kalman).
    f_on, f_off : float or None
        Contact detector thresholds (N) on the measured force: contact declared above
        ``f_on``, released below ``f_off`` (None: the defaults above).

    Raises
    ------
    EstimatorError
        A forgetting factor outside (0, 1], an unknown kind, bad thresholds.
    """
    if kind not in ESTIMATORS:
        raise EstimatorError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {kind!r}")
    on = max(F_ON_MIN, 6.0 * float(noise)) if f_on is None else f_on
    det = ContactDetector(f_on=on, f_off=0.5 * on if f_off is None else f_off)
    if kind == "rls":
        return RLSEstimator(forgetting=FORGETTING if forgetting is None else forgetting,
                            detector=det, f_std=max(float(noise), 0.1))
    if forgetting is not None:
        raise EstimatorError("a forgetting factor is an option of the RLS estimator; the "
                             "Kalman filter has none (its random walks q_k, q_c play that "
                             "role): omit it or use the rls estimator")
    return KalmanEstimator(sigma_f=max(float(noise), 1e-3), detector=det)


def schedule_for_model(schedule: GainSchedule, model: str) -> GainSchedule:
    """``schedule`` if it may run on ``model`` (module doc), else a one-line error.

    Parameters
    ----------
    schedule : GainSchedule
        A designed schedule (:func:`~hybrid_opt.adaptive.schedule.load_schedule`).
    model : str
        The scenario model the scheduled controller is to run on, one of
        :data:`SCENARIO_MODELS`; the schedule must have been designed for its reset model.
    """
    if model not in SCENARIO_MODELS:
        raise ScenarioError(f"the scheduled controller runs on {', '.join(SCENARIO_MODELS)}"
                            f" (a free reset input); not {model}")
    if schedule.model != SCENARIO_MODELS[model]:
        raise ScheduleError(f"schedule file is for model {schedule.model}, not {model} (it "
                            f"needs a {SCENARIO_MODELS[model]} schedule)")
    return schedule


@dataclass
class ScenarioComparison:
    """Runs of every controller on one scenario; :meth:`rows` is the metrics table."""

    model: str
    profile: Profile
    runs: list[ScenarioRun]
    schedule: GainSchedule
    settings: dict

    def rows(self) -> list[dict]:
        """One row per run: ``label`` then :data:`METRICS`."""
        return [{"label": r.label} | {k: r.metrics[k] for k in METRICS} for r in self.runs]

    def run(self, label: str) -> ScenarioRun:
        """The run labelled ``label`` (KeyError if none)."""
        by_label = {r.label: r for r in self.runs}
        return by_label[label]

    @property
    def fixed(self) -> list[ScenarioRun]:
        """The fixed-gain hybrid runs."""
        return [r for r in self.runs if r.label.startswith("hybrid")]

    def best_fixed(self) -> ScenarioRun | None:
        """The fixed-gain hybrid with the least RMS (None if none is stable)."""
        ok = [r for r in self.fixed if r.metrics["stable"]]
        return min(ok, key=lambda r: r.metrics["rms"]) if ok else None


def compare_scenario(model: str, profile: Profile, schedule: GainSchedule, *,
                     controllers=("impedance", "admittance", "fixed", "scheduled"),
                     estimator: str = "rls", forgetting: float | None = None,
                     duration: float = 1.0, dt: float = 0.001, delay: float = 0.0,
                     noise: float = 0.0, noise_states: float = 0.0, m_hat: float | None = None,
                     seed: int = 0, x_init: float = 0.0, surface: float = SURFACE,
                     dwell: int | None = None, preset: str | None = None) -> ScenarioComparison:
    """Run the controllers of the module doc on one scenario.

    Parameters
    ----------
    model : str
        ``rigid-1dof-pd``, ``flexible-1dof-pd`` or ``lwr-joint``.
    profile : Profile
        The environment (:func:`hybrid_opt.adaptive.profile.parse_profile`).
    schedule : GainSchedule
        The gain table (:func:`hybrid_opt.adaptive.schedule.load_schedule`).
    controllers : sequence of str
        Among ``impedance``, ``admittance``, ``fixed`` (one run per cell), ``scheduled``.
    estimator, forgetting : str, float
        ``"rls"`` (forgetting factor in (0, 1], default 0.98) or ``"kalman"`` (no
        forgetting factor: given one, it is refused).
    duration, dt, delay, noise, noise_states, seed, x_init, surface
        As :func:`hybrid_opt.adaptive.runner.scenario_run`.
    m_hat : float, optional
        The controller's mass estimate (``m`` stays the plant's): the model error.
    dwell : int, optional
        Periods between gain changes of the scheduled controller (default 1: every period;
        :class:`~hybrid_opt.adaptive.schedule.GainSelector`).
    preset : str, optional
        Parameter preset of ``model`` (default: the schedule's stored parameters where
        ``model`` is the schedule's model, else the model's defaults).
    """
    schedule_for_model(schedule, model)
    known = ("impedance", "admittance", "fixed", "scheduled")
    bad = [c for c in controllers if c not in known]
    if bad:
        raise ScenarioError(f"unknown scenario controller(s) {', '.join(bad)}; choose from "
                            f"{', '.join(known)}")
    if dwell is not None and (isinstance(dwell, bool) or not isinstance(dwell, int)
                              or dwell < 1):
        raise ScenarioError(f"dwell must be an integer >= 1 (periods), got {dwell!r}")
    if schedule.sample_time is not None and not math.isclose(schedule.sample_time, dt):
        raise ScheduleError(f"schedule was designed for sample_time {schedule.sample_time:g}"
                            f" s, the scenario samples at dt = {dt:g} s")
    over = dict(schedule.params) if preset is None else {}  # lwr-joint: the shared names
    p = scenario_params(model, preset, over, m_hat=m_hat)
    make_estimator(estimator, forgetting=forgetting, noise=noise)  # validate first
    common = dict(delta=schedule.delta, duration=duration, dt=dt, delay=delay, noise=noise,
                  noise_states=noise_states, seed=seed, x_init=x_init, surface=surface, p=p)
    runs = []

    def est():
        return make_estimator(estimator, forgetting=forgetting, noise=noise)

    for c in controllers:
        if c in ("impedance", "admittance"):
            runs.append(scenario_run(model, profile, None, est(), controller=c, **common))
        elif c == "fixed":
            for j, cell in enumerate(schedule.cells):
                pol = FixedGains(cell.n, tuple(cell.k_switch), cell.k_pa)
                runs.append(scenario_run(model, profile, pol, est(), controller="hybrid",
                                         label=f"hybrid n={cell.n:g} (cell {j})", **common))
        else:
            sel = GainSelector(schedule, dwell)
            runs.append(scenario_run(model, profile, sel, est(), controller="hybrid",
                                     label="scheduled", **common))
    settings = dict(estimator=estimator, forgetting=forgetting, duration=duration, dt=dt,
                    delay=delay, noise=noise, noise_states=noise_states, m_hat=m_hat,
                    seed=seed, x_init=x_init, surface=surface, delta=schedule.delta,
                    dwell=GainSelector(schedule, dwell).dwell)
    return ScenarioComparison(model=model, profile=profile, runs=runs, schedule=schedule,
                              settings=settings)


def default_profiles() -> dict[str, list[dict]]:
    """The two scenarios of the report: a layered surface (1 cm soft over hard, along
    ``x``, at :data:`SURFACE`) and a surface at :data:`SURFACE` whose stiffness steps in
    time (free, soft, hard, release); the link starts at rest at 0 and is driven to
    ``x_0 = 1``."""
    return {
        "layered": [{"x_from": 0.9, "x_to": 0.91, "k_e": 300.0},
                    {"x_from": 0.91, "x_to": 2.0, "k_e": 8000.0}],
        "steps": [{"t_from": 0.3, "t_to": 0.7, "k_e": 300.0},
                  {"t_from": 0.7, "t_to": 1.2, "k_e": 8000.0}],
    }


def summary_lines(cmp: ScenarioComparison) -> list[str]:
    """The metrics table as text lines."""
    out = [f"{'controller':<24} {'rms':>10} {'peak F':>10} {'steady':>10} {'detect s':>9} "
           f"{'conv per':>8}  stable"]
    for r in cmp.rows():
        out.append(f"{r['label']:<24} {r['rms']:>10.4g} {r['peak_force']:>10.4g} "
                   f"{r['steady_error']:>10.3g} {r['detect_time']:>9.4g} "
                   f"{r['converge_periods']:>8.3g}  {'yes' if r['stable'] else 'NO'}")
    return out

