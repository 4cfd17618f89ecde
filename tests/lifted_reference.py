"""Independent lifted maps of the digital loop: rigid 1-DOF in mpmath, flexible in numpy.

Nothing here uses the toolkit's laws, Jacobians or matrix exponentials: the plant (2.1),
the laws (2.7), (2.9) / (3.28) and the reference ODE (2.10) come from :mod:`laws` (the
tests' own numpy implementation of the thesis), the reset solves the continuity conditions
(2.22)-(2.23) by hand, the ZOH steps are mpmath matrix exponentials, and the period
product and its eigenvalues are computed in mpmath at ``dps`` digits. The convention is
the one :mod:`hybrid_opt.digital.lifted` documents; ``variant`` perturbs it:

* ``"late_reset"``: the reset happens at the second admittance sample instead of the
  first (the first admittance sample then runs on the reference held from the last period);
* ``"current_force"``: the reference ODE is driven by the current (undelayed) force
  ``F_ext(t_k)`` instead of the held, delayed reading.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import scipy.linalg
from laws import Flexible1, Rigid1


def _gains(fun, n: int) -> list[float]:
    """Coefficients of a linear function of ``n`` arguments (exact for linear ones)."""
    zero = fun(*([0.0] * n))
    return [fun(*[1.0 if j == i else 0.0 for j in range(n)]) - zero for i in range(n)]


def _zoh(a: mp.matrix, b: mp.matrix, dt) -> tuple[mp.matrix, mp.matrix]:
    nz, nu = a.rows, b.cols
    aug = mp.zeros(nz + nu, nz + nu)
    for i in range(nz):
        for j in range(nz):
            aug[i, j] = a[i, j] * dt
        for j in range(nu):
            aug[i, nz + j] = b[i, j] * dt
    e = mp.expm(aug)
    phi = mp.matrix([[e[i, j] for j in range(nz)] for i in range(nz)])
    gam = mp.matrix([[e[i, nz + j] for j in range(nu)] for i in range(nz)])
    return phi, gam


def rigid_rho(values: dict, *, pd: bool, delta: float, n: float, k_e: float,
              sample_time: float, delay: int, dps: int = 40, variant: str | None = None
              ) -> mp.mpf:
    """rho(Phi) of the digital loop of ``rigid-1dof`` (``pd=False``) or ``rigid-1dof-pd``
    (K_h = K_pa = 0) at ``dps`` digits."""
    mp.mp.dps = dps
    v = dict(values) | {"k_e": k_e}
    law = Rigid1(v, pd=pd, x0=0.0)
    m, m_hat, Mt, Dt, Kt = (mp.mpf(v[k]) for k in ("m", "m_hat", "M_theta", "D_theta",
                                                    "K_theta"))
    ke = mp.mpf(k_e)
    P = round(delta / sample_time)
    Pa = int(np.floor(n * P + 0.5))
    Pi = P - Pa
    d = delay
    ts = mp.mpf(sample_time)
    # plant (2.1) with the spring: m xddot = u + F_ext, F_ext = -k_e x
    phi_p, gam_p = _zoh(mp.matrix([[0, 1], [-ke / m, 0]]), mp.matrix([[0], [1 / m]]), ts)
    # reference (2.10) under a held force: M xddot_d + D xdot_d + K x_d = F
    phi_r, gam_r = _zoh(mp.matrix([[0, 1], [-Kt / Mt, -Dt / Mt]]), mp.matrix([[0], [1 / Mt]]),
                        ts)
    gi = [mp.mpf(g) for g in _gains(lambda x, xd, f: law.law_i(x, xd, f), 3)]
    ga = [mp.mpf(g) for g in _gains(lambda x, xd, r, rd: law.law_a(x, xd, r, rd), 4)]

    def reset_gains() -> list[list[mp.mpf]]:
        # unknowns (x_d, xdot_d) linear in the measured (x, xdot, F); conditions: command
        # continuity, and for rigid-1dof (not PD) its rate with dF/dt = -k_e xdot and
        # xddot = (u + F) / m_hat (the controller's model)
        rows = []
        for xm, vm, fm in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
            u_i = law.law_i(xm, vm, fm)
            if pd:  # xdot_d = 0 (free input, K_h = 0); force continuity gives x_d
                # u_a = K_p (x_d - x) + K_d (xdot_d - xdot): affine in x_d
                c0 = law.law_a(xm, vm, 0.0, 0.0)
                c1 = law.law_a(xm, vm, 1.0, 0.0) - c0
                rows.append([(u_i - c0) / c1, 0.0])
                continue
            acc = (u_i + fm) / law.m_hat
            rate_i = (law.m_hat / law.Mt - 1.0) * (-law.ke * vm) - law.m_hat / law.Mt * (
                law.Dt * acc + law.Kt * vm)
            # u_a = K_p (x_d - x) - K_d xdot ; du_a/dt = K_p (xdot_d - xdot) - K_d xddot
            xd = xm + (u_i + law.Kd * vm) / law.Kp
            vd = vm + (rate_i + law.Kd * acc) / law.Kp
            rows.append([xd, vd])
        return [[mp.mpf(rows[j][i]) for j in range(3)] for i in range(2)]

    rg = reset_gains()
    nm = 3
    N = 6 + d * nm

    def sample(mode: int, reset: bool) -> mp.matrix:
        A = mp.zeros(N, N)
        # measurement used now: buffer oldest, or the current (x, xdot, -k_e x)
        if d:
            meas = [{6 + i: mp.mpf(1)} for i in range(nm)]
        else:
            meas = [{0: mp.mpf(1)}, {1: mp.mpf(1)}, {0: -ke}]

        def comb(coefs, terms):
            out = {}
            for c, t in zip(coefs, terms, strict=True):
                for k, val in t.items():
                    out[k] = out.get(k, 0) + c * val
            return out

        if reset:
            w0 = [comb(rg[0], meas), comb(rg[1], meas)]
        else:
            w0 = [{2: mp.mpf(1)}, {3: mp.mpf(1)}]
        if mode:
            u = comb(ga, meas[:2] + w0)
        else:
            u = comb(gi, meas)
        fm = meas[2]
        f_ref = {0: -ke} if variant == "current_force" else fm
        for i in range(2):  # plant
            A[i, 0] += phi_p[i, 0]
            A[i, 1] += phi_p[i, 1]
            for k, val in u.items():
                A[i, k] += gam_p[i, 0] * val
        for i in range(2):  # reference
            if mode:
                for j in range(2):
                    for k, val in w0[j].items():
                        A[2 + i, k] += phi_r[i, j] * val
                for k, val in f_ref.items():
                    A[2 + i, k] += gam_r[i, 0] * val
            else:
                A[2 + i, 2 + i] = 1
        for k, val in u.items():
            A[4, k] += val
        for k, val in fm.items():
            A[5, k] += val
        if d:  # shift the buffer, append the current measurement
            for i in range((d - 1) * nm):
                A[6 + i, 6 + nm + i] = 1
            base = 6 + (d - 1) * nm
            A[base, 0] = 1
            A[base + 1, 1] = 1
            A[base + 2, 0] = -ke
        return A

    Ai, R, Aa = sample(0, False), sample(1, True), sample(1, False)
    phi = mp.eye(N)
    kinds = [Ai] * Pi + ([R] + [Aa] * (Pa - 1) if Pa else [])
    if variant == "late_reset" and Pa >= 2:
        kinds = [Ai] * Pi + [Aa, R] + [Aa] * (Pa - 2)
    for A in kinds:
        phi = A * phi
    keep = [0, 1] + list(range(6, N))
    if variant == "late_reset":
        keep = [0, 1, 2, 3] + list(range(6, N))  # the reference now carries over
    sub = mp.matrix([[phi[i, j] for j in keep] for i in keep])
    ev = mp.eig(sub, left=False, right=False)
    return max(abs(x) for x in ev)


def flexible_rho(values: dict, *, pd: bool, delta: float, n: float, k_e: float,
                 sample_time: float, delay: int) -> float:
    """rho(Phi) of ``flexible-1dof`` (``pd=False``) or ``flexible-1dof-pd`` (K_h = 0) from
    :class:`laws.Flexible1` (5.1)-(5.5), (5.24), (5.28), (5.60), in double precision with
    a plain sequential product (scipy ``expm`` for the two ZOH steps). Measurement order
    here: ``(x, xdot, y, ydot, F_ext)``."""
    v = dict(values) | {"k_e": k_e}
    law = Flexible1(v, pd=pd, x0=0.0)
    m, B, Km, ke, ts = law.m, law.B, law.Km, k_e, sample_time
    P = round(delta / ts)
    Pa = int(np.floor(n * P + 0.5))
    Pi, d = P - Pa, delay
    # plant (5.1)-(5.3): m xddot = K_m (y - x) + F_ext, B yddot = F_m - K_m (y - x)
    a = np.array([[0, 1, 0, 0], [-(Km + ke) / m, 0, Km / m, 0], [0, 0, 0, 1],
                  [Km / B, 0, -Km / B, 0]], dtype=float)
    aug = np.zeros((5, 5))
    aug[:4, :4] = a
    aug[3, 4] = 1 / B
    ep = scipy.linalg.expm(aug * ts)
    ar = np.zeros((3, 3))
    ar[:2, :2] = [[0, 1], [-law.Kt / law.Mt, -law.Dt / law.Mt]]
    ar[1, 2] = 1 / law.Mt
    er = scipy.linalg.expm(ar * ts)
    basis = np.eye(5)

    def lin(fun, k):  # coefficients of a linear function of k arguments
        z = fun(*([0.0] * k))
        return np.array([fun(*np.eye(k)[i]) - z for i in range(k)])

    gi = lin(lambda x, xd, y, yd, f: law.law_i(x, xd, y, yd, f), 5)
    ga = lin(lambda x, xd, y, yd, r, rd: law.law_a(x, xd, y, yd, r, rd), 6)
    # reset: (x_d, xdot_d) linear in the measured (x, xdot, y, ydot); F = -k_e x
    rg = np.zeros((2, 5))
    for i in range(4):
        X4 = basis[i, :4]  # laws' order (e, edot, e_theta, edot_theta) = (x, xdot, y, ydot)
        if pd:  # xdot_d = 0 (K_h = 0), command continuity gives x_d
            c0 = law.force_a(np.concatenate([X4, [0, 0]]))[0]
            c1 = law.force_a(np.concatenate([X4, [1, 0]]))[0] - c0
            rg[0, i] = (law.force_i(X4)[0] - c0) / c1
            continue
        target = np.array([law.force_i(X4)[0], law.force_rate_i(X4)[0]])

        def resid(w, X4=X4, target=target):
            X6 = np.concatenate([X4, w])
            return np.array([law.force_a(X6)[0], law.force_rate_a(X6)[0]]) - target

        r0 = resid(np.zeros(2))
        J = np.column_stack([resid(np.eye(2)[j]) - r0 for j in range(2)])
        rg[:, i] = np.linalg.solve(J, -r0)
    N = 8 + 5 * d

    def sample(mode: int, reset: bool) -> np.ndarray:
        meas = np.zeros((5, N))  # rows (x, xdot, y, ydot, F) of the measurement used
        if d:
            meas[:, 8:13] = np.eye(5)
        else:
            meas[0, 0] = meas[1, 2] = meas[2, 1] = meas[3, 3] = 1.0  # toolkit order below
            meas[4, 0] = -ke
        w0 = rg @ meas if reset else np.eye(N)[4:6]
        u = ga[:4] @ meas[:4] + ga[4:] @ w0 if mode else gi @ meas
        A = np.zeros((N, N))
        # state here: (x, y, xdot, ydot, x_d, xdot_d, u_h, F_h, buffer of (x, xdot, y, ydot, F))
        order = [0, 2, 1, 3]  # plant rows/cols of ``a`` (x, xdot, y, ydot) in state order
        for r in range(4):
            for c in range(4):
                A[order[r], order[c]] += ep[r, c]
            A[order[r]] += ep[r, 4] * u
        A[4:6] = er[:2, :2] @ w0 + np.outer(er[:2, 2], meas[4]) if mode else w0
        A[6], A[7] = u, meas[4]
        if d:
            A[8:8 + 5 * (d - 1), 13:] = np.eye(5 * (d - 1))
            base = 8 + 5 * (d - 1)
            A[base, 0] = A[base + 1, 2] = A[base + 2, 1] = A[base + 3, 3] = 1.0
            A[base + 4, 0] = -ke
        return A

    phi = np.eye(N)
    for A in [sample(0, False)] * Pi + ([sample(1, True)] + [sample(1, False)] * (Pa - 1)
                                       if Pa else []):
        phi = A @ phi
    keep = [0, 1, 2, 3] + list(range(8, N))
    return float(np.abs(np.linalg.eigvals(phi[np.ix_(keep, keep)])).max())
