"""Time simulation of the N-DOF flexible-joint arm with the switched laws on the real plant.

Plant (Spong's reduced model, the links of an arm from :mod:`hybrid_opt.simulate.arms` or
the URDF front end)::

    M(q) qddot + C(q, qdot) qdot + g(q) = tau + tau_ext,   B thetaddot + tau = tau_m,
    tau = K_m (theta - q),   tau_ext = -k_e (q - q_env),

with ``K_m`` the joint stiffness matrix (a parameter; :func:`simulate_flexible_ndof`
defaults it to 24000 Nm/rad per joint, of the order of the KUKA-DLR LWR's (6.5), for an
arm given) and the controller of ``flexible-ndof-nonlinear`` (PD form,
:mod:`symbolic.models.flexible_ndof`):

* impedance (6.7): ``tau_m = R [g(qbar) + M_hat(q) M_theta^-1 (-K_theta (qbar - q_0) -
  D_theta thetadot) + (M_hat M_theta^-1 - I) tau_ext] + (I - R) tau`` with the static link
  estimate ``qbar = h^-1(theta)``, ``h(q) = q + K_m^-1 (g(q) - K_theta (q - q_0))``
  (6.8)-(6.10), by Newton's method (warm-started); ``M_hat(q) = M(q) + M_hat - M(q*)``;
* admittance (6.11)/(5.60): ``tau_m = R [-K_p (theta - q_d) - K_d (thetadot - qdot_d)
  - K_T K_m^-1 tau - K_S K_m^-1 taudot + (K_m + K_T + K_p) K_m^-1 g(q_d)] + (I - R) tau``
  with the reference ``M_theta qddot_d + D_theta qdot_d + K_theta (q_d - q_0) = tau_ext``;
* at each impedance -> admittance switch ``q_d`` is solved (Newton) from the continuity
  of ``tau_m`` (5.77), with ``qdot_d = K_switch X_i`` (the switch-time gain of a design,
  :mod:`hybrid_opt.design.arms.flexible`) or 0; ``X_i = (q - q_0, qdot, theta - theta*,
  thetadot)``, ``theta* = q_0 + K_m^-1 g(q_0)``.

``flexible-ndof-linear`` runs the same laws with ``M`` constant and no gravity (no arm).
The virtual equilibrium ``q_0`` is the configuration ``q*``; the run starts at rest at
``q(0) = q* + offset`` with the joint springs holding gravity, ``theta(0) = q(0) +
K_m^-1 g(q(0))``. Integration: classical Runge-Kutta, substeps of the output step ``dt`` (a whole
number per period) chosen from the fastest eigenvalue of the linearised modes;
``(q_d, qdot_d)`` is integrated in the admittance phases and held otherwise. With
``sample_time`` the command is that of a digital loop: computed at the samples and held
(zero-order hold); without, the laws act continuously.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.ndof.resolve import ke_matrix, matrix_model, parameter_spec
from hybrid_opt.simulate.arms import TwoLinkArm
from symbolic.errors import HybridOptError
from symbolic.models.flexible_ndof import LWR_JOINT_STIFFNESS
from symbolic.numeric import resolve

__all__ = ["FlexibleRun", "FlexibleSimulationError", "simulate_flexible_ndof",
           "arm_overrides", "CONTROLLERS"]

CONTROLLERS = ("hybrid", "impedance", "admittance")
#: ``|lambda| h`` of the RK4 steps (accuracy, well inside the stability region
#: ``|lambda h| < 2.8``)
STEP_TARGET = 0.5
MAX_SUBSTEPS = 200
MODELS = ("flexible-ndof-linear", "flexible-ndof-nonlinear")


class FlexibleSimulationError(HybridOptError):
    """Bad options of the flexible-arm simulation, or a run that diverged."""


@dataclass(frozen=True)
class FlexibleRun:
    """A simulated run: time samples (``steps + 1``) x joints arrays.

    ``mode`` is 0 (impedance) or 1 (admittance) per sample; ``X_i`` the impedance-state
    vector ``(q - q_0, qdot, theta - theta*, thetadot)`` per sample (linearisation
    coordinates); ``values`` the resolved parameters.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    theta: np.ndarray
    thetadot: np.ndarray
    q_d: np.ndarray
    qdot_d: np.ndarray
    tau_m: np.ndarray
    tau_ext: np.ndarray
    mode: np.ndarray
    X_i: np.ndarray
    q_star: np.ndarray
    theta_star: np.ndarray
    values: dict
    resets: int


def arm_overrides(arm, q_star) -> dict[str, np.ndarray]:
    """``M = M(q*)`` and ``G = dg/dq (q*)`` (symmetrised) of an arm: the linearisation's
    parameters of ``flexible-ndof-nonlinear``, with ``M_hat = M(q*)``.

    Parameters
    ----------
    arm : ArmPlant
        The link dynamics (:class:`hybrid_opt.models.robots.ArmPlant`: ``mass``,
        ``gravity_jacobian``).
    q_star : array_like
        The configuration ``q*`` (rad), one value per joint.
    """
    q = np.asarray(q_star, dtype=float)
    M, G = arm.mass(q), arm.gravity_jacobian(q)
    return {"M": (M + M.T) / 2, "M_hat": (M + M.T) / 2, "G": (G + G.T) / 2}


class _Loop:
    """The plant and the controller at resolved values (module docstring)."""

    def __init__(self, values: dict, arm, q_star: np.ndarray, q_env: np.ndarray) -> None:
        P = {k: np.asarray(v, dtype=float) for k, v in values.items()}
        self.P, self.arm, self.n = P, arm, q_star.size
        self.q0, self.q_env = q_star, q_env
        self.Km_inv = np.linalg.inv(P["K_m"])
        self.R = P["B"] @ np.linalg.inv(P["B_theta"])
        self.Mt_inv = np.linalg.inv(P["M_theta"])
        self.Kc = np.linalg.inv(np.linalg.inv(P["K_theta"]) - self.Km_inv)  # (5.16)
        self.TK, self.SK = P["K_T"] @ self.Km_inv, P["K_S"] @ self.Km_inv
        self.feed = (P["K_m"] + P["K_T"] + P["K_p"]) @ self.Km_inv  # (6.11)
        self.M_star = None if arm is None else arm.mass(q_star)
        self.theta_star = q_star + self.Km_inv @ self.g(q_star)
        self.qbar_guess = q_star.copy()

    def g(self, q):
        return np.zeros(self.n) if self.arm is None else self.arm.gravity(q)

    def M(self, q):
        return self.P["M"] if self.arm is None else self.arm.mass(q)

    def M_hat(self, q):
        if self.arm is None:
            return self.P["M_hat"]
        return self.arm.mass(q) + self.P["M_hat"] - self.M_star

    def qbar(self, theta):
        """(6.8) h^-1(theta) by Newton's method from the last value."""
        P, q = self.P, self.qbar_guess.copy()
        for _ in range(30):
            h = q + self.Km_inv @ (self.g(q) - P["K_theta"] @ (q - self.q0)) - theta
            jac = np.eye(self.n) + self.Km_inv @ (self.arm.gravity_jacobian(q) - P["K_theta"])
            step = np.linalg.solve(jac, h)
            q = q - step
            if np.abs(step).max() <= 1e-13 * max(1.0, np.abs(q).max()):
                break
        self.qbar_guess = q
        return q

    def fext(self, q):
        return -self.P["k_e"] @ (q - self.q_env)

    def tau_i(self, q, qd, th, thd, fe):
        P, eye = self.P, np.eye(self.n)
        MMt = self.M_hat(q) @ self.Mt_inv
        if self.arm is None:  # (5.5)
            inner = MMt @ (-self.Kc @ (th - self.q0) - P["D_theta"] @ thd)
        else:  # (6.7)
            qb = self.qbar(th)
            inner = self.g(qb) + MMt @ (-P["K_theta"] @ (qb - self.q0) - P["D_theta"] @ thd)
        inner = inner + (MMt - eye) @ fe
        return self.R @ inner + (eye - self.R) @ (P["K_m"] @ (th - q)), inner

    def _adm_inner(self, q, qd, th, thd, qr, qrd):
        P = self.P
        tau, taud = P["K_m"] @ (th - q), P["K_m"] @ (thd - qd)
        inner = (-P["K_p"] @ (th - qr) - P["K_d"] @ (thd - qrd) - self.TK @ tau
                 - self.SK @ taud)
        return inner + self.feed @ self.g(qr) if self.arm is not None else inner

    def tau_a(self, q, qd, th, thd, qr, qrd):
        eye = np.eye(self.n)
        inner = self._adm_inner(q, qd, th, thd, qr, qrd)
        return self.R @ inner + (eye - self.R) @ (self.P["K_m"] @ (th - q))

    def reset(self, z, u):
        """q_d from tau_m continuity (5.77) with qdot_d = u (Newton; affine without gravity)."""
        q, qd, th, thd = (z[k * self.n:(k + 1) * self.n] for k in range(4))
        _, target = self.tau_i(q, qd, th, thd, self.fext(q))
        qr = q.copy()
        for _ in range(30):
            r = self._adm_inner(q, qd, th, thd, qr, u) - target
            jac = self.P["K_p"].copy()
            if self.arm is not None:
                jac = jac + self.feed @ self.arm.gravity_jacobian(qr)
            step = np.linalg.solve(jac, r)
            qr = qr - step
            if np.abs(step).max() <= 1e-14 * max(1.0, np.abs(qr).max()):
                break
        return qr

    def command(self, z, admittance: bool):
        """tau_m of the acting law at state z."""
        n = self.n
        q, qd, th, thd, qr, qrd = (z[k * n:(k + 1) * n] for k in range(6))
        if admittance:
            return self.tau_a(q, qd, th, thd, qr, qrd)
        return self.tau_i(q, qd, th, thd, self.fext(q))[0]

    def rhs(self, z, admittance: bool, held=None):
        """State derivative under the acting law, or under a held command ``held``."""
        n, P = self.n, self.P
        q, qd, th, thd, qr, qrd = (z[k * n:(k + 1) * n] for k in range(6))
        fe = self.fext(q)
        taum = self.command(z, admittance) if held is None else held
        if admittance:
            qrdd = self.Mt_inv @ (fe - P["D_theta"] @ qrd - P["K_theta"] @ (qr - self.q0))
        else:
            qrdd, qrd = np.zeros(n), np.zeros(n)
        tau = P["K_m"] @ (th - q)
        cq = np.zeros(n) if self.arm is None else self.arm.coriolis(q, qd) @ qd
        qdd = np.linalg.solve(self.M(q), tau + fe - cq - self.g(q))
        thdd = np.linalg.solve(P["B"], taum - tau)
        return np.concatenate([qd, qdd, thd, thdd, qrd, qrdd]), taum, fe


def _rk4(loop: _Loop, z, h, adm, held=None):
    k1, _, _ = loop.rhs(z, adm, held)
    k2, _, _ = loop.rhs(z + 0.5 * h * k1, adm, held)
    k3, _, _ = loop.rhs(z + 0.5 * h * k2, adm, held)
    k4, _, _ = loop.rhs(z + h * k3, adm, held)
    return z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def _substeps(values, model, nj, dt: float) -> int:
    """RK4 steps per ``dt`` from the fastest eigenvalue of the linearised modes."""
    mats = matrix_model(model, dof=nj, overrides=values).matrices
    fast = max(float(np.abs(np.linalg.eigvals(mats[k])).max()) for k in ("A_i", "A_a"))
    sub = max(1, int(np.ceil(fast * dt / STEP_TARGET)))
    if sub > MAX_SUBSTEPS:
        raise FlexibleSimulationError(
            f"the loop is too stiff for dt = {dt:g} s: its fastest eigenvalue {fast:.3g} 1/s "
            f"needs {sub} RK4 steps per step (at most {MAX_SUBSTEPS}); use a smaller dt")
    return sub


def _vector(name, value, n, default):
    a = np.full(n, default, dtype=float) if value is None else np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise FlexibleSimulationError(f"{name} must be one number or {n} finite numbers")
    return a


def simulate_flexible_ndof(model: str = "flexible-ndof-nonlinear", *, n: float, delta: float,
                           duration: float, dt: float = 1e-4, arm=None, q_star=None,
                           offset=0.05, k_e=0.0, q_env=None, k_h=None,
                           controller: str = "hybrid", dof: int | None = None,
                           preset: str | None = None, overrides: dict | None = None,
                           sample_time: float | None = None,
                           substeps: int | None = None) -> FlexibleRun:
    """Simulate the flexible arm under the switched laws (module docstring).

    Parameters
    ----------
    model : {"flexible-ndof-nonlinear", "flexible-ndof-linear"}
        With gravity and the arm's M(q), C, g; or ``M`` constant without gravity.
    n, delta : float
        Admittance fraction in [0, 1] and period (s).
    duration, dt : float
        Length of the run and the output step (rounded to a whole number per period).
    arm : object, optional
        Link dynamics with ``mass``, ``coriolis``, ``gravity``, ``gravity_jacobian``
        (:class:`~hybrid_opt.simulate.arms.TwoLinkArm` by default for the nonlinear model,
        :func:`~hybrid_opt.simulate.arms.panda`, the URDF front end's ``Arm``).
    q_star : sequence, optional
        Configuration and virtual equilibrium ``q_0`` (default 0.3 rad per joint).
    offset : float or sequence
        Initial displacement from ``q*`` (rad).
    k_e : float, sequence or array
        Joint-space environment stiffness (``k_e I``, diagonal, or N x N PSD).
    q_env : sequence, optional
        Rest position of the environment (default ``q*``).
    k_h : array, optional
        ``N x 4N`` switch-time gain (``FlexibleGain.K_switch``); None: ``qdot_d = 0``.
    controller : {"hybrid", "impedance", "admittance"}
    dof : int, optional
        Joints of the linear model (default 2; for an arm, its number of joints).
    preset, overrides
        Model parameters (``K_m`` joint stiffness, gains ...). For an arm, ``M``, ``M_hat``
        and ``G`` are taken from it at ``q*`` and ``K_m`` defaults to 24000 Nm/rad.
    sample_time : float, optional
        Controller period of a digital loop (a whole number of ``dt``): the command is
        computed at the samples (and at each switch) and held; None or 0: continuous.
    substeps : int, optional
        RK4 steps per ``dt`` (default: from the fastest eigenvalue of the linearised modes,
        ``|lambda| h <= 0.5``).

    Returns
    -------
    FlexibleRun

    Raises
    ------
    FlexibleSimulationError
        Bad options (one line), or the run diverged (the time is given).
    """
    if model not in MODELS:
        raise FlexibleSimulationError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    if controller not in CONTROLLERS:
        raise FlexibleSimulationError(f"controller must be one of {', '.join(CONTROLLERS)}, "
                                      f"got {controller!r}")
    validate_inputs(delta=delta, n=n)
    if not (duration > 0 and dt > 0):
        raise FlexibleSimulationError("duration and dt must be > 0 (s)")
    gravity = model == "flexible-ndof-nonlinear"
    if gravity and arm is None:
        arm = TwoLinkArm()
    if not gravity and arm is not None:
        raise FlexibleSimulationError("flexible-ndof-linear has no arm (M constant, no "
                                      "gravity); use flexible-ndof-nonlinear")
    nj = arm.dof if arm is not None else (2 if dof is None else int(dof))
    if arm is not None and dof not in (None, nj):
        raise FlexibleSimulationError(f"dof {dof} does not match the arm's {nj} joints")
    qs = _vector("q_star", q_star, nj, 0.3)
    over = dict(overrides or {})
    if arm is not None:
        over = {**arm_overrides(arm, qs), "K_m": LWR_JOINT_STIFFNESS, **over}
    over["k_e"] = ke_matrix(k_e, nj)
    values = resolve(parameter_spec(model, nj), preset, over)
    loop = _Loop(values, arm, qs, _vector("q_env", q_env, nj, 0.0) if q_env is not None
                 else qs.copy())
    K = None if k_h is None else np.asarray(k_h, dtype=float)
    if K is not None and K.shape != (nj, 4 * nj):
        raise FlexibleSimulationError(f"k_h must be {nj} x {4 * nj}, got shape {K.shape}")
    per = max(1, int(round(delta / dt)))
    h = delta / per  # the output step: a whole number per period
    n_i = int(round((1.0 - n) * per))
    steps = int(round(duration / h))
    sample = 0 if sample_time is None or sample_time == 0 else int(round(sample_time / h))
    if sample_time and abs(sample * h - sample_time) > 1e-9 * sample_time:
        raise FlexibleSimulationError(f"sample_time = {sample_time:g} s is not a whole number "
                                      f"of steps dt = {h:g} s")
    sub = _substeps({k: v for k, v in values.items()}, model, nj, h) if substeps is None \
        else int(substeps)
    q_init = qs + _vector("offset", offset, nj, 0.0)
    z = np.concatenate([q_init, np.zeros(nj), q_init + loop.Km_inv @ loop.g(q_init),
                        np.zeros(nj), q_init, np.zeros(nj)])
    loop.qbar_guess = q_init.copy()
    out = np.zeros((steps + 1, 6 * nj))
    taus, fes = np.zeros((steps + 1, nj)), np.zeros((steps + 1, nj))
    mode = np.zeros(steps + 1, dtype=int)
    resets = 0

    def x_i(zz):
        return np.concatenate([zz[:nj] - qs, zz[nj:2 * nj], zz[2 * nj:3 * nj] - loop.theta_star,
                               zz[3 * nj:4 * nj]])

    def admittance_at(k):
        if controller != "hybrid":
            return controller == "admittance"
        return k % per >= n_i

    prev, held = False, None
    for k in range(steps + 1):
        adm = admittance_at(k)
        if adm and not prev:  # switch (or start) into admittance: the reset (5.77)
            u = np.zeros(nj) if K is None else K @ x_i(z)
            z[4 * nj:5 * nj] = loop.reset(z, u)
            z[5 * nj:] = u
            resets += 1
        if sample and (k % sample == 0 or adm != prev):  # ZOH command of the digital loop
            held = loop.command(z, adm)
        prev = adm
        out[k], mode[k] = z, int(adm)
        taus[k] = loop.command(z, adm) if held is None else held
        fes[k] = loop.fext(z[:nj])
        if k == steps:
            break
        for _ in range(sub):
            z = _rk4(loop, z, h / sub, adm, held)
        if not np.all(np.isfinite(z)) or np.abs(z).max() > 1e6:
            raise FlexibleSimulationError(f"the run diverged at t = {(k + 1) * h:.6g} s")
    t = np.arange(steps + 1) * h
    cols = [out[:, j * nj:(j + 1) * nj] for j in range(6)]
    X = np.column_stack([cols[0] - qs, cols[1], cols[2] - loop.theta_star, cols[3]])
    return FlexibleRun(t=t, q=cols[0], qdot=cols[1], theta=cols[2], thetadot=cols[3],
                       q_d=cols[4], qdot_d=cols[5], tau_m=taus, tau_ext=fes, mode=mode,
                       X_i=X, q_star=qs, theta_star=loop.theta_star, values=values,
                       resets=resets)
