"""Eigenvalue-matching switching gain ``K_ei`` (3.55), (5.88).

``edot_d = K_ei X_i(t_k)`` with ``eig(A_dis + B_dis K_ei) = eig(A_d)``.  Two solvers:

* **Ackermann** (single input, ``(A_dis, B_dis)`` controllable)::

      K_ei = -e_n^T Ctrb^-1 phi(A_dis),   Ctrb = [B, A B, ..., A^(nx-1) B]

  with ``phi`` the characteristic polynomial of ``A_d`` (``numpy.poly``).  Controllability is
  judged on the column-normalised ``Ctrb``: reciprocal condition number above
  ``CTRB_RCOND``.
* **NLP** (CasADi + IPOPT): minimise ``|c(K) - c_des|^2 + mu |K / s|^2`` where ``c(K)`` are
  the coefficients of ``det(s I - A_dis - B_dis K)`` by the Faddeev-LeVerrier recursion
  (polynomial in ``K``, so differentiable) and ``s`` the column norms of ``dc/dK`` (a
  diagonal scaling, so that the small minimum-norm regulariser ``mu`` acts on a well-scaled
  variable).  ``stats()['success']`` is checked; a failed solve raises
  :class:`EigenMatchError`.  Where exact matching is impossible (``n = 0``: ``B_dis = 0``)
  the least-squares answer is returned with ``exact=False``.

``method="auto"`` uses Ackermann where controllable, else the NLP.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.optimize

from hybrid_opt.design.context import DesignError, context, point_matrices, resolve_desired
from hybrid_opt.runtime.jsonable import float_list

__all__ = ["EigenMatchGain", "EigenMatchError", "eigen_match_gain", "ackermann",
           "faddeev_leverrier", "nlp_match"]

#: reciprocal condition number of the column-scaled controllability matrix below which the
#: pair is treated as uncontrollable
CTRB_RCOND = 1e-12
#: weight of the minimum-norm regulariser on the scaled gain
MU = 1e-12
#: relative coefficient residual below which the match counts as exact
EXACT_TOL = 1e-8


class EigenMatchError(DesignError):
    """The eigenvalue-matching NLP failed, or Ackermann was requested for an uncontrollable pair."""


@dataclass(frozen=True)
class EigenMatchGain:
    """Result of :func:`eigen_match_gain`.

    Attributes
    ----------
    model, desired, method : str
        Model id, desired behaviour, solver used (``"ackermann"`` or ``"nlp"``).
    delta, n, k_e : float
        Design point.
    K_ei : numpy.ndarray
        ``1 x nx`` gain (3.55).
    B_dis, A_dis, A_d, A_closed : numpy.ndarray
        (3.47), (3.46), the desired map (3.53)/(5.92)/(5.102), ``A_dis + B_dis K_ei``.
    eig_desired, eig_closed : numpy.ndarray
        Eigenvalues of ``A_d`` and of ``A_closed`` (complex, closed paired to desired).
    controllable : bool
        Whether ``(A_dis, B_dis)`` passed the controllability test.
    exact : bool
        Whether the characteristic polynomial was matched (relative residual
        ``<= EXACT_TOL``).
    residual : float
        ``|c(K) - c_des| / |c_des|``.
    spectral_radius_closed, spectral_radius_desired, spectral_radius_open : float
        ``rho(A_closed)``, ``rho(A_d)``, ``rho(A_dis)``.
    params : dict
        Model parameter values (without ``k_e``).
    """

    model: str
    desired: str
    method: str
    delta: float
    n: float
    k_e: float
    K_ei: np.ndarray
    B_dis: np.ndarray
    A_dis: np.ndarray
    A_d: np.ndarray
    A_closed: np.ndarray
    eig_desired: np.ndarray
    eig_closed: np.ndarray
    controllable: bool
    exact: bool
    residual: float
    spectral_radius_closed: float
    spectral_radius_desired: float
    spectral_radius_open: float
    params: dict

    def to_dict(self) -> dict:
        """The JSON row of ``hybrid-opt design --method eigen-match`` (eigenvalues as
        ``[re, im]`` pairs)."""
        return {"n": self.n, "k_e": self.k_e, "K_ei": float_list(self.K_ei.reshape(-1)),
                "B_dis": float_list(self.B_dis.reshape(-1)), "A_dis": float_list(self.A_dis),
                "A_d": float_list(self.A_d),
                "spectral_radius_closed": self.spectral_radius_closed,
                "spectral_radius_desired": self.spectral_radius_desired,
                "spectral_radius_open": self.spectral_radius_open, "solver": self.method,
                "exact": self.exact, "controllable": self.controllable,
                "residual": self.residual,
                "eig_closed": [[float(z.real), float(z.imag)] for z in self.eig_closed],
                "eig_desired": [[float(z.real), float(z.imag)] for z in self.eig_desired]}

    def to_statespace(self, closed: bool = False):
        """The one-period map as a discrete ``control.StateSpace``, ``dt = delta``: open
        (``A_dis``, input ``B_dis``) or ``closed`` (``A_closed``, no input)
        (:func:`hybrid_opt.models.interop.to_statespace`; needs python-control)."""
        from hybrid_opt.models.interop import to_statespace

        return to_statespace(self, closed=closed)


def faddeev_leverrier(A):
    """Coefficients ``[1, c_1, ..., c_n]`` of ``det(s I - A)`` (Faddeev-LeVerrier).

    ``M_0 = 0, c_0 = 1; M_k = A M_(k-1) + c_(k-1) I, c_k = -tr(A M_k) / k``.  Works on
    CasADi ``SX``/``MX`` (polynomial in the entries, so differentiable) and numpy arrays.

    Parameters
    ----------
    A : casadi.SX, casadi.MX or numpy.ndarray
        Square matrix.

    Returns
    -------
    list
        ``n + 1`` coefficients, highest power first (the order of :func:`numpy.poly`).
    """
    n = A.shape[0]
    cas = isinstance(A, ca.SX | ca.MX | ca.DM)
    eye = ca.DM.eye(n) if cas else np.eye(n)
    M = 0 * eye
    c = [1.0]
    for k in range(1, n + 1):
        M = A @ M + c[-1] * eye
        AM = A @ M
        c.append(-(ca.trace(AM) if cas else np.trace(AM)) / k)
    return c


def _ctrb(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    cols = [B.reshape(-1)]
    for _ in range(A.shape[0] - 1):
        cols.append(A @ cols[-1])
    return np.column_stack(cols)


def _controllable(A: np.ndarray, B: np.ndarray) -> bool:
    C = _ctrb(A, B)
    norms = np.linalg.norm(C, axis=0)
    if np.any(norms == 0):
        return False
    s = np.linalg.svd(C / norms, compute_uv=False)
    return bool(s[-1] > CTRB_RCOND * s[0])


def ackermann(A: np.ndarray, B: np.ndarray, poles) -> np.ndarray:
    """Single-input pole placement by Ackermann's formula, sign for ``A + B K``.

    Parameters
    ----------
    A : numpy.ndarray
        ``nx x nx``.
    B : numpy.ndarray
        ``nx`` (or ``nx x 1``).
    poles : array_like
        Desired eigenvalues (closed under conjugation).

    Returns
    -------
    numpy.ndarray
        ``1 x nx`` gain ``K = -e_n^T Ctrb^-1 phi(A)``.

    Raises
    ------
    EigenMatchError
        If ``(A, B)`` is not controllable.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1)
    if not _controllable(A, B):
        raise EigenMatchError("(A_dis, B_dis) is not controllable: Ackermann's formula does "
                              "not apply; use method='nlp'")
    coeffs = np.real(np.poly(poles))
    nx = A.shape[0]
    phi = np.zeros_like(A)
    for c in coeffs:  # Horner
        phi = phi @ A + c * np.eye(nx)
    C = _ctrb(A, B)
    norms = np.linalg.norm(C, axis=0)
    e = np.zeros(nx)
    e[-1] = 1.0
    # e_n^T Ctrb^-1 with Ctrb = Cs diag(norms): (1 / norms[-1]) e_n^T Cs^-1
    row = np.linalg.solve((C / norms).T, e) / norms[-1]
    return -(row @ phi).reshape(1, -1)


@functools.lru_cache(maxsize=8)
def _nlp(nx: int):
    """IPOPT solver for ``min |c(A + B diag(s) z) - c_des|^2 + mu |z|^2`` and ``c(.)``."""
    z = ca.SX.sym("z", nx)
    A = ca.SX.sym("A", nx, nx)
    B = ca.SX.sym("B", nx)
    s = ca.SX.sym("s", nx)
    cd = ca.SX.sym("cd", nx)
    mu = ca.SX.sym("mu")
    K = (s * z).T
    c = ca.vertcat(*faddeev_leverrier(A + B @ K)[1:])
    f = ca.sumsqr(c - cd) + mu * ca.sumsqr(z)
    par = ca.vertcat(ca.vec(A), B, s, cd, mu)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-14, "ipopt.max_iter": 200}
    solver = ca.nlpsol(f"eigmatch{nx}", "ipopt", {"x": z, "p": par, "f": f}, opts)
    Kv = ca.SX.sym("K", nx)
    jac = ca.Function(f"charpoly_jac{nx}", [A, B, Kv],
                      [ca.jacobian(ca.vertcat(*faddeev_leverrier(A + B @ Kv.T)[1:]), Kv)])
    return solver, jac


def nlp_match(A: np.ndarray, B: np.ndarray, poles) -> tuple[np.ndarray, float]:
    """Least-squares characteristic-polynomial match by a CasADi/IPOPT NLP.

    Parameters
    ----------
    A, B : numpy.ndarray
        ``A_dis`` and ``B_dis``.
    poles : array_like
        Desired eigenvalues.

    Returns
    -------
    K : numpy.ndarray
        ``1 x nx`` gain.
    residual : float
        ``|c(K) - c_des| / |c_des|`` (coefficients without the leading 1).

    Raises
    ------
    EigenMatchError
        If IPOPT does not report success.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1)
    nx = A.shape[0]
    cd = np.real(np.poly(poles))[1:]
    solver, jac = _nlp(nx)
    J = np.array(jac(A, B, np.zeros(nx)), dtype=float)
    s = np.linalg.norm(J, axis=0)
    s = np.where(s > 0, 1.0 / np.where(s > 0, s, 1.0), 1.0)
    par = np.concatenate([A.reshape(-1, order="F"), B, s, cd, [MU]])
    sol = solver(x0=np.zeros(nx), p=par)
    if not solver.stats()["success"]:
        raise EigenMatchError(f"eigenvalue-matching NLP failed: IPOPT returned "
                              f"{solver.stats()['return_status']}")
    K = (s * np.array(sol["x"], dtype=float).reshape(-1)).reshape(1, -1)
    c = np.array([float(v) for v in faddeev_leverrier(A + np.outer(B, K))[1:]])
    return K, float(np.linalg.norm(c - cd) / max(np.linalg.norm(cd), 1.0))


def _pair(closed: np.ndarray, desired: np.ndarray) -> np.ndarray:
    cost = np.abs(desired[:, None] - closed[None, :])
    _, j = scipy.optimize.linear_sum_assignment(cost)
    return closed[j]


def eigen_match_gain(model, *, delta: float, n: float, k_e: float, desired: str | None = None,
                     method: str = "auto", preset: str | None = None,
                     **params) -> EigenMatchGain:
    """Eigenvalue-matching gain ``K_ei`` (3.55), (5.88) at one point.

    Parameters
    ----------
    model : str or model object
        ``"rigid-1dof-pd"`` or ``"flexible-1dof-pd"``.
    delta, n, k_e : float
        Period (> 0, s), admittance fraction in ``[0, 1]``, stiffness (>= 0, N/m).
    desired : {None, "passive", "rigid"}, optional
        Desired behaviour giving ``A_d`` (None: model default, see
        :func:`hybrid_opt.design.moore_penrose_gain`).
    method : {"auto", "ackermann", "nlp"}
        Solver; ``"auto"``: Ackermann where controllable, else the NLP.
    preset : str, optional
        Parameter preset.
    **params
        Model parameter overrides.

    Returns
    -------
    EigenMatchGain

    Raises
    ------
    DesignError
        Invalid model, desired or method.
    EigenMatchError
        Failed NLP, or ``method="ackermann"`` on an uncontrollable pair.
    """
    if method not in ("auto", "ackermann", "nlp"):
        raise DesignError(f"method must be auto, ackermann or nlp, got {method!r}")
    desired = resolve_desired(model, desired)
    if desired == "combined":
        raise DesignError("desired='combined' (5.111) combines gains, it defines no A_d to "
                          "match eigenvalues to; choose passive or rigid")
    ctx = context(model, preset, params)
    m = point_matrices(ctx, desired, delta=delta, n=n, k_e=k_e)
    A, B, A_d = m["A_dis"], m["B_dis"].reshape(-1), m["A_d"]
    poles = np.linalg.eigvals(A_d)
    controllable = _controllable(A, B)
    cd = np.real(np.poly(poles))[1:]
    if method == "ackermann" or (method == "auto" and controllable):
        K = ackermann(A, B, poles)
        c = np.array([float(v) for v in faddeev_leverrier(A + np.outer(B, K))[1:]])
        res = float(np.linalg.norm(c - cd) / max(np.linalg.norm(cd), 1.0))
        used = "ackermann"
    else:
        K, res = nlp_match(A, B, poles)
        used = "nlp"
    A_cl = A + np.outer(B, K)
    eig_cl = _pair(np.linalg.eigvals(A_cl), poles)
    return EigenMatchGain(
        model=ctx.model_id, desired=desired, method=used, delta=float(delta), n=float(n),
        k_e=float(k_e), K_ei=K, B_dis=B, A_dis=A, A_d=A_d, A_closed=A_cl, eig_desired=poles,
        eig_closed=eig_cl, controllable=controllable, exact=res <= EXACT_TOL, residual=res,
        spectral_radius_closed=float(np.abs(eig_cl).max()),
        spectral_radius_desired=float(np.abs(poles).max()),
        spectral_radius_open=float(np.abs(np.linalg.eigvals(A)).max()), params=dict(ctx.values))
