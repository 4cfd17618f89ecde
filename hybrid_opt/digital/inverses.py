"""Implicit functions of the models, evaluated by a fixed number of Newton steps in CasADi.

The bridge (:func:`hybrid_opt.models.bridge.sympy_to_casadi`) translates elementary functions
only. The lwr-joint's static link estimate ``qbar_l(theta) = h_l^-1(theta)`` (6.8)-(6.10)
is an inverse function; :func:`convert` replaces each application by a placeholder,
translates the rest, and substitutes the placeholder by Newton's iteration on
``h_l(s) - theta = 0`` started at ``s = theta`` (``h_l'`` is close to 1 since
``K_m >> g_0 + K_theta``, so a few steps reach machine precision).
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import sympy as sp

from hybrid_opt.models.bridge import sympy_to_casadi
from symbolic.models.lwr import h_l, qbar_l

#: function class -> the function it inverts (a SymPy callable of one argument)
INVERSES: dict[type, Callable[[sp.Expr], sp.Expr]] = {qbar_l: h_l}
NEWTON_STEPS = 8


def _newton_inverse(forward: Callable[[sp.Expr], sp.Expr], arg: ca.SX,
                    symbols: dict[sp.Symbol, ca.SX]) -> ca.SX:
    """``s`` with ``forward(s) = arg``, by ``NEWTON_STEPS`` Newton steps from ``s = arg``."""
    s_sym = sp.Dummy("s", real=True)
    f = forward(s_sym)
    s_ca = ca.SX.sym("s")
    table = dict(symbols) | {s_sym: s_ca}
    f_ca = sympy_to_casadi(f, table)
    df_ca = sympy_to_casadi(sp.diff(f, s_sym), table)
    update = s_ca - (f_ca - arg) / df_ca
    s = arg
    for _ in range(NEWTON_STEPS):
        s = ca.substitute(update, s_ca, s)
    return s


def convert(exprs: list[sp.Expr], symbols: dict[sp.Symbol, ca.SX]) -> list[ca.SX]:
    """Translate expressions to CasADi, implicit functions included (see module doc).

    Parameters
    ----------
    exprs : list of sympy.Expr
        The expressions (may hold the implicit functions of the module doc).
    symbols : dict
        SymPy symbol -> CasADi symbol.
    """
    apps: dict[sp.Basic, sp.Dummy] = {}
    for e in exprs:
        for a in sp.sympify(e).atoms(sp.Function):
            if type(a) in INVERSES and a not in apps:
                apps[a] = sp.Dummy(f"inv{len(apps)}", real=True)
    holders = {d: ca.SX.sym(str(d)) for d in apps.values()}
    table = dict(symbols) | holders
    memo: dict = {}
    out = [sympy_to_casadi(sp.sympify(e).xreplace(apps), table, memo) for e in exprs]
    if not apps:
        return out
    values = []
    for a in apps:
        arg = sympy_to_casadi(a.args[0], dict(symbols))
        values.append(_newton_inverse(INVERSES[type(a)], arg, symbols))
    keys = ca.vertcat(*[holders[d] for d in apps.values()])
    vals = ca.vertcat(*values)
    return [ca.substitute(o, keys, vals) for o in out]
