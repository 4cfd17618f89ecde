"""Plain C99 of a CasADi ``SX`` function: one ``static`` function, straight-line code.

:func:`emit_function` walks the function's algorithm (``Function.instruction_*``, the same
sequence the CasADi virtual machine and its code generator execute) and writes each
instruction as one C statement on a local work array, so the C computes the very
operations, in the very order, of the function it comes from: the exported controller is
the simulator's step, not a transcription of it.  No CasADi runtime, no allocation, no
global state; the only library calls are the elementary functions the expression itself
uses (:attr:`Emitted.libm`: ``sqrt``, ``exp``, ``sin`` ... where the model needs them).
Inputs may be read from ``static const`` arrays (the baked parameters): the C compiler
folds everything that depends on them alone.
``fmin``/``fmax``/``sign`` become comparisons (they differ from C's ``fmin`` only on NaN).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from hybrid_opt.design.context import DesignError

__all__ = ["Emitted", "emit_function", "c_double", "CEmitError"]


class CEmitError(DesignError):
    """An operation the plain-C emitter does not translate."""


_BINARY = {ca.OP_ADD: "{0} + {1}", ca.OP_SUB: "{0} - {1}", ca.OP_MUL: "{0} * {1}",
           ca.OP_DIV: "{0} / {1}", ca.OP_LT: "{0} < {1}", ca.OP_LE: "{0} <= {1}",
           ca.OP_EQ: "{0} == {1}", ca.OP_NE: "{0} != {1}", ca.OP_AND: "{0} && {1}",
           ca.OP_OR: "{0} || {1}", ca.OP_IF_ELSE_ZERO: "{0} ? {1} : 0.0",
           ca.OP_FMIN: "{0} < {1} ? {0} : {1}", ca.OP_FMAX: "{0} > {1} ? {0} : {1}"}
_UNARY = {ca.OP_ASSIGN: "{0}", ca.OP_NEG: "-{0}", ca.OP_SQ: "{0} * {0}",
          ca.OP_TWICE: "2.0 * {0}", ca.OP_INV: "1.0 / {0}", ca.OP_NOT: "!{0}",
          ca.OP_SIGN: "{0} < 0.0 ? -1.0 : ({0} > 0.0 ? 1.0 : {0})",
          ca.OP_FABS: "{0} < 0.0 ? -{0} : {0}"}
#: elementary functions: C name (one argument, or two for pow/atan2/fmod/copysign)
_LIBM1 = {ca.OP_SQRT: "sqrt", ca.OP_EXP: "exp", ca.OP_LOG: "log", ca.OP_SIN: "sin",
          ca.OP_COS: "cos", ca.OP_TAN: "tan", ca.OP_ASIN: "asin", ca.OP_ACOS: "acos",
          ca.OP_ATAN: "atan", ca.OP_SINH: "sinh", ca.OP_COSH: "cosh", ca.OP_TANH: "tanh",
          ca.OP_FLOOR: "floor", ca.OP_CEIL: "ceil"}
_LIBM2 = {ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_ATAN2: "atan2", ca.OP_FMOD: "fmod",
          ca.OP_COPYSIGN: "copysign"}


def c_double(x: float) -> str:
    """A C double literal that reads back exactly (``repr``), or ``INFINITY``/``NAN``."""
    v = float(x)
    if np.isnan(v):
        return "NAN"
    if np.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    text = repr(v)
    return text if ("." in text or "e" in text) else text + ".0"


@dataclass(frozen=True)
class Emitted:
    """C of one function: ``code`` (a ``static void`` definition), the elementary functions
    it calls (``libm``), the constant arrays it reads (``constants``) and its operation
    count before the C compiler's constant folding (``operations``)."""

    code: str
    libm: frozenset[str]
    constants: frozenset[str]
    operations: int


def emit_function(fun: ca.Function, cname: str, args: list[str], results: list[str], *,
                  constants: dict[int, str] | None = None, doc: str = "") -> Emitted:
    """``static void cname(const double* args..., double* results...)`` of an SX function.

    Each instruction becomes one ``const double`` of its own (single assignment), so the C
    compiler folds whatever depends on constants only, with IEEE arithmetic, exactly as
    the run-time evaluation would round it (CasADi's own symbolic folding reassociates,
    ``(x * 3) / 3 -> x``, and would change the last digits).

    Parameters
    ----------
    fun : casadi.Function
        An ``SX`` function with dense inputs and outputs.
    cname : str
        C name of the function.
    args, results : list of str
        C parameter names of the inputs (``const double*``) and outputs (``double*``);
        an input listed in ``constants`` gets no parameter (its name is unused).
    constants : dict, optional
        Input index -> name of a ``static const double`` array the code reads instead.
    doc : str
        A comment line above the function.

    Raises
    ------
    CEmitError
        A non-``SX`` function, sparse inputs or outputs, or an operation without C here.
    """
    constants = dict(constants or {})
    if not fun.is_a("SXFunction"):
        raise CEmitError(f"{fun.name()}: only SX functions are emitted as plain C")
    if len(args) != fun.n_in() or len(results) != fun.n_out():
        raise CEmitError(f"{fun.name()}: {fun.n_in()} inputs / {fun.n_out()} outputs, got "
                         f"{len(args)} / {len(results)} names")
    for i in range(fun.n_in()):
        if not fun.sparsity_in(i).is_dense():
            raise CEmitError(f"{fun.name()}: input {i} is sparse")
    for i in range(fun.n_out()):
        if not fun.sparsity_out(i).is_dense():
            raise CEmitError(f"{fun.name()}: output {i} is sparse")
    lines: list[str] = []
    libm: set[str] = set()
    used: set[int] = set()
    cur: dict[int, str] = {}  # work index -> the variable holding it now
    ops = 0
    for k in range(fun.n_instructions()):
        op = fun.instruction_id(k)
        ins, outs = fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_OUTPUT:
            lines.append(f"{results[outs[0]]}[{outs[1]}] = {cur[ins[0]]};")
            continue
        var = f"v{k}"
        if op == ca.OP_INPUT:
            used.add(ins[0])
            src = constants.get(ins[0], args[ins[0]])
            rhs = f"{src}[{ins[1]}]"
        elif op == ca.OP_CONST:
            rhs = c_double(fun.instruction_constant(k))
        else:
            x = [cur[i] for i in ins]
            if op in _BINARY:
                rhs = _BINARY[op].format(*x)
            elif op in _UNARY:
                rhs = _UNARY[op].format(*x)
            elif op in _LIBM1:
                libm.add(_LIBM1[op])
                rhs = f"{_LIBM1[op]}({x[0]})"
            elif op in _LIBM2:
                libm.add(_LIBM2[op])
                rhs = f"{_LIBM2[op]}({x[0]}, {x[1]})"
            else:
                raise CEmitError(f"{fun.name()}: CasADi operation {op} has no plain-C form "
                                 "here")
            ops += 1
        lines.append(f"const double {var} = {rhs};")
        cur[outs[0]] = var
    params = [f"const double* {a}" for i, a in enumerate(args) if i not in constants]
    params += [f"double* {r}" for r in results]
    body = "\n".join("  " + ln for ln in lines)
    unused = "".join(f"  (void){a};\n" for i, a in enumerate(args)
                     if i not in used and i not in constants)
    head = f"/* {doc} */\n" if doc else ""
    code = f"{head}static void {cname}({', '.join(params)}) {{\n{unused}{body}\n}}\n"
    return Emitted(code=code, libm=frozenset(libm),
                   constants=frozenset(constants[i] for i in used if i in constants),
                   operations=ops)
