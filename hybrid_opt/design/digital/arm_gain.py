"""Moore-Penrose switching gain ``K_h`` of the arms designed on the digital loop's ``Phi``.

The N-DOF analogue of :mod:`hybrid_opt.design.digital.moore_penrose` for
``rigid-ndof-linear`` (``edot_d`` freed at the reset, (4.21) kept, (4.22) dropped,
:mod:`hybrid_opt.design.arms.rigid`) and ``flexible-ndof-linear`` (the free input of
(5.82)). The digital controller (:mod:`hybrid_opt.digital.arms`, convention in its
docstring) applies ``edot_d = K X_i`` at the reset sample, ``X_i = T_z z_(k-d) + T_w w`` the
impedance state of the delayed measured plant signals (and, for the rigid model whose
``X_i`` holds the reference, of the reference the controller carries), so the reset step
is affine in the ``N x 4N`` matrix ``K``::

    R(K) = R_0 + r K H,    Phi(K) = Phi_0 + g K L,
    g = A_adm^(P_a - 1) r,  L = H A_imp^(P_i),

``r = Q B_w`` the columns through which the reference set at the reset enters the next loop
state (plant under the admittance command, the filter, the held command: ``Q``) and ``H``
the rows giving ``X_i`` off the loop state. With ``X_i = T_x X`` on the loop state, the
continuous design's weight ``W`` and target ``Y`` (``W X_i(t+delta) ~ Y X_i(t)``: rigid
``Y = A_d W``, (3.58); flexible ``Y = W A_d``, (5.96), (5.109)), the one-period error over
all initial loop states (the active ones: plant, reference, buffer)::

    | W T_x Phi(K) - Y T_x |_F = | G K L - D |_F,   G = W T_x g,  D = Y T_x - W T_x Phi_0

has the minimum-norm minimiser ``K = pinv(G) D pinv(L)``; ``desired="combined"`` is
``gamma K_passive + (1 - gamma) K_rigid`` (5.111). At N = 1 ``flexible-ndof-linear`` is
``flexible-1dof-pd`` and so is its gain.

:func:`arm_digital_gain` returns the digital gain beside the continuous design
(:func:`~hybrid_opt.design.arms.rigid.rigid_ndof_gain`,
:func:`~hybrid_opt.design.arms.flexible.flexible_ndof_gain`) applied to the same digital
loop (its ``K_switch``, (3.94), as the reset gain): ``rho(Phi)`` and the relative one-period
tracking error of both, and of ``K = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg

from hybrid_opt.design.arms.flexible import flexible_ndof_gain
from hybrid_opt.design.arms.rigid import rigid_ndof_gain
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.digital.moore_penrose import DigitalGain
from hybrid_opt.design.moore_penrose import combined_weight
from hybrid_opt.digital.arm_laws import reset_input
from hybrid_opt.digital.arms import (
    ArmLoop,
    arm_period_map,
    arm_state_size,
    arm_step_matrices,
    zoh,
)
from hybrid_opt.digital.lifted import check_size, sampled_loop, schedule, stiffness_arg
from hybrid_opt.models.ndof.resolve import matrix_model

__all__ = ["ARM_DIGITAL_MODELS", "ArmDigitalGain", "arm_digital_gain", "arm_gain_structure",
           "arm_closed_rho"]

#: the arm models with a digital Moore-Penrose design
ARM_DIGITAL_MODELS = ("rigid-ndof-linear", "flexible-ndof-linear")
DESIRED = ("passive", "rigid", "combined")


@dataclass(frozen=True)
class ArmDigitalGain(DigitalGain):
    """Result of :func:`arm_digital_gain` (module doc): the fields of the 1-DOF
    :class:`~hybrid_opt.design.digital.moore_penrose.DigitalGain` with ``K_h`` the digital
    ``N x 4N`` gain (on ``X_i`` of the delayed measurement at the reset sample),
    ``K_continuous`` the continuous design's ``K_switch`` applied to the same loop, and the
    number of joints ``dof``."""

    dof: int

    def to_dict(self) -> dict:
        """The design as plain JSON values (the gains as nested ``N x 4N`` lists)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("K_h", "K_continuous"):
            out[k] = np.asarray(out[k], dtype=float).tolist()
        return out


def arm_gain_structure(lp: ArmLoop, s: float, sch) -> dict:
    """``Phi_0, g, L, T_x`` of ``Phi(K) = Phi_0 + g K L`` (module doc) at ``k_e = s E`` and
    the active states (plant, reference, buffer).

    Parameters
    ----------
    lp : ArmLoop
        The arm's digital loop at fixed parameters (a model of :data:`ARM_DIGITAL_MODELS`).
    s : float
        Environment stiffness along the contact direction (N/m): ``k_e = s E`` with ``E``
        the loop's stiffness shape.
    sch : Schedule
        The sample grid of one period (:func:`hybrid_opt.digital.lifted.schedule`): sample
        time, delay in samples, impedance and admittance samples.
    """
    pc = lp.pieces
    if lp.model not in ARM_DIGITAL_MODELS:
        raise DesignError(f"the digital Moore-Penrose design of the arms is for "
                          f"{', '.join(ARM_DIGITAL_MODELS)}, not {lp.model}")
    ri = reset_input(lp.model, pc.dof, lp.values, pc.E)
    free = ArmLoop(lp.model, replace(pc, R_0=ri.R_0, R_1=ri.R_1), lp.values, lp.q_star)
    ts, d = sch.sample_time, sch.delay
    Ai, R0, Aa = arm_step_matrices(free, s, ts, d)
    n, nz, nw = pc.dof, pc.nz, pc.nw
    N = arm_state_size(lp, d)
    b0 = nz + nw + 2 * n
    _, Gam = zoh(*pc.plant(s), ts)
    Phi_r, _ = zoh(pc.A_r, pc.B_r, ts)
    Q = np.zeros((N, nw))  # d(next state) / d(reference set at the reset)
    Q[:nz] = Gam @ pc.L_a[1]
    Q[nz:nz + nw] = Phi_r
    Q[nz + nw:nz + nw + n] = pc.L_a[1]
    Ez_m = np.zeros((nz, N))  # the measured plant signals the reset reads
    Ez_m[:, b0:b0 + nz] = np.eye(nz) if d else 0.0
    if not d:
        Ez_m[:, :nz] = np.eye(nz)
    Ew = np.eye(N)[nz:nz + nw]
    H = ri.T_z @ Ez_m + ri.T_w @ Ew
    r = Q @ ri.B_w
    g = np.linalg.matrix_power(Aa, sch.admittance - 1) @ r
    L = H @ np.linalg.matrix_power(Ai, sch.impedance)
    Tx = ri.T_z @ np.eye(N)[:nz] + ri.T_w @ Ew
    act = np.concatenate([np.arange(nz + nw), np.arange(b0, N)])
    return {"phi0": arm_period_map(Ai, R0, Aa, sch), "g": g, "L": L, "Tx": Tx, "active": act}


def _gain(st: dict, W: np.ndarray, Y: np.ndarray) -> np.ndarray:
    act = st["active"]
    G = W @ st["Tx"] @ st["g"]
    D = (Y @ st["Tx"] - W @ st["Tx"] @ st["phi0"])[:, act]
    return np.linalg.pinv(G) @ D @ np.linalg.pinv(st["L"][:, act])


def _closed(st: dict, K) -> np.ndarray:
    act = st["active"]
    phi = st["phi0"] + st["g"] @ np.asarray(K, dtype=float) @ st["L"]
    return phi[np.ix_(act, act)]


def arm_closed_rho(st: dict, K) -> float:
    """``rho(Phi(K))`` over the active states of the structure ``st``.

    Parameters
    ----------
    st : dict
        The structure of :func:`arm_gain_structure` (``phi0``, ``g``, ``L``, ``active``).
    K : array_like
        The reset gain ``K`` of ``Phi(K) = Phi_0 + g K L``, shaped ``(g.shape[1], L.shape[0])``.
    """
    sub = _closed(st, K)
    return float(np.abs(np.linalg.eigvals(sub)).max()) if np.all(np.isfinite(sub)) \
        else float("inf")


def _tracking(st: dict, W, Y, K) -> float:
    act = st["active"]
    phi = st["phi0"] + st["g"] @ np.asarray(K, dtype=float) @ st["L"]
    E = (W @ st["Tx"] @ phi - Y @ st["Tx"])[:, act]
    return float(np.linalg.norm(E) / np.linalg.norm((Y @ st["Tx"])[:, act]))


def _targets(model: str, mats: dict, delta: float, desired: str, n4: int):
    """``(W, Y)`` of the continuous design's one-period target (module doc)."""
    if model == "rigid-ndof-linear":
        W = np.eye(n4)[: n4 // 2]
        return W, scipy.linalg.expm(mats["A_des"] * delta) @ W  # (3.53), (3.58)
    if desired == "passive":
        return np.eye(n4), scipy.linalg.expm(mats["A_des_passive"] * delta)  # (5.92)
    block = scipy.linalg.expm(mats["A_des_rigid_block"] * delta)  # (5.103)
    A_d = np.zeros((n4, n4))
    A_d[:block.shape[0], :block.shape[0]] = block
    return mats["C"], mats["C"] @ A_d  # (5.105), (5.109)


def arm_digital_gain(model, *, delta: float, n: float, k_e: float, sample_time: float,
                     delay: float = 0.0, desired: str | None = None,
                     gamma: float | None = None, preset: str | None = None,
                     **params) -> ArmDigitalGain:
    """Moore-Penrose ``K_h`` of an arm designed on ``Phi`` (module doc).

    Parameters
    ----------
    model : {"rigid-ndof-linear", "flexible-ndof-linear"}
    delta, n, sample_time, delay, preset
        As for :func:`hybrid_opt.digital.lifted.lifted_map` (the whole-sample n is used for
        both designs; at least one admittance sample).
    k_e : float
        The stiffness scale ``s`` of ``k_e = s E``.
    desired, gamma
        ``rigid-ndof-linear``: the impedance (4.2) only (``"rigid"``, default);
        ``flexible-ndof-linear``: ``"passive"`` (default), ``"rigid"``, ``"combined"``.
    **params
        The arm's keywords (:func:`hybrid_opt.digital.arms.arm_loop`: ``dof``,
        ``ke_shape``, ``robot``, ``q`` ..., matrices).

    Returns
    -------
    ArmDigitalGain
    """
    if model not in ARM_DIGITAL_MODELS:
        raise DesignError(f"the digital Moore-Penrose design of the arms is for "
                          f"{', '.join(ARM_DIGITAL_MODELS)}, not {model}")
    rigid = model == "rigid-ndof-linear"
    if rigid and (desired not in (None, "rigid") or gamma is not None):
        raise DesignError(f"{model}: the desired behaviour is the impedance (4.2) (rigid); "
                          "desired passive/combined and gamma are for the flexible models")
    desired = "rigid" if rigid else "passive" if desired is None else desired
    if desired not in DESIRED:
        raise DesignError(f"desired must be one of {', '.join(DESIRED)}, got {desired!r}")
    sch = schedule(delta, n, sample_time, delay)
    if sch.admittance == 0:
        raise DesignError("n: the digital design needs at least one admittance sample "
                          "(round(n delta / T_s) >= 1); K_h acts at the reset")
    lp = sampled_loop(model, preset, **params)
    s = stiffness_arg(lp, k_e)
    check_size(lp.laws, sch.delay)
    st = arm_gain_structure(lp, s, sch)
    vals = {k: v for k, v in lp.values.items() if k != "k_e"}
    ke = s * lp.pieces.E
    if rigid:
        cont = rigid_ndof_gain(model, delta=delta, n=sch.n, k_e=ke, dof=lp.dof, overrides=vals)
        g = None
    else:
        cont = flexible_ndof_gain(model, delta=delta, n=sch.n, k_e=ke, desired=desired,
                                  gamma=gamma, dof=lp.dof, overrides=vals)
        g = cont.gamma
    mats = matrix_model(model, dof=lp.dof, overrides=vals, k_e=ke).matrices
    n4 = 4 * lp.dof
    parts = ([("passive", combined_weight(sch.n, gamma)), ("rigid", None)]
             if desired == "combined" else [(desired, 1.0)])
    K = np.zeros((lp.dof, n4))
    for des, w in parts:
        W, Y = _targets(model, mats, float(delta), des, n4)
        if w is None:
            w = 1.0 - parts[0][1]
        K = K + w * _gain(st, W, Y)
    W, Y = _targets(model, mats, float(delta), parts[0][0], n4)
    kc = np.asarray(cont.K_switch, dtype=float)
    zero = np.zeros_like(K)
    return ArmDigitalGain(
        model=model, dof=lp.dof, desired=desired, delta=float(delta), n=sch.n,
        n_requested=float(n), k_e=float(s), sample_time=sch.sample_time,
        delay=sch.delay * sch.sample_time, gamma=g, K_h=K, K_continuous=kc,
        rho_digital=arm_closed_rho(st, K), rho_continuous_design=arm_closed_rho(st, kc),
        rho_open=arm_closed_rho(st, zero),
        rho_continuous_closed=float(cont.spectral_radius_closed),
        tracking_digital=_tracking(st, W, Y, K),
        tracking_continuous_design=_tracking(st, W, Y, kc),
        tracking_open=_tracking(st, W, Y, zero))
