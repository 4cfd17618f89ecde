"""The arm models' plant, laws, reference filter and reset as matrices, for the digital loop.

The digital loop of an arm (:mod:`hybrid_opt.digital.arms`) needs what the controller and
the plant do *separately* over one sample: the plant's open-loop flow under a held command,
the impedance and admittance laws as functions of the (delayed) measurements, the
admittance filter under a held force reading, and the reset of the reference. The matrix
route (:mod:`hybrid_opt.models.ndof.route`) declares every arm model's laws as numpy
functions of signal blocks; this module evaluates those declarations on unit columns (each
law is affine in the signals, checked at the origin) to get, in deviation coordinates
about the equilibrium (exogenous constants ``q_0``, ``g*`` set to zero: they cancel, as the
route checks):

* plant ``zdot = A z + B_u u + B_f tau_ext`` with ``z`` the plant signals, positions then
  velocities (``q, qdot``; ``q, theta, qdot, thetadot``), from the equations of motion
  (4.1), (4.35), (5.1)-(5.3) solved for the accelerations, the environment (4.10), (5.33)
  ``tau_ext = -k_e (q - q_0) = F_z z`` kept apart (``F_z`` at ``k_e = E``);
* laws ``u = L_z z + L_w w + L_f tau_ext`` (impedance (4.3), (4.37), (5.5), (6.7);
  admittance (4.5), (4.39), (5.24)/(5.60), (6.11)) on the measured signals;
* reference ``wdot = A_r w + B_r tau_ext`` (4.6), (4.41), (5.28);
* reset ``w = (R_0 + s R_1) z`` at ``k_e = s E``: the route's own solution ``S_ai`` (plus
  ``B_ai K_h`` for a free reset input) of the continuity conditions (4.21)-(4.22),
  (4.61)-(4.64), (5.49)-(5.50), (5.77), affine in ``s`` (checked at a third value).

``rigid-ndof-nonlinear`` is linearised here about the configuration ``q*`` at rest with
``q_0 = q_ext = q*`` (:func:`declare_rigid_linearised`): the route's declaration of it is
the *error* dynamics, where the computed-torque laws cancel ``M(q)``, ``C``, ``g`` exactly,
but over a sample the command is held while ``M`` acts, so the digital map depends on the
plant (``M = M(q*)``, ``G = dg/dq (q*)``) and on the controller's model of it (``M_hat``,
``G_hat``): model error shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.models.ndof.resolve import ROUTES, parameter_spec
from hybrid_opt.models.ndof.rigid import state_names as rigid_state_names
from hybrid_opt.models.ndof.route import Block, MatrixSpec, derive_matrices
from symbolic.errors import HybridOptError
from symbolic.model import Reset
from symbolic.numeric import resolve

__all__ = ["ARM_MODELS", "ArmPieces", "ArmInputError", "arm_pieces", "declare_rigid_linearised",
           "arm_values", "LINEARISED_PARAMS", "free_reset", "reset_input", "ResetInput"]

#: the models whose digital loop :mod:`hybrid_opt.digital.arms` builds
ARM_MODELS = ("rigid-ndof-linear", "rigid-ndof-nonlinear", "flexible-ndof-linear",
              "flexible-ndof-nonlinear")
#: the extra parameters of the linearised ``rigid-ndof-nonlinear``: the plant's mass matrix
#: and gravity stiffness at q* and the controller's model of them
LINEARISED_PARAMS = ("M", "G", "M_hat", "G_hat")


class ArmInputError(HybridOptError):
    """Parameters of an arm's digital loop that cannot be used."""


@dataclass(frozen=True, eq=False)
class ArmPieces:
    """An arm model's per-sample ingredients (module doc), deviation coordinates.

    ``dof`` joints, ``nz`` plant signals (``z``), ``nw = 2 dof`` reference signals (``w``),
    ``dof`` inputs and forces. ``E`` is the stiffness shape (``k_e = s E``);
    ``carries_reference``: the filter also runs in impedance (the rigid models' (4.19)).
    """

    model: str
    dof: int
    values: dict
    E: np.ndarray
    A: np.ndarray
    B_u: np.ndarray
    B_f: np.ndarray
    F_z: np.ndarray
    L_i: tuple[np.ndarray, np.ndarray]  # (L_z, L_f)
    L_a: tuple[np.ndarray, np.ndarray, np.ndarray]  # (L_z, L_w, L_f)
    A_r: np.ndarray
    B_r: np.ndarray
    R_0: np.ndarray
    R_1: np.ndarray
    carries_reference: bool
    coord_names: tuple[str, ...]
    ref_names: tuple[str, ...]

    @property
    def nz(self) -> int:
        """Number of plant signals ``z`` (positions then velocities): rows of ``A``."""
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        """Number of reference signals ``w`` (``2 dof``): rows of ``A_r``."""
        return self.A_r.shape[0]

    def plant(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A + B_f s F_z, B_u)``: the plant with the spring ``k_e = s E`` closed."""
        return self.A + float(s) * (self.B_f @ self.F_z), self.B_u

    def reset(self, s: float) -> np.ndarray:
        """``R_0 + s R_1`` (``nw x nz``): the reset ``w = R z`` at the stiffness ``k_e = s E``,
        the solution of the continuity conditions (4.21)-(4.22), (4.61)-(4.64),
        (5.49)-(5.50), (5.77) (module doc)."""
        return self.R_0 + float(s) * self.R_1


def _zeros(K: int, n: int) -> np.ndarray:
    return np.zeros((n, K))


def _jacobian(spec: MatrixSpec, fun, inputs: list[tuple[str, int]], what: str) -> np.ndarray:
    """``J`` of ``fun(s) = J x`` over the stacked input blocks ``x`` (unit columns; the
    other signals, exogenous constants included, zero; the auxiliary signals computed)."""
    S = sum(size for _, size in inputs)
    K = S + 1
    Z = np.concatenate([np.zeros((S, 1)), np.eye(S)], axis=1)
    s: dict[str, np.ndarray] = {}
    off = 0
    for name, size in inputs:
        s[name] = Z[off:off + size]
        off += size
    n = spec.f_ext[1]
    for b in spec.coords + spec.reference:
        for nm in (b.pos, b.vel, b.acc):
            s.setdefault(nm, _zeros(K, b.size))
    for nm, (size, _) in spec.exogenous.items():
        s.setdefault(nm, _zeros(K, size))
    s.setdefault(spec.f_ext[0], _zeros(K, n))
    s.setdefault(spec.control[0], _zeros(K, spec.control[1]))
    for nm, f in spec.aux.items():
        if nm not in dict(inputs):
            s[nm] = f(s)
    out = np.asarray(fun(s), dtype=float)
    c = out[:, :1]
    J = out[:, 1:] - c
    if np.abs(c).max(initial=0.0) > 1e-9 * (1.0 + np.abs(J).max(initial=0.0)):
        raise ArmInputError(f"{spec.model_id}: {what} is not zero at the equilibrium")
    return J


def _blocks(spec: MatrixSpec):
    pos = [(b.pos, b.size) for b in spec.coords]
    vel = [(b.vel, b.size) for b in spec.coords]
    acc = [(b.acc, b.size) for b in spec.coords]
    ref = [(b.pos, b.size) for b in spec.reference] + [(b.vel, b.size) for b in spec.reference]
    return pos, vel, acc, ref


def _plant(spec: MatrixSpec):
    pos, vel, acc, _ = _blocks(spec)
    n = spec.f_ext[1]
    nz = 2 * sum(s for _, s in pos)
    na = nz // 2
    J = _jacobian(spec, spec.eom, pos + vel + acc + [spec.control, spec.f_ext],
                  "the equations of motion")
    Jz, Ja, Ju, Jf = np.split(J, [nz, nz + na, nz + na + spec.control[1]], axis=1)
    inv = np.linalg.inv(Ja)
    A = np.zeros((nz, nz))
    A[:na, na:] = np.eye(na)
    A[na:] = -inv @ Jz
    B_u = np.vstack([np.zeros((na, spec.control[1])), -inv @ Ju])
    B_f = np.vstack([np.zeros((na, n)), -inv @ Jf])
    F_z = _jacobian(spec, spec.environment, pos + vel, "the environment")
    return A, B_u, B_f, F_z


def _laws(spec: MatrixSpec):
    pos, vel, _, ref = _blocks(spec)
    nz = 2 * sum(s for _, s in pos)
    nw = sum(s for _, s in ref)
    inputs = pos + vel + ref + [spec.f_ext]
    Ji = _jacobian(spec, spec.impedance, inputs, "the impedance law")
    Ja = _jacobian(spec, spec.admittance, inputs, "the admittance law")
    if np.abs(Ji[:, nz:nz + nw]).max(initial=0.0) > 0:
        raise ArmInputError(f"{spec.model_id}: the impedance law reads the reference")
    Jr = _jacobian(spec, spec.reference_accel, inputs, "the reference filter")
    if np.abs(Jr[:, :nz]).max(initial=0.0) > 0:
        raise ArmInputError(f"{spec.model_id}: the reference filter reads the plant")
    half = nw // 2
    A_r = np.zeros((nw, nw))
    A_r[:half, half:] = np.eye(half)
    A_r[half:] = Jr[:, nz:nz + nw]
    B_r = np.vstack([np.zeros((half, spec.f_ext[1])), Jr[:, nz + nw:]])
    return ((Ji[:, :nz], Ji[:, nz + nw:]), (Ja[:, :nz], Ja[:, nz:nz + nw], Ja[:, nz + nw:]),
            A_r, B_r)


def _reset_setup(spec: MatrixSpec):
    """``(nz, D_i, D_a, mats)``: the plant size, the Jacobians of the impedance and
    admittance states on ``[z; w]`` and the route's derived matrices (``S_ai``, ``B_ai``)."""
    pos, vel, _, ref = _blocks(spec)
    inputs = pos + vel + ref
    nz = 2 * sum(s for _, s in pos)
    D_i = _jacobian(spec, lambda s: np.concatenate([f(s) for _, f in spec.states_i]), inputs,
                    "the impedance states")
    D_a = _jacobian(spec, lambda s: np.concatenate([f(s) for _, f in spec.states_a]), inputs,
                    "the admittance states")
    mats = derive_matrices(spec)
    return nz, D_i, D_a, mats


def _reset(spec: MatrixSpec, k_h: np.ndarray | None) -> np.ndarray:
    """``w`` of the reset as a matrix on ``z`` (module doc)."""
    nz, D_i, D_a, mats = _reset_setup(spec)
    S = mats["S_ai"]
    if "B_ai" in mats and k_h is not None:
        S = S + mats["B_ai"] @ k_h
    elif k_h is not None:
        raise ArmInputError(f"{spec.model_id} has no free reset input; k_h applies to the "
                            "flexible models (qdot_d = K_h X_i)")
    full = np.linalg.solve(D_a, S @ D_i[:, :nz])  # [z; w] after the reset, from z
    return full[nz:]


def free_reset(S_ai: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(S_ai', B_ai)``: the reset (4.23) of ``rigid-ndof-linear`` with the ``edot_d`` rows
    handed to an input (its torque continuity (4.21) kept, the rate (4.22) dropped;
    :mod:`hybrid_opt.design.arms.rigid`).

    Parameters
    ----------
    S_ai : numpy.ndarray
        The reset matrix (4.23) of ``rigid-ndof-linear``, ``(N_x, N_x)`` over the states
        ``names``.
    names : list of str
        The state names in order; the rows ``edot_d_1 .. edot_d_N`` are freed.
    """
    N = sum(1 for s in names if s.startswith("edot_d_"))
    free = [names.index(f"edot_d_{j + 1}") for j in range(N)]
    S = np.array(S_ai, dtype=float)
    S[free] = 0.0  # e_d keeps the torque continuity (4.21)
    B = np.zeros((S.shape[0], N))
    B[free, np.arange(N)] = 1.0
    return S, B


@dataclass(frozen=True)
class ResetInput:
    """The reset with a free input ``v = edot_d`` (module doc): ``w = (R_0 + s R_1) z_m +
    B_w v`` at ``k_e = s E``, and the impedance state ``X_i = T_z z + T_w w`` the gain
    ``v = K_h X_i`` reads (the rigid models' ``X_i`` holds the reference)."""

    R_0: np.ndarray
    R_1: np.ndarray
    B_w: np.ndarray
    T_z: np.ndarray
    T_w: np.ndarray


def _reset_parts(spec: MatrixSpec):
    nz, D_i, D_a, mats = _reset_setup(spec)
    if "B_ai" in mats:
        S, B = mats["S_ai"], mats["B_ai"]
    elif spec.model_id == "rigid-ndof-linear":
        S, B = free_reset(mats["S_ai"], list(spec.state_names["admittance"]))
    else:
        raise ArmInputError(f"{spec.model_id} has no free reset input")
    R = np.linalg.solve(D_a, S @ D_i[:, :nz])[nz:]
    return R, np.linalg.solve(D_a, B)[nz:], D_i[:, :nz], D_i[:, nz:]


def reset_input(model: str, dof: int, values: dict, E: np.ndarray) -> ResetInput:
    """The reset of ``model`` with its free input (``rigid-ndof-linear``: ``edot_d`` freed
    as in (3.56)-(3.60); the flexible models' ``B_ai`` (5.82)), affine in ``s`` (checked
    at a third value; ``B_w``, ``T`` independent of it).

    Parameters
    ----------
    model : str
        An arm model with a free reset input (``rigid-ndof-linear`` or a flexible N-DOF model).
    dof : int
        Number of joints ``N``.
    values : dict
        The model's resolved parameter values (``k_e`` is overridden).
    E : numpy.ndarray
        The ``(N, N)`` stiffness shape: ``k_e = s E``.
    """
    parts = [_reset_parts(_declare(model, values | {"k_e": c * E}, dof)) for c in (0, 1, 2)]
    R_0, R_1 = parts[0][0], parts[1][0] - parts[0][0]
    if np.abs(R_0 + 2 * R_1 - parts[2][0]).max(initial=0.0) > \
            1e-8 * (1 + np.abs(parts[2][0]).max()):
        raise ArmInputError(f"{model}: the free reset is not affine in k_e")
    for k in (1, 2, 3):
        if np.abs(parts[1][k] - parts[0][k]).max(initial=0.0) > \
                1e-10 * (1 + np.abs(parts[0][k]).max(initial=0.0)):
            raise ArmInputError(f"{model}: the free reset input depends on k_e")
    return ResetInput(R_0, R_1, *parts[0][1:])


def declare_rigid_linearised(values: dict, n: int, draw: int | None = None) -> MatrixSpec:
    """``rigid-ndof-nonlinear`` (4.35)-(4.44) linearised about ``(q*, 0)``, ``q_0 = q_ext =
    q*``, ``r = q*`` (module doc): plant ``M qddot + G q = tau + tau_ext``; impedance
    (4.37) ``tau = G_hat q - M_hat M_theta^-1 (K_theta q + D_theta qdot) + (M_hat
    M_theta^-1 - I) tau_ext``; admittance (4.39) with the reference acceleration (4.41),
    ``tau = G_hat q + M_hat qddot_d - tau_ext + M_hat M_d^-1 (-K_p (q - q_d) - K_d (qdot -
    qdot_d))``; reset of tau and its rate on the controller's model ``M_hat qddot + G_hat q
    = tau + tau_ext`` (the terms of ``dM/dq``, ``C`` and the constant ``g(q*)`` vanish at
    the equilibrium).

    Parameters
    ----------
    values : dict
        Resolved parameters (:func:`arm_values`): ``M``, ``G``, ``M_hat``, ``G_hat``,
        ``M_theta``, ``D_theta``, ``K_theta``, ``K_p``, ``K_d``, ``M_d`` and ``k_e``, each an
        ``n x n`` array.
    n : int
        Number of joints.
    draw : None
        Unused (the linearised model has no unknown functions); kept for the signature of
        the route's declarations.

    Returns
    -------
    MatrixSpec
        The declaration, for :func:`hybrid_opt.models.ndof.route.derive_matrices`.
    """
    M, G, Mh, Gh, Mt, Dt, Kt, Kp, Kd, Md, ke = (np.asarray(values[k], dtype=float) for k in (
        "M", "G", "M_hat", "G_hat", "M_theta", "D_theta", "K_theta", "K_p", "K_d", "M_d", "k_e"))
    Mt_inv, Md_inv = np.linalg.inv(Mt), np.linalg.inv(Md)
    MhMt = Mh @ Mt_inv
    eye = np.eye(n)
    plant, ref = Block("q", "qdot", "qddot", n), Block("q_d", "qdot_d", "qddot_d", n)

    def eom(s):  # (4.35) about (q*, 0)
        return M @ s["qddot"] + G @ s["q"] - s["tau"] - s["tau_ext"]

    def model_eom(s):  # the controller's model of it
        return Mh @ s["qddot"] + Gh @ s["q"] - s["tau"] - s["tau_ext"]

    def ref_acc(s):  # (4.41)
        return Mt_inv @ (s["tau_ext"] - Dt @ s["qdot_d"] - Kt @ s["q_d"])

    def impedance(s):  # (4.37)
        return (Gh @ s["q"] - MhMt @ (Kt @ s["q"] + Dt @ s["qdot"])
                + (MhMt - eye) @ s["tau_ext"])

    def admittance(s):  # (4.39)
        return (Gh @ s["q"] + Mh @ ref_acc(s) - s["tau_ext"]
                + Mh @ Md_inv @ (-Kp @ (s["q"] - s["q_d"]) - Kd @ (s["qdot"] - s["qdot_d"])))

    impedance.__name__, admittance.__name__ = "impedance", "admittance"
    states = (("e", lambda s: s["q"]), ("edot", lambda s: s["qdot"]),
              ("e_d", lambda s: s["q_d"]), ("edot_d", lambda s: s["qdot_d"]))
    names = rigid_state_names(n)
    return MatrixSpec(
        model_id="rigid-ndof-nonlinear", coords=(plant,), reference=(ref,),
        control=("tau", n), f_ext=("tau_ext", n), eom=eom, impedance=impedance,
        admittance=admittance, reference_accel=ref_acc, states_i=states, states_a=states,
        state_names={"impedance": names, "admittance": names},
        environment=lambda s: -ke @ s["q"],  # (4.44), q_ext = q*
        reset=Reset(("force", "force_rate")), carries_reference=True, model_eom=model_eom)


def _matrix(name: str, v, n: int) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ArmInputError(f"{name} must be a number or an {n}x{n} matrix, got {v!r}") \
            from None
    if a.ndim == 0:
        a = float(a) * np.eye(n)
    elif a.shape == (n,):
        a = np.diag(a)
    if a.shape != (n, n) or not np.all(np.isfinite(a)):
        raise ArmInputError(f"{name} must be a finite number, {n} values or an {n}x{n} "
                            f"matrix, got shape {a.shape}")
    return a


def _spd(name: str, a: np.ndarray) -> None:
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(a).max()))) \
            or np.linalg.eigvalsh((a + a.T) / 2).min() <= 0:
        raise ArmInputError(f"{name} must be symmetric positive definite")


def arm_values(model: str, dof: int, preset: str | None, params: dict,
               m_hat: float | None = None) -> dict:
    """Resolved parameters (``k_e`` as the shape ``E`` is set by the caller). For
    ``rigid-ndof-nonlinear`` also ``M`` (default I), ``G`` (0), ``M_hat`` (``m_hat M``,
    ``m_hat`` default 1) and ``G_hat`` (``G``: gravity compensated).

    Parameters
    ----------
    model : str
        One of :data:`ARM_MODELS`.
    dof : int
        Number of joints.
    preset : str or None
        The parameter preset of ``model`` to start from, None for its defaults.
    params : dict
        Overrides by name (numbers, ``dof`` values or ``dof x dof`` matrices); for
        ``rigid-ndof-nonlinear`` also the :data:`LINEARISED_PARAMS`.
    m_hat : float, optional
        ``rigid-ndof-nonlinear`` only: ``M_hat = m_hat M``, the controller's mass-matrix
        error as a scale (> 0); exclusive with an explicit ``M_hat``.

    Returns
    -------
    dict
        Name to value (``dof x dof`` arrays for the matrices).

    Raises
    ------
    ArmInputError
        ``m_hat`` on another model or with ``M_hat``, a matrix of the wrong shape, a mass
        matrix not symmetric positive definite.
    """
    over = dict(params)
    extra = {}
    if model == "rigid-ndof-nonlinear":
        extra = {k: over.pop(k) for k in LINEARISED_PARAMS if k in over}
    elif m_hat is not None:
        raise ArmInputError(f"m_hat (a scale of the controller's mass matrix) applies to "
                            f"rigid-ndof-nonlinear; {model} takes --set M_hat=... where it "
                            "has one")
    values = resolve(parameter_spec(model, dof), preset, over)
    if model == "rigid-ndof-nonlinear":
        M = _matrix("M", extra.get("M", 1.0), dof)
        _spd("M (the mass matrix at q*)", M)
        G = _matrix("G", extra.get("G", 0.0), dof)
        scale = 1.0 if m_hat is None else float(m_hat)
        if not (np.isfinite(scale) and scale > 0):
            raise ArmInputError(f"m_hat must be > 0, got {m_hat!r}")
        if "M_hat" in extra and m_hat is not None:
            raise ArmInputError("give M_hat or m_hat, not both")
        Mh = _matrix("M_hat", extra["M_hat"], dof) if "M_hat" in extra else scale * M
        _spd("M_hat (the controller's mass matrix)", Mh)
        Gh = _matrix("G_hat", extra.get("G_hat", G), dof)
        values |= {"M": M, "G": G, "M_hat": Mh, "G_hat": Gh}
    return values


def _declare(model: str, values: dict, dof: int) -> MatrixSpec:
    if model == "rigid-ndof-nonlinear":
        return declare_rigid_linearised(values, dof)
    return ROUTES[model].declare(values, dof, None)


def arm_pieces(model: str, dof: int, values: dict, E: np.ndarray,
               k_h: np.ndarray | None = None) -> ArmPieces:
    """The per-sample ingredients of ``model`` at resolved ``values`` and stiffness shape
    ``E`` (module doc).

    Parameters
    ----------
    model : str
        One of :data:`ARM_MODELS`.
    dof : int
        Number of joints.
    values : dict
        Resolved parameters (:func:`arm_values`); their ``k_e`` is replaced by ``s E``.
    E : numpy.ndarray
        ``dof x dof`` stiffness shape: the environment is ``k_e = s E``.
    k_h : numpy.ndarray, optional
        Gain of a free reset input (``w = (S_ai + B_ai k_h) z``), only for models whose reset
        has one; None for none.

    Returns
    -------
    ArmPieces
        Plant, laws, reference filter and reset as matrices in deviation coordinates.

    Raises
    ------
    ArmInputError
        ``k_h`` on a model without a free reset input, or a reset not affine in ``k_e``.
    """
    spec0 = _declare(model, values | {"k_e": 0.0 * E}, dof)
    spec1 = _declare(model, values | {"k_e": E}, dof)
    A, B_u, B_f, F_z = _plant(spec1)
    L_i, L_a, A_r, B_r = _laws(spec1)
    R_0 = _reset(spec0, k_h)
    R_s = _reset(spec1, k_h)
    R_2 = _reset(_declare(model, values | {"k_e": 2.0 * E}, dof), k_h)
    R_1 = R_s - R_0
    if np.abs(R_0 + 2 * R_1 - R_2).max(initial=0.0) > 1e-8 * (1 + np.abs(R_2).max()):
        raise ArmInputError(f"{model}: the reset is not affine in k_e")
    pos, vel, _, ref = _blocks(spec1)
    cn = []
    for nm, size in pos + vel:
        cn += [f"{nm}_{i + 1}" for i in range(size)]
    rn = []
    for nm, size in ref:
        rn += [f"{nm}_{i + 1}" for i in range(size)]
    return ArmPieces(model, dof, {k: v for k, v in values.items() if k != "k_e"}, E, A, B_u,
                     B_f, F_z, L_i, L_a, A_r, B_r, R_0, R_1, spec1.carries_reference,
                     tuple(cn), tuple(rn))
