"""One output step of each N-DOF simulation mode as a CasADi function, the plant's
linearisation and the closed-loop Jacobians, and the memoised compiled kernels
(:mod:`hybrid_opt.simulate.kernels`) of :func:`hybrid_opt.simulate.ndof.simulate_ndof`."""

from __future__ import annotations

from functools import cache, lru_cache

import casadi as ca

from hybrid_opt.digital.integrators import integrate
from hybrid_opt.digital.steps import delayed, zoh_apply
from hybrid_opt.simulate.kernels import Accumulator, compile_disabled, substitute
from hybrid_opt.simulate.ndof_laws import NdofLaws, ndof_laws

# --------------------------------------------------------------------------------------
# step functions; s = [K_e (n^2, row-major), rest (n), b, c, u_max]
# --------------------------------------------------------------------------------------


def n_sim(dof: int) -> int:
    """Length of the simulation vector ``s`` of an N-DOF step: ``K_e`` (``dof^2``), the
    rest position (``dof``), ``b``, ``c`` and ``u_max``.
    """
    return dof * dof + dof + 3


def _env(q: ca.SX, s: ca.SX, n: int) -> ca.SX:
    """tau_ext = -K_e (q - rest), (4.10) / (4.44)."""
    return -ca.reshape(s[:n * n], n, n).T @ (q - s[n * n:n * n + n])


def _friction(qd: ca.SX, s: ca.SX, n: int) -> ca.SX:
    b, c = s[n * n + n], s[n * n + n + 1]
    return -b * qd - c * ca.sign(qd)


def _sat(u: ca.SX, s: ca.SX, n: int) -> ca.SX:
    top = s[n * n + n + 2]
    return ca.fmin(ca.fmax(u, -top), top)


def _symbols(laws: NdofLaws, nx: int, nc: int | None):
    n = laws.dof
    X = ca.SX.sym("X", nx)
    c = None if nc is None else ca.SX.sym("c", nc)
    return X, c, ca.SX.sym("p", laws.n_p), ca.SX.sym("s", n_sim(n))


@cache
def continuous_step(model_id: str, dof: int, dt: float, substeps: int,
                    method: str, arm=None) -> ca.Function:
    """``(X = [z; w], c = [mode, reset], p, s) -> (X1, y)``: laws inside the integrator.

    ``y = [tau, tau_i, tau_a, tau_a before the reset, tau_ext]`` at the step's start.

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    dt : float
        Output step (s).
    substeps : int
        Integrator steps per output step.
    method : str
        Integrator.
    arm : ArmPlant, optional
        A URDF arm replacing the two-link arm (``rigid-ndof-nonlinear``).
    """
    laws = ndof_laws(model_id, dof, arm)
    n = dof
    X, c, p, s = _symbols(laws, 4 * n, 2)
    mode, reset = c[0], c[1]
    z, w = X[:2 * n], X[2 * n:]
    f0 = _env(z[:n], s, n)
    w0 = ca.if_else(reset > 0.5, laws.reset(z, f0, s[:n * n], p), w)
    ui0 = _sat(laws.law_i(z, f0, p), s, n)
    ua0 = _sat(laws.law_a(z, w0, f0, p), s, n)
    gate = 1 if laws.reference_in_impedance else mode

    def rhs(Y: ca.SX) -> ca.SX:
        zz, ww = Y[:2 * n], Y[2 * n:]
        f = _env(zz[:n], s, n)
        tau = ca.if_else(mode > 0.5, laws.law_a(zz, ww, f, p), laws.law_i(zz, f, p))
        zdot = laws.plant(zz, _sat(tau, s, n), f + _friction(zz[n:], s, n), p)
        return ca.vertcat(zdot, gate * laws.reference(ww, f, p))

    X1 = integrate(rhs, ca.vertcat(z, w0), dt, substeps, method)
    ua_pre = _sat(laws.law_a(z, w, f0, p), s, n)
    y = ca.vertcat(ca.if_else(mode > 0.5, ua0, ui0), ui0, ua0, ua_pre, f0)
    return ca.Function("ndof_continuous_step", [X, c, p, s], [X1, y],
                       ["X", "c", "p", "s"], ["X1", "y"])


@cache
def sampled_step(model_id: str, dof: int, dt: float, substeps: int, method: str,
                 delay: int, exact: bool, arm=None) -> ca.Function:
    """``(X = [z; w; tau_held; f_held; buffer], c = [mode, reset, update, noise], p, s, e)``.

    At an update the controller samples the (delayed, noisy) ``q, qdot, tau_ext``, resets
    the reference if asked and holds its command and force reading (ZOH); the plant is
    advanced under the held command by ``e = [Phi, Gamma]`` (``exact``, a linear plant) or
    by Runge-Kutta substeps (the first half of ``e`` unused); the admittance filter (4.6),
    (4.41) exactly under the held force reading by the second half of ``e``, ``[Phi_r,
    Gamma_r]`` (:func:`reference_linearisation`), as a digital filter runs it and as the
    lifted map :mod:`hybrid_opt.digital.arms` has it. ``y = [tau, tau_ext]``.

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    dt : float
        Sample time (s).
    substeps : int
        Runge-Kutta steps per sample.
    method : str
        Integrator.
    delay : int
        Sensor delay in samples.
    exact : bool
        Advance the plant by the exact ZOH map (the first half of ``e``; a linear plant).
    arm : ArmPlant, optional
        A URDF arm replacing the two-link arm.
    """
    laws = ndof_laws(model_id, dof, arm)
    n = dof
    nm = 3 * n
    X, c, p, s = _symbols(laws, 6 * n + delay * nm, 3 + nm)
    e = ca.SX.sym("e", 4 * n * (3 * n + 1))
    mode, reset, update, noise = c[0], c[1], c[2], c[3:]
    z, w = X[:2 * n], X[2 * n:4 * n]
    u_held, f_held, buf = X[4 * n:5 * n], X[5 * n:6 * n], X[6 * n:]
    f_true = _env(z[:n], s, n)
    now = ca.vertcat(z, f_true) + noise
    meas, buf1 = delayed(now, buf, update, nm, delay)
    zm, fm = meas[:2 * n], meas[2 * n:]
    w0 = ca.if_else(reset * update > 0.5, laws.reset(zm, fm, s[:n * n], p), w)
    tau = ca.if_else(mode > 0.5, laws.law_a(zm, w0, fm, p), laws.law_i(zm, fm, p))
    u1 = ca.if_else(update > 0.5, _sat(tau, s, n), u_held)
    f1 = ca.if_else(update > 0.5, fm, f_held)

    def plant(zz: ca.SX) -> ca.SX:
        f = _env(zz[:n], s, n)
        return laws.plant(zz, u1, f + _friction(zz[n:], s, n), p)

    half = 2 * n * (3 * n + 1)
    z1 = zoh_apply(e[:half], z, u1) if exact else integrate(plant, z, dt, substeps, method)
    w_run = zoh_apply(e[half:], w0, f1)  # the filter's exact step under the held force
    w1 = w_run if laws.reference_in_impedance else ca.if_else(mode > 0.5, w_run, w0)
    X1 = ca.vertcat(z1, w1, u1, f1, buf1)
    return ca.Function("ndof_sampled_step", [X, c, p, s, e], [X1, ca.vertcat(u1, f_true)],
                       ["X", "c", "p", "s", "e"], ["X1", "y"])


@cache
def plant_linearisation(model_id: str, dof: int) -> ca.Function:
    """``(z, p, s) -> (A, B, c)``: ``zdot = A z + B tau + c`` of the plant with the spring
    environment and viscous friction (no Coulomb), at ``z`` (exact for the linear model).

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    """
    laws = ndof_laws(model_id, dof)
    n = dof
    z, _, p, s = _symbols(laws, 2 * n, None)
    u = ca.SX.sym("u", n)
    ftot = _env(z[:n], s, n) - s[n * n + n] * z[n:]
    rhs = laws.plant(z, u, ftot, p)
    a, b = ca.jacobian(rhs, z), ca.jacobian(rhs, u)
    c0 = ca.substitute(rhs - a @ z - b @ u, ca.vertcat(z, u), ca.DM.zeros(3 * n))
    return ca.Function("ndof_plant_lin", [z, p, s], [a, b, c0])


@cache
def reference_linearisation(model_id: str, dof: int, arm=None) -> ca.Function:
    """``p -> (A_r, B_r, c_r)``: the admittance filter ``wdot = A_r w + B_r tau_ext + c_r``
    (4.6), (4.41) with ``q_0`` constant (affine in ``(w, tau_ext)``).

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints ``n``.
    arm : ArmPlant, optional
        A URDF arm (``rigid-ndof-nonlinear`` only, :func:`ndof_laws`).

    Returns
    -------
    casadi.Function
        ``ndof_ref_lin``: parameter vector ``p`` to ``A_r`` (``2n x 2n``), ``B_r``
        (``2n x n``) and ``c_r`` (``2n``), the Jacobians and the value at
        ``w = 0, tau_ext = 0``.
    """
    laws = ndof_laws(model_id, dof, arm)
    n = dof
    w, f = ca.SX.sym("w", 2 * n), ca.SX.sym("f", n)
    p = ca.SX.sym("p", laws.n_p)
    rhs = laws.reference(w, f, p)
    a, b = ca.jacobian(rhs, w), ca.jacobian(rhs, f)
    c0 = ca.substitute(rhs, ca.vertcat(w, f), ca.DM.zeros(3 * n))
    return ca.Function("ndof_ref_lin", [p], [a, b, c0])


@cache
def ideal_step(model_id: str, dof: int, dt: float, substeps: int, method: str,
               arm=None) -> ca.Function:
    """The desired impedance (4.2) / (4.36) with the environment, on ``(q, qdot)``.

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    dt : float
        Output step (s).
    substeps : int
        Integrator steps per output step.
    method : str
        Integrator.
    arm : ArmPlant, optional
        A URDF arm replacing the two-link arm.
    """
    laws = ndof_laws(model_id, dof, arm)
    n = dof
    X, _, p, s = _symbols(laws, 2 * n, None)
    X1 = integrate(lambda Y: laws.reference(Y, _env(Y[:n], s, n), p), X, dt, substeps, method)
    return ca.Function("ndof_ideal_step", [X, p, s], [X1, _env(X[:n], s, n)],
                       ["X", "p", "s"], ["X1", "y"])


@cache
def jacobians(model_id: str, dof: int, arm=None) -> ca.Function:
    """``(X = [z; w], p, s) ->`` Jacobians of the impedance and admittance closed loops, of
    the plant alone (``u`` fixed) and of the ideal dynamics, for the substep choice.

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    arm : ArmPlant, optional
        A URDF arm replacing the two-link arm.
    """
    laws = ndof_laws(model_id, dof, arm)
    n = dof
    X, _, p, s = _symbols(laws, 4 * n, None)
    z, w = X[:2 * n], X[2 * n:]
    f = _env(z[:n], s, n)
    ftot = f + _friction(z[n:], s, n)
    outs = []
    for tau in (laws.law_i(z, f, p), laws.law_a(z, w, f, p)):
        rhs = ca.vertcat(laws.plant(z, tau, ftot, p), laws.reference(w, f, p))
        outs.append(ca.jacobian(rhs, X))
    outs.append(ca.jacobian(laws.plant(z, ca.DM.zeros(n), ftot, p), z))
    outs.append(ca.jacobian(laws.reference(z, f, p), z))
    return ca.Function("ndof_jacobians", [X, p, s], outs)


#: step functions with more SX nodes than this run on the CasADi VM: a URDF arm's full
#: M(q), C(q, qdot), g(q) inlined in every Runge-Kutta stage (the 7-DOF Panda: about 7e5
#: nodes) takes gcc many minutes, while the VM runs a second of contact in seconds
COMPILE_MAX_NODES = 200_000


@lru_cache(maxsize=64)
def _kernel(kind: str, args: tuple, no_compile: bool) -> Accumulator:
    del no_compile  # part of the key (see hybrid_opt.simulate.kernels.accumulator)
    builder = {"continuous": continuous_step, "sampled": sampled_step, "ideal": ideal_step}
    step = builder[kind](*args)
    return Accumulator(step, mapped=kind != "ideal",
                       compile_c=step.n_nodes() <= COMPILE_MAX_NODES)


def kernel(kind: str, *args) -> Accumulator:
    """The memoised, compiled accumulated step ``kind`` (``continuous``, ``sampled``,
    ``ideal``) of :mod:`hybrid_opt.simulate.kernels`, built from this module's steps (or
    its replacement, :func:`hybrid_opt.simulate.kernels.substituted`, as ``ndof-<kind>``).

    Parameters
    ----------
    kind : {"continuous", "sampled", "ideal"}
        Which step.
    *args
        The step builder's arguments.
    """
    other = substitute(f"ndof-{kind}", args)
    if other is not None:
        return other
    return _kernel(kind, tuple(args), compile_disabled())


__all__ = ["continuous_step", "ideal_step", "jacobians", "kernel", "n_sim",
           "plant_linearisation", "reference_linearisation", "sampled_step"]
