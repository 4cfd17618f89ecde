"""The chapter-6 experiment in simulation: the KUKA-DLR LWR joint and its runs.

``lwr-joint`` at preset ``6.5`` ((6.1)-(6.14): flexible joint, motor damping, gravity
``g(q) = -73 sin q``) under the impedance (6.7), admittance (6.11) and hybrid controllers
with ``delta = 25 ms``: a step of :data:`STEP` from ``q = 0``, in free space or against a
unilateral surface at ``q = 0`` of stiffness :data:`K_SOFT` or :data:`K_HARD`, sampled at
:data:`DT` (:func:`run`).  The hybrid reset's homogeneous part ``u_h`` (6.15), (6.16) is the
Moore-Penrose gain of the linear flexible joint ``flexible-1dof-pd`` at the LWR parameters
designed at ``k_e = 0`` (:func:`design_gain`), applied in its switch form (3.94)
(:func:`switch_design_gain`).  The figures of :mod:`hybrid_opt.figures.lwr` and the
``K_pa`` objective of :mod:`hybrid_opt.design.kpa` run this experiment.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

import hybrid_opt.simulate as sim
from hybrid_opt.design.moore_penrose import moore_penrose_gain

__all__ = ["MODEL", "PRESET", "DESIGN_MODEL", "DELTA", "STEP", "K_SOFT", "K_HARD", "DT",
           "DURATION", "DURATION_NOGRAV", "design_gain", "switch_design_gain", "duration",
           "run", "static_equilibria"]

MODEL, PRESET, DESIGN_MODEL = "lwr-joint", "6.5", "flexible-1dof-pd"
DELTA = 0.025
#: commanded step (rad): q_0 = 10 degrees from q = 0
STEP = float(np.deg2rad(10.0))
#: environment stiffness (Nm/rad) of the padded ("soft") and bare ("hard") surface
K_SOFT, K_HARD = 500.0, 5.0e4
#: controller sample time = integration step (s)
DT = 0.0005
#: run length (s): default and fast
DURATION = {False: 3.0, True: 2.0}
#: run length (s) of the gravity-free figures: the uncompensated impedance loop has the
#: effective stiffness K_theta - g_0 cos q ~ 39 Nm/rad and settles with a ~0.5 s time constant
DURATION_NOGRAV = {False: 6.0, True: 3.0}

@lru_cache(maxsize=256)
def design_gain(desired: str, n: float) -> tuple[tuple[float, ...], float]:
    """``(K_h, rho(A_closed))`` of the linear flexible joint at preset 6.5, ``k_e = 0``.

    Parameters
    ----------
    desired : {"passive", "combined"}
        Desired behaviour of the gain.
    n : float
        Admittance fraction.
    """
    g = _design(desired, n)
    return tuple(float(v) for v in g.K_h.ravel()), float(g.spectral_radius_closed)


@lru_cache(maxsize=256)
def switch_design_gain(desired: str, n: float) -> tuple[float, ...]:
    """``K_switch = K_h expm(-A_i (1 - n) delta)`` (3.94), (6.16) of :func:`design_gain`:
    the simulator's ``k_h`` (it acts on ``X_i`` at the switch).

    Parameters
    ----------
    desired : {"passive", "combined"}
        Desired behaviour of the gain.
    n : float
        Admittance fraction.
    """
    return tuple(float(v) for v in _design(desired, n).K_switch.ravel())


@lru_cache(maxsize=256)
def _design(desired: str, n: float):
    return moore_penrose_gain(DESIGN_MODEL, delta=DELTA, n=n, k_e=0.0, desired=desired,
                              preset=PRESET)


def duration(gravity: bool, fast: bool) -> float:
    """Run length (s): :data:`DURATION`, or :data:`DURATION_NOGRAV` ignoring gravity.

    Parameters
    ----------
    gravity : bool
        Whether the controller compensates gravity.
    fast : bool
        The shorter run of ``--fast``.
    """
    return (DURATION if gravity else DURATION_NOGRAV)[fast]


def run(env: str, controller: str, *, n: float = 0.0, k_pa: float = 0.0,
        desired: str = "passive", fast: bool = False, gravity: bool = True,
        length: float | None = None):
    """One simulated run of a figure (``controller`` "hybrid" uses :func:`design_gain` in
    its switch form :func:`switch_design_gain`).

    ``gravity=False`` ignores gravity in the controller only (the simulate option
    ``gravity_compensation``: no g(.) in (6.7)-(6.11), (6.14); the plant keeps (6.5)).
    ``length`` overrides the run length of :func:`duration`.

    Parameters
    ----------
    env : {"free", "soft", "hard"}
        The environment.
    controller : str
        ``"hybrid"``, ``"impedance"``, ``"admittance"`` or ``"ideal"``.
    n : float
        Admittance fraction of the hybrid.
    k_pa : float
        Measured-force reset gain ``K_pa`` (6.20).
    desired : {"passive", "combined"}
        Desired behaviour of the hybrid's gain.
    fast : bool
        Shorter run.
    gravity : bool
        Gravity compensation in the controller.
    length : float, optional
        Run length (s).
    """
    k_e = {"free": 0.0, "soft": K_SOFT, "hard": K_HARD}[env]
    where = {"environment": "free"} if env == "free" else {"environment": "surface",
                                                           "surface": 0.0}
    extra = {}
    if controller == "hybrid":
        extra = {"k_h": switch_design_gain(desired, n), "k_pa": k_pa}
    return sim.simulate(MODEL, controller=controller, n=n, delta=DELTA, k_e=k_e,
                        duration=duration(gravity, fast) if length is None else length,
                        dt=DT, sample_time=DT,
                        preset=PRESET, x0=STEP, x_init=0.0, on_diverge="truncate",
                        metrics=False, gravity_compensation=gravity, **where, **extra)


def static_equilibria(params: dict, q_0: float = STEP) -> dict[str, float]:
    """Free-space rest angles (rad) of the two laws without gravity compensation, by hand.

    At rest (6.1)-(6.3) give ``tau = g(q)`` and ``tau_m = tau``.  Impedance (6.7) with
    ``g = 0`` in the controller: ``h_l`` of (6.9)-(6.10) becomes ``q - K_theta (q -
    q_0) / K_m`` and ``theta = q + tau / K_m``, so ``qbar_l(theta) = q`` (for ``m_hat =
    M_theta``) and ``tau = -K_theta (q - q_0)``: ``K_theta (q - q_0) = g_0 sin q``, the
    sag of the gravity torque against the desired stiffness.  Admittance (6.11) without
    its ``g(q_d)`` term, ``q_d = q_0`` at rest (6.12): ``tau (1 + K_T / K_m) = -K_p (theta
    - q_0)``, so ``q - q_0 = g_0 sin q ((1 + K_T/K_m) / K_p + 1 / K_m)``.  With gravity
    compensation both rest at ``q = q_0``.

    Parameters
    ----------
    params : dict
        The joint's parameter values (preset 6.5).
    q_0 : float
        The commanded angle (rad).
    """
    from scipy.optimize import brentq

    g0, kt, km, kp, k_t = (float(params[k]) for k in ("g_0", "K_theta", "K_m", "K_p", "K_T"))
    if params["m_hat"] != params["M_theta"]:
        raise ValueError("static_equilibria assumes m_hat = M_theta (preset 6.5)")
    c_a = (1.0 + k_t / km) / kp + 1.0 / km
    imp = brentq(lambda q: kt * (q - q_0) - g0 * np.sin(q), q_0, q_0 + g0 / kt)
    adm = brentq(lambda q: q - q_0 - c_a * g0 * np.sin(q), q_0 - 1.0, q_0 + 1.0)
    return {"impedance": float(imp), "admittance": float(adm)}
