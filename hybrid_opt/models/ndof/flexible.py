"""The N-DOF flexible-joint arm declared for the matrix route (:mod:`hybrid_opt.models.ndof.route`;
its routes :data:`FLEXIBLE_ROUTES` are listed in :data:`hybrid_opt.models.ndof.resolve.ROUTES`).

The laws are those of :mod:`symbolic.models.flexible_ndof` (its docstring has the
equations), written on numeric N x N matrices, so that ``flexible-ndof-linear`` and
``flexible-ndof-nonlinear`` reach N = 7 (56 admittance states) at the cost of matrix
arithmetic:

* plant ``M qddot + g* + G (q - q_0) = tau + tau_ext``, ``B thetaddot + tau = tau_m``,
  ``tau = K_m (theta - q)`` (5.1)-(5.3) (``G = 0``, ``g* = 0`` for the linear model);
* impedance (5.5) / (6.7) with ``K_c = (K_theta^-1 - K_m^-1)^-1`` (5.16), ``D_c = D_theta``
  (5.21) and the static link estimate ``qbar = q_0 + (K_m + G - K_theta)^-1 K_m (theta -
  theta*)`` (6.8)-(6.10);
* admittance (5.60) (or (5.24), ``admittance="p"``) with the feed-forward
  ``(K_m + K_T + K_p) K_m^-1 g(q_d)`` (6.11); reference (5.28); spring (5.33);
* reset: ``tau_m`` continuous with ``edot_d`` free (5.77), or ``tau_m`` and its rate with
  the controller's model ``M -> M_hat`` (5.49)-(5.50).

``g*`` (the gravity torque at the configuration) and ``q_0`` are exogenous constants:
the route checks that they cancel. Extras: ``A_des_rigid_block`` (5.100) on
``(e, edot)`` (the desired impedance with the spring, :func:`hybrid_opt.models.ndof.rigid.
desired_spec`), ``A_des_rigid = diag(block, 0)``, ``C = [I 0]`` (5.105) and
``A_des_passive`` (5.89): ``A_i`` with the controller's model exact, ``M_hat = M``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hybrid_opt.models.ndof.rigid import desired_spec
from hybrid_opt.models.ndof.route import Block, MatrixSpec, Route, mode_matrices
from symbolic.model import Reset
from symbolic.models.flexible_ndof import (
    ADMITTANCE_CHOICES,
    FlexibleNdofError,
    flexible_ndof_params,
)

__all__ = ["declare", "state_names", "MODEL_IDS", "FLEXIBLE_ROUTES"]

MODEL_IDS = ("flexible-ndof-linear", "flexible-ndof-nonlinear")


def state_names(n: int, mode: str) -> list[str]:
    """``e_1 .. e_N, edot_.., e_theta_.., edot_theta_..[, e_d_.., edot_d_..]``.

    Parameters
    ----------
    n : int
        Number of joints.
    mode : {"impedance", "admittance"}
        The mode (admittance adds the reference states).
    """
    groups = ["e", "edot", "e_theta", "edot_theta"]
    if mode == "admittance":
        groups += ["e_d", "edot_d"]
    return [f"{g}_{i + 1}" for g in groups for i in range(n)]


def _zero_rate(s):
    return np.zeros_like(s["q"])


def declare(values: dict, n: int, draw: int | None = None, *, gravity: bool = False,
            admittance: str = "pd") -> MatrixSpec:
    """The flexible N-DOF model at resolved parameter values (module docstring).

    Parameters
    ----------
    values : dict
        Resolved parameters (N x N arrays); ``G`` is read only with ``gravity``.
    n : int
        Number of joints.
    draw : None
        Unused (the model has no unknown functions).
    gravity : bool
        ``flexible-ndof-nonlinear`` (linearised at the configuration) instead of linear.
    admittance : {"pd", "p"}
        (5.60) with ``edot_d`` free, or (5.24) with the force-rate reset.
    """
    if admittance not in ADMITTANCE_CHOICES:
        raise FlexibleNdofError(f"admittance must be one of {', '.join(ADMITTANCE_CHOICES)}, "
                                f"got {admittance!r}")
    P = {k: np.asarray(v, dtype=float) for k, v in values.items()}
    eye = np.eye(n)
    G = P["G"] if gravity else np.zeros((n, n))
    Km, Kt = P["K_m"], P["K_theta"]
    Km_inv, Mt_inv = np.linalg.inv(Km), np.linalg.inv(P["M_theta"])
    R = P["B"] @ np.linalg.inv(P["B_theta"])
    MMt = P["M_hat"] @ Mt_inv
    Kc = np.linalg.inv(np.linalg.inv(Kt) - Km_inv)  # (5.16)
    to_qbar = np.linalg.solve(Km + G - Kt, Km)  # (6.8)-(6.10) with g affine
    feed = (Km + P["K_T"] + P["K_p"]) @ Km_inv  # (6.11)
    TK, SK = P["K_T"] @ Km_inv, P["K_S"] @ Km_inv
    pd = admittance == "pd"
    link, motor = Block("q", "qdot", "qddot", n), Block("theta", "thetadot", "thetaddot", n)
    ref = Block("q_d", "qdot_d", "qddot_d", n)

    def g(s, x):  # zero for the linear model
        return s["g_star"] + G @ (x - s["q_0"]) if gravity else 0.0 * x

    def theta_star(s):  # q_0 + K_m^-1 g(q_0); y_0 = x_0 (5.12) without gravity
        return s["q_0"] + Km_inv @ s["g_star"] if gravity else s["q_0"]

    def eom_with(M):
        def eom(s):  # (5.1)-(5.3) with gravity
            link_rows = M @ s["qddot"] + g(s, s["q"]) - s["tau"] - s["tau_ext"]
            return np.concatenate([link_rows, P["B"] @ s["thetaddot"] + s["tau"] - s["tau_m"]])
        return eom

    def impedance(s):  # (5.5) / (6.7)
        th, thd, q0 = s["theta"], s["thetadot"], s["q_0"]
        if gravity:
            qbar = q0 + to_qbar @ (th - theta_star(s))
            inner = g(s, qbar) + MMt @ (-Kt @ (qbar - q0) - P["D_theta"] @ thd)
        else:
            inner = MMt @ (-Kc @ (th - q0) - P["D_theta"] @ thd)
        return R @ (inner + (MMt - eye) @ s["tau_ext"]) + (eye - R) @ s["tau"]

    def admittance_law(s):  # (5.60) / (5.24), (6.11)
        th, thd = s["theta"], s["thetadot"]
        damp = P["K_d"] @ (thd - s["qdot_d"]) if pd else P["K_d"] @ thd
        inner = (-P["K_p"] @ (th - s["q_d"]) - damp - TK @ s["tau"] - SK @ s["taudot"])
        if gravity:
            inner = inner + feed @ g(s, s["q_d"])
        return R @ inner + (eye - R) @ s["tau"]

    impedance.__name__, admittance_law.__name__ = "impedance", "admittance"

    def reference(s):  # (5.28)
        return Mt_inv @ (s["tau_ext"] - P["D_theta"] @ s["qdot_d"]
                         - Kt @ (s["q_d"] - s["q_0"]))

    states_i = (("e", lambda s: s["q"] - s["q_0"]), ("edot", lambda s: s["qdot"]),
                ("e_theta", lambda s: s["theta"] - theta_star(s)),
                ("edot_theta", lambda s: s["thetadot"]))
    states_a = states_i + (("e_d", lambda s: s["q_d"] - s["q_0"]),
                           ("edot_d", lambda s: s["qdot_d"]))
    exo = {"q_0": (n, _zero_rate)}
    if gravity:
        exo["g_star"] = (n, _zero_rate)

    def desired(_spec: MatrixSpec) -> dict[str, np.ndarray]:
        block, _ = mode_matrices(desired_spec(values, n))  # (5.99)-(5.100)
        exact = replace(declare({**values, "M_hat": values["M"]}, n, gravity=gravity,
                                admittance=admittance), desired=None)
        a_passive, _ = mode_matrices(exact, "impedance")  # (5.89)
        zeros = np.zeros((2 * n, 2 * n))
        return {"A_des_rigid_block": block, "A_des_rigid": np.block([[block, zeros],
                                                                     [zeros, zeros]]),
                "C": np.eye(2 * n, 4 * n), "A_des_passive": a_passive}

    model_id = MODEL_IDS[1] if gravity else MODEL_IDS[0]
    return MatrixSpec(
        model_id=model_id, coords=(link, motor), reference=(ref,), control=("tau_m", n),
        f_ext=("tau_ext", n), eom=eom_with(P["M"]), impedance=impedance,
        admittance=admittance_law, reference_accel=reference, states_i=states_i,
        states_a=states_a,
        state_names={"impedance": state_names(n, "impedance"),
                     "admittance": state_names(n, "admittance")},
        environment=lambda s: -P["k_e"] @ (s["q"] - s["q_0"]),  # (5.33)
        exogenous=exo,
        aux={"tau": lambda s: Km @ (s["theta"] - s["q"]),
             "taudot": lambda s: Km @ (s["thetadot"] - s["qdot"])},  # (5.3)
        reset=Reset(("force",), ("edot_d",)) if pd else Reset(("force", "force_rate")),
        model_eom=eom_with(P["M_hat"]),
        desired=desired)


def _declare_linear(values: dict, n: int, draw: int | None = None) -> MatrixSpec:
    return declare(values, n, draw)


def _declare_nonlinear(values: dict, n: int, draw: int | None = None) -> MatrixSpec:
    return declare(values, n, draw, gravity=True)


#: the flexible models' routes (listed in :data:`hybrid_opt.models.ndof.resolve.ROUTES`)
FLEXIBLE_ROUTES = {r.model_id: r for r in (
    Route("flexible-ndof-linear", lambda n: flexible_ndof_params(n), _declare_linear,
          "5.2 (N-DOF)", "N-DOF flexible joints, passive impedance / torque-feedback PD "
          "admittance"),
    Route("flexible-ndof-nonlinear", lambda n: flexible_ndof_params(n, gravity=True),
          _declare_nonlinear, "5.2 (N-DOF), 6.1",
          "N-DOF flexible joints with gravity, linearised at a configuration",
          notes=("linearisation about q = q_d = q_0 at M = M(q*), G = dg/dq(q*); g(q*) and "
                 "q_0 cancel",)),
)}
