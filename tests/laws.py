"""Independent numeric implementations of the thesis's plants and control laws.

Nothing here uses the derivation engine or SymPy: each model's plant equations of
motion, its impedance and admittance laws and its admittance reference ODE are
written again in plain numpy, straight from the thesis (chapters 2-6), with the
conventions of docs/architecture.rst, Conventions:

* ``x_0`` (``q_0``) constant, ``e = x - x_0``, ``e_d = x_d - x_0``; the desired
  admittance ODE uses ``M_theta`` wherever the thesis prints ``M`` or ``M_d``;
* flexible joint: ``F = K_m (y - x)``, ``y_0 = x_0``, ``y_d = x_d``, ``F_d = 0``,
  ``B_d = B_theta``, ``D_c = D_theta``, ``K_c = (1/K_theta - 1/K_m)^-1`` and the torque
  feedback ``K_T K_m^-1 F = K_T (y - x)`` read literally;
* ``m_hat`` is the controller's estimate of the link mass: it appears in the laws
  (every ``M M_theta^-1`` of an impedance law) and in the controller's reset
  computation; the plant itself moves with the true ``m``;
* LWR joint (6.2): the motor-side damping term is read ``D_m K_m^-1 taudot`` (the same
  term as in (6.1); the printed ``D_m^-1 K_m`` is not dimensionally consistent).

Every class offers, for a state vector in the thesis's order,

* ``xdot_i(X, f)`` / ``xdot_a(X, f)``: the state derivative of the raw closed loop
  (law evaluated, substituted into the EOM, accelerations solved, Xdot formed);
* ``force_i(X, f)`` / ``force_a(X, f)``: the control input of each law;
* where the reset also makes the force rate continuous, ``force_rate_i(X)`` /
  ``force_rate_a(X)``: dF/dt along each flow under the controller's model
  (``m`` replaced by ``m_hat``), by the chain rule on these implementations
  (complex-step directional derivative, exact to rounding).

``model_case`` (at the bottom) is the only place that touches the toolkit: it asks
:func:`symbolic.numeric.numeric_model` for the parameter values and the matrices under
test, memoised so that both test modules share the N-DOF derivations.
"""

from __future__ import annotations

import zlib
from functools import cache

import numpy as np

#: complex step for directional derivatives (no subtractive cancellation)
CSTEP = 1e-30


def directional(fun, z: np.ndarray, v: np.ndarray) -> np.ndarray:
    """d/ds fun(z + s v) at s = 0 by the complex step; fun must be analytic in z."""
    z = np.asarray(z, dtype=complex)
    return np.imag(fun(z + 1j * CSTEP * np.asarray(v))) / CSTEP


def stable_seed(*parts: object) -> int:
    """A seed that depends only on the given labels (not on Python's hash salt)."""
    return zlib.crc32("|".join(map(str, parts)).encode())


# --------------------------------------------------------------------------------------
# rigid single-DOF mass: chapter 2 and 3
# --------------------------------------------------------------------------------------


class Rigid1:
    """Rigid 1-DOF mass (2.1) under impedance (2.7) and admittance (2.9) or (3.28).

    States: impedance ``(e, edot)`` (2.17); admittance ``(e, edot, e_d, edot_d)`` (2.19).
    ``convex=True`` is the convex combination (3.20) with the reference always running.
    """

    states_i = ["e", "edot"]
    states_a = ["e", "edot", "e_d", "edot_d"]

    def __init__(self, p: dict, *, pd: bool = False, measured: bool = False,
                 x0: float = 0.0) -> None:
        self.m, self.m_hat = p["m"], p["m_hat"]
        self.Mt, self.Dt, self.Kt = p["M_theta"], p["D_theta"], p["K_theta"]
        self.Kp, self.Kd, self.ke = p["K_p"], p["K_d"], p["k_e"]
        self.n = p.get("n")
        self.pd, self.measured, self.x0 = pd, measured, x0

    # -- ingredients -------------------------------------------------------------
    def fext(self, x, f):
        """(2.14) F_ext = -k_e (x - x_0), or the measured force."""
        return f if self.measured else -self.ke * (x - self.x0)

    def law_i(self, x, xdot, fe):
        """(2.7) with xddot_0 = xdot_0 = 0 (2.15); the controller's mass is m_hat."""
        r = self.m_hat / self.Mt
        return (r - 1.0) * fe - r * (self.Dt * xdot + self.Kt * (x - self.x0))

    def law_a(self, x, xdot, xd, xdotd):
        """(2.9) F = K_p (x_d - x) - K_d xdot, or PD (3.28)."""
        if self.pd:
            return -self.Kp * (x - xd) - self.Kd * (xdot - xdotd)
        return self.Kp * (xd - x) - self.Kd * xdot

    def ref_acc(self, xd, xdotd, fe):
        """(2.10) M_theta xddot_d + D_theta xdot_d + K_theta (x_d - x_0) = F_ext."""
        return (fe - self.Dt * xdotd - self.Kt * (xd - self.x0)) / self.Mt

    # -- flows ---------------------------------------------------------------------
    def xdot_i(self, X, f=None, *, model: bool = False):
        mass = self.m_hat if model else self.m
        x, v = self.x0 + X[0], X[1]
        fe = self.fext(x, f)
        acc = (self.law_i(x, v, fe) + fe) / mass  # (2.1)
        return np.array([v, acc])

    def _adm(self, X, f, force, mass):
        x, v, xd, vd = self.x0 + X[0], X[1], self.x0 + X[2], X[3]
        fe = self.fext(x, f)
        acc = (force(x, v, xd, vd, fe) + fe) / mass  # (2.1)
        return np.array([v, acc, vd, self.ref_acc(xd, vd, fe)])

    def xdot_a(self, X, f=None, *, model: bool = False):
        mass = self.m_hat if model else self.m
        return self._adm(X, f, lambda x, v, xd, vd, fe: self.law_a(x, v, xd, vd), mass)

    def xdot_convex(self, X):
        """(3.20) F = n F_a + (1 - n) F_i, reference (2.10) running."""
        n = self.n
        return self._adm(
            X, None,
            lambda x, v, xd, vd, fe: n * self.law_a(x, v, xd, vd)
            + (1 - n) * self.law_i(x, v, fe),
            self.m,
        )

    # -- forces ----------------------------------------------------------------------
    def force_i(self, X, f=None):
        x = self.x0 + X[0]
        return np.array([self.law_i(x, X[1], self.fext(x, f))])

    def force_a(self, X, f=None):
        return np.array([self.law_a(self.x0 + X[0], X[1], self.x0 + X[2], X[3])])

    def force_rate_i(self, X):
        return directional(self.force_i, X, self.xdot_i(X, model=True))

    def force_rate_a(self, X):
        return directional(self.force_a, X, self.xdot_a(X, model=True))


# --------------------------------------------------------------------------------------
# linear N-DOF rigid joints: section 4.1
# --------------------------------------------------------------------------------------


def _names(n: int) -> list[str]:
    return [f"{s}_{i + 1}" for s in ("e", "edot", "e_d", "edot_d") for i in range(n)]


class RigidNLinear:
    """(4.1) M qddot + C qdot + G q = tau + tau_ext; impedance (4.3), admittance (4.5),
    reference (4.6), spring (4.10); states (e, edot, e_d, edot_d) (4.16) in both modes
    (the reference ODE runs in the impedance mode too, (4.19) rows 3-4)."""

    def __init__(self, p: dict, dof: int, q0: np.ndarray) -> None:
        self.n = dof
        self.M, self.C, self.G = p["M"], p["C"], p["G"]
        self.Mt, self.Dt, self.Kt = p["M_theta"], p["D_theta"], p["K_theta"]
        self.Kp, self.Kd, self.ke = p["K_p"], p["K_d"], p["k_e"]
        self.q0 = np.asarray(q0, dtype=float)
        self.MMt = self.M @ np.linalg.inv(self.Mt)
        self.states_i = self.states_a = _names(dof)

    def split(self, X):
        n, q0 = self.n, self.q0
        return q0 + X[:n], X[n:2 * n], q0 + X[2 * n:3 * n], X[3 * n:]

    def fext(self, q):
        return -self.ke @ (q - self.q0)  # (4.10)

    def law_i(self, q, qd, fe):  # (4.3), qddot_0 = 0 (4.11)
        eye = np.eye(self.n)
        return (self.C @ qd + self.G @ q
                + self.MMt @ (-self.Kt @ (q - self.q0) - self.Dt @ qd) + (self.MMt - eye) @ fe)

    def law_a(self, q, qd, qr):  # (4.5)
        return -self.Kp @ (q - qr) - self.Kd @ qd + self.C @ qd + self.G @ q

    def ref_acc(self, qr, qrd, fe):  # (4.6), qdot_0 = qddot_0 = 0
        return np.linalg.solve(self.Mt, fe - self.Dt @ qrd - self.Kt @ (qr - self.q0))

    def _flow(self, X, tau_of):
        q, qd, qr, qrd = self.split(X)
        fe = self.fext(q)
        tau = tau_of(q, qd, qr, fe)
        qdd = np.linalg.solve(self.M, tau + fe - self.C @ qd - self.G @ q)  # (4.1)
        return np.concatenate([qd, qdd, qrd, self.ref_acc(qr, qrd, fe)])

    def xdot_i(self, X, f=None, *, model: bool = False):
        return self._flow(X, lambda q, qd, qr, fe: self.law_i(q, qd, fe))

    def xdot_a(self, X, f=None, *, model: bool = False):
        return self._flow(X, lambda q, qd, qr, fe: self.law_a(q, qd, qr))

    def force_i(self, X, f=None):
        q, qd, _, _ = self.split(X)
        return self.law_i(q, qd, self.fext(q))

    def force_a(self, X, f=None):
        q, qd, qr, _ = self.split(X)
        return self.law_a(q, qd, qr)

    def force_rate_i(self, X):
        return directional(self.force_i, X, self.xdot_i(X))

    def force_rate_a(self, X):
        return directional(self.force_a, X, self.xdot_a(X))


# --------------------------------------------------------------------------------------
# nonlinear N-DOF rigid joints: section 4.2
# --------------------------------------------------------------------------------------


class Dynamics:
    """A smooth M(q) (symmetric positive definite for every q), C(q, qdot), G(q).

    ``dof == 2``: the planar two-link arm (point masses at the link ends); otherwise
    random smooth trigonometric functions. All are analytic, so the complex step works.
    """

    def __init__(self, dof: int, rng: np.random.Generator) -> None:
        self.n = dof
        if dof == 2:
            m1, m2 = rng.uniform(0.5, 3.0, 2)
            l1, l2 = rng.uniform(0.3, 1.0, 2)
            self.arm = (m1, m2, l1, l2, 9.81)
            return
        self.arm = None
        r = rng.standard_normal((dof, dof))
        self.M0 = r @ r.T + (dof + 1.0) * np.eye(dof)
        a = rng.uniform(-0.3, 0.3, (dof, dof))
        b = rng.uniform(-0.3, 0.3, (dof, dof))
        self.a, self.b = (a + a.T) / 2, (b + b.T) / 2
        self.c = rng.uniform(-1.0, 1.0, (dof, dof))
        self.g = rng.uniform(-20.0, 20.0, dof)
        self.h = rng.uniform(-5.0, 5.0, (dof, dof))

    def M(self, q):
        if self.arm is not None:
            m1, m2, l1, l2, _ = self.arm
            c2 = np.cos(q[1])
            m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2
            m12 = m2 * l2**2 + m2 * l1 * l2 * c2
            return np.array([[m11, m12], [m12, m2 * l2**2]])
        cq = np.cos(q[:, None] + q[None, :])
        sq = np.sin(q[:, None]) * np.sin(q[None, :])
        return self.M0 + self.a * cq + self.b * sq

    def C(self, q, qd):
        if self.arm is not None:
            _, m2, l1, l2, _ = self.arm
            h = m2 * l1 * l2 * np.sin(q[1])
            return np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
        return self.c * np.sin(q[:, None] - 0.5 * q[None, :] + 0.3) * (1.0 + qd[None, :])

    def G(self, q):
        if self.arm is not None:
            m1, m2, l1, l2, g = self.arm
            c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
            return np.array([(m1 + m2) * g * l1 * c1 + m2 * g * l2 * c12, m2 * g * l2 * c12])
        return self.g * np.sin(q) + self.h @ np.cos(q)


class RigidNNonlinear:
    """(4.35) M(q) qddot + C(q, qdot) qdot + G(q) = tau + tau_ext; computed-torque
    impedance (4.37), admittance (4.39) with reference (4.41), spring (4.44).

    Errors relative to a solution r of (4.45): e = q - r, e_d = q_d - r (the thesis's
    e_d = qdot - rdot is a typo), both modes with (e, edot, e_d, edot_d) (4.48), (4.51).
    ``instant`` holds the time-varying signals at the instant considered: r, rdot, the
    virtual trajectory q_0 with its first three derivatives, and the constant q_ext.
    """

    def __init__(self, p: dict, dof: int, dyn: Dynamics) -> None:
        self.n, self.dyn = dof, dyn
        self.Mt, self.Dt, self.Kt = p["M_theta"], p["D_theta"], p["K_theta"]
        self.Kp, self.Kd, self.Md, self.ke = p["K_p"], p["K_d"], p["M_d"], p["k_e"]
        self.states_i = self.states_a = _names(dof)
        self.instant: dict[str, np.ndarray] = {}

    def new_instant(self, rng: np.random.Generator) -> None:
        n = self.n
        self.instant = {k: rng.uniform(-1.0, 1.0, n)
                        for k in ("r", "rd", "q0", "q0d", "q0dd", "q0ddd", "qext")}

    # -- ingredients (v = (q, qd, qr, qrd, q0, q0d, q0dd) for the chain rule) ---------
    def fext(self, q):
        return -self.ke @ (q - self.instant["qext"])  # (4.44)

    def ref_acc(self, qr, qrd, fe, q0, q0d, q0dd):  # (4.41)
        return q0dd + np.linalg.solve(self.Mt, fe - self.Dt @ (qrd - q0d) - self.Kt @ (qr - q0))

    def r_acc(self):  # (4.45)
        s = self.instant
        rhs = (-self.Dt @ (s["rd"] - s["q0d"]) - self.Kt @ (s["r"] - s["q0"])
               - self.ke @ (s["r"] - s["qext"]))
        return s["q0dd"] + np.linalg.solve(self.Mt, rhs)

    def tau_i(self, q, qd, q0, q0d, q0dd):  # (4.37)
        d, eye = self.dyn, np.eye(self.n)
        M = d.M(q)
        MMt = M @ np.linalg.inv(self.Mt)
        fe = self.fext(q)
        return (d.C(q, qd) @ qd + d.G(q) + M @ q0dd
                - MMt @ (self.Kt @ (q - q0) + self.Dt @ (qd - q0d)) + (MMt - eye) @ fe)

    def tau_a(self, q, qd, qr, qrd, q0, q0d, q0dd):  # (4.39)
        d = self.dyn
        M = d.M(q)
        fe = self.fext(q)
        track = np.linalg.solve(self.Md, -self.Kp @ (q - qr) - self.Kd @ (qd - qrd))
        return (d.C(q, qd) @ qd + d.G(q) + M @ self.ref_acc(qr, qrd, fe, q0, q0d, q0dd)
                - fe + M @ track)

    def qdd(self, q, qd, tau):  # (4.35) solved for the accelerations
        d = self.dyn
        return np.linalg.solve(d.M(q), tau + self.fext(q) - d.C(q, qd) @ qd - d.G(q))

    # -- state <-> signals -------------------------------------------------------------
    def signals(self, X):
        n, s = self.n, self.instant
        return (s["r"] + X[:n], s["rd"] + X[n:2 * n], s["r"] + X[2 * n:3 * n],
                s["rd"] + X[3 * n:], s["q0"], s["q0d"], s["q0dd"])

    def _flow_v(self, v, tau):
        """Time derivative of v = (q, qd, qr, qrd, q0, q0d, q0dd) under torque tau."""
        q, qd, qr, qrd, q0, q0d, q0dd = v
        qrdd = self.ref_acc(qr, qrd, self.fext(q), q0, q0d, q0dd)
        return (qd, self.qdd(q, qd, tau), qrd, qrdd, q0d, q0dd, self.instant["q0ddd"])

    def _xdot(self, X, law):
        v = self.signals(X)
        _, qdot, _, qrd, *_ = v
        vdot = self._flow_v(v, law(*v))
        rdd = self.r_acc()
        rd = self.instant["rd"]
        return np.concatenate([qdot - rd, vdot[1] - rdd, qrd - rd, vdot[3] - rdd])

    def _law_i(self, q, qd, qr, qrd, q0, q0d, q0dd):
        return self.tau_i(q, qd, q0, q0d, q0dd)

    def xdot_i(self, X, f=None, *, model: bool = False):
        return self._xdot(X, self._law_i)

    def xdot_a(self, X, f=None, *, model: bool = False):
        return self._xdot(X, self.tau_a)

    def force_i(self, X, f=None):
        return self._law_i(*self.signals(X))

    def force_a(self, X, f=None):
        return self.tau_a(*self.signals(X))

    def _rate(self, X, law):
        v = self.signals(X)
        vdot = self._flow_v(v, law(*v))
        flat = np.concatenate(v)
        n = self.n

        def f(z):
            return law(*(z[k * n:(k + 1) * n] for k in range(7)))

        return directional(f, flat, np.concatenate(vdot))

    def force_rate_i(self, X):
        return self._rate(X, self._law_i)

    def force_rate_a(self, X):
        return self._rate(X, self.tau_a)


# --------------------------------------------------------------------------------------
# flexible single-DOF joint: chapter 5
# --------------------------------------------------------------------------------------


class Flexible1:
    """(5.1)-(5.3) m xddot = F + F_ext, B yddot + F = F_m, F = K_m (y - x); passive
    impedance (5.5), admittance (5.24) or PD (5.60), reference (5.28) with M_theta.

    States: impedance (e, edot, e_theta, edot_theta) (5.36); admittance adds
    (e_d, edot_d) (5.41), e_theta = y - x_0 (y_0 = x_0), e_d = x_d - x_0 (y_d = x_d).
    """

    states_i = ["e", "edot", "e_theta", "edot_theta"]
    states_a = states_i + ["e_d", "edot_d"]

    def __init__(self, p: dict, *, pd: bool = False, measured: bool = False,
                 x0: float = 0.0) -> None:
        self.m, self.m_hat, self.B, self.Bt = p["m"], p["m_hat"], p["B"], p["B_theta"]
        self.Km, self.Kp, self.Kd, self.KT, self.KS = (p["K_m"], p["K_p"], p["K_d"], p["K_T"],
                                                       p["K_S"])
        self.Mt, self.Dt, self.Kt, self.ke = p["M_theta"], p["D_theta"], p["K_theta"], p["k_e"]
        self.Kc = 1.0 / (1.0 / self.Kt - 1.0 / self.Km)  # (5.16)
        self.Dc = self.Dt  # (5.21)
        self.pd, self.measured, self.x0 = pd, measured, x0

    def fext(self, x, f):
        return f if self.measured else -self.ke * (x - self.x0)  # (5.33)

    def law_i(self, x, xd, y, yd, fe):
        """(5.5), y_0 = x_0, ydot_0 = xddot_0 = 0; the controller's link mass is m_hat."""
        F = self.Km * (y - x)
        r, ratio = self.m_hat / self.Mt, self.B / self.Bt
        return (ratio * (r * (-self.Kc * (y - self.x0) - self.Dc * yd) + (r - 1.0) * fe)
                + (1.0 - ratio) * F)

    def law_a(self, x, xd, y, yd, xr, xrd):
        """(5.24) (or (5.60) with ydot_d = xdot_d), y_d = x_d, F_d = Fdot_d = 0."""
        F, Fd = self.Km * (y - x), self.Km * (yd - xd)
        ratio = self.B / self.Bt
        damp = self.Kd * (yd - xrd) if self.pd else self.Kd * yd
        inner = -self.Kp * (y - xr) - damp - self.KT / self.Km * F - self.KS / self.Km * Fd
        return ratio * inner + (1.0 - ratio) * F

    def ref_acc(self, xr, xrd, fe):  # (5.28), M_theta as the desired inertia
        return (fe - self.Dt * xrd - self.Kt * (xr - self.x0)) / self.Mt

    def _plant(self, x, y, Fm, fe, mass):
        F = self.Km * (y - x)  # (5.3)
        return (F + fe) / mass, (Fm - F) / self.B  # (5.1), (5.2)

    def xdot_i(self, X, f=None, *, model: bool = False):
        mass = self.m_hat if model else self.m
        x, xd, y, yd = self.x0 + X[0], X[1], self.x0 + X[2], X[3]
        fe = self.fext(x, f)
        xdd, ydd = self._plant(x, y, self.law_i(x, xd, y, yd, fe), fe, mass)
        return np.array([xd, xdd, yd, ydd])

    def xdot_a(self, X, f=None, *, model: bool = False):
        mass = self.m_hat if model else self.m
        x, xd, y, yd = self.x0 + X[0], X[1], self.x0 + X[2], X[3]
        xr, xrd = self.x0 + X[4], X[5]
        fe = self.fext(x, f)
        xdd, ydd = self._plant(x, y, self.law_a(x, xd, y, yd, xr, xrd), fe, mass)
        return np.array([xd, xdd, yd, ydd, xrd, self.ref_acc(xr, xrd, fe)])

    def force_i(self, X, f=None):
        x = self.x0 + X[0]
        return np.array([self.law_i(x, X[1], self.x0 + X[2], X[3], self.fext(x, f))])

    def force_a(self, X, f=None):
        x0 = self.x0
        return np.array([self.law_a(x0 + X[0], X[1], x0 + X[2], X[3], x0 + X[4], X[5])])

    def force_rate_i(self, X):
        return directional(self.force_i, X, self.xdot_i(X, model=True))

    def force_rate_a(self, X):
        return directional(self.force_a, X, self.xdot_a(X, model=True))


# --------------------------------------------------------------------------------------
# KUKA-DLR LWR joint: chapter 6 (nonlinear)
# --------------------------------------------------------------------------------------


class LwrJoint:
    """(6.1)-(6.3) with g(q) = -g_0 sin q (6.5); impedance (6.7) with the static link
    estimate qbar_l(theta) = h_l^-1(theta) (6.8)-(6.10); admittance (6.11) with
    reference (6.12); qdot_0 = qddot_0 = 0; tau_ext measured.

    States about the free-space equilibrium q = q_d = q_0, theta = theta* =
    q_0 + g(q_0)/K_m: (q - q_0, qdot, theta - theta*, thetadot[, q_d - q_0, qdot_d]).
    """

    states_i = ["e", "edot", "e_theta", "edot_theta"]
    states_a = states_i + ["e_d", "edot_d"]

    def __init__(self, p: dict) -> None:
        self.m, self.m_hat, self.B, self.Bt = p["m"], p["m_hat"], p["B"], p["B_theta"]
        self.Km, self.Dm, self.g0, self.q0 = p["K_m"], p["D_m"], p["g_0"], p["q_0"]
        self.Kp, self.Kd, self.KT, self.KS = p["K_p"], p["K_d"], p["K_T"], p["K_S"]
        self.Mt, self.Dt, self.Kt = p["M_theta"], p["D_theta"], p["K_theta"]
        self.theta_star = self.q0 + self.g(self.q0) / self.Km

    def g(self, q):
        return -self.g0 * np.sin(q)  # (6.5)

    def h_l(self, q):  # (6.9), (6.10)
        return q + (self.g(q) - self.Kt * (q - self.q0)) / self.Km

    def qbar(self, theta: float) -> float:
        """(6.8) qbar_l(theta) = h_l^-1(theta), by Newton iteration."""
        q = theta
        for _ in range(50):
            dh = 1.0 + (-self.g0 * np.cos(q) - self.Kt) / self.Km  # h_l'(q)
            step = (self.h_l(q) - theta) / dh
            q -= step
            if abs(step) <= 1e-16 * max(1.0, abs(q)):
                break
        return q

    def law_i(self, q, qd, th, thd, f):  # (6.7), D_theta (theta - qdot_0) read thetadot
        qb = self.qbar(th)
        tau = self.Km * (th - q)
        r, ratio = self.m_hat / self.Mt, self.B / self.Bt
        return (ratio * (self.g(qb) + r * (-self.Kt * (qb - self.q0) - self.Dt * thd)
                         + (r - 1.0) * f)
                + (1.0 - ratio) * tau)

    def law_a(self, q, qd, th, thd, qr, qrd):  # (6.11)
        tau = self.Km * (th - q)
        ratio = self.B / self.Bt
        inner = (-self.Kp * th - self.Kd * thd - self.KT * (th - q) - self.KS * (thd - qd)
                 + (self.Km + self.KT + self.Kp) / self.Km * self.g(qr)
                 + self.Kp * qr + self.Kd * qrd)
        return ratio * inner + (1.0 - ratio) * tau

    def ref_acc(self, qr, qrd, f):  # (6.12)
        return (f - self.Dt * qrd - self.Kt * (qr - self.q0)) / self.Mt

    def _plant(self, q, qd, th, thd, taum, f, mass):
        tau, taud = self.Km * (th - q), self.Km * (thd - qd)  # (6.3)
        qdd = (-self.g(q) + tau + self.Dm / self.Km * taud + f) / mass  # (6.1)
        thdd = (taum - tau - self.Dm / self.Km * taud) / self.B  # (6.2), D_m K_m^-1
        return qdd, thdd

    def signals(self, X):
        return self.q0 + X[0], X[1], self.theta_star + X[2], X[3]

    def xdot_i(self, X, f=0.0, *, model: bool = False):
        q, qd, th, thd = self.signals(X)
        taum = self.law_i(q, qd, th, thd, f)
        qdd, thdd = self._plant(q, qd, th, thd, taum, f, self.m_hat if model else self.m)
        return np.array([qd, qdd, thd, thdd])

    def xdot_a(self, X, f=0.0, *, model: bool = False):
        q, qd, th, thd = self.signals(X)
        qr, qrd = self.q0 + X[4], X[5]
        taum = self.law_a(q, qd, th, thd, qr, qrd)
        qdd, thdd = self._plant(q, qd, th, thd, taum, f, self.m_hat if model else self.m)
        return np.array([qd, qdd, thd, thdd, qrd, self.ref_acc(qr, qrd, f)])

    def force_i(self, X, f=0.0):
        return np.array([self.law_i(*self.signals(X), f)])

    def force_a(self, X, f=0.0):
        return np.array([self.law_a(*self.signals(X), self.q0 + X[4], X[5])])


# --------------------------------------------------------------------------------------
# parameter sets and the matrices under test
# --------------------------------------------------------------------------------------

RIGID_1DOF = ("rigid-1dof", "rigid-1dof-convex", "rigid-1dof-pd", "rigid-1dof-measured")
FLEXIBLE = ("flexible-1dof", "flexible-1dof-pd", "flexible-1dof-measured")
NDOF = ("rigid-ndof-linear", "rigid-ndof-nonlinear")
MEASURED = ("rigid-1dof-measured", "flexible-1dof-measured", "lwr-joint")
#: models whose reset also makes the force derivative continuous
RATE_RESET = ("rigid-1dof", "rigid-ndof-linear", "rigid-ndof-nonlinear", "flexible-1dof")
PRESETS = {"rigid": ("2.33", "2.34", "3.26"), "flexible": ("5.58", "6.5"), "lwr": ("6.5",)}


def family(model_id: str) -> str:
    if model_id in RIGID_1DOF or model_id in NDOF:
        return "rigid"
    return "flexible" if model_id in FLEXIBLE else "lwr"


def spd(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    """A random symmetric positive-definite matrix, eigenvalues in [lo, hi] before the
    entries are rounded to four significant digits (small exact rationals keep the
    N-DOF derivations fast; with lo >= hi/100 the rounding keeps it definite)."""
    qm, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = qm @ np.diag(rng.uniform(lo, hi, n)) @ qm.T
    return _round4((a + a.T) / 2)


def _round4(a):
    a = np.asarray(a, dtype=float)
    top = np.abs(a).max()
    return np.round(a, int(3 - np.floor(np.log10(top)))) if top > 0 else a


def _coupled_spring(rng: np.random.Generator, n: int) -> np.ndarray:
    """A nearly singular environment: c k k^T + I with an integer k (exact in floats)."""
    k = rng.integers(-3, 4, (n, 1)).astype(float)
    k[0, 0] = 3.0
    return float(rng.integers(10, 1000)) * (k @ k.T) + np.eye(n)


def random_parameters(model_id: str, index: int, dof: int | None = None) -> dict:
    """Random parameter overrides: m != M_theta, m_hat != m; random SPD matrices.

    ``index`` odd: a nearly singular, coupling environment stiffness k_e. For the
    nonlinear N-DOF model at dof >= 3 the matrices other than k_e are diagonal (random,
    distinct entries): full matrices make its exact derivation take ~20 s; the coupled
    case is covered at dof 2 and by the linear model.
    """
    rng = np.random.default_rng(stable_seed("params", model_id, index, dof))
    u = rng.uniform
    fam = family(model_id)
    if model_id in NDOF:
        n = dof
        out = {"M_theta": spd(rng, n, 0.3, 3.0), "D_theta": spd(rng, n, 5, 60),
               "K_theta": spd(rng, n, 50, 500), "K_p": spd(rng, n, 1e4, 1e6),
               "K_d": spd(rng, n, 50, 2000)}
        if model_id == "rigid-ndof-linear":
            c = _round4(rng.uniform(-5, 5, (n, n)))
            out.update({"M": spd(rng, n, 0.5, 3.0), "C": (c + c.T) / 2,
                        "G": _round4(rng.uniform(-50, 50, (n, n)))})
        else:
            out["M_d"] = spd(rng, n, 0.3, 3.0)
            if n >= 3:
                out = {k: np.diag(np.diag(v)) for k, v in out.items()}
        out["k_e"] = _coupled_spring(rng, n) if index % 2 else spd(rng, n, 1e2, 1e4)
        for k, v in out.items():
            if k not in ("C", "G"):
                assert np.all(np.linalg.eigvalsh(v) > 0), (k, v)
        return out
    if fam == "rigid":
        m = u(0.5, 3.0)
        out = {"m": m, "m_hat": m * u(0.6, 1.4), "M_theta": m * u(1.3, 2.5),
               "D_theta": u(5, 60), "K_theta": u(50, 500), "K_p": 10 ** u(3, 6),
               "K_d": u(50, 2000), "k_e": 10 ** u(1, 4)}
        if model_id == "rigid-1dof-convex":
            out["n"] = u(0.05, 0.95)
        return out
    m = u(1.0, 5.0)
    b = u(0.5, 2.0)
    out = {"m": m, "m_hat": m * u(0.6, 1.4), "B": b, "B_theta": b / u(2.0, 6.0),
           "K_m": u(1e4, 5e4), "K_p": u(1e3, 2e5), "K_d": u(50, 500),
           "K_T": u(-1e5, 1e5), "K_S": u(-3e3, 3e3), "M_theta": m * u(0.5, 0.8),
           "D_theta": u(10, 60), "K_theta": u(50, 500)}
    if fam == "flexible":
        out["k_e"] = 10 ** u(1, 4)
    else:
        out.update({"D_m": u(5, 20), "g_0": u(30, 100), "q_0": u(-1, 1),
                    "K_T": u(-1, 1), "K_S": u(-0.01, 0.01)})
    return out


@cache
def model_case(model_id: str, pset: str, dof: int | None = None):
    """(values, derived, mats) of a model at a preset (``'2.33'`` ...) or ``'random<k>'``.

    For the LWR joint q_0 is drawn in [-1, 1] for the presets too.
    """
    from symbolic.numeric import numeric_model

    if pset.startswith("random"):
        overrides = random_parameters(model_id, int(pset[len("random"):]), dof)
        return numeric_model(model_id, overrides=overrides, dof=dof)
    overrides = {}
    if model_id == "lwr-joint":
        overrides["q_0"] = np.random.default_rng(stable_seed("q0", pset)).uniform(-1, 1)
    return numeric_model(model_id, preset=pset, overrides=overrides, dof=dof)


def implementation(model_id: str, values: dict, *, dof: int | None = None,
                   rng: np.random.Generator | None = None):
    """This module's implementation of a model at the given parameter values.

    ``rng`` draws what the matrices must not depend on: the constant x_0 / q_0 of the
    linear models and the M(q), C, G functions of the nonlinear N-DOF model.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    x0 = rng.uniform(-2.0, 2.0)
    if model_id in RIGID_1DOF:
        return Rigid1(values, pd=model_id in ("rigid-1dof-pd", "rigid-1dof-measured"),
                      measured=model_id == "rigid-1dof-measured", x0=x0)
    if model_id in FLEXIBLE:
        return Flexible1(values, pd=model_id != "flexible-1dof",
                         measured=model_id == "flexible-1dof-measured", x0=x0)
    if model_id == "rigid-ndof-linear":
        return RigidNLinear(values, dof, rng.uniform(-2.0, 2.0, dof))
    if model_id == "rigid-ndof-nonlinear":
        return RigidNNonlinear(values, dof, Dynamics(dof, rng))
    if model_id == "lwr-joint":
        return LwrJoint(values)
    raise KeyError(model_id)
