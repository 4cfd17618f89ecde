"""The scenario library: named stiffness profiles with their noise, delay and model error.

Each :class:`Scenario` is a profile (:mod:`hybrid_opt.adaptive.profile`) with the loop it
runs in (force noise, sensor delay, the controller's mass estimate ``m_hat`` relative to
``m``, duration).  :func:`run_library` runs the scheduled controller of a schedule and the
whole ``--compare`` table (impedance, admittance, every cell's fixed ``(n, K_switch)``) on
each (:func:`hybrid_opt.adaptive.compare.compare_scenario`) and returns, per scenario, the
scheduled RMS against the desired impedance, the best fixed controller of the same table
(impedance and admittance included), their ratio and impedance's RMS: the test of issue 20
(the schedule earns its place when the ratio is <= 1.05 and it is not worse than
impedance).

The link starts at rest at 0 and is driven to ``x_0 = 1``; ``t`` profiles have their surface
at :data:`hybrid_opt.adaptive.compare.SURFACE` (0.9 m), ``x`` profiles start at their first
``x_from``.  :data:`LIBRARY` holds the named scenarios (time steps, layered surfaces, a ramp,
a stiff wall at 5e4 N/m, mass error +-20 %, noise 0.05-0.5 N, delay 0-2 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hybrid_opt.adaptive.compare import ScenarioError, compare_scenario
from hybrid_opt.adaptive.profile import parse_profile

__all__ = ["Scenario", "LIBRARY", "scenario_names", "get_scenario", "run_scenario",
           "run_library", "ratio_row", "KE_RANGE"]

#: the stiffness range a library schedule must cover (N/m): the stiff wall
KE_RANGE = (0.0, 5e4)


@dataclass(frozen=True)
class Scenario:
    """A named profile and its loop (module doc)."""

    name: str
    description: str
    profile: list = field(default_factory=list)
    noise: float = 0.05
    delay: float = 0.0
    m_hat: float = 1.0
    duration: float = 1.5


def _ramp(k_from: float, k_to: float, steps: int, t0: float, t1: float) -> list[dict]:
    ks = [k_from * (k_to / k_from) ** (i / (steps - 1)) for i in range(steps)]
    dt = (t1 - t0) / steps
    return [{"t_from": t0 + i * dt, "t_to": t0 + (i + 1) * dt, "k_e": k}
            for i, k in enumerate(ks)]


#: the named scenarios
LIBRARY: dict[str, Scenario] = {s.name: s for s in (
    Scenario("steps", "free, 300 N/m, 8000 N/m, release (time steps)",
             [{"t_from": 0.3, "t_to": 0.7, "k_e": 300.0},
              {"t_from": 0.7, "t_to": 1.2, "k_e": 8000.0}], noise=0.1, delay=0.001),
    Scenario("layered", "1 cm of 300 N/m over 8000 N/m (along x)",
             [{"x_from": 0.9, "x_to": 0.91, "k_e": 300.0},
              {"x_from": 0.91, "x_to": 2.0, "k_e": 8000.0}], noise=0.05),
    Scenario("ramp", "100 to 10000 N/m in 10 time steps",
             _ramp(100.0, 1e4, 10, 0.3, 1.3), noise=0.05, delay=0.002),
    Scenario("wall", "a stiff wall of 5e4 N/m (along x)",
             [{"x_from": 0.9, "x_to": 2.0, "k_e": 5e4}], noise=0.05, delay=0.001),
    Scenario("touches", "free, 1000, free, 3000 N/m, free (time steps)",
             [{"t_from": 0.3, "t_to": 0.6, "k_e": 1000.0},
              {"t_from": 0.8, "t_to": 1.1, "k_e": 3000.0}], noise=0.05, delay=0.002),
    Scenario("mass-low", "the steps profile with m_hat = 0.8 m",
             [{"t_from": 0.3, "t_to": 0.7, "k_e": 300.0},
              {"t_from": 0.7, "t_to": 1.2, "k_e": 8000.0}], noise=0.05, delay=0.001,
             m_hat=0.8),
    Scenario("mass-high", "the layered surface with m_hat = 1.2 m",
             [{"x_from": 0.9, "x_to": 0.91, "k_e": 300.0},
              {"x_from": 0.91, "x_to": 2.0, "k_e": 8000.0}], noise=0.05, m_hat=1.2),
    Scenario("noisy", "the steps profile at 0.5 N force noise",
             [{"t_from": 0.3, "t_to": 0.7, "k_e": 300.0},
              {"t_from": 0.7, "t_to": 1.2, "k_e": 8000.0}], noise=0.5, delay=0.001),
    Scenario("sponge", "a soft 200 N/m sponge (along x), 0.2 N noise",
             [{"x_from": 0.9, "x_to": 2.0, "k_e": 200.0}], noise=0.2),
)}


def scenario_names() -> list[str]:
    """The names of :data:`LIBRARY`, in order."""
    return list(LIBRARY)


def get_scenario(name: str) -> Scenario:
    """The scenario ``name`` (one-line error naming the valid ones)."""
    if name not in LIBRARY:
        raise ScenarioError(f"unknown scenario {name!r}; choose from "
                            f"{', '.join(LIBRARY)}")
    return LIBRARY[name]


def ratio_row(name: str, cmp) -> dict:
    """Scheduled RMS, the best fixed controller of the table (impedance and admittance
    included), their ratio and impedance's RMS of one comparison.

    Parameters
    ----------
    name : str
        The scenario's name, copied into the row's ``"scenario"``.
    cmp : Comparison
        The scenario's comparison (:func:`run_scenario`); its ``rows()`` must hold a
        ``"scheduled"`` row.
    """
    rows = {r["label"]: r for r in cmp.rows()}
    sch = rows["scheduled"]
    fixed = [r for lbl, r in rows.items() if lbl != "scheduled" and r["stable"]]
    best = min(fixed, key=lambda r: r["rms"]) if fixed else None
    imp = rows.get("impedance")
    s_rms = sch["rms"] if sch["stable"] else math.inf
    b_rms = math.inf if best is None else best["rms"]
    return {"scenario": name, "scheduled": s_rms, "best_fixed": b_rms,
            "best_label": None if best is None else best["label"],
            "ratio": s_rms / b_rms if math.isfinite(b_rms) and b_rms > 0 else math.inf,
            "impedance": math.inf if imp is None or not imp["stable"] else imp["rms"],
            "stable": bool(sch["stable"])}


def run_scenario(model: str, schedule, scenario: Scenario, *, estimator: str = "rls",
                 seed: int = 0, duration: float | None = None, preset: str | None = None):
    """:func:`~hybrid_opt.adaptive.compare.compare_scenario` of one library scenario.

    Parameters
    ----------
    model : str
        The scenario model (:data:`~hybrid_opt.adaptive.compare.SCENARIO_MODELS`).
    schedule : GainSchedule
        The gain schedule; its ``params["m"]`` (default 1 kg) scales the scenario's relative
        mass estimate ``m_hat``.
    scenario : Scenario
        The library entry: stiffness profile, force noise (N), sensor delay (s), relative mass
        estimate and duration (s).
    estimator : str
        ``"rls"`` or ``"kalman"`` (:func:`~hybrid_opt.adaptive.compare.make_estimator`).
    seed : int
        Seed of the force noise.
    duration : float or None
        Simulated time (s); None: the scenario's own.
    preset : str or None
        Parameter preset of ``model`` (None: the model's default).
    """
    m = float(schedule.params.get("m", 1.0))
    return compare_scenario(model, parse_profile(scenario.profile), schedule,
                            estimator=estimator, noise=scenario.noise, delay=scenario.delay,
                            m_hat=scenario.m_hat * m,
                            duration=scenario.duration if duration is None else duration,
                            seed=seed, preset=preset)


def run_library(model: str, schedule, names=None, **kw) -> list[tuple[dict, object]]:
    """Run ``names`` (default: every scenario) with ``schedule``: ``(ratio_row, comparison)``
    per scenario (:func:`ratio_row`).

    Parameters
    ----------
    model : str
        The scenario model (:data:`~hybrid_opt.adaptive.compare.SCENARIO_MODELS`).
    schedule : GainSchedule
        The gain schedule every scenario runs with.
    names : iterable of str or None
        Scenario names (:func:`scenario_names`); None: all of them, in library order.
    **kw
        Keywords of :func:`run_scenario` (``estimator``, ``seed``, ``duration``, ``preset``).
    """
    out = []
    for name in (scenario_names() if names is None else names):
        cmp = run_scenario(model, schedule, get_scenario(name), **kw)
        out.append((ratio_row(name, cmp), cmp))
    return out
