"""SymPy -> CasADi bridge: a model's derived matrices as one CasADi function of its parameters.

The closed-loop matrices of a 1-DOF model (``get_derived(model_id).matrices``: ``A_i``,
``A_a``, ``S_ai``, ``S_ia``, ``B_ai`` ... as SymPy matrices in the parameter symbols) are
translated by a memoised walk over the expression tree (``Add``, ``Mul``, ``Pow``,
``Symbol``, integer/rational/float numbers, ``sin``, ``cos``, ``sqrt``, ``exp``) into
``SX``.  Anything else (``Piecewise``, an unknown function, ...) raises
:class:`BridgeError`; nothing is ``lambdify``-ed or ``eval``-ed.

The resulting :class:`casadi.Function` has one input ``p`` (the parameter vector, in the
order of ``spec.params``) and one output per matrix.  It is cached on disk
(:func:`hybrid_opt.runtime.cache.cache_dir` ``("bridge")``), keyed by a SHA-256 of the ``str()`` of
the matrices and of this module's source, written atomically; an entry that cannot be
deserialized, or does not have the expected inputs and outputs, is rebuilt.

N-DOF models (``rigid-ndof-linear``, ``rigid-ndof-nonlinear``, whose parameters are N x N
matrices) are handled by :func:`ndof_model_function`: the float matrices of
:func:`symbolic.numeric.numeric_model` at ``k_e = 0`` and ``k_e = I`` give an affine
function of a scalar stiffness ``k_e`` (``k_e I``), whose linearity is checked at a third
value.
"""

from __future__ import annotations

import functools
import inspect
import sys
from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp

from hybrid_opt.runtime.cache import atomic_write_text, cache_dir, key
from symbolic.errors import HybridOptError
from symbolic.models import NDOF, get_derived
from symbolic.numeric import numeric_model, resolve

__all__ = [
    "BridgeError",
    "ModelFunction",
    "sympy_to_casadi",
    "model_function",
    "ndof_model_function",
]


class BridgeError(HybridOptError):
    """A SymPy expression the bridge cannot translate, or an N-DOF model it cannot map."""


@dataclass(frozen=True, eq=False)
class ModelFunction:
    """A model's matrices as a CasADi function of a parameter vector.

    Attributes
    ----------
    model_id : str
        Model id (docs/architecture.rst, Conventions).
    fun : casadi.Function
        ``fun(p) -> (M_1, ..., M_k)``; ``p`` is a column of ``len(param_names)`` floats.
    param_names : tuple of str
        Order of ``p`` (``spec.params`` for 1-DOF models, ``("k_e",)`` for N-DOF ones).
    matrix_names : tuple of str
        Names of the outputs (``A_i``, ``A_a``, ``S_ai``, ``S_ia``, ...).
    shapes : dict
        Matrix name -> shape.
    """

    model_id: str
    fun: ca.Function
    param_names: tuple[str, ...]
    matrix_names: tuple[str, ...]
    shapes: dict[str, tuple[int, int]]

    def has(self, name: str) -> bool:
        """True if the model has the matrix ``name``."""
        return name in self.matrix_names

    def call(self, p) -> dict:
        """The matrices at a (symbolic or numeric) parameter vector, by name."""
        out = self.fun(p)
        out = out if isinstance(out, list | tuple) else [out]
        return dict(zip(self.matrix_names, out, strict=True))

    def matrices(self, p: np.ndarray) -> dict[str, np.ndarray]:
        """The matrices as floats at the parameter vector ``p``."""
        out = self.fun(ca.DM(np.asarray(p, dtype=float).reshape(-1, 1)))
        out = out if isinstance(out, list | tuple) else [out]
        return {n: np.array(v, dtype=float) for n, v in zip(self.matrix_names, out, strict=True)}


_FUNCS = {sp.sin: ca.sin, sp.cos: ca.cos, sp.exp: ca.exp}


def sympy_to_casadi(expr: sp.Basic, symbols: dict[sp.Symbol, ca.SX],
                    memo: dict[sp.Basic, ca.SX] | None = None) -> ca.SX:
    """Translate a SymPy expression into CasADi ``SX`` by a memoised tree walk.

    Parameters
    ----------
    expr : sympy.Basic
        Expression built from ``Add``, ``Mul``, ``Pow``, symbols, numbers, ``sin``,
        ``cos``, ``exp`` and ``sqrt`` (a ``Pow`` with exponent 1/2).
    symbols : dict
        SymPy symbol -> CasADi ``SX`` scalar.
    memo : dict, optional
        Shared memo (sub-expression -> ``SX``) so that common sub-trees of several
        expressions are translated once.

    Returns
    -------
    casadi.SX
        Scalar expression.

    Raises
    ------
    BridgeError
        On a symbol not in ``symbols`` or any node type not listed above.
    """
    memo = {} if memo is None else memo

    def walk(e: sp.Basic) -> ca.SX:
        hit = memo.get(e)
        if hit is not None:
            return hit
        if e.is_Symbol:
            if e not in symbols:
                raise BridgeError(f"free symbol {e} is not a model parameter")
            out = symbols[e]
        elif e.is_Integer or e.is_Rational or e.is_Float:
            out = ca.SX(float(e))
        elif isinstance(e, sp.NumberSymbol):
            out = ca.SX(float(e))
        elif e.is_Add:
            args = [walk(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = out + a
        elif e.is_Mul:
            args = [walk(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = out * a
        elif e.is_Pow:
            base, ex = e.args
            b = walk(base)
            if ex == sp.Rational(1, 2):
                out = ca.sqrt(b)
            elif ex == sp.Rational(-1, 2):
                out = 1 / ca.sqrt(b)
            elif ex == -1:
                out = 1 / b
            elif ex.is_Integer and int(ex) < 0:
                out = 1 / b ** float(-int(ex))
            elif ex.is_number:
                out = b ** float(ex)
            else:
                out = b ** walk(ex)
        elif isinstance(e, sp.Function) and e.func in _FUNCS:
            if len(e.args) != 1:
                raise BridgeError(f"{e.func} with {len(e.args)} arguments")
            out = _FUNCS[e.func](walk(e.args[0]))
        else:
            raise BridgeError(
                f"cannot translate {type(e).__name__} ({str(e)[:60]}) to CasADi; supported: "
                "Add, Mul, Pow, Symbol, numbers, sin, cos, exp, sqrt"
            )
        memo[e] = out
        return out

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 20000))
    try:
        return walk(sp.sympify(expr))
    finally:
        sys.setrecursionlimit(limit)


def _build(model_id: str, params: list, mats: dict[str, sp.Matrix]) -> ca.Function:
    p = ca.SX.sym("p", len(params))
    symbols = {prm.symbol: p[i] for i, prm in enumerate(params)}
    memo: dict[sp.Basic, ca.SX] = {}
    outs = []
    for m in mats.values():
        rows, cols = m.shape
        M = ca.SX.zeros(rows, cols)
        for i in range(rows):
            for j in range(cols):
                if m[i, j] != 0:
                    M[i, j] = sympy_to_casadi(m[i, j], symbols, memo)
        outs.append(M)
    name = "mats_" + model_id.replace("-", "_")
    return ca.Function(name, [p], outs, ["p"], list(mats))


def _source() -> str:
    try:
        return inspect.getsource(sys.modules[__name__])
    except (OSError, TypeError):
        return __file__


@functools.cache
def model_function(model_id: str) -> ModelFunction:
    """The derived matrices of a 1-DOF model as a (disk-cached) CasADi function.

    Parameters
    ----------
    model_id : str
        A 1-DOF model id (everything but ``rigid-ndof-*``).

    Returns
    -------
    ModelFunction
        ``fun(p)`` with ``p`` in the order of ``spec.params``.

    Raises
    ------
    BridgeError
        For N-DOF models (use :func:`ndof_model_function`) or untranslatable matrices.
    """
    if model_id in NDOF:
        raise BridgeError(f"{model_id} has matrix parameters; use ndof_model_function")
    derived = get_derived(model_id)
    params = list(derived.spec.params)
    if any(p.is_matrix for p in params):
        raise BridgeError(f"{model_id} has matrix parameters")
    mats = derived.matrices
    names = tuple(mats)
    shapes = {k: tuple(v.shape) for k, v in mats.items()}
    text_id = "\n".join(f"{k}={v!s}" for k, v in mats.items())
    digest = key(model_id, text_id, ",".join(p.name for p in params), _source(), ca.__version__)
    fun = None
    path = None
    try:
        path = cache_dir("bridge") / f"{model_id}-{digest[:24]}.casadi"
    except (OSError, ValueError):
        path = None
    if path is not None and path.is_file():
        try:
            cand = ca.Function.deserialize(path.read_text(encoding="utf-8"))
            if (cand.n_in() == 1 and cand.name_out() == list(names)
                    and cand.size1_in(0) == len(params)):
                fun = cand
        except (RuntimeError, OSError, UnicodeDecodeError, ValueError):
            fun = None  # corrupt entry: rebuilt below
    if fun is None:
        fun = _build(model_id, params, mats)
        if path is not None:
            try:
                atomic_write_text(path, fun.serialize())
            except OSError:
                pass
    return ModelFunction(model_id, fun, tuple(p.name for p in params), names, shapes)


def ndof_model_function(model_id: str, *, preset: str | None = None,
                        overrides: dict[str, object] | None = None,
                        dof: int | None = None) -> tuple[ModelFunction, dict[str, object]]:
    """An N-DOF model's matrices as an affine CasADi function of a scalar stiffness.

    The environment stiffness is ``k_e I`` (a scalar multiple of the identity); every other
    parameter is fixed at its resolved value.  The matrices of
    :func:`symbolic.numeric.numeric_model` at ``k_e = 0`` and ``k_e = 1`` define
    ``M(k_e) = M(0) + k_e (M(1) - M(0))``; the result is checked against ``k_e = 1e4``.

    Parameters
    ----------
    model_id : str
        ``rigid-ndof-linear`` or ``rigid-ndof-nonlinear``.
    preset, overrides, dof
        As for :func:`symbolic.numeric.numeric_model`; a ``k_e`` override is ignored
        (``k_e`` becomes the function's input).

    Returns
    -------
    (ModelFunction, dict)
        The function (parameter vector ``(k_e,)``) and the resolved parameter values.

    Raises
    ------
    BridgeError
        If the matrices are not affine in ``k_e``.
    """
    ov = {k: v for k, v in (overrides or {}).items() if k != "k_e"}
    mats = {}
    values = None
    for s in (0.0, 1.0, 1e4):
        values, derived, m = numeric_model(model_id, preset=preset, overrides={**ov, "k_e": s},
                                           dof=dof)
        mats[s] = m
    base, one, big = mats[0.0], mats[1.0], mats[1e4]
    slope = {k: one[k] - base[k] for k in base}
    for k in base:
        pred = base[k] + 1e4 * slope[k]
        scale = max(np.abs(big[k]).max(), 1.0)
        if np.abs(pred - big[k]).max() > 1e-9 * scale:
            raise BridgeError(f"{model_id}: {k} is not affine in k_e; cannot map it")
    ke = ca.SX.sym("p", 1)
    outs = [ca.DM(base[k]) + ke[0] * ca.DM(slope[k]) for k in base]
    fun = ca.Function("mats_" + model_id.replace("-", "_"), [ke], outs, ["p"], list(base))
    mf = ModelFunction(model_id, fun, ("k_e",), tuple(base),
                       {k: v.shape for k, v in base.items()})
    assert values is not None
    spec_values = dict(values)
    spec_values.pop("k_e", None)
    return mf, spec_values


def resolved_vector(model_id: str, preset: str | None,
                    overrides: dict[str, object] | None) -> tuple[np.ndarray, dict[str, float]]:
    """Parameter vector (order of :func:`model_function`) and values of a 1-DOF model."""
    spec = get_derived(model_id).spec
    values = resolve(spec, preset, overrides)
    return np.array([float(values[p.name]) for p in spec.params]), values
