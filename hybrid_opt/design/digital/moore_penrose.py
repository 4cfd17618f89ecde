"""Moore-Penrose switching gain ``K_h`` designed on the digital loop's lifted map ``Phi``.

The continuous design (3.56)-(3.60), (5.94)-(5.98), (5.106)-(5.111),
:mod:`hybrid_opt.design.moore_penrose`) picks the free reset input ``edot_d = K_h X_i(t_k)``
so that the one-period map of ``X_i`` is as close as possible to the desired ``A_d``:
``K_h = pinv(W B_dis) W (A_d - A_dis)`` (3.58). A digital controller applies its gain at
the reset sample to the *delayed measured* impedance state (:mod:`hybrid_opt.digital.lifted`,
convention in its docstring): ``xdot_d = K X_i(y_(k-d))``. Its one-period map is affine in
``K``::

    R(K) = R_0 + r K H,         Phi(K) = Phi_0 + g K L,
    g = A_adm^(P_a - 1) r,      L = H A_imp^(P_i),

where ``R_0`` is the reset-then-admittance step with ``K = 0``, ``r`` the column through
which the free input enters the next loop state and ``H`` the rows that read ``X_i`` off
the loop state (the delayed measurement; found from ``R(e_j) - R_0 = r H_j``, a rank-one
difference checked to rounding). Derived the same way as (3.57): with ``T = dX_i/dz``
(the impedance state of the plant signals, (2.17), (5.36)), the plant rows ``E_z`` of the
loop state and the active loop states (:func:`hybrid_opt.digital.lifted.active_states`), minimise
the one-period error over all initial loop states::

    | W T E_z Phi(K) - W A_d T E_z |_F  =  | G K L - D |_F,
    G = W T E_z g,  D = W (A_d T E_z - T E_z Phi_0),

whose minimum-norm minimiser is ``K = pinv(G) D pinv(L)`` (columns restricted to the
active states). ``desired="combined"`` is ``gamma K_passive + (1 - gamma) K_rigid``
(5.111). As ``T_s -> 0`` with no delay ``L -> T expm(A_i (1-n) delta) E_z`` and ``K`` tends
to the continuous gain at the switch ``K_switch`` (3.94).

:func:`digital_moore_penrose_gain` returns the digital gain beside the continuous design
applied to the same digital loop (its ``K_switch`` as the reset gain): ``rho(Phi)`` and the
one-period tracking error (the residual above, relative to ``|W A_d T E_z|_F``) of both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.design.context import DesignError, context, point_matrices, resolve_desired
from hybrid_opt.design.moore_penrose import least_squares_gain, moore_penrose_gain
from hybrid_opt.digital.lifted import (
    active_states,
    check_size,
    lifted_map,
    period_map,
    sampled_loop,
    schedule,
    step_matrices,
    stiffness_arg,
)

__all__ = ["DigitalGain", "digital_moore_penrose_gain", "lifted_gain_structure", "phi_gain",
           "closed_phi", "phi_tracking"]

#: relative size of the rank-one residual of ``R(e_j) - R_0`` accepted
RANK_ONE_TOL = 1e-8


@dataclass(frozen=True)
class DigitalGain:
    """Result of :func:`digital_moore_penrose_gain` (module doc).

    ``K_h`` is the digital gain (on the delayed measured ``X_i`` at the reset sample);
    ``K_continuous`` the continuous design's gain at the switch (3.94) applied to the same
    loop. ``rho_*`` are ``rho(Phi)``; ``tracking_*`` the relative one-period errors.
    """

    model: str
    desired: str
    delta: float
    n: float
    n_requested: float
    k_e: float
    sample_time: float
    delay: float
    gamma: float | None
    K_h: np.ndarray
    K_continuous: np.ndarray
    rho_digital: float
    rho_continuous_design: float
    rho_open: float
    rho_continuous_closed: float
    tracking_digital: float
    tracking_continuous_design: float
    tracking_open: float

    def to_dict(self) -> dict:
        """The result as a JSON-ready dict, the gains ``K_h`` and ``K_continuous`` as flat lists."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("K_h", "K_continuous"):
            out[k] = [float(v) for v in np.ravel(out[k])]
        return out


def lifted_gain_structure(model, *, delta: float, n: float, k_e: float, sample_time: float,
                          delay: float = 0.0, preset: str | None = None, **params) -> dict:
    """``Phi_0, g, L, T`` of ``Phi(K) = Phi_0 + g K L`` (module doc), the schedule and the
    active states.

    Parameters
    ----------
    model : str or model object
        A model with a free reset input (``rigid-1dof-pd``, ``flexible-1dof-pd``, ...).
    delta, n, k_e : float
        The design point (``n`` rounded to whole samples).
    sample_time, delay : float
        The digital loop (s; the delay a whole number of samples).
    preset : str, optional
        Parameter preset.
    **params
        Parameter overrides.

    Raises
    ------
    DesignError
        ``n`` with no admittance sample (no reset, ``K`` does not act), or a model
        without a free reset input.
    """
    sch = schedule(delta, n, sample_time, delay)
    if sch.admittance == 0:
        raise DesignError("n: the digital design needs at least one admittance sample "
                          "(round(n delta / T_s) >= 1); K_h acts at the reset")
    lp = sampled_loop(model, preset, **params)
    if lp.laws.n_free == 0:
        raise DesignError(f"{lp.model} has no free reset input; the Moore-Penrose gain "
                          "applies to the PD models")
    ke = stiffness_arg(lp, k_e)
    check_size(lp.laws, sch.delay)
    ts, d = sch.sample_time, sch.delay
    Ai, R0, Aa = step_matrices(lp, ke, ts, d)
    ni = lp.laws.ni
    dR = []
    for j in range(ni):
        e = np.zeros(ni)
        e[j] = 1.0
        dR.append(step_matrices(sampled_loop(model, preset, k_h=e, **params), ke, ts, d)[1]
                  - R0)
    j0 = int(np.argmax([np.abs(m).max() for m in dR]))
    c0 = int(np.argmax(np.abs(dR[j0]).max(axis=0)))
    r = dR[j0][:, c0] / np.linalg.norm(dR[j0][:, c0])
    H = np.array([r @ m for m in dR])  # (ni, N)
    resid = max(np.abs(m - np.outer(r, h)).max() for m, h in zip(dR, H, strict=True))
    if resid > RANK_ONE_TOL * max(1.0, max(np.abs(m).max() for m in dR)):
        raise DesignError(f"{lp.model}: the reset is not rank-one affine in k_h "
                          f"(residual {resid:.3g})")
    pa = np.linalg.matrix_power(Aa, sch.admittance - 1)
    g = pa @ r
    L = H @ np.linalg.matrix_power(Ai, sch.impedance)
    phi0 = period_map(Ai, R0, Aa, sch)
    p, _ = lp.at(ke)
    z = lp.z_lin
    nz, h = lp.laws.nz, 1e-6
    T = np.column_stack([
        (np.array(lp.laws.states_i(z + h * np.eye(nz)[k], p), dtype=float).ravel()
         - np.array(lp.laws.states_i(z - h * np.eye(nz)[k], p), dtype=float).ravel()) / (2 * h)
        for k in range(nz)])
    return {"phi0": phi0, "g": g, "L": L, "T": T, "schedule": sch, "loop": lp, "k_e": ke,
            "active": active_states(lp.laws, d, sch), "A_imp": Ai}


def phi_gain(st: dict, W: np.ndarray, A_d: np.ndarray) -> tuple[np.ndarray, float, float]:
    """``(K, tracking_open, target_norm)`` minimising ``|G K L - D|_F`` (module doc) on the
    structure ``st`` of :func:`lifted_gain_structure`.

    Parameters
    ----------
    st : dict
        The lifted structure (:func:`lifted_gain_structure`).
    W : numpy.ndarray
        Weight of the tracking error (``I`` or ``C = [I 0]``).
    A_d : numpy.ndarray
        The desired one-period map (3.53), (5.92), (5.102).
    """
    act, nz = st["active"], st["T"].shape[1]
    TEz = st["T"] @ np.eye(st["phi0"].shape[0])[:nz]
    G = (W @ TEz @ st["g"]).reshape(-1, 1)
    target = W @ A_d @ TEz
    D = (target - W @ TEz @ st["phi0"])[:, act]
    K = least_squares_gain(G, D) @ np.linalg.pinv(st["L"][:, act])
    norm = float(np.linalg.norm(target[:, act]))
    return K.reshape(1, -1), float(np.linalg.norm(D)) / norm, norm


def closed_phi(st: dict, K) -> np.ndarray:
    """``Phi(K) = Phi_0 + g K L`` restricted to the active loop states (module doc).

    Parameters
    ----------
    st : dict
        The lifted structure (:func:`lifted_gain_structure`).
    K : array_like
        Reset gain on the delayed measured ``X_i``.
    """
    act = st["active"]
    phi = st["phi0"] + np.outer(st["g"], np.ravel(K) @ st["L"])
    return phi[np.ix_(act, act)]


def phi_tracking(st: dict, W, A_d, K) -> float:
    """The one-period tracking error of ``Phi(K)`` relative to ``|W A_d T E_z|_F`` (module
    doc) on the active loop states.

    Parameters
    ----------
    st : dict
        The lifted structure (:func:`lifted_gain_structure`).
    W, A_d : numpy.ndarray
        Weight and desired map, as for :func:`phi_gain`.
    K : array_like
        Reset gain on the delayed measured ``X_i``.
    """
    act, nz = st["active"], st["T"].shape[1]
    TEz = st["T"] @ np.eye(st["phi0"].shape[0])[:nz]
    phi = st["phi0"] + np.outer(st["g"], np.ravel(K) @ st["L"])
    E = (W @ TEz @ phi - W @ A_d @ TEz)[:, act]
    return float(np.linalg.norm(E) / np.linalg.norm((W @ A_d @ TEz)[:, act]))


def digital_moore_penrose_gain(model, *, delta: float, n: float, k_e: float,
                               sample_time: float, delay: float = 0.0,
                               desired: str | None = None, gamma: float | None = None,
                               preset: str | None = None, **params) -> DigitalGain:
    """Moore-Penrose ``K_h`` of (3.58), (5.96), (5.109), (5.111) designed on ``Phi``.

    Parameters
    ----------
    model : str
        ``"rigid-1dof-pd"`` or ``"flexible-1dof-pd"``.
    delta, n, k_e, sample_time, delay, preset, **params
        As for :func:`hybrid_opt.digital.lifted.lifted_map` (n: the whole-sample n is used for
        both designs).
    desired, gamma
        As for :func:`hybrid_opt.design.moore_penrose.moore_penrose_gain`.

    Returns
    -------
    DigitalGain
        The digital gain and, in the same run, the continuous design applied to the
        digital loop (module doc).
    """
    desired = resolve_desired(model, desired)
    st = lifted_gain_structure(model, delta=delta, n=n, k_e=k_e, sample_time=sample_time,
                               delay=delay, preset=preset, **params)
    sch, ke = st["schedule"], st["k_e"]
    ctx = context(model, preset, dict(params))
    cont = moore_penrose_gain(model, delta=delta, n=sch.n, k_e=ke, desired=desired,
                              gamma=gamma, preset=preset, **params)
    parts = ([("passive", cont.gamma), ("rigid", 1.0 - cont.gamma)]
             if desired == "combined" else [(desired, 1.0)])
    K = np.zeros((1, st["L"].shape[0]))
    track_w = []
    for des, w in parts:
        m = point_matrices(ctx, des, delta=delta, n=sch.n, k_e=ke)
        if w > 0:
            Kp, _, _ = phi_gain(st, m["W"], m["A_d"])
            K = K + w * Kp
        track_w.append((m["W"], m["A_d"]))
    W, A_d = track_w[-1] if desired != "combined" else track_w[0]

    def rho(k) -> float:
        return float(lifted_map(model, delta=delta, n=sch.n, k_e=ke, sample_time=sample_time,
                                delay=delay, preset=preset, k_h=np.ravel(k),
                                **params).spectral_radius)

    kc = np.asarray(cont.K_switch, dtype=float).reshape(1, -1)
    return DigitalGain(
        model=st["loop"].model, desired=desired, delta=float(delta), n=sch.n,
        n_requested=float(n), k_e=float(ke), sample_time=sch.sample_time,
        delay=sch.delay * sch.sample_time, gamma=cont.gamma, K_h=K, K_continuous=kc,
        rho_digital=rho(K), rho_continuous_design=rho(kc), rho_open=rho(np.zeros_like(K)),
        rho_continuous_closed=float(cont.spectral_radius_closed),
        tracking_digital=phi_tracking(st, W, A_d, K),
        tracking_continuous_design=phi_tracking(st, W, A_d, kc),
        tracking_open=phi_tracking(st, W, A_d, np.zeros_like(K)))
