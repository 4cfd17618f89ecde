"""N-DOF flexible-joint arms: chapter 5's laws with matrix gains on Spong's reduced model.

Plant (Spong's reduced model; (5.1)-(5.3) with matrices)::

    M(q) qddot + C(q, qdot) qdot + g(q) = tau + tau_ext,
    B thetaddot + tau = tau_m,          tau = K_m (theta - q),

``q`` the link angles, ``theta`` the motor angles (the ``x``, ``y`` of chapter 5),
``K_m`` the joint stiffness matrix (diagonal for independent joints, any SPD matrix
here). Every gain is an N x N matrix (scalar = multiple of I); ``R = B B_theta^-1``.

* impedance, the passive law (5.5) with ``y_0 = x_0`` (5.12), ``D_c = D_theta`` (5.21)
  and ``K_c = (K_theta^-1 - K_m^-1)^-1`` (5.16)::

      tau_m = R [M_hat M_theta^-1 (-K_c (theta - q_0) - D_theta thetadot)
                 + (M_hat M_theta^-1 - I) tau_ext] + (I - R) tau

* admittance, torque feedback with a motor PD (5.60) (or the P form (5.24), option
  ``admittance="p"``), ``theta_d = q_d``, ``tau_d = 0``::

      tau_m = R [-K_p (theta - q_d) - K_d (thetadot - qdot_d)
                 - K_T K_m^-1 tau - K_S K_m^-1 taudot] + (I - R) tau

  with the reference ``M_theta qddot_d + D_theta qdot_d + K_theta (q_d - q_0) = tau_ext``
  (5.28), ``M_theta`` as the desired inertia (docs/architecture.rst, Conventions);
* environment ``tau_ext = -k_e (q - q_0)`` (5.33), ``k_e`` a PSD matrix;
* reset: the PD form keeps ``tau_m`` continuous with ``edot_d`` free (5.77) (N free
  inputs); the P form keeps ``tau_m`` and ``dtau_m/dt`` continuous (5.49)-(5.50).

``flexible-ndof-linear``: ``M`` constant, ``C = 0``, ``g = 0``. At N = 1 its matrices are
those of ``flexible-1dof-pd`` (and, with ``admittance="p"``, of ``flexible-1dof``).

``flexible-ndof-nonlinear``: gravity, with the chapter-6 compensation written for N
joints: the impedance law (6.7) uses the static link estimate ``qbar(theta) = h^-1(theta)``,
``h(q) = q + K_m^-1 (g(q) - K_theta (q - q_0))`` (6.8)-(6.10), ::

      tau_m = R [g(qbar) + M_hat M_theta^-1 (-K_theta (qbar - q_0) - D_theta thetadot)
                 + (M_hat M_theta^-1 - I) tau_ext] + (I - R) tau

(at ``g = 0``, ``K_theta (qbar - q_0) = K_c (theta - q_0)``: it is (5.5)), and the
admittance law (6.11) with the static feed-forward ``(K_m + K_T + K_p) K_m^-1 g(q_d)``
(the matrix form that makes ``q = q_d``, ``theta = q_d + K_m^-1 g(q_d)`` an equilibrium).
The matrices are the linearisation about the free-space equilibrium ``q = q_d = q_0``,
``theta = theta* = q_0 + K_m^-1 g(q_0)`` at a configuration ``q* = q_0``: there
``C(q, qdot) qdot`` is of second order and ``M(q)`` multiplies accelerations and law
terms that vanish at the equilibrium, so only ``M = M(q*)`` and the gravity stiffness
``G = dg/dq (q*)`` enter. The declaration therefore uses ``g(q) = g* + G (q - q_0)``, for
which ``qbar`` is explicit and the derivation exact; that this is the linearisation of
the nonlinear loop is checked against a two-link arm with gravity by finite differences
(tests/test_flexible_ndof.py).
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from ..engine import mode_matrices
from ..errors import HybridOptError
from ..model import Coord, DerivedModel, Law, ModelSpec, Param, Reference, Reset
from .ndof import matrix_params, vec

#: the joint stiffness default, of the order of the KUKA-DLR LWR's (6.5): 24000 Nm/rad
LWR_JOINT_STIFFNESS = 24000.0

#: name -> (unit, rule, description, default); defaults are the 1-DOF ones of 5.58 (x I)
MATRIX_DOC: dict[str, tuple[str, str, str, float | None]] = {
    "M": ("kg m^2", "spd", "link inertia matrix M(q*) (the M of (5.1))", 3.6),
    "M_hat": ("kg m^2", "spd", "controller's estimate of M (default M)", None),
    "B": ("kg m^2", "spd", "motor inertia matrix (5.2)", 1.5308),
    "B_theta": ("kg m^2", "spd", "normalised motor inertia, the B_d of (5.5), (5.24)",
                0.34017),
    "K_m": ("Nm/rad", "spd", "joint stiffness matrix (5.3); K_m - K_theta must be SPD",
            22000.0),
    "K_p": ("Nm/rad", "spd", "motor position gain (5.24)", 113580.0),
    "K_d": ("Nm s/rad", "spd", "motor velocity gain (5.24)", 361.2),
    "K_T": ("Nm/rad", "real", "torque feedback gain (5.24)", 119470.0),
    "K_S": ("Nm s/rad", "real", "torque-rate feedback gain (5.24)", 3076.4),
    "M_theta": ("kg m^2", "spd", "desired inertia (5.4)", 3.6344),
    "D_theta": ("Nm s/rad", "spd", "desired damping (5.4)", 23.872),
    "K_theta": ("Nm/rad", "spd", "desired stiffness (5.4)", 100.0),
    "k_e": ("Nm/rad", "psd", "environment stiffness matrix (5.33)", 100.0),
    "G": ("Nm/rad", "symmetric", "gravity stiffness dg/dq at the configuration q*", 0.0),
}
DERIVED = {"M_hat": lambda p: p["M"]}
ADMITTANCE_CHOICES = ("pd", "p")


class FlexibleNdofError(HybridOptError):
    """An unknown option of the flexible N-DOF declaration."""


def _inv(a: sp.Matrix) -> sp.Matrix:
    """The inverse of a matrix of parameter symbols."""
    return a.inv()


def _params(names: list[str], n: int) -> tuple[list[Param], dict[str, sp.Matrix]]:
    return matrix_params(names, n, MATRIX_DOC, DERIVED)


def _coords(name: str, n: int) -> list[Coord]:
    q, qd, qdd = vec(name, n), vec(f"{name}dot", n), vec(f"{name}ddot", n)
    return [Coord(q[i], qd[i], qdd[i]) for i in range(n)]


def _column(coords: list[Coord], what: str) -> sp.Matrix:
    return sp.Matrix([getattr(c, what) for c in coords])


def _desired(n: int, P: dict[str, sp.Matrix], link: list[Coord], ref: list[Coord],
             q0: sp.Matrix):
    """The desired behaviours of 5.2.2 for N joints (extras of the derivation).

    * ``A_des_rigid_block`` (5.99)-(5.100): the desired impedance
      ``M_theta eddot + D_theta edot + K_theta e = tau_ext`` with the spring, on
      ``(e, edot)``; ``A_des_rigid = diag(block, 0)``; ``C = [I 0]`` (5.105) selects the
      2N link states. It is written as the reference ODE (5.28) moved onto the link
      coordinates, so that it holds for a declaration with numbers substituted too;
    * ``A_des_passive`` (5.89): A_i with the controller's model exact (``M_hat = M``);
      only where the derivation is symbolic in ``M_hat`` (numerically it is the A_i of
      the model at ``M_hat = M``).
    """
    e, ed = vec("e", n), vec("edot", n)
    q, qd, qdd = (_column(link, w) for w in ("pos", "vel", "acc"))
    on_link = {c.pos: l.pos for c, l in zip(ref, link, strict=True)}
    on_link |= {c.vel: l.vel for c, l in zip(ref, link, strict=True)}
    states = [(e[i], q[i] - q0[i]) for i in range(n)] + [(ed[i], qd[i]) for i in range(n)]
    exact = {a: b for a, b in zip(P["M_hat"], P["M"], strict=True)}

    def desired(derived: DerivedModel) -> dict[str, sp.Matrix]:
        spec = derived.spec
        eom = [qdd[i] - sp.sympify(a).xreplace(on_link)
               for i, a in enumerate(spec.reference.accel)]
        ideal = replace(spec, coords=link, eom=eom, control=[], aux={}, exogenous={},
                        impedance=Law("desired impedance", []), linearise={})
        block, _, _ = mode_matrices(ideal, ideal.impedance, states, admittance=False)
        out = {"A_des_rigid_block": block, "A_des_rigid": sp.diag(block, sp.zeros(2 * n)),
               "C": sp.eye(2 * n).row_join(sp.zeros(2 * n))}
        if any(isinstance(v, sp.Symbol) for v in spec.estimates.values()):
            out["A_des_passive"] = derived.matrices["A_i"].xreplace(exact)
        return out

    return desired


def _spec(model_id: str, n: int, admittance: str, *, gravity: bool) -> ModelSpec:
    if admittance not in ADMITTANCE_CHOICES:
        raise FlexibleNdofError(f"admittance must be one of {', '.join(ADMITTANCE_CHOICES)}, "
                                f"got {admittance!r}")
    names = list(MATRIX_DOC) if gravity else [k for k in MATRIX_DOC if k != "G"]
    params, P = _params(names, n)
    link, motor, ref = _coords("q", n), _coords("theta", n), _coords("q_d", n)
    q, qd, qdd = (_column(link, w) for w in ("pos", "vel", "acc"))
    th, thd, thdd = (_column(motor, w) for w in ("pos", "vel", "acc"))
    q_d, qd_d = _column(ref, "pos"), _column(ref, "vel")
    tau, taudot, tau_m, tau_ext = vec("tau", n), vec("taudot", n), vec("tau_m", n), \
        vec("tau_ext", n)
    q0 = vec("q_0", n)
    eye = sp.eye(n)
    M, Km, Km_inv = P["M"], P["K_m"], _inv(P["K_m"])
    R = P["B"] * _inv(P["B_theta"])
    Mt_inv = _inv(P["M_theta"])
    MMt = P["M_hat"] * Mt_inv
    if gravity:  # g(q) = g* + G (q - q_0) (module docstring)
        g_star = vec("g_star", n)

        def g(x):
            return g_star + P["G"] * (x - q0)

        theta_star = q0 + Km_inv * g_star
        # h^-1(theta) (6.8): dh/dq = I + K_m^-1 (G - K_theta) = K_m^-1 (K_m + G - K_theta)
        qbar = q0 + _inv(Km + P["G"] - P["K_theta"]) * Km * (th - theta_star)
        inner_i = g(qbar) + MMt * (-P["K_theta"] * (qbar - q0) - P["D_theta"] * thd)  # (6.7)
        feed = (Km + P["K_T"] + P["K_p"]) * Km_inv * g(q_d)  # (6.11)
    else:
        # (5.16) K_c = (K_theta^-1 - K_m^-1)^-1, written K_m (K_m - K_theta)^-1 K_theta
        K_c = Km * _inv(Km - P["K_theta"]) * P["K_theta"]
        theta_star = q0  # y_0 = x_0 (5.12)
        inner_i = MMt * (-K_c * (th - q0) - P["D_theta"] * thd)  # (5.5), D_c = D_theta
        feed = sp.zeros(n, 1)
    tau_i = R * (inner_i + (MMt - eye) * tau_ext) + (eye - R) * tau
    damp = P["K_d"] * (thd - qd_d) if admittance == "pd" else P["K_d"] * thd
    inner_a = (-P["K_p"] * (th - q_d) - damp - P["K_T"] * Km_inv * tau
               - P["K_S"] * Km_inv * taudot + feed)  # (5.60) / (5.24), (6.11)
    tau_a = R * inner_a + (eye - R) * tau
    ref_acc = Mt_inv * (tau_ext - P["D_theta"] * qd_d
                                    - P["K_theta"] * (q_d - q0))  # (5.28)
    plant = M * qdd - tau - tau_ext + (P["G"] * (q - q0) + g_star if gravity else 0 * q)
    e, ed, e_th, ed_th = vec("e", n), vec("edot", n), vec("e_theta", n), vec("edot_theta", n)
    e_d, ed_d = vec("e_d", n), vec("edot_d", n)
    states_i = [(e[i], q[i] - q0[i]) for i in range(n)]
    states_i += [(ed[i], qd[i]) for i in range(n)]
    states_i += [(e_th[i], th[i] - theta_star[i]) for i in range(n)]
    states_i += [(ed_th[i], thd[i]) for i in range(n)]
    states_a = states_i + [(e_d[i], q_d[i] - q0[i]) for i in range(n)]
    states_a += [(ed_d[i], qd_d[i]) for i in range(n)]
    reset = (Reset(("force",), tuple(ed_d)) if admittance == "pd"
             else Reset(("force", "force_rate")))
    section = "5.2 (N-DOF), 6.1" if gravity else ("5.2 (N-DOF)" if admittance == "pd"
                                                    else "5.1 (N-DOF)")
    title = (f"{n}-DOF flexible joints, passive impedance / torque-feedback "
             f"{admittance.upper()} admittance" + (", gravity (linearised)" if gravity else ""))
    return ModelSpec(
        id=model_id,
        section=section,
        title=title,
        params=params,
        coords=link + motor,
        eom=list(plant) + list(P["B"] * thdd + tau - tau_m),
        control=list(tau_m),
        impedance=Law("impedance", list(tau_i)),
        admittance=Law("admittance", list(tau_a)),
        reference=Reference(ref, list(ref_acc)),
        states_i=states_i,
        states_a=states_a,
        reset=reset,
        environment=list(-P["k_e"] * (q - q0)),  # (5.33)
        f_ext=list(tau_ext),
        aux={**dict(zip(tau, Km * (th - q), strict=True)),
             **dict(zip(taudot, Km * (thd - qd), strict=True))},  # (5.3)
        estimates=dict(zip(M, P["M_hat"], strict=True)),
        extras={"desired": _desired(n, P, link, ref, q0)},
        state_names={"impedance": [str(x) for x, _ in states_i],
                     "admittance": [str(x) for x, _ in states_a]},
        presets=("5.58", "6.5"),
        dof=n,
        notes=(["nonlinear: matrices are the linearisation about q = q_d = q_0 at M = M(q*), "
                "G = dg/dq(q*)"] if gravity else []),
    )


def flexible_ndof_params(dof: int, *, gravity: bool = False) -> list[Param]:
    """The parameters of ``flexible-ndof-linear`` (``gravity``: ``-nonlinear``) alone.

    Cheap at any ``dof``: the laws (symbolic inverses) are not built; the matrix route
    (:mod:`hybrid_opt.models.ndof.flexible`) resolves these.

    Parameters
    ----------
    dof : int
        Number of joints.
    gravity : bool
        The parameters of ``flexible-ndof-nonlinear`` (with gravity).
    """
    names = list(MATRIX_DOC) if gravity else [k for k in MATRIX_DOC if k != "G"]
    return _params(names, dof)[0]


def flexible_ndof_linear(dof: int = 2, admittance: str = "pd") -> ModelSpec:
    """Linear N-DOF flexible joints: passive impedance (5.5), admittance (5.60) or (5.24).

    Parameters
    ----------
    dof : int
        Number of joints.
    admittance : {"pd", "p"}
        The admittance's motor law: damping on the motor velocity error (5.60, ``"pd"``) or
        on the motor velocity (5.24, ``"p"``).
    """
    return _spec("flexible-ndof-linear", dof, admittance, gravity=False)


def flexible_ndof_nonlinear(dof: int = 2, admittance: str = "pd") -> ModelSpec:
    """N-DOF flexible joints with gravity (6.7), (6.11), linearised at a configuration.

    Parameters
    ----------
    dof : int
        Number of joints.
    admittance : {"pd", "p"}
        The admittance's motor law, as for :func:`flexible_ndof_linear`.
    """
    return _spec("flexible-ndof-nonlinear", dof, admittance, gravity=True)
