"""An independent high-precision lifted map of the digital loop for the rigid 1-DOF models.

Nothing here uses the toolkit's laws, Jacobians or matrix exponentials: the plant (2.1),
the laws (2.7), (2.9) / (3.28) and the reference ODE (2.10) come from :mod:`laws` (the
tests' own numpy implementation of the thesis), the reset solves the continuity conditions
(2.22)-(2.23) by hand, the ZOH steps are mpmath matrix exponentials, and the period
product and its eigenvalues are computed in mpmath at ``dps`` digits. The convention is
the one :mod:`hybrid_opt.lifted` documents; ``variant`` perturbs it:

* ``"late_reset"``: the reset happens at the second admittance sample instead of the
  first (the first admittance sample then runs on the reference held from the last period);
* ``"current_force"``: the reference ODE is driven by the current (undelayed) force
  ``F_ext(t_k)`` instead of the held, delayed reading.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
from laws import Rigid1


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
