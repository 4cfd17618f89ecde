"""Moore-Penrose switching gain ``K_h`` for the linear N-DOF rigid model (4.1)-(4.33), with
``edot_d`` freed as in chapter 3 (3.56)-(3.60).

Chapter 4 resets both ``e_d`` and ``edot_d`` at the impedance -> admittance switch, by the
continuity of ``tau`` (4.21) and of ``dtau/dt`` (4.22): the thesis's N-DOF hybrid has no
free reset input.  The admittance torque (4.5) does not contain ``qdot_d``, so ``edot_d``
can be given up to the designer while ``tau`` stays continuous: keep (4.21), drop (4.22),
``edot_d = K_h X_i(t_k)`` (N free inputs), the matrix analogue of ``rigid-1dof-pd``'s
(3.40)-(3.48) (there the law is changed to a PD (3.28) for the same purpose).  The reset
becomes ``X_a = S_ai' X_i + B_ai edot_d``, ``S_ai'`` the rows of ``S_ai`` (4.23) with the
``edot_d`` rows zero and ``B_ai`` the selector of ``edot_d``; over one period::

    X_i(t_k + delta) = A_dis' X_i(t_k) + B_dis edot_d,
    A_dis' = S_ia E_a S_ai' E_i,   B_dis = S_ia E_a B_ai                     (3.45)-(3.47)
    E_a = expm(A_a n delta),       E_i = expm(A_i (1 - n) delta).

The desired behaviour is the impedance (4.2) with the spring on ``(e, edot)``, ``A_d =
expm(A_des delta)`` (3.49)-(3.53), matched on the 2N plant rows ``W = [I 0]`` (the
reference states are overwritten at the next switch, as in (5.105)):
``K_h = pinv(W B_dis) (A_d W - W A_dis')`` (3.58), (5.109), ``N x 4N``.  ``n = 0`` is
refused (``W B_dis = 0``: the reference has no time to act).

``rigid-ndof-nonlinear`` is not covered: its admittance law (4.39) holds ``qdot_d`` in
``K_d (qdot - qdot_d)`` and in the reference acceleration, so freeing ``edot_d`` breaks the
continuity of ``tau`` (4.64) unless ``e_d`` is re-solved with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hybrid_opt.continuous.period_map import spectral_radius_of
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.moore_penrose import least_squares_gain, to_switch_gain
from hybrid_opt.digital.arm_laws import free_reset
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.ndof.resolve import matrix_model

__all__ = ["RigidNdofGain", "rigid_ndof_gain", "free_reset", "MODEL"]

MODEL = "rigid-ndof-linear"


@dataclass(frozen=True)
class RigidNdofGain:
    """Result of :func:`rigid_ndof_gain`.

    Attributes
    ----------
    model : str
    dof : int
    delta, n : float
    K_h : numpy.ndarray
        ``N x 4N`` gain on ``X_i(t_k)``: ``edot_d = K_h X_i(t_k)`` (3.59).
    K_switch : numpy.ndarray
        The same feedback on the state at the switch, ``K_h expm(-A_i (1 - n) delta)`` (3.94).
    A_dis : numpy.ndarray
        The thesis's map (4.33), reset (4.21)-(4.22).
    A_free, B_dis : numpy.ndarray
        ``A_dis'`` (``edot_d = 0``) and ``B_dis`` of the module docstring.
    A_d, A_closed : numpy.ndarray
        ``expm(A_des delta)`` (2N x 2N) and ``A_dis' + B_dis K_h`` (3.60).
    S_ai_free, B_ai : numpy.ndarray
        The reset with ``edot_d`` free: ``X_a = S_ai_free X_i + B_ai edot_d``.
    spectral_radius_thesis, spectral_radius_open, spectral_radius_closed,
    spectral_radius_desired : float
        rho of ``A_dis``, ``A_dis'``, ``A_closed``, ``A_d``.
    values : dict
        Resolved parameters (N x N arrays, ``k_e`` included).
    """

    model: str
    dof: int
    delta: float
    n: float
    K_h: np.ndarray
    K_switch: np.ndarray
    A_dis: np.ndarray
    A_free: np.ndarray
    B_dis: np.ndarray
    A_d: np.ndarray
    A_closed: np.ndarray
    S_ai_free: np.ndarray
    B_ai: np.ndarray
    spectral_radius_thesis: float
    spectral_radius_open: float
    spectral_radius_closed: float
    spectral_radius_desired: float
    values: dict


def rigid_ndof_gain(model: str = MODEL, *, delta: float, n: float, k_e=None,
                    dof: int | None = None, preset: str | None = None,
                    overrides: dict | None = None) -> RigidNdofGain:
    """Moore-Penrose ``K_h`` of ``rigid-ndof-linear`` at one point (module docstring).

    Parameters
    ----------
    model : {"rigid-ndof-linear"}
    delta : float
        Period (s, > 0).
    n : float
        Admittance fraction in ``(0, 1]``.
    k_e : float, sequence or array, optional
        Environment stiffness: ``k_e I``, N diagonal values or an N x N PSD matrix
        (a URDF's ``J^T K J``); default: the model's.
    dof : int, optional
        Number of joints, 1..12 (default 2).
    preset, overrides
        Parameter preset and overrides (``M``, ``K_p`` ...).

    Returns
    -------
    RigidNdofGain

    Raises
    ------
    DesignError
        Another model, ``n = 0``.
    """
    if model != MODEL:
        raise DesignError(f"the N-DOF rigid Moore-Penrose design is for {MODEL}; got "
                          f"{model!r}")
    validate_inputs(delta=delta, n=n, k_e=None if k_e is None or np.ndim(k_e) else k_e)
    if float(n) <= 0.0:
        raise DesignError("n must be > 0 for the N-DOF rigid design (W B_dis = 0 at n = 0)")
    delta, n = float(delta), float(n)
    mm = matrix_model(model, dof=dof, preset=preset, overrides=overrides, k_e=k_e)
    m = mm.matrices
    N = mm.dof
    S_free, B_ai = free_reset(m["S_ai"], mm.state_names("impedance"))
    E_a = scipy.linalg.expm(m["A_a"] * (n * delta))
    E_i = scipy.linalg.expm(m["A_i"] * ((1.0 - n) * delta))
    A_dis = m["S_ia"] @ E_a @ m["S_ai"] @ E_i  # (4.33)
    A_free = m["S_ia"] @ E_a @ S_free @ E_i
    B_dis = m["S_ia"] @ E_a @ B_ai  # (3.47)
    A_d = scipy.linalg.expm(m["A_des"] * delta)  # (3.53)
    W = np.eye(4 * N)[: 2 * N]
    K = least_squares_gain(W @ B_dis, A_d @ W - W @ A_free)  # (3.58), (5.109)
    A_cl = A_free + B_dis @ K  # (3.60)
    return RigidNdofGain(
        model=model, dof=N, delta=delta, n=n, K_h=K,
        K_switch=to_switch_gain(K, m["A_i"], delta=delta, n=n), A_dis=A_dis, A_free=A_free,
        B_dis=B_dis, A_d=A_d, A_closed=A_cl, S_ai_free=S_free, B_ai=B_ai,
        spectral_radius_thesis=spectral_radius_of(A_dis),
        spectral_radius_open=spectral_radius_of(A_free),
        spectral_radius_closed=spectral_radius_of(A_cl),
        spectral_radius_desired=spectral_radius_of(A_d), values=mm.values)
