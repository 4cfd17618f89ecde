"""One output step of each simulation mode as a CasADi function (accumulated by ``mapaccum``).

Environment and simulation parameters travel in a vector ``s``:
``[k_e, rest, unilateral, side, b, c, u_max, K_pa, K_h (n_i entries)]``.

* ``continuous_step(X, c, p, s)``: ``X = [z; w]``, ``c = [mode, reset]``. At a reset the
  reference jumps to the solution of the continuity conditions on the true signals; the
  laws are then evaluated inside the integrator (no hold).
* ``sampled_step(X, c, p, s, e)``: ``X = [z; w; u_held; F_held; buffer]``,
  ``c = [mode, reset, update, noise (nz + 1)]``. At an update the controller samples the
  (delayed, noisy) measurements, resets the reference if asked, and holds its command and
  force reading for the sample (ZOH); the plant is advanced by ``e = [Phi, Gamma, ...]``
  (exact discretisation of a linear plant) or by Runge-Kutta substeps, and in admittance
  the reference ODE exactly under the held force by the rest of ``e``, ``[Phi_r,
  Gamma_r]`` (:func:`hybrid_opt.digital.discretise.sample_vector`). This step is the
  one definition of the digital loop's per-sample map: :mod:`hybrid_opt.digital.lifted` builds
  the lifted period map from its Jacobian.
* ``ideal_step(X, p, s)``: the desired impedance (2.2), (5.4), (6.12) on the link states.

Every builder is memoised per process on its (parameter-independent) arguments: the
parameters ``p``, ``s`` and ``e`` are function inputs, never constants, so one function
serves every parameter value. :mod:`hybrid_opt.simulate.kernels` accumulates and compiles
the steps.
"""

from __future__ import annotations

from functools import cache

import casadi as ca

from hybrid_opt.digital.integrators import integrate
from hybrid_opt.digital.laws import ModelLaws, UnsupportedModelError, model_laws

N_ENV = 8  # entries of s before K_h


def n_sim(laws: ModelLaws) -> int:
    """Length of the simulation-parameter vector ``s`` of ``laws`` (module doc): the
    :data:`N_ENV` environment entries and one ``K_h`` entry per impedance state.
    """
    return N_ENV + laws.ni


def env_force(x: ca.SX, s: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(F_ext, local stiffness) at link position ``x``: spring (2.35) or unilateral surface.

    Parameters
    ----------
    x : casadi.SX
        Link position.
    s : casadi.SX
        Simulation vector (module doc: stiffness, rest, unilateral flag, side, ...).
    """
    k_e, rest, uni, side = s[0], s[1], s[2], s[3]
    pen = side * (x - rest)
    spring = -k_e * (x - rest)
    surf = -k_e * side * ca.fmax(pen, 0)
    force = ca.if_else(uni > 0.5, surf, spring)
    k_loc = ca.if_else(uni > 0.5, ca.if_else(pen > 0, k_e, 0), k_e)
    return force, k_loc


def _friction(v: ca.SX, s: ca.SX) -> ca.SX:
    return -s[4] * v - s[5] * ca.sign(v)


def _sat(u: ca.SX, s: ca.SX) -> ca.SX:
    return ca.fmin(ca.fmax(u, -s[6]), s[6])


def _free_input(laws: ModelLaws, z: ca.SX, f: ca.SX, p: ca.SX, s: ca.SX) -> ca.SX:
    if laws.n_free == 0:
        return ca.SX(0, 1)
    xi = laws.states_i(z, p)
    kh = s[N_ENV:N_ENV + laws.ni]
    return ca.repmat(ca.dot(kh, xi) + s[7] * f, laws.n_free, 1)


def delayed(now: ca.SX, buf: ca.SX, update: ca.SX, nm: int,
            delay: int) -> tuple[ca.SX, ca.SX]:
    """Sensor delay of ``delay`` samples: ``(measurement used now, next buffer)``.

    ``buf`` holds the last ``delay`` measurement vectors of length ``nm``, oldest first;
    it shifts only at a controller update.

    Parameters
    ----------
    now : casadi.SX
        This sample's measurement (length ``nm``).
    buf : casadi.SX
        The buffer (``delay * nm``).
    update : casadi.SX
        1 at a controller update, else 0.
    nm : int
        Length of one measurement.
    delay : int
        Delay in samples (0: ``now`` is used, the buffer is empty).
    """
    if not delay:
        return now, buf
    return buf[:nm], ca.if_else(update > 0.5, ca.vertcat(buf[nm:], now), buf)


def zoh_apply(e: ca.SX, z: ca.SX, u: ca.SX) -> ca.SX:
    """``Phi z + Gamma [u; 1]``: the exact step of a linear plant under the held ``u``, with
    ``e = [Phi, Gamma]`` column-major
    (:func:`hybrid_opt.digital.discretise.zoh_discretisation`).

    Parameters
    ----------
    e : casadi.SX
        ``[Phi, Gamma]`` column-major.
    z : casadi.SX
        Plant state.
    u : casadi.SX
        The held input.
    """
    nz, nu = z.numel(), u.numel()
    phi = ca.reshape(e[:nz * nz], nz, nz)
    gam = ca.reshape(e[nz * nz:], nz, nu + 1)
    return phi @ z + gam @ ca.vertcat(u, 1)


def _link(laws: ModelLaws, z: ca.SX) -> tuple[ca.SX, ca.SX]:
    half = laws.nz // 2
    return z[0], z[half]


@cache
def continuous_step(model_id: str, dt: float, substeps: int, method: str) -> ca.Function:
    """One output step of the continuous-time loop (module doc), memoised.

    Parameters
    ----------
    model_id : str
        Model with digital laws (:func:`hybrid_opt.digital.laws.model_laws`).
    dt : float
        Output step (s).
    substeps : int
        Integrator steps per output step.
    method : str
        Integrator (:func:`hybrid_opt.digital.integrators.integrate`).

    Returns
    -------
    casadi.Function
        ``(X, c, p, s) -> (X1, y)``, ``y = [u, u_i, u_a, u_a before the reset, F_ext]``.
    """
    laws = model_laws(model_id)
    nz, nw = laws.nz, laws.nw
    X = ca.SX.sym("X", nz + nw)
    c = ca.SX.sym("c", 2)
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", n_sim(laws))
    mode, reset = c[0], c[1]
    z, w = X[:nz], X[nz:]
    f0, k0 = env_force(z[0], s)
    v = _free_input(laws, z, f0, p, s)
    w0 = ca.if_else(reset > 0.5, laws.reset(z, f0, v, k0, p), w)
    ui0 = _sat(laws.law_i(z, f0, p), s)
    ua0 = _sat(laws.law_a(z, w0, f0, p), s)

    def rhs(Y: ca.SX) -> ca.SX:
        zz, ww = Y[:nz], Y[nz:]
        x, xd = _link(laws, zz)
        f, _ = env_force(x, s)
        u = ca.if_else(mode > 0.5, laws.law_a(zz, ww, f, p), laws.law_i(zz, f, p))
        zdot = laws.plant(zz, _sat(u, s), f + _friction(xd, s), p)
        return ca.vertcat(zdot, mode * laws.reference(ww, f, p))

    X1 = integrate(rhs, ca.vertcat(z, w0), dt, substeps, method)
    ua_pre = _sat(laws.law_a(z, w, f0, p), s)
    y = ca.vertcat(ca.if_else(mode > 0.5, ua0, ui0), ui0, ua0, ua_pre, f0)
    return ca.Function("continuous_step", [X, c, p, s], [X1, y], ["X", "c", "p", "s"], ["X1", "y"])


def n_sampled_e(laws: ModelLaws) -> int:
    """Entries of the sampled step's ``e``: plant ``[Phi, Gamma]`` then reference
    ``[Phi_r, Gamma_r]``, each column-major."""
    return laws.nz * (laws.nz + 2) + laws.nw * (laws.nw + 2)


@cache
def sampled_step(model_id: str, dt: float, substeps: int, method: str, delay: int,
                 exact: bool) -> ca.Function:
    """One output step of the digital loop (module doc); ``dt``, ``substeps`` and
    ``method`` only matter for a Runge-Kutta plant (``exact=False``).

    Parameters
    ----------
    model_id : str
        Model with digital laws.
    dt : float
        Sample time (s).
    substeps : int
        Runge-Kutta steps per sample.
    method : str
        Integrator.
    delay : int
        Sensor delay in samples.
    exact : bool
        Advance the plant by the exact ZOH map from ``e`` (a linear plant).
    """
    laws = model_laws(model_id)
    nz, nw = laws.nz, laws.nw
    nm = nz + 1
    X = ca.SX.sym("X", nz + nw + 2 + delay * nm)
    c = ca.SX.sym("c", 3 + nm)
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", n_sim(laws))
    e = ca.SX.sym("e", n_sampled_e(laws))
    mode, reset, update, noise = c[0], c[1], c[2], c[3:]
    z, w = X[:nz], X[nz:nz + nw]
    u_held, f_held = X[nz + nw], X[nz + nw + 1]
    buf = X[nz + nw + 2:]
    f_true, _ = env_force(z[0], s)
    now = ca.vertcat(z, f_true) + noise
    meas, buf1 = delayed(now, buf, update, nm, delay)
    zm, fm = meas[:nz], meas[nz]
    _, km = env_force(zm[0], s)
    v = _free_input(laws, zm, fm, p, s)
    w0 = ca.if_else(reset * update > 0.5, laws.reset(zm, fm, v, km, p), w)
    u_new = _sat(ca.if_else(mode > 0.5, laws.law_a(zm, w0, fm, p), laws.law_i(zm, fm, p)), s)
    u1 = ca.if_else(update > 0.5, u_new, u_held)
    f1 = ca.if_else(update > 0.5, fm, f_held)
    if exact:
        z1 = zoh_apply(e[:nz * (nz + 2)], z, u1)
    else:
        def plant(zz: ca.SX) -> ca.SX:
            x, xd = _link(laws, zz)
            f, _ = env_force(x, s)
            return laws.plant(zz, u1, f + _friction(xd, s), p)

        z1 = integrate(plant, z, dt, substeps, method)
    w1 = ca.if_else(mode > 0.5, zoh_apply(e[nz * (nz + 2):], w0, f1), w0)
    X1 = ca.vertcat(z1, w1, u1, f1, buf1)
    y = ca.vertcat(u1, f_true)
    return ca.Function("sampled_step", [X, c, p, s, e], [X1, y],
                       ["X", "c", "p", "s", "e"], ["X1", "y"])


@cache
def ideal_step(model_id: str, dt: float, substeps: int, method: str) -> ca.Function:
    """One output step of the desired impedance (2.2), (5.4), (6.12) on the link states.

    Parameters
    ----------
    model_id : str
        Model with digital laws.
    dt : float
        Output step (s).
    substeps : int
        Integrator steps per output step.
    method : str
        Integrator (:func:`hybrid_opt.digital.integrators.integrate`).

    Returns
    -------
    casadi.Function
        ``(X, p, s) -> (X1, y)`` with ``X`` the link position and velocity, ``y`` the contact
        force at the step's start.
    """
    laws = model_laws(model_id)
    X = ca.SX.sym("X", 2)
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", n_sim(laws))

    def rhs(Y: ca.SX) -> ca.SX:
        f, _ = env_force(Y[0], s)
        return laws.reference(Y, f, p)

    f0, _ = env_force(X[0], s)
    X1 = integrate(rhs, X, dt, substeps, method)
    return ca.Function("ideal_step", [X, p, s], [X1, f0], ["X", "p", "s"], ["X1", "y"])


@cache
def ideal_jacobian(model_id: str) -> ca.Function:
    """Jacobian of the ideal (reference) dynamics with the environment, ``(X, p, s) -> J``."""
    laws = model_laws(model_id)
    X = ca.SX.sym("X", 2)
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", n_sim(laws))
    f, _ = env_force(X[0], s)
    return ca.Function("ideal_jac", [X, p, s], [ca.jacobian(laws.reference(X, f, p), X)])


@cache
def rest_newton(model_id: str, iterations: int = 30) -> ca.Function:
    """The positions after the link at rest with ``F_ext = u = 0``, ``(x_init, p) -> zs``:
    ``iterations`` Newton steps ``zs - acc / (d acc / d zs)`` from ``zs = x_init``.

    Parameters
    ----------
    model_id : str
        Model with digital laws.
    iterations : int
        Newton steps.
    """
    laws = model_laws(model_id)
    half = laws.nz // 2
    zs = ca.SX.sym("zs", half - 1)
    x_init = ca.SX.sym("x_init")
    p = ca.SX.sym("p", len(laws.param_names))
    full = ca.vertcat(x_init, zs, ca.DM.zeros(half))
    acc = laws.plant(full, 0.0, 0.0, p)[half]
    step = ca.Function("rest_step", [zs, x_init, p], [zs - acc / ca.jacobian(acc, zs)])
    xi = ca.MX.sym("x_init")
    pm = ca.MX.sym("p", len(laws.param_names))
    guess = ca.repmat(xi, half - 1, 1)
    out = step.mapaccum("rest_steps", iterations)(guess, xi, pm)
    return ca.Function("rest", [xi, pm], [out[:, -1]], ["x_init", "p"], ["zs"])


@cache
def plant_linearisation(model_id: str) -> ca.Function:
    """``(A, B, c)(z, u)`` of the plant with the spring environment and viscous friction:
    ``zdot = A z + B u + c`` at ``(z, u)`` (constant, and exact, for the linear models)."""
    laws = model_laws(model_id)
    z = ca.SX.sym("z", laws.nz)
    u = ca.SX.sym("u")
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", n_sim(laws))
    x, xd = _link(laws, z)
    f = -s[0] * (x - s[1]) - s[4] * xd
    rhs = laws.plant(z, u, f, p)
    a = ca.jacobian(rhs, z)
    b = ca.jacobian(rhs, u)
    c0 = rhs - a @ z - b * u  # the affine offset (constant for the linear models)
    return ca.Function("plant_lin", [z, u, p, s], [a, b, c0])


@cache
def reference_linearisation(model_id: str) -> ca.Function:
    """``(A_r, b_r, c_r)(p)`` of the admittance reference ODE (2.10), (5.28), (6.12):
    ``wdot = A_r w + b_r f + c_r`` (affine in ``(w, f)`` for every 1-DOF model)."""
    laws = model_laws(model_id)
    w = ca.SX.sym("w", laws.nw)
    f = ca.SX.sym("f")
    p = ca.SX.sym("p", len(laws.param_names))
    rhs = laws.reference(w, f, p)
    a = ca.jacobian(rhs, w)
    b = ca.jacobian(rhs, f)
    if ca.depends_on(ca.vertcat(ca.vec(a), b), ca.vertcat(w, f)):
        raise UnsupportedModelError(f"{model_id}: reference ODE not affine in (w, F_ext)")
    c0 = ca.substitute(rhs, ca.vertcat(w, f), ca.DM.zeros(laws.nw + 1))
    return ca.Function("ref_lin", [p], [a, b, c0])


@cache
def closed_loop_jacobians(model_id: str) -> ca.Function:
    """Jacobians of the continuous closed loop (impedance, admittance) at a state."""
    laws = model_laws(model_id)
    nz, nw = laws.nz, laws.nw
    X = ca.SX.sym("X", nz + nw)
    p = ca.SX.sym("p", len(laws.param_names))
    s = ca.SX.sym("s", n_sim(laws))
    z, w = X[:nz], X[nz:]
    x, xd = _link(laws, z)
    f, _ = env_force(x, s)
    outs = []
    for mode in (0, 1):
        u = laws.law_a(z, w, f, p) if mode else laws.law_i(z, f, p)
        rhs = ca.vertcat(laws.plant(z, u, f + _friction(xd, s), p),
                         mode * laws.reference(w, f, p))
        outs.append(ca.jacobian(rhs, X))
    return ca.Function("cl_jac", [X, p, s], outs)
