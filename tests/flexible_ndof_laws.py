"""Independent numpy implementation of the N-DOF flexible-joint arm and its laws.

Written straight from the thesis (5.1)-(5.5), (5.16), (5.21), (5.24), (5.28), (5.60) with
matrices, and (6.7)-(6.11) for gravity, without the derivation engine or SymPy (style of
``tests/laws.py``):

* plant ``M(q) qddot + C(q, qdot) qdot + g(q) = tau + tau_ext``, ``B thetaddot + tau =
  tau_m``, ``tau = K_m (theta - q)``, spring ``tau_ext = -k_e (q - q_0)``;
* impedance without gravity: (5.5) with ``K_c = inv(inv(K_theta) - inv(K_m))`` (5.16) and
  ``D_c = D_theta`` (5.21); with gravity: (6.7) with the static link estimate ``qbar``
  found by Newton's method on ``h(q) = q + K_m^-1 (g(q) - K_theta (q - q_0)) = theta``;
* admittance (5.60) (``pd``) or (5.24) (``p``), plus ``(K_m + K_T + K_p) K_m^-1 g(q_d)``
  with gravity (6.11); reference (5.28) with ``M_theta``;
* the controller's inertia estimate ``M_hat(q) = M_hat + M(q) - M(q*)``.

States ``(e, edot, e_theta, edot_theta[, e_d, edot_d])`` with ``e = q - q_0``,
``e_theta = theta - theta*``, ``theta* = q_0 + K_m^-1 g(q_0)``, ``e_d = q_d - q_0``.
"""

from __future__ import annotations

import numpy as np
from laws import directional, spd, stable_seed


def names(n: int, admittance: bool) -> list[str]:
    groups = ["e", "edot", "e_theta", "edot_theta"] + (["e_d", "edot_d"] if admittance else [])
    return [f"{s}_{i + 1}" for s in groups for i in range(n)]


class FlexibleN:
    """The raw closed loop of N flexible joints (module docstring).

    ``dyn`` (a :class:`laws.Dynamics`) gives M(q), C(q, qdot), g(q); None: the linear arm
    ``M`` constant, no Coriolis, no gravity.
    """

    def __init__(self, p: dict, dof: int, q0: np.ndarray, *, admittance: str = "pd",
                 dyn=None) -> None:
        self.n, self.p, self.dyn, self.pd = dof, p, dyn, admittance == "pd"
        self.q0 = np.asarray(q0, dtype=float)
        self.Km_inv = np.linalg.inv(p["K_m"])
        self.R = p["B"] @ np.linalg.inv(p["B_theta"])
        self.Mt_inv = np.linalg.inv(p["M_theta"])
        self.Kc = np.linalg.inv(np.linalg.inv(p["K_theta"]) - self.Km_inv)  # (5.16)
        self.theta_star = self.q0 + self.Km_inv @ self.g(self.q0)
        self.states_i, self.states_a = names(dof, False), names(dof, True)

    # -- plant ingredients ----------------------------------------------------------------
    def M(self, q):
        return self.p["M"] if self.dyn is None else self.dyn.M(q)

    def M_hat(self, q):
        if self.dyn is None:
            return self.p["M_hat"]
        return self.p["M_hat"] + self.dyn.M(q) - self.dyn.M(self.q0)

    def g(self, q):
        return 0.0 * q if self.dyn is None else self.dyn.G(q)

    def coriolis(self, q, qd):
        return 0.0 * qd if self.dyn is None else self.dyn.C(q, qd) @ qd

    def fext(self, q):
        return -self.p["k_e"] @ (q - self.q0)  # (5.33)

    def qbar(self, theta):
        """(6.8) h^-1(theta) by Newton's method (Jacobian by the complex step)."""
        p, n = self.p, self.n

        def h(q):
            return q + self.Km_inv @ (self.g(q) - p["K_theta"] @ (q - self.q0))

        q = np.array(theta, dtype=float)
        for _ in range(60):
            jac = np.column_stack([directional(h, q, np.eye(n)[k]) for k in range(n)])
            step = np.linalg.solve(jac, h(q) - theta)
            q = q - step
            if np.abs(step).max() <= 1e-16 * max(1.0, np.abs(q).max()):
                break
        return q

    # -- laws -------------------------------------------------------------------------------
    def law_i(self, q, qd, th, thd, fe):
        p, eye = self.p, np.eye(self.n)
        tau = p["K_m"] @ (th - q)
        MMt = self.M_hat(q) @ self.Mt_inv
        if self.dyn is None:  # (5.5), y_0 = x_0, D_c = D_theta
            inner = MMt @ (-self.Kc @ (th - self.q0) - p["D_theta"] @ thd)
        else:  # (6.7)
            qb = self.qbar(th)
            inner = self.g(qb) + MMt @ (-p["K_theta"] @ (qb - self.q0) - p["D_theta"] @ thd)
        return self.R @ (inner + (MMt - eye) @ fe) + (eye - self.R) @ tau

    def law_a(self, q, qd, th, thd, qr, qrd):
        p, eye = self.p, np.eye(self.n)
        tau, taud = p["K_m"] @ (th - q), p["K_m"] @ (thd - qd)
        damp = p["K_d"] @ (thd - qrd) if self.pd else p["K_d"] @ thd  # (5.60) / (5.24)
        inner = (-p["K_p"] @ (th - qr) - damp - p["K_T"] @ self.Km_inv @ tau
                 - p["K_S"] @ self.Km_inv @ taud)
        if self.dyn is not None:  # (6.11)
            inner = inner + (p["K_m"] + p["K_T"] + p["K_p"]) @ self.Km_inv @ self.g(qr)
        return self.R @ inner + (eye - self.R) @ tau

    def ref_acc(self, qr, qrd, fe):  # (5.28)
        p = self.p
        return self.Mt_inv @ (fe - p["D_theta"] @ qrd - p["K_theta"] @ (qr - self.q0))

    # -- flows ------------------------------------------------------------------------------
    def split(self, X):
        n = self.n
        out = [self.q0 + X[:n], X[n:2 * n], self.theta_star + X[2 * n:3 * n], X[3 * n:4 * n]]
        if len(X) > 4 * n:
            out += [self.q0 + X[4 * n:5 * n], X[5 * n:]]
        return out

    def _plant(self, q, qd, th, taum, fe, model):
        p = self.p
        tau = p["K_m"] @ (th - q)
        mass = self.M_hat(q) if model else self.M(q)
        qdd = np.linalg.solve(mass, tau + fe - self.coriolis(q, qd) - self.g(q))
        thdd = np.linalg.solve(p["B"], taum - tau)
        return qdd, thdd

    def xdot_i(self, X, f=None, *, model: bool = False):
        q, qd, th, thd = self.split(X)
        fe = self.fext(q)
        qdd, thdd = self._plant(q, qd, th, self.law_i(q, qd, th, thd, fe), fe, model)
        return np.concatenate([qd, qdd, thd, thdd])

    def xdot_a(self, X, f=None, *, model: bool = False):
        q, qd, th, thd, qr, qrd = self.split(X)
        fe = self.fext(q)
        qdd, thdd = self._plant(q, qd, th, self.law_a(q, qd, th, thd, qr, qrd), fe, model)
        return np.concatenate([qd, qdd, thd, thdd, qrd, self.ref_acc(qr, qrd, fe)])

    def force_i(self, X, f=None):
        q, qd, th, thd = self.split(X)
        return self.law_i(q, qd, th, thd, self.fext(q))

    def force_a(self, X, f=None):
        return self.law_a(*self.split(X))

    def force_rate_i(self, X):
        return directional(self.force_i, X, self.xdot_i(X, model=True))

    def force_rate_a(self, X):
        return directional(self.force_a, X, self.xdot_a(X, model=True))


def _general(rng, n, lo, hi):
    a = rng.uniform(lo, hi, (n, n))
    return np.round(a, 1)


def random_parameters(index: int, dof: int, *, gravity: bool = False) -> dict:
    """Random SPD / general matrices: M != M_theta, M_hat != M, coupled everything."""
    rng = np.random.default_rng(stable_seed("flexible-ndof", index, dof, gravity))
    n = dof
    M = spd(rng, n, 1.0, 5.0)
    B = spd(rng, n, 0.5, 2.0)
    out = {"M": M, "M_hat": spd(rng, n, 1.0, 5.0), "B": B, "B_theta": spd(rng, n, 0.1, 0.5),
           "K_m": spd(rng, n, 1e4, 5e4), "K_p": spd(rng, n, 1e3, 2e5),
           "K_d": spd(rng, n, 50, 500), "K_T": _general(rng, n, -1e5, 1e5),
           "K_S": _general(rng, n, -3e3, 3e3), "M_theta": spd(rng, n, 0.5, 3.0),
           "D_theta": spd(rng, n, 10, 60), "K_theta": spd(rng, n, 50, 500),
           "k_e": spd(rng, n, 10, 1e4)}
    if n == 1:  # the 1-DOF draws of tests/laws.py: M_theta and M_hat relative to m
        m = float(M[0, 0])
        out["M_hat"] = np.array([[m * rng.uniform(0.6, 1.4)]])
        out["M_theta"] = np.array([[m * rng.uniform(0.5, 0.8)]])
    return out
