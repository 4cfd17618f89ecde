"""Fast batched evaluation of one-period maps: mapped, compiled CasADi fed by numpy buffers.

Two kernels per model, both built once per process (and compiled to C once per machine by
:func:`hybrid_opt.runtime.codegen.compiled`, with a VM fallback):

* ``point``: ``(p, delta, n) -> r`` per point, mapped over chunks of :data:`CHUNK` points;
  ``r`` is the spectral radius (closed form for 2 x 2 maps), ``(rho, estimate, vec(A_dis))``
  for 4 x 4 maps (:func:`hybrid_opt.numerics.spectral.rho4` in the kernel, presented as rho by
  :class:`RhoChecked`, which falls back to ``numpy.linalg.eigvals`` where the estimate
  fails), or ``vec(A_dis)``.
* ``grid``: on a uniform, increasing n grid ``n_j = n_0 + j dn`` (j < N) one k_e column
  costs four exponentials, ``e^{A_a n_0 delta}``, ``e^{A_a dn delta}``,
  ``e^{A_i (1 - n_{N-1}) delta}``, ``e^{A_i dn delta}``, and repeated products
  ``V_{j+1} = e^{A_a dn delta} V_j`` (``V_0 = e^{A_a n_0 delta} S_ai``) and
  ``W_j = W_{j+1} e^{A_i dn delta}``; then ``A_dis_j = S_ia V_j W_j`` (2.28).
  Every product advances time forward, so nothing is inverted.
"""

from __future__ import annotations

import functools
import warnings

import casadi as ca
import numpy as np

from hybrid_opt.continuous.period_map import closed_form_rho2, period_function
from hybrid_opt.models.bridge import ModelFunction
from hybrid_opt.numerics.expm import expm
from hybrid_opt.numerics.spectral import rho4, rho4_numpy
from hybrid_opt.runtime.codegen import NoCompilerWarning, compiled

#: relative error estimate below which the in-kernel 4 x 4 spectral radius is used as is
RHO4_TOL = 1e-13

CHUNK = 256
GRID_KCHUNK = 4


class Buffered:
    """A CasADi function evaluated through fixed numpy buffers (``Function.buffer``)."""

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self.args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self.res = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        self._dense = all(fun.sparsity_in(i).is_dense() for i in range(fun.n_in())) and all(
            fun.sparsity_out(i).is_dense() for i in range(fun.n_out()))
        try:
            buf, trig = fun.buffer()
            for i, a in enumerate(self.args):
                buf.set_arg(i, memoryview(a).cast("B"))
            for i, r in enumerate(self.res):
                buf.set_res(i, memoryview(r).cast("B"))
            self._buf, self._trig = buf, trig
        except (RuntimeError, NotImplementedError, TypeError):
            self._buf = self._trig = None

    def __call__(self) -> list[np.ndarray]:
        if self._trig is not None and self._dense:
            self._trig()
            return self.res
        out = self.fun(*[ca.DM(a) for a in self._shaped_args()])
        out = out if isinstance(out, list | tuple) else [out]
        for r, o in zip(self.res, out, strict=True):
            r[:] = np.array(ca.densify(o), dtype=float).ravel(order="F")
        return self.res

    def _shaped_args(self):
        return [a.reshape(self.fun.size1_in(i), self.fun.size2_in(i), order="F")
                for i, a in enumerate(self.args)]


def _compile(fun: ca.Function, compile_c: bool) -> ca.Function:
    if not compile_c:
        return fun
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NoCompilerWarning)
        out = compiled(fun)
    for w in caught:  # re-emit once per kernel, attributed to the caller
        warnings.warn(str(w.message), NoCompilerWarning, stacklevel=3)
    return out


def _named(F: ca.Function, name: str) -> ca.Function:
    """``F`` (a serial map) re-wrapped under ``name``; its C code is a loop over the kernel."""
    ins = F.mx_in()
    return ca.Function(name, ins, F.call(ins))


class RhoChecked:
    """A kernel returning ``(rho, estimate, vec(A))`` per point, presented as ``rho`` only.

    Where the relative error estimate of the in-kernel ``rho``
    (:func:`hybrid_opt.numerics.spectral.rho4`)
    is not below :data:`RHO4_TOL` (or is not finite) rho is recomputed from ``A`` by
    ``numpy.linalg.eigvals``.  Same interface as :class:`Buffered` (``args``, call).
    """

    def __init__(self, inner: Buffered, k: int) -> None:
        self.inner, self.k = inner, k
        self.fun = inner.fun
        self.args = inner.args
        self.res = [np.zeros(inner.res[0].size // (2 + k * k))]
        self.fallbacks = 0

    def __call__(self) -> list[np.ndarray]:
        raw = self.inner()[0].reshape(2 + self.k * self.k, -1, order="F")
        out = self.res[0]
        out[:] = raw[0]
        bad = ~(raw[1] <= RHO4_TOL)
        if bad.any():
            out[bad] = rho_from_vec(raw[2:, bad], self.k, fast=False)
            self.fallbacks += int(bad.sum())
        return self.res


def _rho_or_vec(A: ca.SX) -> ca.SX:
    if A.shape == (2, 2):
        return closed_form_rho2(A[0, 0], A[0, 1], A[1, 0], A[1, 1])
    return ca.vec(A)


@functools.lru_cache(maxsize=1)
def _rho4_fun() -> ca.Function:
    """SX ``vec(A) -> (rho, estimate, vec(A))`` for 4 x 4 ``A`` (:func:`spectral.rho4`)."""
    v = ca.SX.sym("v", 16)
    rho, est = rho4(ca.reshape(v, 4, 4))
    return ca.Function("rho4", [v], [ca.vertcat(rho, est, v)])


def _with_rho4(f: ca.Function, cols: int) -> ca.Function:
    """``f`` (outputs ``vec(A_j)`` as 16 x cols) followed by :func:`_rho4_fun` per column.

    An MX wrapper, so the generated C calls one copy of the rho4 code in a loop.
    """
    if f.size1_out(0) != 16:
        return f
    ins = f.mx_in()
    out = _rho4_fun().map(cols, "serial")(f.call(ins)[0])
    return ca.Function(f.name(), ins, [out])


def _wrap(buf: Buffered, rows: int) -> tuple[Buffered | RhoChecked, int]:
    if rows == 18:
        return RhoChecked(buf, 4), 1
    return buf, rows


@functools.lru_cache(maxsize=32)
def point_kernel(mf: ModelFunction, compile_c: bool = True) -> tuple[Buffered, int]:
    """Mapped ``(p, delta, n) -> rho or vec(A_dis)`` over :data:`CHUNK` points.

    Parameters
    ----------
    mf : ModelFunction
        The model's CasADi matrices (:mod:`hybrid_opt.models.bridge`).
    compile_c : bool
        Compile the mapped function to C (:func:`hybrid_opt.runtime.codegen.compiled`).

    Returns
    -------
    (Buffered, int)
        The buffered function and the output size per point (1 for 2 x 2 maps).
    """
    per = period_function(mf)
    p = ca.SX.sym("p", per.size1_in(0))
    d = ca.SX.sym("d")
    n = ca.SX.sym("n")
    A_dis, _ = per(p, d, n)
    out = _rho_or_vec(A_dis)
    f = ca.Function(per.name() + "_pt", [p, d, n], [out])
    F = _with_rho4(f.map(CHUNK, "serial"), CHUNK)
    F = _named(F, per.name() + f"_pt{CHUNK}")
    return _wrap(Buffered(_compile(F, compile_c)), F.size1_out(0))


def lti_kernel(mf: ModelFunction) -> ca.Function:
    """``p -> vec(A)`` of the convex model (3.23), mapped over :data:`CHUNK` points (VM)."""
    return _lti(mf)


@functools.lru_cache(maxsize=8)
def _lti(mf: ModelFunction) -> Buffered:
    p = ca.SX.sym("p", mf.fun.size1_in(0))
    A = mf.call(p)["A"]
    f = ca.Function("lti_" + mf.model_id.replace("-", "_"), [p], [ca.vec(A)])
    return Buffered(_named(f.map(CHUNK, "serial"), f.name() + f"_{CHUNK}"))


@functools.lru_cache(maxsize=32)
def grid_kernel(mf: ModelFunction, N: int, compile_c: bool = True) -> tuple[Buffered, int]:
    """Mapped ``(p, delta, n0, dn) -> rho_j or vec(A_dis_j)``, j < N, over GRID_KCHUNK columns.

    Parameters
    ----------
    mf : ModelFunction
        The model's CasADi matrices.
    N : int
        Number of uniformly spaced n values per column, ``n0 + j dn``.
    compile_c : bool
        Compile the mapped function to C.

    Returns
    -------
    (Buffered, int)
        The buffered function and the output rows per n value (1 for 2 x 2 maps).
    """
    p = ca.SX.sym("p", mf.fun.size1_in(0))
    d, n0, dn = ca.SX.sym("d"), ca.SX.sym("n0"), ca.SX.sym("dn")
    M = mf.call(p)
    Ha = expm(M["A_a"] * (dn * d))
    Hi = expm(M["A_i"] * (dn * d))
    V = expm(M["A_a"] * (n0 * d)) @ M["S_ai"]
    W = [None] * N
    W[N - 1] = expm(M["A_i"] * ((1 - (n0 + (N - 1) * dn)) * d))
    for j in range(N - 2, -1, -1):
        W[j] = W[j + 1] @ Hi
    outs = []
    for j in range(N):
        if j:
            V = Ha @ V
        outs.append(_rho_or_vec(M["S_ia"] @ V @ W[j]))
    per = ca.horzcat(*outs)
    name = "grid_" + mf.model_id.replace("-", "_") + f"_{N}"
    f = _with_rho4(ca.Function(name, [p, d, n0, dn], [per]), N)
    F = f.map(GRID_KCHUNK, "serial")
    F = _named(F, name + f"_k{GRID_KCHUNK}")
    return _wrap(Buffered(_compile(F, compile_c)), f.size1_out(0))


def rho_from_vec(vecs: np.ndarray, k: int, fast: bool = True) -> np.ndarray:
    """Spectral radii of matrices given as columns of ``vec(A)`` (column-major), batched.

    For ``k = 4`` (and ``fast``) :func:`hybrid_opt.numerics.spectral.rho4_numpy` is used where its
    error estimate is below :data:`RHO4_TOL`, ``numpy.linalg.eigvals`` elsewhere.  A matrix
    with a non-finite entry (the period map overflowed) has ``rho = inf``.

    Parameters
    ----------
    vecs : numpy.ndarray
        ``k^2 x M``: one column-major ``vec(A)`` per column.
    k : int
        Matrix size.
    fast : bool
        Use the closed-form quartic path for ``k = 4``.
    """
    mats = vecs.T.reshape(-1, k, k).transpose(0, 2, 1)
    finite = np.isfinite(mats).all(axis=(1, 2))
    if not finite.all():  # the map overflowed (a huge delta * growth rate): rho is inf
        rho = np.full(mats.shape[0], np.inf)
        if finite.any():
            rho[finite] = rho_from_vec(vecs[:, finite], k, fast)
        return rho
    if k == 4 and fast and mats.shape[0]:
        rho, est = rho4_numpy(mats)
        bad = ~(est <= RHO4_TOL)
        if bad.any():
            rho[bad] = np.abs(np.linalg.eigvals(mats[bad])).max(axis=1)
        return rho
    return np.abs(np.linalg.eigvals(mats)).max(axis=1)
