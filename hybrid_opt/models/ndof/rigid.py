"""The rigid N-DOF models of chapter 4 declared for :mod:`hybrid_opt.models.ndof.route`.

The laws are those of :mod:`symbolic.models.ndof`, written on numeric N x N matrices:

* ``rigid-ndof-linear`` (4.1): ``M qddot + C qdot + G q = tau + tau_ext``; impedance (4.3)
  with ``q_0`` constant (4.11), admittance (4.5), reference (4.6), spring (4.10); states
  ``(e, edot, e_d, edot_d)`` (4.16) in both modes; reset by continuity of tau and dtau/dt
  (4.21)-(4.22); the reference ODE runs in the impedance mode too ((4.19) rows 3-4).
* ``rigid-ndof-nonlinear`` (4.35): ``M(q) qddot + C(q, qdot) qdot + G(q) = tau + tau_ext``;
  computed-torque impedance (4.37) and admittance (4.39), reference (4.41), spring (4.44),
  errors about the solution ``r`` of (4.45).  M(q), C, G are unknown functions: each
  derivation draws them as random matrices (SPD M) and the route derives with two draws,
  so that a result depending on them is refused (they cancel, as (4.45) says).

``A_des`` (on ``(e, edot)``) is the desired impedance ``M_theta eddot + D_theta edot +
K_theta e = tau_ext`` (4.2) with the spring, derived by the same engine as an uncontrolled
plant.
"""

from __future__ import annotations

import numpy as np

from hybrid_opt.models.ndof.route import Block, MatrixSpec, Route, mode_matrices
from symbolic.model import Reset
from symbolic.models.ndof import ndof_params

__all__ = ["declare_linear", "declare_nonlinear", "desired_spec", "state_names", "RIGID_ROUTES"]


def state_names(n: int) -> list[str]:
    """``e_1 .. e_N, edot_1 .., e_d_1 .., edot_d_1 ..`` (the symbolic route's names)."""
    return [f"{s}_{i + 1}" for s in ("e", "edot", "e_d", "edot_d") for i in range(n)]


def _blocks(n: int):
    return Block("q", "qdot", "qddot", n), Block("q_d", "qdot_d", "qddot_d", n)


def _zero_rate(s):
    return np.zeros_like(s["q"])


def desired_spec(values: dict, n: int, origin: str = "q_0") -> MatrixSpec:
    """The desired impedance (4.2) with the spring (4.10) as a plant with no control.

    Parameters
    ----------
    values : dict
        Resolved parameter values (``M_theta``, ``D_theta``, ``K_theta``, ``k_e``).
    n : int
        Number of joints.
    origin : str
        The signal the spring and the error are measured from (``"q_0"``).
    """
    Mt, Dt, Kt, ke = (np.asarray(values[k], dtype=float)
                      for k in ("M_theta", "D_theta", "K_theta", "k_e"))
    plant, _ = _blocks(n)

    def none(s):
        return np.zeros((0, s["q"].shape[1]))

    def eom(s):
        return Mt @ s["qddot"] + Dt @ s["qdot"] + Kt @ (s["q"] - s[origin]) - s["tau_ext"]

    states = (("e", lambda s: s["q"] - s[origin]), ("edot", lambda s: s["qdot"]))
    names = [f"{x}_{i + 1}" for x in ("e", "edot") for i in range(n)]
    return MatrixSpec(
        model_id="desired impedance", coords=(plant,), reference=(), control=("tau", 0),
        f_ext=("tau_ext", n), eom=eom, impedance=none, admittance=none,
        reference_accel=none, states_i=states, states_a=states,
        state_names={"impedance": names, "admittance": names},
        environment=lambda s: -ke @ (s["q"] - s[origin]),
        exogenous={origin: (n, _zero_rate)})


def _desired(values: dict, n: int):
    def extra(_spec: MatrixSpec) -> dict[str, np.ndarray]:
        a, _ = mode_matrices(desired_spec(values, n))
        return {"A_des": a}

    return extra


def declare_linear(values: dict, n: int, draw: int | None = None) -> MatrixSpec:
    """``rigid-ndof-linear`` (4.1)-(4.30) at resolved parameter values.

    Parameters
    ----------
    values : dict
        Resolved parameter values.
    n : int
        Number of joints.
    draw : int, optional
        Not used: the linear model has no unknown functions (the argument keeps the
        signature of :func:`declare_nonlinear`, which the route calls per draw).
    """
    M, C, G, Mt, Dt, Kt, Kp, Kd, ke = (np.asarray(values[k], dtype=float) for k in (
        "M", "C", "G", "M_theta", "D_theta", "K_theta", "K_p", "K_d", "k_e"))
    MMt = M @ np.linalg.inv(Mt)
    eye = np.eye(n)
    plant, ref = _blocks(n)

    def eom(s):  # (4.1)
        return M @ s["qddot"] + C @ s["qdot"] + G @ s["q"] - s["tau"] - s["tau_ext"]

    def impedance(s):  # (4.3), q_0 constant (4.11)
        q, qd, q0, f = s["q"], s["qdot"], s["q_0"], s["tau_ext"]
        return C @ qd + G @ q + MMt @ (-Kt @ (q - q0) - Dt @ qd) + (MMt - eye) @ f

    def admittance(s):  # (4.5)
        q, qd = s["q"], s["qdot"]
        return -Kp @ (q - s["q_d"]) - Kd @ qd + C @ qd + G @ q

    def reference(s):  # (4.6)
        return np.linalg.solve(Mt, s["tau_ext"] - Dt @ s["qdot_d"] - Kt @ (s["q_d"] - s["q_0"]))

    states = (("e", lambda s: s["q"] - s["q_0"]), ("edot", lambda s: s["qdot"]),
              ("e_d", lambda s: s["q_d"] - s["q_0"]), ("edot_d", lambda s: s["qdot_d"]))
    names = state_names(n)
    return MatrixSpec(
        model_id="rigid-ndof-linear", coords=(plant,), reference=(ref,), control=("tau", n),
        f_ext=("tau_ext", n), eom=eom, impedance=impedance, admittance=admittance,
        reference_accel=reference, states_i=states, states_a=states,
        state_names={"impedance": names, "admittance": names},
        environment=lambda s: -ke @ (s["q"] - s["q_0"]),  # (4.10)
        exogenous={"q_0": (n, _zero_rate)},
        reset=Reset(("force", "force_rate")), carries_reference=True,
        desired=_desired(values, n))


def _unknown_functions(n: int, draw: int):
    """Values of M(q) (SPD), C(q, qdot) and G(q) at the point: they must cancel."""
    rng = np.random.default_rng(np.random.SeedSequence([20261217, n, draw]))
    r = rng.standard_normal((n, n))
    return r @ r.T + n * np.eye(n), rng.standard_normal((n, n)), rng.standard_normal((n, 1))


def declare_nonlinear(values: dict, n: int, draw: int | None = 0) -> MatrixSpec:
    """``rigid-ndof-nonlinear`` (4.35)-(4.66) at resolved values; ``draw`` seeds M, C, G.

    Parameters
    ----------
    values : dict
        Resolved parameter values.
    n : int
        Number of joints.
    draw : int, optional
        Seed of the random ``M``, ``C``, ``G`` standing in for the arm's functions (None: 0).
    """
    Mt, Dt, Kt, Kp, Kd, Md, ke = (np.asarray(values[k], dtype=float) for k in (
        "M_theta", "D_theta", "K_theta", "K_p", "K_d", "M_d", "k_e"))
    M, C, G = _unknown_functions(n, 0 if draw is None else draw)
    Mt_inv, Md_inv = np.linalg.inv(Mt), np.linalg.inv(Md)
    MMt = M @ Mt_inv
    eye = np.eye(n)
    plant, ref = _blocks(n)

    def eom(s):  # (4.35)
        return M @ s["qddot"] + C @ s["qdot"] + G - s["tau"] - s["tau_ext"]

    def ref_acc(s):  # (4.41)
        return s["qddot_0"] + Mt_inv @ (s["tau_ext"] - Dt @ (s["qdot_d"] - s["qdot_0"])
                                        - Kt @ (s["q_d"] - s["q_0"]))

    def impedance(s):  # (4.37)
        q, qd, q0, q0d = s["q"], s["qdot"], s["q_0"], s["qdot_0"]
        return (C @ qd + G + M @ s["qddot_0"] - MMt @ (Kt @ (q - q0) + Dt @ (qd - q0d))
                + (MMt - eye) @ s["tau_ext"])

    def admittance(s):  # (4.39)
        q, qd = s["q"], s["qdot"]
        return (C @ qd + G + M @ ref_acc(s) - s["tau_ext"]
                + M @ Md_inv @ (-Kp @ (q - s["q_d"]) - Kd @ (qd - s["qdot_d"])))

    def r_acc(s):  # (4.45)
        return s["qddot_0"] + Mt_inv @ (-Dt @ (s["rdot"] - s["qdot_0"]) - Kt @ (s["r"] - s["q_0"])
                                        - ke @ (s["r"] - s["q_ext"]))

    exo = {"r": (n, lambda s: s["rdot"]), "rdot": (n, r_acc),
           "q_0": (n, lambda s: s["qdot_0"]), "qdot_0": (n, lambda s: s["qddot_0"]),
           "qddot_0": (n, lambda s: s["qdddot_0"]), "qdddot_0": (n, _zero_rate),
           "q_ext": (n, _zero_rate)}
    states = (("e", lambda s: s["q"] - s["r"]), ("edot", lambda s: s["qdot"] - s["rdot"]),
              ("e_d", lambda s: s["q_d"] - s["r"]), ("edot_d", lambda s: s["qdot_d"] - s["rdot"]))
    names = state_names(n)
    return MatrixSpec(
        model_id="rigid-ndof-nonlinear", coords=(plant,), reference=(ref,),
        control=("tau", n), f_ext=("tau_ext", n), eom=eom, impedance=impedance,
        admittance=admittance, reference_accel=ref_acc, states_i=states, states_a=states,
        state_names={"impedance": names, "admittance": names},
        environment=lambda s: -ke @ (s["q"] - s["q_ext"]),  # (4.44)
        exogenous=exo, reset=Reset(("force", "force_rate")), carries_reference=True,
        desired=_desired(values, n))


#: the rigid N-DOF routes (listed in :data:`hybrid_opt.models.ndof.resolve.ROUTES`)
RIGID_ROUTES = {r.model_id: r for r in (
    Route("rigid-ndof-linear", lambda n: ndof_params("rigid-ndof-linear", n), declare_linear,
          "4.1", "linear N-DOF rigid joints"),
    Route("rigid-ndof-nonlinear", lambda n: ndof_params("rigid-ndof-nonlinear", n),
          declare_nonlinear, "4.2", "nonlinear N-DOF rigid joints, computed-torque laws",
          draws=2, notes=("M(q), C(q, qdot), G(q), r, q_0 and q_ext cancel from the error "
                          "dynamics (checked with two draws of M, C, G)",)),
)}
