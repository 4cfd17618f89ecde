"""Batched one-period maps and spectral radii of a matrix-route model over (n, k_e) grids.

For a :class:`hybrid_opt.matrix_route.KeFamily` (matrices affine in the stiffness scale
``s``, ``k_e = s E``) the one-period map (2.28), (3.46)

    A_dis = S_ia expm(A_a n delta) S_ai expm(A_i (1 - n) delta)

is evaluated with numpy/scipy on stacks (no derivative is needed; ``scipy.linalg.expm``
takes ``(..., m, m)`` stacks), at a cost of a few ``m^3`` products per point:

* **Rank reduction.** ``S_ai`` has nonzero columns only for the states kept at the switch
  (the plant states, ``c``); the nonzero eigenvalues of ``A_dis`` are those of the
  ``|c| x |c|`` matrix ``expm(A_i (1 - n) delta)[c, :] S_ia expm(A_a n delta) S_ai[:, c]``
  (``eig(XY) = eig(YX)`` up to zeros), so rho needs an eigenvalue problem of half the size
  for the rigid models (``2N`` instead of ``4N``).
* **Uniform n grids.** With ``n_j = n_0 + j dn``, ``expm(A_a n_j delta) S_ai[:, c] =
  expm(A_a dn delta) (expm(A_a n_{j-1} delta) S_ai[:, c])`` and the impedance factor is
  built from the top of the grid down, ``expm(A_i (1 - n_j) delta)[c, :] =
  expm(A_i (1 - n_{j+1}) delta)[c, :] expm(A_i dn delta)``: two exponentials per k_e and
  one thin product per point, all products of contracting-or-bounded maps (no inverse
  exponential).  Other grids and single points take stacked exponentials.

The functions accept ``k_e`` as the scale ``s`` (``k_e = s E``); they do not validate
ranges (the callers in :mod:`hybrid_opt.stability` do).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from hybrid_opt.matrix_route import KeFamily

__all__ = ["kept_columns", "a_dis", "rho_points", "rho_grid", "rho_reduced", "family_function",
           "CHUNK"]

#: k_e values per stack (bounds memory: CHUNK x m x m floats per matrix)
CHUNK = 64


def kept_columns(fam: KeFamily) -> np.ndarray:
    """Columns of ``S_ai`` that are not identically zero (the states kept at the switch)."""
    s = np.abs(fam.base["S_ai"]) + np.abs(fam.slope["S_ai"])
    return np.flatnonzero(s.max(axis=0) > 0)


def _selection_rows(S: np.ndarray) -> np.ndarray | None:
    """Column index per row where ``S`` is a 0/1 selection (one 1 per row), else None."""
    if not (np.all((S == 0) | (S == 1)) and np.all(S.sum(axis=1) == 1)):
        return None
    return np.argmax(S, axis=1)


def _expm(A: np.ndarray) -> np.ndarray:
    return scipy.linalg.expm(A)


def rho_reduced(M: np.ndarray) -> np.ndarray:
    """Spectral radius of each matrix of a stack ``(..., r, r)``."""
    if M.shape[-1] == 1:
        return np.abs(M[..., 0, 0])
    return np.abs(np.linalg.eigvals(M)).max(axis=-1)


def a_dis(fam: KeFamily, delta: float, n: float, s: float) -> tuple[np.ndarray,
                                                                   np.ndarray | None]:
    """``(A_dis, B_dis)`` at one point (2.28), (3.47); ``B_dis`` None without ``B_ai``."""
    m = fam.at(s)
    Ea = _expm(m["A_a"] * (n * delta))
    Ei = _expm(m["A_i"] * ((1.0 - n) * delta))
    A = m["S_ia"] @ Ea @ m["S_ai"] @ Ei
    B = m["S_ia"] @ Ea @ m["B_ai"] if "B_ai" in m else None
    return A, B


def rho_points(fam: KeFamily, delta: float, n: np.ndarray, s: np.ndarray) -> np.ndarray:
    """rho(A_dis) at points ``(n_m, s_m)`` (broadcast), by stacked exponentials."""
    n, s = np.broadcast_arrays(np.asarray(n, dtype=float).ravel(),
                               np.asarray(s, dtype=float).ravel())
    c = kept_columns(fam)
    out = np.empty(n.size)
    for a in range(0, n.size, CHUNK):
        b = min(a + CHUNK, n.size)
        nn, ss = n[a:b, None, None], s[a:b]
        Ea = _expm(fam.stack("A_a", ss) * (nn * delta))
        Ei = _expm(fam.stack("A_i", ss)[:, :, :] * ((1.0 - nn) * delta))
        T = fam.stack("S_ia", ss) @ Ea @ fam.stack("S_ai", ss)[:, :, c]
        out[a:b] = rho_reduced(Ei[:, c, :] @ T)
    return out


def _uniform(n: np.ndarray) -> tuple[float, float] | None:
    if n.size < 3:
        return None
    d = np.diff(n)
    dn = (n[-1] - n[0]) / (n.size - 1)
    if dn <= 0 or not np.allclose(d, dn, rtol=1e-9, atol=1e-14):
        return None
    return float(n[0]), float(dn)


def rho_grid(fam: KeFamily, delta: float, n: np.ndarray, s: np.ndarray) -> np.ndarray:
    """rho(A_dis) on the grid ``n x s``, shape ``(len n, len s)`` (uniform-n fast path)."""
    n = np.asarray(n, dtype=float).ravel()
    s = np.asarray(s, dtype=float).ravel()
    uni = _uniform(n)
    if uni is None:
        nn, ss = np.meshgrid(n, s, indexing="ij")
        return rho_points(fam, delta, nn.ravel(), ss.ravel()).reshape(n.size, s.size)
    n0, dn = uni
    J = n.size
    c = kept_columns(fam)
    rows = None if np.any(fam.slope["S_ia"]) else _selection_rows(fam.base["S_ia"])
    out = np.empty((J, s.size))
    for a in range(0, s.size, CHUNK):
        b = min(a + CHUNK, s.size)
        ss = s[a:b]
        Aa, Ai = fam.stack("A_a", ss), fam.stack("A_i", ss)
        S_ai = fam.stack("S_ai", ss)[:, :, c]
        step_a = _expm(Aa * (dn * delta))
        step_i = _expm(Ai * (dn * delta))
        V = _expm(Aa * (n0 * delta)) @ S_ai  # expm(A_a n_j delta) S_ai[:, c]
        U = _expm(Ai * ((1.0 - n[-1]) * delta))[:, c, :]  # expm(A_i (1 - n_j) delta)[c, :]
        Vs = np.empty((J,) + V.shape)
        Us = np.empty((J,) + U.shape)
        for j in range(J):
            Vs[j] = V
            V = step_a @ V
        for j in range(J - 1, -1, -1):
            Us[j] = U
            U = U @ step_i
        if rows is not None:  # S_ia keeps states: a gather, not a product
            W = Vs if rows.size == Vs.shape[2] and np.all(rows == np.arange(rows.size)) \
                else Vs[:, :, rows, :]
        else:
            W = fam.stack("S_ia", ss)[None] @ Vs
        out[:, a:b] = rho_reduced(Us @ W)
    return out


def family_function(fam: KeFamily):
    """The family as a :class:`hybrid_opt.bridge.ModelFunction` of ``(k_e,)`` (affine DM).

    For code written against model functions (CasADi period maps, designs) at small N;
    the batched functions above are the fast path.
    """
    import casadi as ca

    from hybrid_opt.bridge import ModelFunction

    ke = ca.SX.sym("p", 1)
    names = tuple(fam.base)
    outs = [ca.DM(fam.base[k]) + ke[0] * ca.DM(fam.slope[k]) for k in names]
    fun = ca.Function("mats_" + fam.model_id.replace("-", "_"), [ke], outs, ["p"],
                      list(names))
    return ModelFunction(fam.model_id, fun, ("k_e",), names,
                         {k: v.shape for k, v in fam.base.items()})
