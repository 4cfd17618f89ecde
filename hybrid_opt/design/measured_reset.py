"""The measured-force reset input: ``edot_d = u_h + u_p`` (3.93)-(3.101), (5.139)-(5.154).

With ``F_ext`` a measured input (``rigid-1dof-measured``, ``flexible-1dof-measured``) one
period ``[t_k, t_k + delta]`` (impedance for ``T_i = (1 - n) delta``, then admittance for
``T_a = n delta``; time ``s = tau - t_k``) maps the state as (3.88), (5.140)::

    X_i(t_k + delta) = A_dis X_i(t_k) + G u
        + S_ia E_a S_ai  int_0^T_i  expm(A_i (T_i - s)) B_i F(s) ds
        + S_ia           int_T_i^delta expm(A_a (delta - s)) B_a F(s) ds
        + S_ia E_a K_ai F(T_i)

with ``E_a = expm(A_a T_a)`` and ``G = S_ia E_a B_ai`` (= ``B_dis``).  The desired
response is ``X_des(t_k + delta) = A_d X(t_k) + int_0^delta expm(A_des (delta - s)) B_des
F(s) ds`` (3.86), (5.137).  By linearity the least-squares reset
``u = argmin |W (X_des - X_i)(t_k + delta)|`` splits into a homogeneous part
``u_h = K_h X_i(t_k)`` (the Moore-Penrose gain, (3.93), (5.125)) and a forced part (3.101),
(5.151)::

    u_p = int_0^delta F_p(s) F(s) ds + H_p F(T_i)

with ``P = pinv(W G) W`` and the kernels derived here from the one-period map::

    F_p(s) = P [expm(A_des (delta - s)) B_des - S_ia E_a S_ai expm(A_i (T_i - s)) B_i]
             for s in [0, T_i)                                           (5.152)
    F_p(s) = P [expm(A_des (delta - s)) B_des - S_ia expm(A_a (delta - s)) B_a]
             for s in [T_i, delta]                                       (5.153), (3.99)
    H_p    = -P S_ia E_a K_ai                                            (5.154), (3.100)

Checks against the thesis (it writes ``expm(A (t_k + delta)) expm(-A tau)``, the same at
``t_k = 0``):

* (5.153), (5.154), (3.100) agree with the derivation.
* (3.99) prints only the admittance-phase form for the whole period: the impedance-phase
  term ``S_ia E_a S_ai expm(A_i (T_i - s)) B_i`` of (3.97) is missing from it.
* (5.152) carries an extra ``- P S_ia E_a B_ai K_h expm(-A_i s) B_i``: it belongs to the
  form ``u_h = K_h expm(-A_i T_i) X_i(t_k + T_i)`` of (3.94)/(6.16) (``u_h`` computed from
  the state at the switch, which holds the forced response of the impedance phase).  This
  module uses ``u_h = K_h X_i(t_k)`` by default (``homogeneous="start"``) and the thesis
  form with ``homogeneous="switch"`` (then ``K_h`` is needed).

``desired``: ``rigid-1dof-measured`` has ``A_des, B_des`` (3.86), ``W = I``.  For
``flexible-1dof-measured``: ``"passive"`` (``A_des_passive``, ``B_des`` (5.137),
``W = I``); ``"rigid"`` (the rigid desired impedance on the link states, ``A_des_rigid_block``,
``B = [0, 1/M_theta]``, ``W = C`` (5.105)); ``"combined"`` (``gamma`` times passive plus
``1 - gamma`` times rigid, as (5.111) does for ``K_h``).

Online (causal) implementation.  The integral over the admittance phase needs future
forces (the thesis says so after (6.17)).  :func:`discrete_weights` returns a weight vector
``w`` over the force samples ``F_j = F(j dt)`` so that ``u_p = w . F``; with
``span="impedance"`` only the samples of the impedance phase ``j = 0..T_i/dt`` are used
and the admittance-phase force is predicted as held at ``F(T_i)`` (the idea of (6.19)),
which is exact for a force constant over the admittance phase; ``span="period"`` uses all
samples (offline, for analysis).  The weights are exact integrals of the kernel against the
zero-order hold (``"zoh"``) or linear interpolation (``"foh"``) of the samples, computed
with block matrix exponentials.  :func:`constant_kpa` is the constant-force limit
(6.19)-(6.20): ``K_pa = int_0^delta F_p(s) ds + H_p``, so that ``u_p = K_pa F`` for a
constant force.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.linalg

from hybrid_opt.design.context import DesignError
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.loop import Loop
from symbolic.models import check_model_id

__all__ = ["MEASURED_MODELS", "ResetKernels", "reset_kernels", "u_p_continuous",
           "discrete_weights", "constant_kpa", "online_reset", "period_response",
           "desired_response", "homogeneous_gain"]

#: measured-force model -> (default desired, allowed desired behaviours)
MEASURED_MODELS: dict[str, tuple[str, tuple[str, ...]]] = {
    "rigid-1dof-measured": ("rigid", ("rigid",)),
    "flexible-1dof-measured": ("passive", ("passive", "rigid", "combined")),
}
#: the homogeneous-gain model used for K_h of each measured model (k_e = 0: same A_i, A_a)
GAIN_MODEL = {"rigid-1dof-measured": "rigid-1dof-pd", "flexible-1dof-measured": "flexible-1dof-pd"}


@dataclass(frozen=True)
class _Term:
    """``c expm(A (T - s)) b`` on ``s in [lo, hi]`` (one piece of the kernel ``F_p``)."""

    c: np.ndarray  # (1, k)
    A: np.ndarray  # (k, k)
    b: np.ndarray  # (k, 1)
    T: float
    lo: float
    hi: float

    def value(self, s: float) -> float:
        return float((self.c @ scipy.linalg.expm(self.A * (self.T - s)) @ self.b)[0, 0])


@dataclass(frozen=True)
class ResetKernels:
    """Kernels of the forced reset (5.151)-(5.154) at one ``(delta, n)``.

    Attributes
    ----------
    model, desired : str
        Measured model id and desired behaviour.
    delta, n : float
        Period and admittance fraction; ``T_i = (1 - n) delta`` is the switch time.
    gamma : float or None
        Weight of the passive part for ``desired="combined"``.
    homogeneous : str
        ``"start"`` (``u_h = K_h X_i(t_k)``) or ``"switch"`` (the thesis form (5.152)).
    H_p : float
        Gain on ``F(T_i)`` (5.154).
    G : numpy.ndarray
        ``B_dis = S_ia E_a B_ai`` (3.47).
    P : numpy.ndarray
        ``1 x nx`` row ``pinv(W G) W`` (a weighted sum over the combined parts).
    params : dict
        Model parameter values.
    """

    model: str
    desired: str
    delta: float
    n: float
    gamma: float | None
    homogeneous: str
    H_p: float
    G: np.ndarray
    P: np.ndarray
    params: dict
    terms: tuple[_Term, ...]
    matrices: dict
    parts: tuple[tuple[str, float, np.ndarray, np.ndarray, np.ndarray], ...]

    @property
    def T_i(self) -> float:
        """Switch time ``(1 - n) delta`` within the period."""
        return (1.0 - self.n) * self.delta

    def F_p(self, s: float) -> float:
        """The kernel ``F_p(s)`` at ``s = tau - t_k`` in ``[0, delta]`` (5.152), (5.153)."""
        if not 0.0 <= s <= self.delta:
            raise DesignError(f"F_p is defined on [0, delta] = [0, {self.delta:g}], got {s:g}")
        total = 0.0
        for t in self.terms:
            if (t.lo <= s < t.hi) or (s == t.hi == self.delta and t.lo < t.hi):
                total += t.value(s)
        return total


def _weights_of(model: str, desired: str, gamma: float | None, n: float) -> list[tuple[str, float]]:
    if desired != "combined":
        return [(desired, 1.0)]
    g = (1.0 - n) ** 2 if gamma is None else float(gamma)
    if not (math.isfinite(g) and 0.0 <= g <= 1.0):
        raise DesignError(f"gamma must lie in [0, 1] (5.111), got {g:g}")
    return [(d, w) for d, w in (("passive", g), ("rigid", 1.0 - g)) if w > 0]


def _resolve(model: str, desired: str | None, preset: str | None,
             params: dict) -> tuple[str, dict, dict]:
    check_model_id(model)
    if model not in MEASURED_MODELS:
        raise DesignError(f"the measured-force reset is defined for {', '.join(MEASURED_MODELS)}"
                          f" (F_ext a measured input); not for {model}")
    default, allowed = MEASURED_MODELS[model]
    desired = default if desired is None else desired
    if desired not in allowed:
        raise DesignError(f"desired={desired!r} is not defined for {model}; choose "
                          f"{' or '.join(allowed)}")
    for name in ("n", "delta", "desired", "gamma"):
        if name in params:
            raise DesignError(f"{name} is an argument of its own, not a model parameter")
    lp = Loop.resolve(model, preset, dict(params))
    return desired, lp.mf.matrices(lp.p0), {k: float(v) for k, v in lp.values.items()}


def reset_kernels(model: str = "flexible-1dof-measured", *, delta: float, n: float,
                  desired: str | None = None, gamma: float | None = None,
                  homogeneous: str = "start", K_h=None, preset: str | None = None,
                  **params) -> ResetKernels:
    """The kernels ``F_p``, ``H_p`` of the forced reset (3.99)-(3.101), (5.151)-(5.154).

    Parameters
    ----------
    model : {"flexible-1dof-measured", "rigid-1dof-measured"}
        Measured-force model.
    delta, n : float
        Period (s, > 0) and admittance fraction in ``(0, 1]`` (at ``n = 0`` the reset input
        has no effect, ``G = 0``).
    desired : str, optional
        See the module docstring; None is the model's default.
    gamma : float, optional
        Passive weight for ``"combined"``; default ``(1 - n)^2`` (6.21).
    homogeneous : {"start", "switch"}
        Where ``u_h`` takes the state: ``K_h X_i(t_k)`` (3.93) or
        ``K_h expm(-A_i T_i) X_i(t_k + T_i)`` (3.94), (6.16), which adds the last term of
        (5.152) and needs ``K_h``.
    K_h : array_like, optional
        Homogeneous gain (``1 x nx``), only for ``homogeneous="switch"``.
    preset : str, optional
        Parameter preset (``"5.58"``, ``"6.5"``, ...).
    **params
        Parameter overrides.

    Returns
    -------
    ResetKernels
    """
    validate_inputs(delta=delta, n=n)
    if float(n) <= 0.0:
        raise DesignError("n must be > 0 for the measured reset: at n = 0 B_dis = S_ia B_ai "
                          "= 0 and u_p has no effect (3.47)")
    if homogeneous not in ("start", "switch"):
        raise DesignError(f"homogeneous must be 'start' or 'switch', got {homogeneous!r}")
    if (homogeneous == "switch") != (K_h is not None):
        raise DesignError("K_h is needed for (and only for) homogeneous='switch' (5.152)")
    if gamma is not None and desired != "combined":
        raise DesignError("gamma is only used with desired='combined' (5.111)")
    desired, M, vals = _resolve(model, desired, preset, params)
    delta, n = float(delta), float(n)
    ti, ta = (1.0 - n) * delta, n * delta
    Ea = scipy.linalg.expm(M["A_a"] * ta)
    G = M["S_ia"] @ Ea @ M["B_ai"]  # (3.47)
    nx = G.shape[0]
    P = np.zeros((1, nx))
    terms: list[_Term] = []
    parts = []
    split = _weights_of(model, desired, gamma, n)
    for part, weight in split:
        if part == "rigid" and model == "flexible-1dof-measured":
            W = M["C"]  # (5.105)
            A_r = M["A_des_rigid_block"]
            b_r = np.array([[0.0], [1.0 / vals["M_theta"]]])  # rigid desired impedance (5.4)
        else:
            W = np.eye(nx)
            A_r = M["A_des_passive"] if part == "passive" else M["A_des"]
            b_r = M["B_des"]
        WG = W @ G
        if float(np.abs(WG).max()) <= 1e-14 * max(1.0, float(np.abs(W).max())):
            raise DesignError(f"W B_dis = 0 at n = {n:g}: the reset input cannot act")
        Pw = np.linalg.pinv(WG)  # 1 x rows(W)
        P += weight * (Pw @ W)
        terms.append(_Term(weight * Pw, A_r, b_r, delta, 0.0, delta))
        parts.append((part, weight, W, A_r, b_r))
    Ma = M["S_ia"] @ Ea @ M["S_ai"]
    terms.append(_Term(-(P @ Ma), M["A_i"], M["B_i"], ti, 0.0, ti))  # (5.152)
    terms.append(_Term(-(P @ M["S_ia"]), M["A_a"], M["B_a"], delta, ti, delta))  # (5.153)
    if homogeneous == "switch":
        kh = np.asarray(K_h, dtype=float).reshape(1, -1)
        if kh.shape[1] != nx or not np.all(np.isfinite(kh)):
            raise DesignError(f"K_h must be {nx} finite numbers")
        # u_h = K_h X(0) + K_h int_0^T_i expm(-A_i s) B_i F ds: subtract P G K_h (...) (5.152)
        terms.append(_Term(-(P @ G) @ kh @ scipy.linalg.expm(-M["A_i"] * ti), M["A_i"],
                           M["B_i"], ti, 0.0, ti))
    H_p = float(-(P @ M["S_ia"] @ Ea @ M["K_ai"])[0, 0])  # (5.154)
    g = None
    if desired == "combined":
        g = dict(split).get("passive", 0.0)
    return ResetKernels(model=model, desired=desired, delta=delta, n=n, gamma=g,
                        homogeneous=homogeneous, H_p=H_p, G=G.reshape(-1), P=P, params=vals,
                        terms=tuple(terms), matrices=M, parts=tuple(parts))


def homogeneous_gain(kern: ResetKernels) -> np.ndarray:
    """``K_h`` of ``u_h = K_h X_i(t_k)`` from the same one-period map (3.58), (5.96), (5.109),
    (5.111): ``sum_parts weight pinv(W G) (W A_d - W A_dis)``, ``1 x nx``."""
    M = kern.matrices
    ti, ta = kern.T_i, kern.n * kern.delta
    A_dis = M["S_ia"] @ scipy.linalg.expm(M["A_a"] * ta) @ M["S_ai"] @ scipy.linalg.expm(
        M["A_i"] * ti)  # (2.28)
    K = np.zeros((1, A_dis.shape[0]))
    for _, weight, W, A_r, _ in kern.parts:
        WAd = scipy.linalg.expm(A_r * kern.delta)
        if W.shape[0] < W.shape[1]:
            WAd = WAd @ W  # (5.102): W A_d = [A_d1 0]
        K += weight * (np.linalg.pinv(W @ kern.G.reshape(-1, 1)) @ (WAd - W @ A_dis))
    return K


def _pieces(kern: ResetKernels, lo: float, hi: float) -> Iterator[tuple[_Term, float, float]]:
    """Terms of ``F_p`` restricted to ``[lo, hi]``."""
    for t in kern.terms:
        a, b = max(lo, t.lo), min(hi, t.hi)
        if b > a:
            yield t, a, b


def u_p_continuous(kern: ResetKernels, force: Callable[[float], float]) -> float:
    """``u_p = int_0^delta F_p(s) F(s) ds + H_p F(T_i)`` (3.101), (5.151), by adaptive
    quadrature on each smooth piece of the kernel (``force`` of ``s = tau - t_k``).

    Parameters
    ----------
    kern : ResetKernels
        The kernels of the design point (:func:`reset_kernels`).
    force : callable
        The measured force ``F(s)`` over the period, ``s`` in ``[0, delta]``.
    """
    total = kern.H_p * float(force(kern.T_i))
    for t, a, b in _pieces(kern, 0.0, kern.delta):
        val, _ = scipy.integrate.quad(lambda s, t=t: t.value(s) * float(force(s)), a, b,
                                      epsabs=0.0, epsrel=1e-11, limit=200)
        total += val
    return total


def _moments(A: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``expm(A h)``, ``int_0^h expm(A r) dr b`` and ``int_0^h expm(A r) r dr b / h``."""
    k = A.shape[0]
    Mb = np.zeros((k + 2, k + 2))
    Mb[:k, :k] = A
    Mb[:k, k:k + 1] = b
    Mb[k, k + 1] = 1.0
    E = scipy.linalg.expm(Mb * h)
    g0 = E[:k, k:k + 1]
    g2 = E[:k, k + 1:k + 2]  # int_0^h expm(A r) (h - r) dr b
    return E[:k, :k], g0, (h * g0 - g2) / h


def _samples(length: float, dt: float, what: str) -> int:
    m = length / dt
    k = int(round(m))
    if abs(m - k) > 1e-9 * max(1.0, m):
        raise DesignError(f"{what} = {length:g} s is not a whole number of samples of "
                          f"dt = {dt:g} s")
    return k


def discrete_weights(kern: ResetKernels, dt: float, *, hold: str = "zoh",
                     span: str = "impedance") -> np.ndarray:
    """Weights ``w`` with ``u_p = w . [F(0), F(dt), ...]`` from sampled forces.

    Parameters
    ----------
    kern : ResetKernels
        Kernels at ``(delta, n)``.
    dt : float
        Sample time; ``T_i`` and ``delta`` must be whole multiples of it.
    hold : {"zoh", "foh"}
        Reconstruction of the force between samples: held (``F = F_j`` on
        ``[j dt, (j+1) dt)``) or linearly interpolated.  The integrals of the kernel against
        it are exact (block ``expm``).
    span : {"impedance", "period"}
        ``"impedance"``: samples ``j = 0..T_i/dt`` (known at the switch; causal), the force
        over the admittance phase predicted as ``F(T_i)`` (6.19); ``"period"``: samples
        ``j = 0..delta/dt`` (offline).

    Returns
    -------
    numpy.ndarray
        ``w`` (the ``H_p`` of (5.154) is included in the entry of ``F(T_i)``).
    """
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise DesignError(f"dt must be a finite number > 0, got {dt!r}")
    if hold not in ("zoh", "foh"):
        raise DesignError(f"hold must be 'zoh' or 'foh', got {hold!r}")
    if span not in ("impedance", "period"):
        raise DesignError(f"span must be 'impedance' or 'period', got {span!r}")
    ni = _samples(kern.T_i, dt, "T_i = (1 - n) delta")
    nt = _samples(kern.delta, dt, "delta")
    w = np.zeros(nt + 1)
    w[ni] += kern.H_p
    for t in kern.terms:
        j0, j1 = int(round(t.lo / dt)), int(round(t.hi / dt))
        if j1 <= j0:
            continue
        E, g0, g1 = _moments(t.A, t.b, dt)
        # interval [j dt, (j+1) dt]: expm(A (T - s)) = expm(A (T - (j+1) dt)) expm(A r),
        # r = (j+1) dt - s in [0, dt]; r / dt is the weight of the left sample (foh)
        left = t.c @ scipy.linalg.expm(t.A * (t.T - j1 * dt))
        for j in range(j1 - 1, j0 - 1, -1):
            i0 = float((left @ g0)[0, 0])
            if hold == "zoh":
                w[j] += i0
            else:
                i1 = float((left @ g1)[0, 0])
                w[j] += i1
                w[j + 1] += i0 - i1
            left = left @ E
    if span == "period":
        return w
    out = w[:ni + 1].copy()
    out[ni] += float(w[ni + 1:].sum())  # held force over the admittance phase (6.19)
    return out


def constant_kpa(kern: ResetKernels) -> float:
    """The constant-force limit (6.19)-(6.20): ``K_pa = int_0^delta F_p(s) ds + H_p``.

    For ``F_ext`` constant over the period ``u_p = K_pa F_ext``; the integral is evaluated
    exactly (block ``expm``) on each piece of the kernel.
    """
    total = kern.H_p
    for t, a, b in _pieces(kern, 0.0, kern.delta):
        _, g0, _ = _moments(t.A, t.b, b - a)
        total += float((t.c @ scipy.linalg.expm(t.A * (t.T - b)) @ g0)[0, 0])
    return total


def online_reset(K_h: np.ndarray, weights: np.ndarray, x_start: np.ndarray,
                 forces: np.ndarray) -> tuple[float, float]:
    """What a controller computes at the switch: ``(u_h, u_p) = (K_h X_i(t_k), w . F)``.

    The naive numpy form of the generated C function (:mod:`hybrid_opt.export.reset_c`).

    Parameters
    ----------
    K_h : numpy.ndarray
        The homogeneous gain.
    weights : numpy.ndarray
        Quadrature weights of the force samples.
    x_start : numpy.ndarray
        ``X_i(t_k)``.
    forces : numpy.ndarray
        The force samples of the period.
    """
    uh = float(np.dot(np.ravel(K_h), np.ravel(x_start)))
    up = float(np.dot(np.ravel(weights), np.ravel(forces)))
    return uh, up


def _chain(A: np.ndarray, B: np.ndarray, q: int) -> np.ndarray:
    """``[[A, B e_1^T], [0, shift]]``: the force ``F`` and its derivatives as states."""
    k = A.shape[0]
    Z = np.zeros((k + q, k + q))
    Z[:k, :k] = A
    Z[:k, k] = np.ravel(B)
    for j in range(q - 1):
        Z[k + j, k + j + 1] = 1.0
    return Z


def period_response(kern: ResetKernels, x0, u: float, force_poly) -> np.ndarray:
    """``X_i(t_k + delta)`` under the reset ``edot_d = u`` and a polynomial force, by
    ``expm`` of an augmented system (3.88), (5.140): an independent path, the force being the
    first state of a chain of integrators, ``F(s) = sum_k c_k s^k / k!``.

    Parameters
    ----------
    kern : ResetKernels
        Supplies the model matrices and ``(delta, n)``.
    x0 : array_like
        ``X_i(t_k)``.
    u : float
        Reset input ``edot_d`` applied at ``t_k + T_i``.
    force_poly : sequence of float
        ``(c_0, c_1, ...)``: value, slope, ... of ``F`` at ``s = 0``.
    """
    M = kern.matrices
    c = np.asarray(force_poly, dtype=float).ravel()
    q = c.size
    nx, na = M["A_i"].shape[0], M["A_a"].shape[0]
    z = scipy.linalg.expm(_chain(M["A_i"], M["B_i"], q) * kern.T_i) @ np.concatenate(
        [np.ravel(x0), c])
    xs, fc = z[:nx], z[nx:]
    xa = M["S_ai"] @ xs + M["B_ai"].ravel() * u + M["K_ai"].ravel() * fc[0]
    za = scipy.linalg.expm(_chain(M["A_a"], M["B_a"], q) * (kern.n * kern.delta)) @ \
        np.concatenate([xa, fc])
    return M["S_ia"] @ za[:na]


def desired_response(kern: ResetKernels, x0, force_poly) -> list[tuple[float, np.ndarray,
                                                                        np.ndarray]]:
    """Per desired part ``(weight, W, W X_des(t_k + delta))`` (3.86), (5.137), (5.102) for
    the polynomial force of :func:`period_response` (augmented ``expm``).

    Parameters
    ----------
    kern : ResetKernels
        The kernels of the design point.
    x0 : array_like
        ``X_i(t_k)``.
    force_poly : array_like
        Coefficients of the polynomial force over the period.
    """
    c = np.asarray(force_poly, dtype=float).ravel()
    out = []
    for _, weight, W, A_r, b_r in kern.parts:
        k = A_r.shape[0]
        start = np.ravel(x0)[:k] if W.shape[0] < W.shape[1] else np.ravel(x0)
        z = scipy.linalg.expm(_chain(A_r, b_r, c.size) * kern.delta) @ np.concatenate(
            [start, c])
        out.append((weight, W, z[:k]))
    return out
