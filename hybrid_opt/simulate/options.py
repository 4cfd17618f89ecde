"""Options of a simulation run and their validation (one-line :class:`HybridOptError` s)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from symbolic.errors import HybridOptError

CONTROLLERS = ("hybrid", "impedance", "admittance", "ideal")
ENVIRONMENTS = ("spring", "surface", "free")


class SimulationInputError(HybridOptError):
    """A simulation option that is out of range or inconsistent with the time grid."""


class SimulationDivergedError(HybridOptError):
    """A run whose state blew up (non-finite or beyond the divergence bound)."""


def whole(value: float, step: float, what: str, step_name: str) -> int:
    """``value / step`` as an integer, or an error naming both quantities.

    Parameters
    ----------
    value : float
        The quantity (s).
    step : float
        The step it must be a whole number of (s).
    what, step_name : str
        Their option names, for the message.
    """
    r = value / step
    k = round(r)
    if abs(r - k) > 1e-9 * max(1.0, abs(r)):
        raise SimulationInputError(
            f"{what} = {value:g} s is not a whole number of {step_name} = {step:g} s "
            f"({r:.6g} steps)"
        )
    return int(k)


@dataclass(frozen=True)
class Options:
    """Everything of a run that is not a model parameter.

    Attributes
    ----------
    controller : {"hybrid", "impedance", "admittance", "ideal"}
    n : float
        Admittance fraction (2.13), in [0, 1]; hybrid only.
    delta : float
        Switching period (s); hybrid only.
    k_e : float
        Environment stiffness (2.35), (5.59).
    duration, dt : float
        Length of the run and step of the output grid / integrator (s).
    sample_time : float
        Controller period (ZOH); 0 for the continuous mode (laws inside the integrator).
    x0, x_init : float or None
        Equilibrium x_0 (None: 1, or the model's q_0) and initial position.
    environment : {"spring", "surface", "free"}
        ``F_ext = -k_e (x - env_rest)``; a unilateral spring at ``surface`` (force only
        while penetrating, the surface lies between x_init and beyond); or none.
    env_rest, surface : float
    delay : float
        Sensor delay on x, xdot and F_ext (s), a whole number of samples.
    noise, noise_states : float
        Standard deviations of the white noise on the measured F_ext and on the measured
        plant positions/velocities (numpy ``default_rng(seed)``).
    friction : (float, float)
        Viscous and Coulomb friction on the link, ``-b xdot - c sign(xdot)``.
    saturation : float
        Bound on the magnitude of the command (inf: none).
    k_h : tuple of float
        Reset gain of the free reference input on the state *at the switch* ``t_s = t_k +
        (1 - n) delta``: ``edot_d = k_h X_i(t_s) + K_pa F_ext(t_s)``, the form (3.94),
        (6.16), (6.15), (6.20); default 0.  A gain ``K_h`` designed on the state at the
        start of the period, ``edot_d = K_h X_i(t_k)`` (3.59), (5.96), (5.109), (5.111),
        e.g. ``moore_penrose_gain(...).K_h``, must be converted to ``K_switch = K_h
        expm(-A_i (1 - n) delta)`` (``moore_penrose_gain(...).K_switch``,
        :func:`hybrid_opt.design.switch_gain`) for the run to follow ``A_dis + B_dis K_h``;
        the two coincide only at ``n = 1``.
    k_pa : float
    substeps : int or None
        Integrator steps per ``dt`` (None: chosen from the fastest eigenvalue).
    method : {"dp5", "rk4"}
    plant : {"auto", "exact", "rk"}
        Sampled mode: ZOH plant by matrix exponential (linear plants) or by Runge-Kutta.
    on_diverge : {"raise", "truncate"}
    gravity_compensation : bool
        Whether the controller compensates gravity (models with gravity only, lwr-joint):
        with ``False`` every gravity term of the controller is zero, ``g(qbar_l)`` of (6.7),
        ``g`` in ``qbar_l`` (6.8)-(6.10), ``g(q_d)`` of (6.11) and so of the reset (6.14),
        while the plant keeps ``g(q) = -g_0 sin q`` (6.1), (6.5): the "gravity free
        control in the system with gravity" of Figs 6.4 and 6.11.
    """

    controller: str = "hybrid"
    n: float = 0.5
    delta: float = 0.05
    k_e: float = 100.0
    duration: float = 1.0
    dt: float = 0.001
    sample_time: float = 0.001
    x0: float | None = None
    x_init: float = 0.0
    environment: str = "spring"
    env_rest: float = 0.0
    surface: float = 0.5
    delay: float = 0.0
    noise: float = 0.0
    noise_states: float = 0.0
    seed: int = 0
    friction: tuple[float, float] = (0.0, 0.0)
    saturation: float = math.inf
    k_h: tuple[float, ...] = ()
    k_pa: float = 0.0
    substeps: int | None = None
    method: str = "dp5"
    plant: str = "auto"
    on_diverge: str = "raise"
    gravity_compensation: bool = True

    def validate(self) -> None:
        """Raise :class:`SimulationInputError` on the first bad option."""
        if self.controller not in CONTROLLERS:
            raise SimulationInputError(
                f"unknown controller {self.controller!r}; choose one of {', '.join(CONTROLLERS)}"
            )
        if self.environment not in ENVIRONMENTS:
            raise SimulationInputError(f"unknown environment {self.environment!r}; choose one "
                                       f"of {', '.join(ENVIRONMENTS)}")
        finite = {"n": self.n, "delta": self.delta, "k_e": self.k_e, "duration": self.duration,
                  "dt": self.dt, "sample_time": self.sample_time, "x_init": self.x_init,
                  "env_rest": self.env_rest, "surface": self.surface, "delay": self.delay,
                  "noise": self.noise, "noise_states": self.noise_states, "k_pa": self.k_pa}
        if self.x0 is not None:
            finite["x0"] = self.x0
        for name, v in finite.items():
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise SimulationInputError(f"{name} must be a finite number, got {v!r}")
        for name in ("duration", "dt"):
            if getattr(self, name) <= 0:
                raise SimulationInputError(f"{name} must be > 0, got {getattr(self, name):g}")
        if self.sample_time < 0:
            raise SimulationInputError(f"sample_time must be >= 0 (0: continuous), got "
                                       f"{self.sample_time:g}")
        if self.k_e < 0:
            raise SimulationInputError(f"k_e must be >= 0, got {self.k_e:g}")
        for name in ("noise", "noise_states", "delay"):
            if getattr(self, name) < 0:
                raise SimulationInputError(f"{name} must be >= 0, got {getattr(self, name):g}")
        if self.controller == "hybrid":
            if not 0 <= self.n <= 1:
                raise SimulationInputError(f"n must lie in [0, 1], got {self.n:g}")
            if self.delta <= 0:
                raise SimulationInputError(f"delta must be > 0, got {self.delta:g}")
        b, c = self.friction
        if not (math.isfinite(b) and math.isfinite(c)) or b < 0 or c < 0:
            raise SimulationInputError(f"friction must be two finite numbers >= 0, got {b}, {c}")
        if not self.saturation > 0:
            raise SimulationInputError(f"saturation must be > 0, got {self.saturation:g}")
        if self.substeps is not None and (int(self.substeps) != self.substeps
                                          or self.substeps < 1):
            raise SimulationInputError(f"substeps must be a positive integer, got {self.substeps}")
        if self.method not in ("dp5", "rk4"):
            raise SimulationInputError(f"method must be dp5 or rk4, got {self.method!r}")
        if self.plant not in ("auto", "exact", "rk"):
            raise SimulationInputError(f"plant must be auto, exact or rk, got {self.plant!r}")
        if self.on_diverge not in ("raise", "truncate"):
            raise SimulationInputError(f"on_diverge must be raise or truncate, got "
                                       f"{self.on_diverge!r}")
        if self.sample_time == 0 and (self.delay > 0 or self.noise > 0 or self.noise_states > 0):
            raise SimulationInputError("delay and noise need the sampled mode (sample_time > 0)")
        if not isinstance(self.gravity_compensation, bool):
            raise SimulationInputError(f"gravity_compensation must be True or False, got "
                                       f"{self.gravity_compensation!r}")
        if not all(math.isfinite(g) for g in self.k_h):
            raise SimulationInputError("k_h must be finite numbers")

    @property
    def continuous(self) -> bool:
        """Whether the run is in continuous time (``sample_time == 0``)."""
        return self.sample_time == 0


def coerce_options(controller: str, n: float, delta: float, k_e: float, duration: float,
                   dt: float,
                   opts: dict) -> Options:
    """:class:`Options` of a run from :func:`hybrid_opt.simulate.simulate`'s arguments:
    unknown names refused, vectors and numbers coerced, then validated (one-line
    :class:`SimulationInputError`).

    Parameters
    ----------
    controller : str
        ``hybrid``, ``impedance``, ``admittance`` or ``ideal``.
    n, delta : float
        Admittance fraction and switching period (s).
    k_e : float
        Environment stiffness.
    duration, dt : float
        Length of the run and the output step (s).
    opts : dict
        The other options by name (the fields of :class:`Options`).
    """
    known = {f.name for f in fields(Options)}
    bad = sorted(set(opts) - known)
    if bad:
        raise SimulationInputError(f"unknown simulate option(s) {', '.join(bad)}; "
                                   f"options: {', '.join(sorted(known))}")
    kw = dict(opts)
    for name in ("friction", "k_h"):
        if name in kw and kw[name] is not None:
            try:
                kw[name] = tuple(float(a) for a in np.ravel(np.asarray(kw[name], float)))
            except (TypeError, ValueError):
                raise SimulationInputError(f"{name} must be a sequence of numbers") from None
    if "friction" in kw and len(kw["friction"]) != 2:
        raise SimulationInputError("friction must be (viscous, coulomb)")
    numbers = dict(n=n, delta=delta, k_e=k_e, duration=duration, dt=dt)
    for name, value in list(numbers.items()) + [(k, kw[k]) for k in kw if k in (
            "sample_time", "x0", "x_init", "env_rest", "surface", "delay", "noise",
            "noise_states", "saturation", "k_pa") and kw[k] is not None]:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise SimulationInputError(f"{name} must be a number, got {value!r}") from None
        if name in numbers:
            numbers[name] = v
        else:
            kw[name] = v
    o = Options(controller=controller, **numbers, **kw)
    o.validate()
    return o
