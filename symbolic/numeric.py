"""Numbers for a model: parameter resolution (defaults, presets, overrides, rules) and
the derived matrices evaluated at them.

1-DOF models are derived symbolically once and then evaluated; N-DOF models
(symbolic inverses of N x N matrices swell quickly) are derived with the parameter
values substituted first, in exact rational arithmetic, so both routes are exact
until the final conversion to float.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import sympy as sp

from .engine import derive
from .errors import HybridOptError
from .model import RULES, DerivedModel, ModelSpec, Param
from .models import NDOF, get_derived, get_spec
from .presets import NDOF_ALIASES, get_preset

Value = float | np.ndarray


class ParameterError(HybridOptError):
    """A parameter value that is unknown, not a number, or breaks its rule."""


#: a matrix that must be symmetric may be asymmetric by rounding up to this, relative to its
#: largest entry (``Q diag Q^T`` in floating point); it is then symmetrised
SYMMETRY_RTOL = 1e-12


def _asymmetry(a: np.ndarray) -> float:
    """``max |A - A^T| / max |A|`` (0 for the zero matrix)."""
    scale = float(np.abs(a).max(initial=0.0))
    return 0.0 if scale == 0 else float(np.abs(a - a.T).max()) / scale


def _check_rule(p: Param, value: Value) -> None:
    rule = p.rule
    if p.is_matrix:
        a = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"{p.name} must be finite")
        if rule in ("spd", "psd", "symmetric") and _asymmetry(a) > SYMMETRY_RTOL:
            raise ParameterError(f"{p.name} {RULES[rule]} (it is not symmetric: "
                                 f"max |A - A^T| / max |A| = {_asymmetry(a):.3g} > "
                                 f"{SYMMETRY_RTOL:g})")
        if rule in ("spd", "psd"):
            big = max(1.0, float(np.abs(a).max()))
            # scaled first: (a + a^T) / 2 of entries near 1e308 would overflow
            low = float(np.linalg.eigvalsh((a / big + a.T / big) / 2).min()) * big
            tol = 1e-12 * big  # round-off of a float k k^T
            if (rule == "spd" and low <= 0) or (rule == "psd" and low < -tol):
                raise ParameterError(f"{p.name} {RULES[rule]} (smallest eigenvalue {low:g})")
        return
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{p.name} must be a finite number, got {value}")
    bad = (
        (rule == "positive" and v <= 0)
        or (rule == "nonnegative" and v < 0)
        or (rule == "unit" and not 0 <= v <= 1)
    )
    if bad:
        raise ParameterError(f"{p.name} {RULES[rule]}, got {v:g}")


def _as_value(p: Param, value, dof: int) -> Value:
    if p.is_matrix:
        a = np.asarray(value, dtype=float)
        if a.ndim == 0:
            return float(a) * np.eye(dof)
        if a.ndim == 1 and a.shape == (dof,):
            return np.diag(a)
        if a.shape != (dof, dof):
            raise ParameterError(f"{p.name} must be a scalar, {dof} diagonal values or a "
                                 f"{dof}x{dof} matrix, got shape {a.shape}")
        if (p.rule in ("spd", "psd", "symmetric") and np.all(np.isfinite(a))
                and _asymmetry(a) <= SYMMETRY_RTOL):
            a = a / 2 + a.T / 2  # symmetric to rounding: made exactly symmetric
        return a
    if np.ndim(value) > 0:
        raise ParameterError(f"{p.name} must be one number, got {np.size(value)} values")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{p.name} must be a number, got {value!r}") from None


def resolve(spec: ModelSpec, preset: str | None = None,
            overrides: dict[str, object] | None = None) -> dict[str, Value]:
    """All parameter values of ``spec``: defaults < preset < overrides, then derived ones.

    A derived default (``K_d = 1.4 sqrt(K_p m)`` ...) is computed from the final values
    unless it was given explicitly.

    Parameters
    ----------
    spec : ModelSpec
        The model's declaration (its ``params``).
    preset : str, optional
        A preset (``"2.33"`` ...); its values for parameters ``spec`` lacks are ignored
        (N-DOF aliases mapped first).
    overrides : dict, optional
        Parameter name to value (number, or an N x N matrix / N values for N-DOF ones).

    Returns
    -------
    dict
        Every parameter name to its float (or N x N array) value.

    Raises
    ------
    ParameterError
        An unknown parameter name, a value breaking its rule (``> 0`` ...), or a parameter
        without a value.
    """
    names = [p.name for p in spec.params]
    given: dict[str, object] = {}
    if preset is not None:
        pre = get_preset(preset, spec.id)
        for k, v in pre.values.items():
            k = NDOF_ALIASES.get(k, k) if spec.dof_matrices else k
            if k in names:
                given[k] = v
    for k, v in (overrides or {}).items():
        if k not in names:
            raise ParameterError(
                f"unknown parameter {k!r} for {spec.id}; parameters: {', '.join(names)}"
            )
        given[k] = v
    values: dict[str, Value] = {}
    for p in spec.params:
        if p.name in given:
            values[p.name] = _as_value(p, given[p.name], spec.dof)
        elif p.default is not None:
            values[p.name] = _as_value(p, p.default, spec.dof)
    for p in spec.params:  # the given values first: derived ones are computed from them
        if p.name in values:
            _check_rule(p, values[p.name])
    pending = [p for p in spec.params if p.name not in values]
    for _ in range(len(pending) + 1):
        for p in list(pending):
            try:
                values[p.name] = _as_value(p, p.derived(values), spec.dof)
                pending.remove(p)
            except KeyError:
                continue
    if pending:
        raise ParameterError(f"cannot compute {', '.join(p.name for p in pending)}")
    for p in spec.params:
        _check_rule(p, values[p.name])
    if "K_m" in values and "K_theta" in values and spec.dof_matrices:
        low = float(np.linalg.eigvalsh(values["K_m"] - values["K_theta"]).min())
        if low <= 0:
            raise ParameterError("K_m - K_theta must be positive definite (K_c = (K_theta^-1 "
                                 f"- K_m^-1)^-1 > 0, 5.16); smallest eigenvalue {low:g}")
    elif "K_m" in values and "K_theta" in values and values["K_m"] <= values["K_theta"]:
        raise ParameterError("K_m must exceed K_theta (K_c = (1/K_theta - 1/K_m)^-1 > 0, 5.16)")
    return {p.name: values[p.name] for p in spec.params}


def _exact(v: float) -> sp.Rational:
    return sp.Rational(repr(float(v)))


def substitution(spec: ModelSpec, values: dict[str, Value]) -> dict[sp.Symbol, sp.Rational]:
    """Parameter symbols -> exact rationals of their float values.

    Parameters
    ----------
    spec : ModelSpec
        The model's declaration (its parameter symbols; matrices entry by entry).
    values : dict
        Parameter name to value, as from :func:`resolve`.
    """
    out: dict[sp.Symbol, sp.Rational] = {}
    for p in spec.params:
        v = values[p.name]
        if p.is_matrix:
            a = np.asarray(v, dtype=float)
            for i in range(spec.dof):
                for j in range(spec.dof):
                    out[p.symbol[i, j]] = _exact(a[i, j])
        else:
            out[p.symbol] = _exact(v)
    return out


def specialise(spec: ModelSpec, subs: dict) -> ModelSpec:
    """The spec with parameter values substituted in every expression.

    Parameters
    ----------
    spec : ModelSpec
        The model's declaration.
    subs : dict
        Symbol to value (:func:`substitution`), applied with ``xreplace`` to the equations
        of motion, laws, reference, environment, states and estimates.
    """

    def s(e):
        return sp.sympify(e).xreplace(subs)

    env = spec.environment
    return replace(
        spec,
        eom=[s(e) for e in spec.eom],
        impedance=replace(spec.impedance, expr=[s(e) for e in spec.impedance.expr]),
        admittance=replace(spec.admittance, expr=[s(e) for e in spec.admittance.expr]),
        reference=replace(spec.reference, accel=[s(e) for e in spec.reference.accel]),
        environment=None if env is None else ([s(e) for e in env] if isinstance(env, list)
                                              else s(env)),
        aux={k: s(v) for k, v in spec.aux.items()},
        exogenous={k: s(v) for k, v in spec.exogenous.items()},
        states_i=[(x, s(d)) for x, d in spec.states_i],
        states_a=[(x, s(d)) for x, d in spec.states_a],
        estimates={k: s(v) for k, v in spec.estimates.items()},
    )


def to_float(m: sp.Matrix) -> np.ndarray:
    """A SymPy matrix of numbers as a float array (each entry evaluated to 30 digits first)."""
    return np.array([[float(sp.N(v, 30)) for v in row] for row in m.tolist()], dtype=float)


def derive_numeric(spec: ModelSpec, subs: dict) -> tuple[DerivedModel, dict[str, np.ndarray]]:
    """Derive ``spec`` with the parameter values ``subs`` substituted first (N-DOF route).

    Where the reset asks for a continuous force rate and the controller's model differs
    from the plant (``estimates``, e.g. ``M -> M_hat``), the estimated parameters stay
    symbols through the derivation (the engine replaces them by their estimates in the
    reset computation) and are substituted at the end.

    Parameters
    ----------
    spec : ModelSpec
        The model's declaration.
    subs : dict
        Symbol to exact value (:func:`substitution`).

    Returns
    -------
    tuple
        The derivation (:class:`DerivedModel`) and its matrices as float arrays.
    """
    late = set(spec.estimates) if "force_rate" in spec.reset.conditions else set()
    derived = derive(specialise(spec, {k: v for k, v in subs.items() if k not in late}))
    rest = {k: v for k, v in subs.items() if k in late}
    return derived, {k: to_float(v.xreplace(rest)) for k, v in derived.matrices.items()}


def numeric_model(model_id: str, *, preset: str | None = None,
                  overrides: dict[str, object] | None = None,
                  dof: int | None = None) -> tuple[dict[str, Value], DerivedModel,
                                                   dict[str, np.ndarray]]:
    """(parameter values, derivation, float matrices) of a model at given parameters.

    Parameters
    ----------
    model_id : str
        A registered model id (``"rigid-1dof"`` ...).
    preset : str, optional
        Parameter preset.
    overrides : dict, optional
        Parameter values by name.
    dof : int, optional
        Number of joints of an N-DOF model (derived at the values, :func:`derive_numeric`).

    Examples
    --------
    ``A_i`` of the rigid mass (2.18) at preset (2.33) with ``k_e = 100`` N/m:

    >>> values, derived, mats = numeric_model("rigid-1dof", preset="2.33",
    ...                                       overrides={"k_e": 100})
    >>> mats["A_i"]
    array([[   0.,    1.],
           [-200.,  -14.]])
    >>> values["D_theta"], derived.state_names("impedance")
    (14.0, ['e', 'edot'])
    """
    spec = get_spec(model_id, dof)
    values = resolve(spec, preset, overrides)
    subs = substitution(spec, values)
    if model_id in NDOF:
        derived, mats = derive_numeric(spec, subs)
    else:
        derived = get_derived(model_id, None)
        mats = {k: to_float(v.xreplace(subs)) for k, v in derived.matrices.items()}
    return values, derived, mats


def mode_stability(mats: dict[str, np.ndarray]) -> dict[str, dict]:
    """Whether each mode alone is stable (Hurwitz), with its slowest/fastest eigenvalues.

    Examples
    --------
    >>> import numpy as np
    >>> s = mode_stability({"A_i": np.array([[0.0, 1.0], [-200.0, -14.0]])})
    >>> s["impedance"]["stable"], round(s["impedance"]["max_real_part"], 9)
    (True, -7.0)
    """
    out = {}
    for mode, key in (("impedance", "A_i"), ("admittance", "A_a"), ("convex", "A")):
        if key not in mats:
            continue
        a = np.asarray(mats[key], dtype=float)
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"{key} has entries beyond double precision (inf or nan): "
                                 "the parameters overflow; give smaller values")
        ev, resolved = _eigenvalues(a)
        # ties in the real part (a conjugate pair, or equal modes such as N joints with
        # the same impedance) are broken by the imaginary part, at a rounding tolerance,
        # so the order does not depend on the LAPACK build
        scale = max(1.0, float(np.abs(ev).max(initial=0.0)))
        order = np.lexsort((np.round(ev.imag / scale, 9), np.round(ev.real / scale, 9)))
        slow, fast = ev[order[-1]], ev[order[0]]
        out[mode] = {
            "stable": bool(ev.real.max() < 0) if resolved else None,
            "max_real_part": float(ev.real.max()),
            "slowest_eigenvalue": [float(slow.real), float(slow.imag)],
            "fastest_eigenvalue": [float(fast.real), float(fast.imag)],
            "eigenvalues": [[float(v.real), float(v.imag)] for v in ev[order[::-1]]],
        }
        if not resolved:
            out[mode]["reason"] = (f"{key} spans {_span(a):.0f} decades: its slowest "
                                   "eigenvalues are lost to rounding in double precision")
    return out


#: largest matrix whose eigenvalues are recomputed in high precision (mpmath, about 0.1 s
#: at 8 x 8) when double precision cannot tell their real parts' sign
HIGH_PRECISION_MAX = 8


def _span(a: np.ndarray) -> float:
    """Decades between the largest and the smallest nonzero ``|a_ij|``."""
    nz = np.abs(a[a != 0])
    return 0.0 if nz.size == 0 else float(np.log10(nz.max() / nz.min()))


def _eigenvalues(a: np.ndarray) -> tuple[np.ndarray, bool]:
    """Eigenvalues of ``a`` and whether the largest real part's sign is resolved.

    LAPACK's eigenvalues are accurate to about ``eps |lambda|_max``; where the largest real
    part is below ``1e4 eps |lambda|_max`` (a matrix spanning many decades, ``K_p =
    1e308``: the slow modes come out as 0) they are recomputed with mpmath at ``30 +``
    (decades spanned by the entries) digits, for matrices up to
    :data:`HIGH_PRECISION_MAX`; a larger one is reported as not resolved.
    """
    ev = np.linalg.eigvals(a)
    scale = float(np.abs(ev).max(initial=0.0))
    if abs(float(ev.real.max())) > 1e4 * np.finfo(float).eps * scale or _span(a) < 8:
        return ev, True
    if a.shape[0] > HIGH_PRECISION_MAX:
        return ev, False
    import mpmath

    with mpmath.workdps(30 + int(math.ceil(_span(a)))):
        hp = mpmath.eig(mpmath.matrix(a.tolist()), left=False, right=False)
    return np.array([complex(v) for v in hp]), True
