"""The digital loop's per-sample step with a stiffness profile and per-sample gains.

:func:`hybrid_opt.digital.steps.sampled_step` holds the environment (one ``k_e``) and the
reset gains ``K_h``, ``K_pa`` in the static vector ``s``; a scheduled controller changes
its gains from period to period and a layered surface has a stiffness that changes along
``x``.  This step is the same loop (sampled, delayed, noisy measurements, zero-order hold,
the reset of the model's continuity conditions on the actual laws, the admittance
reference advanced under the held force) with

* the environment a stiffness profile (:mod:`hybrid_opt.adaptive.profile`) as a table of at most
  :data:`N_SEG` segments in ``s``: ``F_ext(x) = -scale * sum_i k_i min(max(x - lo_i, 0),
  hi_i - lo_i)``, the integral of the layered spring (2.35) from the first segment's start
  (an ``x`` profile, ``scale = 1``), or one segment ``[x_s, inf)`` with ``k = 1`` and the
  per-step ``scale = k_e(t)`` (a ``t`` profile);
* the gains per step in ``c``: ``c = [mode, reset, update, K_pa, K_h (n_i), scale, noise
  (n_z + 1)]``, so one kernel runs every period of a schedule.

``s = [b, c_coulomb, u_max, lo (N_SEG), width (N_SEG), k (N_SEG)]``; unused segments have
``k = 0``.  The plant is advanced by Runge-Kutta substeps (the profile is piecewise
linear, so there is no exact ZOH step).  Output ``y = [u, F_ext, z_meas (n_z), F_meas]``:
the command held over the step, the true force, and the measurements the controller used
at this step (what an online estimator sees).

:func:`scenario_ideal_step` is the desired impedance (2.2), (5.4), (6.12) with the same
environment (the reference ODE on the link states), the target of the tracking metrics.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from hybrid_opt.adaptive.profile import Profile
from hybrid_opt.digital.integrators import integrate
from hybrid_opt.digital.laws import model_laws
from hybrid_opt.digital.steps import delayed

__all__ = ["N_SEG", "N_HEAD", "scenario_step", "scenario_ideal_step", "env_table",
           "profile_force_scale", "n_control"]

#: most segments of a profile the step's environment table holds
N_SEG = 8
#: entries of ``s`` before the environment table
N_HEAD = 3
#: a width standing for "no upper end" (m)
OPEN_END = 1e9


def n_control(ni: int, nz: int) -> int:
    """Entries of ``c`` per step: mode, reset, update, K_pa, K_h (ni), scale, noise (nz+1).

    Parameters
    ----------
    ni : int
        Impedance states (entries of ``K_h``).
    nz : int
        Plant coordinates (the noise covers them and the force).
    """
    return 4 + ni + 1 + nz + 1


def table_force(x: ca.SX, s: ca.SX, scale: ca.SX) -> ca.SX:
    """``F_ext`` of the environment table at ``x`` (module doc)."""
    lo = s[N_HEAD:N_HEAD + N_SEG]
    width = s[N_HEAD + N_SEG:N_HEAD + 2 * N_SEG]
    k = s[N_HEAD + 2 * N_SEG:N_HEAD + 3 * N_SEG]
    inside = ca.fmin(ca.fmax(x - lo, 0), width)
    return -scale * ca.dot(k, inside)


def env_table(profile: Profile, surface: float = 0.5, *, friction=(0.0, 0.0),
              saturation: float = np.inf) -> np.ndarray:
    """The static vector ``s`` of :func:`scenario_step` for ``profile`` (module doc).

    Parameters
    ----------
    profile : Profile
        An ``x`` profile (its first ``x_from`` is the surface) or a ``t`` profile (the
        surface at ``surface``, stiffness through :func:`profile_force_scale`).
    surface : float
        The surface position ``x_s`` of a ``t`` profile.
    friction : (float, float)
        Viscous (N s/m) and Coulomb (N) friction on the link.
    saturation : float
        Limit of the command's magnitude (``inf``: none).
    """
    if profile.kind == "x" and profile.lo.size > N_SEG:
        raise ValueError(f"at most {N_SEG} segments")
    s = np.zeros(N_HEAD + 3 * N_SEG)
    s[0], s[1] = friction
    s[2] = saturation
    if profile.kind == "x":
        m = profile.lo.size
        s[N_HEAD:N_HEAD + m] = profile.lo
        s[N_HEAD + N_SEG:N_HEAD + N_SEG + m] = profile.hi - profile.lo
        s[N_HEAD + 2 * N_SEG:N_HEAD + 2 * N_SEG + m] = profile.k_e
    else:
        s[N_HEAD] = float(surface)
        s[N_HEAD + N_SEG] = OPEN_END
        s[N_HEAD + 2 * N_SEG] = 1.0
    return s


def profile_force_scale(profile: Profile, t: np.ndarray) -> np.ndarray:
    """The per-step ``scale`` of the table: ``k_e(t)`` of a ``t`` profile, else ones.

    Parameters
    ----------
    profile : Profile
        The stiffness profile.
    t : numpy.ndarray
        The step times (s).
    """
    if profile.kind == "t":
        return np.asarray(profile.stiffness(t), dtype=float)
    return np.ones(np.size(t))


@cache
def scenario_step(model_id: str, dt: float, substeps: int, method: str,
                  delay: int) -> ca.Function:
    """One output step of the digital loop with a profile and per-step gains (module doc).

    Parameters
    ----------
    model_id : str
        A model with digital laws.
    dt : float
        Sample time (s).
    substeps : int
        Runge-Kutta steps per sample.
    method : str
        Integrator.
    delay : int
        Sensor delay in samples.
    """
    laws = model_laws(model_id)
    nz, nw, ni = laws.nz, laws.nw, laws.ni
    nm = nz + 1
    half = nz // 2
    X = ca.SX.sym("X", nz + nw + 2 + delay * nm)
    c = ca.SX.sym("c", n_control(ni, nz))
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", N_HEAD + 3 * N_SEG)
    mode, reset, update, k_pa = c[0], c[1], c[2], c[3]
    k_h = c[4:4 + ni]
    scale = c[4 + ni]
    noise = c[5 + ni:]
    z, w = X[:nz], X[nz:nz + nw]
    u_held, f_held = X[nz + nw], X[nz + nw + 1]
    buf = X[nz + nw + 2:]
    f_true = table_force(z[0], s, scale)
    now = ca.vertcat(z, f_true) + noise
    meas, buf1 = delayed(now, buf, update, nm, delay)
    zm, fm = meas[:nz], meas[nz]
    if laws.n_free:
        v = ca.repmat(ca.dot(k_h, laws.states_i(zm, p)) + k_pa * fm, laws.n_free, 1)
    else:
        v = ca.SX(0, 1)
    # the reset's local stiffness is unused by the models simulated here (force continuity
    # only); 0 is passed, the controller has no model of its environment but the estimate
    w0 = ca.if_else(reset * update > 0.5, laws.reset(zm, fm, v, 0.0, p), w)
    u_new = ca.if_else(mode > 0.5, laws.law_a(zm, w0, fm, p), laws.law_i(zm, fm, p))
    u_new = ca.fmin(ca.fmax(u_new, -s[2]), s[2])
    u1 = ca.if_else(update > 0.5, u_new, u_held)
    f1 = ca.if_else(update > 0.5, fm, f_held)

    def plant(zz: ca.SX) -> ca.SX:
        x, xd = zz[0], zz[half]
        f = table_force(x, s, scale) - s[0] * xd - s[1] * ca.sign(xd)
        return laws.plant(zz, u1, f, p)

    z1 = integrate(plant, z, dt, substeps, method)

    def ref(ww: ca.SX) -> ca.SX:
        return laws.reference(ww, f1, p)

    w1 = ca.if_else(mode > 0.5, integrate(ref, w0, dt, substeps, method), w0)
    X1 = ca.vertcat(z1, w1, u1, f1, buf1)
    y = ca.vertcat(u1, f_true, zm, fm)
    return ca.Function("scenario_step", [X, c, p, s], [X1, y], ["X", "c", "p", "s"],
                       ["X1", "y"])


@cache
def scenario_ideal_step(model_id: str, dt: float, substeps: int, method: str) -> ca.Function:
    """The desired impedance on the link states with the profile's force, ``(X, c, p, s)``
    with ``c = [scale]`` per step; output the force.

    Parameters
    ----------
    model_id : str
        A model with digital laws.
    dt : float
        Output step (s).
    substeps : int
        Integrator steps per output step.
    method : str
        Integrator.
    """
    laws = model_laws(model_id)
    X = ca.SX.sym("X", 2)
    c = ca.SX.sym("c", 1)
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", N_HEAD + 3 * N_SEG)

    def rhs(Y: ca.SX) -> ca.SX:
        return laws.reference(Y, table_force(Y[0], s, c[0]), p)

    f0 = table_force(X[0], s, c[0])
    X1 = integrate(rhs, X, dt, substeps, method)
    return ca.Function("scenario_ideal_step", [X, c, p, s], [X1, f0], ["X", "c", "p", "s"],
                       ["X1", "y"])
