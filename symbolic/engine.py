"""The derivation engine: from a :class:`~symbolic.model.ModelSpec` to closed-loop matrices.

Nothing here knows any particular model. For each mode the engine

1. substitutes the control law into the plant's equations of motion and solves
   them for the accelerations (a linear solve),
2. writes the time derivative of every state of that mode (``d/dt e = xdot``,
   ``d/dt edot = xddot`` ...) along the mode's flow, and re-expresses it in the
   mode's states,
3. takes Jacobians: ``A = d Xdot / d X`` and ``B = d Xdot / d F_ext`` — and checks
   that ``Xdot - A X - B F_ext`` vanishes identically (for nonlinear plants the
   matrices are the linearisation about the equilibrium instead, and the check is
   that the equilibrium is one),

and at the impedance -> admittance switch it solves the continuity conditions
(control force, and its time derivative where asked) for the reference states that
are not left free, giving ``S_ai``, ``B_ai`` and ``K_ai``; ``S_ia`` keeps the
states the impedance mode has.
"""

from __future__ import annotations

import hashlib
import inspect
from dataclasses import replace

import sympy as sp

from .errors import HybridOptError
from .model import DerivedModel, Law, ModelSpec


class DerivationError(HybridOptError):
    """A model declaration that does not determine its closed loop."""


#: expressions larger than this are left unnormalised (multivariate gcds get slow)
TIDY_LIMIT = 150


def tidy(expr: sp.Expr) -> sp.Expr:
    """Normalise a rational expression with ``cancel`` where that is cheap."""
    return sp.cancel(expr) if sp.count_ops(expr) <= TIDY_LIMIT else expr


def is_zero(expr: sp.Expr, *, trials: int = 3, seed: int = 20261213) -> bool:
    """Exact identity test of a rational expression by evaluation at random rationals.

    Every free symbol and every function application (``M_11(q)``, ``sin(q)``,
    ``qbar_l(theta)``) is replaced by a random rational and the expression evaluated
    in exact arithmetic; a nonzero value proves ``expr != 0`` as a rational function
    of those generators, and ``trials`` zeros make a nonzero one vanishingly unlikely
    (Schwartz-Zippel). Identities that need trigonometry count as nonzero here.

    Parameters
    ----------
    expr : sympy.Expr
        The expression to test.
    trials : int
        Number of random evaluation points.
    seed : int
        Seed of the random rationals (the test is deterministic).
    """
    import random

    expr = sp.sympify(expr)
    if expr == 0:
        return True
    funcs = expr.atoms(sp.Function)
    if sp.count_ops(expr) <= TIDY_LIMIT and not funcs:
        return sp.cancel(expr) == 0
    rng = random.Random(seed)
    gens = sorted(expr.atoms(sp.Symbol), key=str)
    apps = sorted(funcs, key=str)
    for _ in range(trials):
        f_vals = {a: sp.Rational(rng.randint(1, 997), rng.randint(1, 991)) for a in apps}
        s_vals = {g: sp.Rational(rng.randint(1, 997), rng.randint(1, 991)) for g in gens}
        value = expr.xreplace(f_vals).xreplace(s_vals)
        if value.has(sp.zoo, sp.nan, sp.oo):
            continue
        if value != 0:
            return False
    return True


def _linear_solve(
    eqs: list[sp.Expr], unknowns: list[sp.Symbol], *, normalise: bool = False
) -> dict[sp.Symbol, sp.Expr]:
    """Solve equations that are linear in ``unknowns`` (coefficients may be anything)."""
    mat, rhs = sp.linear_eq_to_matrix([sp.expand(e) for e in eqs], unknowns)
    if mat.shape[0] != mat.shape[1]:
        raise DerivationError(f"{len(eqs)} equations for {len(unknowns)} unknowns {unknowns}")
    sol = mat.LUsolve(rhs)
    fix = sp.cancel if normalise else tidy
    return {u: fix(s) for u, s in zip(unknowns, sol, strict=True)}


def _signals(spec: ModelSpec) -> list[sp.Symbol]:
    sig = [c.pos for c in spec.coords] + [c.vel for c in spec.coords]
    sig += [c.pos for c in spec.reference.coords] + [c.vel for c in spec.reference.coords]
    return sig + list(spec.integrators) + list(spec.exogenous)


def _environment(spec: ModelSpec) -> dict[sp.Symbol, sp.Expr]:
    if spec.environment is None:
        return {}
    env = spec.environment if isinstance(spec.environment, list) else [spec.environment]
    return dict(zip(spec.f_ext, env, strict=True))


def signal_expr(spec: ModelSpec, expr: sp.Expr) -> sp.Expr:
    """An expression with the auxiliary signals and the environment substituted.

    Parameters
    ----------
    spec : ModelSpec
        The model (its auxiliary signals and environment).
    expr : sympy.Expr
        An expression in the model's signals.
    """
    return sp.sympify(expr).xreplace(spec.aux).xreplace(_environment(spec))


def accelerations(spec: ModelSpec, law: Law) -> dict[sp.Symbol, sp.Expr]:
    """Plant accelerations under ``law``: the EOM with the law substituted, solved.

    Parameters
    ----------
    spec : ModelSpec
        The model (its equations of motion).
    law : Law
        The control law substituted for the input.
    """
    ctrl = {u: signal_expr(spec, e) for u, e in zip(spec.control, law.expr, strict=True)}
    eqs = [signal_expr(spec, eq).xreplace(ctrl) for eq in spec.eom]
    eqs = [signal_expr(spec, eq) for eq in eqs]
    return _linear_solve(eqs, [c.acc for c in spec.coords], normalise=True)


def driven_coords(spec: ModelSpec) -> list:
    """The coordinates whose acceleration the control input enters (one per input)."""
    eqs = [signal_expr(spec, eq) for eq in spec.eom]
    mat, rhs = sp.linear_eq_to_matrix([sp.expand(e) for e in eqs], [c.acc for c in spec.coords])
    sol = mat.LUsolve(rhs)
    out = [c for c, a in zip(spec.coords, sol, strict=True) if a.has(*spec.control)]
    if len(out) != len(spec.control):
        raise DerivationError(f"{spec.id}: {len(spec.control)} inputs drive {len(out)} coordinates")
    return out


def rates(spec: ModelSpec, law: Law, *, with_reference: bool) -> dict[sp.Symbol, sp.Expr]:
    """Time derivative of every signal along the flow of ``law``.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    law : Law
        The control law of the mode.
    with_reference : bool
        Also the reference's rates (admittance: the reference ODE (2.10)).
    """
    acc = accelerations(spec, law)
    out: dict[sp.Symbol, sp.Expr] = {}
    for c in spec.coords:
        out[c.pos] = c.vel
        out[c.vel] = acc[c.acc]
    if with_reference:
        for c, a in zip(spec.reference.coords, spec.reference.accel, strict=True):
            out[c.pos] = c.vel
            out[c.vel] = signal_expr(spec, a)
        for z, rate in spec.integrators.items():
            out[z] = signal_expr(spec, rate)
    for s, r in spec.exogenous.items():
        out[s] = signal_expr(spec, r)
    return out


def _name_derivatives(expr):
    """Replace partial derivatives of undefined functions by named functions.

    ``Derivative(f(a, b), a)`` and ``Subs(Derivative(f(x1, x2), x1), (x1, x2), (a, b))``
    both become ``df_d1(a, b)`` (by argument position), so that the partials of
    M(q), C(q, qdot) ... are ordinary functions of the signals and a change of
    variables to the states (``q = r + e``) stays valid, whichever path produced them.
    """

    def first_partial(f, j: int, args):
        return sp.Function(f"d{f.func}_d{j + 1}")(*args)

    def rename_derivative(d: sp.Derivative):
        out = d.expr
        if not isinstance(out, sp.core.function.AppliedUndef):
            return d
        for v, k in d.variable_count:
            if v not in out.args or out.args.count(v) != 1:
                return d
            for _ in range(k):
                out = first_partial(out, out.args.index(v), out.args)
        return out

    def rename_subs(sub: sp.Subs):
        inner = rename_derivative(sub.expr) if isinstance(sub.expr, sp.Derivative) else sub.expr
        return inner.xreplace(dict(zip(sub.variables, sub.point, strict=True)))

    expr = expr.replace(lambda a: isinstance(a, sp.Subs), rename_subs)
    return expr.replace(lambda a: isinstance(a, sp.Derivative), rename_derivative)


def jacobian(f: sp.Matrix, xs: list) -> sp.Matrix:
    """Jacobian with partials of undefined functions named (see :func:`_name_derivatives`).

    Parameters
    ----------
    f : sympy.Matrix
        Column of expressions.
    xs : list
        The variables.
    """
    return _name_derivatives(f.jacobian(xs))


def time_derivative(expr: sp.Expr, rate: dict[sp.Symbol, sp.Expr]) -> sp.Expr:
    """d/dt of a signal expression along a flow (chain rule over the signals).

    Parameters
    ----------
    expr : sympy.Expr
        A signal expression.
    rate : dict
        Signal -> its time derivative (:func:`rates`).
    """
    total = sp.Integer(0)
    for s, r in rate.items():
        d = sp.diff(expr, s)
        if d != 0:
            total += d * r
    return _name_derivatives(total)


def inverse_state_map(
    spec: ModelSpec, states: list[tuple[sp.Symbol, sp.Expr]]
) -> dict[sp.Symbol, sp.Expr]:
    """Signals in terms of a mode's states (solving the state definitions).

    Parameters
    ----------
    spec : ModelSpec
        The model.
    states : list of (sympy.Symbol, sympy.Expr)
        A mode's states and their definitions in the signals.
    """
    defs = [sp.expand(d) for _, d in states]
    unknowns = [s for s in _signals(spec) if s not in spec.exogenous]
    unknowns = [s for s in unknowns if any(d.has(s) for d in defs)]
    return _linear_solve([x - d for (x, _), d in zip(states, defs, strict=True)], unknowns)


def mode_matrices(
    spec: ModelSpec, law: Law, states: list[tuple[sp.Symbol, sp.Expr]], *, admittance: bool
) -> tuple[sp.Matrix, sp.Matrix | None, bool]:
    """(A, B, exact) of one mode: ``Xdot = A X + B F_ext``.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    law : Law
        The mode's control law.
    states : list of (sympy.Symbol, sympy.Expr)
        The mode's states and their definitions.
    admittance : bool
        Whether the reference ODE belongs to the mode.
    """
    rate = rates(spec, law, with_reference=admittance or law.carries_reference)
    inv = inverse_state_map(spec, states)
    xs = [x for x, _ in states]
    xdot = []
    for _, d in states:
        expr = time_derivative(sp.sympify(d), rate)
        xdot.append(expr.xreplace(inv))
    xdot = sp.Matrix(xdot)
    leftover = (xdot.free_symbols & set(_signals(spec))) - set(spec.exogenous)
    if leftover:
        raise DerivationError(
            f"{spec.id}: the {law.name} flow depends on {sorted(map(str, leftover))}, "
            "which the state vector does not hold"
        )
    return _linearise(spec, xdot, xs, list(spec.f_ext) if spec.measured else [])


def _at_origin(spec: ModelSpec, expr, zero: dict) -> sp.Basic:
    out = expr.xreplace(zero)
    for pattern, value in spec.linearise.items():
        out = out.replace(pattern, value) if callable(value) else out.xreplace({pattern: value})
    return out


def _linearise(spec: ModelSpec, f: sp.Matrix, xs: list, inputs: list):
    zero = {s: 0 for s in list(xs) + list(inputs)}
    a = sp.Matrix(_at_origin(spec, jacobian(f, xs), zero)).applyfunc(tidy)
    b = sp.Matrix(_at_origin(spec, jacobian(f, inputs), zero)).applyfunc(tidy) if inputs else None
    f0 = sp.Matrix(_at_origin(spec, f, zero))
    if not all(_vanishes(v) for v in f0):
        raise DerivationError(f"{spec.id}: the origin of the error states is not an equilibrium")
    lin = a * sp.Matrix(xs) + (b * sp.Matrix(inputs) if inputs else sp.zeros(len(xs), 1))
    exact = all(is_zero(r) for r in f - lin)
    return a, b, exact


def _vanishes(expr: sp.Expr) -> bool:
    """Zero, allowing trigonometric identities (the LWR gravity) before the exact test."""
    if expr.has(sp.sin, sp.cos):
        return sp.simplify(expr) == 0
    return is_zero(expr)


def reset_maps(spec: ModelSpec) -> tuple[dict[str, sp.Matrix], bool]:
    """S_ai (and B_ai, K_ai) from the continuity conditions; S_ia by keeping states."""
    xi = [x for x, _ in spec.states_i]
    xa = [x for x, _ in spec.states_a]
    ref = {c.pos for c in spec.reference.coords} | {c.vel for c in spec.reference.coords}
    ref |= set(spec.integrators)
    reset_states = [x for x, d in spec.states_a if sp.sympify(d).free_symbols & ref]
    free = list(spec.reset.free)
    cleared = {x: sp.Integer(0) for x in spec.reset.zero}
    unknown = [x for x in reset_states if x not in free and x not in cleared]
    inv_i = inverse_state_map(spec, spec.states_i)
    inv_a = inverse_state_map(spec, spec.states_a)
    # Continuity of the control input is imposed as continuity of the accelerations it
    # drives: at a fixed plant state the EOM is an invertible affine map between the two,
    # so the conditions are the same, and M(q)-like factors stay out of the algebra.
    driven = driven_coords(spec)
    acc_i = accelerations(spec, spec.impedance)
    acc_a = accelerations(spec, spec.admittance)
    conds: list[sp.Expr] = []
    if "force" in spec.reset.conditions:
        conds += [acc_a[c.acc].xreplace(inv_a).xreplace(cleared) - acc_i[c.acc].xreplace(inv_i)
                  for c in driven]
    if "force_rate" in spec.reset.conditions:
        est = spec.estimates  # the reset is the controller's computation: its model
        rate_i = {k: v.xreplace(est) for k, v in
                  rates(spec, spec.impedance, with_reference=False).items()}
        rate_a = {k: v.xreplace(est) for k, v in
                  rates(spec, spec.admittance, with_reference=True).items()}
        for c in driven:
            da = time_derivative(acc_a[c.acc].xreplace(est), rate_a).xreplace(inv_a)
            da = da.xreplace(cleared)
            di = time_derivative(acc_i[c.acc].xreplace(est), rate_i).xreplace(inv_i)
            conds.append(da - di)
    inputs = list(spec.f_ext) if spec.measured else []
    cond = sp.Matrix(conds)
    plant = [x for x in xi if x not in reset_states]
    zero = {s: 0 for s in plant + reset_states + inputs}
    c_z = sp.Matrix(_at_origin(spec, jacobian(cond, unknown), zero))
    rest = plant + free + inputs
    c_r = sp.Matrix(_at_origin(spec, jacobian(cond, rest), zero))
    c0 = sp.Matrix(_at_origin(spec, cond, zero))
    if not all(_vanishes(v) for v in c0):
        raise DerivationError(f"{spec.id}: the continuity conditions do not hold at the origin")
    if c_z.shape[0] != c_z.shape[1]:
        raise DerivationError(
            f"{spec.id}: {c_z.shape[0]} continuity conditions for {len(unknown)} reset states"
        )
    sol = (-c_z.LUsolve(c_r * sp.Matrix(rest))).applyfunc(tidy)
    values = dict(zip(unknown, sol, strict=True)) | cleared
    # exact where the solved reset satisfies the full (unlinearised) conditions
    exact = all(is_zero(c) for c in cond.xreplace(values))
    post = sp.Matrix([values.get(x, x) for x in xa])
    out = {"S_ai": post.jacobian(xi).applyfunc(tidy)}
    if free:
        out["B_ai"] = post.jacobian(free).applyfunc(tidy)
    if inputs:
        out["K_ai"] = post.jacobian(inputs).applyfunc(tidy)
    missing = [x for x in xi if x not in xa]
    if missing:
        raise DerivationError(f"{spec.id}: admittance states lack {missing} for S_ia")
    out["S_ia"] = sp.Matrix([[1 if xj == x else 0 for xj in xa] for x in xi])
    return out, exact


def spec_digest(spec: ModelSpec) -> str:
    """A hash of what produces a derivation: the engine's source and the declaration."""
    parts = [inspect.getsource(inspect.getmodule(derive))]
    parts += [inspect.getsource(fn) for fn in spec.extras.values()]
    parts.append(repr((spec.id, spec.dof, spec.convex, spec.reset)))
    for group in (spec.eom, spec.impedance.expr, spec.admittance.expr, spec.reference.accel):
        parts.append(repr([str(e) for e in group]))
    parts.append(repr([(str(x), str(d)) for x, d in spec.states_i + spec.states_a]))
    parts.append(repr(sorted((str(k), str(v)) for k, v in spec.aux.items())))
    parts.append(str(spec.environment))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def derive(spec: ModelSpec) -> DerivedModel:
    """Derive every closed-loop matrix and reset map of ``spec``."""
    if spec.convex:
        return _derive_convex(spec)
    a_i, b_i, ex_i = mode_matrices(spec, spec.impedance, spec.states_i, admittance=False)
    a_a, b_a, ex_a = mode_matrices(spec, spec.admittance, spec.states_a, admittance=True)
    mats: dict[str, sp.Matrix] = {"A_i": a_i, "A_a": a_a}
    if spec.measured:
        mats["B_i"], mats["B_a"] = b_i, b_a
    resets, ex_r = reset_maps(spec)
    mats.update(resets)
    derived = DerivedModel(
        spec=spec,
        states={"impedance": [x for x, _ in spec.states_i],
                "admittance": [x for x, _ in spec.states_a]},
        matrices=mats,
        exact=ex_i and ex_a and ex_r,
        digest=spec_digest(spec),
    )
    for fn in spec.extras.values():
        mats.update(fn(derived))
    return derived


def _derive_convex(spec: ModelSpec) -> DerivedModel:
    """One LTI system: the 'impedance' law of a convex spec is n F_a + (1 - n) F_i (3.20)."""
    a, _, exact = mode_matrices(spec, spec.impedance, spec.states_a, admittance=True)
    derived = DerivedModel(
        spec=spec,
        states={"convex": [x for x, _ in spec.states_a]},
        matrices={"A": a},
        exact=exact,
        digest=spec_digest(spec),
    )
    for fn in spec.extras.values():
        derived.matrices.update(fn(derived))
    return derived


def ideal_matrices(
    spec: ModelSpec, eom: sp.Expr, states: list[tuple[sp.Symbol, sp.Expr]]
) -> tuple[sp.Matrix, sp.Matrix | None]:
    """A_des (and B_des) of a desired impedance written as an uncontrolled 1-coordinate EOM.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    eom : sympy.Expr
        The desired impedance, ``expr = 0`` in one coordinate.
    states : list of (sympy.Symbol, sympy.Expr)
        Its states and their definitions.
    """
    coord = spec.coords[0]
    ideal = replace(
        spec,
        coords=[coord],
        eom=[eom],
        control=[],
        aux={},
        impedance=Law("desired impedance", []),
        exogenous={},
        linearise={},
    )
    a, b, _ = mode_matrices(ideal, ideal.impedance, states, admittance=False)
    return a, b
